//! Design, stiffness, load, noise and readout parameters of the simulated neck.

/// Design, stiffness, load and noise parameters of the simulated neck (mm, N, N·mm, deg).
#[derive(Clone, Debug, PartialEq)]
pub struct NeckParams {
    /// Backbone rest height `L0` (mm).
    pub rest_height: f64,
    /// Radius of the tendon routing points on the base (mm).
    pub tendon_base_radius: f64,
    /// Radius of the tendon attachment points on the top platform (mm).
    pub tendon_top_radius: f64,
    /// Azimuth offset top vs base of each tendon (deg), alternating in sign; couples torsion.
    pub tendon_skew_deg: f64,
    /// Radius of the extra sensors' base points (mm).
    pub sensor_base_radius: f64,
    /// Radius of the extra sensors' top points (mm).
    pub sensor_top_radius: f64,
    /// Azimuth offset top vs base of the extra sensors (deg), alternating in sign.
    pub sensor_skew_deg: f64,
    /// Bending stiffness `EI/L0` (N·mm/rad) per bending direction.
    pub k_bend: f64,
    /// Torsional stiffness `GJ/L0` (N·mm/rad).
    pub k_torsion: f64,
    /// Shear stiffness `GA/L0` (N/mm), lateral displacement not explained by the arc.
    pub k_shear: f64,
    /// Axial stiffness `EA/L0` (N/mm).
    pub k_axial: f64,
    /// Head mass (kg).
    pub head_mass_kg: f64,
    /// Height of the head's centre of mass above the top platform (mm).
    pub head_com_height: f64,
    /// Gravitational acceleration (m/s²), along −z of the base frame.
    pub gravity: f64,
    /// Minimum tendon tension in normal operation (N).
    pub tension_min: f64,
    /// Maximum tendon tension (N).
    pub tension_max: f64,
    /// Std of each coordinate of the manufacturing offset of every attachment point (mm).
    pub offset_std_mm: f64,
    /// Std of the relative encoder/pulley scale error of the tendon readings.
    pub encoder_scale_std: f64,
    /// Quadratic coefficient of the tendon reading (pulley wrap), 1/mm.
    pub tendon_quad: f64,
    /// Gain of the extra length sensors (reading per mm).
    pub sensor_gain: f64,
    /// Quadratic coefficient of the extra sensors' reading, 1/mm. Default 5e-3: about 0.5 mm
    /// off a straight line at ±10 mm from the rest length (≈ 2.5 % of that stroke), a modest
    /// nonlinearity for capacitive stretch sensors; with it the model-based baseline, which
    /// assumes linear sensors (eq. 4), has about the error the paper measured on the real neck
    /// (≈ 0.9 mm / 0.9° here vs 1.1 mm / 0.9°). See docs/report.md.
    pub sensor_quad: f64,
    /// Offset of the extra sensors' reading (mm-equivalent).
    pub sensor_offset: f64,
    /// Std of the per-unit sensor gain variation (relative).
    pub sensor_gain_std: f64,
    /// Std of the per-unit sensor offset variation (mm).
    pub sensor_offset_std: f64,
    /// Std of the sensor noise on every reading (mm).
    pub reading_noise_mm: f64,
    /// Std of the tracking-system position noise (mm).
    pub track_pos_noise_mm: f64,
    /// Std of the tracking-system angle noise (deg).
    pub track_ang_noise_deg: f64,
    /// Half-width of the play of the tendon readings (mm of length): tendon friction in its
    /// routing and backlash between pulley and encoder, a backlash (play) operator on the true
    /// length, so that a reading lags the length by up to this much against the last direction
    /// of motion. 0: none.
    pub tendon_play_mm: f64,
    /// The same for the extra sensors (l5..l8): a soft sensor's hysteresis.
    pub sensor_play_mm: f64,
    /// How the tendon encoders (l1..l4) report.
    pub tendon_readout: TendonReadout,
    /// How the extra sensors (l5..l8) report.
    pub sensor_readout: SensorReadout,
    /// How the neck is moved in trajectories ([`crate::trajectory::trajectory`]).
    pub motion: Motion,
}

