//! Quasi-static physical model of a tendon-driven elastic continuum ("neck").
//!
//! # Mechanism
//! A fixed base platform (frame 𝓑, z up, gravity along −z), an elastic backbone of rest height
//! `L0` (≈ 100 mm) and a moving top platform (frame 𝓗) carrying a head. Four tendons run in
//! straight lines from routing points on the base (radius `tendon_base_radius`, azimuths 0°, 90°,
//! 180°, 270°) to attachment points on the top platform (radius `tendon_top_radius`, azimuth
//! shifted by ±`tendon_skew_deg`, alternating in sign so that tendons 1,3 twist one way and
//! 2,4 the other). Four passive length sensors (l5..l8) are spanned between their own attachment
//! points (radius `sensor_*_radius`, azimuths 45° + k·90°, skew `sensor_skew_deg`).
//!
//! # Backbone: one constant-strain Cosserat segment
//! The backbone has uniform strain along its length (constant curvature in two directions,
//! constant twist, constant shear and axial strain). Its configuration is the twist
//! `ξ·L0 = (Ω, V)` with total rotation vector `Ω` (rad) and total displacement `V` (mm);
//! the top frame is the SE(3) exponential `g = exp(ξ̂·L0)`; at rest `Ω = 0, V = (0, 0, L0)`.
//! Elastic energy (N·mm), with lumped stiffnesses `k = EI/L0`, `GJ/L0`, `GA/L0`, `EA/L0`:
//! `U = ½ k_bend (Ωx² + Ωy²) + ½ k_torsion Ωz² + ½ k_shear (Vx² + Vy²) + ½ k_axial (Vz − L0)²`.
//!
//! # Loads and equilibrium
//! Tendons are held at constant tension `T_i` (N) by the actuators; a constant tension along a
//! straight tendon has potential `+T_i·l_i(q)` (pulling shortens the tendon). The head (mass `m`,
//! centre of mass `head_com_height` above the top platform) adds `m·g·z_com(q)`. The equilibrium
//! minimises the total potential `Π = U + Σ T_i l_i(q) + m g z_com(q)` over the 6 backbone
//! parameters (damped Newton with a finite-difference Hessian and backtracking line search,
//! warm-started from the previous solution). Four tensions thus move the pose on a
//! 4-dimensional manifold of the 6-DoF pose space (two tilts, compression, torsion — plus the
//! coupled translations).
//!
//! # Readings (paper eqs. 3–5)
//! Tendon readings follow eq. 3: `reading = l0_nominal − s_i·(l0_true − l)` plus a small
//! quadratic pulley-wrap term, with encoder/pulley scale `s_i ≈ 1`. Sensor readings follow a
//! mildly nonlinear version of eq. 4: `reading = gain·l + quad·(l − l_ref)² + offset`. Lengths are
//! the straight-line distances of eq. 5 on the TRUE geometry, which differs from the NOMINAL one
//! by seeded manufacturing offsets of all attachment points.

use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3, Vector6};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

/// Pose of the top platform: `[x, y, z]` in mm, `[θx, θy, θz]` in degrees, with
/// `A = Rz(θz)·Ry(θy)·Rx(θx)` (paper eq. 1).
pub type Pose = [f64; 6];

/// Rotation matrix `A = Rz(θz)·Ry(θy)·Rx(θx)` of a pose (angles in degrees).
pub fn rotation(q: &Pose) -> Matrix3<f64> {
    let rx = Rotation3::from_axis_angle(&Vector3::x_axis(), q[3].to_radians());
    let ry = Rotation3::from_axis_angle(&Vector3::y_axis(), q[4].to_radians());
    let rz = Rotation3::from_axis_angle(&Vector3::z_axis(), q[5].to_radians());
    (rz * ry * rx).into_inner()
}

/// Euler angles (degrees) `[θx, θy, θz]` of `A = Rz·Ry·Rx`; valid for |θy| < 90°.
pub fn euler_deg(a: &Matrix3<f64>) -> [f64; 3] {
    let ty = (-a[(2, 0)]).clamp(-1.0, 1.0).asin();
    let tx = a[(2, 1)].atan2(a[(2, 2)]);
    let tz = a[(1, 0)].atan2(a[(0, 0)]);
    [tx.to_degrees(), ty.to_degrees(), tz.to_degrees()]
}

