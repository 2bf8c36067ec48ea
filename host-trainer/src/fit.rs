//! Least-squares engine that fits one regression model of the ensemble, with
//! closed-form leave-one-out (LOO) predictions.
//!
//! A model maps a feature row `[1 | n_lin linear | n_quad quadratic]` (built by
//! the caller from standardised sensor readings) to the 6 pose outputs
//! (x, y, z in mm, θx, θy, θz in deg). Two estimators are offered:
//!
//! * [`FitMethod::Plain`] — minimum-norm least squares through the SVD
//!   pseudo-inverse, as in Raffin et al. (2021). Singular values below
//!   `max(n, p) · ε · σ_max` are treated as zero, so with more features than
//!   rows (`p > n`) the minimum-norm interpolating solution is returned.
//!   LOO uses the hat-matrix identity `e_loo,i = e_i / (1 − h_ii)` for every
//!   row whose leverage is clearly below one. When `1 − h_ii < 1e-6` (always
//!   the case when `p ≥ n` and the rows are independent: the fit interpolates)
//!   the identity breaks down, and that row is handled *honestly* by refitting
//!   the minimum-norm solution without it and predicting it. For `p ≥ n` this
//!   means `n` small SVDs, which is cheap for the row counts involved.
//!
//! * [`FitMethod::Ridge`] — Tikhonov regularisation
//!   `‖y − Xβ‖² + λ_lin‖β_lin‖² + λ_quad‖β_quad‖²` with an unpenalised
//!   intercept (handled by centring). The penalty pair is picked from a 2-D grid
//!   by minimising the closed-form LOO error
//!   `Σ_j mean_i (e_ij / (1 − H_ii))² / var(y_j)` (one pair shared by the six
//!   outputs), with
//!   `H = 11ᵀ/n + X_c (X_cᵀX_c + Λ)⁻¹ X_cᵀ` (exact for the unpenalised intercept).
//!   For a fixed ratio `λ_quad/λ_lin` the problem is an ordinary ridge in
//!   rescaled features, so a single symmetric eigendecomposition per ratio (of
//!   the `(n−1)×(n−1)` centred kernel when `n − 1 ≤ p − 1`, otherwise of the
//!   `(p−1)×(p−1)` Gram) serves every λ with that ratio. No refitting.
//!
//! Penalties are absolute (not scaled by `n`): with standardised features the
//! Gram diagonal is `≈ n`, so the default grid `1e-6 … 1e2` spans "no
//! shrinkage" to "strong shrinkage" for the 20-row calibration sets.

#![deny(missing_docs)]

use nalgebra::{DMatrix, DVector};
use std::fmt;

/// Number of model outputs (x, y, z in mm; θx, θy, θz in deg).
pub const N_OUT: usize = 6;

/// Rows with `1 − h_ii` below this get an explicit refit in [`FitMethod::Plain`].
const PLAIN_LEVERAGE_TOL: f64 = 1e-6;
/// Grid points whose smallest `1 − H_ii` falls below this are discarded
/// (the closed-form LOO would be numerically meaningless).
const RIDGE_LEVERAGE_MIN: f64 = 1e-12;
/// Iteration cap for nalgebra's SVD / symmetric eigensolver.
const MAX_ITER: usize = 100_000;
/// Ratio groups up to this size are scored by per-point Cholesky (kernel side).
const CHOLESKY_GROUP_MAX: usize = 3;

/// Estimator used for one model.
#[derive(Debug, Clone, PartialEq)]
pub enum FitMethod {
    /// Minimum-norm least squares (SVD pseudo-inverse), as in the paper.
    Plain,
    /// Ridge with separate penalties on linear and quadratic coefficients;
    /// the pair is chosen over `grid_lin × grid_quad` by closed-form LOO.
    /// All values must be finite and `> 0`. `grid_quad` is ignored when the
    /// layout has no quadratic features, `grid_lin` when it has no linear ones.
    Ridge {
        /// Candidate penalties for the linear coefficients.
        grid_lin: Vec<f64>,
        /// Candidate penalties for the quadratic coefficients.
        grid_quad: Vec<f64>,
    },
    /// As [`FitMethod::Ridge`], but the pair is chosen for each of the six
    /// outputs separately, by that output's own LOO error.
    RidgePerOutput {
        /// Candidate penalties for the linear coefficients.
        grid_lin: Vec<f64>,
        /// Candidate penalties for the quadratic coefficients.
        grid_quad: Vec<f64>,
    },
}

impl FitMethod {
    /// Default penalty grid: `1e-6, 1e-5, …, 1e2` (9 values, one per decade).
    pub fn default_grid() -> Vec<f64> {
        log_grid(1e-6, 1e2, 9)
    }

    /// Ridge at one fixed penalty pair (no selection).
    pub fn ridge_fixed(lambda_lin: f64, lambda_quad: f64) -> Self {
        FitMethod::Ridge {
            grid_lin: vec![lambda_lin],
            grid_quad: vec![lambda_quad],
        }
    }

    /// Ridge with one pair shared by the six outputs, over the default grid.
    pub fn ridge_shared() -> Self {
        FitMethod::Ridge {
            grid_lin: Self::default_grid(),
            grid_quad: Self::default_grid(),
        }
    }
}

impl Default for FitMethod {
    /// Ridge with one pair per output ([`FitMethod::RidgePerOutput`]) over
    /// [`FitMethod::default_grid`] for both penalties.
    fn default() -> Self {
        FitMethod::RidgePerOutput {
            grid_lin: Self::default_grid(),
            grid_quad: Self::default_grid(),
        }
    }
}

/// `count` log-spaced values from `lo` to `hi` inclusive (`lo, hi > 0`).
pub fn log_grid(lo: f64, hi: f64, count: usize) -> Vec<f64> {
    match count {
        0 => Vec::new(),
        1 => vec![lo],
        _ => {
            let (a, b) = (lo.ln(), hi.ln());
            (0..count)
                .map(|k| (a + (b - a) * k as f64 / (count - 1) as f64).exp())
                .collect()
        }
    }
}

/// Column layout of the design matrix: `[1 | n_lin | n_quad]`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct FeatureLayout {
    /// Number of linear feature columns (after the intercept).
    pub n_lin: usize,
    /// Number of quadratic feature columns (after the linear ones).
    pub n_quad: usize,
}

impl FeatureLayout {
    /// Total number of columns including the intercept.
    pub fn n_features(&self) -> usize {
        1 + self.n_lin + self.n_quad
    }
}

