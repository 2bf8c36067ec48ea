//! `firmware-sim report`: the paper's Table 1, Table 2, Figure 6 and eqs. 9–10, reproduced on
//! the simulated neck over several seeds (one seed = one neck with its own manufacturing
//! offsets, sensor maps, calibration set, test set and trajectory).
//!
//! Per seed: 220 static poses (Latin hypercube over the tensions); 180 of them, drawn at
//! random, are the test set, the other 40 the training pool, whose first 5 / 10 / 20 / 40 rows
//! are the nested training sets. A 300 Hz trajectory (holds and minimum-jerk moves, started
//! from the mid-range tensions) is the dynamic test; no sample of it is used in training.
//!
//! What is evaluated, always through the `estimator-core` that the firmware runs:
//! - 8 sensors: [`Estimator::step`] (a fresh estimator per static pose, one estimator along the
//!   trajectory). With no fault the pose is the mean of the 28 stage-2 models; if the detector
//!   raises a false alarm the pose comes from the sub-ensemble it picked, and that is counted.
//! - 3 and 4 sensors: the single stage-5 / stage-4 models ([`ModelSet::predict`]), every one
//!   of the 56 triples and 70 quadruples.
//! - The model-based baseline: [`ModelBased`] on the nominal geometry, linear reading maps
//!   fitted on the same 20 training poses; static poses start from the straight pose,
//!   the trajectory is warm-started from the previous estimate.
//!
//! Errors are against the noise-free true pose: position = Euclidean distance (mm),
//! orientation = angle of the relative rotation (deg).

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::time::Instant;

use estimator_core::masks::{MASKS, STAGE_LEN, STAGE_START};
use estimator_core::{Estimator, ModelKind, ModelSet};
use host_trainer::fit::FitMethod;
use host_trainer::metrics::{pose_error, MeanSd};
use host_trainer::train::{mask_names, train, TrainOptions};
use host_trainer::BlobBuf;
use nalgebra::{DMatrix, SMatrix};
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use crate::baseline::ModelBased;
use crate::error::SimError;
use crate::neck::{Neck, NeckParams, Pose};
use crate::pipeline::{to_calibration, RATE_HZ};
use crate::progress::{OnProgress, Progress};
use crate::report_files::{error_figure, Staged};
use crate::trajectory::{calibration_poses, trajectory, Sample};
use neck_io::DataError;

/// Static test poses per seed (as in the paper: 200 poses, 20 for training, 180 for testing).
pub const TEST_POSES: usize = 180;
/// Training pool per seed; training sets are its first rows.
pub const POOL_POSES: usize = 40;
/// Training-set sizes of the ablation (Table 2).
pub const TRAIN_SIZES: [usize; 4] = [5, 10, 20, 40];
/// Training-set size of Table 1 and of the baselines (as in the paper).
pub const BASE_TRAIN: usize = 20;

/// Options of the report.
#[derive(Clone, Debug)]
pub struct ReportOptions {
    /// Number of seeds (necks); seeds are `1..=seeds`.
    pub seeds: u64,
    /// Output directory (report.md, CSV files, figure).
    pub out: PathBuf,
    /// Length of the dynamic test trajectory (s) at 300 Hz.
    pub dynamic_seconds: f64,
    /// Worker threads for the seeds.
    pub threads: usize,
    /// Neck design (every seed draws its own manufacturing offsets and sensor maps).
    pub params: NeckParams,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            seeds: 10,
            out: PathBuf::from("report-out"),
            dynamic_seconds: 20.0,
            threads: 2,
            params: NeckParams::default(),
        }
    }
}

/// The report: markdown text and the files written.
#[derive(Clone, Debug)]
pub struct Report {
    /// The whole report as markdown.
    pub markdown: String,
    /// Files written into the output directory.
    pub files: Vec<PathBuf>,
    /// Wall-clock time of the run (s).
    pub seconds: f64,
}

/// A fitted configuration: model kind, fit, training rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
struct Cfg {
    kind: ModelKind,
    fit: Fit,
    n: usize,
}

/// How the models are fitted.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Fit {
    /// The trainer's default: ridge, penalties per model and output by LOO.
    Ridge,
    /// Ridge with one penalty pair per model shared by the 6 outputs.
    Shared,
    /// Minimum-norm least squares, as in the paper.
    Plain,
}

impl Cfg {
    fn kind_name(&self) -> &'static str {
        match self.kind {
            ModelKind::Linear => "Linear",
            ModelKind::Quadratic => "Polynomial",
        }
    }
    fn fit_name(&self) -> &'static str {
        match self.fit {
            Fit::Ridge => "ridge",
            Fit::Shared => "ridge, one λ pair for all outputs",
            Fit::Plain => "plain LS",
        }
    }
    fn options(&self, seed: u64) -> TrainOptions {
        TrainOptions {
            kind: self.kind,
            method: match self.fit {
                Fit::Ridge => FitMethod::default(),
                Fit::Shared => FitMethod::ridge_shared(),
                Fit::Plain => FitMethod::Plain,
            },
            seed,
            ..TrainOptions::default()
        }
    }
}

/// All configurations fitted per seed.
fn configs() -> Vec<Cfg> {
    let mut v = Vec::new();
    for fit in [Fit::Ridge, Fit::Plain] {
        for kind in [ModelKind::Linear, ModelKind::Quadratic] {
            for n in TRAIN_SIZES {
                v.push(Cfg { kind, fit, n });
            }
        }
    }
    v.push(Cfg {
        kind: ModelKind::Quadratic,
        fit: Fit::Shared,
        n: BASE_TRAIN,
    });
    v
}

/// Per-pose errors of one method on one seed.
#[derive(Clone, Debug, Default)]
struct Errors {
    pos: Vec<f64>,
    ori: Vec<f64>,
}

