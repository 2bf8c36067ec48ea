//! `replay` and `sweep --data` run as the firmware is configured: every `Config` field as an
//! option, each checked by the core's setter (exit 2 naming the option), and the configuration
//! they ran with in a sidecar file beside the estimates; the estimate CSV does not change.

use std::path::{Path, PathBuf};

use cli_harness::Cli;
use estimator_core::ModelKind;
use firmware_sim::simulation::fit_blob;
use neck_io::ESTIMATE_HEADER;

const CLI: Cli = Cli {
    bin: env!("CARGO_BIN_EXE_firmware-sim"),
    name: "firmware-sim",
    tmp: env!("CARGO_TARGET_TMPDIR"),
    tag: "fs-config",
};

/// The repository's simulated recording (9 Hz, 540 rows) and a blob fitted on its
/// calibration, in a scratch directory.
fn setup(name: &str) -> (PathBuf, PathBuf, PathBuf) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../data/sim-recording");
    let calib = neck_io::Calibration::read(&root.join("calib.csv")).unwrap();
    let d = CLI.scratch(name);
    let models = d.join("models.bin");
    std::fs::write(&models, fit_blob(&calib, ModelKind::Quadratic, 0).unwrap()).unwrap();
    (d, models, root.join("stream.csv"))
}

/// The `value` of `key` in a sidecar's `[config]` table.
fn value(toml: &str, key: &str) -> String {
    let line = toml
        .lines()
        .find(|l| l.starts_with(&format!("{key} = ")))
        .unwrap_or_else(|| panic!("{key} in {toml}"));
    let v = line.split("value = ").nth(1).unwrap();
    v.split(',').next().unwrap().trim().to_string()
}

const OPTIONS: [(&str, &str, &str); 7] = [
    ("--stale-s", "2.5", "stale_s"),
    ("--readmit-s", "3", "readmit_s"),
    ("--moving-sensors", "5", "moving_sensors"),
    ("--moving-fraction", "0.01", "moving_fraction"),
    ("--readmit-ratio", "0.25", "readmit_ratio"),
    ("--range-margin", "0.5", "range_margin"),
    ("--threshold-scale", "2", "threshold_scale"),
];

