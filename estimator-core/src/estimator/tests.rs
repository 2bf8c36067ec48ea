//! The estimator on synthetic blobs, through its public API: nominal on consistent readings,
//! a biased sensor isolated and latched, a NaN invalid and isolated, too many faults
//! unreliable, re-admission, and statistics that overflow failing closed.

use super::*;
use crate::features::ModelKind;
use crate::testkit::{biased, blob, close, coefficients, header, pose, readings, Blob};

fn events(est: &mut Estimator<'_, '_>) -> Vec<Event> {
    core::iter::from_fn(|| est.pop_event()).collect()
}

#[test]
fn consistent_readings_are_nominal_and_exact() {
    for kind in [ModelKind::Linear, ModelKind::Quadratic] {
        let b = blob(kind);
        let set = b.set();
        let mut est = Estimator::new(&set);
        for k in 0..20 {
            let p = -1.0 + 0.1 * k as f32;
            let e = est.step(&readings(p));
            assert_eq!(e.status, Status::Nominal, "{kind:?} {p}: {e:?}");
            assert_eq!((e.faulty, e.invalid, e.stale, e.saturated), (0, 0, 0, 0));
            assert_eq!((e.stage, e.sample, e.evaluations), (2, k, 28));
            assert!(close(&e.pose, &pose(p), 1e-4), "{:?}", e.pose);
            assert!(e.test_ratio.iter().all(|&r| r <= 1e-3));
            // std: no spread, only the blob's accuracy (0.01).
            assert!(
                e.std.iter().all(|&s| (s - 0.01).abs() < 1e-4),
                "{:?}",
                e.std
            );
        }
        assert_eq!(events(&mut est), []);
        assert_eq!(est.latched(), 0);
    }
}

#[test]
fn a_biased_sensor_is_isolated_latched_and_the_pose_stays_exact() {
    let b = blob(ModelKind::Linear);
    let set = b.set();
    let mut est = Estimator::new(&set);
    est.step(&readings(0.0));
    let e = est.step(&biased(0.1, 4, 1.0));
    assert_eq!(e.status, Status::Degraded, "{e:?}");
    assert_eq!((e.faulty, e.invalid, e.stage), (1 << 4, 0, 2));
    assert!(close(&e.pose, &pose(0.1), 1e-4), "{:?}", e.pose);
    assert_eq!(
        events(&mut est),
        [Event::Fault {
            sample: 1,
            sensor: 4,
            kind: FaultKind::Inconsistent,
            stage: 2
        }]
    );
    assert_eq!(est.latched(), 1 << 4);
    // Latched: the next samples use the 7 models that do not read l5 (the re-admission check
    // evaluates the other stage-2 models and finds l5 still inconsistent).
    let e = est.step(&biased(0.2, 4, 1.0));
    assert_eq!((e.status, e.faulty), (Status::Degraded, 1 << 4));
    assert_eq!(est.latched(), 1 << 4);
    assert!(close(&e.pose, &pose(0.2), 1e-4));
}

#[test]
fn a_nan_reading_is_invalid_and_isolated() {
    let b = blob(ModelKind::Quadratic);
    let set = b.set();
    let mut est = Estimator::new(&set);
    let mut r = readings(0.3);
    r[2] = f32::NAN;
    let e = est.step(&r);
    assert_eq!(e.status, Status::Degraded, "{e:?}");
    assert_eq!((e.faulty, e.invalid), (1 << 2, 1 << 2));
    assert!(close(&e.pose, &pose(0.3), 1e-4), "{:?}", e.pose);
    assert_eq!(
        events(&mut est),
        [Event::Fault {
            sample: 0,
            sensor: 2,
            kind: FaultKind::Invalid,
            stage: 2
        }]
    );
    // Far outside the calibrated range is invalid too.
    let mut r = readings(0.3);
    r[6] = 1e6;
    assert_eq!(est.step(&r).invalid, 1 << 6);
}

#[test]
fn too_many_faults_make_the_estimate_unreliable() {
    let b = blob(ModelKind::Linear);
    let set = b.set();
    let mut est = Estimator::new(&set);
    let mut r = readings(0.0);
    for s in [0, 1, 3, 5, 6] {
        r[s] = f32::NAN;
    }
    let e = est.step(&r);
    assert_eq!(e.status, Status::Unreliable, "{e:?}");
    assert_eq!(e.invalid, 0b110_1011);
    assert!(e.pose.iter().all(|v| v.is_finite()));
    let ev = events(&mut est);
    assert_eq!(ev.len(), 6, "{ev:?}");
    assert_eq!(
        ev.last(),
        Some(&Event::Unreliable {
            sample: 0,
            entered: true
        })
    );
    // Five different biases and nothing invalid: no sub-ensemble is consistent.
    let mut est = Estimator::new(&set);
    let mut r = readings(0.0);
    for (k, s) in [0usize, 2, 3, 5, 7].into_iter().enumerate() {
        r[s] = biased(0.0, s, 0.5 * (k + 1) as f32)[s];
    }
    assert_eq!(est.step(&r).status, Status::Unreliable);
}

#[test]
fn a_sensor_consistent_again_is_readmitted() {
    let b = blob(ModelKind::Linear);
    let set = b.set();
    let config = Config::default().with_readmit_s(0.01).unwrap(); // 3 samples
    let mut est = Estimator::with_config(&set, config);
    est.step(&biased(0.0, 1, 1.0));
    assert_eq!(est.latched(), 1 << 1);
    let mut readmitted = None;
    for k in 1..10 {
        est.step(&readings(0.01 * k as f32));
        if est.latched() == 0 {
            readmitted = Some(k);
            break;
        }
    }
    assert_eq!(readmitted, Some(3));
    let ev = events(&mut est);
    assert_eq!(
        ev.last(),
        Some(&Event::Readmitted {
            sample: 3,
            sensor: 1
        })
    );
    let e = est.step(&readings(0.5));
    assert_eq!((e.status, e.faulty), (Status::Nominal, 0));
}

#[test]
fn statistics_that_overflow_fail_closed() {
    // Finite coefficients whose predictions overflow f32: never a trusted estimate.
    let kind = ModelKind::Linear;
    let coef = vec![3e38f32; coefficients(kind).len()];
    let b = Blob::encode(&header(kind), &coef);
    let set = b.set();
    let mut est = Estimator::new(&set);
    let e = est.step(&readings(0.9));
    assert_eq!(e.status, Status::Unreliable, "{e:?}");
    assert!(e.pose.iter().all(|v| v.is_finite()));
    assert!(e.std.iter().all(|v| v.is_finite()));
}

#[test]
fn the_accuracy_of_a_number_that_is_no_stage_is_infinite() {
    let h = header(ModelKind::Linear);
    for stage in 2..=5u8 {
        assert_eq!(accuracy(&h, stage), [0.01; N_DOF]);
    }
    for stage in [0u8, 1, 6, u8::MAX] {
        assert_eq!(accuracy(&h, stage), [f32::INFINITY; N_DOF], "{stage}");
    }
}
