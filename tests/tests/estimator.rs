//! The estimator's run-time behaviour, sample by sample: latching, events, the reset counter,
//! stale and invalid inputs, more faults than can be handled, cost as faults accumulate.

use estimator_core::{Estimator, Event, FaultKind, ModelSet, Status};
use firmware_sim::stream::Stream;
use neck_pose_tests::fixture;
use neck_sim::faults::{Fault, FaultMode as Inject};

fn models() -> ModelSet<'static> {
    ModelSet::from_bytes(fixture().blob.bytes()).expect("valid blob")
}

fn stream(faults: &[Fault]) -> Vec<[f32; 8]> {
    let s = Stream::from_samples(
        &fixture().sim.trajectory,
        faults,
        &fixture().sim.neck.units(),
        3,
    );
    s.readings.iter().map(|r| r.map(|v| v as f32)).collect()
}

fn drain(e: &mut Estimator) -> Vec<Event> {
    std::iter::from_fn(|| e.pop_event()).collect()
}

#[test]
fn a_slack_tendon_raises_one_event_and_one_reset_then_stays_latched() {
    let set = models();
    let mut est = Estimator::new(&set);
    let readings = stream(&[Fault::new(0, Inject::Zero, 2.0)]);
    let onset = 600;
    let mut resets_before = 0;
    for (i, r) in readings.iter().enumerate() {
        let e = est.step(r);
        if i == onset - 1 {
            resets_before = e.reset_count;
            assert!(drain(&mut est).is_empty(), "no event on a clean stream");
        }
        if i == onset {
            assert_eq!(
                e.reset_count,
                resets_before + 1,
                "the set of sensors in use changed once"
            );
            assert_eq!(
                drain(&mut est),
                vec![Event::Fault {
                    sample: onset as u32,
                    sensor: 0,
                    kind: FaultKind::Invalid,
                    stage: 2
                }]
            );
        }
        if i > onset {
            assert_eq!(e.faulty, 1, "sample {i}");
            assert_eq!(
                e.reset_count,
                resets_before + 1,
                "sample {i}: no further reset"
            );
        }
    }
    assert!(
        drain(&mut est).is_empty(),
        "latched: no re-admission while it reads 0"
    );
    assert_eq!(est.latched(), 1);
}

#[test]
fn steps_get_cheaper_as_faults_accumulate() {
    let set = models();
    let mut est = Estimator::new(&set);
    let r = stream(&[])[100];
    let nominal = est.step(&r).evaluations;
    assert_eq!(nominal, 28, "nominal: the 28 stage-2 models");
    let mut cost = vec![nominal];
    let mut x = r;
    for s in [2, 5, 0, 7] {
        x[s] = f32::NAN;
        let e = est.step(&x);
        assert_eq!(e.status, Status::Degraded);
        cost.push(e.evaluations);
    }
    // 1 latched: H = F at stage 2 (7 models) and the influence test's 21 stage-3 models that
    // do not read it; then the verification sub-ensemble of F at stage |F|+1 only.
    assert!(cost.windows(2).all(|w| w[1] <= w[0]), "{cost:?}");
    assert_eq!(
        *cost.last().unwrap(),
        4,
        "four latched: the 4 stage-5 models masking them"
    );
}

#[test]
fn five_failed_sensors_are_unreliable_but_finite_and_flagged() {
    let set = models();
    let mut est = Estimator::new(&set);
    let mut r = stream(&[])[200];
    for s in [0, 1, 2, 3, 4] {
        r[s] = f32::NAN;
    }
    let e = est.step(&r);
    assert_eq!(e.status, Status::Unreliable);
    assert_eq!(e.faulty & 0b11111, 0b11111);
    assert!(e.pose.iter().chain(&e.std).all(|v| v.is_finite()));
    assert!(drain(&mut est)
        .iter()
        .any(|ev| matches!(ev, Event::Unreliable { entered: true, .. })));
    // WHEN the sensors come back THEN each is re-admitted after 1 s of valid, moving
    // readings, and the estimate is valid again once enough of them are back
    let clean = stream(&[]);
    let back = (202..clean.len()).find(|&i| est.step(&clean[i]).status != Status::Unreliable);
    let back = back.expect("recovers") - 202;
    assert!(
        (290..=310).contains(&back),
        "valid again after {back} samples"
    );
    assert!(drain(&mut est)
        .iter()
        .any(|ev| matches!(ev, Event::Unreliable { entered: false, .. })));
}

