//! What the experiments produce and the statistics read: per-pose errors, and everything one
//! seed produced.

use neck_host::metrics::{pose_error, MeanSd};
use neck_sim::neck::Pose;

use crate::rows::Learned;

/// Per-pose errors of one method on one seed.
#[derive(Clone, Debug, Default)]
pub(crate) struct Errors {
    /// Position errors (mm).
    pub(crate) pos: Vec<f64>,
    /// Orientation errors (deg).
    pub(crate) ori: Vec<f64>,
}

impl Errors {
    /// Adds the error of `est` against `truth`.
    pub(crate) fn push(&mut self, est: &Pose, truth: &Pose) {
        let (p, o) = pose_error(est, truth);
        self.pos.push(p);
        self.ori.push(o);
    }

    /// Mean position and orientation error.
    pub(crate) fn mean(&self) -> (f64, f64) {
        (MeanSd::of(&self.pos).mean, MeanSd::of(&self.ori).mean)
    }
}

/// What one seed produced.
#[derive(Clone, Debug, Default)]
pub(crate) struct SeedEvaluation {
    /// (config, static 8-sensor errors, status counts nominal/degraded/unreliable).
    pub(crate) static8: Vec<(Learned, Errors, [usize; 3])>,
    /// (config, dynamic errors, status counts) for the 20-pose configurations.
    pub(crate) dynamic8: Vec<(Learned, Errors, [usize; 3])>,
    /// (config, mask, mean position error, mean orientation error) of single stage-4/5 models.
    pub(crate) singles: Vec<(Learned, u8, f64, f64)>,
    /// The model-based baseline on the static poses.
    pub(crate) base_static: Errors,
    /// The model-based baseline along the trajectory.
    pub(crate) base_dynamic: Errors,
    /// Its Levenberg–Marquardt iterations per static pose.
    pub(crate) base_static_iter: Vec<u32>,
    /// Its static solves that did not converge.
    pub(crate) base_static_fail: usize,
    /// Its iterations per trajectory sample.
    pub(crate) base_dynamic_iter: Vec<u32>,
    /// Its trajectory solves that did not converge.
    pub(crate) base_dynamic_fail: usize,
    /// Range of the λ chosen at stage 2 for the 20-pose polynomial ridge fit.
    pub(crate) lambda: ((f64, f64), (f64, f64)),
}
