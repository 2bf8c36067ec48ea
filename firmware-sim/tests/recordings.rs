//! The recordings in `data/`: a real joint read by 10-bit converter boards (three channel
//! choices, `data/joint-capsule/README.md`) and a simulated sensor board, each fitted on its
//! own calibration at the defaults and replayed as the firmware would run it.
//!
//! GIVEN the clean part of a recording, THEN no sensor is ever flagged (not faulty, not
//! invalid, not stale): channels resting on a plateau below full scale are left out of the
//! pose, channels holding still while the others flicker are not stuck, and the pose is
//! trusted wherever more than four channels are off their plateau. AND `sweep --data`
//! still finds steps injected into it.

use std::path::{Path, PathBuf};

use cli_harness::Cli;
use estimator_core::ModelKind;
use firmware_sim::simulation::fit_blob;

const CLI: Cli = Cli {
    bin: env!("CARGO_BIN_EXE_firmware-sim"),
    name: "firmware-sim",
    tmp: env!("CARGO_TARGET_TMPDIR"),
    tag: "fs-recordings",
};

const RECORDINGS: [&str; 4] = [
    "joint-capsule/choice-a",
    "joint-capsule/choice-b",
    "joint-capsule/choice-c",
    "sim-recording",
];

/// A scratch directory of its own for `test` (the tests run in parallel), a blob fitted on the
/// recording's calibration in it, and the path of the recording's clean stream.
fn setup(rec: &str, test: &str) -> (PathBuf, PathBuf, PathBuf) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data")
        .join(rec);
    let calib = neck_io::Calibration::read(&root.join("calib.csv")).unwrap();
    let d = CLI.scratch(&format!("{test}-{}", rec.replace('/', "-")));
    let models = d.join("models.bin");
    std::fs::write(&models, fit_blob(&calib, ModelKind::Quadratic, 0).unwrap()).unwrap();
    (d, models, root.join("stream.csv"))
}

/// `sweep --models MODELS --data STREAM --out DIR --quiet` with `extra` options, which must
/// succeed; the sweep.md it wrote.
fn sweep(rec: &str, models: &Path, stream: &Path, dir: &Path, extra: &[&str]) -> String {
    let mut args: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![
        &"sweep",
        &"--models",
        &models,
        &"--data",
        &stream,
        &"--out",
        &dir,
        &"--quiet",
    ];
    for a in extra {
        args.push(a);
    }
    let (code, stderr) = CLI.run(&args);
    assert_eq!(code, Some(0), "{rec}: {stderr}");
    std::fs::read_to_string(dir.join("sweep.md")).unwrap()
}

/// The integer value of `col` in every row of an estimate CSV.
fn column(csv: &str, col: &str) -> Vec<String> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let i = header.iter().position(|h| *h == col).unwrap();
    lines
        .map(|l| l.split(',').nth(i).unwrap().to_string())
        .collect()
}

#[test]
fn a_clean_recording_flags_no_sensor() {
    for rec in RECORDINGS {
        let (d, models, stream) = setup(rec, "clean");
        let out = d.join("estimates.csv");
        let (code, stderr) = CLI.run(&[
            &"replay",
            &"--models",
            &models,
            &"--input",
            &stream,
            &"--output",
            &out,
            &"--quiet",
        ]);
        assert_eq!(code, Some(0), "{rec}: {stderr}");
        let csv = std::fs::read_to_string(&out).unwrap();
        for col in ["faulty_mask", "invalid_mask", "stale_mask"] {
            let flagged = column(&csv, col).iter().filter(|v| *v != "0").count();
            assert_eq!(flagged, 0, "{rec}: {flagged} samples with a {col}");
        }
        // A trusted pose on every sample, except where four or more channels rest on their
        // plateau at once (`saturated_mask`): the four or fewer left cannot check a pose.
        let status = column(&csv, "status");
        let saturated = column(&csv, "saturated_mask");
        for (i, (s, m)) in status.iter().zip(&saturated).enumerate() {
            let resting = m.parse::<u8>().unwrap().count_ones();
            assert!(
                s == "nominal" || resting >= 4,
                "{rec}: sample {i} {s} with {resting} channels on their plateau"
            );
        }
    }
}

#[test]
fn steps_injected_into_a_recording_are_found() {
    for rec in RECORDINGS {
        let (d, models, stream) = setup(rec, "steps");
        let md = sweep(rec, &models, &stream, &d.join("sweep"), &["--steps", "3"]);
        let row = md
            .lines()
            .find(|l| l.starts_with("| step 3 sd |"))
            .unwrap_or_else(|| panic!("{rec}: no step row in\n{md}"));
        let cells: Vec<&str> = row.split('|').map(str::trim).collect();
        let (cases, within_1_5_s): (usize, usize) =
            (cells[2].parse().unwrap(), cells[5].parse().unwrap());
        assert!(
            cases > 0 && within_1_5_s > 0,
            "{rec}: no 3 sd step isolated within 1.5 s\n{row}"
        );
    }
}

