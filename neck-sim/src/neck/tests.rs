use super::*;
use rand::SeedableRng;

fn random_tensions(rng: &mut ChaCha8Rng, neck: &Neck) -> [f64; 4] {
    let (lo, hi) = neck.tension_range();
    [0; 4].map(|_| rng.gen_range(lo..hi))
}

#[test]
fn euler_roundtrip() {
    let q = [1.0, 2.0, 3.0, 12.0, -25.0, 7.0];
    let e = euler_deg(&rotation(&q));
    for k in 0..3 {
        assert!((e[k] - q[3 + k]).abs() < 1e-10);
    }
}

#[test]
fn equal_tensions_straight_and_compressed() {
    let mut neck = Neck::with_params(
        NeckParams {
            offset_std_mm: 0.0,
            ..NeckParams::default()
        },
        1,
    );
    let q = neck.equilibrium([20.0; 4]);
    println!("equal 20 N: {q:?}");
    assert!(q[0].abs() < 1e-6 && q[1].abs() < 1e-6, "{q:?}");
    assert!(
        q[3].abs() < 1e-6 && q[4].abs() < 1e-6 && q[5].abs() < 1e-6,
        "{q:?}"
    );
    assert!(q[2] < 100.0 && q[2] > 95.0, "{q:?}");
    let q2 = neck.equilibrium([50.0; 4]);
    assert!(q2[2] < q[2] - 0.5, "more tension compresses: {q:?} {q2:?}");
    // Perturbed neck: still nearly straight.
    let mut neck = Neck::new(3);
    let q = neck.equilibrium([20.0; 4]);
    assert!(q[0].abs() < 1.0 && q[1].abs() < 1.0 && q[3].abs() < 1.0 && q[4].abs() < 1.0);
}

#[test]
fn pulling_one_tendon_tilts_toward_it() {
    let mut neck = Neck::new(2);
    // Tendon 1 at azimuth 0° (+x): tilt toward +x is a positive rotation about y.
    let q = neck.equilibrium([50.0, 15.0, 15.0, 15.0]);
    println!("tendon 1: {q:?}");
    assert!(q[0] > 5.0 && q[4] > 5.0, "{q:?}");
    // Tendon 2 at 90° (+y): tilt toward +y is a negative rotation about x.
    let q = neck.equilibrium([15.0, 50.0, 15.0, 15.0]);
    println!("tendon 2: {q:?}");
    assert!(q[1] > 5.0 && q[3] < -5.0, "{q:?}");
    let q = neck.equilibrium([15.0, 15.0, 50.0, 15.0]);
    assert!(q[0] < -5.0 && q[4] < -5.0, "{q:?}");
}

#[test]
fn skew_couples_torsion() {
    let mut neck = Neck::new(2);
    let a = neck.equilibrium([40.0, 10.0, 40.0, 10.0]);
    let b = neck.equilibrium([10.0, 40.0, 10.0, 40.0]);
    println!("torsion: {a:?} {b:?}");
    assert!(a[5] < -1.0 && b[5] > 1.0, "{a:?} {b:?}");
    assert!(a[0].abs() < 2.0 && a[1].abs() < 2.0);
}

#[test]
fn converges_over_tension_range_and_warm_equals_cold() {
    let mut neck = Neck::new(4);
    let mut rng = ChaCha8Rng::seed_from_u64(9);
    let mut lo = [f64::MAX; 6];
    let mut hi = [f64::MIN; 6];
    let mut max_it = 0;
    for _ in 0..200 {
        let t = random_tensions(&mut rng, &neck);
        let eq = neck.solve(t);
        assert!(eq.converged, "{t:?} -> {eq:?}");
        assert!(eq.grad_norm < 1e-6);
        max_it = max_it.max(eq.iterations);
        let mut cold = neck.clone();
        cold.reset_warm_start();
        let qc = cold.equilibrium(t);
        for k in 0..6 {
            assert!((qc[k] - eq.pose[k]).abs() < 1e-6, "{qc:?} {:?}", eq.pose);
            lo[k] = lo[k].min(eq.pose[k]);
            hi[k] = hi[k].max(eq.pose[k]);
        }
    }
    // Extreme corners of the tension box.
    let (a, b) = neck.tension_range();
    for m in 0..16u32 {
        let t = [0, 1, 2, 3].map(|i| if m >> i & 1 == 1 { b } else { a });
        let eq = neck.solve(t);
        assert!(eq.converged, "{t:?} -> {eq:?}");
    }
    println!("pose ranges over 200 random tensions: lo {lo:?} hi {hi:?}; max Newton it {max_it}");
    assert!(hi[4] - lo[4] > 25.0 && hi[3] - lo[3] > 25.0);
    assert!(hi[0] - lo[0] > 20.0 && hi[1] - lo[1] > 20.0);
}

#[test]
fn readings_positive_and_seeds_differ_slightly() {
    let mut a = Neck::new(10);
    let mut b = Neck::new(11);
    let mut rng = ChaCha8Rng::seed_from_u64(5);
    let mut lo = f64::MAX;
    let mut hi = f64::MIN;
    let mut max_dr: f64 = 0.0;
    let mut max_dq: f64 = 0.0;
    for _ in 0..100 {
        let t = random_tensions(&mut rng, &a);
        let qa = a.equilibrium(t);
        let qb = b.equilibrium(t);
        let ra = a.sensor_values(&qa);
        let rb = b.sensor_values(&qb);
        for k in 0..8 {
            lo = lo.min(ra[k]);
            hi = hi.max(ra[k]);
            max_dr = max_dr.max((ra[k] - rb[k]).abs());
        }
        for k in 0..6 {
            max_dq = max_dq.max((qa[k] - qb[k]).abs());
        }
    }
    println!(
        "reading range {lo:.2}..{hi:.2} mm; seed diff: readings {max_dr:.3} mm, pose {max_dq:.3}"
    );
    assert!(lo > 60.0 && hi < 150.0);
    assert!(max_dr < 5.0 && max_dr > 0.05);
    assert!(max_dq < 3.0 && max_dq > 0.01);
}
