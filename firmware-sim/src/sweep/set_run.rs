//! Running the multi-fault sweep: every fault set of [`SetOptions::sets`] at every
//! onset of every seed, continued from the clean pass's snapshot as the single sweep does,
//! and the clean max of each seed's stream with each set left out (its sensors NaN
//! throughout), computed once per set and seed.
//!
//! Seeds are fitted in parallel; then the left-out streams and the cases are jobs shared by a
//! pool of worker threads ([`super::pool`]).

use std::collections::BTreeMap;

use estimator_core::SensorSet;

use super::pool::run_all;
use super::run::{clean_pass, CleanPass, Prepared};
use super::sets::{sets_of, Faults, SetFault, SetSizes};
use super::*;
use host_trainer::reliability::Layout;

/// What the multi-fault sweep runs: the single sweep's options (design, rate, seeds, onsets,
/// calibration size, sensors, extra clean seconds, a sensor left out) and the fault sets.
#[derive(Clone, Debug)]
pub struct SetOptions {
    /// The options shared with the single sweep (its `steps`, `drifts` and `kinds` unused:
    /// the sizes are [`SetOptions::sizes`]).
    pub sweep: SweepOptions,
    /// Which cases.
    pub faults: Faults,
    /// Their sizes.
    pub sizes: SetSizes,
}

impl SetOptions {
    /// The sweep of `faults` on `design` at `rate_hz`: the single sweep's seeds, onsets and
    /// calibration size ([`SweepOptions::full`]) and the default sizes ([`SetSizes`]).
    pub fn new(design: Design, rate_hz: f64, faults: Faults) -> Self {
        SetOptions {
            sweep: SweepOptions::full(design, rate_hz),
            faults,
            sizes: SetSizes::default(),
        }
    }

    /// The design swept (a recorded source has no fault sets: `Default`, no case).
    pub fn design(&self) -> Design {
        match self.sweep.source {
            Source::Design(d) => d,
            Source::Recorded { .. } => Design::Default,
        }
    }

    /// Every fault set, injected at every onset of every seed.
    pub fn sets(&self) -> Vec<SetFault> {
        if matches!(self.sweep.source, Source::Recorded { .. }) {
            return Vec::new();
        }
        sets_of(self.faults, self.design(), &self.sweep.sensors, &self.sizes)
    }

    /// The distinct sensor sets of [`SetOptions::sets`], in order.
    pub fn distinct(&self) -> Vec<SensorSet> {
        let mut out: Vec<SensorSet> = Vec::new();
        for s in self.sets() {
            if !out.contains(&s.sensors) {
                out.push(s.sensors);
            }
        }
        out
    }

    /// Units of work, as the progress counts them: per seed, the fit and clean pass, each set
    /// left out, every case, and the extra clean motion if any.
    pub fn work(&self) -> u64 {
        let o = &self.sweep;
        let cases = 2 * o.onsets * self.sets().len();
        let per_seed = 1 + self.distinct().len() + cases + usize::from(o.clean_seconds > 0.0);
        (o.seeds.len() * per_seed) as u64
    }
}

/// The outcome of one fault set at one onset.
#[derive(Clone, Debug)]
pub struct SetResult {
    /// Seed of the fitted neck.
    pub seed: u64,
    /// What was injected where.
    pub fault: SetFault,
    /// Onset (s).
    pub onset_s: f64,
    /// The neck was moving at the onset.
    pub moving: bool,
    /// Samples from the onset until every fault of the set is due (as in the single sweep:
    /// a bias, drift or gain once its reading is inside the converter's rails, a freeze once
    /// the true reading is [`FREEZE_DUE_MM`] away, a zero or NaN at once); `None`: some fault
    /// of the set never was in the window.
    pub due: Option<usize>,
    /// Samples from due to the first sample with exactly the set flagged and status
    /// `degraded`.
    pub latency: Option<usize>,
    /// The set was isolated exactly within [`LATE_S`] of being due (`latency` ≤ 0.5 s).
    pub isolated: bool,
    /// Samples from due to the first sample with the set isolated exactly, or the status
    /// `unreliable`.
    pub contained: Option<usize>,
    /// Worst trusted error over the window (mm, deg).
    pub trusted_max: (f64, f64),
    /// Worst trusted error from [`LATE_S`] after the onset to the end of the window (mm, deg).
    pub trusted_late: (f64, f64),
    /// Samples `unreliable` in the window.
    pub unreliable: usize,
    /// Samples in the window ([`STEP_WINDOW_S`], or [`SLOW_WINDOW_S`] with a drift or a
    /// freeze in the set).
    pub samples: usize,
    /// Samples flagging a sensor outside the set.
    pub other_flagged: usize,
    /// The set's bias in minimal detectable biases of the seed's parity check along its own
    /// direction (`host_trainer::reliability::Layout::size_in_mdb`), the largest over the
    /// late window; `None` for a set with a freeze, a zero or a NaN (not a bias), or a blob
    /// without the check.
    pub size_in_mdb: Option<f64>,
    /// The worst trusted error from [`LATE_S`] on the samples where the bias was more than
    /// [`LAYOUT_LIMIT_RATIO`] minimal detectable biases (every late sample where
    /// `size_in_mdb` is `None`): beyond the bound, the detector's to fix; the rest of
    /// [`SetResult::trusted_late`] is a limit of the layout.
    pub trusted_late_above_mdb: (f64, f64),
}

