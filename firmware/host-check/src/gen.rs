//! `host-check gen --sim DIR --models models.bin --out src/scenarios.rs`: builds the image's
//! scenarios from the simulator's streams (`firmware-sim simulate --out DIR`), choosing the
//! steps with a host run of the estimator, and writes them as Rust source.

use std::path::{Path, PathBuf};

use neck_io::{ReadOptions, StreamReader};

use crate::error::{Error, Result};
use crate::host::{property, run_scenario, Blob};

/// Arguments of `gen`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Directory of `firmware-sim simulate --out DIR` (nominal.csv, slack_l3.csv, …).
    #[arg(long)]
    sim: PathBuf,
    /// The model blob (models.bin).
    #[arg(long)]
    models: PathBuf,
    /// The Rust file to write (src/scenarios.rs).
    #[arg(long)]
    out: PathBuf,
}

/// Sample rate of the simulator's streams (`firmware-sim simulate`).
const RATE_HZ: usize = 300;
/// Readings before the measured step (not measured), so that the step runs in steady state.
const PREFIX: usize = 5;

// Which rows the scenarios measure. The fault onsets are those of firmware-sim's demo
// scenarios (`firmware-sim/src/scenario.rs`, `demo_scenarios`); each faulty row lies a second
// or more after the last onset it includes, so that the fault has been isolated (a frozen
// sensor shows only once the neck has moved) and the step is the steady cost of that case.

/// nominal.csv, all sensors healthy; also the base of `new_fault`, `nan_reading` and `worst`.
/// A steady-state row (t = 3.34 s) past the start-up transient: any such row would do, this one
/// keeps the figures comparable from commit to commit.
const NOMINAL_ROW: usize = 1001;
/// slack_l3.csv: l3 reads 0 from 4 s (row 1200); 5 s is one second later.
const SLACK_L3_ROW: usize = 5 * RATE_HZ;
/// Onset of the slack tendon in slack_l3.csv (4 s).
const SLACK_L3_ONSET_ROW: usize = 4 * RATE_HZ;
/// two_faults.csv: l2 = 0 from 3 s, l7 frozen from 6 s; 8 s is two seconds after the freeze.
const TWO_FAULTS_ROW: usize = 8 * RATE_HZ;
/// four_faults.csv at 8 s: l1 = 0 (3 s), l5 = NaN (5 s), l4 frozen (7 s); before l8 (9 s).
const THREE_FAULTS_ROW: usize = 8 * RATE_HZ;
/// four_faults.csv at 10 s: the three above and l8 = 0 (9 s), one second after the last onset.
const FOUR_FAULTS_ROW: usize = 10 * RATE_HZ;

/// A simulated stream: the readings of each row, read by neck-io's sensor stream reader (the
/// one CSV reader of the data contracts: BOM, quoting, comments; empty or `NA` is NaN).
pub fn read_stream(p: &Path) -> Result<Vec<[f32; 8]>> {
    let mut r = StreamReader::open(p, &ReadOptions::default())?;
    let mut rows = Vec::new();
    let mut readings = [0f32; 8];
    while r.next_row(&mut readings)?.is_some() {
        rows.push(readings);
    }
    if rows.is_empty() {
        return Err(Error::EmptyStream(p.to_path_buf()));
    }
    Ok(rows)
}

/// A stream and the file it came from.
struct Stream {
    path: PathBuf,
    rows: Vec<[f32; 8]>,
}

impl Stream {
    fn read(dir: &Path, name: &str) -> Result<Stream> {
        let path = dir.join(format!("{name}.csv"));
        let rows = read_stream(&path)?;
        Ok(Stream { path, rows })
    }

    /// Row `at`.
    fn row(&self, at: usize) -> Result<[f32; 8]> {
        self.rows
            .get(at)
            .copied()
            .ok_or_else(|| Error::StreamTooShort {
                path: self.path.clone(),
                row: at,
                rows: self.rows.len(),
            })
    }

    /// The `PREFIX` rows before `at`, and row `at`.
    fn window(&self, at: usize) -> Result<(Vec<[f32; 8]>, [f32; 8])> {
        let step = self.row(at)?;
        let prefix = self.rows.get(at.saturating_sub(PREFIX)..at).unwrap_or(&[]);
        Ok((prefix.to_vec(), step))
    }
}

