//! The sweep's summary: rows per kind and magnitude, the detection goals (docs/detection.md), markdown and CSV.

use std::fmt::Write as _;

use neck_host::sensor_name;
use neck_host::table::{self, Table};

use super::*;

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
    /// Cases that became due ([`CaseResult::due`]).
    pub due: usize,
    /// Median and max latency (s) of the isolated cases.
    pub latency_s: (f64, f64),
    /// Worst trusted error in the window, over the cases, relative to its seed's clean max.
    pub trusted_max: (f64, f64),
    /// Worst trusted error from 0.5 s to 1 s.
    pub trusted_late: (f64, f64),
    /// Worst late error as a multiple of the clean max (position, orientation).
    pub late_ratio: (f64, f64),
    /// Worst late error as a multiple of the larger of the clean max and the clean max with
    /// the case's sensor left out ([`Sweep::without`]): above 2, the detector costs more than
    /// losing the sensor does.
    pub late_ratio_without: (f64, f64),
    /// Share of window samples `unreliable`, worst case.
    pub unreliable_worst: f64,
    /// Cases with another sensor flagged.
    pub other_flagged: usize,
    /// Zero cases out of range, and of those isolated at latency 0.
    pub zero_out_of_range: (usize, usize),
}

impl Sweep {
    /// Clean max of a seed.
    pub(super) fn clean_of(&self, seed: u64) -> (f64, f64) {
        self.clean_max
            .iter()
            .find(|(s, _)| *s == seed)
            .map_or((0.0, 0.0), |(_, c)| *c)
    }

    /// Clean max of a seed with `sensor` left out.
    pub(super) fn without_of(&self, seed: u64, sensor: usize) -> (f64, f64) {
        self.without
            .iter()
            .find(|(s, _)| *s == seed)
            .and_then(|(_, w)| w.get(sensor).copied())
            .unwrap_or((0.0, 0.0))
    }

    /// Worst clean max with one sensor left out, over the seeds and sensors.
    pub fn without_worst(&self) -> (f64, f64) {
        self.without
            .iter()
            .flat_map(|(_, w)| w.iter())
            .fold((0.0, 0.0), |a, c| max2(a, *c))
    }

    /// Worst clean max over the seeds.
    pub fn clean_worst(&self) -> (f64, f64) {
        self.clean_max
            .iter()
            .fold((0.0, 0.0), |a, (_, c)| max2(a, *c))
    }

