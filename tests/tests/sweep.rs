//! The fault-size sweep at reduced size (the full one is `firmware-sim sweep`, docs/detection.md),
//! on every neck design at 300 Hz and at 10 Hz.
//!
//! GIVEN a blob fitted on 20 static poses of a design (two seeds), WHEN step biases of 1, 2 and
//! 4 mm of both signs, drifts of 1 mm/s, freezes and zeros are injected on each sensor during a
//! hold and during a move, THEN the clean stream is never flagged, large steps are isolated
//! at once, and the pose a controller would trust stays close to the clean one.
//!
//! The floors below are what the detector reaches on each design, less a margin: they guard
//! against regressions. Where they are below the goals, docs/detection.md says so
//! and why. (These two onsets per seed lie nearer the workspace's edge than the full sweep's,
//! where the influence test is the least sensitive: `variant` reaches 72 % here against
//! 99.9 % in the full sweep.)

use firmware_sim::fitted::fitted_neck_at;
use firmware_sim::replay::config_at;
use firmware_sim::sweep::{run, run_recorded, Kind, Recording, Sweep, SweepOptions, TRAJECTORY_S};
use neck_sim::design::Design;

fn sweep(design: Design, rate_hz: f64) -> Sweep {
    let opts = SweepOptions {
        seeds: vec![1, 2],
        steps: vec![1.0, 2.0, 4.0],
        onsets: 1,
        ..SweepOptions::full(design, rate_hz)
    };
    run(&opts, config_at(rate_hz).expect("a valid rate"))
}

/// Share of the steps of at least `min_mm` isolated within `samples` of being due (a step that
/// keeps its sensor at a converter's rail is screened as saturated and never due).
fn isolated(s: &Sweep, min_mm: f64, samples: usize) -> f64 {
    let steps: Vec<_> = s
        .cases
        .iter()
        .filter(|c| matches!(c.kind, Kind::Step(v) if v.abs() >= min_mm) && c.due.is_some())
        .collect();
    let k = steps
        .iter()
        .filter(|c| c.latency.is_some_and(|l| l <= samples))
        .count();
    k as f64 / steps.len() as f64
}

/// (design, rate, floor of steps ≥ 2 mm isolated within 10 samples, largest number of cases
/// that may flag another sensor)
const FLOORS: [(Design, f64, f64, usize); 10] = [
    (Design::Default, 300.0, 0.80, 0),
    (Design::Variant, 300.0, 0.65, 0),
    (Design::IncrementalAdc, 300.0, 0.60, 4),
    (Design::WeakTorsion, 300.0, 0.65, 30),
    (Design::Default, 10.0, 0.80, 0),
    (Design::Variant, 10.0, 0.75, 0),
    (Design::IncrementalAdc, 10.0, 0.70, 4),
    (Design::WeakTorsion, 10.0, 0.70, 10),
    (Design::Hysteresis, 300.0, 0.60, 1),
    (Design::Hysteresis, 10.0, 0.65, 1),
];

#[test]
fn every_design_at_both_rates() {
    let mut report = String::new();
    let mut failures = Vec::new();
    for (design, rate, floor, others) in FLOORS {
        let s = sweep(design, rate);
        let share = isolated(&s, 2.0, 10);
        let flagging_others = s.cases.iter().filter(|c| c.other_flagged > 0).count();
        let zero_ok = s
            .cases
            .iter()
            .filter(|c| c.kind == Kind::Zero && c.out_of_range)
            .all(|c| c.latency == Some(0));
        report.push_str(&format!(
            "{design} @ {rate} Hz: steps >= 2 mm within 10 samples {:.1} %, clean flagged {} of {}, cases flagging another sensor {flagging_others}\n",
            100.0 * share,
            s.clean.flagged,
            s.clean.samples
        ));
        if s.clean.flagged != 0 {
            failures.push(format!("{design} @ {rate} Hz: clean stream flagged"));
        }
        if share < floor {
            failures.push(format!("{design} @ {rate} Hz: {share:.3} < {floor}"));
        }
        if flagging_others > others {
            failures.push(format!(
                "{design} @ {rate} Hz: {flagging_others} cases flag another sensor"
            ));
        }
        if !zero_ok {
            failures.push(format!(
                "{design} @ {rate} Hz: a zero out of range not isolated at once"
            ));
        }
    }
    println!("{report}");
    assert!(failures.is_empty(), "{failures:#?}\n{report}");
}

#[test]
fn large_steps_on_the_default_neck_do_not_reach_the_trusted_pose() {
    // THEN, once a 4 mm step is isolated, the trusted pose is as good as the clean one within
    // the factor 2 (the degraded sub-ensemble is a little less accurate).
    let s = sweep(Design::Default, 300.0);
    let clean = s.clean_worst();
    for c in s
        .cases
        .iter()
        .filter(|c| matches!(c.kind, Kind::Step(v) if v.abs() >= 4.0))
    {
        assert!(
            c.trusted_late.0 <= 2.0 * clean.0 && c.trusted_late.1 <= 2.5 * clean.1,
            "l{} {:?}: late {:?} vs clean {:?}",
            c.sensor + 1,
            c.kind,
            c.trusted_late,
            clean
        );
    }
}

