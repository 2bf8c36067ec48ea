//! What a sweep on a recording tells its user, per sensor: the smallest step the detector
//! isolates reliably and how fast, what the smaller faults do to the trusted pose, and what
//! would help: more calibration poses (the rule of `fit`'s calibration-size warning), or
//! nothing short of another layout where the layout's own limit (the parity check's minimal
//! detectable bias, `host_trainer::reliability`) is what the detector reaches.

use std::fmt::Write as _;

use host_trainer::sanity::DETECTION_ROWS;
use neck_host::sensor_name;
use neck_host::table::Table;

use super::set_summary::BOUND_FACTOR;
use super::*;

/// A step size is isolated reliably on a sensor when at least this share of its due cases
/// (both signs, every onset) is isolated exactly within [`RELIABLE_WITHIN_S`].
pub const RELIABLE_SHARE: f64 = 0.9;
/// Seconds from when a fault is due within which a reliable isolation must come.
pub const RELIABLE_WITHIN_S: f64 = 0.5;
/// Up to this ratio of the smallest reliably isolated step to the layout's minimal
/// detectable bias, what the detector misses is the layout's limit, not the detector's.
pub const LAYOUT_LIMIT_RATIO: f64 = 1.5;

/// The verdict on one sensor.
#[derive(Clone, Debug, PartialEq)]
pub struct SensorVerdict {
    /// The sensor (0-based).
    pub sensor: usize,
    /// The smallest step size ([`Source::unit`]) isolated reliably, at it and at every larger
    /// size swept; `None`: not even the largest.
    pub reliable_step: Option<f64>,
    /// 90th percentile of the latency (s) of the due cases at and above that size.
    pub latency_p90_s: Option<f64>,
    /// The steps below that size (all of them without one): the worst trusted error from
    /// [`LATE_S`] after the onset as a multiple of the larger of the clean max and the clean
    /// max with the sensor left out (position, orientation): above 2, a fault the detector
    /// misses costs more than losing the sensor.
    pub below_late_ratio: (f64, f64),
    /// The same steps: the share of their window samples reported `unreliable`.
    pub below_unreliable: f64,
    /// Drifts, freezes and zeros due: isolated within the window; not isolated but harmless
    /// (their trusted error from [`LATE_S`] within [`BOUND_FACTOR`] × the larger of the clean
    /// max and the clean max without the sensor, e.g. a zero at a converter's rail, left out
    /// of the pose); and due.
    pub slow: [(usize, usize, usize); 3],
    /// The layout's minimal detectable bias on the sensor ([`Source::unit`]): `Some(None)`
    /// where the pose absorbs any bias of it, `None` where the blob has no parity check.
    pub mdb: Option<Option<f64>>,
}

impl SensorVerdict {
    /// The smallest reliable step as a multiple of the layout's minimal detectable bias.
    pub fn mdb_ratio(&self) -> Option<f64> {
        Some(self.reliable_step? / self.mdb.flatten()?)
    }

    /// What would help, in a few words.
    pub fn advice(&self, train_rows: usize, largest_step: f64, unit: &str) -> String {
        let mut says = Vec::new();
        if train_rows < DETECTION_ROWS {
            says.push(format!(
                "record {DETECTION_ROWS} calibration poses (the blob has {train_rows}): detection is judged with that many"
            ));
        }
        match (self.reliable_step, self.mdb, self.mdb_ratio()) {
            (_, Some(None), _) => says.push(
                "the layout cannot see a bias of this sensor (the pose absorbs it): another sensor or layout".into(),
            ),
            (Some(_), _, Some(r)) if r <= LAYOUT_LIMIT_RATIO => says.push(format!(
                "a limit of the layout ({r:.1}× its minimal detectable bias): a calibration with less tracker and sensor noise, or another layout"
            )),
            (Some(_), _, Some(r)) => says.push(format!(
                "the detector's, not the layout's ({r:.1}× the minimal detectable bias)"
            )),
            (None, Some(Some(m)), _) if largest_step <= LAYOUT_LIMIT_RATIO * m => says.push(format!(
                "a limit of the layout: no step swept (up to {largest_step} {unit}) reaches {LAYOUT_LIMIT_RATIO}× its minimal detectable bias; a calibration with less tracker and sensor noise, or another layout"
            )),
            (None, Some(Some(m)), _) => says.push(format!(
                "the detector's: steps up to {largest_step} {unit} ({:.1}× the minimal detectable bias) not isolated reliably",
                largest_step / m
            )),
            (None, None, _) => says.push(format!(
                "steps up to {largest_step} {unit} not isolated reliably: sweep larger --steps"
            )),
            _ => {}
        }
        if says.is_empty() {
            "-".into()
        } else {
            says.join("; ")
        }
    }
}

