//! The model blob: what host-trainer writes and the core reads in place from flash.
//!
//! ```text
//! offset  size  field
//! 0       4     magic  b"NKPS"
//! 4       2     format version, u16 LE
//! 6       2     header length H, u16 LE
//! 8       4     total blob length T, u32 LE
//! 12      H     Header, serialised with postcard
//! …       0..3  zero padding to a 4-byte boundary
//! C       4·n   coefficients, f32 LE, model by model (masks.rs order), feature by feature,
//!               6 outputs per feature (features.rs order), followed by the influence
//!               test's 8 tables for one excluded sensor each (influence.rs, TABLE_ROWS),
//!               then the parity check's forward model (parity.rs, PARITY_ROWS)
//! T-4     4     CRC-32 (ISO-HDLC) of bytes 0..T-4, u32 LE
//! ```
//! The coefficients are never copied: [`ModelSet`] keeps a `&[[f32; 6]]` into the blob, which
//! is why the blob must be 4-byte aligned in memory ([`AlignedBlob`] does that for `static`s).

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::features::{predict_linear, predict_quadratic, ModelKind, N_DOF};
use crate::influence::{Influence, Table, EXCLUSION_COEFFICIENTS, TABLE_ROWS};
use crate::masks::{
    Stage, FIRST_STAGE, LAST_STAGE, N_MODELS, N_SENSORS, N_STAGES, STAGE_LEN, STAGE_START, USED,
};
use crate::parity::{Parity, PARITY_COEFFICIENTS, PARITY_ROWS};

#[cfg(any(test, feature = "host"))]
mod encode;
#[cfg(any(test, feature = "host"))]
pub use encode::{encode, MAX_HEADER_LEN};
#[cfg(test)]
mod tests;

/// First bytes of every blob.
pub const MAGIC: [u8; 4] = *b"NKPS";
/// Format version this core reads and writes.
/// Version 2 added the rails ([`ModelSet::rails`]) and the influence test's calibration;
/// version 3 the influence test's calibration reach; version 4
/// its tables for one excluded sensor, after the models' coefficients; version 5 the parity
/// check (its calibration in the header, its forward model after the influence tables).
pub const FORMAT_VERSION: u16 = 5;
/// Bytes before the postcard header.
pub const PREFIX_LEN: usize = 12;
const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// How the coefficients are laid out after the header.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Layout {
    /// Models in mask order, features in `features.rs` order, 6 outputs per feature.
    FeatureMajorDof6,
}

/// Everything in a blob but the coefficients.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// Number of sensors, 8.
    pub n_sensors: u8,
    /// Linear or quadratic models.
    pub kind: ModelKind,
    /// First mask stage, 2.
    pub first_stage: u8,
    /// Last mask stage, 5.
    pub last_stage: u8,
    /// Coefficient layout.
    pub layout: Layout,
    /// Number of models, 210.
    pub n_models: u16,
    /// Number of f32 after the header: the models' coefficients and the influence test's 8
    /// exclusion tables (960 values).
    pub n_coefficients: u32,
    /// Standardisation: `z = (reading - offset) / scale`, per sensor.
    pub offset: [f32; N_SENSORS],
    /// Standardisation scale per sensor (> 0).
    pub scale: [f32; N_SENSORS],
    /// Smallest reading of each sensor in the calibration data, ignoring values far outside
    /// the rest of the column (robust: see host-trainer's `robust_range`).
    pub range_lo: [f32; N_SENSORS],
    /// Largest reading of each sensor in the calibration data, ignoring values far outside
    /// the rest of the column.
    pub range_hi: [f32; N_SENSORS],
    /// Lower rail per sensor: the value at which its ADC saturates (readings `≤ rail_lo` are
    /// saturated, see `Estimate::saturated`), `-∞` when the sensor has no lower rail. Finite
    /// or `-∞`, never NaN.
    pub rail_lo: [f32; N_SENSORS],
    /// Upper rail per sensor (readings `≥ rail_hi` are saturated), `+∞` when none. Finite or
    /// `+∞`, never NaN.
    pub rail_hi: [f32; N_SENSORS],
    /// Variance thresholds of a sub-ensemble, per stage (2..=5) and pose component (mm², deg²).
    pub threshold: [[f32; N_DOF]; N_STAGES],
    /// Leave-one-out RMS error of a sub-ensemble's mean, per stage and pose component (mm, deg).
    pub accuracy: [[f32; N_DOF]; N_STAGES],
    /// Per-test false-alarm rate the thresholds were set for.
    pub false_alarm_rate: f32,
    /// Multiplier applied to the calibrated thresholds at training time.
    pub threshold_scale: f32,
    /// Calibration rows the models were fitted on.
    pub train_rows: u32,
    /// Seed of the training-row selection.
    pub seed: u64,
    /// Calibration of the influence test (see [`Influence`]).
    pub influence: Influence,
    /// Calibration of the parity check (see [`Parity`]).
    pub parity: Parity,
}

