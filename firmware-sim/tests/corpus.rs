//! Corpus of unusual and malformed sensor streams for `firmware-sim replay`, and what the
//! outputs must survive: outputs that would replace an input, partial outputs,
//! BOM-hidden columns, NA and empty readings, stdin and stdout, closed pipes, plot formats.

use cli_harness::{edit_lines, with_cell, Cli};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::sync::OnceLock;

use estimator_core::ModelKind;
use firmware_sim::simulation::{fit_blob, simulate, split};
use neck_host::calibration::to_calibration;

const BIN: &str = env!("CARGO_BIN_EXE_firmware-sim");
const CLI: Cli = Cli {
    bin: BIN,
    name: "firmware-sim",
    tmp: env!("CARGO_TARGET_TMPDIR"),
    tag: "fs-c",
};

/// A blob and a 1 s stream of 300 rows (`t,l1..l8,x_mm..rz_deg,fault_mask`).
fn base() -> &'static (PathBuf, String) {
    static B: OnceLock<(PathBuf, String)> = OnceLock::new();
    B.get_or_init(|| {
        let sim = simulate(5, 40, 1.0);
        let calib = to_calibration(&sim.calib, Path::new("calib.csv"));
        let (train, _) = split(&calib, 20, 5);
        let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fs-c-base");
        std::fs::create_dir_all(&d).unwrap();
        let blob = d.join("models.bin");
        std::fs::write(&blob, fit_blob(&train, ModelKind::Quadratic, 5).unwrap()).unwrap();
        (blob, sim.streams[0].1.to_csv())
    })
}

/// The base stream with line `f(n, line)` for each 1-based line `n`.
fn edit(f: impl Fn(usize, &str) -> String) -> String {
    edit_lines(&base().1, f)
}

/// The base stream with cell `col` of line `row` replaced.
fn cell(row: usize, col: usize, v: &str) -> String {
    with_cell(&base().1, row, col, v)
}

/// `replay` of `csv` with `extra` options: (exit code, stdout, stderr, estimates if written).
fn replay(name: &str, csv: &str, extra: &[&str]) -> (Option<i32>, String, String, Option<String>) {
    let d = CLI.scratch(name);
    let input = d.join("s.csv");
    std::fs::write(&input, csv).unwrap();
    let output = d.join("e.csv");
    let o = Command::new(BIN)
        .args(["replay", "--models"])
        .arg(&base().0)
        .arg("--input")
        .arg(&input)
        .arg("--output")
        .arg(&output)
        .args(extra)
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr).into_owned();
    assert!(!err.contains("panicked"), "{name}: {err}");
    assert_eq!(
        std::fs::read_to_string(&input).unwrap(),
        csv,
        "{name}: input kept"
    );
    let left: Vec<_> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert!(
        left.iter().all(|n| !n.to_string_lossy().starts_with('.')),
        "{name}: temporary left: {left:?}"
    );
    (
        o.status.code(),
        String::from_utf8_lossy(&o.stdout).into_owned(),
        err,
        std::fs::read_to_string(&output).ok(),
    )
}

fn ok(name: &str, csv: &str, extra: &[&str]) -> (String, String) {
    let (code, out, err, est) = replay(name, csv, extra);
    assert_eq!(code, Some(0), "{name}: {err}");
    let est = est.expect("estimates written");
    assert_eq!(est.lines().count(), 301, "{name}: one row per input row");
    (out, est)
}

fn fails(name: &str, csv: &str, extra: &[&str], frags: &[&str]) {
    let (code, _, err, est) = replay(name, csv, extra);
    assert_eq!(code, Some(2), "{name}: {err}");
    assert!(est.is_none(), "{name}: no partial estimates file");
    assert!(err.contains("s.csv"), "{name}: names the file: {err}");
    for f in frags {
        assert!(err.contains(f), "{name}: {f:?} in {err}");
    }
}

