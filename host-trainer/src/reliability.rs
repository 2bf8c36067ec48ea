//! Minimal detectable bias of the parity check, in the sense of Baarda's reliability theory
//! (Teunissen, "Testing Theory"): the smallest bias on a sensor or a set of sensors that a test at
//! a given level detects with a given power, and the pose error it causes when it goes
//! unseen.
//!
//! The model, linearised at a pose: readings `z = f(q) + e`, `e` independent with spread
//! `σ_j` per sensor. Whitened (`W = diag(1/σ)`), the Jacobian is `A = W·∂f/∂q` (sensors ×
//! pose components). A bias `b` on the sensors of a set `S`, written in units of their
//! spreads (`W·E_S·b = E_S·β`), is partly absorbed by the best (least-squares) pose: the pose
//! moves by `Δq = A⁺·E_S·β` and what is left in the readings is `r = (I − P)·E_S·β`, `P` the
//! projection onto the column space of `A`. Per unit bias, the residual is at least the
//! smallest singular value `s` of `(I − P)·E_S` (the worst direction of bias within the set,
//! its right singular vector); a test whose level is `δ₀ = k_α + z_β` standard deviations of
//! noise above zero sees a bias whose residual is `δ₀` with power `1 − β`, so
//!
//! `MDB = δ₀ / s` (spreads), `Δq = A⁺·E_S·v·MDB`,
//!
//! with `v` the worst direction. For a single sensor `s² = 1 − h_jj`, `h_jj` the leverage
//! (diagonal of `P`): Baarda's redundancy number. A set whose bias the pose can absorb
//! entirely (`s = 0`: as many sets of readings as the pose can explain) is undetectable. The
//! same along a given direction `d` of bias (e.g. a common-mode offset of a converter
//! group): `MDB = δ₀ / |(I − P)·d|` for unit `d`.
//!
//! The pose has six components, but a neck's static shapes are a family of
//! [`SHAPE_PARAMETERS`]: with the pose free in six, the fit absorbs biases along directions
//! the neck cannot take (a pessimistic figure). Restricted to the shapes, `A` becomes `A·B`,
//! `B` the pose directions of the family at the centre ([`shape_directions`]: where the pose
//! models agree), and the pose effect `B·(A·B)⁺·E_S·β`.

use estimator_core::masks::{FIRST_STAGE, MASKS, N_MODELS, N_SENSORS};
use estimator_core::parity::{implied, Parity, PARITY_ROWS};
use estimator_core::{ModelSet, N_DOF};
use nalgebra::{DMatrix, DVector};

/// Standard-normal quantile of the power asked: a 90 % chance of detection (`z_β`, β = 0.1).
pub const Z_POWER_90: f64 = 1.281_551_565_545;

/// Singular values of the whitened Jacobian below this fraction of the largest are pose
/// directions the readings do not see (they absorb no bias).
pub const RANK_TOLERANCE: f64 = 1e-6;

/// A linearised parity model: the whitened Jacobian and its decomposition.
#[derive(Clone, Debug)]
pub struct Linearised {
    /// `W·∂f/∂q`: sensors × pose components, in spreads per pose unit.
    pub a: DMatrix<f64>,
    /// Orthonormal basis (sensors × rank) of the column space of `a`.
    basis: DMatrix<f64>,
    /// Pseudo-inverse of `a` (pose components × sensors).
    pinv: DMatrix<f64>,
    /// Singular values of `a`, largest first.
    pub singular_values: Vec<f64>,
}

/// The minimal detectable bias of one set of sensors, or of one direction of bias.
#[derive(Clone, Debug, PartialEq)]
pub struct Mdb {
    /// The bias at the detection limit per sensor, in spreads (0 outside the set): the worst
    /// direction within the set scaled to the MDB.
    pub bias: Vec<f64>,
    /// The residual per unit bias (`s` above): 1 for a sensor no pose can explain, 0 for
    /// a set the pose absorbs.
    pub redundancy: f64,
    /// The pose change that absorbs that bias (pose units of the Jacobian).
    pub pose: Vec<f64>,
}

