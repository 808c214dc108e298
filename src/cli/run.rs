//! `kairos run` and `kairos schedule`: load, resolve the timing, build the outputs, run the
//! pipeline, print, write.

use super::args::{MethodArgs, RunArgs};
use super::paths::{check, default_log_path, write_file};
use super::processes;
use super::{Failure, print};
use kairos_contract::CommandSource;
use kairos_log::{CreateError, LogOptions};
use kairos_scenario::{Coupling, PlantKind, PlantSpec, Scenario, ScheduleMethod};
use kairos_sim::csv::CsvWriter;
use kairos_sim::runlog::{LogObserver, RunInfo, StartError};
use kairos_sim::{Fanout, Local, Recorder, Run, RunError, Stop, Timing};
use signal_hook::consts::{SIGINT, SIGTERM};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize};

/// The built-in default cell: a synchronised handover between two arms.
const DEFAULT_CELL: &str = include_str!("../../scenarios/cell/handover.toml");
const DEFAULT_LABEL: &str = "<built-in default cell: scenarios/cell/handover.toml>";

fn load(path: Option<&Path>) -> Result<(Scenario, PathBuf), Failure> {
    match path {
        Some(p) => Ok((Scenario::load(p).map_err(Failure::input)?, p.to_owned())),
        None => {
            let label = PathBuf::from(DEFAULT_LABEL);
            let s = Scenario::parse(&label, DEFAULT_CELL.to_owned()).map_err(Failure::input)?;
            Ok((s, label))
        }
    }
}

/// `kairos schedule`: prints (and writes as JSON, and draws) the schedule of a cell.
pub fn schedule_only(
    path: &Path,
    method: &MethodArgs,
    explain: bool,
    json: Option<&Path>,
    plot: Option<&Path>,
    format: kairos_plot::Format,
) -> Result<(), Failure> {
    let (mut scenario, _) = load(Some(path))?;
    let mut plan = kairos_files::Plan::new();
    if let Some(p) = json {
        plan.file("--json", p);
    }
    if let Some(d) = plot {
        plan.dir("--plot", d, vec![format!("gantt.{}", format.extension())]);
    }
    let targets = check(&plan)?;
    let stop = apply_method(&mut scenario, method)?;
    let spinner = super::progress::Spinner::start(scheduling(&scenario));
    let scheduled = kairos_sim::timing::schedule_until(&scenario, stop).map_err(Failure::input);
    drop(spinner);
    let Some(schedule) = scheduled? else {
        return Err(Failure::input(format!(
            "{}: an arm uses the apf controller, which cannot be retimed: nothing to schedule",
            path.display()
        )));
    };
    print::schedule(&scenario, &schedule);
    let whys = explain
        .then(|| kairos_sim::timing::problem(&scenario))
        .flatten()
        .map(|p| (kairos_schedule::explain::explain(&p, &schedule), p));
    if let Some((whys, p)) = &whys {
        print::explain(p, whys);
    }
    if let Some(out) = json {
        let report = kairos_sim::report::schedule_record(&scenario, &schedule);
        /// The record, its own keys in their order, then `explain`.
        #[derive(serde::Serialize)]
        struct Explained<'a> {
            #[serde(flatten)]
            record: &'a kairos_log::ScheduleRecord,
            #[serde(skip_serializing_if = "Option::is_none")]
            explain: Option<serde_json::Value>,
        }
        let explained = Explained {
            record: &report,
            explain: whys
                .as_ref()
                .map(|(whys, p)| kairos_sim::report::explain_json(p, whys)),
        };
        let text = serde_json::to_string_pretty(&explained)
            .map_err(|e| Failure::run(format!("schedule: {e}")))?;
        write_file(
            "schedule",
            targets.target("--json").unwrap_or(out),
            &(text + "\n"),
        )?;
        outln!("schedule: {}", out.display());
    }
    if let Some(dir) = plot {
        let file = super::plot::schedule_chart(&scenario, &schedule, dir, format)?;
        outln!("figure: {}", file.display());
    }
    Ok(())
}

