//! The staged search on a synthetic blob (influence test inert: the paper's variance test
//! decides): nominal on consistent readings, isolation of a biased sensor, excluded sensors,
//! too many faults, and the fallback of a search that saw nothing.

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
    let d = search(&mut ens, forced, false, &mut tracker);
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
        assert!(h
            .iter()
            .all(|h| h.count_ones() + 1 == u32::from(stage.get())));
        assert!(h.windows(2).all(|w| w[0] < w[1]));
    }
}

#[test]
fn consistent_readings_are_nominal() {
    for kind in [ModelKind::Linear, ModelKind::Quadratic] {
        let (d, q) = run(kind, &readings(-0.5), 0);
        assert_eq!(d.verdict, Verdict::Nominal, "{d:?}");
        assert_eq!((d.faulty, d.chosen.h, d.chosen.stage), (0, 0, 2));
        assert!(d.chosen.score <= 1e-3);
        assert!(close(&q, &pose(-0.5), 1e-4), "{q:?}");
    }
}

#[test]
fn a_biased_sensor_is_isolated_and_the_pose_comes_from_the_models_that_avoid_it() {
    for sensor in 0..N_SENSORS {
        let (d, q) = run(ModelKind::Linear, &biased(0.5, sensor, 1.0), 0);
        assert_eq!(d.verdict, Verdict::Isolated, "l{}: {d:?}", sensor + 1);
        assert_eq!(d.faulty, 1 << sensor);
        assert_eq!(d.chosen.h, 1 << sensor);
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
        assert_eq!((d.faulty, d.chosen.h), (forced, forced));
        assert!(close(&q, &pose(0.75), 1e-4));
    }
}

#[test]
fn a_new_fault_besides_an_excluded_sensor_is_isolated_at_the_next_stage() {
    let (d, q) = run(ModelKind::Linear, &biased(0.0, 6, 2.0), 0b10);
    assert_eq!(d.verdict, Verdict::Isolated, "{d:?}");
    assert_eq!((d.faulty, d.chosen.stage), (0b100_0010, 3));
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
    assert_eq!(d.faulty & 0b1111_1000, 0b1111_1000);
    assert_eq!(d.chosen.stage, 5);
}

#[test]
fn a_search_that_saw_no_sub_ensemble_fails_closed() {
    let d = unreliable(None, 0b1_0001, [0.0; N_SENSORS]);
    assert_eq!(d.verdict, Verdict::Unreliable);
    assert_eq!(d.faulty, 0b1_0001);
    assert_eq!(d.chosen, SubEnsemble::inconsistent(0b1_0001, Stage::S5));
    assert_eq!(d.chosen.score, f32::INFINITY);
}
