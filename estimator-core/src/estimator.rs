//! The estimator a firmware loop calls once per sample: input screening, the staged search,
//! latching of isolated sensors and their re-admission, events.

use heapless::Deque;

use crate::blob::{Header, ModelSet};
use crate::detector::{explained, influence_alone, search, verify, Progress, Trackers, Verdict};
use crate::ensemble::{Ensemble, StageCache, SubEnsemble};
use crate::features::N_DOF;
use crate::masks::{Stage, N_SENSORS, N_STAGES};
use crate::sensors::SensorSet;

mod config;
mod screens;
#[cfg(test)]
mod tests;

pub use config::{Config, MIN_READMIT_SAMPLES, MIN_STALE_SAMPLES};
use screens::{Screen, SensorState};

/// Capacity of the event ring.
pub const EVENT_CAPACITY: usize = 32;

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
    /// NaN, infinite, or far outside the calibrated range (a converter channel's reading
    /// only beyond its rails: within them it is out of calibration, not a fault).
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
    /// Of those, the ones with an invalid reading at this sample: NaN, ±∞, or outside the
    /// calibrated range widened by [`Config::range_margin`] where that is not out of
    /// calibration (see `saturated`).
    pub invalid: u8,
    /// Of those, the ones currently stale.
    pub stale: u8,
    /// Sensors at or beyond their ADC rail at this sample (`≤ rail_lo` or `≥ rail_hi` of the
    /// blob, within the valid range: a converter's 0 or full scale, or a saturation plateau
    /// the trainer learnt), and converter channels out of calibration (finite rails on both
    /// sides, a finite reading within them but outside the calibrated range widened by
    /// [`Config::range_margin`]: a pose the calibration never visited). They are left out of
    /// the models for this sample like an invalid reading, but they are not faults: not
    /// latched, no [`Event::Fault`], not in `faulty`, and alone they leave the status
    /// nominal. (A latched sensor at its rail stays in `faulty`.)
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
    /// Score of the influence test (docs/detection.md) where it ran (nothing excluded):
    /// at or above 1 a fault was detected.
    pub influence_score: f32,
    /// Score of the influence test's step test where it ran (≥ 1: a step away from the recent
    /// baseline).
    pub step_score: f32,
    /// Largest parity ratio of the pose the decision first trusted: the residual of a
    /// reading it did not exclude over that reading's detection level (> 1: the pose does
    /// not explain it; 0 where nothing was trusted).
    pub parity_ratio: f32,
    /// Increments whenever the set of sensors in use changes (the pose may jump).
    pub reset_count: u32,
    /// Sample index of this estimate.
    pub sample: u32,
    /// Models evaluated in this step.
    pub evaluations: u16,
    /// The stage the fault search continues at on the next sample (0: it ended at this one).
    /// A step searches the first stage of its excluded sensors and at most one deeper stage
    /// ([`crate::MAX_DEEPER_STAGES`]); while a search carries on, the estimate is
    /// `unreliable` and this says why (or `nominal`, nothing excluded, where the last search
    /// that went as deep blamed no one).
    pub search_stage: u8,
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
    latched: SensorSet,
    /// Sensors not in use at the previous step (faulty or saturated), for the reset counter.
    last_faulty: SensorSet,
    unreliable: bool,
    turn: u8,
    sample: u32,
    resets: u32,
    reference: Option<[f32; N_DOF]>,
    trackers: Trackers,
    /// The search to continue: the excluded sensors it ran with, and where it stands.
    search: (SensorSet, Progress),
    /// The last sample's trusted pose failed the parity check ([`crate::detector::verify`]).
    parity_alarm: bool,
    /// The step's predictions, reused by its search and re-admission check (reset each step).
    cache: StageCache,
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
                *i = 1.0 / (t * config.threshold_scale());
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
            let margin = (b - a) * config.range_margin();
            *lo = a - margin;
            *hi = b + margin;
            *d = (b - a) * config.moving_fraction();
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
            latched: SensorSet::EMPTY,
            last_faulty: SensorSet::EMPTY,
            unreliable: false,
            turn: 0,
            sample: 0,
            resets: 0,
            reference: None,
            trackers: Trackers::new(set, config.sample_period_s()),
            search: (SensorSet::EMPTY, Progress::DONE),
            parity_alarm: false,
            cache: StageCache::new(),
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
        self.latched.bits()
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

    /// Steps a reading held still until the fault search has ended: at most four steps, the
    /// search going one stage deeper on each ([`crate::MAX_DEEPER_STAGES`]). What a static
    /// pose gives once the search has run (the static accuracy of `eval` and `report`).
    pub fn settle(&mut self, readings: &[f32; N_SENSORS]) -> Estimate {
        let mut e = self.step(readings);
        // One step per stage at most.
        for _ in 1..N_STAGES {
            if e.search_stage == 0 {
                break;
            }
            e = self.step(readings);
        }
        e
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
        let z = self.standardised(readings, invalid.union(saturated));
        let forced = self.latched.union(invalid).union(stale).union(saturated);
        // Saturated sensors are excluded like faults but are not faults themselves.
        let not_fault = saturated.difference(self.latched);
        let reference = match self.reference {
            Some(r) => r,
            None => finite_or_zero(self.set.prediction(0, &z)),
        };
        self.cache.reset();
        let mut ens = Ensemble {
            set: self.set,
            z,
            reference,
            inv_threshold: self.inv_threshold,
            cache: &mut self.cache,
            evaluations: 0,
        };
        let decision = search(
            &mut ens,
            forced,
            not_fault.intersection(forced),
            if self.search.0 == forced {
                self.search.1
            } else {
                Progress::DONE
            },
            &mut self.trackers,
        );
        self.search = (forced, decision.progress);
        let checked = verify(&mut ens, decision, forced, self.parity_alarm);
        self.parity_alarm = checked.alarm;
        let decision = checked.decision;
        let chosen = decision.chosen;
        // A reading that holds still is a fault only where the pose of the sensors that do
        // not read it implies it should have moved: held still within its noise, it was left
        // out of this sample's pose and is not a fault. Where nothing is trusted, no repeated
        // reading is established as a fault either: it stays excluded while it repeats, and
        // the next trusted sample decides.
        let unconfirmed = if decision.verdict == Verdict::Unreliable {
            stale.difference(self.latched)
        } else {
            explained(
                &ens,
                &chosen,
                decision.spread,
                stale.difference(self.latched),
            )
        };
        let stale = stale.difference(unconfirmed);
        let not_fault = not_fault.union(unconfirmed);
        let numeric = numeric(&chosen);
        let faulty = decision.faulty.difference(not_fault);
        let status = status(decision.verdict, numeric, faulty);

        // Latch what was excluded; an unreliable search isolates nothing new.
        let newly = if status == Status::Unreliable {
            forced.difference(not_fault)
        } else {
            faulty
        }
        .difference(self.latched);
        let evaluations = ens.evaluations;
        self.latch(newly, invalid, stale, sample, chosen.stage);
        let evaluations = if newly.is_empty() {
            let bad_now = invalid.union(stale).union(saturated);
            self.readmission(z, reference, evaluations, sample, bad_now)
        } else {
            evaluations
        };

        // The set of sensors in use changes with faults and with rails alike.
        self.note_changes(faulty.union(saturated), status, sample);

        let mut pose = reference;
        if numeric {
            for (p, m) in pose.iter_mut().zip(&chosen.mean) {
                *p += m;
            }
        }
        let pose = finite_or_zero(pose);
        self.reference = Some(pose);
        let stage = chosen.stage;
        let std = spread(h, stage, &chosen.var);
        Estimate {
            pose,
            std,
            faulty: faulty.bits(),
            invalid: invalid.bits(),
            stale: stale.bits(),
            saturated: saturated.bits(),
            stage,
            status,
            test_ratio: chosen.ratio,
            hypothesis_score: decision.hyp_score,
            influence_score: decision.influence,
            step_score: decision.step,
            parity_ratio: checked.ratio,
            reset_count: self.resets,
            sample,
            evaluations,
            search_stage: decision.progress.next,
        }
    }

    /// The standardised readings, those of `unusable` replaced by the offset (z = 0): no model
    /// that reads them is used at this sample, and the value cannot overflow anything.
    #[inline(always)]
    fn standardised(&self, readings: &[f32; N_SENSORS], unusable: SensorSet) -> [f32; N_SENSORS] {
        let mut clean = *readings;
        for (i, (c, o)) in (0u8..).zip(clean.iter_mut().zip(&self.set.header().offset)) {
            if unusable.contains(i) {
                *c = *o;
            }
        }
        self.set.standardised(&clean)
    }

    /// Counts a change of the sensors in use (`excluded`: faulty or at their rails) and logs
    /// entering and leaving `unreliable`.
    #[inline(always)]
    fn note_changes(&mut self, excluded: SensorSet, status: Status, sample: u32) {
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
    }

    /// Latches the sensors `newly` judged faulty, with an event each that says why (an invalid
    /// or stale reading, else the detector's inconsistency at `stage`).
    #[inline(always)]
    fn latch(
        &mut self,
        newly: SensorSet,
        invalid: SensorSet,
        stale: SensorSet,
        sample: u32,
        stage: u8,
    ) {
        for i in newly {
            let kind = if invalid.contains(i) {
                FaultKind::Invalid
            } else if stale.contains(i) {
                FaultKind::Stale
            } else {
                FaultKind::Inconsistent
            };
            self.push(Event::Fault {
                sample,
                sensor: i,
                kind,
                stage,
            });
            if let Some(s) = self.sensors.get_mut(usize::from(i)) {
                s.clean_since = None;
            }
        }
        self.latched = self.latched.union(newly);
    }

    /// Checks one latched sensor per step (round robin) for consistency with the sensors in
    /// use, and re-admits it once it has been consistent for `readmit_samples`
    /// ([`Config::readmit_samples`]). It goes on with the step's ensemble (readings `z`,
    /// `reference`, the cached predictions, `evaluations` so far); the evaluations after it.
    fn readmission(
        &mut self,
        z: [f32; N_SENSORS],
        reference: [f32; N_DOF],
        evaluations: u16,
        sample: u32,
        bad_now: SensorSet,
    ) -> u16 {
        for (i, s) in (0u8..).zip(self.sensors.iter_mut()) {
            if bad_now.contains(i) {
                s.clean_since = None;
            }
        }
        let latched = self.latched;
        let n = latched.len();
        if n == 0 {
            return evaluations;
        }
        self.turn = self.turn.wrapping_add(1);
        let Some(candidate) = latched.iter().nth(usize::from(self.turn % n)) else {
            return evaluations;
        };
        if bad_now.contains(candidate) {
            return evaluations;
        }
        // A redundant sub-ensemble that reads the candidate must pass the strict test: the one
        // of the other latched sensors (all its models but one read the candidate), or with
        // nothing else latched any stage-2 sub-ensemble `{i}`, `i` ≠ candidate (6 of its 7
        // models read it; a faulty candidate makes all of them fail).
        let rest = latched.difference(SensorSet::single(candidate));
        let ratio = self.config.readmit_ratio();
        let mut ens = Ensemble {
            set: self.set,
            z,
            reference,
            inv_threshold: self.inv_threshold,
            cache: &mut self.cache,
            evaluations,
        };
        let consistent = if rest.is_empty() {
            // ... and the influence test, which reads every sensor, must not detect a fault on
            // this unsmoothed sample (the re-admission time is its hysteresis): a bias the
            // variances cannot see keeps the sensor out. (It needs every other reading; with
            // one invalid or saturated the variances decide alone.)
            (!bad_now.difference(SensorSet::single(candidate)).is_empty()
                || influence_alone(&mut ens, self.trackers.signatures()).score < 1.0)
                && (0..N_SENSORS as u8)
                    .filter(|&i| i != candidate)
                    .any(|i| ens.evaluate(SensorSet::single(i)).score <= ratio)
        } else if rest.len() < 5 {
            ens.evaluate(rest).score <= ratio
        } else {
            // Five or more latched: no model is left to check it against. A reading that is
            // valid and moves is taken back; once enough sensors are back, the detector
            // checks them all again.
            true
        };
        let evaluations = ens.evaluations;
        let Some(state) = self.sensors.get_mut(usize::from(candidate)) else {
            return evaluations;
        };
        if !consistent {
            state.clean_since = None;
            return evaluations;
        }
        let since = *state.clean_since.get_or_insert(sample);
        if sample.wrapping_sub(since).saturating_add(1) >= self.readmit_samples {
            state.clean_since = None;
            self.latched.remove(candidate);
            self.push(Event::Readmitted {
                sample,
                sensor: candidate,
            });
        }
        evaluations
    }
}

