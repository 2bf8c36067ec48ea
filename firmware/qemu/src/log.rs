//! The one place that decides how fault events are logged: through defmt (feature `defmt`,
//! semihosting transport) or not at all.

use estimator_core::Event;

#[cfg(feature = "defmt")]
use defmt_semihosting as _; // the global defmt logger

/// Logs an estimator event (isolation, re-admission, unreliable).
#[cfg(feature = "defmt")]
pub fn event(e: &Event) {
    defmt::info!("estimator event: {}", e);
}

/// Logs an estimator event: no logger in this build.
#[cfg(not(feature = "defmt"))]
pub fn event(e: &Event) {
    let _ = e;
}
