// Experiment: influence statistic of each sensor (stage 2), separation clean vs faulty.
use estimator_core::masks::MASKS;
use estimator_core::ModelSet;
use firmware_sim::design::Design;
use firmware_sim::neck::Neck;
use firmware_sim::pipeline::{split, to_calibration};
use firmware_sim::trajectory::{calibration_poses, trajectory};
use host_trainer::train::{train, TrainOptions};

fn means(set: &ModelSet, z: &[f32; 8]) -> ([f64; 6], [[f64; 6]; 8]) {
    let mut all = [0.0; 6];
    let mut a = [[0.0; 6]; 8];
    for m in 0..28 {
        let p = set.predict(m, z);
        for d in 0..6 {
            all[d] += p[d] as f64 / 28.0;
        }
        for f in 0..8 {
            if MASKS[m] & (1 << f) != 0 {
                for d in 0..6 {
                    a[f][d] += p[d] as f64 / 7.0;
                }
            }
        }
    }
    (all, a)
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let design = Design::from_name(&args[1]).unwrap();
    let seed: u64 = args[2].parse().unwrap();
    let rate: f64 = args.get(3).map_or(300.0, |s| s.parse().unwrap());
    let mut neck = Neck::with_params(design.params(), seed);
    let calib = calibration_poses(&mut neck, 200, seed);
    let c = to_calibration(&calib, std::path::Path::new("c.csv"));
    let (tr, _) = split(&c, 20, seed);
    let trained = train(
        &tr,
        &TrainOptions {
            seed,
            ..Default::default()
        },
    )
    .unwrap();
    let blob = trained.to_blob().unwrap();
    let buf = host_trainer::BlobBuf::new(&blob);
    let set = buf.models(std::path::Path::new("m")).unwrap();
    let h = set.header().clone();
    let n = tr.len();
    // directions
    let mut dir = [[0.0f64; 6]; 8];
    for r in 0..n {
        let raw: [f32; 8] = tr.readings[r].map(|v| v as f32);
        for f in 0..8 {
            let eps = 0.01 * h.scale[f];
            let mut up = raw;
            up[f] += eps;
            let mut dn = raw;
            dn[f] -= eps;
            let (pu, au) = means(&set, &set.standardise(&up));
            let (pd, ad) = means(&set, &set.standardise(&dn));
            for d in 0..6 {
                dir[f][d] +=
                    ((pu[d] - au[f][d]) - (pd[d] - ad[f][d])) / (2.0 * eps as f64) / n as f64;
            }
        }
    }
    // LOO deltas
    let mut dl = vec![[[0.0f64; 6]; 8]; n];
    for r in 0..n {
        for d in 0..6 {
            let mut all = 0.0;
            let mut a = [0.0; 8];
            for m in 0..28 {
                let p = trained.loo[m][(r, d)];
                all += p / 28.0;
                for f in 0..8 {
                    if MASKS[m] & (1 << f) != 0 {
                        a[f] += p / 7.0;
                    }
                }
            }
            for f in 0..8 {
                dl[r][f][d] = all - a[f];
            }
        }
    }
    let mut w = [[0.0f64; 6]; 8];
    let mut sig = [0.0f64; 8];
    for f in 0..8 {
        let s2: Vec<f64> = (0..6)
            .map(|d| (0..n).map(|r| dl[r][f][d].powi(2)).sum::<f64>() / n as f64)
            .collect();
        let mut den = 0.0;
        for d in 0..6 {
            den += dir[f][d] * dir[f][d] / s2[d];
        }
        for d in 0..6 {
            w[f][d] = dir[f][d] / s2[d] / den;
        }
        sig[f] = ((0..n)
            .map(|r| (0..6).map(|d| w[f][d] * dl[r][f][d]).sum::<f64>().powi(2))
            .sum::<f64>()
            / n as f64)
            .sqrt();
    }
    let (_, test) = split(&c, 20, seed);
    {
        let (mut l, mut hd) = (0.0, 0.0);
        let (mut ld, mut hdd) = (0.0, 0.0);
        for m in 0..28 {
            for r in 0..n {
                for d in [0usize, 5] {
                    let e = (trained.loo[m][(r, d)] - tr.poses[r][d]).powi(2) / n as f64 / 28.0;
                    if d == 0 {
                        l += e
                    } else {
                        ld += e
                    }
                }
            }
            for r in 0..test.len() {
                let p = set.predict(m, &set.standardise(&test.readings[r].map(|v| v as f32)));
                for d in [0usize, 5] {
                    let e = (p[d] as f64 - test.poses[r][d]).powi(2) / test.len() as f64 / 28.0;
                    if d == 0 {
                        hd += e
                    } else {
                        hdd += e
                    }
                }
            }
        }
        println!(
            "per-model rmse x: loo {:.3} held-out {:.3}; rz: loo {:.3} held-out {:.3}",
            l.sqrt(),
            hd.sqrt(),
            ld.sqrt(),
            hdd.sqrt()
        );
    }
    let mut held = [0.0f64; 8];
    for r in 0..test.len() {
        let r32 = test.readings[r].map(|v| v as f32);
        let (p, a) = means(&set, &set.standardise(&r32));
        for f in 0..8 {
            let v: f64 = (0..6).map(|d| w[f][d] * (p[d] - a[f][d])).sum();
            held[f] += v * v / test.len() as f64;
        }
    }
    println!(
        "held-out rms / loo sigma: {:?}",
        (0..8)
            .map(|f| format!("{:.2}", held[f].sqrt() / sig[f]))
            .collect::<Vec<_>>()
    );
    let units = neck.units();
    println!(
        "sigma (mm): {:?}",
        (0..8)
            .map(|f| format!("{:.3}", sig[f] / units[f].per_mm))
            .collect::<Vec<_>>()
    );
    neck.reset_warm_start();
    let traj = trajectory(&mut neck, 12.0, rate, seed + 1000);
    let u = |raw: &[f64; 8]| -> [f64; 8] {
        let r32 = raw.map(|v| v as f32);
        let (p, a) = means(&set, &set.standardise(&r32));
        let mut out = [0.0; 8];
        for f in 0..8 {
            out[f] = (0..6).map(|d| w[f][d] * (p[d] - a[f][d])).sum::<f64>() / sig[f];
        }
        out
    };
    let mut clean = vec![];
    for s in &traj {
        let v = u(&s.readings);
        clean.push(v.iter().fold(0.0f64, |m, x| m.max(x.abs())));
    }
    let mut cs = clean.clone();
    cs.sort_by(|a, b| a.total_cmp(b));
    let cmax = cs[cs.len() - 1];
    println!(
        "clean |u| max {:.2}, p99 {:.2}, p50 {:.2}",
        cmax,
        cs[cs.len() * 99 / 100],
        cs[cs.len() / 2]
    );
    for delta in [0.25, 0.5, 1.0, 2.0, 4.0] {
        let (mut det, mut iso, mut tot) = (0, 0, 0);
        let mut med = vec![];
        for (k, s) in traj.iter().enumerate().step_by(37) {
            for f in 0..8 {
                for sign in [-1.0, 1.0] {
                    let mut raw = s.readings;
                    raw[f] = units[f].deliver(raw[f] + sign * delta * units[f].per_mm);
                    let v = u(&raw);
                    let am = (0..8)
                        .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
                        .unwrap();
                    let second = (0..8)
                        .filter(|&g| g != f)
                        .map(|g| v[g].abs())
                        .fold(0.0, f64::max);
                    tot += 1;
                    med.push(v[f].abs());
                    if v[f].abs() > cmax * 1.5 {
                        det += 1;
                    }
                    if am == f && v[f].abs() > cmax * 1.5 && v[f].abs() > 2.0 * second {
                        iso += 1;
                    }
                    let _ = k;
                }
            }
        }
        med.sort_by(|a, b| a.total_cmp(b));
        println!(
            "delta {delta}: |u_f| median {:.1}, detect(>1.5 clean max) {:.0}%, isolate {:.0}%",
            med[med.len() / 2],
            100.0 * det as f64 / tot as f64,
            100.0 * iso as f64 / tot as f64
        );
    }
}
