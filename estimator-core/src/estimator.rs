//! The estimator a firmware loop calls once per sample: input screening, the staged search,
//! latching of isolated sensors and their re-admission, events.

use heapless::Deque;

use crate::blob::ModelSet;
use crate::detector::{influence_alone, search, Verdict};
use crate::ensemble::{Ensemble, StageCache};
use crate::features::N_DOF;
use crate::influence::Tracker;
use crate::masks::{stage_index, FIRST_STAGE, N_SENSORS, N_STAGES};

/// Capacity of the event ring.
pub const EVENT_CAPACITY: usize = 32;

/// Tuning of the run-time checks. The detection thresholds themselves come from the blob.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Config {
    /// Samples a reading may repeat exactly, while the others move, before it is stale.
    pub stale_samples: u16,
    /// Other sensors that must change for a repeated reading to count as stuck.
    pub moving_sensors: u8,
    /// Samples a latched sensor must stay consistent before it is re-admitted.
    pub readmit_samples: u16,
    /// Largest score (test ratio) of the re-admission check. Recovery is stricter than
    /// detection, which excludes above 1: hysteresis, so a sensor near the limit does not
    /// flicker in and out.
    pub readmit_ratio: f32,
    /// Margin around the calibrated range of each sensor, as a fraction of that range,
    /// outside which a reading is invalid.
    pub range_margin: f32,
    /// Run-time multiplier of the blob's variance thresholds.
    pub threshold_scale: f32,
}

impl Default for Config {
    /// Defaults for a 300 Hz loop: stale after 0.2 s, re-admission after 1 s.
    fn default() -> Self {
        Config {
            stale_samples: 60,
            moving_sensors: 3,
            readmit_samples: 300,
            readmit_ratio: 0.5,
            range_margin: 1.0,
            threshold_scale: 1.0,
        }
    }
}

impl Config {
    /// Sets [`Config::stale_samples`] (at least 2).
    pub fn stale_samples(mut self, n: u16) -> Self {
        self.stale_samples = n.max(2);
        self
    }
    /// Sets [`Config::readmit_samples`] (at least 1).
    pub fn readmit_samples(mut self, n: u16) -> Self {
        self.readmit_samples = n.max(1);
        self
    }
    /// Sets [`Config::readmit_ratio`] (in (0, 1]; otherwise unchanged).
    pub fn readmit_ratio(mut self, ratio: f32) -> Self {
        if ratio > 0.0 && ratio <= 1.0 {
            self.readmit_ratio = ratio;
        }
        self
    }
    /// Sets [`Config::range_margin`] (non-negative; NaN leaves it unchanged).
    pub fn range_margin(mut self, margin: f32) -> Self {
        if margin >= 0.0 {
            self.range_margin = margin;
        }
        self
    }
    /// Sets [`Config::threshold_scale`] (positive and finite; otherwise unchanged).
    pub fn threshold_scale(mut self, scale: f32) -> Self {
        if scale.is_finite() && scale > 0.0 {
            self.threshold_scale = scale;
        }
        self
    }
}

/// How far the estimate can be trusted. The discriminants (0, 1, 2) index per-status counters.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum Status {
    /// No sensor excluded: the pose comes from all 28 stage-2 models. A `test_ratio` above 1
    /// means they disagree without any one sensor to blame (e.g. beyond the calibrated
    /// workspace).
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
    pub influence: f32,
    /// Score of the influence test's jump half (≥ 1: a jump from the previous sample).
    pub jump: f32,
    /// Increments whenever the set of sensors in use changes (the pose may jump).
    pub reset_count: u32,
    /// Sample index of this estimate.
    pub sample: u32,
    /// Models evaluated in this step.
    pub evaluations: u16,
}

