//! Malformed-input corpus of the `host-trainer` binary: every case gets one clear line on
//! stderr naming the file (and row and column where they apply), exit code 2, and no panic.
//! The valid base is `tests/data/calib30.csv`: 30 static poses of the simulated neck.

use cli_harness::write;
use cli_harness::{edit_lines, Cli};
use std::path::{Path, PathBuf};
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_host-trainer");
const CLI: Cli = Cli {
    bin: BIN,
    name: "host-trainer",
    tmp: env!("CARGO_TARGET_TMPDIR"),
    tag: "ht-corpus",
};

fn base() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/calib30.csv"))
        .expect("tests/data/calib30.csv")
}

/// `fit` on a calibration file with contents `csv`: the error line.
fn fit_fails(name: &str, csv: impl AsRef<[u8]>) -> (PathBuf, String) {
    let d = CLI.scratch(name);
    let data = write(&d, "calib.csv", csv);
    let msg = CLI.fails(&[&"fit", &"--data", &data, &"--out", &d.join("models.bin")]);
    assert!(
        msg.contains(&data.display().to_string()),
        "names the file: {msg}"
    );
    assert!(!d.join("models.bin").exists(), "no blob written on error");
    (data, msg)
}

fn lines_with(f: impl Fn(usize, &str) -> String) -> String {
    edit_lines(&base(), f)
}

#[test]
fn empty_file() {
    let (_, msg) = fit_fails("empty", "");
    assert!(msg.contains("empty file"), "{msg}");
}

#[test]
fn header_only() {
    let header = base().lines().next().unwrap().to_string() + "\n";
    let (_, msg) = fit_fails("header", header);
    assert!(msg.contains("no data rows"), "{msg}");
}

#[test]
fn missing_l3() {
    let (_, msg) = fit_fails(
        "missing",
        lines_with(|n, l| {
            if n == 1 {
                l.replace("l3,", "l33,")
            } else {
                l.into()
            }
        }),
    );
    assert!(
        msg.contains("row 1, column l3: missing required column"),
        "{msg}"
    );
}

#[test]
fn duplicated_column() {
    let (_, msg) = fit_fails(
        "dup",
        lines_with(|n, l| {
            if n == 1 {
                l.replace("l5,", "l3,")
            } else {
                l.into()
            }
        }),
    );
    assert!(
        msg.contains("row 1, column l3: column appears more than once"),
        "{msg}"
    );
}

/// Replaces cell `col` (0-based) of file line `row`.
fn with_cell(row: usize, col: usize, v: &str) -> String {
    cli_harness::with_cell(&base(), row, col, v)
}

#[test]
fn non_numeric_cell() {
    let (_, msg) = fit_fails("nonnum", with_cell(5, 1, "abc"));
    assert!(
        msg.contains("row 5, column l2: not a number: \"abc\""),
        "{msg}"
    );
}

#[test]
fn nan_in_a_calibration_row() {
    let (_, msg) = fit_fails("nan", with_cell(7, 2, "NaN"));
    assert!(
        msg.contains("row 7, column l3: NaN is not allowed"),
        "{msg}"
    );
    let (_, msg) = fit_fails("nan_pose", with_cell(12, 10, "nan"));
    assert!(
        msg.contains("row 12, column z_mm: NaN is not allowed"),
        "{msg}"
    );
}

#[test]
fn infinite_value_in_a_calibration_row() {
    let (_, msg) = fit_fails("inf", with_cell(9, 13, "-inf"));
    assert!(msg.contains("row 9, column rz_deg: infinite"), "{msg}");
}

#[test]
fn too_few_rows() {
    let few: String = base()
        .lines()
        .take(3)
        .map(|l| l.to_string() + "\n")
        .collect();
    let (_, msg) = fit_fails("few", few);
    assert!(msg.contains("2 calibration rows"), "{msg}");
    // --rows beyond the file.
    let d = CLI.scratch("rows");
    let data = write(&d, "calib.csv", base());
    let msg = CLI.fails(&[
        &"fit",
        &"--data",
        &data,
        &"--out",
        &d.join("m.bin"),
        &"--rows",
        &"31",
    ]);
    assert!(
        msg.contains("--train-rows 31") && msg.contains("30 rows"),
        "{msg}"
    );
}

