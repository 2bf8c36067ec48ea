//! Integrity of the model blob against corruption, as postcard's CRC tests do it: every
//! single-bit flip of the prefix, header and padding, every bit of a whole linear blob and a
//! sample of a quadratic blob's coefficients, every truncation, trailing bytes, another format
//! version, and headers that decode but are wrong (behind a valid CRC) — each rejected with
//! the exact error variant.

mod common;

use common::fixture;
use estimator_core::blob::{n_coefficients, n_model_coefficients, Header, MAGIC, PREFIX_LEN};
use estimator_core::features::{ModelKind, N_DOF};
use estimator_core::influence::TABLE_ROWS;
use estimator_core::{Error, ModelSet, FORMAT_VERSION};
use neck_host::BlobBuf;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

fn u16_at(b: &[u8], at: usize) -> u16 {
    u16::from_le_bytes([b[at], b[at + 1]])
}
fn u32_at(b: &[u8], at: usize) -> u32 {
    u32::from_le_bytes(b[at..at + 4].try_into().unwrap())
}

/// `from_bytes` on a copy of `bytes` in aligned memory; the error it gives.
fn reject(bytes: &[u8]) -> Error {
    match ModelSet::from_bytes(BlobBuf::new(bytes).bytes()) {
        Ok(_) => panic!("corrupted blob accepted"),
        Err(e) => e,
    }
}

/// Where a byte of a valid blob lies.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Region {
    Magic,
    Version,
    HeaderLen,
    TotalLen,
    Header,
    Padding,
    Coefficients,
    Crc,
}

fn coef_start(blob: &[u8]) -> usize {
    (PREFIX_LEN + usize::from(u16_at(blob, 6)) + 3) & !3
}

fn region(blob: &[u8], at: usize) -> Region {
    let header_end = PREFIX_LEN + usize::from(u16_at(blob, 6));
    match at {
        0..=3 => Region::Magic,
        4..=5 => Region::Version,
        6..=7 => Region::HeaderLen,
        8..=11 => Region::TotalLen,
        _ if at < header_end => Region::Header,
        _ if at < coef_start(blob) => Region::Padding,
        _ if at < blob.len() - 4 => Region::Coefficients,
        _ => Region::Crc,
    }
}

/// The exact error `from_bytes` must give for `good` with bit `bit` of byte `at` flipped.
fn expected(good: &[u8], at: usize, bit: u8) -> Error {
    let mut b = good.to_vec();
    b[at] ^= 1 << bit;
    let len = good.len() as u32;
    let stored = u32_at(good, good.len() - 4);
    let crc_mismatch = |b: &[u8]| Error::CrcMismatch {
        stored: u32_at(b, b.len() - 4),
        computed: CRC.checksum(&b[..b.len() - 4]),
    };
    match region(good, at) {
        Region::Magic => Error::BadMagic,
        Region::Version => Error::UnsupportedVersion {
            found: u16_at(&b, 4),
            supported: FORMAT_VERSION,
        },
        Region::HeaderLen => {
            // The header length is covered by the CRC, unless it points past the blob's end.
            if coef_start(&b) + 4 > good.len() {
                Error::HeaderInvalid
            } else {
                crc_mismatch(&b)
            }
        }
        Region::TotalLen => {
            let declared = u32_at(&b, 8);
            if declared > len {
                Error::Truncated {
                    needed: declared,
                    found: len,
                }
            } else {
                Error::TrailingBytes {
                    expected: declared,
                    found: len,
                }
            }
        }
        Region::Header | Region::Padding | Region::Coefficients => {
            let e = crc_mismatch(&b);
            assert!(matches!(e, Error::CrcMismatch { stored: s, .. } if s == stored));
            e
        }
        Region::Crc => crc_mismatch(&b),
    }
}

fn check_flip(good: &[u8], at: usize, bit: u8) {
    let mut b = good.to_vec();
    b[at] ^= 1 << bit;
    let want = expected(good, at, bit);
    let got = reject(&b);
    assert_eq!(got, want, "bit {bit} of byte {at} ({:?})", region(good, at));
    if let Error::CrcMismatch { stored, computed } = got {
        assert_ne!(stored, computed);
    }
}

