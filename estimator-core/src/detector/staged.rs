//! Steps 4 and 6, the paper's staged search (§4.3) one stage at a time: the scan of the
//! stage's hypotheses, and its verdict with our rules around it (fail closed, the influence
//! test not contradicted, rails establish nothing, two samples where the variances decide
//! alone, the weighted nominal pose where nobody is blamed).

use super::constants::{AGREEMENT, SEPARATION, VARIANCES_ALONE_FROM};
use super::context::Context;
use super::decision::{least_or_inconsistent, Decision, Evidence, Progress, Verdict};
use super::{hypotheses, keep_better, Place, Search};
use crate::ensemble::{stats, Ensemble, SubEnsemble};
use crate::masks::Stage;
use crate::sensors::SensorSet;

/// What the scan of one stage found.
#[derive(Clone, Copy, Debug)]
pub(super) struct Scan {
    /// The lowest-scoring hypothesis (the earliest on a tie).
    best: Option<SubEnsemble>,
    /// The score of the next best.
    second: f32,
    /// How many hypotheses are consistent (score ≤ 1).
    passing: u8,
}

impl Search {
    /// Step 4 (paper): every hypothesis `H ⊇ F` of the stage, with the variance thresholds
    /// raised by the extrapolation scale in the context. In the first stage each score is
    /// reported per sensor `H \ F`; in the context the sub-ensembles' sums come from
    /// [`Context::gather`] and are totalled into the whole context.
    #[inline(always)]
    pub(super) fn scan(
        &mut self,
        ens: &mut Ensemble<'_, '_>,
        place: Place,
        ctx: &mut Context,
    ) -> Scan {
        let mut scan = Scan {
            best: None,
            second: f32::INFINITY,
            passing: 0,
        };
        let stage = place.stage;
        let mut inv = stage.of(&ens.inv_threshold);
        if place.in_context {
            inv = inv.map(|i| i / ctx.extrapolation);
        }
        for &h in hypotheses(stage) {
            if !self.forced.is_subset(h) {
                continue;
            }
            let new = h.difference(self.forced).first().map(usize::from);
            let (s, ss, n) = match new.and_then(|g| ctx.sums.get(g)) {
                Some(sums) if place.in_context => *sums,
                _ => ens.sums(h),
            };
            let e = stats(h, stage, &s, &ss, n, &inv);
            if place.first {
                if let Some(slot) = new.and_then(|g| self.evidence.hyp_score.get_mut(g)) {
                    *slot = e.score;
                }
            }
            if place.in_context {
                ctx.add(&s, &ss, &e.ratio);
            }
            scan.passing += u8::from(e.score <= 1.0);
            match scan.best {
                Some(b) if b.score <= e.score => {
                    if e.score < scan.second {
                        scan.second = e.score;
                    }
                }
                _ => {
                    scan.second = scan.best.map_or(f32::INFINITY, |b| b.score);
                    scan.best = Some(e);
                }
            }
            keep_better(&mut self.least, &e);
        }
        scan
    }

    /// Step 6 (paper, with our rules): the stage's verdict. `None`: nothing consistent at
    /// this stage, more faults than `m − 1`; the search goes on at the next one.
    #[inline(always)]
    pub(super) fn stage_verdict(
        &self,
        scan: &Scan,
        place: Place,
        resume: Progress,
        ctx: &Context,
    ) -> Option<Decision> {
        let best = scan.best?;
        // Only sensors at their rails excluded, and the influence test, which reads every other
        // sensor, detects nothing: the variances' disagreement is the models' where the
        // calibration rarely went (a rail is such a place), not a fault. No blame, no deeper
        // search: the pose from the context's models, weighted as with nothing excluded
        // (detection.md, "The detector" point 9).
        let quiet = place.in_context
            && self.f > 0
            && self.forced == self.rails
            && !self.findings.alarm
            && self.evidence.influence < 1.0;
        let blind = quiet && best.score > 1.0;
        if best.score > 1.0 && !blind {
            return None;
        }
        if let Some(d) = self.fail_closed(scan, best, place.stage, ctx) {
            return Some(d);
        }
        if !quiet && self.stands_out(scan, best, place) {
            return Some(self.blame(best, place, resume));
        }
        Some(self.no_blame(best, place, blind, ctx))
    }

