//! Host runtime per prediction (Table 1's first rows), measured on seed 1's trajectory.

use std::time::Instant;

use estimator_core::masks::STAGE_LEN;
use estimator_core::{Estimator, ModelKind};
use neck_host::metrics::MeanSd;

use super::experiments::{f32s, fit_learned, model_set, simulate_seed};
use super::rows::{Learned, Method};
use crate::baseline::ModelBased;
use crate::options::BASE_TRAIN;
use neck_host::SimError;
use neck_sim::neck::NeckParams;

/// Calls per timed batch: mean ± sd over batches, per call, in µs.
pub(crate) const BATCH: usize = 50;

/// Per-call time over batches: mean ± sd and median (µs).
pub(crate) type Time = (MeanSd, f64);

/// Host runtime per prediction (µs), measured on seed 1's trajectory.
#[derive(Clone, Copy, Debug, Default)]
pub(crate) struct Timing {
    base: Time,
    step_lin: Time,
    step_poly: Time,
    ens_lin: Time,
    ens_poly: Time,
}

impl Timing {
    /// One full prediction of `method` (`Estimator::step`, or one model-based solve); `None`
    /// for a learned configuration that is not timed.
    pub(crate) fn step(&self, method: &Method) -> Option<&Time> {
        match method {
            Method::ModelBased => Some(&self.base),
            Method::Learned(c) if *c == Learned::LINEAR => Some(&self.step_lin),
            Method::Learned(c) if *c == Learned::QUADRATIC => Some(&self.step_poly),
            Method::Learned(_) => None,
        }
    }

    /// The 28-model ensemble mean alone, of a timed learned configuration.
    pub(crate) fn ensemble(&self, method: &Method) -> Option<&Time> {
        match method {
            Method::Learned(c) if *c == Learned::LINEAR => Some(&self.ens_lin),
            Method::Learned(c) if *c == Learned::QUADRATIC => Some(&self.ens_poly),
            _ => None,
        }
    }
}

fn time_batches(n: usize, mut f: impl FnMut(usize)) -> Time {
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

/// Times the model-based baseline and the linear and polynomial ridge models (20 poses) on
/// seed 1's trajectory (at most 10 s of it).
pub(crate) fn timing(params: &NeckParams, seconds: f64) -> Result<Timing, SimError> {
    let d = simulate_seed(params, 1, seconds.min(10.0));
    let readings: Vec<[f32; 8]> = d.traj.iter().map(|s| f32s(&s.readings)).collect();
    let mut t = Timing::default();
    let mut mb = ModelBased::calibrate(d.neck.nominal_geometry().clone(), &d.pool[..BASE_TRAIN]);
    t.base = time_batches(d.traj.len(), |k| {
        std::hint::black_box(mb.estimate(&d.traj[k].readings));
    });
    for cfg in [Learned::LINEAR, Learned::QUADRATIC] {
        let (buf, _) = fit_learned(&cfg, &d.pool, 1)?;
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
        match cfg.kind {
            ModelKind::Linear => (t.step_lin, t.ens_lin) = (step, ens),
            ModelKind::Quadratic => (t.step_poly, t.ens_poly) = (step, ens),
        }
    }
    Ok(t)
}
