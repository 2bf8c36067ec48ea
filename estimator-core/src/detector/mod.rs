//! Staged fault detection and isolation (paper §4.3), starting from the sensors already known
//! to be faulty, with the influence test in front of it (our extension, docs/detection.md).
//!
//! Given the set `F` of sensors excluded before the search (latched, invalid, stale or
//! saturated), one step runs these steps, each a function named after it:
//! 1. **Screen** ([`screen_out`]): `|F| ≥ 5` leaves fewer than 4 sensors, nothing can be
//!    checked: unreliable, the pose from the least inconsistent stage-5 sub-ensemble inside
//!    `F`.
//! 2. **Context** ([`Context::gather`], our extension): with `|F| ≤ 1`, the sums of the
//!    sub-ensembles `F ∪ {g}` of stage `|F| + 2` (the 8 of stage 2, or the 7 of stage 3 that
//!    do not read the excluded sensor) and how far their poses extrapolate, which scales the
//!    influence test and the variance thresholds of that stage.
//! 3. **Held sub-ensemble** ([`held`], paper): with `F ≠ ∅`, `H = F` at stage `|F| + 1`.
//!    Consistent without an influence test (`|F| ≥ 2`): degraded, no new fault.
//! 4. **Stages** (paper, [`Search::scan`]): stage by stage from `|F| + 2` up to 5, every
//!    hypothesis `H ⊇ F` of `m − 1` sensors; at most [`MAX_DEEPER_STAGES`] beyond the first
//!    per step, the search carried on to the next step ([`Search::carry_on`]).
//! 5. **Influence verdict** (our extension, [`Search::influence_stage`]), in the first stage
//!    with `|F| ≤ 1`: it decides first, isolating a sensor whose fault explains the models'
//!    disagreement where the paper's statistic confirms it, and settling `H = F`.
//! 6. **The stage's verdict** (paper, [`Search::stage_verdict`]): the lowest-scoring
//!    hypothesis, consistent and [`SEPARATION`] below the next, isolates its new sensors
//!    `H \ F` (with the variances alone, on two consecutive samples: [`Search::blame`]).
//!    Nothing consistent: the next stage, and after stage 5 unreliable
//!    ([`Decision::nothing_consistent`]); a fault on more sensors than the stage leaves out
//!    is found deeper, also where the influence test raised an alarm. Consistent
//!    hypotheses: a detection none of them explains alone fails closed
//!    ([`Search::fail_closed`]), else none standing out blame nobody ([`Search::no_blame`]:
//!    the weighted nominal pose, or the least inconsistent one).
//!
//! Every loop runs over a fixed table: the worst case evaluates all 210 models once (the
//! estimator's re-admission check adds at most one stage-2 pass, on steps that isolate
//! nothing), and a step at most [`MAX_STEP_EVALUATIONS`].

use crate::ensemble::{stats, Ensemble, SubEnsemble};
use crate::features::N_DOF;
use crate::influence::{self, Signatures, Test};
use crate::masks::{Stage, N_SENSORS};
use crate::sensors::SensorSet;

pub(crate) mod constants;
mod context;
mod decision;
mod hypotheses;
mod influence_stage;
mod parity_stage;
mod staged;
mod trackers;

pub use constants::{MAX_DEEPER_STAGES, MAX_STEP_EVALUATIONS};
#[cfg(test)]
use constants::{UNRELIABLE_SCORE, VARIANCE_WEIGHT};
use context::{extrapolation, influences, Context, Stage2, NO_SUMS};
#[cfg(test)]
use context::{variance_penalty, weighted_mean};
use decision::Evidence;
pub(crate) use decision::{Decision, Progress, Verdict};
use hypotheses::hypotheses;
use influence_stage::Findings;
pub(crate) use parity_stage::{explained, verify};
pub(crate) use trackers::Trackers;

#[cfg(test)]
mod tests;

/// The state of one search, shared by its steps.
pub(super) struct Search {
    /// `F`, the sensors excluded before the search.
    forced: SensorSet,
    /// The sensors of `F` excluded only for being at their rails (no fault established).
    rails: SensorSet,
    /// `|F|`.
    f: u8,
    /// The scores the decision reports.
    evidence: Evidence,
    /// The least inconsistent sub-ensemble seen: the pose where nothing is consistent.
    least: Option<SubEnsemble>,
    /// What the influence test found (nothing where it did not run).
    findings: Findings,
}

/// Where a stage stands in the search.
#[derive(Clone, Copy, Debug)]
struct Place {
    stage: Stage,
    /// The search's first stage, `|F| + 2`: searched on every step, and the one whose
    /// hypotheses' scores the estimate reports.
    first: bool,
    /// The first stage where the influence test runs (`|F| ≤ 1`): its context.
    in_context: bool,
}

