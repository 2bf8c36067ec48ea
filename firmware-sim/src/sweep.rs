//! The fault-size sweep: how detection is judged (issue 9).
//!
//! On a clean trajectory, every sensor gets, one case at a time, a step bias of each size and
//! sign, a drift of each sign, a freeze and a zero, with onsets during holds and during moves.
//! Each case is scored by what a controller would trust: the pose error on the samples
//! reported `nominal` or `degraded`, next to the worst trusted error of the clean stream.
//!
//! The estimator runs the clean stream once; at each onset its state is cloned (as a
//! firmware snapshot would be) and each case continues from there with the fault injected,
//! so that every case sees exactly the history a real stream would have given it.

use estimator_core::{Config, Estimate, Estimator, Status};
use host_trainer::metrics::pose_error;

use crate::design::Design;
use crate::faults::{inject, Fault, FaultKind};
use crate::matrix::{bench_at, Bench};
use crate::neck::Pose;
use crate::progress::{OnProgress, Progress};
use crate::trajectory::trajectory;

/// Seconds scored after an onset for steps (the "following second").
pub const STEP_WINDOW_S: f64 = 1.0;
/// Start of the late window (s after onset): a fault not isolated by then must not matter.
pub const LATE_S: f64 = 0.5;
/// Seconds scored after the onset of a drift or a freeze.
pub const SLOW_WINDOW_S: f64 = 3.0;
/// A frozen sensor is due once its true reading is this far (mm) from the frozen value.
pub const FREEZE_DUE_MM: f64 = 2.0;
/// Length of each seed's trajectory (s).
pub const TRAJECTORY_S: f64 = 12.0;

/// What is injected in one case.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Kind {
    /// A step bias of this many mm of length (signed).
    Step(f64),
    /// A drift of this many mm/s (signed).
    Drift(f64),
    /// The reading freezes at its value at the onset.
    Freeze,
    /// The reading drops to 0.
    Zero,
}

impl Kind {
    /// Row label; steps and drifts by magnitude (both signs in one row).
    pub fn label(&self) -> String {
        match self {
            Kind::Step(s) => format!("step {} mm", s.abs()),
            Kind::Drift(r) => format!("drift {} mm/s", r.abs()),
            Kind::Freeze => "freeze".into(),
            Kind::Zero => "zero".into(),
        }
    }

    fn fault(&self) -> FaultKind {
        match *self {
            Kind::Step(s) => FaultKind::Bias(s),
            Kind::Drift(r) => FaultKind::Drift(r),
            Kind::Freeze => FaultKind::Freeze,
            Kind::Zero => FaultKind::Zero,
        }
    }

    fn window_s(&self) -> f64 {
        match self {
            Kind::Step(_) | Kind::Zero => STEP_WINDOW_S,
            Kind::Drift(_) | Kind::Freeze => SLOW_WINDOW_S,
        }
    }
}

/// What the sweep runs.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Neck design.
    pub design: Design,
    /// Sample rate of the streams (Hz).
    pub rate_hz: f64,
    /// Seeds: each a neck (manufacturing offsets), a calibration set and a trajectory.
    pub seeds: Vec<u64>,
    /// Step sizes (mm of length), each injected with both signs.
    pub steps_mm: Vec<f64>,
    /// Drift rates (mm/s), both signs.
    pub drifts_mm_s: Vec<f64>,
    /// Onsets per seed during holds, and as many during moves.
    pub onsets: usize,
    /// Calibration poses (of 200) the blob is fitted on.
    pub train_rows: usize,
    /// Sensors swept (0-based).
    pub sensors: Vec<usize>,
    /// Seconds of extra clean motion per seed, only counted for flags.
    pub clean_seconds: f64,
}

impl SweepOptions {
    /// The full sweep of a design at a rate: 3 seeds, steps 0.25 … 8 mm, drifts of 1 mm/s.
    pub fn full(design: Design, rate_hz: f64) -> Self {
        SweepOptions {
            design,
            rate_hz,
            seeds: vec![1, 2, 3],
            steps_mm: vec![0.25, 0.5, 1.0, 2.0, 4.0, 8.0],
            drifts_mm_s: vec![1.0],
            onsets: 2,
            train_rows: 20,
            sensors: (0..8).collect(),
            clean_seconds: 0.0,
        }
    }