#[test]
fn every_bit_of_the_prefix_header_and_padding_is_checked() {
    for good in [fixture().quadratic.bytes(), fixture().linear.bytes()] {
        assert!(ModelSet::from_bytes(good).is_ok());
        let end = coef_start(good);
        assert!(end > PREFIX_LEN + 100, "a real header");
        for at in 0..end {
            for bit in 0..8 {
                check_flip(good, at, bit);
            }
        }
        // And the CRC itself.
        for at in good.len() - 4..good.len() {
            for bit in 0..8 {
                check_flip(good, at, bit);
            }
        }
    }
}

#[test]
fn every_bit_of_a_whole_linear_blob_is_checked() {
    let good = fixture().linear.bytes();
    let stored = u32_at(good, good.len() - 4);
    // Flipped in place in one aligned buffer (a copy per flip would dominate the run time).
    let mut words = vec![0u32; good.len().div_ceil(4)];
    let n = good.len();
    bytemuck::cast_slice_mut::<u32, u8>(&mut words)[..n].copy_from_slice(good);
    let mut seen = std::collections::HashSet::new();
    for at in 0..n {
        let r = region(good, at);
        seen.insert(format!("{r:?}"));
        for bit in 0..8 {
            if !matches!(r, Region::Header | Region::Padding | Region::Coefficients) {
                check_flip(good, at, bit);
                continue;
            }
            bytemuck::cast_slice_mut::<u32, u8>(&mut words)[at] ^= 1 << bit;
            let got =
                ModelSet::from_bytes(&bytemuck::cast_slice::<u32, u8>(&words)[..n]).map(|_| ());
            bytemuck::cast_slice_mut::<u32, u8>(&mut words)[at] ^= 1 << bit;
            assert!(
                matches!(got, Err(Error::CrcMismatch { stored: s, computed: c }) if s == stored && c != stored),
                "bit {bit} of byte {at} ({r:?}): {got:?}"
            );
        }
    }
    assert_eq!(seen.len(), 8, "every region visited: {seen:?}");
}

#[test]
fn a_sample_of_the_quadratic_coefficient_bits_is_checked() {
    let good = fixture().quadratic.bytes();
    let (start, end) = (coef_start(good), good.len() - 4);
    // First and last coefficients whole, then 20 000 bits spread by a fixed LCG.
    for at in (start..start + 24).chain(end - 24..end) {
        for bit in 0..8 {
            check_flip(good, at, bit);
        }
    }
    let mut x: u64 = 0x2545_F491_4F6C_DD1D;
    for _ in 0..20_000 {
        x = x
            .wrapping_mul(6_364_136_223_846_793_005)
            .wrapping_add(1_442_695_040_888_963_407);
        let at = start + (x >> 33) as usize % (end - start);
        check_flip(good, at, (x >> 29) as u8 & 7);
    }
}

#[test]
fn truncation_at_every_length_is_rejected() {
    for good in [fixture().quadratic.bytes(), fixture().linear.bytes()] {
        let total = good.len() as u32;
        // A prefix of an aligned buffer stays aligned: no copy per length.
        for len in 0..good.len() {
            let got = ModelSet::from_bytes(&good[..len]).map(|_| ()).unwrap_err();
            let want = if len < PREFIX_LEN + 4 {
                Error::Truncated {
                    needed: (PREFIX_LEN + 4) as u32,
                    found: len as u32,
                }
            } else if len < 4 {
                Error::BadMagic
            } else {
                Error::Truncated {
                    needed: total,
                    found: len as u32,
                }
            };
            assert_eq!(got, want, "length {len}");
        }
    }
}

#[test]
fn trailing_bytes_are_rejected() {
    let good = fixture().quadratic.bytes();
    for extra in [&[0u8][..], &[0, 0, 0, 0], &[0xff; 7], &good[..64]] {
        let b = [good, extra].concat();
        assert_eq!(
            reject(&b),
            Error::TrailingBytes {
                expected: good.len() as u32,
                found: b.len() as u32
            }
        );
    }
}

/// `good` with its version field set to `v` and the CRC made valid again.
fn with_version(good: &[u8], v: u16) -> Vec<u8> {
    let mut b = good.to_vec();
    b[4..6].copy_from_slice(&v.to_le_bytes());
    let n = b.len();
    let crc = CRC.checksum(&b[..n - 4]);
    b[n - 4..].copy_from_slice(&crc.to_le_bytes());
    b
}

