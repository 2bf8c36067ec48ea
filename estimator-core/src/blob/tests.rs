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
    coef.extend([0.0; crate::parity::PARITY_COEFFICIENTS]);
    coef
}

#[test]
fn the_parity_check_reads_its_forward_model_after_the_tables_and_refuses_a_bad_calibration() {
    use crate::parity::{PARITY_COEFFICIENTS, PARITY_ROWS};
    let kind = ModelKind::Quadratic;
    let mut coef = coefficients(kind);
    let start = coef.len() - PARITY_COEFFICIENTS;
    for (i, c) in coef[start..].iter_mut().enumerate() {
        *c = i as f32;
    }
    let b = Blob::encode(&header(kind), &coef);
    let set = b.set();
    let (calibration, rows) = set.parity().expect("a forward model");
    assert_eq!(calibration, &crate::parity::Parity::inert());
    assert_eq!(rows.len(), PARITY_ROWS);
    assert_eq!(rows[0][0], 0.0);
    assert_eq!(rows[PARITY_ROWS - 1][5], (PARITY_COEFFICIENTS - 1) as f32);
    let mut h = header(kind);
    h.parity.sigma[2][4] = 0.0;
    let mut buf = vec![0u8; MAX_HEADER_LEN + 16 + 4 * coef.len()];
    assert_eq!(encode(&h, &coef, &mut buf).unwrap_err(), Error::BadParity);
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

/// A blob at the start of a region of `len` bytes, the rest filled with `fill`.
fn in_region(bytes: &[u8], len: usize, fill: u8) -> Blob {
    let mut region = vec![fill; len];
    region[..bytes.len()].copy_from_slice(bytes);
    Blob::from_bytes(&region)
}

#[test]
fn a_region_reads_the_blob_at_its_start_and_ignores_what_follows() {
    for kind in [ModelKind::Linear, ModelKind::Quadratic] {
        let b = blob(kind);
        let n = b.bytes().len();
        // Erased flash (0xFF), QEMU's unwritten memory (0x00), and a region exactly as long.
        for (len, fill) in [(n + 4096, 0xFF), (n + 4096, 0x00), (n, 0xA5), (n + 1, 0xFF)] {
            let region = in_region(b.bytes(), len, fill);
            let set = ModelSet::from_region(region.bytes()).expect("blob at the region's start");
            assert_eq!(set.header(), b.set().header());
            assert_eq!(set.coefficients(), b.set().coefficients());
            // from_bytes stays strict: the same bytes with a tail are refused.
            if len > n {
                assert_eq!(
                    ModelSet::from_bytes(region.bytes()).unwrap_err(),
                    Error::TrailingBytes {
                        expected: n as u32,
                        found: len as u32
                    }
                );
            }
        }
    }
}

#[test]
fn a_region_without_a_blob_or_too_short_for_it_is_refused() {
    for fill in [0xFF, 0x00] {
        let empty = Blob::from_bytes(&vec![fill; 128 * 1024]);
        assert_eq!(
            ModelSet::from_region(empty.bytes()).unwrap_err(),
            Error::BadMagic
        );
    }
    let b = blob(ModelKind::Linear);
    let n = b.bytes().len() as u32;
    let short = Blob::from_bytes(&b.bytes()[..b.bytes().len() - 1]);
    assert_eq!(
        ModelSet::from_region(short.bytes()).unwrap_err(),
        Error::Truncated {
            needed: n,
            found: n - 1
        }
    );
    let tiny = Blob::from_bytes(&b.bytes()[..10]);
    assert_eq!(
        ModelSet::from_region(tiny.bytes()).unwrap_err(),
        Error::Truncated {
            needed: 16,
            found: 10
        }
    );
    assert_eq!(
        ModelSet::from_region(&[]).unwrap_err(),
        Error::Truncated {
            needed: 16,
            found: 0
        }
    );
}

#[test]
fn a_region_gets_every_check_of_from_bytes() {
    let b = blob(ModelKind::Linear);
    let n = b.bytes().len();
    // Each corruption of the strict reader's tests, now with the blob at the start of an
    // erased region: the same error as from_bytes gives on the blob alone.
    let corruptions: [fn(&mut Blob); 6] = [
        |b| b.bytes_mut()[0] = b'X',
        |b| b.bytes_mut()[4..6].copy_from_slice(&(FORMAT_VERSION + 1).to_le_bytes()),
        |b| {
            let at = coef_start(b.bytes()) + 8;
            b.bytes_mut()[at] ^= 0x40;
        },
        |b| {
            let at = coef_start(b.bytes()) + 4 * 13;
            b.bytes_mut()[at..at + 4].copy_from_slice(&f32::NAN.to_le_bytes());
            fix_crc(b);
        },
        |b| {
            let len = usize::from(u16::from_le_bytes([b.bytes()[6], b.bytes()[7]]));
            b.bytes_mut()[PREFIX_LEN..PREFIX_LEN + len].fill(0xff);
            fix_crc(b);
        },
        // The CRC itself.
        |b| {
            let end = b.bytes().len() - 1;
            b.bytes_mut()[end] ^= 1;
        },
    ];
    for (i, corrupt) in corruptions.iter().enumerate() {
        let mut bad = blob(ModelKind::Linear);
        corrupt(&mut bad);
        let strict = ModelSet::from_bytes(bad.bytes()).unwrap_err();
        for fill in [0xFF, 0x00] {
            let region = in_region(bad.bytes(), n + 512, fill);
            assert_eq!(
                ModelSet::from_region(region.bytes()).unwrap_err(),
                strict,
                "corruption {i}, fill {fill:#x}"
            );
        }
    }
    // A single-bit flip is refused anywhere in the blob (every bit of the prefix, the start of
    // the header and the CRC; one bit every 61 bytes between), and not read in the tail.
    let region = in_region(b.bytes(), n + 64, 0xFF);
    let bits = (0..8 * 64)
        .chain((64..n - 8).step_by(61).map(|byte| 8 * byte + byte % 8))
        .chain(8 * (n - 8)..8 * (n + 64));
    for bit in bits {
        let mut r = region.bytes().to_vec();
        r[bit / 8] ^= 1 << (bit % 8);
        let r = Blob::from_bytes(&r);
        assert_eq!(
            ModelSet::from_region(r.bytes()).is_ok(),
            bit >= 8 * n,
            "bit {bit} of a {n}-byte blob"
        );
    }
    // Out of alignment: refused as by from_bytes.
    let mut shifted = vec![0u8; 1];
    shifted.extend_from_slice(region.bytes());
    let storage = Blob::from_bytes(&shifted);
    assert_eq!(
        ModelSet::from_region(&storage.bytes()[1..]).unwrap_err(),
        Error::Misaligned
    );
}
