//! The influence test's context (our extension of §4.3): the sub-ensembles `F ∪ {g}` of stage
//! `|F| + 2` with nothing or one sensor excluded. Their sums, how far their poses extrapolate,
//! the whole context as one sub-ensemble, the weighted nominal pose and the influences `Δ_g`
//! the influence test reads.

use super::constants::VARIANCE_WEIGHT;
use crate::ensemble::{stats, Ensemble, SubEnsemble};
use crate::features::N_DOF;
use crate::influence;
use crate::masks::{Stage, N_SENSORS};
use crate::sensors::SensorSet;

/// Sums `(Σd, Σd², n)` of one sub-ensemble ([`Ensemble::sums`]).
pub(super) type Sums = ([f32; N_DOF], [f32; N_DOF], u8);

/// Sums of the sub-ensembles `F ∪ {g}` per sensor `g`: the 8 of stage 2 with nothing
/// excluded, or with `F = {e}` the 7 of stage 3 (`n = 0` at `e`).
pub(super) type Stage2 = [Sums; N_SENSORS];

/// No sums.
pub(super) const NO_SUMS: Sums = ([0.0; N_DOF], [0.0; N_DOF], 0);

/// The context of one search.
pub(super) struct Context {
    /// Sums of the sub-ensemble `F ∪ {g}` per sensor `g` (empty where `g ∈ F`, and all
    /// empty where the influence test does not run).
    pub(super) sums: Stage2,
    /// How far the context's poses extrapolate: the factor `s ≥ 1` of the influences' spread
    /// (squared) and of the context stage's variance thresholds (1 outside the context).
    pub(super) extrapolation: f32,
    /// `Σd` over the context's sub-ensembles (each of its models twice), filled while its
    /// stage is scanned.
    pub(super) s: [f32; N_DOF],
    /// `Σd²` likewise.
    pub(super) ss: [f32; N_DOF],
    /// The largest test ratio of its sub-ensembles per pose component.
    pub(super) ratio: [f32; N_DOF],
}

impl Context {
    /// No context yet: no sums, scale 1, totals 0. Built in place, not copied from a
    /// constant in flash.
    #[inline(always)]
    pub(super) fn new() -> Self {
        Context {
            sums: [NO_SUMS; N_SENSORS],
            extrapolation: 1.0,
            s: [0.0; N_DOF],
            ss: [0.0; N_DOF],
            ratio: [0.0; N_DOF],
        }
    }

    /// The context's sums and extrapolation scale where the influence test runs (`live`);
    /// with more sensors excluded no context: no sums, scale 1. Filled in place (the context
    /// is half a kilobyte: a move of it is a measurable share of a step on thumbv7em).
    #[inline(always)]
    pub(super) fn gather(&mut self, ens: &mut Ensemble<'_, '_>, forced: SensorSet, live: bool) {
        if !live {
            return;
        }
        for (g, slot) in (0u8..).zip(self.sums.iter_mut()) {
            if !forced.contains(g) {
                *slot = ens.sums(forced.with(g));
            }
        }
        self.extrapolation = extrapolation(ens, &self.sums);
    }

    /// Adds one of the context's sub-ensembles, its sums `s`, `ss` with test ratios `ratio`,
    /// to the totals.
    #[inline(always)]
    pub(super) fn add(&mut self, s: &[f32; N_DOF], ss: &[f32; N_DOF], ratio: &[f32; N_DOF]) {
        add6(&mut self.s, s);
        add6(&mut self.ss, ss);
        for (r, x) in self.ratio.iter_mut().zip(ratio) {
            if *x > *r {
                *r = *x;
            }
        }
    }

    /// The whole context as one sub-ensemble of `stage` (each of its models counted twice: 56
    /// for the 28 stage-2 models, 42 for the 21 of stage 3), with the largest test ratio of
    /// its sub-ensembles.
    pub(super) fn whole(&self, stage: Stage) -> SubEnsemble {
        let n = self
            .sums
            .iter()
            .fold(0u8, |a, (_, _, n)| a.saturating_add(*n));
        let mut chosen = stats(SensorSet::EMPTY, stage, &self.s, &self.ss, n, &[0.0; N_DOF]);
        chosen.ratio = self.ratio;
        chosen.score = self
            .ratio
            .iter()
            .fold(0.0f32, |a, &b| if b > a { b } else { a });
        chosen
    }

