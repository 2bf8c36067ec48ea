//! The staged search on a synthetic blob (influence test inert: the paper's variance test
//! decides): nominal on consistent readings, isolation of a biased sensor, excluded sensors,
//! too many faults, and the fallback of a search that saw nothing; then, with one live
//! influence table for an excluded sensor, a bias the variances miss isolated by it, and a
//! step of two biases at once that isolates nothing not trusted.

use super::*;
use crate::detector::Trackers;
use crate::features::ModelKind;
use crate::testkit::{biased, blob, close, ensemble, pose, readings};

/// Runs the search on `readings` with `forced` excluded; returns the decision and the pose.
fn run(kind: ModelKind, readings: &[f32; N_SENSORS], forced: u8) -> (Decision, [f32; N_DOF]) {
    let b = blob(kind);
    let set = b.set();
    let mut ens = ensemble(&set, readings);
    let mut tracker = Trackers::new(&set, 1.0 / 300.0);
    let d = search(
        &mut ens,
        SensorSet::from(forced),
        SensorSet::EMPTY,
        Progress::DONE,
        &mut tracker,
    );
    let mut q = ens.reference;
    for (q, m) in q.iter_mut().zip(&d.chosen.mean) {
        *q += m;
    }
    (d, q)
}

#[test]
fn the_hypothesis_tables_hold_every_set_of_each_size() {
    for (stage, n) in Stage::ALL.into_iter().zip([8, 28, 56, 70]) {
        let h = hypotheses(stage);
        assert_eq!(h.len(), n);
        assert!(h.iter().all(|h| h.len() + 1 == stage.get()));
        assert!(h.windows(2).all(|w| w[0] < w[1]));
    }
}

#[test]
fn consistent_readings_are_nominal() {
    for kind in [ModelKind::Linear, ModelKind::Quadratic] {
        let (d, q) = run(kind, &readings(-0.5), 0);
        assert_eq!(d.verdict, Verdict::Nominal, "{d:?}");
        assert_eq!(
            (d.faulty.bits(), d.chosen.h.bits(), d.chosen.stage),
            (0, 0, 2)
        );
        assert!(d.chosen.score <= 1e-3);
        assert!(close(&q, &pose(-0.5), 1e-4), "{q:?}");
    }
}

#[test]
fn a_biased_sensor_is_isolated_and_the_pose_comes_from_the_models_that_avoid_it() {
    for sensor in 0..N_SENSORS {
        let (d, q) = run(ModelKind::Linear, &biased(0.5, sensor, 1.0), 0);
        assert_eq!(d.verdict, Verdict::Isolated, "l{}: {d:?}", sensor + 1);
        assert_eq!(d.faulty.bits(), 1 << sensor);
        assert_eq!(d.chosen.h.bits(), 1 << sensor);
        assert!(close(&q, &pose(0.5), 1e-4), "{q:?}");
        // The hypothesis scores single out the faulty sensor.
        for (i, &s) in d.hyp_score.iter().enumerate() {
            assert_eq!(i == sensor, s <= 1.0, "l{}: {:?}", sensor + 1, d.hyp_score);
        }
    }
}

#[test]
fn excluded_sensors_are_kept_out_without_a_new_fault() {
    for forced in [0b1u8, 0b1000_0100, 0b0110_0001, 0b0101_0101] {
        let (d, q) = run(ModelKind::Quadratic, &readings(0.75), forced);
        assert_eq!(d.verdict, Verdict::Isolated, "{forced:08b}: {d:?}");
        assert_eq!((d.faulty.bits(), d.chosen.h.bits()), (forced, forced));
        assert!(close(&q, &pose(0.75), 1e-4));
    }
}

#[test]
fn a_new_fault_besides_an_excluded_sensor_is_isolated_at_the_next_stage() {
    let (d, q) = run(ModelKind::Linear, &biased(0.0, 6, 2.0), 0b10);
    assert_eq!(d.verdict, Verdict::Isolated, "{d:?}");
    assert_eq!((d.faulty.bits(), d.chosen.stage), (0b100_0010, 3));
    assert!(close(&q, &pose(0.0), 1e-4));
}

