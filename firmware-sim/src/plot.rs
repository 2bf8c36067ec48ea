//! Plotting setup shared by the figures: PNG output through plotters with a bundled font
//! (DejaVu Sans, in `assets/`), so plots render the same on a machine without system fonts.

use std::sync::Once;

/// The font family name under which the bundled font is registered.
pub const FONT: &str = "sans-serif";

/// Registers the bundled font with plotters (once per process).
pub fn init_font() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        let bytes: &'static [u8] = include_bytes!("../assets/DejaVuSans.ttf");
        // The bundled font is valid; registration cannot fail for it.
        let _ = plotters::style::register_font(FONT, plotters::style::FontStyle::Normal, bytes);
    });
}

use std::path::Path;

use plotters::prelude::*;

use crate::neck::Pose;

/// One estimate as the plots need it.
#[derive(Clone, Copy, Debug)]
pub struct EstimatePoint {
    /// Time (s).
    pub t: f64,
    /// Pose (mm, deg).
    pub pose: Pose,
    /// Faulty mask.
    pub faulty: u8,
    /// Largest test ratio of the sub-ensemble used.
    pub ratio: f64,
    /// Status was unreliable.
    pub unreliable: bool,
}

/// Draws what Figures 8 and 9 of the paper show: estimate vs truth for x and the three
/// angles, the test ratio, and per sensor the flags (estimated: thick, injected: thin).
pub fn fault_figure(
    path: &Path,
    title: &str,
    est: &[EstimatePoint],
    truth: Option<&[Pose]>,
    injected: Option<&[u8]>,
) -> Result<(), String> {
    init_font();
    let err = |e: &dyn std::fmt::Display| format!("{}: cannot draw plot: {e}", path.display());
    let (t0, t1) = match (est.first(), est.last()) {
        (Some(a), Some(b)) if b.t > a.t => (a.t, b.t),
        _ => {
            return Err(format!(
                "{}: nothing to plot (fewer than two samples)",
                path.display()
            ))
        }
    };
    let root = BitMapBackend::new(path, (1200, 1500)).into_drawing_area();
    root.fill(&WHITE).map_err(|e| err(&e))?;
    let root = root.titled(title, (FONT, 22)).map_err(|e| err(&e))?;
    let panels = root.split_evenly((6, 1));
    let dofs = [
        (0usize, "x (mm)"),
        (3, "θx (deg)"),
        (4, "θy (deg)"),
        (5, "θz (deg)"),
    ];
    for (panel, (d, label)) in panels.iter().zip(dofs) {
        let values = est
            .iter()
            .map(|e| e.pose[d])
            .chain(truth.into_iter().flatten().map(|q| q[d]));
        let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
        let pad = ((hi - lo) * 0.05).max(0.1);
        let mut chart = ChartBuilder::on(panel)
            .margin(6)
            .x_label_area_size(22)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
            .map_err(|e| err(&e))?;
        chart
            .configure_mesh()
            .y_desc(label)
            .label_style((FONT, 13))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(|e| err(&e))?;
        if let Some(truth) = truth {
            chart
                .draw_series(LineSeries::new(
                    est.iter().zip(truth).map(|(e, q)| (e.t, q[d])),
                    BLACK.stroke_width(2),
                ))
                .map_err(|e| err(&e))?
                .label("truth")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
        }
        chart
            .draw_series(LineSeries::new(est.iter().map(|e| (e.t, e.pose[d])), BLUE))
            .map_err(|e| err(&e))?
            .label("estimate")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLUE));
        chart
            .configure_series_labels()
            .label_font((FONT, 13))
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| err(&e))?;
    }
    // Test ratio of the sub-ensemble in use (log scale; > 1 rejects).
    let mut chart = ChartBuilder::on(&panels[4])
        .margin(6)
        .x_label_area_size(22)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, (1e-4f64..1e4f64).log_scale())
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .y_desc("test ratio")
        .label_style((FONT, 13))
        .draw()
        .map_err(|e| err(&e))?;
    chart
        .draw_series(LineSeries::new(
            est.iter().map(|e| (e.t, e.ratio.clamp(1e-4, 1e4))),
            RED,
        ))
        .map_err(|e| err(&e))?;
    chart
        .draw_series(LineSeries::new([(t0, 1.0), (t1, 1.0)], BLACK.mix(0.5)))
        .map_err(|e| err(&e))?;
    // Fault flags per sensor.
    let mut chart = ChartBuilder::on(&panels[5])
        .margin(6)
        .x_label_area_size(30)
        .y_label_area_size(60)
        .build_cartesian_2d(t0..t1, 0.5f64..8.5f64)
        .map_err(|e| err(&e))?;
    chart
        .configure_mesh()
        .x_desc("t (s)")
        .y_desc("sensor")
        .y_labels(8)
        .label_style((FONT, 13))
        .draw()
        .map_err(|e| err(&e))?;
    for s in 0..8u8 {
        let y = f64::from(s) + 1.0;
        if let Some(inj) = injected {
            let pts = est
                .iter()
                .zip(inj)
                .filter(|(_, m)| *m & (1 << s) != 0)
                .map(|(e, _)| Circle::new((e.t, y - 0.2), 1, BLACK.filled()));
            chart.draw_series(pts).map_err(|e| err(&e))?;
        }
        let pts = est
            .iter()
            .filter(|e| e.faulty & (1 << s) != 0)
            .map(|e| Circle::new((e.t, y), 2, RED.filled()));
        chart.draw_series(pts).map_err(|e| err(&e))?;
    }
    let unreliable = est
        .iter()
        .filter(|e| e.unreliable)
        .map(|e| Circle::new((e.t, 8.4), 2, MAGENTA.filled()));
    chart.draw_series(unreliable).map_err(|e| err(&e))?;
    root.present().map_err(|e| err(&e))?;
    Ok(())
}

impl EstimatePoint {
    /// From a core estimate at time `t`.
    pub fn new(t: f64, e: &estimator_core::Estimate) -> Self {
        EstimatePoint {
            t,
            pose: e.pose.map(f64::from),
            faulty: e.faulty,
            ratio: f64::from(e.test_ratio.iter().fold(0.0f32, |a, &b| a.max(b))),
            unreliable: e.status == estimator_core::Status::Unreliable,
        }
    }
}

/// Truth columns of a stream file, when it has them: the pose (`x_mm..rz_deg`) and the
/// injected `fault_mask`.
pub fn stream_truth(path: &Path) -> (Option<Vec<Pose>>, Option<Vec<u8>>) {
    let mut cols: Vec<&str> = host_trainer::csv::POSE_COLUMNS.to_vec();
    cols.push("fault_mask");
    let Ok(c) = host_trainer::csv::read_columns(path, &[], &cols, &[]) else {
        return (None, None);
    };
    let pose = if c.values[..6].iter().all(Option::is_some) {
        let v: Vec<&Vec<f64>> = c.values[..6].iter().flatten().collect();
        Some(
            (0..c.len())
                .map(|r| std::array::from_fn(|k| v[k][r]))
                .collect(),
        )
    } else {
        None
    };
    let mask = c.values[6]
        .as_ref()
        .map(|v| v.iter().map(|&m| m as u8).collect());
    (pose, mask)
}
