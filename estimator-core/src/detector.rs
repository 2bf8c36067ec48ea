//! Staged fault detection and isolation (paper §4.3), starting from the sensors already known
//! to be faulty.
//!
//! Given the set `F` of sensors excluded before the search (latched, invalid, stale or
//! saturated):
//! - `F = ∅`: at stage 2, the 8 sub-ensembles `H = {i}` give the influence test
//!   ([`crate::influence`]), with its spread grown by how far the models extrapolate, which
//!   decides first: it isolates a sensor when its fault explains the models' disagreement and
//!   the sub-ensembles' variances agree (among look-alike sensors, the one whose sub-ensemble
//!   stands out by [`SEPARATION`]); a large disagreement it cannot pin on one sensor makes the
//!   estimate unreliable unless the paper's rule singles out one sensor. Otherwise the
//!   paper's test of the 8 sub-ensembles: all consistent, or none standing out (or the one
//!   standing out contradicted by the influence test): nominal, the pose the
//!   hypothesis-weighted mean of the 8 ([`crate::influence`]'s weights).
//! - `F = {e}`: the same influence test on the 7 stage-3 sub-ensembles `{e, g}` (the 21
//!   models that do not read `e`, with the blob's table for `e`) decides first whether a
//!   second sensor `g` is faulty; then the one sub-ensemble `H = F`: consistent, degraded
//!   with no new fault (its pose, or where the influence test detects a fault it cannot pin,
//!   the weighted mean of the 7).
//! - `|F| ≥ 2`: at stage `|F| + 1`, test the one sub-ensemble `H = F`. Consistent: degraded,
//!   no new fault.
//! - Otherwise, stage by stage up to 5, test every `H ⊇ F` of `m − 1` sensors; the one with
//!   the lowest score, if consistent and clearly better than the next, isolates the new
//!   faults `H \ F`. None passes at stage 5: unreliable,
//!   and the pose comes from the least inconsistent sub-ensemble seen.
//! - `|F| ≥ 5`: fewer than 4 sensors left, nothing can be checked: unreliable, pose from the
//!   least inconsistent stage-5 sub-ensemble inside `F`.
//!
//! With `|F| ≤ 1`, how far the context's sub-ensembles' poses extrapolate beyond the
//! calibration poses scales the variance thresholds of the context's stage `|F| + 2`.
//! Every loop runs over a fixed table: the worst case evaluates all 210 models once (the
//! estimator's re-admission check adds at most one stage-2 pass, on steps that isolate nothing).

use crate::blob::ModelSet;
use crate::ensemble::{stats, Ensemble, SubEnsemble};
use crate::features::N_DOF;
use crate::influence::{self, Signatures, Test, Tracker, ISOLATION_GAP};
use crate::masks::{Stage, N_SENSORS};

mod context;
use context::{extrapolation, influences, variance_penalty, weighted_mean, whole};

#[cfg(test)]
mod tests;

/// A hypothesis isolates its sensors only if the next best one at its stage scores at least
/// this many times higher: a fault makes every sub-ensemble that reads the faulty sensor
/// inconsistent by orders of magnitude, whereas extrapolation beyond the calibrated
/// workspace raises all of them alike.
pub const SEPARATION: f32 = 10.0;

/// An influence-test isolation of sensor `f` stands only if every other stage-2 sub-ensemble
/// scores at least this many times the variance score of `{f}`'s: where the models merely
/// extrapolate, the sub-ensembles' variances do not single one out.
pub const CONFIRMATION: f32 = 2.0;

/// Influence-test score from which a detection that cannot be pinned on one sensor makes the
/// estimate unreliable (twice the detection level in amplitude). Between 1 and this, the
/// estimate stays nominal, its pose weighted away from the suspected sensors
/// ([`influence::weights`]): where the models extrapolate, their disagreement reaches the
/// detection level on clean data now and then, and a controller should not lose its pose
/// for that. The same for the step test's score, where no sensor is isolated on that sample:
/// a step that large is a fault (the baseline learns only from clean samples, so it stands
/// while the fault does), and where one sensor does not explain it, several biased at once
/// may read like a motion of the neck (docs/detection.md, sixth round).
pub const UNRELIABLE_SCORE: f32 = 4.0;
/// The same for the disagreement's size alone ([`influence`]'s raw score): a fault too large
/// for the linearised signatures leaves much unexplained, which must not hide it.
pub const UNRELIABLE_RAW: f32 = 16.0;

