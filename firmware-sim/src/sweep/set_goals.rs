//! The multi-fault goals, measured on a multi-fault sweep: per fault family,
//! then over every case of the sweep.
//!
//! Which goals carry a verdict depends on the calibration size: the
//! power goals (isolation shares, groups isolated or `unreliable`) are judged with 200 poses,
//! the safety goals (nothing trusted beyond the bound, a healthy sensor flagged in at most
//! 1 % of the cases, 2 % with fewer poses) with any. Below 200 poses the power figures are
//! shown without a verdict, and so are the clean flags (their goal there compares with
//! 619079f).

use super::set_run::{SetResult, SetSweep};
use super::set_summary::BOUND_FACTOR;
use super::sets::Family;
use super::*;

/// The calibration size the power goals are judged at.
pub const POWER_ROWS: usize = 200;

/// One figure of [`SetSweep::goals`].
#[derive(Clone, Debug, PartialEq)]
pub struct SetGoal {
    /// The family (`all` for every case of the sweep, `clean` for the clean streams).
    pub family: String,
    /// What is measured.
    pub figure: String,
    /// The measured value.
    pub measured: String,
    /// The goal (`–` where none applies).
    pub goal: String,
    /// Whether it is met (`None`: no verdict at this calibration size, or no goal).
    pub met: Option<bool>,
}

/// `k / n (p %)`.
fn share_text(k: usize, n: usize) -> String {
    format!("{k} / {n} ({:.1} %)", 100.0 * k as f64 / n.max(1) as f64)
}

impl SetSweep {
    /// Whether the power goals are judged ([`POWER_ROWS`] poses or more).
    fn power(&self) -> bool {
        self.options.sweep.train_rows >= POWER_ROWS
    }

    /// The largest share of cases that may flag a healthy sensor (1 % with 200 poses, else 2 %).
    pub fn healthy_limit(&self) -> f64 {
        if self.power() {
            0.01
        } else {
            0.02
        }
    }

    /// The goals as measured: per family present, then over all cases, then the clean streams.
    pub fn goals(&self) -> Vec<SetGoal> {
        let mut g = Vec::new();
        for family in Family::ALL {
            let cs: Vec<&SetResult> = self
                .cases
                .iter()
                .filter(|c| c.fault.family == family)
                .collect();
            if cs.is_empty() {
                continue;
            }
            let name = family.name().to_string();
            g.push(self.isolation_goal(&name, family, &cs));
            g.push(self.bound_goal(&name, &cs));
            g.push(self.layout_goal(&name, &cs));
            g.push(self.healthy_goal(&name, &cs));
        }
        let all: Vec<&SetResult> = self.cases.iter().collect();
        g.push(self.bound_goal("all", &all));
        g.push(self.layout_goal("all", &all));
        g.push(self.healthy_goal("all", &all));
        let (f, n) = (self.clean.flagged, self.clean.samples);
        g.push(SetGoal {
            family: "clean".into(),
            figure: "clean samples flagged".into(),
            measured: format!("{f} of {n}"),
            goal: (if self.power() { "0" } else { "–" }).into(),
            met: self.power().then_some(f == 0),
        });
        g
    }

    /// Steps ≥ 2 mm isolated exactly within 0.5 s (≥ 90 %); groups ≥ 1 mm or ≥ 2 % isolated
    /// or `unreliable` within 0.5 s (all); other families: isolated exactly within 0.5 s (no
    /// goal). Shares of the cases that became due.
    fn isolation_goal(&self, name: &str, family: Family, cs: &[&SetResult]) -> SetGoal {
        let due = |c: &&&SetResult| c.due.is_some();
        let goal = |figure: String, k: usize, n: usize, target: Option<f64>| SetGoal {
            family: name.to_string(),
            figure,
            measured: share_text(k, n),
            goal: match target {
                Some(t) if t >= 100.0 => "all".into(),
                Some(t) => format!("≥ {t} %"),
                None => "–".into(),
            },
            met: target
                .filter(|_| self.power())
                .map(|t| 100.0 * k as f64 >= t * n as f64),
        };
        match family {
            Family::StepPair | Family::StepTriple => {
                let big: Vec<_> = cs
                    .iter()
                    .filter(|c| c.fault.size >= 2.0)
                    .filter(due)
                    .collect();
                let k = big.iter().filter(|c| c.isolated).count();
                goal(
                    "steps ≥ 2 mm isolated exactly within 0.5 s".into(),
                    k,
                    big.len(),
                    Some(90.0),
                )
            }
            Family::GroupOffset | Family::GroupGain => {
                let min = if family == Family::GroupOffset {
                    1.0
                } else {
                    2.0
                };
                let unit = if family == Family::GroupOffset {
                    " mm"
                } else {
                    " %"
                };
                let big: Vec<_> = cs
                    .iter()
                    .filter(|c| c.fault.size >= min)
                    .filter(due)
                    .collect();
                let half = self.half_s();
                let k = big
                    .iter()
                    .filter(|c| c.contained.is_some_and(|l| l as f64 <= half))
                    .count();
                goal(
                    format!("≥ {min}{unit}: isolated or unreliable within 0.5 s"),
                    k,
                    big.len(),
                    Some(100.0),
                )
            }
            Family::DriftPair | Family::BiasHard => {
                let d: Vec<_> = cs.iter().filter(due).collect();
                let k = d.iter().filter(|c| c.isolated).count();
                goal("isolated exactly within 0.5 s".into(), k, d.len(), None)
            }
        }
    }

