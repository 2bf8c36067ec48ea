//! Fitting the 210 models from calibration data and calibrating the detection thresholds from
//! their leave-one-out predictions.

use estimator_core::blob::{n_coefficients, n_model_coefficients, Header, Layout};
use estimator_core::features::{features, ModelKind, N_DOF};
use estimator_core::masks::{FIRST_STAGE, LAST_STAGE, MASKS, N_MODELS, N_SENSORS, N_STAGES, USED};
use nalgebra::DMatrix;

use crate::fit::{fit, FeatureLayout, FitMethod, FittedModel};
use crate::influence::calibrate;
use crate::quantile::normal_quantile_upper;
use crate::screens::{railed, rails, range_screen, TrainWarning, MIN_RAIL_FREE_ROWS};
use estimator_core::influence::{Influence, Table};
use estimator_core::parity::{Parity, PARITY_COEFFICIENTS};
use neck_host::{sensor_names, SimError};
use neck_io::{Calibration, DataError};

/// Default detection level of the influence test, in leave-one-out standard deviations of
/// the influences (see docs/detection.md for how it was chosen).
pub const INFLUENCE_K: f64 = 10.0;

/// Default largest growth of the influences' spread (squared) where the models extrapolate
/// beyond the calibration poses (see [`crate::influence::Reach`]).
pub const MAX_EXTRAPOLATION: f64 = 4.0;

/// Options of a fit.
#[derive(Debug, Clone)]
pub struct TrainOptions {
    /// Linear or quadratic models.
    pub kind: ModelKind,
    /// Ridge (default) or plain least squares.
    pub method: FitMethod,
    /// Per-test false-alarm rate the thresholds are set for.
    pub false_alarm_rate: f64,
    /// Multiplier of the calibrated thresholds (1 = as calibrated).
    pub threshold_scale: f64,
    /// Recorded in the blob: seed of the row selection.
    pub seed: u64,
    /// Detection level of the influence test, in leave-one-out standard deviations.
    pub influence_k: f64,
    /// Largest growth of the influences' spread (squared) where the models extrapolate.
    pub max_extrapolation: f64,
}

impl Default for TrainOptions {
    fn default() -> Self {
        TrainOptions {
            kind: ModelKind::Quadratic,
            method: FitMethod::default(),
            false_alarm_rate: 1e-6,
            threshold_scale: 1.0,
            seed: 0,
            influence_k: INFLUENCE_K,
            max_extrapolation: MAX_EXTRAPOLATION,
        }
    }
}

/// Per-stage figures of a fit, for the summary.
#[derive(Debug, Clone, Default)]
pub struct StageSummary {
    /// Stage (masked sensors).
    pub stage: u8,
    /// Mean over the stage's models of the training RMS error per component.
    pub train_rmse: [f64; N_DOF],
    /// Mean over the stage's models of the leave-one-out RMS error per component.
    pub loo_rmse: [f64; N_DOF],
    /// LOO RMS error of a sub-ensemble's mean prediction.
    pub ensemble_loo_rmse: [f64; N_DOF],
    /// Variance thresholds per component.
    pub threshold: [f64; N_DOF],
    /// Smallest and largest chosen λ (linear, quadratic) over the stage's models and outputs.
    pub lambda_lin: (f64, f64),
    /// Same for the quadratic penalty.
    pub lambda_quad: (f64, f64),
}

/// The result of a fit: header and coefficients of a blob, and what it took.
#[derive(Debug, Clone)]
pub struct Trained {
    /// The blob header.
    pub header: Header,
    /// The coefficients in blob order.
    pub coefficients: Vec<f32>,
    /// Per-stage figures.
    pub stages: Vec<StageSummary>,
    /// Leave-one-out predictions of every model on every calibration row (model, row); on a
    /// row the model was not fitted on (a sensor it reads on its rail), its prediction.
    pub loo: Vec<DMatrix<f64>>,
    /// What `fit` should report: calibration values refused by the range screen, models
    /// fitted on rows with a railed sensor.
    pub warnings: Vec<TrainWarning>,
}

/// Why a fit failed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TrainError {
    /// Bad data, pointing into the file.
    #[error(transparent)]
    Data(#[from] DataError),
    /// The least-squares solver failed for a model.
    #[error("fit of the model masking {} failed: {message}", sensor_names(*.mask))]
    Fit {
        /// Mask of the model.
        mask: u8,
        /// What failed.
        message: String,
    },
    /// Writing the blob failed.
    #[error("cannot encode the blob: {0}")]
    Blob(estimator_core::Error),
}

