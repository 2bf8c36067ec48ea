//! The run-time screens of one sample, before any model is evaluated: invalid readings
//! (NaN, infinite, far outside the calibrated range), readings at their ADC rail or, on a
//! converter channel, outside its calibration, and stale (frozen) sensors.

use super::Estimator;
use crate::masks::N_SENSORS;
use crate::sensors::SensorSet;

/// Per-sensor state of the run-time checks.
#[derive(Clone, Copy, Debug)]
pub(super) struct SensorState {
    /// Bits of the previous reading.
    last: u32,
    /// Samples the reading has repeated bit for bit while enough others were moving.
    repeats: u32,
    /// Reading at the last time the sensor moved by more than its dead band (NaN: none yet).
    anchor: f32,
    /// Sample of that last move.
    moved_at: Option<u32>,
    /// First sample of the current run of consistent checks while latched.
    pub(super) clean_since: Option<u32>,
}

impl Default for SensorState {
    fn default() -> Self {
        SensorState {
            last: 0,
            repeats: 0,
            anchor: f32::NAN,
            moved_at: None,
            clean_since: None,
        }
    }
}

/// What the screening of one sample found.
#[derive(Clone, Copy, Debug)]
pub(super) struct Screen {
    pub(super) invalid: SensorSet,
    pub(super) stale: SensorSet,
    pub(super) saturated: SensorSet,
}

impl Estimator<'_, '_> {
    /// Screens the readings.
    ///
    /// - **Invalid**: NaN, ±∞, or outside the calibrated range widened by `range_margin`,
    ///   unless out of calibration (below); or beyond a plateau ([`beyond_plateau`]).
    /// - **Saturated**: valid, and at or beyond the sensor's rail (`≤ rail_lo`, `≥ rail_hi`).
    /// - **Out of calibration**, reported as saturated: a finite reading of a sensor with
    ///   finite rails on both sides (a converter channel: its counts lie between them),
    ///   within them, but outside the widened range. The converter delivered it, so the
    ///   sensor is not broken: the stream visits poses the calibration never did, and no
    ///   model knows what the reading means there. It is left out of the pose like a reading
    ///   at a rail (not a fault, not latched). A sensor without rails (readings in mm) has no
    ///   such bound: a reading there far outside the range stays invalid, as does a
    ///   converter's reading beyond its rails.
    /// - **Stale**: the reading has repeated bit for bit for `stale_samples` samples on which
    ///   at least `moving_sensors` other sensors (valid, not saturated) were moving. A sensor
    ///   is moving while it has moved by more than its dead band (`moving_fraction` of its
    ///   calibrated span, measured from where it was at its previous move) within the last
    ///   `stale_samples` samples, so a 1-count flicker of a quantised sensor is not motion.
    ///   A saturated sensor holds its value legitimately: its count restarts.
    pub(super) fn screen(&mut self, readings: &[f32; N_SENSORS], sample: u32) -> Screen {
        let h = self.set.header();
        let window = self.stale_samples;
        let (mut invalid, mut saturated, mut changed, mut moving) = (0u8, 0u8, 0u8, 0u8);
        for (i, (s, &r)) in self.sensors.iter_mut().zip(readings).enumerate() {
            let bit = 1u8 << i;
            let at = |v: &[f32; N_SENSORS], d: f32| v.get(i).copied().unwrap_or(d);
            let (rail_lo, rail_hi) = (
                at(&h.rail_lo, f32::NEG_INFINITY),
                at(&h.rail_hi, f32::INFINITY),
            );
            let calibrated = r >= at(&self.lo, 0.0) && r <= at(&self.hi, 0.0);
            // Between finite rails, a converter's own reading (NaN fails both comparisons).
            let converted =
                rail_lo.is_finite() && rail_hi.is_finite() && r >= rail_lo && r <= rail_hi;
            let range = (at(&h.range_lo, 0.0), at(&h.range_hi, 0.0));
            if !(r.is_finite() && (calibrated || converted))
                || beyond_plateau(r, (rail_lo, rail_hi), range)
            {
                invalid |= bit;
            } else if !calibrated || r >= rail_hi || r <= rail_lo {
                saturated |= bit;
            } else {
                if s.anchor.is_nan() {
                    s.anchor = r;
                } else if (r - s.anchor).abs() > at(&self.deadband, 0.0) {
                    s.anchor = r;
                    s.moved_at = Some(sample);
                }
                if s.moved_at.is_some_and(|m| sample.wrapping_sub(m) < window) {
                    moving |= bit;
                }
            }
            if s.last != r.to_bits() {
                changed |= bit;
            }
            s.last = r.to_bits();
        }
        let mut stale = 0u8;
        for (i, s) in self.sensors.iter_mut().enumerate() {
            let bit = 1u8 << i;
            if (changed | saturated) & bit != 0 {
                s.repeats = 0;
            } else if (moving & !bit).count_ones() >= u32::from(self.config.moving_sensors()) {
                s.repeats = s.repeats.saturating_add(1);
            }
            if s.repeats >= window {
                stale |= bit;
            }
        }
        Screen {
            invalid: SensorSet::from(invalid),
            stale: SensorSet::from(stale & !invalid),
            saturated: SensorSet::from(saturated),
        }
    }
}

/// Whether reading `r` lies beyond a plateau below full scale: a rail the calibration went
/// past (its calibrated `range` ends beyond it, the band of the plateau's jitter), and `r`
/// beyond the range's end by more than that band is wide. The channel saturates on its
/// plateau, so no healthy reading lies there; a rail the calibration reached exactly (a
/// converter's full scale, a mechanical stop) has no such band.
fn beyond_plateau(
    r: f32,
    (rail_lo, rail_hi): (f32, f32),
    (range_lo, range_hi): (f32, f32),
) -> bool {
    let (hi, lo) = (range_hi - rail_hi, rail_lo - range_lo);
    (hi > 0.0 && r > range_hi + hi) || (lo > 0.0 && r < range_lo - lo)
}
