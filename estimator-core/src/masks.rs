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

/// Index (0..4) of stage `m` (2..=5) in per-stage tables.
pub const fn stage_index(m: u8) -> usize {
    m.saturating_sub(FIRST_STAGE) as usize
}

/// Stage (number of masked sensors) of a model index.
pub const fn stage_of_model(model: usize) -> u8 {
    if model < STAGE_START[1] {
        2
    } else if model < STAGE_START[2] {
        3
    } else if model < STAGE_START[3] {
        4
    } else {
        5
    }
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
mod tests {
    use super::*;

    #[test]
    fn counts_match_the_paper() {
        for (s, m) in (FIRST_STAGE..=LAST_STAGE).enumerate() {
            let n = MASKS.iter().filter(|x| x.count_ones() == m as u32).count();
            assert_eq!(n, STAGE_LEN[s]);
            assert!(MASKS[STAGE_START[s]..STAGE_START[s] + STAGE_LEN[s]]
                .iter()
                .all(|x| x.count_ones() == m as u32));
        }
        assert_eq!(STAGE_LEN.iter().sum::<usize>(), N_MODELS);
    }

    #[test]
    fn masks_are_unique_and_indexed() {
        for (i, &m) in MASKS.iter().enumerate() {
            assert_eq!(model_of_mask(m), Some(i));
            assert_eq!(stage_of_model(i) as u32, m.count_ones());
            let used: u8 = USED[i][..8 - m.count_ones() as usize]
                .iter()
                .fold(0, |a, &s| a | (1 << s));
            assert_eq!(used, !m);
        }
        assert_eq!(model_of_mask(0b1), None);
        assert_eq!(model_of_mask(0xff), None);
    }

    #[test]
    fn sub_ensembles_have_nine_minus_m_models_that_avoid_h() {
        for h in 0u16..256 {
            let h = h as u8;
            let k = h.count_ones();
            if !(1..=4).contains(&k) {
                continue;
            }
            let m: Vec<usize> = members(h).collect();
            assert_eq!(m.len(), 8 - k as usize, "h = {h:08b}");
            assert!(m.iter().all(|&i| MASKS[i] & h == h));
        }
    }
}