#[test]
fn too_many_faults_are_unreliable() {
    // Five different biases: no sub-ensemble of any stage avoids all of them.
    let mut r = readings(0.0);
    for (k, s) in [0usize, 2, 3, 5, 7].into_iter().enumerate() {
        r[s] = biased(0.0, s, 0.5 * (k + 1) as f32)[s];
    }
    let (d, _) = run(ModelKind::Linear, &r, 0);
    assert_eq!(d.verdict, Verdict::Unreliable, "{d:?}");
    assert!(d.chosen.score > 1.0);
    // Five sensors excluded: fewer than 4 left, nothing to check them against.
    let (d, _) = run(ModelKind::Linear, &readings(0.0), 0b1111_1000);
    assert_eq!(d.verdict, Verdict::Unreliable, "{d:?}");
    assert_eq!(d.faulty.bits() & 0b1111_1000, 0b1111_1000);
    assert_eq!(d.chosen.stage, 5);
}

#[test]
fn a_search_that_saw_no_sub_ensemble_fails_closed() {
    let d = Decision::nothing_consistent(None, SensorSet::from(0b1_0001), [0.0; N_SENSORS]);
    assert_eq!(d.verdict, Verdict::Unreliable);
    assert_eq!(d.faulty.bits(), 0b1_0001);
    assert_eq!(
        d.chosen,
        SubEnsemble::inconsistent(SensorSet::from(0b1_0001), Stage::S5)
    );
    assert_eq!(d.chosen.score, f32::INFINITY);
}

/// A linear synthetic blob whose influence table for excluded l2 is live: with l2 out, a
/// fault of `dz` on sensor `g` moves the mean `P` of the 21 stage-3 models that do not read
/// l2 by `C·dz/7` (15 of them read `g`, each by `C·dz/5`) and that of the 6 that do not read
/// `g` either not at all, so `Δ_g[0] = dz/7` (`C[0] = 1`); for every other sensor `h`,
/// `Δ_h[0] = dz/7 − dz/6`. With `w[g][0] = 7`, `r_g = dz` and `r_h = −dz/6`.
fn blob_with_live_l2_table() -> crate::testkit::Blob {
    use crate::blob::n_model_coefficients;
    use crate::influence::{Table, TABLE_ROWS};
    use crate::testkit::{coefficients, header, Blob};
    let kind = ModelKind::Linear;
    let e = 1;
    let mut t = Table::INERT;
    for g in (0..N_SENSORS).filter(|&g| g != e) {
        t.w[g][0] = 7.0;
        t.sigma[g] = 0.01;
        for h in (0..N_SENSORS).filter(|&h| h != e) {
            t.signature[g][h] = if h == g { 1.0 } else { -1.0 / 6.0 };
        }
    }
    let mut coef = coefficients(kind);
    let at = n_model_coefficients(kind) + e * TABLE_ROWS * N_DOF;
    for (c, v) in coef[at..].iter_mut().zip(t.values()) {
        *c = v;
    }
    let mut h = header(kind);
    h.influence.threshold = 25.0; // K = 5 leave-one-out spreads
    Blob::encode(&h, &coef)
}

