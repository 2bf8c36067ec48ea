//! The run-time configuration of the estimator: the tuning of its screens and of
//! re-admission, validated value by value.

use crate::error::{Error, Result};
use crate::masks::N_SENSORS;

/// Fewest samples the stale check counts before it flags a repeated reading, whatever
/// [`Config::stale_s`] and the sample period: a slow loop (10 Hz) or a short window must not
/// turn two equal quantised readings into a fault.
pub const MIN_STALE_SAMPLES: u32 = 8;

/// Fewest consistent samples a latched sensor needs before it is re-admitted.
pub const MIN_READMIT_SAMPLES: u32 = 1;

/// Tuning of the run-time checks. The detection thresholds themselves come from the blob.
///
/// The fields are private: every value goes through a `with_*` setter, which rejects values
/// out of their domain with [`Error::InvalidConfig`] (the configuration is left as it was), so
/// a `Config` always holds usable values. Durations are in seconds and converted to sample
/// counts with [`Config::sample_period_s`] ([`Config::stale_samples`],
/// [`Config::readmit_samples`]).
///
/// ```
/// use estimator_core::Config;
/// let c = Config::default().with_sample_period_s(0.01)?.with_stale_s(0.3)?;
/// assert_eq!((c.stale_samples(), c.readmit_samples()), (30, 100));
/// assert!(Config::default().with_stale_s(f32::NAN).is_err());
/// # Ok::<(), estimator_core::Error>(())
/// ```
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Config {
    sample_period_s: f32,
    stale_s: f32,
    moving_sensors: u8,
    moving_fraction: f32,
    readmit_s: f32,
    readmit_ratio: f32,
    range_margin: f32,
    threshold_scale: f32,
}

impl Default for Config {
    /// A 300 Hz loop; stale after 0.5 s, re-admission after 1 s; 3 other sensors moving by
    /// more than 0.2 % of their calibrated span; re-admission ratio 0.5; range margin 100 %;
    /// thresholds as calibrated.
    ///
    /// Why 0.5 s and not less: a quantised (integer-count) sensor legitimately holds its value
    /// while the neck moves slowly along a direction that barely changes its length.
    fn default() -> Self {
        Config {
            sample_period_s: 1.0 / 300.0,
            stale_s: 0.5,
            moving_sensors: 3,
            moving_fraction: 0.01,
            readmit_s: 1.0,
            readmit_ratio: 0.5,
            range_margin: 1.0,
            threshold_scale: 1.0,
        }
    }
}

fn positive_finite(x: f32) -> bool {
    x.is_finite() && x > 0.0
}

/// `Ok(())` if `ok`, else the typed error naming `parameter`.
fn check(ok: bool, parameter: &'static str) -> Result<()> {
    if ok {
        Ok(())
    } else {
        Err(Error::InvalidConfig { parameter })
    }
}

/// `ceil(duration / period)` as a sample count, at least `min`. An excess below 1e-3 of a
/// sample is float rounding (0.5 s at 1/300 s is 150.00001 in f32) and is ignored; the
/// count saturates at `u32::MAX`.
fn samples(duration: f32, period: f32, min: u32) -> u32 {
    let n = libm::ceilf(duration / period - 1e-3);
    // `as` saturates (and maps NaN to 0): never a panic.
    (n as u32).max(min)
}

