//! Corpus of unusual and malformed calibration files (spreadsheet exports, locales,
//! truncations, huge and tiny numbers, links, pipes, stdin) for `host-trainer fit`, each with
//! its expected outcome: accepted (with what stderr must say), or the error naming the file,
//! row and column. Also the outputs that would replace an input.

use cli_harness::{edit_lines, with_cell, Cli};
use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

const BIN: &str = env!("CARGO_BIN_EXE_host-trainer");
const CLI: Cli = Cli {
    bin: BIN,
    name: "host-trainer",
    tmp: env!("CARGO_TARGET_TMPDIR"),
    tag: "ht-c",
};

fn base() -> String {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/calib30.csv"))
        .expect("tests/data/calib30.csv")
}

/// The base with line `f(n, line)` for each 1-based line `n`.
fn edit(f: impl Fn(usize, &str) -> String) -> String {
    edit_lines(&base(), f)
}

/// The base with cell `col` of line `row` replaced.
fn cell(row: usize, col: usize, v: &str) -> String {
    with_cell(&base(), row, col, v)
}

enum Expect {
    /// Exit 0, a blob written, stderr containing each fragment.
    Ok(&'static [&'static str]),
    /// Exit 2, no blob, one stderr line containing each fragment.
    Err(&'static [&'static str]),
}