#[test]
fn with_one_sensor_excluded_a_bias_the_variances_miss_is_isolated_by_its_influence_table() {
    let b = blob_with_live_l2_table();
    let set = b.set();
    let forced = 0b10; // l2 excluded
                       // Clean readings: no new fault, the pose of the models that do not read l2.
    let mut trackers = Trackers::new(&set, 1.0 / 300.0);
    let mut ens = ensemble(&set, &readings(0.3));
    let d = search(
        &mut ens,
        SensorSet::from(forced),
        SensorSet::EMPTY,
        Progress::DONE,
        &mut trackers,
    );
    assert_eq!(
        (d.verdict, d.faulty.bits()),
        (Verdict::Isolated, forced),
        "{d:?}"
    );
    assert!(d.influence < 1.0, "{d:?}");
    // A bias of 0.1 (standardised) on l6: every sub-ensemble's variance stays below its
    // threshold (the paper's test alone keeps l6 in), the influence test pins it on l6.
    for g in [0usize, 5, 7] {
        let mut trackers = Trackers::new(&set, 1.0 / 300.0);
        let mut ens = ensemble(&set, &biased(0.3, g, 0.1));
        let d = search(
            &mut ens,
            SensorSet::from(forced),
            SensorSet::EMPTY,
            Progress::DONE,
            &mut trackers,
        );
        assert_eq!(d.verdict, Verdict::Isolated, "l{}: {d:?}", g + 1);
        assert_eq!(d.faulty.bits(), forced | 1 << g, "l{}: {d:?}", g + 1);
        assert_eq!((d.chosen.h.bits(), d.chosen.stage), (forced | 1 << g, 3));
        assert!(d.influence >= 1.0, "{d:?}");
        let mut q = ens.reference;
        for (q, m) in q.iter_mut().zip(&d.chosen.mean) {
            *q += m;
        }
        assert!(close(&q, &pose(0.3), 1e-4), "{q:?}");
    }
    // The same bias with the inert tables of the synthetic blob: not seen.
    let b = blob(ModelKind::Linear);
    let set = b.set();
    let mut trackers = Trackers::new(&set, 1.0 / 300.0);
    let mut ens = ensemble(&set, &biased(0.3, 5, 0.1));
    let d = search(
        &mut ens,
        SensorSet::from(forced),
        SensorSet::EMPTY,
        Progress::DONE,
        &mut trackers,
    );
    assert_eq!(
        (d.verdict, d.faulty.bits()),
        (Verdict::Isolated, forced),
        "{d:?}"
    );
}

#[test]
fn with_two_excluded_a_blame_needs_two_consecutive_samples() {
    // GIVEN l2 and l4 excluded (the variances decide alone) and a bias on l7 that the
    // stage-4 search pins on it, WHEN the search runs once, THEN nothing new is blamed yet:
    // unreliable, the search going on at stage 4 with l7 pending; WHEN the next sample's
    // search makes the same blame, THEN l7 is isolated; a different pending blame starts over.
    let b = blob(ModelKind::Linear);
    let set = b.set();
    let forced = 0b1010;
    let reading = biased(0.0, 6, 2.0);
    let step = |resume: Progress| {
        let mut ens = ensemble(&set, &reading);
        let mut trackers = Trackers::new(&set, 1.0 / 300.0);
        search(
            &mut ens,
            SensorSet::from(forced),
            SensorSet::EMPTY,
            resume,
            &mut trackers,
        )
    };
    let first = step(Progress::DONE);
    assert_eq!(
        (first.verdict, first.faulty.bits()),
        (Verdict::Unreliable, forced),
        "{first:?}"
    );
    let pending = forced | 1 << 6;
    assert_eq!(
        (first.progress.pending.bits(), first.progress.next),
        (pending, 4)
    );
    let second = step(first.progress);
    assert_eq!(
        (second.verdict, second.faulty.bits()),
        (Verdict::Isolated, pending),
        "{second:?}"
    );
    assert_eq!(second.progress, Progress::DONE);
    let other = step(Progress {
        pending: SensorSet::from(forced | 1 << 5),
        ..first.progress
    });
    assert_eq!(
        (other.verdict, other.progress.pending.bits()),
        (Verdict::Unreliable, pending)
    );
    // With one sensor excluded the influence test's context decides at once (test above).
    let (d, _) = run(ModelKind::Linear, &reading, 0b10);
    assert_eq!(
        (d.verdict, d.faulty.bits()),
        (Verdict::Isolated, 0b100_0010),
        "{d:?}"
    );
}

