//! The 210 sensor masks of the ensemble and the hypotheses they are grouped by (paper §4.3).
//!
//! A *mask* is the set of sensors a model does **not** read, as a bit set (bit `i` = sensor
//! `l{i+1}`). Stage `m` holds every mask of `m` sensors, `m = 2..=5`: 28 + 56 + 70 + 56 = 210
//! models. At stage `m` a *hypothesis* `H` of `m - 1` faulty sensors selects the sub-ensemble of
//! the `9 - m` models whose mask contains `H`; none of them reads a sensor of `H`.
//!
//! Everything here is computed at compile time, so the order of models in a blob is fixed by
//! this file alone: stage by stage, and within a stage by increasing mask value.

/// Number of length sensors (4 tendon encoders, 4 extra length sensors).
pub const N_SENSORS: usize = 8;
/// Smallest number of masked sensors (one fault handled).
pub const FIRST_STAGE: u8 = 2;
/// Largest number of masked sensors (four faults handled, three sensors left).
pub const LAST_STAGE: u8 = 5;
/// Number of stages.
pub const N_STAGES: usize = (LAST_STAGE - FIRST_STAGE + 1) as usize;
/// Number of models in the whole ensemble.
pub const N_MODELS: usize = 210;
/// Models per stage: C(8, m) for m = 2..=5.
pub const STAGE_LEN: [usize; N_STAGES] = [28, 56, 70, 56];
/// Index of the first model of each stage.
pub const STAGE_START: [usize; N_STAGES] = [0, 28, 84, 154];
/// Largest number of models in one stage.
pub const MAX_STAGE_LEN: usize = 70;

/// Masks of all models, stage by stage, increasing within a stage.
pub const MASKS: [u8; N_MODELS] = build_masks();
/// Model index of a mask, or [`NO_MODEL`] for a set that is not a model's mask.
pub const MODEL_OF_MASK: [u8; 256] = build_model_of_mask();
/// Marks a set of sensors that no model masks.
pub const NO_MODEL: u8 = u8::MAX;
/// For every model, the sensors it reads, ascending (only the first `8 - m` entries are used).
pub const USED: [[u8; 6]; N_MODELS] = build_used();

// Evaluated at compile time: an out-of-range index is a build error, not a panic.
#[allow(clippy::indexing_slicing)]
const fn build_masks() -> [u8; N_MODELS] {
    let mut out = [0u8; N_MODELS];
    let mut n = 0;
    let mut m = FIRST_STAGE;
    while m <= LAST_STAGE {
        let mut v: u32 = 0;
        while v < 256 {
            if v.count_ones() == m as u32 {
                out[n] = v as u8;
                n += 1;
            }
            v += 1;
        }
        m += 1;
    }
    out
}

// Evaluated at compile time: an out-of-range index is a build error, not a panic.
#[allow(clippy::indexing_slicing)]
const fn build_model_of_mask() -> [u8; 256] {
    let mut out = [NO_MODEL; 256];
    let mut i = 0;
    while i < N_MODELS {
        out[MASKS[i] as usize] = i as u8;
        i += 1;
    }
    out
}

// Evaluated at compile time: an out-of-range index is a build error, not a panic.
#[allow(clippy::indexing_slicing)]
const fn build_used() -> [[u8; 6]; N_MODELS] {
    let mut out = [[0u8; 6]; N_MODELS];
    let mut i = 0;
    while i < N_MODELS {
        let mut k = 0;
        let mut s = 0;
        while s < N_SENSORS {
            if MASKS[i] & (1 << s) == 0 && k < 6 {
                out[i][k] = s as u8;
                k += 1;
            }
            s += 1;
        }
        i += 1;
    }
    out
}

/// A stage: the number of sensors every one of its models masks, 2..=5.
///
/// Per-stage tables are `[T; N_STAGES]`, and [`Stage::of`] reads them by a `match` over the
/// four variants: a lookup by stage cannot be out of range, so it needs no fallback.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Stage {
    /// Two sensors masked (one fault handled), 28 models.
    S2 = 2,
    /// Three sensors masked, 56 models.
    S3 = 3,
    /// Four sensors masked, 70 models.
    S4 = 4,
    /// Five sensors masked (four faults handled), 56 models.
    S5 = 5,
}

impl Stage {
    /// The four stages, in increasing order.
    pub(crate) const ALL: [Stage; N_STAGES] = [Stage::S2, Stage::S3, Stage::S4, Stage::S5];

    /// The stage of `m` masked sensors, if `m` is in 2..=5.
    pub(crate) const fn new(m: u8) -> Option<Stage> {
        match m {
            2 => Some(Stage::S2),
            3 => Some(Stage::S3),
            4 => Some(Stage::S4),
            5 => Some(Stage::S5),
            _ => None,
        }
    }

    /// The stage whose sub-ensembles are those of hypothesis `h` (`|h| + 1`), if `h` holds
    /// 1..=4 sensors.
    pub(crate) const fn of_hypothesis(h: u8) -> Option<Stage> {
        Stage::new(h.count_ones() as u8 + 1)
    }

    /// The stage of a model index (an index ≥ 210 reads as stage 5: callers check the index).
    pub(crate) const fn of_model(model: usize) -> Stage {
        if model < STAGE_START[1] {
            Stage::S2
        } else if model < STAGE_START[2] {
            Stage::S3
        } else if model < STAGE_START[3] {
            Stage::S4
        } else {
            Stage::S5
        }
    }

    /// Number of masked sensors, 2..=5.
    pub(crate) const fn get(self) -> u8 {
        self as u8
    }

    /// This stage's entry of a per-stage table (total: no index can be out of range).
    #[inline(always)]
    pub(crate) fn of<T: Copy>(self, table: &[T; N_STAGES]) -> T {
        let [s2, s3, s4, s5] = table;
        *match self {
            Stage::S2 => s2,
            Stage::S3 => s3,
            Stage::S4 => s4,
            Stage::S5 => s5,
        }
    }
}

/// Stage (number of masked sensors) of a model index (5 for an index ≥ 210).
#[cfg(any(test, feature = "host"))]
pub const fn stage_of_model(model: usize) -> u8 {
    Stage::of_model(model).get()
}

/// The model that masks exactly `mask`, if any.
pub fn model_of_mask(mask: u8) -> Option<usize> {
    match MODEL_OF_MASK.get(mask as usize) {
        Some(&i) if i != NO_MODEL => Some(i as usize),
        _ => None,
    }
}

/// Iterates over the sub-ensemble of hypothesis `h`: the models masking `h` and one more sensor.
/// Yields `9 - m` model indices, where `m = |h| + 1`. (The estimator walks the same set
/// inline; this is the tests' statement of it.)
#[cfg(test)]
fn members(h: u8) -> impl Iterator<Item = usize> {
    (0..N_SENSORS as u8)
        .filter(move |j| h & (1 << j) == 0)
        .filter_map(move |j| model_of_mask(h | (1 << j)))
}

#[cfg(test)]
mod tests;
