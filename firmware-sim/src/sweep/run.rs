//! One stream's sweep: the clean pass with a snapshot of the estimator at each onset, the
//! clean stream with each swept sensor left out, and every case continued from its snapshot.

use super::*;

/// A stream the cases run on: its blob, readings, reference poses and where it moves.
pub(super) struct Prepared<'s, 'a> {
    pub(super) seed: u64,
    pub(super) set: &'s ModelSet<'a>,
    /// How a fault of one [`Source::unit`] shows on each delivered reading, its quantisation
    /// and its rails.
    pub(super) units: [Units; 8],
    pub(super) t: Vec<f64>,
    pub(super) clean: Vec<[f64; 8]>,
    pub(super) truth: Vec<Pose>,
    pub(super) moving: Vec<bool>,
}

/// Runs one seed: its clean streams and every case.
pub(super) fn sweep_seed(
    opts: &SweepOptions,
    design: Design,
    seed: u64,
    config: Config,
    progress: &WorkCounter<'_>,
) -> SeedSweep {
    let mut b: FittedNeck = fitted_neck_at(
        design.params(),
        seed,
        opts.train_rows,
        opts.rate_hz,
        TRAJECTORY_S,
    );
    let set = b
        .blob
        .models(std::path::Path::new("models.bin"))
        .expect("a blob the trainer wrote is valid");
    let truth: Vec<Pose> = b.trajectory.iter().map(|s| s.true_pose).collect();
    let prepared = Prepared {
        seed,
        set: &set,
        units: b.neck.units(),
        t: b.trajectory.iter().map(|s| s.t).collect(),
        clean: b.trajectory.iter().map(|s| s.readings).collect(),
        moving: (0..truth.len()).map(|i| is_moving(&truth, i)).collect(),
        truth,
    };
    let mut result = run_cases(opts, &prepared, config, progress);
    if opts.clean_seconds > 0.0 {
        b.neck.reset_warm_start();
        let long = trajectory(
            &mut b.neck,
            opts.clean_seconds,
            opts.rate_hz,
            seed.wrapping_add(2000),
        );
        let mut est = Estimator::with_config(&set, config);
        for s in &long {
            result
                .clean
                .observe(&est.step(&opts.deliver(&s.readings)), opts.known());
        }
        progress.add(1);
    }
    result
}

/// The clean pass of a stream and every case on it.
pub(super) fn run_cases(
    opts: &SweepOptions,
    p: &Prepared<'_, '_>,
    config: Config,
    progress: &WorkCounter<'_>,
) -> SeedSweep {
    let (seed, set, units) = (p.seed, p.set, &p.units);
    let (t, clean, truth) = (&p.t, &p.clean, &p.truth);
    let starts = onsets(&p.moving, opts.rate_hz, opts.onsets);

    // Clean pass, with snapshots at the onsets.
    let mut est = Estimator::with_config(set, config);
    let mut snaps = Vec::new();
    let mut clean_max = (0.0f64, 0.0f64);
    let mut stats = CleanStats::default();
    for (i, r) in clean.iter().enumerate() {
        if starts.iter().any(|&(o, _)| o == i) {
            snaps.push((i, est.clone()));
        }
        let e = est.step(&opts.deliver(r));
        if trusted(&e) {
            clean_max = max2(clean_max, error(&e, &truth[i]));
        }
        stats.observe(&e, opts.known());
    }
    // The same clean stream with each swept sensor left out.
    let mut without = [(0.0f64, 0.0f64); 8];
    for &s in &opts.sensors {
        let mut est = Estimator::with_config(set, config);
        for (i, r) in clean.iter().enumerate() {
            let mut x = opts.deliver(r);
            x[s] = f32::NAN;
            let e = est.step(&x);
            if trusted(&e) {
                without[s] = max2(without[s], error(&e, &truth[i]));
            }
        }
    }
    progress.add(1);

    let kinds = opts.kinds();
    // Onsets that fell on the same sample run once: count the ones skipped as done.
    let missing = (2 * opts.onsets).saturating_sub(snaps.len()) * opts.sensors.len() * kinds.len();
    progress.add(missing as u64);

    let mut out = Vec::new();
    for (onset, snap) in &snaps {
        let moving = starts.iter().any(|&(o, m)| o == *onset && m);
        for &sensor in &opts.sensors {
            let bit = 1u8 << sensor;
            let known = opts.known();
            for &kind in &kinds {
                let n =
                    ((kind.window_s() * opts.rate_hz).round() as usize).min(clean.len() - onset);
                let tw = &t[*onset..onset + n];
                let fault = Fault::new(sensor, kind.fault(), tw[0]);
                let (faulty, _) = inject(tw, &clean[*onset..onset + n], &[fault], units, seed);
                let frozen = clean[*onset][sensor];
                let (rail_lo, rail_hi) = units[sensor].rail;
                let due = match kind {
                    Kind::Freeze => (0..n).find(|&k| {
                        (clean[onset + k][sensor] - frozen).abs()
                            >= opts.source.freeze_due() * units[sensor].per_mm
                    }),
                    // A reading at its converter's rail is screened as saturated and left out
                    // of the pose, fault or not: the fault shows once it reads inside them.
                    Kind::Step(_) | Kind::Drift(_) => (0..n).find(|&k| {
                        let v = faulty[k][sensor];
                        v > rail_lo && v < rail_hi
                    }),
                    Kind::Zero => Some(0),
                };
                let mut e = snap.clone();
                let late = (LATE_S * opts.rate_hz).round() as usize;
                let step_end = (STEP_WINDOW_S * opts.rate_hz).round() as usize;
                let mut r = CaseResult {
                    seed,
                    sensor,
                    kind,
                    onset_s: tw[0],
                    moving,
                    latency: None,
                    due,
                    trusted_max: (0.0, 0.0),
                    trusted_late: (0.0, 0.0),
                    unreliable: 0,
                    samples: n,
                    other_flagged: 0,
                    out_of_range: false,
                };
                for k in 0..n {
                    let x = e.step(&opts.deliver(&faulty[k]));
                    if k == 0 && kind == Kind::Zero {
                        r.out_of_range = x.invalid & bit != 0;
                    }
                    let isolated = x.faulty & !known == bit && x.status == Status::Degraded;
                    if isolated && r.latency.is_none() {
                        if let Some(d) = due {
                            if k >= d {
                                r.latency = Some(k - d);
                            }
                        }
                    }
                    if x.status == Status::Unreliable {
                        r.unreliable += 1;
                    }
                    if x.faulty & !bit & !known != 0 {
                        r.other_flagged += 1;
                    }
                    if trusted(&x) {
                        let err = error(&x, &truth[onset + k]);
                        r.trusted_max = max2(r.trusted_max, err);
                        if k >= late && k < step_end {
                            r.trusted_late = max2(r.trusted_late, err);
                        }
                    }
                }
                out.push(r);
                progress.add(1);
            }
        }
    }
    SeedSweep {
        cases: out,
        clean_max,
        without,
        clean: stats,
    }
}
