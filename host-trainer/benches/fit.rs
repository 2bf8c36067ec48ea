//! Benchmarks of one model fit (quadratic, 8 sensors → 45 features).

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use host_trainer::fit::{fit, FeatureLayout, FitMethod};
use nalgebra::DMatrix;
use std::hint::black_box;

const M: usize = 8;

mod common;
use common::Rng;

/// `n` rows of `[1 | s | s_i s_j]` with a noisy quadratic 6-output target.
fn data(n: usize, seed: u64) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut rng = Rng(seed);
    let p = 1 + M + M * (M + 1) / 2;
    let truth = DMatrix::from_fn(p, 6, |r, _| {
        if r <= M {
            rng.normal()
        } else {
            0.3 * rng.normal()
        }
    });
    let mut x = DMatrix::zeros(n, p);
    for i in 0..n {
        let s: Vec<f64> = (0..M).map(|_| rng.normal()).collect();
        x[(i, 0)] = 1.0;
        let mut k = 1;
        for &v in &s {
            x[(i, k)] = v;
            k += 1;
        }
        for a in 0..M {
            for b in a..M {
                x[(i, k)] = s[a] * s[b];
                k += 1;
            }
        }
    }
    let mut y = &x * truth;
    y.iter_mut().for_each(|v| *v += 0.3 * rng.normal());
    (x, y)
}

fn bench_fit(c: &mut Criterion) {
    let layout = FeatureLayout {
        n_lin: M,
        n_quad: M * (M + 1) / 2,
    };
    let mut group = c.benchmark_group("fit_quad45");
    for &n in &[20usize, 200, 2000] {
        let (x, y) = data(n, 42 + n as u64);
        for (name, method) in [("ridge", FitMethod::default()), ("plain", FitMethod::Plain)] {
            group.bench_with_input(BenchmarkId::new(name, n), &n, |b, _| {
                b.iter(|| fit(black_box(&x), black_box(&y), layout, &method).unwrap())
            });
        }
    }
    group.finish();
}

criterion_group!(benches, bench_fit);
criterion_main!(benches);