impl Errors {
    fn push(&mut self, est: &Pose, truth: &Pose) {
        let (p, o) = pose_error(est, truth);
        self.pos.push(p);
        self.ori.push(o);
    }
    fn mean(&self) -> (f64, f64) {
        (MeanSd::of(&self.pos).mean, MeanSd::of(&self.ori).mean)
    }
}

/// What one seed produced.
#[derive(Clone, Debug, Default)]
struct SeedResult {
    /// (config, static 8-sensor errors, status counts nominal/degraded/unreliable).
    static8: Vec<(Cfg, Errors, [usize; 3])>,
    /// (config, dynamic errors, status counts) for the 20-pose configurations.
    dynamic8: Vec<(Cfg, Errors, [usize; 3])>,
    /// (config, mask, mean position error, mean orientation error) of single stage-4/5 models.
    singles: Vec<(Cfg, u8, f64, f64)>,
    base_static: Errors,
    base_dynamic: Errors,
    base_static_iter: Vec<u32>,
    base_static_fail: usize,
    base_dynamic_iter: Vec<u32>,
    base_dynamic_fail: usize,
    /// Range of the λ chosen at stage 2 for the 20-pose polynomial ridge fit.
    lambda: ((f64, f64), (f64, f64)),
}

/// Simulated data of one seed.
struct SeedData {
    neck: Neck,
    pool: Vec<Sample>,
    test: Vec<Sample>,
    traj: Vec<Sample>,
}

fn simulate_seed(params: &NeckParams, seed: u64, seconds: f64) -> SeedData {
    let mut neck = Neck::with_params(params.clone(), seed);
    let mut all = calibration_poses(&mut neck, TEST_POSES + POOL_POSES, seed);
    all.shuffle(&mut ChaCha8Rng::seed_from_u64(seed ^ 0x7265_706f_7274));
    let test = all.split_off(POOL_POSES);
    neck.reset_warm_start();
    let traj = trajectory(&mut neck, seconds, RATE_HZ, seed.wrapping_add(1_000_003));
    SeedData {
        neck,
        pool: all,
        test,
        traj,
    }
}

fn f32s(r: &[f64; 8]) -> [f32; 8] {
    r.map(|v| v as f32)
}

fn fit_blob(
    cfg: &Cfg,
    pool: &[Sample],
    seed: u64,
) -> Result<(BlobBuf, host_trainer::Trained), SimError> {
    let calib = to_calibration(&pool[..cfg.n], Path::new("simulated calibration"));
    let trained = train(&calib, &cfg.options(seed))?;
    let blob = trained.to_blob()?;
    Ok((BlobBuf::new(&blob), trained))
}

fn model_set<'a>(buf: &'a BlobBuf) -> Result<ModelSet<'a>, SimError> {
    ModelSet::from_bytes(buf.bytes()).map_err(SimError::Blob)
}

fn run_seed(
    params: &NeckParams,
    seed: u64,
    seconds: f64,
    progress: &Progress<'_>,
) -> Result<SeedResult, SimError> {
    let d = simulate_seed(params, seed, seconds);
    let mut res = SeedResult::default();
    for cfg in configs() {
        let (buf, trained) = fit_blob(&cfg, &d.pool, seed)?;
        let set = model_set(&buf)?;
        let mut errs = Errors::default();
        let mut status = [0usize; 3];
        for s in &d.test {
            let e = Estimator::new(&set).step(&f32s(&s.readings));
            errs.push(&e.pose.map(f64::from), &s.true_pose);
            status[e.status as usize] += 1;
        }
        res.static8.push((cfg, errs, status));
        progress.add(1);
        if cfg.n != BASE_TRAIN || cfg.fit == Fit::Shared {
            continue;
        }
        if cfg.kind == ModelKind::Quadratic && cfg.fit == Fit::Ridge {
            if let Some(st) = trained.stages.first() {
                res.lambda = (st.lambda_lin, st.lambda_quad);
            }
        }
        let mut est = Estimator::new(&set);
        let mut errs = Errors::default();
        let mut status = [0usize; 3];
        for s in &d.traj {
            let e = est.step(&f32s(&s.readings));
            errs.push(&e.pose.map(f64::from), &s.true_pose);
            status[e.status as usize] += 1;
        }
        res.dynamic8.push((cfg, errs, status));
        // Single models of stage 4 (4 sensors) and stage 5 (3 sensors).
        let z: Vec<[f32; 8]> = d
            .test
            .iter()
            .map(|s| set.standardise(&f32s(&s.readings)))
            .collect();
        for stage in [4usize, 5] {
            let first = STAGE_START[stage - 2];
            #[allow(clippy::needless_range_loop)]
            for model in first..first + STAGE_LEN[stage - 2] {
                let mut e = Errors::default();
                for (zi, s) in z.iter().zip(&d.test) {
                    e.push(&set.predict(model, zi).map(f64::from), &s.true_pose);
                }
                let (p, o) = e.mean();
                res.singles.push((cfg, MASKS[model], p, o));
            }
        }
    }
    // Model-based baseline, calibrated on the same 20 poses.
    let nominal = d.neck.nominal_geometry().clone();
    let mut mb = ModelBased::calibrate(nominal, &d.pool[..BASE_TRAIN]);
    for s in &d.test {
        mb.reset();
        let r = mb.estimate(&s.readings);
        res.base_static.push(&r.pose, &s.true_pose);
        res.base_static_iter.push(r.iterations);
        res.base_static_fail += usize::from(!r.converged);
    }
    mb.reset();
    for s in &d.traj {
        let r = mb.estimate(&s.readings);
        res.base_dynamic.push(&r.pose, &s.true_pose);
        res.base_dynamic_iter.push(r.iterations);
        res.base_dynamic_fail += usize::from(!r.converged);
    }
    Ok(res)
}

/// Host runtime per prediction (µs), measured on seed 1's trajectory.
#[derive(Clone, Copy, Debug, Default)]
struct Timing {
    base: (MeanSd, f64),
    step_lin: (MeanSd, f64),
    step_poly: (MeanSd, f64),
    ens_lin: (MeanSd, f64),
    ens_poly: (MeanSd, f64),
}