/// A fit's failure as the tools that fit blobs report it: its bad data pointing into the
/// file (exit code 2), anything else in the trainer's words (exit code 1).
impl From<TrainError> for SimError {
    fn from(e: TrainError) -> Self {
        match e {
            TrainError::Data(d) => SimError::from(d),
            other => SimError::Fit(other.to_string()),
        }
    }
}

/// Standardisation of each sensor: (mean, standard deviation) over the calibration rows.
pub fn standardisation(calib: &Calibration) -> Result<([f64; 8], [f64; 8]), DataError> {
    let n = calib.len() as f64;
    let mut offset = [0.0; 8];
    let mut scale = [0.0; 8];
    for s in 0..N_SENSORS {
        let mean = calib.readings.iter().map(|r| r[s]).sum::<f64>() / n;
        let var = calib
            .readings
            .iter()
            .map(|r| (r[s] - mean).powi(2))
            .sum::<f64>()
            / n;
        if var.sqrt() <= 1e-9 * mean.abs().max(1.0) {
            return Err(DataError::file(
                &calib.file,
                format!(
                    "column l{}: the sensor reads the same value in every calibration row",
                    s + 1
                ),
            ));
        }
        offset[s] = mean;
        scale[s] = var.sqrt();
    }
    Ok((offset, scale))
}

/// Feature matrix of model `model` on the rows of `readings` (standardised with offset/scale),
/// computed in f32 exactly as the core does, then widened.
pub fn feature_matrix(kind: ModelKind, model: usize, z: &[[f32; 8]]) -> DMatrix<f64> {
    let k = N_SENSORS - MASKS[model].count_ones() as usize;
    let nf = kind.n_features(k);
    let used = &USED[model][..k];
    let mut x = DMatrix::zeros(z.len(), nf);
    let mut zu = [0.0f32; N_SENSORS];
    let mut phi = [0.0f32; 45];
    for (r, zr) in z.iter().enumerate() {
        for (slot, &u) in zu.iter_mut().zip(used) {
            *slot = zr[u as usize];
        }
        features(kind, &zu[..k], &mut phi);
        for (c, v) in phi[..nf].iter().enumerate() {
            x[(r, c)] = f64::from(*v);
        }
    }
    x
}

/// Standardised readings, in f32 as the core computes them.
pub fn standardise(readings: &[[f64; 8]], offset: &[f64; 8], scale: &[f64; 8]) -> Vec<[f32; 8]> {
    let (o, s) = (offset.map(|v| v as f32), scale.map(|v| 1.0 / v as f32));
    readings
        .iter()
        .map(|r| std::array::from_fn(|i| (r[i] as f32 - o[i]) * s[i]))
        .collect()
}

