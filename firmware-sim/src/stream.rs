//! Sensor streams: the simulator's output CSV and what `replay` reads.

use std::path::Path;

use neck_io::{DataError, Record, POSE_COLUMNS, SENSOR_COLUMNS};

use neck_sim::faults::{inject, Fault, FaultMode};
use neck_sim::neck::{Pose, Units};
use neck_sim::trajectory::Sample;

use crate::sweep::FREEZE_DUE_MM;

/// [`Stream::visible`]: `fault_mask` with each freeze held back until the true reading
/// `clean` has moved [`FREEZE_DUE_MM`] (in the sensor's units) from the frozen one.
fn visible_faults(
    t: &[f64],
    clean: &[[f64; 8]],
    readings: &[[f64; 8]],
    fault_mask: &[u8],
    faults: &[Fault],
    units: &[Units; 8],
) -> Vec<u8> {
    let mut seen = 0u8;
    let mut prev = 0u8;
    (0..t.len())
        .map(|i| {
            let acting = fault_mask[i];
            // A fault that ends or starts again is seen anew.
            seen &= acting & prev;
            prev = acting;
            let mut hidden = 0u8;
            for f in faults.iter().filter(|f| f.active(t[i])) {
                let s = f.sensor;
                if matches!(f.kind, FaultMode::Freeze) && seen & (1 << s) == 0 {
                    let far =
                        (clean[i][s] - readings[i][s]).abs() >= FREEZE_DUE_MM * units[s].per_mm;
                    if far {
                        seen |= 1 << s;
                    } else {
                        hidden |= 1 << s;
                    }
                }
            }
            acting & !hidden
        })
        .collect()
}

/// A stream of readings at a fixed rate, with the truth behind it.
#[derive(Clone, Debug, PartialEq)]
pub struct Stream {
    /// Time of each sample (s).
    pub t: Vec<f64>,
    /// Readings `l1..l8` as delivered (faults applied; NaN allowed).
    pub readings: Vec<[f64; 8]>,
    /// True pose (mm, deg).
    pub true_pose: Vec<Pose>,
    /// Faults acting at each sample (bit `i` = sensor `l{i+1}`).
    pub fault_mask: Vec<u8>,
    /// Of those, the faults a detector can see: a freeze from the first sample at which the
    /// sensor's true reading is [`FREEZE_DUE_MM`] from its frozen value (a still sensor that
    /// reads what it should is not wrong yet), every other fault from its onset.
    pub visible: Vec<u8>,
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
        let visible = visible_faults(&t, &clean, &readings, &fault_mask, faults, units);
        Stream {
            t,
            readings,
            true_pose: samples.iter().map(|s| s.true_pose).collect(),
            fault_mask,
            visible,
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

    /// CSV text: `t,l1..l8,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg,fault_mask` (a missing reading
    /// as `NaN`).
    pub fn to_csv(&self) -> String {
        neck_io::write::to_string(|w| {
            w.header(
                std::iter::once("t")
                    .chain(SENSOR_COLUMNS)
                    .chain(POSE_COLUMNS)
                    .chain(["fault_mask"]),
            )?;
            let mut rec = Record::new();
            for i in 0..self.len() {
                rec.clear().fixed(self.t[i], 6);
                for v in &self.readings[i] {
                    if v.is_nan() {
                        rec.cell("NaN");
                    } else {
                        rec.fixed(v, 5);
                    }
                }
                for v in &self.true_pose[i] {
                    rec.fixed(v, 5);
                }
                rec.cell(self.fault_mask[i]);
                w.row(&rec)?;
            }
            Ok(())
        })
    }

    /// Writes the CSV (all or nothing).
    pub fn write(&self, path: &Path) -> Result<(), DataError> {
        neck_io::write_file(path, self.to_csv().as_bytes(), &[])
    }
}
