//! `kairos plot` and the figures of `kairos run --plot` and `kairos schedule --plot`: one
//! function writes a run's figures, whether the run happened now or is read back from its
//! log, so both give the same files; and `kairos foxglove-layout`.

use super::args::{FormatArg, RunArgs};
use super::paths::write_file;
use super::{Failure, run};
use kairos_log::{LogFile, ScheduleRecord};
use kairos_plot::Format;
use kairos_scenario::Scenario;
use kairos_sim::Timing;
use kairos_sim::trace::Trace;
use std::io::Read;
use std::path::{Path, PathBuf};

/// The first bytes of every MCAP file.
const MCAP_MAGIC: &[u8] = b"\x89MCAP0\r\n";

/// Whether `path` names a run log: an `.mcap` file, or any file that starts like one.
fn is_log(path: &Path) -> bool {
    if path.extension().is_some_and(|e| e == "mcap") {
        return true;
    }
    let mut head = [0_u8; 8];
    std::fs::File::open(path)
        .and_then(|mut f| f.read_exact(&mut head))
        .is_ok_and(|()| head == MCAP_MAGIC)
}

/// Writes a run's figures into `dir`: the paper's figures and the Gantt chart over the
/// smallest clearance measured at every tick; prints each file.
pub fn write_run_figures(
    scenario: &Scenario,
    timing: &Timing,
    schedule: Option<&ScheduleRecord>,
    trace: &Trace,
    dir: &Path,
    format: Format,
) -> Result<(), Failure> {
    let fail = |e: &kairos_plot::PlotError| format!("{}: cannot write figures: {e}", dir.display());
    // every figure attempted; each failure named
    let (files, errors) = kairos_plot::figures_each(scenario, trace, dir, format);
    let mut failed: Vec<String> = errors.iter().map(fail).collect();
    for f in files {
        outln!("figure: {}", f.display());
    }
    let clearance = kairos_plot::smallest_clearance(scenario, trace);
    let mut chart = kairos_plot::gantt_of_run(scenario, timing, schedule, clearance);
    chart.self_clearance = kairos_plot::smallest_self_clearance(scenario, trace);
    match kairos_plot::gantt(dir, &chart, format) {
        Ok(f) => outln!("figure: {}", f.display()),
        Err(e) => failed.push(fail(&e)),
    }
    if failed.is_empty() {
        Ok(())
    } else {
        Err(Failure::run(failed.join("; ")))
    }
}

/// `kairos plot INPUT --out DIR`: a log's figures from the log alone, or a scenario run now
/// (in this process, without a log) with `--plot`.
pub fn command(input: &Path, out: &Path, format: FormatArg) -> Result<(), Failure> {
    if !is_log(input) {
        return run::run(&RunArgs {
            scenario: Some(input.to_owned()),
            plot: Some(out.to_owned()),
            plot_format: format,
            in_process: true,
            no_log: true,
            ..RunArgs::default()
        });
    }
    let log = LogFile::open(input).map_err(Failure::input)?;
    let logged = kairos_sim::runlog::load(&log).map_err(Failure::input)?;
    let names = kairos_plot::run_figure_files(&logged.scenario, format.into(), false);
    let out = &super::paths::check(kairos_files::Plan::new().dir("--out", out, names))?
        .target("--out")
        .unwrap_or(out)
        .to_owned();
    if logged.truncated {
        errln!(
            "kairos: {}: the log ends inside a tick; plotting its {} complete tick(s)",
            input.display(),
            logged.trace.arms.first().map_or(0, |a| a.samples.len())
        );
    }
    write_run_figures(
        &logged.scenario,
        &logged.timing,
        logged.schedule.as_ref(),
        &logged.trace,
        out,
        format.into(),
    )
}

/// `kairos schedule --plot DIR`: the Gantt chart of a schedule, over the smallest clearance
/// its planned postures keep (every control period up to the run's end).
pub fn schedule_chart(
    scenario: &Scenario,
    schedule: &kairos_schedule::Schedule,
    dir: &Path,
    format: Format,
) -> Result<PathBuf, Failure> {
    let chart = kairos_plot::gantt_of_schedule(scenario, schedule).map_err(Failure::input)?;
    kairos_plot::gantt(dir, &chart, format)
        .map_err(|e| Failure::run(format!("{}: cannot write the chart: {e}", dir.display())))
}

/// `kairos foxglove-layout INPUT --out FILE`: the layout for a scenario's logs (a log's own
/// scenario when INPUT is a log).
pub fn layout(input: &Path, out: &Path) -> Result<(), Failure> {
    let target = super::paths::check_file("--out", out)?;
    let scenario = if is_log(input) {
        let log = LogFile::open(input).map_err(Failure::input)?;
        kairos_sim::runlog::load(&log)
            .map_err(Failure::input)?
            .scenario
    } else {
        Scenario::load(input).map_err(Failure::input)?
    };
    let layout = kairos_log::foxglove_layout(&kairos_sim::runlog::layout_spec(&scenario));
    let text =
        serde_json::to_string_pretty(&layout).map_err(|e| Failure::run(format!("layout: {e}")))?;
    write_file("layout", &target, &(text + "\n"))?;
    outln!("layout: {}", out.display());
    Ok(())
}
