//! Runs the `kairos` executable under test. Only the root package's integration tests know
//! its path (`env!("CARGO_BIN_EXE_kairos")`), so they hand it in.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// The `kairos` command line under test: its executable and where runs write their logs.
#[derive(Debug, Clone)]
pub struct Cli {
    exe: PathBuf,
    runs_dir: Option<PathBuf>,
}

impl Cli {
    /// The executable at `exe`, with the environment's run-log directory.
    pub fn new(exe: impl Into<PathBuf>) -> Self {
        Self {
            exe: exe.into(),
            runs_dir: None,
        }
    }

    /// Runs write their logs to `dir` (`KAIROS_RUNS_DIR`), not to the repository's `runs/`.
    pub fn runs_dir(mut self, dir: impl AsRef<Path>) -> Self {
        self.runs_dir = Some(dir.as_ref().to_path_buf());
        self
    }

    /// A command for the executable with the environment set, to add arguments, stdin or
    /// pipes to.
    pub fn command(&self) -> Command {
        let mut c = Command::new(&self.exe);
        if let Some(dir) = &self.runs_dir {
            c.env("KAIROS_RUNS_DIR", dir);
        }
        c
    }

    /// Runs `kairos ARGS` to the end; its output (panics if it cannot start).
    pub fn output(&self, args: &[&str]) -> Output {
        match self.command().args(args).output() {
            Ok(out) => out,
            Err(e) => panic!("{} does not start: {e}", self.exe.display()),
        }
    }

    /// Runs `kairos ARGS` to the end; its (exit code, stdout, stderr), -1 for a signal.
    pub fn run(&self, args: &[&str]) -> (i32, String, String) {
        texts(&self.output(args))
    }
}

/// An output's (exit code, stdout, stderr), -1 for a signal, the streams read lossily.
pub fn texts(out: &Output) -> (i32, String, String) {
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}