/// One scenario of the image.
struct Gen {
    name: &'static str,
    what: String,
    prefix: Vec<[f32; 8]>,
    step: [f32; 8],
}

impl Gen {
    fn new(name: &'static str, what: String, (prefix, step): (Vec<[f32; 8]>, [f32; 8])) -> Gen {
        Gen {
            name,
            what,
            prefix,
            step,
        }
    }
}

/// Runs `gen`.
pub fn run(a: &Args) -> Result<()> {
    let blob = Blob::read(&a.models)?;
    let set = blob.model_set(&a.models)?;
    let h = set.header();
    let nominal = Stream::read(&a.sim, "nominal")?;
    let slack = Stream::read(&a.sim, "slack_l3")?;
    let two = Stream::read(&a.sim, "two_faults")?;
    let four = Stream::read(&a.sim, "four_faults")?;
    let t = NOMINAL_ROW as f64 / RATE_HZ as f64;
    let mut g = vec![
        Gen::new(
            "nominal",
            format!("nominal.csv row {NOMINAL_ROW} (t = {t:.2} s): all sensors healthy"),
            nominal.window(NOMINAL_ROW)?,
        ),
        Gen::new(
            "one_zero_fault",
            format!("slack_l3.csv row {SLACK_L3_ROW}: l3 reads 0 (slack tendon) since row {SLACK_L3_ONSET_ROW}"),
            slack.window(SLACK_L3_ROW)?,
        ),
    ];
    // A bias appears on l6 (as firmware-sim's `FaultMode::Bias`): valid but inconsistent, so the
    // search runs from stage 2 upward on this very step.
    let (p, mut s) = nominal.window(NOMINAL_ROW)?;
    let bias = 0.5 * (h.range_hi[5] - h.range_lo[5]);
    s[5] += bias;
    g.push(Gen::new(
        "new_fault",
        format!("nominal.csv row {NOMINAL_ROW} with a bias of {bias:.3} mm on l6 appearing on this step"),
        (p, s),
    ));
    g.push(Gen::new(
        "two_faults",
        format!("two_faults.csv row {TWO_FAULTS_ROW}: l2 reads 0 since 3 s, l7 frozen since 6 s"),
        two.window(TWO_FAULTS_ROW)?,
    ));
    g.push(Gen::new(
        "three_faults",
        format!("four_faults.csv row {THREE_FAULTS_ROW}: l1 = 0 since 3 s, l5 = NaN since 5 s, l4 frozen since 7 s"),
        four.window(THREE_FAULTS_ROW)?,
    ));
    g.push(Gen::new(
        "four_faults",
        format!("four_faults.csv row {FOUR_FAULTS_ROW}: as three_faults, and l8 = 0 since 9 s"),
        four.window(FOUR_FAULTS_ROW)?,
    ));
    let (p, mut s) = nominal.window(NOMINAL_ROW)?;
    s[4] = f32::NAN;
    g.push(Gen::new(
        "nan_reading",
        format!("nominal.csv row {NOMINAL_ROW} with l5 = NaN on this step (as FaultMode::Nan)"),
        (p, s),
    ));
    // The search over all stages, as long as it takes: the same reading on consecutive steps,
    // each step searching one stage more (detector::MAX_DEEPER_STAGES).
    let (step, what) = worst_case(&set, nominal.row(NOMINAL_ROW)?)?;
    for (k, &name) in WORST.iter().enumerate() {
        let what = format!("{what}; step {} of the search", k + 1);
        g.push(Gen::new(name, what, (vec![step; k], step)));
    }

    for sc in &g {
        let (before, e) = run_scenario(&set, &sc.prefix, &sc.step);
        property(sc.name, before.as_ref(), &e)?;
        println!(
            "{:<15} status {:<10} stage {} faulty {:#04x} evaluations {:>3}  ({})",
            sc.name,
            qemu_protocol::status_word(e.status),
            e.stage,
            e.faulty,
            e.evaluations,
            sc.what
        );
    }
    neck_io::write_file(&a.out, render(&g).as_bytes(), &[&a.models])?;
    println!("wrote {} ({} scenarios)", a.out.display(), g.len());
    Ok(())
}