/// Number of f32 after the header of a blob of a kind: the 210 models' coefficients, the
/// influence test's exclusion tables and the parity check's forward model.
pub const fn n_coefficients(kind: ModelKind) -> usize {
    n_model_coefficients(kind) + EXCLUSION_COEFFICIENTS + PARITY_COEFFICIENTS
}

/// Number of coefficients of the 210 models of a kind.
#[allow(clippy::indexing_slicing)] // const-evaluated for the fixed tables
pub const fn n_model_coefficients(kind: ModelKind) -> usize {
    let mut n = 0;
    let mut s = 0;
    while s < N_STAGES {
        n += STAGE_LEN[s] * kind.n_features(N_SENSORS - FIRST_STAGE as usize - s);
        s += 1;
    }
    n * N_DOF
}

/// A blob placed at a 4-byte boundary, e.g.
/// `static BLOB: AlignedBlob<N> = AlignedBlob(*include_bytes!("models.bin"));`
#[repr(C, align(4))]
pub struct AlignedBlob<const N: usize>(pub [u8; N]);

impl<const N: usize> AlignedBlob<N> {
    /// The blob's bytes.
    pub const fn bytes(&self) -> &[u8] {
        &self.0
    }
}

/// A validated model blob: the header, read once, and the coefficients, left in place.
#[derive(Clone, Debug)]
pub struct ModelSet<'a> {
    header: Header,
    coef: &'a [[f32; N_DOF]],
    inv_scale: [f32; N_SENSORS],
    /// Start row (feature index over all models) of each stage.
    stage_row: [usize; N_STAGES],
    /// First row of the exclusion tables (after the models' rows).
    exclusion_row: usize,
}

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    let s = b.get(at..at + 2)?;
    Some(u16::from_le_bytes([*s.first()?, *s.get(1)?]))
}

fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    let s: [u8; 4] = b.get(at..at + 4)?.try_into().ok()?;
    Some(u32::from_le_bytes(s))
}

const fn align4(n: usize) -> usize {
    (n + 3) & !3
}

fn positive(x: f32) -> bool {
    x.is_finite() && x > 0.0
}

/// Positive, finite, and with a finite reciprocal: a number the estimator may divide by
/// (a scale or threshold of 1e-45 passes `positive` but turns `1/x` into infinity).
fn divisor(x: f32) -> bool {
    positive(x) && (1.0 / x).is_finite()
}

