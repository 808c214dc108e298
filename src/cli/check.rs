//! `kairos check FILE…`: validates scenario and sweep files without running them, and
//! `kairos schema`: prints or writes their JSON Schemas.
//!
//! A file is a sweep when its top level has `base` or `cells` (a scenario has neither),
//! so one command checks a whole directory of both kinds. A scenario is loaded (every key
//! and value validated) and scheduled, as `kairos run` would, but not run; a sweep is
//! loaded, which validates the file, every base scenario and every axis value in every
//! base (a combination the validation refuses stays a result row, as in a run).

use super::Failure;
use super::paths::write_file;
use kairos_scenario::Scenario;
use kairos_sweep::Sweep;
use std::path::Path;

/// `kairos check FILE…`: one line per file (a summary, or its located error); exit 2 when
/// any file has an error.
pub fn check(files: &[std::path::PathBuf]) -> Result<(), Failure> {
    let mut failed = Vec::new();
    for f in files {
        match check_one(f) {
            Ok(line) => outln!("{}: ok: {line}", f.display()),
            Err(e) => {
                outln!("{}: error", f.display());
                errln!("kairos: {e}");
                failed.push(f.display().to_string());
            }
        }
    }
    match failed.len() {
        0 => Ok(()),
        1 if files.len() == 1 => Err(Failure::input(format!("{} has an error", failed[0]))),
        n => Err(Failure::input(format!(
            "{n} of {} file(s) have errors: {}",
            files.len(),
            failed.join(", ")
        ))),
    }
}

/// Whether the file is a sweep file (top-level `base` or `cells`). A file that is not TOML
/// is a scenario here: its loading reports the syntax error.
fn is_sweep(path: &Path) -> bool {
    let Ok(text) = std::fs::read_to_string(path) else {
        return false;
    };
    toml::from_str::<toml::Table>(&text)
        .is_ok_and(|t| t.contains_key("base") || t.contains_key("cells"))
}

fn check_one(path: &Path) -> Result<String, String> {
    if is_sweep(path) {
        let s = Sweep::load(path).map_err(|e| e.to_string())?;
        let axes: Vec<String> = s
            .axes
            .iter()
            .map(|a| format!("{} ({})", a.path, a.values.len()))
            .collect();
        return Ok(format!(
            "sweep {:?}: {} base(s), {} axis/axes{}, {} repeat(s): {} variant(s); every axis value fits every base (not scheduled: a variant that cannot be scheduled is a result row)",
            s.name,
            s.bases.len(),
            s.axes.len(),
            if axes.is_empty() {
                String::new()
            } else {
                format!(" [{}]", axes.join(", "))
            },
            s.repeats,
            s.variants()
        ));
    }
    let s = Scenario::load(path).map_err(|e| e.to_string())?;
    let tasks: usize = s.arms.iter().map(|a| a.tasks.len()).sum();
    let head = format!(
        "scenario {:?}: {} arm(s), {} task(s), dt {} s, {} plant, {} coupling",
        s.name,
        s.arms.len(),
        tasks,
        s.dt,
        s.plant.kind.name(),
        s.coupling.name()
    );
    let resolved = kairos_sim::resolve(&s).map_err(|e| e.to_string())?;
    let timing = match &resolved.schedule {
        Some(sch) => format!(
            "feasible: makespan {:.3} s (lower bound {:.3} s, sequential {:.3} s), {}, run {:.3} s",
            sch.figures.makespan,
            sch.figures.lower_bound,
            sch.figures.sequential_makespan,
            if sch.figures.predicted_min_clearance.is_finite() {
                format!(
                    "predicted min clearance {:.4} m (margin {} m)",
                    sch.figures.predicted_min_clearance, s.margin
                )
            } else {
                "no two bodies to keep apart".to_owned()
            },
            resolved.timing.duration
        ),
        None => format!(
            "not scheduled (an apf arm: the file's own timing), run {:.3} s",
            resolved.timing.duration
        ),
    };
    Ok(format!("{head}; {timing}"))
}

/// `kairos schema scenario|sweep` (print one) or `kairos schema --write DIR` (both files).
pub fn schema(
    which: Option<super::args::SchemaWhich>,
    write: Option<&Path>,
) -> Result<(), Failure> {
    use super::args::SchemaWhich;
    let scenario = || kairos_scenario::schema::to_text(&kairos_scenario::schema::scenario());
    let sweep = || kairos_scenario::schema::to_text(&kairos_sweep::file::schema());
    match (which, write) {
        (Some(SchemaWhich::Scenario), None) => print!("{}", scenario()),
        (Some(SchemaWhich::Sweep), None) => print!("{}", sweep()),
        (None, Some(dir)) => {
            let files = [
                (kairos_scenario::schema::SCENARIO_SCHEMA_FILE, scenario()),
                (kairos_sweep::file::SWEEP_SCHEMA_FILE, sweep()),
            ];
            let names = files.iter().map(|(n, _)| (*n).to_owned()).collect();
            super::paths::check(kairos_files::Plan::new().dir("--write", dir, names))?;
            let mut failed = Vec::new();
            for (name, text) in files {
                let p = dir.join(name);
                match write_file("schema", &p, &text) {
                    Ok(()) => outln!("{}", p.display()),
                    Err(f) => failed.push(f.message),
                }
            }
            if !failed.is_empty() {
                return Err(Failure::run(failed.join("; ")));
            }
        }
        _ => {
            return Err(Failure::input(
                "schema: give scenario or sweep (printed), or --write DIR (both files)",
            ));
        }
    }
    Ok(())
}
