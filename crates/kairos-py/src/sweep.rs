//! `kairos.sweep`: a sweep file run as `kairos sweep FILE --out DIR --threads N` runs it
//! (the same rows, bytes and directory: `--resume` and `sweep merge` work on it).

use crate::errors::{self, SweepError};
use kairos_sweep::{Options, OutputError, Sweep};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;

/// Runs a sweep file into `out` (default `sweeps/<name>`, as the command) on `threads`
/// threads (default: every core); returns the directory. `resume` keeps the rows the
/// directory holds. A Ctrl-C stops it after the variants under way (their rows written)
/// and raises `KeyboardInterrupt`.
#[pyfunction]
#[pyo3(signature = (path, out = None, threads = None, resume = false))]
pub(crate) fn sweep(
    py: Python<'_>,
    path: PathBuf,
    out: Option<PathBuf>,
    threads: Option<usize>,
    resume: bool,
) -> PyResult<String> {
    let sweep = py
        .detach(|| Sweep::load(&path))
        .map_err(|e| errors::scenario(py, &e))?;
    let threads = match threads {
        Some(0) => {
            return Err(pyo3::exceptions::PyValueError::new_err(
                "threads=0: must be at least 1",
            ));
        }
        Some(n) => n,
        None => std::thread::available_parallelism().map_or(1, usize::from),
    };
    let dir = out
        .unwrap_or_else(|| PathBuf::from("sweeps").join(kairos_scenario::file_safe(&sweep.name)));
    let refused = |e: OutputError| errors::at_path(py, SweepError::new_err(e.to_string()), &dir);
    kairos_sweep::output::refuse_in_use(&dir).map_err(refused)?;
    let mut plan = kairos_files::Plan::new();
    plan.dir(
        "out",
        &dir,
        kairos_sweep::output::FILES.map(str::to_owned).to_vec(),
    );
    plan.check()
        .map_err(|e| errors::at_path(py, SweepError::new_err(e.to_string()), &dir))?;
    let flag = Arc::new(AtomicUsize::new(0));
    let sigint = signal_hook::consts::SIGINT;
    let id = signal_hook::flag::register_usize(sigint, Arc::clone(&flag), sigint as usize)
        .map_err(|e| SweepError::new_err(format!("cannot install the signal handler: {e}")))?;
    let opts = Options {
        threads,
        shard: None,
        resume,
        logs: false,
    };
    let ended = py.detach(|| kairos_sweep::execute(&sweep, &dir, opts, &flag, &|_| {}));
    signal_hook::low_level::unregister(id);
    let ended = ended.map_err(refused)?;
    if let Some(sig) = ended.stopped.filter(|_| crate::run::interrupted(&flag)) {
        return Err(crate::run::interrupt(
            py,
            format!(
                "{}: interrupted by signal {sig}: {} of {} variant(s) written; resume=True runs the rest",
                path.display(),
                ended.done,
                ended.total
            ),
        ));
    }
    Ok(dir.display().to_string())
}
