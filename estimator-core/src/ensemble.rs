//! Ensemble predictions and sub-ensemble statistics (paper §4.2, eq. 8).
//!
//! Predictions are cached per step and per stage, so a model that belongs to several
//! sub-ensembles (a stage-`m` model belongs to `m` of them) is evaluated once. They are stored
//! relative to a reference pose (the previous estimate), so that the variance
//! `Σd²/n − (Σd/n)²` is computed without cancellation in f32.

use crate::blob::ModelSet;
use crate::features::N_DOF;
use crate::masks::{model_of_mask, stage_index, MAX_STAGE_LEN, N_SENSORS, STAGE_START};

/// Statistics of one sub-ensemble: the models that mask hypothesis `h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubEnsemble {
    /// Hypothesised faulty sensors (not read by any member).
    pub h: u8,
    /// Stage: number of sensors each member masks.
    pub stage: u8,
    /// Mean prediction minus the reference pose.
    pub mean: [f32; N_DOF],
    /// Population variance of the members' predictions (eq. 8).
    pub var: [f32; N_DOF],
    /// Test ratios: variance / threshold per pose component (> 1 rejects).
    pub ratio: [f32; N_DOF],
    /// Largest test ratio (the sub-ensemble passes when ≤ 1).
    pub score: f32,
}

/// Predictions of one stage's models for the current step.
pub(crate) struct StageCache {
    stage: u8,
    have: u128,
    d: [[f32; N_DOF]; MAX_STAGE_LEN],
}

impl StageCache {
    pub(crate) const fn new() -> Self {
        StageCache {
            stage: 0,
            have: 0,
            d: [[0.0; N_DOF]; MAX_STAGE_LEN],
        }
    }
}

/// One step's view of the ensemble: standardised readings, reference pose, thresholds.
pub(crate) struct Ensemble<'s, 'a> {
    pub(crate) set: &'s ModelSet<'a>,
    pub(crate) z: [f32; N_SENSORS],
    pub(crate) reference: [f32; N_DOF],
    pub(crate) inv_threshold: [[f32; N_DOF]; 4],
    pub(crate) cache: StageCache,
    /// Model evaluations this step (for profiling and tests).
    pub(crate) evaluations: u16,
}

impl Ensemble<'_, '_> {
    /// Prediction minus reference of the model masking `mask` (a stage-`stage` mask).
    fn prediction(&mut self, mask: u8, stage: u8) -> [f32; N_DOF] {
        if self.cache.stage != stage {
            self.cache.stage = stage;
            self.cache.have = 0;
        }
        let Some(model) = model_of_mask(mask) else {
            return [0.0; N_DOF];
        };
        let first = STAGE_START.get(stage_index(stage)).copied().unwrap_or(0);
        let slot = model.saturating_sub(first);
        let bit = 1u128 << (slot & 127);
        if self.cache.have & bit != 0 {
            if let Some(d) = self.cache.d.get(slot) {
                return *d;
            }
        }
        let p = self.set.predict(model, &self.z);
        let mut d = [0.0; N_DOF];
        for ((d, p), r) in d.iter_mut().zip(&p).zip(&self.reference) {
            *d = p - r;
        }
        if let Some(c) = self.cache.d.get_mut(slot) {
            *c = d;
            self.cache.have |= bit;
        }
        self.evaluations = self.evaluations.saturating_add(1);
        d
    }

    /// Sums `(Σd, Σd², n)` over the sub-ensemble of hypothesis `h` at stage `|h| + 1`.
    pub(crate) fn sums(&mut self, h: u8) -> ([f32; N_DOF], [f32; N_DOF], u8) {
        let stage = h.count_ones() as u8 + 1;
        let mut s = [0.0; N_DOF];
        let mut ss = [0.0; N_DOF];
        let mut n = 0u8;
        for j in 0..N_SENSORS as u8 {
            let bit = 1u8 << j;
            if h & bit != 0 {
                continue;
            }
            let d = self.prediction(h | bit, stage);
            for ((s, ss), d) in s.iter_mut().zip(ss.iter_mut()).zip(&d) {
                *s += d;
                *ss += d * d;
            }
            n += 1;
        }
        (s, ss, n)
    }

    /// Evaluates the sub-ensemble of hypothesis `h`.
    pub(crate) fn evaluate(&mut self, h: u8) -> SubEnsemble {
        let (s, ss, n) = self.sums(h);
        let stage = h.count_ones() as u8 + 1;
        let inv = self
            .inv_threshold
            .get(stage_index(stage))
            .copied()
            .unwrap_or([0.0; N_DOF]);
        stats(h, stage, &s, &ss, f32::from(n.max(1)), &inv)
    }
}

/// Mean, variance and test ratios from sums over `n` predictions.
pub(crate) fn stats(
    h: u8,
    stage: u8,
    s: &[f32; N_DOF],
    ss: &[f32; N_DOF],
    n: f32,
    inv_threshold: &[f32; N_DOF],
) -> SubEnsemble {
    let inv_n = 1.0 / n;
    let mut e = SubEnsemble {
        h,
        stage,
        mean: [0.0; N_DOF],
        var: [0.0; N_DOF],
        ratio: [0.0; N_DOF],
        score: 0.0,
    };
    for d in 0..N_DOF {
        let (Some(&s), Some(&ss), Some(&inv)) = (s.get(d), ss.get(d), inv_threshold.get(d)) else {
            continue;
        };
        let mean = s * inv_n;
        let var = (ss * inv_n - mean * mean).max(0.0);
        let ratio = var * inv;
        if let (Some(m), Some(v), Some(r)) =
            (e.mean.get_mut(d), e.var.get_mut(d), e.ratio.get_mut(d))
        {
            *m = mean;
            *v = var;
            *r = ratio;
        }
        e.score = e.score.max(ratio);
    }
    e
}
