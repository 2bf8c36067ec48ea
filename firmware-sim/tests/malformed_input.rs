//! Malformed-input corpus of the `firmware-sim` binary (replay, simulate): every case gets one
//! clear line on stderr naming the file (and row and column where they apply), exit code 2,
//! and no panic. The valid base is a blob fitted on a small simulation and one of its streams.

use cli_harness::write;
use cli_harness::{edit_lines, Cli};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use estimator_core::ModelKind;
use firmware_sim::simulation::{fit_blob, simulate, split};
use neck_host::calibration::to_calibration;

const BIN: &str = env!("CARGO_BIN_EXE_firmware-sim");
const CLI: Cli = Cli {
    bin: BIN,
    name: "firmware-sim",
    tmp: env!("CARGO_TARGET_TMPDIR"),
    tag: "fs-corpus",
};

struct Base {
    blob: PathBuf,
    stream: String,
}

/// A blob fitted on 20 of 40 simulated poses, and a 1 s stream with a slack l3 (300 rows).
fn base() -> &'static Base {
    static B: OnceLock<Base> = OnceLock::new();
    B.get_or_init(|| {
        let sim = simulate(3, 40, 1.0);
        let calib = to_calibration(&sim.calib, Path::new("calib.csv"));
        let (train, _) = split(&calib, 20, 3);
        let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join("fs-corpus-base");
        std::fs::create_dir_all(&d).unwrap();
        let blob = d.join("models.bin");
        std::fs::write(&blob, fit_blob(&train, ModelKind::Quadratic, 3).unwrap()).unwrap();
        let stream = sim.streams[1].1.to_csv();
        Base { blob, stream }
    })
}

/// `replay` of a stream file with contents `csv`: the error line, which names the file.
fn replay_fails(name: &str, csv: impl AsRef<[u8]>) -> String {
    let d = CLI.scratch(name);
    let input = write(&d, "stream.csv", csv);
    let msg = CLI.fails(&[
        &"replay",
        &"--models",
        &base().blob,
        &"--input",
        &input,
        &"--output",
        &d.join("est.csv"),
    ]);
    assert!(
        msg.contains(&input.display().to_string()),
        "names the file: {msg}"
    );
    msg
}

fn lines_with(f: impl Fn(usize, &str) -> String) -> String {
    edit_lines(&base().stream, f)
}

/// Replaces cell `col` (0-based; 0 = t, 1 = l1) of file line `row`.
fn with_cell(row: usize, col: usize, v: &str) -> String {
    cli_harness::with_cell(&base().stream, row, col, v)
}

fn header() -> String {
    base().stream.lines().next().unwrap().to_string() + "\n"
}

