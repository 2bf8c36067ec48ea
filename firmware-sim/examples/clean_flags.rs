//! Where a clean stream is flagged, and by what: runs the estimator over a fault-free stream
//! of a design and prints the blob's calibrated ranges and rails, then one line where each
//! episode of flags (a sensor flagged, or `unreliable`) starts and ends, with the screens'
//! masks, the influence and step scores and the readings.
//!
//! `cargo run --release -p firmware-sim --example clean_flags -- DESIGN RATE SEED SECONDS
//! [TRAIN_ROWS]`, e.g. `-- hysteresis 300 3 900` (the sweep's benches: the blob of seed SEED
//! fitted on TRAIN_ROWS calibration poses, 20 by default; the stream is the fitted neck's trajectory).
use estimator_core::{Estimator, Status};
use firmware_sim::fitted::fitted_neck_at;
use firmware_sim::replay::config_at;
use firmware_sim::stream::Stream;
use neck_sim::design::Design;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a.len() != 5 && a.len() != 6 {
        eprintln!("usage: clean_flags DESIGN RATE SEED SECONDS [TRAIN_ROWS]");
        std::process::exit(2);
    }
    let design = Design::from_name(&a[1]).expect("a design name");
    let rate: f64 = a[2].parse().expect("a rate in Hz");
    let seed: u64 = a[3].parse().expect("a seed");
    let seconds: f64 = a[4].parse().expect("a duration in s");
    let rows: usize = a.get(5).map_or(20, |r| r.parse().expect("a row count"));
    let b = fitted_neck_at(design.params(), seed, rows, rate, seconds);
    let set = b
        .blob
        .models(std::path::Path::new("m"))
        .expect("the fitted neck's blob");
    let h = set.header();
    println!(
        "calibrated range lo {:?}\ncalibrated range hi {:?}\nrails lo {:?}\nrails hi {:?}",
        h.range_lo, h.range_hi, h.rail_lo, h.rail_hi
    );
    let st = Stream::from_samples(&b.trajectory, &[], &b.neck.units(), seed);
    let mut est = Estimator::with_config(&set, config_at(rate).expect("a valid rate"));
    let (mut was, mut flagged) = (false, 0usize);
    for (row, t) in st.readings.iter().zip(&st.t) {
        let r: [f32; 8] = row.map(|v| v as f32);
        let e = est.step(&r);
        let now = e.faulty != 0 || e.status == Status::Unreliable;
        flagged += usize::from(now);
        if now != was {
            println!(
                "{t:9.4} {} {:?} faulty {:08b} invalid {:08b} stale {:08b} saturated {:08b} influence {:.2} step {:.2} readings {r:?}",
                if now { "start" } else { "end  " },
                e.status,
                e.faulty,
                e.invalid,
                e.stale,
                e.saturated,
                e.influence_score,
                e.step_score,
            );
        }
        was = now;
    }
    println!("flagged {flagged} of {} samples", st.readings.len());
}
