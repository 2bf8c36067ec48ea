//! The error type the host tools share (firmware-sim, its report, and host-trainer's fits
//! seen from them), and the exit code a binary gives each (0 ok, 1 runtime failure, 2 bad
//! input or usage).

use std::path::{Path, PathBuf};

use neck_io::DataError;

/// Exit code of a runtime failure (a fit on simulated data, a plot that cannot be drawn).
pub const EXIT_RUNTIME: u8 = 1;
/// Exit code of bad input or usage (a file's content, a missing file, an option value).
pub const EXIT_INPUT: u8 = 2;

/// What went wrong in a host tool's command.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A file could not be read or written, or its content is wrong (names file, row, column).
    #[error(transparent)]
    Data(Box<DataError>),
    /// An option value or combination that is not allowed.
    #[error("{0}")]
    Usage(String),
    /// A plot file name whose extension is neither `.png` nor `.svg`.
    #[error("{}: cannot draw a plot in {}: the plot's file name must end in .png or .svg", .path.display(), ext_text(.extension))]
    PlotFormat {
        /// The plot's path.
        path: PathBuf,
        /// Its extension (lower case), if any.
        extension: Option<String>,
    },
    /// Fewer than two samples to plot.
    #[error("{}: nothing to plot (fewer than two samples)", .path.display())]
    NothingToPlot {
        /// The plot's path.
        path: PathBuf,
    },
    /// The plotting backend failed.
    #[error("{}: cannot draw plot: {message}", .path.display())]
    Plot {
        /// The plot's path.
        path: PathBuf,
        /// The backend's error, in words.
        message: String,
    },
    /// Fitting or encoding a blob failed (host-trainer's error, in its words; a fit's bad
    /// data is [`SimError::Data`]).
    #[error("{0}")]
    Fit(String),
    /// A blob the trainer wrote was rejected by the core.
    #[error("invalid blob: {0}")]
    Blob(estimator_core::Error),
    /// A computation on the simulated neck failed (a singular matrix, a missing model).
    #[error("{0}")]
    Numeric(String),
    /// A worker thread panicked.
    #[error("a worker thread panicked")]
    WorkerPanicked,
    /// A failure in the run of one seed.
    #[error("seed {seed}: {source}")]
    Seed {
        /// The seed.
        seed: u64,
        /// What failed.
        source: Box<SimError>,
    },
}

impl From<DataError> for SimError {
    fn from(e: DataError) -> Self {
        SimError::Data(Box::new(e))
    }
}

fn ext_text(ext: &Option<String>) -> String {
    ext.as_ref()
        .map_or("a file without extension".to_string(), |e| {
            format!("format .{e}")
        })
}

impl SimError {
    /// A plotting backend's error on `path`.
    pub fn plot(path: &Path, e: &dyn std::fmt::Display) -> Self {
        SimError::Plot {
            path: path.to_path_buf(),
            message: e.to_string(),
        }
    }

    /// The exit code of the binary for this error, as `host-trainer` gives them:
    /// [`EXIT_INPUT`] for bad input or usage (a file's content, a path that cannot be read or
    /// written, an option value), [`EXIT_RUNTIME`] for a failure while working (a fit, a
    /// plot that cannot be drawn).
    pub fn exit_code(&self) -> u8 {
        match self {
            SimError::Data(_)
            | SimError::Usage(_)
            | SimError::PlotFormat { .. }
            | SimError::NothingToPlot { .. } => EXIT_INPUT,
            SimError::Seed { source, .. } => source.exit_code(),
            _ => EXIT_RUNTIME,
        }
    }

    /// Whether this is a write to a closed pipe (`| head`), which ends a command quietly.
    pub fn is_broken_pipe(&self) -> bool {
        matches!(self, SimError::Data(e) if e.is_broken_pipe())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exit_codes_by_type() {
        let p = Path::new("fig.jpg");
        let fmt = SimError::PlotFormat {
            path: p.into(),
            extension: Some("jpg".into()),
        };
        assert_eq!(fmt.exit_code(), EXIT_INPUT);
        assert!(fmt.to_string().contains("format .jpg"), "{fmt}");
        assert_eq!(SimError::plot(p, &"no space").exit_code(), EXIT_RUNTIME);
        assert_eq!(SimError::Usage("--rate".into()).exit_code(), EXIT_INPUT);
        let io = |action, kind| {
            DataError::io(
                Path::new("out.csv"),
                action,
                &std::io::Error::new(kind, "x"),
            )
        };
        let read = SimError::from(io("read", std::io::ErrorKind::NotFound));
        assert_eq!(read.exit_code(), EXIT_INPUT);
        let write = SimError::from(io("write", std::io::ErrorKind::NotFound));
        assert_eq!(write.exit_code(), EXIT_INPUT);
        assert_eq!(SimError::Fit("singular".into()).exit_code(), EXIT_RUNTIME);
        assert!(!write.is_broken_pipe());
        assert!(SimError::from(io("write", std::io::ErrorKind::BrokenPipe)).is_broken_pipe());
        let bad_cell = DataError::at(Path::new("s.csv"), 3, Some("l2"), "not a number");
        assert_eq!(SimError::from(bad_cell).exit_code(), EXIT_INPUT);
        let seed = SimError::Seed {
            seed: 4,
            source: Box::new(SimError::WorkerPanicked),
        };
        assert_eq!(seed.exit_code(), EXIT_RUNTIME);
        assert!(seed.to_string().starts_with("seed 4: "));
    }
}