/// Attachment geometry of the 8 length elements (4 tendons, then 4 sensors).
#[derive(Clone, Debug, PartialEq)]
pub struct Geometry {
    /// Base routing points `r_p,i` in frame 𝓑 (mm).
    pub base: [[f64; 3]; 8],
    /// Top attachment points `r_i` in the top-platform frame 𝓗 (mm).
    pub top: [[f64; 3]; 8],
    /// Backbone rest height `L0` (mm): the straight, unloaded pose is `(0, 0, L0, 0, 0, 0)`.
    pub rest_height: f64,
}

impl Geometry {
    /// Nominal geometry of the default design ([`NeckParams::default`]).
    pub fn nominal() -> Geometry {
        Geometry::from_params(&NeckParams::default())
    }

    /// Nominal (as designed) geometry for a parameter set.
    pub fn from_params(p: &NeckParams) -> Geometry {
        let mut base = [[0.0; 3]; 8];
        let mut top = [[0.0; 3]; 8];
        for k in 0..4 {
            let az = (90.0 * k as f64).to_radians();
            let sign = if k % 2 == 0 { 1.0 } else { -1.0 };
            let az_t = az + sign * p.tendon_skew_deg.to_radians();
            base[k] = [
                p.tendon_base_radius * az.cos(),
                p.tendon_base_radius * az.sin(),
                0.0,
            ];
            top[k] = [
                p.tendon_top_radius * az_t.cos(),
                p.tendon_top_radius * az_t.sin(),
                0.0,
            ];
            let azs = (45.0 + 90.0 * k as f64).to_radians();
            let azs_t = azs + sign * p.sensor_skew_deg.to_radians();
            base[4 + k] = [
                p.sensor_base_radius * azs.cos(),
                p.sensor_base_radius * azs.sin(),
                0.0,
            ];
            top[4 + k] = [
                p.sensor_top_radius * azs_t.cos(),
                p.sensor_top_radius * azs_t.sin(),
                0.0,
            ];
        }
        Geometry {
            base,
            top,
            rest_height: p.rest_height,
        }
    }

    /// The straight rest pose `(0, 0, L0, 0, 0, 0)`.
    pub fn rest_pose(&self) -> Pose {
        [0.0, 0.0, self.rest_height, 0.0, 0.0, 0.0]
    }

    /// Lengths of the 8 elements for pose `q` (paper eq. 5): `‖r_p,i − r − A r_i‖` (mm).
    pub fn lengths(&self, q: &Pose) -> [f64; 8] {
        let a = rotation(q);
        let r = Vector3::new(q[0], q[1], q[2]);
        self.lengths_rt(&a, &r)
    }

    /// Eq. 5 for a rotation matrix and a position.
    pub fn lengths_rt(&self, a: &Matrix3<f64>, r: &Vector3<f64>) -> [f64; 8] {
        let mut l = [0.0; 8];
        for (i, li) in l.iter_mut().enumerate() {
            *li = self.length_i(i, a, r);
        }
        l
    }

    fn length_i(&self, i: usize, a: &Matrix3<f64>, r: &Vector3<f64>) -> f64 {
        let b = Vector3::from(self.base[i]);
        let t = Vector3::from(self.top[i]);
        (b - r - a * t).norm()
    }
}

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
    /// How the tendon encoders (l1..l4) report.
    pub tendon_readout: TendonReadout,
    /// How the extra sensors (l5..l8) report.
    pub sensor_readout: SensorReadout,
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
            tendon_readout: TendonReadout::Absolute,
            sensor_readout: SensorReadout::Length,
        }
    }
}

/// Map from a true element length (mm) to a raw reading:
/// `reading = offset + gain·l + quad·(l − l_ref)²`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SensorMap {
    /// Constant term.
    pub offset: f64,
    /// Linear gain.
    pub gain: f64,
    /// Quadratic coefficient (1/mm).
    pub quad: f64,
    /// Reference length of the quadratic term (rest length, mm).
    pub l_ref: f64,
}