#[test]
fn another_format_version_names_both_versions() {
    let good = fixture().quadratic.bytes();
    for v in [0u16, FORMAT_VERSION + 1, 0x0100, u16::MAX] {
        let e = reject(&with_version(good, v));
        assert_eq!(
            e,
            Error::UnsupportedVersion {
                found: v,
                supported: FORMAT_VERSION
            }
        );
        let msg = e.to_string();
        assert!(
            msg.contains(&format!("version {v}"))
                && msg.contains(&format!("version {FORMAT_VERSION}")),
            "{msg}"
        );
    }
    assert!(
        ModelSet::from_bytes(BlobBuf::new(&with_version(good, FORMAT_VERSION)).bytes()).is_ok()
    );
}

/// A blob whose header was edited and re-serialised, with a valid CRC: the checks behind it.
fn forged(edit: impl FnOnce(&mut Header, &mut Vec<f32>)) -> Vec<u8> {
    let set = ModelSet::from_bytes(fixture().linear.bytes()).unwrap();
    let mut h = set.header().clone();
    let mut coef: Vec<f32> = set.coefficients().iter().flatten().copied().collect();
    edit(&mut h, &mut coef);
    let mut header = vec![0u8; estimator_core::blob::MAX_HEADER_LEN];
    let hl = postcard::to_slice(&h, &mut header).unwrap().len();
    let start = (PREFIX_LEN + hl + 3) & !3;
    let total = start + 4 * coef.len() + 4;
    let mut b = vec![0u8; total];
    b[..4].copy_from_slice(&MAGIC);
    b[4..6].copy_from_slice(&FORMAT_VERSION.to_le_bytes());
    b[6..8].copy_from_slice(&(hl as u16).to_le_bytes());
    b[8..12].copy_from_slice(&(total as u32).to_le_bytes());
    b[PREFIX_LEN..PREFIX_LEN + hl].copy_from_slice(&header[..hl]);
    for (i, c) in coef.iter().enumerate() {
        b[start + 4 * i..start + 4 * i + 4].copy_from_slice(&c.to_le_bytes());
    }
    let crc = CRC.checksum(&b[..total - 4]);
    b[total - 4..].copy_from_slice(&crc.to_le_bytes());
    b
}

#[test]
fn wrong_headers_behind_a_valid_crc_get_their_own_error() {
    let ok = forged(|_, _| {});
    // The fixture is linear: its models' coefficients, then the 8 exclusion tables.
    let n = n_coefficients(ModelKind::Linear);
    let models = n_model_coefficients(ModelKind::Linear);
    assert_eq!(
        ok,
        fixture().linear.bytes(),
        "forging an unchanged header gives the same blob"
    );
    let cases: Vec<(Error, Vec<u8>)> = vec![
        (
            Error::SensorCount { found: 7 },
            forged(|h, _| h.n_sensors = 7),
        ),
        (
            Error::Stages { first: 1, last: 5 },
            forged(|h, _| h.first_stage = 1),
        ),
        (
            Error::ModelCount {
                found: 209,
                expected: 210,
            },
            forged(|h, _| h.n_models = 209),
        ),
        (
            Error::CoefficientCount {
                found: n as u32 - 1,
                expected: n as u32,
            },
            forged(|h, c| {
                h.n_coefficients -= 1;
                c.pop();
            }),
        ),
        (
            Error::BadSensorCalibration { sensor: 2 },
            forged(|h, _| h.scale[2] = 0.0),
        ),
        (
            Error::BadSensorCalibration { sensor: 4 },
            forged(|h, _| h.offset[4] = f32::NAN),
        ),
        (
            Error::BadSensorCalibration { sensor: 7 },
            forged(|h, _| h.range_lo[7] = h.range_hi[7] + 1.0),
        ),
        // Rails: NaN, a lower rail at +∞, an upper one at −∞, crossed rails.
        (
            Error::BadSensorCalibration { sensor: 1 },
            forged(|h, _| h.rail_hi[1] = f32::NAN),
        ),
        (
            Error::BadSensorCalibration { sensor: 3 },
            forged(|h, _| h.rail_lo[3] = f32::INFINITY),
        ),
        (
            Error::BadSensorCalibration { sensor: 5 },
            forged(|h, _| h.rail_hi[5] = f32::NEG_INFINITY),
        ),
        (
            Error::BadSensorCalibration { sensor: 6 },
            forged(|h, _| {
                h.rail_lo[6] = 10.0;
                h.rail_hi[6] = 5.0;
            }),
        ),
        (
            Error::BadThreshold { stage: 3, dof: 5 },
            forged(|h, _| h.threshold[1][5] = -1.0),
        ),
        (
            Error::BadThreshold { stage: 5, dof: 0 },
            forged(|h, _| h.accuracy[3][0] = f32::INFINITY),
        ),
        (Error::HeaderInvalid, forged(|h, _| h.threshold_scale = 0.0)),
        // Positive and finite, but 1/x overflows: the estimator divides by these.
        (
            Error::BadSensorCalibration { sensor: 0 },
            forged(|h, _| h.scale[0] = 1e-45),
        ),
        (
            Error::BadThreshold { stage: 2, dof: 0 },
            forged(|h, _| h.threshold[0][0] = 1e-45),
        ),
        (
            Error::NonFiniteCoefficient { index: 1234 },
            forged(|_, c| c[1234] = f32::NAN),
        ),
        (
            Error::NonFiniteCoefficient {
                index: models as u32 - 1,
            },
            forged(|_, c| c[models - 1] = f32::NEG_INFINITY),
        ),
        // The influence test's exclusion tables: checked like coefficients, and each σ must
        // be a divisor (sigma[2] of the table for sensor 6, after its 8 rows of w).
        (
            Error::NonFiniteCoefficient {
                index: n as u32 - 1,
            },
            forged(|_, c| c[n - 1] = f32::NAN),
        ),
        (
            Error::BadInfluence,
            forged(|_, c| c[models + (6 * TABLE_ROWS + 8) * N_DOF + 2] = 0.0),
        ),
    ];
    for (want, b) in cases {
        assert_eq!(reject(&b), want);
    }
    // A header that postcard cannot decode (an enum tag out of range), CRC valid.
    let mut b = ok.clone();
    b[PREFIX_LEN + 1] = 0x7f; // ModelKind tag
    let n = b.len();
    let crc = CRC.checksum(&b[..n - 4]);
    b[n - 4..].copy_from_slice(&crc.to_le_bytes());
    assert_eq!(reject(&b), Error::HeaderInvalid);
}

