//! neck-sim: a simulated tendon-driven continuum neck, the test bench of neck-pose.
//!
//! - [`neck`]: the quasi-static physical model (one constant-strain Cosserat segment, tendons at
//!   constant tension, a head under gravity, manufacturing offsets) and how its sensors are read
//!   (absolute or incremental encoders, length sensors in mm or as ADC counts with a rail, or
//!   every sensor in counts of a sensor board whose amplifiers saturate on a plateau below full
//!   scale);
//! - [`design`]: the neck designs detection is judged on, and which sensors share a converter;
//! - [`trajectory`]: static calibration poses and smooth trajectories of holds and moves;
//! - [`faults`]: sensor faults (zero, freeze, NaN, bias, gain, drift, noise, dropouts) injected on
//!   the delivered readings, converter faults on a group of sensors (a common-mode offset, a
//!   common gain error), and sets of several faults at once.
//!
//! It knows nothing of the estimator: the estimator's crates use it to make data.
#![deny(missing_docs)]

pub mod design;
pub mod faults;
pub mod neck;
pub mod trajectory;
