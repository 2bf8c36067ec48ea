//! The neck designs the detector is judged on: the default one it was developed on, and
//! designs it was never tuned on, with other mechanics, sensor conventions and noise.

use crate::neck::{NeckParams, SensorReadout, TendonReadout};

/// Sensors that share one converter (an ADC, or the interface that digitises them): a fault of
/// the converter itself (its reference, its ground, its gain) reaches all of them at once. See
/// [`crate::faults::GroupFault`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct SensorGroup {
    /// Name in tables and on the command line, e.g. `adc-extra`.
    pub name: &'static str,
    /// The sensors: bit `i` = `l{i+1}`.
    pub mask: u8,
}

impl SensorGroup {
    /// Whether sensor `s` (0-based) is in the group.
    pub fn contains(&self, s: usize) -> bool {
        s < 8 && self.mask & (1 << s) != 0
    }

    /// The group's sensors, 0-based, in order.
    pub fn sensors(&self) -> impl Iterator<Item = usize> + '_ {
        (0..8).filter(|&s| self.contains(s))
    }
}

/// The extra length sensors l5..l8, read by one converter on every design.
pub const EXTRA_CONVERTER: SensorGroup = SensorGroup {
    name: "adc-extra",
    mask: 0b1111_0000,
};

/// The tendon sensors l1..l4 where one converter reads them all.
pub const TENDON_CONVERTER: SensorGroup = SensorGroup {
    name: "adc-tendons",
    mask: 0b0000_1111,
};

/// A simulated neck design.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Design {
    /// [`NeckParams::default`]: absolute encoders, length sensors in mm, 0.02 mm noise.
    Default,
    /// [`NeckParams::variant`]: taller, wider, less skew, heavier head, twice the noise.
    Variant,
    /// Incremental tendon encoders zeroed at rest (0 is mid-range), extra sensors read by a
    /// 12-bit ADC (≈ 35 counts/mm, a quadratic term, per-unit offsets) whose upper rail the
    /// workspace reaches, softer torsion, narrower tendon circle.
    IncrementalAdc,
    /// Extra sensors vertical on a small circle (no skew) and little tendon skew, so that
    /// subsets without several tendons are nearly blind to torsion; a 10-bit ADC (20
    /// counts/mm), five times the default noise.
    WeakTorsion,
    /// Tendon friction and soft sensors: every reading lags its length through a play
    /// (0.1 mm on the tendons, 0.05 mm on the extra sensors), so a pose reads differently by
    /// the direction it was reached from, in calibration as in use; extra sensors read by a
    /// 12-bit ADC (60 counts/mm, a saturating quadratic term) resting near its ceiling, which up
    /// to a quarter of the workspace reaches; a short neck with strong tendon skew; three times
    /// the default noise, on the readings and on the tracked calibration poses.
    Hysteresis,
}

impl Design {
    /// Every design, default first.
    pub const ALL: [Design; 5] = [
        Design::Default,
        Design::Variant,
        Design::IncrementalAdc,
        Design::WeakTorsion,
        Design::Hysteresis,
    ];

