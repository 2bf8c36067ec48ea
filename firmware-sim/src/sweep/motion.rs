//! Where a stream moves, and the onsets of the cases: half where the neck holds, half where it
//! moves.

use neck_sim::neck::Pose;

use super::SLOW_WINDOW_S;

/// The poses before and after sample `i` (the sample itself at either end).
pub(super) fn neighbours(poses: &[Pose], i: usize) -> (&Pose, &Pose) {
    (
        &poses[i.saturating_sub(1)],
        &poses[(i + 1).min(poses.len() - 1)],
    )
}

/// Whether a simulated neck moves at sample `i` (its holds are exactly still).
pub(super) fn is_moving(traj: &[Pose], i: usize) -> bool {
    let (a, b) = neighbours(traj, i);
    a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-9)
}

/// Where a recorded neck moves: a tracked pose is never exactly still, so a sample "moves"
/// when its pose changes from its neighbours by more than twice the stream's median change
/// (in position, mm, or in orientation, deg): on a recording that mostly holds, the median is
/// the tracker's jitter.
pub(super) fn moving_recorded(poses: &[Pose]) -> Vec<bool> {
    let change = |i: usize| {
        let (a, b) = neighbours(poses, i);
        let d = |r: std::ops::Range<usize>| r.map(|k| (a[k] - b[k]).powi(2)).sum::<f64>().sqrt();
        (d(0..3), d(3..6))
    };
    let changes: Vec<(f64, f64)> = (0..poses.len()).map(change).collect();
    let median = |mut v: Vec<f64>| {
        v.sort_by(|a, b| a.total_cmp(b));
        v.get(v.len() / 2).copied().unwrap_or(0.0).max(1e-12)
    };
    let mp = median(changes.iter().map(|c| c.0).collect());
    let mo = median(changes.iter().map(|c| c.1).collect());
    changes
        .iter()
        .map(|&(p, o)| (p / mp).max(o / mo) > 2.0)
        .collect()
}

/// Onsets (sample indices): `n` during holds and `n` during moves, spread over the stream,
/// each leaving room for the longest window.
pub(super) fn onsets(moving: &[bool], rate_hz: f64, n: usize) -> Vec<(usize, bool)> {
    let first = (2.0 * rate_hz) as usize;
    let last = moving
        .len()
        .saturating_sub((SLOW_WINDOW_S * rate_hz).ceil() as usize + 1);
    let mut out = Vec::new();
    for m in [false, true] {
        let cands: Vec<usize> = (first..last).filter(|&i| moving[i] == m).collect();
        for k in 0..n {
            if cands.is_empty() {
                break;
            }
            let i = cands[(cands.len() * (2 * k + 1)) / (2 * n)];
            out.push((i, m));
        }
    }
    out
}