/// Applies `--optimize` and `--time-limit` to the scenario's `[schedule]`; with the
/// optimiser, the flag SIGINT and SIGTERM set to stop it with the best schedule so far.
fn apply_method(
    scenario: &mut Scenario,
    method: &MethodArgs,
) -> Result<Option<Arc<AtomicBool>>, Failure> {
    if method.optimize {
        scenario.schedule.method = ScheduleMethod::Optimal;
    }
    if let Some(t) = method.time_limit {
        scenario.schedule.time_limit = kairos_scenario::check_time_limit(t)
            .map_err(|why| Failure::input(format!("--time-limit {t}: {why}")))?;
    }
    if scenario.schedule.method != ScheduleMethod::Optimal {
        return Ok(None);
    }
    let flag = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&flag))
            .map_err(|e| Failure::run(format!("cannot install the signal handler: {e}")))?;
    }
    Ok(Some(flag))
}

/// SIGINT and SIGTERM set this to their number: the run stops cleanly at the next tick.
pub(super) fn stop_flag() -> Result<Arc<AtomicUsize>, Failure> {
    let flag = Arc::new(AtomicUsize::new(0));
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register_usize(sig, Arc::clone(&flag), sig as usize)
            .map_err(|e| Failure::run(format!("cannot install the signal handler: {e}")))?;
    }
    Ok(flag)
}