#[test]
fn the_weighted_pose_ignores_an_excluded_sensors_empty_slot() {
    // Seven sub-ensembles whose members all predict pose p, the excluded sensor's slot empty:
    // whatever weight that slot got, the pose is p, not pulled towards zero.
    let p = [1.0f32, -2.0, 100.0, 3.0, -4.0, 5.0];
    let mut sub: Stage2 = [([0.0; N_DOF], [0.0; N_DOF], 0); N_SENSORS];
    for (g, slot) in sub.iter_mut().enumerate().skip(1) {
        let n = 6 + (g % 2) as u8;
        *slot = (p.map(|v| v * f32::from(n)), [0.0; N_DOF], n);
    }
    for weights in [
        [0.125f32; N_SENSORS],
        [0.9, 0.1, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [f32::NAN; N_SENSORS],
    ] {
        let m = weighted_mean(&sub, &weights);
        assert!(
            m.iter().zip(&p).all(|(a, b)| (a - b).abs() < 1e-4),
            "{weights:?}: {m:?}"
        );
    }
}

#[test]
fn the_variances_shift_the_nominal_weights_towards_consistent_sub_ensembles() {
    // Sub-ensemble 3 the most consistent, 5 far from it; sensor 0 excluded.
    let mut scores = [0.5f32; N_SENSORS];
    scores[3] = 0.1;
    scores[5] = 10.0;
    let p = variance_penalty(&scores, SensorSet::from(0b1));
    assert_eq!(p[0], 0.0);
    assert_eq!(p[3], 0.0);
    assert!((p[1] - VARIANCE_WEIGHT * 0.4).abs() < 1e-6);
    assert!(p[5] > p[1]);
    // A NaN or infinite score weighs nothing; nothing finite leaves the weights to the
    // influences alone (a NaN exponent weighs nothing, then every weight is equal).
    scores[2] = f32::NAN;
    assert!(variance_penalty(&scores, SensorSet::EMPTY)[2].is_nan());
    assert!(
        variance_penalty(&[f32::INFINITY; N_SENSORS], SensorSet::EMPTY)
            .iter()
            .all(|v| v.is_nan())
    );
}

#[test]
fn a_large_step_that_isolates_no_sensor_is_not_trusted() {
    // l2 excluded, its live table; l6 and l8 biased at once by ±0.14 (standardised) after a
    // second of clean samples at 300 Hz: no single sensor explains the step, the sub-ensemble
    // masking l6 is consistent (it reads l8). The step test's score grows as its smoothed level
    // moves away from the baseline; from UNRELIABLE_SCORE on the estimate is unreliable.
    let b = blob_with_live_l2_table();
    let set = b.set();
    let forced = 0b10;
    let mut trackers = Trackers::new(&set, 1.0 / 300.0);
    for _ in 0..300 {
        let mut ens = ensemble(&set, &readings(0.3));
        let d = search(
            &mut ens,
            SensorSet::from(forced),
            SensorSet::EMPTY,
            Progress::DONE,
            &mut trackers,
        );
        assert_eq!(
            (d.verdict, d.faulty.bits()),
            (Verdict::Isolated, forced),
            "{d:?}"
        );
    }
    let mut r = readings(0.3);
    r[5] += crate::testkit::scale(5) * 0.14;
    r[7] -= crate::testkit::scale(7) * 0.14;
    let mut steps = [0.0f32; 20];
    for s in steps.iter_mut() {
        let mut ens = ensemble(&set, &r);
        let d = search(
            &mut ens,
            SensorSet::from(forced),
            SensorSet::EMPTY,
            Progress::DONE,
            &mut trackers,
        );
        assert_eq!(d.faulty.bits(), forced, "nothing new isolated: {d:?}");
        let trusted = d.verdict != Verdict::Unreliable;
        assert_eq!(trusted, d.step < UNRELIABLE_SCORE, "{d:?}");
        *s = d.step;
    }
    assert!(steps[19] >= UNRELIABLE_SCORE, "the step is seen: {steps:?}");
}
