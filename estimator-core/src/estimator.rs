//! The estimator a firmware loop calls once per sample: input screening, the staged search,
//! latching of isolated sensors and their re-admission, events.

use heapless::Deque;

use crate::blob::ModelSet;
use crate::detector::{influence_alone, search, Verdict};
use crate::ensemble::{Ensemble, StageCache};
use crate::error::{Error, Result};
use crate::features::N_DOF;
use crate::influence::Tracker;
use crate::masks::{stage_index, FIRST_STAGE, N_SENSORS, N_STAGES};

/// Capacity of the event ring.
pub const EVENT_CAPACITY: usize = 32;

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
            moving_fraction: 0.002,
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
    /// Time between two calls of [`Estimator::step`] (s). Default 1/300 s.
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
    /// this within the last stale window, so a 1-count flicker of an integer ADC does not
    /// count (a 12-bit ADC spanning twice the calibrated range reads 4 counts per 0.2 %).
    /// Default 0.002.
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
    /// outside which a reading is invalid. Default 1 (100 % of the span on either side).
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

/// How far the estimate can be trusted. The discriminants (0, 1, 2) index per-status counters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Status {
    /// No sensor faulty: the pose comes from all 28 stage-2 models, or, when sensors sit at
    /// their rail (`Estimate::saturated`), from the sub-ensemble that masks them (`stage`
    /// says which). A `test_ratio` above 1 means they disagree without any one sensor to
    /// blame (e.g. beyond the calibrated workspace).
    Nominal = 0,
    /// Faulty sensors isolated; the pose comes from models that do not read them.
    Degraded = 1,
    /// More faults than can be isolated: the pose is not to be trusted.
    Unreliable = 2,
}

/// Why a sensor was excluded.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum FaultKind {
    /// NaN, infinite, or far outside the calibrated range.
    Invalid,
    /// Repeats its value exactly while the other sensors move.
    Stale,
    /// Disagrees with the others (sub-ensemble variance test).
    Inconsistent,
}

/// Something the firmware may want to log or publish.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Event {
    /// Sensor `sensor` (0-based) was excluded at sample `sample`.
    Fault {
        /// Sample index (0 = first `step`).
        sample: u32,
        /// Sensor index, 0-based (`l{sensor+1}`).
        sensor: u8,
        /// Why.
        kind: FaultKind,
        /// Stage of the models the pose came from at that sample.
        stage: u8,
    },
    /// Sensor `sensor` was consistent long enough and is used again.
    Readmitted {
        /// Sample index.
        sample: u32,
        /// Sensor index, 0-based.
        sensor: u8,
    },
    /// The estimate became unreliable (`entered`) or valid again.
    Unreliable {
        /// Sample index.
        sample: u32,
        /// `true` on entering the unreliable state, `false` on leaving it.
        entered: bool,
    },
}

/// One step's result.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Estimate {
    /// x, y, z (mm), θx, θy, θz (deg).
    pub pose: [f32; N_DOF],
    /// Standard deviation per component: spread of the models used combined with their
    /// calibrated (leave-one-out) accuracy.
    pub std: [f32; N_DOF],
    /// Sensors judged faulty (bit `i−1` = sensor `li`): not read by the models used.
    pub faulty: u8,
    /// Of those, the ones with an invalid reading at this sample.
    pub invalid: u8,
    /// Of those, the ones currently stale.
    pub stale: u8,
    /// Sensors at or beyond their ADC rail at this sample (`≤ rail_lo` or `≥ rail_hi` of the
    /// blob, within the valid range). They are left out of the models for this sample like
    /// an invalid reading, but they are not faults: not latched, no [`Event::Fault`], not in
    /// `faulty`, and alone they leave the status nominal. (A latched sensor at its rail stays
    /// in `faulty`.)
    pub saturated: u8,
    /// Masked sensors of the models that produced the pose (2..=5).
    pub stage: u8,
    /// Trust in the pose.
    pub status: Status,
    /// Test ratios (variance / threshold) of the sub-ensemble used, per component; for a
    /// nominal step, the largest over the 8 stage-2 sub-ensembles.
    pub test_ratio: [f32; N_DOF],
    /// Score (largest test ratio) of "sensor `i` is the next fault" where that was searched.
    pub hypothesis_score: [f32; N_SENSORS],
    /// Score of the influence test ([`crate::influence`]) where it ran (nothing excluded):
    /// at or above 1 a fault was detected.
    pub influence_score: f32,
    /// Score of the influence test's step test where it ran (≥ 1: a step away from the recent
    /// baseline).
    pub step_score: f32,
    /// Increments whenever the set of sensors in use changes (the pose may jump).
    pub reset_count: u32,
    /// Sample index of this estimate.
    pub sample: u32,
    /// Models evaluated in this step.
    pub evaluations: u16,
}