impl<'a> ModelSet<'a> {
    /// Validates a blob and returns the model set that reads its coefficients in place.
    ///
    /// Checks, in this order: length of the prefix, magic, version, declared length, CRC,
    /// header, every count against the 210 masks, alignment, finiteness of every number.
    pub fn from_bytes(bytes: &'a [u8]) -> Result<Self> {
        let found = bytes.len() as u32;
        let truncated = |needed: usize| Error::Truncated {
            needed: needed as u32,
            found,
        };
        if bytes.len() < PREFIX_LEN + 4 {
            return Err(truncated(PREFIX_LEN + 4));
        }
        if bytes.get(..4) != Some(&MAGIC[..]) {
            return Err(Error::BadMagic);
        }
        let version = u16_at(bytes, 4).ok_or(truncated(PREFIX_LEN))?;
        if version != FORMAT_VERSION {
            return Err(Error::UnsupportedVersion {
                found: version,
                supported: FORMAT_VERSION,
            });
        }
        let header_len = usize::from(u16_at(bytes, 6).ok_or(truncated(PREFIX_LEN))?);
        let total = u32_at(bytes, 8).ok_or(truncated(PREFIX_LEN))? as usize;
        if bytes.len() < total {
            return Err(truncated(total));
        }
        if bytes.len() > total {
            return Err(Error::TrailingBytes {
                expected: total as u32,
                found,
            });
        }
        let coef_start = align4(PREFIX_LEN + header_len);
        if total < coef_start + 4 {
            return Err(Error::HeaderInvalid);
        }
        let body_end = total - 4;
        let body = bytes.get(..body_end).ok_or(truncated(total))?;
        let stored = u32_at(bytes, body_end).ok_or(truncated(total))?;
        let computed = CRC.checksum(body);
        if stored != computed {
            return Err(Error::CrcMismatch { stored, computed });
        }
        let header_bytes = bytes
            .get(PREFIX_LEN..PREFIX_LEN + header_len)
            .ok_or(Error::HeaderInvalid)?;
        let header: Header = match postcard::from_bytes(header_bytes) {
            Ok(h) => h,
            Err(_) => return Err(Error::HeaderInvalid),
        };
        Self::check_header(&header)?;
        let coef_bytes = body.get(coef_start..).ok_or(Error::HeaderInvalid)?;
        let n_coef = header.n_coefficients as usize;
        if coef_bytes.len() != n_coef * 4 {
            return Err(Error::CoefficientCount {
                found: (coef_bytes.len() / 4) as u32,
                expected: header.n_coefficients,
            });
        }
        let coef: &[[f32; N_DOF]] = match bytemuck::try_cast_slice(coef_bytes) {
            Ok(c) => c,
            Err(_) => return Err(Error::Misaligned),
        };
        if let Some(index) = coef.iter().flatten().position(|c| !c.is_finite()) {
            return Err(Error::NonFiniteCoefficient {
                index: index as u32,
            });
        }
        let mut stage_row = [0; N_STAGES];
        let mut row = 0;
        for (start, stage) in stage_row.iter_mut().zip(Stage::ALL) {
            *start = row;
            let k = N_SENSORS - usize::from(stage.get());
            row += stage.of(&STAGE_LEN) * header.kind.n_features(k);
        }
        let inv_scale = header.scale.map(|s| 1.0 / s);
        let set = ModelSet {
            header,
            coef,
            inv_scale,
            stage_row,
            exclusion_row: row,
        };
        // Finite already (every coefficient is); each σ must be a divisor too.
        for e in 0..N_SENSORS {
            if !set
                .exclusion(e)
                .map(Table::from_rows)
                .is_some_and(|t| t.valid())
            {
                return Err(Error::BadInfluence);
            }
        }
        Ok(set)
    }

    /// Validates a blob at the start of a memory region (a flash sector of its own, a RAM
    /// buffer it was copied into) and returns the model set that reads it in place.
    ///
    /// The blob's length is the one its prefix declares; the bytes of the region after it are
    /// not read (erased flash reads 0xFF, QEMU's unwritten memory 0x00). The blob itself gets
    /// every check of [`ModelSet::from_bytes`], which stays strict about trailing bytes. A
    /// region that holds no blob (erased, zeroed) fails on the magic; one too short for the
    /// length its prefix declares is [`Error::Truncated`].
    pub fn from_region(region: &'a [u8]) -> Result<Self> {
        let blob = match u32_at(region, 8) {
            // A declared length the region holds, at least a prefix and a CRC: the blob.
            Some(total) if total as usize >= PREFIX_LEN + 4 => {
                region.get(..total as usize).unwrap_or(region)
            }
            // No usable length: the whole region, so that `from_bytes` reports the first check
            // it fails (prefix, magic, version, then the declared length).
            _ => region,
        };
        Self::from_bytes(blob)
    }

    /// The parity check: its calibration and forward model.
    pub fn parity(&self) -> Option<(&Parity, &'a [[f32; N_DOF]; PARITY_ROWS])> {
        Some((&self.header.parity, self.parity_rows()?))
    }

