//! Benchmark of the full fit: all 210 models and the threshold calibration (`train`), from
//! 20, 200 and 2000 calibration poses, ridge (the default, penalties per model and output by
//! closed-form leave-one-out) and plain least squares, linear and quadratic.
//!
//! The calibration data are synthetic but shaped like the neck's: 8 readings (≈ 100 ± 10 mm)
//! that are smooth, mildly nonlinear functions of 4 latent coordinates (the 4 tendon
//! tensions), 6 pose outputs that are other such functions, and 0.02 mm / 0.03 noise.

use std::path::PathBuf;

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use estimator_core::ModelKind;
use host_trainer::fit::FitMethod;
use host_trainer::train::{train, TrainOptions};
use neck_io::Calibration;
use std::hint::black_box;

mod common;
use common::Rng;

/// `n` synthetic calibration rows.
fn calibration(n: usize, seed: u64) -> Calibration {
    let mut rng = Rng(seed);
    let lin_r: Vec<[f64; 4]> = (0..8).map(|_| [0; 4].map(|_| 8.0 * rng.normal())).collect();
    let quad_r: Vec<[f64; 4]> = (0..8).map(|_| [0; 4].map(|_| 0.5 * rng.normal())).collect();
    let lin_q: Vec<[f64; 4]> = (0..6)
        .map(|_| [0; 4].map(|_| 10.0 * rng.normal()))
        .collect();
    let quad_q: Vec<[f64; 4]> = (0..6).map(|_| [0; 4].map(|_| 1.0 * rng.normal())).collect();
    let mut readings = Vec::with_capacity(n);
    let mut poses = Vec::with_capacity(n);
    for _ in 0..n {
        let u = [0; 4].map(|_| 2.0 * rng.uniform() - 1.0);
        let f = |l: &[f64; 4], q: &[f64; 4]| -> f64 {
            (0..4)
                .map(|k| l[k] * u[k] + q[k] * u[k] * u[(k + 1) % 4])
                .sum()
        };
        let r: [f64; 8] =
            std::array::from_fn(|i| 100.0 + f(&lin_r[i], &quad_r[i]) + 0.02 * rng.normal());
        let mut q: [f64; 6] =
            std::array::from_fn(|j| f(&lin_q[j], &quad_q[j]) + 0.03 * rng.normal());
        q[2] += 100.0;
        readings.push(r);
        poses.push(q);
    }
    Calibration {
        lines: (2..n + 2).collect(),
        readings,
        poses,
        file: PathBuf::from("synthetic.csv"),
    }
}

fn bench_train(c: &mut Criterion) {
    let mut group = c.benchmark_group("train_210_models");
    group.sample_size(10);
    for &n in &[20usize, 200, 2000] {
        let calib = calibration(n, 7 + n as u64);
        for kind in [ModelKind::Quadratic, ModelKind::Linear] {
            for (name, method) in [("ridge", FitMethod::default()), ("plain", FitMethod::Plain)] {
                let opts = TrainOptions {
                    kind,
                    method,
                    ..TrainOptions::default()
                };
                let id = format!(
                    "{}_{name}",
                    if kind == ModelKind::Linear {
                        "linear"
                    } else {
                        "quadratic"
                    }
                );
                group.bench_with_input(BenchmarkId::new(id, n), &n, |b, _| {
                    b.iter(|| train(black_box(&calib), &opts).expect("synthetic data fits"))
                });
            }
        }
    }
    group.finish();
}

criterion_group!(benches, bench_train);
criterion_main!(benches);
