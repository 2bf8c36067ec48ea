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
//! more are tried, smallest first; a set whose sub-ensemble's pose explains all the other
//! readings, alone at its size or clearly the best, is isolated. Where none does, the
//! estimate is `unreliable`: failing closed is the answer to a fault the layout cannot
//! isolate.

use crate::ensemble::{Ensemble, SubEnsemble};
use crate::features::N_DOF;
use crate::masks::{Stage, STAGE_LEN};
use crate::parity::{self, Residuals};
use crate::sensors::SensorSet;

use super::constants::{MAX_STEP_EVALUATIONS, PARITY_SEPARATION};
use super::hypotheses::hypotheses;
use super::{Decision, Verdict};

/// A decision after its parity check.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Verified {
    /// The decision as it stands.
    pub(crate) decision: Decision,
    /// The trusted pose failed the check on this sample (the next sample's check searches
    /// for the fault set where it fails again).
    pub(crate) alarm: bool,
    /// The largest parity ratio of the pose the decision reports (0 where not checked).
    pub(crate) ratio: f32,
}

/// Checks the decision of a search that started from `forced` excluded: its pose must
/// explain the reading of every sensor it does not exclude. `alarm` says whether the last
/// sample's check failed.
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
    if decision.verdict == Verdict::Unreliable {
        return pass;
    }
    let res = residuals(ens, &decision.chosen, decision.faulty, decision.spread);
    if res.consistent() {
        return Verified {
            ratio: res.max,
            ..pass
        };
    }
    let newly = !decision.faulty.is_subset(forced);
    if !alarm {
        // One sample is not evidence enough to act on: a nominal decision stands, but an
        // isolation is not latched on a pose that does not explain the readings.
        let mut d = decision;
        if newly {
            d.verdict = Verdict::Unreliable;
            d.faulty = forced;
        }
        return Verified {
            decision: d,
            alarm: true,
            ratio: res.max,
        };
    }
    let mut d = search_sets(ens, decision, forced);
    if d.verdict == Verdict::Unreliable {
        d.faulty = forced;
    }
    Verified {
        decision: d,
        alarm: true,
        ratio: res.max,
    }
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

/// The fault set search: the sets `forced ∪ G` with one, then two more sensors `G`, each
/// from its sub-ensemble (whose models read none of them). The first size at which the set
/// of lowest parity ratio explains every other reading and stands out from the next by
/// [`PARITY_SEPARATION`] isolates it; a size the step's model budget cannot afford ends
/// the search, unreliable (the next sample tries again).
fn search_sets(ens: &mut Ensemble<'_, '_>, decision: Decision, forced: SensorSet) -> Decision {
    let mut least: Option<(SubEnsemble, f32)> = None;
    for extra in 1..=2u8 {
        let Some(stage) = Stage::new(forced.len() + extra + 1) else {
            break;
        };
        if ens.evaluations.saturating_add(cost(stage, forced)) > MAX_STEP_EVALUATIONS {
            break;
        }
        let mut best: Option<(SubEnsemble, f32)> = None;
        let mut second = f32::INFINITY;
        for &h in hypotheses(stage) {
            if !forced.is_subset(h) {
                continue;
            }
            let e = ens.evaluate(h);
            let r = residuals(ens, &e, h, decision.spread).max;
            match best {
                Some((_, b)) if b <= r => second = second.min(r),
                _ => {
                    second = best.map_or(f32::INFINITY, |(_, b)| b);
                    best = Some((e, r));
                }
            }
        }
        let Some((e, r)) = best else { continue };
        if least.is_none_or(|(_, l)| r < l) {
            least = Some((e, r));
        }
        if r <= 1.0 && e.score <= 1.0 && second >= PARITY_SEPARATION * r {
            let mut d = decision;
            d.verdict = Verdict::Isolated;
            d.chosen = e;
            d.faulty = e.h;
            return d;
        }
    }
    let mut d = decision;
    d.verdict = Verdict::Unreliable;
    if let Some((e, _)) = least {
        d.chosen = e;
    }
    d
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
