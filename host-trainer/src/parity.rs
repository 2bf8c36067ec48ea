//! Calibration of the parity check ([`estimator_core::parity`]): the forward model from pose
//! to standardised readings, and the spread of its residuals given the pose of each stage's
//! sub-ensembles on poses they were not fitted on.

use estimator_core::blob::n_model_coefficients;
use estimator_core::features::{features, ModelKind, N_DOF};
use estimator_core::influence::EXCLUSION_COEFFICIENTS;
use estimator_core::masks::{MASKS, N_MODELS, N_SENSORS, N_STAGES};
use estimator_core::parity::{Parity, PARITY_FEATURES, PARITY_ROWS};
use estimator_core::Influence;
use neck_io::Calibration;

use crate::quantile::student_t_upper;
use crate::train::{TrainOptions, Trained};
use nalgebra::{DMatrix, DVector};

/// Ridge penalties tried for the forward model (on the standardised pose's features but the
/// intercept), the one with the smallest leave-one-out error kept per sensor.
const LAMBDAS: [f64; 9] = [1e-6, 1e-5, 1e-4, 1e-3, 1e-2, 1e-1, 1.0, 10.0, 100.0];

/// What the calibration needs from a fit.
pub struct Inputs<'a> {
    /// Standardised readings per calibration row.
    pub z: &'a [[f32; N_SENSORS]],
    /// Tracked poses per row (mm, deg).
    pub poses: &'a [[f64; N_DOF]],
    /// Sensors at their rails per row (bits).
    pub railed: &'a [u8],
    /// Per model, whether it was fitted on each row.
    pub fitted_on: &'a [Vec<bool>],
    /// Leave-one-out predictions of every model on every row.
    pub loo: &'a [DMatrix<f64>],
    /// Per-test false-alarm rate.
    pub false_alarm_rate: f64,
    /// The influence test's calibration, whose extrapolation scale widens the check at run
    /// time ([`estimator_core::Influence::scale_of`]).
    pub influence: &'a Influence,
}

/// Calibrates the parity check of a fit whose influence test is calibrated, and appends its
/// forward model to the blob's coefficients.
pub fn attach(
    trained: &mut Trained,
    z: &[[f32; N_SENSORS]],
    calib: &Calibration,
    railed: &[u8],
    fitted_on: &[Vec<bool>],
    opts: &TrainOptions,
) {
    let (parity, forward) = calibrate(&Inputs {
        z,
        poses: &calib.poses,
        railed,
        fitted_on,
        loo: &trained.loo,
        false_alarm_rate: opts.false_alarm_rate,
        influence: &trained.header.influence,
    });
    trained.header.parity = parity;
    // After the models' coefficients and the influence tables, whatever stood there before.
    let kind = trained.header.kind;
    trained
        .coefficients
        .truncate(n_model_coefficients(kind) + EXCLUSION_COEFFICIENTS);
    trained.coefficients.extend(forward);
}

