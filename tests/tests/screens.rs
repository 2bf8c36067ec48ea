//! The run-time screens in time and at the rails: the stale window in seconds at any sample
//! rate, robustness to quantised readings, saturated (railed) sensors excluded without
//! being faults, and readings beyond a plateau that are.

mod common;

use common::{fixture, quadratic};
use estimator_core::{encode, Config, Estimate, Estimator, Header, ModelSet, Status};
use neck_host::BlobBuf;

/// The fixture's quadratic blob with its header edited (and re-encoded, valid CRC).
fn with_header(edit: impl FnOnce(&mut Header)) -> BlobBuf {
    let set = quadratic();
    let mut h = set.header().clone();
    edit(&mut h);
    let coef: Vec<f32> = set.coefficients().iter().flatten().copied().collect();
    let mut out = vec![0u8; 2048 + 4 * coef.len()];
    let n = encode(&h, &coef, &mut out).expect("encode");
    BlobBuf::new(&out[..n])
}

/// First sample of `stream` at which `sensor` is in the mask `of` reads from the estimator
/// and its estimate.
fn first(
    set: &ModelSet<'_>,
    config: Config,
    stream: &[[f32; 8]],
    sensor: usize,
    of: fn(&Estimator<'_, '_>, &Estimate) -> u8,
) -> Option<usize> {
    let mut est = Estimator::with_config(set, config);
    stream.iter().position(|r| {
        let e = est.step(r);
        of(&est, &e) & (1 << sensor) != 0
    })
}

/// First sample at which `sensor` is flagged faulty (any kind), replaying `stream`.
fn first_flag(set: &ModelSet<'_>, config: Config, stream: &[[f32; 8]], s: usize) -> Option<usize> {
    first(set, config, stream, s, |est, e| e.faulty | est.latched())
}

/// First sample at which `sensor` is stale, replaying `stream`.
fn first_stale(set: &ModelSet<'_>, config: Config, stream: &[[f32; 8]], s: usize) -> Option<usize> {
    first(set, config, stream, s, |_, e| e.stale)
}

#[test]
fn at_10_hz_a_reading_held_for_3_samples_is_not_stale() {
    let set = quadratic();
    let config = Config::default().with_sample_period_s(0.1).unwrap();
    // The moving trajectory at 10 Hz (every 30th sample); l4 holds each value for 3 samples,
    // as a quantised sensor does while the neck moves slowly.
    let mut stream: Vec<[f32; 8]> = fixture().trajectory.iter().step_by(30).copied().collect();
    for k in 0..stream.len() {
        stream[k][3] = stream[k - k % 3][3];
    }
    assert!(stream.len() >= 30);
    // (Whether the variance test blames it is another matter: 0.3 s is a long hold.)
    assert_eq!(first_stale(&set, config, &stream, 3), None);
    // Held for good, it is stale after the floor of 8 samples (0.8 s at 10 Hz).
    let mut frozen = stream.clone();
    for r in frozen.iter_mut().skip(10) {
        r[3] = stream[9][3];
    }
    let at = first_stale(&set, config, &frozen, 3).expect("stale");
    assert!((10..=10 + 8).contains(&at), "{at}");
}

#[test]
fn a_stale_sensor_is_caught_at_300_hz_within_stale_s_plus_one_sample() {
    let set = quadratic();
    let config = Config::default();
    let onset = 300;
    let mut stream = fixture().trajectory.clone();
    let held = stream[onset - 1][5];
    for r in stream.iter_mut().skip(onset) {
        r[5] = held;
    }
    let at = first_flag(&set, config, &stream, 5).expect("caught");
    let window = config.stale_samples() as usize;
    assert!(
        at >= onset && at - onset < window + 1,
        "caught {} samples after it froze",
        at - onset
    );
}

#[test]
fn a_one_count_flicker_of_the_others_is_not_motion() {
    let set = quadratic();
    let h = set.header().clone();
    let base = fixture().trajectory[100];
    // Every sensor flickers by 0.1 % of its span (an ADC count) but l2 holds: nothing moves.
    let stream: Vec<[f32; 8]> = (0..1000)
        .map(|k| {
            let mut r = base;
            for (s, v) in r.iter_mut().enumerate() {
                if s != 1 && k % 2 == 1 {
                    *v += 1e-3 * (h.range_hi[s] - h.range_lo[s]);
                }
            }
            r
        })
        .collect();
    assert_eq!(first_stale(&set, Config::default(), &stream, 1), None);
    assert_eq!(first_flag(&set, Config::default(), &stream, 1), None);
    // Even counting any change as motion, l2 reads what the pose of the others implies for
    // it: a reading that holds still is not stale where nothing says it should have moved.
    let any_change = Config::default().with_moving_fraction(0.0).unwrap();
    assert_eq!(first_stale(&set, any_change, &stream, 1), None);
}

