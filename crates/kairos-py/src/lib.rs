//! `kairos._kairos`, the extension module behind the Python package `kairos` (python/):
//! scenarios, schedules, runs, sweeps and logs, through the same library calls as the
//! `kairos` command, so that every value is the command's, bit for bit.
//!
//! This layer is thin on purpose: it hands Python JSON text (the command's own
//! serialisations: `--summary`, `schedule --json`) and little-endian `f64` buffers (the
//! `--csv` trajectories), and python/kairos/ shapes them into dicts, numpy arrays and
//! DataFrames. Long work (runs, sweeps, scheduling) runs with the interpreter released, a
//! Ctrl-C stopping it the way it stops the command (the run ends at the next tick, its
//! outputs are finished as for a signal, then `KeyboardInterrupt` is raised).
// PyO3's macros expand to `unsafe` blocks (the CPython API); there is no hand-written one.
#![allow(unsafe_code)]

mod errors;
mod logs;
mod run;
mod scenario;
mod sweep;

use pyo3::prelude::*;

/// The version of kairos this module was built from (as `kairos --version`).
#[pyfunction]
fn version() -> &'static str {
    env!("CARGO_PKG_VERSION")
}

/// Serves one arm of a multi-process run on stdin's setup (the body of `kairos arm`; the
/// world spawns `python -m kairos._arm`). Returns when the world says stop.
#[pyfunction]
fn serve_arm(py: Python<'_>) -> PyResult<()> {
    #[cfg(feature = "multi-process")]
    {
        py.detach(|| kairos_sim::multi::serve_arm(std::io::stdin().lock()))
            .map_err(|e| errors::RunError::new_err(format!("arm: {e}")))
    }
    #[cfg(not(feature = "multi-process"))]
    {
        let _ = py;
        Err(errors::RunError::new_err(
            "arm: this build of kairos leaves out the multi-process runtime",
        ))
    }
}

#[pymodule]
fn _kairos(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(version, m)?)?;
    m.add_function(wrap_pyfunction!(serve_arm, m)?)?;
    m.add_function(wrap_pyfunction!(logs::read_log, m)?)?;
    m.add_function(wrap_pyfunction!(sweep::sweep, m)?)?;
    m.add_class::<scenario::Scenario>()?;
    m.add_class::<run::Run>()?;
    m.add("MULTI_PROCESS", cfg!(feature = "multi-process"))?;
    m.add("RAPIER", cfg!(feature = "rapier"))?;
    errors::add(m)
}
