//! `inspect` prints the parity check's minimal detectable bias: a
//! table with the pose free in six components and one on the neck's shapes, each with every
//! sensor, pair and group of four and the groups' common offsets.

use cli_harness::Cli;
use neck_host::calibration::to_calibration;
use neck_sim::neck::Neck;
use neck_sim::trajectory::calibration_poses;
use std::process::Command;

const CLI: Cli = Cli {
    bin: env!("CARGO_BIN_EXE_host-trainer"),
    name: "host-trainer",
    tmp: env!("CARGO_TARGET_TMPDIR"),
    tag: "ht-inspect-mdb",
};

/// The rows of the two tables after the "minimal detectable bias" heading.
fn tables() -> (String, Vec<Vec<String>>, Vec<Vec<String>>) {
    let d = CLI.scratch("default");
    let data = d.join("calib.csv");
    let mut neck = Neck::with_params(neck_sim::design::Design::Default.params(), 5);
    to_calibration(&calibration_poses(&mut neck, 200, 5), &data)
        .write(&data)
        .unwrap();
    let models = d.join("models.bin");
    let (code, stderr) = CLI.run(&[&"fit", &"--data", &data, &"--out", &models]);
    assert_eq!(code, Some(0), "{stderr}");
    let out = Command::new(CLI.bin)
        .args(["inspect", "--models"])
        .arg(&models)
        .output()
        .unwrap();
    assert!(out.status.success());
    let text = String::from_utf8(out.stdout).unwrap();
    let from = text
        .find("minimal detectable bias")
        .expect("the MDB section");
    let mut blocks: Vec<Vec<Vec<String>>> = vec![];
    let mut in_table = false;
    for line in text[from..].lines() {
        if line.starts_with("| sensor or set") {
            blocks.push(vec![]);
            in_table = true;
        } else if line.starts_with("|---") {
        } else if in_table && line.starts_with('|') {
            let cells = line
                .trim_matches('|')
                .split('|')
                .map(|c| c.trim().to_string())
                .collect();
            blocks.last_mut().unwrap().push(cells);
        } else {
            in_table = false;
        }
    }
    assert_eq!(blocks.len(), 2, "{text}");
    let shapes = blocks.pop().unwrap();
    (text[from..].to_string(), blocks.pop().unwrap(), shapes)
}

#[test]
fn every_sensor_pair_and_group_with_its_pose_effect() {
    let (text, free, shapes) = tables();
    // 8 sensors, 28 pairs, 2 groups, 2 common offsets.
    assert_eq!(free.len(), 40, "{text}");
    assert_eq!(shapes.len(), 40, "{text}");
    assert_eq!(free[0][0], "l1");
    assert_eq!(free[8][0], "l1,l2");
    assert_eq!(free[36][0], "l1,l2,l3,l4");
    assert_eq!(free[39][0], "l5,l6,l7,l8 common offset");
    assert!(text.contains("the tails cost"), "{text}");
    // Six pose components absorb six directions of eight: a bias on four sensors can hide.
    assert_eq!(free[36][1], "undetectable");
    assert_eq!(free[37][1], "undetectable");
    // On the neck's four shapes every set is detectable: a bias of k sensors at the limit is
    // at least the level in norm (a residual of at most one per unit bias), so its largest
    // component at least level/√k (the level itself for one sensor); its worst over the
    // spread (the centre included) is at least the centre's, and its pose effect finite.
    let level: f64 = text
        .split("level ")
        .nth(1)
        .and_then(|s| s.split(' ').next())
        .unwrap()
        .parse()
        .unwrap();
    for row in &shapes {
        let sigma: f64 = row[3].parse().unwrap_or_else(|_| panic!("{row:?}"));
        let worst: f64 = row[5].parse().unwrap();
        let k = row[1].split(" / ").count() as f64;
        assert!(sigma >= level / k.sqrt() && worst >= sigma, "{row:?}");
        let pose: Vec<f64> = row[4].split(" / ").map(|v| v.parse().unwrap()).collect();
        assert!(pose.iter().all(|v| v.is_finite() && *v >= 0.0), "{row:?}");
    }
}
