//! The paper's reference values (Raffin et al., real neck), keyed by the typed rows of
//! [`super::rows`]: renaming a row cannot lose its value (the tests check every row).

use std::fmt;

use estimator_core::ModelKind;

use super::rows::{FitChoice, Learned, Method};
use crate::options::BASE_TRAIN;

/// Mean ± sd as the paper gives it (one decimal).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct MeanSd1 {
    /// Mean.
    pub(crate) mean: f64,
    /// Standard deviation.
    pub(crate) sd: f64,
}

impl fmt::Display for MeanSd1 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{:.1} ± {:.1}", self.mean, self.sd)
    }
}

/// A value the paper reports: position error (mm) and orientation error (deg).
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Reference {
    /// Position error (mm).
    pub(crate) pos: MeanSd1,
    /// Orientation error (deg).
    pub(crate) ori: MeanSd1,
}

impl fmt::Display for Reference {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} / {}", self.pos, self.ori)
    }
}

const fn r(pm: f64, ps: f64, om: f64, os: f64) -> Reference {
    Reference {
        pos: MeanSd1 { mean: pm, sd: ps },
        ori: MeanSd1 { mean: om, sd: os },
    }
}

const fn plain(kind: ModelKind, n: usize) -> Method {
    Method::Learned(Learned {
        kind,
        fit: FitChoice::Plain,
        n,
    })
}

/// The paper's Table 2 (it fits by plain least squares only).
pub(crate) const TABLE2: [(Method, Reference); 6] = [
    (Method::ModelBased, r(1.1, 1.0, 0.9, 0.8)),
    (plain(ModelKind::Linear, BASE_TRAIN), r(0.3, 0.3, 0.3, 0.3)),
    (
        plain(ModelKind::Quadratic, BASE_TRAIN),
        r(0.2, 0.2, 0.1, 0.1),
    ),
    (plain(ModelKind::Quadratic, 5), r(0.9, 0.9, 1.1, 0.9)),
    (plain(ModelKind::Quadratic, 10), r(0.5, 0.5, 0.6, 0.5)),
    (plain(ModelKind::Quadratic, 40), r(0.2, 0.3, 0.3, 0.2)),
];

/// The paper's single-model errors with 3 and 4 sensors (which sensors is not stated):
/// (kind, sensors, value).
pub(crate) const SUBSETS: [(ModelKind, u32, Reference); 4] = [
    (ModelKind::Linear, 3, r(1.0, 0.7, 1.2, 1.0)),
    (ModelKind::Linear, 4, r(0.4, 0.3, 0.5, 0.6)),
    (ModelKind::Quadratic, 3, r(0.9, 0.6, 1.2, 0.9)),
    (ModelKind::Quadratic, 4, r(0.1, 0.1, 0.1, 0.1)),
];

/// The paper's column of one of our Table 2 rows.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum PaperCell {
    /// The paper has this row.
    Same(Reference),
    /// Our row is a ridge fit; the paper's value is that of its plain-LS fit.
    PlainLs(Reference),
}

impl fmt::Display for PaperCell {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            PaperCell::Same(r) => write!(f, "{r}"),
            PaperCell::PlainLs(r) => write!(f, "{r} (plain LS)"),
        }
    }
}

fn table2_exact(row: &Method) -> Option<Reference> {
    TABLE2.iter().find(|(m, _)| m == row).map(|(_, v)| *v)
}

/// The paper's value for a row of our Table 2: its own, or for a 20-pose ridge baseline the
/// paper's plain-LS value (the shared-penalty fit and the ridge ablation have none).
pub(crate) fn table2(row: &Method) -> Option<PaperCell> {
    if let Some(v) = table2_exact(row) {
        return Some(PaperCell::Same(v));
    }
    match row {
        Method::Learned(c) if c.fit == FitChoice::PerOutputRidge && c.n == BASE_TRAIN => {
            table2_exact(&Method::Learned(Learned {
                fit: FitChoice::Plain,
                ..*c
            }))
            .map(PaperCell::PlainLs)
        }
        _ => None,
    }
}

/// The paper's value for single models of `kind` on `sensors` sensors.
pub(crate) fn subset(kind: ModelKind, sensors: u32) -> Option<Reference> {
    SUBSETS
        .iter()
        .find(|(k, s, _)| *k == kind && *s == sensors)
        .map(|(_, _, v)| *v)
}
