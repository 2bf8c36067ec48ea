//! The report's output files: staged (each written to a temporary file beside its
//! destination) and renamed into place together once the whole report has succeeded; and the
//! drawing of its Figure 6.

use std::io::Write;
use std::path::{Path, PathBuf};

use neck_io::{Output, PendingPath};
use plotters::prelude::*;

use crate::error::SimError;
use crate::plot::{init_font, FONT};

enum Item {
    Written(Output),
    Drawn(PendingPath),
}

/// Output files written but not yet in place: [`Staged::commit`] renames them all; dropping
/// the set removes the temporary files, leaving the old outputs as they were.
#[derive(Default)]
pub(crate) struct Staged {
    items: Vec<(PathBuf, Item)>,
}

impl Staged {
    /// Writes `text` for `path`.
    pub(crate) fn text(&mut self, path: &Path, text: &str) -> Result<(), SimError> {
        let mut out = Output::create(path, &[])?;
        out.write_all(text.as_bytes()).map_err(|e| out.error(&e))?;
        self.items.push((path.to_path_buf(), Item::Written(out)));
        Ok(())
    }

    /// Has `draw` write `path` (it is given the temporary path to write).
    pub(crate) fn figure(
        &mut self,
        path: &Path,
        draw: impl FnOnce(&Path) -> Result<(), SimError>,
    ) -> Result<(), SimError> {
        let pending = PendingPath::new(path, &[])?;
        draw(pending.path())?;
        self.items.push((path.to_path_buf(), Item::Drawn(pending)));
        Ok(())
    }

    /// Renames every file into place, in the order staged; their paths.
    pub(crate) fn commit(self) -> Result<Vec<PathBuf>, SimError> {
        let mut done = Vec::new();
        for (path, item) in self.items {
            match item {
                Item::Written(out) => out.commit()?,
                Item::Drawn(p) => p.commit()?,
            }
            done.push(path);
        }
        Ok(done)
    }
}

/// Figure 6: histograms of position and orientation errors, one colour per method.
/// Drawn into `tmp` (a temporary file beside `dest`, same extension); errors name `dest`.
pub(crate) fn error_figure(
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

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fs-staged-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn names(d: &Path) -> Vec<String> {
        let mut v: Vec<String> = std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn nothing_is_in_place_before_commit_and_a_failure_leaves_the_old_files() {
        let d = dir("fail");
        std::fs::write(d.join("a.csv"), "old\n").unwrap();
        let mut s = Staged::default();
        s.text(&d.join("a.csv"), "new\n").unwrap();
        s.text(&d.join("b.md"), "b\n").unwrap();
        let e = s
            .figure(&d.join("fig.png"), |tmp| {
                std::fs::write(tmp, "half a PNG").unwrap();
                Err(SimError::plot(&d.join("fig.png"), &"backend failed"))
            })
            .unwrap_err();
        assert!(e.to_string().contains("fig.png: cannot draw plot"), "{e}");
        drop(s);
        assert_eq!(names(&d), ["a.csv"]);
        assert_eq!(std::fs::read_to_string(d.join("a.csv")).unwrap(), "old\n");
    }

    #[test]
    fn commit_puts_every_file_in_place() {
        let d = dir("ok");
        std::fs::write(d.join("a.csv"), "old\n").unwrap();
        let mut s = Staged::default();
        s.text(&d.join("a.csv"), "new\n").unwrap();
        s.figure(&d.join("fig.svg"), |tmp| {
            std::fs::write(tmp, "<svg/>").map_err(|e| SimError::plot(tmp, &e))
        })
        .unwrap();
        assert_eq!(names(&d).len(), 3, "{:?}", names(&d));
        let files = s.commit().unwrap();
        assert_eq!(files, [d.join("a.csv"), d.join("fig.svg")]);
        assert_eq!(names(&d), ["a.csv", "fig.svg"]);
        assert_eq!(std::fs::read_to_string(d.join("a.csv")).unwrap(), "new\n");
    }
}