/// Mean ± sd over batches of `BATCH` calls, per call, in µs.
const BATCH: usize = 50;

fn time_batches(n: usize, mut f: impl FnMut(usize)) -> (MeanSd, f64) {
    let mut per_call = Vec::new();
    let mut i = 0;
    while i + BATCH <= n {
        let t = Instant::now();
        for k in i..i + BATCH {
            f(k);
        }
        per_call.push(t.elapsed().as_secs_f64() * 1e6 / BATCH as f64);
        i += BATCH;
    }
    let m = MeanSd::of(&per_call);
    per_call.sort_by(f64::total_cmp);
    let median = per_call
        .get(per_call.len() / 2)
        .copied()
        .unwrap_or(f64::NAN);
    (m, median)
}

fn timing(params: &NeckParams, seconds: f64) -> Result<Timing, SimError> {
    let d = simulate_seed(params, 1, seconds.min(10.0));
    let readings: Vec<[f32; 8]> = d.traj.iter().map(|s| f32s(&s.readings)).collect();
    let mut t = Timing::default();
    let mut mb = ModelBased::calibrate(d.neck.nominal_geometry().clone(), &d.pool[..BASE_TRAIN]);
    t.base = time_batches(d.traj.len(), |k| {
        std::hint::black_box(mb.estimate(&d.traj[k].readings));
    });
    for kind in [ModelKind::Linear, ModelKind::Quadratic] {
        let cfg = Cfg {
            kind,
            fit: Fit::Ridge,
            n: BASE_TRAIN,
        };
        let (buf, _) = fit_blob(&cfg, &d.pool, 1)?;
        let set = model_set(&buf)?;
        let mut est = Estimator::new(&set);
        let step = time_batches(readings.len(), |k| {
            std::hint::black_box(est.step(std::hint::black_box(&readings[k])));
        });
        let ens = time_batches(readings.len(), |k| {
            let z = set.standardise(std::hint::black_box(&readings[k]));
            let mut acc = [0f32; 6];
            for model in 0..STAGE_LEN[0] {
                let p = set.predict(model, &z);
                for (a, v) in acc.iter_mut().zip(p) {
                    *a += v / STAGE_LEN[0] as f32;
                }
            }
            std::hint::black_box(acc);
        });
        match kind {
            ModelKind::Linear => (t.step_lin, t.ens_lin) = (step, ens),
            ModelKind::Quadratic => (t.step_poly, t.ens_poly) = (step, ens),
        }
    }
    Ok(t)
}

/// Learned linear coefficients of the tendon-only model vs the linearised geometric model.
struct Coefficients {
    learned: SMatrix<f64, 6, 4>,
    pinv_nominal: SMatrix<f64, 6, 4>,
    manifold: SMatrix<f64, 6, 4>,
}

