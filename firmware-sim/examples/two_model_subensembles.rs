//! The paper's scalability option (§5.6): "restrict the sub-ensembles to a maximum of
//! two models", measured on static accuracy before any of it goes into the core.
//!
//! For every design and seed: 200 calibration poses, a blob fitted on 20, the other 180 as
//! test poses, of which those with no sensor at a converter's rail (the estimator excludes a
//! railed sensor, so only these reach the nominal pose; their number follows the design). The nominal pose from the 28 stage-2 models (today's equal-weight mean) against
//! the same 28 each weighted by its inverse leave-one-out error, and the mean of 8
//! sub-ensembles of 2 models each, chosen two ways: the two models masking each
//! sensor with the smallest leave-one-out error on the training rows (`best two`; their union
//! is what a step would evaluate), or a fixed cycle `{l1,l2}, {l2,l3}, …, {l8,l1}` (8 models).
//! Then one sensor left out (NaN), averaged over the sensors: the 7 models that do not read it
//! against the 2 chosen ones. Mean position (mm) and orientation (deg) error over the test
//! poses; `models` is how many stage-2 models the nominal step would evaluate.
//!
//! `cargo run --release -p firmware-sim --example two_model_subensembles [-- SEEDS]` (4 by
//! default).
use estimator_core::masks::{model_of_mask, MASKS, N_SENSORS, STAGE_START};
use firmware_sim::simulation::split;
use host_trainer::train::{train, TrainOptions};
use neck_host::calibration::to_calibration;
use neck_host::metrics::pose_error;
use neck_host::BlobBuf;
use neck_sim::design::Design;
use neck_sim::neck::Neck;
use neck_sim::trajectory::calibration_poses;

fn main() {
    let seeds: u64 = std::env::args()
        .nth(1)
        .map_or(4, |s| s.parse().expect("a seed count"));
    println!("| design (test poses) | nominal: 28 models | 28 weighted by their leave-one-out error | best two (models) | cycle (8 models) | one left out: its 7 models | best two | cycle |");
    println!("|---|---|---|---|---|---|---|---|");
    for design in Design::ALL {
        let mut acc = [[0.0f64; 2]; 7];
        let mut union = 0usize;
        let mut poses = 0usize;
        for seed in 1..=seeds {
            let mut neck = Neck::with_params(design.params(), seed);
            let calib = calibration_poses(&mut neck, 200, seed);
            let c = to_calibration(&calib, std::path::Path::new("calib.csv"));
            let (tr, test) = split(&c, 20, seed);
            let opts = TrainOptions {
                seed,
                ..TrainOptions::default()
            };
            let trained = train(&tr, &opts).expect("simulated calibration fits");
            let blob = BlobBuf::new(&trained.to_blob().expect("a blob"));
            let set = blob.models(std::path::Path::new("m")).expect("valid blob");
            // Leave-one-out error of every stage-2 model on the training rows.
            let stage2: Vec<usize> = (STAGE_START[0]..STAGE_START[1]).collect();
            let loo_err = |m: usize| -> f64 {
                let p = &trained.loo[m];
                (0..tr.len())
                    .map(|r| {
                        let q: [f64; 6] = std::array::from_fn(|d| p[(r, d)]);
                        let (e_p, e_o) = pose_error(&q, &tr.poses[r]);
                        e_p * e_p + e_o * e_o
                    })
                    .sum::<f64>()
                    / tr.len() as f64
            };
            let err: Vec<f64> = stage2.iter().map(|&m| loo_err(m)).collect();
            let best_two: Vec<[usize; 2]> = (0..N_SENSORS)
                .map(|g| {
                    let mut of_g: Vec<usize> = stage2
                        .iter()
                        .copied()
                        .filter(|&m| MASKS[m] & (1 << g) != 0)
                        .collect();
                    of_g.sort_by(|&a, &b| {
                        err[a - STAGE_START[0]].total_cmp(&err[b - STAGE_START[0]])
                    });
                    [of_g[0], of_g[1]]
                })
                .collect();
            let cycle: Vec<[usize; 2]> = (0..N_SENSORS)
                .map(|g| {
                    let prev = (g + N_SENSORS - 1) % N_SENSORS;
                    let next = (g + 1) % N_SENSORS;
                    let m = |a: usize, b: usize| {
                        model_of_mask((1 << a) | (1 << b)).expect("a stage-2 mask")
                    };
                    [m(prev, g), m(g, next)]
                })
                .collect();
            let mut u: Vec<usize> = best_two.iter().flatten().copied().collect();
            u.sort_unstable();
            u.dedup();
            union += u.len();
            // The poses the nominal step sees: a reading at its rail is excluded (stage 3).
            let (rail_lo, rail_hi) = set.rails();
            for (r, truth) in test.readings.iter().zip(&test.poses) {
                let raw: [f32; 8] = r.map(|v| v as f32);
                if (0..N_SENSORS).any(|i| raw[i] <= rail_lo[i] || raw[i] >= rail_hi[i]) {
                    continue;
                }
                poses += 1;
                let z = set.standardise(&raw);
                let p: Vec<[f64; 6]> = (0..STAGE_START[1])
                    .map(|m| set.predict(m, &z).map(f64::from))
                    .collect();
                let mean = |ms: &[usize]| -> [f64; 6] {
                    std::array::from_fn(|d| {
                        ms.iter().map(|&m| p[m][d]).sum::<f64>() / ms.len() as f64
                    })
                };
                let mean_of_pairs = |pairs: &[[usize; 2]]| -> [f64; 6] {
                    let flat: Vec<usize> = pairs.iter().flatten().copied().collect();
                    mean(&flat)
                };
                let mut add = |k: usize, q: [f64; 6], w: f64| {
                    let (e_p, e_o) = pose_error(&q, truth);
                    acc[k][0] += w * e_p;
                    acc[k][1] += w * e_o;
                };
                add(0, mean(&stage2), 1.0);
                add(1, mean_of_pairs(&best_two), 1.0);
                add(2, mean_of_pairs(&cycle), 1.0);
                // All 28, each weighted by its inverse leave-one-out error.
                let inv: Vec<f64> = err.iter().map(|e| 1.0 / e).collect();
                let total: f64 = inv.iter().sum();
                let weighted: [f64; 6] = std::array::from_fn(|d| {
                    stage2
                        .iter()
                        .zip(&inv)
                        .map(|(&m, w)| w * p[m][d])
                        .sum::<f64>()
                        / total
                });
                add(6, weighted, 1.0);
                for g in 0..N_SENSORS {
                    let seven: Vec<usize> = stage2
                        .iter()
                        .copied()
                        .filter(|&m| MASKS[m] & (1 << g) != 0)
                        .collect();
                    let w = 1.0 / N_SENSORS as f64;
                    add(3, mean(&seven), w);
                    add(4, mean(&best_two[g]), w);
                    add(5, mean(&cycle[g]), w);
                }
            }
        }
        let n = poses.max(1) as f64;
        let cell = |k: usize| format!("{:.3} mm / {:.3}°", acc[k][0] / n, acc[k][1] / n);
        println!(
            "| {design} ({poses}) | {} | {} | {} ({:.1}) | {} | {} | {} | {} |",
            cell(0),
            cell(6),
            cell(1),
            union as f64 / seeds as f64,
            cell(2),
            cell(3),
            cell(4),
            cell(5)
        );
    }
}