    /// The parity check's forward model (after the exclusion tables).
    pub(crate) fn parity_rows(&self) -> Option<&'a [[f32; N_DOF]; PARITY_ROWS]> {
        let start = self.exclusion_row + N_SENSORS * TABLE_ROWS;
        self.coef.get(start..)?.first_chunk::<PARITY_ROWS>()
    }

    /// The influence test's table for excluded sensor `e` (0-based), in place in the blob
    /// (layout of [`TABLE_ROWS`]; `None` for `e ≥ 8`).
    pub(crate) fn exclusion(&self, e: usize) -> Option<&'a [[f32; N_DOF]; TABLE_ROWS]> {
        if e >= N_SENSORS {
            return None;
        }
        let start = self.exclusion_row + e * TABLE_ROWS;
        self.coef.get(start..)?.first_chunk::<TABLE_ROWS>()
    }

    /// The influence test's table for excluded sensor `e` (0-based), copied out of the blob
    /// (`None` for `e ≥ 8`; the estimator reads it in place). Host tools.
    #[cfg(any(test, feature = "host"))]
    pub fn exclusion_table(&self, e: usize) -> Option<Table> {
        self.exclusion(e).map(Table::from_rows)
    }

    pub(crate) fn check_header(h: &Header) -> Result<()> {
        if usize::from(h.n_sensors) != N_SENSORS {
            return Err(Error::SensorCount { found: h.n_sensors });
        }
        if h.first_stage != FIRST_STAGE || h.last_stage != LAST_STAGE {
            return Err(Error::Stages {
                first: h.first_stage,
                last: h.last_stage,
            });
        }
        if usize::from(h.n_models) != N_MODELS {
            return Err(Error::ModelCount {
                found: h.n_models,
                expected: N_MODELS as u16,
            });
        }
        let expected = n_coefficients(h.kind) as u32;
        if h.n_coefficients != expected {
            return Err(Error::CoefficientCount {
                found: h.n_coefficients,
                expected,
            });
        }
        for s in 0..N_SENSORS {
            let (Some(&o), Some(&sc), Some(&lo), Some(&hi)) = (
                h.offset.get(s),
                h.scale.get(s),
                h.range_lo.get(s),
                h.range_hi.get(s),
            ) else {
                return Err(Error::BadSensorCalibration { sensor: s as u8 });
            };
            if !o.is_finite() || !divisor(sc) || !lo.is_finite() || !hi.is_finite() || lo > hi {
                return Err(Error::BadSensorCalibration { sensor: s as u8 });
            }
            // Rails: NaN, a lower rail at +∞, an upper one at −∞, or crossed rails are not
            // rails (the comparisons below are all false for NaN).
            let (Some(&rl), Some(&rh)) = (h.rail_lo.get(s), h.rail_hi.get(s)) else {
                return Err(Error::BadSensorCalibration { sensor: s as u8 });
            };
            if !(rl < f32::INFINITY && rh > f32::NEG_INFINITY && rl < rh) {
                return Err(Error::BadSensorCalibration { sensor: s as u8 });
            }
        }
        for (s, (thr, acc)) in h.threshold.iter().zip(&h.accuracy).enumerate() {
            for (d, (&t, &a)) in thr.iter().zip(acc).enumerate() {
                if !divisor(t) || !a.is_finite() || a < 0.0 {
                    return Err(Error::BadThreshold {
                        stage: FIRST_STAGE + s as u8,
                        dof: d as u8,
                    });
                }
            }
        }
        if !h.false_alarm_rate.is_finite() || !positive(h.threshold_scale) {
            return Err(Error::HeaderInvalid);
        }
        if !h.influence.valid() {
            return Err(Error::BadInfluence);
        }
        if !h.parity.valid() {
            return Err(Error::BadParity);
        }
        Ok(())
    }

    /// The blob's header: every field as the trainer wrote it (host tools; firmware reads
    /// what it needs through [`ModelSet::range`], [`ModelSet::rails`], [`ModelSet::seed`] and
    /// [`ModelSet::train_rows`]).
    #[cfg(feature = "host")]
    pub fn header(&self) -> &Header {
        &self.header
    }

    /// The blob's header (crate-private without the `host` feature).
    #[cfg(not(feature = "host"))]
    pub(crate) fn header(&self) -> &Header {
        &self.header
    }

    /// Each sensor's calibrated range `(lo, hi)`, from robust statistics of the calibration
    /// data (mm or counts, as the sensor reads). Readings outside it widened by the
    /// configured margin are invalid.
    pub fn range(&self) -> (&[f32; N_SENSORS], &[f32; N_SENSORS]) {
        (&self.header.range_lo, &self.header.range_hi)
    }

    /// Each sensor's ADC rails `(lo, hi)`: a reading at or beyond one is saturated
    /// (−∞ / +∞ where the sensor has none).
    pub fn rails(&self) -> (&[f32; N_SENSORS], &[f32; N_SENSORS]) {
        (&self.header.rail_lo, &self.header.rail_hi)
    }

    /// Number of calibration rows the models were fitted on.
    pub fn train_rows(&self) -> u32 {
        self.header.train_rows
    }

    /// The trainer's seed (with [`ModelSet::train_rows`], identifies a fit in a log).
    pub fn seed(&self) -> u64 {
        self.header.seed
    }

    /// Linear or quadratic.
    pub fn kind(&self) -> ModelKind {
        self.header.kind
    }

    /// All coefficients, one `[f32; 6]` row per feature, in blob order (host tools).
    #[cfg(any(test, feature = "host"))]
    pub fn coefficients(&self) -> &'a [[f32; N_DOF]] {
        self.coef
    }

    /// Coefficient rows of one model (empty for an index ≥ 210; host tools).
    #[cfg(any(test, feature = "host"))]
    pub fn model_coefficients(&self, model: usize) -> &'a [[f32; N_DOF]] {
        if model >= N_MODELS {
            return &[];
        }
        let stage = Stage::of_model(model);
        let nf = self
            .header
            .kind
            .n_features(N_SENSORS - usize::from(stage.get()));
        let start = stage.of(&self.stage_row) + (model - stage.of(&STAGE_START)) * nf;
        self.coef.get(start..start + nf).unwrap_or(&[])
    }

    /// Standardised readings `z = (reading - offset) / scale`. Non-finite readings must be
    /// replaced by the caller (the estimator uses the offset, i.e. `z = 0`). Host tools; the
    /// estimator calls the crate-private `standardised`.
    #[cfg(feature = "host")]
    pub fn standardise(&self, readings: &[f32; N_SENSORS]) -> [f32; N_SENSORS] {
        self.standardised(readings)
    }

    /// Prediction of model `model` (0..210) from all 8 standardised readings; the model reads
    /// only its unmasked ones. An index ≥ 210 predicts NaN (never a plausible pose). Host
    /// tools; the estimator calls the crate-private `prediction`.
    #[cfg(feature = "host")]
    pub fn predict(&self, model: usize, z: &[f32; N_SENSORS]) -> [f32; N_DOF] {
        self.prediction(model, z)
    }

    /// See [`ModelSet::standardise`].
    pub(crate) fn standardised(&self, readings: &[f32; N_SENSORS]) -> [f32; N_SENSORS] {
        let mut z = [0.0; N_SENSORS];
        for (((z, r), o), s) in z
            .iter_mut()
            .zip(readings)
            .zip(&self.header.offset)
            .zip(&self.inv_scale)
        {
            *z = (r - o) * s;
        }
        z
    }

    /// See [`ModelSet::predict`]: NaN for an index ≥ 210, so that a bad index can only make
    /// the estimate unreliable, never a pose of zeros.
    pub(crate) fn prediction(&self, model: usize, z: &[f32; N_SENSORS]) -> [f32; N_DOF] {
        let Some(&used) = USED.get(model) else {
            return [f32::NAN; N_DOF];
        };
        // One fully unrolled kernel per (kind, sensors read): the row count is part of the
        // type, checked once here by `first_chunk`, never in the loop.
        macro_rules! kernel {
            ($f:ident, $stage:expr, $k:literal, $nf:literal) => {{
                let row0 = $stage.of(&self.stage_row);
                let first = $stage.of(&STAGE_START);
                let start = row0 + model.wrapping_sub(first) * $nf;
                match self.coef.get(start..).and_then(|c| c.first_chunk::<$nf>()) {
                    Some(c) => $f::<$k, $nf>(&gather(z, &used), c),
                    None => [f32::NAN; N_DOF],
                }
            }};
        }
        match (self.header.kind, Stage::of_model(model)) {
            (ModelKind::Quadratic, Stage::S2) => kernel!(predict_quadratic, Stage::S2, 6, 28),
            (ModelKind::Quadratic, Stage::S3) => kernel!(predict_quadratic, Stage::S3, 5, 21),
            (ModelKind::Quadratic, Stage::S4) => kernel!(predict_quadratic, Stage::S4, 4, 15),
            (ModelKind::Quadratic, Stage::S5) => kernel!(predict_quadratic, Stage::S5, 3, 10),
            (ModelKind::Linear, Stage::S2) => kernel!(predict_linear, Stage::S2, 6, 7),
            (ModelKind::Linear, Stage::S3) => kernel!(predict_linear, Stage::S3, 5, 6),
            (ModelKind::Linear, Stage::S4) => kernel!(predict_linear, Stage::S4, 4, 5),
            (ModelKind::Linear, Stage::S5) => kernel!(predict_linear, Stage::S5, 3, 4),
        }
    }
}

#[inline(always)]
fn gather<const K: usize>(z: &[f32; N_SENSORS], used: &[u8; 6]) -> [f32; K] {
    let mut out = [0.0; K];
    for (o, &u) in out.iter_mut().zip(used) {
        *o = z.get(usize::from(u & 7)).copied().unwrap_or(0.0);
    }
    out
}
