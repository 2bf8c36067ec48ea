//! Sensor faults injected into simulated streams.
//!
//! A [`Fault`] acts on one sensor; a [`GroupFault`] on every sensor of a converter group at once
//! (a shared reference or ground: [`crate::design::SensorGroup`]); a [`FaultSet`] holds any
//! number of both, each with its own onset and end, and injects them together ([`inject`] takes
//! the same faults as a slice).

use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

use crate::design::SensorGroup;
use crate::neck::Units;

/// What goes wrong with a sensor.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum FaultMode {
    /// Reads 0: a slack tendon, a broken wire.
    Zero,
    /// Repeats the last good value.
    Freeze,
    /// Reads NaN: the bus delivers no number.
    Nan,
    /// A constant offset appears (mm).
    Bias(f64),
    /// The reading's gain changes by this fraction (0.02: +2 %), about the reading's zero:
    /// count 0 where the readout is an ADC (what an error of the converter's reference does),
    /// 0 mm for a millimetre reading, the rest pose for an incremental encoder.
    Gain(f64),
    /// An offset grows linearly (mm/s).
    Drift(f64),
    /// Extra white noise (standard deviation, mm).
    NoiseBurst(f64),
    /// Drops to 0 for `off` seconds, every `period` seconds, then comes back (dropouts).
    Intermittent {
        /// Cycle length (s).
        period: f64,
        /// Time (s) per cycle the sensor reads 0.
        off: f64,
    },
}

impl FaultMode {
    /// Short name for tables and file names.
    pub fn name(&self) -> &'static str {
        match self {
            FaultMode::Zero => "zero",
            FaultMode::Freeze => "freeze",
            FaultMode::Nan => "nan",
            FaultMode::Bias(_) => "bias",
            FaultMode::Gain(_) => "gain",
            FaultMode::Drift(_) => "drift",
            FaultMode::NoiseBurst(_) => "noise",
            FaultMode::Intermittent { .. } => "intermittent",
        }
    }
}

/// One fault on one sensor over a time window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Fault {
    /// Sensor index, 0-based (`l{sensor+1}`).
    pub sensor: usize,
    /// What happens.
    pub kind: FaultMode,
    /// Onset (s).
    pub start: f64,
    /// End (s); `None` = until the end of the stream.
    pub end: Option<f64>,
}

impl Fault {
    /// A fault from `start` to the end of the stream.
    pub fn new(sensor: usize, kind: FaultMode, start: f64) -> Fault {
        Fault {
            sensor,
            kind,
            start,
            end: None,
        }
    }

    /// Whether the fault acts at time `t` (for intermittent faults: only while the sensor is
    /// off, so the injected mask shows when it is really wrong).
    pub fn active(&self, t: f64) -> bool {
        if t < self.start || self.end.is_some_and(|e| t >= e) {
            return false;
        }
        match self.kind {
            FaultMode::Intermittent { period, off } => (t - self.start).rem_euclid(period) < off,
            _ => true,
        }
    }
}

/// What goes wrong with a converter shared by a group of sensors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum GroupMode {
    /// A common-mode offset (mm of length) on every sensor of the group, as a shift of the
    /// converter's reference or ground gives: the same number of counts on every channel where
    /// the readout is an ADC (the offset times the readout's counts per mm, [`Units::per_mm`]),
    /// then rounded and clipped at the rails like any reading.
    Offset(f64),
    /// A common gain error (a fraction: 0.02 = +2 %) on every sensor of the group, about each
    /// reading's zero ([`FaultMode::Gain`]): a converter's reference off by that fraction.
    Gain(f64),
}

impl GroupMode {
    /// Short name for tables and file names.
    pub fn name(&self) -> &'static str {
        match self {
            GroupMode::Offset(_) => "common-offset",
            GroupMode::Gain(_) => "common-gain",
        }
    }

    /// The fault it is on each sensor of the group.
    pub fn per_sensor(&self) -> FaultMode {
        match *self {
            GroupMode::Offset(mm) => FaultMode::Bias(mm),
            GroupMode::Gain(g) => FaultMode::Gain(g),
        }
    }
}

/// One fault of a shared converter: every sensor of `sensors` at once, over one time window.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct GroupFault {
    /// The sensors the converter reads: bit `i` = `l{i+1}`.
    pub sensors: u8,
    /// What happens.
    pub kind: GroupMode,
    /// Onset (s).
    pub start: f64,
    /// End (s); `None` = until the end of the stream.
    pub end: Option<f64>,
}

