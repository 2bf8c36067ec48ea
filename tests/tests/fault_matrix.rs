//! The fault scenario matrix, written as GIVEN / WHEN / THEN.
//!
//! GIVEN a blob fitted on 20 static poses of a simulated neck (3 seeds: 3 necks with their own
//! manufacturing offsets, calibration sets and trajectories), WHEN faults are injected on a
//! moving neck, THEN they are isolated within the stated latency, the estimated faulty mask
//! equals the injected one, and the pose stays accurate while they are isolated.

use std::sync::OnceLock;

use firmware_sim::matrix::{clean_run, run_matrix, Group, ONSET, SECONDS};
use firmware_sim::scenario::{Scenario, ScenarioResult};

const SEEDS: [u64; 3] = [1, 2, 3];

fn results() -> &'static Vec<(Group, Scenario, ScenarioResult)> {
    static R: OnceLock<Vec<(Group, Scenario, ScenarioResult)>> = OnceLock::new();
    R.get_or_init(|| SEEDS.iter().flat_map(|&s| run_matrix(s, 20)).collect())
}

fn group(g: Group) -> impl Iterator<Item = &'static (Group, Scenario, ScenarioResult)> {
    results().iter().filter(move |r| r.0 == g)
}

/// Common THEN: no healthy sensor flagged outside the grace windows, and at most 5 % of the
/// samples after the onset unreliable (a fault detected before it can be pinned on one sensor
/// makes the estimate unreliable until it is: fail closed).
fn no_false_flags(sc: &Scenario, r: &ScenarioResult) {
    assert_eq!(r.false_flags, 0, "{}: healthy sensor flagged", sc.name);
    let after_onset = (SECONDS - ONSET) * 300.0;
    assert!(
        r.unreliable as f64 <= 0.05 * after_onset,
        "{}: {} unreliable samples",
        sc.name,
        r.unreliable
    );
}

fn latencies(r: &ScenarioResult) -> Vec<usize> {
    r.latency
        .iter()
        .map(|(s, l)| l.unwrap_or_else(|| panic!("fault on l{} never flagged", s + 1)))
        .collect()
}

#[test]
fn slack_tendon_or_nan_on_any_sensor_is_isolated_at_the_same_sample() {
    for kind in ["zero", "nan"] {
        for (_, sc, r) in group(Group::Single(kind)) {
            assert_eq!(latencies(r), vec![0], "{}", sc.name);
            assert!(
                r.agreement() >= 0.995,
                "{}: mask agreement {:.4}",
                sc.name,
                r.agreement()
            );
            assert_eq!(r.final_mask, 1 << sc.faults[0].sensor, "{}", sc.name);
            no_false_flags(sc, r);
        }
    }
}

#[test]
fn frozen_sensor_is_isolated_within_half_a_second_of_being_2mm_wrong() {
    // WHEN a sensor repeats its last value from t = 3 s while the neck moves
    let half_second = 150;
    for (_, sc, r) in group(Group::Single("freeze")) {
        // THEN it is flagged within 0.5 s (150 samples) of its true reading moving 2 mm from
        // the frozen value (a still reading that is still right is not a fault yet)
        assert!(
            latencies(r)[0] <= half_second,
            "{}: latency {:?}",
            sc.name,
            r.latency
        );
        assert!(
            r.agreement() >= 0.995,
            "{}: mask agreement {:.4}",
            sc.name,
            r.agreement()
        );
        no_false_flags(sc, r);
    }
}

#[test]
fn bias_jump_of_5mm_is_isolated_at_once() {
    for (_, sc, r) in group(Group::Single("bias")) {
        assert!(latencies(r)[0] <= 3, "{}: latency {:?}", sc.name, r.latency);
        assert!(
            r.agreement() >= 0.995,
            "{}: mask agreement {:.4}",
            sc.name,
            r.agreement()
        );
        no_false_flags(sc, r);
    }
}

#[test]
fn drift_of_2mm_per_s_is_isolated_before_it_reaches_3mm() {
    for (_, sc, r) in group(Group::Single("drift")) {
        let l = latencies(r)[0];
        assert!(l <= 450, "{}: latency {l} samples", sc.name);
        // Once isolated it stays isolated: every sample after detection has the right mask.
        assert_eq!(r.final_mask, 1 << sc.faults[0].sensor, "{}", sc.name);
        no_false_flags(sc, r);
    }
}

#[test]
fn single_fault_pose_error_stays_below_half_a_millimetre() {
    for kind in ["zero", "freeze", "nan", "bias", "drift"] {
        for (_, sc, r) in group(Group::Single(kind)) {
            assert!(
                r.pos_isolated.mean < 0.5,
                "{}: {:.3} mm",
                sc.name,
                r.pos_isolated.mean
            );
            assert!(
                r.ang_isolated.mean < 1.0,
                "{}: {:.3} deg",
                sc.name,
                r.ang_isolated.mean
            );
        }
    }
}

