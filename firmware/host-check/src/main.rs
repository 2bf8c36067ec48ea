//! Host side of the MCU check (`scripts/mcu-check.sh`; `firmware/qemu/regen.sh` runs
//! `gen`). One module per subcommand:
//!
//! - [`gen`]: the image's scenarios (`src/scenarios.rs`) from the simulator's streams;
//! - [`compare`]: the estimates the image printed against a host run of the same scenarios;
//! - [`trace`]: the image's instruction counts recounted from QEMU's single-step trace;
//! - [`budget`]: the figures against `budget.toml`;
//! - [`board`]: the board firmware's checks (`stream`, `board`, `board-budget`, `beside`).
//!
//! Shared: [`cycles`] (the cycle model `trace --cycles` prices instructions with), [`host`] (the blob, the host run of a scenario, what each scenario must be),
//! [`run`] (the image's output, read with the `qemu-protocol` crate, the one definition of
//! that format), [`error`].

use std::process::ExitCode;

use clap::{Parser, Subcommand};

mod board;
mod budget;
mod compare;
mod cycles;
mod error;
mod gen;
mod host;
mod run;
mod trace;

/// The image's scenarios, as the image compiles them (written by `gen`).
#[path = "../../qemu/src/scenarios.rs"]
mod scenarios;

/// Host side of the MCU check of firmware/qemu (run through scripts/mcu-check.sh).
#[derive(Debug, Parser)]
#[command(name = "host-check")]
struct Cli {
    #[command(subcommand)]
    command: Cmd,
}

#[derive(Debug, Subcommand)]
enum Cmd {
    /// Build the image's scenarios from `firmware-sim simulate` streams (src/scenarios.rs).
    Gen(gen::Args),
    /// Compare the image's estimates (run.txt) with a host run of the same scenarios.
    Compare(compare::Args),
    /// Recount every window from QEMU's `-singlestep -d nochain,exec` log on stdin.
    Trace(trace::Args),
    /// Check the figures (run, size, nm) against budget.toml.
    Budget(budget::Args),
    /// Write a sensor stream CSV as the board firmware embeds it (rows of 8 f32).
    Stream(board::StreamArgs),
    /// Check the board firmware's output under QEMU against a host run.
    Board(board::BoardArgs),
    /// Check the board firmware's flash, RAM and stack against its budget.toml.
    BoardBudget(board::BudgetArgs),
    /// Put a bench log captured on a board beside the cycle model's estimates.
    Beside(board::BesideArgs),
}

fn main() -> ExitCode {
    let result = match Cli::parse().command {
        Cmd::Gen(a) => gen::run(&a),
        Cmd::Compare(a) => compare::run(&a),
        Cmd::Trace(a) => trace::run(&a),
        Cmd::Budget(a) => budget::run(&a),
        Cmd::Stream(a) => board::stream(&a),
        Cmd::Board(a) => board::check(&a),
        Cmd::BoardBudget(a) => board::budget(&a),
        Cmd::Beside(a) => board::beside(&a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("host-check: error: {e}");
            ExitCode::FAILURE
        }
    }
}
