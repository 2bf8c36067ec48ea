//! The sweep on a recorded stream and the user's blob (sizes in standard deviations of each
//! channel over the blob's calibration).

use super::run::{run_cases, Prepared};
use super::*;

/// A recorded stream: readings `l1..l8` as delivered, and the reference pose of each sample
/// (from a tracking system; the trusted error is measured against it, noise included).
#[derive(Clone, Debug, Default)]
pub struct Recording {
    /// Readings, one row per sample.
    pub readings: Vec<[f64; 8]>,
    /// Reference poses (mm, deg).
    pub poses: Vec<Pose>,
}

/// How a fault of one standard deviation shows on each channel of `rec` read through `set`:
/// the blob's standardisation scale (the channel's spread over its calibration), whole-number
/// steps where every recorded reading is a whole number (converter counts: a bias is rounded
/// like the converter would), and the blob's rails (a biased reading is clipped at them).
fn recorded_units(set: &ModelSet<'_>, rec: &Recording) -> [Units; 8] {
    let scale = set.header().scale;
    let (lo, hi) = set.rails();
    std::array::from_fn(|s| {
        let counts = rec
            .readings
            .iter()
            .all(|r| r[s].is_finite() && r[s].fract() == 0.0);
        Units {
            per_mm: f64::from(scale[s]),
            step: if counts { 1.0 } else { 0.0 },
            rail: (f64::from(lo[s]), f64::from(hi[s])),
        }
    })
}

/// The sweep on a recording with the blob `set` fitted on its neck's calibration: every case
/// of `opts` (sizes in standard deviations of each channel, [`Source::Recorded`]) injected on
/// the recorded readings at onsets spread over the stream, half where the neck holds (or
/// moves slowly) and half where it moves; the recording itself is the clean stream. Its sample
/// times are `i / opts.rate_hz`. The sweep carries each sensor's minimal detectable bias under
/// the blob's parity check, for its verdict ([`Sweep::verdicts`]).
pub fn run_recorded(
    opts: &SweepOptions,
    set: &ModelSet<'_>,
    rec: &Recording,
    config: Config,
    progress: Option<OnProgress<'_>>,
) -> Sweep {
    let progress = WorkCounter::new(opts.work(), progress);
    let n = rec.readings.len().min(rec.poses.len());
    let prepared = Prepared {
        seed: 0,
        set,
        units: recorded_units(set, rec),
        t: (0..n).map(|i| i as f64 / opts.rate_hz).collect(),
        clean: rec.readings[..n].to_vec(),
        truth: rec.poses[..n].to_vec(),
        moving: moving_recorded(&rec.poses[..n]),
    };
    let result = run_cases(opts, &prepared, config, &progress);
    Sweep {
        mdb: host_trainer::reliability::Layout::of(set)
            .ok()
            .map(|l| l.sensor_mdb_sd()),
        ..Sweep::gather(opts, vec![(0, result)])
    }
}
