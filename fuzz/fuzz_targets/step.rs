//! `Estimator::step` on a real blob, fed arbitrary f32 bit patterns over many steps.
//! Input format and checks: `common::step_input` and `common::check`.
#![no_main]

use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| common::step_input(data));
