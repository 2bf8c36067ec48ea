//! Calibration of the core's influence test ([`estimator_core::influence`]) from the fitted
//! stage-2 models and their leave-one-out predictions.

use estimator_core::features::N_DOF;
use estimator_core::influence::{self, Influence, Table};
use estimator_core::masks::{MASKS, N_SENSORS, STAGE_START};
use estimator_core::ModelSet;
use nalgebra::DMatrix;

/// The models of the test's context: the 28 stage-2 models with nothing excluded, or the 21
/// stage-3 models that do not read the excluded sensor `e`.
fn context_models(excluded: Option<usize>) -> Vec<usize> {
    match excluded {
        None => (STAGE_START[0]..STAGE_START[1]).collect(),
        Some(e) => (STAGE_START[1]..STAGE_START[2])
            .filter(|&m| MASKS[m] & (1 << e) != 0)
            .collect(),
    }
}

/// Influences `Δ_g = P − A_g` from the predictions `p[i][d]` of the context's `models[i]`:
/// `P` their mean, `A_g` the mean of those that do not read `g` (0 for the excluded sensor,
/// which none of them reads). The sub-ensembles' sums, then the core's own formula
/// ([`estimator_core::influence::influences`], which the estimator runs in f32).
fn influences(
    models: &[usize],
    excluded: Option<usize>,
    p: &[[f64; N_DOF]],
) -> [[f64; N_DOF]; N_SENSORS] {
    let mut sums = [([0.0; N_DOF], 0u8); N_SENSORS];
    for (&m, p) in models.iter().zip(p) {
        for (g, (s, n)) in sums.iter_mut().enumerate() {
            if MASKS[m] & (1 << g) != 0 && Some(g) != excluded {
                *n += 1;
                for (s, p) in s.iter_mut().zip(p) {
                    *s += p;
                }
            }
        }
    }
    let mut all = [0.0; N_DOF];
    for (s, _) in &sums {
        for (a, s) in all.iter_mut().zip(s) {
            *a += s;
        }
    }
    influence::influences(sums.iter().map(|(s, n)| (s, *n)), &all)
}

fn predict_all(set: &ModelSet<'_>, models: &[usize], raw: &[f32; N_SENSORS]) -> Vec<[f64; N_DOF]> {
    let z = set.standardise(raw);
    models
        .iter()
        .map(|&m| set.predict(m, &z).map(f64::from))
        .collect()
}

fn dot(a: &[f64; N_DOF], b: &[f64; N_DOF]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x * y).sum()
}

/// Calibrates the influence test: its table with nothing excluded, one table per excluded
/// sensor ([`table`]), the detection level `k` (in leave-one-out standard deviations) and the
/// reach of the calibration poses ([`Reach`], with at most `max_scale` of growth).
///
/// Each table is calibrated on the rows where none of the sensors its models read is on a
/// rail (`railed[r]`: the sensors railed in row `r`), or on every row if fewer than
/// `min_rows` are left; the reach on the rows of the table with nothing excluded.
#[allow(clippy::too_many_arguments)]
pub fn calibrate(
    set: &ModelSet<'_>,
    readings: &[[f64; N_SENSORS]],
    poses: &[[f64; N_DOF]],
    railed: &[u8],
    min_rows: usize,
    loo: &[DMatrix<f64>],
    k: f64,
    max_scale: f64,
) -> (Influence, [Table; N_SENSORS]) {
    let rows_without = |excluded: u8| -> Vec<usize> {
        let rows: Vec<usize> = (0..railed.len())
            .filter(|&r| railed[r] & !excluded == 0)
            .collect();
        if rows.len() < min_rows {
            (0..railed.len()).collect()
        } else {
            rows
        }
    };
    let rows = rows_without(0);
    let mut t = Influence::inert();
    t.table = table(set, readings, &rows, loo, None);
    t.threshold = (k * k) as f32;
    let picked: Vec<[f64; N_DOF]> = rows.iter().map(|&r| poses[r]).collect();
    let reach = Reach::of(&picked);
    t.centre = reach.centre.map(|v| v as f32);
    t.whiten = reach.whiten.map(|r| r.map(|v| v as f32));
    t.reach = reach.median_d2 as f32;
    t.max_scale = max_scale.max(1.0) as f32;
    let excluded =
        std::array::from_fn(|e| table(set, readings, &rows_without(1 << e), loo, Some(e)));
    (t, excluded)
}