/// The blob's calibrated accuracy at `stage`; infinite for a number that is no stage (never
/// met: the detector's stages come from [`Stage`]), so that the estimate's `std` says "do not
/// trust" rather than "exact".
pub(crate) fn accuracy(h: &Header, stage: u8) -> [f32; N_DOF] {
    Stage::new(stage).map_or([f32::INFINITY; N_DOF], |s| s.of(&h.accuracy))
}

/// Whether the sub-ensemble's statistics are numbers: a blob whose finite coefficients still
/// overflow f32 (or a pathological threshold) makes them non-finite, and such an estimate is
/// never reported as trusted.
#[inline(always)]
fn numeric(chosen: &SubEnsemble) -> bool {
    chosen.mean.iter().chain(&chosen.var).all(|v| v.is_finite())
        && !chosen.ratio.iter().any(|r| r.is_nan())
}

/// The estimate's status from the search's verdict: an isolation that leaves no fault (only
/// sensors at their rails excluded) is nominal.
#[inline(always)]
fn status(verdict: Verdict, numeric: bool, faulty: SensorSet) -> Status {
    match verdict {
        _ if !numeric => Status::Unreliable,
        Verdict::Nominal => Status::Nominal,
        Verdict::Isolated if faulty.is_empty() => Status::Nominal,
        Verdict::Isolated => Status::Degraded,
        Verdict::Unreliable => Status::Unreliable,
    }
}

/// The estimate's standard deviation per component: the spread `var` of the models used
/// combined with their calibrated accuracy at `stage` (`f32::MAX` where not finite).
#[inline(always)]
fn spread(h: &Header, stage: u8, var: &[f32; N_DOF]) -> [f32; N_DOF] {
    let acc = accuracy(h, stage);
    let mut std = [0.0; N_DOF];
    for ((s, v), a) in std.iter_mut().zip(var).zip(&acc) {
        let sd = libm::sqrtf(v + a * a);
        *s = if sd.is_finite() { sd } else { f32::MAX };
    }
    std
}

/// `v` if every component is finite, else zeros (never a NaN pose).
fn finite_or_zero(v: [f32; N_DOF]) -> [f32; N_DOF] {
    if v.iter().all(|x| x.is_finite()) {
        v
    } else {
        [0.0; N_DOF]
    }
}
