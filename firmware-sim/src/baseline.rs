//! The model-based pose estimator (Deutschmann et al. 2019; Raffin et al. 2021, §2).
//!
//! Readings are mapped to lengths by per-sensor linear maps (paper eqs. 3–4),
//! `l̃_i = a_i·reading_i + b_i`, fitted by least squares on calibration samples against the
//! NOMINAL-geometry lengths (eq. 5) of the tracked poses. The pose then minimises eq. 6,
//! `‖l̃ − l(q)‖²`, by Levenberg–Marquardt with a central-difference Jacobian, started from the
//! previous estimate (first call: the straight rest pose). Because the nominal geometry ignores
//! manufacturing offsets and the sensors are not exactly linear, the estimate is biased —
//! exactly the weakness the paper's learned models remove.

use crate::neck::{Geometry, Pose};
use crate::trajectory::Sample;
use nalgebra::{DMatrix, DVector, Matrix6, Vector6};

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
        let lens: Vec<[f64; 8]> = calib.iter().map(|s| geometry.lengths(&s.truth)).collect();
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
mod tests {
    use super::*;
    use crate::neck::{Neck, NeckParams};
    use crate::trajectory::{calibration_poses, trajectory};

    /// Mean position error (mm) and mean orientation error (deg, norm of the 3 angles).
    fn errors(est: &[Pose], truth: &[Pose]) -> (f64, f64) {
        let n = est.len() as f64;
        let mut ep = 0.0;
        let mut ea = 0.0;
        for (e, t) in est.iter().zip(truth) {
            ep += ((0..3).map(|k| (e[k] - t[k]).powi(2)).sum::<f64>()).sqrt();
            ea += ((3..6).map(|k| (e[k] - t[k]).powi(2)).sum::<f64>()).sqrt();
        }
        (ep / n, ea / n)
    }

    #[test]
    fn exact_on_nominal_geometry() {
        let mut neck = Neck::new(1);
        let nominal = neck.nominal_geometry().clone();
        // Readings are the nominal lengths themselves, no noise: maps are identity.
        let mut calib = calibration_poses(&mut neck, 30, 1);
        for s in calib.iter_mut() {
            s.truth = s.true_pose;
            s.readings = nominal.lengths(&s.true_pose);
        }
        let mut mb = ModelBased::calibrate(nominal.clone(), &calib);
        let test = calibration_poses(&mut neck, 50, 2);
        let mut worst: f64 = 0.0;
        for s in &test {
            let res = mb.estimate(&nominal.lengths(&s.true_pose));
            assert!(res.converged);
            for k in 0..6 {
                worst = worst.max((res.pose[k] - s.true_pose[k]).abs());
            }
        }
        println!("nominal-geometry worst error {worst:e}");
        assert!(worst < 0.01);
    }

    /// Least-squares second-order polynomial of the 8 readings → pose (45 features).
    fn quad_features(r: &[f64; 8]) -> Vec<f64> {
        let x: Vec<f64> = r.iter().map(|v| (v - 100.0) / 20.0).collect();
        let mut f = vec![1.0];
        f.extend(&x);
        for i in 0..8 {
            for j in i..8 {
                f.push(x[i] * x[j]);
            }
        }
        f
    }

    fn fit_quadratic(calib: &[Sample]) -> DMatrix<f64> {
        let phi = DMatrix::from_fn(calib.len(), 45, |r, c| quad_features(&calib[r].readings)[c]);
        let y = DMatrix::from_fn(calib.len(), 6, |r, c| calib[r].truth[c]);
        phi.svd(true, true).solve(&y, 1e-12).expect("svd solve")
    }

    #[test]
    fn biased_on_perturbed_neck_and_quadratic_fits_better() {
        let mut neck = Neck::new(42);
        let calib = calibration_poses(&mut neck, 200, 11);
        let test = calibration_poses(&mut neck, 200, 12);
        let mut mb = ModelBased::calibrate(neck.nominal_geometry().clone(), &calib);
        let truth: Vec<Pose> = test.iter().map(|s| s.true_pose).collect();
        let est: Vec<Pose> = test.iter().map(|s| mb.estimate(&s.readings).pose).collect();
        let (bp, ba) = errors(&est, &truth);
        let w = fit_quadratic(&calib);
        let qe: Vec<Pose> = test
            .iter()
            .map(|s| {
                let f = DVector::from_vec(quad_features(&s.readings));
                let p = w.transpose() * f;
                [p[0], p[1], p[2], p[3], p[4], p[5]]
            })
            .collect();
        let (qp, qa) = errors(&qe, &truth);
        // Small calibration set as in the paper (20 poses).
        let w20 = fit_quadratic(&calib[..20]);
        let qe20: Vec<Pose> = test
            .iter()
            .map(|s| {
                let p = w20.transpose() * DVector::from_vec(quad_features(&s.readings));
                [p[0], p[1], p[2], p[3], p[4], p[5]]
            })
            .collect();
        let (q20p, q20a) = errors(&qe20, &truth);
        println!(
            "model-based: {bp:.3} mm / {ba:.3} deg; quadratic(200): {qp:.3} mm / {qa:.3} deg; \
             quadratic(20): {q20p:.3} mm / {q20a:.3} deg"
        );
        assert!(bp > 0.3 && bp < 5.0, "baseline bias {bp}");
        assert!(qp < 0.3 * bp && qa < 0.3 * ba);
    }

    #[test]
    fn tracks_trajectory_and_masks() {
        let mut neck = Neck::new(5);
        let calib = calibration_poses(&mut neck, 50, 1);
        let mut mb = ModelBased::calibrate(neck.nominal_geometry().clone(), &calib);
        let tr = trajectory(&mut neck, 3.0, 300.0, 2);
        let mut worst: f64 = 0.0;
        let mut max_it = 0;
        for s in &tr {
            let r = mb.estimate(&s.readings);
            max_it = max_it.max(r.iterations);
            worst = worst.max(
                (0..3)
                    .map(|k| (r.pose[k] - s.true_pose[k]).abs())
                    .fold(0.0, f64::max),
            );
        }
        println!("trajectory worst position error {worst:.3} mm, max LM iterations {max_it}");
        assert!(worst < 8.0);
        // Dropping two sensors (6 left) still gives a pose of similar quality.
        let est: Vec<Pose> = calib
            .iter()
            .map(|s| {
                mb.reset();
                mb.estimate_masked(&s.readings, 0b1111_1100).pose
            })
            .collect();
        let truth: Vec<Pose> = calib.iter().map(|s| s.true_pose).collect();
        let (ep, ea) = errors(&est, &truth);
        println!("6 sensors: {ep:.3} mm / {ea:.3} deg");
        assert!(ep < 10.0 && ea < 10.0);
        // A variant geometry works too.
        let params = NeckParams {
            rest_height: 120.0,
            tendon_base_radius: 60.0,
            tendon_top_radius: 55.0,
            tendon_skew_deg: 15.0,
            ..NeckParams::default()
        };
        let mut neck = Neck::with_params(params, 3);
        let calib = calibration_poses(&mut neck, 50, 1);
        let mut mb = ModelBased::calibrate(neck.nominal_geometry().clone(), &calib);
        let est: Vec<Pose> = calib
            .iter()
            .map(|s| mb.estimate(&s.readings).pose)
            .collect();
        let truth: Vec<Pose> = calib.iter().map(|s| s.true_pose).collect();
        let (ep, ea) = errors(&est, &truth);
        println!("variant geometry: {ep:.3} mm / {ea:.3} deg");
        assert!(ep < 5.0 && ea < 5.0);
    }
}
