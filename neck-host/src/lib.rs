//! neck-host: what the host tools of neck-pose share, so that no tool imports another for its
//! utilities: the blob file in 4-byte-aligned memory ([`BlobBuf`]), pose error and mean ± sd
//! ([`metrics`]), the static accuracy of a blob ([`accuracy`]), the `l1,l4` names of a sensor
//! set ([`sensor_names`]), markdown tables ([`table`]), counted work and its progress bar
//! ([`progress`]), the bundled plot font ([`font`]), the simulated calibration set as the
//! calibration CSV holds it ([`calibration`]) and the error type of the tools ([`SimError`]).
#![deny(missing_docs)]

pub mod accuracy;
pub mod blob;
pub mod calibration;
pub mod error;
pub mod font;
pub mod metrics;
pub mod progress;
pub mod sensors;
pub mod table;

pub use blob::BlobBuf;
pub use error::SimError;
pub use metrics::{pose_error, MeanSd};
pub use sensors::{sensor_name, sensor_names};

/// Sample rate of the neck (Hz): the simulated streams', and a replay's when the stream has
/// no `t` column and no `--rate` is given. The core's default sample period
/// (`estimator_core::Config::default()`) is its inverse (a test checks it).
pub const RATE_HZ: f64 = 300.0;

#[cfg(test)]
mod tests {
    #[test]
    fn the_cores_default_period_is_the_hosts_rate() {
        let period = estimator_core::Config::default().sample_period_s();
        assert_eq!(period, (1.0 / super::RATE_HZ) as f32);
    }
}
