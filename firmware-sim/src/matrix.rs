//! The fault scenario matrix: every sensor × every fault kind, multiple faults in sequence and
//! at once, intermittent faults, and long clean streams — with the figures the detector must
//! reach (`firmware-sim matrix` prints them; the matrix test asserts them).

use neck_host::sensor_name;
use neck_host::table;
use neck_sim::neck::NeckParams;

use crate::fitted::{fitted_neck_at, FittedNeck};
use crate::replay::{replay, sim_config};
use crate::scenario::{evaluate, Grace, Scenario, ScenarioResult};
use crate::stream::Stream;
use neck_host::RATE_HZ;
use neck_sim::faults::{Fault, FaultMode};
use neck_sim::trajectory::trajectory;

/// Onset of the first fault in matrix scenarios (s).
pub const ONSET: f64 = 3.0;
/// Length of a matrix stream (s).
pub const SECONDS: f64 = 10.0;

/// Group of a matrix case, for the summary table.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Group {
    /// One fault of a kind (its name).
    Single(&'static str),
    /// `n` faults one after the other.
    Sequence(usize),
    /// `n` faults at the same sample.
    AtOnce(usize),
    /// A sensor that drops out and comes back.
    Intermittent,
    /// A noise burst.
    NoiseBurst,
}

impl Group {
    /// Row label.
    pub fn label(&self) -> String {
        match self {
            Group::Single(k) => format!("single {k}"),
            Group::Sequence(n) => format!("{n} in sequence"),
            Group::AtOnce(n) => format!("{n} at once"),
            Group::Intermittent => "intermittent dropout".into(),
            Group::NoiseBurst => "noise burst".into(),
        }
    }
}

/// The fault kinds of the single-fault rows, with their magnitudes.
pub fn single_kinds() -> [FaultMode; 5] {
    [
        FaultMode::Zero,
        FaultMode::Freeze,
        FaultMode::Nan,
        FaultMode::Bias(5.0),
        FaultMode::Drift(2.0),
    ]
}

/// Every case of the matrix for one seed.
pub fn cases(seed: u64) -> Vec<(Group, Scenario)> {
    use FaultMode::*;
    let mut out = Vec::new();
    for s in 0..8 {
        for k in single_kinds() {
            out.push((
                Group::Single(k.name()),
                Scenario::new(
                    format!("{}_{}", sensor_name(s), k.name()),
                    vec![Fault::new(s, k, ONSET)],
                ),
            ));
        }
    }
    // Multiple faults: sensor sets rotate with the seed so that seeds cover different sets.
    let kinds = [Zero, Freeze, Nan, Bias(5.0)];
    for n in 2..=4usize {
        for variant in 0..4u64 {
            let base = (seed.wrapping_mul(3) + variant * 5) as usize;
            let sensors: Vec<usize> = (0..n).map(|i| (base + i * 3) % 8).collect();
            let seq: Vec<Fault> = sensors
                .iter()
                .enumerate()
                .map(|(i, &s)| {
                    Fault::new(s, kinds[(i + variant as usize) % 4], ONSET + 1.5 * i as f64)
                })
                .collect();
            let names: Vec<String> = sensors.iter().map(|&s| sensor_name(s)).collect();
            out.push((
                Group::Sequence(n),
                Scenario::new(format!("seq_{}", names.join("_")), seq),
            ));
            let once: Vec<Fault> = sensors
                .iter()
                .enumerate()
                .map(|(i, &s)| Fault::new(s, kinds[(i + variant as usize) % 4], ONSET))
                .collect();
            out.push((
                Group::AtOnce(n),
                Scenario::new(format!("once_{}", names.join("_")), once),
            ));
        }
    }
    for s in 0..8 {
        out.push((
            Group::Intermittent,
            Scenario::new(
                format!("{}_intermittent", sensor_name(s)),
                vec![Fault {
                    sensor: s,
                    kind: Intermittent {
                        period: 3.0,
                        off: 0.5,
                    },
                    start: ONSET,
                    end: None,
                }],
            ),
        ));
        out.push((
            Group::NoiseBurst,
            Scenario::new(
                format!("{}_noise", sensor_name(s)),
                vec![Fault {
                    sensor: s,
                    kind: NoiseBurst(2.0),
                    start: ONSET,
                    end: Some(ONSET + 1.0),
                }],
            ),
        ));
    }
    out
}

/// The fitted neck of one seed on the default neck design, with a matrix trajectory
/// ([`SECONDS`] at 300 Hz).
pub fn fitted_neck(seed: u64, train_rows: usize) -> FittedNeck {
    fitted_neck_with(NeckParams::default(), seed, train_rows)
}

/// The fitted neck of one seed on a given neck design, with a matrix trajectory
/// ([`SECONDS`] at 300 Hz).
pub fn fitted_neck_with(params: NeckParams, seed: u64, train_rows: usize) -> FittedNeck {
    fitted_neck_at(params, seed, train_rows, RATE_HZ, SECONDS)
}

/// Runs every case of one seed.
pub fn run_matrix(seed: u64, train_rows: usize) -> Vec<(Group, Scenario, ScenarioResult)> {
    run_matrix_on(&fitted_neck(seed, train_rows), seed)
}

/// Runs every case on a fitted neck.
pub fn run_matrix_on(b: &FittedNeck, seed: u64) -> Vec<(Group, Scenario, ScenarioResult)> {
    let set = b
        .blob
        .models(std::path::Path::new("models.bin"))
        .expect("valid blob");
    cases(seed)
        .into_iter()
        .map(|(g, sc)| {
            let st = Stream::from_samples(&b.trajectory, &sc.faults, &b.neck.units(), seed);
            let est = replay(&set, sim_config(), &st);
            let r = evaluate(&st, &est, Grace::default());
            (g, sc, r)
        })
        .collect()
}