/// How much the paper's variances shift the nominal weights: a sub-ensemble whose test ratio
/// is 1 above the lowest weighs `e^-VARIANCE_WEIGHT` as much.
pub const VARIANCE_WEIGHT: f32 = 2.0;

/// Hypotheses (sets of sensors) of each size 1..=4, increasing.
const HYP_1: [u8; 8] = build_hypotheses(1);
const HYP_2: [u8; 28] = build_hypotheses(2);
const HYP_3: [u8; 56] = build_hypotheses(3);
const HYP_4: [u8; 70] = build_hypotheses(4);

// Evaluated at compile time: an out-of-range index is a build error, not a panic.
#[allow(clippy::indexing_slicing)]
const fn build_hypotheses<const N: usize>(k: u32) -> [u8; N] {
    let mut out = [0u8; N];
    let mut n = 0;
    let mut v: u32 = 1;
    while v < 256 {
        if v.count_ones() == k {
            out[n] = v as u8;
            n += 1;
        }
        v += 1;
    }
    assert!(n == N, "C(8, k) hypotheses");
    out
}

/// The hypotheses tested at `stage`: every set of `stage - 1` sensors.
fn hypotheses(stage: Stage) -> &'static [u8] {
    match stage {
        Stage::S2 => &HYP_1,
        Stage::S3 => &HYP_2,
        Stage::S4 => &HYP_3,
        Stage::S5 => &HYP_4,
    }
}

/// Sums `(Σd, Σd², n)` of the sub-ensembles `F ∪ {g}` per sensor `g` ([`Ensemble::sums`]):
/// the 8 of stage 2 with nothing excluded, or with `F = {e}` the 7 of stage 3 (`n = 0` at `e`).
type Stage2 = [([f32; N_DOF], [f32; N_DOF], u8); N_SENSORS];

/// Outcome of the search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Verdict {
    /// No sensor can be blamed: every stage-2 sub-ensemble is consistent, or the
    /// inconsistency points at no common sensor.
    Nominal,
    /// The sub-ensemble avoiding the excluded sensors is consistent.
    Isolated,
    /// No consistent sub-ensemble: the pose is the least inconsistent one's.
    Unreliable,
}

/// What the search decided.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Decision {
    pub(crate) verdict: Verdict,
    /// Sub-ensemble the pose comes from (for nominal: the 28 stage-2 models, `h = 0`).
    pub(crate) chosen: SubEnsemble,
    /// Sensors judged faulty: the excluded ones and the newly isolated ones.
    pub(crate) faulty: u8,
    /// Score of `F ∪ {i}` per sensor `i` where that stage was searched (0 elsewhere).
    pub(crate) hyp_score: [f32; N_SENSORS],
    /// Score of the influence test where it ran (nothing excluded; 0 elsewhere).
    pub(crate) influence: f32,
    /// Score of its step test where it ran.
    pub(crate) step: f32,
    /// Where the search stands for the next step.
    pub(crate) progress: Progress,
}

/// Where the staged search stands between two steps ([`MAX_DEEPER_STAGES`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Progress {
    /// The stage the search continues at on the next step (0: it ended).
    pub(crate) next: u8,
    /// The last search that ended beyond the first stage blamed no one (nothing excluded,
    /// consistent sub-ensembles at a deeper stage, none standing out: nominal, as where the
    /// whole ensemble extrapolates beyond the calibrated workspace).
    pub(crate) blameless: bool,
    /// With two or more sensors excluded (no influence test, the paper's variances alone), the
    /// hypothesis the last step's search would have blamed (0: none; `next` is then its
    /// stage): a blame stands only when two consecutive samples make it ([`search`]).
    pub(crate) pending: u8,
}

impl Progress {
    /// Nothing to carry on.
    pub(crate) const DONE: Progress = Progress {
        next: 0,
        blameless: false,
        pending: 0,
    };
}