/// Result of fitting one model.
#[derive(Debug, Clone)]
pub struct Fit {
    /// `p × 6` coefficients; row 0 is the intercept.
    pub coef: DMatrix<f64>,
    /// `n × 6` leave-one-out predictions of the training rows.
    pub loo_pred: DMatrix<f64>,
    /// `n × 6` in-sample predictions `X · coef`.
    pub train_pred: DMatrix<f64>,
    /// Chosen penalty on linear coefficients (0 for Plain or when `n_lin = 0`).
    /// With [`FitMethod::RidgePerOutput`], the geometric mean over the outputs
    /// (see [`Fit::lambda_per_output`]).
    pub lambda_lin: f64,
    /// Chosen penalty on quadratic coefficients (0 for Plain or when `n_quad = 0`).
    /// With [`FitMethod::RidgePerOutput`], the geometric mean over the outputs.
    pub lambda_quad: f64,
    /// Chosen `(λ_lin, λ_quad)` per output (all equal unless
    /// [`FitMethod::RidgePerOutput`]; zeros for Plain).
    pub lambda_per_output: [(f64, f64); N_OUT],
    /// Per-output LOO root-mean-square error (output units).
    pub loo_rmse: [f64; N_OUT],
}

/// Why a fit could not be produced.
#[derive(Debug, Clone, PartialEq)]
pub enum FitError {
    /// Fewer training rows than required (at least 2).
    TooFewRows {
        /// Rows supplied.
        rows: usize,
        /// Rows required.
        needed: usize,
    },
    /// A NaN or infinity in `x` or `y`.
    NotFinite,
    /// No usable solution (every grid point had a leave-one-out leverage of 1).
    Singular,
    /// `x.ncols()` disagrees with the [`FeatureLayout`].
    LayoutMismatch {
        /// Columns of `x`.
        columns: usize,
        /// `1 + n_lin + n_quad`.
        expected: usize,
    },
    /// `y` is not `x.nrows() × 6`.
    ShapeMismatch {
        /// Rows of `x`.
        x_rows: usize,
        /// Rows of `y`.
        y_rows: usize,
        /// Columns of `y`.
        y_cols: usize,
    },
    /// Column 0 of `x` is not the constant 1.0 intercept.
    InterceptColumn,
    /// Empty penalty grid, or a penalty that is not finite and `> 0`.
    InvalidGrid,
    /// nalgebra's SVD / eigensolver did not converge.
    NoConvergence,
}

impl fmt::Display for FitError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FitError::TooFewRows { rows, needed } => {
                write!(f, "too few training rows: {rows} (need at least {needed})")
            }
            FitError::NotFinite => write!(f, "training data contains NaN or infinity"),
            FitError::Singular => write!(f, "least-squares problem is singular"),
            FitError::LayoutMismatch { columns, expected } => write!(
                f,
                "design matrix has {columns} columns but the layout needs {expected}"
            ),
            FitError::ShapeMismatch {
                x_rows,
                y_rows,
                y_cols,
            } => write!(
                f,
                "targets are {y_rows}×{y_cols}, expected {x_rows}×{N_OUT}"
            ),
            FitError::InterceptColumn => {
                write!(f, "column 0 of the design matrix must be all 1.0")
            }
            FitError::InvalidGrid => {
                write!(f, "penalty grid is empty or has a non-positive value")
            }
            FitError::NoConvergence => write!(f, "matrix decomposition did not converge"),
        }
    }
}

impl std::error::Error for FitError {}

/// Fit one model. `x` is `n × p` with `p = layout.n_features()` and column 0
/// equal to 1.0; `y` is `n × 6`.
pub fn fit(
    x: &DMatrix<f64>,
    y: &DMatrix<f64>,
    layout: FeatureLayout,
    method: &FitMethod,
) -> Result<Fit, FitError> {
    validate(x, y, layout)?;
    match method {
        FitMethod::Plain => fit_plain(x, y),
        FitMethod::Ridge {
            grid_lin,
            grid_quad,
        } => fit_ridge(x, y, layout, grid_lin, grid_quad, false),
        FitMethod::RidgePerOutput {
            grid_lin,
            grid_quad,
        } => fit_ridge(x, y, layout, grid_lin, grid_quad, true),
    }
}

fn validate(x: &DMatrix<f64>, y: &DMatrix<f64>, layout: FeatureLayout) -> Result<(), FitError> {
    let (n, p) = x.shape();
    if p != layout.n_features() {
        return Err(FitError::LayoutMismatch {
            columns: p,
            expected: layout.n_features(),
        });
    }
    if y.nrows() != n || y.ncols() != N_OUT {
        return Err(FitError::ShapeMismatch {
            x_rows: n,
            y_rows: y.nrows(),
            y_cols: y.ncols(),
        });
    }
    if n < 2 {
        return Err(FitError::TooFewRows { rows: n, needed: 2 });
    }
    if !x.iter().chain(y.iter()).all(|v| v.is_finite()) {
        return Err(FitError::NotFinite);
    }
    if x.column(0).iter().any(|&v| (v - 1.0).abs() > 1e-12) {
        return Err(FitError::InterceptColumn);
    }
    Ok(())
}

fn loo_rmse(y: &DMatrix<f64>, loo: &DMatrix<f64>) -> [f64; N_OUT] {
    let n = y.nrows() as f64;
    let mut out = [0.0; N_OUT];
    for (j, o) in out.iter_mut().enumerate() {
        let ss: f64 = y
            .column(j)
            .iter()
            .zip(loo.column(j).iter())
            .map(|(a, b)| (a - b) * (a - b))
            .sum();
        *o = (ss / n).sqrt();
    }
    out
}

// ---------------------------------------------------------------- Plain ----

/// Minimum-norm least squares; also returns the leverages `h_ii`.
fn plain_solve(
    x: &DMatrix<f64>,
    y: &DMatrix<f64>,
) -> Result<(DMatrix<f64>, DVector<f64>), FitError> {
    let (n, p) = x.shape();
    // nalgebra's SVD is markedly faster on tall matrices, so decompose Xᵀ
    // when X is wide (X = V' S U'ᵀ).
    let wide = n < p;
    let src = if wide { x.transpose() } else { x.clone() };
    let svd = src
        .try_svd(true, true, f64::EPSILON, MAX_ITER)
        .ok_or(FitError::NoConvergence)?;
    let (u, vt) = match (svd.u, svd.v_t) {
        (Some(u), Some(vt)) if wide => (vt.transpose(), u.transpose()),
        (Some(u), Some(vt)) => (u, vt),
        _ => return Err(FitError::NoConvergence),
    };
    let s = &svd.singular_values;
    let tol = s.max() * n.max(p) as f64 * f64::EPSILON;
    let mut uty = u.transpose() * y; // k × 6
    let mut lev = DVector::zeros(n);
    for k in 0..s.len() {
        if s[k] > tol {
            uty.row_mut(k).scale_mut(1.0 / s[k]);
            for i in 0..n {
                lev[i] += u[(i, k)] * u[(i, k)];
            }
        } else {
            uty.row_mut(k).fill(0.0);
        }
    }
    Ok((vt.transpose() * uty, lev))
}

