//! The recording-like case in `data/sim-recording/` is what the `sensor-board` design makes.
//!
//! GIVEN the committed calib.csv and stream.csv (`firmware-sim simulate --design sensor-board
//! --rate 9 --seed 101 --duration 60`, see its README), WHEN the same neck, calibration and
//! trajectory are simulated again, THEN every reading is the same count and every pose the same
//! to the files' decimals: a change of the design shows here, and the files must then be made
//! again with the command of the README.

use neck_sim::design::Design;
use neck_sim::neck::Neck;
use neck_sim::trajectory::{calibration_poses, trajectory};

const SEED: u64 = 101;

/// Rows of a CSV file of numbers, after its header (checked against `header`).
fn rows(name: &str, header: &str) -> Vec<Vec<f64>> {
    let path = format!(
        "{}/../data/sim-recording/{name}",
        env!("CARGO_MANIFEST_DIR")
    );
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let mut lines = text.lines();
    assert_eq!(lines.next(), Some(header), "{path}");
    lines
        .map(|l| {
            l.split(',')
                .map(|c| c.parse().unwrap_or_else(|e| panic!("{path}: {c}: {e}")))
                .collect()
        })
        .collect()
}

#[test]
fn the_committed_sim_recording_is_what_the_sensor_board_design_makes() {
    let mut neck = Neck::with_params(Design::SensorBoard.params(), SEED);
    let calib = calibration_poses(&mut neck, 200, SEED);
    neck.reset_warm_start();
    let traj = trajectory(&mut neck, 60.0, 9.0, SEED + 1);

    let c = rows(
        "calib.csv",
        "l1,l2,l3,l4,l5,l6,l7,l8,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg",
    );
    assert_eq!(c.len(), calib.len());
    for (i, (row, s)) in c.iter().zip(&calib).enumerate() {
        assert_eq!(&row[..8], &s.readings[..], "calib row {i}");
        for k in 0..6 {
            assert!((row[8 + k] - s.tracked[k]).abs() < 1e-6, "calib row {i}");
        }
    }

    let s = rows(
        "stream.csv",
        "t,l1,l2,l3,l4,l5,l6,l7,l8,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg,fault_mask",
    );
    assert_eq!(s.len(), traj.len());
    assert_eq!(s.len(), 540);
    for (i, (row, x)) in s.iter().zip(&traj).enumerate() {
        assert!((row[0] - x.t).abs() < 1e-6, "stream row {i}");
        assert_eq!(&row[1..9], &x.readings[..], "stream row {i}");
        for k in 0..6 {
            assert!((row[9 + k] - x.true_pose[k]).abs() < 1e-5, "stream row {i}");
        }
        assert_eq!(row[15], 0.0);
    }
}