impl SensorMap {
    /// Reading for a length.
    pub fn apply(&self, l: f64) -> f64 {
        let d = l - self.l_ref;
        self.offset + self.gain * l + self.quad * d * d
    }
}

/// Result of an equilibrium solve.
#[derive(Clone, Copy, Debug)]
pub struct Equilibrium {
    /// Noise-free true pose.
    pub pose: Pose,
    /// Backbone parameters `[L0·Ωx, L0·Ωy, L0·Ωz, Vx, Vy, Vz − L0]` (all mm).
    pub params: [f64; 6],
    /// Newton iterations used.
    pub iterations: u32,
    /// Euclidean norm of the potential's gradient w.r.t. the parameters at the solution (N).
    pub grad_norm: f64,
    /// Whether the gradient tolerance was reached.
    pub converged: bool,
}

/// The simulated neck: true (perturbed) geometry, sensor maps, parameters, warm-start state.
#[derive(Clone, Debug)]
pub struct Neck {
    params: NeckParams,
    nominal: Geometry,
    geometry: Geometry,
    maps: [SensorMap; 8],
    warm: Vector6<f64>,
}

const GRAD_TOL: f64 = 1e-6;

impl Neck {
    /// Default design with seeded manufacturing offsets.
    pub fn new(seed: u64) -> Neck {
        Neck::with_params(NeckParams::default(), seed)
    }

