//! Ensemble predictions and sub-ensemble statistics (paper §4.2, eq. 8).
//!
//! Predictions are cached per step and per stage, so a model that belongs to several
//! sub-ensembles (a stage-`m` model belongs to `m` of them) is evaluated once. They are stored
//! relative to a reference pose (the previous estimate), so that the variance
//! `Σd²/n − (Σd/n)²` is computed without cancellation in f32.

use crate::blob::ModelSet;
use crate::features::N_DOF;
use heapless::Vec;

use crate::masks::{model_of_mask, Stage, MAX_STAGE_LEN, N_SENSORS, N_STAGES, STAGE_START};
use crate::sensors::SensorSet;

#[cfg(test)]
mod tests;

/// Statistics of one sub-ensemble: the models that mask hypothesis `h`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SubEnsemble {
    /// Hypothesised faulty sensors (not read by any member).
    pub h: SensorSet,
    /// Stage: number of sensors each member masks (2..=5, always set from a [`Stage`]). A
    /// `u8`, not the enum: the enum's niche changes the layout of `Option<SubEnsemble>`, and
    /// the copies it then takes cost a fifth more instructions per step on thumbv7em.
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

impl SubEnsemble {
    /// What a sub-ensemble without members, or of a set that is no hypothesis, reads as:
    /// infinitely inconsistent (test ratios and variance infinite), so it never passes, and
    /// an estimate made from it is unreliable. Never met on a valid blob: every hypothesis of
    /// 1..=4 sensors has `9 - m` members.
    pub(crate) const fn inconsistent(h: SensorSet, stage: Stage) -> Self {
        SubEnsemble {
            h,
            stage: stage.get(),
            mean: [0.0; N_DOF],
            var: [f32::INFINITY; N_DOF],
            ratio: [f32::INFINITY; N_DOF],
            score: f32::INFINITY,
        }
    }
}

/// Predictions of one stage's models for the current step.
///
/// `d` is filled in evaluation order (a `heapless::Vec`: creating it writes nothing, so a step
/// does not pay for clearing 1.7 KB it may never use) and `at` maps a model's slot within its
/// stage to its place in `d` (`NOT_YET` until evaluated).
#[derive(Clone)]
pub(crate) struct StageCache {
    /// Stage cached (0: none yet).
    stage: u8,
    at: [u8; MAX_STAGE_LEN],
    d: Vec<[f32; N_DOF], MAX_STAGE_LEN>,
}

const NOT_YET: u8 = u8::MAX;

impl StageCache {
    #[inline(always)]
    pub(crate) fn new() -> Self {
        StageCache {
            stage: 0,
            at: [NOT_YET; MAX_STAGE_LEN],
            d: Vec::new(),
        }
    }

    /// Forgets every prediction (a new step's readings).
    #[inline(always)]
    pub(crate) fn reset(&mut self) {
        self.stage = 0;
        self.at = [NOT_YET; MAX_STAGE_LEN];
        self.d.clear();
    }

    /// Makes `stage` the cached one (forgetting another stage's predictions).
    #[inline(always)]
    fn select(&mut self, stage: Stage) {
        if self.stage != stage.get() {
            self.stage = stage.get();
            self.at = [NOT_YET; MAX_STAGE_LEN];
            self.d.clear();
        }
    }
}

/// One step's view of the ensemble: standardised readings, reference pose, thresholds, and
/// the step's cache of predictions (kept in the estimator's state, not on the stack: at 70
/// predictions of a stage it is the largest item of a step).
pub(crate) struct Ensemble<'s, 'a> {
    pub(crate) set: &'s ModelSet<'a>,
    pub(crate) z: [f32; N_SENSORS],
    pub(crate) reference: [f32; N_DOF],
    pub(crate) inv_threshold: [[f32; N_DOF]; N_STAGES],
    pub(crate) cache: &'s mut StageCache,
    /// Model evaluations this step (for profiling and tests).
    pub(crate) evaluations: u16,
}

impl Ensemble<'_, '_> {
    /// Prediction minus reference of the model masking `mask`, a mask of the cached stage
    /// whose first model index is `first` (`None` for a set that is no model's mask).
    #[inline(always)]
    fn prediction(&mut self, mask: u8, first: usize) -> Option<[f32; N_DOF]> {
        let model = model_of_mask(mask)?;
        let at = self.cache.at.get_mut(model.wrapping_sub(first))?;
        if let Some(d) = self.cache.d.get(usize::from(*at)) {
            return Some(*d);
        }
        let p = self.set.prediction(model, &self.z);
        let mut d = [0.0; N_DOF];
        for ((d, p), r) in d.iter_mut().zip(&p).zip(&self.reference) {
            *d = p - r;
        }
        // Each slot is filled once per stage, so `d` never holds more than a stage's models.
        *at = self.cache.d.len() as u8;
        let _ = self.cache.d.push(d);
        self.evaluations = self.evaluations.saturating_add(1);
        Some(d)
    }

