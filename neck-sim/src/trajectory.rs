//! Calibration sets and motion trajectories of the simulated neck.
//!
//! Both are deterministic per seed (`ChaCha8Rng`). Poses are quasi-static: every sample is the
//! equilibrium of the neck for the tendon tensions at that instant (see [`crate::neck`]).

use crate::neck::{Motion, Neck, Pose};
use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// One sample: time, noisy readings, tracked pose and the noise-free true pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Time (s); for calibration sets the sample index (s) since poses are static.
    pub t: f64,
    /// The 8 readings `l1..l8` with sensor noise (mm).
    pub readings: [f64; 8],
    /// Pose as measured by the tracking system (with tracking noise): the calibration target.
    pub tracked: Pose,
    /// Noise-free true pose (for evaluation).
    pub true_pose: Pose,
}

fn sample(neck: &mut Neck, t: f64, q: Pose, rng: &mut ChaCha8Rng) -> Sample {
    Sample {
        t,
        readings: neck.read(&q, rng),
        tracked: neck.track(&q, rng),
        true_pose: q,
    }
}

/// `n` static poses from tension vectors drawn by Latin-hypercube sampling over the tension
/// box (each tendon's range split into `n` strata, one draw per stratum, shuffled per tendon).
pub fn calibration_poses(neck: &mut Neck, n: usize, seed: u64) -> Vec<Sample> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (lo, hi) = neck.tension_range();
    neck.reset_play();
    let mut strata: [Vec<f64>; 4] = Default::default();
    for s in strata.iter_mut() {
        *s = (0..n)
            .map(|k| lo + (hi - lo) * (k as f64 + rng.gen::<f64>()) / n as f64)
            .collect();
        s.shuffle(&mut rng);
    }
    (0..n)
        .map(|k| {
            let t = [strata[0][k], strata[1][k], strata[2][k], strata[3][k]];
            let q = neck.equilibrium(t);
            sample(neck, k as f64, q, &mut rng)
        })
        .collect()
}

/// Minimum-jerk blend `10s³ − 15s⁴ + 6s⁵` for `s ∈ [0, 1]`.
fn min_jerk(s: f64) -> f64 {
    let s = s.clamp(0.0, 1.0);
    s * s * s * (10.0 - 15.0 * s + 6.0 * s * s)
}

/// Smooth motion sampled at `rate_hz` for `duration_s`: the tensions alternate between holds
/// (the neck stands still) and minimum-jerk moves to random targets in the tension box, like
/// the paper's dynamic test of several static poses in sequence; the durations are drawn from
/// the neck's [`Motion`] (0.5–1 s holds, 0.4–1.2 s moves on most designs).
pub fn trajectory(neck: &mut Neck, duration_s: f64, rate_hz: f64, seed: u64) -> Vec<Sample> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (lo, hi) = neck.tension_range();
    let Motion { hold_s, move_s } = neck.params().motion;
    let n = (duration_s * rate_hz).round().max(0.0) as usize;
    // Segments: (start time, duration, from, to); holds have from == to.
    let mut segs: Vec<(f64, f64, [f64; 4], [f64; 4])> = Vec::new();
    let mut t0 = 0.0;
    let mut cur = [0.5 * (lo + hi); 4];
    let mut hold = true;
    while t0 <= duration_s {
        if hold {
            let d = rng.gen_range(hold_s.0..hold_s.1);
            segs.push((t0, d, cur, cur));
            t0 += d;
        } else {
            let d = rng.gen_range(move_s.0..move_s.1);
            let to = [0; 4].map(|_| rng.gen_range(lo..hi));
            segs.push((t0, d, cur, to));
            cur = to;
            t0 += d;
        }
        hold = !hold;
    }
    neck.reset_warm_start();
    neck.reset_play();
    let mut seg = 0;
    (0..n)
        .map(|k| {
            let t = k as f64 / rate_hz;
            while seg + 1 < segs.len() && t >= segs[seg].0 + segs[seg].1 {
                seg += 1;
            }
            let (s0, d, a, b) = segs[seg];
            let w = min_jerk((t - s0) / d);
            let tens = [0, 1, 2, 3].map(|i| a[i] + (b[i] - a[i]) * w);
            let q = neck.equilibrium(tens);
            sample(neck, t, q, &mut rng)
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    #[test]
    fn deterministic_and_fast() {
        let mut neck = Neck::new(1);
        let t = Instant::now();
        let a = calibration_poses(&mut neck, 200, 7);
        let tc = t.elapsed();
        let b = calibration_poses(&mut Neck::new(1), 200, 7);
        assert_eq!(a, b);
        assert_eq!(a.len(), 200);
        let t = Instant::now();
        let tr = trajectory(&mut neck, 20.0, 300.0, 3);
        let tt = t.elapsed();
        assert_eq!(tr.len(), 6000);
        assert_eq!(tr, trajectory(&mut Neck::new(1), 20.0, 300.0, 3));
        println!("200 calibration poses: {tc:?}; 20 s at 300 Hz: {tt:?}");
        // Spread of the calibration set.
        let span = |k: usize| {
            let v = a.iter().map(|s| s.true_pose[k]);
            v.clone().fold(f64::MIN, f64::max) - v.fold(f64::MAX, f64::min)
        };
        assert!(span(3) > 20.0 && span(4) > 20.0, "{} {}", span(3), span(4));
    }

    #[test]
    fn trajectory_holds_and_moves_smoothly() {
        let mut neck = Neck::new(2);
        let tr = trajectory(&mut neck, 10.0, 300.0, 5);
        let mut still = 0usize;
        let mut max_step: f64 = 0.0;
        for w in tr.windows(2) {
            let d = (0..6)
                .map(|k| (w[1].true_pose[k] - w[0].true_pose[k]).abs())
                .fold(0.0, f64::max);
            max_step = max_step.max(d);
            if d < 1e-9 {
                still += 1;
            }
        }
        let moving = tr.len() - 1 - still;
        println!("still {still}, moving {moving}, max step per sample {max_step:.3}");
        // Both holds (≥ 0.5 s each) and moves occur; 300 Hz steps are small (smooth motion).
        assert!(still > 600 && moving > 600);
        assert!(max_step < 1.0);
    }
}