/// Samples and flags of a long clean stream (several minutes of motion) for one seed.
pub fn clean_run(seed: u64, train_rows: usize, seconds: f64) -> (usize, usize) {
    clean_run_on(fitted_neck(seed, train_rows), seed, seconds)
}

/// Samples and flags of a long clean stream on a fitted neck.
pub fn clean_run_on(mut b: FittedNeck, seed: u64, seconds: f64) -> (usize, usize) {
    b.neck.reset_warm_start();
    let traj = trajectory(&mut b.neck, seconds, RATE_HZ, seed.wrapping_add(2000));
    let set = b
        .blob
        .models(std::path::Path::new("models.bin"))
        .expect("valid blob");
    let st = Stream::from_samples(&traj, &[], &b.neck.units(), seed);
    let est = replay(&set, sim_config(), &st);
    (est.len(), est.iter().filter(|e| e.faulty != 0).count())
}

/// One row of the summary table: a group over all its cases and seeds.
#[derive(Clone, Debug, Default)]
pub struct GroupSummary {
    /// Cases run.
    pub cases: usize,
    /// Injected faults, and how many were flagged.
    pub faults: usize,
    /// Of those, flagged.
    pub detected: usize,
    /// Latencies of the flagged faults (samples).
    pub latencies: Vec<usize>,
    /// Lowest mask agreement of a case.
    pub min_agreement: f64,
    /// Agreement over all compared samples of the group.
    pub agreement: f64,
    /// False-flag samples.
    pub false_flags: usize,
    /// Unreliable samples.
    pub unreliable: usize,
    /// Largest mean position error while isolated over the cases (mm).
    pub max_pos: f64,
    /// Largest mean orientation error while isolated (deg).
    pub max_ang: f64,
    /// Re-admission delays after a fault ended (samples); `None` = never re-admitted.
    pub readmission: Vec<Option<usize>>,
}

/// Summarises the results per group.
pub fn summarize(results: &[(Group, Scenario, ScenarioResult)]) -> Vec<(Group, GroupSummary)> {
    let mut groups: Vec<Group> = results.iter().map(|r| r.0).collect();
    groups.sort();
    groups.dedup();
    groups
        .into_iter()
        .map(|g| {
            let mut s = GroupSummary {
                min_agreement: 1.0,
                ..Default::default()
            };
            let (mut agree, mut compared) = (0usize, 0usize);
            for (_, _, r) in results.iter().filter(|r| r.0 == g) {
                s.cases += 1;
                s.faults += r.latency.len();
                for (_, l) in &r.latency {
                    if let Some(l) = l {
                        s.detected += 1;
                        s.latencies.push(*l);
                    }
                }
                s.min_agreement = s.min_agreement.min(r.agreement());
                agree += r.agree;
                compared += r.compared;
                s.false_flags += r.false_flags;
                s.unreliable += r.unreliable;
                if r.pos_isolated.n > 0 {
                    s.max_pos = s.max_pos.max(r.pos_isolated.mean);
                    s.max_ang = s.max_ang.max(r.ang_isolated.mean);
                }
                s.readmission.extend(r.readmission.iter().map(|(_, d)| *d));
            }
            s.agreement = if compared == 0 {
                1.0
            } else {
                agree as f64 / compared as f64
            };
            s.latencies.sort_unstable();
            (g, s)
        })
        .collect()
}

/// The summary as a markdown table.
pub fn markdown(summary: &[(Group, GroupSummary)], seeds: &[u64]) -> String {
    use std::fmt::Write;
    let mut o = String::new();
    let _ = writeln!(o, "Fault matrix: {} s streams at 300 Hz, first onset at {ONSET} s, seeds {seeds:?}; mask agreement counted from 0.5 s after every change of the injected mask.", SECONDS);
    let _ = writeln!(o);
    let _ = writeln!(
        o,
        "{}",
        table::header([
            "case",
            "runs",
            "faults flagged",
            "latency median / max (samples)",
            "mask agreement (all / worst run)",
            "false-flag samples",
            "unreliable samples",
            "pose error while isolated, worst run (mm / deg)",
            "re-admitted after (samples, max)",
        ])
    );
    for (g, s) in summary {
        let lat = if s.latencies.is_empty() {
            "-".into()
        } else {
            format!(
                "{} / {}",
                s.latencies[s.latencies.len() / 2],
                s.latencies[s.latencies.len() - 1]
            )
        };
        let re = if s.readmission.is_empty() {
            "-".into()
        } else if s.readmission.iter().any(Option::is_none) {
            format!(
                "never in {} of {}",
                s.readmission.iter().filter(|d| d.is_none()).count(),
                s.readmission.len()
            )
        } else {
            format!(
                "{}",
                s.readmission.iter().flatten().max().copied().unwrap_or(0)
            )
        };
        let _ = writeln!(
            o,
            "{}",
            table::row([
                g.label(),
                s.cases.to_string(),
                format!("{} / {}", s.detected, s.faults),
                lat,
                format!(
                    "{:.2}% / {:.2}%",
                    100.0 * s.agreement,
                    100.0 * s.min_agreement
                ),
                s.false_flags.to_string(),
                s.unreliable.to_string(),
                format!("{:.3} / {:.3}", s.max_pos, s.max_ang),
                re,
            ])
        );
    }
    o
}