/// The worst-case scenarios: one reading, repeated, on the first two steps of a staged search
/// (stage 3, then 4, beside the 28 stage-2 models on every step; stage 5, if reached, has the
/// fewest multiply-adds).
const WORST: [&str; 2] = ["worst", "worst_next"];

/// Worst case: the first steps after power-up with sensors biased inside their valid range,
/// the bias whose search evaluates the most models over the steps of [`WORST`] (one stage
/// beyond stage 2 per step: the most when stage 3 has nothing consistent and the influence
/// test stays below the level at which it ends the search).
fn worst_case(set: &estimator_core::ModelSet<'_>, base: [f32; 8]) -> Result<([f32; 8], String)> {
    let h = set.header();
    // Patterns: a few by hand, then deterministic pseudo-random ones (signs and weights).
    let mut patterns = vec![
        [1.0f32, -1.0, 1.0, -1.0, 1.0, 0.0, 0.0, 0.0],
        [1.0, 1.0, -1.0, -1.0, 1.0, -1.0, 0.0, 0.0],
        [1.0, -1.0, 1.0, -1.0, 1.0, -1.0, 1.0, -1.0],
    ];
    let mut x: u32 = 0x2545_f491;
    for _ in 0..200 {
        let mut p = [0.0f32; 8];
        for v in p.iter_mut() {
            x ^= x << 13;
            x ^= x >> 17;
            x ^= x << 5;
            *v = (x % 2001) as f32 / 1000.0 - 1.0;
        }
        patterns.push(p);
    }
    let mut worst: Option<([f32; 8], f32, [f32; 8], u16)> = None;
    for k in 1..=50 {
        let frac = 0.02 * k as f32;
        for &pattern in &patterns {
            let mut s = base;
            for (i, v) in s.iter_mut().enumerate() {
                *v += pattern[i] * frac * (h.range_hi[i] - h.range_lo[i]);
            }
            // The models of the whole search, over the steps it takes.
            let mut est = estimator_core::Estimator::new(set);
            let evaluations = (0..WORST.len()).map(|_| est.step(&s).evaluations).sum();
            if worst.as_ref().is_none_or(|w| evaluations > w.3) {
                worst = Some((s, frac, pattern, evaluations));
            }
        }
    }
    let (s, frac, pattern, evaluations) = worst.ok_or(Error::NoWorstCase)?;
    let pattern = pattern.map(|v| format!("{v:.2}")).join(", ");
    Ok((s, format!("nominal.csv row {NOMINAL_ROW}, from power-up, sensors offset by {frac:.2} × ({pattern}) of their calibrated range: the most models over {} steps of any offset tried ({evaluations})", WORST.len())))
}