impl Mdb {
    /// The largest bias of one sensor at the detection limit, in spreads.
    pub fn largest(&self) -> f64 {
        self.bias.iter().fold(0.0, |m, b| m.max(b.abs()))
    }
}

impl Linearised {
    /// Linearises the whitened Jacobian `a` (sensors × pose components).
    pub fn new(a: DMatrix<f64>) -> Self {
        let svd = a.clone().svd(true, true);
        let top = svd.singular_values.max();
        let (u, v_t) = (
            svd.u.as_ref().expect("asked for U"),
            svd.v_t.as_ref().expect("asked for V^T"),
        );
        let keep: Vec<usize> = (0..svd.singular_values.len())
            .filter(|&i| top > 0.0 && svd.singular_values[i] > RANK_TOLERANCE * top)
            .collect();
        let basis = DMatrix::from_columns(&keep.iter().map(|&i| u.column(i)).collect::<Vec<_>>());
        let mut pinv = DMatrix::zeros(a.ncols(), a.nrows());
        for &i in &keep {
            pinv += v_t.row(i).transpose() * u.column(i).transpose() / svd.singular_values[i];
        }
        let mut singular_values: Vec<f64> = svd.singular_values.iter().copied().collect();
        singular_values.sort_by(|x, y| y.total_cmp(x));
        Linearised {
            a,
            basis: if keep.is_empty() {
                DMatrix::zeros(0, 0)
            } else {
                basis
            },
            pinv,
            singular_values,
        }
    }

    /// Number of sensors.
    pub fn sensors(&self) -> usize {
        self.a.nrows()
    }

    /// Number of pose directions the readings see (the rank of `a`).
    pub fn rank(&self) -> usize {
        self.basis.ncols()
    }

    /// `(I − P)·m`: what of the whitened readings `m` no pose explains.
    fn unexplained(&self, m: &DMatrix<f64>) -> DMatrix<f64> {
        if self.rank() == 0 {
            return m.clone();
        }
        m - &self.basis * (self.basis.transpose() * m)
    }

    /// `|(I − P)·d|`: how much of the whitened bias `d` (spreads per sensor) no pose absorbs.
    pub fn residual_norm(&self, d: &[f64]) -> f64 {
        if d.len() != self.sensors() {
            return 0.0;
        }
        self.unexplained(&DMatrix::from_column_slice(d.len(), 1, d))
            .norm()
    }

    /// The minimal detectable bias of the sensors `set` (0-based) at detection level `delta`
    /// (`k_α + z_β`, in spreads); `None` when the pose absorbs a bias of the set entirely.
    pub fn mdb(&self, set: &[usize], delta: f64) -> Option<Mdb> {
        let n = self.sensors();
        let mut e = DMatrix::zeros(n, set.len());
        for (c, &j) in set.iter().enumerate() {
            e[(j, c)] = 1.0;
        }
        let svd = self.unexplained(&e).svd(false, true);
        let v_t = svd.v_t.as_ref().expect("asked for V^T");
        let (i, &s) = svd
            .singular_values
            .iter()
            .enumerate()
            .min_by(|x, y| x.1.total_cmp(y.1))?;
        // Fewer rows than the set: the thin SVD leaves a null direction out.
        let s = if svd.singular_values.len() < set.len() {
            0.0
        } else {
            s
        };
        if s <= RANK_TOLERANCE {
            return None;
        }
        let dir = v_t.row(i).transpose();
        Some(self.at_limit(&(e * dir), s, delta))
    }

