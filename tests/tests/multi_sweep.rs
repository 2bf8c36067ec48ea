//! The multi-fault sweep (`firmware-sim sweep --faults pairs|triples|groups`) at
//! reduced size: what a user reading its figures relies on.
//!
//! GIVEN a blob fitted on 200 poses of the default design (one seed, 300 Hz), WHEN steps of 2
//! and 4 mm go on three pairs of sensors and a bias beside a hard fault on one of them, and a
//! common offset and gain error on the design's converter group, THEN the clean max with a set
//! left out is never better than the clean max in both position and orientation, a case's
//! latency and its `isolated` say the same, and the summary's bound is 2 × max(clean max,
//! clean max with the set left out), counted and named as stated (a hand-made case).

use std::collections::BTreeMap;
use std::sync::Mutex;

use estimator_core::SensorSet;
use firmware_sim::replay::config_at;
use firmware_sim::sweep::{
    run_sets, CleanStats, Family, Faults, SetFault, SetOptions, SetResult, SetSizes, SetSweep,
    BOUND_FACTOR, LATE_S, SET_COLUMNS,
};
use neck_sim::design::Design;
use neck_sim::faults::FaultMode;

const RATE_HZ: f64 = 300.0;

/// The reduced sweep of `faults` on the default design: seed 1, 200 poses, one onset during a
/// hold and one during a move, sensors l1, l4 and l6 (pairs: l1,l4, l1,l6 and l4,l6).
fn reduced(faults: Faults) -> SetSweep {
    let mut opts = SetOptions::new(Design::Default, RATE_HZ, faults);
    opts.sweep.seeds = vec![1];
    opts.sweep.train_rows = 200;
    opts.sweep.onsets = 1;
    opts.sweep.sensors = vec![0, 3, 5];
    opts.sizes = SetSizes {
        steps: vec![2.0, 4.0],
        drifts: Vec::new(),
        offsets: vec![2.0],
        gains: vec![0.02],
        ..SetSizes::default()
    };
    // The progress starts at 0 of the sweep's work and reaches all of it (workers report in
    // any order).
    let seen = Mutex::new(Vec::new());
    let cb = |done: u64, total: u64| seen.lock().expect("not poisoned").push((done, total));
    let sweep = run_sets(&opts, config_at(RATE_HZ).expect("a valid rate"), Some(&cb));
    let seen = seen.into_inner().expect("not poisoned");
    let work = opts.work();
    assert_eq!(seen.first(), Some(&(0, work)), "{faults:?}");
    assert_eq!(seen.iter().map(|s| s.0).max(), Some(work), "{faults:?}");
    assert!(seen.iter().all(|s| s.1 == work), "{seen:?}");
    sweep
}

#[test]
fn a_reduced_pair_and_group_sweep_reports_consistent_figures() {
    let pairs = reduced(Faults::Pairs);
    let mut groups = reduced(Faults::Groups);
    // Three pairs × 2 sizes × 4 sign patterns, and 6 ordered pairs × 3 hard faults × 2 signs,
    // at 2 onsets; the group's offset and gain, both signs, at 2 onsets.
    assert_eq!(pairs.cases.len(), 2 * (3 * 2 * 4 + 6 * 3 * 2));
    assert_eq!(groups.cases.len(), 2 * 4);
    // The groups ran only on the swept sensors of the design's converter (l5..l8): l6.
    assert!(groups
        .cases
        .iter()
        .all(|c| c.fault.sensors.to_string() == "l6"));
    groups.cases.extend(pairs.cases.iter().cloned());

    // Each set was left out once per seed: the three pairs and the group's l6.
    assert_eq!(pairs.left_out.len(), 3);
    for (&(seed, set), lo) in pairs.left_out.iter().chain(&groups.left_out) {
        let clean = pairs.clean_of(seed);
        assert!(clean.0 > 0.0 && clean.1 > 0.0, "seed {seed}: {clean:?}");
        // Losing sensors does not make the pose better in both position and orientation
        // (in one of the two it may: another sub-ensemble's worst sample can be nearer).
        assert!(
            lo.0 >= clean.0 || lo.1 >= clean.1,
            "{}: left out {lo:?} < clean {clean:?}",
            SensorSet::from_bits(set)
        );
    }

    let half = LATE_S * RATE_HZ;
    let mut isolated = 0;
    for c in &pairs.cases {
        assert_eq!(
            c.isolated,
            c.latency.is_some_and(|l| l as f64 <= half),
            "{c:?}"
        );
        if c.latency.is_some() {
            isolated += 1;
            assert!(c.due.is_some(), "isolated before due: {c:?}");
            // Isolating the set exactly contains the fault, so it was contained by then.
            assert!(
                c.contained.is_some_and(|k| k <= c.latency.unwrap_or(0)),
                "{c:?}"
            );
        }
        assert!(
            c.other_flagged <= c.samples && c.unreliable <= c.samples,
            "{c:?}"
        );
    }
    assert!(
        isolated > 0,
        "no pair isolated at all: the test sees nothing"
    );
    // A zero or a NaN beside a bias is a fault set the screens catch at once: isolated.
    let hard: Vec<_> = pairs
        .cases
        .iter()
        .filter(|c| c.fault.family == Family::BiasHard && c.fault.detail != "freeze")
        .collect();
    assert!(hard.iter().all(|c| c.isolated), "{hard:?}");

    // One CSV row per case, every column filled as stated.
    let csv = pairs.csv();
    let mut lines = csv.lines();
    assert_eq!(lines.next(), Some(SET_COLUMNS.join(",").as_str()));
    assert_eq!(lines.count(), pairs.cases.len());
    assert!(csv.contains("\"l1,l4\""), "sensors as SensorSet shows them");
}