/// The parity check's calibration and its forward model's rows (blob order).
pub fn calibrate(inp: &Inputs<'_>) -> (Parity, Vec<f32>) {
    let n = inp.poses.len();
    // The pose the forward model reads is the one the ensemble predicts, not the tracked
    // one: the check compares sub-ensemble poses with readings, so the tracking system's
    // noise and the models' systematic errors must not count as faults. On each row, the
    // mean of the leave-one-out predictions of the stage-2 models fitted on it.
    let latent: Vec<[f64; N_DOF]> = (0..n)
        .map(|r| {
            let members: Vec<usize> = (0..N_MODELS)
                .filter(|&i| MASKS[i].count_ones() == 2 && inp.fitted_on[i][r])
                .collect();
            std::array::from_fn(|d| {
                if members.is_empty() {
                    inp.poses[r][d]
                } else {
                    members.iter().map(|&i| inp.loo[i][(r, d)]).sum::<f64>() / members.len() as f64
                }
            })
        })
        .collect();
    let (offset, scale) = pose_standardisation(&latent);
    let u: Vec<[f32; N_DOF]> = latent
        .iter()
        .map(|q| std::array::from_fn(|d| ((q[d] - offset[d]) / scale[d]) as f32))
        .collect();
    let phi = design(&u);
    // Per sensor: the rows it is not railed on, the penalty, and the fit on all of them.
    let mut coef = DMatrix::<f64>::zeros(PARITY_FEATURES, N_SENSORS);
    let mut rows_of = Vec::with_capacity(N_SENSORS);
    let mut lambda = [0.0; N_SENSORS];
    for (j, lambda) in lambda.iter_mut().enumerate() {
        let rows: Vec<usize> = (0..n).filter(|&r| inp.railed[r] & (1 << j) == 0).collect();
        let x = phi.select_rows(&rows);
        let y = DVector::from_iterator(rows.len(), rows.iter().map(|&r| f64::from(inp.z[r][j])));
        *lambda = best_lambda(&x, &y);
        coef.set_column(j, &ridge(&x, &y, *lambda));
        rows_of.push(rows);
    }
    // Residuals of every stage's sub-ensembles, each row predicted by a forward model and by
    // pose models that did not see it.
    let mut sq = [[0.0f64; N_SENSORS]; N_STAGES];
    let mut count = [[0usize; N_SENSORS]; N_STAGES];
    // Every residual, per stage and sensor, for the tails below.
    let mut all: Vec<Vec<Vec<f64>>> = vec![vec![Vec::new(); N_SENSORS]; N_STAGES];
    for r in 0..n {
        let loo_fit: Vec<DVector<f64>> = (0..N_SENSORS)
            .map(|j| {
                let rows: Vec<usize> = rows_of[j].iter().copied().filter(|&i| i != r).collect();
                let y = DVector::from_iterator(
                    rows.len(),
                    rows.iter().map(|&i| f64::from(inp.z[i][j])),
                );
                ridge(&phi.select_rows(&rows), &y, lambda[j])
            })
            .collect();
        for h in 1u16..256 {
            let h = h as u8;
            let m = h.count_ones() as usize + 1;
            if !(2..=5).contains(&m) {
                continue;
            }
            let members: Vec<usize> = (0..N_MODELS)
                .filter(|&i| MASKS[i].count_ones() as usize == m && MASKS[i] & h == h)
                .collect();
            if members.iter().any(|&i| !inp.fitted_on[i][r]) {
                continue;
            }
            let pose: [f32; N_DOF] = std::array::from_fn(|d| {
                (members.iter().map(|&i| inp.loo[i][(r, d)]).sum::<f64>() / members.len() as f64)
                    as f32
            });
            // In units of the spread the core allows at this pose: the calibration's edges,
            // where a left-out pose extrapolates, are what the run-time scale widens for.
            let widen = f64::from(inp.influence.scale_of(&pose)).sqrt();
            let q: [f32; N_DOF] =
                std::array::from_fn(|d| ((f64::from(pose[d]) - offset[d]) / scale[d]) as f32);
            let f = feature_row(&q);
            for j in 0..N_SENSORS {
                if h & (1 << j) != 0 || inp.railed[r] & (1 << j) != 0 {
                    continue;
                }
                let e = (f64::from(inp.z[r][j]) - f.dot(&loo_fit[j])) / widen;
                all[m - 2][j].push(e);
                sq[m - 2][j] += e * e;
                count[m - 2][j] += 1;
            }
        }
    }
    let sigma: [[f32; N_SENSORS]; N_STAGES] = std::array::from_fn(|s| {
        std::array::from_fn(|j| {
            let rms = (sq[s][j] / count[s][j].max(1) as f64).sqrt();
            // A sensor never checked at a stage (railed throughout) keeps a harmless spread.
            if rms.is_finite() && rms > 1e-6 {
                rms as f32
            } else {
                1.0
            }
        })
    });
    // The tails: the residuals of every stage and sensor in units of their spread, pooled.
    let mut m2 = 0.0;
    let mut m4 = 0.0;
    let mut k = 0usize;
    for (s, per_sensor) in all.iter().enumerate() {
        for (j, v) in per_sensor.iter().enumerate() {
            let sd = f64::from(sigma[s][j]);
            for e in v {
                let x = (e / sd).powi(2);
                m2 += x;
                m4 += x * x;
                k += 1;
            }
        }
    }
    let kurtosis = if k > 0 && m2 > 0.0 {
        m4 * k as f64 / (m2 * m2)
    } else {
        3.0
    };
    let parity = Parity {
        pose_offset: offset.map(|v| v as f32),
        pose_inv_scale: scale.map(|v| (1.0 / v) as f32),
        sigma,
        level: level(inp.false_alarm_rate, n, kurtosis) as f32,
    };
    (parity, blob_rows(&coef))
}

/// Fewest degrees of freedom of the tail model: below 4 its kurtosis does not exist.
const MIN_DOF: f64 = 4.2;

/// The detection level in residual spreads at a two-sided false-alarm rate: the quantile of
/// a Student t scaled to unit variance. Its degrees of freedom match the pooled kurtosis of
/// the calibration's residuals (`3 + 6/(ν − 4)`: the residuals are heavier-tailed than a
/// normal where the models' error varies over the workspace, as on real sensors), and are at
/// most `n − 1` for a spread estimated from `n` calibration poses.
pub fn level(false_alarm_rate: f64, n: usize, kurtosis: f64) -> f64 {
    let from_tails = if kurtosis > 3.0 {
        4.0 + 6.0 / (kurtosis - 3.0)
    } else {
        f64::INFINITY
    };
    let nu = from_tails.min((n.max(2) - 1) as f64).max(MIN_DOF);
    student_t_upper(false_alarm_rate / 2.0, nu) / (nu / (nu - 2.0)).sqrt()
}