/// Per-sensor state of the run-time checks.
#[derive(Clone, Copy, Debug, Default)]
struct SensorState {
    last: u32,
    repeats: u16,
    /// First sample of the current run of consistent checks while latched.
    clean_since: Option<u32>,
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
    sensors: [SensorState; N_SENSORS],
    latched: u8,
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
        for (((lo, hi), a), b) in lo
            .iter_mut()
            .zip(hi.iter_mut())
            .zip(&h.range_lo)
            .zip(&h.range_hi)
        {
            let margin = (b - a) * config.range_margin;
            *lo = a - margin;
            *hi = b + margin;
        }
        Estimator {
            set,
            config,
            inv_threshold,
            lo,
            hi,
            sensors: [SensorState::default(); N_SENSORS],
            latched: 0,
            last_faulty: 0,
            unreliable: false,
            turn: 0,
            sample: 0,
            resets: 0,
            reference: None,
            tracker: Tracker::new(1.0 / 300.0),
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

    /// Screens the readings: invalid ones (bit set) and stuck ones.
    fn screen(&mut self, readings: &[f32; N_SENSORS]) -> (u8, u8) {
        let mut invalid = 0u8;
        let mut changed = 0u8;
        for (i, ((r, lo), hi)) in readings.iter().zip(&self.lo).zip(&self.hi).enumerate() {
            let bit = 1u8 << i;
            if !(r.is_finite() && r >= lo && r <= hi) {
                invalid |= bit;
            }
            if self.sensors.get(i).is_some_and(|s| s.last != r.to_bits()) {
                changed |= bit;
            }
        }
        let mut stale = 0u8;
        for (i, (s, r)) in self.sensors.iter_mut().zip(readings).enumerate() {
            let bit = 1u8 << i;
            if changed & bit != 0 {
                s.repeats = 0;
            } else if (changed & !bit & !invalid).count_ones()
                >= u32::from(self.config.moving_sensors)
            {
                s.repeats = s.repeats.saturating_add(1);
            }
            if s.repeats >= self.config.stale_samples {
                stale |= bit;
            }
            s.last = r.to_bits();
        }
        (invalid, stale & !invalid)
    }

    /// One estimation step: call once per sample with the 8 readings (mm; NaN allowed).
    pub fn step(&mut self, readings: &[f32; N_SENSORS]) -> Estimate {
        let sample = self.sample;
        self.sample = self.sample.wrapping_add(1);
        let (invalid, stale) = self.screen(readings);
        let h = self.set.header();
        let mut clean = *readings;
        for (i, (c, o)) in clean.iter_mut().zip(&h.offset).enumerate() {
            if invalid & (1 << i) != 0 {
                *c = *o;
            }
        }
        let z = self.set.standardise(&clean);
        let forced = self.latched | invalid | stale;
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
        let decision = search(&mut ens, forced, &mut self.tracker);
        let chosen = decision.chosen;
        // A blob whose finite coefficients still overflow f32 (or a pathological threshold)
        // makes the statistics non-finite: such an estimate is never reported as trusted.
        let numeric = chosen.mean.iter().chain(&chosen.var).all(|v| v.is_finite())
            && !chosen.ratio.iter().any(|r| r.is_nan());
        let status = match decision.verdict {
            _ if !numeric => Status::Unreliable,
            Verdict::Nominal => Status::Nominal,
            Verdict::Isolated => Status::Degraded,
            Verdict::Unreliable => Status::Unreliable,
        };

        // Latch what was excluded; an unreliable search isolates nothing new.
        let newly = if status == Status::Unreliable {
            forced
        } else {
            decision.faulty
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
            self.readmission(&mut ens, sample, invalid | stale);
        }
        let evaluations = ens.evaluations;

        let faulty = decision.faulty;
        if faulty != self.last_faulty {
            self.last_faulty = faulty;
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
            stage,
            status,
            test_ratio: chosen.ratio,
            hypothesis_score: decision.hyp_score,
            influence: decision.influence,
            jump: decision.jump,
            reset_count: self.resets,
            sample,
            evaluations,
        }
    }

    /// Checks one latched sensor per step (round robin) for consistency with the sensors in
    /// use, and re-admits it once it has been consistent for `readmit_samples`.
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
            // ... and the influence test, which reads every sensor, must be quiet with the
            // same hysteresis: a bias the variances cannot see keeps the sensor out.
            influence_alone(ens).score <= ratio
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
        if sample.wrapping_sub(since).saturating_add(1) >= u32::from(self.config.readmit_samples) {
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