/// Stages a step searches beyond the first one of its excluded set (that stage, the
/// influence test's context with nothing or one sensor excluded, is searched on every step).
/// A search that finds nothing consistent there continues on the next step at the stage after
/// the last one searched, the estimate `unreliable` meanwhile (nominal where the last search
/// that went as deep blamed no one, nothing excluded): no step evaluates more than
/// its first stage's models and one deeper stage's (with nothing excluded 28 + 70 at most,
/// against 210 for the whole search), and a fault of `k` sensors found at stage `k + 1` of a
/// fresh search is isolated `k − 2` samples later than a search in one step would (up to
/// 2 samples, 4 faults at once). Only the verdict "nothing consistent at stage m" is carried
/// from one step to the next (faults persist; the neck moves): every stage is tested on one
/// sample's readings, and the first stage again on every sample, so that what it decides
/// (a fault gone, or one it can isolate) ends the search at once.
pub const MAX_DEEPER_STAGES: u8 = 1;

/// The most models one step evaluates ([`crate::Estimate::evaluations`]): the 28 of stage 2
/// and the 70 of stage 4, the largest stage. (With one sensor excluded: its 7 stage-2 models,
/// the 21 of stage 3 and the 35 of stage 4 that do not read it, and the 28 of stage 2 again
/// when a re-admission needs the influence test: 91.)
pub const MAX_STEP_EVALUATIONS: u16 = 28 + 70;

fn better(best: Option<SubEnsemble>, e: SubEnsemble) -> Option<SubEnsemble> {
    match best {
        Some(b) if b.score <= e.score => Some(b),
        _ => Some(e),
    }
}

fn add6(acc: &mut [f32; N_DOF], v: &[f32; N_DOF]) {
    for (a, v) in acc.iter_mut().zip(v) {
        *a += v;
    }
}

/// The influence test's state over time: one tracker with nothing excluded, and one for the
/// sensor currently excluded alone (set up from that sensor's table when it changes).
#[derive(Clone, Copy, Debug)]
pub(crate) struct Trackers {
    all: Tracker,
    one: Tracker,
    /// The sensor `one` is set up for ([`NO_SENSOR`]: none yet).
    one_sensor: u8,
}

/// No sensor.
const NO_SENSOR: u8 = u8::MAX;

impl Trackers {
    /// The trackers of `set`'s influence test, for samples `period_s` apart.
    pub(crate) fn new(set: &ModelSet<'_>, period_s: f32) -> Self {
        let all = Tracker::new(set.header().influence.signatures(), period_s);
        Trackers {
            all,
            one: all,
            one_sensor: NO_SENSOR,
        }
    }

    /// The signatures of the test with nothing excluded (the re-admission check).
    pub(crate) fn signatures(&self) -> &Signatures {
        self.all.signatures()
    }

    /// The tracker of the test with `forced` excluded: nothing or one sensor (`None` for
    /// more, and for a sensor without a table, which a validated blob never lacks). The other
    /// forgets its smoothed influences: they were not computed at this sample.
    fn context(&mut self, set: &ModelSet<'_>, forced: u8) -> Option<&mut Tracker> {
        if forced != 0 {
            self.all.forget();
        }
        if forced.count_ones() != 1 {
            self.one.forget();
            return (forced == 0).then_some(&mut self.all);
        }
        let e = forced.trailing_zeros() as u8;
        if self.one_sensor != e {
            let rows = set.exclusion(usize::from(e))?;
            let threshold = set.header().influence.threshold;
            self.one.restart(rows, threshold);
            self.one_sensor = e;
        }
        Some(&mut self.one)
    }
}