    /// The minimal detectable bias along the direction `d` of whitened bias (spreads per
    /// sensor, any length); `None` when the pose absorbs it entirely.
    pub fn mdb_along(&self, d: &[f64], delta: f64) -> Option<Mdb> {
        let d = DVector::from_column_slice(d);
        let norm = d.norm();
        if norm <= 0.0 || d.len() != self.sensors() {
            return None;
        }
        let unit = d / norm;
        let s = self
            .unexplained(&DMatrix::from_column_slice(unit.len(), 1, unit.as_slice()))
            .norm();
        if s <= RANK_TOLERANCE {
            return None;
        }
        Some(self.at_limit(&unit, s, delta))
    }

    /// The bias `unit·delta/s` and the pose that absorbs it.
    fn at_limit(&self, unit: &DVector<f64>, s: f64, delta: f64) -> Mdb {
        // The sign of a singular vector is arbitrary: its largest component positive.
        let largest = unit
            .iter()
            .fold(0.0f64, |m, &v| if v.abs() > m.abs() { v } else { m });
        let sign = if largest < 0.0 { -1.0 } else { 1.0 };
        let bias = unit * (sign * delta / s);
        let pose = &self.pinv * &bias;
        Mdb {
            bias: bias.iter().copied().collect(),
            redundancy: s,
            pose: pose.iter().copied().collect(),
        }
    }
}

/// Step of the central differences on the forward model, in calibration standard deviations
/// of each pose component (the model is quadratic: any step is exact up to rounding; a large
/// one keeps the f32 rounding of the model small against the difference).
pub const JACOBIAN_STEP: f64 = 0.1;

/// The blob's parity check linearised at pose `q` (mm, deg): the Jacobian of the forward
/// model (standardised readings per mm and per degree), whitened by the residual spreads of
/// the first stage (the sub-ensembles that exclude the fewest sensors: the smallest spreads
/// the check uses). Also the spreads (standardised units) it was whitened by.
pub fn parity_at(
    parity: &Parity,
    rows: &[[f32; N_DOF]; PARITY_ROWS],
    q: &[f64; N_DOF],
) -> (Linearised, [f64; N_SENSORS]) {
    let sigma = parity.sigma_of(FIRST_STAGE).map(f64::from);
    let step: Vec<f64> = parity
        .pose_inv_scale
        .iter()
        .map(|&s| JACOBIAN_STEP / f64::from(s))
        .collect();
    let f = |q: &[f64]| {
        let q: [f32; N_DOF] = std::array::from_fn(|d| q[d] as f32);
        implied(rows, parity, &q).map(f64::from).to_vec()
    };
    let j = jacobian(f, q, &step);
    let a = DMatrix::from_fn(N_SENSORS, N_DOF, |i, d| j[(i, d)] / sigma[i]);
    (Linearised::new(a), sigma)
}

/// Shape parameters of a neck: its four tendons' tensions set its static pose, so the
/// calibration poses (and the readings) lie on a four-dimensional family inside the six pose
/// components.
pub const SHAPE_PARAMETERS: usize = 4;

/// The reading directions of the neck's shapes at one set of readings: those along which
/// the pose models agree. Every model was fitted on the calibration poses, so along the
/// family they share it predicts the same pose change; off it they disagree (what the paper's
/// variance test detects). Given each model's Jacobian (pose components × sensors, pose in
/// calibration sds), the directions are the right singular vectors of the stacked
/// disagreements `G_m − Ḡ` of the `dims` smallest singular values. Returns an orthonormal
/// basis (sensors × `dims`), the mean Jacobian `Ḡ`, and every singular value, smallest first.
pub fn shape_directions(
    jacobians: &[DMatrix<f64>],
    dims: usize,
) -> Option<(DMatrix<f64>, DMatrix<f64>, Vec<f64>)> {
    let first = jacobians.first()?;
    let (p, n) = first.shape();
    let mut mean = DMatrix::zeros(p, n);
    for g in jacobians {
        mean += g;
    }
    mean /= jacobians.len() as f64;
    let mut d = DMatrix::zeros(p * jacobians.len(), n);
    for (m, g) in jacobians.iter().enumerate() {
        d.view_mut((m * p, 0), (p, n)).copy_from(&(g - &mean));
    }
    let svd = d.svd(false, true);
    let v_t = svd.v_t.as_ref()?;
    let mut order: Vec<usize> = (0..svd.singular_values.len()).collect();
    order.sort_by(|&a, &b| svd.singular_values[a].total_cmp(&svd.singular_values[b]));
    if order.len() < n || dims > n {
        return None;
    }
    let basis = DMatrix::from_columns(
        &order[..dims]
            .iter()
            .map(|&i| v_t.row(i).transpose())
            .collect::<Vec<_>>(),
    );
    let values = order.iter().map(|&i| svd.singular_values[i]).collect();
    Some((basis, mean, values))
}

