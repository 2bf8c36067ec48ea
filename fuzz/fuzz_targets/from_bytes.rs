//! `ModelSet::from_bytes` on arbitrary bytes, seeded with real blobs from host-trainer.
//! What is tried and checked: `common::from_bytes_input`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| common::from_bytes_input(data));