    /// Custom design; `seed` draws the manufacturing offsets and sensor-map variations.
    pub fn with_params(params: NeckParams, seed: u64) -> Neck {
        use rand::SeedableRng;
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x6e65_636b_5f67_656f);
        let nominal = Geometry::from_params(&params);
        let mut geometry = nominal.clone();
        let off = Normal::new(0.0, params.offset_std_mm.max(0.0)).expect("offset std");
        for i in 0..8 {
            for c in 0..3 {
                geometry.base[i][c] += off.sample(&mut rng);
                geometry.top[i][c] += off.sample(&mut rng);
            }
        }
        let unit = Normal::new(0.0, 1.0).expect("unit normal");
        let rest_true = geometry.lengths(&geometry.rest_pose());
        let rest_nom = nominal.lengths(&nominal.rest_pose());
        let mut maps = [SensorMap {
            offset: 0.0,
            gain: 1.0,
            quad: 0.0,
            l_ref: 0.0,
        }; 8];
        for (i, m) in maps.iter_mut().enumerate() {
            if i < 4 {
                let s = 1.0 + params.encoder_scale_std * unit.sample(&mut rng);
                *m = match params.tendon_readout {
                    // eq. 3: reading = l0_nom − s·(l0_true − l) + pulley-wrap term.
                    TendonReadout::Absolute => SensorMap {
                        offset: rest_nom[i] - s * rest_true[i],
                        gain: s,
                        quad: params.tendon_quad,
                        l_ref: rest_nom[i],
                    },
                    // Zeroed in the true rest pose: reading = s·(l − l0_true) + wrap term.
                    TendonReadout::Incremental { .. } => SensorMap {
                        offset: -s * rest_true[i],
                        gain: s,
                        quad: params.tendon_quad,
                        l_ref: rest_true[i],
                    },
                };
            } else {
                let rel = 1.0 + params.sensor_gain_std * unit.sample(&mut rng);
                let off = params.sensor_offset_std * unit.sample(&mut rng);
                *m = match params.sensor_readout {
                    SensorReadout::Length => SensorMap {
                        offset: params.sensor_offset + off,
                        gain: params.sensor_gain * rel,
                        quad: params.sensor_quad,
                        l_ref: rest_nom[i],
                    },
                    SensorReadout::Adc {
                        counts_per_mm,
                        rest_counts,
                        quad_counts_per_mm2,
                        ..
                    } => {
                        let g = counts_per_mm * rel;
                        SensorMap {
                            offset: rest_counts + off * counts_per_mm - g * rest_true[i],
                            gain: g,
                            quad: quad_counts_per_mm2,
                            l_ref: rest_true[i],
                        }
                    }
                };
            }
        }
        Neck {
            params,
            nominal,
            geometry,
            maps,
            warm: Vector6::zeros(),
        }
    }

    /// TRUE (perturbed) geometry.
    pub fn geometry(&self) -> &Geometry {
        &self.geometry
    }

    /// NOMINAL (as designed) geometry — what a model-based estimator knows.
    pub fn nominal_geometry(&self) -> &Geometry {
        &self.nominal
    }

    /// Parameters of this neck.
    pub fn params(&self) -> &NeckParams {
        &self.params
    }

    /// The 8 true reading maps (length → reading).
    pub fn sensor_maps(&self) -> &[SensorMap; 8] {
        &self.maps
    }

    /// Normal-operation tension range `(min, max)` in N.
    pub fn tension_range(&self) -> (f64, f64) {
        (self.params.tension_min, self.params.tension_max)
    }

    /// Forget the warm start (next solve starts from the straight rest configuration).
    pub fn reset_warm_start(&mut self) {
        self.warm = Vector6::zeros();
    }

    /// Noise-free true pose at equilibrium for the 4 tendon tensions (N), warm-started.
    pub fn equilibrium(&mut self, tensions: [f64; 4]) -> Pose {
        self.solve(tensions).pose
    }

    /// Equilibrium with solver diagnostics; warm-started from the previous solution.
    pub fn solve(&mut self, tensions: [f64; 4]) -> Equilibrium {
        let mut eq = self.newton(tensions, self.warm);
        if !eq.converged {
            // Fall back to a cold start from the rest configuration.
            let cold = self.newton(tensions, Vector6::zeros());
            if cold.grad_norm < eq.grad_norm {
                eq = cold;
            }
        }
        self.warm = Vector6::from(eq.params);
        eq
    }

    /// Noise-free readings of the true lengths through the sensor maps.
    pub fn sensor_values(&self, q: &Pose) -> [f64; 8] {
        let l = self.geometry.lengths(q);
        let mut s = [0.0; 8];
        for i in 0..8 {
            s[i] = self.maps[i].apply(l[i]);
        }
        s
    }

    /// Readings as delivered: Gaussian sensor noise (`reading_noise_mm`, in each sensor's
    /// units), then quantisation and rails ([`Neck::units`]).
    pub fn read(&self, q: &Pose, rng: &mut impl Rng) -> [f64; 8] {
        let mut s = self.sensor_values(q);
        let n = Normal::new(0.0, self.params.reading_noise_mm.max(0.0)).expect("noise std");
        let units = self.units();
        for (v, u) in s.iter_mut().zip(&units) {
            *v = u.deliver(*v + u.per_mm * n.sample(rng));
        }
        s
    }

    /// Units, quantisation and rails of each sensor's reading.
    pub fn units(&self) -> [Units; 8] {
        let tendon = match self.params.tendon_readout {
            TendonReadout::Absolute => Units::MM,
            TendonReadout::Incremental { resolution_mm } => Units {
                step: resolution_mm,
                ..Units::MM
            },
        };
        let sensor = match self.params.sensor_readout {
            SensorReadout::Length => Units::MM,
            SensorReadout::Adc {
                bits,
                counts_per_mm,
                ..
            } => Units {
                per_mm: counts_per_mm,
                step: 1.0,
                rail: (0.0, f64::from((1u32 << bits.min(24)) - 1)),
            },
        };
        std::array::from_fn(|i| if i < 4 { tendon } else { sensor })
    }

    /// Pose as measured by the external tracking system (Gaussian noise).
    pub fn track(&self, q: &Pose, rng: &mut impl Rng) -> Pose {
        let np = Normal::new(0.0, self.params.track_pos_noise_mm.max(0.0)).expect("std");
        let na = Normal::new(0.0, self.params.track_ang_noise_deg.max(0.0)).expect("std");
        let mut t = *q;
        for (i, v) in t.iter_mut().enumerate() {
            *v += if i < 3 {
                np.sample(rng)
            } else {
                na.sample(rng)
            };
        }
        t
    }

    /// Top frame `(A, r)` for backbone parameters `x` (SE(3) exponential of the constant strain).
    fn top_frame(&self, x: &Vector6<f64>) -> (Matrix3<f64>, Vector3<f64>) {
        let l0 = self.params.rest_height;
        let w = Vector3::new(x[0], x[1], x[2]) / l0;
        let v = Vector3::new(x[3], x[4], l0 + x[5]);
        se3_exp(&w, &v)
    }

    /// Pose for backbone parameters.
    pub fn pose_of_params(&self, x: &[f64; 6]) -> Pose {
        let (a, r) = self.top_frame(&Vector6::from(*x));
        let e = euler_deg(&a);
        [r[0], r[1], r[2], e[0], e[1], e[2]]
    }

    /// Total potential Π (N·mm) for backbone parameters and tensions.
    fn energy(&self, x: &Vector6<f64>, t: &[f64; 4]) -> f64 {
        let p = &self.params;
        let l0 = p.rest_height;
        let (a, r) = self.top_frame(x);
        let (wx, wy, wz) = (x[0] / l0, x[1] / l0, x[2] / l0);
        let u = 0.5 * p.k_bend * (wx * wx + wy * wy)
            + 0.5 * p.k_torsion * wz * wz
            + 0.5 * p.k_shear * (x[3] * x[3] + x[4] * x[4])
            + 0.5 * p.k_axial * x[5] * x[5];
        let mut w = 0.0;
        for (i, ti) in t.iter().enumerate() {
            w += ti * self.geometry.length_i(i, &a, &r);
        }
        let z_com = r[2] + a[(2, 2)] * p.head_com_height;
        u + w + p.head_mass_kg * p.gravity * z_com
    }

    fn gradient(&self, x: &Vector6<f64>, t: &[f64; 4]) -> Vector6<f64> {
        const H: f64 = 1e-4;
        let mut g = Vector6::zeros();
        for i in 0..6 {
            let mut xp = *x;
            let mut xm = *x;
            xp[i] += H;
            xm[i] -= H;
            g[i] = (self.energy(&xp, t) - self.energy(&xm, t)) / (2.0 * H);
        }
        g
    }

    fn hessian(&self, x: &Vector6<f64>, t: &[f64; 4]) -> Matrix6<f64> {
        const H: f64 = 1e-3;
        let e0 = self.energy(x, t);
        let mut m = Matrix6::zeros();
        for i in 0..6 {
            let mut xp = *x;
            let mut xm = *x;
            xp[i] += 2.0 * H;
            xm[i] -= 2.0 * H;
            m[(i, i)] = (self.energy(&xp, t) - 2.0 * e0 + self.energy(&xm, t)) / (4.0 * H * H);
            for j in 0..i {
                let mut e = 0.0;
                for (si, sj, sg) in [
                    (1.0, 1.0, 1.0),
                    (1.0, -1.0, -1.0),
                    (-1.0, 1.0, -1.0),
                    (-1.0, -1.0, 1.0),
                ] {
                    let mut y = *x;
                    y[i] += si * H;
                    y[j] += sj * H;
                    e += sg * self.energy(&y, t);
                }
                m[(i, j)] = e / (4.0 * H * H);
                m[(j, i)] = m[(i, j)];
            }
        }
        m
    }

    fn newton(&self, t: [f64; 4], x0: Vector6<f64>) -> Equilibrium {
        let mut x = x0;
        let mut e = self.energy(&x, &t);
        let mut g = self.gradient(&x, &t);
        let mut iterations = 0;
        while iterations < 60 && g.norm() > GRAD_TOL {
            iterations += 1;
            let h = self.hessian(&x, &t);
            let scale = (0..6).map(|i| h[(i, i)].abs()).fold(1e-6, f64::max);
            let mut lambda = 0.0;
            let dx = loop {
                let hd = h + Matrix6::identity() * lambda;
                if let Some(ch) = hd.cholesky() {
                    break -ch.solve(&g);
                }
                lambda = if lambda == 0.0 {
                    1e-6 * scale
                } else {
                    lambda * 10.0
                };
            };
            // Backtracking line search (Armijo), tolerant of round-off near the minimum.
            let slope = g.dot(&dx);
            let mut alpha = 1.0;
            let mut accepted = false;
            for _ in 0..40 {
                let xn = x + dx * alpha;
                let en = self.energy(&xn, &t);
                if en <= e + 1e-4 * alpha * slope + 1e-12 * e.abs().max(1.0) {
                    x = xn;
                    e = en;
                    accepted = true;
                    break;
                }
                alpha *= 0.5;
            }
            let gn = self.gradient(&x, &t);
            if !accepted {
                g = gn;
                break;
            }
            g = gn;
        }
        let gn = g.norm();
        let params: [f64; 6] = x.into();
        Equilibrium {
            pose: self.pose_of_params(&params),
            params,
            iterations,
            grad_norm: gn,
            converged: gn <= GRAD_TOL,
        }
    }
}