/// The influence test's table for the context with `excluded` left out, on the calibration
/// `rows` given.
///
/// - Directions `D[f][g] = ∂Δ_g/∂l_f`: central differences of the blob's own models (as the
///   core evaluates them) at every calibration row, ±1 % of the sensor's spread, averaged.
/// - Weights: per pose component, the inverse mean square of the leave-one-out influence
///   (each row predicted by models that did not see it), so that directions the models
///   observe poorly count little.
/// - `w[g]`: the weighted projection of `Δ_g` on `D[g][g]`, scaled to estimate a fault on `g`
///   in its own units; `sigma[g]`: RMS of that estimate over the leave-one-out rows.
/// - The excluded sensor's entries stay inert ([`Table::INERT`]).
pub fn table(
    set: &ModelSet<'_>,
    readings: &[[f64; N_SENSORS]],
    rows: &[usize],
    loo: &[DMatrix<f64>],
    excluded: Option<usize>,
) -> Table {
    let models = context_models(excluded);
    let n = rows.len().max(1);
    let scale = set.header().scale;
    let mut dir = [[[0.0f64; N_DOF]; N_SENSORS]; N_SENSORS];
    for &r in rows {
        let raw = readings[r].map(|v| v as f32);
        for f in (0..N_SENSORS).filter(|&f| Some(f) != excluded) {
            let eps = 0.01 * scale[f];
            let (mut up, mut dn) = (raw, raw);
            up[f] += eps;
            dn[f] -= eps;
            let du = influences(&models, excluded, &predict_all(set, &models, &up));
            let dd = influences(&models, excluded, &predict_all(set, &models, &dn));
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
            let p: Vec<[f64; N_DOF]> = models
                .iter()
                .map(|&m| std::array::from_fn(|d| loo[m][(r, d)]))
                .collect();
            influences(&models, excluded, &p)
        })
        .collect();
    let mut t = Table::INERT;
    for g in (0..N_SENSORS).filter(|&g| Some(g) != excluded) {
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
        for (f, (sig, d)) in t.signature.iter_mut().zip(&dir).enumerate() {
            if Some(f) != excluded {
                sig[g] = dot(&w, &d[g]) as f32;
            }
        }
    }
    t
}

/// Share of the identity mixed into the calibration poses' correlation matrix before it is
/// inverted: pose components that move together on the calibration poses (height and tilt
/// on a continuum neck) would otherwise make a small estimation error across that relation
/// look like a far extrapolation.
pub const REACH_RIDGE: f64 = 0.1;

/// Where the calibration poses lie: a Mahalanobis distance `d² = |whiten·(q − centre)|²`
/// from them, and the median distance of a calibration pose from the others (each left out
/// in turn), the reach within which the leave-one-out spreads hold.
#[derive(Clone, Debug, PartialEq)]
pub struct Reach {
    /// Mean pose.
    pub centre: [f64; N_DOF],
    /// Lower-triangular whitening.
    pub whiten: [[f64; N_DOF]; N_DOF],
    /// Median leave-one-out `d²` (> 0).
    pub median_d2: f64,
}

impl Reach {
    /// From the calibration poses (at least 2; fewer give the identity around the one pose).
    pub fn of(poses: &[[f64; N_DOF]]) -> Reach {
        let (centre, whiten) = whitening(poses);
        let mut d2: Vec<f64> = (0..poses.len())
            .map(|i| {
                let rest: Vec<[f64; N_DOF]> = poses
                    .iter()
                    .enumerate()
                    .filter(|&(j, _)| j != i)
                    .map(|(_, p)| *p)
                    .collect();
                let (c, w) = whitening(&rest);
                distance2(&c, &w, &poses[i])
            })
            .filter(|d| d.is_finite())
            .collect();
        d2.sort_by(f64::total_cmp);
        let median_d2 = d2.get(d2.len() / 2).copied().unwrap_or(1.0).max(1e-6);
        Reach {
            centre,
            whiten,
            median_d2,
        }
    }

    /// `d²` of a pose.
    pub fn distance2(&self, q: &[f64; N_DOF]) -> f64 {
        distance2(&self.centre, &self.whiten, q)
    }
}

fn distance2(c: &[f64; N_DOF], w: &[[f64; N_DOF]; N_DOF], q: &[f64; N_DOF]) -> f64 {
    let v: [f64; N_DOF] = std::array::from_fn(|d| q[d] - c[d]);
    w.iter().map(|row| dot(row, &v).powi(2)).sum()
}

/// Mean and lower-triangular whitening `L⁻¹·D^(-1/2)` of poses, `L·Lᵀ` the ridged correlation.
fn whitening(poses: &[[f64; N_DOF]]) -> ([f64; N_DOF], [[f64; N_DOF]; N_DOF]) {
    let n = poses.len().max(1) as f64;
    let centre: [f64; N_DOF] = std::array::from_fn(|d| poses.iter().map(|p| p[d]).sum::<f64>() / n);
    let dof = (poses.len().max(2) - 1) as f64;
    let mut cov = DMatrix::<f64>::zeros(N_DOF, N_DOF);
    for p in poses {
        for a in 0..N_DOF {
            for b in 0..N_DOF {
                cov[(a, b)] += (p[a] - centre[a]) * (p[b] - centre[b]) / dof;
            }
        }
    }
    let sd_max = (0..N_DOF).map(|d| cov[(d, d)].sqrt()).fold(0.0, f64::max);
    let sd: [f64; N_DOF] = std::array::from_fn(|d| cov[(d, d)].sqrt().max(1e-3 * sd_max).max(1e-9));
    let corr = DMatrix::from_fn(N_DOF, N_DOF, |a, b| {
        let c = cov[(a, b)] / (sd[a] * sd[b]);
        (1.0 - REACH_RIDGE) * c + if a == b { REACH_RIDGE } else { 0.0 }
    });
    let identity = [[0.0; N_DOF]; N_DOF];
    let Some(chol) = corr.cholesky() else {
        return (centre, identity);
    };
    let Some(l_inv) = chol.l().try_inverse() else {
        return (centre, identity);
    };
    let whiten = std::array::from_fn(|a| std::array::from_fn(|b| l_inv[(a, b)] / sd[b]));
    (centre, whiten)
}