/// Runs the staged search with `forced` sensors excluded from the start (the steps of the
/// module's description, in order).
///
/// At each stage the hypothesis with the lowest score isolates its sensors when it is
/// consistent and stands out from the next best by [`SEPARATION`]; in the context it must
/// moreover be the only consistent one. Consistent hypotheses that do not stand out blame
/// nobody: with nothing excluded the estimate stays nominal (the whole stage-2 ensemble),
/// which is what keeps clean streams free of false alarms where the models extrapolate
/// beyond the calibrated workspace. `rails` are the sensors of `forced` excluded only for
/// being at their rails; `resume` is where the last step's search with the same `forced`
/// stopped.
pub(crate) fn search(
    ens: &mut Ensemble<'_, '_>,
    forced: SensorSet,
    rails: SensorSet,
    resume: Progress,
    trackers: &mut Trackers,
) -> Decision {
    let f = forced.len();
    if f >= Stage::S5.get() {
        return screen_out(ens, forced);
    }
    let mut tracker = trackers.context(ens.set, forced);
    let mut run = Search {
        forced,
        rails,
        f,
        evidence: Evidence::NONE,
        least: None,
        findings: Findings::NONE,
    };
    // `H = F`'s sums first: they are a stage below the context's, and the ensemble caches one
    // stage at a time.
    let held_sums = if f > 0 { Some(ens.sums(forced)) } else { None };
    let mut ctx = Context::new();
    ctx.gather(ens, forced, tracker.is_some());
    run.evidence.spread = libm::sqrtf(ctx.extrapolation);
    let held_eval = held(ens, forced, held_sums);
    run.least = held_eval;
    let held = held_eval.filter(|e| e.score <= 1.0);
    if let (Some(e), None) = (held, &tracker) {
        // `H = F` consistent, no influence test to find another fault: degraded.
        return Decision::ended(Verdict::Isolated, e, forced, &run.evidence);
    }
    // Stages f + 2 ..= 5 (f ≤ 4 here; with f = 4 no stage is left beyond `forced`'s own):
    // the first, then from `resume` on (the ones between found nothing consistent on the
    // steps before), at most `MAX_DEEPER_STAGES` of them on this step.
    let mut deeper = 0u8;
    for &stage in Stage::ALL.iter().skip(usize::from(f)) {
        let first = stage.get() == f + 2;
        if !first {
            if stage.get() < resume.next {
                continue;
            }
            if deeper >= MAX_DEEPER_STAGES {
                return run.carry_on(stage, resume, &ctx);
            }
            deeper += 1;
        }
        let place = Place {
            stage,
            first,
            in_context: first && tracker.is_some(),
        };
        // A set blamed on the last sample under an alarm is confirmed at this stage.
        let confirming = f < constants::VARIANCES_ALONE_FROM && !resume.pending.is_empty();
        if !first && stage.get() == resume.next && confirming {
            return staged::confirmation(
                ens,
                stage,
                forced,
                resume.pending,
                run.evidence,
                run.least,
            );
        }
        let scan = run.scan(ens, place, &mut ctx);
        if place.in_context {
            if let Some(tracker) = tracker.as_deref_mut() {
                if let Some(d) = run.influence_stage(ens, tracker, &ctx, held, stage) {
                    return d;
                }
            }
        }
        if let Some(d) = run.stage_verdict(&scan, place, resume, &ctx) {
            return d;
        }
    }
    Decision::nothing_consistent(run.least, forced, run.evidence.hyp_score)
}

/// Step 1, the screen (paper §4.3 handles at most four faults): with five or more sensors
/// excluded fewer than 4 are left and nothing can be checked; unreliable, the pose from the
/// least inconsistent stage-5 sub-ensemble inside `forced`.
fn screen_out(ens: &mut Ensemble<'_, '_>, forced: SensorSet) -> Decision {
    let mut least: Option<SubEnsemble> = None;
    for &h in hypotheses(Stage::S5) {
        if h.is_subset(forced) {
            keep_better(&mut least, &ens.evaluate(h));
        }
    }
    Decision::nothing_consistent(least, forced, [0.0; N_SENSORS])
}

/// Step 3, the held sub-ensemble (paper §4.3: the faults already found stay excluded): `H =
/// F` at stage `|F| + 1` from its sums (`None` with nothing excluded).
#[inline(always)]
fn held(
    ens: &Ensemble<'_, '_>,
    forced: SensorSet,
    sums: Option<context::Sums>,
) -> Option<SubEnsemble> {
    let (s, ss, n) = sums?;
    let stage = Stage::new(forced.len() + 1)?;
    Some(stats(
        forced,
        stage,
        &s,
        &ss,
        n,
        &stage.of(&ens.inv_threshold),
    ))
}

/// Keeps in `best` the lower-scoring of the best so far and `e` (the earlier one on a tie).
/// In place: the sub-ensemble is copied only when it changes (a copy per hypothesis is a
/// measurable share of a step on thumbv7em).
#[inline(always)]
fn keep_better(best: &mut Option<SubEnsemble>, e: &SubEnsemble) {
    match best {
        Some(b) if b.score <= e.score => {}
        _ => *best = Some(*e),
    }
}

/// The influence test with nothing excluded, on its own (the estimator's re-admission check,
/// our extension): evaluates the 28 stage-2 models (cached within a step).
pub(crate) fn influence_alone(ens: &mut Ensemble<'_, '_>, sig: &Signatures) -> Test {
    let mut sub: Stage2 = [NO_SUMS; N_SENSORS];
    let mut all = [0.0f32; N_DOF];
    for (g, slot) in (0u8..).zip(sub.iter_mut()) {
        *slot = ens.sums(SensorSet::single(g));
        context::add6(&mut all, &slot.0);
    }
    let k = 1.0 / libm::sqrtf(extrapolation(ens, &sub));
    let rho = influence::normalised(sig, &influences(&sub, &all), k);
    influence::test(sig, &rho)
}
