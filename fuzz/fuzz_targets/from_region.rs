//! `ModelSet::from_region` on arbitrary bytes, seeded with real blobs from host-trainer: the
//! reader of a blob at the start of a flash sector. What is tried and checked:
//! `common::from_region_input`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| common::from_region_input(data));
