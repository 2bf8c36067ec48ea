//! What the search decides, and where it stands between two steps.

use crate::ensemble::SubEnsemble;
use crate::masks::{Stage, N_SENSORS};
use crate::sensors::SensorSet;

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

impl Verdict {
    /// `verdict`, unless this sample's disagreement alone is too large to trust
    /// ([`super::constants::UNRELIABLE_RAW`], [`super::constants::UNRELIABLE_SCORE`]).
    #[inline(always)]
    pub(super) fn unless(distrust: bool, verdict: Verdict) -> Verdict {
        if distrust {
            Verdict::Unreliable
        } else {
            verdict
        }
    }
}

/// The scores a decision reports, whatever it decides (the estimate's `hypothesis_score`,
/// `influence_score` and `step_score`).
#[derive(Clone, Copy, Debug)]
pub(super) struct Evidence {
    /// Score of `F ∪ {i}` per sensor `i` where that stage was searched (0 elsewhere).
    pub(super) hyp_score: [f32; N_SENSORS],
    /// Score of the influence test where it ran (0 elsewhere).
    pub(super) influence: f32,
    /// Score of its step test where it ran (0 elsewhere).
    pub(super) step: f32,
    /// How far the context's poses extrapolate beyond the calibration poses, in amplitude
    /// (the square root of the variance thresholds' scale; 1 where it was not measured).
    pub(super) spread: f32,
}

impl Evidence {
    /// Nothing measured yet.
    pub(super) const NONE: Evidence = Evidence {
        hyp_score: [0.0; N_SENSORS],
        influence: 0.0,
        step: 0.0,
        spread: 1.0,
    };
}

/// What the search decided.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Decision {
    pub(crate) verdict: Verdict,
    /// Sub-ensemble the pose comes from (for nominal: the 28 stage-2 models, `h = ∅`).
    pub(crate) chosen: SubEnsemble,
    /// Sensors judged faulty: the excluded ones and the newly isolated ones.
    pub(crate) faulty: SensorSet,
    /// Score of `F ∪ {i}` per sensor `i` where that stage was searched (0 elsewhere).
    pub(crate) hyp_score: [f32; N_SENSORS],
    /// Score of the influence test where it ran (nothing excluded; 0 elsewhere).
    pub(crate) influence: f32,
    /// Score of its step test where it ran.
    pub(crate) step: f32,
    /// How far the models extrapolate, in amplitude ([`Evidence::spread`]).
    pub(crate) spread: f32,
    /// Where the search stands for the next step.
    pub(crate) progress: Progress,
}

impl Decision {
    /// The search ended on `verdict`: the pose from `chosen`, `faulty` judged faulty.
    #[inline(always)]
    pub(super) fn ended(
        verdict: Verdict,
        chosen: SubEnsemble,
        faulty: SensorSet,
        evidence: &Evidence,
    ) -> Self {
        Decision {
            verdict,
            chosen,
            faulty,
            hyp_score: evidence.hyp_score,
            influence: evidence.influence,
            step: evidence.step,
            spread: evidence.spread,
            progress: Progress::DONE,
        }
    }

    /// The paper's last verdict, nothing consistent at any stage searched: unreliable, the
    /// pose from the least inconsistent sub-ensemble seen, whose sensors are judged faulty
    /// (none seen, which the fixed tables never allow: [`SubEnsemble::inconsistent`]). It
    /// reports the variances' scores only.
    pub(crate) fn nothing_consistent(
        least: Option<SubEnsemble>,
        forced: SensorSet,
        hyp_score: [f32; N_SENSORS],
    ) -> Self {
        let chosen = least_or_inconsistent(least, forced);
        let evidence = Evidence {
            hyp_score,
            ..Evidence::NONE
        };
        Decision::ended(
            Verdict::Unreliable,
            chosen,
            forced.union(chosen.h),
            &evidence,
        )
    }

    /// The same decision with the search carried on to the next step as `progress` says.
    #[inline(always)]
    pub(super) fn carried(mut self, progress: Progress) -> Self {
        self.progress = progress;
        self
    }
}

/// The least inconsistent sub-ensemble seen, or the infinitely inconsistent one of `forced`
/// where none was.
#[inline(always)]
pub(super) fn least_or_inconsistent(least: Option<SubEnsemble>, forced: SensorSet) -> SubEnsemble {
    least.unwrap_or(SubEnsemble::inconsistent(forced, Stage::S5))
}

/// Where the staged search stands between two steps ([`super::MAX_DEEPER_STAGES`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Progress {
    /// The stage the search continues at on the next step (0: it ended).
    pub(crate) next: u8,
    /// The last search that ended beyond the first stage blamed no one (nothing excluded,
    /// consistent sub-ensembles at a deeper stage, none standing out: nominal, as where the
    /// whole ensemble extrapolates beyond the calibrated workspace).
    pub(crate) blameless: bool,
    /// A blame awaiting confirmation on the next step (empty: none). With two or more sensors
    /// excluded (no influence test, the paper's variances alone), the hypothesis the last
    /// step's search would have blamed (`next` is then its stage): a blame stands only when
    /// two consecutive samples make it. With fewer, a set blamed beyond the first stage while
    /// the influence test raised an alarm (`next` is then the stage after its own): it is
    /// isolated only where no consistent hypothesis of that next stage is disjoint from it
    /// ([`super::staged::confirmation`]).
    pub(crate) pending: SensorSet,
}

impl Progress {
    /// Nothing to carry on.
    pub(crate) const DONE: Progress = Progress {
        next: 0,
        blameless: false,
        pending: SensorSet::EMPTY,
    };
}
