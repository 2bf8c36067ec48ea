//! The outputs of `sweep` and `report`: sweep.csv through neck-io's writer with the
//! same bytes as before, progress reported to a callback, a failed report leaving the old
//! files and no partial one, and the typed errors' exit codes.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;

use firmware_sim::replay::config_at;
use firmware_sim::sweep::{run_simulated, CaseResult, CleanStats, Kind, Sweep, SweepOptions};
use neck_sim::design::Design;

const BIN: &str = env!("CARGO_BIN_EXE_firmware-sim");

fn scratch(name: &str) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fs-o-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn names(d: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

fn case(kind: Kind, latency: Option<usize>, due: Option<usize>) -> CaseResult {
    CaseResult {
        seed: 3,
        sensor: 6,
        kind,
        onset_s: 2.123_456,
        moving: latency.is_some(),
        latency,
        due,
        trusted_max: (0.123_456_7, 10.0),
        trusted_late: (0.0, -0.000_04),
        unreliable: 12,
        samples: 300,
        other_flagged: 0,
        out_of_range: false,
    }
}

/// sweep.csv as it was written before neck-io's writer (by `format!`): the bytes must not
/// change, users' scripts read it.
fn csv_by_format(s: &Sweep) -> String {
    let mut out = String::from("seed,sensor,case,size,onset_s,moving,latency_samples,due_samples,trusted_max_mm,trusted_max_deg,trusted_late_mm,trusted_late_deg,unreliable_samples,samples,other_flagged_samples\n");
    for c in &s.cases {
        let size = match c.kind {
            Kind::Step(v) | Kind::Drift(v) => v,
            _ => 0.0,
        };
        let opt = |v: Option<usize>| v.map_or(String::new(), |v| v.to_string());
        let name = match c.kind {
            Kind::Step(_) => "step",
            Kind::Drift(_) => "drift",
            Kind::Freeze => "freeze",
            Kind::Zero => "zero",
        };
        let _ = writeln!(
            out,
            "{},l{},{name},{size},{:.4},{},{},{},{:.4},{:.4},{:.4},{:.4},{},{},{}",
            c.seed,
            c.sensor + 1,
            c.onset_s,
            c.moving,
            opt(c.latency),
            opt(c.due),
            c.trusted_max.0,
            c.trusted_max.1,
            c.trusted_late.0,
            c.trusted_late.1,
            c.unreliable,
            c.samples,
            c.other_flagged
        );
    }
    out
}

#[test]
fn sweep_csv_bytes_are_unchanged() {
    let sweep = Sweep {
        options: SweepOptions::full(Design::Default, 300.0),
        clean_max: vec![],
        without: vec![],
        clean: CleanStats::default(),
        cases: vec![
            case(Kind::Step(0.25), Some(3), Some(0)),
            case(Kind::Step(-8.0), None, Some(0)),
            case(Kind::Drift(-1.0), Some(40), Some(0)),
            case(Kind::Freeze, None, None),
            case(Kind::Zero, Some(0), Some(0)),
        ],
        mdb: None,
    };
    let csv = sweep.csv();
    assert_eq!(csv, csv_by_format(&sweep));
    assert!(csv.contains("\n3,l7,step,-8,2.1235,false,,0,0.1235,10.0000,0.0000,-0.0000,12,300,0\n"));
    assert!(csv.contains("\n3,l7,freeze,0,2.1235,false,,,"), "{csv}");
}

#[test]
fn sweep_reports_its_progress_up_to_the_total() {
    let opts = SweepOptions {
        seeds: vec![1],
        steps: vec![4.0],
        drifts: vec![],
        sensors: vec![2],
        onsets: 1,
        clean_seconds: 1.0,
        ..SweepOptions::full(Design::Default, 300.0)
    };
    // 1 seed: clean pass, 2 onsets × 1 sensor × 4 kinds, extra clean motion.
    assert_eq!(opts.work(), 1 + 8 + 1);
    let seen = Mutex::new(Vec::new());
    let cb = |done: u64, total: u64| seen.lock().unwrap().push((done, total));
    let sweep = run_simulated(&opts, config_at(300.0).unwrap(), Some(&cb));
    assert_eq!(sweep.cases.len(), 8);
    let seen = seen.into_inner().unwrap();
    assert_eq!(seen.first(), Some(&(0, 10)));
    assert_eq!(seen.last(), Some(&(10, 10)));
    assert!(seen.windows(2).all(|w| w[0].0 <= w[1].0), "{seen:?}");
}

fn report(out: &Path) -> std::process::Output {
    Command::new(BIN)
        .args([
            "report",
            "--seeds",
            "1",
            "--dynamic-seconds",
            "1",
            "--quiet",
        ])
        .arg("--out")
        .arg(out)
        .output()
        .unwrap()
}

#[test]
fn a_failed_report_leaves_the_old_files_and_no_partial_one() {
    let d = scratch("report");
    let o = report(&d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(0), "{err}");
    let written = names(&d);
    for f in [
        "fig6_error_distribution.png",
        "report.md",
        "static_errors.csv",
        "subsets.csv",
        "table1.csv",
        "table2.csv",
    ] {
        assert!(written.iter().any(|n| n == f), "{f} in {written:?}");
    }
    assert!(written.iter().all(|n| !n.starts_with('.')), "{written:?}");
    let table1 = std::fs::read(d.join("table1.csv")).unwrap();
    // report.md cannot be replaced (a directory is in its way): nothing is replaced.
    std::fs::remove_file(d.join("report.md")).unwrap();
    std::fs::create_dir(d.join("report.md")).unwrap();
    std::fs::write(d.join("table2.csv"), "old\n").unwrap();
    let o = report(&d);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    assert!(err.contains("report.md: is a directory"), "{err}");
    assert_eq!(names(&d), written, "no temporary file left");
    assert_eq!(std::fs::read(d.join("table1.csv")).unwrap(), table1);
    assert_eq!(
        std::fs::read_to_string(d.join("table2.csv")).unwrap(),
        "old\n"
    );
}

#[test]
fn usage_errors_exit_2() {
    for args in [
        &["sweep", "--rate", "0"][..],
        &["report", "--seed-count", "0"],
        &["report", "--dynamic-seconds", "0"],
        &["matrix", "--train-rows", "1"],
    ] {
        let o = Command::new(BIN).args(args).output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.starts_with("firmware-sim: error: --"),
            "{args:?}: {err}"
        );
    }
    // A design the simulator does not have: clap's error, naming the designs it has.
    let o = Command::new(BIN)
        .args(["sweep", "--design", "nope", "--quiet"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for d in Design::ALL {
        assert!(err.contains(d.name()), "{err}");
    }
}

#[test]
fn simulate_writes_the_design_and_rate_asked_for() {
    // GIVEN `simulate --design incremental-adc --rate 10`, THEN the calibration's extra
    // sensors read whole ADC counts within 12 bits, its encoders read both signs around rest,
    // and the streams are sampled every 0.1 s.
    let d = scratch("simulate-design");
    let status = Command::new(BIN)
        .args([
            "simulate",
            "--design",
            "incremental-adc",
            "--rate",
            "10",
            "--poses",
            "30",
        ])
        .args(["--duration", "2", "--out"])
        .arg(&d)
        .output()
        .unwrap();
    assert!(status.status.success(), "{status:?}");
    let calib = std::fs::read_to_string(d.join("calib.csv")).unwrap();
    let rows: Vec<Vec<f64>> = calib
        .lines()
        .skip(1)
        .map(|l| l.split(',').map(|c| c.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 30);
    for r in &rows {
        assert!(
            r[4..8]
                .iter()
                .all(|&c| c.fract() == 0.0 && (0.0..=4095.0).contains(&c)),
            "{r:?}"
        );
    }
    assert!(rows.iter().any(|r| r[0] < 0.0) && rows.iter().any(|r| r[0] > 0.0));
    let stream = std::fs::read_to_string(d.join("nominal.csv")).unwrap();
    let t: Vec<f64> = stream
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert_eq!(t.len(), 20);
    assert!((t[1] - t[0] - 0.1).abs() < 1e-9, "{:?}", &t[..2]);
}

#[test]
fn sweep_runs_on_a_recording_given_as_files() {
    // GIVEN a blob file and a recording in the calibration CSV's columns (a simulated neck's
    // clean 12 s at 10 Hz, without `t`), WHEN `sweep --models --data --rate 10 --out`, THEN
    // it writes the summary and every case (8 sensors x 18 kinds x 8 onsets), with sizes in
    // standard deviations of the channel; the options that only make sense for simulated
    // necks are refused, and so is `--models` without `--data`.
    let d = scratch("sweep-recording");
    let b = firmware_sim::fitted::fitted_neck_at(
        Design::Variant.params(),
        2,
        20,
        10.0,
        firmware_sim::sweep::TRAJECTORY_S,
    );
    std::fs::write(d.join("m.bin"), b.blob.bytes()).unwrap();
    let rec = neck_io::Calibration {
        readings: b.trajectory.iter().map(|s| s.readings).collect(),
        poses: b.trajectory.iter().map(|s| s.true_pose).collect(),
        lines: Vec::new(),
        file: d.join("rec.csv"),
    };
    std::fs::write(d.join("rec.csv"), rec.to_csv()).unwrap();
    let sweep = |extra: &[&str]| {
        Command::new(BIN)
            .arg("sweep")
            .arg("--models")
            .arg(d.join("m.bin"))
            .arg("--data")
            .arg(d.join("rec.csv"))
            .args(extra)
            .output()
            .unwrap()
    };
    let o = sweep(&[
        "--rate",
        "10",
        "--quiet",
        "--out",
        d.join("out").to_str().unwrap(),
    ]);
    let out = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{o:?}");
    assert!(out.starts_with("Recording `"), "{out}");
    assert!(out.contains("at 10 Hz"), "{out}");
    assert!(
        out.contains("| step 3 sd |") && out.contains("| drift 0.1 sd/s |"),
        "{out}"
    );
    let csv = std::fs::read_to_string(d.join("out/sweep.csv")).unwrap();
    assert_eq!(csv.lines().count(), 1 + 8 * 18 * 8);
    assert!(d.join("out/sweep.md").exists());
    for bad in [
        &["--seeds", "1"][..],
        &["--design", "variant"],
        &["--rate", "0"],
    ] {
        let o = sweep(bad);
        assert_eq!(o.status.code(), Some(2), "{bad:?}: {o:?}");
    }
    let o = Command::new(BIN)
        .args(["sweep", "--models"])
        .arg(d.join("m.bin"))
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
}

#[test]
fn sweep_faults_groups_writes_its_own_summary_and_a_row_per_case() {
    // GIVEN the design with two converter groups, WHEN `sweep --faults groups` at 10 Hz on
    // one seed and one onset per kind of motion, THEN its summary names the multi-fault sweep,
    // sweep.csv has the multi-fault columns and one row per case (2 groups × 14 faults × 2
    // onsets), and `--faults` is refused on a recording.
    let d = scratch("sweep-groups");
    let out = d.join("out");
    let o = Command::new(BIN)
        .args(["sweep", "--faults", "groups", "--design", "sensor-board"])
        .args([
            "--rate", "10", "--seeds", "1", "--onsets", "1", "--quiet", "--out",
        ])
        .arg(&out)
        .output()
        .unwrap();
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{o:?}");
    assert!(
        text.starts_with("Multi-fault sweep `--faults groups` of design `sensor-board` at 10 Hz"),
        "{text}"
    );
    assert!(
        text.contains("| group offset 4 mm, adc-tendons |"),
        "{text}"
    );
    assert!(text.contains("| group gain 5%, adc-extra |"), "{text}");
    let csv = std::fs::read_to_string(out.join("sweep.csv")).unwrap();
    let mut lines = csv.lines();
    let header = firmware_sim::sweep::SET_COLUMNS.join(",");
    assert_eq!(lines.next(), Some(header.as_str()));
    assert_eq!(lines.count(), 2 * 14 * 2);
    assert_eq!(
        std::fs::read_to_string(out.join("sweep.md"))
            .unwrap()
            .trim_end(),
        text.trim_end()
    );
    let o = Command::new(BIN)
        .args([
            "sweep", "--faults", "pairs", "--models", "m.bin", "--data", "r.csv",
        ])
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(2), "{o:?}");
}

#[test]
fn report_takes_a_list_of_seeds_or_a_count() {
    // GIVEN `report --seeds 3,5`, THEN it runs two necks; `--seed-count N` is the count and
    // cannot be given with a list; `matrix --variant` is gone (`--design variant`).
    let d = scratch("report-seeds");
    let o = Command::new(BIN)
        .args([
            "report",
            "--seeds",
            "3,5",
            "--dynamic-seconds",
            "1",
            "--quiet",
            "--out",
        ])
        .arg(&d)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let md = std::fs::read_to_string(d.join("report.md")).unwrap();
    assert!(md.contains("\n2 seeds (necks)"), "{md}");
    for args in [
        &["report", "--seeds", "1,2", "--seed-count", "2"][..],
        &["matrix", "--variant"],
    ] {
        let o = Command::new(BIN).args(args).output().unwrap();
        assert_eq!(o.status.code(), Some(2), "{args:?}");
    }
}
