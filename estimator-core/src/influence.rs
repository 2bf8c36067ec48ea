//! The influence test: a generalised likelihood-ratio test for one faulty sensor, on the
//! stage-2 sub-ensembles with nothing excluded, or on the stage-3 sub-ensembles that do not
//! read the one sensor excluded.
//!
//! Why: the paper's variance of a sub-ensemble sees a fault on sensor `f` only through the
//! spread between the one member that masks `f` and the six that read it, and it is dominated
//! by the members that observe a pose direction poorly. What a fault on `f` does first is move
//! the pose of every model that reads `f` away from the pose of the models that do not.
//!
//! For every sensor `g` the *influence* `Δ_g = P − A_g` is the mean of all 28 stage-2 models
//! minus the mean of the 7 that do not read `g` (sub-ensemble `{g}`). The trainer measures how
//! a reading change of each sensor moves every `Δ_g` (averaged over the calibration poses) and
//! how much `Δ_g` varies on unseen poses (leave-one-out), and stores:
//! - `w[g]`: the weighted projection of `Δ_g` on the direction a fault on `g` moves it, scaled
//!   so that `r_g = w[g]·Δ_g` estimates the fault on `g` in the sensor's own units;
//! - `sigma[g]`: the leave-one-out spread of `r_g`;
//! - `signature[f][g]`: `∂r_g/∂l_f`, how a fault on `f` shows in every `r_g` (`≈ 1` for `g = f`).
//!
//! With one sensor `e` excluded (latched, invalid, stale or at its rail: on real data a sensor
//! rests at its ADC's rail for long stretches) the same holds one stage up: `P` is the mean of
//! the 21 stage-3 models that do not read `e`, `A_g` that of the 6 of them that do not read
//! `g` either (sub-ensemble `{e, g}`), and the blob holds a [`Table`] per sensor `e`,
//! calibrated on the same leave-one-out predictions (in flash, read in place).
//!
//! A single fault of size `δ` on `f` makes `ρ = (r_g/σ_g)` ≈ `δ·a_f`, `a_f[g] =
//! signature[f][g]/σ_g`. The test explains `ρ` by each hypothesis in turn: `E_f = (a_f·ρ)² /
//! (a_f·a_f)` is the part of `|ρ|²` a fault on `f` explains. A fault is detected when the best
//! `E_f` exceeds the blob's threshold `K²` (plus `RESIDUAL_WEIGHT` times what it leaves
//! unexplained), and isolable when it also explains more than the runner-up by
//! `ISOLATION_GAP · K²` (both in the detector's constants, with their measurements): two sensors whose signatures look alike are not told apart on a
//! guess. Where the models extrapolate beyond the calibration poses, `ρ` is divided by the
//! square root of the extrapolation scale first (`d²/reach` of [`Influence`], 1 to
//! `max_scale`). Everything is a fixed number of multiply-adds (8 × 6 + 8 × 8 × 2, and 8 × 27
//! for the distance).

use serde::{Deserialize, Serialize};

use crate::detector::constants::{
    HYPOTHESIS_WEIGHT, ISOLATION_GAP, RESIDUAL_WEIGHT, STEP_FLOOR, STEP_K2, STEP_MAX_PERIOD_S,
    TAU_BASE_S, TAU_ENERGY_S, TAU_LEVEL_S,
};
use crate::features::N_DOF;
use crate::masks::N_SENSORS;
use crate::real::Real;
use crate::sensors::SensorSet;

/// The part of the influence test's calibration that depends on the models it runs on: the
/// 28 stage-2 models with nothing excluded ([`Influence::table`]), or the 21 stage-3 models
/// that do not read an excluded sensor `e` (one table per sensor, stored in place after the
/// models' coefficients, [`TABLE_ROWS`]). In the table for `e`, row `e` of `w`, `sigma[e]`
/// and row and column `e` of `signature` are inert (0, 1, 0): no influence of `e` exists there.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Table {
    /// Projection of the influence `Δ_g` (mm, deg) onto a fault size on `g` (reading units).
    pub w: [[f32; N_DOF]; N_SENSORS],
    /// Leave-one-out spread of `r_g` (reading units, > 0).
    pub sigma: [f32; N_SENSORS],
    /// `signature[f][g] = ∂r_g/∂l_f`.
    pub signature: [[f32; N_SENSORS]; N_SENSORS],
}

