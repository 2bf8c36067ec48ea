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

/// Prediction of one model reading `K` sensors with standardised values `zu`, from its
/// coefficient rows `c` (one `[f32; 6]` per feature). Rows missing from `c` count as zero;
/// the blob reader guarantees the exact count.
#[inline(always)]
pub fn predict<const K: usize>(kind: ModelKind, zu: &[f32; K], c: &[[f32; N_DOF]]) -> [f32; N_DOF] {
    let Some((c0, rest)) = c.split_first() else {
        return [0.0; N_DOF];
    };
    let mut acc = *c0;
    let (lin, quad) = rest.split_at(K.min(rest.len()));
    for (z, row) in zu.iter().zip(lin) {
        fma6(&mut acc, *z, row);
    }
    if kind == ModelKind::Quadratic {
        let mut rows = quad.iter();
        for (a, za) in zu.iter().enumerate() {
            for zb in zu.iter().skip(a) {
                if let Some(row) = rows.next() {
                    fma6(&mut acc, za * zb, row);
                }
            }
        }
    }
    acc
}

#[inline(always)]
fn fma6(acc: &mut [f32; N_DOF], x: f32, row: &[f32; N_DOF]) {
    for (a, c) in acc.iter_mut().zip(row) {
        *a += x * c;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn feature_counts() {
        assert_eq!(ModelKind::Quadratic.n_features(6), 28);
        assert_eq!(ModelKind::Quadratic.n_features(3), 10);
        assert_eq!(ModelKind::Linear.n_features(5), 6);
        let mut out = [0.0; 45];
        assert_eq!(features(ModelKind::Quadratic, &[1.0; 8], &mut out), 45);
    }

    #[test]
    fn prediction_is_the_dot_product_with_the_features() {
        let zu = [0.5f32, -1.25, 2.0];
        let kind = ModelKind::Quadratic;
        let nf = kind.n_features(3);
        let c: [[f32; 6]; 10] =
            core::array::from_fn(|f| core::array::from_fn(|d| (f * 6 + d) as f32 * 0.1 - 2.0));
        let mut phi = [0.0; 10];
        assert_eq!(features(kind, &zu, &mut phi), nf);
        let p = predict(kind, &zu, &c);
        for d in 0..6 {
            let want: f32 = (0..nf).map(|f| phi[f] * c[f][d]).sum();
            assert!((p[d] - want).abs() < 1e-4, "{d}: {} vs {want}", p[d]);
        }
        // The linear part of the same model ignores the quadratic rows.
        let lin = predict(ModelKind::Linear, &zu, &c[..4]);
        let want: f32 = (0..4).map(|f| phi[f] * c[f][2]).sum();
        assert!((lin[2] - want).abs() < 1e-4);
    }
}