/// `kairos run`: schedules the cell, runs it (multi-process unless `--in-process`), prints
/// and writes its outputs; the log last, so a log that cannot be written costs nothing else.
pub fn run(args: &RunArgs) -> Result<(), Failure> {
    let (mut scenario, path) = load(args.scenario.as_deref())?;
    let path = path.as_path();
    let stop = apply_method(&mut scenario, &args.method)?;
    if let Some(c) = args.coupling {
        scenario.coupling = Coupling::from(c);
    }
    if let Some(kind) = args.plant.map(PlantKind::from)
        && kind != scenario.plant.kind
    {
        scenario.plant = PlantSpec::of(kind);
    }
    if !scenario.plant.kind.supports(scenario.coupling) {
        return Err(Failure::input(format!(
            "{}: continuous coupling re-evaluates the controller within a step, which the {} plant cannot: use --coupling sampled",
            path.display(),
            scenario.plant.kind.name()
        )));
    }
    // Without the multi-process runtime in this build, every run is in-process.
    let in_process = args.in_process || !processes::BUILT;
    if in_process
        && (args.realtime.is_some()
            || !args.inject_hang.is_empty()
            || !args.inject_stall.is_empty())
    {
        return Err(Failure::input(if args.in_process {
            "--realtime and fault injection need the multi-process runtime (drop --in-process)"
        } else {
            "--realtime and fault injection need the multi-process runtime, which this build of kairos leaves out (built without the cargo feature `multi-process`)"
        }));
    }
    let (multi, wait_reason) = if in_process {
        (None, None)
    } else {
        let (m, why) = processes::options(args, &scenario)?;
        (Some(m), why)
    };
    for (flag, v, max) in [
        ("--log-flush", args.log_flush, 3600.0),
        ("--scene-rate", args.scene_rate, 1e6),
        ("--clearance-rate", args.clearance_rate, 1e6),
    ] {
        if !(v > 0.0 && v <= max) {
            return Err(Failure::input(format!(
                "{flag} {v}: must be positive and at most {max}"
            )));
        }
    }
    // Every output checked before anything is scheduled or run; again with the run's
    // length known (the free space the CSV files need).
    let log_path = (!args.no_log).then(|| {
        args.log
            .clone()
            .unwrap_or_else(|| default_log_path(&scenario.name))
    });
    plan_outputs(args, &scenario, log_path.as_deref(), None)?;
    // Scheduled for the coupling it will run with: the scheduler certifies that execution.
    let kairos_sim::Resolved { timing, schedule } = if args.as_written {
        kairos_sim::Resolved {
            timing: Timing::as_written(&scenario).map_err(Failure::input)?,
            schedule: None,
        }
    } else {
        let _spinner = super::progress::Spinner::start(scheduling(&scenario));
        kairos_sim::timing::resolve_until(&scenario, stop).map_err(Failure::input)?
    };
    if let Some(sch) = &schedule {
        print::schedule(&scenario, sch);
    }
    let ticks = (timing.duration / scenario.dt).ceil() as u64;
    let out = plan_outputs(args, &scenario, log_path.as_deref(), Some(ticks))?;
    let mut plant =
        kairos_sim::plant(&scenario, scenario.plant).map_err(|e| run_failure(path, e))?;
    scenario
        .coupling
        .check(&*plant)
        .map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
    let mut csv = match out.csv.as_deref() {
        Some(dir) => {
            let arms: Vec<_> = scenario
                .arms
                .iter()
                .map(|a| (a.name.clone(), a.arm.dof()))
                .collect();
            Some(CsvWriter::create(dir, &arms).map_err(|e| Failure::run(format!("csv: {e}")))?)
        }
        None => None,
    };
    let mut recorder = args
        .plot
        .as_deref()
        .map(|_| Recorder::new(&scenario, &timing));
    let mut log = if let Some(log_path) = out.log.as_deref() {
        let options = LogOptions {
            flush_interval: args.log_flush,
            scene_rate: args.scene_rate,
            clearance_rate: args.clearance_rate,
            compression: args.log_compression.into(),
            ..LogOptions::default()
        };
        let info = RunInfo {
            mode: multi
                .as_ref()
                .map_or(kairos_contract::RunMode::InProcess, processes::run_mode),
            plant: scenario.plant,
            wait: multi
                .as_ref()
                .map_or_else(|| "none".into(), |m| processes::wait_name(m).into()),
            wait_reason: wait_reason.clone(),
        };
        let obs = LogObserver::create(
            log_path,
            &options,
            &scenario,
            &timing,
            schedule.as_ref(),
            &info,
        )
        .map_err(|e| match e {
            StartError::Create(CreateError::InvalidOption { .. }) => Failure::input(e),
            e => Failure::run(e),
        })?;
        Some(obs)
    } else {
        None
    };
    let flag = stop_flag()?;
    let mut observer = Fanout::default();
    if let Some(c) = csv.as_mut() {
        observer.0.push(c);
    }
    if let Some(r) = recorder.as_mut() {
        observer.0.push(r);
    }
    if let Some(l) = log.as_mut() {
        observer.0.push(l);
    }
    let mut ticks_bar = super::progress::Ticks::new(ticks);
    if let Some(b) = ticks_bar.as_mut() {
        observer.0.push(b);
    }
    let mut arms = match &multi {
        None => None,
        Some(opts) => Some(
            processes::start(&scenario, &timing, opts, wait_reason.as_deref())
                .map_err(|e| run_failure(path, e))?,
        ),
    };
    let mut local;
    let source: &mut dyn CommandSource = match arms.as_mut() {
        Some(arms) => arms.source(),
        None => {
            local = Local::new(&scenario, &timing).map_err(|e| run_failure(path, e))?;
            &mut local
        }
    };
    let ended = Run::new(&scenario, &timing)
        .schedule(schedule.as_ref())
        .retime(args.retime == super::args::OnOff::On)
        .coupling(scenario.coupling)
        .plant(&mut *plant)
        .source(source)
        .observer(&mut observer)
        .stop_on(&flag)
        .execute();
    // The arm processes stop and are reaped here (nothing to stop without the runtime).
    #[allow(clippy::drop_non_drop)]
    drop(arms);
    drop(ticks_bar);
    let ended = match ended {
        Ok(e) => e,
        Err(e) => {
            // the rows up to the failure are what shows it: the CSV files are kept
            // (complete up to there); the log is closed as aborted when dropped
            let mut message = run_failure(path, e).message;
            if let (Some(c), Some(dir)) = (csv, args.csv.as_deref()) {
                let (files, errors) = c.finish();
                if !files.is_empty() {
                    message.push_str(&format!(
                        "; csv: {} file(s) in {} up to the failure",
                        files.len(),
                        dir.display()
                    ));
                }
                for e in errors {
                    message.push_str(&format!("; csv: {e}"));
                }
            }
            return Err(Failure::run(message));
        }
    };
    let mut summary = ended.summary;
    summary.schedule = schedule.as_ref().map(Into::into);
    summary.shortfalls = kairos_sim::certificate::shortfalls(&scenario, &summary);
    print::summary(&summary);
    // Every output is attempted, whatever failed before it; each failure is named.
    let mut failed: Vec<String> = Vec::new();
    if let (Some(given), Some(p)) = (args.summary.as_deref(), out.summary.as_deref()) {
        let json = serde_json::to_string_pretty(&summary)
            .map_err(|e| Failure::run(format!("summary: {e}")))?;
        match write_file("summary", p, &(json + "\n")) {
            Ok(()) => outln!("summary: {}", given.display()),
            Err(f) => failed.push(f.message),
        }
    }
    if let (Some(c), Some(dir)) = (csv, args.csv.as_deref()) {
        let (files, errors) = c.finish();
        if errors.is_empty() {
            outln!("csv: {} file(s) in {}", files.len(), dir.display());
        }
        failed.extend(errors.iter().map(|e| format!("csv: {e}")));
    }
    if let (Some(rec), Some(dir)) = (recorder, out.plot.as_deref())
        && let Err(f) = run_figures(
            path,
            args,
            (&scenario, &timing, schedule.as_ref()),
            &summary,
            &rec,
            dir,
        )
    {
        failed.push(f.message);
    }
    // The log last: the other outputs are written whatever becomes of it.
    if let Some(l) = log {
        match l.finish(&summary, ended.stopped.as_ref()) {
            Ok(written) => outln!("log: {}", written.display()),
            Err(e) => {
                let partial = out.log.as_deref().map(kairos_files::partial_path);
                let kept = match partial.filter(|p| p.exists()) {
                    Some(p) => format!(
                        " (what was written is kept in {}: `kairos log recover` makes a log of it)",
                        p.display()
                    ),
                    None => String::new(),
                };
                failed.push(format!("log: {e}{kept}"));
            }
        }
    }
    let verdict = verdict(path, &summary, ended.stopped.as_ref());
    if failed.is_empty() {
        return verdict;
    }
    let run = match verdict {
        Ok(()) => "the run itself succeeded".to_owned(),
        Err(f) => format!("the run itself: exit {}, {}", f.code, f.message),
    };
    Err(Failure::run(format!(
        "{}: {} output(s) could not be written (nothing incomplete is left under a final name): {}; {run}",
        path.display(),
        failed.len(),
        failed.join("; ")
    )))
}

