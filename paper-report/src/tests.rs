//! The typed rows and the paper's values: every row of the tables is computed and finds its
//! reference value, whatever its text.

use std::collections::HashSet;

use super::paper::{self, PaperCell};
use super::rows::{configs, table2_rows, FitChoice, Method, SubsetGroup, TABLE1_COLUMNS};
use super::stats::spearman;
use crate::options::BASE_TRAIN;

/// Whether the paper has a value for this Table 2 row: the model-based baseline, every plain
/// least-squares fit (the paper's only fit), and the 20-pose ridge baselines (shown with the
/// paper's plain-LS value).
fn paper_has(row: &Method) -> bool {
    match row {
        Method::ModelBased => true,
        Method::Learned(c) => match c.fit {
            FitChoice::Plain => true,
            FitChoice::PerOutputRidge => c.n == BASE_TRAIN,
            FitChoice::SharedRidge => false,
        },
    }
}

#[test]
fn every_table2_row_finds_its_paper_value() {
    for row in table2_rows() {
        let cell = paper::table2(&row);
        assert_eq!(
            cell.is_some(),
            paper_has(&row),
            "{}: {cell:?}",
            row.table2_label()
        );
        if let (Method::Learned(c), Some(cell)) = (row, cell) {
            assert_eq!(
                matches!(cell, PaperCell::PlainLs(_)),
                c.fit == FitChoice::PerOutputRidge,
                "{}",
                row.table2_label()
            );
        }
    }
}

#[test]
fn every_paper_value_belongs_to_a_row() {
    let rows = table2_rows();
    for (key, _) in &paper::TABLE2 {
        assert!(rows.contains(key), "no Table 2 row for the paper's {key:?}");
    }
    for (kind, sensors, _) in &paper::SUBSETS {
        assert!(
            SubsetGroup::all()
                .iter()
                .any(|g| g.cfg.kind == *kind && g.sensors == *sensors),
            "no subset group for the paper's {kind:?}, {sensors} sensors"
        );
    }
}

#[test]
fn every_subset_group_finds_its_paper_value() {
    for g in SubsetGroup::all() {
        assert!(
            paper::subset(g.cfg.kind, g.sensors).is_some(),
            "{}",
            g.label()
        );
    }
}

#[test]
fn the_paper_column_reads_as_the_paper() {
    let expected = [
        ("Model-based", "1.1 ± 1.0 / 0.9 ± 0.8"),
        (
            "Linear baseline (20 poses, 8 sensors), ridge",
            "0.3 ± 0.3 / 0.3 ± 0.3 (plain LS)",
        ),
        (
            "Polynomial baseline (20 poses, 8 sensors), ridge",
            "0.2 ± 0.2 / 0.1 ± 0.1 (plain LS)",
        ),
        (
            "Linear baseline (20 poses, 8 sensors), plain LS",
            "0.3 ± 0.3 / 0.3 ± 0.3",
        ),
        (
            "Polynomial baseline (20 poses, 8 sensors), plain LS",
            "0.2 ± 0.2 / 0.1 ± 0.1",
        ),
        (
            "Polynomial (5 datapoints), plain LS",
            "0.9 ± 0.9 / 1.1 ± 0.9",
        ),
        (
            "Polynomial (10 datapoints), plain LS",
            "0.5 ± 0.5 / 0.6 ± 0.5",
        ),
        (
            "Polynomial (40 datapoints), plain LS",
            "0.2 ± 0.3 / 0.3 ± 0.2",
        ),
    ];
    let rows = table2_rows();
    for (label, text) in expected {
        let row = rows
            .iter()
            .find(|r| r.table2_label() == label)
            .unwrap_or_else(|| panic!("no row {label}"));
        assert_eq!(
            paper::table2(row).map(|c| c.to_string()).as_deref(),
            Some(text)
        );
    }
    assert_eq!(
        rows.iter().filter(|r| paper::table2(r).is_some()).count(),
        expected.len()
    );
}

#[test]
fn row_labels_are_distinct() {
    let rows = table2_rows();
    let labels: HashSet<String> = rows.iter().map(Method::table2_label).collect();
    assert_eq!(labels.len(), rows.len());
    let groups = SubsetGroup::all();
    let labels: HashSet<String> = groups.iter().map(SubsetGroup::label).collect();
    assert_eq!(labels.len(), groups.len());
}

#[test]
fn every_row_of_the_tables_is_fitted() {
    let fitted = configs();
    let learned = TABLE1_COLUMNS
        .iter()
        .chain(&table2_rows())
        .filter_map(|m| match m {
            Method::ModelBased => None,
            Method::Learned(c) => Some(*c),
        })
        .collect::<Vec<_>>();
    for c in learned {
        assert!(fitted.contains(&c), "{c:?} is not fitted");
    }
    // Table 1's columns and the single models are evaluated on the trajectory and per subset.
    for m in &TABLE1_COLUMNS {
        if let Method::Learned(c) = m {
            assert!(c.is_evaluated_fully(), "{c:?}");
        }
    }
    for g in SubsetGroup::all() {
        assert!(g.cfg.is_evaluated_fully(), "{:?}", g.cfg);
    }
}

#[test]
fn spearman_of_monotone_pairs() {
    let up: Vec<(f64, f64)> = (0..10).map(|i| (f64::from(i), f64::from(i * i))).collect();
    assert!((spearman(&up) - 1.0).abs() < 1e-12);
    let down: Vec<(f64, f64)> = up.iter().map(|&(a, b)| (a, -b)).collect();
    assert!((spearman(&down) + 1.0).abs() < 1e-12);
}
