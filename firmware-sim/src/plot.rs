//! The figures of the replay and the evaluation tools, through plotters with the bundled font
//! of [`neck_host::font`], so plots render the same on a machine without system fonts.

use std::path::Path;

use neck_host::font::{init_font, FONT};
use plotters::prelude::*;

use neck_host::SimError;
use neck_sim::neck::Pose;

/// One estimate as the plots need it.
#[derive(Clone, Copy, Debug)]
pub struct EstimatePoint {
    /// Time (s).
    pub t: f64,
    /// Pose (mm, deg).
    pub pose: Pose,
    /// Faulty mask.
    pub faulty: u8,
    /// Uncertainty per pose component (mm, deg): the estimate's `std`.
    pub std: Pose,
    /// Largest test ratio of the sub-ensemble used.
    pub ratio: f64,
    /// Status was unreliable.
    pub unreliable: bool,
    /// Status was degraded (faults isolated, pose valid).
    pub degraded: bool,
}

/// Image format of a plot, by its file extension.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Format {
    /// `.png`
    Png,
    /// `.svg`
    Svg,
}

impl Format {
    /// The format of `path` (`.png` or `.svg`, any case); [`SimError::PlotFormat`] otherwise.
    pub fn of(path: &Path) -> Result<Format, SimError> {
        let ext = path
            .extension()
            .map(|e| e.to_string_lossy().to_ascii_lowercase());
        match ext.as_deref() {
            Some("png") => Ok(Format::Png),
            Some("svg") => Ok(Format::Svg),
            _ => Err(SimError::PlotFormat {
                path: path.to_path_buf(),
                extension: ext,
            }),
        }
    }
}

/// Size of the fault figure (pixels).
const SIZE: (u32, u32) = (1300, 2000);
/// Width of the legend column right of each panel (pixels), so legends never cover curves.
const LEGEND_W: u32 = 170;

/// Draws what Figures 8 and 9 of the paper show: estimate (with its ±std band) vs truth for
/// x, y, z and the three angles, the test ratio against the reject line, per sensor
/// `l1`..`l8` the flags (estimated: large red dots, injected: small black dots), and a status
/// row above them (nominal, degraded, unreliable), each panel with its legend in a column
/// beside it. PNG or SVG
/// by the extension of `path` ([`Format::of`]); the file is written all or nothing.
pub fn fault_figure(
    path: &Path,
    title: &str,
    est: &[EstimatePoint],
    truth: Option<&[Pose]>,
    injected: Option<&[u8]>,
) -> Result<(), SimError> {
    init_font();
    let format = Format::of(path)?;
    if !matches!((est.first(), est.last()), (Some(a), Some(b)) if b.t > a.t) {
        return Err(SimError::NothingToPlot {
            path: path.to_path_buf(),
        });
    }
    let pending = neck_io::PendingPath::new(path, &[])?;
    let err = |e: &dyn std::fmt::Display| SimError::plot(path, e);
    let fig = Figure {
        title,
        est,
        truth,
        injected,
    };
    match format {
        Format::Png => fig
            .draw(BitMapBackend::new(pending.path(), SIZE).into_drawing_area())
            .map_err(|e| err(&e))?,
        Format::Svg => fig
            .draw(SVGBackend::new(pending.path(), SIZE).into_drawing_area())
            .map_err(|e| err(&e))?,
    }
    Ok(pending.commit()?)
}

/// Colour of the ±std band.
const BAND: RGBColor = RGBColor(170, 190, 255);
/// Colour of the test ratio's reject line (apart from the grid's greys).
const REJECT: RGBColor = RGBColor(230, 140, 0);
/// Colours of the status row.
const NOMINAL: RGBColor = RGBColor(0, 160, 0);
const DEGRADED: RGBColor = RGBColor(230, 140, 0);
/// The status row of the flag panel, above l8.
const STATUS_ROW: f64 = 9.0;

/// The log axis of the test ratio: whole decades around the finite positive ratios and the
/// reject line 1, within [1e-6, 1e6].
fn ratio_bounds(ratios: impl Iterator<Item = f64>) -> (f64, f64) {
    let (lo, hi) = ratios
        .filter(|r| r.is_finite() && *r > 0.0)
        .fold((1.0f64, 1.0f64), |(a, b), r| (a.min(r), b.max(r)));
    let decade = |v: f64, up: bool| {
        let e = v.log10();
        10f64.powf(if up { e.ceil() } else { e.floor() })
    };
    (
        decade(lo, false).clamp(1e-6, 0.1),
        decade(hi, true).clamp(10.0, 1e6),
    )
}

struct Figure<'a> {
    title: &'a str,
    est: &'a [EstimatePoint],
    truth: Option<&'a [Pose]>,
    injected: Option<&'a [u8]>,
}

type Failed = Box<dyn std::error::Error>;

