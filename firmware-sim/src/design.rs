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

    #[test]
    fn print_ranges() {
        for d in Design::ALL {
            let mut neck = Neck::with_params(d.params(), 1);
            let c = calibration_poses(&mut neck, 200, 1);
            let units = neck.units();
            print!("{d}:");
            for s in 0..8 {
                let v: Vec<f64> = c.iter().map(|x| x.readings[s]).collect();
                let lo = v.iter().cloned().fold(f64::MAX, f64::min);
                let hi = v.iter().cloned().fold(f64::MIN, f64::max);
                let rail = v
                    .iter()
                    .filter(|&&x| x >= units[s].rail.1 || x <= units[s].rail.0)
                    .count();
                print!(" l{}[{lo:.1},{hi:.1}|{rail}]", s + 1);
            }
            let span = |k: usize| {
                let v = c.iter().map(|s| s.true_pose[k]);
                v.clone().fold(f64::MIN, f64::max) - v.fold(f64::MAX, f64::min)
            };
            println!(
                "  spans {:.1} {:.1} {:.1} {:.1} {:.1} {:.1}",
                span(0),
                span(1),
                span(2),
                span(3),
                span(4),
                span(5)
            );
        }
    }
}
