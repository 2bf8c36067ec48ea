//! The blob reader on synthetic blobs: every model read in place predicts the pose, a bad
//! model index fails closed, and every kind of bad blob is rejected with its own error.

use super::*;
use crate::testkit::{blob, close, coefficients, header, pose, readings, Blob};

/// Rewrites the CRC after the blob's bytes were edited on purpose.
fn fix_crc(b: &mut Blob) {
    let bytes = b.bytes_mut();
    let end = bytes.len() - 4;
    let crc = CRC.checksum(&bytes[..end]);
    bytes[end..].copy_from_slice(&crc.to_le_bytes());
}

/// Byte offset of the coefficients in a blob.
fn coef_start(bytes: &[u8]) -> usize {
    align4(PREFIX_LEN + usize::from(u16::from_le_bytes([bytes[6], bytes[7]])))
}

#[test]
fn every_model_of_a_synthetic_blob_predicts_the_pose() {
    for kind in [ModelKind::Linear, ModelKind::Quadratic] {
        let b = blob(kind);
        let set = b.set();
        assert_eq!(set.kind(), kind);
        assert_eq!(set.header(), &header(kind));
        assert_eq!(set.coefficients().len() * N_DOF, n_coefficients(kind));
        for p in [-1.0f32, -0.25, 0.0, 0.5, 1.0] {
            let z = set.standardised(&readings(p));
            assert!(z.iter().all(|&z| z == p), "{z:?}");
            for model in 0..N_MODELS {
                let q = set.prediction(model, &z);
                assert!(close(&q, &pose(p), 1e-4), "{kind:?} model {model}: {q:?}");
            }
        }
    }
}

#[test]
fn each_model_reads_its_own_coefficients() {
    let kind = ModelKind::Quadratic;
    let b = blob(kind);
    let set = b.set();
    let all = coefficients(kind);
    let mut at = 0;
    for model in 0..N_MODELS {
        let rows = set.model_coefficients(model);
        let k = N_SENSORS - usize::from(Stage::of_model(model).get());
        assert_eq!(rows.len(), kind.n_features(k));
        let flat: Vec<f32> = rows.iter().flatten().copied().collect();
        assert_eq!(flat[..], all[at..at + flat.len()]);
        at += flat.len();
    }
    assert_eq!(at, n_model_coefficients(kind));
}

/// Coefficients of a synthetic blob whose exclusion table `e` has `sigma[g] = 10 e + g + 1`
/// and `w[g][0] = e`.
fn with_exclusion_tables(kind: ModelKind) -> Vec<f32> {
    let mut coef = coefficients(kind);
    coef.truncate(n_model_coefficients(kind));
    for e in 0..N_SENSORS {
        let mut t = Table::INERT;
        for g in 0..N_SENSORS {
            t.sigma[g] = (10 * e + g + 1) as f32;
            t.w[g][0] = e as f32;
        }
        coef.extend(t.values());
    }
    coef
}

#[test]
fn each_excluded_sensor_reads_its_own_influence_table() {
    let kind = ModelKind::Linear;
    let b = Blob::encode(&header(kind), &with_exclusion_tables(kind));
    let set = b.set();
    for e in 0..N_SENSORS {
        let t = set.exclusion_table(e).expect("a table per sensor");
        assert!(t
            .sigma
            .iter()
            .enumerate()
            .all(|(g, &s)| s == (10 * e + g + 1) as f32));
        assert!(t.w.iter().all(|w| w[0] == e as f32));
    }
    assert!(set.exclusion_table(N_SENSORS).is_none());
}

#[test]
fn an_exclusion_table_that_would_divide_by_zero_is_rejected() {
    let kind = ModelKind::Linear;
    let mut coef = with_exclusion_tables(kind);
    // sigma[3] of the table for sensor 5: after its 8 rows of w.
    let at = n_model_coefficients(kind) + 5 * TABLE_ROWS * N_DOF + 8 * N_DOF + 3;
    coef[at] = 0.0;
    let mut buf = vec![0u8; MAX_HEADER_LEN + 16 + 4 * coef.len()];
    let len = encode(&header(kind), &coef, &mut buf).expect("the container is well formed");
    let b = Blob::from_bytes(&buf[..len]);
    assert_eq!(
        ModelSet::from_bytes(b.bytes()).unwrap_err(),
        Error::BadInfluence
    );
}

#[test]
fn a_bad_model_index_predicts_nan_not_zeros() {
    let b = blob(ModelKind::Linear);
    let set = b.set();
    let z = set.standardised(&readings(0.5));
    for model in [N_MODELS, N_MODELS + 1, usize::MAX / 2, usize::MAX] {
        assert!(
            set.prediction(model, &z).iter().all(|v| v.is_nan()),
            "{model}"
        );
        assert!(set.model_coefficients(model).is_empty());
    }
}

#[test]
fn short_or_long_blobs_are_rejected() {
    let b = blob(ModelKind::Linear);
    let bytes = b.bytes();
    let n = bytes.len() as u32;
    let cut = Blob::from_bytes(&bytes[..10]);
    assert_eq!(
        ModelSet::from_bytes(cut.bytes()).unwrap_err(),
        Error::Truncated {
            needed: 16,
            found: 10
        }
    );
    let cut = Blob::from_bytes(&bytes[..bytes.len() - 4]);
    assert_eq!(
        ModelSet::from_bytes(cut.bytes()).unwrap_err(),
        Error::Truncated {
            needed: n,
            found: n - 4
        }
    );
    let mut long = bytes.to_vec();
    long.extend_from_slice(&[0; 4]);
    let long = Blob::from_bytes(&long);
    assert_eq!(
        ModelSet::from_bytes(long.bytes()).unwrap_err(),
        Error::TrailingBytes {
            expected: n,
            found: n + 4
        }
    );
}