/// The parity check linearised at one pose, with the pose on the neck's shapes.
pub struct OnShapes {
    /// The whitened Jacobian along the shape directions (sensors × [`SHAPE_PARAMETERS`]).
    pub lin: Linearised,
    /// The shapes' pose directions (mm|deg per unit; pose components × shapes).
    pub pose_directions: DMatrix<f64>,
    /// The singular values of the pose models' disagreement, smallest first.
    pub agreement: Vec<f64>,
    /// Number of pose models compared.
    pub models: usize,
}

/// The blob's parity check at pose `q` (mm, deg) with the pose restricted to the neck's
/// shapes: the stage-2 pose models' Jacobians at the readings `q` implies give the shape
/// directions ([`shape_directions`]); `free` is the whitened Jacobian of all six pose
/// components at `q` ([`parity_at`]).
pub fn on_shapes(set: &ModelSet<'_>, q: &[f64; N_DOF], free: &Linearised) -> Option<OnShapes> {
    let (parity, rows) = set.parity()?;
    let pose: [f32; N_DOF] = q.map(|v| v as f32);
    let z0: Vec<f64> = implied(rows, parity, &pose).map(f64::from).to_vec();
    let models: Vec<DMatrix<f64>> = (0..N_MODELS)
        .filter(|&m| MASKS[m].count_ones() == u32::from(FIRST_STAGE))
        .map(|m| {
            let g = |z: &[f64]| {
                let z: [f32; N_SENSORS] = std::array::from_fn(|j| z[j] as f32);
                set.predict(m, &z)
                    .iter()
                    .zip(&parity.pose_inv_scale)
                    .map(|(&q, &s)| f64::from(q) * f64::from(s))
                    .collect()
            };
            jacobian(g, &z0, &[JACOBIAN_STEP; N_SENSORS])
        })
        .collect();
    let (tz, mean, agreement) = shape_directions(&models, SHAPE_PARAMETERS)?;
    let g = &mean * &tz;
    let b = DMatrix::from_fn(N_DOF, SHAPE_PARAMETERS, |d, k| {
        g[(d, k)] / f64::from(parity.pose_inv_scale[d])
    });
    Some(OnShapes {
        lin: Linearised::new(&free.a * &b),
        pose_directions: b,
        agreement,
        models: models.len(),
    })
}

/// The poses the spread of the calibration is judged at: the centre moved by ± one
/// calibration sd of the readings along each shape direction (`2 ×` [`SHAPE_PARAMETERS`]).
pub fn spread_poses(centre: &[f64; N_DOF], shapes: &OnShapes) -> Vec<[f64; N_DOF]> {
    let b = &shapes.pose_directions;
    (0..b.ncols())
        .flat_map(|k| [-1.0, 1.0].map(|s| std::array::from_fn(|d| centre[d] + s * b[(d, k)])))
        .collect()
}