fn pose_standardisation(poses: &[[f64; N_DOF]]) -> ([f64; N_DOF], [f64; N_DOF]) {
    let n = poses.len().max(1) as f64;
    let mean: [f64; N_DOF] = std::array::from_fn(|d| poses.iter().map(|q| q[d]).sum::<f64>() / n);
    let sd = std::array::from_fn(|d| {
        let v = poses.iter().map(|q| (q[d] - mean[d]).powi(2)).sum::<f64>() / n;
        let s = v.sqrt();
        if s.is_finite() && s > 1e-9 {
            s
        } else {
            1.0
        }
    });
    (mean, sd)
}

fn feature_row(u: &[f32; N_DOF]) -> DVector<f64> {
    let mut out = [0f32; PARITY_FEATURES];
    features(ModelKind::Quadratic, u, &mut out);
    DVector::from_iterator(PARITY_FEATURES, out.iter().map(|&v| f64::from(v)))
}

fn design(u: &[[f32; N_DOF]]) -> DMatrix<f64> {
    let mut x = DMatrix::zeros(u.len(), PARITY_FEATURES);
    for (r, u) in u.iter().enumerate() {
        x.set_row(r, &feature_row(u).transpose());
    }
    x
}

/// Ridge solution with every coefficient but the intercept penalised.
fn ridge(x: &DMatrix<f64>, y: &DVector<f64>, lambda: f64) -> DVector<f64> {
    let mut a = x.transpose() * x;
    for i in 1..a.nrows() {
        a[(i, i)] += lambda;
    }
    a[(0, 0)] += 1e-12;
    let b = x.transpose() * y;
    a.clone()
        .cholesky()
        .map(|c| c.solve(&b))
        .or_else(|| a.lu().solve(&b))
        .unwrap_or_else(|| DVector::zeros(x.ncols()))
}

/// The penalty of smallest closed-form leave-one-out error.
fn best_lambda(x: &DMatrix<f64>, y: &DVector<f64>) -> f64 {
    let mut best = (f64::INFINITY, LAMBDAS[LAMBDAS.len() - 1]);
    for &l in &LAMBDAS {
        let mut a = x.transpose() * x;
        for i in 1..a.nrows() {
            a[(i, i)] += l;
        }
        a[(0, 0)] += 1e-12;
        let Some(inv) = a.try_inverse() else { continue };
        let hat_diag = (x * &inv).component_mul(x).column_sum();
        let fit = x * (&inv * (x.transpose() * y));
        let press: f64 = (0..x.nrows())
            .map(|i| ((y[i] - fit[i]) / (1.0 - hat_diag[i]).max(1e-9)).powi(2))
            .sum();
        if press < best.0 {
            best = (press, l);
        }
    }
    best.1
}

/// The forward model in blob order: sensors `l1..l6` as the six outputs of the first block
/// of rows, `l7, l8` (and four zeros) of the second.
fn blob_rows(coef: &DMatrix<f64>) -> Vec<f32> {
    let mut out = Vec::with_capacity(PARITY_ROWS * N_DOF);
    for block in 0..2 {
        for f in 0..PARITY_FEATURES {
            for o in 0..N_DOF {
                let j = block * N_DOF + o;
                out.push(if j < N_SENSORS {
                    coef[(f, j)] as f32
                } else {
                    0.0
                });
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::quantile::normal_quantile_upper;

    #[test]
    fn the_level_grows_with_heavy_tails_and_small_calibrations() {
        let normal = level(1e-6, 1_000_000, 3.0);
        assert!((normal - normal_quantile_upper(5e-7)).abs() < 0.01);
        assert!(level(1e-6, 200, 3.0) > normal);
        assert!(level(1e-6, 20, 3.0) > level(1e-6, 200, 3.0));
        // Kurtosis 9 (ν = 5): the t quantile in units of its standard deviation, 22.06.
        assert!((level(1e-6, 200, 9.0) - 22.06).abs() < 0.3);
        // Kurtosis beyond what a t with finite kurtosis has: the heaviest tail model, finite.
        assert!(level(1e-6, 200, 1e9).is_finite());
    }

    #[test]
    fn ridge_recovers_a_quadratic_and_picks_a_small_penalty_without_noise() {
        let u: Vec<[f32; N_DOF]> = (0..60)
            .map(|i| {
                let t = i as f32 * 0.37;
                [
                    t.sin(),
                    t.cos(),
                    (2.0 * t).sin(),
                    0.3 * t.cos(),
                    0.1,
                    (0.5 * t).sin(),
                ]
            })
            .collect();
        let x = design(&u);
        let y = DVector::from_iterator(
            60,
            u.iter().map(|u| f64::from(1.0 + 2.0 * u[0] - u[1] * u[2])),
        );
        let l = best_lambda(&x, &y);
        let c = ridge(&x, &y, l);
        let pred = &x * &c;
        assert!((pred - &y).amax() < 1e-3);
    }
}
