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

pub mod blob;
mod detector;
mod ensemble;
pub mod error;
mod estimator;
pub mod features;
pub mod influence;
pub mod masks;

pub use blob::{encode, n_coefficients, AlignedBlob, Header, Layout, ModelSet, FORMAT_VERSION};
pub use error::{Error, Result};
pub use estimator::{
    Config, Estimate, Estimator, Event, FaultKind, Status, EVENT_CAPACITY, MIN_READMIT_SAMPLES,
    MIN_STALE_SAMPLES,
};
pub use features::{ModelKind, N_DOF};
pub use masks::{N_MODELS, N_SENSORS};
