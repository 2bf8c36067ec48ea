//! Typed errors that point into a file: which file, which row (its 1-based line number in the
//! file) and which column, and what was expected there.

use std::fmt;
use std::path::{Path, PathBuf};

/// A problem with an input or output file, pointing at where it is.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error("{}: {kind}", location(.file, .row, .column))]
#[non_exhaustive]
pub struct DataError {
    /// The file concerned (`<stdin>` or `<stdout>` for `-`).
    pub file: PathBuf,
    /// Line in the file (1 = first line), where it applies.
    pub row: Option<usize>,
    /// Column name, where it applies.
    pub column: Option<String>,
    /// What is wrong, and what was expected.
    pub kind: ErrorKind,
}

/// What is wrong with a file.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ErrorKind {
    /// Reading, creating, writing or renaming failed.
    #[error("cannot {action}: {message}")]
    Io {
        /// What was being done: `read`, `write`, `create`, ...
        action: &'static str,
        /// The I/O error's kind (e.g. [`std::io::ErrorKind::BrokenPipe`]).
        io_kind: std::io::ErrorKind,
        /// The I/O error's text.
        message: String,
    },
    /// A directory where a file was expected.
    #[error("is a directory, expected {expected}")]
    IsDirectory {
        /// What was expected, e.g. `a CSV file`.
        expected: &'static str,
    },
    /// Nothing but blank and comment lines.
    #[error("empty file: expected a header row{expected}")]
    Empty {
        /// What the header needs, e.g. ` with l1..l8` (or empty).
        expected: &'static str,
    },
    /// A header and no data row.
    #[error("no data rows after the header")]
    NoRows,
    /// A required column is not in the header.
    #[error("missing required column (header has: {}){}", .header.join(","), hint_text(.hint))]
    MissingColumn {
        /// The header's column names.
        header: Vec<String>,
        /// A hint, e.g. when the header looks like another separator was used.
        hint: Option<String>,
    },
    /// A column name appears twice.
    #[error("column appears more than once")]
    DuplicateColumn,
    /// A row with a different number of cells from the header.
    #[error("has {cells} cells, the header has {header}{}", hint_text(.hint))]
    Ragged {
        /// Cells of the row.
        cells: usize,
        /// Cells of the header.
        header: usize,
        /// A hint (e.g. a truncated last line).
        hint: Option<String>,
    },
    /// A cell that is not a number.
    #[error("not a number: {cell:?}{}", hint_text(.hint))]
    NotANumber {
        /// The cell (at most 40 characters of it).
        cell: String,
        /// A hint, e.g. about decimal commas.
        hint: Option<String>,
    },
    /// An empty or `NA` cell where a value is required.
    #[error("{} cell: expected a number (a missing reading is allowed only in sensor streams)", if .0.is_empty() { "empty" } else { .0.as_str() })]
    Missing(String),
    /// A `NaN` where it is not allowed.
    #[error("NaN is not allowed here")]
    NaN,
    /// An infinite value where it is not allowed.
    #[error("infinite value is not allowed here")]
    Infinite,
    /// Bytes that are not UTF-8.
    #[error("not UTF-8 text")]
    NotUtf8,
    /// An output path that is one of the inputs.
    #[error("is also an input ({}): refusing to overwrite it; choose another output path", .input.display())]
    SameAsInput {
        /// The input it resolves to.
        input: PathBuf,
    },
    /// Any other problem, in words.
    #[error("{0}")]
    Invalid(String),
}

fn hint_text(hint: &Option<String>) -> String {
    hint.as_ref().map_or(String::new(), |h| format!(" ({h})"))
}

fn location<'a>(file: &'a Path, row: &Option<usize>, column: &'a Option<String>) -> Location<'a> {
    Location {
        file,
        row: *row,
        column: column.as_deref(),
    }
}

/// `file: row R, column C` as the messages show it.
struct Location<'a> {
    file: &'a Path,
    row: Option<usize>,
    column: Option<&'a str>,
}

impl fmt::Display for Location<'_> {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{}", self.file.display())?;
        if let Some(r) = self.row {
            write!(f, ": row {r}")?;
        }
        if let Some(c) = self.column {
            write!(f, ", column {c}")?;
        }
        Ok(())
    }
}

impl DataError {
    /// An error of `kind` about `file`, at `row` and `column` where given.
    pub fn new(file: &Path, row: Option<usize>, column: Option<&str>, kind: ErrorKind) -> Self {
        DataError {
            file: file.to_path_buf(),
            row,
            column: column.map(str::to_string),
            kind,
        }
    }

    /// An error about a whole file, in words.
    pub fn file(file: &Path, message: impl Into<String>) -> Self {
        Self::new(file, None, None, ErrorKind::Invalid(message.into()))
    }

    /// An error at a row (and optionally column), in words.
    pub fn at(file: &Path, row: usize, column: Option<&str>, message: impl Into<String>) -> Self {
        Self::new(file, Some(row), column, ErrorKind::Invalid(message.into()))
    }

    /// An I/O error while doing `action` (`read`, `write`, ...) on `file`.
    pub fn io(file: &Path, action: &'static str, e: &std::io::Error) -> Self {
        Self::new(
            file,
            None,
            None,
            ErrorKind::Io {
                action,
                io_kind: e.kind(),
                message: e.to_string(),
            },
        )
    }

    /// Whether this is a write to a closed pipe (e.g. `| head`), which a command line tool
    /// ends quietly on.
    pub fn is_broken_pipe(&self) -> bool {
        matches!(
            self.kind,
            ErrorKind::Io {
                io_kind: std::io::ErrorKind::BrokenPipe,
                ..
            }
        )
    }
}
