//! The `kairos` command line: arguments, the subcommands, printing, output paths. Every
//! run goes through `kairos-sim`'s pipeline; this layer only parses, checks and prints.

#[macro_use]
mod out;
mod args;
#[cfg(feature = "multi-process")]
mod bench;
mod check;
mod paths;
mod plot;
mod processes;
mod progress;
mod report;
mod run;
mod sweep;
mod tools;

use args::{Cli, Command, LogWhat};
use clap::Parser;
use std::process::ExitCode;

/// A failure and the exit code it maps to: 2 for bad input, 1 for a failed run or output,
/// 3 for an arm fault, 4 for a task that missed its arrival tolerance.
struct Failure {
    code: u8,
    message: String,
}

impl Failure {
    fn input(message: impl ToString) -> Self {
        Self {
            code: 2,
            message: message.to_string(),
        }
    }
    fn run(message: impl ToString) -> Self {
        Self {
            code: 1,
            message: message.to_string(),
        }
    }
}

/// Parses the command line, runs the subcommand, maps its failure to an exit code.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    // A file over the size limit (`ulimit -f`) is a write error naming the file (EFBIG),
    // not a death by SIGXFSZ that leaves every other output unwritten.
    let _ = signal_hook::flag::register(
        signal_hook::consts::SIGXFSZ,
        std::sync::Arc::new(std::sync::atomic::AtomicBool::new(false)),
    );
    let result = match cli.command {
        Command::Run(args) => run::run(&args),
        #[cfg(feature = "multi-process")]
        Command::Arm(args) => tools::arm(&args),
        #[cfg(feature = "zenoh")]
        Command::Certs { out, hosts } => tools::certs(&out, &hosts),
        #[cfg(feature = "multi-process")]
        Command::Clean { now } => tools::clean(now),
        #[cfg(feature = "multi-process")]
        Command::Bench { what } => bench::command(what),
        Command::Inspect { log, json } => tools::inspect(&log, json),
        Command::Log {
            what:
                LogWhat::Recover {
                    input,
                    output,
                    force,
                },
        } => tools::recover(&input, &output, force),
        Command::Sweep(args) => sweep::command(&args),
        Command::Check { files } => check::check(&files),
        Command::Schema { which, write } => check::schema(which, write.as_deref()),
        Command::Schedule {
            scenario,
            method,
            explain,
            json,
            plot,
            format,
        } => run::schedule_only(
            &scenario,
            &method,
            explain,
            json.as_deref(),
            plot.as_deref(),
            format.into(),
        ),
        Command::Plot { input, out, format } => plot::command(&input, &out, format),
        Command::FoxgloveLayout { input, out } => plot::layout(&input, &out),
    };
    // Printed output that could not be written (other than to a reader that has gone)
    // fails a command that otherwise succeeded.
    let result = result.and_then(|()| match out::stdout_failure() {
        Some(e) => Err(Failure::run(format!("cannot write to stdout: {e}"))),
        None => Ok(()),
    });
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            errln!("kairos: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// The running `kairos` executable (spawned again as `kairos arm`).
#[cfg(feature = "multi-process")]
fn kairos_exe() -> Result<std::path::PathBuf, Failure> {
    std::env::current_exe()
        .map_err(|e| Failure::run(format!("cannot find the kairos executable: {e}")))
}
