//! `fit` warns when the calibration has fewer poses than detection is measured with
//! (`host_trainer::sanity::DETECTION_ROWS`), naming the number to record,
//! and says nothing about it at that size.

use cli_harness::Cli;
use host_trainer::sanity::DETECTION_ROWS;
use neck_host::calibration::to_calibration;
use neck_sim::neck::Neck;
use neck_sim::trajectory::calibration_poses;

const CLI: Cli = Cli {
    bin: env!("CARGO_BIN_EXE_host-trainer"),
    name: "host-trainer",
    tmp: env!("CARGO_TARGET_TMPDIR"),
    tag: "ht-calibration-size",
};

/// `fit` on `rows` of a simulated calibration of `DETECTION_ROWS` poses: its stderr.
fn fit_stderr(name: &str, rows: usize) -> String {
    let d = CLI.scratch(name);
    let data = d.join("calib.csv");
    let mut neck = Neck::with_params(neck_sim::design::Design::Default.params(), 3);
    to_calibration(&calibration_poses(&mut neck, DETECTION_ROWS, 3), &data)
        .write(&data)
        .unwrap();
    let (code, stderr) = CLI.run(&[
        &"fit",
        &"--data",
        &data,
        &"--out",
        &d.join("models.bin"),
        &"--rows",
        &rows.to_string(),
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    stderr
}

fn size_warning(stderr: &str) -> Option<&str> {
    stderr
        .lines()
        .find(|l| l.starts_with("host-trainer: warning: ") && l.contains("calibration poses"))
}

#[test]
fn below_the_detection_size_fit_warns_with_the_number_to_record() {
    let n = DETECTION_ROWS - 1;
    let stderr = fit_stderr("below", n);
    let w = size_warning(&stderr).unwrap_or_else(|| panic!("no size warning: {stderr}"));
    assert!(
        w.starts_with(&format!("host-trainer: warning: {n} calibration poses: ")),
        "{w}"
    );
    assert!(
        w.contains(&format!("record at least {DETECTION_ROWS} static poses")),
        "{w}"
    );
    assert!(w.contains("docs/detection.md"), "says why: {w}");
}

#[test]
fn at_the_detection_size_fit_does_not_warn() {
    let stderr = fit_stderr("at", DETECTION_ROWS);
    assert_eq!(size_warning(&stderr), None, "{stderr}");
}