    /// Summary rows, in the order of the options.
    pub fn rows(&self) -> Vec<Row> {
        let unit = self.options.source.unit();
        let mut labels: Vec<String> = Vec::new();
        for c in &self.cases {
            let l = c.kind.label(unit);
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
                    .filter(|c| c.kind.label(unit) == label)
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
                    let ratio = |reference: (f64, f64)| {
                        (
                            c.trusted_late.0 / reference.0.max(1e-9),
                            c.trusted_late.1 / reference.1.max(1e-9),
                        )
                    };
                    r.late_ratio = max2(r.late_ratio, ratio(cm));
                    let lost = max2(cm, self.without_of(c.seed, c.sensor));
                    r.late_ratio_without = max2(r.late_ratio_without, ratio(lost));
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

    /// The headline figures, each with its verdict against the detection goals where they
    /// apply: `(what, measured, met)`. The goals are set in mm on simulated necks; a recording
    /// (sizes in standard deviations) gets the same figures at its own sizes (steps of at
    /// least 0.25 and 0.1 sd, about 2 and 1 mm on the simulated necks, and every drift), and
    /// no verdict (`None`).
    pub fn goals(&self) -> Vec<(String, String, Option<bool>)> {
        let j = Judge::of(self);
        let mut g = j.step_goals();
        g.push(j.late_goal());
        g.push(j.single_goal());
        g.extend(j.drift_goal());
        g.push(j.freeze_goal());
        g.push(j.zero_goal());
        g.push(j.clean_goal());
        g
    }

    /// Markdown: the summary table, then the goals (a recording: its headline figures and the
    /// verdict per sensor).
    pub fn markdown(&self) -> String {
        let mut s = self.preamble();
        s.push_str(&self.case_table());
        s.push_str(&self.goal_table());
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
        if matches!(self.options.source, Source::Recorded { .. }) {
            s.push_str(&self.verdict_table());
        }
        s
    }

    /// What was swept, on what, and the clean streams' worst errors.
    fn preamble(&self) -> String {
        let o = &self.options;
        let mut s = String::new();
        let cm = self.clean_worst();
        let lost = self.without_worst();
        if let Some(l) = o.left_out {
            let _ = writeln!(
                s,
                "With {} left out: it reads NaN throughout, clean streams included, as a sensor resting at its rail; the faults go on the other sensors.\n",
                sensor_name(l)
            );
        }
        let hz = crate::replay::shown_hz(o.rate_hz);
        let (what, worst, worst_sensor) = match &o.source {
            Source::Design(d) => (
                format!(
                    "Design `{d}` at {hz} Hz, seeds {:?}, blobs fitted on {} poses",
                    o.seeds, o.train_rows
                ),
                " (worst seed)",
                "seed and sensor",
            ),
            Source::Recorded { data, models } => (
                format!(
                    "Recording `{data}` ({} samples) at {hz} Hz through `{models}` (fitted on {} rows); sizes in standard deviations (sd) of each channel over the blob's calibration, errors against the recorded poses",
                    self.clean.samples, o.train_rows
                ),
                "",
                "sensor",
            ),
        };
        let _ = writeln!(
            s,
            "{what}; clean max{worst} {:.3} mm / {:.3}°, with one sensor left out (worst {worst_sensor}) {:.3} mm / {:.3}°; largest influence score on clean streams {:.2} (detection at 1).\n",
            cm.0, cm.1, lost.0, lost.1, self.clean.influence_max
        );
        s
    }

    /// The table of the cases, a row per kind of case ([`Sweep::rows`]).
    fn case_table(&self) -> String {
        let mut table = Table::new([
            "case",
            "cases",
            "isolated ≤ 10 samples",
            "≤ 0.5 s",
            "≤ 1.5 s",
            "latency median / max (s)",
            "trusted max 0–1 s (mm / deg)",
            "0.5–1 s (mm / deg)",
            "0.5–1 s ÷ clean max",
            "0.5–1 s ÷ clean max without the sensor",
            "unreliable (worst case)",
            "cases flagging another sensor",
        ]);
        let pair = |(a, b): (f64, f64), p: usize| format!("{a:.p$} / {b:.p$}");
        for r in self.rows() {
            table.row([
                r.label.to_string(),
                r.cases.to_string(),
                r.within_10.to_string(),
                r.within_half_s.to_string(),
                r.within_1_5_s.to_string(),
                pair(r.latency_s, 3),
                pair(r.trusted_max, 2),
                pair(r.trusted_late, 2),
                pair(r.late_ratio, 2),
                pair(r.late_ratio_without, 2),
                format!("{:.1} %", 100.0 * r.unreliable_worst),
                r.other_flagged.to_string(),
            ]);
        }
        table.text().to_string()
    }

    /// The table of the goals (a recording: of its headline figures).
    fn goal_table(&self) -> String {
        let mut s = String::new();
        let goals = self.goals();
        if matches!(self.options.source, Source::Recorded { .. }) {
            let _ = writeln!(s, "\n{}", table::header(["figure", "measured"]));
        } else {
            let _ = writeln!(s, "\n{}", table::header(["goal", "measured", "met"]));
        }
        for (goal, measured, met) in goals {
            let _ = match met {
                Some(met) => writeln!(
                    s,
                    "{}",
                    table::row([goal, measured, (if met { "yes" } else { "**no**" }).into()])
                ),
                None => writeln!(s, "{}", table::row([goal, measured])),
            };
        }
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
                    .cell(sensor_name(c.sensor))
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

/// One headline figure: `(what, measured, met)` ([`Sweep::goals`]).
type Goal = (String, String, Option<bool>);

/// How [`Sweep::goals`] judges a sweep: on a design against the detection goals, on a
/// recording by its figures alone.
struct Judge<'a> {
    sweep: &'a Sweep,
    rate: f64,
    recorded: bool,
    unit: &'static str,
}

impl<'a> Judge<'a> {
    fn of(sweep: &'a Sweep) -> Self {
        Judge {
            sweep,
            rate: sweep.options.rate_hz,
            recorded: matches!(sweep.options.source, Source::Recorded { .. }),
            unit: sweep.options.source.unit(),
        }
    }

    /// No verdict on a recording.
    fn verdict(&self, met: bool) -> Option<bool> {
        (!self.recorded).then_some(met)
    }

    /// A goal's text on a design, the figure's alone on a recording.
    fn goal(&self, what: String, target: &str, figure: &str) -> String {
        if self.recorded {
            format!("{what}{figure}")
        } else {
            format!("{what} {target}")
        }
    }

    /// The cases of `filter`.
    fn cases(&self, filter: impl Fn(&CaseResult) -> bool) -> Vec<&'a CaseResult> {
        self.sweep.cases.iter().filter(|c| filter(c)).collect()
    }

    /// Steps of at least `min` (both signs).
    fn steps(&self, min: f64) -> Vec<&'a CaseResult> {
        self.cases(|c| matches!(c.kind, Kind::Step(s) if s.abs() >= min))
    }

    /// Steps isolated in time: large steps within 10 samples, small ones within 0.5 s.
    fn step_goals(&self) -> Vec<Goal> {
        let (large, small) = if self.recorded {
            (0.25, 0.1)
        } else {
            (2.0, 1.0)
        };
        let unit = self.unit;
        let mut g = Vec::new();
        for (min, within, when, floor) in [
            (large, 10.0, "10 samples", 95.0),
            (small, 0.5 * self.rate, "0.5 s", 90.0),
        ] {
            let cs = self.steps(min);
            let sh = share(&cs, within);
            g.push((
                self.goal(
                    format!("steps ≥ {min} {unit} isolated within {when}"),
                    &format!("in ≥ {floor} %"),
                    "",
                ),
                shown(&cs, sh),
                self.verdict(pct(sh) >= floor),
            ));
        }
        g
    }

    /// The trusted error 0.5–1 s after any step, against the clean stream's worst.
    fn late_goal(&self) -> Goal {
        let late = self
            .sweep
            .rows()
            .iter()
            .filter(|r| r.label.starts_with("step"))
            .fold((0.0f64, 0.0f64), |a, r| max2(a, r.late_ratio));
        (
            self.goal(
                "0.5–1 s after any step: trusted error".to_string(),
                "≤ 2 × clean max",
                " ÷ clean max",
            ),
            format!(
                "worst {:.2} × (position), {:.2} × (orientation)",
                late.0, late.1
            ),
            self.verdict(late.0 <= 2.0 && late.1 <= 2.0),
        )
    }

    /// Single faults: the worst share of unreliable samples, and cases flagging another
    /// sensor.
    fn single_goal(&self) -> Goal {
        let single = self.cases(|_| true);
        let unrel = single
            .iter()
            .map(|c| c.unreliable as f64 / c.samples.max(1) as f64)
            .fold(0.0, f64::max);
        let others = single.iter().filter(|c| c.other_flagged > 0).count();
        (
            self.goal(
                "single faults:".to_string(),
                "≤ 5 % of samples unreliable, no other sensor flagged",
                " samples unreliable, other sensors flagged",
            ),
            format!(
                "worst case {:.1} % unreliable; {others} of {} cases flag another sensor",
                100.0 * unrel,
                single.len()
            ),
            self.verdict(unrel <= 0.05 && others == 0),
        )
    }

    /// Drifts isolated within 1.5 s: the goal's drift is 1 mm/s; on a recording every drift
    /// counts. None when no drift was swept.
    fn drift_goal(&self) -> Option<Goal> {
        let recorded = self.recorded;
        let drifts = self.cases(|c| match c.kind {
            Kind::Drift(r) => recorded || (r.abs() - 1.0).abs() < 1e-9,
            _ => false,
        });
        if drifts.is_empty() {
            return None;
        }
        let d = share(&drifts, 1.5 * self.rate);
        let what = if recorded {
            "drifts isolated within 1.5 s".to_string()
        } else {
            "drift 1 mm/s isolated within 1.5 s in ≥ 90 %".to_string()
        };
        Some((what, shown(&drifts, d), self.verdict(pct(d) >= 90.0)))
    }

    /// Freezes isolated within 0.5 s of being due.
    fn freeze_goal(&self) -> Goal {
        let freezes = self.cases(|c| c.kind == Kind::Freeze && c.due.is_some());
        let f = share(&freezes, 0.5 * self.rate);
        (
            format!(
                "freeze isolated within 0.5 s of being {} {} off",
                self.sweep.options.source.freeze_due(),
                self.unit
            ),
            format!("{} / {} due cases", f.0, f.1),
            self.verdict(f.0 == f.1),
        )
    }

    /// Zeros out of range isolated at once.
    fn zero_goal(&self) -> Goal {
        let zeros = self.cases(|c| c.kind == Kind::Zero && c.out_of_range);
        let z = share(&zeros, 0.0);
        (
            "zero out of range isolated at latency 0".to_string(),
            format!("{} / {}", z.0, z.1),
            self.verdict(z.0 == z.1),
        )
    }

    /// Samples flagged on the clean streams.
    fn clean_goal(&self) -> Goal {
        let (f, n) = (self.sweep.clean.flagged, self.sweep.clean.samples);
        (
            if self.recorded {
                "clean recording: samples flagged".to_string()
            } else {
                "clean streams: no sample flagged".to_string()
            },
            format!("{f} of {n} samples"),
            self.verdict(f == 0),
        )
    }
}

/// Of the cases that became due (a fault hidden at a rail throughout is not), how many were
/// isolated within `within` samples: `(isolated, due)`.
fn share(cs: &[&CaseResult], within: f64) -> (usize, usize) {
    let n = cs.iter().filter(|c| c.due.is_some()).count();
    let k = cs
        .iter()
        .filter(|c| c.latency.is_some_and(|l| l as f64 <= within))
        .count();
    (k, n)
}

/// `k` of `n` in percent.
fn pct((k, n): (usize, usize)) -> f64 {
    100.0 * k as f64 / n.max(1) as f64
}

/// `k / n (p %)`, and how many more cases stayed at a rail throughout.
fn shown(cs: &[&CaseResult], (k, n): (usize, usize)) -> String {
    let h = cs.iter().filter(|c| c.due.is_none()).count();
    let hidden = if h == 0 {
        String::new()
    } else {
        format!("; {h} more at a rail throughout")
    };
    format!("{k} / {n} ({:.1} %){hidden}", pct((k, n)))
}