/// Rows of 6 f32 that one [`Table`] takes in the blob: `w` (8 rows), then `sigma` (8 values)
/// and `signature` (64 values, row by row).
pub const TABLE_ROWS: usize = 20;
/// f32 values of the 8 tables for one excluded sensor each, after the models' coefficients.
pub const EXCLUSION_COEFFICIENTS: usize = N_SENSORS * TABLE_ROWS * N_DOF;

impl Table {
    /// A table that sees nothing (every signature 0).
    pub const INERT: Table = Table {
        w: [[0.0; N_DOF]; N_SENSORS],
        sigma: [1.0; N_SENSORS],
        signature: [[0.0; N_SENSORS]; N_SENSORS],
    };

    /// The table stored in `rows` (layout of [`TABLE_ROWS`]).
    pub(crate) fn from_rows(rows: &[[f32; N_DOF]; TABLE_ROWS]) -> Table {
        let mut t = Table::INERT;
        let (w, sigma, signature) = Table::parts(rows);
        let dst = [
            t.w.as_flattened_mut(),
            &mut t.sigma[..],
            t.signature.as_flattened_mut(),
        ];
        for (dst, src) in dst.into_iter().zip([w, sigma, signature]) {
            for (d, s) in dst.iter_mut().zip(src) {
                *d = *s;
            }
        }
        t
    }

    /// `w`, `sigma` and `signature` of a table stored in `rows`, each flattened row by row
    /// (48, 8 and 64 values): the one place that knows the layout of [`TABLE_ROWS`].
    pub(crate) fn parts(rows: &[[f32; N_DOF]; TABLE_ROWS]) -> (&[f32], &[f32], &[f32]) {
        let (w, rest) = rows
            .as_flattened()
            .split_at_checked(N_SENSORS * N_DOF)
            .unwrap_or_default();
        let (sigma, signature) = rest.split_at_checked(N_SENSORS).unwrap_or_default();
        (w, sigma, signature)
    }

    /// The table's values in the order of [`TABLE_ROWS`] (what the blob stores).
    #[cfg(any(test, feature = "host"))]
    pub fn values(&self) -> impl Iterator<Item = f32> + '_ {
        self.w
            .iter()
            .flatten()
            .chain(&self.sigma)
            .chain(self.signature.iter().flatten())
            .copied()
    }

    /// Whether every number is one the test may use.
    pub(crate) fn valid(&self) -> bool {
        let finite = |v: &f32| v.is_finite();
        self.w.iter().flatten().all(finite)
            && self.signature.iter().flatten().all(finite)
            && self
                .sigma
                .iter()
                .all(|s| s.is_finite() && *s > 0.0 && (1.0 / s).is_finite())
    }
}

/// What the trainer calibrated for the influence test.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Influence {
    /// The table of the 28 stage-2 models, nothing excluded.
    pub table: Table,
    /// Detection threshold `K²` on the explained part `E_f` (dimensionless, > 0).
    pub threshold: f32,
    /// Centre of the calibration poses (mm, deg).
    pub centre: [f32; N_DOF],
    /// Whitening of the calibration poses, lower-triangular (entries above the diagonal are
    /// not read): a pose `q` lies at the squared Mahalanobis distance
    /// `d² = |whiten·(q − centre)|²` from them.
    pub whiten: [[f32; N_DOF]; N_DOF],
    /// Reach of the calibration (`d²`, > 0): the median distance of a calibration pose from
    /// the others. Within it the test is as calibrated; beyond it the models extrapolate and
    /// their disagreement grows, and the spread `σ` is taken to grow as `d²/reach`.
    pub reach: f32,
    /// Largest factor (≥ 1) by which that spread (squared) may grow.
    pub max_scale: f32,
}

