//! Table 1 (runtime and error of the model-based baseline and the learned models, 8 sensors)
//! with the paragraphs under it: the baseline's solver, the detector on clean data, the
//! figures to reach, the chosen penalties; and table1.csv.

use std::fmt::Write as _;

use neck_host::metrics::MeanSd;

use neck_host::table;

use super::{fmt_ms, fmt_t};
use crate::results::SeedEvaluation;
use crate::rows::{FitChoice, Learned, Method, Table1Row, Test, TABLE1_COLUMNS, TABLE1_ERRORS};
use crate::stats::{errors_of, pool, status_of, Pooled};
use crate::timing::{Timing, BATCH};

/// Table 1's column header.
fn column_label(m: &Method) -> String {
    match m {
        Method::ModelBased => "Model-based".into(),
        Method::Learned(c) if c.fit == FitChoice::Plain => format!("{}, plain LS", c.kind_label()),
        Method::Learned(c) => c.kind_label().into(),
    }
}

/// table1.csv's column name.
fn column_tag(m: &Method) -> String {
    match m {
        Method::ModelBased => "model_based".into(),
        Method::Learned(c) if c.fit == FitChoice::Plain => {
            format!("{}_plain", c.kind_label().to_lowercase())
        }
        Method::Learned(c) => c.kind_label().to_lowercase(),
    }
}

fn row_label(row: Table1Row) -> &'static str {
    match row {
        Table1Row::Runtime => "Runtime per prediction, host (µs)",
        Table1Row::Ensemble => "of which the 28-model ensemble prediction (µs)",
        Table1Row::Error(_, q) => q.label(),
    }
}

/// The pooled errors of a column on a test.
fn pooled(r: &[SeedEvaluation], m: Method, test: Test) -> Pooled {
    pool(&errors_of(r, m, test))
}

/// One cell of the markdown table.
fn cell(row: Table1Row, m: &Method, r: &[SeedEvaluation], t: &Timing) -> String {
    let digits = if *m == Method::ModelBased { 1 } else { 2 };
    match (row, m) {
        (Table1Row::Runtime, _) => match (t.step(m), m) {
            (Some(time), _) => fmt_t(time, digits),
            // Not timed on its own: the same models as the ridge fit of its kind.
            (None, Method::Learned(c)) => format!("= {}", c.kind_label()),
            (None, Method::ModelBased) => String::new(),
        },
        (Table1Row::Ensemble, Method::ModelBased) => "–".into(),
        (Table1Row::Ensemble, _) => t.ensemble(m).map(|e| fmt_t(e, 2)).unwrap_or_default(),
        (Table1Row::Error(test, q), _) => fmt_ms(pooled(r, *m, test).of(q), 3),
    }
}

/// Table 1 and the paragraphs under it, as markdown.
pub(super) fn markdown(r: &[SeedEvaluation], t: &Timing) -> String {
    let mut md = String::new();
    let _ = writeln!(md, "## Table 1: runtime and error\n");
    let mut header = vec![String::new()];
    header.extend(TABLE1_COLUMNS.iter().map(column_label));
    let _ = writeln!(md, "{}", table::header(&header));
    let row = |row: Table1Row| -> String {
        let mut cells = vec![row_label(row).to_string()];
        cells.extend(TABLE1_COLUMNS.iter().map(|m| cell(row, m, r, t)));
        table::row(&cells)
    };
    for runtime in [Table1Row::Runtime, Table1Row::Ensemble] {
        let _ = writeln!(md, "{}", row(runtime));
    }
    for test in [Test::Static, Test::Dynamic] {
        let mut section = vec![format!("**{}**", test.label())];
        section.extend(TABLE1_COLUMNS.iter().map(|_| String::new()));
        let _ = writeln!(md, "{}", table::row(&section));
        for q in TABLE1_ERRORS {
            let _ = writeln!(md, "{}", row(Table1Row::Error(test, q)));
        }
    }
    let _ = writeln!(
        md,
        "\nRuntime: mean ± sd (and median) over batches of {BATCH} calls, per call, on seed 1's trajectory, release build, this machine \
         (2 shared cores). Model-based = one warm-started Levenberg–Marquardt solve (`ModelBased::estimate`); \
         Linear / Polynomial = one full `Estimator::step` (input screening, the 8 stage-2 sub-ensemble tests over \
         the 28 models, the pose), and below it the 28-model mean alone (standardise + 28 × `ModelSet::predict`).\n"
    );
    let it_s: Vec<f64> = r
        .iter()
        .flat_map(|s| s.base_static_iter.iter().map(|&v| f64::from(v)))
        .collect();
    let it_d: Vec<f64> = r
        .iter()
        .flat_map(|s| s.base_dynamic_iter.iter().map(|&v| f64::from(v)))
        .collect();
    let max_s = it_s.iter().copied().fold(0.0, f64::max);
    let max_d = it_d.iter().copied().fold(0.0, f64::max);
    let fail_s: usize = r.iter().map(|s| s.base_static_fail).sum();
    let fail_d: usize = r.iter().map(|s| s.base_dynamic_fail).sum();
    let _ = writeln!(
        md,
        "Model-based baseline, Levenberg–Marquardt: static (from the straight pose) {} iterations (max {max_s:.0}), \
         {fail_s} of {} solves not converged; dynamic (warm-started) {} iterations (max {max_d:.0}), {fail_d} of {} not converged.\n",
        fmt_ms(&MeanSd::of(&it_s), 1),
        it_s.len(),
        fmt_ms(&MeanSd::of(&it_d), 1),
        it_d.len()
    );
    let poly = Learned::QUADRATIC;
    let fa_s = status_of(r, poly, Test::Static);
    let fa_d = status_of(r, poly, Test::Dynamic);
    let _ = writeln!(
        md,
        "Detector on clean data (polynomial, 20 poses): static {} nominal / {} degraded / {} unreliable; \
         dynamic {} / {} / {} samples.\n",
        fa_s[0], fa_s[1], fa_s[2], fa_d[0], fa_d[1], fa_d[2]
    );
    targets(&mut md, r);
    let (ll, lq) = (
        r.iter().map(|s| s.lambda.0 .0).fold(f64::MAX, f64::min),
        r.iter().map(|s| s.lambda.1 .1).fold(0.0, f64::max),
    );
    let _ = writeln!(
        md,
        "Chosen penalties (polynomial, 20 poses, stage 2, all seeds and outputs): λ_lin from {ll:.0e}, λ_quad up to {lq:.0e}.\n"
    );
    md
}

