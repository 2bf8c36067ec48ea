//! The last step of a search, our extension: the parity check of what the search trusts
//! ([`crate::parity`]), and where it fails, the search for the fault set that explains
//! every reading.
//!
//! The variances and the influence test explain a disagreement by one sensor at a time, so
//! two biases at once, or a group of sensors shifted together, can pass as the fault of a
//! third, healthy sensor, or as none. The readings do not lie about it: a pose that two
//! faulty sensors pulled off does not imply the readings of the healthy ones. So before a
//! decision is trusted, the pose it comes from must explain, within their noise, the
//! readings of every sensor it does not exclude. Where it does not on two consecutive
//! samples, the fault sets that extend the sensors excluded before the search by one or two
//! more are tried, smallest first ([`search_sets`]); where none explains the readings, the
//! estimate is `unreliable`: failing closed is the answer to a fault the layout cannot
//! isolate. All this only from [`UNRELIABLE_PARITY`] times the detection level (below it a
//! fault too small to tell its sensor moves the pose little), or from the level itself where
//! another test detects a fault: the influence test, with nothing excluded, and two readings
//! unexplained; or the paper's variances, every hypothesis of the first stage inconsistent.

use crate::ensemble::{Ensemble, SubEnsemble};
use crate::features::N_DOF;
use crate::masks::{Stage, STAGE_LEN};
use crate::parity::{self, Residuals};
use crate::sensors::SensorSet;

use super::constants::{MAX_STEP_EVALUATIONS, UNRELIABLE_PARITY};
use super::hypotheses::hypotheses;
use super::{Decision, Verdict};

/// A decision after its parity check.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Verified {
    /// The decision as it stands.
    pub(crate) decision: Decision,
    /// The trusted pose failed the check on this sample, or on the last sample checked where
    /// this one trusts nothing (the next sample's check searches for the fault set where it
    /// fails again).
    pub(crate) alarm: bool,
    /// The largest parity ratio of the pose the decision reports (0 where not checked).
    pub(crate) ratio: f32,
}

/// Checks the decision of a search that started from `forced` excluded: its pose must
/// explain the reading of every sensor it does not exclude. `alarm` says whether the last
/// sample checked failed.
pub(crate) fn verify(
    ens: &mut Ensemble<'_, '_>,
    decision: Decision,
    forced: SensorSet,
    alarm: bool,
) -> Verified {
    let pass = Verified {
        decision,
        alarm: false,
        ratio: 0.0,
    };
    // Nothing trusted, nothing checked: a failed check stays failed until a trusted pose
    // passes one.
    if decision.verdict == Verdict::Unreliable {
        return Verified { alarm, ..pass };
    }
    let res = residuals(ens, &decision.chosen, decision.faulty, decision.spread);
    // Within [`UNRELIABLE_PARITY`] times the detection level, a fault too small to tell its
    // sensor moves the pose little, and the check's own tails (a calibration of 20 poses, a
    // workspace edge) reach that far now and then: the decision stands. Unless another test
    // says there is a fault the pose does not explain: with nothing excluded, the influence
    // test detects one and two readings are unexplained (one fault the pose is weighted away
    // from leaves only its own reading unexplained); or every hypothesis of the search's
    // first stage is inconsistent (the paper's variances establish a fault) and a reading is.
    let established = (0u8..)
        .zip(&decision.hyp_score)
        .all(|(i, &s)| forced.contains(i) || s > 1.0);
    let several = (forced.is_empty() && decision.influence >= 1.0 && unexplained(&res) >= 2)
        || (established && res.max > 1.0);
    if res.max <= UNRELIABLE_PARITY && !several {
        return Verified {
            ratio: res.max,
            ..pass
        };
    }
    let mut d = decision;
    if !alarm {
        // One sample is not evidence enough to act on: the decision stands, but a new
        // isolation is not latched on a pose that leaves readings unexplained.
        if !decision.faulty.is_subset(forced) {
            d.verdict = Verdict::Unreliable;
            d.faulty = forced;
        }
    } else if let Some(found) = search_sets(ens, forced, decision.spread) {
        d.verdict = found.verdict;
        d.chosen = found.chosen;
        d.faulty = found.faulty;
    } else {
        d.verdict = Verdict::Unreliable;
        d.faulty = forced;
    }
    Verified {
        decision: d,
        alarm: true,
        ratio: res.max,
    }
}

/// How many readings the pose leaves unexplained (parity ratio above 1).
fn unexplained(res: &Residuals) -> usize {
    res.ratio.iter().filter(|&&r| r > 1.0).count()
}