/// How long trajectories hold and move: each hold and each move lasts a duration drawn
/// uniformly from its range.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Motion {
    /// Range of the hold durations (s): the tensions, hence the pose, stand still.
    pub hold_s: (f64, f64),
    /// Range of the move durations (s): a minimum-jerk move to a random target.
    pub move_s: (f64, f64),
}

impl Motion {
    /// Short holds (0.5–1 s) between moves of 0.4–1.2 s: the paper's dynamic test of several
    /// static poses in sequence.
    pub const SHORT_HOLDS: Motion = Motion {
        hold_s: (0.5, 1.0),
        move_s: (0.4, 1.2),
    };
}

/// A sensor board as real strain and stretch sensors have one: an amplifier whose output
/// saturates softly below the converter's full scale, read by an ADC in whole counts, with
/// noise that differs from channel to channel.
///
/// The reading of a length `l` is `a = rest_counts + gain·(l − l_rest) + quad·(l − l_rest)²`
/// plus the channel's noise (sd drawn per channel, log-uniformly in `noise_counts`), then the
/// amplifier's swing limits: a smooth minimum with the channel's plateau `P` (drawn per channel,
/// normal around `plateau_counts` with sd `plateau_std_counts`) and a smooth maximum with its
/// floor `F` (`floor_counts` + U(0, 1)), both over a knee `knee_counts` wide
/// (`P − knee·ln(1 + e^((P − a)/knee))`); on the plateau the amplifier adds jitter (sd drawn
/// per channel, log-uniformly in `jitter_counts`, weighted by how deep the reading is in
/// saturation); then rounding to whole counts and the converter's rails `0 ..= 2^bits − 1`.
/// Per-unit offsets: `sensor_offset_std` mm (in counts through the gain) on every channel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct FrontEnd {
    /// ADC resolution (bits): the rails are 0 and `2^bits − 1`.
    pub bits: u8,
    /// Nominal gain (counts per mm of length, > 0).
    pub counts_per_mm: f64,
    /// Reading at the rest length (counts), before the per-unit offset.
    pub rest_counts: f64,
    /// Quadratic term (counts per mm²).
    pub quad_counts_per_mm2: f64,
    /// Mean level of the saturation plateau (counts), below full scale.
    pub plateau_counts: f64,
    /// Spread of the plateau level from channel to channel (counts).
    pub plateau_std_counts: f64,
    /// Level of the lower swing limit (counts).
    pub floor_counts: f64,
    /// Width of the knee into the plateau and the floor (counts).
    pub knee_counts: f64,
    /// Range of the channels' noise sd (counts), drawn log-uniformly per channel.
    pub noise_counts: (f64, f64),
    /// Range of the channels' jitter sd on the plateau (counts), drawn log-uniformly.
    pub jitter_counts: (f64, f64),
}

impl FrontEnd {
    /// Upper rail of the converter.
    pub fn full_scale(&self) -> f64 {
        f64::from((1u32 << self.bits.min(24)) - 1)
    }

    /// The units of its readings.
    pub fn units(&self) -> Units {
        Units {
            per_mm: self.counts_per_mm.abs(),
            step: 1.0,
            rail: (0.0, self.full_scale()),
        }
    }
}

/// What the tendon encoders deliver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum TendonReadout {
    /// Absolute tendon length in mm (paper eq. 3).
    Absolute,
    /// Incremental encoder zeroed in the rest pose at power-up: the change of length from rest
    /// in mm, in steps of `resolution_mm` (so 0 is a mid-range reading, and a slack tendon
    /// reading 0 is not out of range).
    Incremental {
        /// Length of one encoder count (mm).
        resolution_mm: f64,
    },
    /// Tendon length sensors read in counts by a sensor board ([`FrontEnd`]).
    Board(FrontEnd),
}