/// Fits all 210 models on `calib` and calibrates the thresholds.
///
/// Screens first ([`crate::screens`]): the range of each sensor comes from robust statistics
/// of its column, rows with an absurd value are left out, and the rows where a sensor sits
/// on its rail are not used to fit (nor to calibrate the thresholds of) the models that read
/// that sensor (unless fewer than [`MIN_RAIL_FREE_ROWS`] would remain).
///
/// Thresholds: for every stage, hypothesis and calibration row, the variance of the
/// sub-ensemble's leave-one-out predictions (each model predicting a pose it was not fitted
/// on) is one sample of what a consistent sub-ensemble shows on unseen data. Per stage and
/// component, a log-normal is fitted to those samples and the threshold is its upper quantile
/// at the false-alarm rate, times `threshold_scale`.
pub fn train(calib: &Calibration, opts: &TrainOptions) -> Result<Trained, TrainError> {
    let screen = range_screen(&calib.file, &calib.readings, &calib.lines);
    let mut warnings = screen.outliers.clone();
    let kept;
    let calib = if screen.kept.len() == calib.len() {
        calib
    } else {
        kept = calib.select(&screen.kept);
        &kept
    };
    let (rail_lo, rail_hi) = rails(&calib.readings);
    let n = calib.len();
    let kind = opts.kind;
    let needed = 3;
    if n < needed {
        return Err(DataError::file(
            &calib.file,
            format!(
                "{n} calibration rows: at least {needed} are needed to fit and validate a model"
            ),
        )
        .into());
    }
    let (offset, scale) = standardisation(calib)?;
    let z = standardise(&calib.readings, &offset, &scale);
    let y = DMatrix::from_fn(n, N_DOF, |r, c| calib.poses[r][c]);
    let railed: Vec<u8> = calib
        .readings
        .iter()
        .map(|r| railed(r, &rail_lo, &rail_hi))
        .collect();
    let mut fits: Vec<FittedModel> = Vec::with_capacity(N_MODELS);
    // Per model, whether it was fitted on each row.
    let mut fitted_on: Vec<Vec<bool>> = Vec::with_capacity(N_MODELS);
    for (model, &mask) in MASKS.iter().enumerate() {
        let rows = Rows {
            z: &z,
            y: &y,
            railed: &railed,
        };
        let (f, on) = fit_model(kind, model, mask, rows, &opts.method, &mut warnings)?;
        fits.push(f);
        fitted_on.push(on);
    }
    let coefficients = coefficients_of(kind, &fits);
    let (stages, threshold, accuracy) = stages_of(&fits, &fitted_on, &y, opts);
    let header = Header {
        n_sensors: N_SENSORS as u8,
        kind,
        first_stage: FIRST_STAGE,
        last_stage: LAST_STAGE,
        layout: Layout::FeatureMajorDof6,
        n_models: N_MODELS as u16,
        n_coefficients: coefficients.len() as u32,
        offset: offset.map(|v| v as f32),
        scale: scale.map(|v| v as f32),
        range_lo: screen.lo.map(|v| v as f32),
        range_hi: screen.hi.map(|v| v as f32),
        rail_lo: rail_lo.map(|v| v as f32),
        rail_hi: rail_hi.map(|v| v as f32),
        threshold,
        accuracy,
        false_alarm_rate: opts.false_alarm_rate as f32,
        threshold_scale: opts.threshold_scale as f32,
        train_rows: n as u32,
        seed: opts.seed,
        influence: Influence::inert(),
        parity: Parity::inert(),
    };
    let loo: Vec<DMatrix<f64>> = fits.into_iter().map(|f| f.loo_pred).collect();
    let mut trained = Trained {
        header,
        coefficients,
        stages,
        loo,
        warnings,
    };
    calibrate_influence(&mut trained, calib, &railed, opts)?;
    crate::parity::attach(&mut trained, &z, calib, &railed, &fitted_on, opts);
    Ok(trained)
}

/// The calibration rows as the fits see them: standardised readings, poses, and the sensors
/// on their rail in each row.
#[derive(Clone, Copy)]
struct Rows<'a> {
    z: &'a [[f32; N_SENSORS]],
    y: &'a DMatrix<f64>,
    railed: &'a [u8],
}

/// Fits the model `model` (masking `mask`) on the rows where none of its sensors is on its
/// rail (on every row when fewer than [`MIN_RAIL_FREE_ROWS`] are, with a warning); returns
/// the fit, with one prediction per calibration row, and the rows it was fitted on.
fn fit_model(
    kind: ModelKind,
    model: usize,
    mask: u8,
    rows: Rows<'_>,
    method: &FitMethod,
    warnings: &mut Vec<TrainWarning>,
) -> Result<(FittedModel, Vec<bool>), TrainError> {
    let (z, y) = (rows.z, rows.y);
    let n = y.nrows();
    let x = feature_matrix(kind, model, z);
    let k = x.ncols() - 1;
    let n_lin = N_SENSORS - mask.count_ones() as usize;
    let layout = FeatureLayout {
        n_lin,
        n_quad: k - n_lin,
    };
    let mut on: Vec<bool> = rows.railed.iter().map(|&r| r & !mask == 0).collect();
    let rail_free = on.iter().filter(|&&b| b).count();
    if rail_free < n && rail_free < MIN_RAIL_FREE_ROWS {
        warnings.push(TrainWarning::RailRowsKept { mask, rail_free });
        on = vec![true; n];
    }
    let fit_err = |e: crate::fit::FitError| TrainError::Fit {
        mask,
        message: e.to_string(),
    };
    if on.iter().all(|&b| b) {
        return Ok((fit(&x, y, layout, method).map_err(fit_err)?, on));
    }
    let used: Vec<usize> = (0..n).filter(|&r| on[r]).collect();
    let sub = fit(&x.select_rows(&used), &y.select_rows(&used), layout, method).map_err(fit_err)?;
    // Back to one row per calibration row: the rows left out are predicted by the
    // model, which never saw them.
    let pred = &x * &sub.coef;
    let (mut loo_pred, mut train_pred) = (pred.clone(), pred);
    for (i, &r) in used.iter().enumerate() {
        loo_pred.set_row(r, &sub.loo_pred.row(i));
        train_pred.set_row(r, &sub.train_pred.row(i));
    }
    let f = FittedModel {
        loo_pred,
        train_pred,
        ..sub
    };
    Ok((f, on))
}