fn fit_plain(x: &DMatrix<f64>, y: &DMatrix<f64>) -> Result<Fit, FitError> {
    let n = x.nrows();
    let (coef, lev) = plain_solve(x, y)?;
    let train_pred = x * &coef;
    let mut loo_pred = DMatrix::zeros(n, N_OUT);
    for i in 0..n {
        let omh = 1.0 - lev[i];
        if omh > PLAIN_LEVERAGE_TOL {
            for j in 0..N_OUT {
                let e = y[(i, j)] - train_pred[(i, j)];
                loo_pred[(i, j)] = y[(i, j)] - e / omh;
            }
        } else {
            // h_ii ≈ 1: the closed form is undefined; refit without row i.
            let (c_i, _) = plain_solve(&x.clone().remove_row(i), &y.clone().remove_row(i))?;
            loo_pred.set_row(i, &(x.row(i) * c_i));
        }
    }
    Ok(Fit {
        loo_rmse: loo_rmse(y, &loo_pred),
        coef,
        loo_pred,
        train_pred,
        lambda_lin: 0.0,
        lambda_quad: 0.0,
        lambda_per_output: [(0.0, 0.0); N_OUT],
    })
}

// ---------------------------------------------------------------- Ridge ----

/// One candidate penalty pair, expressed as a standard ridge with penalty
/// `lam` on features whose quadratic block is scaled by `sqrt(s2)`.
#[derive(Clone, Copy)]
struct Candidate {
    lambda_lin: f64,
    lambda_quad: f64,
    s2: f64,
    lam: f64,
}

/// Data shared by all grid points.
struct Prep {
    n: usize,
    n_lin: usize,
    n_quad: usize,
    xmean: DVector<f64>, // q
    ymean: DVector<f64>, // 6
    yc: DMatrix<f64>,    // n × 6
    weights: [f64; N_OUT],
    side: Side,
}

enum Side {
    /// `n − 1 ≤ q`: work in the `(n−1)`-dim complement of the ones vector.
    Dual {
        q_basis: DMatrix<f64>, // n × (n−1), orthonormal, ⟂ 1
        q_t: DMatrix<f64>,     // (n−1) × n = Qᵀ
        xp: DMatrix<f64>,      // (n−1) × q = Qᵀ X_c
        yp: DMatrix<f64>,      // (n−1) × 6 = Qᵀ y_c
        k_lin: DMatrix<f64>,   // (n−1)²
        k_quad: DMatrix<f64>,  // (n−1)²
    },
    /// `n − 1 > q`: eigen-decompose the `q × q` Gram.
    Primal {
        xc: DMatrix<f64>,   // n × q
        gram: DMatrix<f64>, // q × q
        b: DMatrix<f64>,    // q × 6 = X_cᵀ y_c
    },
}

/// Spectral form of the ridge problem for one ratio `λ_quad/λ_lin`.
struct Spectral {
    dual: bool,
    basis: DMatrix<f64>,    // n × m  (U for dual, W = X_c D V for primal)
    basis_sq: DMatrix<f64>, // elementwise square
    d: DVector<f64>,        // m eigenvalues (≥ 0)
    c: DMatrix<f64>,        // m × 6 projected targets
    coef_map: DMatrix<f64>, // q × m: β = coef_map · diag(1/(d+λ)) · c
}

fn fit_ridge(
    x: &DMatrix<f64>,
    y: &DMatrix<f64>,
    layout: FeatureLayout,
    grid_lin: &[f64],
    grid_quad: &[f64],
    per_output: bool,
) -> Result<Fit, FitError> {
    let mut cands = candidates(layout, grid_lin, grid_quad)?;
    let prep = prepare(x, y, layout);

    // Group candidates by the quadratic scaling (i.e. by the ratio): one
    // eigendecomposition serves the whole group. On the kernel side a small
    // group is cheaper to score with one Cholesky factorisation per point.
    cands.sort_by(|a, b| a.s2.total_cmp(&b.s2).then(a.lam.total_cmp(&b.lam)));
    let dual = matches!(prep.side, Side::Dual { .. });
    // Best (score, candidate) per output; with a shared pair, slot 0 only.
    let mut best: [Option<(f64, Candidate)>; N_OUT] = [None; N_OUT];
    let mut consider = |parts: Option<[f64; N_OUT]>, cand: &Candidate| {
        let Some(parts) = parts else { return };
        let offer = |slot: &mut Option<(f64, Candidate)>, score: f64| {
            if score.is_finite() && slot.as_ref().is_none_or(|(s, _)| score < *s) {
                *slot = Some((score, *cand));
            }
        };
        if per_output {
            for (slot, &score) in best.iter_mut().zip(&parts) {
                offer(slot, score);
            }
        } else {
            let score = parts.iter().zip(&prep.weights).map(|(p, w)| p * w).sum();
            offer(&mut best[0], score);
        }
    };
    let mut start = 0;
    while start < cands.len() {
        let s2 = cands[start].s2;
        let mut end = start + 1;
        while end < cands.len() && (cands[end].s2 - s2).abs() <= 1e-12 * s2 {
            end += 1;
        }
        let group = &cands[start..end];
        if dual && group.len() <= CHOLESKY_GROUP_MAX {
            for cand in group {
                consider(prep.dual_score_cholesky(s2, cand.lam), cand);
            }
        } else {
            let spec = spectral(&prep, s2, false)?;
            for cand in group {
                let (e, omh) = spec.loo_parts(&prep, cand.lam);
                consider(loo_parts_score(&e, &omh), cand);
            }
        }
        start = end;
    }
    let chosen: [Candidate; N_OUT] = if per_output {
        let mut out = [cands[0]; N_OUT];
        for (o, b) in out.iter_mut().zip(&best) {
            *o = b.ok_or(FitError::Singular)?.1;
        }
        out
    } else {
        [best[0].ok_or(FitError::Singular)?.1; N_OUT]
    };

    // Final quantities from the (more accurate) spectral form, one
    // decomposition per distinct chosen ratio.
    let q = layout.n_lin + layout.n_quad;
    let mut coef = DMatrix::zeros(q + 1, N_OUT);
    let mut loo_pred = y.clone();
    let mut done = [false; N_OUT];
    for j0 in 0..N_OUT {
        if done[j0] {
            continue;
        }
        let s2 = chosen[j0].s2;
        let spec = spectral(&prep, s2, true)?;
        for j in j0..N_OUT {
            if done[j] || chosen[j].s2 != s2 {
                continue;
            }
            done[j] = true;
            let lam = chosen[j].lam;
            let col = spec.column(&prep, lam, j);
            coef[(0, j)] = prep.ymean[j] - prep.xmean.dot(&col.beta);
            coef.view_mut((1, j), (q, 1)).copy_from(&col.beta);
            for i in 0..prep.n {
                loo_pred[(i, j)] -= col.e[i] / col.omh[i];
            }
        }
    }
    let train_pred = x * &coef;
    let lambda_per_output = chosen.map(|c| (c.lambda_lin, c.lambda_quad));
    let geo = |v: [f64; N_OUT]| -> f64 {
        if v.iter().all(|&l| l > 0.0) {
            (v.iter().map(|l| l.ln()).sum::<f64>() / N_OUT as f64).exp()
        } else {
            0.0
        }
    };
    Ok(Fit {
        loo_rmse: loo_rmse(y, &loo_pred),
        coef,
        loo_pred,
        train_pred,
        lambda_lin: geo(lambda_per_output.map(|l| l.0)),
        lambda_quad: geo(lambda_per_output.map(|l| l.1)),
        lambda_per_output,
    })
}

