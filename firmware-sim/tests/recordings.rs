//! The recordings in `data/`: a real joint read by 10-bit converter boards (three channel
//! choices, `data/joint-capsule/README.md`) and a simulated sensor board, each fitted on its
//! own calibration at the defaults and replayed as the firmware would run it.
//!
//! GIVEN the clean part of a recording, THEN no sensor is ever flagged (not faulty, not
//! invalid, not stale): channels resting on a plateau below full scale are left out of the
//! pose, channels holding still while the others flicker are not stuck. AND `sweep --data`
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

/// A blob fitted on the recording's calibration and the path of its clean stream.
fn setup(rec: &str) -> (PathBuf, PathBuf, PathBuf) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("../data")
        .join(rec);
    let calib = neck_io::Calibration::read(&root.join("calib.csv")).unwrap();
    let d = CLI.scratch(&rec.replace('/', "-"));
    let models = d.join("models.bin");
    std::fs::write(&models, fit_blob(&calib, ModelKind::Quadratic, 0).unwrap()).unwrap();
    (d, models, root.join("stream.csv"))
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
        let (d, models, stream) = setup(rec);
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
        let status = column(&csv, "status");
        let nominal = status.iter().filter(|s| *s == "nominal").count();
        // Most of the stream is a trusted pose; the rest says why not (`unreliable`, with the
        // channels out of calibration in `saturated_mask`).
        assert!(
            nominal * 4 >= status.len() * 3,
            "{rec}: {nominal} of {} nominal",
            status.len()
        );
    }
}

#[test]
fn steps_injected_into_a_recording_are_found() {
    for rec in RECORDINGS {
        let (d, models, stream) = setup(rec);
        let dir = d.join("sweep");
        let (code, stderr) = CLI.run(&[
            &"sweep",
            &"--models",
            &models,
            &"--data",
            &stream,
            &"--steps",
            &"3",
            &"--out",
            &dir,
            &"--quiet",
        ]);
        assert_eq!(code, Some(0), "{rec}: {stderr}");
        let md = std::fs::read_to_string(dir.join("sweep.md")).unwrap();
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