impl Influence {
    /// A table that never detects anything (threshold infinite is not allowed in a blob;
    /// this is for tests and for encoders that have no calibration). Host tools.
    #[cfg(any(test, feature = "host"))]
    pub fn inert() -> Self {
        Influence {
            table: Table::INERT,
            threshold: f32::MAX,
            centre: [0.0; N_DOF],
            whiten: [[0.0; N_DOF]; N_DOF],
            reach: 1.0,
            max_scale: 1.0,
        }
    }

    /// Whether every number is one the test may use.
    #[inline(never)]
    pub(crate) fn valid(&self) -> bool {
        let finite = |v: &f32| v.is_finite();
        self.table.valid()
            && self.threshold.is_finite()
            && self.threshold > 0.0
            && self.centre.iter().all(finite)
            && self.whiten.iter().flatten().all(finite)
            && self.reach.is_finite()
            && self.reach > 0.0
            && (1.0 / self.reach).is_finite()
            && self.max_scale.is_finite()
            && self.max_scale >= 1.0
    }

    /// The signatures of the test with nothing excluded.
    pub(crate) fn signatures(&self) -> Signatures {
        Signatures::new(&self.table, self.threshold)
    }

    /// Squared Mahalanobis distance of a pose from the calibration poses (NaN for a NaN pose).
    pub(crate) fn distance2(&self, q: &[f32; N_DOF]) -> f32 {
        let mut v = [0.0f32; N_DOF];
        for ((v, q), c) in v.iter_mut().zip(q).zip(&self.centre) {
            *v = q - c;
        }
        let mut d2 = 0.0f32;
        // Lower-triangular: row `i` has `i + 1` terms.
        for (i, row) in self.whiten.iter().enumerate() {
            let mut acc = 0.0f32;
            for (w, v) in row.iter().zip(&v).take(i + 1) {
                acc += w * v;
            }
            d2 += acc * acc;
        }
        d2
    }

    /// How far the models extrapolate, as the factor `s ≥ 1` by which the influences' spread
    /// (squared) grows at squared distance `d2` from the calibration poses: `d2/reach`,
    /// between 1 and `max_scale`. The detector gives the least distant of the 8 stage-2
    /// sub-ensembles' poses: a fault moves the poses of the sub-ensembles that read it, not
    /// that of the one that does not, so a fault cannot raise `s` by pushing the pose
    /// outwards. NaN or infinity reads as 1 (the test as calibrated: fails closed).
    pub(crate) fn scale(&self, d2: f32) -> f32 {
        self.scale_at(d2)
    }

    /// The run-time extrapolation scale at pose `q` (mm, deg): how far a pose lies beyond the calibration
    /// poses, as the trainer's calibrations of other tests need it.
    #[cfg(feature = "host")]
    pub fn scale_of(&self, q: &[f32; N_DOF]) -> f32 {
        self.scale_at(self.distance2(q))
    }

    fn scale_at(&self, d2: f32) -> f32 {
        let s = d2 / self.reach;
        if !s.is_finite() {
            1.0
        } else if s > self.max_scale {
            self.max_scale
        } else if s > 1.0 {
            s
        } else {
            1.0
        }
    }
}

/// Outcome of the test on one step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Test {
    /// Sensor (0-based) whose fault explains the influences best.
    pub(crate) best: u8,
    /// Its explained part over the threshold (`≥ 1`: a fault is detected). NaN-free: a NaN
    /// statistic reads as infinitely inconsistent.
    pub(crate) score: f32,
    /// Explained part of the best minus the runner-up's, over the threshold (`≥ 1`: isolable).
    pub(crate) gap: f32,
    /// Explained part of every hypothesis, over the threshold.
    pub(crate) explained: [f32; N_SENSORS],
    /// The best hypothesis' explained part over `K²` alone, whatever it leaves unexplained:
    /// how large the disagreement is.
    pub(crate) raw: f32,
}

