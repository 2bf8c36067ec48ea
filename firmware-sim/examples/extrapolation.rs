//! Does the models' disagreement on clean data grow where they extrapolate? For each seed of a
//! design: a blob fitted on 20 poses with the influence test as it was before its
//! extrapolation scale (`K = 20`, `max_extrapolation = 1`), a clean trajectory, and per bin of
//! the true pose's squared Mahalanobis distance `d²` from the calibration poses the number of
//! samples and the largest influence score (in units of the detection level).
//!
//! `cargo run --release -p firmware-sim --example extrapolation -- DESIGN RATE SECONDS`
//! (docs/detection.md: `-- default 300 300` and `-- incremental-adc 300 300`).
use estimator_core::{Estimator, ModelKind};
use firmware_sim::replay::config_at;
use firmware_sim::simulation::split;
use firmware_sim::stream::Stream;
use host_trainer::influence::Reach;
use host_trainer::train::{train, TrainOptions};
use neck_host::calibration::to_calibration;
use neck_host::BlobBuf;
use neck_sim::design::Design;
use neck_sim::neck::Neck;
use neck_sim::trajectory::{calibration_poses, trajectory};

const BINS: [f64; 8] = [0.0, 3.0, 6.0, 9.0, 12.0, 18.0, 25.0, 40.0];

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let (Some(design), Some(Ok(rate)), Some(Ok(secs))) = (
        a.get(1).and_then(|d| Design::from_name(d)),
        a.get(2).map(|r| r.parse::<f64>()),
        a.get(3).map(|s| s.parse::<f64>()),
    ) else {
        eprintln!("usage: extrapolation DESIGN RATE SECONDS");
        std::process::exit(2);
    };
    println!("design {design} at {rate} Hz, {secs} s per seed; max influence score per d² bin (K = 20, no scale)");
    for seed in 1..=4u64 {
        let mut neck = Neck::with_params(design.params(), seed);
        let calib = to_calibration(
            &calibration_poses(&mut neck, 200, seed),
            "calib.csv".as_ref(),
        );
        let (train_set, _) = split(&calib, 20, seed);
        let opts = TrainOptions {
            kind: ModelKind::Quadratic,
            seed,
            influence_k: 20.0,
            max_extrapolation: 1.0,
            ..TrainOptions::default()
        };
        let blob = BlobBuf::new(
            &train(&train_set, &opts)
                .and_then(|t| t.to_blob())
                .expect("fits"),
        );
        let set = blob.models("models.bin".as_ref()).expect("valid blob");
        let reach = Reach::of(&train_set.poses);
        neck.reset_warm_start();
        let traj = trajectory(&mut neck, secs, rate, seed.wrapping_add(1000));
        let stream = Stream::from_samples(&traj, &[], &neck.units(), seed);
        let mut est = Estimator::with_config(&set, config_at(rate).expect("a valid rate"));
        let mut n = [0usize; BINS.len()];
        let mut max = [0.0f32; BINS.len()];
        for (row, s) in stream.readings.iter().zip(&traj) {
            let e = est.step(&row.map(|v| v as f32));
            let d2 = reach.distance2(&s.true_pose);
            let k = BINS.iter().rposition(|&b| d2 >= b).unwrap_or(0);
            n[k] += 1;
            max[k] = max[k].max(e.influence_score);
        }
        println!(
            "seed {seed}: reach (median leave-one-out d²) {:.1}",
            reach.median_d2
        );
        for (k, b) in BINS.iter().enumerate() {
            println!(
                "  d² ≥ {b:>4}: {:>7} samples, max score {:.3}",
                n[k], max[k]
            );
        }
    }
}