fn candidates(
    layout: FeatureLayout,
    grid_lin: &[f64],
    grid_quad: &[f64],
) -> Result<Vec<Candidate>, FitError> {
    let valid = |g: &[f64]| !g.is_empty() && g.iter().all(|&l| l.is_finite() && l > 0.0);
    let (has_lin, has_quad) = (layout.n_lin > 0, layout.n_quad > 0);
    if (has_lin || !has_quad) && !valid(grid_lin) {
        return Err(FitError::InvalidGrid);
    }
    if has_quad && !valid(grid_quad) {
        return Err(FitError::InvalidGrid);
    }
    let mut out = Vec::new();
    match (has_lin, has_quad) {
        (true, true) => {
            for &ll in grid_lin {
                for &lq in grid_quad {
                    out.push(Candidate {
                        lambda_lin: ll,
                        lambda_quad: lq,
                        s2: ll / lq,
                        lam: ll,
                    });
                }
            }
        }
        (false, true) => out.extend(grid_quad.iter().map(|&lq| Candidate {
            lambda_lin: 0.0,
            lambda_quad: lq,
            s2: 1.0,
            lam: lq,
        })),
        (true, false) => out.extend(grid_lin.iter().map(|&ll| Candidate {
            lambda_lin: ll,
            lambda_quad: 0.0,
            s2: 1.0,
            lam: ll,
        })),
        // Intercept-only model: the penalty is irrelevant.
        (false, false) => out.push(Candidate {
            lambda_lin: 0.0,
            lambda_quad: 0.0,
            s2: 1.0,
            lam: grid_lin[0],
        }),
    }
    Ok(out)
}

fn prepare(x: &DMatrix<f64>, y: &DMatrix<f64>, layout: FeatureLayout) -> Prep {
    let n = x.nrows();
    let q = layout.n_lin + layout.n_quad;
    let nf = n as f64;
    let mut xc = x.columns(1, q).into_owned();
    let mut xmean = DVector::zeros(q);
    for (j, mut col) in xc.column_iter_mut().enumerate() {
        let m = col.sum() / nf;
        col.add_scalar_mut(-m);
        xmean[j] = m;
    }
    let mut yc = y.clone();
    let mut ymean = DVector::zeros(N_OUT);
    let mut weights = [1.0; N_OUT];
    for (j, mut col) in yc.column_iter_mut().enumerate() {
        let m = col.sum() / nf;
        col.add_scalar_mut(-m);
        ymean[j] = m;
        let var = col.norm_squared() / nf;
        if var > 0.0 {
            weights[j] = 1.0 / var;
        }
    }
    let side = if n - 1 <= q {
        // Householder reflection mapping e₀ to 1/√n; its columns 1.. form an
        // orthonormal basis of the complement of the ones vector.
        let mut v = DVector::from_element(n, -1.0 / nf.sqrt());
        v[0] += 1.0;
        let vv = v.norm_squared();
        let mut q_basis = DMatrix::zeros(n, n - 1);
        for c in 1..n {
            for r in 0..n {
                let delta = if r == c { 1.0 } else { 0.0 };
                q_basis[(r, c - 1)] = delta - 2.0 * v[r] * v[c] / vv;
            }
        }
        let xp = q_basis.tr_mul(&xc);
        let yp = q_basis.tr_mul(&yc);
        let xl = xp.columns(0, layout.n_lin);
        let xq = xp.columns(layout.n_lin, layout.n_quad);
        let k_lin = xl * xl.transpose();
        let k_quad = xq * xq.transpose();
        Side::Dual {
            q_t: q_basis.transpose(),
            q_basis,
            xp,
            yp,
            k_lin,
            k_quad,
        }
    } else {
        let xct = xc.transpose();
        let gram = &xct * &xc;
        let b = &xct * &yc;
        Side::Primal { xc, gram, b }
    };
    Prep {
        n,
        n_lin: layout.n_lin,
        n_quad: layout.n_quad,
        xmean,
        ymean,
        yc,
        weights,
        side,
    }
}

fn sym_eigen(mut m: DMatrix<f64>) -> Result<(DMatrix<f64>, DVector<f64>), FitError> {
    if m.nrows() == 0 {
        return Ok((m, DVector::zeros(0)));
    }
    m.fill_upper_triangle_with_lower_triangle();
    let eig = m
        .try_symmetric_eigen(f64::EPSILON, MAX_ITER)
        .ok_or(FitError::NoConvergence)?;
    let d = eig.eigenvalues.map(|v| v.max(0.0));
    Ok((eig.eigenvectors, d))
}

