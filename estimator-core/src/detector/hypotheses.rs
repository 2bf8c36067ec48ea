//! The paper's hypotheses (§4.3): at stage `m`, every set of `m − 1` sensors a fault may be on.

use crate::masks::Stage;
use crate::sensors::SensorSet;

/// Hypotheses of each size 1..=4, increasing.
const HYP_1: [SensorSet; 8] = build(1);
const HYP_2: [SensorSet; 28] = build(2);
const HYP_3: [SensorSet; 56] = build(3);
const HYP_4: [SensorSet; 70] = build(4);

// Evaluated at compile time: an out-of-range index is a build error, not a panic.
#[allow(clippy::indexing_slicing)]
const fn build<const N: usize>(k: u32) -> [SensorSet; N] {
    let mut out = [SensorSet::EMPTY; N];
    let mut n = 0;
    let mut v: u32 = 1;
    while v < 256 {
        if v.count_ones() == k {
            out[n] = SensorSet::from_bits(v as u8);
            n += 1;
        }
        v += 1;
    }
    assert!(n == N, "C(8, k) hypotheses");
    out
}

/// The hypotheses tested at `stage`: every set of `stage − 1` sensors, increasing.
pub(super) fn hypotheses(stage: Stage) -> &'static [SensorSet] {
    match stage {
        Stage::S2 => &HYP_1,
        Stage::S3 => &HYP_2,
        Stage::S4 => &HYP_3,
        Stage::S5 => &HYP_4,
    }
}
