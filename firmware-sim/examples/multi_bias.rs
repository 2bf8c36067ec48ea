//! Several biases at once (docs/detection.md, fifth round): every pair and every triple of
//! sensors biased together (signs alternating over the set) from 5 s on; per number of
//! sensors and bias size, how the second after the onset is reported and the worst trusted
//! error (samples `nominal` or `degraded`) against the clean stream's worst.
//!
//! `cargo run --release -p firmware-sim --example multi_bias -- DESIGN RATE SEED [TRAIN_ROWS]`,
//! e.g. `-- default 300 1`.
use estimator_core::{Estimator, Status};
use firmware_sim::design::Design;
use firmware_sim::faults::{Fault, FaultMode};
use firmware_sim::matrix::bench_at;
use firmware_sim::replay::config_at;
use firmware_sim::stream::Stream;
use host_trainer::metrics::pose_error;

/// Onset of the biases (s), well after the start-up.
const ONSET_S: f64 = 5.0;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 4 && a.len() != 5 {
        eprintln!("usage: multi_bias DESIGN RATE SEED [TRAIN_ROWS]");
        std::process::exit(2);
    }
    let design = Design::from_name(&a[1]).unwrap();
    let rate: f64 = a[2].parse().unwrap();
    let seed: u64 = a[3].parse().unwrap();
    let rows: usize = a.get(4).map_or(20, |r| r.parse().unwrap());
    let b = bench_at(design.params(), seed, rows, rate, 12.0);
    let set = b.blob.models(std::path::Path::new("m")).unwrap();
    let units = b.neck.units();
    let run = |faults: &[Fault]| {
        let st = Stream::from_samples(&b.trajectory, faults, &units, seed);
        let mut est = Estimator::with_config(&set, config_at(rate).unwrap());
        let (mut worst, mut late, mut unreliable, mut isolated, mut n) =
            ((0.0f64, 0.0f64), (0.0f64, 0.0f64), 0, 0, 0);
        let mask: u8 = faults.iter().map(|f| 1u8 << f.sensor).sum();
        for (i, row) in st.readings.iter().enumerate() {
            let e = est.step(&row.map(|v| v as f32));
            let t = st.t[i];
            if faults.is_empty() || (ONSET_S..ONSET_S + 1.0).contains(&t) {
                n += 1;
                match e.status {
                    Status::Unreliable => unreliable += 1,
                    _ => {
                        let (p, o) = pose_error(&e.pose.map(f64::from), &st.true_pose[i]);
                        worst = (worst.0.max(p), worst.1.max(o));
                        if t >= ONSET_S + 0.5 {
                            late = (late.0.max(p), late.1.max(o));
                        }
                        isolated += usize::from(e.faulty == mask && e.status == Status::Degraded);
                    }
                }
            }
        }
        (worst, late, unreliable, isolated, n)
    };
    let (clean, ..) = run(&[]);
    println!(
        "{} at {rate} Hz, seed {seed}, {rows} poses; clean max {:.3} mm / {:.3} deg",
        a[1], clean.0, clean.1
    );
    println!("| sensors at once | bias (mm) | cases | all isolated within 1 s | share unreliable | worst trusted 0–1 s (mm / deg) | its sensors | cases trusted > 2x clean max 0–1 s | the same 0.5–1 s | worst trusted 0.5–1 s (mm / deg) |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for k in [2u32, 3] {
        for size in [1.0, 2.0, 4.0] {
            let (mut cases, mut iso, mut unrel, mut samples, mut bad, mut bad_late) =
                (0, 0, 0, 0, 0, 0);
            let (mut worst, mut worst_late) = ((0.0f64, 0.0f64), (0.0f64, 0.0f64));
            let mut worst_set = 0u8;
            for set_mask in 0u8..=255 {
                if set_mask.count_ones() != k {
                    continue;
                }
                // Signs alternate over the set's sensors, lowest first.
                let faults: Vec<Fault> = (0..8)
                    .filter(|s| set_mask & (1 << s) != 0)
                    .enumerate()
                    .map(|(j, sensor)| Fault {
                        sensor,
                        kind: FaultMode::Bias(if j.is_multiple_of(2) { size } else { -size }),
                        start: ONSET_S,
                        end: None,
                    })
                    .collect();
                let (w, l, u, i, n) = run(&faults);
                cases += 1;
                iso += usize::from(i > 0);
                unrel += u;
                samples += n;
                if w.1 > worst.1 {
                    worst_set = set_mask;
                }
                worst = (worst.0.max(w.0), worst.1.max(w.1));
                let over = |e: (f64, f64)| e.0 > 2.0 * clean.0 || e.1 > 2.0 * clean.1;
                bad += usize::from(over(w));
                bad_late += usize::from(over(l));
                worst_late = (worst_late.0.max(l.0), worst_late.1.max(l.1));
            }
            let names: Vec<String> = (0..8)
                .filter(|s| worst_set & (1 << s) != 0)
                .map(|s| format!("l{}", s + 1))
                .collect();
            println!(
                "| {k} | {size} | {cases} | {iso} | {:.1} % | {:.2} / {:.2} | {} | {bad} | {bad_late} | {:.2} / {:.2} |",
                100.0 * unrel as f64 / samples as f64,
                worst.0,
                worst.1,
                names.join(", "),
                worst_late.0,
                worst_late.1,
            );
        }
    }
}