    /// The fault kinds of every sensor and onset: steps and drifts of both signs, freeze, zero.
    pub fn kinds(&self) -> Vec<Kind> {
        let mut kinds = Vec::new();
        for &s in &self.steps_mm {
            kinds.extend([Kind::Step(s), Kind::Step(-s)]);
        }
        for &d in &self.drifts_mm_s {
            kinds.extend([Kind::Drift(d), Kind::Drift(-d)]);
        }
        kinds.extend([Kind::Freeze, Kind::Zero]);
        kinds
    }

    /// Units of work of the sweep, as its progress counts them: per seed, the clean pass,
    /// every case, and the extra clean motion if any.
    pub fn work(&self) -> u64 {
        let cases = 2 * self.onsets * self.sensors.len() * self.kinds().len();
        let per_seed = 1 + cases + usize::from(self.clean_seconds > 0.0);
        (self.seeds.len() * per_seed) as u64
    }
}

/// The outcome of one case.
#[derive(Clone, Debug)]
pub struct CaseResult {
    /// Seed of the bench.
    pub seed: u64,
    /// Faulty sensor (0-based).
    pub sensor: usize,
    /// What was injected.
    pub kind: Kind,
    /// Onset (s) and whether the neck was moving then.
    pub onset_s: f64,
    /// The neck was moving at the onset.
    pub moving: bool,
    /// Samples from the onset (or, for a freeze, from when it is due) to the first sample
    /// with exactly the faulty sensor flagged and status `degraded`.
    pub latency: Option<usize>,
    /// For a freeze: samples from the onset until it is due (`None`: never in the window).
    pub due: Option<usize>,
    /// Worst trusted error over the window (mm, deg).
    pub trusted_max: (f64, f64),
    /// Worst trusted error from [`LATE_S`] to [`STEP_WINDOW_S`] after the onset (mm, deg).
    pub trusted_late: (f64, f64),
    /// Samples `unreliable` in the window, and the window's length.
    pub unreliable: usize,
    /// Samples in the window.
    pub samples: usize,
    /// Samples with another sensor flagged.
    pub other_flagged: usize,
    /// The zero reading was screened out of range by the estimator at the onset.
    pub out_of_range: bool,
}

/// A sweep's results with the clean reference of each seed.
#[derive(Clone, Debug)]
pub struct Sweep {
    /// What ran.
    pub options: SweepOptions,
    /// Worst trusted error of each seed's clean stream (mm, deg).
    pub clean_max: Vec<(u64, (f64, f64))>,
    /// The clean streams (the sweep's trajectories and the long clean streams).
    pub clean: CleanStats,
    /// Every case.
    pub cases: Vec<CaseResult>,
}

fn is_moving(traj: &[Pose], i: usize) -> bool {
    let a = &traj[i.saturating_sub(1)];
    let b = &traj[(i + 1).min(traj.len() - 1)];
    a.iter().zip(b).any(|(x, y)| (x - y).abs() > 1e-9)
}

/// Onsets (sample indices): `n` during holds and `n` during moves, spread over the stream,
/// each leaving room for the longest window.
fn onsets(traj: &[Pose], rate_hz: f64, n: usize) -> Vec<(usize, bool)> {
    let first = (2.0 * rate_hz) as usize;
    let last = traj
        .len()
        .saturating_sub((SLOW_WINDOW_S * rate_hz).ceil() as usize + 1);
    let mut out = Vec::new();
    for moving in [false, true] {
        let cands: Vec<usize> = (first..last)
            .filter(|&i| is_moving(traj, i) == moving)
            .collect();
        for k in 0..n {
            if cands.is_empty() {
                break;
            }
            let i = cands[(cands.len() * (2 * k + 1)) / (2 * n)];
            out.push((i, moving));
        }
    }
    out
}

fn trusted(e: &Estimate) -> bool {
    e.status != Status::Unreliable
}

fn error(e: &Estimate, truth: &Pose) -> (f64, f64) {
    pose_error(&e.pose.map(f64::from), truth)
}

fn max2(a: (f64, f64), b: (f64, f64)) -> (f64, f64) {
    (a.0.max(b.0), a.1.max(b.1))
}

/// What one seed gave.
struct SeedResult {
    cases: Vec<CaseResult>,
    clean_max: (f64, f64),
    clean: CleanStats,
}