#[test]
fn unusual_streams_are_read_right() {
    let b = &base().1;
    ok("plain", b, &[]);
    let (out, _) = ok(
        "bom_100hz",
        &format!(
            "\u{feff}{}",
            edit(|n, l| if n == 1 {
                l.into()
            } else {
                let (_, rest) = l.split_once(',').unwrap();
                format!("{:.6},{rest}", (n - 2) as f64 / 100.0)
            })
        ),
        &[],
    );
    assert!(
        out.contains(" at 100 Hz") || out.contains(" at 99.9999"),
        "t read behind a BOM: {out}"
    );
    ok("crlf", &b.replace('\n', "\r\n"), &[]);
    ok(
        "comments_and_blanks",
        &format!(
            "# logged by the neck\n{}",
            edit(|n, l| if n == 50 {
                format!("\n# pause\n{l}")
            } else {
                l.into()
            })
        ),
        &[],
    );
    ok(
        "quoted_comma_extra",
        &edit(|n, l| {
            if n == 1 {
                format!("{l},note")
            } else {
                format!("{l},\"a, b\"")
            }
        }),
        &[],
    );
    ok(
        "semicolon_option",
        &b.replace(',', ";"),
        &["--delimiter", ";"],
    );
    ok("tab_option", &b.replace(',', "\t"), &["--delimiter", "tab"]);
    ok(
        "reordered",
        &edit(|_, l| {
            let mut c: Vec<&str> = l.split(',').collect();
            c.reverse();
            c.join(",")
        }),
        &[],
    );
    ok("no_final_newline", b.trim_end(), &[]);
    ok("huge_reading", &cell(40, 2, "1e30"), &[]);
    ok("tiny_reading", &cell(40, 2, "1e-40"), &[]);
    // A missing reading at row 102 is a sensor fault, not an error: every row is written.
    for (name, v) in [("na", "NA"), ("empty", ""), ("nan", "NaN")] {
        let (_, est) = ok(name, &cell(102, 3, v), &[]);
        let row: Vec<&str> = est.lines().nth(101).unwrap().split(',').collect();
        let invalid: u8 = row[17].parse().unwrap();
        assert_eq!(
            invalid & 0b100,
            0b100,
            "{name}: l3 invalid at row 102: {row:?}"
        );
    }
}

#[test]
fn malformed_streams_leave_no_partial_output() {
    let b = &base().1;
    fails(
        "not_a_number_row_102",
        &cell(102, 4, "x"),
        &[],
        &["row 102, column l4: not a number"],
    );
    fails(
        "truncated",
        &b[..b.trim_end().len() - 20],
        &[],
        &["row 301: has", "truncated"],
    );
    fails(
        "missing_column",
        &edit(|n, l| {
            if n == 1 {
                l.replacen("l5", "l55", 1)
            } else {
                l.into()
            }
        }),
        &[],
        &["row 1, column l5: missing required column"],
    );
    fails(
        "semicolon_no_option",
        &b.replace(',', ";"),
        &[],
        &["--delimiter ';'"],
    );
    fails(
        "decimal_comma",
        &b.replace(',', ";").replace('.', ","),
        &["--delimiter", ";"],
        &["decimal comma"],
    );
    fails(
        "bad_time",
        &cell(7, 0, "NA"),
        &[],
        &["row 7, column t: not a number: \"NA\""],
    );
    // An existing output stays as it was on an error.
    let d = CLI.scratch("kept");
    let input = d.join("s.csv");
    std::fs::write(&input, cell(102, 4, "x")).unwrap();
    let output = d.join("e.csv");
    std::fs::write(&output, "old estimates\n").unwrap();
    let o = Command::new(BIN)
        .args(["replay", "--models"])
        .arg(&base().0)
        .arg("--input")
        .arg(&input)
        .arg("--output")
        .arg(&output)
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2));
    assert_eq!(std::fs::read_to_string(&output).unwrap(), "old estimates\n");
}

