//! `kairos.Scenario`: a loaded, validated scenario file, and its schedule.

use crate::errors::{self, ScheduleError};
use kairos_scenario::Scenario as Cell;
use pyo3::prelude::*;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// A scenario: a cell of arms, their tasks, the plant and the controller settings, loaded
/// and validated as `kairos check` does.
#[pyclass(module = "kairos._kairos", frozen)]
pub(crate) struct Scenario {
    pub(crate) cell: Arc<Cell>,
}

impl Scenario {
    /// The label its errors and logs name it by (the file, or the name given).
    pub(crate) fn label(&self) -> &str {
        self.cell.origin.0.path()
    }
}

/// Why a cell has no schedule: the command's message for an arm that cannot be retimed.
fn unschedulable(label: &str) -> PyErr {
    ScheduleError::new_err(format!(
        "{label}: an arm uses the apf controller, which cannot be retimed: nothing to schedule"
    ))
}

/// A scheduling error as `ScheduleError`, keeping the field and reason it names.
pub(crate) fn schedule_error(py: Python<'_>, e: &kairos_scenario::ScenarioError) -> PyErr {
    let err = ScheduleError::new_err(e.to_string());
    let attrs = (|| -> PyResult<Vec<(&str, Bound<'_, PyAny>)>> {
        Ok(vec![
            ("field", e.field.clone().into_pyobject(py)?.into_any()),
            ("reason", e.reason.clone().into_pyobject(py)?.into_any()),
        ])
    })();
    match attrs {
        Ok(a) => errors::with_attrs(py, err, &a),
        Err(e) => e,
    }
}

#[pymethods]
impl Scenario {
    /// Loads and validates a scenario file.
    #[staticmethod]
    fn load(py: Python<'_>, path: PathBuf) -> PyResult<Self> {
        let cell = py
            .detach(|| Cell::load(&path))
            .map_err(|e| errors::scenario(py, &e))?;
        Ok(Self {
            cell: Arc::new(cell),
        })
    }

    /// Validates scenario text; `name` labels its errors (as a file name would).
    #[staticmethod]
    #[pyo3(signature = (text, name = "<string>"))]
    fn from_toml(py: Python<'_>, text: String, name: &str) -> PyResult<Self> {
        let cell = Cell::parse(Path::new(name), text).map_err(|e| errors::scenario(py, &e))?;
        Ok(Self {
            cell: Arc::new(cell),
        })
    }

    /// The scenario's name.
    #[getter]
    fn name(&self) -> &str {
        &self.cell.name
    }

    /// The file it was loaded from (or the name it was given).
    #[getter]
    fn path(&self) -> String {
        self.label().to_owned()
    }

    /// The arms' names, in the file's order.
    #[getter]
    fn arms(&self) -> Vec<String> {
        self.cell.arms.iter().map(|a| a.name.clone()).collect()
    }

    /// The scenario's text, as loaded.
    #[getter]
    fn text(&self) -> &str {
        self.cell.origin.0.text()
    }

    /// Control period [s].
    #[getter]
    fn dt(&self) -> f64 {
        self.cell.dt
    }

    /// The schedule as `kairos schedule --json` writes it (JSON text).
    fn schedule_json(&self, py: Python<'_>) -> PyResult<String> {
        let cell = Arc::clone(&self.cell);
        let scheduled = py.detach(|| kairos_sim::timing::schedule_until(&cell, None));
        let schedule = scheduled
            .map_err(|e| schedule_error(py, &e))?
            .ok_or_else(|| unschedulable(self.label()))?;
        let record = kairos_sim::report::schedule_record(&cell, &schedule);
        serde_json::to_string_pretty(&record)
            .map_err(|e| ScheduleError::new_err(format!("schedule: {e}")))
    }

    /// Runs the cell as `kairos run` does; see `kairos.Scenario.run`.
    #[pyo3(signature = (plant = None, coupling = None, in_process = true, log = None, force = false, arm_command = Vec::new()))]
    #[allow(clippy::too_many_arguments)]
    fn run(
        &self,
        py: Python<'_>,
        plant: Option<String>,
        coupling: Option<String>,
        in_process: bool,
        log: Option<PathBuf>,
        force: bool,
        arm_command: Vec<String>,
    ) -> PyResult<crate::run::Run> {
        crate::run::run(
            py,
            &self.cell,
            crate::run::Request {
                plant,
                coupling,
                in_process,
                log,
                force,
                arm_command,
            },
        )
    }

    fn __repr__(&self) -> String {
        format!(
            "Scenario({:?}, arms={:?}, path={:?})",
            self.cell.name,
            self.arms(),
            self.path()
        )
    }
}
