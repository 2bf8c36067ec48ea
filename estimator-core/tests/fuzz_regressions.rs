//! Replays the fuzz targets' saved inputs on stable, in CI: every file of
//! `fuzz/regressions/<target>/` (inputs that once made a target fail) and the seeds, through
//! the targets' own code (`fuzz/fuzz_targets/common.rs`), plus hand-written edge cases.

#[path = "../../fuzz/fuzz_targets/common.rs"]
mod fuzz_common;

use std::path::Path;

fn files(dir: &str) -> Vec<(String, Vec<u8>)> {
    let d = Path::new(env!("CARGO_MANIFEST_DIR")).join("..").join(dir);
    // A regression directory holds no file until a target has failed once (git keeps no
    // empty directory): missing is empty.
    let Ok(entries) = std::fs::read_dir(&d) else {
        assert!(
            dir.starts_with("fuzz/regressions"),
            "{} missing",
            d.display()
        );
        return Vec::new();
    };
    let mut out: Vec<(String, Vec<u8>)> = entries
        .filter_map(|e| e.ok())
        .filter(|e| e.path().is_file() && e.path().extension().is_none_or(|x| x != "md"))
        .map(|e| {
            let p = e.path();
            (p.display().to_string(), std::fs::read(&p).unwrap())
        })
        .collect();
    out.sort();
    out
}

#[test]
fn saved_step_inputs_keep_the_contract() {
    let mut n = 0;
    for dir in ["fuzz/regressions/step", "fuzz/seeds/step"] {
        for (name, data) in files(dir) {
            eprintln!("{name}");
            fuzz_common::step_input(&data);
            n += 1;
        }
    }
    assert!(n >= 10, "the step seeds are there");
}

#[test]
fn saved_from_bytes_inputs_are_handled() {
    for dir in ["fuzz/regressions/from_bytes", "fuzz/blobs"] {
        for (name, data) in files(dir) {
            eprintln!("{name}");
            fuzz_common::from_bytes_input(&data);
        }
    }
}

/// Steps of 8 equal bit patterns, after a control byte.
fn steps(ctl: u8, patterns: &[u32]) -> Vec<u8> {
    let mut v = vec![ctl];
    for p in patterns {
        for _ in 0..8 {
            v.extend(p.to_le_bytes());
        }
    }
    v
}

#[test]
fn edge_bit_patterns_keep_the_contract() {
    let special = [
        0u32,
        0x8000_0000, // -0
        0x0000_0001, // smallest subnormal
        0x7f7f_ffff, // f32::MAX
        0xff7f_ffff, // f32::MIN
        0x7f80_0000, // +inf
        0xff80_0000, // -inf
        0x7fc0_0000, // NaN
        0xffff_ffff, // NaN with every payload bit
        0x42c8_0000, // 100.0, inside the range
    ];
    for ctl in 0..8u8 {
        fuzz_common::step_input(&steps(ctl, &special));
        // Each pattern held for a while (stale and re-admission timers), then mixed.
        let held: Vec<u32> = special.iter().flat_map(|&p| [p; 8]).collect();
        fuzz_common::step_input(&steps(ctl, &held));
    }
    // Real readings with one sensor cycling through the special values.
    let set = &fuzz_common::sets()[0];
    let c = fuzz_common::centre(set);
    for sensor in 0..8 {
        let mut data = vec![0u8];
        for (k, &p) in special.iter().cycle().take(80).enumerate() {
            for (i, v) in c.iter().enumerate() {
                let x = if i == sensor {
                    f32::from_bits(p)
                } else {
                    v + 0.01 * k as f32
                };
                data.extend(x.to_bits().to_le_bytes());
            }
        }
        fuzz_common::step_input(&data);
    }
}