#[test]
fn two_three_and_four_faults_in_sequence_and_at_once_are_isolated() {
    for n in 2..=4 {
        for g in [Group::Sequence(n), Group::AtOnce(n)] {
            for (_, sc, r) in group(g) {
                let l = latencies(r);
                assert_eq!(l.len(), n, "{}", sc.name);
                assert!(
                    r.agreement() >= 0.99,
                    "{}: mask agreement {:.4}",
                    sc.name,
                    r.agreement()
                );
                let injected = sc.faults.iter().fold(0u8, |m, f| m | (1 << f.sensor));
                assert_eq!(r.final_mask, injected, "{}", sc.name);
                no_false_flags(sc, r);
                if n == 4 {
                    // THEN with four faults isolated, the four sensors left still carry the pose
                    assert!(
                        r.pos_isolated.mean <= 1.0,
                        "{}: {:.3} mm",
                        sc.name,
                        r.pos_isolated.mean
                    );
                    assert!(
                        r.ang_isolated.mean <= 2.0,
                        "{}: {:.3} deg",
                        sc.name,
                        r.ang_isolated.mean
                    );
                }
            }
        }
    }
}

#[test]
fn intermittent_dropout_is_readmitted_within_one_second_of_its_return() {
    for (_, sc, r) in group(Group::Intermittent) {
        assert_eq!(latencies(r), vec![0], "{}", sc.name);
        assert!(!r.readmission.is_empty(), "{}", sc.name);
        for (s, d) in &r.readmission {
            let d = d.unwrap_or_else(|| panic!("{}: l{} never re-admitted", sc.name, s + 1));
            assert!(d <= 300, "{}: re-admitted after {d} samples", sc.name);
        }
        assert!(
            r.agreement() >= 0.99,
            "{}: mask agreement {:.4}",
            sc.name,
            r.agreement()
        );
        no_false_flags(sc, r);
    }
}

#[test]
fn noise_burst_is_isolated_then_readmitted() {
    for (_, sc, r) in group(Group::NoiseBurst) {
        assert!(latencies(r)[0] <= 30, "{}: {:?}", sc.name, r.latency);
        assert!(
            r.readmission
                .iter()
                .all(|(_, d)| d.is_some_and(|d| d <= 300)),
            "{}: {:?}",
            sc.name,
            r.readmission
        );
        no_false_flags(sc, r);
    }
}

#[test]
fn a_million_clean_samples_raise_no_flag() {
    // GIVEN four necks, WHEN each moves for 834 s (250,200 samples) without a fault,
    // THEN no sensor is ever flagged.
    let mut total = 0;
    for seed in [11, 12, 13, 14] {
        let (n, flagged) = clean_run(seed, 20, 834.0);
        assert_eq!(flagged, 0, "seed {seed}: {flagged} of {n} samples flagged");
        total += n;
    }
    assert!(total >= 1_000_000, "{total}");
}

#[test]
fn a_second_neck_design_nothing_was_tuned_on_is_handled_as_well() {
    // GIVEN a taller, wider neck with less skew, a heavier head and twice the sensor noise
    use firmware_sim::matrix::fitted_neck_with;
    use firmware_sim::matrix::{clean_run_on, run_matrix_on};
    use neck_sim::neck::NeckParams;
    let seed = 5;
    let results = run_matrix_on(&fitted_neck_with(NeckParams::variant(), seed, 20), seed);
    for (g, sc, r) in &results {
        no_false_flags(sc, r);
        let min = match g {
            Group::Single("drift") => continue,
            Group::Single("freeze") => {
                // A freeze is found by what the pose implies the sensor should read; with 20
                // poses that prediction is too loose to see 2 mm on this noisier neck (power
                // is judged on 200 poses, below), but the pose it leaves trusted stays close
                assert!(
                    r.pos_all.mean < 0.5 && r.ang_all.mean < 1.0,
                    "{}: trusted pose error {:.3} mm / {:.3} deg",
                    sc.name,
                    r.pos_all.mean,
                    r.ang_all.mean
                );
                continue;
            }
            Group::Single(_) => 0.995,
            _ => 0.99,
        };
        assert!(
            r.agreement() >= min,
            "{}: mask agreement {:.4}",
            sc.name,
            r.agreement()
        );
        assert!(
            r.latency.iter().all(|(_, l)| l.is_some()),
            "{}: {:?}",
            sc.name,
            r.latency
        );
    }
    // AND fitted on 200 poses, a freeze is isolated within 0.5 s of being 2 mm wrong
    let results = run_matrix_on(&fitted_neck_with(NeckParams::variant(), seed, 200), seed);
    for (_, sc, r) in results.iter().filter(|r| r.0 == Group::Single("freeze")) {
        assert!(latencies(r)[0] <= 150, "{}: {:?}", sc.name, r.latency);
        assert!(
            r.agreement() >= 0.995,
            "{}: mask agreement {:.4}",
            sc.name,
            r.agreement()
        );
        no_false_flags(sc, r);
    }
    // AND 5 minutes of clean motion raise no flag
    let (n, flagged) = clean_run_on(
        fitted_neck_with(NeckParams::variant(), seed, 20),
        seed,
        300.0,
    );
    assert_eq!(flagged, 0, "{flagged} of {n} samples flagged");
}
