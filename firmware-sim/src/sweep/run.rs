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
    let starts = onsets(&p.moving, opts.rate_hz, opts.onsets);
    let clean = clean_pass(opts, p, config, &starts);
    let without = without_each(opts, p, config);
    progress.add(1);

    let kinds = opts.kinds();
    // Onsets that fell on the same sample run once: count the ones skipped as done.
    let missing =
        (2 * opts.onsets).saturating_sub(clean.snaps.len()) * opts.sensors.len() * kinds.len();
    progress.add(missing as u64);

    let mut out = Vec::new();
    for (onset, snap) in &clean.snaps {
        let moving = starts.iter().any(|&(o, m)| o == *onset && m);
        for &sensor in &opts.sensors {
            for &kind in &kinds {
                let case = Case {
                    onset: *onset,
                    moving,
                    sensor,
                    kind,
                };
                out.push(run_case(opts, p, snap, case));
                progress.add(1);
            }
        }
    }
    SeedSweep {
        cases: out,
        clean_max: clean.max,
        without,
        clean: clean.stats,
    }
}

/// What the clean pass of a stream gives.
pub(super) struct CleanPass<'s, 'a> {
    /// The estimator as it was at each onset (sample index, state).
    pub(super) snaps: Vec<(usize, Estimator<'s, 'a>)>,
    /// The worst trusted error (mm, deg).
    pub(super) max: (f64, f64),
    /// Flags and episodes.
    pub(super) stats: CleanStats,
}

/// The clean stream once, with a snapshot of the estimator at each onset of `starts`.
pub(super) fn clean_pass<'s, 'a>(
    opts: &SweepOptions,
    p: &Prepared<'s, 'a>,
    config: Config,
    starts: &[(usize, bool)],
) -> CleanPass<'s, 'a> {
    let mut est = Estimator::with_config(p.set, config);
    let mut pass = CleanPass {
        snaps: Vec::new(),
        max: (0.0, 0.0),
        stats: CleanStats::default(),
    };
    for (i, r) in p.clean.iter().enumerate() {
        if starts.iter().any(|&(o, _)| o == i) {
            pass.snaps.push((i, est.clone()));
        }
        let e = est.step(&opts.deliver(r));
        if trusted(&e) {
            pass.max = max2(pass.max, error(&e, &p.truth[i]));
        }
        pass.stats.observe(&e, opts.known());
    }
    pass
}

/// The worst trusted error of the clean stream with each swept sensor left out (NaN).
fn without_each(opts: &SweepOptions, p: &Prepared<'_, '_>, config: Config) -> [(f64, f64); 8] {
    let mut without = [(0.0f64, 0.0f64); 8];
    for &s in &opts.sensors {
        let mut est = Estimator::with_config(p.set, config);
        for (i, r) in p.clean.iter().enumerate() {
            let mut x = opts.deliver(r);
            x[s] = f32::NAN;
            let e = est.step(&x);
            if trusted(&e) {
                without[s] = max2(without[s], error(&e, &p.truth[i]));
            }
        }
    }
    without
}

/// One case: what is injected where.
#[derive(Clone, Copy)]
struct Case {
    /// Sample of the onset.
    onset: usize,
    /// The onset is during a move.
    moving: bool,
    /// The faulty sensor.
    sensor: usize,
    /// What is injected.
    kind: Kind,
}

/// The first sample (from the onset) at which the fault of `kind` on `sensor` can show in
/// `faulty`: a freeze once the true reading has moved away from the frozen value; a step or
/// a drift once the reading is inside its converter's rails (a reading at a rail is screened
/// as saturated and left out of the pose, fault or not); a zero at once.
fn due(
    opts: &SweepOptions,
    p: &Prepared<'_, '_>,
    case: Case,
    faulty: &[[f64; 8]],
) -> Option<usize> {
    let (onset, sensor) = (case.onset, case.sensor);
    let unit = &p.units[sensor];
    let (rail_lo, rail_hi) = unit.rail;
    let frozen = p.clean[onset][sensor];
    let n = faulty.len();
    match case.kind {
        Kind::Freeze => (0..n).find(|&k| {
            (p.clean[onset + k][sensor] - frozen).abs() >= opts.source.freeze_due() * unit.per_mm
        }),
        Kind::Step(_) | Kind::Drift(_) => (0..n).find(|&k| {
            let v = faulty[k][sensor];
            v > rail_lo && v < rail_hi
        }),
        Kind::Zero => Some(0),
    }
}

/// Runs one case from the snapshot at its onset and scores it.
fn run_case(
    opts: &SweepOptions,
    p: &Prepared<'_, '_>,
    snap: &Estimator<'_, '_>,
    case: Case,
) -> CaseResult {
    let (onset, sensor, kind) = (case.onset, case.sensor, case.kind);
    let n = ((kind.window_s() * opts.rate_hz).round() as usize).min(p.clean.len() - onset);
    let tw = &p.t[onset..onset + n];
    let fault = Fault::new(sensor, kind.fault(), tw[0]);
    let (faulty, _) = inject(tw, &p.clean[onset..onset + n], &[fault], &p.units, p.seed);
    let due = due(opts, p, case, &faulty);
    let mut r = CaseResult {
        seed: p.seed,
        sensor,
        kind,
        onset_s: tw[0],
        moving: case.moving,
        latency: None,
        due,
        trusted_max: (0.0, 0.0),
        trusted_late: (0.0, 0.0),
        unreliable: 0,
        samples: n,
        other_flagged: 0,
        out_of_range: false,
    };
    let bit = 1u8 << sensor;
    let known = opts.known();
    let late = (LATE_S * opts.rate_hz).round() as usize;
    let step_end = (STEP_WINDOW_S * opts.rate_hz).round() as usize;
    let mut e = snap.clone();
    for (k, reading) in faulty.iter().enumerate() {
        let x = e.step(&opts.deliver(reading));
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
            let err = error(&x, &p.truth[onset + k]);
            r.trusted_max = max2(r.trusted_max, err);
            if k >= late && k < step_end {
                r.trusted_late = max2(r.trusted_late, err);
            }
        }
    }
    r
}
