//! Analytical redundancy in sensor units: the readings a pose implies.
//!
//! The static poses of a neck form a low-dimensional family (four shape parameters), so its
//! eight readings are not independent: given the pose of a sub-ensemble, every sensor that
//! sub-ensemble did not exclude must read what that pose implies, within its noise. A
//! forward model, quadratic in the pose and fitted by host-trainer on the calibration poses,
//! gives those readings (standardised, as the ensemble's models read them); its residual
//! per sensor, divided by the spread calibrated on leave-one-out poses of the same stage,
//! is the *parity ratio*. It checks a hypothesis where the pose-space variances cannot:
//! two faults at once, or a group of sensors shifted together, move the pose of a
//! sub-ensemble that reads them along directions its members agree on, but leave the
//! readings of the healthy sensors unexplained.
//!
//! The blob stores the forward model after the influence tables: [`PARITY_ROWS`] rows of
//! six outputs, the 28 quadratic features of the standardised pose (`features.rs` order)
//! for sensors `l1..l6`, then the same for `l7, l8` and four unused zero outputs.

use serde::{Deserialize, Serialize};

use crate::features::{predict_quadratic, N_DOF};
use crate::masks::{FIRST_STAGE, N_SENSORS, N_STAGES};

/// Quadratic features of the six pose components.
pub const PARITY_FEATURES: usize = 28;
/// Coefficient rows of the forward model in a blob: two blocks of [`PARITY_FEATURES`].
pub const PARITY_ROWS: usize = 2 * PARITY_FEATURES;
/// Number of f32 the forward model takes in a blob.
pub const PARITY_COEFFICIENTS: usize = PARITY_ROWS * N_DOF;

/// Calibration of the parity check (in the blob's header).
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Parity {
    /// Centre of the calibration poses (mm, deg): the forward model reads
    /// `u = (q − pose_offset) · pose_inv_scale`.
    pub pose_offset: [f32; N_DOF],
    /// Inverse spread of the calibration poses per component (finite, > 0).
    pub pose_inv_scale: [f32; N_DOF],
    /// Leave-one-out RMS residual of each sensor (standardised units), given the pose of a
    /// sub-ensemble of each stage that does not exclude it (finite, > 0).
    pub sigma: [[f32; N_SENSORS]; N_STAGES],
    /// Detection level in units of `sigma`: the residual a clean reading exceeds with the
    /// blob's false-alarm rate (finite, > 0).
    pub level: f32,
}

impl Parity {
    /// A calibration that never fires (tests, and blobs before it is calibrated).
    pub const fn inert() -> Self {
        Parity {
            pose_offset: [0.0; N_DOF],
            pose_inv_scale: [1.0; N_DOF],
            sigma: [[1.0; N_SENSORS]; N_STAGES],
            level: f32::MAX,
        }
    }

    /// The residual spreads given the pose of a sub-ensemble of `stage` (2..=5; clamped).
    pub fn sigma_of(&self, stage: u8) -> &[f32; N_SENSORS] {
        let s = usize::from(stage.saturating_sub(FIRST_STAGE)).min(N_STAGES - 1);
        self.sigma.get(s).unwrap_or(&[1.0; N_SENSORS])
    }

    /// Whether every number is one the check may use.
    pub fn valid(&self) -> bool {
        let divisor = |x: f32| x.is_finite() && x > 0.0 && (1.0 / x).is_finite();
        self.pose_offset.iter().all(|v| v.is_finite())
            && self.pose_inv_scale.iter().all(|&v| divisor(v))
            && self.sigma.iter().flatten().all(|&v| divisor(v))
            && divisor(self.level)
    }
}

/// What the parity check found for one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Residuals {
    /// Residual of each sensor over its detection level (`|z − ẑ| / (level·σ·spread)`);
    /// 0 for the sensors not checked.
    pub ratio: [f32; N_SENSORS],
    /// The largest ratio (0 when no sensor was checked).
    pub max: f32,
    /// The sensor of the largest ratio (0 when none).
    pub worst: u8,
}

impl Residuals {
    /// Every checked sensor reads what the pose implies.
    pub fn consistent(&self) -> bool {
        self.max <= 1.0
    }
}

