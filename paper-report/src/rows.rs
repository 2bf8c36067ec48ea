//! The tables' rows and columns as typed values: which method (the model-based baseline or a
//! learned configuration: model kind, fit, training rows), which test and quantity, which
//! sensor subset. The reference values ([`super::paper`]) and the rendering
//! ([`super::render`]) are keyed by these types, never by the text of a row.

use estimator_core::ModelKind;
use host_trainer::fit::FitMethod;
use host_trainer::train::TrainOptions;

use crate::options::{BASE_TRAIN, TRAIN_SIZES};

/// How the learned models are fitted. The names the report prints ([`FitChoice::label`]) are the
/// command line's (`--penalty ridge|plain`) and the paper's; the variants are named as
/// host-trainer's [`FitMethod`]s they choose.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum FitChoice {
    /// "ridge": the trainer's default ([`FitMethod::PerOutputRidge`]), the penalty pair chosen
    /// per model and per output by closed-form leave-one-out.
    PerOutputRidge,
    /// "ridge, one λ pair for all outputs": [`FitMethod::SharedRidge`] over the default grid
    /// ([`FitMethod::shared_ridge`]), one pair per model shared by the 6 outputs.
    SharedRidge,
    /// "plain LS": minimum-norm least squares ([`FitMethod::Plain`]), as in the paper.
    Plain,
}

impl FitChoice {
    /// The trainer's fit method.
    fn method(self) -> FitMethod {
        match self {
            FitChoice::PerOutputRidge => FitMethod::default(),
            FitChoice::SharedRidge => FitMethod::shared_ridge(),
            FitChoice::Plain => FitMethod::Plain,
        }
    }

    /// The name in report.md, table2.csv and subsets.csv.
    pub(crate) fn label(self) -> &'static str {
        match self {
            FitChoice::PerOutputRidge => "ridge",
            FitChoice::SharedRidge => "ridge, one λ pair for all outputs",
            FitChoice::Plain => "plain LS",
        }
    }

    /// The name in static_errors.csv's `method` column.
    pub(crate) fn tag(self) -> &'static str {
        match self {
            FitChoice::PerOutputRidge => "ridge",
            FitChoice::SharedRidge => "ridge_shared",
            FitChoice::Plain => "plain",
        }
    }
}

/// A learned configuration: model kind, fit and number of training rows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct Learned {
    /// Linear or quadratic ("polynomial" in the paper and the report).
    pub(crate) kind: ModelKind,
    /// How it is fitted.
    pub(crate) fit: FitChoice,
    /// Training rows (the first rows of the seed's pool).
    pub(crate) n: usize,
}

impl Learned {
    /// Linear, ridge, 20 poses.
    pub(crate) const LINEAR: Learned = Learned {
        kind: ModelKind::Linear,
        fit: FitChoice::PerOutputRidge,
        n: BASE_TRAIN,
    };
    /// Quadratic (the paper's "polynomial"), ridge, 20 poses.
    pub(crate) const QUADRATIC: Learned = Learned {
        kind: ModelKind::Quadratic,
        ..Self::LINEAR
    };
    /// Linear, plain LS, 20 poses.
    pub(crate) const LINEAR_PLAIN: Learned = Learned {
        fit: FitChoice::Plain,
        ..Self::LINEAR
    };
    /// Quadratic, plain LS, 20 poses.
    pub(crate) const QUADRATIC_PLAIN: Learned = Learned {
        fit: FitChoice::Plain,
        ..Self::QUADRATIC
    };
    /// Quadratic, ridge with one pair for all outputs, 20 poses.
    pub(crate) const QUADRATIC_SHARED: Learned = Learned {
        fit: FitChoice::SharedRidge,
        ..Self::QUADRATIC
    };

    /// The kind as the paper and the report name it: `ModelKind::Quadratic` (`--model
    /// quadratic`) is the paper's second-order "polynomial" model; the report's notes say so.
    pub(crate) fn kind_label(&self) -> &'static str {
        match self.kind {
            ModelKind::Linear => "Linear",
            ModelKind::Quadratic => "Polynomial",
        }
    }

    /// The trainer's options for this configuration.
    pub(crate) fn options(&self, seed: u64) -> TrainOptions {
        TrainOptions {
            kind: self.kind,
            method: self.fit.method(),
            seed,
            ..TrainOptions::default()
        }
    }

    /// Whether this is one of the 20-pose configurations the dynamic test and the single
    /// models are run for (every fit but the shared-penalty one).
    pub(crate) fn is_evaluated_fully(&self) -> bool {
        self.n == BASE_TRAIN && self.fit != FitChoice::SharedRidge
    }
}

/// All configurations fitted per seed, in the order they are fitted.
pub(crate) fn configs() -> Vec<Learned> {
    let mut v = Vec::new();
    for fit in [FitChoice::PerOutputRidge, FitChoice::Plain] {
        for kind in [ModelKind::Linear, ModelKind::Quadratic] {
            for n in TRAIN_SIZES {
                v.push(Learned { kind, fit, n });
            }
        }
    }
    v.push(Learned::QUADRATIC_SHARED);
    v
}