/// Per-sensor state of the run-time checks.
#[derive(Clone, Copy, Debug)]
struct SensorState {
    /// Bits of the previous reading.
    last: u32,
    /// Samples the reading has repeated bit for bit while enough others were moving.
    repeats: u32,
    /// Reading at the last time the sensor moved by more than its dead band (NaN: none yet).
    anchor: f32,
    /// Sample of that last move.
    moved_at: Option<u32>,
    /// First sample of the current run of consistent checks while latched.
    clean_since: Option<u32>,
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

/// What the screening of one sample found (sensor bit masks).
#[derive(Clone, Copy, Debug)]
struct Screen {
    invalid: u8,
    stale: u8,
    saturated: u8,
}

/// The fault-tolerant estimator. Fixed-size state; `step` allocates nothing. `Clone` takes a
/// snapshot (the model set is shared, not copied).
#[derive(Clone)]
pub struct Estimator<'s, 'a> {
    set: &'s ModelSet<'a>,
    config: Config,
    inv_threshold: [[f32; N_DOF]; N_STAGES],
    lo: [f32; N_SENSORS],
    hi: [f32; N_SENSORS],
    /// Dead band of the motion detector per sensor (`moving_fraction` of the span).
    deadband: [f32; N_SENSORS],
    stale_samples: u32,
    readmit_samples: u32,
    sensors: [SensorState; N_SENSORS],
    latched: u8,
    /// Sensors not in use at the previous step (faulty or saturated), for the reset counter.
    last_faulty: u8,
    unreliable: bool,
    turn: u8,
    sample: u32,
    resets: u32,
    reference: Option<[f32; N_DOF]>,
    tracker: Tracker,
    events: Deque<Event, EVENT_CAPACITY>,
    dropped: u32,
}

impl<'s, 'a> Estimator<'s, 'a> {
    /// An estimator with the default [`Config`].
    pub fn new(set: &'s ModelSet<'a>) -> Self {
        Self::with_config(set, Config::default())
    }

    /// An estimator with its own run-time configuration.
    pub fn with_config(set: &'s ModelSet<'a>, config: Config) -> Self {
        let h = set.header();
        let mut inv_threshold = [[0.0; N_DOF]; N_STAGES];
        for (inv, thr) in inv_threshold.iter_mut().zip(&h.threshold) {
            for (i, t) in inv.iter_mut().zip(thr) {
                *i = 1.0 / (t * config.threshold_scale);
            }
        }
        let mut lo = [0.0; N_SENSORS];
        let mut hi = [0.0; N_SENSORS];
        let mut deadband = [0.0; N_SENSORS];
        for ((((lo, hi), d), a), b) in lo
            .iter_mut()
            .zip(hi.iter_mut())
            .zip(deadband.iter_mut())
            .zip(&h.range_lo)
            .zip(&h.range_hi)
        {
            let margin = (b - a) * config.range_margin;
            *lo = a - margin;
            *hi = b + margin;
            *d = (b - a) * config.moving_fraction;
        }
        Estimator {
            set,
            config,
            inv_threshold,
            lo,
            hi,
            deadband,
            stale_samples: config.stale_samples(),
            readmit_samples: config.readmit_samples(),
            sensors: [SensorState::default(); N_SENSORS],
            latched: 0,
            last_faulty: 0,
            unreliable: false,
            turn: 0,
            sample: 0,
            resets: 0,
            reference: None,
            tracker: Tracker::new(&h.influence, config.sample_period_s()),
            events: Deque::new(),
            dropped: 0,
        }
    }

    /// The configuration in use.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Sensors currently latched as faulty.
    pub fn latched(&self) -> u8 {
        self.latched
    }

    /// Takes the oldest pending event.
    pub fn pop_event(&mut self) -> Option<Event> {
        self.events.pop_front()
    }

    /// Events lost because the ring was full when they happened.
    pub fn dropped_events(&self) -> u32 {
        self.dropped
    }

    /// Forgets every fault and all history, as after power-up.
    pub fn reset(&mut self) {
        *self = Self::with_config(self.set, self.config);
    }

    fn push(&mut self, e: Event) {
        if self.events.is_full() {
            self.events.pop_front();
            self.dropped = self.dropped.saturating_add(1);
        }
        let _ = self.events.push_back(e);
    }

