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
//! by seeded manufacturing offsets of all attachment points. Where a design has play
//! (`tendon_play_mm`, `sensor_play_mm`), each reading sees the length through a backlash
//! operator: it follows the length only once the length has moved more than the play from it,
//! so the same pose reads differently depending on the direction it was reached from.
//! On a sensor board ([`FrontEnd`]), every reading is in whole counts: the map above gives the
//! amplifier's input, which carries the channel's own noise and saturates softly on the
//! channel's plateau below the converter's full scale and on its floor ([`BoardChannel`]).

use nalgebra::{Matrix3, Matrix6, Rotation3, Vector3, Vector6};
use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, Normal};

mod params;
pub use params::{FrontEnd, Motion, NeckParams, SensorReadout, TendonReadout, Units};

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

/// One channel of a sensor board ([`FrontEnd`]) as this unit has it: its own plateau, floor,
/// noise and jitter (drawn at construction).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BoardChannel {
    /// Level of the soft saturation plateau (counts).
    pub plateau: f64,
    /// Level of the lower swing limit (counts).
    pub floor: f64,
    /// Width of both knees (counts).
    pub knee: f64,
    /// Sd of the noise before the amplifier's limits (counts).
    pub noise: f64,
    /// Sd of the jitter deep on the plateau (counts).
    pub jitter: f64,
}

/// `ln(1 + eˣ)` without overflow.
fn softplus(x: f64) -> f64 {
    if x > 30.0 {
        x
    } else {
        x.exp().ln_1p()
    }
}

impl BoardChannel {
    /// The analog reading `a` (counts, noise-free) as the channel delivers it before rounding:
    /// noise, the soft plateau and floor, the jitter on the plateau. Draws two normals.
    pub fn analog(&self, a: f64, rng: &mut impl Rng) -> f64 {
        let z: f64 = rand_distr::StandardNormal.sample(rng);
        let zj: f64 = rand_distr::StandardNormal.sample(rng);
        let a = a + self.noise * z;
        let k = self.knee.max(1e-9);
        let top = self.plateau - k * softplus((self.plateau - a) / k);
        let out = self.floor + k * softplus((top - self.floor) / k);
        // How deep in saturation: 0 well below the plateau, 1 well above it.
        let depth = 1.0 / (1.0 + ((self.plateau - a) / k).exp());
        out + self.jitter * depth * zj
    }

    /// The same without noise or jitter: where the amplifier puts a reading of `a` counts.
    pub fn limits(&self, a: f64) -> f64 {
        let k = self.knee.max(1e-9);
        let top = self.plateau - k * softplus((self.plateau - a) / k);
        self.floor + k * softplus((top - self.floor) / k)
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
    /// The lengths the readings last saw through the play (`None`: from rest, no history).
    play: Option<[f64; 8]>,
    /// Channels read by a sensor board ([`FrontEnd`]), `None` elsewhere.
    boards: [Option<BoardChannel>; 8],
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
                    // A sensor board in counts (its per-unit offset is drawn below).
                    TendonReadout::Board(fe) => {
                        let g = fe.counts_per_mm * s;
                        SensorMap {
                            offset: fe.rest_counts - g * rest_true[i],
                            gain: g,
                            quad: fe.quad_counts_per_mm2,
                            l_ref: rest_true[i],
                        }
                    }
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
                    SensorReadout::Board(fe) => {
                        let g = fe.counts_per_mm * rel;
                        SensorMap {
                            offset: fe.rest_counts + off * fe.counts_per_mm - g * rest_true[i],
                            gain: g,
                            quad: fe.quad_counts_per_mm2,
                            l_ref: rest_true[i],
                        }
                    }
                };
            }
        }
        // Sensor boards: every draw comes after those of the other readouts, so that necks
        // without a board draw exactly what they always drew.
        let mut boards = [None; 8];
        for (i, b) in boards.iter_mut().enumerate() {
            let fe = match (i < 4, params.tendon_readout, params.sensor_readout) {
                (true, TendonReadout::Board(fe), _) | (false, _, SensorReadout::Board(fe)) => fe,
                _ => continue,
            };
            if i < 4 {
                maps[i].offset +=
                    params.sensor_offset_std * fe.counts_per_mm * unit.sample(&mut rng);
            }
            let log_uniform = |(lo, hi): (f64, f64), u: f64| lo * (hi / lo).powf(u);
            let noise = log_uniform(fe.noise_counts, rng.gen());
            let jitter = log_uniform(fe.jitter_counts, rng.gen());
            let plateau = fe.plateau_counts + fe.plateau_std_counts * unit.sample(&mut rng);
            let floor = fe.floor_counts + rng.gen::<f64>();
            *b = Some(BoardChannel {
                plateau: plateau.min(fe.full_scale()),
                floor,
                knee: fe.knee_counts,
                noise,
                jitter,
            });
        }
        Neck {
            params,
            nominal,
            geometry,
            maps,
            warm: Vector6::zeros(),
            play: None,
            boards,
        }
    }

    /// The channels read by a sensor board, as this unit has them (`None`: another readout).
    pub fn board_channels(&self) -> &[Option<BoardChannel>; 8] {
        &self.boards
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

    /// Forget the play's history: the next reading sees the length itself (a new recording).
    pub fn reset_play(&mut self) {
        self.play = None;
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

    /// Readings as delivered: the lengths through the play (if any; the state is the last
    /// call's), Gaussian sensor noise (`reading_noise_mm`, in each sensor's units; on a sensor
    /// board the channel's own noise, plateau, floor and jitter, [`BoardChannel::analog`]),
    /// then quantisation and rails ([`Neck::units`]).
    pub fn read(&mut self, q: &Pose, rng: &mut impl Rng) -> [f64; 8] {
        let l = self.geometry.lengths(q);
        let seen = match self.play {
            Some(prev) => std::array::from_fn(|i| {
                let h = if i < 4 {
                    self.params.tendon_play_mm
                } else {
                    self.params.sensor_play_mm
                }
                .max(0.0);
                prev[i].clamp(l[i] - h, l[i] + h)
            }),
            None => l,
        };
        self.play = Some(seen);
        let mut s: [f64; 8] = std::array::from_fn(|i| self.maps[i].apply(seen[i]));
        let n = Normal::new(0.0, self.params.reading_noise_mm.max(0.0)).expect("noise std");
        let units = self.units();
        for ((v, u), b) in s.iter_mut().zip(&units).zip(&self.boards) {
            *v = match b {
                Some(b) => u.deliver(b.analog(*v, rng)),
                None => u.deliver(*v + u.per_mm * n.sample(rng)),
            };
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
            TendonReadout::Board(fe) => fe.units(),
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
            SensorReadout::Board(fe) => fe.units(),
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
mod tests;