/// Weights of the 8 single-fault hypotheses for the nominal pose: `π_g ∝
/// exp(−HYPOTHESIS_WEIGHT·(E_best − E_g)/K²)` ([`HYPOTHESIS_WEIGHT`] = 4). With no hypothesis
/// standing out they are nearly equal, and the weighted mean of the 8 sub-ensembles is the mean of all 28 models; the more one sensor's fault explains the
/// models' disagreement, the more the pose comes from the 7 models that do not read it (a
/// hypothesis that explains `K²` more than another weighs `e⁴` ≈ 55 times as much). So a
/// fault too small to be isolated moves the pose less than it moves the models that read it.
///
/// `penalty[g]` is subtracted from the exponent: the detector's evidence from the paper's
/// variances (0 for none).
pub(crate) fn weights(t: &Test, penalty: &[f32; N_SENSORS]) -> [f32; N_SENSORS] {
    let best = t
        .explained
        .iter()
        .fold(0.0f32, |a, &b| if b > a { b } else { a });
    let mut w = [0.0f32; N_SENSORS];
    let mut sum = 0.0f32;
    for ((w, e), p) in w.iter_mut().zip(&t.explained).zip(penalty) {
        let x = -HYPOTHESIS_WEIGHT * (best - e) - p;
        // exp(-88) is already below f32's normal range; NaN or -inf weigh nothing.
        *w = if x > -80.0 { libm::expf(x) } else { 0.0 };
        sum += *w;
    }
    if !(sum > 0.0 && sum.is_finite()) {
        return [1.0 / N_SENSORS as f32; N_SENSORS];
    }
    let inv = 1.0 / sum;
    w.map(|v| v * inv)
}

/// What the test derives once from a table and the detection threshold: the projections
/// `w`, the signatures in normalised units (`a_f[g] = signature[f][g]/σ_g`), their inverse
/// squared norms and `1/σ_g`, so that a step divides by nothing.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Signatures {
    w: [[f32; N_DOF]; N_SENSORS],
    a: [[f32; N_SENSORS]; N_SENSORS],
    inv_norm2: [f32; N_SENSORS],
    inv_sigma: [f32; N_SENSORS],
    threshold: f32,
    inv_threshold: f32,
}

impl Signatures {
    /// From a validated table and threshold (σ and the threshold positive with finite
    /// reciprocals).
    pub(crate) fn new(t: &Table, threshold: f32) -> Self {
        let mut s = Signatures {
            w: [[0.0; N_DOF]; N_SENSORS],
            a: [[0.0; N_SENSORS]; N_SENSORS],
            inv_norm2: [0.0; N_SENSORS],
            inv_sigma: [1.0; N_SENSORS],
            threshold: 1.0,
            inv_threshold: 1.0,
        };
        s.fill(
            t.w.as_flattened(),
            &t.sigma,
            t.signature.as_flattened(),
            threshold,
        );
        s
    }

    /// Derives the signatures in place from a validated table's `w`, `sigma` and
    /// `signature`, each flattened row by row (48, 8 and 64 values).
    #[inline(never)] // once per estimator and per excluded sensor: one copy in flash
    pub(crate) fn fill(&mut self, w: &[f32], sigma: &[f32], signature: &[f32], threshold: f32) {
        for (d, s) in self.w.iter_mut().flatten().zip(w) {
            *d = *s;
        }
        for (i, s) in self.inv_sigma.iter_mut().zip(sigma) {
            *i = 1.0 / s;
        }
        let rows = self.a.iter_mut().zip(self.inv_norm2.iter_mut());
        for ((a, inv), sig) in rows.zip(signature.chunks_exact(N_SENSORS)) {
            let mut n2 = 0.0f32;
            for ((a, s), i) in a.iter_mut().zip(sig).zip(&self.inv_sigma) {
                *a = s * i;
                n2 += *a * *a;
            }
            *inv = if n2 > 0.0 { 1.0 / n2 } else { 0.0 };
        }
        self.threshold = threshold;
        self.inv_threshold = 1.0 / threshold;
    }

