//! Golden replay: a fixed simulated stream with faults (tests/golden/stream.csv) replayed
//! through the core with a fixed blob (tests/golden/models.bin) must give the committed
//! estimate CSV (tests/golden/estimates.csv), as PX4 diffs its replays in CI. A functional
//! change of the core shows up here as a diff, and is regenerated on purpose:
//!
//! ```text
//! GOLDEN_REGEN=1 cargo test --release -p neck-pose-tests --test golden     # estimates only
//! GOLDEN_REGEN=all cargo test --release -p neck-pose-tests --test golden   # + stream and blob
//! ```
//! `GOLDEN_REGEN=1` keeps the stream and the blob (a change of the detector or estimator);
//! `all` simulates the stream and fits the blob again (a change of the simulator, the trainer
//! or the blob format).
//!
//! Tolerance: a numeric cell may differ by at most `ABS_TOL + REL_TOL·|expected|` (the CSV
//! carries 4 decimals: this absorbs last-digit rounding from reordered float arithmetic);
//! everything else (header, row count, masks, stage, status words) must be identical. Masks,
//! stages and counts are integers, so any change of a decision is a failure.

use std::path::{Path, PathBuf};

use estimator_core::{Config, ModelKind, ModelSet};
use firmware_sim::replay::replay_file;
use firmware_sim::simulation::{fit_blob, simulate, split};
use firmware_sim::stream::Stream;
use neck_host::calibration::to_calibration;
use neck_host::BlobBuf;
use neck_sim::faults::{Fault, FaultMode};

/// Absolute tolerance of a numeric cell (mm, deg, or a ratio).
const ABS_TOL: f64 = 1e-3;
/// Relative tolerance of a numeric cell.
const REL_TOL: f64 = 1e-4;
/// Seed of the golden neck, its calibration and its noise.
const SEED: u64 = 21;
/// Stream length (s) at 300 Hz.
const SECONDS: f64 = 8.0;

fn dir() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("golden")
}

/// The faults of the golden stream: a slack tendon that recovers (re-admission), a frozen
/// extra sensor, a NaN burst and a second slack tendon while l6 is still frozen.
fn faults() -> Vec<Fault> {
    vec![
        Fault {
            end: Some(3.5),
            ..Fault::new(2, FaultMode::Zero, 1.5)
        },
        Fault::new(5, FaultMode::Freeze, 2.5),
        Fault {
            end: Some(5.2),
            ..Fault::new(7, FaultMode::Nan, 5.0)
        },
        Fault::new(0, FaultMode::Zero, 6.5),
    ]
}

/// Simulates the stream and fits the blob again (GOLDEN_REGEN=all).
fn regenerate_inputs() {
    let sim = simulate(SEED, 60, SECONDS);
    let calib = to_calibration(&sim.calib, Path::new("calib.csv"));
    let (train, _) = split(&calib, 20, SEED);
    let blob = fit_blob(&train, ModelKind::Quadratic, SEED).expect("fit");
    std::fs::write(dir().join("models.bin"), blob).expect("write models.bin");
    Stream::from_samples(&sim.trajectory, &faults(), &sim.neck.units(), SEED)
        .write(&dir().join("stream.csv"))
        .expect("write stream.csv");
}

/// Replays the golden stream with the golden blob, as `firmware-sim replay` does.
fn replay_to(out: &Path) {
    let buf = BlobBuf::read(&dir().join("models.bin")).expect("tests/golden/models.bin");
    let set = ModelSet::from_bytes(buf.bytes()).unwrap_or_else(|e| {
        panic!("tests/golden/models.bin: {e}; regenerate with GOLDEN_REGEN=all (see tests/tests/golden.rs)")
    });
    replay_file(
        &set,
        Config::default(),
        None,
        &dir().join("stream.csv"),
        out,
        |_, _| {},
    )
    .expect("replay");
}