/// What the clean streams showed: flagged samples (a sensor faulty, or unreliable), and the
/// episodes of flags by what started them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct CleanStats {
    /// Samples seen.
    pub samples: usize,
    /// Samples flagged.
    pub flagged: usize,
    /// Largest influence-test score.
    pub influence_max: f32,
    /// Episodes started by: the influence level, its step test, a screen (invalid or stale),
    /// the variance search, a detection without isolation (unreliable).
    pub episodes: [usize; 5],
    was_flagged: bool,
}

impl CleanStats {
    /// Names of [`CleanStats::episodes`].
    pub const CAUSES: [&'static str; 5] = [
        "influence level",
        "step",
        "screen",
        "variances",
        "unreliable",
    ];

    fn observe(&mut self, e: &Estimate) {
        let flagged = e.faulty != 0 || e.status == Status::Unreliable;
        self.samples += 1;
        self.flagged += usize::from(flagged);
        self.influence_max = self.influence_max.max(e.influence_score);
        if flagged && !self.was_flagged {
            let cause = if e.status == Status::Unreliable {
                4
            } else if e.invalid | e.stale != 0 {
                2
            } else if e.influence_score >= 1.0 {
                0
            } else if e.step_score >= 1.0 {
                1
            } else {
                3
            };
            self.episodes[cause] += 1;
        }
        self.was_flagged = flagged;
    }

    fn add(&mut self, o: &CleanStats) {
        self.samples += o.samples;
        self.flagged += o.flagged;
        self.influence_max = self.influence_max.max(o.influence_max);
        for (a, b) in self.episodes.iter_mut().zip(&o.episodes) {
            *a += b;
        }
    }
}

/// Runs one seed: its clean streams and every case.
fn run_seed(opts: &SweepOptions, seed: u64, config: Config, progress: &Progress<'_>) -> SeedResult {
    let mut b: Bench = bench_at(
        opts.design.params(),
        seed,
        opts.train_rows,
        opts.rate_hz,
        TRAJECTORY_S,
    );
    let set = b
        .blob
        .models(std::path::Path::new("models.bin"))
        .expect("a blob the trainer wrote is valid");
    let units = b.neck.units();
    let t: Vec<f64> = b.trajectory.iter().map(|s| s.t).collect();
    let clean: Vec<[f64; 8]> = b.trajectory.iter().map(|s| s.readings).collect();
    let truth: Vec<Pose> = b.trajectory.iter().map(|s| s.true_pose).collect();
    let starts = onsets(&truth, opts.rate_hz, opts.onsets);

    // Clean pass, with snapshots at the onsets.
    let mut est = Estimator::with_config(&set, config);
    let mut snaps = Vec::new();
    let mut clean_max = (0.0f64, 0.0f64);
    let mut stats = CleanStats::default();
    for (i, r) in clean.iter().enumerate() {
        if starts.iter().any(|&(o, _)| o == i) {
            snaps.push((i, est.clone()));
        }
        let e = est.step(&r.map(|v| v as f32));
        if trusted(&e) {
            clean_max = max2(clean_max, error(&e, &truth[i]));
        }
        stats.observe(&e);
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
            for &kind in &kinds {
                let n =
                    ((kind.window_s() * opts.rate_hz).round() as usize).min(clean.len() - onset);
                let tw = &t[*onset..onset + n];
                let fault = Fault::new(sensor, kind.fault(), tw[0]);
                let (faulty, _) = inject(tw, &clean[*onset..onset + n], &[fault], &units, seed);
                let frozen = clean[*onset][sensor];
                let due = match kind {
                    Kind::Freeze => (0..n).find(|&k| {
                        (b.trajectory[onset + k].readings[sensor] - frozen).abs()
                            >= FREEZE_DUE_MM * units[sensor].per_mm
                    }),
                    _ => Some(0),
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
                    let x = e.step(&faulty[k].map(|v| v as f32));
                    if k == 0 && kind == Kind::Zero {
                        r.out_of_range = x.invalid & bit != 0;
                    }
                    let isolated = x.faulty == bit && x.status == Status::Degraded;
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
                    if x.faulty & !bit != 0 {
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
            stats.observe(&est.step(&s.readings.map(|v| v as f32)));
        }
        progress.add(1);
    }
    SeedResult {
        cases: out,
        clean_max,
        clean: stats,
    }
}

/// Runs the sweep (seeds in parallel).
pub fn run(opts: &SweepOptions, config: Config) -> Sweep {
    run_with_progress(opts, config, None)
}

/// [`run`], telling `progress` (if any) the units of work done ([`SweepOptions::work`]).
pub fn run_with_progress(
    opts: &SweepOptions,
    config: Config,
    progress: Option<OnProgress<'_>>,
) -> Sweep {
    let progress = Progress::new(opts.work(), progress);
    let progress = &progress;
    let results: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = opts
            .seeds
            .iter()
            .map(|&seed| scope.spawn(move || (seed, run_seed(opts, seed, config, progress))))
            .collect();
        handles
            .into_iter()
            .map(|h| h.join().expect("sweep worker"))
            .collect()
    });
    let mut sweep = Sweep {
        options: opts.clone(),
        clean_max: Vec::new(),
        clean: CleanStats::default(),
        cases: Vec::new(),
    };
    for (seed, r) in results {
        sweep.clean_max.push((seed, r.clean_max));
        sweep.clean.add(&r.clean);
        sweep.cases.extend(r.cases);
    }
    sweep
}

