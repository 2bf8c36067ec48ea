//! Step 5, the influence verdict (our extension of §4.3, docs/detection.md "The detector"
//! points 4–9): in the first stage of a search with nothing or one sensor excluded, the
//! influence test reads the context's disagreement before the paper's rule does.

use super::constants::{
    CONFIRMATION, ISOLATION_GAP, PAIR_MARGIN, SEPARATION, UNRELIABLE_RAW, UNRELIABLE_SCORE,
};
use super::context::{variance_penalty, Context};
use super::decision::{Decision, Verdict};
use super::Search;
use crate::ensemble::{Ensemble, SubEnsemble};
use crate::influence::{self, Test, Tracker};
use crate::masks::{Stage, N_SENSORS};

/// What the influence test found, for the paper's verdict that follows it.
#[derive(Clone, Copy, Debug)]
pub(super) struct Findings {
    /// What each hypothesis explains, where the test ran: the paper's blame must not
    /// contradict it ([`super::constants::AGREEMENT`]).
    pub(super) explained: Option<[f32; N_SENSORS]>,
    /// This sample's disagreement, or a step that isolates no sensor, is too large to trust
    /// the estimate, whatever is isolated below.
    pub(super) distrust: bool,
    /// A fault is detected that the influence test cannot pin on one sensor: unless the
    /// paper's rule singles one out, fail closed.
    pub(super) alarm: bool,
    /// The weights of the context's sub-ensembles for the nominal pose, which leans away from
    /// the suspects (point 8); the pose itself is made only where it is used.
    pub(super) weights: Option<[f32; N_SENSORS]>,
}

impl Findings {
    /// The test did not run.
    pub(super) const NONE: Findings = Findings {
        explained: None,
        distrust: false,
        alarm: false,
        weights: None,
    };
}

impl Search {
    /// Step 5 as a whole: the test, then its isolation if the paper's statistic confirms it,
    /// then `H = F`'s verdict in its light. `None`: the paper's verdict of this stage decides.
    #[inline(always)]
    pub(super) fn influence_stage(
        &mut self,
        ens: &mut Ensemble<'_, '_>,
        tracker: &mut Tracker,
        ctx: &Context,
        held: Option<SubEnsemble>,
        stage: Stage,
    ) -> Option<Decision> {
        let (t, step_sensor) = self.influence_test(tracker, ctx);
        if let Some(d) = self.influence_isolation(ens, tracker, &t, step_sensor) {
            return Some(d);
        }
        // A fault is there but the influence test cannot pin it on one sensor (a large fault
        // leaves much its linearised signatures do not explain): the paper's variances may
        // still single it out; if they do not, fail closed.
        self.findings.alarm = t.score >= UNRELIABLE_SCORE || t.raw >= UNRELIABLE_RAW;
        self.held_verdict(held, &t, ctx, stage)
    }

    /// Points 4, 5 and 8: the normalised influences of the context, scaled by how far its
    /// poses extrapolate; the level and step tests on them; the nominal weights. Returns the
    /// level test and the sensor a step isolates.
    #[inline(always)]
    fn influence_test(&mut self, tracker: &mut Tracker, ctx: &Context) -> (Test, Option<u8>) {
        let sig = tracker.signatures();
        let rho =
            influence::normalised(sig, &ctx.influences(), 1.0 / libm::sqrtf(ctx.extrapolation));
        // The disagreement's size on this sample alone, before smoothing: a large fault is
        // not trusted for the few samples the smoothed level takes to reach it.
        let mut distrust = influence::test(sig, &rho).raw >= UNRELIABLE_RAW;
        let obs = tracker.observe(&rho);
        // A large step that isolates no sensor below (several faults at once, or one the
        // variances do not confirm): not trusted while it stands.
        distrust |= obs.step >= UNRELIABLE_SCORE;
        let t = obs.level;
        self.findings.distrust = distrust;
        self.evidence.influence = t.score;
        self.findings.explained = Some(t.explained);
        self.evidence.step = obs.step;
        let penalty = variance_penalty(&self.evidence.hyp_score, self.forced);
        self.findings.weights = Some(influence::weights(&t, &penalty));
        (t, obs.step_sensor)
    }

