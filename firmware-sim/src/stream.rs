//! Sensor streams: the simulator's output CSV and what `replay` reads.

use std::path::Path;

use host_trainer::csv::{write_file, DataError, POSE_COLUMNS};

use crate::faults::{inject, Fault};
use crate::neck::{Pose, Units};
use crate::trajectory::Sample;

/// A stream of readings at a fixed rate, with the truth behind it.
#[derive(Clone, Debug, PartialEq)]
pub struct Stream {
    /// Time of each sample (s).
    pub t: Vec<f64>,
    /// Readings `l1..l8` as delivered (faults applied; NaN allowed).
    pub readings: Vec<[f64; 8]>,
    /// True pose (mm, deg).
    pub truth: Vec<Pose>,
    /// Faults acting at each sample (bit `i` = sensor `l{i+1}`).
    pub fault_mask: Vec<u8>,
}

impl Stream {
    /// A stream from simulated samples with `faults` injected (magnitudes in mm of length,
    /// converted to each sensor's `units`; see [`inject`]).
    pub fn from_samples(
        samples: &[Sample],
        faults: &[Fault],
        units: &[Units; 8],
        seed: u64,
    ) -> Stream {
        let t: Vec<f64> = samples.iter().map(|s| s.t).collect();
        let clean: Vec<[f64; 8]> = samples.iter().map(|s| s.readings).collect();
        let (readings, fault_mask) = inject(&t, &clean, faults, units, seed);
        Stream {
            t,
            readings,
            truth: samples.iter().map(|s| s.true_pose).collect(),
            fault_mask,
        }
    }

    /// Number of samples.
    pub fn len(&self) -> usize {
        self.t.len()
    }

    /// Whether empty.
    pub fn is_empty(&self) -> bool {
        self.t.is_empty()
    }

    /// CSV text: `t,l1..l8,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg,fault_mask`.
    pub fn to_csv(&self) -> String {
        let mut s = String::with_capacity(self.len() * 160);
        s.push_str("t,l1,l2,l3,l4,l5,l6,l7,l8,");
        s.push_str(&POSE_COLUMNS.join(","));
        s.push_str(",fault_mask\n");
        for i in 0..self.len() {
            use std::fmt::Write;
            let _ = write!(s, "{:.6}", self.t[i]);
            for v in &self.readings[i] {
                if v.is_nan() {
                    s.push_str(",NaN");
                } else {
                    let _ = write!(s, ",{v:.5}");
                }
            }
            for v in &self.truth[i] {
                let _ = write!(s, ",{v:.5}");
            }
            let _ = writeln!(s, ",{}", self.fault_mask[i]);
        }
        s
    }

    /// Writes the CSV.
    pub fn write(&self, path: &Path) -> Result<(), DataError> {
        write_file(path, self.to_csv().as_bytes())
    }
}