/// One row of the summary: all cases of a kind and magnitude.
#[derive(Clone, Debug, Default)]
pub struct Row {
    /// Label.
    pub label: String,
    /// Cases.
    pub cases: usize,
    /// Isolated within 10 samples.
    pub within_10: usize,
    /// Isolated within 0.5 s.
    pub within_half_s: usize,
    /// Isolated within 1.5 s.
    pub within_1_5_s: usize,
    /// Isolated in the window.
    pub isolated: usize,
    /// Cases that became due (freezes), for the latency shares.
    pub due: usize,
    /// Median and max latency (s) of the isolated cases.
    pub latency_s: (f64, f64),
    /// Worst trusted error in the window, over the cases, relative to its seed's clean max.
    pub trusted_max: (f64, f64),
    /// Worst trusted error from 0.5 s to 1 s.
    pub trusted_late: (f64, f64),
    /// Worst late error as a multiple of the clean max (position, orientation).
    pub late_ratio: (f64, f64),
    /// Share of window samples `unreliable`, worst case.
    pub unreliable_worst: f64,
    /// Cases with another sensor flagged.
    pub other_flagged: usize,
    /// Zero cases out of range, and of those isolated at latency 0.
    pub zero_out_of_range: (usize, usize),
}

impl Sweep {
    /// Clean max of a seed.
    fn clean_of(&self, seed: u64) -> (f64, f64) {
        self.clean_max
            .iter()
            .find(|(s, _)| *s == seed)
            .map_or((0.0, 0.0), |(_, c)| *c)
    }

    /// Worst clean max over the seeds.
    pub fn clean_worst(&self) -> (f64, f64) {
        self.clean_max
            .iter()
            .fold((0.0, 0.0), |a, (_, c)| max2(a, *c))
    }

    /// Summary rows, in the order of the options.
    pub fn rows(&self) -> Vec<Row> {
        let mut labels: Vec<String> = Vec::new();
        for c in &self.cases {
            let l = c.kind.label();
            if !labels.contains(&l) {
                labels.push(l);
            }
        }
        let rate = self.options.rate_hz;
        labels
            .into_iter()
            .map(|label| {
                let cs: Vec<&CaseResult> = self
                    .cases
                    .iter()
                    .filter(|c| c.kind.label() == label)
                    .collect();
                let mut r = Row {
                    label,
                    cases: cs.len(),
                    ..Row::default()
                };
                let mut lat: Vec<f64> = Vec::new();
                for c in &cs {
                    r.due += usize::from(c.due.is_some());
                    if let Some(l) = c.latency {
                        r.isolated += 1;
                        r.within_10 += usize::from(l <= 10);
                        r.within_half_s += usize::from(l as f64 <= 0.5 * rate);
                        r.within_1_5_s += usize::from(l as f64 <= 1.5 * rate);
                        lat.push(l as f64 / rate);
                    }
                    r.trusted_max = max2(r.trusted_max, c.trusted_max);
                    r.trusted_late = max2(r.trusted_late, c.trusted_late);
                    let cm = self.clean_of(c.seed);
                    r.late_ratio = max2(
                        r.late_ratio,
                        (
                            c.trusted_late.0 / cm.0.max(1e-9),
                            c.trusted_late.1 / cm.1.max(1e-9),
                        ),
                    );
                    r.unreliable_worst = r
                        .unreliable_worst
                        .max(c.unreliable as f64 / c.samples.max(1) as f64);
                    r.other_flagged += usize::from(c.other_flagged > 0);
                    if c.out_of_range {
                        r.zero_out_of_range.0 += 1;
                        r.zero_out_of_range.1 += usize::from(c.latency == Some(0));
                    }
                }
                lat.sort_by(|a, b| a.total_cmp(b));
                if !lat.is_empty() {
                    r.latency_s = (lat[lat.len() / 2], lat[lat.len() - 1]);
                }
                r
            })
            .collect()
    }

