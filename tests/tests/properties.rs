//! Properties of `Estimator::step` (proptest) on blobs fitted by host-trainer:
//! finite readings give a finite pose and std or status `Unreliable`; std ≥ 0; clean readings
//! from the calibration distribution raise no flag; a single zero or NaN flags that sensor and
//! only it; a step is deterministic to the bit.

mod common;

use common::{fixture, linear, quadratic};
use estimator_core::{Estimate, Estimator, ModelSet, Status, MAX_STEP_EVALUATIONS};
use proptest::prelude::*;
use proptest::test_runner::Config as PtConfig;

/// Every field of an estimate as bits, so that NaN compares equal to itself.
fn bits(e: &Estimate) -> Vec<u32> {
    let mut v: Vec<u32> = e
        .pose
        .iter()
        .chain(&e.std)
        .chain(&e.test_ratio)
        .chain(&e.hypothesis_score)
        .map(|x| x.to_bits())
        .collect();
    v.extend([
        u32::from(e.faulty),
        u32::from(e.invalid),
        u32::from(e.stale),
        u32::from(e.stage),
        e.status as u32,
        e.reset_count,
        e.sample,
        u32::from(e.evaluations),
    ]);
    v
}

fn set(linear_blob: bool) -> ModelSet<'static> {
    if linear_blob {
        linear()
    } else {
        quadratic()
    }
}

/// One reading: anything finite, a plausible value near the calibrated range, or a real one.
fn finite_reading() -> impl Strategy<Value = f32> {
    prop_oneof![
        any::<f32>().prop_filter("finite", |v| v.is_finite()),
        -1e6f32..1e6,
        40.0f32..260.0,
    ]
}

/// Readings of one step: fully arbitrary finite ones, or a real sample with a few sensors
/// replaced by arbitrary finite values.
fn finite_readings() -> impl Strategy<Value = [f32; 8]> {
    let n = fixture().trajectory.len();
    prop_oneof![
        prop::array::uniform8(finite_reading()),
        (
            0..n,
            prop::collection::vec((0usize..8, finite_reading()), 0..4)
        )
            .prop_map(|(i, edits)| {
                let mut r = fixture().trajectory[i];
                for (s, v) in edits {
                    r[s] = v;
                }
                r
            }),
    ]
}

/// A start index and length of a window of the clean trajectory, leaving 30 samples after it.
fn window(max_len: usize) -> impl Strategy<Value = (usize, usize)> {
    let n = fixture().trajectory.len();
    (0..n - max_len - 30, 1..max_len)
}

/// Held-out static poses from the calibration distribution: every reading inside the range
/// the blob was calibrated on. (Outside it the quadratic models extrapolate: see
/// docs/reliability.md.)
fn inside_poses() -> &'static [[f32; 8]] {
    static P: std::sync::OnceLock<Vec<[f32; 8]>> = std::sync::OnceLock::new();
    P.get_or_init(|| {
        let set = quadratic();
        let h = set.header();
        let p: Vec<[f32; 8]> = fixture()
            .test_poses
            .iter()
            .filter(|r| (0..8).all(|i| r[i] >= h.range_lo[i] && r[i] <= h.range_hi[i]))
            .copied()
            .collect();
        assert!(
            p.len() >= 30,
            "only {} held-out poses inside the calibrated range",
            p.len()
        );
        p
    })
}

