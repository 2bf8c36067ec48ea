//! The command line's vocabulary: the calibration size is `--train-rows` and the fit's
//! penalty `--penalty`; the names they had (`--rows`, `--fit`) stay as aliases and mean
//! exactly the same.

use cli_harness::Cli;

const CLI: Cli = Cli {
    bin: env!("CARGO_BIN_EXE_host-trainer"),
    name: "host-trainer",
    tmp: env!("CARGO_TARGET_TMPDIR"),
    tag: "ht-vocabulary",
};

#[test]
fn the_old_option_names_fit_the_same_blob() {
    // GIVEN a calibration of 30 poses, WHEN fitted on 25 with plain least squares once under
    // the new names and once under the old ones, THEN both blobs are byte for byte the same
    // and differ from the default fit (so the options were taken, not ignored).
    let d = CLI.scratch("aliases");
    let data = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/calib30.csv");
    let fit = |name: &str, extra: &[&str]| {
        let out = d.join(name);
        let mut args: Vec<&dyn AsRef<std::ffi::OsStr>> =
            vec![&"fit", &"--data", &data, &"--out", &out];
        for a in extra {
            args.push(a);
        }
        let (code, stderr) = CLI.run(&args);
        assert_eq!(code, Some(0), "{name}: {stderr}");
        std::fs::read(&out).unwrap()
    };
    let new = fit("new.bin", &["--train-rows", "25", "--penalty", "plain"]);
    let old = fit("old.bin", &["--rows", "25", "--fit", "plain"]);
    let default = fit("default.bin", &[]);
    assert_eq!(new, old, "the aliases mean the same options");
    assert_ne!(
        new, default,
        "--train-rows 25 --penalty plain changed the fit"
    );
}
