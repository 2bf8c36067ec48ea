//! The experiments: simulating a seed's neck and data, fitting every configuration, evaluating
//! it through `estimator-core` and the model-based baseline, and running the seeds on worker
//! threads.

use std::path::Path;

use estimator_core::masks::{MASKS, STAGE_LEN, STAGE_START};
use estimator_core::{Estimator, ModelKind, ModelSet};
use host_trainer::train::train;
use neck_host::BlobBuf;
use rand::seq::SliceRandom;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

use super::results::{Errors, SeedEvaluation};
use super::rows::{configs, FitChoice, Learned};
use crate::baseline::ModelBased;
use crate::options::{ReportOptions, BASE_TRAIN, POOL_POSES, TEST_POSES};
use neck_host::calibration::to_calibration;
use neck_host::progress::WorkCounter;
use neck_host::SimError;
use neck_host::RATE_HZ;
use neck_sim::neck::{Neck, NeckParams};
use neck_sim::trajectory::{calibration_poses, trajectory, Sample};

/// Simulated data of one seed.
pub(crate) struct SeedData {
    /// The seed's neck.
    pub(crate) neck: Neck,
    /// The training pool (training sets are its first rows).
    pub(crate) pool: Vec<Sample>,
    /// The static test poses.
    pub(crate) test: Vec<Sample>,
    /// The dynamic test trajectory.
    pub(crate) traj: Vec<Sample>,
}

/// The neck, static poses and trajectory of `seed`.
pub(crate) fn simulate_seed(params: &NeckParams, seed: u64, seconds: f64) -> SeedData {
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

/// Readings as the core takes them.
pub(crate) fn f32s(r: &[f64; 8]) -> [f32; 8] {
    r.map(|v| v as f32)
}

/// Fits `cfg` on the first rows of `pool`: the blob and the trainer's result.
pub(crate) fn fit_learned(
    cfg: &Learned,
    pool: &[Sample],
    seed: u64,
) -> Result<(BlobBuf, host_trainer::Trained), SimError> {
    let calib = to_calibration(&pool[..cfg.n], Path::new("simulated calibration"));
    let trained = train(&calib, &cfg.options(seed))?;
    let blob = trained.to_blob()?;
    Ok((BlobBuf::new(&blob), trained))
}

/// The core's view of a blob.
pub(crate) fn model_set(buf: &BlobBuf) -> Result<ModelSet<'_>, SimError> {
    ModelSet::from_bytes(buf.bytes()).map_err(SimError::Blob)
}

fn evaluate_seed(
    params: &NeckParams,
    seed: u64,
    seconds: f64,
    progress: &WorkCounter<'_>,
) -> Result<SeedEvaluation, SimError> {
    let d = simulate_seed(params, seed, seconds);
    let mut res = SeedEvaluation::default();
    for cfg in configs() {
        let (buf, trained) = fit_learned(&cfg, &d.pool, seed)?;
        let set = model_set(&buf)?;
        let mut errs = Errors::default();
        let mut status = [0usize; 3];
        for s in &d.test {
            let e = Estimator::new(&set).settle(&f32s(&s.readings));
            errs.push(&e.pose.map(f64::from), &s.true_pose);
            status[e.status as usize] += 1;
        }
        res.static8.push((cfg, errs, status));
        progress.add(1);
        if !cfg.is_evaluated_fully() {
            continue;
        }
        if cfg.kind == ModelKind::Quadratic && cfg.fit == FitChoice::PerOutputRidge {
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

/// Runs `opts.seeds` on `opts.threads` workers (seed `s` on worker `s mod threads`);
/// the results in seed order, or the first seed's failure.
pub(crate) fn run_seeds(
    opts: &ReportOptions,
    progress: &WorkCounter<'_>,
) -> Result<Vec<SeedEvaluation>, SimError> {
    let seeds = &opts.seeds;
    let threads = opts.threads.clamp(1, 16);
    let mut results: Vec<(u64, Result<SeedEvaluation, SimError>)> = Vec::new();
    std::thread::scope(|sc| {
        let handles: Vec<_> = (0..threads)
            .map(|w| {
                let secs = opts.dynamic_seconds;
                let params = &opts.params;
                sc.spawn(move || {
                    seeds
                        .iter()
                        .skip(w)
                        .step_by(threads)
                        .map(|&s| (s, evaluate_seed(params, s, secs, progress)))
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
    Ok(per_seed)
}
