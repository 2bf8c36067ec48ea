//! End to end: simulate → fit → blob → core → replay, as a user runs it.

use estimator_core::{Error, Estimator, ModelSet, Status};
use firmware_sim::replay::replay;
use firmware_sim::stream::Stream;
use neck_host::accuracy::static_accuracy;
use neck_host::BlobBuf;
use neck_pose_tests::fixture;
use neck_sim::faults::{Fault, FaultMode};

fn models() -> ModelSet<'static> {
    ModelSet::from_bytes(fixture().blob.bytes()).expect("valid blob")
}

#[test]
fn slack_tendon_on_l3_at_4s_is_isolated_at_the_first_faulty_sample() {
    // GIVEN a blob fitted on 20 static poses and a moving neck
    let f = fixture();
    let set = models();
    // WHEN the tendon of l3 goes slack at t = 4 s
    let stream = Stream::from_samples(
        &f.sim.trajectory,
        &[Fault::new(2, FaultMode::Zero, 4.0)],
        &f.sim.neck.units(),
        1,
    );
    let onset = stream
        .fault_mask
        .iter()
        .position(|&m| m != 0)
        .expect("fault injected");
    assert!((stream.t[onset] - 4.0).abs() < 1.0 / 300.0 + 1e-9);
    let est = replay(&set, Default::default(), &stream);
    // THEN nothing is flagged before, l3 alone is flagged from the first faulty sample on
    assert!(est[..onset]
        .iter()
        .all(|e| e.faulty == 0 && e.status == Status::Nominal));
    for e in &est[onset..] {
        assert_eq!(e.faulty, 0b100, "sample {}", e.sample);
        assert_eq!(e.status, Status::Degraded);
    }
    // AND the pose error stays within the calibrated uncertainty (4 σ per component)
    let mut outside = 0;
    for (e, truth) in est[onset..].iter().zip(&stream.true_pose[onset..]) {
        for ((p, s), q) in e.pose.iter().zip(&e.std).zip(truth) {
            if (f64::from(*p) - q).abs() > 4.0 * f64::from(*s) {
                outside += 1;
            }
        }
    }
    let total = 6 * (est.len() - onset);
    assert!(
        outside * 100 <= total,
        "{outside} of {total} components outside 4σ"
    );
}

#[test]
fn static_accuracy_on_180_unseen_poses_is_submillimetre() {
    let set = models();
    let a = static_accuracy(&set, &fixture().test, 0);
    assert_eq!(
        a.status[0],
        fixture().test.len(),
        "every clean static pose is nominal"
    );
    assert!(a.position.mean < 0.3, "position {:.3} mm", a.position.mean);
    assert!(
        a.orientation.mean < 0.5,
        "orientation {:.3} deg",
        a.orientation.mean
    );
    // With any single sensor failed (NaN), it is isolated and the accuracy holds. (A few of
    // the 180 poses lie outside what 20 training poses cover; there the models without the
    // failed sensor may find a second one inconsistent: at most 3 %.)
    for s in 0..8 {
        let a = static_accuracy(&set, &fixture().test, 1 << s);
        assert_eq!(a.status[2], 0, "l{}: unreliable", s + 1);
        assert!(
            a.mask_correct * 100 >= 97 * fixture().test.len(),
            "l{}: {} right",
            s + 1,
            a.mask_correct
        );
        assert!(
            a.position.mean < 0.5,
            "l{} failed: {:.3} mm",
            s + 1,
            a.position.mean
        );
    }
}

#[test]
fn blob_round_trips_through_the_core() {
    let f = fixture();
    let set = models();
    let h = set.header().clone();
    let coef: Vec<f32> = set.coefficients().iter().flatten().copied().collect();
    let mut out = vec![0u8; f.blob.bytes().len() + 64];
    let n = estimator_core::encode(&h, &coef, &mut out).expect("encode");
    assert_eq!(
        &out[..n],
        f.blob.bytes(),
        "re-encoding gives the same bytes"
    );
    let again = BlobBuf::new(&out[..n]);
    let set2 = ModelSet::from_bytes(again.bytes()).expect("valid");
    assert_eq!(set2.header(), &h);
    assert_eq!(set2.coefficients(), set.coefficients());
    // Same inputs, same bits.
    let r = [100.0f32, 101.0, 99.0, 100.5, 95.0, 96.0, 97.0, 98.0].map(|v| v + 0.0);
    let a = Estimator::new(&set).step(&r);
    let b = Estimator::new(&set2).step(&r);
    assert_eq!(a.pose.map(f32::to_bits), b.pose.map(f32::to_bits));
}

#[test]
fn corrupt_blobs_are_rejected_with_the_right_error() {
    let good = fixture().blob.bytes().to_vec();
    let check = |bytes: &[u8]| {
        ModelSet::from_bytes(BlobBuf::new(bytes).bytes())
            .map(|_| ())
            .unwrap_err()
    };
    // A flipped bit in a coefficient: CRC.
    let mut b = good.clone();
    b[good.len() / 2] ^= 0x10;
    assert!(matches!(check(&b), Error::CrcMismatch { .. }));
    // Truncated.
    assert_eq!(
        check(&good[..good.len() - 1]),
        Error::Truncated {
            needed: good.len() as u32,
            found: good.len() as u32 - 1
        }
    );
    assert!(matches!(check(&good[..5]), Error::Truncated { .. }));
    // Trailing bytes.
    let mut b = good.clone();
    b.push(0);
    assert_eq!(
        check(&b),
        Error::TrailingBytes {
            expected: good.len() as u32,
            found: good.len() as u32 + 1
        }
    );
    // Not a blob.
    let mut b = good.clone();
    b[0] = b'X';
    assert_eq!(check(&b), Error::BadMagic);
    // Another format version names both.
    let mut b = good.clone();
    let other = estimator_core::FORMAT_VERSION + 1;
    b[4..6].copy_from_slice(&other.to_le_bytes());
    assert_eq!(
        check(&b),
        Error::UnsupportedVersion {
            found: other,
            supported: estimator_core::FORMAT_VERSION
        }
    );
    // Misaligned in memory.
    let aligned = BlobBuf::new(&[&[0u8][..], &good].concat());
    assert_eq!(
        ModelSet::from_bytes(&aligned.bytes()[1..])
            .map(|_| ())
            .unwrap_err(),
        Error::Misaligned
    );
}

#[test]
fn nan_reading_is_isolated_at_the_same_sample_and_never_propagates() {
    let set = models();
    let f = fixture();
    let mut est = Estimator::new(&set);
    let mut r: [f32; 8] = f.test.readings[0].map(|v| v as f32);
    assert_eq!(est.step(&r).status, Status::Nominal);
    r[4] = f32::NAN;
    let e = est.step(&r);
    assert_eq!(e.faulty, 1 << 4);
    assert_eq!(e.invalid, 1 << 4);
    assert!(e.pose.iter().chain(&e.std).all(|v| v.is_finite()));
    // All eight NaN: unreliable, still finite.
    let e = est.step(&[f32::NAN; 8]);
    assert_eq!(e.status, Status::Unreliable);
    assert!(e.pose.iter().all(|v| v.is_finite()));
}