/// Runs the staged search with `forced` sensors excluded from the start.
///
/// At each stage the hypothesis with the lowest score isolates its sensors when it is
/// consistent and stands out from the next best by [`SEPARATION`]; at stage 2 with nothing
/// excluded it must moreover be the only consistent one. Consistent hypotheses that do not
/// stand out blame nobody: with nothing excluded the estimate stays nominal (the whole
/// stage-2 ensemble), which is what keeps clean streams free of false alarms where the models
/// extrapolate beyond the calibrated workspace.
///
/// With nothing or one sensor excluded, the influence test runs first on the sub-ensembles
/// `F ∪ {g}` of stage `|F| + 2` (the *context*: the 8 of stage 2, or the 7 of stage 3 that
/// do not read the excluded sensor, from its own table), with how far those sub-ensembles'
/// poses extrapolate scaling the tests of stage `|F| + 2`. `rails` are the sensors of `forced`
/// excluded only for being at their rails (no fault established on them).
pub(crate) fn search(
    ens: &mut Ensemble<'_, '_>,
    forced: u8,
    rails: u8,
    resume: Progress,
    trackers: &mut Trackers,
) -> Decision {
    let f = forced.count_ones() as u8;
    let saturated_only = forced == rails;
    let mut hyp_score = [0.0; N_SENSORS];
    let mut least: Option<SubEnsemble> = None;
    if f >= Stage::S5.get() {
        // Five or more excluded: fewer than 4 sensors left, nothing can be checked; the pose
        // from the least inconsistent stage-5 sub-ensemble inside `forced`.
        for &h in hypotheses(Stage::S5) {
            if h & forced == h {
                least = better(least, ens.evaluate(h));
            }
        }
        return unreliable(least, forced, hyp_score);
    }
    let set = ens.set;
    let mut tracker = trackers.context(set, forced);
    // The sub-ensemble `H = F` (its sums first: they are a stage below the context's, and the
    // ensemble caches one stage at a time).
    let held_sums = if f > 0 { Some(ens.sums(forced)) } else { None };
    // The context's sums, and how far its sub-ensembles' poses extrapolate.
    let mut context: Stage2 = [([0.0f32; N_DOF], [0.0f32; N_DOF], 0u8); N_SENSORS];
    let extrapolation = if tracker.is_some() {
        for (g, slot) in context.iter_mut().enumerate() {
            if forced & (1 << g) == 0 {
                *slot = ens.sums(forced | 1 << g);
            }
        }
        extrapolation(ens, &context)
    } else {
        1.0
    };
    // `H = F` consistent: degraded, no new fault, unless the influence test finds one below.
    let mut held = None;
    if let (Some((s, ss, n)), Some(stage)) = (held_sums, Stage::new(f + 1)) {
        let e = stats(forced, stage, &s, &ss, n, &stage.of(&ens.inv_threshold));
        least = Some(e);
        if e.score <= 1.0 {
            if tracker.is_none() {
                return Decision {
                    verdict: Verdict::Isolated,
                    chosen: e,
                    faulty: forced,
                    hyp_score,
                    influence: 0.0,
                    step: 0.0,
                    progress: Progress::DONE,
                };
            }
            held = Some(e);
        }
    }
    // Sums over the context's sub-ensembles: each of its models is in two of them.
    let (mut all_s, mut all_ss, mut all_ratio) =
        ([0.0f32; N_DOF], [0.0f32; N_DOF], [0.0f32; N_DOF]);
    let mut influence_score = 0.0;
    let mut influence_best: Option<[f32; N_SENSORS]> = None;
    let mut distrust = false;
    let mut alarm = false;
    // The weights of the context's sub-ensembles for a pose that leans away from suspects
    // (point 8 of docs/detection.md), where the influence test ran; the pose itself is made
    // only where it is used.
    let mut nominal_weights = None;
    let mut step_score = 0.0;
    // Stages f + 2 ..= 5 (f ≤ 4 here; with f = 4 no stage is left beyond `forced`'s own):
    // the first, then from `resume` on (the ones between found nothing consistent on the
    // steps before), at most `MAX_DEEPER_STAGES` of them on this step.
    let mut deeper = 0u8;
    for &stage in Stage::ALL.iter().skip(usize::from(f)) {
        let m = stage.get();
        let first = m == f + 2;
        if !first && m < resume.next {
            continue;
        }
        if !first {
            if deeper >= MAX_DEEPER_STAGES {
                // Carried on at this stage next step; meanwhile no one is blamed. Where the
                // last search that went this deep blamed no one either, nothing excluded, the
                // estimate stays nominal for this sample (the weighted stage-2 pose): a
                // persistent condition does not alternate between that verdict and
                // `unreliable`, and the first stage is still searched on every sample.
                let progress = Progress {
                    next: m,
                    blameless: resume.blameless,
                    pending: 0,
                };
                if let Some(w) = nominal_weights.filter(|_| f == 0 && resume.blameless) {
                    let mut chosen = whole(Stage::S2, &all_s, &all_ss, all_ratio, &context);
                    chosen.mean = weighted_mean(&context, &w);
                    return Decision {
                        verdict: if distrust {
                            Verdict::Unreliable
                        } else {
                            Verdict::Nominal
                        },
                        chosen,
                        faulty: forced,
                        hyp_score,
                        influence: influence_score,
                        step: step_score,
                        progress,
                    };
                }
                let mut d = unreliable(least, forced, hyp_score);
                d.faulty = forced;
                d.influence = influence_score;
                d.step = step_score;
                d.progress = progress;
                return d;
            }
            deeper += 1;
        }
        let in_context = first && tracker.is_some();
        let mut best: Option<SubEnsemble> = None;
        let mut second = f32::INFINITY;
        let mut passing = 0u8;
        let mut inv = stage.of(&ens.inv_threshold);
        if in_context {
            inv = inv.map(|i| i / extrapolation);
        }
        for &h in hypotheses(stage) {
            if h & forced != forced {
                continue;
            }
            let (s, ss, n) = match context.get((h & !forced).trailing_zeros() as usize) {
                Some(sums) if in_context => *sums,
                _ => ens.sums(h),
            };
            let e = stats(h, stage, &s, &ss, n, &inv);
            if m == f + 2 {
                if let Some(slot) = hyp_score.get_mut((h & !forced).trailing_zeros() as usize) {
                    *slot = e.score;
                }
            }
            if in_context {
                add6(&mut all_s, &s);
                add6(&mut all_ss, &ss);
                for (r, x) in all_ratio.iter_mut().zip(&e.ratio) {
                    if *x > *r {
                        *r = *x;
                    }
                }
            }
            passing += u8::from(e.score <= 1.0);
            match best {
                Some(b) if b.score <= e.score => {
                    if e.score < second {
                        second = e.score;
                    }
                }
                _ => {
                    second = best.map_or(f32::INFINITY, |b| b.score);
                    best = Some(e);
                }
            }
            least = better(least, e);
        }
        if let (true, Some(tracker)) = (in_context, tracker.as_deref_mut()) {
            // The influence test decides first: it sees faults the variances miss.
            let sig = tracker.signatures();
            let rho = influence::normalised(
                sig,
                &influences(&context, &all_s),
                1.0 / libm::sqrtf(extrapolation),
            );
            // The disagreement's size on this sample alone, before smoothing: a large fault is
            // not trusted for the few samples the smoothed level takes to reach it.
            distrust = influence::test(sig, &rho).raw >= UNRELIABLE_RAW;
            let obs = tracker.observe(&rho);
            // A large step that isolates no sensor below (several faults at once, or one the
            // variances do not confirm): not trusted while it stands.
            distrust |= obs.step >= UNRELIABLE_SCORE;
            let t = obs.level;
            influence_score = t.score;
            influence_best = Some(t.explained);
            step_score = obs.step;
            let weights = influence::weights(&t, &variance_penalty(&hyp_score, forced));
            nominal_weights = Some(weights);
            let isolated = if t.score < 1.0 {
                obs.step_sensor.map(|g| (g, CONFIRMATION))
            } else if t.gap >= ISOLATION_GAP {
                Some((t.best, CONFIRMATION))
            } else {
                look_alike(&t, &hyp_score).map(|g| (g, SEPARATION))
            };
            if let Some((g, margin)) = isolated {
                let e = ens.evaluate(forced | 1 << g);
                // The paper's statistic must agree: the sub-ensemble that does not read the
                // sensor is consistent, and the most consistent of the context by a margin.
                let lowest = hyp_score.iter().enumerate().all(|(i, &s)| {
                    i == usize::from(g) || forced & (1 << i) != 0 || margin * e.score <= s
                });
                if e.score <= 1.0 && lowest && forced & (1 << g) == 0 {
                    tracker.forget();
                    return Decision {
                        verdict: Verdict::Isolated,
                        chosen: e,
                        faulty: forced | 1 << g,
                        hyp_score,
                        influence: t.score,
                        step: step_score,
                        progress: Progress::DONE,
                    };
                }
            }
            // A fault is there but the influence test cannot pin it on one sensor (a large
            // fault leaves much its linearised signatures do not explain): the paper's
            // variances may still single it out; if they do not, fail closed.
            alarm = t.score >= UNRELIABLE_SCORE || t.raw >= UNRELIABLE_RAW;
            if let Some(mut e) = held {
                if !alarm {
                    // One sensor excluded, the rest consistent: degraded, unless this sample's
                    // disagreement alone is too large to trust. Where the influence test
                    // detects a fault it cannot pin, the pose comes from the context's
                    // sub-ensembles, weighted away from the suspects, as with nothing
                    // excluded (`H = F`'s models read them all). So too while only a sensor at
                    // its rail is excluded: no fault is established, and a fault below the
                    // detection level moves `H = F`'s pose by its full share, the weighted
                    // pose by less (fifth round).
                    if t.score >= 1.0 || saturated_only {
                        e = whole(stage, &all_s, &all_ss, all_ratio, &context);
                        e.mean = weighted_mean(&context, &weights);
                    }
                    return Decision {
                        verdict: if distrust {
                            Verdict::Unreliable
                        } else {
                            Verdict::Isolated
                        },
                        chosen: e,
                        faulty: forced,
                        hyp_score,
                        influence: influence_score,
                        step: step_score,
                        progress: Progress::DONE,
                    };
                }
            }
        }
        let Some(best) = best else { continue };
        if alarm && (best.score > 1.0 || passing != 1 || second < SEPARATION * best.score) {
            let chosen = if f == 0 {
                whole(stage, &all_s, &all_ss, all_ratio, &context)
            } else {
                least.unwrap_or(best)
            };
            return Decision {
                verdict: Verdict::Unreliable,
                chosen,
                faulty: forced,
                hyp_score,
                influence: influence_score,
                step: step_score,
                progress: Progress::DONE,
            };
        }
        // Only sensors at their rails excluded, and the influence test, which reads every other
        // sensor, detects nothing: the variances' disagreement is the models' where the
        // calibration rarely went (a rail is such a place), not a fault. No blame, no deeper
        // search: the pose from the context's 21 models, weighted as with nothing excluded.
        let quiet = in_context && f > 0 && saturated_only && !alarm && influence_score < 1.0;
        let blind = quiet && best.score > 1.0;
        if best.score > 1.0 && !blind {
            continue; // nothing consistent at this stage: more faults than m - 1
        }
        // In the influence test's context (nothing or one sensor excluded) the decision is the
        // one taken on every clean sample: a sensor is blamed only if its sub-ensemble is the
        // single consistent one (where the models extrapolate, several pass and one may score
        // far below the rest by chance). Later stages are only reached once an inconsistency
        // was established. A sensor at its rail establishes no inconsistency either, alone or
        // beside established faults: the models read it near where they were never fitted, so
        // while one is excluded (`rails`, the excluded sensors that are only at their rails)
        // blame needs the same uniqueness.
        let inconsistent = passing == 1 || (rails == 0 && !in_context);
        // Where the influence test ran, it must not contradict it: the sensor's fault
        // explains at least half of what the best hypothesis explains.
        let agreed = alarm
            || influence_best.is_none_or(|ex| {
                let top = ex.iter().fold(0.0f32, |a, &b| if b > a { b } else { a });
                ex.get((best.h & !forced).trailing_zeros() as usize)
                    .is_some_and(|&e| e >= 0.5 * top)
            });
        if inconsistent && agreed && !quiet && second >= SEPARATION * best.score {
            // One hypothesis explains the inconsistency far better than any other. With two or
            // more sensors excluded the variances decide alone, and on one sample the noise can
            // carry a tight threshold (20 calibration poses) over 1: the blame must be the
            // same on two consecutive samples; on the first, the estimate is not trusted.
            if f >= 2 && resume.pending != best.h {
                let mut d = unreliable(Some(best), forced, hyp_score);
                d.faulty = forced;
                // The search is not over: it goes on at this stage on the next sample (the
                // estimate's `search_stage` says so, and `Estimator::settle` steps on).
                d.progress = Progress {
                    next: m,
                    blameless: false,
                    pending: best.h,
                };
                return d;
            }
            return Decision {
                verdict: Verdict::Isolated,
                chosen: best,
                faulty: best.h,
                hyp_score,
                influence: influence_score,
                step: step_score,
                progress: Progress::DONE,
            };
        }
        // Consistent sub-ensembles, none standing out: no sensor to blame (e.g. the whole
        // ensemble extrapolating beyond the calibrated workspace). With nothing excluded, the
        // pose comes from all 28 stage-2 models, weighted away from the sensors the influence
        // test suspects; their test ratio tells how much they disagree. With one excluded,
        // from the 21 of the context so weighted where that test detects a fault or where
        // only rails are excluded and nothing is consistent (above), else (as with more
        // excluded) from the least inconsistent sub-ensemble.
        if let Some(w) = nominal_weights.filter(|_| f == 0 || influence_score >= 1.0 || blind) {
            let mut chosen = whole(stage, &all_s, &all_ss, all_ratio, &context);
            chosen.mean = weighted_mean(&context, &w);
            return Decision {
                // Nothing isolated, but this sample's disagreement is too large to trust.
                verdict: if distrust {
                    Verdict::Unreliable
                } else if f == 0 {
                    Verdict::Nominal
                } else {
                    Verdict::Isolated
                },
                chosen,
                faulty: forced,
                hyp_score,
                influence: influence_score,
                step: step_score,
                progress: Progress {
                    next: 0,
                    blameless: f == 0 && !first,
                    pending: 0,
                },
            };
        }
        return Decision {
            verdict: if distrust {
                Verdict::Unreliable
            } else {
                Verdict::Isolated
            },
            chosen: best,
            faulty: forced,
            hyp_score,
            influence: influence_score,
            step: step_score,
            progress: Progress::DONE,
        };
    }
    unreliable(least, forced, hyp_score)
}

