//! Fault scenarios and how well the estimator handled them.

use estimator_core::{Estimate, Status};
use neck_host::metrics::{pose_error, MeanSd};

use crate::stream::Stream;
use neck_sim::faults::{Fault, FaultMode};

/// A named set of faults on a trajectory.
#[derive(Clone, Debug)]
pub struct Scenario {
    /// Name (also the stream's file name).
    pub name: String,
    /// Faults injected.
    pub faults: Vec<Fault>,
}

impl Scenario {
    /// A scenario.
    pub fn new(name: impl Into<String>, faults: Vec<Fault>) -> Self {
        Scenario {
            name: name.into(),
            faults,
        }
    }
}

/// The demo's scenarios (DESIGN.md): nominal, a slack tendon, a frozen extra sensor, two and
/// four faults.
pub fn demo_scenarios() -> Vec<Scenario> {
    use FaultMode::*;
    vec![
        Scenario::new("nominal", vec![]),
        Scenario::new("slack_l3", vec![Fault::new(2, Zero, 4.0)]),
        Scenario::new("frozen_l6", vec![Fault::new(5, Freeze, 4.0)]),
        Scenario::new(
            "two_faults",
            vec![Fault::new(1, Zero, 3.0), Fault::new(6, Freeze, 6.0)],
        ),
        Scenario::new(
            "four_faults",
            vec![
                Fault::new(0, Zero, 3.0),
                Fault::new(4, Nan, 5.0),
                Fault::new(3, Freeze, 7.0),
                Fault::new(7, Zero, 9.0),
            ],
        ),
    ]
}

/// Outcome of one scenario.
#[derive(Clone, Debug, Default)]
pub struct ScenarioResult {
    /// Per injected fault: (sensor, latency in samples from onset to first flag, if flagged; a
    /// freeze's onset is when it becomes visible, [`Stream::visible`]).
    pub latency: Vec<(usize, Option<usize>)>,
    /// Faulty mask at the last sample.
    pub final_mask: u8,
    /// Samples compared for mask agreement (outside the grace windows).
    pub compared: usize,
    /// Of those, samples where the estimated faulty mask equals the injected one.
    pub agree: usize,
    /// Samples with a sensor flagged that has no fault (outside the grace windows).
    pub false_flags: usize,
    /// Samples flagged unreliable.
    pub unreliable: usize,
    /// Position error (mm) over samples with every injected fault isolated (after onset).
    pub pos_isolated: MeanSd,
    /// Orientation error (deg) over the same samples.
    pub ang_isolated: MeanSd,
    /// Position error over all valid samples.
    pub pos_all: MeanSd,
    /// Orientation error over all valid samples.
    pub ang_all: MeanSd,
    /// Samples where a fault ended: (sensor, samples until re-admitted).
    pub readmission: Vec<(usize, Option<usize>)>,
}

impl ScenarioResult {
    /// Fraction of compared samples with the right mask.
    pub fn agreement(&self) -> f64 {
        if self.compared == 0 {
            1.0
        } else {
            self.agree as f64 / self.compared as f64
        }
    }
}

/// How long after a change of the injected mask samples are not compared (s): after an
/// onset, and after a fault ends (the sensor must first be consistent for the re-admission
/// time, 1 s by default).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grace {
    /// After a fault appears.
    pub onset: f64,
    /// After a fault ends.
    pub recovery: f64,
}

impl Default for Grace {
    fn default() -> Self {
        Grace {
            onset: 0.5,
            recovery: 1.0 + 1.0 / 300.0,
        }
    }
}

/// Scores estimates against the stream's truth, leaving out the samples within the grace
/// windows. A re-admission is only looked for when the stream goes on for the recovery time.
pub fn evaluate(stream: &Stream, est: &[Estimate], grace: Grace) -> ScenarioResult {
    let mut r = ScenarioResult::default();
    let n = stream.len().min(est.len());
    // Latency per fault onset.
    let mut quiet_from = f64::NEG_INFINITY;
    let end = stream.t.last().copied().unwrap_or(0.0);
    let mut prev = 0u8;
    let (mut pi, mut ai, mut pa, mut aa) = (vec![], vec![], vec![], vec![]);
    for i in 0..n {
        // A freeze counts once the neck has moved its reading away (`Stream::visible`);
        // until then the sensor is neither required nor forbidden to be flagged.
        let truth = stream.visible[i];
        let hidden = stream.fault_mask[i] & !truth;
        let new = truth & !prev;
        for s in 0..8 {
            if new & (1 << s) != 0 && !r.latency.iter().any(|&(x, _)| x == s) {
                let lat = (i..n)
                    .find(|&j| est[j].faulty & (1 << s) != 0)
                    .map(|j| j - i);
                r.latency.push((s, lat));
            }
            if prev & !truth & (1 << s) != 0 && end - stream.t[i] >= grace.recovery {
                let back = (i..n)
                    .find(|&j| est[j].faulty & (1 << s) == 0)
                    .map(|j| j - i);
                r.readmission.push((s, back));
            }
        }
        if truth & !prev != 0 {
            quiet_from = quiet_from.max(stream.t[i] + grace.onset);
        }
        if prev & !truth != 0 {
            quiet_from = quiet_from.max(stream.t[i] + grace.recovery);
        }
        prev = truth;
        let e = &est[i];
        let p = e.pose.map(f64::from);
        let (dp, da) = pose_error(&p, &stream.true_pose[i]);
        if e.status == Status::Unreliable {
            r.unreliable += 1;
        } else {
            pa.push(dp);
            aa.push(da);
            if truth != 0 && e.faulty & truth == truth {
                pi.push(dp);
                ai.push(da);
            }
        }
        if stream.t[i] >= quiet_from {
            r.compared += 1;
            r.agree += usize::from(e.faulty & !hidden == truth);
            r.false_flags += usize::from(e.faulty & !truth & !hidden != 0);
        }
    }
    r.final_mask = est.get(n.wrapping_sub(1)).map_or(0, |e| e.faulty);
    r.pos_isolated = MeanSd::of(&pi);
    r.ang_isolated = MeanSd::of(&ai);
    r.pos_all = MeanSd::of(&pa);
    r.ang_all = MeanSd::of(&aa);
    r
}