/// A hand-made sweep: seed 1 with a clean max of 0.1 mm / 0.2°, the set l1,l4 left out
/// 0.3 mm / 0.1°; so the bound is 0.6 mm / 0.4°.
fn hand_made(late: &[(f64, f64)]) -> SetSweep {
    let set: SensorSet = [0u8, 3].into_iter().collect();
    let fault = SetFault {
        family: Family::StepPair,
        sensors: set,
        modes: vec![(0, FaultMode::Bias(2.0)), (3, FaultMode::Bias(-2.0))],
        size: 2.0,
        detail: "opposite".into(),
    };
    let case = |(i, &trusted_late): (usize, &(f64, f64))| SetResult {
        seed: 1,
        fault: fault.clone(),
        onset_s: 3.0 + i as f64,
        moving: false,
        due: Some(0),
        latency: None,
        isolated: false,
        contained: None,
        trusted_max: trusted_late,
        trusted_late,
        unreliable: 0,
        samples: 300,
        other_flagged: 0,
        size_in_mdb: Some(2.0),
        trusted_late_above_mdb: trusted_late,
    };
    let mut opts = SetOptions::new(Design::Default, RATE_HZ, Faults::Pairs);
    opts.sweep.train_rows = 200;
    SetSweep {
        options: opts,
        clean_max: vec![(1, (0.1, 0.2))],
        left_out: BTreeMap::from([((1, set.bits()), (0.3, 0.1))]),
        clean: CleanStats::default(),
        cases: late.iter().enumerate().map(case).collect(),
    }
}

#[test]
fn the_bound_is_twice_the_larger_of_the_clean_max_and_the_clean_max_without_the_set() {
    assert_eq!(BOUND_FACTOR, 2.0);
    // Just inside in both; beyond in position (0.61 > 2 × 0.3); beyond in orientation
    // (0.41 > 2 × 0.2, the clean max, as the set left out is smaller there).
    let s = hand_made(&[(0.59, 0.39), (0.61, 0.1), (0.1, 0.41), (0.3, 1.0)]);
    let c = &s.cases;
    assert_eq!(s.reference(&c[0]), (0.3, 0.2));
    let r = s.late_ratio(&c[0]);
    assert!((r.0 - 0.59 / 0.3).abs() < 1e-12 && (r.1 - 0.39 / 0.2).abs() < 1e-12);
    let beyond: Vec<bool> = c.iter().map(|c| s.beyond_bound(c)).collect();
    assert_eq!(beyond, [false, true, true, true]);

    let goal = s
        .goals()
        .into_iter()
        .find(|g| g.family == "step pair" && g.figure.starts_with("trusted beyond"))
        .expect("the bound's figure of the family");
    assert_eq!(goal.met, Some(false));
    // The worst by the larger of its two ratios is the last (1.0° / 0.2° = 5 ×), onset 6 s.
    assert!(
        goal.measured
            .starts_with("3 of 4 cases; worst ratio 2.03 × (position), 5.00 × (orientation)"),
        "{}",
        goal.measured
    );
    assert!(
        goal.measured
            .contains("l1 bias +2; l4 bias -2 at 6.00 s (hold)"),
        "{}",
        goal.measured
    );
    // Nothing beyond: the bound is met.
    let fine = hand_made(&[(0.6, 0.4)]);
    assert!(!fine.beyond_bound(&fine.cases[0]));
    let md = fine.markdown();
    assert!(md.contains("| step pair | trusted beyond 2 × max(clean max, clean max with the set left out) from 0.5 s | 0 of 1 cases"), "{md}");
}

