//! The linearisations: the learned linear coefficients of the tendon-only model against the
//! geometric model linearised two ways (eqs. 9–10), and the tension direction a sensor triple
//! is blind to.

use estimator_core::masks::MASKS;
use nalgebra::{DMatrix, SMatrix};

use super::experiments::{fit_learned, model_set, simulate_seed};
use super::rows::Learned;
use neck_host::SimError;
use neck_sim::neck::{Neck, NeckParams};

/// Learned linear coefficients of the tendon-only model vs the linearised geometric model.
pub(crate) struct Coefficients {
    /// The blob's coefficients over the sensor scales (pose units per mm of reading).
    pub(crate) learned: SMatrix<f64, 6, 4>,
    /// Pseudo-inverse of the nominal length Jacobian at the straight pose (eq. 10).
    pub(crate) pinv_nominal: SMatrix<f64, 6, 4>,
    /// ∂q/∂T·(∂l/∂T)⁻¹ along the equilibrium family, on the true neck.
    pub(crate) manifold: SMatrix<f64, 6, 4>,
}

/// The coefficients on seed 1's neck (linear, ridge, 20 poses).
pub(crate) fn coefficients(params: &NeckParams) -> Result<Coefficients, SimError> {
    let d = simulate_seed(params, 1, 1.0);
    let (buf, _) = fit_learned(&Learned::LINEAR, &d.pool, 1)?;
    let set = model_set(&buf)?;
    let model = MASKS
        .iter()
        .position(|&m| m == 0xf0)
        .ok_or_else(|| SimError::Numeric("no model masks l5..l8".into()))?;
    let c = set.model_coefficients(model);
    let scale = set.header().scale;
    let mut learned = SMatrix::<f64, 6, 4>::zeros();
    for s in 0..4 {
        let row = c
            .get(1 + s)
            .ok_or_else(|| SimError::Numeric("short model".into()))?;
        for dof in 0..6 {
            learned[(dof, s)] = f64::from(row[dof]) / f64::from(scale[s]);
        }
    }
    // Eq. 10: pseudo-inverse of the nominal length Jacobian of the 4 tendons at the straight
    // pose (4 lengths cannot determine 6 DoF: minimum-norm inverse, as the paper's 6×4 matrix).
    let g = d.neck.nominal_geometry();
    let q0 = g.rest_pose();
    let mut j = DMatrix::zeros(4, 6);
    for k in 0..6 {
        let h = 1e-4;
        let (mut qp, mut qm) = (q0, q0);
        qp[k] += h;
        qm[k] -= h;
        let (lp, lm) = (g.lengths(&qp), g.lengths(&qm));
        for i in 0..4 {
            j[(i, k)] = (lp[i] - lm[i]) / (2.0 * h);
        }
    }
    let pinv = j
        .pseudo_inverse(1e-12)
        .map_err(|e| SimError::Numeric(format!("pseudo-inverse: {e}")))?;
    let pinv_nominal = SMatrix::<f64, 6, 4>::from_fn(|r, c| pinv[(r, c)]);
    // Along the equilibrium manifold (the poses the neck can reach under tendon tension):
    // dq/dl = (dq/dT)(dl/dT)^-1 at equal mid-range tensions, on the true neck.
    let (dq, dl) = tension_jacobians(&d.neck);
    let dl4 = SMatrix::<f64, 4, 4>::from_fn(|r, c| dl[(r, c)]);
    let inv = dl4
        .try_inverse()
        .ok_or_else(|| SimError::Numeric("tendon Jacobian is singular".into()))?;
    let manifold = dq * inv;
    Ok(Coefficients {
        learned,
        pinv_nominal,
        manifold,
    })
}

/// Finite-difference Jacobians of the true pose (6×4) and of the 8 noise-free readings (8×4)
/// with respect to the 4 tendon tensions, at equal mid-range tensions.
pub(crate) fn tension_jacobians(neck: &Neck) -> (SMatrix<f64, 6, 4>, SMatrix<f64, 8, 4>) {
    let mut neck = neck.clone();
    let (lo, hi) = neck.tension_range();
    let t0 = [0.5 * (lo + hi); 4];
    let mut dq = SMatrix::<f64, 6, 4>::zeros();
    let mut dl = SMatrix::<f64, 8, 4>::zeros();
    let h = 0.5;
    for k in 0..4 {
        let (mut tp, mut tm) = (t0, t0);
        tp[k] += h;
        tm[k] -= h;
        neck.reset_warm_start();
        let qp = neck.equilibrium(tp);
        neck.reset_warm_start();
        let qm = neck.equilibrium(tm);
        let (lp, lm) = (neck.sensor_values(&qp), neck.sensor_values(&qm));
        for r in 0..6 {
            dq[(r, k)] = (qp[r] - qm[r]) / (2.0 * h);
        }
        for r in 0..8 {
            dl[(r, k)] = (lp[r] - lm[r]) / (2.0 * h);
        }
    }
    (dq, dl)
}

/// For a set of 3 sensors: the pose change along the tension direction those sensors cannot
/// see (null space of their 3×4 reading Jacobian), scaled to one standard deviation of the
/// calibration tensions (uniform over the tension range). Returns (position mm, orientation
/// deg, dominant pose component).
pub(crate) fn blind_direction(
    dq: &SMatrix<f64, 6, 4>,
    dl: &SMatrix<f64, 8, 4>,
    used: &[usize],
    t_sd: f64,
) -> (f64, f64, &'static str) {
    let a = DMatrix::from_fn(used.len(), 4, |r, c| dl[(used[r], c)]);
    let svd = a.svd(false, true);
    let Some(vt) = svd.v_t else {
        return (f64::NAN, f64::NAN, "-");
    };
    // Smallest singular direction (for 3 rows: the null space).
    let (mut best, mut sv) = (0, f64::MAX);
    for k in 0..vt.nrows() {
        if svd.singular_values[k] < sv {
            sv = svd.singular_values[k];
            best = k;
        }
    }
    let v = if vt.nrows() < 4 {
        // Complete the basis: the null vector is orthogonal to the 3 right singular vectors.
        let m = DMatrix::from_fn(4, 4, |r, c| if r < vt.nrows() { vt[(r, c)] } else { 0.0 });
        let q = m.transpose().qr().q();
        q.column(3).into_owned()
    } else {
        vt.row(best).transpose().into_owned()
    };
    let dqv: Vec<f64> = (0..6)
        .map(|r| (0..4).map(|c| dq[(r, c)] * v[c]).sum::<f64>() * t_sd)
        .collect();
    let pos = (dqv[0].powi(2) + dqv[1].powi(2) + dqv[2].powi(2)).sqrt();
    let ori = (dqv[3].powi(2) + dqv[4].powi(2) + dqv[5].powi(2)).sqrt();
    const NAMES: [&str; 6] = ["x", "y", "z", "θx", "θy", "θz"];
    // Dominant component: compare mm and deg one to one.
    let k = (0..6)
        .max_by(|&a, &b| dqv[a].abs().total_cmp(&dqv[b].abs()))
        .unwrap_or(0);
    (pos, ori, NAMES[k])
}