#[test]
fn a_sensor_at_its_rail_is_excluded_but_not_a_fault() {
    let plain = quadratic();
    assert!(plain
        .header()
        .rail_lo
        .iter()
        .all(|&r| r == f32::NEG_INFINITY));
    assert!(plain.header().rail_hi.iter().all(|&r| r == f32::INFINITY));
    // l3's ADC saturates at the top of its calibrated range.
    let rail = plain.header().range_hi[2];
    let blob = with_header(|h| h.rail_hi[2] = rail);
    let set = ModelSet::from_bytes(blob.bytes()).unwrap();
    let railed: Vec<[f32; 8]> = fixture()
        .trajectory
        .iter()
        .map(|r| {
            let mut r = *r;
            r[2] = rail;
            r
        })
        .collect();
    let nan: Vec<[f32; 8]> = railed
        .iter()
        .map(|r| {
            let mut r = *r;
            r[2] = f32::NAN;
            r
        })
        .collect();
    let (mut a, mut b) = (Estimator::new(&set), Estimator::new(&set));
    let (mut worst_a, mut worst_b) = ((0.0f64, 0.0f64), (0.0f64, 0.0f64));
    let truth = &fixture().trajectory_truth;
    for ((ra, rb), truth) in railed.iter().zip(&nan).zip(truth) {
        let (ea, eb) = (a.step(ra), b.step(rb));
        // At its rail for 4 s while the others move: saturated, never stale nor faulty.
        assert_eq!(
            (ea.saturated, ea.faulty, ea.stale, ea.invalid),
            (1 << 2, 0, 0, 0)
        );
        assert_eq!(ea.status, Status::Nominal, "{ea:?}");
        assert_eq!((eb.faulty, eb.status), (1 << 2, Status::Degraded));
        // Not read by any model used: the pose comes from the 21 stage-3 models that do not
        // read l3 (weighted by the influence test), that of a NaN from the 7 of stage 2.
        assert_eq!((ea.stage, eb.stage), (3, 2));
        for (w, e) in [(&mut worst_a, &ea), (&mut worst_b, &eb)] {
            let (p, o) = neck_host::metrics::pose_error(&e.pose.map(f64::from), truth);
            *w = (w.0.max(p), w.1.max(o));
        }
    }
    // About as accurate as with the reading missing: measured 0.213 mm / 0.347° at the rail,
    // 0.184 mm / 0.331° for NaN (the 21 models read one sensor less each; in exchange a fault
    // below the detection level on another sensor moves the weighted pose less:
    // docs/detection.md, fifth round).
    assert!(
        worst_a.0 <= 1.25 * worst_b.0 && worst_a.1 <= 1.25 * worst_b.1,
        "at the rail {worst_a:?}, NaN {worst_b:?}"
    );
    assert_eq!(a.latched(), 0);
    assert_eq!(a.pop_event(), None, "no fault event");
    // Off the rail again, l3 is used at once (nothing to re-admit).
    let e = a.step(&fixture().trajectory[10]);
    assert_eq!((e.saturated, e.faulty), (0, 0));
}

/// The trajectory with `l3` read as `v` from sample 100 to 199.
fn l3_reads(v: f32) -> Vec<[f32; 8]> {
    fixture()
        .trajectory
        .iter()
        .enumerate()
        .map(|(k, r)| {
            let mut r = *r;
            if (100..200).contains(&k) {
                r[2] = v;
            }
            r
        })
        .collect()
}

/// The estimate at sample 100 of [`l3_reads`]`(v)`, the first with `l3` read as `v`.
fn l3_at_100(est: &mut Estimator<'_, '_>, v: f32) -> Estimate {
    let stream = l3_reads(v);
    stream
        .iter()
        .take(101)
        .map(|r| est.step(r))
        .last()
        .expect("101 samples")
}

