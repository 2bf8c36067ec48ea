//! The features' order against the plain dot product, and the factored kernels.

use super::*;

/// Reference prediction (the plain dot product with the features) of one model reading `K` sensors with standardised values `zu`, from its
/// coefficient rows `c` (one `[f32; 6]` per feature). Rows missing from `c` count as zero;
/// the blob reader guarantees the exact count.
fn predict<const K: usize>(kind: ModelKind, zu: &[f32; K], c: &[[f32; N_DOF]]) -> [f32; N_DOF] {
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
    // The firmware's factored kernel agrees.
    let f = predict_quadratic::<3, 10>(&zu, &c);
    for d in 0..6 {
        assert!((f[d] - p[d]).abs() < 1e-4, "{d}: {} vs {}", f[d], p[d]);
    }
    // The linear part of the same model ignores the quadratic rows.
    let lin = predict(ModelKind::Linear, &zu, &c[..4]);
    let want: f32 = (0..4).map(|f| phi[f] * c[f][2]).sum();
    assert!((lin[2] - want).abs() < 1e-4);
    let c4: [[f32; 6]; 4] = core::array::from_fn(|f| c[f]);
    assert_eq!(predict_linear::<3, 4>(&zu, &c4)[2], lin[2]);
}

#[test]
fn factored_kernels_match_the_feature_order_for_every_k() {
    fn check<const K: usize, const NF: usize>() {
        let kind = ModelKind::Quadratic;
        assert_eq!(kind.n_features(K), NF);
        let zu: [f32; K] = core::array::from_fn(|i| 0.3 * i as f32 - 0.7);
        let c: [[f32; 6]; NF] = core::array::from_fn(|f| {
            core::array::from_fn(|d| ((f * 7 + d * 3) % 11) as f32 * 0.25 - 1.0)
        });
        let mut phi = [0.0; NF];
        features(kind, &zu, &mut phi);
        let q = predict_quadratic::<K, NF>(&zu, &c);
        for d in 0..6 {
            let want: f32 = (0..NF).map(|f| phi[f] * c[f][d]).sum();
            assert!(
                (q[d] - want).abs() < 1e-4 * want.abs().max(1.0),
                "K={K} d={d}: {} vs {want}",
                q[d]
            );
        }
    }
    check::<6, 28>();
    check::<5, 21>();
    check::<4, 15>();
    check::<3, 10>();
}