/// The blob's coefficients: every model's, feature-major, then the influence test's 8
/// exclusion tables, inert until [`calibrate_influence`] fills them.
fn coefficients_of(kind: ModelKind, fits: &[FittedModel]) -> Vec<f32> {
    let mut coefficients = Vec::with_capacity(n_coefficients(kind));
    for f in fits {
        for r in 0..f.coef.nrows() {
            for d in 0..N_DOF {
                coefficients.push(f.coef[(r, d)] as f32);
            }
        }
    }
    // The influence test's exclusion tables, calibrated below on the blob's own models.
    for _ in 0..N_SENSORS {
        coefficients.extend(Table::INERT.values());
    }
    // The parity check's forward model, fitted last.
    coefficients.extend([0.0f32; PARITY_COEFFICIENTS]);
    coefficients
}

/// Per stage: its summary, and the blob's thresholds and accuracies (f32) from it.
type Stages = (
    Vec<StageSummary>,
    [[f32; N_DOF]; N_STAGES],
    [[f32; N_DOF]; N_STAGES],
);

/// [`stage_summary`] of every stage, and the blob's thresholds and accuracies from them.
fn stages_of(
    fits: &[FittedModel],
    fitted_on: &[Vec<bool>],
    y: &DMatrix<f64>,
    opts: &TrainOptions,
) -> Stages {
    let z_alpha = normal_quantile_upper(opts.false_alarm_rate);
    let mut stages = Vec::new();
    let mut threshold = [[0f32; N_DOF]; N_STAGES];
    let mut accuracy = [[0f32; N_DOF]; N_STAGES];
    for (s, m) in (FIRST_STAGE..=LAST_STAGE).enumerate() {
        let st = stage_summary(m, fits, fitted_on, y, z_alpha, opts.threshold_scale);
        for d in 0..N_DOF {
            threshold[s][d] = st.threshold[d] as f32;
            accuracy[s][d] = st.ensemble_loo_rmse[d] as f32;
        }
        stages.push(st);
    }
    (stages, threshold, accuracy)
}

/// Stage `m`'s errors, penalties and thresholds: the mean training and leave-one-out RMSE of
/// its models, the range of the penalties chosen, and per component the threshold on the
/// sub-ensembles' variance (the upper quantile at `z_alpha` of a log-normal fitted to their
/// leave-one-out variances, times `threshold_scale`).
fn stage_summary(
    m: u8,
    fits: &[FittedModel],
    fitted_on: &[Vec<bool>],
    y: &DMatrix<f64>,
    z_alpha: f64,
    threshold_scale: f64,
) -> StageSummary {
    let n = y.nrows();
    let models: Vec<usize> = (0..N_MODELS)
        .filter(|&i| MASKS[i].count_ones() == m as u32)
        .collect();
    let mut st = StageSummary {
        stage: m,
        lambda_lin: (f64::MAX, 0.0),
        lambda_quad: (f64::MAX, 0.0),
        ..Default::default()
    };
    for &i in &models {
        let f = &fits[i];
        let rows: Vec<usize> = (0..n).filter(|&r| fitted_on[i][r]).collect();
        for d in 0..N_DOF {
            let e: f64 = rows
                .iter()
                .map(|&r| (f.train_pred[(r, d)] - y[(r, d)]).powi(2))
                .sum::<f64>()
                / rows.len() as f64;
            st.train_rmse[d] += e.sqrt() / models.len() as f64;
            st.loo_rmse[d] += f.loo_rmse[d] / models.len() as f64;
        }
        for &(ll, lq) in &f.lambda_per_output {
            st.lambda_lin = (st.lambda_lin.0.min(ll), st.lambda_lin.1.max(ll));
            st.lambda_quad = (st.lambda_quad.0.min(lq), st.lambda_quad.1.max(lq));
        }
    }
    let spread = sub_ensemble_spread(m, fits, fitted_on, y);
    for d in 0..N_DOF {
        let v = &spread.logs[d];
        let mu = v.iter().sum::<f64>() / v.len() as f64;
        let sd = (v.iter().map(|x| (x - mu).powi(2)).sum::<f64>()
            / (v.len() as f64 - 1.0).max(1.0))
        .sqrt();
        st.threshold[d] = (mu + z_alpha * sd).exp() * threshold_scale;
        st.ensemble_loo_rmse[d] = (spread.sq_err[d] / spread.count as f64).sqrt();
    }
    st
}