#[test]
fn a_converters_reading_outside_its_calibration_is_left_out_but_not_a_fault() {
    // l3 as a 10-bit converter channel: rails 0 and 1023, far outside its calibrated range.
    let blob = with_header(|h| (h.rail_lo[2], h.rail_hi[2]) = (0.0, 1023.0));
    let set = ModelSet::from_bytes(blob.bytes()).unwrap();
    let h = set.header();
    let (lo, hi) = (h.range_lo[2], h.range_hi[2]);
    let margin = Config::default().range_margin();
    // Beyond the range widened by the margin, within the rails.
    let beyond = hi + 1.5 * margin * (hi - lo);
    assert!(beyond < 1023.0, "{beyond}");
    let mut est = Estimator::new(&set);
    for (k, r) in l3_reads(beyond).iter().enumerate() {
        let e = est.step(r);
        if (100..200).contains(&k) {
            assert_eq!(
                (e.saturated, e.invalid, e.faulty, e.stale),
                (1 << 2, 0, 0, 0),
                "sample {k}: {e:?}"
            );
            assert_eq!(e.status, Status::Nominal, "sample {k}: {e:?}");
            assert_eq!(e.stage, 3, "sample {k}: the models that do not read l3");
        } else if k >= 200 {
            // In range again: used at once, nothing to re-admit.
            assert_eq!(e.saturated & (1 << 2), 0, "sample {k}: {e:?}");
        }
        assert_eq!(est.latched(), 0, "sample {k}");
    }
    assert_eq!(est.pop_event(), None, "no fault event");
    // Below the range as well, and at the rail itself.
    for v in [lo - 1.5 * margin * (hi - lo), 0.0, 1023.0] {
        let mut est = Estimator::new(&set);
        let e = l3_at_100(&mut est, v);
        assert_eq!(
            (e.saturated, e.invalid, e.faulty),
            (1 << 2, 0, 0),
            "{v}: {e:?}"
        );
    }
    // Not what a converter delivers (NaN, ±∞, beyond its rails): invalid, a fault.
    for v in [f32::NAN, f32::INFINITY, f32::NEG_INFINITY, 1024.0, -1.0] {
        let mut est = Estimator::new(&set);
        let e = l3_at_100(&mut est, v);
        assert_eq!(
            (e.invalid, e.faulty, e.saturated),
            (1 << 2, 1 << 2, 0),
            "{v}: {e:?}"
        );
        assert_eq!(est.latched(), 1 << 2, "{v}");
    }
}

#[test]
fn a_reading_beyond_a_plateau_is_a_fault_one_on_it_is_not() {
    // l3 as a converter channel that saturates on a plateau below full scale, at both ends:
    // the calibration read it up to `band` past each plateau's inner edge (the trainer's
    // plateau band), the converter's rails far outside.
    let plain = quadratic();
    let (lo, hi) = (plain.header().range_lo[2], plain.header().range_hi[2]);
    let band = 0.02 * (hi - lo);
    let blob = with_header(|h| {
        (h.rail_lo[2], h.rail_hi[2]) = (lo + band, hi - band);
    });
    let set = ModelSet::from_bytes(blob.bytes()).unwrap();
    let last = |v: f32| {
        let mut est = Estimator::new(&set);
        let e = l3_at_100(&mut est, v);
        (e, est.latched())
    };
    // On the plateau, its jitter past the calibration's end included: left out, no fault.
    for v in [hi, hi + 0.5 * band, lo, lo - 0.5 * band] {
        let (e, latched) = last(v);
        assert_eq!(
            (e.saturated, e.invalid, e.faulty, latched),
            (1 << 2, 0, 0, 0),
            "{v}: {e:?}"
        );
    }
    // Beyond the plateau's band: no channel that saturates there delivers it (a converter
    // offset does): invalid at once, a fault.
    for v in [hi + 2.0 * band, lo - 2.0 * band] {
        let (e, latched) = last(v);
        assert_eq!(
            (e.invalid, e.faulty, e.saturated, latched),
            (1 << 2, 1 << 2, 0, 1 << 2),
            "{v}: {e:?}"
        );
    }
}

#[test]
fn without_rails_a_reading_outside_the_widened_range_is_invalid() {
    // The fixture's sensors read mm: no rails.
    let set = quadratic();
    let h = set.header();
    assert!(h.rail_hi.iter().all(|r| r.is_infinite()));
    let (lo, hi) = (h.range_lo[2], h.range_hi[2]);
    let margin = Config::default().range_margin();
    for v in [hi + 1.5 * margin * (hi - lo), lo - 1.5 * margin * (hi - lo)] {
        let mut est = Estimator::new(&set);
        let e = l3_at_100(&mut est, v);
        assert_eq!(
            (e.invalid, e.faulty, e.saturated),
            (1 << 2, 1 << 2, 0),
            "{v}: {e:?}"
        );
        assert_eq!(e.status, Status::Degraded, "{v}: {e:?}");
        assert_eq!(est.latched(), 1 << 2, "{v}");
        assert!(
            core::iter::from_fn(|| est.pop_event()).any(|ev| matches!(
                ev,
                estimator_core::Event::Fault {
                    sensor: 2,
                    kind: estimator_core::FaultKind::Invalid,
                    ..
                }
            )),
            "{v}: an invalid fault event"
        );
    }
    // One rail only (the column's extreme shared bit for bit): not a converter channel.
    let blob = with_header(|h| h.rail_hi[2] = 1023.0);
    let set = ModelSet::from_bytes(blob.bytes()).unwrap();
    let mut est = Estimator::new(&set);
    let e = l3_at_100(&mut est, hi + 1.5 * margin * (hi - lo));
    assert_eq!((e.invalid, e.saturated), (1 << 2, 0), "{e:?}");
}