    /// Fail closed (our extension, detection.md "The detector" point 7): the influence test
    /// raised an alarm it could not pin, the stage has consistent hypotheses, and the
    /// paper's rule does not single out one of them by [`SEPARATION`]: unreliable, the pose
    /// from the whole context with nothing excluded, else from the least inconsistent
    /// sub-ensemble. Where nothing at the stage is consistent the search goes deeper first
    /// (two large biases at once leave every sub-ensemble of stage 2 inconsistent, and the
    /// pair's own one consistent at stage 3).
    #[inline(always)]
    fn fail_closed(
        &self,
        scan: &Scan,
        best: SubEnsemble,
        stage: Stage,
        ctx: &Context,
    ) -> Option<Decision> {
        let singled_out =
            !(best.score > 1.0 || scan.passing != 1 || scan.second < SEPARATION * best.score);
        if !self.findings.alarm || singled_out {
            return None;
        }
        let chosen = if self.f == 0 {
            ctx.whole(stage)
        } else {
            self.least.unwrap_or(best)
        };
        Some(Decision::ended(
            Verdict::Unreliable,
            chosen,
            self.forced,
            &self.evidence,
        ))
    }

    /// Whether the best hypothesis is to blame (paper: consistent, [`SEPARATION`] below the
    /// next), with our two guards. In the context (nothing or one sensor excluded) the
    /// decision is the one taken on every clean sample: a sensor is blamed only if its
    /// sub-ensemble is the single consistent one (where the models extrapolate, several pass
    /// and one may score far below the rest by chance); later stages are only reached once an
    /// inconsistency was established. A sensor at its rail establishes no inconsistency either,
    /// alone or beside established faults: while one is excluded blame needs the same
    /// uniqueness. And where the influence test ran, the blamed sensor's fault must explain at
    /// least [`AGREEMENT`] of what its best hypothesis explains.
    #[inline(always)]
    fn stands_out(&self, scan: &Scan, best: SubEnsemble, place: Place) -> bool {
        let established = scan.passing == 1 || (self.rails.is_empty() && !place.in_context);
        let agreed = self.findings.alarm
            || self.findings.explained.is_none_or(|ex| {
                let top = ex.iter().fold(0.0f32, |a, &b| if b > a { b } else { a });
                best.h
                    .difference(self.forced)
                    .first()
                    .and_then(|g| ex.get(usize::from(g)))
                    .is_some_and(|&e| e >= AGREEMENT * top)
            });
        established && agreed && scan.second >= SEPARATION * best.score
    }

    /// The blame (paper): the best hypothesis isolates its new sensors. With the variances
    /// deciding alone ([`VARIANCES_ALONE_FROM`] sensors excluded) it must be the same on two
    /// consecutive samples: on the first the estimate is unreliable and the search goes on at
    /// this stage on the next sample (the estimate's `search_stage` says so, and
    /// `Estimator::settle` steps on). Beyond the first stage while the influence test raised
    /// an alarm, the set is confirmed one stage deeper on the next sample
    /// ([`confirmation`]), the estimate unreliable meanwhile: three biases at once
    /// can read as two on other sensors, and the deeper stage is where the three show.
    #[inline(always)]
    fn blame(&self, best: SubEnsemble, place: Place, resume: Progress) -> Decision {
        let stage = place.stage;
        if !place.first && self.findings.alarm {
            if let Some(deeper) = Stage::new(stage.get() + 1) {
                return Decision::ended(Verdict::Unreliable, best, self.forced, &self.evidence)
                    .carried(Progress {
                        next: deeper.get(),
                        pending: best.h,
                        ..Progress::DONE
                    });
            }
        }
        if self.f >= VARIANCES_ALONE_FROM && resume.pending != best.h {
            return Decision::ended(Verdict::Unreliable, best, self.forced, &self.evidence)
                .carried(Progress {
                    next: stage.get(),
                    blameless: false,
                    pending: best.h,
                });
        }
        Decision::ended(Verdict::Isolated, best, best.h, &self.evidence)
    }