/// A multi-fault sweep's results with the clean references of each seed.
#[derive(Clone, Debug)]
pub struct SetSweep {
    /// What ran.
    pub options: SetOptions,
    /// Worst trusted error of each seed's clean stream (mm, deg).
    pub clean_max: Vec<(u64, (f64, f64))>,
    /// Worst trusted error of each seed's clean stream with a set's sensors reading NaN
    /// throughout, per seed and set (0 where nothing was trusted).
    pub left_out: BTreeMap<(u64, u8), (f64, f64)>,
    /// The clean streams' flags.
    pub clean: CleanStats,
    /// Every case.
    pub cases: Vec<SetResult>,
}

impl SetSweep {
    /// Clean max of a seed.
    pub fn clean_of(&self, seed: u64) -> (f64, f64) {
        self.clean_max
            .iter()
            .find(|(s, _)| *s == seed)
            .map_or((0.0, 0.0), |(_, c)| *c)
    }

    /// Clean max of a seed with `set` left out.
    pub fn left_out_of(&self, seed: u64, set: SensorSet) -> (f64, f64) {
        self.left_out
            .get(&(seed, set.bits()))
            .copied()
            .unwrap_or((0.0, 0.0))
    }
}

/// One seed, fitted: its neck, blob and streams.
struct Seeded {
    fitted: FittedNeck,
    /// The extra clean motion (empty without `clean_seconds`).
    long: Vec<[f64; 8]>,
}

/// Fits one seed and draws its extra clean motion.
fn seeded(o: &SweepOptions, design: Design, seed: u64) -> Seeded {
    let mut fitted = fitted_neck_at(design.params(), seed, o.train_rows, o.rate_hz, TRAJECTORY_S);
    let mut long = Vec::new();
    if o.clean_seconds > 0.0 {
        fitted.neck.reset_warm_start();
        long = trajectory(
            &mut fitted.neck,
            o.clean_seconds,
            o.rate_hz,
            seed.wrapping_add(2000),
        )
        .iter()
        .map(|s| s.readings)
        .collect();
    }
    Seeded { fitted, long }
}

/// A seed's stream for the cases, from its fit.
fn prepared<'s, 'a>(seed: u64, b: &FittedNeck, set: &'s ModelSet<'a>) -> Prepared<'s, 'a> {
    let truth: Vec<Pose> = b.trajectory.iter().map(|s| s.true_pose).collect();
    Prepared {
        seed,
        set,
        units: b.neck.units(),
        t: b.trajectory.iter().map(|s| s.t).collect(),
        clean: b.trajectory.iter().map(|s| s.readings).collect(),
        moving: (0..truth.len()).map(|i| is_moving(&truth, i)).collect(),
        truth,
    }
}

/// A job of the pool.
enum Job {
    /// Seed (index), a set left out.
    LeftOut(usize, SensorSet),
    /// Seed (index), snapshot (index), fault set (index).
    Case(usize, usize, usize),
    /// The extra clean motion of a seed (index).
    Long(usize),
}

/// What a job gives.
enum Done {
    LeftOut((f64, f64)),
    Case(Box<SetResult>),
    Long(CleanStats),
}

