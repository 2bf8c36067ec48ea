//! The report's text and files from the typed results: report.md's sections, the CSV tables
//! and Figure 6, each section in its own file.

mod coefficients;
mod figure;
mod subsets;
mod table1;
mod table2;

use std::fmt::Write as _;
use std::time::Instant;

use neck_host::metrics::MeanSd;
use neck_host::sensor_names;

use super::files::Staged;
use super::geometry::Coefficients;
use super::results::SeedEvaluation;
use super::timing::{Time, Timing};
use crate::options::{ReportOptions, BASE_TRAIN, TEST_POSES};
use neck_host::SimError;

/// Mean ± sd with `p` decimals.
fn fmt_ms(m: &MeanSd, p: usize) -> String {
    format!("{:.p$} ± {:.p$}", m.mean, m.sd)
}

/// A runtime: mean ± sd and the median, with `p` decimals.
fn fmt_t(t: &Time, p: usize) -> String {
    format!("{} (median {:.p$})", fmt_ms(&t.0, p), t.1)
}

/// The sensors a single model reads (the complement of its mask).
fn sensors_label(mask: u8) -> String {
    sensor_names(!mask)
}

/// report.md's text; stages the figure and the CSV files in `files` (report.md is the
/// caller's).
pub(super) fn render(
    opts: &ReportOptions,
    r: &[SeedEvaluation],
    t: &Timing,
    coef: &Coefficients,
    files: &mut Staged,
    start: Instant,
) -> Result<String, SimError> {
    let mut md = String::new();
    let _ = writeln!(
        md,
        "# neck-pose on the simulator: the paper's Tables 1 and 2\n"
    );
    let _ = writeln!(
        md,
        "{} seeds (necks); per seed {TEST_POSES} static test poses, training on {BASE_TRAIN} other poses (Table 2: 5–40), \
         a {:.0} s trajectory at 300 Hz for the dynamic error. Errors against the noise-free true pose; \
         mean ± sd over all poses of all seeds (the last columns of Table 2: sd of the per-seed means). \
         Learned models: through `estimator-core` (`Estimator::step`, 8 sensors; single stage-4/5 models for 4/3 sensors). \
         Polynomial = the paper's second-order model, `--model quadratic` on the command line. \
         Fit: `ridge` = the trainer's default (penalties per model and output by closed-form leave-one-out), \
         `plain LS` = minimum-norm least squares as in the paper.\n",
        r.len(),
        opts.dynamic_seconds
    );
    md.push_str(&table1::markdown(r, t));
    let (table2_md, table2_csv) = table2::render(r);
    md.push_str(&table2_md);
    let (subsets_md, subsets_csv) = subsets::render(opts, r);
    md.push_str(&subsets_md);
    md.push_str(&coefficients::markdown(coef));
    md.push_str(&figure::render(opts, r, files)?);
    files.text(&opts.out.join("table1.csv"), &table1::csv(r, t))?;
    files.text(&opts.out.join("table2.csv"), &table2_csv)?;
    files.text(&opts.out.join("subsets.csv"), &subsets_csv)?;
    files.text(
        &opts.out.join("static_errors.csv"),
        &figure::static_errors_csv(r),
    )?;
    let _ = writeln!(
        md,
        "Files: report.md, table1.csv, table2.csv, subsets.csv (every triple and quadruple), static_errors.csv \
         (every static error), fig6_error_distribution.png. Computed in {:.0} s.",
        start.elapsed().as_secs_f64()
    );
    Ok(md)
}