#[test]
fn foreign_or_corrupted_blobs_are_rejected() {
    let mut b = blob(ModelKind::Linear);
    b.bytes_mut()[0] = b'X';
    assert_eq!(
        ModelSet::from_bytes(b.bytes()).unwrap_err(),
        Error::BadMagic
    );

    let mut b = blob(ModelKind::Linear);
    b.bytes_mut()[4..6].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes());
    assert_eq!(
        ModelSet::from_bytes(b.bytes()).unwrap_err(),
        Error::UnsupportedVersion {
            found: FORMAT_VERSION + 1,
            supported: FORMAT_VERSION
        }
    );

    let mut b = blob(ModelKind::Linear);
    let at = coef_start(b.bytes()) + 8;
    b.bytes_mut()[at] ^= 0x40;
    assert!(matches!(
        ModelSet::from_bytes(b.bytes()).unwrap_err(),
        Error::CrcMismatch { .. }
    ));

    // A NaN coefficient with a valid CRC: rejected by the finiteness check, with its index.
    let mut b = blob(ModelKind::Linear);
    let at = coef_start(b.bytes()) + 4 * 13;
    b.bytes_mut()[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
    fix_crc(&mut b);
    assert_eq!(
        ModelSet::from_bytes(b.bytes()).unwrap_err(),
        Error::NonFiniteCoefficient { index: 13 }
    );

    // A header postcard cannot decode (its first byte, n_sensors, as a varint that never
    // ends), with a valid CRC.
    let mut b = blob(ModelKind::Linear);
    let len = usize::from(u16::from_le_bytes([b.bytes()[6], b.bytes()[7]]));
    b.bytes_mut()[PREFIX_LEN..PREFIX_LEN + len].fill(0xff);
    fix_crc(&mut b);
    assert_eq!(
        ModelSet::from_bytes(b.bytes()).unwrap_err(),
        Error::HeaderInvalid
    );
}

#[test]
fn a_blob_out_of_alignment_is_rejected() {
    let b = blob(ModelKind::Linear);
    let mut shifted = vec![0u8; 1];
    shifted.extend_from_slice(b.bytes());
    let storage = Blob::from_bytes(&shifted);
    assert_eq!(
        ModelSet::from_bytes(&storage.bytes()[1..]).unwrap_err(),
        Error::Misaligned
    );
}

#[test]
fn headers_out_of_their_domain_are_rejected_by_writer_and_reader() {
    let kind = ModelKind::Linear;
    let coef = coefficients(kind);
    let mut out = vec![0u8; MAX_HEADER_LEN + 16 + 4 * coef.len()];
    type Edit = fn(&mut Header);
    let cases: [(Edit, Error); 12] = [
        (|h| h.n_sensors = 7, Error::SensorCount { found: 7 }),
        (|h| h.last_stage = 6, Error::Stages { first: 2, last: 6 }),
        (
            |h| h.n_models = 209,
            Error::ModelCount {
                found: 209,
                expected: 210,
            },
        ),
        (
            |h| h.n_coefficients += 6,
            Error::CoefficientCount {
                found: n_coefficients(ModelKind::Linear) as u32 + 6,
                expected: n_coefficients(ModelKind::Linear) as u32,
            },
        ),
        (
            |h| h.scale[3] = 0.0,
            Error::BadSensorCalibration { sensor: 3 },
        ),
        (
            |h| h.scale[3] = 1e-45,
            Error::BadSensorCalibration { sensor: 3 },
        ),
        (
            |h| h.range_lo[5] = 100.0,
            Error::BadSensorCalibration { sensor: 5 },
        ),
        (
            |h| h.rail_lo[0] = f32::NAN,
            Error::BadSensorCalibration { sensor: 0 },
        ),
        (
            |h| h.threshold[2][4] = 0.0,
            Error::BadThreshold { stage: 4, dof: 4 },
        ),
        (
            |h| h.accuracy[0][1] = f32::NAN,
            Error::BadThreshold { stage: 2, dof: 1 },
        ),
        (|h| h.threshold_scale = -1.0, Error::HeaderInvalid),
        (|h| h.influence.table.sigma[2] = 0.0, Error::BadInfluence),
    ];
    for (edit, want) in cases {
        let mut h = header(kind);
        edit(&mut h);
        assert_eq!(encode(&h, &coef, &mut out).unwrap_err(), want);
        assert_eq!(ModelSet::check_header(&h).unwrap_err(), want);
    }
}

#[test]
fn the_writer_checks_its_coefficients_and_its_buffer() {
    let kind = ModelKind::Linear;
    let h = header(kind);
    let mut coef = coefficients(kind);
    let mut out = vec![0u8; MAX_HEADER_LEN + 16 + 4 * coef.len()];
    assert_eq!(
        encode(&h, &coef[1..], &mut out).unwrap_err(),
        Error::CoefficientCount {
            found: coef.len() as u32 - 1,
            expected: coef.len() as u32
        }
    );
    assert!(matches!(
        encode(&h, &coef, &mut out[..100]).unwrap_err(),
        Error::BufferTooSmall { .. }
    ));
    coef[7] = f32::INFINITY;
    assert_eq!(
        encode(&h, &coef, &mut out).unwrap_err(),
        Error::NonFiniteCoefficient { index: 7 }
    );
}