#[test]
fn a_misaligned_blob_is_refused_not_read() {
    let good = fixture().linear.bytes();
    let shifted = BlobBuf::new(&[&[0u8][..], good].concat());
    assert_eq!(
        ModelSet::from_bytes(&shifted.bytes()[1..])
            .map(|_| ())
            .unwrap_err(),
        Error::Misaligned
    );
}

/// Open (reported; the fix belongs in the estimator, not the blob reader): a blob that passes
/// every check — CRC valid, every coefficient finite — whose coefficients are so large that the
/// predictions overflow. The sub-ensemble variance becomes `inf − inf = NaN`, `f32::max`
/// drops the NaN, the test passes, and `step` reports a NaN pose as `Nominal`.
/// Run with `cargo test --release -p neck-pose-tests --test blob_integrity -- --ignored`.
#[test]
fn overflowing_predictions_are_never_reported_as_trusted() {
    use estimator_core::{Estimator, Status};
    let b = forged(|_, c| c.iter_mut().for_each(|x| *x = 3e38));
    let buf = BlobBuf::new(&b);
    let set = ModelSet::from_bytes(buf.bytes()).expect("accepted: every number is finite");
    let mut est = Estimator::new(&set);
    for r in fixture().trajectory.iter().take(3) {
        let e = est.step(r);
        assert!(
            e.pose.iter().chain(&e.std).all(|v| v.is_finite()),
            "{:?} {:?}",
            e.pose,
            e.std
        );
        assert_eq!(e.status, Status::Unreliable, "pose {:?}", e.pose);
    }
}

#[test]
fn thresholds_nothing_can_pass_make_the_estimate_unreliable() {
    // GIVEN a valid blob whose x thresholds are so small that no sub-ensemble can pass
    use estimator_core::{Estimator, Status};
    let b = forged(|h, _| h.threshold.iter_mut().for_each(|t| t[0] = 1e-30));
    let buf = BlobBuf::new(&b);
    let set = ModelSet::from_bytes(buf.bytes()).expect("valid: positive, finite reciprocal");
    let mut est = Estimator::new(&set);
    // THEN no clean reading is reported as trusted, and the pose stays finite
    for r in fixture().trajectory.iter().take(3) {
        let e = est.step(r);
        assert_eq!(e.status, Status::Unreliable, "{e:?}");
        assert!(e.pose.iter().all(|v| v.is_finite()));
    }
}
