//! Sub-ensemble statistics on a synthetic blob: consistent readings pass everywhere, a biased
//! sensor fails every sub-ensemble that reads it, and a set that is no hypothesis (or has no
//! members) fails closed.

use super::*;
use crate::features::ModelKind;
use crate::testkit::{biased, blob, close, ensemble, pose, readings, C, THRESHOLD};

/// Every hypothesis of 1..=4 sensors, stage by stage (the cache holds one stage).
fn hypotheses() -> impl Iterator<Item = u8> {
    let mut h: std::vec::Vec<u8> = (1u8..=255)
        .filter(|h| (1..=4).contains(&h.count_ones()))
        .collect();
    h.sort_by_key(|h| h.count_ones());
    h.into_iter()
}

#[test]
fn consistent_readings_pass_every_sub_ensemble() {
    for kind in [ModelKind::Linear, ModelKind::Quadratic] {
        let b = blob(kind);
        let set = b.set();
        let mut ens = ensemble(&set, &readings(0.5));
        for h in hypotheses() {
            let (_, _, n) = ens.sums(SensorSet::from(h));
            assert_eq!(u32::from(n), 8 - h.count_ones(), "h = {h:08b}");
            let e = ens.evaluate(SensorSet::from(h));
            assert_eq!(e.h.bits(), h);
            assert_eq!(u32::from(e.stage), h.count_ones() + 1);
            assert!(e.score <= 1e-3, "h = {h:08b}: {e:?}");
            let mut q = ens.reference;
            for (q, m) in q.iter_mut().zip(&e.mean) {
                *q += m;
            }
            assert!(close(&q, &pose(0.5), 1e-4), "{q:?}");
        }
        // Each of the 210 models evaluated once, whatever the order of the hypotheses.
        assert_eq!(ens.evaluations, 210);
    }
}

#[test]
fn a_biased_sensor_fails_the_sub_ensembles_that_read_it() {
    let b = blob(ModelKind::Linear);
    let set = b.set();
    let mut ens = ensemble(&set, &biased(0.25, 3, 1.0));
    for h in hypotheses() {
        let e = ens.evaluate(SensorSet::from(h));
        if h & (1 << 3) != 0 {
            assert!(e.score <= 1e-3, "h = {h:08b} avoids l4: {e:?}");
        } else {
            assert!(e.score > 1.0, "h = {h:08b} reads l4: {e:?}");
        }
    }
    // Stage 2, h = {l1}: 6 of the 7 members read l4 (6 sensors each), so the variance of
    // component d is (6/7)(1/7)(C_d/6)² for a fault of 1.
    let e = ens.evaluate(SensorSet::from(0b1));
    for (d, c) in C.iter().enumerate() {
        let want = 6.0 / 49.0 * (c / 6.0) * (c / 6.0);
        assert!(
            (e.var[d] - want).abs() <= 1e-3 * want,
            "{d}: {} vs {want}",
            e.var[d]
        );
        assert!((e.ratio[d] - want / THRESHOLD).abs() <= 1e-3 * want / THRESHOLD);
    }
}

#[test]
fn a_set_that_is_no_hypothesis_fails_closed() {
    let b = blob(ModelKind::Linear);
    let set = b.set();
    let mut ens = ensemble(&set, &readings(0.0));
    for h in [0u8, 0b1_1111, 0b111_1111, 0xff] {
        assert_eq!(
            ens.sums(SensorSet::from(h)).2,
            0,
            "h = {h:08b} has no members"
        );
        let e = ens.evaluate(SensorSet::from(h));
        assert_eq!(e.score, f32::INFINITY, "h = {h:08b}: {e:?}");
        assert!(e.ratio.iter().all(|&r| r == f32::INFINITY));
        assert!(e.var.iter().all(|&v| v == f32::INFINITY));
        assert_eq!(e.h.bits(), h);
    }
    assert_eq!(ens.evaluations, 0, "nothing to evaluate");
}

#[test]
fn an_empty_sub_ensemble_fails_closed() {
    let zero = [0.0; N_DOF];
    let e = stats(
        SensorSet::from(0b10),
        Stage::S2,
        &zero,
        &zero,
        0,
        &[1.0; N_DOF],
    );
    assert_eq!(
        e,
        SubEnsemble::inconsistent(SensorSet::from(0b10), Stage::S2)
    );
    assert!(e.score > 1.0);
    // One member or more: the usual statistics (a single prediction has no spread).
    let e = stats(
        SensorSet::from(0b10),
        Stage::S2,
        &[2.0; N_DOF],
        &[4.0; N_DOF],
        1,
        &[1.0; N_DOF],
    );
    assert_eq!((e.mean, e.var, e.score), ([2.0; N_DOF], zero, 0.0));
}

#[test]
fn a_nan_prediction_makes_its_sub_ensemble_inconsistent_not_consistent() {
    // Sums of predictions one of which overflowed to NaN: the variance must not read as 0.
    let s = [0.0, f32::NAN, 0.0, 0.0, 0.0, 0.0];
    let ss = [0.0, f32::NAN, 0.0, 0.0, 0.0, 0.0];
    let e = stats(SensorSet::from(1), Stage::S2, &s, &ss, 7, &[1.0; N_DOF]);
    assert!(e.var[1].is_infinite(), "{e:?}");
    assert!(e.score.is_infinite() && e.score > 1.0, "{e:?}");
    assert_eq!(e.var[0], 0.0);
}