    /// The hypothesis that explains a vector `v` of normalised influences best: `(best,
    /// E_best, E_second, E_f for every f, |v|²)`. A NaN explains everything (fails closed).
    #[inline(never)] // three calls per step at most: one copy in flash
    fn explain(&self, v: &[f32; N_SENSORS]) -> (u8, f32, f32, [f32; N_SENSORS], f32) {
        let total: f32 = v.iter().map(|x| x * x).sum();
        let mut best = (0u8, 0.0f32);
        let mut second = 0.0f32;
        let mut explained = [0.0f32; N_SENSORS];
        for (f, ((a, inv), ex)) in self
            .a
            .iter()
            .zip(&self.inv_norm2)
            .zip(explained.iter_mut())
            .enumerate()
        {
            let mut num = 0.0f32;
            for (a, r) in a.iter().zip(v) {
                num += a * r;
            }
            let e = num * num * inv;
            let e = if e.is_nan() { f32::INFINITY } else { e };
            *ex = e;
            if e > best.1 {
                second = best.1;
                best = (f as u8, e);
            } else if e > second {
                second = e;
            }
        }
        (best.0, best.1, second, explained, total)
    }
}

/// The pair of sensors whose faults together explain a vector `v` of normalised influences
/// best, and how much more of `|v|²` it explains than the best single sensor's fault: the
/// generalised likelihood ratio of two faults against one (`E_pair − E_best`, in the
/// normalised units, where each influence's noise has unit variance). `E_pair = bᵀG⁻¹b` with
/// `b_f = a_f·v` and `G` the Gram matrix of the two signatures; a pair whose signatures are
/// (nearly) collinear explains nothing more than one of them and is skipped (the empty set:
/// no pair). 64 + 28 × 24 multiply-adds: run only where the level test is about to isolate.
#[inline(never)]
pub(crate) fn pair(sig: &Signatures, v: &[f32; N_SENSORS]) -> (SensorSet, f32) {
    // `b_f = a_f·v` and `|a_f|²` once; `E_f = b_f²/|a_f|²` as the level test has it (a NaN
    // explains everything: no pair explains more).
    let mut b = [0.0f32; N_SENSORS];
    let mut n2 = [0.0f32; N_SENSORS];
    let mut e_best = 0.0f32;
    for (((b, n2), a), inv) in b
        .iter_mut()
        .zip(n2.iter_mut())
        .zip(&sig.a)
        .zip(&sig.inv_norm2)
    {
        *b = a.iter().zip(v).map(|(a, r)| a * r).sum();
        *n2 = a.iter().map(|x| x * x).sum();
        let e = *b * *b * inv;
        let e = if e.is_nan() { f32::INFINITY } else { e };
        if e > e_best {
            e_best = e;
        }
    }
    let mut best = (SensorSet::EMPTY, e_best);
    for f in 0..N_SENSORS {
        for h in f + 1..N_SENSORS {
            let (Some(af), Some(ah)) = (sig.a.get(f), sig.a.get(h)) else {
                continue;
            };
            let (gff, ghh) = (
                n2.get(f).copied().unwrap_or(0.0),
                n2.get(h).copied().unwrap_or(0.0),
            );
            let gfh: f32 = af.iter().zip(ah).map(|(x, y)| x * y).sum();
            let det = gff * ghh - gfh * gfh;
            // Collinear signatures, an inert row (the excluded sensor's) or a NaN: no pair.
            if det.is_nan() || det <= 1e-3 * gff * ghh {
                continue;
            }
            let (bf, bh) = (
                b.get(f).copied().unwrap_or(0.0),
                b.get(h).copied().unwrap_or(0.0),
            );
            let e = (ghh * bf * bf - 2.0 * gfh * bf * bh + gff * bh * bh) / det;
            if e > best.1 {
                best = (SensorSet::from_bits((1u8 << f) | (1u8 << h)), e);
            }
        }
    }
    let gain = best.1 - e_best;
    (best.0, if gain.is_nan() { 0.0 } else { gain })
}

