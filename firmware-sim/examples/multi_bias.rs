//! Several biases at once (docs/detection.md, fifth and sixth rounds; [`firmware_sim::multi`]):
//! every pair and every triple of sensors biased together (signs alternating over the set)
//! from 5 s on; per number of sensors and bias size, how the second after the onset is
//! reported and the worst trusted error (samples `nominal` or `degraded`) over that second and
//! from 0.5 s on, against the clean stream's worst.
//!
//! `cargo run --release -p firmware-sim --example multi_bias -- DESIGN RATE SEED [TRAIN_ROWS]`,
//! e.g. `-- default 300 1`.
use firmware_sim::multi::{MultiBias, Outcome};
use firmware_sim::replay::config_at;
use neck_host::sensor_names;
use neck_sim::design::Design;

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
    let bench = MultiBias::new(design, rate, seed, rows, config_at(rate).unwrap());
    let clean = bench.clean().unwrap();
    println!(
        "{} at {rate} Hz, seed {seed}, {rows} poses; clean max {:.3} mm / {:.3} deg",
        a[1], clean.worst.0, clean.worst.1
    );
    println!("| sensors at once | bias (mm) | cases | all isolated within 1 s | share unreliable | worst trusted 0–1 s (mm / deg) | its sensors | cases trusted > 2x clean max 0–1 s | the same 0.5–1 s | worst trusted 0.5–1 s (mm / deg) |");
    println!("|---|---|---|---|---|---|---|---|---|---|");
    for k in [2u32, 3] {
        for size in [1.0, 2.0, 4.0] {
            let cases = bench.cases(k, size).unwrap();
            let max = |f: fn(&Outcome) -> (f64, f64)| {
                cases
                    .iter()
                    .map(f)
                    .fold((0.0f64, 0.0f64), |w, e| (w.0.max(e.0), w.1.max(e.1)))
            };
            let (worst, late) = (max(|c| c.worst), max(|c| c.late));
            let worst_set = cases
                .iter()
                .filter(|c| c.worst.1 > 0.0)
                .max_by(|x, y| x.worst.1.total_cmp(&y.worst.1))
                .map_or(0, |c| c.sensors);
            let count = |f: &dyn Fn(&Outcome) -> bool| cases.iter().filter(|c| f(c)).count();
            let unreliable: usize = cases.iter().map(|c| c.unreliable).sum();
            let samples: usize = cases.iter().map(|c| c.samples).sum();
            println!(
                "| {k} | {size} | {} | {} | {:.1} % | {:.2} / {:.2} | {} | {} | {} | {:.2} / {:.2} |",
                cases.len(),
                count(&|c| c.isolated > 0),
                100.0 * unreliable as f64 / samples as f64,
                worst.0,
                worst.1,
                sensor_names(worst_set),
                count(&|c| Outcome::over(c.worst, &clean)),
                count(&|c| Outcome::over(c.late, &clean)),
                late.0,
                late.1,
            );
        }
    }
}
