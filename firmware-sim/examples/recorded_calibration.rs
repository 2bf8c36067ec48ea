//! Calibration recorded during motion, as a lab without a static rig would do it: the first
//! ROWS samples of a trajectory at RATE Hz (consecutive rows, so leave-one-out sees each row's
//! neighbours), then a long clean stream of another trajectory. Per seed and influence level
//! `K`: clean samples flagged (a sensor flagged, or `unreliable`) and the worst trusted error.
//!
//! `cargo run --release -p firmware-sim --example recorded_calibration -- DESIGN RATE ROWS SECONDS`
use estimator_core::{Estimator, ModelKind, Status};
use firmware_sim::replay::config_at;
use firmware_sim::stream::Stream;
use firmware_sim::sweep::CleanStats;
use host_trainer::train::{train, TrainOptions};
use neck_host::calibration::to_calibration;
use neck_host::metrics::pose_error;
use neck_host::BlobBuf;
use neck_sim::design::Design;
use neck_sim::neck::Neck;
use neck_sim::trajectory::{trajectory, Sample};

fn main() {
    let a: Vec<String> = std::env::args().collect();
    let (Some(design), Some(Ok(rate)), Some(Ok(rows)), Some(Ok(secs))) = (
        a.get(1).and_then(|d| Design::from_name(d)),
        a.get(2).map(|r| r.parse::<f64>()),
        a.get(3).map(|r| r.parse::<usize>()),
        a.get(4).map(|s| s.parse::<f64>()),
    ) else {
        eprintln!("usage: recorded_calibration DESIGN RATE ROWS SECONDS");
        std::process::exit(2);
    };
    println!("design {design}, calibration: first {rows} samples of a trajectory at {rate} Hz; clean stream {secs} s");
    for seed in 1..=4u64 {
        let mut neck = Neck::with_params(design.params(), seed);
        let units = neck.units();
        let rec = trajectory(
            &mut neck,
            rows as f64 / rate + 1.0,
            rate,
            seed.wrapping_add(500),
        );
        // The neck delivers its readings as the sensors would (quantised, clipped at rails).
        let rec: Vec<Sample> = rec.into_iter().take(rows).collect();
        let calib = to_calibration(&rec, "calib.csv".as_ref());
        neck.reset_warm_start();
        let traj = trajectory(&mut neck, secs, rate, seed.wrapping_add(1000));
        let stream = Stream::from_samples(&traj, &[], &units, seed);
        for k in [10.0, 20.0] {
            let opts = TrainOptions {
                kind: ModelKind::Quadratic,
                seed,
                influence_k: k,
                ..TrainOptions::default()
            };
            let blob = BlobBuf::new(
                &train(&calib, &opts)
                    .and_then(|t| t.to_blob())
                    .expect("fits"),
            );
            let set = blob.models("models.bin".as_ref()).expect("valid blob");
            let mut est = Estimator::with_config(&set, config_at(rate).expect("a valid rate"));
            let (mut clean, mut worst_mm, mut worst_deg) = (CleanStats::default(), 0.0f64, 0.0f64);
            for (row, truth) in stream.readings.iter().zip(&stream.true_pose) {
                let e = est.step(&row.map(|v| v as f32));
                clean.observe(&e, 0);
                if e.faulty == 0 && e.status != Status::Unreliable {
                    let (p, o) = pose_error(&e.pose.map(f64::from), truth);
                    worst_mm = worst_mm.max(p);
                    worst_deg = worst_deg.max(o);
                }
            }
            let causes: Vec<String> = CleanStats::CAUSES
                .iter()
                .zip(clean.episodes)
                .filter(|(_, n)| *n > 0)
                .map(|(c, n)| format!("{c} {n}"))
                .collect();
            println!(
                "seed {seed} K {k:>4}: flagged {:>6} of {} (episodes by what started them: {}), largest influence score {:.2}, worst trusted {worst_mm:.2} mm / {worst_deg:.2} deg",
                clean.flagged,
                clean.samples,
                if causes.is_empty() { "none".to_string() } else { causes.join(", ") },
                clean.influence_max,
            );
        }
    }
}
