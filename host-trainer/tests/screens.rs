//! The screens `fit` writes into the blob: a range that one absurd calibration value cannot
//! switch off, and the rails of saturating sensors. Base data: `tests/data/calib30.csv`.

use std::path::{Path, PathBuf};
use std::process::Command;

use estimator_core::{Estimator, Status};
use host_trainer::{train, TrainOptions, TrainWarning};
use neck_host::BlobBuf;
use neck_io::Calibration;

const BIN: &str = env!("CARGO_BIN_EXE_host-trainer");

fn base() -> Vec<Vec<String>> {
    std::fs::read_to_string(Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/calib30.csv"))
        .expect("tests/data/calib30.csv")
        .lines()
        .map(|l| l.split(',').map(str::to_string).collect())
        .collect()
}

fn write(name: &str, rows: &[Vec<String>]) -> PathBuf {
    let d = Path::new(env!("CARGO_TARGET_TMPDIR")).join(format!("ht-screens-{name}"));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    let p = d.join("calib.csv");
    let text: String = rows.iter().map(|r| r.join(",") + "\n").collect();
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn one_absurd_calibration_value_leaves_the_range_screen_on() {
    // GIVEN a calibration file whose l1 holds 1e30 on file line 6
    let mut rows = base();
    rows[5][0] = "1e30".into();
    let data = write("absurd", &rows);
    let out = data.with_file_name("models.bin");
    let run = Command::new(BIN)
        .args(["fit", "--data"])
        .arg(&data)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&run.stderr);
    // THEN fit succeeds, and warns naming the file, the line and the column
    assert_eq!(run.status.code(), Some(0), "{stderr}");
    assert!(
        stderr.contains(&format!(
            "host-trainer: warning: {}: row 6, column l1: 1e30 is far outside",
            data.display()
        )),
        "{stderr}"
    );
    assert!(
        stderr.contains("the row is not used for fitting"),
        "{stderr}"
    );
    // AND the range screen still flags a reading of 5000 mm as invalid
    let buf = BlobBuf::read(&out).unwrap();
    let set = buf.models(&out).unwrap();
    assert!(
        set.header().range_hi[0] < 200.0,
        "{:?}",
        set.header().range_hi
    );
    let mut est = Estimator::new(&set);
    let mut r: [f32; 8] = std::array::from_fn(|i| rows[2][i].parse().unwrap());
    assert_eq!(est.step(&r).invalid, 0);
    r[0] = 5000.0;
    let e = est.step(&r);
    assert_eq!((e.invalid, e.faulty), (1, 1));
}

#[test]
fn a_railed_calibration_column_gives_rails_in_the_blob() {
    // GIVEN l2 read by an ADC that saturates: every value above its 80th percentile reads
    // the rail, bit for bit (6 of 30 rows)
    let mut rows = base();
    let mut l2: Vec<f64> = rows[1..].iter().map(|r| r[1].parse().unwrap()).collect();
    l2.sort_by(f64::total_cmp);
    let rail = l2[23];
    for r in rows.iter_mut().skip(1) {
        if r[1].parse::<f64>().unwrap() >= rail {
            r[1] = format!("{rail}");
        }
    }
    let data = write("rail", &rows);
    let calib = Calibration::read(&data).unwrap();
    let trained = train(&calib, &TrainOptions::default()).unwrap();
    // THEN the blob carries l2's upper rail, and no other
    let h = &trained.header;
    assert_eq!(h.rail_hi[1], rail as f32);
    assert!(h.rail_lo.iter().all(|&v| v == f32::NEG_INFINITY));
    assert!((0..8)
        .filter(|&s| s != 1)
        .all(|s| h.rail_hi[s] == f32::INFINITY));
    // AND the models that read l2 were fitted on the 24 other rows: enough, no warning
    assert!(
        !trained
            .warnings
            .iter()
            .any(|w| matches!(w, TrainWarning::RailRowsKept { .. })),
        "{:?}",
        trained.warnings
    );
    // AND at run time a reading on the rail is saturated, not a fault
    let blob = BlobBuf::new(&trained.to_blob().unwrap());
    let set = blob.models(&data).unwrap();
    let mut est = Estimator::new(&set);
    let at_rail = calib.readings.iter().find(|r| r[1] >= rail).unwrap();
    let e = est.step(&at_rail.map(|v| v as f32));
    assert_eq!(
        (e.saturated, e.faulty, e.status),
        (0b10, 0, Status::Nominal)
    );
}