    /// Name on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Design::Default => "default",
            Design::Variant => "variant",
            Design::IncrementalAdc => "incremental-adc",
            Design::WeakTorsion => "weak-torsion",
            Design::Hysteresis => "hysteresis",
        }
    }

    /// The design of a name.
    pub fn from_name(name: &str) -> Option<Design> {
        Design::ALL.into_iter().find(|d| d.name() == name)
    }

    /// The groups of sensors that share a converter (sensors in no group have their own). On
    /// every design l5..l8 share one ([`EXTRA_CONVERTER`]: the extra sensors' interface, whether
    /// it delivers millimetres or counts); the tendon encoders of the designs with absolute or
    /// incremental encoders are read one by one (each encoder its own counter).
    pub fn converter_groups(self) -> &'static [SensorGroup] {
        match self {
            Design::Default
            | Design::Variant
            | Design::IncrementalAdc
            | Design::WeakTorsion
            | Design::Hysteresis => &[EXTRA_CONVERTER],
        }
    }

    /// Its parameters.
    pub fn params(self) -> NeckParams {
        let d = NeckParams::default();
        match self {
            Design::Default => d,
            Design::Variant => NeckParams::variant(),
            Design::IncrementalAdc => NeckParams {
                rest_height: 110.0,
                tendon_base_radius: 42.0,
                tendon_top_radius: 38.0,
                tendon_skew_deg: 25.0,
                sensor_base_radius: 46.0,
                sensor_top_radius: 44.0,
                sensor_skew_deg: -15.0,
                k_bend: 5000.0,
                k_torsion: 8000.0,
                head_mass_kg: 1.0,
                reading_noise_mm: d.reading_noise_mm * 2.0,
                sensor_offset_std: 1.0,
                tendon_readout: TendonReadout::Incremental {
                    resolution_mm: 0.005,
                },
                sensor_readout: SensorReadout::Adc {
                    bits: 12,
                    counts_per_mm: 35.0,
                    rest_counts: 3500.0,
                    quad_counts_per_mm2: 0.2,
                },
                ..d
            },
            Design::WeakTorsion => NeckParams {
                rest_height: 90.0,
                tendon_base_radius: 55.0,
                tendon_top_radius: 50.0,
                tendon_skew_deg: 8.0,
                sensor_base_radius: 25.0,
                sensor_top_radius: 25.0,
                sensor_skew_deg: 0.0,
                k_torsion: 6000.0,
                reading_noise_mm: d.reading_noise_mm * 5.0,
                sensor_offset_std: 1.0,
                sensor_readout: SensorReadout::Adc {
                    bits: 10,
                    counts_per_mm: 20.0,
                    rest_counts: 300.0,
                    quad_counts_per_mm2: 0.1,
                },
                ..d
            },
            Design::Hysteresis => NeckParams {
                rest_height: 80.0,
                tendon_base_radius: 45.0,
                tendon_top_radius: 40.0,
                tendon_skew_deg: 30.0,
                sensor_base_radius: 32.0,
                sensor_top_radius: 36.0,
                sensor_skew_deg: 12.0,
                k_bend: 5500.0,
                k_torsion: 9000.0,
                head_mass_kg: 0.6,
                reading_noise_mm: d.reading_noise_mm * 3.0,
                track_pos_noise_mm: d.track_pos_noise_mm * 3.0,
                track_ang_noise_deg: d.track_ang_noise_deg * 3.0,
                tendon_play_mm: 0.1,
                sensor_play_mm: 0.05,
                sensor_offset_std: 1.0,
                sensor_readout: SensorReadout::Adc {
                    bits: 12,
                    counts_per_mm: 60.0,
                    rest_counts: 3800.0,
                    quad_counts_per_mm2: -0.6,
                },
                ..d
            },
        }
    }
}

impl std::fmt::Display for Design {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::neck::Neck;
    use crate::trajectory::calibration_poses;
    use rand::SeedableRng;

    /// Share of 200 calibration poses with sensor `s` at a rail, and its range.
    fn column(d: Design, s: usize) -> (f64, f64, f64) {
        let mut neck = Neck::with_params(d.params(), 1);
        let units = neck.units()[s];
        let c = calibration_poses(&mut neck, 200, 1);
        let v: Vec<f64> = c.iter().map(|x| x.readings[s]).collect();
        let railed = v
            .iter()
            .filter(|&&x| x <= units.rail.0 || x >= units.rail.1)
            .count();
        let lo = v.iter().cloned().fold(f64::MAX, f64::min);
        let hi = v.iter().cloned().fold(f64::MIN, f64::max);
        (railed as f64 / v.len() as f64, lo, hi)
    }

