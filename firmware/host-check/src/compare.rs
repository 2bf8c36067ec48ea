//! `host-check compare --models models.bin --run run.txt`: runs the image's scenarios on the
//! host and compares every field of the estimates the image printed: status, stage, masks and
//! evaluations exactly, pose, std and test ratios to 1e-5 relative (and counts the floats whose
//! bits agree).

use std::path::PathBuf;

use estimator_core::Estimate;
use qemu_protocol::parse::EstimateLine;
use qemu_protocol::status_word;

use crate::error::{Error, Result};
use crate::host::{property, run_scenario, Blob};
use crate::run::Run;
use crate::scenarios::SCENARIOS;

/// Arguments of `compare`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// The model blob the image embeds (models.bin).
    #[arg(long)]
    models: PathBuf,
    /// The image's output under QEMU (run.txt).
    #[arg(long)]
    run: PathBuf,
}

/// Largest relative difference of a float accepted between QEMU and the host.
const TOLERANCE: f64 = 1e-5;

/// How the floats of all scenarios compared.
#[derive(Debug, Default, PartialEq)]
struct Floats {
    compared: usize,
    bits_equal: usize,
    worst_rel: f64,
}

/// Runs `compare`.
pub fn run(a: &Args) -> Result<()> {
    let run = Run::read(&a.run)?;
    let blob = Blob::read(&a.models)?;
    let set = blob.model_set(&a.models)?;
    let mut floats = Floats::default();
    for sc in SCENARIOS.iter() {
        let (before, e) = run_scenario(&set, sc.prefix, &sc.step);
        property(sc.name, before.as_ref(), &e)?;
        println!(
            "{:<15} {:>7} insns  {:<10} stage {} faulty {:#04x} evaluations {:>3}  {}",
            sc.name,
            run.insns.get(sc.name).copied().unwrap_or(0),
            status_word(e.status),
            e.stage,
            e.faulty,
            e.evaluations,
            sc.what
        );
        let q = run.estimates.get(sc.name).ok_or_else(|| Error::Missing {
            path: a.run.clone(),
            what: format!("the image printed no estimate for {}", sc.name),
        })?;
        compare_one(q, &e, &mut floats).map_err(|what| Error::Mismatch {
            scenario: sc.name.to_string(),
            what,
        })?;
    }
    println!(
        "QEMU estimates = host estimates for {} scenarios: masks, status, stage, evaluations exact; {} of {} floats bit-identical, largest relative difference {:.1e} (tolerance 1e-5)",
        SCENARIOS.len(),
        floats.bits_equal,
        floats.compared,
        floats.worst_rel
    );
    Ok(())
}

/// One scenario: QEMU's estimate `q` against the host's `e`; the first difference found.
fn compare_one(
    q: &EstimateLine,
    e: &Estimate,
    floats: &mut Floats,
) -> std::result::Result<(), String> {
    let exact = [
        (
            "status",
            status_word(q.status).into(),
            status_word(e.status).into(),
        ),
        ("stage", q.stage.to_string(), e.stage.to_string()),
        (
            "faulty",
            format!("{:#04x}", q.faulty),
            format!("{:#04x}", e.faulty),
        ),
        (
            "invalid",
            format!("{:#04x}", q.invalid),
            format!("{:#04x}", e.invalid),
        ),
        (
            "stale",
            format!("{:#04x}", q.stale),
            format!("{:#04x}", e.stale),
        ),
        (
            "evaluations",
            q.evaluations.to_string(),
            e.evaluations.to_string(),
        ),
    ];
    for (k, got, want) in exact {
        if got != want {
            return Err(format!("{k}: QEMU {got}, host {want}"));
        }
    }
    for (k, qemu, host) in [
        ("pose", q.pose, e.pose),
        ("std", q.std, e.std),
        ("ratio", q.test_ratio, e.test_ratio),
    ] {
        for (d, (g, h)) in qemu.into_iter().zip(host).enumerate() {
            floats.compared += 1;
            if g.to_bits() == h.to_bits() {
                floats.bits_equal += 1;
                continue;
            }
            let rel = f64::from((g - h).abs()) / f64::from(h.abs().max(1.0));
            floats.worst_rel = floats.worst_rel.max(rel);
            // Same Rust code, IEEE-754 f32 on both sides, no contraction: differences can only
            // come from a different association or a libm difference.
            if rel.is_nan() || rel > TOLERANCE {
                return Err(format!("{k}[{d}]: QEMU {g}, host {h} (relative {rel:.2e})"));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use estimator_core::Status;
    use qemu_protocol::parse::{parse_line, Record};

    fn estimate() -> Estimate {
        Estimate {
            pose: [1.0, 2.0, 300.0, 4.0, 5.0, 6.0],
            std: [0.1; 6],
            faulty: 0x04,
            invalid: 0x04,
            stale: 0,
            saturated: 0,
            stage: 2,
            status: Status::Degraded,
            test_ratio: [0.5; 6],
            hypothesis_score: [0.0; 8],
            influence_score: 0.0,
            step_score: 0.0,
            search_stage: 0,
            parity_ratio: 0.0,
            reset_count: 0,
            sample: 0,
            evaluations: 28,
        }
    }

    /// What the image would print for `e`, read back.
    fn printed(e: &Estimate) -> EstimateLine {
        let l = qemu_protocol::estimate("s", e);
        match parse_line(std::str::from_utf8(l.bytes()).unwrap()) {
            Ok(Some(Record::Estimate(q))) => q,
            other => panic!("{other:?}"),
        }
    }

    #[test]
    fn equal_estimates_agree_bit_for_bit() {
        let e = estimate();
        let mut f = Floats::default();
        compare_one(&printed(&e), &e, &mut f).unwrap();
        assert_eq!((f.compared, f.bits_equal, f.worst_rel), (18, 18, 0.0));
    }

    #[test]
    fn differences_are_found() {
        let e = estimate();
        let mut q = printed(&e);
        q.pose[2] = 300.0 * (1.0 + 2e-6);
        let mut f = Floats::default();
        compare_one(&q, &e, &mut f).unwrap();
        assert_eq!(f.bits_equal, 17);
        q.pose[2] = 300.1;
        let m = compare_one(&q, &e, &mut f).unwrap_err();
        assert!(m.starts_with("pose[2]: QEMU 300.1, host 300"), "{m}");
        let mut q = printed(&e);
        q.faulty = 0x05;
        let m = compare_one(&q, &e, &mut Floats::default()).unwrap_err();
        assert_eq!(m, "faulty: QEMU 0x05, host 0x04");
        let mut q = printed(&e);
        q.std[0] = f32::NAN;
        assert!(compare_one(&q, &e, &mut Floats::default()).is_err());
    }
}