#[test]
fn a_reading_far_outside_the_calibrated_range_is_invalid_at_once() {
    let set = models();
    let mut est = Estimator::new(&set);
    let mut r = stream(&[])[50];
    est.step(&r);
    let h = set.header();
    r[6] = h.range_hi[6] + 3.0 * (h.range_hi[6] - h.range_lo[6]);
    let e = est.step(&r);
    assert_eq!((e.faulty, e.invalid), (1 << 6, 1 << 6));
    r[6] = f32::INFINITY;
    assert_eq!(est.step(&r).invalid, 1 << 6);
}

#[test]
fn a_stuck_reading_is_stale_only_while_the_others_move() {
    let set = models();
    // WHEN every reading repeats exactly (the neck holds still and the bus repeats a frame)
    let mut est = Estimator::new(&set);
    let r = stream(&[])[10];
    for _ in 0..200 {
        assert_eq!(est.step(&r).faulty, 0, "nothing moves: nothing is stale");
    }
    // WHEN only l4 repeats while the others keep changing
    let mut est = Estimator::new(&set);
    let frozen = stream(&[Fault::new(3, Inject::Freeze, 1.0)]);
    let mut stale_at = None;
    for (i, r) in frozen.iter().enumerate() {
        let e = est.step(r);
        if e.stale != 0 && stale_at.is_none() {
            stale_at = Some(i);
            assert_eq!(e.stale, 1 << 3);
        }
    }
    // THEN it is flagged stale 150 samples (0.5 s, the default) after it froze, unless the
    // variance test caught it first
    assert!(stale_at.is_some_and(|i| i <= 300 + 150), "{stale_at:?}");
}

#[test]
fn reset_forgets_faults_and_history() {
    let set = models();
    let mut est = Estimator::new(&set);
    let mut r = stream(&[])[5];
    r[1] = f32::NAN;
    est.step(&r);
    assert_eq!(est.latched(), 0b10);
    est.reset();
    assert_eq!(est.latched(), 0);
    assert_eq!(est.pop_event(), None);
    assert_eq!(est.step(&stream(&[])[6]).sample, 0);
}

/// Trusted (nominal or degraded) pose errors of a stream, per sample (`None` where
/// unreliable), and the sample at which `sensor` was first flagged after `onset`.
fn run_trusted(
    faults: &[Fault],
    sensor: usize,
    onset: usize,
) -> (Vec<Option<(f64, f64)>>, Option<usize>) {
    let set = models();
    let mut est = Estimator::new(&set);
    let s = Stream::from_samples(
        &fixture().sim.trajectory,
        faults,
        &fixture().sim.neck.units(),
        3,
    );
    let mut flagged = None;
    let errors = s
        .readings
        .iter()
        .zip(&s.true_pose)
        .enumerate()
        .map(|(i, (r, truth))| {
            let e = est.step(&r.map(|v| v as f32));
            if i >= onset && flagged.is_none() && e.faulty & (1 << sensor) != 0 {
                flagged = Some(i);
            }
            (e.status != Status::Unreliable)
                .then(|| neck_host::metrics::pose_error(&e.pose.map(f64::from), truth))
        })
        .collect();
    (errors, flagged)
}