#[test]
fn ragged_rows() {
    let (_, msg) = fit_fails(
        "ragged",
        lines_with(|n, l| {
            if n == 9 {
                l.rsplit_once(',').unwrap().0.into()
            } else {
                l.into()
            }
        }),
    );
    assert!(
        msg.contains("row 9: has 13 cells, the header has 14"),
        "{msg}"
    );
    let (_, msg) = fit_fails(
        "ragged_long",
        lines_with(|n, l| if n == 4 { format!("{l},1") } else { l.into() }),
    );
    assert!(msg.contains("row 4: has 15 cells"), "{msg}");
}

#[test]
fn a_single_line_of_tens_of_megabytes() {
    // One 32 MB cell in an otherwise valid row: reported with a short excerpt.
    let huge = "7".repeat(32 << 20) + "x";
    let (_, msg) = fit_fails("huge_cell", with_cell(3, 0, &huge));
    assert!(
        msg.contains("row 3, column l1: not a number: \"7777"),
        "{msg}"
    );
    // A 32 MB line without separators.
    let header = base().lines().next().unwrap().to_string();
    let (_, msg) = fit_fails("huge_line", format!("{header}\n{}\n", "1".repeat(32 << 20)));
    assert!(msg.contains("row 2: has 1 cells"), "{msg}");
}

#[test]
fn non_utf8_bytes() {
    let mut b = base().into_bytes();
    let at = b
        .iter()
        .enumerate()
        .filter(|(_, &c)| c == b'\n')
        .nth(3)
        .unwrap()
        .0
        + 2;
    b[at] = 0xff;
    let (_, msg) = fit_fails("utf8", b);
    assert!(msg.contains("row 5: not UTF-8"), "{msg}");
}

#[test]
fn a_directory_instead_of_a_file() {
    let d = CLI.scratch("dir");
    let msg = CLI.fails(&[&"fit", &"--data", &d, &"--out", &d.join("m.bin")]);
    assert!(
        msg.contains(&format!("{}: is a directory", d.display())),
        "{msg}"
    );
    let msg = CLI.fails(&[&"inspect", &"--models", &d]);
    assert!(msg.contains("is a directory"), "{msg}");
}

#[test]
fn a_missing_file() {
    let d = CLI.scratch("missing_file");
    let msg = CLI.fails(&[
        &"fit",
        &"--data",
        &d.join("nope.csv"),
        &"--out",
        &d.join("m.bin"),
    ]);
    assert!(msg.contains("nope.csv: cannot read"), "{msg}");
}

#[test]
fn an_unwritable_output_path() {
    let d = CLI.scratch("unwritable");
    let data = write(&d, "calib.csv", base());
    let msg = CLI.fails(&[
        &"fit",
        &"--data",
        &data,
        &"--out",
        &"/nonexistent-dir/out.bin",
    ]);
    assert!(
        msg.contains("/nonexistent-dir/out.bin: cannot write"),
        "{msg}"
    );
    // A path under a regular file.
    let under = data.join("out.bin");
    let msg = CLI.fails(&[&"fit", &"--data", &data, &"--out", &under]);
    assert!(
        msg.contains(&format!("{}: cannot write", under.display())),
        "{msg}"
    );
}

#[test]
fn a_corrupt_or_foreign_blob() {
    let d = CLI.scratch("blob");
    let not_blob = write(&d, "calib.csv", base());
    let msg = CLI.fails(&[&"inspect", &"--models", &not_blob]);
    assert!(
        msg.contains("calib.csv: invalid model blob: not a neck-pose model blob"),
        "{msg}"
    );
    let empty = write(&d, "empty.bin", "");
    let msg = CLI.fails(&[&"eval", &"--models", &empty, &"--data", &not_blob]);
    assert!(
        msg.contains("empty.bin: invalid model blob: blob truncated"),
        "{msg}"
    );
}