/// What stage `m`'s sub-ensembles show on the calibration rows, from their members'
/// leave-one-out predictions.
struct Spread {
    /// Per component, the log of each sub-ensemble's variance on each row.
    logs: Vec<Vec<f64>>,
    /// Per component, the sum of the squared errors of the sub-ensembles' means.
    sq_err: [f64; N_DOF],
    /// Sub-ensemble rows counted.
    count: usize,
}

/// [`Spread`] of stage `m`: its sub-ensembles are the hypotheses of m-1 sensors.
fn sub_ensemble_spread(
    m: u8,
    fits: &[FittedModel],
    fitted_on: &[Vec<bool>],
    y: &DMatrix<f64>,
) -> Spread {
    let n = y.nrows();
    let mut logs: Vec<Vec<f64>> = vec![Vec::new(); N_DOF];
    let mut sq_err = [0.0; N_DOF];
    let mut count = 0usize;
    for h in 1u16..256 {
        let h = h as u8;
        if h.count_ones() != m as u32 - 1 {
            continue;
        }
        let members: Vec<usize> = (0..N_MODELS)
            .filter(|&i| MASKS[i].count_ones() == m as u32 && MASKS[i] & h == h)
            .collect();
        for r in 0..n {
            // A row with a member's sensor on its rail: at run time that sensor would be
            // excluded and this sub-ensemble not evaluated.
            if members.iter().any(|&i| !fitted_on[i][r]) {
                continue;
            }
            for d in 0..N_DOF {
                let p: Vec<f64> = members.iter().map(|&i| fits[i].loo_pred[(r, d)]).collect();
                let mean = p.iter().sum::<f64>() / p.len() as f64;
                let var = p.iter().map(|v| (v - mean).powi(2)).sum::<f64>() / p.len() as f64;
                logs[d].push(var.max(1e-12).ln());
                sq_err[d] += (mean - y[(r, d)]).powi(2);
            }
            count += 1;
        }
    }
    Spread {
        logs,
        sq_err,
        count,
    }
}

/// Calibrates the influence test on the models as the core evaluates them (f32, from the
/// blob) and puts its exclusion tables in place of the inert ones.
fn calibrate_influence(
    trained: &mut Trained,
    calib: &Calibration,
    railed: &[u8],
    opts: &TrainOptions,
) -> Result<(), TrainError> {
    let kind = trained.header.kind;
    let blob = neck_host::BlobBuf::new(&trained.to_blob()?);
    let set = estimator_core::ModelSet::from_bytes(blob.bytes()).map_err(TrainError::Blob)?;
    // Rows with a sensor on its rail say nothing about how the models that read it agree.
    let (influence, excluded) = calibrate(
        &set,
        &calib.readings,
        &calib.poses,
        railed,
        MIN_RAIL_FREE_ROWS,
        &trained.loo,
        opts.influence_k,
        opts.max_extrapolation,
    );
    trained.header.influence = influence;
    trained.coefficients.truncate(n_model_coefficients(kind));
    for t in &excluded {
        trained.coefficients.extend(t.values());
    }
    // The parity check's forward model stays a placeholder until crate::parity::attach.
    trained.coefficients.extend([0.0f32; PARITY_COEFFICIENTS]);
    Ok(())
}

impl Trained {
    /// The blob bytes.
    pub fn to_blob(&self) -> Result<Vec<u8>, TrainError> {
        let mut out = vec![
            0u8;
            estimator_core::blob::PREFIX_LEN
                + estimator_core::blob::MAX_HEADER_LEN
                + 4 * self.coefficients.len()
                + 8
        ];
        let n = estimator_core::encode(&self.header, &self.coefficients, &mut out)
            .map_err(TrainError::Blob)?;
        out.truncate(n);
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use neck_host::error::{EXIT_INPUT, EXIT_RUNTIME};
    use std::path::Path;

    #[test]
    fn a_fits_bad_data_is_bad_input_and_a_failed_fit_a_runtime_failure() {
        let fit = SimError::from(TrainError::Fit {
            mask: 3,
            message: "singular".into(),
        });
        assert_eq!(fit.exit_code(), EXIT_RUNTIME);
        assert_eq!(
            fit.to_string(),
            "fit of the model masking l1,l2 failed: singular"
        );
        let data = SimError::from(TrainError::Data(DataError::file(Path::new("c"), "x")));
        assert_eq!(data.exit_code(), EXIT_INPUT);
    }
}