    /// Sums `(Σd, Σd², n)` over the sub-ensemble of hypothesis `h` at stage `|h| + 1`: the
    /// models masking `h` and one more sensor `j`. A set that is no hypothesis (empty, or of
    /// 5 or more sensors) has no members: `n = 0`.
    pub(crate) fn sums(&mut self, h: SensorSet) -> ([f32; N_DOF], [f32; N_DOF], u8) {
        let Some(stage) = Stage::of_hypothesis(h.bits()) else {
            return ([0.0; N_DOF], [0.0; N_DOF], 0);
        };
        self.cache.select(stage);
        let first = stage.of(&STAGE_START);
        let mut s = [0.0; N_DOF];
        let mut ss = [0.0; N_DOF];
        let mut n = 0u8;
        // The sensors outside `h`, lowest first: at most 8 rounds (h is a hypothesis, not data).
        let h = h.bits();
        let mut rest = !h;
        while rest != 0 {
            let bit = rest & rest.wrapping_neg();
            rest &= !bit;
            if let Some(d) = self.prediction(h | bit, first) {
                for ((s, ss), d) in s.iter_mut().zip(ss.iter_mut()).zip(&d) {
                    *s += d;
                    *ss += d * d;
                }
                n += 1;
            }
        }
        (s, ss, n)
    }

    /// Evaluates the sub-ensemble of hypothesis `h` (a set that is no hypothesis is
    /// [`SubEnsemble::inconsistent`]). Not inlined: called from several places of a step,
    /// one copy in flash is enough.
    #[inline(never)]
    pub(crate) fn evaluate(&mut self, h: SensorSet) -> SubEnsemble {
        let Some(stage) = Stage::of_hypothesis(h.bits()) else {
            return SubEnsemble::inconsistent(h, Stage::S5);
        };
        let (s, ss, n) = self.sums(h);
        stats(h, stage, &s, &ss, n, &stage.of(&self.inv_threshold))
    }
}

/// Mean, variance and test ratios from sums over `n` predictions (no predictions:
/// [`SubEnsemble::inconsistent`]).
///
/// (Comparisons instead of `f32::max`, which is a call of `fmaxf` on thumbv7em; same results,
/// NaN included.) A NaN sum (a prediction that overflowed) gives an infinite variance and
/// score: the sub-ensemble reads as inconsistent, never as consistent. Inlined: built in
/// registers where the search keeps it, rather than copied there through memory.
#[inline(always)]
pub(crate) fn stats(
    h: SensorSet,
    stage: Stage,
    s: &[f32; N_DOF],
    ss: &[f32; N_DOF],
    n: u8,
    inv_threshold: &[f32; N_DOF],
) -> SubEnsemble {
    let inv_n = 1.0 / f32::from(n.max(1));
    let mut e = SubEnsemble {
        h,
        stage: stage.get(),
        mean: [0.0; N_DOF],
        var: [0.0; N_DOF],
        ratio: [0.0; N_DOF],
        score: 0.0,
    };
    let out = e
        .mean
        .iter_mut()
        .zip(e.var.iter_mut())
        .zip(e.ratio.iter_mut());
    for ((((m, v), r), (&s, &ss)), &inv) in out.zip(s.iter().zip(ss)).zip(inv_threshold) {
        let mean = s * inv_n;
        let spread = ss * inv_n - mean * mean;
        let var = if spread >= 0.0 {
            spread
        } else if spread < 0.0 {
            0.0 // a rounding below zero
        } else {
            f32::INFINITY // NaN: fails closed
        };
        let ratio = var * inv;
        *m = mean;
        *v = var;
        *r = ratio;
        if ratio > e.score {
            e.score = ratio;
        }
    }
    if n == 0 {
        // Updated in place rather than returned early: keeps `e` built where the caller
        // wants it (an early return of the struct costs a copy per call on thumbv7em).
        e.var = [f32::INFINITY; N_DOF];
        e.ratio = [f32::INFINITY; N_DOF];
        e.score = f32::INFINITY;
    }
    e
}