/// Runs the multi-fault sweep on a design's simulated necks, telling `progress` (if any) the
/// units of work done ([`SetOptions::work`]).
pub fn run_sets(opts: &SetOptions, config: Config, progress: Option<OnProgress<'_>>) -> SetSweep {
    let counter = WorkCounter::new(opts.work(), progress);
    let (o, design) = (&opts.sweep, opts.design());
    let seeds = if matches!(o.source, Source::Design(_)) {
        o.seeds.clone()
    } else {
        Vec::new()
    };
    let seeded: Vec<Seeded> = run_all(&seeds, |&seed| seeded(o, design, seed));
    let sets: Vec<ModelSet<'_>> = seeded
        .iter()
        .map(|s| {
            s.fitted
                .blob
                .models(std::path::Path::new("models.bin"))
                .expect("a blob the trainer wrote is valid")
        })
        .collect();
    let layouts: Vec<Option<Layout>> = sets.iter().map(|s| Layout::of(s).ok()).collect();
    let streams: Vec<Prepared<'_, '_>> = seeds
        .iter()
        .zip(&seeded)
        .zip(&sets)
        .map(|((&seed, s), set)| prepared(seed, &s.fitted, set))
        .collect();
    let starts: Vec<Vec<(usize, bool)>> = streams
        .iter()
        .map(|p| onsets(&p.moving, o.rate_hz, o.onsets))
        .collect();
    let passes: Vec<CleanPass<'_, '_>> = run_all(&(0..streams.len()).collect::<Vec<_>>(), |&i| {
        let pass = clean_pass(o, &streams[i], config, &starts[i]);
        counter.add(1);
        pass
    });
    let faults = opts.sets();
    let jobs = jobs(opts, &passes, &seeded, faults.len(), &counter);
    let done = run_all(&jobs, |job| {
        let d = match *job {
            Job::LeftOut(i, set) => Done::LeftOut(left_out_max(o, &streams[i], config, set)),
            Job::Case(i, snap, f) => {
                let (onset, est) = &passes[i].snaps[snap];
                let moving = starts[i].iter().any(|&(s, m)| s == *onset && m);
                let at = At {
                    onset: *onset,
                    moving,
                };
                let layout = layouts[i].as_ref();
                Done::Case(Box::new(run_set(
                    o,
                    &streams[i],
                    est,
                    at,
                    &faults[f],
                    layout,
                )))
            }
            Job::Long(i) => Done::Long(long_clean(o, &streams[i], config, &seeded[i].long)),
        };
        counter.add(1);
        d
    });
    gather(opts, &seeds, &jobs, done, &passes)
}

/// The pool's jobs: per seed, each set left out, every case at every snapshot, the extra
/// clean motion. Onsets that fell on the same sample run once: their cases count as done.
fn jobs(
    opts: &SetOptions,
    passes: &[CleanPass<'_, '_>],
    seeded: &[Seeded],
    n_faults: usize,
    counter: &WorkCounter<'_>,
) -> Vec<Job> {
    let mut jobs = Vec::new();
    let distinct = opts.distinct();
    for (i, pass) in passes.iter().enumerate() {
        jobs.extend(distinct.iter().map(|&set| Job::LeftOut(i, set)));
        for snap in 0..pass.snaps.len() {
            jobs.extend((0..n_faults).map(|f| Job::Case(i, snap, f)));
        }
        if !seeded[i].long.is_empty() {
            jobs.push(Job::Long(i));
        }
        let missing = (2 * opts.sweep.onsets).saturating_sub(pass.snaps.len()) * n_faults;
        counter.add(missing as u64);
    }
    jobs
}

/// The sweep from the jobs' results.
fn gather(
    opts: &SetOptions,
    seeds: &[u64],
    jobs: &[Job],
    done: Vec<Done>,
    passes: &[CleanPass<'_, '_>],
) -> SetSweep {
    let mut sweep = SetSweep {
        options: opts.clone(),
        clean_max: seeds.iter().zip(passes).map(|(&s, p)| (s, p.max)).collect(),
        left_out: BTreeMap::new(),
        clean: CleanStats::default(),
        cases: Vec::new(),
    };
    for p in passes {
        sweep.clean.add(&p.stats);
    }
    for (job, d) in jobs.iter().zip(done) {
        match (job, d) {
            (Job::LeftOut(i, set), Done::LeftOut(m)) => {
                sweep.left_out.insert((seeds[*i], set.bits()), m);
            }
            (_, Done::Case(c)) => sweep.cases.push(*c),
            (_, Done::Long(stats)) => sweep.clean.add(&stats),
            _ => {}
        }
    }
    sweep
}

/// The worst trusted error of a stream with `set`'s sensors reading NaN throughout.
fn left_out_max(
    o: &SweepOptions,
    p: &Prepared<'_, '_>,
    config: Config,
    set: SensorSet,
) -> (f64, f64) {
    let mut est = Estimator::with_config(p.set, config);
    let mut max = (0.0, 0.0);
    for (i, r) in p.clean.iter().enumerate() {
        let mut x = o.deliver(r);
        for s in set {
            x[usize::from(s)] = f32::NAN;
        }
        let e = est.step(&x);
        if trusted(&e) {
            max = max2(max, error(&e, &p.truth[i]));
        }
    }
    max
}

/// The flags of a seed's extra clean motion.
fn long_clean(
    o: &SweepOptions,
    p: &Prepared<'_, '_>,
    config: Config,
    long: &[[f64; 8]],
) -> CleanStats {
    let mut est = Estimator::with_config(p.set, config);
    let mut stats = CleanStats::default();
    for r in long {
        stats.observe(&est.step(&o.deliver(r)), o.known());
    }
    stats
}