/// SE(3) exponential of the twist (ω, v) (unit "time"): returns `(R, p)`.
fn se3_exp(w: &Vector3<f64>, v: &Vector3<f64>) -> (Matrix3<f64>, Vector3<f64>) {
    let th2 = w.norm_squared();
    let th = th2.sqrt();
    let (a, b, c) = if th < 1e-2 {
        // sinθ/θ, (1−cosθ)/θ², (θ−sinθ)/θ³ by Taylor series.
        (
            1.0 - th2 / 6.0 + th2 * th2 / 120.0,
            0.5 - th2 / 24.0 + th2 * th2 / 720.0,
            1.0 / 6.0 - th2 / 120.0 + th2 * th2 / 5040.0,
        )
    } else {
        (
            th.sin() / th,
            (1.0 - th.cos()) / th2,
            (th - th.sin()) / (th2 * th),
        )
    };
    let k = w.cross_matrix();
    let k2 = k * k;
    let r = Matrix3::identity() + k * a + k2 * b;
    let vm = Matrix3::identity() + k * b + k2 * c;
    (r, vm * v)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    fn random_tensions(rng: &mut ChaCha8Rng, neck: &Neck) -> [f64; 4] {
        let (lo, hi) = neck.tension_range();
        [0; 4].map(|_| rng.gen_range(lo..hi))
    }

    #[test]
    fn euler_roundtrip() {
        let q = [1.0, 2.0, 3.0, 12.0, -25.0, 7.0];
        let e = euler_deg(&rotation(&q));
        for k in 0..3 {
            assert!((e[k] - q[3 + k]).abs() < 1e-10);
        }
    }

    #[test]
    fn equal_tensions_straight_and_compressed() {
        let mut neck = Neck::with_params(
            NeckParams {
                offset_std_mm: 0.0,
                ..NeckParams::default()
            },
            1,
        );
        let q = neck.equilibrium([20.0; 4]);
        println!("equal 20 N: {q:?}");
        assert!(q[0].abs() < 1e-6 && q[1].abs() < 1e-6, "{q:?}");
        assert!(
            q[3].abs() < 1e-6 && q[4].abs() < 1e-6 && q[5].abs() < 1e-6,
            "{q:?}"
        );
        assert!(q[2] < 100.0 && q[2] > 95.0, "{q:?}");
        let q2 = neck.equilibrium([50.0; 4]);
        assert!(q2[2] < q[2] - 0.5, "more tension compresses: {q:?} {q2:?}");
        // Perturbed neck: still nearly straight.
        let mut neck = Neck::new(3);
        let q = neck.equilibrium([20.0; 4]);
        assert!(q[0].abs() < 1.0 && q[1].abs() < 1.0 && q[3].abs() < 1.0 && q[4].abs() < 1.0);
    }

    #[test]
    fn pulling_one_tendon_tilts_toward_it() {
        let mut neck = Neck::new(2);
        // Tendon 1 at azimuth 0° (+x): tilt toward +x is a positive rotation about y.
        let q = neck.equilibrium([50.0, 15.0, 15.0, 15.0]);
        println!("tendon 1: {q:?}");
        assert!(q[0] > 5.0 && q[4] > 5.0, "{q:?}");
        // Tendon 2 at 90° (+y): tilt toward +y is a negative rotation about x.
        let q = neck.equilibrium([15.0, 50.0, 15.0, 15.0]);
        println!("tendon 2: {q:?}");
        assert!(q[1] > 5.0 && q[3] < -5.0, "{q:?}");
        let q = neck.equilibrium([15.0, 15.0, 50.0, 15.0]);
        assert!(q[0] < -5.0 && q[4] < -5.0, "{q:?}");
    }

    #[test]
    fn skew_couples_torsion() {
        let mut neck = Neck::new(2);
        let a = neck.equilibrium([40.0, 10.0, 40.0, 10.0]);
        let b = neck.equilibrium([10.0, 40.0, 10.0, 40.0]);
        println!("torsion: {a:?} {b:?}");
        assert!(a[5] < -1.0 && b[5] > 1.0, "{a:?} {b:?}");
        assert!(a[0].abs() < 2.0 && a[1].abs() < 2.0);
    }

    #[test]
    fn converges_over_tension_range_and_warm_equals_cold() {
        let mut neck = Neck::new(4);
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        let mut lo = [f64::MAX; 6];
        let mut hi = [f64::MIN; 6];
        let mut max_it = 0;
        for _ in 0..200 {
            let t = random_tensions(&mut rng, &neck);
            let eq = neck.solve(t);
            assert!(eq.converged, "{t:?} -> {eq:?}");
            assert!(eq.grad_norm < 1e-6);
            max_it = max_it.max(eq.iterations);
            let mut cold = neck.clone();
            cold.reset_warm_start();
            let qc = cold.equilibrium(t);
            for k in 0..6 {
                assert!((qc[k] - eq.pose[k]).abs() < 1e-6, "{qc:?} {:?}", eq.pose);
                lo[k] = lo[k].min(eq.pose[k]);
                hi[k] = hi[k].max(eq.pose[k]);
            }
        }
        // Extreme corners of the tension box.
        let (a, b) = neck.tension_range();
        for m in 0..16u32 {
            let t = [0, 1, 2, 3].map(|i| if m >> i & 1 == 1 { b } else { a });
            let eq = neck.solve(t);
            assert!(eq.converged, "{t:?} -> {eq:?}");
        }
        println!(
            "pose ranges over 200 random tensions: lo {lo:?} hi {hi:?}; max Newton it {max_it}"
        );
        assert!(hi[4] - lo[4] > 25.0 && hi[3] - lo[3] > 25.0);
        assert!(hi[0] - lo[0] > 20.0 && hi[1] - lo[1] > 20.0);
    }

    #[test]
    fn readings_positive_and_seeds_differ_slightly() {
        let mut a = Neck::new(10);
        let mut b = Neck::new(11);
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let mut lo = f64::MAX;
        let mut hi = f64::MIN;
        let mut max_dr: f64 = 0.0;
        let mut max_dq: f64 = 0.0;
        for _ in 0..100 {
            let t = random_tensions(&mut rng, &a);
            let qa = a.equilibrium(t);
            let qb = b.equilibrium(t);
            let ra = a.sensor_values(&qa);
            let rb = b.sensor_values(&qb);
            for k in 0..8 {
                lo = lo.min(ra[k]);
                hi = hi.max(ra[k]);
                max_dr = max_dr.max((ra[k] - rb[k]).abs());
            }
            for k in 0..6 {
                max_dq = max_dq.max((qa[k] - qb[k]).abs());
            }
        }
        println!("reading range {lo:.2}..{hi:.2} mm; seed diff: readings {max_dr:.3} mm, pose {max_dq:.3}");
        assert!(lo > 60.0 && hi < 150.0);
        assert!(max_dr < 5.0 && max_dr > 0.05);
        assert!(max_dq < 3.0 && max_dq > 0.01);
    }
}