/// The standardised readings the forward model implies at `pose`.
pub fn implied(
    rows: &[[f32; N_DOF]; PARITY_ROWS],
    parity: &Parity,
    pose: &[f32; N_DOF],
) -> [f32; N_SENSORS] {
    let mut u = [0.0f32; N_DOF];
    for (((u, &q), &o), &s) in u
        .iter_mut()
        .zip(pose)
        .zip(&parity.pose_offset)
        .zip(&parity.pose_inv_scale)
    {
        *u = (q - o) * s;
    }
    let (a, b) = rows.split_at(PARITY_FEATURES);
    let (Some(a), Some(b)) = (
        a.first_chunk::<PARITY_FEATURES>(),
        b.first_chunk::<PARITY_FEATURES>(),
    ) else {
        return [0.0; N_SENSORS];
    };
    let first = predict_quadratic::<N_DOF, PARITY_FEATURES>(&u, a);
    let second = predict_quadratic::<N_DOF, PARITY_FEATURES>(&u, b);
    let mut z = [0.0f32; N_SENSORS];
    for (slot, v) in z.iter_mut().zip(first.iter().chain(&second)) {
        *slot = *v;
    }
    z
}

/// The parity check of `pose`, the pose of a sub-ensemble of stage `stage`, against the
/// standardised readings `z`, on every sensor outside `skip`. `spread` (≥ 1) widens the
/// level where the models extrapolate beyond the calibration poses.
pub fn check(
    rows: &[[f32; N_DOF]; PARITY_ROWS],
    parity: &Parity,
    z: &[f32; N_SENSORS],
    pose: &[f32; N_DOF],
    stage: u8,
    skip: u8,
    spread: f32,
) -> Residuals {
    let implied = implied(rows, parity, pose);
    let sigma = parity.sigma_of(stage);
    let mut out = Residuals {
        ratio: [0.0; N_SENSORS],
        max: 0.0,
        worst: 0,
    };
    let level = parity.level * spread;
    for (j, (((r, &zj), &ij), &s)) in out
        .ratio
        .iter_mut()
        .zip(z)
        .zip(&implied)
        .zip(sigma)
        .enumerate()
    {
        if skip & (1 << j) != 0 {
            continue;
        }
        *r = libm::fabsf(zj - ij) / (level * s);
        // NaN (a reading the screens let through, which they never do) fails closed.
        if r.is_nan() || *r > out.max {
            out.max = if r.is_nan() { f32::INFINITY } else { *r };
            out.worst = j as u8;
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    fn rows_identity_x() -> [[f32; N_DOF]; PARITY_ROWS] {
        // z_j = u_x for every j (feature 1 is u_0).
        let mut rows = [[0.0f32; N_DOF]; PARITY_ROWS];
        rows[1] = [1.0; N_DOF];
        rows[PARITY_FEATURES + 1] = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0];
        rows
    }

    fn parity() -> Parity {
        Parity {
            pose_offset: [10.0, 0.0, 0.0, 0.0, 0.0, 0.0],
            pose_inv_scale: [0.5; N_DOF],
            sigma: [[0.1; N_SENSORS]; N_STAGES],
            level: 5.0,
        }
    }

    #[test]
    fn implied_readings_follow_the_pose() {
        let z = implied(
            &rows_identity_x(),
            &parity(),
            &[14.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        );
        assert_eq!(z, [2.0; N_SENSORS]);
    }

    #[test]
    fn a_reading_off_by_more_than_its_level_is_the_worst_and_inconsistent() {
        let pose = [14.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut z = [2.0; N_SENSORS];
        let rows = rows_identity_x();
        let clean = check(&rows, &parity(), &z, &pose, 2, 0, 1.0);
        assert!(clean.consistent() && clean.max == 0.0);
        z[5] += 0.6; // 6 σ, level 5 σ
        let r = check(&rows, &parity(), &z, &pose, 2, 0, 1.0);
        assert_eq!(r.worst, 5);
        assert!(!r.consistent());
        assert!((r.ratio[5] - 1.2).abs() < 1e-5);
        // Skipped, or within a widened level: consistent.
        assert!(check(&rows, &parity(), &z, &pose, 2, 1 << 5, 1.0).consistent());
        assert!(check(&rows, &parity(), &z, &pose, 2, 0, 1.5).consistent());
    }

    #[test]
    fn nan_fails_closed_and_inert_never_fires() {
        let rows = rows_identity_x();
        let pose = [14.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        let mut z = [2.0; N_SENSORS];
        z[2] = f32::NAN;
        let r = check(&rows, &parity(), &z, &pose, 3, 0, 1.0);
        assert!(!r.consistent());
        assert_eq!(r.worst, 2);
        z[2] = 1e6;
        assert!(check(&rows, &Parity::inert(), &z, &pose, 3, 0, 1.0).consistent());
        assert!(parity().valid() && Parity::inert().valid());
        let mut bad = parity();
        bad.sigma[1][3] = 0.0;
        assert!(!bad.valid());
    }
}