/// The Jacobian of `f` at `q` by central differences of step `step[d]` per component
/// (exact for a quadratic `f` up to rounding): outputs × inputs.
pub fn jacobian(f: impl Fn(&[f64]) -> Vec<f64>, q: &[f64], step: &[f64]) -> DMatrix<f64> {
    let n = f(q).len();
    let mut j = DMatrix::zeros(n, q.len());
    for d in 0..q.len() {
        let (mut hi, mut lo) = (q.to_vec(), q.to_vec());
        hi[d] += step[d];
        lo[d] -= step[d];
        let (fh, fl) = (f(&hi), f(&lo));
        for i in 0..n {
            j[(i, d)] = (fh[i] - fl[i]) / (2.0 * step[d]);
        }
    }
    j
}

/// Why a blob has no minimal detectable bias.
#[derive(Clone, Copy, Debug, PartialEq, Eq, thiserror::Error)]
pub enum NoParityCheck {
    /// The blob carries no forward model.
    #[error("the blob has no forward model")]
    Missing,
    /// The forward model's detection level was not calibrated: the check never fires.
    #[error("the parity check is not calibrated (it never fires)")]
    Uncalibrated,
}

/// A blob's parity check linearised at its calibration centre, with the level a bias must
/// reach to be seen with 90 % power.
pub struct AtCentre {
    /// The calibration centre (mm, deg).
    pub centre: [f64; N_DOF],
    /// The whitened Jacobian there, the pose free in its six components ([`parity_at`]).
    pub free: Linearised,
    /// The residual spreads it is whitened by (standardised units).
    pub sigma: [f64; N_SENSORS],
    /// The check's own threshold, in spreads.
    pub level: f64,
    /// `level + z_β` for 90 % power ([`Z_POWER_90`]): the MDB's `δ₀`.
    pub delta: f64,
}

/// The parity check of `set` at its calibration centre.
pub fn at_centre(set: &ModelSet<'_>) -> Result<AtCentre, NoParityCheck> {
    let (parity, rows) = set.parity().ok_or(NoParityCheck::Missing)?;
    if !(parity.valid() && parity.level < f32::MAX) {
        return Err(NoParityCheck::Uncalibrated);
    }
    let centre = parity.pose_offset.map(f64::from);
    let (free, sigma) = parity_at(parity, rows, &centre);
    let level = f64::from(parity.level);
    Ok(AtCentre {
        centre,
        free,
        sigma,
        level,
        delta: level + Z_POWER_90,
    })
}

/// What a layout lets the parity check see, at the calibration centre with the pose on the
/// neck's shapes (free in six where the shapes cannot be found: a larger, pessimistic MDB).
pub struct Layout {
    /// The whitened Jacobian.
    pub lin: Linearised,
    /// Reading units per spread of each sensor (its residual spread times the blob's
    /// standardisation scale).
    pub spread: [f64; N_SENSORS],
    /// The residual spreads in standardised units (standard deviations of each channel).
    pub sigma: [f64; N_SENSORS],
    /// `δ₀`: the check's level plus `z_β` for 90 % power.
    pub delta: f64,
}

impl Layout {
    /// The layout of `set`'s parity check.
    pub fn of(set: &ModelSet<'_>) -> Result<Layout, NoParityCheck> {
        let c = at_centre(set)?;
        let scale = set.header().scale;
        let lin = on_shapes(set, &c.centre, &c.free).map_or(c.free, |s| s.lin);
        Ok(Layout {
            lin,
            spread: std::array::from_fn(|j| c.sigma[j] * f64::from(scale[j])),
            sigma: c.sigma,
            delta: c.delta,
        })
    }

    /// Each sensor's minimal detectable bias in standard deviations of its channel over the
    /// calibration (the blob's standardisation, the unit of `sweep --data`); `None` where the
    /// pose absorbs a bias of the sensor.
    pub fn sensor_mdb_sd(&self) -> [Option<f64>; N_SENSORS] {
        std::array::from_fn(|j| {
            self.lin
                .mdb(&[j], self.delta)
                .map(|m| m.bias[j].abs() * self.sigma[j])
        })
    }