fn spectral(prep: &Prep, s2: f64, with_coef_map: bool) -> Result<Spectral, FitError> {
    let (nl, nq) = (prep.n_lin, prep.n_quad);
    match &prep.side {
        Side::Dual {
            q_basis,
            xp,
            yp,
            k_lin,
            k_quad,
            ..
        } => {
            let k = if nq > 0 {
                k_lin + k_quad * s2
            } else {
                k_lin.clone()
            };
            let (up, d) = sym_eigen(k)?;
            let c = up.tr_mul(yp);
            let basis = q_basis * &up;
            let coef_map = if with_coef_map {
                let mut cm = xp.transpose() * &up; // q × m
                cm.rows_mut(nl, nq).scale_mut(s2);
                cm
            } else {
                DMatrix::zeros(0, 0)
            };
            Ok(Spectral {
                dual: true,
                basis_sq: basis.component_mul(&basis),
                basis,
                d,
                c,
                coef_map,
            })
        }
        Side::Primal { xc, gram, b } => {
            let sq = s2.sqrt();
            let mut g = gram.clone();
            g.rows_mut(nl, nq).scale_mut(sq);
            g.columns_mut(nl, nq).scale_mut(sq);
            let (mut dv, d) = sym_eigen(g)?;
            dv.rows_mut(nl, nq).scale_mut(sq); // D V
            let basis = xc * &dv;
            let c = dv.tr_mul(b);
            Ok(Spectral {
                dual: false,
                basis_sq: basis.component_mul(&basis),
                basis,
                d,
                c,
                coef_map: dv,
            })
        }
    }
}

impl Prep {
    /// Closed-form LOO score at one grid point on the kernel side, via a
    /// Cholesky factor `L Lᵀ = K + λI` of the centred kernel in the
    /// complement of 1: `e = λ Q (K+λI)⁻¹ y_p`, `1 − H_ii = λ ‖L⁻¹ Qᵀ e_i‖²`.
    fn dual_score_cholesky(&self, s2: f64, lam: f64) -> Option<[f64; N_OUT]> {
        let Side::Dual {
            q_basis,
            q_t,
            yp,
            k_lin,
            k_quad,
            ..
        } = &self.side
        else {
            return None;
        };
        let mut a = if self.n_quad > 0 {
            k_lin + k_quad * s2
        } else {
            k_lin.clone()
        };
        for i in 0..a.nrows() {
            a[(i, i)] += lam;
        }
        let chol = a.cholesky()?;
        let e = q_basis * chol.solve(yp) * lam;
        let b = chol.l_dirty().solve_lower_triangular(q_t)?;
        let omh =
            DVector::from_iterator(self.n, b.column_iter().map(|col| lam * col.norm_squared()));
        loo_parts_score(&e, &omh)
    }
}

/// One output's coefficients and LOO ingredients at one penalty.
struct Column {
    beta: DVector<f64>, // q
    e: DVector<f64>,    // n residuals
    omh: DVector<f64>,  // n values of 1 − H_ii
}

impl Spectral {
    /// Coefficients (needs `coef_map`), residuals and `1 − H_ii` of output `j` at `lam`.
    fn column(&self, prep: &Prep, lam: f64, j: usize) -> Column {
        let m = self.d.len();
        let w = DVector::from_iterator(m, (0..m).map(|k| self.c[(k, j)] / (self.d[k] + lam)));
        let beta = &self.coef_map * &w;
        let (e, omh) = self.loo_parts(prep, lam);
        Column {
            beta,
            e: e.column(j).into_owned(),
            omh,
        }
    }

    /// Residuals `e = y − ŷ` (n × 6) and `1 − H_ii` (n) at penalty `lam`.
    fn loo_parts(&self, prep: &Prep, lam: f64) -> (DMatrix<f64>, DVector<f64>) {
        let m = self.d.len();
        let mut g = DVector::zeros(m);
        let mut wc = self.c.clone();
        if self.dual {
            // e = U diag(λ/(d+λ)) c,  1 − H_ii = Σ_k U_ik² λ/(d_k+λ)
            // (exact: U spans the complement of 1, so no 1/n to subtract).
            for k in 0..m {
                g[k] = lam / (self.d[k] + lam);
                wc.row_mut(k).scale_mut(g[k]);
            }
            (&self.basis * wc, &self.basis_sq * g)
        } else {
            // ŷ_c = W diag(1/(d+λ)) c,  H_ii = 1/n + Σ_k W_ik² /(d_k+λ)
            for k in 0..m {
                g[k] = 1.0 / (self.d[k] + lam);
                wc.row_mut(k).scale_mut(g[k]);
            }
            let e = &prep.yc - &self.basis * wc;
            let mut omh = &self.basis_sq * g;
            let base = 1.0 - 1.0 / prep.n as f64;
            omh.apply(|h| *h = base - *h);
            (e, omh)
        }
    }
}

