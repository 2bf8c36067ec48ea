//! The multi-fault sweep's summary: the late bound per case, rows per
//! family, size and detail, markdown (via neck_host::table) and CSV.

use std::fmt::Write as _;

use neck_host::table::{self, Table};

use super::set_run::{SetResult, SetSweep};
use super::sets::Family;
use super::*;

/// The late bound's factor: from [`LATE_S`] after the onset, a trusted
/// error may be at most this many times the larger of the clean max and the clean max with
/// the set left out.
pub const BOUND_FACTOR: f64 = 2.0;

/// The columns of the multi-fault `sweep.csv`, in order.
pub const SET_COLUMNS: [&str; 27] = [
    "seed",
    "family",
    "sensors",
    "faults",
    "detail",
    "size",
    "onset_s",
    "moving",
    "due_samples",
    "latency_samples",
    "isolated",
    "contained_samples",
    "trusted_max_mm",
    "trusted_max_deg",
    "trusted_late_mm",
    "trusted_late_deg",
    "unreliable_samples",
    "samples",
    "other_flagged_samples",
    "clean_max_mm",
    "clean_max_deg",
    "left_out_max_mm",
    "left_out_max_deg",
    "beyond_bound",
    "size_in_mdb",
    "trusted_late_above_mdb_mm",
    "trusted_late_above_mdb_deg",
];

/// One row of the summary: every case of a family, size and detail.
#[derive(Clone, Debug, Default)]
pub struct SetRow {
    /// Label ([`super::SetFault::label`]).
    pub label: String,
    /// Cases.
    pub cases: usize,
    /// Cases that became due.
    pub due: usize,
    /// Isolated exactly within 0.5 s.
    pub isolated: usize,
    /// Isolated exactly, or `unreliable`, within 0.5 s.
    pub contained: usize,
    /// Median and max latency (s) of the cases isolated at all (`None`: none was).
    pub latency_s: Option<(f64, f64)>,
    /// Worst trusted error from 0.5 s after the onset (mm, deg).
    pub trusted_late: (f64, f64),
    /// Worst late error over its bound's reference ([`SetSweep::late_ratio`]).
    pub late_ratio: (f64, f64),
    /// Cases beyond the bound.
    pub beyond: usize,
    /// Share of window samples `unreliable`, worst case.
    pub unreliable_worst: f64,
    /// Cases flagging a sensor outside the set.
    pub other_flagged: usize,
}

impl SetSweep {
    /// The bound's reference of a case: the larger of its seed's clean max and its seed's
    /// clean max with the case's set left out (position, orientation separately).
    pub fn reference(&self, c: &SetResult) -> (f64, f64) {
        max2(
            self.clean_of(c.seed),
            self.left_out_of(c.seed, c.fault.sensors),
        )
    }

    /// A case's late error as a multiple of its reference: above [`BOUND_FACTOR`] it is
    /// trusted beyond the bound.
    pub fn late_ratio(&self, c: &SetResult) -> (f64, f64) {
        let r = self.reference(c);
        (
            c.trusted_late.0 / r.0.max(1e-9),
            c.trusted_late.1 / r.1.max(1e-9),
        )
    }

    /// Whether a case was trusted beyond the bound from 0.5 s after its onset.
    pub fn beyond_bound(&self, c: &SetResult) -> bool {
        let r = self.late_ratio(c);
        r.0 > BOUND_FACTOR || r.1 > BOUND_FACTOR
    }

    /// Whether a case was trusted beyond the bound on a sample where its bias was more than
    /// [`LAYOUT_LIMIT_RATIO`] minimal detectable biases ([`SetResult::trusted_late_above_mdb`]):
    /// the detector's to fix, not a limit of the layout.
    pub fn beyond_bound_above_mdb(&self, c: &SetResult) -> bool {
        let r = self.reference(c);
        let e = c.trusted_late_above_mdb;
        e.0 > BOUND_FACTOR * r.0 || e.1 > BOUND_FACTOR * r.1
    }

