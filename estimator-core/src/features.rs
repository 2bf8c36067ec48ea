//! Regression features of the standardised readings, and one model's prediction (paper §4.1).
//!
//! For the `k` sensors a model reads, in ascending sensor order `u_0 < … < u_{k-1}`, the
//! features are
//! - linear: `1, z_{u_0}, …, z_{u_{k-1}}` (`1 + k` features);
//! - quadratic: the linear ones, then `z_{u_a}·z_{u_b}` for `a ≤ b` in row-major order
//!   (`1 + k + k(k+1)/2` features).
//!
//! A model's coefficients are stored feature by feature, each as the 6 outputs
//! `[x, y, z, θx, θy, θz]`, so a prediction is a register-blocked sum of `[f32; 6]` rows.

use serde::{Deserialize, Serialize};

/// Pose outputs per model: x, y, z (mm), θx, θy, θz (deg).
pub const N_DOF: usize = 6;

/// Kind of regression model.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub enum ModelKind {
    /// First order: intercept and one coefficient per used sensor.
    Linear,
    /// Second order: intercept, linear terms and all products of two used sensors.
    Quadratic,
}

impl ModelKind {
    /// Number of features of a model reading `k` sensors.
    pub const fn n_features(self, k: usize) -> usize {
        match self {
            ModelKind::Linear => 1 + k,
            ModelKind::Quadratic => 1 + k + k * (k + 1) / 2,
        }
    }
}

/// Writes the features of `zu` (the used standardised readings) into `out`, in the order the
/// coefficients are stored; returns how many were written. Host side (training, tests).
#[cfg(any(test, feature = "host"))]
pub fn features(kind: ModelKind, zu: &[f32], out: &mut [f32]) -> usize {
    let mut n = 0;
    let mut push = |v: f32| {
        if let Some(slot) = out.get_mut(n) {
            *slot = v;
            n += 1;
        }
    };
    push(1.0);
    zu.iter().for_each(|&z| push(z));
    if kind == ModelKind::Quadratic {
        for (a, &za) in zu.iter().enumerate() {
            zu.iter().skip(a).for_each(|&zb| push(za * zb));
        }
    }
    n
}

#[inline(always)]
fn fma6(acc: &mut [f32; N_DOF], x: f32, row: &[f32; N_DOF]) {
    for (a, c) in acc.iter_mut().zip(row) {
        *a += x * c;
    }
}

/// Quadratic model reading `K` sensors with its `NF = 1 + K + K(K+1)/2` coefficient rows, the
/// firmware's hot loop. Same value as [`predict`] up to rounding, in the factored order
///
/// `c₀ + Σ_a z_a · (c_a + Σ_{b ≥ a} z_b · c_ab)`,
///
/// which needs no products `z_a·z_b`: 27 row updates of 6 multiply-adds for `K = 6`, each
/// coefficient loaded once. Every index is a constant after unrolling (the blocks are
/// instantiated per `A`), so no bounds check is left in the loop; `NF` is checked by the
/// caller's conversion to an array.
#[inline(always)]
pub(crate) fn predict_quadratic<const K: usize, const NF: usize>(
    zu: &[f32; K],
    c: &[[f32; N_DOF]; NF],
) -> [f32; N_DOF] {
    let mut acc = c.first().copied().unwrap_or([0.0; N_DOF]);
    quad_block::<K, NF, 0>(zu, c, &mut acc);
    quad_block::<K, NF, 1>(zu, c, &mut acc);
    quad_block::<K, NF, 2>(zu, c, &mut acc);
    quad_block::<K, NF, 3>(zu, c, &mut acc);
    quad_block::<K, NF, 4>(zu, c, &mut acc);
    quad_block::<K, NF, 5>(zu, c, &mut acc);
    quad_block::<K, NF, 6>(zu, c, &mut acc);
    quad_block::<K, NF, 7>(zu, c, &mut acc);
    acc
}

/// `acc += z_A · (c_A + Σ_{b ≥ A} z_b · c_Ab)` (nothing for `A ≥ K`).
#[inline(always)]
fn quad_block<const K: usize, const NF: usize, const A: usize>(
    zu: &[f32; K],
    c: &[[f32; N_DOF]; NF],
    acc: &mut [f32; N_DOF],
) {
    if A >= K {
        return;
    }
    // Row of the product (A, A): after the intercept, the K linear rows and the
    // Σ_{i<A} (K - i) products of the earlier rows.
    let first = 1 + K + A * K - A * A.saturating_sub(1) / 2;
    let (Some(&za), Some(&lin)) = (zu.get(A), c.get(1 + A)) else {
        return;
    };
    let mut t = lin;
    for b in A..K {
        if let (Some(&zb), Some(row)) = (zu.get(b), c.get(first + b - A)) {
            fma6(&mut t, zb, row);
        }
    }
    fma6(acc, za, &t);
}

/// Linear model reading `K` sensors with its `NF = 1 + K` coefficient rows.
#[inline(always)]
pub(crate) fn predict_linear<const K: usize, const NF: usize>(
    zu: &[f32; K],
    c: &[[f32; N_DOF]; NF],
) -> [f32; N_DOF] {
    let mut acc = c.first().copied().unwrap_or([0.0; N_DOF]);
    for (a, &z) in zu.iter().enumerate() {
        if let Some(row) = c.get(1 + a) {
            fma6(&mut acc, z, row);
        }
    }
    acc
}

#[cfg(test)]
mod tests;
