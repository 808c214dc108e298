//! The module's exceptions, and the conversions of the library's errors into them: each
//! carries the command's one-line message as its text.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;

create_exception!(
    _kairos,
    KairosError,
    PyException,
    "Base class of every kairos error."
);
create_exception!(
    _kairos,
    ScenarioError,
    KairosError,
    "A scenario (or sweep) file that does not load: `.path`, `.line`, `.column`, `.field`, `.reason`."
);
create_exception!(
    _kairos,
    ScheduleError,
    KairosError,
    "A cell that cannot be scheduled (infeasible timing, an arm that cannot be retimed)."
);
create_exception!(
    _kairos,
    RunError,
    KairosError,
    "A run that failed or ended in a failure (`.code`: the command's exit code; `.run`: the run, when it ended)."
);
create_exception!(
    _kairos,
    ArrivalError,
    RunError,
    "A run whose end effectors missed their arrival tolerance (the command's exit 4); `.run` is the run."
);
create_exception!(
    _kairos,
    LogError,
    KairosError,
    "A log that cannot be read or written (`.path`)."
);
create_exception!(
    _kairos,
    SweepError,
    KairosError,
    "A sweep that cannot run (its output directory, a variant's environment failure)."
);

/// Registers the exceptions on the module.
pub(crate) fn add(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add("KairosError", py.get_type::<KairosError>())?;
    m.add("ScenarioError", py.get_type::<ScenarioError>())?;
    m.add("ScheduleError", py.get_type::<ScheduleError>())?;
    m.add("RunError", py.get_type::<RunError>())?;
    m.add("ArrivalError", py.get_type::<ArrivalError>())?;
    m.add("LogError", py.get_type::<LogError>())?;
    m.add("SweepError", py.get_type::<SweepError>())?;
    Ok(())
}

/// Sets attributes on an exception's value.
pub(crate) fn with_attrs<'py>(
    py: Python<'py>,
    err: PyErr,
    attrs: &[(&str, Bound<'py, PyAny>)],
) -> PyErr {
    let value = err.value(py);
    for (k, v) in attrs {
        if let Err(e) = value.setattr(*k, v) {
            return e;
        }
    }
    err
}

/// A scenario file's error, located.
pub(crate) fn scenario(py: Python<'_>, e: &kairos_scenario::ScenarioError) -> PyErr {
    let err = ScenarioError::new_err(e.to_string());
    let attrs = (|| -> PyResult<Vec<(&str, Bound<'_, PyAny>)>> {
        Ok(vec![
            ("path", e.file.clone().into_pyobject(py)?.into_any()),
            ("line", e.line.into_pyobject(py)?.into_any()),
            ("column", e.column.into_pyobject(py)?.into_any()),
            ("field", e.field.clone().into_pyobject(py)?.into_any()),
            ("reason", e.reason.clone().into_pyobject(py)?.into_any()),
        ])
    })();
    match attrs {
        Ok(a) => with_attrs(py, err, &a),
        Err(e) => e,
    }
}

/// An error with a `.path` attribute.
pub(crate) fn at_path(py: Python<'_>, err: PyErr, path: &std::path::Path) -> PyErr {
    let Ok(p) = path.display().to_string().into_pyobject(py);
    with_attrs(py, err, &[("path", p.into_any())])
}