/// A method compared in the tables: a column of Table 1, a row of Table 2.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Method {
    /// The model-based estimator ([`crate::baseline::ModelBased`]).
    ModelBased,
    /// A learned configuration through `estimator-core`, 8 sensors.
    Learned(Learned),
}

impl Method {
    /// The row's name in Table 2.
    pub(crate) fn table2_label(&self) -> String {
        match self {
            Method::ModelBased => "Model-based".into(),
            Method::Learned(c) if c.n == BASE_TRAIN => format!(
                "{} baseline ({BASE_TRAIN} poses, 8 sensors), {}",
                c.kind_label(),
                c.fit.label()
            ),
            Method::Learned(c) => {
                format!("{} ({} datapoints), {}", c.kind_label(), c.n, c.fit.label())
            }
        }
    }
}

/// Table 1's columns, in order.
pub(crate) const TABLE1_COLUMNS: [Method; 4] = [
    Method::ModelBased,
    Method::Learned(Learned::LINEAR),
    Method::Learned(Learned::QUADRATIC),
    Method::Learned(Learned::QUADRATIC_PLAIN),
];

/// Table 2's rows, in order: the model-based baseline, the 20-pose learned baselines, then the
/// polynomial ablation over the training-set size.
pub(crate) fn table2_rows() -> Vec<Method> {
    let mut v = vec![Method::ModelBased];
    v.extend(
        [
            Learned::LINEAR,
            Learned::QUADRATIC,
            Learned::LINEAR_PLAIN,
            Learned::QUADRATIC_PLAIN,
            Learned::QUADRATIC_SHARED,
        ]
        .map(Method::Learned),
    );
    for fit in [FitChoice::PerOutputRidge, FitChoice::Plain] {
        for n in TRAIN_SIZES.into_iter().filter(|&n| n != BASE_TRAIN) {
            v.push(Method::Learned(Learned {
                n,
                fit,
                ..Learned::QUADRATIC
            }));
        }
    }
    v
}

/// Which test set an error is measured on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Test {
    /// The static test poses (each from a fresh estimator).
    Static,
    /// The trajectory (one estimator along it).
    Dynamic,
}

impl Test {
    /// The section's name in Table 1.
    pub(crate) fn label(self) -> &'static str {
        match self {
            Test::Static => "Static",
            Test::Dynamic => "Dynamic",
        }
    }

    /// The prefix of Table 1's CSV metrics.
    pub(crate) fn tag(self) -> &'static str {
        match self {
            Test::Static => "static",
            Test::Dynamic => "dynamic",
        }
    }
}

/// Position or orientation error.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Quantity {
    /// Euclidean distance (mm).
    Position,
    /// Angle of the relative rotation (deg).
    Orientation,
}

impl Quantity {
    /// Table 1's row name.
    pub(crate) fn label(self) -> &'static str {
        match self {
            Quantity::Position => "Error in position (mm)",
            Quantity::Orientation => "Error in orientation (deg)",
        }
    }

    /// Table 1's CSV metric (after the test's prefix).
    pub(crate) fn tag(self) -> &'static str {
        match self {
            Quantity::Position => "pos_mm",
            Quantity::Orientation => "ori_deg",
        }
    }
}

/// A row of Table 1 (the section headers between them are not rows).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Table1Row {
    /// Runtime per prediction on the host.
    Runtime,
    /// Of which the 28-model ensemble prediction (learned models only).
    Ensemble,
    /// Mean ± sd error on a test set.
    Error(Test, Quantity),
}

/// The errors Table 1 lists under each test.
pub(crate) const TABLE1_ERRORS: [Quantity; 2] = [Quantity::Position, Quantity::Orientation];

/// A group of the 3- and 4-sensor table: single models of one configuration, one subset size.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) struct SubsetGroup {
    /// The configuration (20 poses).
    pub(crate) cfg: Learned,
    /// Sensors each model reads: 3 (stage 5) or 4 (stage 4).
    pub(crate) sensors: u32,
}

impl SubsetGroup {
    /// The groups in the order of the table.
    pub(crate) fn all() -> Vec<SubsetGroup> {
        let mut v = Vec::new();
        for cfg in [
            Learned::LINEAR,
            Learned::QUADRATIC,
            Learned::QUADRATIC_PLAIN,
        ] {
            for sensors in [3, 4] {
                v.push(SubsetGroup { cfg, sensors });
            }
        }
        v
    }

    /// The group's name in the table (ridge unless marked).
    pub(crate) fn label(&self) -> String {
        format!(
            "{} ({} sensors){}",
            self.cfg.kind_label(),
            self.sensors,
            if self.cfg.fit == FitChoice::Plain {
                ", plain LS"
            } else {
                ""
            }
        )
    }
}

/// A row of the 3- and 4-sensor table within a group.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum SubsetPick {
    /// Mean over every subset and seed.
    All,
    /// The tendon readings l1..l4 (4 sensors only).
    TendonsOnly,
    /// The subset with the smallest mean position + orientation error.
    Best,
    /// The subset with the largest.
    Worst,
}

impl SubsetPick {
    /// The row's name after the group's.
    pub(crate) fn label(self) -> &'static str {
        match self {
            SubsetPick::All => "all",
            SubsetPick::TendonsOnly => "tendons only",
            SubsetPick::Best => "best",
            SubsetPick::Worst => "worst",
        }
    }
}