    /// Point 6: the sensor the test isolates (a step's, the level's best by
    /// [`ISOLATION_GAP`], or among look-alikes the one the variances single out), latched if
    /// the paper's statistic agrees: its sub-ensemble consistent and the most consistent of
    /// the context by [`CONFIRMATION`] ([`SEPARATION`] for a look-alike).
    #[inline(always)]
    fn influence_isolation(
        &self,
        ens: &mut Ensemble<'_, '_>,
        tracker: &mut Tracker,
        t: &Test,
        step_sensor: Option<u8>,
    ) -> Option<Decision> {
        let (g, margin) = if t.score < 1.0 {
            step_sensor.map(|g| (g, CONFIRMATION))
        } else if t.gap >= ISOLATION_GAP {
            Some((t.best, CONFIRMATION))
        } else {
            look_alike(t, &self.evidence.hyp_score).map(|g| (g, SEPARATION))
        }?;
        if t.score >= 1.0 && self.pair_outside(tracker, g) {
            return None;
        }
        let forced = self.forced;
        let e = ens.evaluate(forced.with(g));
        let lowest = (0u8..)
            .zip(&self.evidence.hyp_score)
            .all(|(i, &s)| i == g || forced.contains(i) || margin * e.score <= s);
        if e.score <= 1.0 && lowest && !forced.contains(g) {
            tracker.forget();
            return Some(Decision::ended(
                Verdict::Isolated,
                e,
                forced.with(g),
                &self.evidence,
            ));
        }
        None
    }

    /// Two faults at once (our extension): whether a pair of sensors that leaves `g` out
    /// explains the smoothed influences better than `g` alone by more than [`PAIR_MARGIN`]
    /// (nothing excluded only). Two biases at once can read as the fault of a third, healthy
    /// sensor; latching it leaves the two faulty ones to a layout with one redundant direction
    /// less, where they pull the pose off unseen. So the level test does not isolate `g`; the
    /// pair is found by the stages (the paper's variances and the fault set search) as it
    /// grows.
    #[inline(never)]
    fn pair_outside(&self, tracker: &Tracker, g: u8) -> bool {
        if !self.forced.is_empty() {
            return false;
        }
        let Some(level) = tracker.level() else {
            return false;
        };
        let (pair, gain) = influence::pair(tracker.signatures(), level);
        !pair.is_empty() && !pair.contains(g) && gain > PAIR_MARGIN
    }

    /// Point 9, `H = F` with one sensor excluded, consistent and no alarm: degraded, no new
    /// fault (unless this sample's disagreement alone is too large to trust). Where the
    /// influence test detects a fault it cannot pin, the pose comes from the context's
    /// sub-ensembles weighted away from the suspects, as with nothing excluded (`H = F`'s
    /// models read them all). So too while only a sensor at its rail is excluded: no fault is
    /// established, and a fault below the detection level moves `H = F`'s pose by its full
    /// share, the weighted pose by less (detection.md, § "a rail's pose").
    #[inline(always)]
    fn held_verdict(
        &self,
        held: Option<SubEnsemble>,
        t: &Test,
        ctx: &Context,
        stage: Stage,
    ) -> Option<Decision> {
        let mut e = held?;
        if self.findings.alarm {
            return None;
        }
        if t.score >= 1.0 || self.forced == self.rails {
            if let Some(w) = &self.findings.weights {
                e = ctx.weighted(stage, w);
            }
        }
        Some(Decision::ended(
            Verdict::unless(self.findings.distrust, Verdict::Isolated),
            e,
            self.forced,
            &self.evidence,
        ))
    }
}

/// Where the influence test detects a fault but sensors with look-alike signatures explain it
/// about as well (within [`ISOLATION_GAP`] of the best), the one of them whose sub-ensemble
/// in the context scores lowest: the variances tell look-alikes apart, since only the faulty
/// sensor's sub-ensemble reads none of its readings. Its isolation then needs the paper's
/// [`SEPARATION`] from every other sub-ensemble, not just [`CONFIRMATION`].
fn look_alike(t: &Test, hyp_score: &[f32; N_SENSORS]) -> Option<u8> {
    let top = t.explained.get(usize::from(t.best)).copied()?;
    let mut pick: Option<(u8, f32)> = None;
    for (g, (&e, &s)) in (0u8..).zip(t.explained.iter().zip(hyp_score)) {
        if e >= top - ISOLATION_GAP && pick.is_none_or(|(_, b)| s < b) {
            pick = Some((g, s));
        }
    }
    pick.map(|(g, _)| g)
}