proptest! {
    #![proptest_config(PtConfig { cases: 256, ..PtConfig::default() })]

    #[test]
    fn finite_readings_give_a_finite_pose_and_nonnegative_std_or_unreliable(
        linear_blob in any::<bool>(),
        steps in prop::collection::vec(finite_readings(), 1..24),
    ) {
        let set = set(linear_blob);
        let mut est = Estimator::new(&set);
        for r in &steps {
            let e = est.step(r);
            let finite = e.pose.iter().chain(&e.std).all(|v| v.is_finite());
            prop_assert!(finite || e.status == Status::Unreliable,
                "readings {r:?}: pose {:?} std {:?} status {:?}", e.pose, e.std, e.status);
            prop_assert!(e.std.iter().all(|s| s.is_nan() || *s >= 0.0), "negative std {:?}", e.std);
            prop_assert!((2..=5).contains(&e.stage));
            prop_assert_eq!(e.invalid & !e.faulty, 0);
            // A bounded step: never the whole search at once.
            prop_assert!(e.evaluations <= MAX_STEP_EVALUATIONS, "{} models", e.evaluations);
            prop_assert!(e.search_stage == 0 || e.status != Status::Degraded);
        }
    }

    #[test]
    fn std_is_nonnegative_for_any_bit_pattern(
        steps in prop::collection::vec(prop::array::uniform8(any::<u32>()), 1..16),
    ) {
        let set = quadratic();
        let mut est = Estimator::new(&set);
        for r in &steps {
            let r = r.map(f32::from_bits);
            let e = est.step(&r);
            prop_assert!(e.std.iter().all(|s| s.is_nan() || *s >= 0.0), "negative std {:?}", e.std);
            prop_assert!(
                e.pose.iter().chain(&e.std).all(|v| v.is_finite()) || e.status == Status::Unreliable,
                "readings {r:?}: {e:?}"
            );
        }
    }

    #[test]
    fn clean_trajectory_raises_no_flag((start, len) in window(600), linear_blob in any::<bool>()) {
        let set = set(linear_blob);
        let mut est = Estimator::new(&set);
        for (k, r) in fixture().trajectory[start..start + len].iter().enumerate() {
            let e = est.step(r);
            prop_assert_eq!(e.faulty, 0, "sample {} of the window at {}: {:?}", k, start, e);
            prop_assert_eq!(e.status, Status::Nominal);
        }
    }

    #[test]
    fn held_out_static_poses_raise_no_flag(
        poses in prop::collection::vec(0..inside_poses().len(), 1..8),
        linear_blob in any::<bool>(),
    ) {
        let set = set(linear_blob);
        for &p in &poses {
            let e = Estimator::new(&set).step(&inside_poses()[p]);
            prop_assert_eq!(e.faulty, 0, "held-out pose {}: {:?}", p, e);
            prop_assert_eq!(e.status, Status::Nominal);
        }
    }

    #[test]
    fn a_single_zero_or_nan_flags_that_sensor_and_only_it(
        (start, len) in window(60),
        sensor in 0usize..8,
        nan in any::<bool>(),
        linear_blob in any::<bool>(),
    ) {
        let set = set(linear_blob);
        let mut est = Estimator::new(&set);
        let bad = if nan { f32::NAN } else { 0.0 };
        // A clean run-up, then the fault on the next samples.
        for r in &fixture().trajectory[start..start + len] {
            est.step(r);
        }
        for r in &fixture().trajectory[start + len..start + len + 30] {
            let mut r = *r;
            r[sensor] = bad;
            let e = est.step(&r);
            prop_assert_eq!(e.faulty, 1 << sensor, "l{} = {}: {:?}", sensor + 1, bad, e);
            prop_assert_eq!(e.invalid, 1 << sensor);
            prop_assert_eq!(e.status, Status::Degraded);
            prop_assert!(e.pose.iter().chain(&e.std).all(|v| v.is_finite()));
        }
    }

    #[test]
    fn a_single_zero_or_nan_on_a_static_pose_flags_only_that_sensor(
        pose in 0..inside_poses().len(),
        sensor in 0usize..8,
        nan in any::<bool>(),
        linear_blob in any::<bool>(),
    ) {
        let set = set(linear_blob);
        let mut r = inside_poses()[pose];
        r[sensor] = if nan { f32::NAN } else { 0.0 };
        let e = Estimator::new(&set).step(&r);
        prop_assert_eq!(e.faulty, 1 << sensor, "{:?}", e);
        prop_assert_eq!(e.status, Status::Degraded);
    }

    #[test]
    fn step_is_deterministic_to_the_bit(
        steps in prop::collection::vec(
            prop_oneof![finite_readings(), prop::array::uniform8(any::<u32>()).prop_map(|b| b.map(f32::from_bits))],
            1..40,
        ),
        linear_blob in any::<bool>(),
    ) {
        // Two estimators on two model sets read from two copies of the blob.
        let a_set = set(linear_blob);
        let copy = neck_host::BlobBuf::new(if linear_blob { fixture().linear.bytes() } else { fixture().quadratic.bytes() });
        let b_set = ModelSet::from_bytes(copy.bytes()).expect("valid");
        let mut a = Estimator::new(&a_set);
        let mut b = Estimator::new(&b_set);
        for r in &steps {
            let (ea, eb) = (a.step(r), b.step(r));
            prop_assert_eq!(bits(&ea), bits(&eb));
            prop_assert_eq!(a.pop_event(), b.pop_event());
        }
        // And after a reset, the same sequence gives the same bits again.
        let first: Vec<Vec<u32>> = { let mut c = Estimator::new(&a_set); steps.iter().map(|r| bits(&c.step(r))).collect() };
        a.reset();
        let again: Vec<Vec<u32>> = steps.iter().map(|r| bits(&a.step(r))).collect();
        prop_assert_eq!(first, again);
    }
}

/// Not sampled: every held-out pose inside the calibrated range, every sensor, zero and NaN.
#[test]
fn every_single_zero_or_nan_on_every_inside_pose_is_isolated() {
    for (name, set) in [("quadratic", quadratic()), ("linear", linear())] {
        for (p, pose) in inside_poses().iter().enumerate() {
            for sensor in 0..8 {
                for bad in [0.0, f32::NAN] {
                    let mut r = *pose;
                    r[sensor] = bad;
                    let e = Estimator::new(&set).step(&r);
                    assert_eq!(
                        (e.faulty, e.status),
                        (1 << sensor, Status::Degraded),
                        "{name}, pose {p}, l{} = {bad}: {e:?}",
                        sensor + 1
                    );
                }
            }
        }
    }
}