/// With one sensor resting at its rail (here reading NaN throughout, which excludes it the
/// same way), faults on the others must still be isolated: the influence test runs on the 21
/// models that do not read it. (design, floor of steps ≥ 2 mm isolated within 10 samples,
/// largest number of cases that may flag another sensor; l5 left out, 300 Hz.)
const LEFT_OUT_FLOORS: [(Design, f64, usize); 5] = [
    (Design::Default, 0.85, 0),
    (Design::Variant, 0.65, 0),
    (Design::IncrementalAdc, 0.55, 2),
    (Design::WeakTorsion, 0.50, 12),
    (Design::Hysteresis, 0.45, 2),
];

#[test]
fn with_a_sensor_left_out_faults_on_the_others_are_isolated() {
    let mut report = String::new();
    let mut failures = Vec::new();
    for (design, floor, others) in LEFT_OUT_FLOORS {
        let opts = SweepOptions {
            seeds: vec![1, 2],
            steps: vec![2.0, 4.0],
            drifts: vec![],
            onsets: 1,
            ..SweepOptions::full(design, 300.0)
        }
        .with_left_out(Some(4));
        let s = run(&opts, config_at(300.0).expect("a valid rate"));
        let share = isolated(&s, 2.0, 10);
        let flagging_others = s.cases.iter().filter(|c| c.other_flagged > 0).count();
        report.push_str(&format!(
            "{design}, l5 left out: steps >= 2 mm within 10 samples {:.1} %, clean flagged {} of {}, cases flagging another sensor {flagging_others}\n",
            100.0 * share,
            s.clean.flagged,
            s.clean.samples
        ));
        if s.clean.flagged != 0 {
            failures.push(format!("{design}: clean stream flagged"));
        }
        if share < floor {
            failures.push(format!("{design}: {share:.3} < {floor}"));
        }
        if flagging_others > others {
            failures.push(format!(
                "{design}: {flagging_others} cases flag another sensor"
            ));
        }
    }
    eprintln!("{report}");
    assert!(failures.is_empty(), "{}\n{report}", failures.join("\n"));
}

/// A fitted neck's clean trajectory as a recording: its delivered readings (ADC counts on the
/// converter sensors) and its poses.
fn recording(b: &firmware_sim::fitted::FittedNeck) -> Recording {
    Recording {
        readings: b.trajectory.iter().map(|s| s.readings).collect(),
        poses: b.trajectory.iter().map(|s| s.true_pose).collect(),
    }
}

#[test]
fn a_recording_sweeps_like_the_simulated_stream_it_came_from() {
    // GIVEN the clean trajectory of a simulated `incremental-adc` neck at 10 Hz (encoder
    // increments and 12-bit ADC counts) and its blob, taken as a recording, WHEN it is swept
    // with sizes in standard deviations of each channel, THEN its clean pass is the design
    // sweep's (the same clean max, with and without each sensor, the same flags), a step of
    // 0.25 sd or more (about 2 mm) is isolated within 10 samples in most due cases, a zero
    // out of range at once, and no clean sample is flagged.
    let rate = 10.0;
    let config = config_at(rate).expect("a valid rate");
    let design = Design::IncrementalAdc;
    let by_design = run(
        &SweepOptions {
            seeds: vec![1],
            steps: vec![2.0],
            drifts: vec![],
            onsets: 1,
            ..SweepOptions::full(design, rate)
        },
        config,
    );
    let b = fitted_neck_at(design.params(), 1, 20, rate, TRAJECTORY_S);
    let set = b.blob.models(std::path::Path::new("m.bin")).unwrap();
    let opts = SweepOptions::recorded("rec.csv".into(), "m.bin".into(), 20, rate);
    let rec = run_recorded(&opts, &set, &recording(&b), config, None);
    assert_eq!(rec.clean_worst(), by_design.clean_worst());
    assert_eq!(rec.without[0].1, by_design.without[0].1);
    assert_eq!(rec.clean.samples, by_design.clean.samples);
    assert_eq!(rec.clean.flagged, 0);
    // 8 sensors x (7 steps and 1 drift of both signs, freeze, zero) x 8 onsets.
    assert_eq!(rec.cases.len(), 8 * 18 * 8);
    let share = isolated(&rec, 0.25, 10);
    assert!(share >= 0.9, "{share}");
    assert!(rec
        .cases
        .iter()
        .filter(|c| c.kind == Kind::Zero && c.out_of_range)
        .all(|c| c.latency == Some(0)));
    let md = rec.markdown();
    assert!(md.contains("| step 0.25 sd |"), "{md}");
    assert!(!md.contains("| goal |"), "the goals are set in mm: {md}");
    // Its headline figures, at its own sizes and without verdicts.
    assert!(md.contains("| figure | measured |"), "{md}");
    assert!(
        md.contains("| steps ≥ 0.25 sd isolated within 10 samples |"),
        "{md}"
    );
    assert!(
        md.contains("| clean recording: samples flagged | 0 of "),
        "{md}"
    );
}