impl GroupFault {
    /// A fault of `group`'s converter from `start` to the end of the stream.
    pub fn new(group: &SensorGroup, kind: GroupMode, start: f64) -> GroupFault {
        GroupFault {
            sensors: group.mask,
            kind,
            start,
            end: None,
        }
    }

    /// The same as one fault per sensor of the group, in sensor order.
    pub fn faults(&self) -> impl Iterator<Item = Fault> + '_ {
        (0..8)
            .filter(|&s| self.sensors & (1 << s) != 0)
            .map(|sensor| Fault {
                sensor,
                kind: self.kind.per_sensor(),
                start: self.start,
                end: self.end,
            })
    }
}

/// Several faults at once, on different sensors or on a converter group, each with its own
/// onset: a fault set for multi-fault cases. Faults act in the order they were added; two on
/// the same sensor compose (the second sees what the first delivered), except that a freeze
/// repeats the last reading before any fault acted on that sensor.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FaultSet {
    faults: Vec<Fault>,
}

impl FaultSet {
    /// No fault.
    pub fn new() -> FaultSet {
        FaultSet::default()
    }

    /// The set with `fault` added.
    pub fn with(mut self, fault: Fault) -> FaultSet {
        self.push(fault);
        self
    }

    /// The set with a converter fault added (one fault per sensor of its group).
    pub fn with_group(mut self, fault: GroupFault) -> FaultSet {
        self.push_group(fault);
        self
    }

    /// Adds a fault.
    pub fn push(&mut self, fault: Fault) {
        self.faults.push(fault);
    }

    /// Adds a converter fault.
    pub fn push_group(&mut self, fault: GroupFault) {
        self.faults.extend(fault.faults());
    }

    /// The faults, one per sensor and window, in the order they act.
    pub fn faults(&self) -> &[Fault] {
        &self.faults
    }

    /// Every sensor some fault of the set acts on at some time (bit `i` = `l{i+1}`).
    pub fn sensors(&self) -> u8 {
        self.faults.iter().fold(0, |m, f| m | 1 << f.sensor)
    }

    /// The sensors faulty at time `t`.
    pub fn mask_at(&self, t: f64) -> u8 {
        self.faults
            .iter()
            .filter(|f| f.active(t))
            .fold(0, |m, f| m | 1 << f.sensor)
    }

    /// Whether the set is empty.
    pub fn is_empty(&self) -> bool {
        self.faults.is_empty()
    }

    /// [`inject`] of the whole set.
    pub fn inject(
        &self,
        t: &[f64],
        readings: &[[f64; 8]],
        units: &[Units; 8],
        seed: u64,
    ) -> (Vec<[f64; 8]>, Vec<u8>) {
        inject(t, readings, &self.faults, units, seed)
    }
}

impl From<Vec<Fault>> for FaultSet {
    fn from(faults: Vec<Fault>) -> FaultSet {
        FaultSet { faults }
    }
}

impl From<GroupFault> for FaultSet {
    fn from(fault: GroupFault) -> FaultSet {
        FaultSet::new().with_group(fault)
    }
}

impl Extend<Fault> for FaultSet {
    fn extend<I: IntoIterator<Item = Fault>>(&mut self, iter: I) {
        self.faults.extend(iter);
    }
}