    /// No blame (paper: consistent sub-ensembles, none standing out; e.g. the whole ensemble
    /// extrapolating beyond the calibrated workspace). With nothing excluded, the pose comes
    /// from all 28 stage-2 models, weighted away from the sensors the influence test suspects
    /// (our extension, detection.md "The detector" point 8); their test ratio tells how much
    /// they disagree. With one excluded, from the 21 of the context so weighted where that
    /// test detects a fault or where only rails are excluded and nothing is consistent
    /// (`blind`), else (as with more excluded) from the least inconsistent sub-ensemble, the
    /// best of the stage.
    #[inline(always)]
    fn no_blame(&self, best: SubEnsemble, place: Place, blind: bool, ctx: &Context) -> Decision {
        let distrust = self.findings.distrust;
        let weighted = self.f == 0 || self.evidence.influence >= 1.0 || blind;
        if let Some(w) = self.findings.weights.filter(|_| weighted) {
            let otherwise = if self.f == 0 {
                Verdict::Nominal
            } else {
                Verdict::Isolated
            };
            return Decision::ended(
                Verdict::unless(distrust, otherwise),
                ctx.weighted(place.stage, &w),
                self.forced,
                &self.evidence,
            )
            .carried(Progress {
                next: 0,
                blameless: self.f == 0 && !place.first,
                pending: SensorSet::EMPTY,
            });
        }
        Decision::ended(
            Verdict::unless(distrust, Verdict::Isolated),
            best,
            self.forced,
            &self.evidence,
        )
    }

    /// The bounded step (docs/mcu.md, "Bounded step"): [`super::MAX_DEEPER_STAGES`] stages
    /// beyond the first are searched; `stage` is carried on to the next step, and meanwhile no
    /// one is blamed. Where the last search that went this deep blamed no one either, nothing
    /// excluded, the estimate stays nominal for this sample (the weighted stage-2 pose): a
    /// persistent condition does not alternate between that verdict and `unreliable`, and the
    /// first stage is still searched on every sample. Inlined like every step of the search:
    /// a call would take the search's state by address, and its sub-ensembles would then be
    /// copied through memory on every hypothesis.
    #[inline(always)]
    pub(super) fn carry_on(&self, stage: Stage, resume: Progress, ctx: &Context) -> Decision {
        let progress = Progress {
            next: stage.get(),
            blameless: resume.blameless,
            pending: SensorSet::EMPTY,
        };
        if let Some(w) = self
            .findings
            .weights
            .filter(|_| self.f == 0 && resume.blameless)
        {
            return Decision::ended(
                Verdict::unless(self.findings.distrust, Verdict::Nominal),
                ctx.weighted(Stage::S2, &w),
                self.forced,
                &self.evidence,
            )
            .carried(progress);
        }
        let chosen = least_or_inconsistent(self.least, self.forced);
        Decision::ended(Verdict::Unreliable, chosen, self.forced, &self.evidence).carried(progress)
    }
}

/// The confirmation of a set blamed on the last sample beyond the first stage under an alarm
/// (`confirm`, the last step's [`Progress::pending`]; [`Search::blame`]), at `stage`, the one
/// after its own: isolated, the pose from the best consistent hypothesis that contains it,
/// unless a consistent hypothesis shares none of its sensors beyond `forced`: another
/// explanation of the readings stands beside it, and the estimate is unreliable, the pose
/// from the least inconsistent sub-ensemble of `least` and this stage (the search starts
/// afresh on the next sample). Its own pass over the stage's hypotheses, on this step only;
/// out of line and given the search's state by value, so that the search's own loops keep
/// that state in registers.
#[inline(never)]
pub(super) fn confirmation(
    ens: &mut Ensemble<'_, '_>,
    stage: Stage,
    forced: SensorSet,
    confirm: SensorSet,
    evidence: Evidence,
    mut least: Option<SubEnsemble>,
) -> Decision {
    let mut holder: Option<SubEnsemble> = None;
    let mut rival = false;
    for &h in hypotheses(stage) {
        if !forced.is_subset(h) {
            continue;
        }
        let e = ens.evaluate(h);
        keep_better(&mut least, &e);
        if e.score > 1.0 {
            continue;
        }
        if confirm.is_subset(h) {
            keep_better(&mut holder, &e);
        } else if h.intersection(confirm) == forced {
            rival = true;
        }
    }
    match holder {
        Some(e) if !rival => Decision::ended(Verdict::Isolated, e, confirm, &evidence),
        _ => Decision::ended(
            Verdict::Unreliable,
            least_or_inconsistent(least, forced),
            forced,
            &evidence,
        ),
    }
}
