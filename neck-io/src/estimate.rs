//! The estimate CSV (output of `firmware-sim replay`): one row per input row, the stable
//! columns of DESIGN.md, then the extension columns (a new one is appended at the end).

use std::io::Write;

use estimator_core::{Estimate, Status};

use crate::write::{CsvWriter, Record};

/// The columns of the estimate CSV, in order.
pub const ESTIMATE_COLUMNS: [&str; 24] = [
    "t",
    "x_mm",
    "y_mm",
    "z_mm",
    "rx_deg",
    "ry_deg",
    "rz_deg",
    "faulty_mask",
    "stage",
    "status",
    "std_x_mm",
    "std_y_mm",
    "std_z_mm",
    "std_rx_deg",
    "std_ry_deg",
    "std_rz_deg",
    "test_ratio",
    "invalid_mask",
    "stale_mask",
    "reset_count",
    "saturated_mask",
    "influence_score",
    "step_score",
    "search_stage",
];

/// Header of the estimate CSV (the columns joined by `,`).
pub const ESTIMATE_HEADER: &str = "t,x_mm,y_mm,z_mm,rx_deg,ry_deg,rz_deg,faulty_mask,stage,status,\
std_x_mm,std_y_mm,std_z_mm,std_rx_deg,std_ry_deg,std_rz_deg,test_ratio,invalid_mask,stale_mask,reset_count,\
saturated_mask,influence_score,step_score,search_stage";

/// The `status` word of the estimate CSV.
pub fn status_word(s: Status) -> &'static str {
    match s {
        Status::Nominal => "nominal",
        Status::Degraded => "degraded",
        Status::Unreliable => "unreliable",
    }
}

/// The cells of one estimate row: `t` to 6 decimals, pose, std, ratio and scores to 4.
pub fn estimate_record(rec: &mut Record, t: f64, e: &Estimate) {
    rec.clear();
    rec.fixed(t, 6);
    for v in &e.pose {
        rec.fixed(v, 4);
    }
    rec.cell(e.faulty).cell(e.stage).cell(status_word(e.status));
    for v in &e.std {
        rec.fixed(v, 4);
    }
    let ratio = e.test_ratio.iter().fold(0.0f32, |a, &b| a.max(b));
    rec.fixed(ratio, 4)
        .cell(e.invalid)
        .cell(e.stale)
        .cell(e.reset_count)
        .cell(e.saturated)
        .fixed(e.influence_score, 4)
        .fixed(e.step_score, 4)
        .cell(e.search_stage);
}

/// Writes estimate rows after the header.
#[derive(Debug)]
pub struct EstimateWriter<W: Write> {
    w: CsvWriter<W>,
    rec: Record,
}

impl<W: Write> EstimateWriter<W> {
    /// Writes the header to `w`.
    pub fn new(w: W) -> std::io::Result<Self> {
        let mut w = CsvWriter::new(w);
        w.header(ESTIMATE_COLUMNS)?;
        Ok(EstimateWriter {
            w,
            rec: Record::new(),
        })
    }

    /// Writes the row of `e` at time `t`.
    pub fn row(&mut self, t: f64, e: &Estimate) -> std::io::Result<()> {
        estimate_record(&mut self.rec, t, e);
        self.w.row(&self.rec)
    }

    /// Flushes and returns the destination.
    pub fn into_inner(self) -> std::io::Result<W> {
        self.w.into_inner()
    }
}
