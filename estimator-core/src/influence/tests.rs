//! The influence test on hand-made tables: detection, isolation, look-alikes, weights, the
//! extrapolation scale, and NaN failing closed.

use super::*;

/// A table where `r_g` is the first pose component of `Δ_g` and a fault on `f` shows only
/// in `r_f`, except that sensors 0 and 1 look alike.
fn table() -> Influence {
    let mut t = Influence::inert();
    for g in 0..N_SENSORS {
        t.table.w[g][0] = 1.0;
        t.table.signature[g][g] = 1.0;
    }
    t.table.signature[0][1] = 0.95;
    t.table.signature[1][0] = 0.95;
    t.threshold = 25.0;
    t
}

fn run(t: &Influence, d: &[[f32; N_DOF]; N_SENSORS]) -> Test {
    let sig = t.signatures();
    test(&sig, &normalised(&sig, d, 1.0))
}

fn delta_on(g: usize, v: f32) -> [[f32; N_DOF]; N_SENSORS] {
    let mut d = [[0.0; N_DOF]; N_SENSORS];
    d[g][0] = v;
    d
}

#[test]
fn a_clear_fault_is_detected_and_isolated() {
    let r = run(&table(), &delta_on(5, 10.0));
    assert_eq!(r.best, 5);
    assert!(r.score >= 1.0 && r.gap >= 1.0, "{r:?}");
}

#[test]
fn a_small_one_is_not_detected() {
    let r = run(&table(), &delta_on(5, 3.0));
    assert!(r.score < 1.0, "{r:?}");
}

#[test]
fn look_alike_sensors_are_detected_but_not_isolated() {
    let mut d = delta_on(0, 10.0);
    d[1][0] = 9.5;
    let r = run(&table(), &d);
    assert!(r.score >= 1.0 && r.gap < 1.0, "{r:?}");
}

#[test]
fn weights_are_uniform_without_evidence_and_follow_a_clear_one() {
    let w = weights(
        &run(&table(), &[[0.0; N_DOF]; N_SENSORS]),
        &[0.0; N_SENSORS],
    );
    assert!(w.iter().all(|&v| (v - 0.125).abs() < 1e-6), "{w:?}");
    let w = weights(&run(&table(), &delta_on(3, 8.0)), &[0.0; N_SENSORS]);
    assert!(w[3] > 0.99, "{w:?}");
    let sum: f32 = w.iter().sum();
    assert!((sum - 1.0).abs() < 1e-5);
}

#[test]
fn the_extrapolation_scale_grows_with_distance_is_bounded_and_fails_closed() {
    let mut t = table();
    t.centre = [10.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    for (i, row) in t.whiten.iter_mut().enumerate() {
        row[i] = 0.5; // σ = 2 per component
    }
    t.reach = 4.0;
    t.max_scale = 3.0;
    let at = |t: &Influence, x: f32| t.scale(t.distance2(&[x, 0.0, 0.0, 0.0, 0.0, 0.0]));
    assert_eq!(t.distance2(&[14.0, 0.0, 0.0, 0.0, 0.0, 2.0]), 5.0);
    assert_eq!(at(&t, 10.0), 1.0, "at the centre: as calibrated");
    assert_eq!(at(&t, 13.0), 1.0, "within the reach (d² = 2.25)");
    assert_eq!(at(&t, 16.0), 2.25, "d² = 9: 9/4");
    assert_eq!(at(&t, 40.0), 3.0, "bounded by max_scale");
    assert_eq!(t.scale(f32::NAN), 1.0, "NaN: the test as calibrated");
    assert_eq!(t.scale(f32::INFINITY), 1.0);
    // Entries above the diagonal are not read.
    t.whiten[0][5] = 1e30;
    assert_eq!(at(&t, 16.0), 2.25);
}

#[test]
fn an_inert_table_never_fires_and_nan_fails_closed() {
    let r = run(&Influence::inert(), &delta_on(2, 1e30));
    assert!(r.score < 1.0);
    let mut d = delta_on(2, 1.0);
    d[2][0] = f32::NAN;
    let r = run(&table(), &d);
    assert!(
        r.score >= 1.0,
        "a NaN influence must not read as consistent"
    );
}

#[test]
fn the_influences_are_the_context_mean_minus_each_sub_ensembles_mean_in_f32_and_f64() {
    // Three sub-ensembles of 2 members each (sums 2, 4, 12 in the first component), one
    // empty (the excluded sensor): P = 18/6 = 3, so Δ = 3 − 1, 3 − 2, 3 − 6, and 0 where empty.
    let mut sums = [([0.0f64; N_DOF], 0u8); N_SENSORS];
    for (slot, s) in sums.iter_mut().zip([2.0, 4.0, 12.0]) {
        slot.0[0] = s;
        slot.1 = 2;
    }
    let mut all = [0.0f64; N_DOF];
    all[0] = 18.0;
    let d64 = influences(sums.iter().map(|(s, n)| (s, *n)), &all);
    assert_eq!(
        [d64[0][0], d64[1][0], d64[2][0], d64[3][0]],
        [2.0, 1.0, -3.0, 0.0]
    );
    let sums32 = sums.map(|(s, n)| (s.map(|v| v as f32), n));
    let d32 = influences(sums32.iter().map(|(s, n)| (s, *n)), &all.map(|v| v as f32));
    for (a, b) in d32.iter().flatten().zip(d64.iter().flatten()) {
        assert_eq!(f64::from(*a), *b, "the same formula in both precisions");
    }
}

/// The table of [`table`] with sensor 7's fault showing as much in `r_2` and `r_4` as in its
/// own `r_7`: two faults at once on sensors 2 and 4 read, one sensor at a time, as a fault
/// on 7.
fn third_looks_like_a_pair() -> Influence {
    let mut t = table();
    t.table.signature[7] = [0.0, 0.0, 0.7, 0.0, 0.7, 0.0, 0.0, 0.5];
    t
}

fn rho(t: &Influence, d: &[[f32; N_DOF]; N_SENSORS]) -> (Signatures, [f32; N_SENSORS]) {
    let sig = t.signatures();
    let r = normalised(&sig, d, 1.0);
    (sig, r)
}

#[test]
fn two_faults_that_read_as_a_third_sensor_are_explained_better_by_their_pair() {
    let t = third_looks_like_a_pair();
    let mut d = delta_on(2, 10.0);
    d[4][0] = 10.0;
    let (sig, r) = rho(&t, &d);
    // One sensor at a time, healthy sensor 7 explains the two faults best ...
    assert_eq!(test(&sig, &r).best, 7);
    // ... and the pair of the two faulty ones explains all of it, more than sensor 7 alone.
    let (pair, gain) = pair(&sig, &r);
    assert_eq!(pair, SensorSet::from_bits(0b0001_0100));
    assert!(gain > 10.0, "{gain}");
}

#[test]
fn a_single_fault_is_explained_by_no_pair_without_it() {
    let t = third_looks_like_a_pair();
    // A fault on sensor 7 moves r_2, r_4 and r_7 along its signature.
    let mut d = [[0.0; N_DOF]; N_SENSORS];
    for (g, v) in [(2, 7.0), (4, 7.0), (7, 5.0)] {
        d[g][0] = v;
    }
    let (sig, r) = rho(&t, &d);
    assert_eq!(test(&sig, &r).best, 7);
    let (pair, gain) = pair(&sig, &r);
    assert!(pair.contains(7) || gain <= 0.0, "{pair:?} {gain}");
}