/// The sensors of `candidates` whose readings `chosen`'s pose explains within their noise
/// (a pose from models that read none of them).
pub(crate) fn explained(
    ens: &Ensemble<'_, '_>,
    chosen: &SubEnsemble,
    spread: f32,
    candidates: SensorSet,
) -> SensorSet {
    if candidates.is_empty() {
        return candidates;
    }
    let res = residuals(
        ens,
        chosen,
        SensorSet::from_bits(!candidates.bits()),
        spread,
    );
    let mut out = SensorSet::EMPTY;
    for i in candidates {
        if res.ratio.get(usize::from(i)).is_some_and(|&r| r <= 1.0) {
            out.insert(i);
        }
    }
    out
}

/// The parity ratios of `chosen`'s pose, the sensors of `skip` not read.
fn residuals(
    ens: &Ensemble<'_, '_>,
    chosen: &SubEnsemble,
    skip: SensorSet,
    spread: f32,
) -> Residuals {
    let Some((calibration, rows)) = ens.set.parity() else {
        return Residuals {
            ratio: [0.0; 8],
            max: f32::INFINITY,
            worst: 0,
        };
    };
    let mut pose = [0.0f32; N_DOF];
    for ((p, r), m) in pose.iter_mut().zip(&ens.reference).zip(&chosen.mean) {
        *p = r + m;
    }
    parity::check(
        rows,
        calibration,
        &ens.z,
        &pose,
        chosen.stage,
        skip.bits(),
        spread.max(1.0),
    )
}

/// What the fault set search found.
struct Found {
    verdict: Verdict,
    chosen: SubEnsemble,
    faulty: SensorSet,
}

/// The fault set search: the sets `forced ∪ G` with one, then two more sensors `G`, each
/// checked on the pose of its sub-ensemble (whose models read none of them). At the first
/// size where some sets explain every other reading (and their sub-ensembles are consistent),
/// the sensors common to all of them are isolated, the pose the best of them: every
/// explanation of that size blames them. Where the explanations share no sensor beyond
/// `forced` (look-alike sensors, or a fault too small to tell its sensor), nobody is blamed:
/// the pose comes from the sub-ensemble that reads none of the suspects where it explains
/// the rest. `None`: nothing found (no set explains the readings, the explanations are
/// ambiguous and no pose avoids them all, or the step's model budget cannot afford a size).
fn search_sets(ens: &mut Ensemble<'_, '_>, forced: SensorSet, spread: f32) -> Option<Found> {
    for extra in 1..=2u8 {
        let stage = Stage::new(forced.len() + extra + 1)?;
        if ens.evaluations.saturating_add(cost(stage, forced)) > MAX_STEP_EVALUATIONS {
            return None;
        }
        let mut best: Option<(SubEnsemble, f32)> = None;
        let mut common = SensorSet::ALL;
        let mut union = SensorSet::EMPTY;
        for &h in hypotheses(stage) {
            if !forced.is_subset(h) {
                continue;
            }
            let e = ens.evaluate(h);
            let r = residuals(ens, &e, h, spread).max;
            if r <= 1.0 && e.score <= 1.0 {
                common = common.intersection(h);
                union = union.union(h);
                if best.is_none_or(|(_, b)| r < b) {
                    best = Some((e, r));
                }
            }
        }
        let Some((e, _)) = best else { continue };
        if common != forced {
            return Some(Found {
                verdict: Verdict::Isolated,
                chosen: e,
                faulty: common,
            });
        }
        return without_suspects(ens, union, spread).map(|e| Found {
            verdict: Verdict::Isolated,
            chosen: e,
            faulty: forced,
        });
    }
    None
}

/// Where the explanations share no sensor, the sub-ensemble that reads none of the sensors
/// any of them blames, if it explains every other reading: a pose to trust without blaming
/// anyone (a fault too small to tell its sensor from a look-alike's costs the pose little
/// once both are left out).
fn without_suspects(
    ens: &mut Ensemble<'_, '_>,
    suspects: SensorSet,
    spread: f32,
) -> Option<SubEnsemble> {
    let stage = Stage::of_hypothesis(suspects.bits())?;
    let members = 9 - u16::from(stage.get());
    if ens.evaluations.saturating_add(members) > MAX_STEP_EVALUATIONS {
        return None;
    }
    let e = ens.evaluate(suspects);
    (e.score <= 1.0 && residuals(ens, &e, suspects, spread).consistent()).then_some(e)
}

/// Models a stage's sets that contain `forced` need at most: all of the stage's models whose
/// mask contains `forced` (the whole stage where nothing is excluded).
fn cost(stage: Stage, forced: SensorSet) -> u16 {
    if forced.is_empty() {
        stage.of(&STAGE_LEN) as u16
    } else {
        // C(8 − f, m − f) masks of stage m contain f given sensors.
        let (n, k) = (
            8 - u16::from(forced.len()),
            u16::from(stage.get() - forced.len()),
        );
        binomial(n, k)
    }
}

fn binomial(n: u16, k: u16) -> u16 {
    let mut r: u32 = 1;
    let mut i: u32 = 0;
    while i < u32::from(k.min(n)) {
        r = r * (u32::from(n) - i) / (i + 1);
        i += 1;
    }
    r as u16
}