/// The smallest step size isolated exactly within 0.5 s in 90 % of its due cases on `sensor`,
/// at that size and every larger one, from sweep.csv (the rule the verdict states).
fn reliable_step(csv: &str, sensor: &str, rate_hz: f64) -> Option<f64> {
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = |c: &str| header.iter().position(|h| *h == c).unwrap();
    let (s, k, z, lat, due) = (
        col("sensor"),
        col("case"),
        col("size"),
        col("latency_samples"),
        col("due_samples"),
    );
    // Per size: (isolated within 0.5 s, due).
    let mut sizes: Vec<(f64, usize, usize)> = Vec::new();
    for l in lines {
        let c: Vec<&str> = l.split(',').collect();
        if c[s] != sensor || c[k] != "step" || c[due].is_empty() {
            continue;
        }
        let size: f64 = c[z].parse::<f64>().unwrap().abs();
        let fast = c[lat]
            .parse::<f64>()
            .is_ok_and(|l| l <= (0.5 * rate_hz).floor());
        match sizes.iter_mut().find(|e| e.0 == size) {
            Some(e) => {
                e.1 += usize::from(fast);
                e.2 += 1;
            }
            None => sizes.push((size, usize::from(fast), 1)),
        }
    }
    sizes.sort_by(|a, b| b.0.total_cmp(&a.0));
    sizes
        .iter()
        .take_while(|(_, k, n)| *k as f64 >= 0.9 * *n as f64)
        .last()
        .map(|e| e.0)
}

#[test]
fn the_sweep_of_a_recording_ends_with_a_verdict_per_sensor() {
    // GIVEN a recording fitted on its 200 calibration poses, and one fitted on 40 of them,
    // WHEN `sweep --data` runs, THEN sweep.md ends with a row per sensor whose smallest
    // reliably isolated step is what sweep.csv's cases give by the rule it states, with the
    // layout's minimal detectable bias and a piece of advice; with 40 poses the advice is to
    // record 200.
    for (rec, rows) in [
        ("sim-recording", None),
        ("joint-capsule/choice-a", None),
        ("sim-recording", Some(40)),
    ] {
        let (d, mut models, stream) = setup(rec, &format!("verdict-{}", rows.unwrap_or(200)));
        if let Some(n) = rows {
            let root = Path::new(env!("CARGO_MANIFEST_DIR"))
                .join("../data")
                .join(rec);
            let text = std::fs::read_to_string(root.join("calib.csv")).unwrap();
            let few: String = text.lines().take(n + 1).map(|l| format!("{l}\n")).collect();
            let calib_path = d.join("few.csv");
            std::fs::write(&calib_path, few).unwrap();
            let calib = neck_io::Calibration::read(&calib_path).unwrap();
            models = d.join("few.bin");
            std::fs::write(&models, fit_blob(&calib, ModelKind::Quadratic, 0).unwrap()).unwrap();
        }
        let dir = d.join(format!("verdict-{}", rows.unwrap_or(200)));
        let md = sweep(rec, &models, &stream, &dir, &[]);
        let csv = std::fs::read_to_string(dir.join("sweep.csv")).unwrap();
        let rate: f64 = md
            .split(" Hz through")
            .next()
            .and_then(|h| h.rsplit(' ').next())
            .unwrap()
            .parse()
            .unwrap();
        let verdict = md
            .split("## Verdict per sensor")
            .nth(1)
            .unwrap_or_else(|| panic!("{rec}: no verdict in\n{md}"));
        let rows_of: Vec<Vec<&str>> = verdict
            .lines()
            .filter(|l| l.starts_with("| l"))
            .map(|l| l.split('|').map(str::trim).collect())
            .collect();
        assert_eq!(rows_of.len(), 8, "{rec}: a row per sensor\n{verdict}");
        for cells in &rows_of {
            let sensor = cells[1];
            let expected = reliable_step(&csv, sensor, rate)
                .map_or("none swept".to_string(), |s| format!("{s} sd"));
            assert_eq!(cells[2], expected, "{rec} {sensor}: {cells:?}");
            assert!(
                cells[7].ends_with(" sd") || cells[7] == "undetectable",
                "{cells:?}"
            );
            assert!(
                !cells[8].is_empty() && cells[8] != "-",
                "{rec} {sensor}: no advice"
            );
            assert_eq!(
                cells[8].contains("record 200 calibration poses"),
                rows.is_some(),
                "{rec} {sensor}: {}",
                cells[8]
            );
        }
    }
}