fn coefficients(params: &NeckParams) -> Result<Coefficients, SimError> {
    let d = simulate_seed(params, 1, 1.0);
    let cfg = Cfg {
        kind: ModelKind::Linear,
        fit: Fit::Ridge,
        n: BASE_TRAIN,
    };
    let (buf, _) = fit_blob(&cfg, &d.pool, 1)?;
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
fn tension_jacobians(neck: &Neck) -> (SMatrix<f64, 6, 4>, SMatrix<f64, 8, 4>) {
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
fn blind_direction(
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

fn fmt_ms(m: &MeanSd, p: usize) -> String {
    format!("{:.p$} ± {:.p$}", m.mean, m.sd)
}

fn fmt_t(t: &(MeanSd, f64), p: usize) -> String {
    format!("{} (median {:.p$})", fmt_ms(&t.0, p), t.1)
}

/// Pooled statistics over seeds: mean ± sd over all poses, and sd of the per-seed means.
struct Pooled {
    pos: MeanSd,
    ori: MeanSd,
    seed_pos_sd: f64,
    seed_ori_sd: f64,
}

fn pool(per_seed: &[&Errors]) -> Pooled {
    let pos: Vec<f64> = per_seed
        .iter()
        .flat_map(|e| e.pos.iter().copied())
        .collect();
    let ori: Vec<f64> = per_seed
        .iter()
        .flat_map(|e| e.ori.iter().copied())
        .collect();
    let sp: Vec<f64> = per_seed.iter().map(|e| e.mean().0).collect();
    let so: Vec<f64> = per_seed.iter().map(|e| e.mean().1).collect();
    Pooled {
        pos: MeanSd::of(&pos),
        ori: MeanSd::of(&ori),
        seed_pos_sd: MeanSd::of(&sp).sd,
        seed_ori_sd: MeanSd::of(&so).sd,
    }
}

fn sensors_label(mask: u8) -> String {
    mask_names(!mask)
}

/// Runs the report: simulate, fit, evaluate, write `report.md`, CSV files and the figure.
/// The files are written together at the end (each to a temporary file renamed into place):
/// a report that fails leaves the old files as they were and no partial file.
pub fn run(opts: &ReportOptions) -> Result<Report, SimError> {
    run_with_progress(opts, None)
}

/// Units of work of [`run`] as its progress counts them: every fitted configuration of every
/// seed, the timing and the coefficients.
pub fn work(opts: &ReportOptions) -> u64 {
    opts.seeds * configs().len() as u64 + 2
}

/// [`run`], telling `progress` (if any) the units of work done ([`work`]).
pub fn run_with_progress(
    opts: &ReportOptions,
    progress: Option<OnProgress<'_>>,
) -> Result<Report, SimError> {
    let start = Instant::now();
    if opts.seeds == 0 {
        return Err(SimError::Usage("--seeds must be at least 1".into()));
    }
    std::fs::create_dir_all(&opts.out)
        .map_err(|e| DataError::io(&opts.out, "create directory", &e))?;
    let progress = Progress::new(work(opts), progress);
    let seeds: Vec<u64> = (1..=opts.seeds).collect();
    let threads = opts.threads.clamp(1, 16);
    let mut results: Vec<(u64, Result<SeedResult, SimError>)> = Vec::new();
    std::thread::scope(|sc| {
        let handles: Vec<_> = (0..threads)
            .map(|w| {
                let seeds = &seeds;
                let secs = opts.dynamic_seconds;
                let params = &opts.params;
                let progress = &progress;
                sc.spawn(move || {
                    seeds
                        .iter()
                        .skip(w)
                        .step_by(threads)
                        .map(|&s| (s, run_seed(params, s, secs, progress)))
                        .collect::<Vec<_>>()
                })
            })
            .collect();
        for h in handles {
            match h.join() {
                Ok(v) => results.extend(v),
                Err(_) => results.push((0, Err(SimError::WorkerPanicked))),
            }
        }
    });
    results.sort_by_key(|(s, _)| *s);
    let mut per_seed = Vec::new();
    for (seed, r) in results {
        per_seed.push(r.map_err(|e| SimError::Seed {
            seed,
            source: Box::new(e),
        })?);
    }
    let timing = timing(&opts.params, opts.dynamic_seconds)?;
    progress.add(1);
    let coef = coefficients(&opts.params)?;
    progress.add(1);
    let mut files = Staged::default();
    let md = render(opts, &per_seed, &timing, &coef, &mut files, start)?;
    files.text(&opts.out.join("report.md"), &md)?;
    let mut files = files.commit()?;
    // report.md first.
    files.rotate_right(1);
    Ok(Report {
        markdown: md,
        files,
        seconds: start.elapsed().as_secs_f64(),
    })
}

fn static_of(r: &[SeedResult], cfg: Cfg) -> Vec<&Errors> {
    r.iter()
        .filter_map(|s| {
            s.static8
                .iter()
                .find(|(c, _, _)| *c == cfg)
                .map(|(_, e, _)| e)
        })
        .collect()
}

fn dynamic_of(r: &[SeedResult], cfg: Cfg) -> Vec<&Errors> {
    r.iter()
        .filter_map(|s| {
            s.dynamic8
                .iter()
                .find(|(c, _, _)| *c == cfg)
                .map(|(_, e, _)| e)
        })
        .collect()
}

fn status_of(r: &[SeedResult], cfg: Cfg, dynamic: bool) -> [usize; 3] {
    let mut out = [0; 3];
    for s in r {
        let list = if dynamic { &s.dynamic8 } else { &s.static8 };
        if let Some((_, _, st)) = list.iter().find(|(c, _, _)| *c == cfg) {
            for k in 0..3 {
                out[k] += st[k];
            }
        }
    }
    out
}

/// Per mask of a single-model subset, over seeds: mean of the per-seed mean errors.
fn subset_means(r: &[SeedResult], cfg: Cfg, n_used: u32) -> Vec<(u8, f64, f64)> {
    let mut out: Vec<(u8, f64, f64)> = Vec::new();
    for &mask in MASKS.iter().filter(|m| 8 - m.count_ones() == n_used) {
        let v: Vec<(f64, f64)> = r
            .iter()
            .flat_map(|s| s.singles.iter())
            .filter(|(c, m, _, _)| *c == cfg && *m == mask)
            .map(|(_, _, p, o)| (*p, *o))
            .collect();
        if v.is_empty() {
            continue;
        }
        let n = v.len() as f64;
        out.push((
            mask,
            v.iter().map(|x| x.0).sum::<f64>() / n,
            v.iter().map(|x| x.1).sum::<f64>() / n,
        ));
    }
    out
}

fn subset_seed_errors(r: &[SeedResult], cfg: Cfg, mask: u8) -> (MeanSd, MeanSd) {
    let v: Vec<(f64, f64)> = r
        .iter()
        .flat_map(|s| s.singles.iter())
        .filter(|(c, m, _, _)| *c == cfg && *m == mask)
        .map(|(_, _, p, o)| (*p, *o))
        .collect();
    (
        MeanSd::of(&v.iter().map(|x| x.0).collect::<Vec<_>>()),
        MeanSd::of(&v.iter().map(|x| x.1).collect::<Vec<_>>()),
    )
}

fn matrix_md(m: &SMatrix<f64, 6, 4>) -> String {
    let names = [
        "x (mm/mm)",
        "y (mm/mm)",
        "z (mm/mm)",
        "θx (deg/mm)",
        "θy (deg/mm)",
        "θz (deg/mm)",
    ];
    let mut s = String::from("| | l1 | l2 | l3 | l4 |\n|---|---|---|---|---|\n");
    for (r, name) in names.iter().enumerate() {
        let _ = writeln!(
            s,
            "| {name} | {:.2} | {:.2} | {:.2} | {:.2} |",
            m[(r, 0)],
            m[(r, 1)],
            m[(r, 2)],
            m[(r, 3)]
        );
    }
    s
}

#[allow(clippy::too_many_lines)]
fn render(
    opts: &ReportOptions,
    r: &[SeedResult],
    t: &Timing,
    coef: &Coefficients,
    files: &mut Staged,
    start: Instant,
) -> Result<String, SimError> {
    let ns = r.len();
    let lin = Cfg {
        kind: ModelKind::Linear,
        fit: Fit::Ridge,
        n: BASE_TRAIN,
    };
    let poly = Cfg {
        kind: ModelKind::Quadratic,
        ..lin
    };
    let poly_plain = Cfg {
        fit: Fit::Plain,
        ..poly
    };
    let lin_plain = Cfg {
        fit: Fit::Plain,
        ..lin
    };
    let poly_shared = Cfg {
        fit: Fit::Shared,
        ..poly
    };
    let base_s: Vec<&Errors> = r.iter().map(|s| &s.base_static).collect();
    let base_d: Vec<&Errors> = r.iter().map(|s| &s.base_dynamic).collect();
    let bs = pool(&base_s);
    let bd = pool(&base_d);
    let cols = [lin, poly, poly_plain];
    let st: Vec<Pooled> = cols.iter().map(|c| pool(&static_of(r, *c))).collect();
    let dy: Vec<Pooled> = cols.iter().map(|c| pool(&dynamic_of(r, *c))).collect();

    let mut md = String::new();
    let _ = writeln!(
        md,
        "# neck-pose on the simulator: the paper's Tables 1 and 2\n"
    );
    let _ = writeln!(
        md,
        "{ns} seeds (necks); per seed {TEST_POSES} static test poses, training on {BASE_TRAIN} other poses (Table 2: 5–40), \
         a {:.0} s trajectory at 300 Hz for the dynamic error. Errors against the noise-free true pose; \
         mean ± sd over all poses of all seeds (the last columns of Table 2: sd of the per-seed means). \
         Learned models: through `estimator-core` (`Estimator::step`, 8 sensors; single stage-4/5 models for 4/3 sensors). \
         Fit: `ridge` = the trainer's default (penalties per model and output by closed-form leave-one-out), \
         `plain LS` = minimum-norm least squares as in the paper.\n",
        opts.dynamic_seconds
    );

    // ---------------------------------------------------------------- Table 1
    let _ = writeln!(md, "## Table 1: runtime and error\n");
    let _ = writeln!(
        md,
        "| | Model-based | Linear | Polynomial | Polynomial, plain LS |\n|---|---|---|---|---|"
    );
    let _ = writeln!(
        md,
        "| Runtime per prediction, host (µs) | {} | {} | {} | = Polynomial |",
        fmt_t(&t.base, 1),
        fmt_t(&t.step_lin, 2),
        fmt_t(&t.step_poly, 2)
    );
    let _ = writeln!(
        md,
        "| of which the 28-model ensemble prediction (µs) | – | {} | {} | |",
        fmt_t(&t.ens_lin, 2),
        fmt_t(&t.ens_poly, 2)
    );
    let _ = writeln!(md, "| **Static** | | | | |");
    let _ = writeln!(
        md,
        "| Error in position (mm) | {} | {} | {} | {} |",
        fmt_ms(&bs.pos, 3),
        fmt_ms(&st[0].pos, 3),
        fmt_ms(&st[1].pos, 3),
        fmt_ms(&st[2].pos, 3)
    );
    let _ = writeln!(
        md,
        "| Error in orientation (deg) | {} | {} | {} | {} |",
        fmt_ms(&bs.ori, 3),
        fmt_ms(&st[0].ori, 3),
        fmt_ms(&st[1].ori, 3),
        fmt_ms(&st[2].ori, 3)
    );
    let _ = writeln!(md, "| **Dynamic** | | | | |");
    let _ = writeln!(
        md,
        "| Error in position (mm) | {} | {} | {} | {} |",
        fmt_ms(&bd.pos, 3),
        fmt_ms(&dy[0].pos, 3),
        fmt_ms(&dy[1].pos, 3),
        fmt_ms(&dy[2].pos, 3)
    );
    let _ = writeln!(
        md,
        "| Error in orientation (deg) | {} | {} | {} | {} |",
        fmt_ms(&bd.ori, 3),
        fmt_ms(&dy[0].ori, 3),
        fmt_ms(&dy[1].ori, 3),
        fmt_ms(&dy[2].ori, 3)
    );
    let _ = writeln!(
        md,
        "\nRuntime: mean ± sd (and median) over batches of {BATCH} calls, per call, on seed 1's trajectory, release build, this machine \
         (2 shared cores). Model-based = one warm-started Levenberg–Marquardt solve (`ModelBased::estimate`); \
         Linear / Polynomial = one full `Estimator::step` (input screening, the 8 stage-2 sub-ensemble tests over \
         the 28 models, the pose), and below it the 28-model mean alone (standardise + 28 × `ModelSet::predict`).\n"
    );
    let it_s: Vec<f64> = r
        .iter()
        .flat_map(|s| s.base_static_iter.iter().map(|&v| f64::from(v)))
        .collect();
    let it_d: Vec<f64> = r
        .iter()
        .flat_map(|s| s.base_dynamic_iter.iter().map(|&v| f64::from(v)))
        .collect();
    let max_s = it_s.iter().copied().fold(0.0, f64::max);
    let max_d = it_d.iter().copied().fold(0.0, f64::max);
    let fail_s: usize = r.iter().map(|s| s.base_static_fail).sum();
    let fail_d: usize = r.iter().map(|s| s.base_dynamic_fail).sum();
    let _ = writeln!(
        md,
        "Model-based baseline, Levenberg–Marquardt: static (from the straight pose) {} iterations (max {max_s:.0}), \
         {fail_s} of {} solves not converged; dynamic (warm-started) {} iterations (max {max_d:.0}), {fail_d} of {} not converged.\n",
        fmt_ms(&MeanSd::of(&it_s), 1),
        it_s.len(),
        fmt_ms(&MeanSd::of(&it_d), 1),
        it_d.len()
    );
    let fa_s = status_of(r, poly, false);
    let fa_d = status_of(r, poly, true);
    let _ = writeln!(
        md,
        "Detector on clean data (polynomial, 20 poses): static {} nominal / {} degraded / {} unreliable; \
         dynamic {} / {} / {} samples.\n",
        fa_s[0], fa_s[1], fa_s[2], fa_d[0], fa_d[1], fa_d[2]
    );

    // Targets.
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::INFINITY };
    let rb = (
        ratio(bs.pos.mean, st[1].pos.mean),
        ratio(bs.ori.mean, st[1].ori.mean),
    );
    let rp = (
        ratio(st[2].pos.mean, st[1].pos.mean),
        ratio(st[2].ori.mean, st[1].ori.mean),
    );
    let ok = |v: f64, target: f64| if v >= target { "met" } else { "NOT met" };
    let _ = writeln!(
        md,
        "### Figures to reach (polynomial, 20 poses, 8 sensors, static)\n"
    );
    let _ = writeln!(
        md,
        "| ratio of mean errors | position | orientation | target |\n|---|---|---|---|"
    );
    let _ = writeln!(
        md,
        "| model-based / polynomial | {:.1}× ({}) | {:.1}× ({}) | ≥ 5× |",
        rb.0,
        ok(rb.0, 5.0),
        rb.1,
        ok(rb.1, 5.0)
    );
    let _ = writeln!(
        md,
        "| plain LS / ridge (polynomial) | {:.1}× ({}) | {:.1}× ({}) | ≥ 1.5× |",
        rp.0,
        ok(rp.0, 1.5),
        rp.1,
        ok(rp.1, 1.5)
    );
    let per_seed_ok = r
        .iter()
        .filter(|s| {
            let p = s
                .static8
                .iter()
                .find(|(c, _, _)| *c == poly)
                .map(|(_, e, _)| e.mean());
            let q = s
                .static8
                .iter()
                .find(|(c, _, _)| *c == poly_plain)
                .map(|(_, e, _)| e.mean());
            let b = s.base_static.mean();
            match (p, q) {
                (Some(p), Some(q)) => {
                    b.0 >= 5.0 * p.0 && b.1 >= 5.0 * p.1 && q.0 >= 1.5 * p.0 && q.1 >= 1.5 * p.1
                }
                _ => false,
            }
        })
        .count();
    let _ = writeln!(
        md,
        "\nSeeds on which all four ratios hold individually: {per_seed_ok} of {ns}.\n"
    );
    let (ll, lq) = (
        r.iter().map(|s| s.lambda.0 .0).fold(f64::MAX, f64::min),
        r.iter().map(|s| s.lambda.1 .1).fold(0.0, f64::max),
    );
    let _ = writeln!(
        md,
        "Chosen penalties (polynomial, 20 poses, stage 2, all seeds and outputs): λ_lin from {ll:.0e}, λ_quad up to {lq:.0e}.\n"
    );

    // ---------------------------------------------------------------- Table 2
    let _ = writeln!(md, "## Table 2: ablation\n");
    let _ = writeln!(
        md,
        "| | Position error (mm) | Orientation error (deg) | sd of seed means (mm / deg) | paper, real neck (mm / deg) |\n|---|---|---|---|---|"
    );
    let mut csv2 = String::from(
        "row,pos_mean_mm,pos_sd_mm,ori_mean_deg,ori_sd_deg,seed_sd_pos_mm,seed_sd_ori_deg\n",
    );
    let mut row = |md: &mut String, name: &str, p: &Pooled| {
        let _ = writeln!(
            md,
            "| {name} | {} | {} | {:.3} / {:.3} | {} |",
            fmt_ms(&p.pos, 3),
            fmt_ms(&p.ori, 3),
            p.seed_pos_sd,
            p.seed_ori_sd,
            paper_value(name)
        );
        let _ = writeln!(
            csv2,
            "\"{name}\",{:.5},{:.5},{:.5},{:.5},{:.5},{:.5}",
            p.pos.mean, p.pos.sd, p.ori.mean, p.ori.sd, p.seed_pos_sd, p.seed_ori_sd
        );
    };
    row(&mut md, "Model-based", &bs);
    for cfg in [lin, poly, lin_plain, poly_plain] {
        let name = format!(
            "{} baseline (20 poses, 8 sensors), {}",
            cfg.kind_name(),
            cfg.fit_name()
        );
        row(&mut md, &name, &pool(&static_of(r, cfg)));
    }
    row(
        &mut md,
        "Polynomial baseline (20 poses, 8 sensors), ridge, one λ pair for all outputs",
        &pool(&static_of(r, poly_shared)),
    );
    for fit in [Fit::Ridge, Fit::Plain] {
        for n in TRAIN_SIZES {
            if n == BASE_TRAIN {
                continue;
            }
            let cfg = Cfg { n, fit, ..poly };
            let name = format!("Polynomial ({n} datapoints), {}", cfg.fit_name());
            row(&mut md, &name, &pool(&static_of(r, cfg)));
        }
    }
    // 3 and 4 sensors: single models.
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "3 and 4 sensors: the single stage-5 / stage-4 models (20 poses, ridge unless marked). \
         \"all\" = mean over every triple / quadruple and seed; best / worst by mean position + orientation error over the seeds \
         (mm + deg), ± the sd of the per-seed means.\n"
    );
    let _ = writeln!(
        md,
        "Paper (real neck, which sensors not stated): linear 3 sensors 1.0 ± 0.7 mm / 1.2 ± 1.0°, 4 sensors 0.4 ± 0.3 / 0.5 ± 0.6; \
         polynomial 3 sensors 0.9 ± 0.6 / 1.2 ± 0.9, 4 sensors 0.1 ± 0.1 / 0.1 ± 0.1.\n\n\
         | | sensors | Position error (mm) | Orientation error (deg) |\n|---|---|---|---|"
    );
    let mut csv_sub = String::from("kind,fit,n_sensors,sensors,pos_mean_mm,ori_mean_deg\n");
    let mut weak = Vec::new();
    for cfg in [lin, poly, poly_plain] {
        for n_used in [3u32, 4] {
            let means = subset_means(r, cfg, n_used);
            for (mask, p, o) in &means {
                let _ = writeln!(
                    csv_sub,
                    "{},{},{n_used},\"{}\",{p:.5},{o:.5}",
                    cfg.kind_name(),
                    cfg.fit_name(),
                    sensors_label(*mask)
                );
            }
            if means.is_empty() {
                continue;
            }
            let all_p = means.iter().map(|m| m.1).sum::<f64>() / means.len() as f64;
            let all_o = means.iter().map(|m| m.2).sum::<f64>() / means.len() as f64;
            let mut sorted = means.clone();
            sorted.sort_by(|a, b| (a.1 + a.2).total_cmp(&(b.1 + b.2)));
            let label = format!(
                "{} ({n_used} sensors){}",
                cfg.kind_name(),
                if cfg.fit == Fit::Plain {
                    ", plain LS"
                } else {
                    ""
                }
            );
            let _ = writeln!(
                md,
                "| {label}, all | {} sets | {all_p:.3} | {all_o:.3} |",
                means.len()
            );
            let fmt_row = |mask: u8| {
                let (p, o) = subset_seed_errors(r, cfg, mask);
                (fmt_ms(&p, 3), fmt_ms(&o, 3))
            };
            if n_used == 4 {
                let (p, o) = fmt_row(0xf0);
                let _ = writeln!(md, "| {label}, tendons only | l1,l2,l3,l4 | {p} | {o} |");
            }
            for (tag, m) in [("best", sorted[0].0), ("worst", sorted[sorted.len() - 1].0)] {
                let (p, o) = fmt_row(m);
                let _ = writeln!(md, "| {label}, {tag} | {} | {p} | {o} |", sensors_label(m));
            }
            if n_used == 3 && cfg == poly {
                weak = sorted;
            }
        }
    }

    // Which triples are weak, from the geometry (seed 1's neck, linearised at mid tensions).
    if !weak.is_empty() {
        let neck = Neck::with_params(opts.params.clone(), 1);
        let (dq, dl) = tension_jacobians(&neck);
        let (lo, hi) = neck.tension_range();
        let t_sd = (hi - lo) / 12f64.sqrt();
        let _ = writeln!(
            md,
            "\n### Why some triples are weak\n\n\
             The neck's static poses form a 4-dimensional family (4 tendon tensions). Three readings cannot pin down 4 \
             coordinates: each triple is blind to one direction of tension change — the null space of its 3×4 reading \
             Jacobian ∂l/∂T. The table shows, for the 5 best and 5 worst triples (polynomial, ridge), the pose change along \
             that blind direction for one standard deviation of the calibration tensions ({t_sd:.1} N), linearised at mid-range \
             tensions on seed 1's neck, and its largest component. A regression can only predict that part of the pose \
             from its correlation with what the triple does see, so the blind-direction size predicts the error.\n"
        );
        let _ = writeln!(
            md,
            "| rank | sensors | measured error (mm / deg) | blind direction: position (mm) | orientation (deg) | largest component |\n|---|---|---|---|---|---|"
        );
        let nshow = 5.min(weak.len() / 2);
        let idx: Vec<usize> = (0..nshow).chain(weak.len() - nshow..weak.len()).collect();
        for i in idx {
            let (mask, p, o) = weak[i];
            let used: Vec<usize> = (0..8).filter(|s| mask & (1 << s) == 0).collect();
            let (bp, bo, comp) = blind_direction(&dq, &dl, &used, t_sd);
            let _ = writeln!(
                md,
                "| {} | {} | {p:.3} / {o:.3} | {bp:.2} | {bo:.2} | {comp} |",
                i + 1,
                sensors_label(mask)
            );
        }
        // Correlation between predicted and measured.
        let pairs: Vec<(f64, f64)> = weak
            .iter()
            .map(|(mask, p, o)| {
                let used: Vec<usize> = (0..8).filter(|s| mask & (1 << s) == 0).collect();
                let (bp, bo, _) = blind_direction(&dq, &dl, &used, t_sd);
                (bp + bo, p + o)
            })
            .collect();
        let _ = writeln!(
            md,
            "\nRank correlation (Spearman) between blind-direction size and measured error over all 56 triples: {:.2}.\n",
            spearman(&pairs)
        );
    }

    // ---------------------------------------------------------------- Coefficients
    let _ = writeln!(
        md,
        "## Learned linear coefficients vs the linearised model (eqs. 9–10)\n"
    );
    let _ = writeln!(
        md,
        "Seed 1, linear model on the 4 tendon readings (the stage-4 model masking l5..l8), 20 poses, ridge; \
         coefficients in pose units per mm of reading (the blob's coefficients divided by the sensor scales).\n\n\
         Learned (eq. 9):\n\n{}\n\
         Linearised geometric model at the straight pose, ∂q/∂l as the pseudo-inverse of the nominal 4×6 length \
         Jacobian (eq. 10; 4 lengths cannot determine 6 DoF, so this is the minimum-norm inverse):\n\n{}\n\
         Linearised along the equilibrium family (the poses tendon tension can reach): ∂q/∂T·(∂l/∂T)⁻¹ at equal \
         mid-range tensions on the true neck:\n\n{}",
        matrix_md(&coef.learned),
        matrix_md(&coef.pinv_nominal),
        matrix_md(&coef.manifold)
    );
    let rel = |a: &SMatrix<f64, 6, 4>, b: &SMatrix<f64, 6, 4>| (a - b).norm() / b.norm();
    let signs = |a: &SMatrix<f64, 6, 4>, b: &SMatrix<f64, 6, 4>| {
        a.iter()
            .zip(b.iter())
            .filter(|(x, y)| x.abs() > 0.05 && y.abs() > 0.05 && x.signum() == y.signum())
            .count()
    };
    let big = |b: &SMatrix<f64, 6, 4>| b.iter().filter(|y| y.abs() > 0.05).count();
    let _ = writeln!(
        md,
        "Relative difference ‖learned − M‖/‖M‖: {:.2} to the pseudo-inverse (eq. 10), {:.2} to the equilibrium-family \
         linearisation; signs agree on {} of {} and {} of {} entries larger than 0.05. \
         The calibration poses lie on the 4-dimensional equilibrium family, where (for example) x moves with θy, so the \
         regression attributes to each tendon the whole coupled pose change, whereas the minimum-norm inverse spreads a \
         length change over all 6 DoF as if any pose were reachable — the paper's observation that \"the magnitude of \
         the values differs largely\".\n",
        rel(&coef.learned, &coef.pinv_nominal),
        rel(&coef.learned, &coef.manifold),
        signs(&coef.learned, &coef.pinv_nominal),
        big(&coef.pinv_nominal),
        signs(&coef.learned, &coef.manifold),
        big(&coef.manifold)
    );

    // ---------------------------------------------------------------- Figure 6
    let fig = opts.out.join("fig6_error_distribution.png");
    let poly_s = static_of(r, poly);
    let lin_s = static_of(r, lin);
    let collect = |v: &[&Errors], f: fn(&Errors) -> &Vec<f64>| -> Vec<f64> {
        v.iter().flat_map(|e| f(e).iter().copied()).collect()
    };
    let series = [
        (
            "model-based",
            collect(&base_s, |e| &e.pos),
            collect(&base_s, |e| &e.ori),
        ),
        (
            "linear",
            collect(&lin_s, |e| &e.pos),
            collect(&lin_s, |e| &e.ori),
        ),
        (
            "polynomial",
            collect(&poly_s, |e| &e.pos),
            collect(&poly_s, |e| &e.ori),
        ),
    ];
    files.figure(&fig, |tmp| error_figure(tmp, &fig, &series))?;
    let _ = writeln!(
        md,
        "## Figure 6: error distributions\n\n`{}`: histograms of the static position and orientation errors of the \
         {} test poses of all seeds, model-based vs linear vs polynomial (20 poses, 8 sensors).\n",
        fig.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default(),
        TEST_POSES * ns
    );

    // ---------------------------------------------------------------- CSV
    let mut csv1 = String::from("metric,model_based,linear,polynomial,polynomial_plain\n");
    let _ = writeln!(
        csv1,
        "runtime_us_mean,{:.4},{:.4},{:.4},\nruntime_us_sd,{:.4},{:.4},{:.4},",
        t.base.0.mean,
        t.step_lin.0.mean,
        t.step_poly.0.mean,
        t.base.0.sd,
        t.step_lin.0.sd,
        t.step_poly.0.sd
    );
    for (name, b, v) in [("static", &bs, &st), ("dynamic", &bd, &dy)] {
        let _ = writeln!(
            csv1,
            "{name}_pos_mm_mean,{:.5},{:.5},{:.5},{:.5}\n{name}_pos_mm_sd,{:.5},{:.5},{:.5},{:.5}\n\
             {name}_ori_deg_mean,{:.5},{:.5},{:.5},{:.5}\n{name}_ori_deg_sd,{:.5},{:.5},{:.5},{:.5}",
            b.pos.mean, v[0].pos.mean, v[1].pos.mean, v[2].pos.mean,
            b.pos.sd, v[0].pos.sd, v[1].pos.sd, v[2].pos.sd,
            b.ori.mean, v[0].ori.mean, v[1].ori.mean, v[2].ori.mean,
            b.ori.sd, v[0].ori.sd, v[1].ori.sd, v[2].ori.sd
        );
    }
    let mut csv_err = String::from("method,seed,pose,pos_mm,ori_deg\n");
    for (k, s) in r.iter().enumerate() {
        let mut add = |name: &str, e: &Errors| {
            for (i, (p, o)) in e.pos.iter().zip(&e.ori).enumerate() {
                let _ = writeln!(csv_err, "{name},{},{i},{p:.5},{o:.5}", k + 1);
            }
        };
        add("model_based", &s.base_static);
        for (c, e, _) in &s.static8 {
            if c.n == BASE_TRAIN {
                let name = format!(
                    "{}_{}",
                    c.kind_name().to_lowercase(),
                    match c.fit {
                        Fit::Ridge => "ridge",
                        Fit::Shared => "ridge_shared",
                        Fit::Plain => "plain",
                    }
                );
                add(&name, e);
            }
        }
    }
    files.text(&opts.out.join("table1.csv"), &csv1)?;
    files.text(&opts.out.join("table2.csv"), &csv2)?;
    files.text(&opts.out.join("subsets.csv"), &csv_sub)?;
    files.text(&opts.out.join("static_errors.csv"), &csv_err)?;
    let _ = writeln!(
        md,
        "Files: report.md, table1.csv, table2.csv, subsets.csv (every triple and quadruple), static_errors.csv \
         (every static error), fig6_error_distribution.png. Computed in {:.0} s.",
        start.elapsed().as_secs_f64()
    );
    Ok(md)
}

/// The paper's Table 2 value (real neck, mean ± sd) for a row of ours, where it has one.
fn paper_value(row: &str) -> &'static str {
    const PAPER: [(&str, &str); 8] = [
        ("Model-based", "1.1 ± 1.0 / 0.9 ± 0.8"),
        (
            "Linear baseline (20 poses, 8 sensors), ridge",
            "0.3 ± 0.3 / 0.3 ± 0.3 (plain LS)",
        ),
        (
            "Polynomial baseline (20 poses, 8 sensors), ridge",
            "0.2 ± 0.2 / 0.1 ± 0.1 (plain LS)",
        ),
        (
            "Linear baseline (20 poses, 8 sensors), plain LS",
            "0.3 ± 0.3 / 0.3 ± 0.3",
        ),
        (
            "Polynomial baseline (20 poses, 8 sensors), plain LS",
            "0.2 ± 0.2 / 0.1 ± 0.1",
        ),
        (
            "Polynomial (5 datapoints), plain LS",
            "0.9 ± 0.9 / 1.1 ± 0.9",
        ),
        (
            "Polynomial (10 datapoints), plain LS",
            "0.5 ± 0.5 / 0.6 ± 0.5",
        ),
        (
            "Polynomial (40 datapoints), plain LS",
            "0.2 ± 0.3 / 0.3 ± 0.2",
        ),
    ];
    PAPER
        .iter()
        .find(|(k, _)| *k == row)
        .map(|(_, v)| *v)
        .unwrap_or("")
}

fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    for (rank, &i) in idx.iter().enumerate() {
        r[i] = rank as f64;
    }
    r
}

fn spearman(pairs: &[(f64, f64)]) -> f64 {
    let a = ranks(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
    let b = ranks(&pairs.iter().map(|p| p.1).collect::<Vec<_>>());
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(&b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt().max(1e-300)
}