#[test]
fn the_base_stream_replays() {
    let d = CLI.scratch("ok");
    let input = write(&d, "stream.csv", &base().stream);
    let out = d.join("est.csv");
    let (code, stderr) = CLI.run(&[
        &"replay",
        &"--models",
        &base().blob,
        &"--input",
        &input,
        &"--output",
        &out,
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    assert_eq!(std::fs::read_to_string(out).unwrap().lines().count(), 301);
}

#[test]
fn empty_file() {
    assert!(replay_fails("empty", "").contains("empty file"));
}

#[test]
fn header_only() {
    assert!(replay_fails("header", header()).contains("no data rows"));
}

#[test]
fn missing_l3() {
    let msg = replay_fails(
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
    let msg = replay_fails(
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
    let msg = replay_fails(
        "dup_t",
        lines_with(|n, l| {
            if n == 1 {
                l.replace("x_mm", "t")
            } else {
                l.into()
            }
        }),
    );
    assert!(
        msg.contains("row 1, column t: column appears more than once"),
        "{msg}"
    );
}

#[test]
fn non_numeric_cell() {
    let msg = replay_fails("nonnum", with_cell(5, 2, "abc"));
    assert!(
        msg.contains("row 5, column l2: not a number: \"abc\""),
        "{msg}"
    );
    let msg = replay_fails("nonnum_t", with_cell(8, 0, "0.1s"));
    assert!(msg.contains("row 8, column t: not a number"), "{msg}");
}

#[test]
fn nan_in_a_stream_row_is_a_sensor_fault_not_an_error() {
    // DESIGN.md: a reading may be NaN, which the estimator treats as a sensor fault.
    let d = CLI.scratch("nan");
    let input = write(&d, "stream.csv", with_cell(7, 6, "NaN"));
    let out = d.join("est.csv");
    let (code, stderr) = CLI.run(&[
        &"replay",
        &"--models",
        &base().blob,
        &"--input",
        &input,
        &"--output",
        &out,
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let est = std::fs::read_to_string(out).unwrap();
    let row6: Vec<&str> = est.lines().nth(6).unwrap().split(',').collect();
    assert_eq!(row6[7], "32", "l6 flagged at that sample: {row6:?}");
    assert_eq!(row6[17], "32", "and invalid: {row6:?}");
}

#[test]
fn nan_time_is_an_error() {
    let msg = replay_fails("nan_t", with_cell(7, 0, "NaN"));
    assert!(
        msg.contains("row 7, column t: time must be a finite number"),
        "{msg}"
    );
}

#[test]
fn too_few_rows() {
    // A stream needs one data row; blank lines do not count.
    assert!(replay_fails("few", header() + "\n\n").contains("no data rows"));
}

#[test]
fn ragged_rows() {
    let msg = replay_fails(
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
        msg.contains("row 9: has 15 cells, the header has 16"),
        "{msg}"
    );
}

#[test]
fn a_single_line_of_tens_of_megabytes() {
    let huge = "7".repeat(32 << 20) + "x";
    let msg = replay_fails("huge_cell", with_cell(3, 1, &huge));
    assert!(
        msg.contains("row 3, column l1: not a number: \"7777"),
        "{msg}"
    );
    // A 32 MB line without separators: one cell where the header has 16.
    let msg = replay_fails("huge_line", header() + &"1".repeat(32 << 20) + "\n");
    assert!(
        msg.contains("row 2: has 1 cells, the header has 16"),
        "{msg}"
    );
    let msg = replay_fails("huge_text", header() + &"z".repeat(32 << 20) + "\n");
    assert!(msg.contains("row 2: has 1 cells"), "{msg}");
}

#[test]
fn non_utf8_bytes() {
    let mut b = base().stream.clone().into_bytes();
    let at = b
        .iter()
        .enumerate()
        .filter(|(_, &c)| c == b'\n')
        .nth(3)
        .unwrap()
        .0
        + 2;
    b[at] = 0xff;
    let msg = replay_fails("utf8", b);
    assert!(msg.contains("row 5: not UTF-8"), "{msg}");
}

#[test]
fn a_directory_instead_of_a_file() {
    let d = CLI.scratch("dir");
    let input = write(&d, "stream.csv", &base().stream);
    let msg = CLI.fails(&[
        &"replay",
        &"--models",
        &base().blob,
        &"--input",
        &d,
        &"--output",
        &d.join("e.csv"),
    ]);
    assert!(
        msg.contains(&format!("{}: is a directory", d.display())),
        "{msg}"
    );
    let msg = CLI.fails(&[
        &"replay",
        &"--models",
        &d,
        &"--input",
        &input,
        &"--output",
        &d.join("e.csv"),
    ]);
    assert!(
        msg.contains(&format!("{}: is a directory", d.display())),
        "{msg}"
    );
    let msg = CLI.fails(&[
        &"replay",
        &"--models",
        &base().blob,
        &"--input",
        &input,
        &"--output",
        &d,
    ]);
    assert!(
        msg.contains(&format!(
            "{}: is a directory, expected an output file",
            d.display()
        )),
        "{msg}"
    );
}

#[test]
fn an_unwritable_output_path() {
    let d = CLI.scratch("unwritable");
    let input = write(&d, "stream.csv", &base().stream);
    let msg = CLI.fails(&[
        &"replay",
        &"--models",
        &base().blob,
        &"--input",
        &input,
        &"--output",
        &"/nonexistent-dir/est.csv",
    ]);
    assert!(
        msg.contains("/nonexistent-dir/est.csv: cannot write"),
        "{msg}"
    );
    let under = input.join("est.csv");
    let msg = CLI.fails(&[
        &"replay",
        &"--models",
        &base().blob,
        &"--input",
        &input,
        &"--output",
        &under,
    ]);
    assert!(
        msg.contains(&format!("{}: cannot write", under.display())),
        "{msg}"
    );
    // simulate into a directory under a file.
    let msg = CLI.fails(&[
        &"simulate",
        &"--out",
        &input.join("sim"),
        &"--duration",
        &"0.1",
        &"--poses",
        &"5",
    ]);
    assert!(msg.contains("cannot create directory"), "{msg}");
}

#[test]
fn a_corrupt_blob_or_a_csv_as_blob() {
    let d = CLI.scratch("blob");
    let input = write(&d, "stream.csv", &base().stream);
    let mut b = std::fs::read(&base().blob).unwrap();
    let mid = b.len() / 2;
    b[mid] ^= 4;
    let bad = write(&d, "bad.bin", b);
    let msg = CLI.fails(&[
        &"replay",
        &"--models",
        &bad,
        &"--input",
        &input,
        &"--output",
        &d.join("e.csv"),
    ]);
    assert!(
        msg.contains("bad.bin: invalid model blob: blob CRC mismatch"),
        "{msg}"
    );
    let msg = CLI.fails(&[
        &"replay",
        &"--models",
        &input,
        &"--input",
        &input,
        &"--output",
        &d.join("e.csv"),
    ]);
    assert!(
        msg.contains("stream.csv: invalid model blob: not a neck-pose model blob"),
        "{msg}"
    );
    let short = write(
        &d,
        "short.bin",
        &std::fs::read(&base().blob).unwrap()[..1000],
    );
    let msg = CLI.fails(&[
        &"replay",
        &"--models",
        &short,
        &"--input",
        &input,
        &"--output",
        &d.join("e.csv"),
    ]);
    assert!(
        msg.contains("short.bin: invalid model blob: blob truncated"),
        "{msg}"
    );
}

#[test]
fn bad_options_are_usage_errors() {
    let d = CLI.scratch("usage");
    let msg = CLI.fails(&[&"simulate", &"--out", &d, &"--poses", &"1"]);
    assert!(msg.contains("--poses"), "{msg}");
    let msg = CLI.fails(&[&"simulate", &"--out", &d, &"--duration=-1"]);
    assert!(msg.contains("--duration"), "{msg}");
    // A design the simulator does not have: clap's own error (exit 2), naming the designs.
    let (code, msg) = CLI.run(&[&"simulate", &"--out", &d, &"--design", &"nope"]);
    assert_eq!(code, Some(2), "{msg}");
    assert!(
        msg.contains("'nope'") && msg.contains("possible values: default, variant"),
        "{msg}"
    );
    let msg = CLI.fails(&[&"simulate", &"--out", &d, &"--rate", &"0"]);
    assert!(msg.contains("--rate"), "{msg}");
    let (code, _) = CLI.run(&[&"replay", &"--models"]);
    assert_eq!(code, Some(2));
}

/// The base stream with `f` applied to every cell of the sensor columns l1..l8 (cells 1..=8).
fn readings_mapped(f: impl Fn(f64) -> f64) -> String {
    lines_with(|i, l| {
        if i == 1 {
            return l.to_string();
        }
        l.split(',')
            .enumerate()
            .map(|(c, v)| match (c, v.parse::<f64>()) {
                (1..=8, Ok(x)) => format!("{}", f(x)),
                _ => v.to_string(),
            })
            .collect::<Vec<_>>()
            .join(",")
    })
}

/// Replays `csv` (which must succeed): the exit code and stderr.
fn replay_ok(name: &str, csv: impl AsRef<[u8]>) -> String {
    let d = CLI.scratch(name);
    let input = write(&d, "stream.csv", csv);
    let (code, stderr) = CLI.run(&[
        &"replay",
        &"--models",
        &base().blob,
        &"--input",
        &input,
        &"--output",
        &d.join("est.csv"),
        &"--quiet",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    stderr
}

#[test]
fn times_in_milliseconds_are_an_error_with_a_hint() {
    let ms = lines_with(|i, l| match (i, l.split_once(',')) {
        (1, _) | (_, None) => l.to_string(),
        (_, Some((t, rest))) => format!("{},{rest}", t.parse::<f64>().unwrap() * 1000.0),
    });
    let msg = replay_fails("t-ms", ms);
    assert!(
        msg.contains("0.3 Hz") && msg.contains("milliseconds"),
        "{msg}"
    );
    // The same stream with its rate given replays.
    let d = CLI.scratch("t-ms-rate");
    let input = write(&d, "stream.csv", lines_with(|_, l| l.to_string()));
    let (code, stderr) = CLI.run(&[
        &"replay",
        &"--models",
        &base().blob,
        &"--input",
        &input,
        &"--output",
        &d.join("est.csv"),
        &"--rate",
        &"300",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
}

#[test]
fn a_stream_without_t_or_rate_gets_a_note_that_300_hz_is_assumed() {
    let no_t = lines_with(|_, l| l.split_once(',').map_or(l, |(_, r)| r).to_string());
    let stderr = replay_ok("no-t", no_t);
    assert!(
        stderr.contains("no column `t`") && stderr.contains("300 Hz is assumed"),
        "{stderr}"
    );
    // With `t`, no note.
    let stderr = replay_ok("with-t", &base().stream);
    assert!(!stderr.contains("assumed"), "{stderr}");
}

#[test]
fn readings_in_metres_get_a_warning_naming_the_sensors() {
    let stderr = replay_ok("metres", readings_mapped(|x| x / 1000.0));
    assert!(
        stderr.contains("warning:")
            && stderr.contains("l1,l2,l3,l4,l5,l6,l7,l8")
            && stderr.contains("metres"),
        "{stderr}"
    );
    // One sensor far off (another neck's l5, say): only it is named.
    let one = lines_with(|i, l| {
        if i == 1 {
            return l.to_string();
        }
        let mut c: Vec<String> = l.split(',').map(str::to_string).collect();
        c[5] = format!("{}", c[5].parse::<f64>().unwrap() + 500.0);
        c.join(",")
    });
    let stderr = replay_ok("one-far", one);
    assert!(
        stderr.contains("readings of l5 lie outside") && stderr.contains("failed or disconnected"),
        "{stderr}"
    );
    // The base stream: no warning.
    let stderr = replay_ok("in-range", &base().stream);
    assert!(!stderr.contains("warning"), "{stderr}");
}

#[test]
fn a_column_name_in_another_case_gets_a_hint() {
    let upper = lines_with(|i, l| {
        if i == 1 {
            l.replace("l1", "L1")
        } else {
            l.to_string()
        }
    });
    let msg = replay_fails("upper-l1", upper);
    assert!(
        msg.contains("`L1`") && msg.contains("rename it `l1`"),
        "{msg}"
    );
}

#[test]
fn simulate_writes_a_test_set_apart_from_the_calibration() {
    let d = CLI.scratch("simulate-test");
    let out = d.join("sim");
    let (code, stderr) = CLI.run(&[&"simulate", &"--out", &out, &"--duration", &"0.5"]);
    assert_eq!(code, Some(0), "{stderr}");
    let calib = std::fs::read_to_string(out.join("calib.csv")).unwrap();
    let test = std::fs::read_to_string(out.join("test.csv")).unwrap();
    assert_eq!(test.lines().count(), 51, "a header and 50 poses");
    assert_eq!(
        calib.lines().next(),
        test.lines().next(),
        "the same columns"
    );
    let calib_rows: std::collections::HashSet<&str> = calib.lines().skip(1).collect();
    assert!(
        test.lines().skip(1).all(|l| !calib_rows.contains(l)),
        "other poses"
    );
}

#[test]
fn the_plot_of_a_recording_without_truth_names_its_stream_blob_and_statuses() {
    // A recording as a user has it: t and l1..l8, no truth, no injected faults.
    let plain = lines_with(|_, l| l.split(',').take(9).collect::<Vec<_>>().join(","));
    let d = CLI.scratch("plot-recording");
    let input = write(&d, "recording.csv", plain);
    let svg = d.join("recording.svg");
    let (code, stderr) = CLI.run(&[
        &"replay",
        &"--models",
        &base().blob,
        &"--input",
        &input,
        &"--output",
        &d.join("est.csv"),
        &"--plot",
        &svg,
        &"--quiet",
    ]);
    assert_eq!(code, Some(0), "{stderr}");
    let text = std::fs::read_to_string(&svg).unwrap();
    for want in [
        "recording.csv through the blob",
        "models.bin",
        "± std",
        "rejects above 1",
        "status",
        "status unreliable",
        "status degraded",
        "l8",
    ] {
        assert!(text.contains(want), "the figure shows {want:?}");
    }
    assert!(
        !text.contains("truth"),
        "no truth drawn for a recording without it"
    );
}