    /// Screens the readings.
    ///
    /// - **Invalid**: NaN, ±∞, or outside the calibrated range widened by `range_margin`.
    /// - **Saturated**: valid, and at or beyond the sensor's rail (`≤ rail_lo`, `≥ rail_hi`).
    /// - **Stale**: the reading has repeated bit for bit for `stale_samples` samples on which
    ///   at least `moving_sensors` other sensors (valid, not saturated) were moving. A sensor
    ///   is moving while it has moved by more than its dead band (`moving_fraction` of its
    ///   calibrated span, measured from where it was at its previous move) within the last
    ///   `stale_samples` samples, so a 1-count flicker of a quantised sensor is not motion.
    ///   A saturated sensor holds its value legitimately: its count restarts.
    fn screen(&mut self, readings: &[f32; N_SENSORS], sample: u32) -> Screen {
        let h = self.set.header();
        let window = self.stale_samples;
        let (mut invalid, mut saturated, mut changed, mut moving) = (0u8, 0u8, 0u8, 0u8);
        for (i, (s, &r)) in self.sensors.iter_mut().zip(readings).enumerate() {
            let bit = 1u8 << i;
            let at = |v: &[f32; N_SENSORS], d: f32| v.get(i).copied().unwrap_or(d);
            if !(r.is_finite() && r >= at(&self.lo, 0.0) && r <= at(&self.hi, 0.0)) {
                invalid |= bit;
            } else if r >= at(&h.rail_hi, f32::INFINITY) || r <= at(&h.rail_lo, f32::NEG_INFINITY) {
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
            } else if (moving & !bit).count_ones() >= u32::from(self.config.moving_sensors) {
                s.repeats = s.repeats.saturating_add(1);
            }
            if s.repeats >= window {
                stale |= bit;
            }
        }
        Screen {
            invalid,
            stale: stale & !invalid,
            saturated,
        }
    }

    /// One estimation step: call once per sample with the 8 readings (mm; NaN allowed).
    pub fn step(&mut self, readings: &[f32; N_SENSORS]) -> Estimate {
        let sample = self.sample;
        self.sample = self.sample.wrapping_add(1);
        let Screen {
            invalid,
            stale,
            saturated,
        } = self.screen(readings, sample);
        let h = self.set.header();
        // Invalid and saturated readings are replaced by the offset (z = 0): no model that
        // reads them is used at this sample, and the value cannot overflow anything.
        let mut clean = *readings;
        for (i, (c, o)) in clean.iter_mut().zip(&h.offset).enumerate() {
            if (invalid | saturated) & (1 << i) != 0 {
                *c = *o;
            }
        }
        let z = self.set.standardise(&clean);
        let forced = self.latched | invalid | stale | saturated;
        // Saturated sensors are excluded like faults but are not faults themselves.
        let not_fault = saturated & !self.latched;
        let reference = match self.reference {
            Some(r) => r,
            None => finite_or_zero(self.set.predict(0, &z)),
        };
        let mut ens = Ensemble {
            set: self.set,
            z,
            reference,
            inv_threshold: self.inv_threshold,
            cache: StageCache::new(),
            evaluations: 0,
        };
        let decision = search(&mut ens, forced, forced == not_fault, &mut self.tracker);
        let chosen = decision.chosen;
        // A blob whose finite coefficients still overflow f32 (or a pathological threshold)
        // makes the statistics non-finite: such an estimate is never reported as trusted.
        let numeric = chosen.mean.iter().chain(&chosen.var).all(|v| v.is_finite())
            && !chosen.ratio.iter().any(|r| r.is_nan());
        let faulty = decision.faulty & !not_fault;
        let status = match decision.verdict {
            _ if !numeric => Status::Unreliable,
            Verdict::Nominal => Status::Nominal,
            Verdict::Isolated if faulty == 0 => Status::Nominal,
            Verdict::Isolated => Status::Degraded,
            Verdict::Unreliable => Status::Unreliable,
        };

        // Latch what was excluded; an unreliable search isolates nothing new.
        let newly = if status == Status::Unreliable {
            forced & !not_fault
        } else {
            faulty
        } & !self.latched;
        for i in 0..N_SENSORS as u8 {
            let bit = 1u8 << i;
            if newly & bit != 0 {
                let kind = if invalid & bit != 0 {
                    FaultKind::Invalid
                } else if stale & bit != 0 {
                    FaultKind::Stale
                } else {
                    FaultKind::Inconsistent
                };
                self.push(Event::Fault {
                    sample,
                    sensor: i,
                    kind,
                    stage: chosen.stage,
                });
                if let Some(s) = self.sensors.get_mut(usize::from(i)) {
                    s.clean_since = None;
                }
            }
        }
        self.latched |= newly;
        if newly == 0 {
            self.readmission(&mut ens, sample, invalid | stale | saturated);
        }
        let evaluations = ens.evaluations;

        // The set of sensors in use changes with faults and with rails alike.
        let excluded = faulty | saturated;
        if excluded != self.last_faulty {
            self.last_faulty = excluded;
            self.resets = self.resets.wrapping_add(1);
        }
        if (status == Status::Unreliable) != self.unreliable {
            self.unreliable = status == Status::Unreliable;
            self.push(Event::Unreliable {
                sample,
                entered: self.unreliable,
            });
        }

        let mut pose = reference;
        if numeric {
            for (p, m) in pose.iter_mut().zip(&chosen.mean) {
                *p += m;
            }
        }
        let pose = finite_or_zero(pose);
        self.reference = Some(pose);
        let stage = chosen.stage.max(FIRST_STAGE);
        let acc = h
            .accuracy
            .get(stage_index(stage))
            .copied()
            .unwrap_or([0.0; N_DOF]);
        let mut std = [0.0; N_DOF];
        for ((s, v), a) in std.iter_mut().zip(&chosen.var).zip(&acc) {
            let sd = libm::sqrtf(v + a * a);
            *s = if sd.is_finite() { sd } else { f32::MAX };
        }
        Estimate {
            pose,
            std,
            faulty,
            invalid,
            stale,
            saturated,
            stage,
            status,
            test_ratio: chosen.ratio,
            hypothesis_score: decision.hyp_score,
            influence_score: decision.influence,
            step_score: decision.step,
            reset_count: self.resets,
            sample,
            evaluations,
        }
    }

