//! `Estimator::step` on a real blob, fed arbitrary f32 bit patterns over many steps.
//!
//! Input: one control byte, then 32 bytes (8 little-endian f32) per step.
//! - bit 0: linear blob instead of quadratic;
//! - bit 1: short timers (stale after 3 repeats, re-admission after 4 clean samples), so the
//!   stale and re-admission paths are reached within a short input;
//! - bit 2: each f32 is an offset from the middle of the sensor's calibrated range (arbitrary
//!   bits still: NaN, ±inf, subnormals, huge), so small values give plausible readings.
//!
//! Checks: no panic, and every estimate keeps the contract in `common::check`.
#![no_main]

use estimator_core::{Config, Estimator, N_SENSORS};
use libfuzzer_sys::fuzz_target;

#[path = "common.rs"]
mod common;

fuzz_target!(|data: &[u8]| {
    let Some((&ctl, rest)) = data.split_first() else {
        return;
    };
    let set = &common::sets()[usize::from(ctl & 1)];
    let mut config = Config::default();
    if ctl & 2 != 0 {
        config = config.stale_samples(3).readmit_samples(4);
    }
    let base = if ctl & 4 != 0 {
        common::centre(set)
    } else {
        [0.0; N_SENSORS]
    };
    let mut est = Estimator::with_config(set, config);
    for chunk in rest.chunks_exact(4 * N_SENSORS) {
        let mut r = base;
        for (v, b) in r.iter_mut().zip(chunk.chunks_exact(4)) {
            *v += f32::from_bits(u32::from_le_bytes([b[0], b[1], b[2], b[3]]));
        }
        let e = est.step(&r);
        common::check(&r, &e);
        while est.pop_event().is_some() {}
    }
});
