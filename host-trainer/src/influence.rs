//! Calibration of the core's influence test ([`estimator_core::influence`]) from the fitted
//! stage-2 models and their leave-one-out predictions.

use estimator_core::features::N_DOF;
use estimator_core::influence::Influence;
use estimator_core::masks::{MASKS, N_SENSORS, STAGE_LEN};
use estimator_core::ModelSet;
use nalgebra::DMatrix;

/// Stage-2 models.
const N2: usize = STAGE_LEN[0];

/// Influences `Δ_g = P − A_g` from the 28 stage-2 predictions `p[m][d]`.
fn influences(p: &[[f64; N_DOF]]) -> [[f64; N_DOF]; N_SENSORS] {
    let mut all = [0.0; N_DOF];
    let mut a = [[0.0; N_DOF]; N_SENSORS];
    let mut n = [0usize; N_SENSORS];
    for (m, p) in p.iter().enumerate().take(N2) {
        for d in 0..N_DOF {
            all[d] += p[d] / N2 as f64;
        }
        for g in 0..N_SENSORS {
            if MASKS[m] & (1 << g) != 0 {
                n[g] += 1;
                for d in 0..N_DOF {
                    a[g][d] += p[d];
                }
            }
        }
    }
    std::array::from_fn(|g| std::array::from_fn(|d| all[d] - a[g][d] / n[g].max(1) as f64))
}

fn predict_all(set: &ModelSet<'_>, raw: &[f32; N_SENSORS]) -> Vec<[f64; N_DOF]> {
    let z = set.standardise(raw);
    (0..N2).map(|m| set.predict(m, &z).map(f64::from)).collect()
}

fn dot(a: &[f64; N_DOF], b: &[f64; N_DOF]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Calibrates the influence test on the calibration `rows` given.
///
/// - Directions `D[f][g] = ∂Δ_g/∂l_f`: central differences of the blob's own models (as the
///   core evaluates them) at every calibration row, ±1 % of the sensor's spread, averaged.
/// - Weights: per pose component, the inverse mean square of the leave-one-out influence
///   (each row predicted by models that did not see it), so that directions the models
///   observe poorly count little.
/// - `w[g]`: the weighted projection of `Δ_g` on `D[g][g]`, scaled to estimate a fault on `g`
///   in its own units; `sigma[g]`: RMS of that estimate over the leave-one-out rows.
/// - `threshold = k²`.
pub fn calibrate(
    set: &ModelSet<'_>,
    readings: &[[f64; N_SENSORS]],
    rows: &[usize],
    loo: &[DMatrix<f64>],
    k: f64,
) -> Influence {
    let n = rows.len().max(1);
    let scale = set.header().scale;
    let mut dir = [[[0.0f64; N_DOF]; N_SENSORS]; N_SENSORS];
    for &r in rows {
        let raw = readings[r].map(|v| v as f32);
        for f in 0..N_SENSORS {
            let eps = 0.01 * scale[f];
            let (mut up, mut dn) = (raw, raw);
            up[f] += eps;
            dn[f] -= eps;
            let du = influences(&predict_all(set, &up));
            let dd = influences(&predict_all(set, &dn));
            for g in 0..N_SENSORS {
                for d in 0..N_DOF {
                    dir[f][g][d] += (du[g][d] - dd[g][d]) / (2.0 * f64::from(eps)) / n as f64;
                }
            }
        }
    }
    let loo_delta: Vec<[[f64; N_DOF]; N_SENSORS]> = rows
        .iter()
        .map(|&r| {
            let p: Vec<[f64; N_DOF]> = (0..N2)
                .map(|m| std::array::from_fn(|d| loo[m][(r, d)]))
                .collect();
            influences(&p)
        })
        .collect();
    let mut t = Influence::inert();
    for g in 0..N_SENSORS {
        let ms: [f64; N_DOF] = std::array::from_fn(|d| {
            loo_delta.iter().map(|x| x[g][d].powi(2)).sum::<f64>() / n as f64
        });
        let floor = ms.iter().cloned().fold(0.0, f64::max) * 1e-6 + 1e-12;
        let weighted: [f64; N_DOF] = std::array::from_fn(|d| dir[g][g][d] / (ms[d] + floor));
        let den = dot(&weighted, &dir[g][g]);
        let w: [f64; N_DOF] = if den > 0.0 && den.is_finite() {
            weighted.map(|v| v / den)
        } else {
            [0.0; N_DOF]
        };
        let sigma = (loo_delta
            .iter()
            .map(|x| dot(&w, &x[g]).powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt()
            .max(1e-6 * f64::from(scale[g]));
        t.w[g] = w.map(|v| v as f32);
        t.sigma[g] = sigma as f32;
        for (sig, d) in t.signature.iter_mut().zip(&dir) {
            sig[g] = dot(&w, &d[g]) as f32;
        }
    }
    t.threshold = (k * k) as f32;
    t
}
