//! Figure 6 (histograms of the static errors, model-based vs linear vs polynomial) and
//! static_errors.csv, every static error it is drawn from.

use std::fmt::Write as _;
use std::path::Path;

use plotters::prelude::*;

use crate::files::Staged;
use crate::options::{ReportOptions, BASE_TRAIN, TEST_POSES};
use crate::results::Errors;
use crate::results::SeedEvaluation;
use crate::rows::{Learned, Method, Test};
use crate::stats::errors_of;
use neck_host::font::{init_font, FONT};
use neck_host::SimError;

/// The methods of the figure and their legend.
const SERIES: [(Method, &str); 3] = [
    (Method::ModelBased, "model-based"),
    (Method::Learned(Learned::LINEAR), "linear"),
    (Method::Learned(Learned::QUADRATIC), "polynomial"),
];

/// Stages the figure in `files`; the section describing it, as markdown.
pub(super) fn render(
    opts: &ReportOptions,
    r: &[SeedEvaluation],
    files: &mut Staged,
) -> Result<String, SimError> {
    let fig = opts.out.join("fig6_error_distribution.png");
    let collect = |v: &[&Errors], f: fn(&Errors) -> &Vec<f64>| -> Vec<f64> {
        v.iter().flat_map(|e| f(e).iter().copied()).collect()
    };
    let series: Vec<(&str, Vec<f64>, Vec<f64>)> = SERIES
        .iter()
        .map(|(m, name)| {
            let e = errors_of(r, *m, Test::Static);
            (*name, collect(&e, |e| &e.pos), collect(&e, |e| &e.ori))
        })
        .collect();
    files.figure(&fig, |tmp| error_figure(tmp, &fig, &series))?;
    let mut md = String::new();
    let _ = writeln!(
        md,
        "## Figure 6: error distributions\n\n`{}`: histograms of the static position and orientation errors of the \
         {} test poses of all seeds, model-based vs linear vs polynomial (20 poses, 8 sensors).\n",
        fig.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default(),
        TEST_POSES * r.len()
    );
    Ok(md)
}

/// static_errors.csv: every static error of the model-based baseline and of every 20-pose
/// learned configuration, per seed and pose.
pub(super) fn static_errors_csv(r: &[SeedEvaluation]) -> String {
    let mut csv = String::from("method,seed,pose,pos_mm,ori_deg\n");
    for (k, s) in r.iter().enumerate() {
        let mut add = |name: &str, e: &Errors| {
            for (i, (p, o)) in e.pos.iter().zip(&e.ori).enumerate() {
                let _ = writeln!(csv, "{name},{},{i},{p:.5},{o:.5}", k + 1);
            }
        };
        add("model_based", &s.base_static);
        for (c, e, _) in &s.static8 {
            if c.n == BASE_TRAIN {
                let name = format!("{}_{}", c.kind_label().to_lowercase(), c.fit.tag());
                add(&name, e);
            }
        }
    }
    csv
}

/// Figure 6: histograms of position and orientation errors, one colour per method.
/// Drawn into `tmp` (a temporary file beside `dest`, same extension); errors name `dest`.
fn error_figure(
    tmp: &Path,
    dest: &Path,
    series: &[(&str, Vec<f64>, Vec<f64>)],
) -> Result<(), SimError> {
    init_font();
    let err = |e: &dyn std::fmt::Display| SimError::plot(dest, e);
    let root = BitMapBackend::new(tmp, (1400, 560)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root
        .titled(
            "Static error distributions (Figure 6), all seeds",
            (FONT, 22),
        )
        .map_err(|e| err(&e))?;
    let panels = root.split_evenly((1, 2));
    let colours = [
        RGBColor(200, 60, 40),
        RGBColor(60, 120, 200),
        RGBColor(30, 150, 60),
    ];
    for (panel, (which, label)) in panels.iter().zip([
        (0usize, "position error (mm)"),
        (1, "orientation error (deg)"),
    ]) {
        let data: Vec<&Vec<f64>> = series
            .iter()
            .map(|s| if which == 0 { &s.1 } else { &s.2 })
            .collect();
        let Histograms { hi, w, hist } = histograms(&data);
        let top = hist.iter().flatten().copied().fold(0.0, f64::max) * 1.05;
        let mut chart = ChartBuilder::on(panel)
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..hi, 0.0..top.max(1.0))
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .x_desc(label)
            .y_desc("share of poses (%)")
            .label_style((FONT, 14))
            .draw()
            .map_err(|e| err(&e))?;
        for ((name, h), c) in series.iter().map(|s| s.0).zip(&hist).zip(colours) {
            chart
                .draw_series(h.iter().enumerate().map(|(b, &v)| {
                    Rectangle::new(
                        [(b as f64 * w, 0.0), ((b + 1) as f64 * w, v)],
                        c.mix(0.45).filled(),
                    )
                }))
                .map_err(|e| err(&e))?
                .label(name.to_string())
                .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 14, y + 5)], c.filled()));
        }
        chart
            .configure_series_labels()
            .label_font((FONT, 15))
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
    }
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

/// The histograms of Figure 6's series on one axis: the range (the 99th percentile of the
/// largest series), the bin width, and per series the share of its values in each of 40
/// bins (%; values beyond the range in the last).
struct Histograms {
    hi: f64,
    w: f64,
    hist: Vec<Vec<f64>>,
}

/// [`Histograms`] of `data`.
fn histograms(data: &[&Vec<f64>]) -> Histograms {
    // Range: the 99th percentile of the largest series.
    let hi = data
        .iter()
        .map(|v| {
            let mut s: Vec<f64> = (*v).clone();
            s.sort_by(f64::total_cmp);
            s.get((s.len() as f64 * 0.99) as usize)
                .copied()
                .unwrap_or(1.0)
        })
        .fold(0.0, f64::max)
        .max(1e-3);
    let bins = 40usize;
    let w = hi / bins as f64;
    let hist: Vec<Vec<f64>> = data
        .iter()
        .map(|v| {
            let mut h = vec![0.0; bins];
            for &x in v.iter() {
                let b = ((x / w) as usize).min(bins - 1);
                h[b] += 100.0 / v.len().max(1) as f64;
            }
            h
        })
        .collect();
    Histograms { hi, w, hist }
}
