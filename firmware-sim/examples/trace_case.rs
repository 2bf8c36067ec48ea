//! Traces one sweep case sample by sample: status, flagged sensors, the influence and step
//! scores, the parity ratio, the hypothesis scores of the stage searched and the pose error, from
//! 50 ms before the onset to 1 s after it (3 s for a drift).
//!
//! `cargo run --release -p firmware-sim --example trace_case -- DESIGN RATE SEED SENSOR KIND SIZE ONSET`
//! with SENSOR 0-based (or several, comma-separated, biased with alternating signs as in
//! `multi_bias`: `0,2`), KIND `step`, `drift` or `zero` (`step+`, `drift+`: every sensor with the same sign), SIZE in mm (or mm/s), ONSET in s, e.g.
//! `-- default 300 1 4 step 8 7.2233` (the rows of `sweep.csv`); an optional ninth argument is
//! the number of calibration poses the blob is fitted on (20, as the sweep's default).
use estimator_core::Estimator;
use firmware_sim::fitted::fitted_neck_at;
use firmware_sim::multi::alternating;
use firmware_sim::replay::config_at;
use firmware_sim::stream::Stream;
use neck_sim::design::Design;
use neck_sim::faults::FaultMode;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 8 && a.len() != 9 {
        eprintln!("usage: trace_case DESIGN RATE SEED SENSOR KIND SIZE ONSET [TRAIN_ROWS]");
        std::process::exit(2);
    }
    let design = Design::from_name(&a[1]).unwrap();
    let rate: f64 = a[2].parse().unwrap();
    let seed: u64 = a[3].parse().unwrap();
    let sensors: Vec<usize> = a[4].split(',').map(|s| s.parse().unwrap()).collect();
    let size: f64 = a[6].parse().unwrap();
    let onset: f64 = a[7].parse().unwrap();
    // `step+`, `drift+`: every sensor biased with the same sign.
    let same = a[5].ends_with('+');
    let mode: fn(f64) -> FaultMode = match a[5].trim_end_matches('+') {
        "step" => FaultMode::Bias,
        "drift" => FaultMode::Drift,
        _ => |_| FaultMode::Zero,
    };
    let rows: usize = a.get(8).map_or(20, |r| r.parse().unwrap());
    let b = fitted_neck_at(design.params(), seed, rows, rate, 12.0);
    let set = b.blob.models(std::path::Path::new("m")).unwrap();
    let mut faults = alternating(sensors, size, mode, onset);
    if same {
        for f in &mut faults {
            f.kind = mode(size);
        }
    }
    let st = Stream::from_samples(&b.trajectory, &faults, &b.neck.units(), seed);
    let mut est = Estimator::with_config(&set, config_at(rate).unwrap());
    // Drifts are scored over 3 s, like the sweep's window for them.
    let window = if a[5].starts_with("drift") { 3.0 } else { 1.0 };
    for (i, row) in st.readings.iter().enumerate() {
        let r: [f32; 8] = row.map(|v| v as f32);
        let e = est.step(&r);
        let t = st.t[i];
        if t >= onset - 0.05 && t <= onset + window {
            let pose = e.pose.map(f64::from);
            let (pe, oe) = neck_host::metrics::pose_error(&pose, &st.true_pose[i]);
            println!(
                "{:7.4} st {:?} stage {} next {} ev {:3} f {:08b} sat {:08b} infl {:7.2} step {:6.2} parity {:6.2} hyp [{}] err {:.2} mm {:.2} deg",
                t,
                e.status,
                e.stage,
                e.search_stage,
                e.evaluations,
                e.faulty,
                e.saturated,
                e.influence_score,
                e.step_score,
                e.parity_ratio,
                e.hypothesis_score
                    .iter()
                    .map(|v| format!("{:.2}", v))
                    .collect::<Vec<_>>()
                    .join(" "),
                pe,
                oe
            );
        }
    }
}