    #[test]
    fn with_play_a_pose_reads_by_the_direction_it_was_reached_from() {
        let mut neck = Neck::with_params(Design::Hysteresis.params(), 1);
        let (lo, hi) = neck.tension_range();
        let mid = [0.5 * (lo + hi); 4];
        let mut bent = mid;
        bent[0] = hi;
        let q_mid = neck.equilibrium(mid);
        let q_bent = neck.equilibrium(bent);
        let mut quiet = rand_chacha::ChaCha8Rng::seed_from_u64(0);
        // The same pose, read first (no history) and after a bend: the tendon readings differ,
        // by no more than the play (encoder scales are within a few ‰ of 1).
        let mut p = Design::Hysteresis.params();
        p.reading_noise_mm = 0.0;
        let mut n = Neck::with_params(p.clone(), 1);
        let from_rest = n.read(&q_mid, &mut quiet);
        let mut n = Neck::with_params(p.clone(), 1);
        n.read(&q_bent, &mut quiet);
        let from_bend = n.read(&q_mid, &mut quiet);
        let gap: Vec<f64> = (0..4)
            .map(|i| (from_rest[i] - from_bend[i]).abs())
            .collect();
        assert!(gap.iter().any(|&g| g > 0.05), "{gap:?}");
        assert!(gap.iter().all(|&g| g <= 1.01 * p.tendon_play_mm), "{gap:?}");
    }

    #[test]
    fn every_design_reads_l5_to_l8_on_one_converter() {
        for d in Design::ALL {
            let groups = d.converter_groups();
            assert!(
                groups.iter().any(|g| g.mask & 0xf0 == 0xf0),
                "{d}: {groups:?}"
            );
            // A sensor is on one converter at most.
            let mut seen = 0u8;
            for g in groups {
                assert_eq!(seen & g.mask, 0, "{d}: {groups:?}");
                seen |= g.mask;
            }
        }
        assert_eq!(
            EXTRA_CONVERTER.sensors().collect::<Vec<_>>(),
            vec![4, 5, 6, 7]
        );
        assert!(TENDON_CONVERTER.contains(3) && !TENDON_CONVERTER.contains(4));
    }

    #[test]
    fn the_new_designs_have_the_conventions_they_claim() {
        // Incremental encoders: 0 at rest, so readings of both signs; a slack tendon's 0 is in range.
        let (_, lo, hi) = column(Design::IncrementalAdc, 0);
        assert!(lo < -10.0 && hi > 10.0, "{lo} {hi}");
        // 12-bit counts whose upper rail the workspace reaches in places, not everywhere.
        for s in 4..8 {
            let (railed, lo, hi) = column(Design::IncrementalAdc, s);
            assert!(railed > 0.0 && railed < 0.15, "l{}: {railed}", s + 1);
            assert!(lo >= 0.0 && hi <= 4095.0 && lo.fract() == 0.0);
        }
        // 10-bit counts on the weak-torsion neck.
        let (_, lo, hi) = column(Design::WeakTorsion, 5);
        assert!(lo >= 0.0 && hi <= 1023.0 && hi.fract() == 0.0, "{lo} {hi}");
        // The default neck reads millimetres, no rails.
        let (railed, lo, _) = column(Design::Default, 4);
        assert_eq!(railed, 0.0);
        assert!(lo > 50.0 && lo.fract() != 0.0);
        // Near its ceiling: every extra sensor reaches it, two of them in about a quarter of the
        // workspace (seed 1: 23, 4, 25, 6 %).
        for s in 4..8 {
            let (railed, lo, hi) = column(Design::Hysteresis, s);
            assert!(railed > 0.02 && railed < 0.5, "l{}: {railed}", s + 1);
            assert!(lo >= 0.0 && hi <= 4095.0 && lo.fract() == 0.0);
        }
        assert_eq!(Design::from_name("weak-torsion"), Some(Design::WeakTorsion));
        assert_eq!(Design::from_name("nope"), None);
    }
}