/// The run's own exit: 0, or its failure (5 a limit broken, 4 an arrival missed, 3 a
/// fault, 1 real time behind, 128 + a signal).
fn verdict(
    path: &Path,
    summary: &kairos_sim::Summary,
    stopped: Option<&Stop>,
) -> Result<(), Failure> {
    let misses = summary.misses();
    let failure = |code: u8, what: &str, items: &[String]| Failure {
        code,
        message: format!(
            "{}: {} {what}: {}",
            path.display(),
            items.len(),
            items.join("; ")
        ),
    };
    fn listed<T: ToString>(items: &[T]) -> Vec<String> {
        items.iter().map(ToString::to_string).collect()
    }
    match stopped {
        None if summary.faults.is_empty() && misses.is_empty() && summary.violations.is_empty() => {
            Ok(())
        }
        // the physics broken outranks an arrival missed: a run over its limits also misses
        None if summary.faults.is_empty() && !summary.violations.is_empty() => Err(failure(
            5,
            "limit violation(s) during the run",
            &listed(&summary.violations),
        )),
        None if summary.faults.is_empty() => Err(failure(
            4,
            "task(s) missed the arrival tolerance",
            &listed(&misses),
        )),
        None => Err(failure(
            3,
            "arm fault(s), held to the end",
            &listed(&summary.faults),
        )),
        Some(Stop::Fault(f)) => Err(Failure {
            code: 3,
            message: format!("{}: run stopped: {f}", path.display()),
        }),
        Some(Stop::Behind(m)) => Err(Failure {
            code: 1,
            message: format!(
                "{}: real time cannot keep up: {m}; stopped at tick {}, summary and outputs written",
                path.display(),
                summary.ticks
            ),
        }),
        Some(Stop::Signal(sig)) => Err(Failure {
            code: (128 + sig).clamp(1, 255) as u8,
            message: format!(
                "{}: interrupted by signal {sig} at tick {}; summary and outputs written",
                path.display(),
                summary.ticks
            ),
        }),
    }
}

/// What the progress spinner says while a cell is scheduled.
fn scheduling(scenario: &Scenario) -> String {
    let tasks: usize = scenario.arms.iter().map(|a| a.tasks.len()).sum();
    format!("scheduling {} arm(s), {tasks} task(s)", scenario.arms.len())
}

/// Where `kairos run` writes: each output as the check resolved it.
struct Outputs {
    summary: Option<PathBuf>,
    csv: Option<PathBuf>,
    plot: Option<PathBuf>,
    log: Option<PathBuf>,
}

