//! Fault-tolerant six-DoF pose estimation for tendon-driven continuum mechanisms, after
//! Raffin, Deutschmann & Stulp (2021), for the microcontroller on the actuator board.
//!
//! Eight length sensors (4 tendon encoders, 4 extra length sensors) feed an ensemble of 210
//! linear or quadratic regression models, one per mask of 2..=5 sensors left out. The spread
//! of the sub-ensembles that do not read a hypothesised faulty set detects and isolates up to
//! four failed sensors, and the pose keeps coming from the models that do not read them.
//!
//! Why `no_std` and no allocator: the estimator runs in a hard real-time loop (300 Hz) next
//! to the tendon controllers. Its state is a fixed-size struct, the 210 models stay in flash
//! where the blob was placed ([`ModelSet`] reads them in place), and every step has a bounded,
//! data-independent worst case (all 210 models once). No input — sensor values or blob
//! bytes — can make it panic.
//!
//! ```
//! use estimator_core::{Estimator, ModelSet, Status};
//!
//! fn run(blob: &[u8], samples: &[[f32; 8]]) -> Result<(), estimator_core::Error> {
//!     let models = ModelSet::from_bytes(blob)?; // magic, version, counts, CRC, finiteness
//!     let mut estimator = Estimator::new(&models);
//!     for readings in samples {
//!         let e = estimator.step(readings);
//!         if e.status == Status::Unreliable {
//!             // hold the last trusted pose, stop closed-loop control
//!         }
//!         while let Some(_event) = estimator.pop_event() { /* log it */ }
//!     }
//!     Ok(())
//! }
//! # let _ = run;
//! ```
//!
//! # Cargo features
//! - `defmt`: `defmt::Format` for the error, status, event and estimate types.
//! - `host`: the host tools' API (host-trainer, firmware-sim, fuzzing, tests), never needed by
//!   a firmware loop: the blob encoder (`encode`), the public modules `blob`, `masks`
//!   (the mask tables `MASKS`, `USED`, `MODEL_OF_MASK`, `STAGE_START`, …), `features` and
//!   `influence` (with `Influence::inert`), the blob's `Header` (all its fields, through
//!   `ModelSet::header`) and `Layout`, and `ModelSet::predict`, `standardise`,
//!   `coefficients`, `model_coefficients` and `exclusion_table`. Without it, firmware reads
//!   what a blob says about its sensors through `ModelSet::range`, `rails`, `seed` and
//!   `train_rows`.
#![cfg_attr(not(test), no_std)]
#![forbid(unsafe_code)]
#![deny(missing_docs)]
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]
#![cfg_attr(
    test,
    allow(clippy::unwrap_used, clippy::indexing_slicing, clippy::expect_used)
)]

#[cfg(not(target_endian = "little"))]
compile_error!("the model blob stores little-endian f32 read in place: little-endian targets only");

// The modules a firmware user needs nothing from beyond the re-exports below are public only
// with the `host` feature: the blob encoder, the mask tables, the feature expansion, single
// model predictions and the influence table's construction are for the host tools (trainer,
// simulator, fuzzing, tests), not for a firmware loop.
#[cfg(feature = "host")]
pub mod blob;
#[cfg(not(feature = "host"))]
mod blob;
mod detector;
mod ensemble;
pub mod error;
mod estimator;
#[cfg(feature = "host")]
pub mod features;
#[cfg(not(feature = "host"))]
mod features;
#[cfg(feature = "host")]
pub mod influence;
#[cfg(not(feature = "host"))]
mod influence;
#[cfg(feature = "host")]
pub mod masks;
#[cfg(not(feature = "host"))]
mod masks;
#[cfg(feature = "host")]
pub mod parity;
#[cfg(not(feature = "host"))]
mod parity;
mod real;
mod sensors;
#[cfg(test)]
mod testkit;

#[cfg(feature = "host")]
pub use blob::{encode, n_coefficients, n_model_coefficients, Header, Layout};
pub use blob::{AlignedBlob, ModelSet, FORMAT_VERSION};
pub use detector::{MAX_DEEPER_STAGES, MAX_STEP_EVALUATIONS};
pub use error::{Error, Result};
pub use estimator::{
    Config, Estimate, Estimator, Event, FaultKind, Status, EVENT_CAPACITY, MIN_READMIT_SAMPLES,
    MIN_STALE_SAMPLES,
};
pub use features::{ModelKind, N_DOF};
#[cfg(feature = "host")]
pub use influence::Influence;
pub use masks::{N_MODELS, N_SENSORS};
pub use parity::Parity;
pub use real::Real;
pub use sensors::{Members, SensorSet};