impl Config {
    /// Time between two calls of [`Estimator::step`](crate::Estimator::step) (s). Default 1/300 s.
    pub fn sample_period_s(&self) -> f32 {
        self.sample_period_s
    }
    /// How long a reading may repeat bit for bit, while the others move, before it is stale
    /// (s). Default 0.5 s.
    pub fn stale_s(&self) -> f32 {
        self.stale_s
    }
    /// The stale window in samples: `max(ceil(stale_s / sample_period_s), MIN_STALE_SAMPLES)`
    /// (see [`MIN_STALE_SAMPLES`]). It is also the window over which the other sensors must
    /// have moved.
    pub fn stale_samples(&self) -> u32 {
        samples(self.stale_s, self.sample_period_s, MIN_STALE_SAMPLES)
    }
    /// Other sensors that must be moving for a repeated reading to count as stuck. Default 3.
    pub fn moving_sensors(&self) -> u8 {
        self.moving_sensors
    }
    /// How far a sensor must move to count as moving, as a fraction of its calibrated span
    /// (`range_hi − range_lo` of the blob): a sensor is moving while it moved by more than
    /// this within the last stale window, so a converter's flicker around a still value does
    /// not count: ±2 counts of a 10-bit converter whose calibrated span is 400 counts (40 % of
    /// its full scale, as on a recorded neck) is 4 counts peak to peak, 1 % of the span.
    /// Default 0.01.
    pub fn moving_fraction(&self) -> f32 {
        self.moving_fraction
    }
    /// How long a latched sensor must stay consistent before it is re-admitted (s). Default 1 s.
    pub fn readmit_s(&self) -> f32 {
        self.readmit_s
    }
    /// The re-admission time in samples: `max(ceil(readmit_s / sample_period_s), 1)`.
    pub fn readmit_samples(&self) -> u32 {
        samples(self.readmit_s, self.sample_period_s, MIN_READMIT_SAMPLES)
    }
    /// Largest score (test ratio) of the re-admission check. Recovery is stricter than
    /// detection, which excludes above 1: hysteresis, so a sensor near the limit does not
    /// flicker in and out. Default 0.5.
    pub fn readmit_ratio(&self) -> f32 {
        self.readmit_ratio
    }
    /// Margin around the calibrated range of each sensor, as a fraction of that range,
    /// outside which a reading is invalid — or, on a converter channel (finite rails on both
    /// sides) and within its rails, out of calibration: left out of the pose like a reading
    /// at a rail, not a fault. Default 1 (100 % of the span on either side).
    pub fn range_margin(&self) -> f32 {
        self.range_margin
    }
    /// Run-time multiplier of the blob's variance thresholds. Default 1.
    pub fn threshold_scale(&self) -> f32 {
        self.threshold_scale
    }

    /// Sets [`Config::sample_period_s`] (positive and finite).
    pub fn with_sample_period_s(mut self, s: f32) -> Result<Self> {
        check(positive_finite(s), "sample_period_s")?;
        self.sample_period_s = s;
        Ok(self)
    }
    /// Sets [`Config::stale_s`] (positive and finite).
    pub fn with_stale_s(mut self, s: f32) -> Result<Self> {
        check(positive_finite(s), "stale_s")?;
        self.stale_s = s;
        Ok(self)
    }
    /// Sets [`Config::moving_sensors`] (1..=7).
    pub fn with_moving_sensors(mut self, n: u8) -> Result<Self> {
        check((1..N_SENSORS as u8).contains(&n), "moving_sensors")?;
        self.moving_sensors = n;
        Ok(self)
    }
    /// Sets [`Config::moving_fraction`] (finite, ≥ 0; 0 counts any change as motion).
    pub fn with_moving_fraction(mut self, f: f32) -> Result<Self> {
        check(f.is_finite() && f >= 0.0, "moving_fraction")?;
        self.moving_fraction = f;
        Ok(self)
    }
    /// Sets [`Config::readmit_s`] (positive and finite).
    pub fn with_readmit_s(mut self, s: f32) -> Result<Self> {
        check(positive_finite(s), "readmit_s")?;
        self.readmit_s = s;
        Ok(self)
    }
    /// Sets [`Config::readmit_ratio`] (in (0, 1]).
    pub fn with_readmit_ratio(mut self, ratio: f32) -> Result<Self> {
        check(ratio > 0.0 && ratio <= 1.0, "readmit_ratio")?;
        self.readmit_ratio = ratio;
        Ok(self)
    }
    /// Sets [`Config::range_margin`] (finite, ≥ 0).
    pub fn with_range_margin(mut self, margin: f32) -> Result<Self> {
        check(margin.is_finite() && margin >= 0.0, "range_margin")?;
        self.range_margin = margin;
        Ok(self)
    }
    /// Sets [`Config::threshold_scale`] (positive and finite).
    pub fn with_threshold_scale(mut self, scale: f32) -> Result<Self> {
        check(positive_finite(scale), "threshold_scale")?;
        self.threshold_scale = scale;
        Ok(self)
    }
}
