//! The 3- and 4-sensor table (single stage-5 / stage-4 models) with the paper's values, why
//! some triples are weak (their blind directions), and subsets.csv.

use neck_host::table;
use std::fmt::Write as _;

use estimator_core::ModelKind;

use super::{fmt_ms, sensors_label};
use crate::geometry::{blind_direction, tension_jacobians};
use crate::options::ReportOptions;
use crate::paper;
use crate::results::SeedEvaluation;
use crate::rows::{Learned, SubsetGroup, SubsetPick};
use crate::stats::{spearman, subset_means, subset_seed_errors};
use neck_sim::neck::Neck;

/// The paper's single-model values in words.
fn paper_sentence() -> String {
    let v = |kind, sensors| {
        paper::subset(kind, sensors).map_or_else(
            || ("–".to_string(), "–".to_string()),
            |r| (r.pos.to_string(), r.ori.to_string()),
        )
    };
    let (l3, l4) = (v(ModelKind::Linear, 3), v(ModelKind::Linear, 4));
    let (p3, p4) = (v(ModelKind::Quadratic, 3), v(ModelKind::Quadratic, 4));
    format!(
        "Paper (real neck, which sensors not stated): linear 3 sensors {} mm / {}°, 4 sensors {} / {}; \
         polynomial 3 sensors {} / {}, 4 sensors {} / {}.",
        l3.0, l3.1, l4.0, l4.1, p3.0, p3.1, p4.0, p4.1
    )
}

/// The table as markdown (with the weak-triples section), and subsets.csv.
pub(super) fn render(opts: &ReportOptions, r: &[SeedEvaluation]) -> (String, String) {
    let mut md = String::new();
    let _ = writeln!(md);
    let _ = writeln!(
        md,
        "3 and 4 sensors: the single stage-5 / stage-4 models (20 poses, ridge unless marked). \
         \"all\" = mean over every triple / quadruple and seed; best / worst by mean position + orientation error over the seeds \
         (mm + deg), ± the sd of the per-seed means.\n"
    );
    let _ = writeln!(
        md,
        "{}\n\n{}",
        paper_sentence(),
        table::header([
            "",
            "sensors",
            "Position error (mm)",
            "Orientation error (deg)"
        ])
    );
    let mut csv = String::from("kind,fit,n_sensors,sensors,pos_mean_mm,ori_mean_deg\n");
    let mut weak = Vec::new();
    for group in SubsetGroup::all() {
        let (cfg, n_used) = (group.cfg, group.sensors);
        let means = subset_means(r, cfg, n_used);
        for (mask, p, o) in &means {
            let _ = writeln!(
                csv,
                "{},{},{n_used},\"{}\",{p:.5},{o:.5}",
                cfg.kind_label(),
                cfg.fit.label(),
                sensors_label(*mask)
            );
        }
        if means.is_empty() {
            continue;
        }
        let all_p = means.iter().map(|m| m.1).sum::<f64>() / means.len() as f64;
        let all_o = means.iter().map(|m| m.2).sum::<f64>() / means.len() as f64;
        let mut sorted = means.clone();
        sorted.sort_by(|a, b| (a.1 + a.2).total_cmp(&(b.1 + b.2)));
        let label = group.label();
        let _ = writeln!(
            md,
            "{}",
            table::row([
                format!("{label}, {}", SubsetPick::All.label()),
                format!("{} sets", means.len()),
                format!("{all_p:.3}"),
                format!("{all_o:.3}"),
            ])
        );
        let fmt_row = |mask: u8| {
            let (p, o) = subset_seed_errors(r, cfg, mask);
            (fmt_ms(&p, 3), fmt_ms(&o, 3))
        };
        let mut picks = Vec::new();
        if n_used == 4 {
            picks.push((SubsetPick::TendonsOnly, 0xf0));
        }
        picks.push((SubsetPick::Best, sorted[0].0));
        picks.push((SubsetPick::Worst, sorted[sorted.len() - 1].0));
        for (pick, m) in picks {
            let (p, o) = fmt_row(m);
            let _ = writeln!(
                md,
                "{}",
                table::row([format!("{label}, {}", pick.label()), sensors_label(m), p, o,])
            );
        }
        if n_used == 3 && cfg == Learned::QUADRATIC {
            weak = sorted;
        }
    }
    if !weak.is_empty() {
        weak_triples(&mut md, opts, &weak);
    }
    (md, csv)
}

/// Which triples are weak, from the geometry (seed 1's neck, linearised at mid tensions);
/// `weak`: (mask, mean position error, mean orientation error) of every triple, best first.
fn weak_triples(md: &mut String, opts: &ReportOptions, weak: &[(u8, f64, f64)]) {
    let neck = Neck::with_params(opts.params.clone(), 1);
    let (dq, dl) = tension_jacobians(&neck);
    let (lo, hi) = neck.tension_range();
    let t_sd = (hi - lo) / 12f64.sqrt();
    let _ = writeln!(
        md,
        "\n### Why some triples are weak\n\n\
         The neck's static poses form a 4-dimensional family (4 tendon tensions). Three readings cannot pin down 4 \
         coordinates: each triple is blind to one direction of tension change — the null space of its 3×4 reading \
         Jacobian ∂l/∂T. The table shows, for the 5 best and 5 worst triples (polynomial, ridge), the pose change along \
         that blind direction for one standard deviation of the calibration tensions ({t_sd:.1} N), linearised at mid-range \
         tensions on seed 1's neck, and its largest component. A regression can only predict that part of the pose \
         from its correlation with what the triple does see, so the blind-direction size predicts the error.\n"
    );
    let _ = writeln!(
        md,
        "{}",
        table::header([
            "rank",
            "sensors",
            "measured error (mm / deg)",
            "blind direction: position (mm)",
            "orientation (deg)",
            "largest component",
        ])
    );
    let used = |mask: u8| -> Vec<usize> { (0..8).filter(|s| mask & (1 << s) == 0).collect() };
    let nshow = 5.min(weak.len() / 2);
    let idx: Vec<usize> = (0..nshow).chain(weak.len() - nshow..weak.len()).collect();
    for i in idx {
        let (mask, p, o) = weak[i];
        let (bp, bo, comp) = blind_direction(&dq, &dl, &used(mask), t_sd);
        let _ = writeln!(
            md,
            "{}",
            table::row([
                (i + 1).to_string(),
                sensors_label(mask),
                format!("{p:.3} / {o:.3}"),
                format!("{bp:.2}"),
                format!("{bo:.2}"),
                comp.to_string(),
            ])
        );
    }
    // Correlation between predicted and measured.
    let pairs: Vec<(f64, f64)> = weak
        .iter()
        .map(|(mask, p, o)| {
            let (bp, bo, _) = blind_direction(&dq, &dl, &used(*mask), t_sd);
            (bp + bo, p + o)
        })
        .collect();
    let _ = writeln!(
        md,
        "\nRank correlation (Spearman) between blind-direction size and measured error over all 56 triples: {:.2}.\n",
        spearman(&pairs)
    );
}