/// Plans and checks the outputs of `kairos run` (all of them together: no two overlap,
/// each writable, a finished log not replaced without `--force`); with `ticks`, also that
/// the free space holds the CSV files' smallest possible size.
fn plan_outputs(
    args: &RunArgs,
    scenario: &Scenario,
    log: Option<&Path>,
    ticks: Option<u64>,
) -> Result<Outputs, Failure> {
    let mut plan = kairos_files::Plan::new();
    if let Some(p) = &args.summary {
        plan.file("--summary", p);
    }
    if let Some(d) = &args.csv {
        let names = scenario
            .arms
            .iter()
            .map(|a| kairos_sim::csv::file_name(&a.name))
            .collect();
        plan.dir("--csv", d, names);
        if let Some(t) = ticks {
            let per_tick: u64 = scenario
                .arms
                .iter()
                .map(|a| kairos_sim::csv::min_row_bytes(a.arm.dof()))
                .sum();
            plan.need("--csv", per_tick.saturating_mul(t));
        }
    }
    if let Some(d) = &args.plot {
        let retime = !scenario.disturbances.is_empty();
        let names = kairos_plot::run_figure_files(scenario, args.plot_format.into(), retime);
        plan.dir("--plot", d, names);
    }
    if let Some(p) = log {
        plan.record("--log", p, args.force);
    }
    let checked = if ticks.is_some() {
        plan.check().map_err(Failure::input)?
    } else {
        check(&plan)?
    };
    let target = |flag| checked.target(flag).map(Path::to_path_buf);
    Ok(Outputs {
        summary: target("--summary"),
        csv: target("--csv"),
        plot: target("--plot"),
        log: target("--log"),
    })
}

/// `kairos run --plot DIR`: the run's figures, and with disturbances the re-timing figure
/// (against the same run re-timed the other way, in this process).
fn run_figures(
    path: &Path,
    args: &RunArgs,
    (scenario, timing, schedule): (&Scenario, &Timing, Option<&kairos_schedule::Schedule>),
    summary: &kairos_sim::Summary,
    rec: &Recorder,
    dir: &Path,
) -> Result<(), Failure> {
    // The schedule as the log records it, so `kairos plot LOG` draws the same chart.
    let record = schedule
        .map(|sch| kairos_sim::report::finite(kairos_sim::report::schedule_record(scenario, sch)));
    super::plot::write_run_figures(
        scenario,
        timing,
        record.as_ref(),
        &rec.0,
        dir,
        args.plot_format.into(),
    )?;
    if !scenario.disturbances.is_empty() {
        let on = args.retime == super::args::OnOff::On;
        let other = retime_counterpart(scenario, timing, schedule, !on)
            .map_err(|e| run_failure(path, e))?;
        let mine: Vec<Vec<f64>> = arrivals(summary);
        let theirs: Vec<Vec<f64>> = arrivals(&other.0);
        let (with, without) = if on {
            ((&rec.0, &mine[..]), (&other.1, &theirs[..]))
        } else {
            ((&other.1, &theirs[..]), (&rec.0, &mine[..]))
        };
        let f = kairos_plot::retime_figure(scenario, with, without, dir, args.plot_format.into())
            .map_err(|e| {
            Failure::run(format!("{}: cannot write figures: {e}", dir.display()))
        })?;
        outln!("figure: {}", f.display());
    }
    Ok(())
}

fn run_failure(path: &Path, e: RunError) -> Failure {
    Failure::run(format!("{}: run failed: {e}", path.display()))
}

/// The same disturbed run in-process with re-timing `on` (the other half of the re-timing
/// figure).
fn retime_counterpart(
    scenario: &Scenario,
    timing: &kairos_sim::Timing,
    schedule: Option<&kairos_schedule::Schedule>,
    on: bool,
) -> Result<(kairos_sim::Summary, kairos_sim::trace::Trace), kairos_sim::RunError> {
    let mut rec = Recorder::new(scenario, timing);
    let ended = Run::new(scenario, timing)
        .schedule(schedule)
        .retime(on)
        .observer(&mut rec)
        .execute()?;
    Ok((ended.summary, rec.0))
}

/// Per arm, the arrival each task ran to.
fn arrivals(summary: &kairos_sim::Summary) -> Vec<Vec<f64>> {
    summary
        .arms
        .iter()
        .map(|a| a.tasks.iter().map(|t| t.arrival).collect())
        .collect()
}
