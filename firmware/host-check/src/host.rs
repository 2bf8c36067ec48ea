//! What several subcommands share: the blob as the image holds it, the host run of one
//! scenario, and the property each scenario's name promises.

use std::path::Path;

use estimator_core::{Estimate, Estimator, ModelSet, Status};
use qemu_protocol::status_word;

use crate::error::{Error, Result};

/// The blob at a 4-byte aligned address (as `AlignedBlob` places it on the MCU).
pub struct Blob {
    words: Vec<u32>,
    len: usize,
}

impl Blob {
    /// Reads `path`.
    pub fn read(path: &Path) -> Result<Blob> {
        let bytes = std::fs::read(path).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })?;
        let mut words = vec![0u32; bytes.len().div_ceil(4)];
        let dst = bytemuck::cast_slice_mut::<u32, u8>(&mut words);
        for (d, s) in dst.iter_mut().zip(&bytes) {
            *d = *s;
        }
        Ok(Blob {
            words,
            len: bytes.len(),
        })
    }

    /// The blob's bytes.
    pub fn bytes(&self) -> &[u8] {
        let all = bytemuck::cast_slice::<u32, u8>(&self.words);
        all.get(..self.len).unwrap_or(all)
    }

    /// The model set, as the image loads it at boot.
    pub fn model_set(&self, path: &Path) -> Result<ModelSet<'_>> {
        ModelSet::from_bytes(self.bytes()).map_err(|e| Error::Blob {
            path: path.to_path_buf(),
            reason: format!("{e:?}"),
        })
    }
}

/// Host run of one scenario, exactly as the image runs it: a fresh estimator, the prefix, then
/// the measured step. Returns the estimate of the last prefix step (if any) and of the step.
pub fn run_scenario(
    set: &ModelSet<'_>,
    prefix: &[[f32; 8]],
    step: &[f32; 8],
) -> (Option<Estimate>, Estimate) {
    let mut est = Estimator::new(set);
    let mut last = None;
    for r in prefix {
        last = Some(est.step(r));
    }
    (last, est.step(step))
}

/// What makes each scenario what its name says; checked on the host run (by `gen` when it
/// chooses the steps, by `compare` on every check).
pub fn property(name: &'static str, before: Option<&Estimate>, e: &Estimate) -> Result<()> {
    let n = e.faulty.count_ones();
    let stage2 = estimator_core::masks::STAGE_LEN[0];
    let ok = match name {
        "nominal" => e.status == Status::Nominal && e.faulty == 0,
        "one_zero_fault" => n == 1 && e.status == Status::Degraded,
        // The step on which the fault appears: the nominal test fails, so the search goes on
        // (isolated at once, or more stages searched; the detector may wait for a second look).
        "new_fault" => {
            before.is_some_and(|b| b.faulty == 0 && b.status == Status::Nominal)
                && (e.status != Status::Nominal || usize::from(e.evaluations) > stage2)
        }
        "two_faults" => n == 2 && e.status == Status::Degraded,
        "three_faults" => n == 3 && e.status == Status::Degraded,
        "four_faults" => n == 4 && e.status == Status::Degraded,
        "nan_reading" => e.invalid != 0,
        // The heaviest search gen found, step by step: each step searches one stage beyond
        // stage 2 (detector::MAX_DEEPER_STAGES): stage 3, twice the nominal models more, and
        // the search carries on at stage 4 on the next step.
        "worst" => usize::from(e.evaluations) >= 3 * stage2 && e.search_stage == 4,
        "worst_next" => before.is_some_and(|b| b.search_stage == 4),
        _ => true,
    };
    if ok {
        Ok(())
    } else {
        Err(Error::Property {
            name,
            status: status_word(e.status),
            faulty: e.faulty,
            evaluations: e.evaluations,
        })
    }
}