#[test]
fn bad_options_are_usage_errors() {
    let d = CLI.scratch("usage");
    let data = write(&d, "calib.csv", base());
    let out = d.join("m.bin");
    let msg = CLI.fails(&[
        &"fit",
        &"--data",
        &data,
        &"--out",
        &out,
        &"--threshold-scale=-1",
    ]);
    assert!(msg.contains("--threshold-scale"), "{msg}");
    // clap's own usage errors exit with 2 too (several lines: not checked for one line).
    let o = Command::new(BIN).args(["fit", "--data"]).output().unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert!(!String::from_utf8_lossy(&o.stderr).contains("panicked"));
}

#[test]
fn holdout_writes_the_poses_held_out_and_eval_runs_on_them() {
    let d = CLI.scratch("holdout");
    let data = write(&d, "calib.csv", base());
    let (blob, test) = (d.join("models.bin"), d.join("test.csv"));
    let (code, stderr) = CLI.run(&[
        &"fit",
        &"--data",
        &data,
        &"--out",
        &blob,
        &"--holdout",
        &"0.2",
        &"--test-out",
        &test,
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    assert!(stderr.contains("held out 6 of 30 poses"), "{stderr}");
    let held = std::fs::read_to_string(&test).unwrap();
    assert_eq!(held.lines().count(), 7, "a header and 6 poses: {held}");
    // The held-out rows are rows of the file, and not fitted on.
    let all = base();
    let rows: Vec<Vec<f64>> = all
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    for l in held.lines().skip(1) {
        let r: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
        assert!(
            rows.iter()
                .any(|a| a.iter().zip(&r).all(|(x, y)| (x - y).abs() < 1e-5)),
            "{l}"
        );
    }
    let out = Command::new(BIN)
        .args(["eval", "--models"])
        .arg(&blob)
        .arg("--data")
        .arg(&test)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(String::from_utf8_lossy(&out.stdout).contains("on 6 poses"));
}

#[test]
fn bad_holdouts_are_refused() {
    let d = CLI.scratch("holdout-bad");
    let data = write(&d, "calib.csv", base());
    let (blob, test) = (d.join("models.bin"), d.join("test.csv"));
    for share in ["0", "1", "-0.2", "NaN", "1.5"] {
        let msg = CLI.fails(&[
            &"fit",
            &"--data",
            &data,
            &"--out",
            &blob,
            &"--holdout",
            &share,
            &"--test-out",
            &test,
        ]);
        assert!(msg.contains("--holdout must be"), "{share}: {msg}");
    }
    // Too few poses left to fit on.
    let msg = CLI.fails(&[
        &"fit",
        &"--data",
        &data,
        &"--out",
        &blob,
        &"--holdout",
        &"0.8",
        &"--test-out",
        &test,
    ]);
    assert!(msg.contains("fewer than 10 to fit on"), "{msg}");
    // The held-out file may not be the blob.
    let msg = CLI.fails(&[
        &"fit",
        &"--data",
        &data,
        &"--out",
        &blob,
        &"--holdout",
        &"0.2",
        &"--test-out",
        &blob,
    ]);
    assert!(
        msg.contains("--test-out must be a file other than --out"),
        "{msg}"
    );
    // Each needs the other.
    let (code, _) = CLI.run(&[
        &"fit",
        &"--data",
        &data,
        &"--out",
        &blob,
        &"--holdout",
        &"0.2",
    ]);
    assert_eq!(code, Some(2));
    let (code, _) = CLI.run(&[
        &"fit",
        &"--data",
        &data,
        &"--out",
        &blob,
        &"--test-out",
        &test,
    ]);
    assert_eq!(code, Some(2));
    assert!(!blob.exists() && !test.exists(), "nothing written");
}

#[test]
fn a_column_name_in_another_case_gets_a_hint() {
    let (_, msg) = fit_fails(
        "upper-x",
        lines_with(|n, l| {
            if n == 1 {
                l.replace("x_mm", "X_mm")
            } else {
                l.into()
            }
        }),
    );
    assert!(
        msg.contains("`X_mm`") && msg.contains("rename it `x_mm`"),
        "{msg}"
    );
}