#[test]
fn no_output_replaces_an_input() {
    let d = CLI.scratch("same");
    let input = d.join("s.csv");
    std::fs::write(&input, &base().1).unwrap();
    let blob = d.join("m.bin");
    std::fs::copy(&base().0, &blob).unwrap();
    #[cfg(unix)]
    std::os::unix::fs::symlink(&input, d.join("link.csv")).unwrap();
    for out in [input.clone(), d.join("link.csv"), blob.clone()] {
        let (code, err) = CLI.run(&[
            &"replay",
            &"--models",
            &blob,
            &"--input",
            &input,
            &"--output",
            &out,
        ]);
        assert_eq!(code, Some(2), "{err}");
        assert!(err.contains("is also an input"), "{err}");
    }
    let (code, err) = CLI.run(&[
        &"replay",
        &"--models",
        &blob,
        &"--input",
        &input,
        &"--output",
        &d.join("e.csv"),
        &"--plot",
        &input,
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(std::fs::read_to_string(&input).unwrap(), base().1);
    assert_eq!(
        std::fs::read(&blob).unwrap(),
        std::fs::read(&base().0).unwrap()
    );
}

#[test]
fn stdin_stdout_pipes_and_plots() {
    let d = CLI.scratch("pipes");
    let mut child = Command::new(BIN)
        .args(["replay", "--models"])
        .arg(&base().0)
        .args(["--input", "-", "--output", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(base().1.as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    let out = String::from_utf8_lossy(&o.stdout);
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(
        out.starts_with("t,x_mm,") && out.lines().count() == 301,
        "estimates on stdout"
    );
    assert!(!d.join("-").exists(), "no file named -");
    // The reader of stdout goes away: a quiet end.
    let input = d.join("s.csv");
    std::fs::write(&input, base().1.as_bytes()).unwrap();
    let mut child = Command::new(BIN)
        .args(["replay", "--models"])
        .arg(&base().0)
        .arg("--input")
        .arg(&input)
        .args(["--output", "-"])
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    drop(child.stdout.take());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        !err.contains("panicked") && o.status.code() == Some(0),
        "{err}"
    );
    // Plots: SVG and PNG by extension, another extension an error in words, stdin refused.
    let est = d.join("e.csv");
    let (code, err) = CLI.run(&[
        &"replay",
        &"--models",
        &base().0,
        &"--input",
        &input,
        &"--output",
        &est,
        &"--plot",
        &d.join("f.svg"),
    ]);
    assert_eq!(code, Some(0), "{err}");
    let svg: String = std::fs::read_to_string(d.join("f.svg"))
        .unwrap()
        .chars()
        .filter(|c| !c.is_whitespace())
        .collect();
    assert!(
        svg.contains("<svg")
            && svg.contains(">l8<")
            && svg.contains(">l1<")
            && svg.contains("injectedfault")
            && svg.contains("y(mm)")
            && svg.contains("z(mm)"),
        "SVG with l1..l8, legend, y"
    );
    let (code, err) = CLI.run(&[
        &"replay",
        &"--models",
        &base().0,
        &"--input",
        &input,
        &"--output",
        &est,
        &"--plot",
        &d.join("f.png"),
    ]);
    assert_eq!(code, Some(0), "{err}");
    assert!(std::fs::read(d.join("f.png"))
        .unwrap()
        .starts_with(b"\x89PNG"));
    let (code, err) = CLI.run(&[
        &"replay",
        &"--models",
        &base().0,
        &"--input",
        &input,
        &"--output",
        &est,
        &"--plot",
        &d.join("f.jpg"),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("must end in .png or .svg"), "{err}");
    let (code, err) = CLI.run(&[
        &"replay",
        &"--models",
        &base().0,
        &"--input",
        &"-",
        &"--output",
        &est,
        &"--plot",
        &d.join("g.svg"),
    ]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("--plot needs the input as a file"), "{err}");
    for v in ["0", "-1", "NaN", "inf"] {
        let (code, err) = CLI.run(&[
            &"replay",
            &"--models",
            &base().0,
            &"--input",
            &input,
            &"--output",
            &est,
            &"--threshold-scale",
            &v,
        ]);
        assert_eq!(code, Some(2), "{v}: {err}");
        assert!(
            err.contains("--threshold-scale must be a finite number > 0"),
            "{v}: {err}"
        );
    }
}