/// Per output `mean_i (e_ij / (1 − H_ii))²`; `None` if any leverage ≈ 1.
fn loo_parts_score(e: &DMatrix<f64>, omh: &DVector<f64>) -> Option<[f64; N_OUT]> {
    if omh.iter().any(|&v| v.is_nan() || v <= RIDGE_LEVERAGE_MIN) {
        return None;
    }
    let n = e.nrows();
    let mut out = [0.0; N_OUT];
    for (j, o) in out.iter_mut().enumerate() {
        let mut ss = 0.0;
        for i in 0..n {
            let r = e[(i, j)] / omh[i];
            ss += r * r;
        }
        *o = ss / n as f64;
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// SplitMix64 + Box–Muller: deterministic, dependency-free test data.
    struct Rng(u64);
    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
            let mut z = self.0;
            z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
            z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
            z ^ (z >> 31)
        }
        fn uniform(&mut self) -> f64 {
            ((self.next_u64() >> 11) as f64 + 0.5) / (1u64 << 53) as f64
        }
        fn normal(&mut self) -> f64 {
            let (u1, u2) = (self.uniform(), self.uniform());
            (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
        }
    }

    /// Features `[1 | s | s_i s_j (i ≤ j)]` from `m` sensor readings.
    fn features(s: &[f64], quad: bool) -> Vec<f64> {
        let mut f = vec![1.0];
        f.extend_from_slice(s);
        if quad {
            for i in 0..s.len() {
                for j in i..s.len() {
                    f.push(s[i] * s[j]);
                }
            }
        }
        f
    }

    /// Random quadratic ground truth: per output `a + bᵀs + sᵀCs`.
    struct Truth {
        coef: DMatrix<f64>, // p_quad × 6 in feature space
    }
    impl Truth {
        fn new(rng: &mut Rng, m: usize, quad_scale: f64) -> Self {
            let p = 1 + m + m * (m + 1) / 2;
            let mut coef = DMatrix::zeros(p, N_OUT);
            for j in 0..N_OUT {
                let scale = if j < 3 { 10.0 } else { 1.0 };
                for r in 0..p {
                    let s = if r == 0 {
                        5.0
                    } else if r <= m {
                        1.0
                    } else {
                        quad_scale
                    };
                    coef[(r, j)] = scale * s * rng.normal();
                }
            }
            Truth { coef }
        }
        /// `(x, y)` with `n` rows; `x` has quadratic columns iff `quad`.
        fn sample(
            &self,
            rng: &mut Rng,
            n: usize,
            m: usize,
            quad: bool,
            noise: f64,
        ) -> (DMatrix<f64>, DMatrix<f64>) {
            let p_model = if quad { 1 + m + m * (m + 1) / 2 } else { 1 + m };
            let mut x = DMatrix::zeros(n, p_model);
            let mut y = DMatrix::zeros(n, N_OUT);
            for i in 0..n {
                let s: Vec<f64> = (0..m).map(|_| rng.normal()).collect();
                let full = features(&s, true);
                let f = features(&s, quad);
                for (k, v) in f.iter().enumerate() {
                    x[(i, k)] = *v;
                }
                for j in 0..N_OUT {
                    let scale = if j < 3 { 10.0 } else { 1.0 };
                    let clean: f64 = full
                        .iter()
                        .enumerate()
                        .map(|(k, v)| v * self.coef[(k, j)])
                        .sum();
                    y[(i, j)] = clean + noise * scale * rng.normal();
                }
            }
            (x, y)
        }
    }

    fn quad_layout(m: usize) -> FeatureLayout {
        FeatureLayout {
            n_lin: m,
            n_quad: m * (m + 1) / 2,
        }
    }

    fn rel_diff(a: &DMatrix<f64>, b: &DMatrix<f64>) -> f64 {
        (a - b).amax() / a.amax().max(b.amax()).max(1e-300)
    }

    fn brute_loo(
        x: &DMatrix<f64>,
        y: &DMatrix<f64>,
        layout: FeatureLayout,
        method: &FitMethod,
    ) -> DMatrix<f64> {
        let n = x.nrows();
        let mut out = DMatrix::zeros(n, N_OUT);
        for i in 0..n {
            let xi = x.clone().remove_row(i);
            let yi = y.clone().remove_row(i);
            let f = fit(&xi, &yi, layout, method).unwrap();
            out.set_row(i, &(x.row(i) * f.coef));
        }
        out
    }

    #[test]
    fn ridge_tiny_lambda_equals_plain_when_n_gt_p() {
        let mut rng = Rng(1);
        let m = 4;
        let t = Truth::new(&mut rng, m, 0.3);
        let (x, y) = t.sample(&mut rng, 60, m, true, 0.1);
        let layout = quad_layout(m); // p = 15
        let plain = fit(&x, &y, layout, &FitMethod::Plain).unwrap();
        let ridge = fit(&x, &y, layout, &FitMethod::ridge_fixed(1e-10, 1e-10)).unwrap();
        assert!(rel_diff(&plain.coef, &ridge.coef) < 1e-8);
        assert!(rel_diff(&plain.loo_pred, &ridge.loo_pred) < 1e-8);
        assert!(rel_diff(&plain.train_pred, &ridge.train_pred) < 1e-8);
        for j in 0..N_OUT {
            assert!((plain.loo_rmse[j] - ridge.loo_rmse[j]).abs() < 1e-7 * plain.loo_rmse[j]);
        }
    }

    #[test]
    fn ridge_closed_form_loo_equals_refit_dual_side() {
        // 20 rows × 45 features (n − 1 ≤ q: kernel side).
        let mut rng = Rng(2);
        let m = 8;
        let t = Truth::new(&mut rng, m, 0.3);
        let (x, y) = t.sample(&mut rng, 20, m, true, 0.2);
        let layout = quad_layout(m);
        for &(ll, lq) in &[(0.1, 1.0), (1e-3, 10.0), (5.0, 0.05)] {
            let method = FitMethod::ridge_fixed(ll, lq);
            let f = fit(&x, &y, layout, &method).unwrap();
            let brute = brute_loo(&x, &y, layout, &method);
            let r = rel_diff(&brute, &f.loo_pred);
            assert!(r < 1e-9, "λ=({ll},{lq}): rel diff {r:e}");
        }
    }

    #[test]
    fn ridge_closed_form_loo_equals_refit_primal_side() {
        let mut rng = Rng(3);
        let m = 4;
        let t = Truth::new(&mut rng, m, 0.3);
        let (x, y) = t.sample(&mut rng, 50, m, true, 0.2);
        let layout = quad_layout(m); // q = 14 < n − 1
        for &(ll, lq) in &[(0.1, 1.0), (1e-4, 30.0)] {
            let method = FitMethod::ridge_fixed(ll, lq);
            let f = fit(&x, &y, layout, &method).unwrap();
            let brute = brute_loo(&x, &y, layout, &method);
            let r = rel_diff(&brute, &f.loo_pred);
            assert!(r < 1e-9, "λ=({ll},{lq}): rel diff {r:e}");
        }
    }

    #[test]
    fn ridge_linear_only_loo_equals_refit() {
        let mut rng = Rng(4);
        let m = 8;
        let t = Truth::new(&mut rng, m, 0.1);
        let layout = FeatureLayout {
            n_lin: m,
            n_quad: 0,
        };
        for &n in &[6usize, 20] {
            let (x, y) = t.sample(&mut rng, n, m, false, 0.2);
            let method = FitMethod::Ridge {
                grid_lin: vec![0.5],
                grid_quad: vec![],
            };
            let f = fit(&x, &y, layout, &method).unwrap();
            assert_eq!(f.lambda_quad, 0.0);
            assert_eq!(f.coef.shape(), (1 + m, N_OUT));
            let brute = brute_loo(&x, &y, layout, &method);
            assert!(rel_diff(&brute, &f.loo_pred) < 1e-9);
            // Default grid works too.
            let f = fit(&x, &y, layout, &FitMethod::default()).unwrap();
            assert_eq!(f.lambda_quad, 0.0);
            assert!(f.lambda_lin > 0.0);
        }
    }

    #[test]
    fn plain_closed_form_loo_equals_refit() {
        let mut rng = Rng(5);
        let m = 4;
        let t = Truth::new(&mut rng, m, 0.3);
        let layout = quad_layout(m); // p = 15
                                     // n > p: hat-matrix formula.  n ≤ p: explicit refits.
        for &n in &[40usize, 12] {
            let (x, y) = t.sample(&mut rng, n, m, true, 0.2);
            let f = fit(&x, &y, layout, &FitMethod::Plain).unwrap();
            let brute = brute_loo(&x, &y, layout, &FitMethod::Plain);
            let r = rel_diff(&brute, &f.loo_pred);
            assert!(r < 1e-9, "n={n}: rel diff {r:e}");
            if n < 15 {
                // Interpolates the training data.
                assert!(rel_diff(&y, &f.train_pred) < 1e-9);
            }
        }
    }

    #[test]
    fn plain_matches_normal_equations() {
        let mut rng = Rng(6);
        let m = 3;
        let t = Truth::new(&mut rng, m, 0.3);
        let (x, y) = t.sample(&mut rng, 30, m, true, 0.2);
        let f = fit(&x, &y, quad_layout(m), &FitMethod::Plain).unwrap();
        let xtx = x.tr_mul(&x);
        let beta = xtx.cholesky().unwrap().solve(&x.tr_mul(&y));
        assert!(rel_diff(&beta, &f.coef) < 1e-9);
    }

    #[test]
    fn intercept_is_not_penalised() {
        let mut rng = Rng(7);
        let m = 8;
        let t = Truth::new(&mut rng, m, 0.3);
        let layout = quad_layout(m);
        let shift = [100.0, -50.0, 3.0, 40.0, -7.0, 0.5];
        for &n in &[20usize, 80] {
            let (x, y) = t.sample(&mut rng, n, m, true, 0.2);
            let mut y2 = y.clone();
            for (j, &sh) in shift.iter().enumerate() {
                y2.column_mut(j).add_scalar_mut(sh);
            }
            for method in [
                FitMethod::ridge_fixed(1e-3, 1e-2),
                FitMethod::ridge_fixed(10.0, 100.0),
                FitMethod::ridge_fixed(1e4, 1e4),
                FitMethod::default(),
            ] {
                let a = fit(&x, &y, layout, &method).unwrap();
                let b = fit(&x, &y2, layout, &method).unwrap();
                assert_eq!(a.lambda_lin, b.lambda_lin);
                assert_eq!(a.lambda_quad, b.lambda_quad);
                let scale = a.coef.amax();
                for (j, &sh) in shift.iter().enumerate() {
                    assert!((b.coef[(0, j)] - a.coef[(0, j)] - sh).abs() < 1e-9 * scale);
                    for r in 1..a.coef.nrows() {
                        assert!((b.coef[(r, j)] - a.coef[(r, j)]).abs() < 1e-9 * scale);
                    }
                }
                for j in 0..N_OUT {
                    assert!((a.loo_rmse[j] - b.loo_rmse[j]).abs() < 1e-8 * a.loo_rmse[j]);
                }
            }
        }
    }

    /// Mean over outputs of test MSE / test variance.
    fn normalised_test_error(f: &Fit, x: &DMatrix<f64>, y: &DMatrix<f64>) -> f64 {
        let pred = x * &f.coef;
        let n = y.nrows() as f64;
        (0..N_OUT)
            .map(|j| {
                let col = y.column(j);
                let mean = col.sum() / n;
                let var = col.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / n;
                let mse = (col - pred.column(j)).norm_squared() / n;
                mse / var
            })
            .sum::<f64>()
            / N_OUT as f64
    }

    #[test]
    fn ridge_beats_plain_out_of_sample_small_data() {
        let m = 8;
        let layout = quad_layout(m);
        let mut wins = 0;
        let (mut tot_r, mut tot_p) = (0.0, 0.0);
        let seeds = 10;
        for seed in 0..seeds {
            let mut rng = Rng(100 + seed);
            let t = Truth::new(&mut rng, m, 0.3);
            let (x, y) = t.sample(&mut rng, 20, m, true, 0.3);
            let (xt, yt) = t.sample(&mut rng, 2000, m, true, 0.3);
            let r = fit(&x, &y, layout, &FitMethod::default()).unwrap();
            let p = fit(&x, &y, layout, &FitMethod::Plain).unwrap();
            let (er, ep) = (
                normalised_test_error(&r, &xt, &yt),
                normalised_test_error(&p, &xt, &yt),
            );
            tot_r += er;
            tot_p += ep;
            if er < ep {
                wins += 1;
            }
        }
        assert!(tot_r < 0.9 * tot_p, "ridge {tot_r} vs plain {tot_p}");
        assert!(wins >= 8, "ridge won only {wins}/{seeds}");
    }

    #[test]
    fn chosen_lambda_inside_grid_typical_case() {
        // Typical case: 20 rows, dominant linear response, weaker quadratic
        // terms, moderate noise. Most draws must select an interior pair
        // (a few legitimately prefer the strongest quadratic penalty).
        let m = 8;
        let layout = quad_layout(m);
        let grid = FitMethod::default_grid();
        let (lo, hi) = (grid[0], grid[grid.len() - 1]);
        let seeds = 8;
        let mut interior = 0;
        for seed in 0..seeds {
            let mut rng = Rng(200 + seed);
            let t = Truth::new(&mut rng, m, 0.1);
            let (x, y) = t.sample(&mut rng, 20, m, true, 0.3);
            let f = fit(&x, &y, layout, &FitMethod::default()).unwrap();
            if [f.lambda_lin, f.lambda_quad]
                .iter()
                .all(|&l| l > lo && l < hi)
            {
                interior += 1;
            }
            // Quadratic terms are shrunk harder than linear ones here.
            assert!(f.lambda_quad > f.lambda_lin);
            // The selected LOO error is no worse than plain's.
            let p = fit(&x, &y, layout, &FitMethod::Plain).unwrap();
            let score = |g: &Fit| -> f64 { g.loo_rmse.iter().sum() };
            assert!(score(&f) <= score(&p) * 1.0001);
        }
        assert!(interior >= 6, "only {interior}/{seeds} interior choices");
    }

    #[test]
    fn selected_pair_minimises_loo_over_grid() {
        let mut rng = Rng(8);
        let m = 8;
        let t = Truth::new(&mut rng, m, 0.3);
        let (x, y) = t.sample(&mut rng, 20, m, true, 0.3);
        let layout = quad_layout(m);
        let grid = log_grid(1e-3, 1e2, 6);
        let method = FitMethod::Ridge {
            grid_lin: grid.clone(),
            grid_quad: grid.clone(),
        };
        let best = fit(&x, &y, layout, &method).unwrap();
        let var: Vec<f64> = (0..N_OUT).map(|j| y.column(j).variance()).collect();
        let crit = |f: &Fit| -> f64 {
            (0..N_OUT)
                .map(|j| f.loo_rmse[j].powi(2) / var[j])
                .sum::<f64>()
        };
        let cb = crit(&best);
        for &ll in &grid {
            for &lq in &grid {
                let f = fit(&x, &y, layout, &FitMethod::ridge_fixed(ll, lq)).unwrap();
                assert!(cb <= crit(&f) * (1.0 + 1e-12));
            }
        }
    }

    #[test]
    fn per_output_pairs_minimise_each_outputs_loo() {
        let mut rng = Rng(12);
        let m = 8;
        let t = Truth::new(&mut rng, m, 0.3);
        let (x, y) = t.sample(&mut rng, 20, m, true, 0.3);
        let layout = quad_layout(m);
        let grid = log_grid(1e-3, 1e2, 6);
        let method = FitMethod::RidgePerOutput {
            grid_lin: grid.clone(),
            grid_quad: grid.clone(),
        };
        let best = fit(&x, &y, layout, &method).unwrap();
        // Exact LOO: refitting each output at its chosen pair without row i.
        for j in 0..N_OUT {
            let (ll, lq) = best.lambda_per_output[j];
            let fixed = FitMethod::ridge_fixed(ll, lq);
            let f = fit(&x, &y, layout, &fixed).unwrap();
            assert!(
                rel_diff(
                    &f.coef.columns(j, 1).into_owned(),
                    &best.coef.columns(j, 1).into_owned()
                ) < 1e-9
            );
            let brute = brute_loo(&x, &y, layout, &fixed);
            let r = rel_diff(
                &brute.columns(j, 1).into_owned(),
                &best.loo_pred.columns(j, 1).into_owned(),
            );
            assert!(r < 1e-9, "output {j}: rel diff {r:e}");
            for &a in &grid {
                for &b in &grid {
                    let g = fit(&x, &y, layout, &FitMethod::ridge_fixed(a, b)).unwrap();
                    assert!(best.loo_rmse[j] <= g.loo_rmse[j] * (1.0 + 1e-12));
                }
            }
        }
        // Never worse than the shared pair, output by output.
        let shared = fit(
            &x,
            &y,
            layout,
            &FitMethod::Ridge {
                grid_lin: grid.clone(),
                grid_quad: grid,
            },
        )
        .unwrap();
        for j in 0..N_OUT {
            assert!(best.loo_rmse[j] <= shared.loo_rmse[j] * (1.0 + 1e-12));
        }
    }

    #[test]
    fn rejects_bad_input() {
        let mut rng = Rng(9);
        let m = 3;
        let t = Truth::new(&mut rng, m, 0.3);
        let layout = quad_layout(m);
        let (x, y) = t.sample(&mut rng, 10, m, true, 0.1);
        for method in [FitMethod::Plain, FitMethod::default()] {
            let mut xb = x.clone();
            xb[(3, 2)] = f64::NAN;
            assert_eq!(
                fit(&xb, &y, layout, &method).unwrap_err(),
                FitError::NotFinite
            );
            let mut yb = y.clone();
            yb[(0, 5)] = f64::INFINITY;
            assert_eq!(
                fit(&x, &yb, layout, &method).unwrap_err(),
                FitError::NotFinite
            );
            let x1 = x.rows(0, 1).into_owned();
            let y1 = y.rows(0, 1).into_owned();
            assert_eq!(
                fit(&x1, &y1, layout, &method).unwrap_err(),
                FitError::TooFewRows { rows: 1, needed: 2 }
            );
            let bad_layout = FeatureLayout {
                n_lin: 3,
                n_quad: 0,
            };
            assert!(matches!(
                fit(&x, &y, bad_layout, &method),
                Err(FitError::LayoutMismatch { .. })
            ));
            assert!(matches!(
                fit(&x, &y.columns(0, 5).into_owned(), layout, &method),
                Err(FitError::ShapeMismatch { .. })
            ));
            let mut xi = x.clone();
            xi[(0, 0)] = 2.0;
            assert_eq!(
                fit(&xi, &y, layout, &method).unwrap_err(),
                FitError::InterceptColumn
            );
        }
        for bad in [vec![], vec![0.0], vec![1.0, -1.0], vec![f64::NAN]] {
            let method = FitMethod::Ridge {
                grid_lin: bad.clone(),
                grid_quad: vec![1.0],
            };
            assert_eq!(
                fit(&x, &y, layout, &method).unwrap_err(),
                FitError::InvalidGrid
            );
        }
        assert!(!FitError::NotFinite.to_string().is_empty());
    }

    #[test]
    fn two_rows_and_intercept_only() {
        let mut rng = Rng(10);
        let m = 8;
        let t = Truth::new(&mut rng, m, 0.3);
        let layout = quad_layout(m);
        let (x, y) = t.sample(&mut rng, 2, m, true, 0.1);
        for method in [FitMethod::Plain, FitMethod::default()] {
            let f = fit(&x, &y, layout, &method).unwrap();
            assert!(f.loo_pred.iter().all(|v| v.is_finite()));
            assert!(f.coef.iter().all(|v| v.is_finite()));
        }
        // Intercept-only: coefficient is the mean, LOO is the mean of the others.
        let (x, y) = t.sample(&mut rng, 5, 0, false, 1.0);
        let layout0 = FeatureLayout {
            n_lin: 0,
            n_quad: 0,
        };
        for method in [FitMethod::Plain, FitMethod::default()] {
            let f = fit(&x, &y, layout0, &method).unwrap();
            let brute = brute_loo(&x, &y, layout0, &method);
            assert!(rel_diff(&brute, &f.loo_pred) < 1e-12);
        }
    }

    #[test]
    fn quad_only_layout() {
        let mut rng = Rng(11);
        let m = 4;
        let t = Truth::new(&mut rng, m, 0.3);
        let (x, y) = t.sample(&mut rng, 30, m, true, 0.1);
        // Drop the linear block: [1 | quad].
        let mut xq = DMatrix::zeros(30, 1 + 10);
        xq.column_mut(0).fill(1.0);
        xq.columns_mut(1, 10).copy_from(&x.columns(1 + m, 10));
        let layout = FeatureLayout {
            n_lin: 0,
            n_quad: 10,
        };
        let method = FitMethod::ridge_fixed(1.0, 0.7);
        let f = fit(&xq, &y, layout, &method).unwrap();
        assert_eq!((f.lambda_lin, f.lambda_quad), (0.0, 0.7));
        assert!(rel_diff(&brute_loo(&xq, &y, layout, &method), &f.loo_pred) < 1e-9);
    }
}
