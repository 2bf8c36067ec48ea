//! `firmware-sim`: simulate the neck and its faults, replay streams through the core, demo.
//!
//! Exit codes: 0 success (also when standard output is a closed pipe), 1 runtime failure
//! (writing standard output or drawing a plot failed), 2 bad input or usage.

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use firmware_sim::demo::demo;

const AFTER_HELP: &str = "Files: `-` reads the stream from standard input or writes the \
estimates to standard output. Existing outputs are replaced (written to a temporary file beside \
them and renamed into place when complete, so an error leaves the old file as it was); an \
output that is one of the inputs is refused.
Exit codes: 0 success, 1 runtime failure, 2 bad input or usage.";

/// Prints to standard output; a closed pipe (`| head`) ends the program quietly (exit 0),
/// another write error with exit 1.
macro_rules! say {
    ($($arg:tt)*) => {{
        let mut so = std::io::stdout().lock();
        if let Err(e) = writeln!(so, $($arg)*).and_then(|()| so.flush()) {
            $crate::closed_stdout(&e)
        }
    }};
}

fn closed_stdout(e: &std::io::Error) -> ! {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(0)
    }
    eprintln!("firmware-sim: error: cannot write to standard output: {e}");
    std::process::exit(1)
}

mod args;
mod commands;

use args::{DemoArgs, MatrixArgs, ReplayArgs, ReportArgs, SimulateArgs, SweepArgs};
use commands::{matrix_cmd, print_demo, replay_cmd, report_cmd, simulate_cmd, sweep_cmd};

#[derive(Parser)]
#[command(
    name = "firmware-sim",
    version,
    about = "Neck simulator, fault injection and firmware-style replay of the estimator core",
    after_help = AFTER_HELP
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Write a calibration set (calib.csv, 200 static poses) and fault streams at 300 Hz.
    Simulate(SimulateArgs),
    /// Run the estimator core on a sensor stream, sample by sample, as the firmware does.
    #[command(after_help = AFTER_HELP)]
    Replay(ReplayArgs),
    /// The fault scenario matrix (every sensor × fault kind, multiple and intermittent faults)
    /// and long clean streams, summarised as a markdown table.
    Matrix(MatrixArgs),
    /// The paper's Tables 1 and 2, Figure 6 and eqs. 9–10 on the simulator (see docs/report.md).
    Report(ReportArgs),
    /// The fault-size sweep (how detection is judged): per sensor, step biases of 0.25 … 8 mm
    /// of both signs, drifts, freezes and zeros, onsets during holds and moves; isolation,
    /// latency and the worst pose error on samples reported nominal or degraded, next to the
    /// clean stream's worst.
    Sweep(SweepArgs),
    /// The whole pipeline: simulate, fit on 20 poses, blob, core, replay fault scenarios.
    Demo(DemoArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(a) => simulate_cmd(&a),
        Command::Replay(a) => replay_cmd(&a),
        Command::Matrix(a) => matrix_cmd(&a),
        Command::Report(a) => report_cmd(&a),
        Command::Sweep(a) => sweep_cmd(&a),
        Command::Demo(a) => demo(&a.out, a.seed, a.train_rows).map(|r| print_demo(&r, &a.out)),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        // An output into a pipe closed by its reader (`| head`): a quiet end.
        Err(e) if e.is_broken_pipe() => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("firmware-sim: error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

#[cfg(test)]
mod tests {
    use clap::CommandFactory;

    /// Every `--design` option's help names every design neck-sim knows (the list is written
    /// by hand in args.rs, so that a wrong name stays a one-line usage error).
    #[test]
    fn design_help_lists_every_design() {
        let cli = super::Cli::command();
        let mut seen = 0;
        for sub in cli.get_subcommands() {
            for arg in sub.get_arguments().filter(|a| a.get_id() == "design") {
                let values: Vec<String> = arg
                    .get_possible_values()
                    .iter()
                    .map(|v| v.get_name().to_string())
                    .collect();
                let names: Vec<&str> = neck_sim::design::Design::ALL
                    .iter()
                    .map(|d| d.name())
                    .collect();
                assert_eq!(values, names, "{} --design", sub.get_name());
                seen += 1;
            }
        }
        assert_eq!(seen, 4, "simulate, matrix, report and sweep take --design");
    }
}