    /// The whole context at `stage` with its pose the mean weighted by `weights`
    /// ([`weighted_mean`]): the nominal pose, which leans away from the suspects.
    pub(super) fn weighted(&self, stage: Stage, weights: &[f32; N_SENSORS]) -> SubEnsemble {
        let mut chosen = self.whole(stage);
        chosen.mean = weighted_mean(&self.sums, weights);
        chosen
    }

    /// The influences `Δ_g` of the context ([`influences`]).
    #[inline(always)]
    pub(super) fn influences(&self) -> [[f32; N_DOF]; N_SENSORS] {
        influences(&self.sums, &self.s)
    }
}

/// `acc += v`, per pose component.
pub(super) fn add6(acc: &mut [f32; N_DOF], v: &[f32; N_DOF]) {
    for (a, v) in acc.iter_mut().zip(v) {
        *a += v;
    }
}

/// The variances' part of the nominal weights: `VARIANCE_WEIGHT·(score_g − min score)` for
/// the context's sub-ensembles (those of excluded sensors, not evaluated, 0).
pub(super) fn variance_penalty(
    hyp_score: &[f32; N_SENSORS],
    forced: SensorSet,
) -> [f32; N_SENSORS] {
    let mut min = f32::INFINITY;
    for (g, &s) in (0u8..).zip(hyp_score) {
        if !forced.contains(g) && s < min {
            min = s;
        }
    }
    let mut p = [0.0f32; N_SENSORS];
    for (g, (p, &s)) in (0u8..).zip(p.iter_mut().zip(hyp_score)) {
        if !forced.contains(g) {
            *p = VARIANCE_WEIGHT * (s - min);
        }
    }
    p
}

/// `Σ_g π_g·A_g / Σ_g π_g` over the sub-ensembles with members: their means weighted by the
/// hypotheses' weights. An excluded sensor's slot has none and weighs nothing; where the
/// members' weights vanish (all the weight on that slot, or NaN), they weigh alike.
pub(super) fn weighted_mean(sub: &Stage2, weights: &[f32; N_SENSORS]) -> [f32; N_DOF] {
    // Each slot's factor on its sum first (0 for an empty slot), then one pass over the sums.
    let total: f32 = sub
        .iter()
        .zip(weights)
        .map(|((_, _, n), &w)| if *n > 0 { w } else { 0.0 })
        .sum();
    let uniform = !(total > 0.0 && total.is_finite());
    let mut k = [0.0f32; N_SENSORS];
    let mut sum = 0.0f32;
    for ((k, (_, _, n)), &w) in k.iter_mut().zip(sub).zip(weights) {
        if *n > 0 {
            let w = if uniform { 1.0 } else { w };
            sum += w;
            *k = w / f32::from(*n);
        }
    }
    let inv = if sum > 0.0 { 1.0 / sum } else { 0.0 };
    let mut mean = [0.0f32; N_DOF];
    for ((s, _, _), k) in sub.iter().zip(&k) {
        for (m, s) in mean.iter_mut().zip(s) {
            *m += k * s;
        }
    }
    mean.map(|m| m * inv)
}

/// The influences `Δ_g = P − A_g` from the context's sub-ensembles' sums and the sum over
/// all of them `all` ([`influence::influences`], the trainer's calibration too).
pub(super) fn influences(sub: &Stage2, all: &[f32; N_DOF]) -> [[f32; N_DOF]; N_SENSORS] {
    influence::influences(sub.iter().map(|(s, _, n)| (s, *n)), all)
}

/// How far the models extrapolate ([`influence::Influence::scale`]), from the least distant
/// of the context's sub-ensembles' poses (their sums are relative to the reference pose).
pub(super) fn extrapolation(ens: &Ensemble<'_, '_>, sub: &Stage2) -> f32 {
    let table = &ens.set.header().influence;
    let mut d2_min = f32::INFINITY;
    for (s, _, n) in sub {
        if *n == 0 {
            continue;
        }
        let inv_n = 1.0 / f32::from(*n);
        let mut pose = [0.0f32; N_DOF];
        for ((p, s), r) in pose.iter_mut().zip(s).zip(&ens.reference) {
            *p = r + s * inv_n;
        }
        let d2 = table.distance2(&pose);
        if d2 < d2_min {
            d2_min = d2;
        }
    }
    table.scale(d2_min)
}