    /// Cases trusted beyond the bound from 0.5 s after the onset: how many, the worst ratio
    /// (position, orientation) and the worst case, by the larger of its two ratios.
    fn bound_goal(&self, name: &str, cs: &[&SetResult]) -> SetGoal {
        let beyond = cs.iter().filter(|c| self.beyond_bound(c)).count();
        let worst = cs
            .iter()
            .map(|c| self.late_ratio(c))
            .fold((0.0f64, 0.0f64), max2);
        let named = cs
            .iter()
            .max_by(|a, b| {
                let m = |c: &SetResult| {
                    let r = self.late_ratio(c);
                    r.0.max(r.1)
                };
                m(a).total_cmp(&m(b))
            })
            .filter(|_| worst.0 > 0.0 || worst.1 > 0.0)
            .map_or(String::new(), |c| format!("; worst case {}", case_name(c)));
        SetGoal {
            family: name.to_string(),
            figure: format!(
                "trusted beyond {BOUND_FACTOR} × max(clean max, clean max with the set left out) from 0.5 s"
            ),
            measured: format!(
                "{beyond} of {} cases; worst ratio {:.2} × (position), {:.2} × (orientation){named}",
                cs.len(),
                worst.0,
                worst.1
            ),
            goal: "none".into(),
            met: Some(beyond == 0),
        }
    }

    /// Of the cases trusted beyond the bound, those beyond it on a sample where their bias was
    /// more than [`LAYOUT_LIMIT_RATIO`] minimal detectable biases of the seed's parity check
    /// (the detector's to fix); the others are limits of the layout.
    fn layout_goal(&self, name: &str, cs: &[&SetResult]) -> SetGoal {
        let beyond: Vec<&&SetResult> = cs.iter().filter(|c| self.beyond_bound(c)).collect();
        let ours = beyond
            .iter()
            .filter(|c| self.beyond_bound_above_mdb(c))
            .count();
        SetGoal {
            family: name.to_string(),
            figure: format!(
                "of those, beyond it with a bias above {LAYOUT_LIMIT_RATIO} × the set's minimal detectable bias"
            ),
            measured: format!(
                "{ours} of {}; the {} others only while their bias was within it (a limit of the layout)",
                beyond.len(),
                beyond.len() - ours
            ),
            goal: "none".into(),
            met: Some(ours == 0),
        }
    }

    /// Cases flagging a sensor outside the set.
    fn healthy_goal(&self, name: &str, cs: &[&SetResult]) -> SetGoal {
        let k = cs.iter().filter(|c| c.other_flagged > 0).count();
        let limit = self.healthy_limit();
        SetGoal {
            family: name.to_string(),
            figure: "a healthy sensor flagged".into(),
            measured: share_text(k, cs.len()),
            goal: format!("≤ {} %", 100.0 * limit),
            met: Some(k as f64 <= limit * cs.len() as f64),
        }
    }
}

/// A case by seed, faults and onset, e.g. `seed 2: l1 bias +2; l4 bias -2 at 5.43 s (hold)`.
pub fn case_name(c: &SetResult) -> String {
    format!(
        "seed {}: {} at {:.2} s ({})",
        c.seed,
        c.fault.describe(),
        c.onset_s,
        if c.moving { "move" } else { "hold" }
    )
}