    /// Within 0.5 s, in samples.
    pub(super) fn half_s(&self) -> f64 {
        LATE_S * self.options.sweep.rate_hz
    }

    /// Summary rows: families in [`Family::ALL`]'s order, then labels as they first appear.
    pub fn rows(&self) -> Vec<SetRow> {
        let mut labels: Vec<(Family, String)> = Vec::new();
        for c in &self.cases {
            let l = (c.fault.family, c.fault.label());
            if !labels.contains(&l) {
                labels.push(l);
            }
        }
        labels.sort_by_key(|(f, _)| *f);
        labels
            .into_iter()
            .map(|(_, label)| {
                let cs: Vec<&SetResult> = self
                    .cases
                    .iter()
                    .filter(|c| c.fault.label() == label)
                    .collect();
                self.row(label, &cs)
            })
            .collect()
    }

    /// The row of the cases `cs`.
    fn row(&self, label: String, cs: &[&SetResult]) -> SetRow {
        let rate = self.options.sweep.rate_hz;
        let mut r = SetRow {
            label,
            cases: cs.len(),
            ..SetRow::default()
        };
        let mut lat: Vec<f64> = Vec::new();
        for c in cs {
            r.due += usize::from(c.due.is_some());
            r.isolated += usize::from(c.isolated);
            r.contained += usize::from(c.contained.is_some_and(|l| l as f64 <= self.half_s()));
            lat.extend(c.latency.map(|l| l as f64 / rate));
            r.trusted_late = max2(r.trusted_late, c.trusted_late);
            r.late_ratio = max2(r.late_ratio, self.late_ratio(c));
            r.beyond += usize::from(self.beyond_bound(c));
            r.unreliable_worst = r
                .unreliable_worst
                .max(c.unreliable as f64 / c.samples.max(1) as f64);
            r.other_flagged += usize::from(c.other_flagged > 0);
        }
        lat.sort_by(|a, b| a.total_cmp(b));
        if let (Some(&mid), Some(&last)) = (lat.get(lat.len() / 2), lat.last()) {
            r.latency_s = Some((mid, last));
        }
        r
    }

    /// Markdown: what ran, the table of the rows, the goals as measured.
    pub fn markdown(&self) -> String {
        let mut s = self.preamble();
        s.push_str(&self.case_table());
        s.push_str(&self.goal_table());
        let _ = writeln!(
            s,
            "\nClean streams: {} samples, {} flagged.",
            self.clean.samples, self.clean.flagged
        );
        s
    }

    /// What was swept, on what, and the clean references.
    fn preamble(&self) -> String {
        let o = &self.options.sweep;
        let hz = crate::replay::shown_hz(o.rate_hz);
        let cm = self
            .clean_max
            .iter()
            .fold((0.0, 0.0), |a, (_, c)| max2(a, *c));
        let lo = self.left_out.values().fold((0.0, 0.0), |a, c| max2(a, *c));
        let mut s = String::new();
        if let Some(l) = o.left_out {
            let _ = writeln!(
                s,
                "With {} left out: it reads NaN throughout, clean streams included; the faults go on the other sensors.\n",
                neck_host::sensor_name(l)
            );
        }
        let _ = writeln!(
            s,
            "Multi-fault sweep `--faults {}` of design `{}` at {hz} Hz, seeds {:?}, blobs fitted on {} poses, {} onsets per seed ({} cases); clean max (worst seed) {:.3} mm / {:.3}°, with a set left out (worst seed and set) {:.3} mm / {:.3}°. Late: from {LATE_S} s after the onset to the end of the window ({STEP_WINDOW_S} s, {SLOW_WINDOW_S} s with a drift or a freeze); bound {BOUND_FACTOR} × max(clean max, clean max with the set left out) of the case's seed.\n",
            self.options.faults.name(),
            self.options.design(),
            o.seeds,
            o.train_rows,
            2 * o.onsets,
            self.cases.len(),
            cm.0,
            cm.1,
            lo.0,
            lo.1
        );
        s
    }

