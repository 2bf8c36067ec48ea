//! The sample rate of `replay`: inferred from the stream's `t`, given by `--rate`, or 300 Hz;
//! it sets the estimator's sample period and the output `t` of a stream without `t`.

use std::path::{Path, PathBuf};
use std::process::Command;

use estimator_core::{Config, ModelKind, ModelSet};
use firmware_sim::replay::{replay_file, stream_rate};
use firmware_sim::simulation::{fit_blob, simulate, split};
use neck_host::calibration::to_calibration;
use neck_io::ESTIMATE_HEADER;

const BIN: &str = env!("CARGO_BIN_EXE_firmware-sim");

/// A blob and `rows` samples of a simulated trajectory (at 300 Hz), in a scratch directory.
fn setup(name: &str, rows: usize) -> (PathBuf, Vec<[f64; 8]>) {
    let sim = simulate(4, 40, 2.0);
    let calib = to_calibration(&sim.calib, Path::new("calib.csv"));
    let (train, _) = split(&calib, 20, 4);
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("fs-rate-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    std::fs::write(
        d.join("models.bin"),
        fit_blob(&train, ModelKind::Quadratic, 4).unwrap(),
    )
    .unwrap();
    let readings = sim
        .trajectory
        .iter()
        .take(rows)
        .map(|s| s.readings)
        .collect();
    (d, readings)
}

fn csv(t: Option<&dyn Fn(usize) -> f64>, readings: &[[f64; 8]]) -> String {
    let mut s = String::from(if t.is_some() {
        "t,l1,l2,l3,l4,l5,l6,l7,l8\n"
    } else {
        "l1,l2,l3,l4,l5,l6,l7,l8\n"
    });
    for (k, r) in readings.iter().enumerate() {
        let mut cells: Vec<String> = r.iter().map(|v| format!("{v:.5}")).collect();
        if let Some(t) = t {
            cells.insert(0, format!("{:.6}", t(k)));
        }
        s.push_str(&cells.join(","));
        s.push('\n');
    }
    s
}

fn t_column(out: &Path) -> Vec<String> {
    let text = std::fs::read_to_string(out).unwrap();
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(ESTIMATE_HEADER));
    lines
        .map(|l| l.split(',').next().unwrap().to_string())
        .collect()
}

#[test]
fn the_rate_is_inferred_from_t_at_100_hz() {
    // GIVEN a stream at 100 Hz with a t column (starting at 12.5 s, one time repeated)
    let (d, readings) = setup("t100", 200);
    let t = |k: usize| 12.5 + (k + usize::from(k > 50)) as f64 / 100.0;
    let input = d.join("stream.csv");
    std::fs::write(&input, csv(Some(&t), &readings)).unwrap();
    assert!((stream_rate(&input).unwrap().unwrap() - 100.0).abs() < 1e-6);
    // WHEN it is replayed without --rate
    let blob = std::fs::read(d.join("models.bin")).unwrap();
    let buf = neck_host::BlobBuf::new(&blob);
    let set = ModelSet::from_bytes(buf.bytes()).unwrap();
    let out = d.join("est.csv");
    let s = replay_file(&set, Config::default(), None, &input, &out, |_, _| {}).unwrap();
    // THEN the estimator runs at 100 Hz and the output t is the input's
    assert!((s.rate_hz - 100.0).abs() < 1e-6, "{}", s.rate_hz);
    let ts = t_column(&out);
    assert_eq!(ts.len(), 200);
    assert_eq!(
        (ts[0].as_str(), ts[199].as_str()),
        ("12.500000", "14.500000")
    );
    // AND a 300 Hz stream whose t is written to the microsecond is at 300 Hz, to the
    // sample of its stale window
    let t300 = |k: usize| k as f64 / 300.0;
    let at300 = d.join("t300.csv");
    std::fs::write(&at300, csv(Some(&t300), &readings)).unwrap();
    let rate = stream_rate(&at300).unwrap().unwrap();
    assert!((rate - 300.0).abs() < 1e-3, "{rate}");
    let config = Config::default()
        .with_sample_period_s((1.0 / rate) as f32)
        .unwrap();
    assert_eq!(config.stale_samples(), 150);
    // AND a stream without t is replayed at 300 Hz
    let plain = d.join("plain.csv");
    std::fs::write(&plain, csv(None, &readings)).unwrap();
    assert_eq!(stream_rate(&plain).unwrap(), None);
    let s = replay_file(&set, Config::default(), None, &plain, &out, |_, _| {}).unwrap();
    assert_eq!(s.rate_hz, 300.0);
    assert_eq!(t_column(&out)[3], "0.010000");
}

#[test]
fn without_t_the_rate_option_gives_the_output_t() {
    // GIVEN a stream without t, at 10 Hz
    let (d, readings) = setup("rate10", 30);
    let input = d.join("stream.csv");
    std::fs::write(&input, csv(None, &readings)).unwrap();
    let out = d.join("est.csv");
    // WHEN it is replayed with --rate 10
    let run = Command::new(BIN)
        .arg("replay")
        .arg("--models")
        .arg(d.join("models.bin"))
        .arg("--input")
        .arg(&input)
        .arg("--output")
        .arg(&out)
        .args(["--rate", "10"])
        .output()
        .unwrap();
    assert_eq!(
        run.status.code(),
        Some(0),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    assert!(String::from_utf8_lossy(&run.stdout).contains("at 10 Hz"));
    // THEN its t column is row / 10 s
    let ts = t_column(&out);
    assert_eq!(ts.len(), 30);
    assert_eq!(
        (ts[0].as_str(), ts[1].as_str(), ts[29].as_str()),
        ("0.000000", "0.100000", "2.900000")
    );
    // AND a rate that is not a rate is refused
    let bad = Command::new(BIN)
        .arg("replay")
        .arg("--models")
        .arg(d.join("models.bin"))
        .arg("--input")
        .arg(&input)
        .arg("--output")
        .arg(&out)
        .args(["--rate", "0"])
        .output()
        .unwrap();
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--rate must be a positive"));
}
