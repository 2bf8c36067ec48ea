//! Scratch probe: parity ratios of the estimate's pose on a clean stream and under pairs.
use estimator_core::{parity, Estimator, Status};
use firmware_sim::fitted::fitted_neck_at as bench_at;
use firmware_sim::multi::alternating;
use firmware_sim::replay::config_at;
use firmware_sim::stream::Stream;
use neck_host::pose_error;
use neck_sim::design::Design;
use neck_sim::faults::FaultMode;

fn main() {
    let a: Vec<String> = std::env::args().collect();
    if a[1] == "--rec" {
        return recording(&a[2], &a[3]);
    }
    if a[1] == "--case" {
        return case(&a);
    }
    let design = Design::from_name(&a[1]).unwrap();
    let rate: f64 = a[2].parse().unwrap();
    let seed: u64 = a[3].parse().unwrap();
    let rows: usize = a[4].parse().unwrap();
    let size: f64 = a[5].parse().unwrap();
    let bench = bench_at(design.params(), seed, rows, rate, 30.0);
    let set = bench.blob.models(std::path::Path::new("b")).unwrap();
    let (par, prow) = set.parity().unwrap();
    println!("level {:.2} sigma s2 {:?}", par.level, par.sigma[0]);
    let run = |sensors: u8| {
        let faults = alternating(
            (0..8).filter(|s| sensors & (1 << s) != 0),
            size,
            FaultMode::Bias,
            10.0,
        );
        let st = Stream::from_samples(&bench.trajectory, &faults, &bench.neck.units(), seed);
        let mut est = Estimator::with_config(&set, config_at(rate).unwrap());
        let mut maxr: f32 = 0.0;
        let mut flagged = 0;
        let mut worst_trusted = (0.0f64, 0.0f64);
        let mut caught_bad = 0;
        let mut bad = 0;
        let mut worst_unflag = (0.0f64, 0.0f64);
        for (row, (&t, truth)) in st.readings.iter().zip(st.t.iter().zip(&st.true_pose)) {
            let r = row.map(|v| v as f32);
            let e = est.step(&r);
            if t < 10.5 {
                continue;
            }
            if e.status == Status::Unreliable {
                flagged += 1;
                continue;
            }
            if e.faulty != 0 {
                flagged += 1;
            }
            let z = set.standardise(&r);
            let stage = e.stage;
            let res = parity::check(prow, par, &z, &e.pose, stage, e.faulty | e.saturated, 1.0);
            maxr = maxr.max(res.max);
            let (p, o) = pose_error(&e.pose.map(f64::from), truth);
            worst_trusted = (worst_trusted.0.max(p), worst_trusted.1.max(o));
            if !res.consistent() {
            } else {
                worst_unflag = (worst_unflag.0.max(p), worst_unflag.1.max(o));
            }
            if o > 2.0 || p > 1.0 {
                bad += 1;
                if !res.consistent() {
                    caught_bad += 1;
                }
            }
        }
        (maxr, flagged, worst_trusted, bad, caught_bad, worst_unflag)
    };
    let c = run(0);
    println!(
        "clean: max ratio {:.2}, flagged {}, worst {:.3}/{:.3}",
        c.0, c.1, c.2 .0, c.2 .1
    );
    let mut n = 0;
    let mut missed = 0;
    for m in 0u8..=255 {
        if m.count_ones() != 2 && m != 0xF0 {
            continue;
        }
        let r = run(m);
        n += 1;
        if r.5 .1 > 2.0 * c.2 .1.max(0.3) || r.5 .0 > 2.0 * c.2 .0.max(0.2) {
            missed += 1;
            println!("  {m:08b}: max {:.2} flagged {} trusted worst {:.2}/{:.2} bad {} caught {} worst unflagged {:.2}/{:.2}", r.0, r.1, r.2.0, r.2.1, r.3, r.4, r.5.0, r.5.1);
        }
    }
    println!("pairs+group: {n} cases, {missed} with unflagged trusted error > 2x clean");
}

#[allow(dead_code)]
pub fn recording(blob: &str, stream: &str) {
    let bytes = std::fs::read(blob).unwrap();
    let buf = neck_host::BlobBuf::new(&bytes);
    let set = buf.models(std::path::Path::new(blob)).unwrap();
    let (par, prow) = set.parity().unwrap();
    println!("level {:.2} sigma s2 {:?}", par.level, par.sigma[0]);
    let text = std::fs::read_to_string(stream).unwrap();
    let mut lines = text.lines();
    let head: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |n: &str| head.iter().position(|h| *h == n).unwrap();
    let li: Vec<usize> = (1..=8).map(|i| col(&format!("l{i}"))).collect();
    let mut est = Estimator::with_config(&set, config_at(9.0).unwrap().with_stale_s(1e6).unwrap());
    let mut hist = [0usize; 6];
    for line in lines {
        let v: Vec<f64> = line.split(',').map(|x| x.parse().unwrap()).collect();
        let r: [f32; 8] = std::array::from_fn(|i| v[li[i]] as f32);
        let e = est.step(&r);
        let z = set.standardise(&r);
        let res = parity::check(prow, par, &z, &e.pose, e.stage, e.saturated, 1.0);
        let b = if res.max < 0.5 {
            0
        } else if res.max < 1.0 {
            1
        } else if res.max < 2.0 {
            2
        } else if res.max < 4.0 {
            3
        } else if res.max < 8.0 {
            4
        } else {
            5
        };
        hist[b] += 1;
        if res.max > 1.0 {
            println!(
                "  t {} max {:.2} worst l{} status {:?} faulty {:08b} sat {:08b}",
                v[0],
                res.max,
                res.worst + 1,
                e.status,
                e.faulty,
                e.saturated
            );
        }
    }
    println!("parity max hist <0.5 <1 <2 <4 <8 >8: {hist:?}");
}

#[allow(dead_code)]
pub fn case(a: &[String]) {
    let design = Design::from_name(&a[2]).unwrap();
    let rate: f64 = a[3].parse().unwrap();
    let seed: u64 = a[4].parse().unwrap();
    let rows: usize = a[5].parse().unwrap();
    let size: f64 = a[6].parse().unwrap();
    let mask: u8 = u8::from_str_radix(&a[7], 2).unwrap();
    let bench = bench_at(design.params(), seed, rows, rate, 12.0);
    let set = bench.blob.models(std::path::Path::new("b")).unwrap();
    println!("level {:.2}", set.parity().unwrap().0.level);
    let faults = alternating(
        (0..8).filter(|s| mask & (1 << s) != 0),
        size,
        FaultMode::Bias,
        5.0,
    );
    let st = Stream::from_samples(&bench.trajectory, &faults, &bench.neck.units(), seed);
    let mut est = Estimator::with_config(&set, config_at(rate).unwrap());
    let every: usize = (rate / 30.0).max(1.0) as usize;
    for (k, (row, (&t, truth))) in st
        .readings
        .iter()
        .zip(st.t.iter().zip(&st.true_pose))
        .enumerate()
    {
        let e = est.step(&row.map(|v| v as f32));
        if !(4.9..6.0).contains(&t) || k % every != 0 {
            continue;
        }
        let (p, o) = pose_error(&e.pose.map(f64::from), truth);
        println!(
            "t {t:.3} {:?} faulty {:08b} stage {} parity {:.2} infl {:.2} err {p:.2}/{o:.2}",
            e.status, e.faulty, e.stage, e.parity_ratio, e.influence_score
        );
    }
}