/// The scenarios as the source of `src/scenarios.rs`.
fn render(g: &[Gen]) -> String {
    let f = |x: f32| {
        if x.is_nan() {
            "f32::NAN".to_string()
        } else {
            format!("{x:?}")
        }
    };
    let row = |r: &[f32; 8]| format!("[{}]", r.map(f).join(", "));
    let mut s = String::new();
    s.push_str("//! The image's scenarios: simulated readings (`firmware-sim simulate`), chosen and checked\n");
    s.push_str("//! with a host run of the estimator. Generated by `firmware/qemu/regen.sh`; do not edit.\n\n");
    s.push_str("/// One measured step: a fresh estimator, `prefix` (not measured), then `step`.\n");
    s.push_str("pub struct Scenario {\n    /// Name printed by the image.\n    pub name: &'static str,\n    /// Where the readings come from.\n    pub what: &'static str,\n    /// Steps before the measured one.\n    pub prefix: &'static [[f32; 8]],\n    /// The measured step's readings (mm; NaN allowed).\n    pub step: [f32; 8],\n}\n\n");
    // A prefix that several scenarios share (the same rows of the same stream) is written
    // once, as a constant named after the first scenario that reads it.
    let bits = |p: &[[f32; 8]]| -> Vec<u32> { p.iter().flatten().map(|v| v.to_bits()).collect() };
    let mut shared: Vec<(String, Vec<u32>)> = Vec::new();
    for sc in g {
        let b = bits(&sc.prefix);
        let uses = g.iter().filter(|o| bits(&o.prefix) == b).count();
        if !b.is_empty() && uses > 1 && !shared.iter().any(|(_, p)| *p == b) {
            let name = format!("PREFIX_{}", sc.name.to_uppercase());
            s.push_str(&format!(
                "/// The steps before the measured one of every scenario that starts as `{}`.\n#[rustfmt::skip]\nconst {name}: &[[f32; 8]] = &[\n",
                sc.name
            ));
            for r in &sc.prefix {
                s.push_str(&format!("    {},\n", row(r)));
            }
            s.push_str("];\n\n");
            shared.push((name, b));
        }
    }
    s.push_str(&format!("/// The scenarios, in the order the image runs them.\npub const SCENARIOS: [Scenario; {}] = [\n", g.len()));
    for sc in g {
        s.push_str(&format!(
            "    Scenario {{\n        name: {:?},\n        what: {:?},\n",
            sc.name, sc.what
        ));
        let b = bits(&sc.prefix);
        if let Some((name, _)) = shared.iter().find(|(_, p)| *p == b) {
            s.push_str(&format!("        prefix: {name},\n"));
        } else {
            s.push_str("        prefix: &[\n");
            for r in &sc.prefix {
                s.push_str(&format!("            {},\n", row(r)));
            }
            s.push_str("        ],\n");
        }
        s.push_str(&format!("        step: {},\n    }},\n", row(&sc.step)));
    }
    s.push_str("];\n");
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn temp_csv(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("host-check-test-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join(name);
        std::fs::write(&p, text).unwrap();
        p
    }

    #[test]
    fn stream_with_bom_quotes_comments_and_missing_cells() {
        let p = temp_csv(
            "spreadsheet.csv",
            "\u{feff}t,note,l1,l2,l3,l4,l5,l6,l7,l8\r\n\
             # exported from a spreadsheet\r\n\
             0.0,\"a, quoted note\",1,2,3,4,5,6,7,8\r\n\
             \r\n\
             0.01,x, 1.5 ,NA,,4,5,6,7,NaN\r\n",
        );
        let rows = read_stream(&p).unwrap();
        assert_eq!(rows.len(), 2);
        assert_eq!(rows[0], [1.0, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0]);
        assert_eq!(rows[1][0], 1.5);
        assert!(rows[1][1].is_nan() && rows[1][2].is_nan() && rows[1][7].is_nan());
        assert_eq!(rows[1][3..7], [4.0, 5.0, 6.0, 7.0]);
    }

    #[test]
    fn stream_errors_name_file_row_and_column() {
        let p = temp_csv(
            "bad.csv",
            "l1,l2,l3,l4,l5,l6,l7,l8\n1,2,3,4,5,6,7,8\n1,2,x,4,5,6,7,8\n",
        );
        let e = read_stream(&p).unwrap_err().to_string();
        assert!(
            e.contains("bad.csv") && e.contains("row 3") && e.contains("column l3"),
            "{e}"
        );
        let p = temp_csv("no_l8.csv", "l1,l2,l3,l4,l5,l6,l7\n1,2,3,4,5,6,7\n");
        let e = read_stream(&p).unwrap_err().to_string();
        assert!(e.contains("no_l8.csv") && e.contains("l8"), "{e}");
        let p = temp_csv("header_only.csv", "l1,l2,l3,l4,l5,l6,l7,l8\n");
        let e = read_stream(&p).unwrap_err().to_string();
        assert!(e.contains("no data rows"), "{e}");
    }

    #[test]
    fn rows_are_the_documented_times() {
        // The `what` texts of src/scenarios.rs name these rows.
        assert_eq!(
            [
                SLACK_L3_ONSET_ROW,
                SLACK_L3_ROW,
                TWO_FAULTS_ROW,
                THREE_FAULTS_ROW,
                FOUR_FAULTS_ROW
            ],
            [1200, 1500, 2400, 2400, 3000]
        );
        let s = Stream {
            path: "x.csv".into(),
            rows: (0..8).map(|i| [i as f32; 8]).collect(),
        };
        let (p, step) = s.window(6).unwrap();
        assert_eq!((p.len(), p[0][0], step[0]), (PREFIX, 1.0, 6.0));
        assert_eq!(s.window(2).unwrap().0.len(), 2);
        let e = s.window(8).unwrap_err().to_string();
        assert_eq!(e, "x.csv: no row 8 (the stream has 8)");
    }
}