/// Where the influence test detects a fault but sensors with look-alike signatures explain it
/// about as well (within [`ISOLATION_GAP`] of the best), the one of them whose stage-2
/// sub-ensemble scores lowest: the variances tell look-alikes apart, since only the faulty
/// sensor's sub-ensemble reads none of its readings. Its isolation then needs the paper's
/// [`SEPARATION`] from every other sub-ensemble, not just [`CONFIRMATION`].
fn look_alike(t: &Test, hyp_score: &[f32; N_SENSORS]) -> Option<u8> {
    let top = t.explained.get(usize::from(t.best)).copied()?;
    let mut pick: Option<(u8, f32)> = None;
    for (g, (&e, &s)) in t.explained.iter().zip(hyp_score).enumerate() {
        if e >= top - ISOLATION_GAP && pick.is_none_or(|(_, b)| s < b) {
            pick = Some((g as u8, s));
        }
    }
    pick.map(|(g, _)| g)
}

/// The search found nothing consistent: the pose from the least inconsistent sub-ensemble
/// seen (none seen, which the fixed tables never allow: [`SubEnsemble::inconsistent`]).
pub(crate) fn unreliable(
    least: Option<SubEnsemble>,
    forced: u8,
    hyp_score: [f32; N_SENSORS],
) -> Decision {
    let chosen = least.unwrap_or(SubEnsemble::inconsistent(forced, Stage::S5));
    Decision {
        verdict: Verdict::Unreliable,
        chosen,
        faulty: forced | chosen.h,
        hyp_score,
        influence: 0.0,
        step: 0.0,
        progress: Progress::DONE,
    }
}

/// The influence test with nothing excluded, on its own (the re-admission check): evaluates
/// the 28 stage-2 models (cached within a step).
pub(crate) fn influence_alone(ens: &mut Ensemble<'_, '_>, sig: &Signatures) -> Test {
    let mut sub: Stage2 = [([0.0f32; N_DOF], [0.0f32; N_DOF], 0u8); N_SENSORS];
    let mut all = [0.0f32; N_DOF];
    for (g, slot) in sub.iter_mut().enumerate() {
        *slot = ens.sums(1 << g);
        add6(&mut all, &slot.0);
    }
    let k = 1.0 / libm::sqrtf(extrapolation(ens, &sub));
    let rho = influence::normalised(sig, &influences(&sub, &all), k);
    influence::test(sig, &rho)
}