#[test]
fn replay_takes_every_config_field_and_writes_what_it_ran_with_beside_the_estimates() {
    let (d, models, stream) = setup("replay");
    let out = d.join("estimates.csv");
    let mut args: Vec<&dyn AsRef<std::ffi::OsStr>> = vec![
        &"replay",
        &"--models",
        &models,
        &"--input",
        &stream,
        &"--output",
        &out,
        &"--rate",
        &"10",
    ];
    for (opt, v, _) in &OPTIONS {
        args.push(opt);
        args.push(v);
    }
    let (code, stderr) = CLI.run(&args);
    assert_eq!(code, Some(0), "{stderr}");
    let est = std::fs::read_to_string(&out).unwrap();
    assert_eq!(est.lines().next(), Some(ESTIMATE_HEADER));
    assert_eq!(est.lines().count(), 541);
    let toml = std::fs::read_to_string(d.join("estimates.csv.config.toml")).unwrap();
    for (_, v, key) in &OPTIONS {
        assert_eq!(
            value(&toml, key).parse::<f64>().unwrap(),
            v.parse::<f64>().unwrap(),
            "{key}: {toml}"
        );
    }
    // The rate sets the sample period; the durations in samples at it.
    assert_eq!(value(&toml, "sample_period_s"), "0.1");
    assert_eq!(value(&toml, "rate_hz"), "10.0");
    assert_eq!(value(&toml, "stale_samples"), "25");
    assert_eq!(value(&toml, "readmit_samples"), "30");
    assert!(toml.contains("unit = \"s\""), "{toml}");
    let bytes = std::fs::read(&models).unwrap();
    let crc = u32::from_le_bytes(bytes[bytes.len() - 4..].try_into().unwrap());
    assert!(toml.contains(&format!("crc32 = \"{crc:08x}\"")), "{toml}");
    assert!(
        toml.contains(&format!("path = \"{}\"", models.display())),
        "{toml}"
    );

    // The defaults given explicitly: the same estimates as none given, and the sidecar says so.
    let plain = d.join("plain.csv");
    let (code, stderr) = CLI.run(&[
        &"replay",
        &"--models",
        &models,
        &"--input",
        &stream,
        &"--output",
        &plain,
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let explicit = d.join("explicit.csv");
    let (code, stderr) = CLI.run(&[
        &"replay",
        &"--models",
        &models,
        &"--input",
        &stream,
        &"--output",
        &explicit,
        &"--stale-s",
        &"0.5",
        &"--readmit-s",
        &"1",
        &"--moving-sensors",
        &"3",
        &"--moving-fraction",
        &"0.01",
        &"--readmit-ratio",
        &"0.5",
        &"--range-margin",
        &"1",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(
        std::fs::read(&plain).unwrap(),
        std::fs::read(&explicit).unwrap()
    );
    let toml = std::fs::read_to_string(d.join("plain.csv.config.toml")).unwrap();
    assert_eq!(value(&toml, "stale_s"), "0.5");
    assert_eq!(value(&toml, "rate_hz"), "9.0", "from the stream's t");
    // The options of the first run (twice the thresholds, a tighter range, ...) changed
    // what came out.
    assert_ne!(std::fs::read(&plain).unwrap(), est.as_bytes());
}

#[test]
fn a_config_value_out_of_its_domain_exits_2_naming_the_option() {
    let (d, models, stream) = setup("bad");
    let out = d.join("e.csv");
    for (opt, bad) in [
        ("--stale-s", "0"),
        ("--stale-s", "nan"),
        ("--readmit-s", "-1"),
        ("--moving-sensors", "0"),
        ("--moving-sensors", "8"),
        ("--moving-sensors", "-2"),
        ("--moving-fraction", "-0.1"),
        ("--moving-fraction", "inf"),
        ("--readmit-ratio", "0"),
        ("--readmit-ratio", "1.5"),
        ("--range-margin", "-1"),
        ("--threshold-scale", "0"),
    ] {
        for cmd in ["replay", "sweep"] {
            let line = if cmd == "replay" {
                CLI.fails(&[
                    &"replay",
                    &"--models",
                    &models,
                    &"--input",
                    &stream,
                    &"--output",
                    &out,
                    &opt,
                    &bad,
                ])
            } else {
                CLI.fails(&[
                    &"sweep",
                    &"--models",
                    &models,
                    &"--data",
                    &stream,
                    &opt,
                    &bad,
                ])
            };
            assert!(line.contains(opt), "{cmd} {opt} {bad}: {line}");
        }
        assert!(!out.exists(), "{opt} {bad}: no estimates");
        assert!(!d.join("e.csv.config.toml").exists());
    }
}

#[test]
fn sweep_data_runs_as_configured_and_writes_its_configuration() {
    let (d, models, stream) = setup("sweep");
    let dir = d.join("sweep");
    let (code, stderr) = CLI.run(&[
        &"sweep",
        &"--models",
        &models,
        &"--data",
        &stream,
        &"--steps",
        &"1",
        &"--onsets",
        &"1",
        &"--stale-s",
        &"1.5",
        &"--moving-sensors",
        &"2",
        &"--out",
        &dir,
        &"--quiet",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(dir.join("sweep.csv").exists() && dir.join("sweep.md").exists());
    let toml = std::fs::read_to_string(dir.join("sweep.csv.config.toml")).unwrap();
    assert_eq!(value(&toml, "stale_s"), "1.5");
    assert_eq!(value(&toml, "stale_samples"), "14");
    assert_eq!(value(&toml, "moving_sensors"), "2");
    assert_eq!(value(&toml, "readmit_ratio"), "0.5");
    assert_eq!(value(&toml, "rate_hz"), "9.0");
    assert!(toml.contains("[blob]"), "{toml}");
}
