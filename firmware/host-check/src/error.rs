//! host-check's errors: what went wrong, with the file and the way out where there is one.

use std::path::PathBuf;

use qemu_protocol::parse::ParseError;

/// Everything a subcommand can fail with.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// Reading an input or writing an output failed.
    #[error("{}: {source}", path.display())]
    Io {
        path: PathBuf,
        source: std::io::Error,
    },
    /// A CSV stream or an output file (neck-io's errors name file, row and column).
    #[error(transparent)]
    Data(#[from] neck_io::DataError),
    /// The stream has a header and no rows.
    #[error("{}: no data rows after the header", .0.display())]
    EmptyStream(PathBuf),
    /// A scenario row past the end of its stream.
    #[error("{}: no row {row} (the stream has {rows})", path.display())]
    StreamTooShort {
        path: PathBuf,
        row: usize,
        rows: usize,
    },
    /// The blob does not load.
    #[error("{}: rejected by ModelSet::from_bytes: {reason} (the blob format changed? regenerate it with firmware/qemu/regen.sh)", path.display())]
    Blob { path: PathBuf, reason: String },
    /// A scenario's host run is not what its name says.
    #[error("scenario {name} no longer is what its name says (status {status}, faulty {faulty:#04x}, evaluations {evaluations}): the detector changed; regenerate the scenarios with firmware/qemu/regen.sh (and adapt host-check gen if it fails there)")]
    Property {
        name: &'static str,
        status: &'static str,
        faulty: u8,
        evaluations: u16,
    },
    /// A malformed line in the image's output.
    #[error("{}: line {line}: {source}", path.display())]
    RunLine {
        path: PathBuf,
        line: usize,
        source: ParseError,
    },
    /// The image printed an `error` line.
    #[error("the image reported: error {0}")]
    Image(String),
    /// No `done` line.
    #[error("{}: the image did not finish (no `done` line)", .0.display())]
    Unfinished(PathBuf),
    /// The run lacks a line the check needs.
    #[error("{}: {what}", path.display())]
    Missing { path: PathBuf, what: String },
    /// QEMU and the host disagree on a scenario's estimate.
    #[error("scenario {scenario}: {what}")]
    Mismatch { scenario: String, what: String },
    /// The trace does not have two windows per scenario.
    #[error("trace: {windows} windows for {scenarios} scenarios (expected 2 each): was the image run with the `trace` argument?")]
    TraceWindows { windows: usize, scenarios: usize },
    /// A trace line of the expected form with an unreadable address.
    #[error("bad trace line: {0}")]
    TraceLine(String),
    /// The trace's counts differ from SysTick's.
    #[error("instruction counts from the trace and from SysTick disagree")]
    TraceDisagrees,
    /// An executed instruction the cycle model cannot price.
    #[error("cycle model: the instruction at {pc:#x}: {what}")]
    Unpriced { pc: u32, what: String },
    /// `--cycles` without `--elf`.
    #[error("trace --cycles needs --elf (the disassembly)")]
    CyclesNeedElf,
    /// `--cycles` on a trace without register dumps.
    #[error("trace --cycles: no register dumps in the trace (run QEMU with -d nochain,exec,cpu)")]
    NoRegisters,
    /// A malformed line of the cycles file.
    #[error("{}: line {line}: expected `cycles NAME INSNS ZERO_WS FLASH`", path.display())]
    CyclesLine { path: PathBuf, line: usize },
    /// `--profile NAME` names no scenario of the run.
    #[error("no scenario {0}")]
    NoScenario(String),
    /// Running a tool (addr2line) failed.
    #[error("{tool}: {source}")]
    Tool {
        tool: &'static str,
        source: std::io::Error,
    },
    /// A malformed line of budget.toml.
    #[error("budget line {line}: {what}")]
    BudgetLine { line: usize, what: &'static str },
    /// budget.toml names a figure that is not measured.
    #[error("budget names {0}, which is not measured")]
    UnknownFigure(String),
    /// Figures above their budget.
    #[error("over budget: {}", .0.join(", "))]
    OverBudget(Vec<String>),
    /// gen found no worst-case reading (no offset tried).
    #[error("board: {0}")]
    Board(String),

    #[error("no worst-case reading")]
    NoWorstCase,
}

/// host-check's result.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Reads a text file.
pub fn read_text(path: &std::path::Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}