/// Where a case starts.
#[derive(Clone, Copy)]
struct At {
    /// Sample of the onset.
    onset: usize,
    /// The neck moves there.
    moving: bool,
}

/// The first sample from the onset at which sensor `s`'s fault `mode` can show (the single
/// sweep's rule, [`CaseResult::due`]).
fn due_one(
    o: &SweepOptions,
    p: &Prepared<'_, '_>,
    onset: usize,
    (s, mode): (usize, FaultMode),
    faulty: &[[f64; 8]],
) -> Option<usize> {
    let unit = &p.units[s];
    let (lo, hi) = unit.rail;
    let frozen = p.clean[onset][s];
    match mode {
        FaultMode::Freeze => (0..faulty.len()).find(|&k| {
            (p.clean[onset + k][s] - frozen).abs() >= o.source.freeze_due() * unit.per_mm
        }),
        FaultMode::Zero | FaultMode::Nan => Some(0),
        _ => (0..faulty.len()).find(|&k| faulty[k][s] > lo && faulty[k][s] < hi),
    }
}

/// Runs one fault set from the snapshot at its onset and scores it; `layout` is the seed's
/// parity check, for the set's size in minimal detectable biases.
fn run_set(
    o: &SweepOptions,
    p: &Prepared<'_, '_>,
    snap: &Estimator<'_, '_>,
    at: At,
    fault: &SetFault,
    layout: Option<&Layout>,
) -> SetResult {
    let onset = at.onset;
    let window = if fault.slow() {
        SLOW_WINDOW_S
    } else {
        STEP_WINDOW_S
    };
    let n = ((window * o.rate_hz).round() as usize).min(p.clean.len() - onset);
    let tw = &p.t[onset..onset + n];
    let faults: Vec<Fault> = fault
        .modes
        .iter()
        .map(|&(s, m)| Fault::new(s, m, tw[0]))
        .collect();
    let (faulty, _) = inject(tw, &p.clean[onset..onset + n], &faults, &p.units, p.seed);
    let due = fault.modes.iter().try_fold(0usize, |d, &m| {
        due_one(o, p, onset, m, &faulty).map(|k| d.max(k))
    });
    let mut r = SetResult {
        seed: p.seed,
        fault: fault.clone(),
        onset_s: tw[0],
        moving: at.moving,
        due,
        latency: None,
        isolated: false,
        contained: None,
        trusted_max: (0.0, 0.0),
        trusted_late: (0.0, 0.0),
        unreliable: 0,
        samples: n,
        other_flagged: 0,
        size_in_mdb: None,
        trusted_late_above_mdb: (0.0, 0.0),
    };
    let (set, known) = (fault.sensors.bits(), o.known());
    let late = (LATE_S * o.rate_hz).round() as usize;
    let biases = fault.modes.iter().all(|(_, m)| {
        matches!(
            m,
            FaultMode::Bias(_) | FaultMode::Drift(_) | FaultMode::Gain(_)
        )
    });
    let layout = layout.filter(|_| biases);
    let mut e = snap.clone();
    for (k, reading) in faulty.iter().enumerate() {
        let x = e.step(&o.deliver(reading));
        let isolated = x.faulty & !known == set && x.status == Status::Degraded;
        let unreliable = x.status == Status::Unreliable;
        if let Some(d) = due.filter(|&d| k >= d) {
            if isolated && r.latency.is_none() {
                r.latency = Some(k - d);
            }
            if (isolated || unreliable) && r.contained.is_none() {
                r.contained = Some(k - d);
            }
        }
        r.unreliable += usize::from(unreliable);
        r.other_flagged += usize::from(x.faulty & !set & !known != 0);
        // The bias as delivered (rounded and clipped like the readings), in MDBs.
        let size = layout.filter(|_| k >= late).map(|l| {
            let b: [f64; 8] = std::array::from_fn(|j| reading[j] - p.clean[onset + k][j]);
            l.size_in_mdb(&b)
        });
        if let Some(m) = size {
            r.size_in_mdb = Some(r.size_in_mdb.map_or(m, |s| s.max(m)));
        }
        if trusted(&x) {
            let err = error(&x, &p.truth[onset + k]);
            r.trusted_max = max2(r.trusted_max, err);
            if k >= late {
                r.trusted_late = max2(r.trusted_late, err);
                if size.is_none_or(|m| m > LAYOUT_LIMIT_RATIO) {
                    r.trusted_late_above_mdb = max2(r.trusted_late_above_mdb, err);
                }
            }
        }
    }
    r.isolated = r.latency.is_some_and(|l| l as f64 <= LATE_S * o.rate_hz);
    r
}
