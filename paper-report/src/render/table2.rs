//! Table 2 (the ablation: fits and training-set sizes, 8 sensors) with the paper's column, and
//! table2.csv.

use neck_host::table;
use std::fmt::Write as _;

use super::fmt_ms;
use crate::paper;
use crate::results::SeedEvaluation;
use crate::rows::{table2_rows, Test};
use crate::stats::{errors_of, pool};

/// Table 2 as markdown, and table2.csv.
pub(super) fn render(r: &[SeedEvaluation]) -> (String, String) {
    let mut md = String::new();
    let _ = writeln!(md, "## Table 2: ablation\n");
    let _ = writeln!(
        md,
        "{}",
        table::header([
            "",
            "Position error (mm)",
            "Orientation error (deg)",
            "sd of seed means (mm / deg)",
            "paper, real neck (mm / deg)",
        ])
    );
    let mut csv = String::from(
        "row,pos_mean_mm,pos_sd_mm,ori_mean_deg,ori_sd_deg,seed_sd_pos_mm,seed_sd_ori_deg\n",
    );
    for row in table2_rows() {
        let name = row.table2_label();
        let p = pool(&errors_of(r, row, Test::Static));
        let paper = paper::table2(&row)
            .map(|v| v.to_string())
            .unwrap_or_default();
        // The paper's cell is appended by hand: a row without a paper value has always ended
        // in `|  |` (two spaces), where the writer's empty cell is `| |`.
        let _ = writeln!(
            md,
            "{} {paper} |",
            table::row([
                name.to_string(),
                fmt_ms(&p.pos, 3),
                fmt_ms(&p.ori, 3),
                format!("{:.3} / {:.3}", p.seed_pos_sd, p.seed_ori_sd),
            ])
        );
        let _ = writeln!(
            csv,
            "\"{name}\",{:.5},{:.5},{:.5},{:.5},{:.5},{:.5}",
            p.pos.mean, p.pos.sd, p.ori.mean, p.ori.sd, p.seed_pos_sd, p.seed_ori_sd
        );
    }
    (md, csv)
}