    /// The table of the rows.
    fn case_table(&self) -> String {
        let mut table = Table::new([
            "case",
            "cases",
            "isolated exactly ≤ 0.5 s",
            "isolated or unreliable ≤ 0.5 s",
            "latency median / max (s)",
            "trusted from 0.5 s (mm / deg)",
            "÷ max(clean, set left out)",
            "beyond the bound",
            "unreliable (worst case)",
            "cases flagging a healthy sensor",
        ]);
        let pair = |(a, b): (f64, f64), p: usize| format!("{a:.p$} / {b:.p$}");
        for r in self.rows() {
            let hidden = r.cases - r.due;
            let of_due = |k: usize| {
                if hidden == 0 {
                    format!("{k} / {}", r.due)
                } else {
                    format!("{k} / {} (+{hidden} never due)", r.due)
                }
            };
            table.row([
                r.label.clone(),
                r.cases.to_string(),
                of_due(r.isolated),
                of_due(r.contained),
                r.latency_s.map_or("–".into(), |l| pair(l, 3)),
                pair(r.trusted_late, 2),
                pair(r.late_ratio, 2),
                r.beyond.to_string(),
                format!("{:.1} %", 100.0 * r.unreliable_worst),
                r.other_flagged.to_string(),
            ]);
        }
        table.text().to_string()
    }

    /// The goals, measured ([`SetSweep::goals`]).
    fn goal_table(&self) -> String {
        let mut s = String::new();
        let _ = writeln!(
            s,
            "\n{}",
            table::header(["family", "figure", "measured", "goal", "met"])
        );
        for g in self.goals() {
            let met = match g.met {
                Some(true) => "yes",
                Some(false) => "**no**",
                None => "–",
            };
            let _ = writeln!(
                s,
                "{}",
                table::row([g.family, g.figure, g.measured, g.goal, met.to_string()])
            );
        }
        s
    }

    /// Every case as CSV ([`SET_COLUMNS`]; neck-io's CSV writer).
    pub fn csv(&self) -> String {
        neck_io::write::to_string(|w| {
            w.header(SET_COLUMNS)?;
            let mut r = neck_io::Record::new();
            let opt = |v: Option<usize>| v.map_or(String::new(), |v| v.to_string());
            for c in &self.cases {
                let (cm, lo) = (
                    self.clean_of(c.seed),
                    self.left_out_of(c.seed, c.fault.sensors),
                );
                r.clear()
                    .cell(c.seed)
                    .cell(c.fault.family.name())
                    .cell(c.fault.sensors)
                    .cell(c.fault.describe())
                    .cell(&c.fault.detail)
                    .cell(c.fault.size)
                    .fixed(c.onset_s, 4)
                    .cell(c.moving)
                    .cell(opt(c.due))
                    .cell(opt(c.latency))
                    .cell(c.isolated)
                    .cell(opt(c.contained))
                    .fixed(c.trusted_max.0, 4)
                    .fixed(c.trusted_max.1, 4)
                    .fixed(c.trusted_late.0, 4)
                    .fixed(c.trusted_late.1, 4)
                    .cell(c.unreliable)
                    .cell(c.samples)
                    .cell(c.other_flagged)
                    .fixed(cm.0, 4)
                    .fixed(cm.1, 4)
                    .fixed(lo.0, 4)
                    .fixed(lo.1, 4)
                    .cell(self.beyond_bound(c))
                    .cell(c.size_in_mdb.map_or(String::new(), |m| format!("{m:.3}")))
                    .fixed(c.trusted_late_above_mdb.0, 4)
                    .fixed(c.trusted_late_above_mdb.1, 4);
                w.row(&r)?;
            }
            Ok(())
        })
    }
}