    /// A bias `b` (reading units per sensor) in minimal detectable biases along its own
    /// direction: `|(I − P)·W·b| / δ₀`. From 1, the check at its level sees it with at least
    /// 90 % power; below, no test at that false-alarm rate reliably can.
    pub fn size_in_mdb(&self, b: &[f64; N_SENSORS]) -> f64 {
        let d: Vec<f64> = b.iter().zip(&self.spread).map(|(b, s)| b / s).collect();
        self.lin.residual_norm(&d) / self.delta
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const DELTA: f64 = 4.0;

    /// Three sensors read one coordinate: `z_j = x + e_j`, σ = (1, 1, 2).
    fn three_on_one() -> Linearised {
        let sigma = [1.0, 1.0, 2.0];
        let j = jacobian(|q| vec![q[0]; 3], &[5.0], &[0.5]);
        Linearised::new(DMatrix::from_fn(3, 1, |i, c| j[(i, c)] / sigma[i]))
    }

    #[test]
    fn three_sensors_on_one_coordinate_by_hand() {
        let l = three_on_one();
        assert_eq!(l.rank(), 1);
        // Whitened column a = (1, 1, 1/2), |a|² = 9/4: leverages 4/9, 4/9, 1/9.
        // Redundancy numbers 5/9, 5/9, 8/9: MDB = δ₀/√r spreads.
        let m = l.mdb(&[0], DELTA).unwrap();
        assert!((m.redundancy - (5.0f64 / 9.0).sqrt()).abs() < 1e-12);
        assert!((m.largest() - DELTA / (5.0f64 / 9.0).sqrt()).abs() < 1e-9);
        // The pose absorbs a⁺·e₁·b = (a₁/|a|²)·b = (4/9)·b.
        assert!((m.pose[0].abs() - 4.0 / 9.0 * m.largest()).abs() < 1e-9);
        assert!(m.bias[0] > 0.0, "the largest component positive");
        let m3 = l.mdb(&[2], DELTA).unwrap();
        assert!((m3.largest() - DELTA / (8.0f64 / 9.0).sqrt()).abs() < 1e-9);
        // The pose moves by a₃/|a|² = 2/9 per spread of bias.
        assert!((m3.pose[0].abs() - 2.0 / 9.0 * m3.largest()).abs() < 1e-9);
    }

    #[test]
    fn a_pair_of_three_on_one_coordinate() {
        let l = three_on_one();
        // (I − P)·E_{12}: P = a·aᵀ/|a|². Its Gram matrix is I − (4/9)·[[1,1],[1,1]], with
        // eigenvalues 1 (along (1,−1)) and 1 − 8/9 = 1/9 (along (1,1)): the same bias on both
        // looks like the pose, s = 1/3.
        let m = l.mdb(&[0, 1], DELTA).unwrap();
        assert!((m.redundancy - 1.0 / 3.0).abs() < 1e-12);
        assert!((m.bias[0] - m.bias[1]).abs() < 1e-9 && m.bias[2] == 0.0);
        assert!((m.largest() - DELTA * 3.0 / 2.0f64.sqrt()).abs() < 1e-9);
        // The common-mode direction, asked for: the same.
        let c = l.mdb_along(&[1.0, 1.0, 0.0], DELTA).unwrap();
        assert!((c.redundancy - 1.0 / 3.0).abs() < 1e-12);
        // The opposite one moves the pose not at all, and is fully seen.
        let o = l.mdb_along(&[1.0, -1.0, 0.0], DELTA).unwrap();
        assert!((o.redundancy - 1.0).abs() < 1e-12 && o.pose[0].abs() < 1e-12);
    }

    #[test]
    fn a_bias_on_every_sensor_is_undetectable() {
        let l = three_on_one();
        assert!(l.mdb(&[0, 1, 2], DELTA).is_none());
        // A sensor alone on its coordinate: whatever it reads, the pose explains it.
        let two = Linearised::new(DMatrix::from_row_slice(
            3,
            2,
            &[1.0, 0.0, 1.0, 0.0, 0.0, 1.0],
        ));
        assert_eq!(two.rank(), 2);
        assert!(two.mdb(&[2], DELTA).is_none());
        // The other two check each other: r = 1/2.
        let m = two.mdb(&[0], DELTA).unwrap();
        assert!((m.redundancy - 0.5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn directions_the_readings_do_not_see_absorb_nothing() {
        // A second pose component no sensor reads: rank 1, the same MDB as before.
        let l = Linearised::new(DMatrix::from_row_slice(
            3,
            2,
            &[1.0, 0.0, 1.0, 0.0, 0.5, 0.0],
        ));
        assert_eq!(l.rank(), 1);
        let m = l.mdb(&[0], DELTA).unwrap();
        assert!((m.redundancy - (5.0f64 / 9.0).sqrt()).abs() < 1e-12);
        assert_eq!(m.pose[1], 0.0);
    }

    #[test]
    fn the_models_agree_along_the_shapes_and_nowhere_else() {
        // Three readings, one shape direction t = (1, 1, 0)/√2: every model maps it to the
        // same pose change (2), and disagrees along the other two directions.
        let g = |a: f64, b: f64| {
            // g·(1,1,0) = 2 for every a, b: columns (1 + a, 1 − a, b).
            DMatrix::from_row_slice(1, 3, &[1.0 + a, 1.0 - a, b])
        };
        let models = [g(0.3, 1.0), g(-0.2, 0.5), g(0.1, -1.0)];
        let (basis, mean, values) = shape_directions(&models, 1).unwrap();
        let t = basis.column(0);
        assert!((t[0].abs() - 0.5f64.sqrt()).abs() < 1e-12 && (t[0] - t[1]).abs() < 1e-12);
        assert!(t[2].abs() < 1e-12);
        assert!(values[0] < 1e-12 && values[1] > 0.1);
        assert!(((&mean * t)[0].abs() - 2.0 * 0.5f64.sqrt()).abs() < 1e-12);
    }

    #[test]
    fn a_bias_at_its_minimal_detectable_size_is_one_mdb() {
        // Eight sensors on one coordinate, spreads of 0.5 reading units: a bias of one sensor
        // at its MDB, in reading units, is 1 MDB along its own direction; twice it, 2; the
        // same bias on all eight is absorbed by the pose (0).
        let lin = Linearised::new(DMatrix::from_element(N_SENSORS, 1, 1.0));
        let layout = Layout {
            lin,
            spread: [0.5; N_SENSORS],
            sigma: [1.0; N_SENSORS],
            delta: DELTA,
        };
        let m = layout.lin.mdb(&[3], DELTA).unwrap();
        let mut b = [0.0; N_SENSORS];
        b[3] = m.bias[3] * 0.5;
        assert!((layout.size_in_mdb(&b) - 1.0).abs() < 1e-9);
        b[3] *= 2.0;
        assert!((layout.size_in_mdb(&b) - 2.0).abs() < 1e-9);
        assert!(layout.size_in_mdb(&[1.0; N_SENSORS]) < 1e-9);
        // The MDB of one sensor in channel sds: its bias in spreads times σ.
        assert_eq!(layout.sensor_mdb_sd()[3], Some(m.bias[3]));
    }

    #[test]
    fn central_differences_are_exact_on_a_quadratic() {
        let j = jacobian(
            |q| vec![q[0] * q[0] + 3.0 * q[1], q[0] * q[1]],
            &[2.0, -1.0],
            &[0.7, 0.3],
        );
        let want = [4.0, 3.0, -1.0, 2.0];
        for (got, want) in j.transpose().iter().zip(want) {
            assert!((got - want).abs() < 1e-12, "{j}");
        }
    }
}
