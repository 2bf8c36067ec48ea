//! The model-based pose estimator (Deutschmann et al. 2019; Raffin et al. 2021, §2).
//!
//! Readings are mapped to lengths by per-sensor linear maps (paper eqs. 3–4),
//! `l̃_i = a_i·reading_i + b_i`, fitted by least squares on calibration samples against the
//! NOMINAL-geometry lengths (eq. 5) of the tracked poses. The pose then minimises eq. 6,
//! `‖l̃ − l(q)‖²`, by Levenberg–Marquardt with a central-difference Jacobian, started from the
//! previous estimate (first call: the straight rest pose). Because the nominal geometry ignores
//! manufacturing offsets and the sensors are not exactly linear, the estimate is biased —
//! exactly the weakness the paper's learned models remove.

use nalgebra::{DMatrix, DVector, Matrix6, Vector6};
use neck_sim::neck::{Geometry, Pose};
use neck_sim::trajectory::Sample;

/// Result of one model-based estimate.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaselineResult {
    /// Estimated pose (mm, deg).
    pub pose: Pose,
    /// Levenberg–Marquardt iterations used.
    pub iterations: u32,
    /// Whether the step / cost-decrease tolerance was reached.
    pub converged: bool,
}

/// Model-based estimator on the nominal geometry with fitted linear sensor maps.
#[derive(Clone, Debug)]
pub struct ModelBased {
    geometry: Geometry,
    /// Linear maps `length = gain·reading + offset`, per sensor: `[gain, offset]`.
    maps: [[f64; 2]; 8],
    last: Pose,
}

const MAX_ITER: u32 = 100;

impl ModelBased {
    /// Fit the linear sensor maps (least squares per sensor of the nominal lengths of the tracked
    /// poses on the readings) and start at the rest pose of `geometry`.
    pub fn calibrate(geometry: Geometry, calib: &[Sample]) -> ModelBased {
        let mut maps = [[1.0, 0.0]; 8];
        let lens: Vec<[f64; 8]> = calib.iter().map(|s| geometry.lengths(&s.tracked)).collect();
        for (i, m) in maps.iter_mut().enumerate() {
            let n = calib.len() as f64;
            if n < 2.0 {
                break;
            }
            let mx = calib.iter().map(|s| s.readings[i]).sum::<f64>() / n;
            let my = lens.iter().map(|l| l[i]).sum::<f64>() / n;
            let (mut sxy, mut sxx) = (0.0, 0.0);
            for (s, l) in calib.iter().zip(&lens) {
                let dx = s.readings[i] - mx;
                sxy += dx * (l[i] - my);
                sxx += dx * dx;
            }
            if sxx > 0.0 {
                let a = sxy / sxx;
                *m = [a, my - a * mx];
            }
        }
        let last = geometry.rest_pose();
        ModelBased {
            geometry,
            maps,
            last,
        }
    }

    /// The fitted maps `[gain, offset]` (length = gain·reading + offset).
    pub fn maps(&self) -> &[[f64; 2]; 8] {
        &self.maps
    }

    /// Restart from the rest pose on the next estimate.
    pub fn reset(&mut self) {
        self.last = self.geometry.rest_pose();
    }

    /// Estimate from all 8 sensors (warm-started from the previous estimate).
    pub fn estimate(&mut self, readings: &[f64; 8]) -> BaselineResult {
        self.estimate_masked(readings, 0xff)
    }

    /// Estimate using only the sensors whose bit is set in `used` (bit i-1 = sensor li).
    /// Non-finite readings are skipped too. With fewer than 6 sensors the problem is
    /// under-determined; the LM damping then keeps the estimate near the warm start.
    pub fn estimate_masked(&mut self, readings: &[f64; 8], used: u8) -> BaselineResult {
        let idx: Vec<usize> = (0..8)
            .filter(|&i| used >> i & 1 == 1 && readings[i].is_finite())
            .collect();
        if idx.is_empty() {
            return BaselineResult {
                pose: self.last,
                iterations: 0,
                converged: false,
            };
        }
        let target: Vec<f64> = idx
            .iter()
            .map(|&i| self.maps[i][0] * readings[i] + self.maps[i][1])
            .collect();
        let residual = |q: &Vector6<f64>| -> DVector<f64> {
            let l = self.geometry.lengths(&(*q).into());
            DVector::from_iterator(idx.len(), idx.iter().zip(&target).map(|(&i, t)| t - l[i]))
        };
        let mut q = Vector6::from(self.last);
        let mut r = residual(&q);
        let mut cost = r.norm_squared();
        let mut mu = 1e-3;
        let mut iterations = 0;
        let mut converged = false;
        while iterations < MAX_ITER {
            iterations += 1;
            // Jacobian of l(q) by central differences (mm per mm / per deg).
            let mut j = DMatrix::zeros(idx.len(), 6);
            for k in 0..6 {
                const H: f64 = 1e-5;
                let mut qp = q;
                let mut qm = q;
                qp[k] += H;
                qm[k] -= H;
                let lp = self.geometry.lengths(&qp.into());
                let lm = self.geometry.lengths(&qm.into());
                for (row, &i) in idx.iter().enumerate() {
                    j[(row, k)] = (lp[i] - lm[i]) / (2.0 * H);
                }
            }
            let jtj: Matrix6<f64> = (j.transpose() * &j).fixed_view::<6, 6>(0, 0).into();
            let jtr: Vector6<f64> = (j.transpose() * &r).fixed_rows::<6>(0).into();
            if jtr.norm() < 1e-12 {
                converged = true;
                break;
            }
            let mut improved = false;
            for _ in 0..20 {
                let mut a = jtj;
                for d in 0..6 {
                    a[(d, d)] += mu * (jtj[(d, d)] + 1e-9);
                }
                let Some(step) = a.cholesky().map(|c| c.solve(&jtr)) else {
                    mu *= 10.0;
                    continue;
                };
                let qn = q + step;
                let rn = residual(&qn);
                let cn = rn.norm_squared();
                if cn < cost {
                    let rel = (cost - cn) / cost.max(1e-300);
                    q = qn;
                    r = rn;
                    cost = cn;
                    mu = (mu * 0.3).max(1e-12);
                    improved = true;
                    if step.norm() < 1e-9 || rel < 1e-14 {
                        converged = true;
                    }
                    break;
                }
                mu *= 10.0;
            }
            if !improved {
                // No decrease possible: at a (numerical) minimum.
                converged = true;
                break;
            }
            if converged {
                break;
            }
        }
        self.last = q.into();
        BaselineResult {
            pose: self.last,
            iterations,
            converged,
        }
    }
}

#[cfg(test)]
mod tests;
