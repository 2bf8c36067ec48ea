//! The neck designs the detector is judged on: the default one it was developed on, and
//! designs it was never tuned on, with other mechanics, sensor conventions and noise.

use crate::neck::{NeckParams, SensorReadout, TendonReadout};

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
}

impl Design {
    /// Every design, default first.
    pub const ALL: [Design; 4] = [
        Design::Default,
        Design::Variant,
        Design::IncrementalAdc,
        Design::WeakTorsion,
    ];

    /// Name on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Design::Default => "default",
            Design::Variant => "variant",
            Design::IncrementalAdc => "incremental-adc",
            Design::WeakTorsion => "weak-torsion",
        }
    }

    /// The design of a name.
    pub fn from_name(name: &str) -> Option<Design> {
        Design::ALL.into_iter().find(|d| d.name() == name)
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
        assert_eq!(Design::from_name("weak-torsion"), Some(Design::WeakTorsion));
        assert_eq!(Design::from_name("nope"), None);
    }
}
