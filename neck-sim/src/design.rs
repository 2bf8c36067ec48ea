//! The neck designs the detector is judged on: the default one it was developed on, and
//! designs it was never tuned on, with other mechanics, sensor conventions and noise.

use crate::neck::{FrontEnd, Motion, NeckParams, SensorReadout, TendonReadout};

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
    /// Built on what a real recording shows (the joint-capsule data of `data/joint-capsule/`:
    /// 10-bit strain-gauge boards, a tracking camera, about 9 Hz), nothing tuned on it: all eight
    /// sensors in whole counts of two 10-bit sensor boards, l1..l4 on one (`adc-tendons`),
    /// l5..l8 on the other (`adc-extra`) ([`FrontEnd`]). Each channel's amplifier saturates
    /// softly on a plateau well below full scale (level 626 ± 2.5 counts per channel of 0–1023,
    /// a knee 1.5 counts wide, jitter of 0.15–0.6 counts sd on it, so ±1–2 counts), which part
    /// of the workspace reaches, and has a floor near 170 counts; the channels' noise differs
    /// (0.1–0.8 counts sd, log-uniform), so that in a rest some hold the same count for seconds
    /// while others flicker by one or two. Trajectories rest for 1–6 s between moves of
    /// 0.6–1.8 s; the tracked calibration poses carry a camera's noise (1 mm, 0.25°). Gains
    /// 14 counts/mm on the tendons (480 counts at rest), 18 on the extra sensors (500), 1 mm of
    /// per-unit offset: every channel reaches its plateau in part of the workspace (seed 1: 6–19 %
    /// of the calibration poses), the floor almost never. A neck between the default and
    /// the variant (95 mm tall, 48/44 mm tendon circles, 22° tendon skew).
    SensorBoard,
}

impl Design {
    /// Every design, default first.
    pub const ALL: [Design; 6] = [
        Design::Default,
        Design::Variant,
        Design::IncrementalAdc,
        Design::WeakTorsion,
        Design::Hysteresis,
        Design::SensorBoard,
    ];

