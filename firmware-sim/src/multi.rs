//! Several biases at once (docs/detection.md, fifth and sixth rounds): every set of `k`
//! sensors biased together from [`ONSET_S`] on, signs alternating over the set's sensors
//! (lowest first), on one seed's neck, blob and trajectory; per set, how the second after the
//! onset is reported and the worst pose error on the samples a controller would trust
//! (`nominal` or `degraded`), over the whole second and from 0.5 s on, next to the clean
//! stream's worst.
//!
//! The sweep's cases are single faults, and the fault matrix's simultaneous faults are zeros,
//! NaNs and freezes, which the screens catch; two or three biases are what neither covers.

use estimator_core::{Config, Estimator, ModelSet, Status};
use neck_host::metrics::pose_error;

use crate::fitted::fitted_neck_at;
use crate::stream::Stream;
use neck_host::SimError;
use neck_sim::design::Design;
use neck_sim::faults::{Fault, FaultMode};

/// Onset of the biases (s), well after the start-up.
pub const ONSET_S: f64 = 5.0;
/// Length of each stream (s).
const SECONDS: f64 = 12.0;

/// Faults of `mode(±size)` on `sensors` from `start` on, the sign alternating over them
/// (`+size` on the first).
pub fn alternating(
    sensors: impl IntoIterator<Item = usize>,
    size: f64,
    mode: fn(f64) -> FaultMode,
    start: f64,
) -> Vec<Fault> {
    sensors
        .into_iter()
        .enumerate()
        .map(|(j, sensor)| Fault {
            sensor,
            kind: mode(if j.is_multiple_of(2) { size } else { -size }),
            start,
            end: None,
        })
        .collect()
}

/// Position (mm) and orientation (deg) errors.
pub type PoseError = (f64, f64);

/// How one stream was reported over the second after the onset (the whole clean stream for
/// the clean one).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Outcome {
    /// The biased sensors (mask; 0 for the clean stream).
    pub sensors: u8,
    /// Worst trusted error over the second.
    pub worst: PoseError,
    /// Worst trusted error from 0.5 s on.
    pub late: PoseError,
    /// Samples `unreliable`.
    pub unreliable: usize,
    /// Samples `degraded` with exactly the biased sensors flagged.
    pub isolated: usize,
    /// Samples scored.
    pub samples: usize,
}

impl Outcome {
    /// Whether an error exceeds twice `clean`'s worst in position or orientation.
    pub fn over(e: PoseError, clean: &Outcome) -> bool {
        e.0 > 2.0 * clean.worst.0 || e.1 > 2.0 * clean.worst.1
    }

    /// Whether an error exceeds the late-error bound of a fault set: twice the larger of
    /// `clean`'s worst and `left_out`, the worst of the clean stream with the set's sensors
    /// reading NaN throughout ([`MultiBias::left_out`]), in position or orientation.
    pub fn beyond_bound(e: PoseError, clean: &Outcome, left_out: PoseError) -> bool {
        e.0 > 2.0 * clean.worst.0.max(left_out.0) || e.1 > 2.0 * clean.worst.1.max(left_out.1)
    }
}

/// One seed's fitted neck for several-bias runs.
pub struct MultiBias {
    neck: crate::fitted::FittedNeck,
    config: Config,
    seed: u64,
}

impl MultiBias {
    /// The neck, blob (fitted on `train_rows` poses) and trajectory of `seed` for `design`,
    /// streamed at `rate_hz` and estimated with `config` (its sample period that rate's).
    pub fn new(design: Design, rate_hz: f64, seed: u64, train_rows: usize, config: Config) -> Self {
        MultiBias {
            neck: fitted_neck_at(design.params(), seed, train_rows, rate_hz, SECONDS),
            config,
            seed,
        }
    }

    /// The clean stream (`sensors` 0), scored over its whole length.
    pub fn clean(&self) -> Result<Outcome, SimError> {
        self.stream(&self.models()?, 0, 0.0)
    }

    /// The worst trusted error of the clean stream with the sensors of the mask `sensors`
    /// reading NaN throughout, as sensors left out of the pose from the start.
    pub fn left_out(&self, sensors: u8) -> Result<PoseError, SimError> {
        let set = self.models()?;
        let st = Stream::from_samples(
            &self.neck.trajectory,
            &[],
            &self.neck.neck.units(),
            self.seed,
        );
        let mut est = Estimator::with_config(&set, self.config);
        let mut worst = (0.0f64, 0.0f64);
        for (row, truth) in st.readings.iter().zip(&st.true_pose) {
            let mut r = row.map(|v| v as f32);
            for (i, v) in r.iter_mut().enumerate() {
                if sensors & (1 << i) != 0 {
                    *v = f32::NAN;
                }
            }
            let e = est.step(&r);
            if e.status != Status::Unreliable {
                let (p, o) = pose_error(&e.pose.map(f64::from), truth);
                worst = (worst.0.max(p), worst.1.max(o));
            }
        }
        Ok(worst)
    }

    /// Every set of `k` sensors biased by `size_mm`.
    pub fn cases(&self, k: u32, size_mm: f64) -> Result<Vec<Outcome>, SimError> {
        let set = self.models()?;
        (0u8..=255)
            .filter(|m| m.count_ones() == k)
            .map(|m| self.stream(&set, m, size_mm))
            .collect()
    }

    fn models(&self) -> Result<ModelSet<'_>, SimError> {
        Ok(self
            .neck
            .blob
            .models(std::path::Path::new("multi-bias blob"))?)
    }

    fn stream(&self, set: &ModelSet<'_>, sensors: u8, size_mm: f64) -> Result<Outcome, SimError> {
        let faults = alternating(
            (0..8).filter(|s| sensors & (1 << s) != 0),
            size_mm,
            FaultMode::Bias,
            ONSET_S,
        );
        let st = Stream::from_samples(
            &self.neck.trajectory,
            &faults,
            &self.neck.neck.units(),
            self.seed,
        );
        let mut est = Estimator::with_config(set, self.config);
        let mut out = Outcome {
            sensors,
            ..Outcome::default()
        };
        for (row, (&t, truth)) in st.readings.iter().zip(st.t.iter().zip(&st.true_pose)) {
            let e = est.step(&row.map(|v| v as f32));
            if sensors != 0 && !(ONSET_S..ONSET_S + 1.0).contains(&t) {
                continue;
            }
            out.samples += 1;
            if e.status == Status::Unreliable {
                out.unreliable += 1;
                continue;
            }
            let (p, o) = pose_error(&e.pose.map(f64::from), truth);
            out.worst = (out.worst.0.max(p), out.worst.1.max(o));
            if t >= ONSET_S + 0.5 {
                out.late = (out.late.0.max(p), out.late.1.max(o));
            }
            out.isolated += usize::from(e.faulty == sensors && e.status == Status::Degraded);
        }
        Ok(out)
    }
}