/// The signatures in the test's units: `a_f[g] = signature[f][g] / σ_g`.
fn normalised_signatures(table: &Table) -> [[f64; N_SENSORS]; N_SENSORS] {
    table
        .signature
        .map(|row| std::array::from_fn(|g| f64::from(row[g]) / f64::from(table.sigma[g])))
}

/// How alike two sensors' faults look to the influence test: for every pair `(f, h)` the
/// angle (degrees, 0–90) between their normalised signatures `a_f = signature[f]/σ` and
/// `a_h`, smallest first. At 0° a fault on one moves the test exactly as a fault on the other
/// (of some size and sign) would, and only the paper's variances can tell them apart; the
/// isolation gap then decides less often. Sensors with a zero signature (an excluded sensor's
/// inert row) are left out.
pub fn look_alikes(table: &Table) -> Vec<(usize, usize, f64)> {
    let a = normalised_signatures(table);
    let norm = |v: &[f64; N_SENSORS]| v.iter().map(|x| x * x).sum::<f64>().sqrt();
    let mut out = Vec::new();
    for f in 0..N_SENSORS {
        for h in f + 1..N_SENSORS {
            let (nf, nh) = (norm(&a[f]), norm(&a[h]));
            if nf > 0.0 && nh > 0.0 {
                let cos = a[f].iter().zip(&a[h]).map(|(x, y)| x * y).sum::<f64>() / (nf * nh);
                out.push((f, h, cos.abs().min(1.0).acos().to_degrees()));
            }
        }
    }
    out.sort_by(|x, y| x.2.total_cmp(&y.2));
    out
}

/// Singular values of the normalised signature matrix (rows `a_f`), largest first: how many
/// independent directions the single faults span in the test. A neck whose readings move on a
/// `d`-dimensional family of poses leaves `8 − d` directions in which a fault can show at one
/// pose; averaged over the calibration poses the matrix has about as many large values.
pub fn signature_spread(table: &Table) -> Vec<f64> {
    let a = normalised_signatures(table);
    let m = DMatrix::from_fn(N_SENSORS, N_SENSORS, |f, g| a[f][g]);
    let mut sv: Vec<f64> = m
        .svd(false, false)
        .singular_values
        .iter()
        .copied()
        .collect();
    sv.sort_by(|a, b| b.total_cmp(a));
    sv
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn look_alikes_are_the_pairs_with_parallel_signatures() {
        // l1 and l2 move the test the same way (opposite signs), l3 at right angles to both,
        // l8 is inert (excluded): the l1–l2 pair comes first at 0°, l8 in no pair.
        let mut t = Table::INERT;
        for f in 0..7 {
            t.signature[f][f] = 1.0;
        }
        t.signature[0] = [1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        t.signature[1] = [-2.0, -2.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0];
        t.sigma[1] = 1.0;
        let pairs = look_alikes(&t);
        assert_eq!((pairs[0].0, pairs[0].1), (0, 1));
        assert!(pairs[0].2.abs() < 1e-3, "{pairs:?}");
        let l1_l3 = pairs.iter().find(|p| (p.0, p.1) == (0, 2)).unwrap();
        assert!((l1_l3.2 - 90.0).abs() < 1e-6, "{pairs:?}");
        assert!(pairs.iter().all(|p| p.0 != 7 && p.1 != 7));
        assert_eq!(pairs.len(), 21); // 7 sensors with a signature
    }

    #[test]
    fn the_spread_counts_the_directions_the_faults_span() {
        // Two pairs of parallel signatures and four of their own: 6 directions, the last 2
        // singular values 0.
        let mut t = Table::INERT;
        for f in 0..N_SENSORS {
            t.signature[f][f] = 1.0;
        }
        t.signature[1] = t.signature[0];
        t.signature[3] = t.signature[2].map(|v| -3.0 * v);
        let sv = signature_spread(&t);
        assert_eq!(sv.len(), N_SENSORS);
        assert!(sv[5] > 0.5 && sv[6] < 1e-9 && sv[7] < 1e-9, "{sv:?}");
    }
}