impl Sweep {
    /// The verdict on every sensor swept, in sensor order.
    pub fn verdicts(&self) -> Vec<SensorVerdict> {
        let mut sizes: Vec<f64> = self.options.steps.iter().map(|s| s.abs()).collect();
        sizes.sort_by(|a, b| a.total_cmp(b));
        sizes.dedup();
        self.options
            .sensors
            .iter()
            .map(|&j| self.verdict(j, &sizes))
            .collect()
    }

    /// The step cases of `sensor` of magnitude `size` that became due.
    fn due_steps(&self, sensor: usize, size: f64) -> Vec<&CaseResult> {
        self.cases
            .iter()
            .filter(|c| c.sensor == sensor && c.due.is_some())
            .filter(|c| matches!(c.kind, Kind::Step(s) if s.abs() == size))
            .collect()
    }

    /// A case's late error as a multiple of what losing its sensor costs (the larger of the
    /// clean max and the clean max without the sensor), position and orientation.
    fn lost_ratio(&self, c: &CaseResult) -> (f64, f64) {
        let lost = max2(self.clean_of(c.seed), self.without_of(c.seed, c.sensor));
        (
            c.trusted_late.0 / lost.0.max(1e-9),
            c.trusted_late.1 / lost.1.max(1e-9),
        )
    }

    /// The verdict on sensor `j`, its steps of the magnitudes `all_sizes` (ascending).
    fn verdict(&self, j: usize, all_sizes: &[f64]) -> SensorVerdict {
        let rate = self.options.rate_hz;
        let within = (RELIABLE_WITHIN_S * rate).floor() as usize;
        // The sizes with a case due (a step that keeps the reading at a rail throughout is
        // never due).
        let sizes: Vec<f64> = all_sizes
            .iter()
            .copied()
            .filter(|&s| !self.due_steps(j, s).is_empty())
            .collect();
        let reliable = |size: f64| {
            let cs = self.due_steps(j, size);
            let ok = cs
                .iter()
                .filter(|c| c.latency.is_some_and(|l| l <= within))
                .count();
            ok as f64 >= RELIABLE_SHARE * cs.len() as f64
        };
        // The smallest size from which every larger size is reliable.
        let reliable_step = sizes
            .iter()
            .rev()
            .take_while(|&&s| reliable(s))
            .last()
            .copied();
        let at_or_above = |above: bool| -> Vec<&CaseResult> {
            sizes
                .iter()
                .filter(|&&s| reliable_step.map_or(!above, |r| (s >= r) == above))
                .flat_map(|&s| self.due_steps(j, s))
                .collect()
        };
        let mut latencies: Vec<f64> = at_or_above(true)
            .iter()
            .map(|c| c.latency.map_or(f64::INFINITY, |l| l as f64 / rate))
            .collect();
        latencies.sort_by(|a, b| a.total_cmp(b));
        let latency_p90_s = ((0.9 * latencies.len() as f64).ceil() as usize)
            .checked_sub(1)
            .and_then(|i| latencies.get(i).copied())
            .filter(|l| l.is_finite());
        let below = at_or_above(false);
        let below_late_ratio = below
            .iter()
            .fold((0.0, 0.0), |m, c| max2(m, self.lost_ratio(c)));
        let unreliable: usize = below.iter().map(|c| c.unreliable).sum();
        let samples: usize = below.iter().map(|c| c.samples).sum();
        SensorVerdict {
            sensor: j,
            reliable_step,
            latency_p90_s,
            below_late_ratio,
            below_unreliable: unreliable as f64 / samples.max(1) as f64,
            slow: self.slow_faults(j),
            mdb: self.mdb.map(|m| m.get(j).copied().flatten()),
        }
    }

    /// Drifts, freezes and zeros of sensor `j` that became due: isolated, not isolated but
    /// within the bound (harmless), and due.
    fn slow_faults(&self, j: usize) -> [(usize, usize, usize); 3] {
        let kinds: [fn(&Kind) -> bool; 3] = [
            |k: &Kind| matches!(k, Kind::Drift(_)),
            |k: &Kind| *k == Kind::Freeze,
            |k: &Kind| *k == Kind::Zero,
        ];
        kinds.map(|is| {
            let due: Vec<&CaseResult> = self
                .cases
                .iter()
                .filter(|c| c.sensor == j && is(&c.kind) && c.due.is_some())
                .collect();
            let isolated = due.iter().filter(|c| c.latency.is_some()).count();
            let harmless = due
                .iter()
                .filter(|c| c.latency.is_none())
                .filter(|c| {
                    let r = self.lost_ratio(c);
                    r.0 <= BOUND_FACTOR && r.1 <= BOUND_FACTOR
                })
                .count();
            (isolated, harmless, due.len())
        })
    }