/// Applies `faults` to a stream of readings sampled at times `t`; returns the faulty readings
/// and, per sample, the mask of faults acting (bit `i` = sensor `l{i+1}`).
///
/// Magnitudes are millimetres of length: on the delivered reading they are scaled by the
/// sensor's gain at rest (`units[i].per_mm`), and the result is quantised and clipped at the
/// rails like the real converter would ([`Units::deliver`]). `Zero` reads a raw 0.
pub fn inject(
    t: &[f64],
    readings: &[[f64; 8]],
    faults: &[Fault],
    units: &[Units; 8],
    seed: u64,
) -> (Vec<[f64; 8]>, Vec<u8>) {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0xfa17);
    let unit = Normal::new(0.0, 1.0).expect("unit normal");
    let mut out = Vec::with_capacity(readings.len());
    let mut masks = Vec::with_capacity(readings.len());
    let mut last_good = readings.first().copied().unwrap_or([0.0; 8]);
    let mut frozen: [Option<f64>; 8] = [None; 8];
    for (&ti, r) in t.iter().zip(readings) {
        let mut v = *r;
        let mut mask = 0u8;
        for f in faults {
            let s = f.sensor;
            if !f.active(ti) {
                if matches!(f.kind, FaultMode::Freeze) && f.end.is_some_and(|e| ti >= e) {
                    frozen[s] = None;
                }
                continue;
            }
            mask |= 1 << s;
            let dt = ti - f.start;
            let u = &units[s];
            v[s] = match f.kind {
                FaultMode::Zero | FaultMode::Intermittent { .. } => 0.0,
                FaultMode::Nan => f64::NAN,
                FaultMode::Freeze => *frozen[s].get_or_insert(last_good[s]),
                FaultMode::Bias(b) => u.deliver(v[s] + b * u.per_mm),
                FaultMode::Gain(g) => u.deliver(v[s] * (1.0 + g)),
                FaultMode::Drift(rate) => u.deliver(v[s] + rate * dt * u.per_mm),
                FaultMode::NoiseBurst(sd) => {
                    u.deliver(v[s] + sd * u.per_mm * unit.sample(&mut rng))
                }
            };
        }
        for s in 0..8 {
            if mask & (1 << s) == 0 {
                last_good[s] = r[s];
            }
        }
        out.push(v);
        masks.push(mask);
    }
    (out, masks)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn faults_do_what_they_say() {
        let t: Vec<f64> = (0..10).map(|i| i as f64 * 0.1).collect();
        let r: Vec<[f64; 8]> = (0..10).map(|i| [100.0 + i as f64; 8]).collect();
        let faults = [
            Fault::new(0, FaultMode::Zero, 0.45),
            Fault::new(1, FaultMode::Freeze, 0.25),
            Fault::new(2, FaultMode::Nan, 0.85),
            Fault::new(3, FaultMode::Bias(2.0), 0.0),
            Fault {
                sensor: 4,
                kind: FaultMode::Drift(10.0),
                start: 0.5,
                end: Some(0.75),
            },
        ];
        let (v, m) = inject(&t, &r, &faults, &[Units::MM; 8], 1);
        assert_eq!(v[4][0], 104.0);
        assert_eq!(v[5][0], 0.0);
        assert_eq!(v[2][1], 102.0);
        assert_eq!(v[3][1], 102.0);
        assert_eq!(v[9][1], 102.0);
        assert!(v[9][2].is_nan() && !v[8][2].is_nan());
        assert_eq!(v[0][3], 102.0);
        assert!((v[6][4] - (106.0 + 1.0)).abs() < 1e-9);
        assert_eq!(v[8][4], 108.0);
        assert_eq!(m[0], 0b1000);
        assert_eq!(m[6], 0b11011);
        assert_eq!(m[9], 0b1111);
        assert_eq!(v[9][5], 109.0);
    }

    #[test]
    fn count_sensor_faults_scale_by_gain_and_clip_at_the_rail() {
        let adc = Units {
            per_mm: 35.0,
            step: 1.0,
            rail: (0.0, 4095.0),
        };
        let t = [0.0, 1.0];
        let r = [[4000.0; 8]; 2];
        let faults = [
            Fault::new(5, FaultMode::Bias(4.0), 0.5),
            Fault::new(6, FaultMode::Bias(-2.0), 0.5),
        ];
        let (v, _) = inject(&t, &r, &faults, &[adc; 8], 1);
        assert_eq!(v[1][5], 4095.0, "4140 counts clip at the rail");
        assert_eq!(v[1][6], 3930.0);
        assert_eq!(v[0][5], 4000.0);
    }

    const ADC10: Units = Units {
        per_mm: 20.0,
        step: 1.0,
        rail: (0.0, 1023.0),
    };

    /// Readings in whole counts, a different value on every sensor, changing every sample.
    fn counts(n: usize) -> (Vec<f64>, Vec<[f64; 8]>) {
        let t = (0..n).map(|i| i as f64 * 0.1).collect();
        let r = (0..n)
            .map(|i| std::array::from_fn(|s| (200 + 90 * s + 3 * i) as f64))
            .collect();
        (t, r)
    }

    #[test]
    fn a_common_offset_moves_every_sensor_of_the_group_by_the_same_counts() {
        let (t, mut r) = counts(6);
        r[5][7] = 1010.0; // near the rail: the shift clips there
        let set = FaultSet::from(GroupFault::new(
            &crate::design::EXTRA_CONVERTER,
            GroupMode::Offset(1.03),
            0.25,
        ));
        assert_eq!(set.sensors(), 0b1111_0000);
        let (v, m) = set.inject(&t, &r, &[ADC10; 8], 1);
        for i in 0..6 {
            for s in 0..8 {
                let shift = v[i][s] - r[i][s];
                let want = if i >= 3 && s >= 4 { 21.0 } else { 0.0 };
                if i == 5 && s == 7 {
                    assert_eq!(v[i][s], 1023.0, "clipped at the rail");
                } else {
                    assert_eq!(shift, want, "sample {i} l{}", s + 1);
                }
            }
            assert_eq!(m[i], if i >= 3 { 0b1111_0000 } else { 0 });
        }
        // In millimetres: exactly the offset, on the group only.
        let (v, _) = set.inject(&t, &r, &[Units::MM; 8], 1);
        for s in 0..8 {
            let want = if s >= 4 { 1.03 } else { 0.0 };
            assert!((v[4][s] - r[4][s] - want).abs() < 1e-12, "l{}", s + 1);
        }
    }

    #[test]
    fn a_common_gain_error_scales_every_sensor_of_the_group() {
        let (t, r) = counts(4);
        let g = GroupFault::new(
            &crate::design::TENDON_CONVERTER,
            GroupMode::Gain(0.02),
            0.15,
        );
        let (v, m) = FaultSet::new().with_group(g).inject(&t, &r, &[ADC10; 8], 1);
        for i in 0..4 {
            for s in 0..8 {
                let want = if i >= 2 && s < 4 {
                    (r[i][s] * 1.02).round()
                } else {
                    r[i][s]
                };
                assert_eq!(v[i][s], want, "sample {i} l{}", s + 1);
            }
        }
        assert_eq!((m[1], m[2]), (0, 0b1111));
        // l1 reads 200 + 3i counts: +2 % is 4 counts more.
        assert_eq!(v[2][0] - r[2][0], 4.0);
        let (v, _) = FaultSet::from(g).inject(&t, &r, &[Units::MM; 8], 1);
        assert!((v[3][2] / r[3][2] - 1.02).abs() < 1e-12);
        assert_eq!(v[3][5], r[3][5]);
    }

    #[test]
    fn several_faults_at_once_each_with_its_onset() {
        let (t, r) = counts(10);
        let set = FaultSet::new()
            .with(Fault::new(1, FaultMode::Bias(2.0), 0.2))
            .with(Fault::new(6, FaultMode::Bias(-1.0), 0.4))
            .with(Fault::new(3, FaultMode::Freeze, 0.5))
            .with(Fault::new(0, FaultMode::Nan, 0.7))
            .with_group(GroupFault::new(
                &crate::design::EXTRA_CONVERTER,
                GroupMode::Offset(0.5),
                0.6,
            ));
        assert_eq!(set.sensors(), 0b1111_1011);
        assert_eq!(set.mask_at(0.45), 0b0100_0010);
        let (v, m) = set.inject(&t, &r, &[ADC10; 8], 1);
        assert_eq!(m[1], 0);
        assert_eq!(m[2], 0b10);
        assert_eq!(m[9], 0b1111_1011);
        assert_eq!(v[9][1] - r[9][1], 40.0);
        assert_eq!(v[9][3], r[4][3], "frozen at the last reading before 0.5 s");
        assert!(v[9][0].is_nan() && !v[6][0].is_nan());
        // l7: its own −1 mm and the group's +0.5 mm add up.
        assert_eq!(v[5][6] - r[5][6], -20.0);
        assert_eq!(v[9][6] - r[9][6], -10.0);
        assert_eq!(v[9][4] - r[9][4], 10.0);
        assert_eq!(v[9][2], r[9][2], "untouched");
        // The set injects what the slice of its faults does.
        assert_eq!(
            format!("{:?}", inject(&t, &r, set.faults(), &[ADC10; 8], 1)),
            format!("{:?}", (v, m))
        );
    }

    #[test]
    fn intermittent_fault_comes_back() {
        let f = Fault::new(
            2,
            FaultMode::Intermittent {
                period: 2.0,
                off: 0.5,
            },
            1.0,
        );
        assert!(!f.active(0.9));
        assert!(f.active(1.2));
        assert!(!f.active(1.6));
        assert!(f.active(3.1));
    }
}
