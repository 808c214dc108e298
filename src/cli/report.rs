//! `kairos sweep report DIR` (and the report at the end of every sweep): the statistics
//! and their tables come from the sweep engine (`kairos_sweep::report`), the figures from
//! `kairos-plot`; this checks the outputs, prints and writes.

use super::Failure;
use kairos_sweep::report::Data;
use std::path::Path;

/// Reads `dir`, prints its report, writes the JSON and the figures when asked.
pub fn show(dir: &Path, plot: Option<&Path>, json: Option<&Path>) -> Result<(), Failure> {
    let mut plan = kairos_files::Plan::new();
    // the sweep's own files are not to be overwritten by the report's (the directory is
    // only read: it need not be writable)
    plan.keep(
        "DIR",
        dir,
        kairos_sweep::output::FILES.map(str::to_owned).to_vec(),
    );
    if let Some(p) = json {
        plan.file("--json", p);
    }
    if let Some(d) = plot {
        plan.dir("--plot", d, Vec::new());
    }
    let checked = super::paths::check(&plan)?;
    let data = Data::read(dir).map_err(super::sweep::output_failure)?;
    let report = data.report();
    out!("{}", report.text());
    // both outputs attempted, each failure named
    let mut failed = Vec::new();
    if let (Some(given), Some(path)) = (json, checked.target("--json")) {
        match report.write_json(path) {
            Ok(()) => outln!("report: {}", given.display()),
            Err(e) => failed.push(format!("report: {e}")),
        }
    }
    if let Some(out) = checked.target("--plot") {
        match figures(&data, out) {
            Ok(n) => outln!("{n} figure(s): {}", out.display()),
            Err(f) => failed.push(f.message),
        }
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Failure::run(failed.join("; ")))
    }
}

/// Writes the figures of `data` into `out`; returns how many files.
fn figures(data: &Data, out: &Path) -> Result<usize, Failure> {
    kairos_plot::sweep_figures(out, data)
        .map(|w| w.len())
        .map_err(Failure::run)
}
