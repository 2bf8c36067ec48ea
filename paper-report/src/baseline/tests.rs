//! The model-based baseline: exact on the nominal geometry, biased on a perturbed neck,
//! tracking a trajectory.

use super::*;
use neck_sim::neck::{Neck, NeckParams};
use neck_sim::trajectory::{calibration_poses, trajectory};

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
        s.tracked = s.true_pose;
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
    let y = DMatrix::from_fn(calib.len(), 6, |r, c| calib[r].tracked[c]);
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