/// The first difference beyond the tolerance, as a message.
fn first_difference(expected: &str, actual: &str) -> Option<String> {
    let (mut e, mut a) = (expected.lines(), actual.lines());
    let header = e.next().unwrap_or_default();
    let got_header = a.next().unwrap_or_default();
    if header != got_header {
        return Some(format!(
            "header differs:\n  expected {header}\n  actual   {got_header}"
        ));
    }
    let names: Vec<&str> = header.split(',').collect();
    let mut line = 1;
    loop {
        line += 1;
        let (er, ar) = match (e.next(), a.next()) {
            (None, None) => return None,
            (Some(_), None) | (None, Some(_)) => {
                return Some(format!(
                    "row count differs: expected {} data rows, actual {}",
                    expected.lines().count() - 1,
                    actual.lines().count() - 1
                ))
            }
            (Some(er), Some(ar)) => (er, ar),
        };
        let (ec, ac): (Vec<&str>, Vec<&str>) = (er.split(',').collect(), ar.split(',').collect());
        if ec.len() != ac.len() {
            return Some(format!(
                "line {line}: {} cells, expected {}",
                ac.len(),
                ec.len()
            ));
        }
        for (k, (x, y)) in ec.iter().zip(&ac).enumerate() {
            let same = match (x.parse::<f64>(), y.parse::<f64>()) {
                (Ok(x), Ok(y)) => (x - y).abs() <= ABS_TOL + REL_TOL * x.abs() || x == y,
                _ => x == y,
            };
            if !same {
                let t = ec.first().copied().unwrap_or("?");
                return Some(format!(
                    "line {line} (sample {}, t = {t}), column {}: expected {x}, actual {y}\n  expected row: {er}\n  actual row:   {ar}",
                    line - 2,
                    names.get(k).copied().unwrap_or("?")
                ));
            }
        }
    }
}

#[test]
fn golden_replay_matches_the_committed_estimates() {
    let regen = std::env::var("GOLDEN_REGEN").unwrap_or_default();
    if regen == "all" {
        regenerate_inputs();
    }
    let golden = dir().join("estimates.csv");
    if !regen.is_empty() {
        replay_to(&golden);
        eprintln!("regenerated {} (GOLDEN_REGEN={regen})", golden.display());
        return;
    }
    let out = Path::new(env!("CARGO_TARGET_TMPDIR")).join("golden-estimates.csv");
    replay_to(&out);
    let expected = std::fs::read_to_string(&golden).expect("tests/golden/estimates.csv");
    let actual = std::fs::read_to_string(&out).expect("replay output");
    if let Some(diff) = first_difference(&expected, &actual) {
        panic!(
            "golden replay differs from tests/golden/estimates.csv (tolerance {ABS_TOL} + {REL_TOL}·|x|):\n{diff}\n\
             actual output: {}\n\
             if the change is intended: GOLDEN_REGEN=1 cargo test --release -p neck-pose-tests --test golden",
            out.display()
        );
    }
}

#[test]
fn the_golden_stream_exercises_the_fault_paths() {
    // The committed expectation is worth something only if it covers faults, isolation and
    // re-admission: guard the inputs against a regeneration that loses them.
    let expected = std::fs::read_to_string(dir().join("estimates.csv")).expect("estimates.csv");
    let rows: Vec<Vec<&str>> = expected
        .lines()
        .skip(1)
        .map(|l| l.split(',').collect())
        .collect();
    assert!(rows.len() >= 2000, "{} rows", rows.len());
    let masks: std::collections::BTreeSet<&str> = rows.iter().map(|r| r[7]).collect();
    let statuses: std::collections::BTreeSet<&str> = rows.iter().map(|r| r[9]).collect();
    assert!(
        statuses.contains("nominal") && statuses.contains("degraded"),
        "{statuses:?}"
    );
    assert!(
        masks.len() >= 4,
        "several fault masks over the stream: {masks:?}"
    );
    assert_eq!(rows[0][7], "0", "starts nominal");
}

#[test]
fn the_comparison_reports_the_first_differing_row_and_column() {
    let e = "t,x_mm,status\n0.0,1.0000,nominal\n0.1,2.0000,nominal\n";
    assert_eq!(first_difference(e, e), None);
    assert_eq!(
        first_difference(e, "t,x_mm,status\n0.0,1.0004,nominal\n0.1,2.0000,nominal\n"),
        None
    );
    let d = first_difference(e, "t,x_mm,status\n0.0,1.0000,nominal\n0.1,2.0100,nominal\n").unwrap();
    assert!(
        d.starts_with("line 3 (sample 1, t = 0.1), column x_mm: expected 2.0000, actual 2.0100"),
        "{d}"
    );
    let d = first_difference(
        e,
        "t,x_mm,status\n0.0,1.0000,degraded\n0.1,2.0000,nominal\n",
    )
    .unwrap();
    assert!(d.contains("column status"), "{d}");
    assert!(first_difference(e, "t,x_mm,status\n0.0,1.0000,nominal\n")
        .unwrap()
        .contains("row count"));
}