/// What the extra length sensors deliver.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum SensorReadout {
    /// A length-like value in mm (gain ≈ 1, small offset, mild quadratic term).
    Length,
    /// Integer counts of an ADC: `round(rest_counts + gain·(l − l_rest) + quad·(l − l_rest)²)`,
    /// clipped to `0 ..= 2^bits − 1` (the rails). Noise is added in counts before rounding.
    Adc {
        /// ADC resolution (bits): the rails are 0 and `2^bits − 1`.
        bits: u8,
        /// Nominal gain (counts per mm of length).
        counts_per_mm: f64,
        /// Reading at the rest length (counts); per-unit offsets vary around it.
        rest_counts: f64,
        /// Quadratic term (counts per mm²).
        quad_counts_per_mm2: f64,
    },
    /// Counts of a sensor board with its soft plateau, floor and per-channel noise
    /// ([`FrontEnd`]).
    Board(FrontEnd),
}

/// How one sensor's readings relate to millimetres of length, for fault injection and sweeps.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Units {
    /// Reading units per mm of length at rest (1 for mm readings).
    pub per_mm: f64,
    /// Quantisation step of the delivered reading (0 = continuous).
    pub step: f64,
    /// Rails of the delivered reading (`(−∞, ∞)` for none).
    pub rail: (f64, f64),
}

impl Units {
    /// Millimetre readings, continuous, no rails.
    pub const MM: Units = Units {
        per_mm: 1.0,
        step: 0.0,
        rail: (f64::NEG_INFINITY, f64::INFINITY),
    };

    /// What the sensor delivers for an analog value: quantised, then clipped at the rails
    /// (NaN stays NaN).
    pub fn deliver(&self, v: f64) -> f64 {
        let q = if self.step > 0.0 {
            (v / self.step).round() * self.step
        } else {
            v
        };
        if q.is_nan() {
            q
        } else {
            q.clamp(self.rail.0, self.rail.1)
        }
    }
}

impl NeckParams {
    /// A second neck design, never used for tuning, to check that nothing depends on the
    /// default one: taller, wider platforms, less tendon skew, a heavier head, sensors on their
    /// own radius, twice the reading noise.
    pub fn variant() -> NeckParams {
        let d = NeckParams::default();
        NeckParams {
            rest_height: 120.0,
            tendon_base_radius: 60.0,
            tendon_top_radius: 55.0,
            tendon_skew_deg: 15.0,
            sensor_base_radius: d.sensor_base_radius + 8.0,
            sensor_top_radius: d.sensor_top_radius + 5.0,
            head_mass_kg: d.head_mass_kg * 1.5,
            reading_noise_mm: d.reading_noise_mm * 2.0,
            ..d
        }
    }
}

impl Default for NeckParams {
    fn default() -> Self {
        NeckParams {
            rest_height: 100.0,
            tendon_base_radius: 50.0,
            tendon_top_radius: 45.0,
            tendon_skew_deg: 20.0,
            sensor_base_radius: 40.0,
            sensor_top_radius: 35.0,
            sensor_skew_deg: -25.0,
            k_bend: 6500.0,
            k_torsion: 12000.0,
            k_shear: 150.0,
            k_axial: 100.0,
            head_mass_kg: 0.8,
            head_com_height: 40.0,
            gravity: 9.81,
            tension_min: 5.0,
            tension_max: 60.0,
            offset_std_mm: 1.0,
            encoder_scale_std: 0.003,
            tendon_quad: 5e-4,
            sensor_gain: 1.0,
            sensor_quad: 5e-3,
            sensor_offset: 2.0,
            sensor_gain_std: 0.003,
            sensor_offset_std: 0.3,
            reading_noise_mm: 0.02,
            track_pos_noise_mm: 0.03,
            track_ang_noise_deg: 0.03,
            tendon_play_mm: 0.0,
            sensor_play_mm: 0.0,
            tendon_readout: TendonReadout::Absolute,
            sensor_readout: SensorReadout::Length,
            motion: Motion::SHORT_HOLDS,
        }
    }
}