    /// Checks one latched sensor per step (round robin) for consistency with the sensors in
    /// use, and re-admits it once it has been consistent for `readmit_samples`
    /// ([`Config::readmit_samples`]).
    fn readmission(&mut self, ens: &mut Ensemble<'_, '_>, sample: u32, bad_now: u8) {
        for (i, s) in self.sensors.iter_mut().enumerate() {
            if bad_now & (1 << i) != 0 {
                s.clean_since = None;
            }
        }
        let latched = self.latched;
        let n = latched.count_ones();
        if n == 0 {
            return;
        }
        self.turn = self.turn.wrapping_add(1);
        let Some(candidate) = nth_bit(latched, u32::from(self.turn) % n) else {
            return;
        };
        let bit = 1u8 << candidate;
        if bad_now & bit != 0 {
            return;
        }
        // A redundant sub-ensemble that reads the candidate must pass the strict test: the one
        // of the other latched sensors (all its models but one read the candidate), or with
        // nothing else latched any stage-2 sub-ensemble `{i}`, `i` ≠ candidate (6 of its 7
        // models read it; a faulty candidate makes all of them fail).
        let rest = latched & !bit;
        let ratio = self.config.readmit_ratio;
        let consistent = if rest == 0 {
            // ... and the influence test, which reads every sensor, must not detect a fault on
            // this unsmoothed sample (the re-admission time is its hysteresis): a bias the
            // variances cannot see keeps the sensor out. (It needs every other reading; with
            // one invalid or saturated the variances decide alone.)
            (bad_now & !bit != 0 || influence_alone(ens, self.tracker.signatures()).score < 1.0)
                && (0..N_SENSORS as u8)
                    .filter(|&i| i != candidate)
                    .any(|i| ens.evaluate(1 << i).score <= ratio)
        } else if rest.count_ones() < 5 {
            ens.evaluate(rest).score <= ratio
        } else {
            // Five or more latched: no model is left to check it against. A reading that is
            // valid and moves is taken back; once enough sensors are back, the detector
            // checks them all again.
            true
        };
        let Some(state) = self.sensors.get_mut(usize::from(candidate)) else {
            return;
        };
        if !consistent {
            state.clean_since = None;
            return;
        }
        let since = *state.clean_since.get_or_insert(sample);
        if sample.wrapping_sub(since).saturating_add(1) >= self.readmit_samples {
            state.clean_since = None;
            self.latched &= !bit;
            self.push(Event::Readmitted {
                sample,
                sensor: candidate,
            });
        }
    }
}

/// `v` if every component is finite, else zeros (never a NaN pose).
fn finite_or_zero(v: [f32; N_DOF]) -> [f32; N_DOF] {
    if v.iter().all(|x| x.is_finite()) {
        v
    } else {
        [0.0; N_DOF]
    }
}

/// Index of the `n`-th set bit of `x` (0-based), if any.
fn nth_bit(x: u8, n: u32) -> Option<u8> {
    (0..8u8).filter(|i| x & (1 << i) != 0).nth(n as usize)
}