#[test]
fn with_one_sensor_out_a_bias_on_another_is_isolated_and_the_pose_stays_good() {
    // l5 delivers no number from the start (as a sensor resting at its rail is excluded);
    // a 1.5 mm bias appears on l1 at 4 s. The influence test on the 21 models that do not
    // read l5 must isolate it within 10 samples, and from 0.5 s after the onset the pose a
    // controller trusts must be within twice the worst trusted error of the same stream
    // without the bias (the goals for a single fault).
    let onset_s = 4.0;
    let onset = (onset_s * 300.0) as usize;
    let out = Fault::new(4, Inject::Nan, 0.0);
    let (clean, clean_flag) = run_trusted(&[out], 0, 0);
    assert_eq!(
        clean_flag, None,
        "l1 flagged on the stream without its bias"
    );
    assert!(
        clean.iter().all(Option::is_some),
        "unreliable without a second fault"
    );
    let bias = Fault::new(0, Inject::Bias(1.5), onset_s);
    let (faulty, flagged) = run_trusted(&[out, bias], 0, onset);
    let latency = flagged.expect("l1 isolated") - onset;
    assert!(latency <= 10, "isolated {latency} samples after the onset");
    let max = |v: &[Option<(f64, f64)>]| {
        v.iter()
            .flatten()
            .fold((0.0f64, 0.0f64), |a, e| (a.0.max(e.0), a.1.max(e.1)))
    };
    let (cp, co) = max(&clean);
    let (fp, fo) = max(&faulty[onset + 150..]);
    assert!(
        fp <= 2.0 * cp && fo <= 2.0 * co,
        "trusted error from 0.5 s after the onset {fp:.2} mm / {fo:.2}°, clean max {cp:.2} mm / {co:.2}°"
    );
}

#[test]
fn a_search_that_finds_nothing_consistent_carries_on_over_the_next_steps() {
    let set = models();
    let h = set.header().clone();
    let base = stream(&[])[100];
    // Offsets of all sensors at once (each −1, ½ or 1 times a fraction of its calibrated
    // range), until one leaves every stage-2 and stage-3 sub-ensemble inconsistent (the
    // host-check image's worst case is found the same way).
    let patterns: Vec<[f32; 8]> = (0..6561u32)
        .map(|mut n| {
            let mut p = [0.0f32; 8];
            for v in p.iter_mut() {
                *v = [-1.0, 0.5, 1.0][(n % 3) as usize];
                n /= 3;
            }
            p
        })
        .collect();
    let mut found = None;
    'search: for k in 1..=10 {
        for pattern in &patterns {
            let mut r = base;
            for (i, v) in r.iter_mut().enumerate() {
                *v += pattern[i] * 0.02 * k as f32 * (h.range_hi[i] - h.range_lo[i]);
            }
            let mut est = Estimator::new(&set);
            if est.step(&r).search_stage == 4 {
                found = Some(r);
                break 'search;
            }
        }
    }
    let r = found.expect("a reading whose search goes past stage 3");
    let mut est = Estimator::new(&set);
    let steps: Vec<_> = (0..4).map(|_| est.step(&r)).collect();
    // Stage 3 on the first step, nothing consistent: `unreliable` while the search carries on
    // at stage 4 on the second step, where several sub-ensembles are consistent and none
    // stands out. The disagreement of stage 2 is far beyond what one sensor explains (the
    // influence test's alarm), so no one to blame is not a pose to trust: still unreliable,
    // and so on every step while the condition persists.
    let stages: Vec<u8> = steps.iter().map(|e| e.search_stage).collect();
    assert_eq!(stages, [4, 0, 4, 0], "{steps:?}");
    let status: Vec<Status> = steps.iter().map(|e| e.status).collect();
    assert_eq!(status, [Status::Unreliable; 4], "{steps:?}");
    for e in &steps {
        assert_eq!(e.faulty, 0, "{e:?}");
        assert!(e.pose.iter().all(|v| v.is_finite()));
    }
    // Settled, the same verdict and pose as the second step.
    let settled = Estimator::new(&set).settle(&r);
    assert_eq!(
        (settled.status, settled.pose, settled.search_stage),
        (Status::Unreliable, steps[1].pose, 0)
    );
    // 28 stage-2 models on every step, then the 56 of stage 3 or the 70 of stage 4.
    let cost: Vec<u16> = steps.iter().map(|e| e.evaluations).collect();
    assert_eq!(cost, [28 + 56, 28 + 70, 28 + 56, 28 + 70]);
    assert!(cost
        .iter()
        .all(|&c| c <= estimator_core::MAX_STEP_EVALUATIONS));
}