#[test]
fn a_case_beyond_the_bound_only_while_its_bias_was_within_the_layouts_limit_is_the_layouts() {
    // GIVEN three cases beyond the bound (0.61 mm > 2 × 0.3): the first beyond it on samples
    // where its bias was above 1.5 MDBs, the second only where it was within (its error on
    // the samples above 1.5 MDBs is inside the bound), the third not a bias at all (a freeze:
    // no MDB, the detector's). THEN the first and third are the detector's, the second a limit
    // of the layout, and the goal row says so.
    let mut s = hand_made(&[(0.61, 0.1), (0.61, 0.1), (0.61, 0.1)]);
    s.cases[1].size_in_mdb = Some(1.2);
    s.cases[1].trusted_late_above_mdb = (0.2, 0.1);
    s.cases[2].size_in_mdb = None;
    let ours: Vec<bool> = s
        .cases
        .iter()
        .map(|c| s.beyond_bound_above_mdb(c))
        .collect();
    assert_eq!(ours, [true, false, true]);
    let goal = s
        .goals()
        .into_iter()
        .find(|g| g.family == "step pair" && g.figure.starts_with("of those"))
        .expect("the layout's figure of the family");
    assert_eq!(goal.met, Some(false));
    assert!(
        goal.measured.starts_with("2 of 3; the 1 others only while"),
        "{}",
        goal.measured
    );
}

/// GIVEN a blob fitted on 200 poses of the default design (seed 1, 300 Hz), WHEN every pair
/// of sensors is biased by 8 mm at once (same and opposite signs, an onset during a hold and
/// one during a move), THEN every case is isolated exactly or `unreliable` within 0.5 s, at
/// least three in four are isolated exactly, and none is trusted beyond the bound: two large
/// biases leave every stage-2 sub-ensemble inconsistent, and the search goes on to the pair's
/// own one at stage 3 rather than failing closed for as long as the faults stand.
/// The pair sweep of `design` at `rate_hz` with 8 mm steps only: seed 1, 200 poses, `onsets`
/// per seed (the sweep's default where `None`).
fn pairs_of_8_mm(design: Design, rate_hz: f64, onsets: Option<usize>) -> SetSweep {
    let mut opts = SetOptions::new(design, rate_hz, Faults::Pairs);
    opts.sweep.seeds = vec![1];
    opts.sweep.train_rows = 200;
    if let Some(n) = onsets {
        opts.sweep.onsets = n;
    }
    opts.sizes = SetSizes {
        steps: vec![8.0],
        drifts: Vec::new(),
        ..SetSizes::default()
    };
    run_sets(&opts, config_at(rate_hz).expect("a valid rate"), None)
}

#[test]
fn two_large_biases_at_once_are_isolated_as_a_pair() {
    let sweep = pairs_of_8_mm(Design::Default, RATE_HZ, Some(1));
    let pairs: Vec<&SetResult> = sweep
        .cases
        .iter()
        .filter(|c| c.fault.family == Family::StepPair)
        .collect();
    assert_eq!(pairs.len(), 28 * 4 * 2);
    let within = (LATE_S * RATE_HZ).round() as usize;
    let contained = pairs
        .iter()
        .filter(|c| c.contained.is_some_and(|s| s <= within))
        .count();
    let isolated = pairs.iter().filter(|c| c.isolated).count();
    let beyond: Vec<String> = pairs
        .iter()
        .filter(|c| sweep.beyond_bound(c))
        .map(|c| format!("{:?} at {} s", c.fault.modes, c.onset_s))
        .collect();
    assert_eq!(
        contained,
        pairs.len(),
        "isolated exactly or unreliable within 0.5 s"
    );
    assert!(
        4 * isolated >= 3 * pairs.len(),
        "{isolated} of {} isolated exactly within 0.5 s",
        pairs.len()
    );
    assert!(beyond.is_empty(), "trusted beyond the bound: {beyond:?}");
}

#[test]
fn two_large_biases_of_one_sign_at_10_hz_are_not_trusted_as_a_motion() {
    // On `weak-torsion` at 10 Hz (200 poses) two 8 mm biases of one sign leave every stage-2
    // hypothesis inconsistent while the stage-3 ones agree on a pose 9–10° off, and the
    // influence test sees little: the parity check must act on the variances' verdict.
    let sweep = pairs_of_8_mm(Design::WeakTorsion, 10.0, None);
    let beyond: Vec<String> = sweep
        .cases
        .iter()
        .filter(|c| c.fault.family == Family::StepPair && sweep.beyond_bound(c))
        .map(|c| format!("{:?} at {} s", c.fault.modes, c.onset_s))
        .collect();
    // Measured: 3 of 224 (26 while the check acted only from four times its level).
    assert!(beyond.len() <= 3, "trusted beyond the bound: {beyond:?}");
}
