//! The one error type of the core: what can be wrong with a model blob (or a run-time
//! configuration value).

use core::fmt;

/// Result of the core's fallible operations.
pub type Result<T> = core::result::Result<T, Error>;

/// Why a model blob was rejected (or could not be written).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Error {
    /// The blob is shorter than its fixed prefix or than the length it declares.
    Truncated {
        /// Bytes the blob needs.
        needed: u32,
        /// Bytes present.
        found: u32,
    },
    /// The blob has bytes after its declared end.
    TrailingBytes {
        /// Bytes the blob declares.
        expected: u32,
        /// Bytes present.
        found: u32,
    },
    /// The first four bytes are not the neck-pose magic: not a model blob.
    BadMagic,
    /// The blob was written in a format version this core does not read.
    UnsupportedVersion {
        /// Version in the blob.
        found: u16,
        /// Version this core reads.
        supported: u16,
    },
    /// The CRC-32 over the blob does not match: corrupted in storage or transfer.
    CrcMismatch {
        /// CRC stored at the end of the blob.
        stored: u32,
        /// CRC computed over the bytes.
        computed: u32,
    },
    /// The header could not be decoded.
    HeaderInvalid,
    /// The header declares another number of sensors than the 8 this core handles.
    SensorCount {
        /// Sensors declared.
        found: u8,
    },
    /// The header declares other mask stages than 2..=5.
    Stages {
        /// First stage declared.
        first: u8,
        /// Last stage declared.
        last: u8,
    },
    /// The header declares another number of models than the 210 masks.
    ModelCount {
        /// Models declared.
        found: u16,
        /// Models of the 210 masks.
        expected: u16,
    },
    /// The number of coefficients does not match the model kind and the 210 masks.
    CoefficientCount {
        /// Coefficients declared.
        found: u32,
        /// Coefficients the layout needs.
        expected: u32,
    },
    /// The coefficients are not 4-byte aligned in memory (place the blob in an `AlignedBlob`).
    Misaligned,
    /// A coefficient is NaN or infinite.
    NonFiniteCoefficient {
        /// Index of the coefficient among all of them.
        index: u32,
    },
    /// A sensor's standardisation (offset, scale), calibrated range or rails are not usable.
    BadSensorCalibration {
        /// Sensor index, 0-based (sensor `l{sensor+1}`).
        sensor: u8,
    },
    /// A detection threshold or accuracy figure is not finite and positive.
    BadThreshold {
        /// Stage, 2..=5.
        stage: u8,
        /// Pose component, 0..6 (x, y, z, θx, θy, θz).
        dof: u8,
    },
    /// The influence test's table has a non-finite number or a spread or threshold that is
    /// not positive.
    BadInfluence,
    /// The parity check's calibration has a non-finite number, or a spread or level that is
    /// not positive.
    BadParity,
    /// The output buffer is too small for the blob being written.
    BufferTooSmall {
        /// Bytes needed.
        needed: u32,
    },
    /// A run-time [`Config`](crate::Config) value is out of its domain (e.g. a duration that
    /// is not positive and finite); the configuration was left unchanged.
    InvalidConfig {
        /// Name of the parameter (`stale_s`, `sample_period_s`, …).
        parameter: &'static str,
    },
}

impl fmt::Display for Error {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match *self {
            Error::Truncated { needed, found } => {
                write!(f, "blob truncated: needs {needed} bytes, has {found}")
            }
            Error::TrailingBytes { expected, found } => {
                write!(f, "blob has trailing bytes: declares {expected} bytes, has {found}")
            }
            Error::BadMagic => f.write_str("not a neck-pose model blob (bad magic)"),
            Error::UnsupportedVersion { found, supported } => write!(
                f,
                "blob format version {found} is not supported (this build reads version {supported}); refit with the matching host-trainer"
            ),
            Error::CrcMismatch { stored, computed } => write!(
                f,
                "blob CRC mismatch (stored {stored:#010x}, computed {computed:#010x}): the blob is corrupted"
            ),
            Error::HeaderInvalid => f.write_str("blob header cannot be decoded"),
            Error::SensorCount { found } => {
                write!(f, "blob is for {found} sensors, this core handles 8")
            }
            Error::Stages { first, last } => {
                write!(f, "blob holds mask stages {first}..={last}, expected 2..=5")
            }
            Error::ModelCount { found, expected } => {
                write!(f, "blob declares {found} models, expected {expected}")
            }
            Error::CoefficientCount { found, expected } => {
                write!(f, "blob declares {found} coefficients, the layout needs {expected}")
            }
            Error::Misaligned => f.write_str(
                "blob coefficients are not 4-byte aligned in memory; place the blob in an AlignedBlob",
            ),
            Error::NonFiniteCoefficient { index } => {
                write!(f, "coefficient {index} is not finite")
            }
            Error::BadSensorCalibration { sensor } => write!(
                f,
                "sensor l{} has an unusable standardisation, range or rail",
                u16::from(sensor) + 1
            ),
            Error::BadThreshold { stage, dof } => {
                write!(f, "threshold of stage {stage}, pose component {dof} is not finite and positive")
            }
            Error::BadInfluence => f.write_str("influence test table is not finite and positive"),
            Error::BadParity => f.write_str("parity check calibration is not finite and positive"),
            Error::BufferTooSmall { needed } => {
                write!(f, "output buffer too small: {needed} bytes needed")
            }
            Error::InvalidConfig { parameter } => {
                write!(f, "invalid estimator configuration: {parameter} is out of its domain")
            }
        }
    }
}

impl core::error::Error for Error {}