    /// The goals, each with its verdict: `(goal, measured, met)`.
    pub fn goals(&self) -> Vec<(String, String, bool)> {
        let rate = self.options.rate_hz;
        let steps = |min: f64| -> Vec<&CaseResult> {
            self.cases
                .iter()
                .filter(|c| matches!(c.kind, Kind::Step(s) if s.abs() >= min))
                .collect()
        };
        let share = |cs: &[&CaseResult], within: f64| -> (usize, usize) {
            let n = cs.len();
            let k = cs
                .iter()
                .filter(|c| c.latency.is_some_and(|l| l as f64 <= within))
                .count();
            (k, n)
        };
        let pct = |(k, n): (usize, usize)| 100.0 * k as f64 / n.max(1) as f64;
        let mut g = Vec::new();
        let s2 = share(&steps(2.0), 10.0);
        g.push((
            "steps ≥ 2 mm isolated within 10 samples in ≥ 95 %".to_string(),
            format!("{} / {} ({:.1} %)", s2.0, s2.1, pct(s2)),
            pct(s2) >= 95.0,
        ));
        let s1 = share(&steps(1.0), 0.5 * rate);
        g.push((
            "steps ≥ 1 mm isolated within 0.5 s in ≥ 90 %".to_string(),
            format!("{} / {} ({:.1} %)", s1.0, s1.1, pct(s1)),
            pct(s1) >= 90.0,
        ));
        let late = self
            .rows()
            .iter()
            .filter(|r| r.label.starts_with("step"))
            .fold((0.0f64, 0.0f64), |a, r| max2(a, r.late_ratio));
        g.push((
            "0.5–1 s after any step: trusted error ≤ 2 × clean max".to_string(),
            format!(
                "worst {:.2} × (position), {:.2} × (orientation)",
                late.0, late.1
            ),
            late.0 <= 2.0 && late.1 <= 2.0,
        ));
        let single: Vec<&CaseResult> = self.cases.iter().collect();
        let unrel = single
            .iter()
            .map(|c| c.unreliable as f64 / c.samples.max(1) as f64)
            .fold(0.0, f64::max);
        let others = single.iter().filter(|c| c.other_flagged > 0).count();
        g.push((
            "single faults: ≤ 5 % of samples unreliable, no other sensor flagged".to_string(),
            format!(
                "worst case {:.1} % unreliable; {others} of {} cases flag another sensor",
                100.0 * unrel,
                single.len()
            ),
            unrel <= 0.05 && others == 0,
        ));
        let drifts: Vec<&CaseResult> = self
            .cases
            .iter()
            .filter(|c| matches!(c.kind, Kind::Drift(r) if (r.abs() - 1.0).abs() < 1e-9))
            .collect();
        if !drifts.is_empty() {
            let d = share(&drifts, 1.5 * rate);
            g.push((
                "drift 1 mm/s isolated within 1.5 s in ≥ 90 %".to_string(),
                format!("{} / {} ({:.1} %)", d.0, d.1, pct(d)),
                pct(d) >= 90.0,
            ));
        }
        let freezes: Vec<&CaseResult> = self
            .cases
            .iter()
            .filter(|c| c.kind == Kind::Freeze && c.due.is_some())
            .collect();
        let f = share(&freezes, 0.5 * rate);
        g.push((
            "freeze isolated within 0.5 s of being 2 mm off".to_string(),
            format!("{} / {} due cases", f.0, f.1),
            f.0 == f.1,
        ));
        let zeros: Vec<&CaseResult> = self
            .cases
            .iter()
            .filter(|c| c.kind == Kind::Zero && c.out_of_range)
            .collect();
        let z = share(&zeros, 0.0);
        g.push((
            "zero out of range isolated at latency 0".to_string(),
            format!("{} / {}", z.0, z.1),
            z.0 == z.1,
        ));
        let (f, n) = (self.clean.flagged, self.clean.samples);
        g.push((
            "clean streams: no sample flagged".to_string(),
            format!("{f} of {n} samples"),
            f == 0,
        ));
        g
    }