    /// The verdict as markdown: a row per sensor, then how to read it.
    pub(super) fn verdict_table(&self) -> String {
        let unit = self.options.source.unit();
        let largest = self
            .options
            .steps
            .iter()
            .fold(0.0f64, |m, s| m.max(s.abs()));
        let mut t = Table::new([
            "sensor",
            "smallest step isolated reliably",
            "90 % isolated within (s)",
            "smaller steps: late error ÷ clean max without the sensor",
            "smaller steps: unreliable",
            "isolated: drifts; freezes; zeros",
            "layout's minimal detectable bias",
            "what would help",
        ]);
        for v in self.verdicts() {
            let frac = |(k, u, n): (usize, usize, usize)| match u {
                0 => format!("{k}/{n}"),
                u => format!("{k}/{n} (+{u} harmless)"),
            };
            t.row([
                sensor_name(v.sensor).to_string(),
                v.reliable_step
                    .map_or("none swept".into(), |s| format!("{s} {unit}")),
                v.latency_p90_s.map_or("-".into(), |l| format!("{l:.2}")),
                format!("{:.2} / {:.2}", v.below_late_ratio.0, v.below_late_ratio.1),
                format!("{:.1} %", 100.0 * v.below_unreliable),
                v.slow.map(frac).join("; "),
                match v.mdb {
                    None => "no parity check".into(),
                    Some(None) => "undetectable".into(),
                    Some(Some(m)) => format!("{m:.3} {unit}"),
                },
                v.advice(self.options.train_rows, largest, unit),
            ]);
        }
        let mut s = String::new();
        let _ = writeln!(
            s,
            "\n## Verdict per sensor\n\nA step size is isolated reliably when {:.0} % of its due cases (both signs, every onset) are isolated exactly within {RELIABLE_WITHIN_S} s, at that size and every larger one. Smaller steps are what the detector leaves: their worst trusted error from {LATE_S} s after the onset, as a multiple of the larger of the clean max and the clean max without the sensor (above 2, a missed fault costs the pose more than losing the sensor), and their samples `unreliable`. Drifts, freezes and zeros: isolated of due, and (+ harmless) those not isolated whose trusted error stays within {BOUND_FACTOR}× that reference. The layout's minimal detectable bias is the smallest bias the parity check could see at its false-alarm rate with 90 % power (`host-trainer inspect`); up to {LAYOUT_LIMIT_RATIO}× it, a miss is the layout's limit.\n",
            100.0 * RELIABLE_SHARE
        );
        s.push_str(t.text());
        s
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn verdict(reliable_step: Option<f64>, mdb: Option<Option<f64>>) -> SensorVerdict {
        SensorVerdict {
            sensor: 0,
            reliable_step,
            latency_p90_s: None,
            below_late_ratio: (0.0, 0.0),
            below_unreliable: 0.0,
            slow: [(0, 0, 0); 3],
            mdb,
        }
    }

    #[test]
    fn the_advice_tells_the_layout_from_the_detector() {
        let says = |v: SensorVerdict| v.advice(DETECTION_ROWS, 3.0, "sd");
        // Within 1.5× the minimal detectable bias: the layout's limit.
        assert!(says(verdict(Some(0.5), Some(Some(0.4)))).starts_with("a limit of the layout"));
        // Beyond: the detector's, with the ratio.
        assert!(says(verdict(Some(1.0), Some(Some(0.4))))
            .contains("the detector's, not the layout's (2.5×"));
        // Nothing isolated, but every step swept is below 1.5× the MDB: still the layout.
        assert!(says(verdict(None, Some(Some(2.5))))
            .starts_with("a limit of the layout: no step swept"));
        assert!(says(verdict(None, Some(Some(1.0))))
            .starts_with("the detector's: steps up to 3 sd (3.0×"));
        assert!(says(verdict(None, Some(None))).starts_with("the layout cannot see"));
        assert!(says(verdict(None, None)).contains("sweep larger --steps"));
        assert_eq!(says(verdict(Some(1.0), None)), "-");
        // Fewer calibration poses than detection is judged with: record them, first.
        let few = verdict(Some(0.5), Some(Some(0.4))).advice(20, 3.0, "sd");
        assert!(
            few.starts_with("record 200 calibration poses (the blob has 20)"),
            "{few}"
        );
    }
}
