//! Pose error metrics (Table 1 of the paper: mean ± sd of position and orientation error).

use nalgebra::{Rotation3, Vector3};

/// Position error (mm, Euclidean) and orientation error (deg, angle of the relative rotation
/// between the two attitudes `A = Rz(θz)·Ry(θy)·Rx(θx)`).
pub fn pose_error(est: &[f64; 6], truth: &[f64; 6]) -> (f64, f64) {
    let dp = Vector3::new(est[0] - truth[0], est[1] - truth[1], est[2] - truth[2]).norm();
    (dp, rotation_angle_deg(est, truth))
}

fn rotation(q: &[f64; 6]) -> Rotation3<f64> {
    Rotation3::from_euler_angles(q[3].to_radians(), q[4].to_radians(), q[5].to_radians())
}

/// Angle (deg) of the rotation between the attitudes of two poses.
pub fn rotation_angle_deg(a: &[f64; 6], b: &[f64; 6]) -> f64 {
    (rotation(a).inverse() * rotation(b)).angle().to_degrees()
}

/// Mean and (sample) standard deviation.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct MeanSd {
    /// Mean.
    pub mean: f64,
    /// Standard deviation.
    pub sd: f64,
    /// Number of values.
    pub n: usize,
}

impl MeanSd {
    /// Of a set of values (NaN-free).
    pub fn of(v: &[f64]) -> MeanSd {
        let n = v.len();
        if n == 0 {
            return MeanSd::default();
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        let sd = if n > 1 {
            (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt()
        } else {
            0.0
        };
        MeanSd { mean, sd, n }
    }
}

impl std::fmt::Display for MeanSd {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let p = f.precision().unwrap_or(2);
        write!(f, "{:.p$} ± {:.p$}", self.mean, self.sd)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn orientation_error_is_the_relative_rotation_angle() {
        let a = [0.0, 0.0, 100.0, 10.0, 0.0, 0.0];
        let b = [3.0, 4.0, 100.0, 12.5, 0.0, 0.0];
        let (dp, da) = pose_error(&a, &b);
        assert!((dp - 5.0).abs() < 1e-12);
        assert!((da - 2.5).abs() < 1e-9);
        let c = [0.0, 0.0, 100.0, 10.0, 0.0, 3.0];
        assert!((rotation_angle_deg(&a, &c) - 3.0).abs() < 0.05);
    }
}