    /// Name on the command line and in tables.
    pub fn name(self) -> &'static str {
        match self {
            Design::Default => "default",
            Design::Variant => "variant",
            Design::IncrementalAdc => "incremental-adc",
            Design::WeakTorsion => "weak-torsion",
            Design::Hysteresis => "hysteresis",
            Design::SensorBoard => "sensor-board",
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
            Design::SensorBoard => &[TENDON_CONVERTER, EXTRA_CONVERTER],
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
            Design::SensorBoard => {
                let board = FrontEnd {
                    bits: 10,
                    counts_per_mm: 18.0,
                    rest_counts: 500.0,
                    quad_counts_per_mm2: 0.15,
                    plateau_counts: 626.0,
                    plateau_std_counts: 2.5,
                    floor_counts: 169.0,
                    knee_counts: 1.5,
                    noise_counts: (0.1, 0.8),
                    jitter_counts: (0.15, 0.6),
                };
                NeckParams {
                    rest_height: 95.0,
                    tendon_base_radius: 48.0,
                    tendon_top_radius: 44.0,
                    tendon_skew_deg: 22.0,
                    sensor_base_radius: 36.0,
                    sensor_top_radius: 33.0,
                    sensor_skew_deg: -20.0,
                    k_bend: 6000.0,
                    k_torsion: 11000.0,
                    head_mass_kg: 0.9,
                    sensor_offset_std: 1.0,
                    track_pos_noise_mm: 1.0,
                    track_ang_noise_deg: 0.25,
                    tendon_readout: TendonReadout::Board(FrontEnd {
                        counts_per_mm: 14.0,
                        rest_counts: 480.0,
                        quad_counts_per_mm2: 0.1,
                        ..board
                    }),
                    sensor_readout: SensorReadout::Board(board),
                    motion: Motion {
                        hold_s: (1.0, 6.0),
                        move_s: (0.6, 1.8),
                    },
                    ..d
                }
            }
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

    /// Runs of samples over which the true pose stands still (holds), as index ranges.
    fn holds(tr: &[crate::trajectory::Sample]) -> Vec<std::ops::Range<usize>> {
        let mut out = Vec::new();
        let mut start = 0;
        for i in 1..=tr.len() {
            if i == tr.len() || tr[i].true_pose != tr[start].true_pose {
                if i - start > 1 {
                    out.push(start..i);
                }
                start = i;
            }
        }
        out
    }

    #[test]
    fn the_sensor_board_reads_whole_counts_with_a_plateau_below_full_scale() {
        let d = Design::SensorBoard;
        for seed in 1..=3 {
            let mut neck = Neck::with_params(d.params(), seed);
            let c = calibration_poses(&mut neck, 200, seed);
            let units = neck.units();
            let boards = *neck.board_channels();
            let mut reaching = 0;
            for s in 0..8 {
                let ch = boards[s].expect("every channel on a board");
                assert_eq!(units[s].rail, (0.0, 1023.0));
                assert!(ch.plateau > 610.0 && ch.plateau < 645.0, "{ch:?}");
                let v: Vec<f64> = c.iter().map(|x| x.readings[s]).collect();
                assert!(
                    v.iter()
                        .all(|x| x.fract() == 0.0 && (0.0..=1023.0).contains(x)),
                    "l{}: whole counts",
                    s + 1
                );
                // Nothing above the plateau (its jitter aside), far below full scale.
                let hi = v.iter().cloned().fold(f64::MIN, f64::max);
                assert!(hi <= ch.plateau + 3.0, "l{}: {hi} over {ch:?}", s + 1);
                // On the plateau: within 3 counts of its level (the knee and the jitter).
                let on = v.iter().filter(|&&x| x >= ch.plateau - 3.0).count() as f64 / 200.0;
                assert!(on < 0.5, "l{}: {on} of the workspace on the plateau", s + 1);
                if on >= 0.02 {
                    reaching += 1;
                }
                println!(
                    "seed {seed} l{}: {:.0} % on the plateau at {:.1}",
                    s + 1,
                    100.0 * on,
                    ch.plateau
                );
                // Read noise-free, the plateau is flat: 20 mm more length adds under 2 counts.
                let top = ch.limits(ch.plateau + 20.0 * units[s].per_mm);
                assert!(top <= ch.plateau && top > ch.plateau - 2.0, "{top} {ch:?}");
            }
            // Part of the workspace reaches the plateau of most channels.
            assert!(
                reaching >= 5,
                "seed {seed}: {reaching} channels reach their plateau"
            );
        }
        // The other designs have no board.
        for d in Design::ALL
            .into_iter()
            .filter(|&d| d != Design::SensorBoard)
        {
            let neck = Neck::with_params(d.params(), 1);
            assert!(neck.board_channels().iter().all(Option::is_none), "{d}");
        }
    }

    #[test]
    fn on_the_sensor_board_some_channels_hold_still_in_a_rest_while_others_flicker() {
        use crate::trajectory::trajectory;
        let d = Design::SensorBoard;
        let mut neck = Neck::with_params(d.params(), 1);
        let tr = trajectory(&mut neck, 60.0, 9.0, 1);
        let rests: Vec<_> = holds(&tr)
            .into_iter()
            .filter(|r| r.len() as f64 / 9.0 >= 2.0)
            .collect();
        // Long rests: several of at least 2 s in a minute, some of at least 4 s.
        assert!(rests.len() >= 5, "{rests:?}");
        assert!(rests.iter().any(|r| r.len() >= 36), "{rests:?}");
        let (mut still, mut flicker) = (0, 0);
        for r in &rests {
            for s in 0..8 {
                let v: Vec<f64> = tr[r.clone()].iter().map(|x| x.readings[s]).collect();
                let lo = v.iter().cloned().fold(f64::MAX, f64::min);
                let hi = v.iter().cloned().fold(f64::MIN, f64::max);
                // A rest reads within a few counts: noise and jitter, no motion.
                assert!(hi - lo <= 6.0, "l{} in {r:?}: {lo}..{hi}", s + 1);
                if hi == lo {
                    still += 1;
                } else {
                    flicker += 1;
                }
            }
        }
        println!(
            "{} rests of ≥ 2 s (longest {:.1} s): {still} channel-rests still, {flicker} flicker",
            rests.len(),
            rests.iter().map(|r| r.len()).max().unwrap_or(0) as f64 / 9.0
        );
        // Both happen, and in the same rests.
        assert!(
            still >= 8 && flicker >= 8,
            "still {still}, flicker {flicker}"
        );
        assert!(rests.iter().any(|r| {
            let range = |s: usize| {
                let v = tr[r.clone()].iter().map(|x| x.readings[s]);
                v.clone().fold(f64::MIN, f64::max) - v.fold(f64::MAX, f64::min)
            };
            (0..8).any(|s| range(s) == 0.0) && (0..8).any(|s| range(s) > 0.0)
        }));
    }

    #[test]
    fn the_sensor_board_calibration_is_tracked_like_a_camera() {
        let mut neck = Neck::with_params(Design::SensorBoard.params(), 1);
        let c = calibration_poses(&mut neck, 200, 1);
        let sd = |k: usize| {
            let e: Vec<f64> = c.iter().map(|x| x.tracked[k] - x.true_pose[k]).collect();
            (e.iter().map(|v| v * v).sum::<f64>() / e.len() as f64).sqrt()
        };
        for k in 0..3 {
            assert!((0.8..1.2).contains(&sd(k)), "position {k}: {}", sd(k));
            assert!((0.2..0.3).contains(&sd(k + 3)), "angle {k}: {}", sd(k + 3));
        }
    }

    #[test]
    fn every_design_reads_l5_to_l8_on_one_converter() {
        for d in Design::ALL {
            let groups = d.converter_groups();
            assert!(
                groups.iter().any(|g| g.mask & 0xf0 == 0xf0),
                "{d}: {groups:?}"
            );
            if d == Design::SensorBoard {
                assert!(groups.iter().any(|g| g.mask == 0x0f), "{groups:?}");
            }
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