fn run(name: &str, csv: &str, extra: &[&str], expect: Expect) {
    let d = CLI.scratch(name);
    let data = d.join("calib.csv");
    std::fs::write(&data, csv).unwrap();
    let out = d.join("models.bin");
    let o = Command::new(BIN)
        .args(["fit", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .args(extra)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(!stderr.contains("panicked"), "{name}: {stderr}");
    let files: Vec<_> = std::fs::read_dir(&d).unwrap().collect();
    match expect {
        Expect::Ok(frags) => {
            assert_eq!(o.status.code(), Some(0), "{name}: {stderr}");
            assert!(out.exists(), "{name}: blob written");
            for f in frags {
                assert!(stderr.contains(f), "{name}: {f:?} in {stderr}");
            }
            assert!(stderr.contains("checked"), "{name}: summary line: {stderr}");
        }
        Expect::Err(frags) => {
            assert_eq!(o.status.code(), Some(2), "{name}: {stderr}");
            assert!(!out.exists(), "{name}: no blob on error");
            assert_eq!(files.len(), 1, "{name}: no temporary file left");
            assert_eq!(stderr.lines().count(), 1, "{name}: {stderr}");
            assert!(
                stderr.contains(&data.display().to_string()),
                "{name}: names the file: {stderr}"
            );
            assert!(!stderr.contains('\u{feff}'), "{name}: no invisible mark");
            for f in frags {
                assert!(stderr.contains(f), "{name}: {f:?} in {stderr}");
            }
        }
    }
    assert_eq!(
        std::fs::read_to_string(&data).unwrap(),
        csv,
        "{name}: input untouched"
    );
}

#[test]
fn spreadsheet_exports_and_layouts_are_accepted() {
    let b = base();
    run("bom", &format!("\u{feff}{b}"), &[], Expect::Ok(&[]));
    run("crlf", &b.replace('\n', "\r\n"), &[], Expect::Ok(&[]));
    run(
        "bom_crlf",
        &format!("\u{feff}{}", b.replace('\n', "\r\n")),
        &[],
        Expect::Ok(&[]),
    );
    run(
        "comments",
        &format!(
            "# exported 2021-03-01\n{}",
            edit(|n, l| if n == 5 {
                format!("# pose skipped\n{l}")
            } else {
                l.into()
            })
        ),
        &[],
        Expect::Ok(&[]),
    );
    run(
        "blank_lines",
        &edit(|n, l| {
            if n % 7 == 0 {
                format!("{l}\n\n   ")
            } else {
                l.into()
            }
        }),
        &[],
        Expect::Ok(&[]),
    );
    run(
        "quoted_header",
        &edit(|n, l| {
            if n == 1 {
                l.split(',')
                    .map(|c| format!("\"{c}\""))
                    .collect::<Vec<_>>()
                    .join(",")
            } else {
                l.into()
            }
        }),
        &[],
        Expect::Ok(&[]),
    );
    run(
        "quoted_comma_in_ignored_column",
        &edit(|n, l| {
            if n == 1 {
                format!("{l},note")
            } else {
                format!("{l},\"pose {n}, by hand\"")
            }
        }),
        &[],
        Expect::Ok(&[]),
    );
    run("whitespace", &b.replace(',', " , "), &[], Expect::Ok(&[]));
    run(
        "reordered",
        &edit(|_, l| {
            let mut c: Vec<&str> = l.split(',').collect();
            c.reverse();
            c.join(",")
        }),
        &[],
        Expect::Ok(&[]),
    );
    run(
        "extra_columns",
        &edit(|n, l| {
            if n == 1 {
                format!("id,{l},camera")
            } else {
                format!("{n},{l},vicon")
            }
        }),
        &[],
        Expect::Ok(&[]),
    );
    run("no_final_newline", b.trim_end(), &[], Expect::Ok(&[]));
    run(
        "semicolon_with_option",
        &b.replace(',', ";"),
        &["--delimiter", ";"],
        Expect::Ok(&[]),
    );
    run(
        "tab_with_option",
        &b.replace(',', "\t"),
        &["--delimiter", "tab"],
        Expect::Ok(&[]),
    );
    run(
        "tiny_subnormal_in_extra_column",
        &edit(|n, l| {
            if n == 1 {
                format!("{l},eps")
            } else {
                format!("{l},1e-320")
            }
        }),
        &[],
        Expect::Ok(&[]),
    );
    run(
        "huge_value_1e30",
        &cell(4, 0, "1e30"),
        &[],
        Expect::Ok(&["row 4, column l1: 1e30 is far outside"]),
    );
    run(
        "pose_gross_outlier",
        &cell(7, 8, "4000"),
        &[],
        Expect::Ok(&["row 7, column x_mm: 4000 is far outside"]),
    );
    let few: String = b.lines().take(11).map(|l| format!("{l}\n")).collect();
    run(
        "ten_rows",
        &few,
        &[],
        Expect::Ok(&["only 10 calibration rows"]),
    );
    run(
        "barely_varying",
        &edit(|n, l| {
            if n == 1 {
                l.into()
            } else {
                let mut c: Vec<String> = l.split(',').map(String::from).collect();
                c[2] = format!("{}", 100.0 + 1e-7 * n as f64);
                c.join(",")
            }
        }),
        &[],
        Expect::Ok(&["column l3 barely varies"]),
    );
}

#[test]
fn malformed_files_are_named_by_row_and_column() {
    let b = base();
    let cut = &b[..b.trim_end().len() - 12];
    run(
        "truncated_last_line",
        cut,
        &[],
        Expect::Err(&["row 31: has 13 cells, the header has 14", "truncated"]),
    );
    run(
        "semicolon_decimal_comma",
        &b.replace(',', ";").replace('.', ","),
        &[],
        Expect::Err(&[
            "row 1, column l1: missing required column",
            "--delimiter ';'",
        ]),
    );
    run(
        "decimal_comma_with_option",
        &b.replace(',', ";").replace('.', ","),
        &["--delimiter", ";"],
        Expect::Err(&[
            "row 2, column l1: not a number: \"102,996685\"",
            "decimal comma",
        ]),
    );
    run(
        "tab_without_option",
        &b.replace(',', "\t"),
        &[],
        Expect::Err(&["missing required column", "--delimiter tab"]),
    );
    run(
        "na_cell",
        &cell(5, 1, "NA"),
        &[],
        Expect::Err(&["row 5, column l2: NA cell: expected a number"]),
    );
    run(
        "empty_cell",
        &cell(6, 9, ""),
        &[],
        Expect::Err(&["row 6, column y_mm: empty cell: expected a number"]),
    );
    run(
        "beyond_f32",
        &cell(4, 0, "1e39"),
        &[],
        Expect::Err(&["row 4, column l1: 1e39 is beyond the range"]),
    );
    run(
        "beyond_f64",
        &cell(4, 3, "1e999"),
        &[],
        Expect::Err(&["row 4, column l4: infinite value"]),
    );
    let three: String = b.lines().take(4).map(|l| format!("{l}\n")).collect();
    run(
        "three_rows",
        &three,
        &[],
        Expect::Err(&["3 calibration rows: at least 5"]),
    );
    run(
        "bom_and_missing_column",
        &format!("\u{feff}{}", b.replacen("l2,", "l22,", 1)),
        &[],
        Expect::Err(&["row 1, column l2: missing required column (header has: l1,l22"]),
    );
    run(
        "comments_only",
        "# nothing yet\n# still nothing\n",
        &[],
        Expect::Err(&["empty file"]),
    );
    run(
        "header_then_comments",
        &format!("{}\n# no poses\n\n", b.lines().next().unwrap()),
        &[],
        Expect::Err(&["no data rows"]),
    );
    run(
        "duplicate_after_trim",
        &edit(|n, l| {
            if n == 1 {
                l.replacen("l5", " l1 ", 1)
            } else {
                l.into()
            }
        }),
        &[],
        Expect::Err(&["column l1: column appears more than once"]),
    );
    run(
        "quoted_number_with_comma",
        &cell(8, 2, "\"96,3\""),
        &[],
        Expect::Err(&["row 8, column l3: not a number: \"96,3\""]),
    );
}

/// `fit` with `args`: (exit code, stdout, stderr).
fn fit(args: &[&dyn AsRef<std::ffi::OsStr>]) -> (Option<i32>, Vec<u8>, String) {
    let o = Command::new(BIN)
        .arg("fit")
        .args(args.iter().map(|a| a.as_ref()))
        .output()
        .unwrap();
    (
        o.status.code(),
        o.stdout,
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

#[test]
fn outputs_never_replace_an_input_nor_are_half_written() {
    let d = CLI.scratch("links");
    let data = d.join("c.csv");
    std::fs::write(&data, base()).unwrap();
    // The same path, a symbolic link to it, and a hard link to it.
    #[cfg(unix)]
    std::os::unix::fs::symlink(&data, d.join("link.csv")).unwrap();
    std::fs::hard_link(&data, d.join("hard.csv")).unwrap();
    for out in ["c.csv", "link.csv", "hard.csv", "./c.csv"] {
        let (code, _, err) = fit(&[&"--data", &data, &"--out", &d.join(out)]);
        assert_eq!(code, Some(2), "{out}: {err}");
        assert!(
            err.contains("is also an input") && err.contains("c.csv"),
            "{out}: {err}"
        );
        assert_eq!(
            std::fs::read_to_string(&data).unwrap(),
            base(),
            "{out}: calibration kept"
        );
    }
    // A failed fit leaves an existing output as it was, and no temporary file.
    let out = d.join("models.bin");
    std::fs::write(&out, b"old blob").unwrap();
    let bad = d.join("bad.csv");
    std::fs::write(&bad, cell(9, 4, "x")).unwrap();
    let (code, _, err) = fit(&[&"--data", &bad, &"--out", &out]);
    assert_eq!(code, Some(2), "{err}");
    assert_eq!(std::fs::read(&out).unwrap(), b"old blob");
    let names: Vec<String> = std::fs::read_dir(&d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    assert!(
        names.iter().all(|n| !n.starts_with('.')),
        "temporary files left: {names:?}"
    );
    // A good fit replaces it.
    let (code, _, err) = fit(&[&"--data", &data, &"--out", &out]);
    assert_eq!(code, Some(0), "{err}");
    assert_ne!(std::fs::read(&out).unwrap(), b"old blob");
}

#[test]
fn stdin_stdout_and_closed_pipes() {
    let d = CLI.scratch("pipes");
    // Calibration on stdin, blob on stdout (the report then stays off stdout).
    let mut child = Command::new(BIN)
        .args(["fit", "--data", "-", "--out", "-"])
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(base().as_bytes())
        .unwrap();
    let o = child.wait_with_output().unwrap();
    assert_eq!(
        o.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&o.stderr)
    );
    assert!(String::from_utf8_lossy(&o.stderr).contains("<stdin>: checked 30 rows"));
    let blob = d.join("m.bin");
    std::fs::write(&blob, &o.stdout).unwrap();
    let inspect = Command::new(BIN)
        .args(["inspect", "--models"])
        .arg(&blob)
        .output()
        .unwrap();
    assert_eq!(
        inspect.status.code(),
        Some(0),
        "the blob from stdout is valid"
    );
    // It names the sensors the influence test can hardly tell apart (at least the closest
    // pair, with its angle).
    let shown = String::from_utf8_lossy(&inspect.stdout);
    let line = shown
        .lines()
        .find(|l| l.contains("look-alikes"))
        .unwrap_or_else(|| panic!("{shown}"));
    assert!(line.contains('–') && line.contains('°'), "{line}");
    // `eval … | head -1`: the reader closes the pipe; no panic, exit 0.
    let data = d.join("c.csv");
    std::fs::write(&data, base()).unwrap();
    for _ in 0..3 {
        let mut child = Command::new(BIN)
            .args(["eval", "--models"])
            .arg(&blob)
            .arg("--data")
            .arg(&data)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{err}");
        assert_eq!(o.status.code(), Some(0), "{err}");
    }
}

#[test]
fn option_values_are_validated() {
    let d = CLI.scratch("options");
    let data = d.join("c.csv");
    std::fs::write(&data, base()).unwrap();
    let out = d.join("m.bin");
    for v in ["-1", "0", "NaN", "inf"] {
        let (code, _, err) = fit(&[&"--data", &data, &"--out", &out, &"--threshold-scale", &v]);
        assert_eq!(code, Some(2), "{v}: {err}");
        assert!(
            err.contains("--threshold-scale must be a finite number > 0"),
            "{v}: {err}"
        );
    }
    for v in ["0.5", "-2", "NaN"] {
        let (code, _, err) = fit(&[&"--data", &data, &"--out", &out, &"--max-extrapolation", &v]);
        assert_eq!(code, Some(2), "{v}: {err}");
        assert!(
            err.contains("--max-extrapolation must be a finite number >= 1"),
            "{v}: {err}"
        );
    }
    let (code, _, err) = fit(&[&"--data", &data, &"--out", &out, &"--delimiter", &"ab"]);
    assert_eq!(code, Some(2), "{err}");
    assert!(err.contains("one ASCII character"), "{err}");
    let help = Command::new(BIN).args(["fit", "--help"]).output().unwrap();
    let help = String::from_utf8_lossy(&help.stdout);
    assert!(
        help.contains("replaced") && help.contains("Exit codes"),
        "{help}"
    );
    assert!(!out.exists());
}
