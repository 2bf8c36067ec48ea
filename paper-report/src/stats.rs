//! Statistics over poses and seeds: per-pose errors, pooling over seeds, the single models'
//! per-subset means, rank correlation.

use estimator_core::masks::MASKS;
use neck_host::metrics::MeanSd;

use super::results::{Errors, SeedEvaluation};
use super::rows::{Learned, Method, Quantity, Test};

/// Pooled statistics over seeds: mean ± sd over all poses, and sd of the per-seed means.
pub(crate) struct Pooled {
    /// Position error over all poses (mm).
    pub(crate) pos: MeanSd,
    /// Orientation error over all poses (deg).
    pub(crate) ori: MeanSd,
    /// sd of the per-seed mean position errors (mm).
    pub(crate) seed_pos_sd: f64,
    /// sd of the per-seed mean orientation errors (deg).
    pub(crate) seed_ori_sd: f64,
}

impl Pooled {
    /// The position or the orientation error.
    pub(crate) fn of(&self, q: Quantity) -> &MeanSd {
        match q {
            Quantity::Position => &self.pos,
            Quantity::Orientation => &self.ori,
        }
    }
}

/// Pools the errors of several seeds.
pub(crate) fn pool(per_seed: &[&Errors]) -> Pooled {
    let pos: Vec<f64> = per_seed
        .iter()
        .flat_map(|e| e.pos.iter().copied())
        .collect();
    let ori: Vec<f64> = per_seed
        .iter()
        .flat_map(|e| e.ori.iter().copied())
        .collect();
    let sp: Vec<f64> = per_seed.iter().map(|e| e.mean().0).collect();
    let so: Vec<f64> = per_seed.iter().map(|e| e.mean().1).collect();
    Pooled {
        pos: MeanSd::of(&pos),
        ori: MeanSd::of(&ori),
        seed_pos_sd: MeanSd::of(&sp).sd,
        seed_ori_sd: MeanSd::of(&so).sd,
    }
}

/// The errors of `method` on `test`, one entry per seed that has them.
pub(crate) fn errors_of(r: &[SeedEvaluation], method: Method, test: Test) -> Vec<&Errors> {
    match method {
        Method::ModelBased => r
            .iter()
            .map(|s| match test {
                Test::Static => &s.base_static,
                Test::Dynamic => &s.base_dynamic,
            })
            .collect(),
        Method::Learned(cfg) => r
            .iter()
            .filter_map(|s| {
                let list = match test {
                    Test::Static => &s.static8,
                    Test::Dynamic => &s.dynamic8,
                };
                list.iter().find(|(c, _, _)| *c == cfg).map(|(_, e, _)| e)
            })
            .collect(),
    }
}

/// The detector's status counts (nominal, degraded, unreliable) of `cfg` on `test`, summed
/// over the seeds.
pub(crate) fn status_of(r: &[SeedEvaluation], cfg: Learned, test: Test) -> [usize; 3] {
    let mut out = [0; 3];
    for s in r {
        let list = match test {
            Test::Static => &s.static8,
            Test::Dynamic => &s.dynamic8,
        };
        if let Some((_, _, st)) = list.iter().find(|(c, _, _)| *c == cfg) {
            for k in 0..3 {
                out[k] += st[k];
            }
        }
    }
    out
}

/// The per-seed mean errors (position, orientation) of the single model masking `mask`.
fn single_errors(r: &[SeedEvaluation], cfg: Learned, mask: u8) -> Vec<(f64, f64)> {
    r.iter()
        .flat_map(|s| s.singles.iter())
        .filter(|(c, m, _, _)| *c == cfg && *m == mask)
        .map(|(_, _, p, o)| (*p, *o))
        .collect()
}

/// Per mask of a single-model subset, over seeds: mean of the per-seed mean errors.
pub(crate) fn subset_means(r: &[SeedEvaluation], cfg: Learned, n_used: u32) -> Vec<(u8, f64, f64)> {
    let mut out: Vec<(u8, f64, f64)> = Vec::new();
    for &mask in MASKS.iter().filter(|m| 8 - m.count_ones() == n_used) {
        let v = single_errors(r, cfg, mask);
        if v.is_empty() {
            continue;
        }
        let n = v.len() as f64;
        out.push((
            mask,
            v.iter().map(|x| x.0).sum::<f64>() / n,
            v.iter().map(|x| x.1).sum::<f64>() / n,
        ));
    }
    out
}

/// Mean ± sd over the seeds of one single model's mean errors.
pub(crate) fn subset_seed_errors(r: &[SeedEvaluation], cfg: Learned, mask: u8) -> (MeanSd, MeanSd) {
    let v = single_errors(r, cfg, mask);
    (
        MeanSd::of(&v.iter().map(|x| x.0).collect::<Vec<_>>()),
        MeanSd::of(&v.iter().map(|x| x.1).collect::<Vec<_>>()),
    )
}

fn ranks(v: &[f64]) -> Vec<f64> {
    let mut idx: Vec<usize> = (0..v.len()).collect();
    idx.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
    let mut r = vec![0.0; v.len()];
    for (rank, &i) in idx.iter().enumerate() {
        r[i] = rank as f64;
    }
    r
}

/// Spearman's rank correlation of the pairs (ties ranked by order).
pub(crate) fn spearman(pairs: &[(f64, f64)]) -> f64 {
    let a = ranks(&pairs.iter().map(|p| p.0).collect::<Vec<_>>());
    let b = ranks(&pairs.iter().map(|p| p.1).collect::<Vec<_>>());
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(&b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt().max(1e-300)
}