fn boxed<E: std::error::Error + Send + Sync + 'static>(e: DrawingAreaErrorKind<E>) -> Failed {
    Box::new(e)
}

/// A legend in `area`: one line per entry, a short stroke or a dot in its colour.
fn legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, plotters::coord::Shift>,
    entries: &[(&str, RGBColor, bool)],
) -> Result<(), Failed>
where
    DB::ErrorType: 'static,
{
    for (i, (label, color, dot)) in entries.iter().enumerate() {
        let y = 14 + 20 * i as i32;
        if *dot {
            area.draw(&Circle::new((14, y), 3, color.filled()))
                .map_err(boxed)?;
        } else {
            area.draw(&PathElement::new(
                vec![(4, y), (24, y)],
                color.stroke_width(2),
            ))
            .map_err(boxed)?;
        }
        area.draw(&Text::new(label.to_string(), (30, y - 7), (FONT, 14)))
            .map_err(boxed)?;
    }
    Ok(())
}

impl Figure<'_> {
    fn draw<DB: DrawingBackend>(
        &self,
        root: DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), Failed>
    where
        DB::ErrorType: 'static,
    {
        root.fill(&WHITE).map_err(boxed)?;
        let root = root.titled(self.title, (FONT, 22)).map_err(boxed)?;
        let rows = root.split_evenly((8, 1));
        let dofs = [
            (0usize, "x (mm)"),
            (1, "y (mm)"),
            (2, "z (mm)"),
            (3, "θx (deg)"),
            (4, "θy (deg)"),
            (5, "θz (deg)"),
        ];
        for (row, (d, label)) in rows.iter().zip(dofs) {
            self.pose_panel(row, d, label)?;
        }
        self.ratio_panel(&rows[6])?;
        self.flag_panel(&rows[7])?;
        root.present().map_err(boxed)?;
        Ok(())
    }

    /// The time axis: the first and last estimate.
    fn span(&self) -> (f64, f64) {
        (self.est[0].t, self.est[self.est.len() - 1].t)
    }

    /// Component `d` of the pose: estimate, and truth where known.
    fn pose_panel<DB: DrawingBackend>(
        &self,
        row: &DrawingArea<DB, plotters::coord::Shift>,
        d: usize,
        label: &str,
    ) -> Result<(), Failed>
    where
        DB::ErrorType: 'static,
    {
        let est = self.est;
        let (t0, t1) = self.span();
        let (panel, side) = row.split_horizontally(SIZE.0 - LEGEND_W);
        let values = est
            .iter()
            .flat_map(|e| [e.pose[d] - e.std[d], e.pose[d] + e.std[d]])
            .chain(self.truth.into_iter().flatten().map(|q| q[d]))
            .filter(|v| v.is_finite());
        let (lo, hi) = values.fold((f64::MAX, f64::MIN), |(a, b), v| (a.min(v), b.max(v)));
        let (lo, hi) = if lo <= hi { (lo, hi) } else { (-1.0, 1.0) };
        let pad = ((hi - lo) * 0.05).max(0.1);
        let mut chart = ChartBuilder::on(&panel)
            .margin(6)
            .x_label_area_size(22)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, (lo - pad)..(hi + pad))
            .map_err(boxed)?;
        chart
            .configure_mesh()
            .y_desc(label)
            .label_style((FONT, 13))
            .light_line_style(WHITE.mix(0.0))
            .draw()
            .map_err(boxed)?;
        let mut entries = Vec::new();
        if let Some(truth) = self.truth {
            chart
                .draw_series(LineSeries::new(
                    est.iter().zip(truth).map(|(e, q)| (e.t, q[d])),
                    BLACK.stroke_width(2),
                ))
                .map_err(boxed)?;
            entries.push(("truth", BLACK, false));
        }
        // The ±std band: the estimate's own uncertainty, one polygon over the finite samples.
        let band: Vec<(f64, f64)> = est
            .iter()
            .filter(|e| (e.pose[d] + e.std[d]).is_finite())
            .map(|e| (e.t, e.pose[d] + e.std[d]))
            .chain(
                est.iter()
                    .rev()
                    .filter(|e| (e.pose[d] - e.std[d]).is_finite())
                    .map(|e| (e.t, e.pose[d] - e.std[d])),
            )
            .collect();
        if band.len() > 2 {
            chart
                .draw_series(std::iter::once(Polygon::new(band, BAND.filled())))
                .map_err(boxed)?;
        }
        chart
            .draw_series(LineSeries::new(est.iter().map(|e| (e.t, e.pose[d])), BLUE))
            .map_err(boxed)?;
        entries.push(("estimate", BLUE, false));
        entries.push(("± std", BAND, false));
        legend(&side, &entries)?;
        Ok(())
    }

    /// Test ratio of the sub-ensemble in use (log scale; > 1 rejects).
    fn ratio_panel<DB: DrawingBackend>(
        &self,
        row: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), Failed>
    where
        DB::ErrorType: 'static,
    {
        let est = self.est;
        let (t0, t1) = self.span();
        let (panel, side) = row.split_horizontally(SIZE.0 - LEGEND_W);
        let (lo, hi) = ratio_bounds(est.iter().map(|e| e.ratio));
        let mut chart = ChartBuilder::on(&panel)
            .margin(6)
            .x_label_area_size(22)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, (lo..hi).log_scale())
            .map_err(boxed)?;
        chart
            .configure_mesh()
            .y_desc("test ratio")
            .label_style((FONT, 13))
            .draw()
            .map_err(boxed)?;
        chart
            .draw_series(LineSeries::new(
                est.iter().map(|e| (e.t, e.ratio.clamp(lo, hi))),
                RED,
            ))
            .map_err(boxed)?;
        chart
            .draw_series(LineSeries::new(
                [(t0, 1.0), (t1, 1.0)],
                REJECT.stroke_width(3),
            ))
            .map_err(boxed)?;
        legend(
            &side,
            &[
                ("test ratio", RED, false),
                ("rejects above 1", REJECT, false),
            ],
        )?;
        Ok(())
    }

    /// Fault flags per sensor, l1 (bottom) to l8: estimated, injected where known, and the
    /// unreliable samples.
    fn flag_panel<DB: DrawingBackend>(
        &self,
        row: &DrawingArea<DB, plotters::coord::Shift>,
    ) -> Result<(), Failed>
    where
        DB::ErrorType: 'static,
    {
        let est = self.est;
        let (t0, t1) = self.span();
        let (panel, side) = row.split_horizontally(SIZE.0 - LEGEND_W);
        let mut chart = ChartBuilder::on(&panel)
            .margin(6)
            .x_label_area_size(30)
            .y_label_area_size(60)
            .build_cartesian_2d(t0..t1, 0.5f64..9.5f64)
            .map_err(boxed)?;
        chart
            .configure_mesh()
            .x_desc("t (s)")
            .y_desc("sensor")
            .y_labels(10)
            .y_label_formatter(&|v: &f64| {
                let k = v.round();
                if (v - k).abs() > 1e-6 {
                    String::new()
                } else if k == STATUS_ROW {
                    "status".to_string()
                } else if (1.0..=8.0).contains(&k) {
                    format!("l{k}")
                } else {
                    String::new()
                }
            })
            .label_style((FONT, 13))
            .draw()
            .map_err(boxed)?;
        for s in 0..8u8 {
            let y = f64::from(s) + 1.0;
            if let Some(inj) = self.injected {
                let pts = est
                    .iter()
                    .zip(inj)
                    .filter(|(_, m)| *m & (1 << s) != 0)
                    .map(|(e, _)| Circle::new((e.t, y - 0.2), 1, BLACK.filled()));
                chart.draw_series(pts).map_err(boxed)?;
            }
            let pts = est
                .iter()
                .filter(|e| e.faulty & (1 << s) != 0)
                .map(|e| Circle::new((e.t, y), 2, RED.filled()));
            chart.draw_series(pts).map_err(boxed)?;
        }
        // The status row, its own labelled row above l8: one dot per sample in its colour.
        let status = est.iter().map(|e| {
            let c = if e.unreliable {
                MAGENTA
            } else if e.degraded {
                DEGRADED
            } else {
                NOMINAL
            };
            Circle::new((e.t, STATUS_ROW), 2, c.filled())
        });
        chart.draw_series(status).map_err(boxed)?;
        let mut entries = vec![("estimated faulty", RED, true)];
        if self.injected.is_some() {
            entries.push(("injected fault", BLACK, true));
        }
        entries.push(("status nominal", NOMINAL, true));
        entries.push(("status degraded", DEGRADED, true));
        entries.push(("status unreliable", MAGENTA, true));
        legend(&side, &entries)?;
        Ok(())
    }
}

impl EstimatePoint {
    /// From a core estimate at time `t`.
    pub fn new(t: f64, e: &estimator_core::Estimate) -> Self {
        EstimatePoint {
            t,
            pose: e.pose.map(f64::from),
            std: e.std.map(f64::from),
            faulty: e.faulty,
            ratio: f64::from(e.test_ratio.iter().fold(0.0f32, |a, &b| a.max(b))),
            unreliable: e.status == estimator_core::Status::Unreliable,
            degraded: e.status == estimator_core::Status::Degraded,
        }
    }
}

/// Truth columns of a stream file, when it has them: the pose (`x_mm..rz_deg`) and the
/// injected `fault_mask`.
pub fn stream_truth(
    path: &Path,
    read: &neck_io::ReadOptions,
) -> (Option<Vec<Pose>>, Option<Vec<u8>>) {
    let mut cols: Vec<&str> = neck_io::POSE_COLUMNS.to_vec();
    cols.push("fault_mask");
    let Ok(c) = neck_io::read_columns(path, &[], &cols, &cols, read) else {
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