    /// Markdown: the summary table, then the goals.
    pub fn markdown(&self) -> String {
        use std::fmt::Write;
        let o = &self.options;
        let mut s = String::new();
        let cm = self.clean_worst();
        let _ = writeln!(
            s,
            "Design `{}` at {} Hz, seeds {:?}, blobs fitted on {} poses; clean max (worst seed) {:.3} mm / {:.3}°; largest influence score on clean streams {:.2} (detection at 1).\n",
            o.design, o.rate_hz, o.seeds, o.train_rows, cm.0, cm.1, self.clean.influence_max
        );
        s.push_str("| case | cases | isolated ≤ 10 samples | ≤ 0.5 s | ≤ 1.5 s | latency median / max (s) | trusted max 0–1 s (mm / deg) | 0.5–1 s (mm / deg) | 0.5–1 s ÷ clean max | unreliable (worst case) | cases flagging another sensor |\n");
        s.push_str("|---|---|---|---|---|---|---|---|---|---|---|\n");
        for r in self.rows() {
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {:.3} / {:.3} | {:.2} / {:.2} | {:.2} / {:.2} | {:.2} / {:.2} | {:.1} % | {} |",
                r.label,
                r.cases,
                r.within_10,
                r.within_half_s,
                r.within_1_5_s,
                r.latency_s.0,
                r.latency_s.1,
                r.trusted_max.0,
                r.trusted_max.1,
                r.trusted_late.0,
                r.trusted_late.1,
                r.late_ratio.0,
                r.late_ratio.1,
                100.0 * r.unreliable_worst,
                r.other_flagged,
            );
        }
        s.push_str("\n| goal | measured | met |\n|---|---|---|\n");
        for (goal, measured, met) in self.goals() {
            let _ = writeln!(
                s,
                "| {goal} | {measured} | {} |",
                if met { "yes" } else { "**no**" }
            );
        }
        let causes: Vec<String> = CleanStats::CAUSES
            .iter()
            .zip(&self.clean.episodes)
            .map(|(c, n)| format!("{c} {n}"))
            .collect();
        let _ = writeln!(
            s,
            "\nClean streams: {} samples, {} flagged; episodes of flags by what started them: {}.",
            self.clean.samples,
            self.clean.flagged,
            causes.join(", ")
        );
        s
    }

    /// Every case as CSV ([`SWEEP_COLUMNS`]; neck-io's CSV writer).
    pub fn csv(&self) -> String {
        neck_io::write::to_string(|w| {
            w.header(SWEEP_COLUMNS)?;
            let mut r = neck_io::Record::new();
            for c in &self.cases {
                let size = match c.kind {
                    Kind::Step(v) | Kind::Drift(v) => v,
                    _ => 0.0,
                };
                let opt = |v: Option<usize>| v.map_or(String::new(), |v| v.to_string());
                let name = match c.kind {
                    Kind::Step(_) => "step",
                    Kind::Drift(_) => "drift",
                    Kind::Freeze => "freeze",
                    Kind::Zero => "zero",
                };
                r.clear()
                    .cell(c.seed)
                    .cell(format_args!("l{}", c.sensor + 1))
                    .cell(name)
                    .cell(size)
                    .fixed(c.onset_s, 4)
                    .cell(c.moving)
                    .cell(opt(c.latency))
                    .cell(opt(c.due))
                    .fixed(c.trusted_max.0, 4)
                    .fixed(c.trusted_max.1, 4)
                    .fixed(c.trusted_late.0, 4)
                    .fixed(c.trusted_late.1, 4)
                    .cell(c.unreliable)
                    .cell(c.samples)
                    .cell(c.other_flagged);
                w.row(&r)?;
            }
            Ok(())
        })
    }
}

/// The columns of `sweep.csv`, in order.
pub const SWEEP_COLUMNS: [&str; 15] = [
    "seed",
    "sensor",
    "case",
    "size",
    "onset_s",
    "moving",
    "latency_samples",
    "due_samples",
    "trusted_max_mm",
    "trusted_max_deg",
    "trusted_late_mm",
    "trusted_late_deg",
    "unreliable_samples",
    "samples",
    "other_flagged_samples",
];