/// The figures to reach: model-based / polynomial ≥ 5×, plain LS / ridge ≥ 1.5×, pooled and per
/// seed.
fn targets(md: &mut String, r: &[SeedEvaluation]) {
    let (poly, poly_plain) = (Learned::QUADRATIC, Learned::QUADRATIC_PLAIN);
    let bs = pooled(r, Method::ModelBased, Test::Static);
    let sp = pooled(r, Method::Learned(poly), Test::Static);
    let sq = pooled(r, Method::Learned(poly_plain), Test::Static);
    let ratio = |a: f64, b: f64| if b > 0.0 { a / b } else { f64::INFINITY };
    let rb = (
        ratio(bs.pos.mean, sp.pos.mean),
        ratio(bs.ori.mean, sp.ori.mean),
    );
    let rp = (
        ratio(sq.pos.mean, sp.pos.mean),
        ratio(sq.ori.mean, sp.ori.mean),
    );
    let ok = |v: f64, target: f64| if v >= target { "met" } else { "NOT met" };
    let _ = writeln!(
        md,
        "### Figures to reach (polynomial, 20 poses, 8 sensors, static)\n"
    );
    let _ = writeln!(
        md,
        "{}",
        table::header(["ratio of mean errors", "position", "orientation", "target"])
    );
    for (label, (pos, ori), target) in [
        ("model-based / polynomial", rb, 5.0),
        ("plain LS / ridge (polynomial)", rp, 1.5),
    ] {
        let _ = writeln!(
            md,
            "{}",
            table::row([
                label.to_string(),
                format!("{pos:.1}× ({})", ok(pos, target)),
                format!("{ori:.1}× ({})", ok(ori, target)),
                format!("≥ {target}×"),
            ])
        );
    }
    let mean_of = |s: &SeedEvaluation, cfg: Learned| {
        s.static8
            .iter()
            .find(|(c, _, _)| *c == cfg)
            .map(|(_, e, _)| e.mean())
    };
    let per_seed_ok = r
        .iter()
        .filter(|s| {
            let b = s.base_static.mean();
            match (mean_of(s, poly), mean_of(s, poly_plain)) {
                (Some(p), Some(q)) => {
                    b.0 >= 5.0 * p.0 && b.1 >= 5.0 * p.1 && q.0 >= 1.5 * p.0 && q.1 >= 1.5 * p.1
                }
                _ => false,
            }
        })
        .count();
    let _ = writeln!(
        md,
        "\nSeeds on which all four ratios hold individually: {per_seed_ok} of {}.\n",
        r.len()
    );
}

/// table1.csv: every column's runtime (mean, sd) and errors (mean, sd per test and quantity).
pub(super) fn csv(r: &[SeedEvaluation], t: &Timing) -> String {
    let mut csv = String::from("metric");
    for m in &TABLE1_COLUMNS {
        let _ = write!(csv, ",{}", column_tag(m));
    }
    csv.push('\n');
    let times: Vec<Option<&MeanSd>> = TABLE1_COLUMNS
        .iter()
        .map(|m| t.step(m).map(|t| &t.0))
        .collect();
    for (metric, value) in [
        ("mean", (|m: &MeanSd| m.mean) as fn(&MeanSd) -> f64),
        ("sd", |m: &MeanSd| m.sd),
    ] {
        csv.push_str(&format!("runtime_us_{metric}"));
        for time in &times {
            csv.push(',');
            if let Some(time) = time {
                let _ = write!(csv, "{:.4}", value(time));
            }
        }
        csv.push('\n');
    }
    for test in [Test::Static, Test::Dynamic] {
        let p: Vec<Pooled> = TABLE1_COLUMNS.iter().map(|m| pooled(r, *m, test)).collect();
        for q in TABLE1_ERRORS {
            for metric in ["mean", "sd"] {
                let _ = write!(csv, "{}_{}_{metric}", test.tag(), q.tag());
                for p in &p {
                    let m = p.of(q);
                    let v = if metric == "mean" { m.mean } else { m.sd };
                    let _ = write!(csv, ",{v:.5}");
                }
                csv.push('\n');
            }
        }
    }
    csv
}