/// The influences `Δ_g = P − A_g` of a context (the 28 stage-2 models, or the 21 stage-3
/// models that do not read the excluded sensor) from its sub-ensembles' sums: `sums` yields,
/// sensor by sensor, the sum of the predictions of the members of sub-ensemble `g` (the models
/// of the context that do not read `g`) and their number (0: no sub-ensemble, the excluded
/// sensor, whose influence is 0); `all` is the sum of those sums (each model of the context
/// counted once per sub-ensemble it belongs to, so `P = all/Σn`). The one implementation of
/// the estimator's run time (f32, [`crate::Estimator`]) and of the trainer's calibration of
/// [`Table`] (f64).
#[inline(always)]
pub fn influences<'a, R, I>(sums: I, all: &[R; N_DOF]) -> [[R; N_DOF]; N_SENSORS]
where
    R: Real + 'a,
    I: IntoIterator<Item = (&'a [R; N_DOF], u8)> + Clone,
{
    let total: u16 = sums.clone().into_iter().map(|(_, n)| u16::from(n)).sum();
    let inv_total = R::ONE / R::from_count(total.max(1));
    let mut delta = [[R::ZERO; N_DOF]; N_SENSORS];
    for (d, (s, n)) in delta.iter_mut().zip(sums) {
        if n == 0 {
            continue;
        }
        let inv_n = R::ONE / R::from_count(u16::from(n));
        for ((d, &a), &s) in d.iter_mut().zip(all).zip(s) {
            *d = a * inv_total - s * inv_n;
        }
    }
    delta
}

/// The normalised influences `ρ_g = w[g]·Δ_g / (σ_g·√s)` of `delta[g] = Δ_g = P − A_g`, with
/// `inv_sqrt_scale = 1/√s` for the extrapolation scale `s` ([`Influence`]'s `reach`).
pub(crate) fn normalised(
    sig: &Signatures,
    delta: &[[f32; N_DOF]; N_SENSORS],
    inv_sqrt_scale: f32,
) -> [f32; N_SENSORS] {
    let mut rho = [0.0f32; N_SENSORS];
    for (((r, w), d), i) in rho.iter_mut().zip(&sig.w).zip(delta).zip(&sig.inv_sigma) {
        let mut acc = 0.0;
        for (w, d) in w.iter().zip(d) {
            acc += w * d;
        }
        *r = acc * i * inv_sqrt_scale;
    }
    rho
}

/// The level test on normalised influences `rho`.
pub(crate) fn test(sig: &Signatures, rho: &[f32; N_SENSORS]) -> Test {
    let (best, e_best, e_second, explained, total) = sig.explain(rho);
    let unexplained = total - e_best;
    let unexplained = if unexplained > 0.0 { unexplained } else { 0.0 };
    let inv = 1.0 / (sig.threshold + RESIDUAL_WEIGHT * unexplained);
    Test {
        best,
        score: e_best * inv,
        gap: (e_best - e_second) * inv,
        explained: explained.map(|e| e * inv),
        raw: e_best * sig.inv_threshold,
    }
}

fn alpha(period_s: f32, tau_s: f32) -> f32 {
    let a = period_s / tau_s;
    if a > 0.0 && a < 1.0 {
        a
    } else {
        1.0
    }
}

/// The influence test over time.
///
/// - **Level**: the influences are smoothed over [`TAU_LEVEL_S`] and tested against `K²`.
/// - **Step**: a fault that appears from one sample to the next (a slack tendon, a slipped
///   encoder, a loose connector) moves the smoothed influences away from their recent baseline
///   (smoothed over [`TAU_BASE_S`]) far faster than the neck's motion does, even when its level
///   stays within the models' disagreement. The departure is explained by each single-fault
///   hypothesis as the level is, against the recent mean of what it explains on clean samples
///   (a constant-false-alarm-rate test that follows the noise and the speed of motion).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Tracker {
    signatures: Signatures,
    level: Option<[f32; N_SENSORS]>,
    base: [f32; N_SENSORS],
    energy: f32,
    a_level: f32,
    a_base: f32,
    a_energy: f32,
    steps: bool,
}

/// What the tracker saw at one step.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Observation {
    /// The level test on the smoothed influences.
    pub(crate) level: Test,
    /// Score of the step test (≥ 1: a step).
    pub(crate) step: f32,
    /// The sensor a step isolates.
    pub(crate) step_sensor: Option<u8>,
}

impl Tracker {
    /// A tracker of the test with `signatures`, for samples `period_s` apart.
    pub(crate) fn new(signatures: Signatures, period_s: f32) -> Self {
        Tracker {
            signatures,
            level: None,
            base: [0.0; N_SENSORS],
            energy: STEP_FLOOR,
            a_level: alpha(period_s, TAU_LEVEL_S),
            a_base: alpha(period_s, TAU_BASE_S),
            a_energy: alpha(period_s, TAU_ENERGY_S),
            steps: period_s <= STEP_MAX_PERIOD_S,
        }
    }

    /// Starts afresh with the signatures of a table stored in `rows` (layout of
    /// [`TABLE_ROWS`]; same sample period).
    pub(crate) fn restart(&mut self, rows: &[[f32; N_DOF]; TABLE_ROWS], threshold: f32) {
        let (w, sigma, signature) = Table::parts(rows);
        self.signatures.fill(w, sigma, signature, threshold);
        self.level = None;
        self.base = [0.0; N_SENSORS];
        self.energy = STEP_FLOOR;
    }

    /// The table's signatures.
    pub(crate) fn signatures(&self) -> &Signatures {
        &self.signatures
    }

    /// The smoothed influences the level test last ran on (`None` after a fresh start).
    pub(crate) fn level(&self) -> Option<&[f32; N_SENSORS]> {
        self.level.as_ref()
    }

    /// The influences were not computed at this sample (sensors excluded): start afresh.
    pub(crate) fn forget(&mut self) {
        self.level = None;
    }

    /// Takes this sample's normalised influences.
    pub(crate) fn observe(&mut self, rho: &[f32; N_SENSORS]) -> Observation {
        let level = match self.level {
            Some(mut l) => {
                for (l, r) in l.iter_mut().zip(rho) {
                    *l += self.a_level * (r - *l);
                }
                l
            }
            None => {
                self.base = *rho;
                *rho
            }
        };
        self.level = Some(level);
        let mut d = [0.0f32; N_SENSORS];
        for ((d, l), b) in d.iter_mut().zip(&level).zip(&self.base) {
            *d = l - b;
        }
        let (best, e_best, e_second, _, _) = self.signatures.explain(&d);
        let scale = STEP_K2
            * if self.energy > STEP_FLOOR {
                self.energy
            } else {
                STEP_FLOOR
            };
        let step = if self.steps { e_best / scale } else { 0.0 };
        let step_sensor = if step >= 1.0 {
            (e_best - e_second >= ISOLATION_GAP * scale).then_some(best)
        } else {
            // Only clean samples teach the baseline and the mean.
            for (b, l) in self.base.iter_mut().zip(&level) {
                *b += self.a_base * (l - *b);
            }
            if e_best.is_finite() {
                self.energy += self.a_energy * (e_best - self.energy);
            }
            None
        };
        Observation {
            level: test(&self.signatures, &level),
            step,
            step_sensor,
        }
    }
}

#[cfg(test)]
mod tests;
