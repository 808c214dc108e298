//! `kairos run` and `kairos schedule`: load, resolve the timing, build the outputs, run the
//! pipeline, print, write.

use super::Failure;
use super::args::{MethodArgs, RunArgs};
use super::paths::{check, default_log_path, write_file};
use super::processes;
use kairos_contract::CommandSource;
use kairos_log::{CreateError, LogOptions};
use kairos_scenario::{Coupling, PlantKind, PlantSpec, Scenario, ScheduleMethod};
use kairos_sim::csv::CsvWriter;
use kairos_sim::runlog::{RunInfo, StartError};
use kairos_sim::{Fanout, Local, Parts, Recorder, RunError, RunSpec, Stop, Timing, Verdict};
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
    out!("{}", kairos_sim::text::schedule(&scenario, &schedule));
    let whys = explain
        .then(|| kairos_sim::timing::problem(&scenario))
        .flatten()
        .map(|p| (kairos_schedule::explain::explain(&p, &schedule), p));
    if let Some((whys, p)) = &whys {
        out!("{}", kairos_sim::text::explain(p, whys));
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
    let (scenario, path, stop) = prepare(args)?;
    let path = path.as_path();
    let (multi, wait_reason) = runtime(args, &scenario)?;
    check_log_rates(args)?;
    // Every output checked before anything is scheduled or run; again with the run's
    // length known (the free space the CSV files need).
    let log_path = (!args.no_log).then(|| {
        args.log
            .clone()
            .unwrap_or_else(|| default_log_path(&scenario.name))
    });
    plan_outputs(args, &scenario, log_path.as_deref(), None)?;
    // Scheduled for the coupling it will run with: the scheduler certifies that execution.
    let resolved = if args.as_written {
        kairos_sim::Resolved {
            timing: Timing::as_written(&scenario).map_err(Failure::input)?,
            schedule: None,
        }
    } else {
        let _spinner = super::progress::Spinner::start(scheduling(&scenario));
        kairos_sim::timing::resolve_until(&scenario, stop).map_err(Failure::input)?
    };
    let spec = RunSpec::new(&scenario, &resolved).retime(args.retime == super::args::OnOff::On);
    if let Some(sch) = spec.schedule() {
        out!("{}", kairos_sim::text::schedule(&scenario, sch));
    }
    let ticks = (spec.timing().duration / scenario.dt).ceil() as u64;
    let out = plan_outputs(args, &scenario, log_path.as_deref(), Some(ticks))?;
    let mut plant = spec.plant().map_err(|e| match e {
        RunError::Coupling(_) => Failure::input(format!("{}: {e}", path.display())),
        e => run_failure(path, e),
    })?;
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
    let mut outputs = Recording::open(args, &spec, &out, &info)?;
    let flag = stop_flag()?;
    let ended = match execute(
        &spec,
        &mut *plant,
        &mut outputs,
        multi.as_ref(),
        &info,
        &flag,
        ticks,
    ) {
        // nothing ran: the outputs are dropped unfinished (no file under a final name)
        #[cfg(feature = "zenoh")]
        Err(RunError::Net(e)) => {
            // the endpoint, its port, the certificates: the user's to fix
            return Err(Failure::input(format!("{}: {e}", path.display())));
        }
        Err(start) => return Err(run_failure(path, start)),
        Ok(Err(e)) => return Err(outputs.failed_run(args, run_failure(path, e))),
        Ok(Ok(e)) => e,
    };
    out!("{}", kairos_sim::text::summary(&ended.summary));
    let failed = outputs.write(path, args, &spec, &out, &ended);
    let verdict = verdict(path, &ended.summary, ended.stopped.as_ref());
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

/// The scenario `kairos run` runs (the file's, or the built-in default) with the flags that
/// change it applied, its label, and the optimiser's stop flag.
fn prepare(args: &RunArgs) -> Result<(Scenario, PathBuf, Option<Arc<AtomicBool>>), Failure> {
    let (mut scenario, path) = load(args.scenario.as_deref())?;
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
    Ok((scenario, path, stop))
}

/// The arm processes' options (`None`: in-process) and why their wait strategy was chosen.
fn runtime(
    args: &RunArgs,
    scenario: &Scenario,
) -> Result<(Option<processes::Options>, Option<String>), Failure> {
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
    if in_process {
        return Ok((None, None));
    }
    let (m, why) = processes::options(args, scenario)?;
    Ok((Some(m), why))
}

/// `--log-flush`, `--scene-rate` and `--clearance-rate` within their ranges.
fn check_log_rates(args: &RunArgs) -> Result<(), Failure> {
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
    Ok(())
}

/// Runs the spec on `plant` with the arm processes (`multi`) or in-process, every output
/// and the progress bar watching; the processes are stopped and reaped before it returns.
/// The outer error: the command source could not start (nothing ran, no output is kept);
/// the inner: the run failed after it started (the CSV rows up to there are kept).
fn execute(
    spec: &RunSpec<'_>,
    plant: &mut dyn kairos_contract::Plant,
    outputs: &mut Recording,
    multi: Option<&processes::Options>,
    info: &RunInfo,
    flag: &AtomicUsize,
    ticks: u64,
) -> Result<Result<kairos_sim::Ended, RunError>, RunError> {
    let (scenario, timing) = (spec.scenario(), spec.timing());
    let mut observer = Fanout::default();
    if let Some(c) = outputs.csv.as_mut() {
        observer.0.push(c);
    }
    if let Some(r) = outputs.recorder.as_mut() {
        observer.0.push(r);
    }
    if let Some(l) = outputs.log.as_mut() {
        observer.0.push(l);
    }
    let mut ticks_bar = super::progress::Ticks::new(ticks);
    if let Some(b) = ticks_bar.as_mut() {
        observer.0.push(b);
    }
    let mut arms = match multi {
        None => None,
        Some(opts) => Some(processes::start(
            scenario,
            timing,
            opts,
            info.wait_reason.as_deref(),
        )?),
    };
    let mut local;
    let source: &mut dyn CommandSource = match arms.as_mut() {
        Some(arms) => arms.source(),
        None => {
            local = Local::new(scenario, timing)?;
            &mut local
        }
    };
    let ended = spec.execute(Parts {
        plant: Some(plant),
        source: Some(source),
        observer: Some(&mut observer),
        stop: Some(flag),
    });
    // The arm processes stop and are reaped here (nothing to stop without the runtime).
    #[allow(clippy::drop_non_drop)]
    drop(arms);
    Ok(ended)
}

/// What watches a run for its outputs: the CSV files, the trace the figures are drawn
/// from, the log.
struct Recording {
    csv: Option<CsvWriter>,
    recorder: Option<Recorder>,
    log: Option<kairos_sim::runlog::LogObserver>,
}

impl Recording {
    /// Opens the outputs the checked paths `out` name.
    fn open(
        args: &RunArgs,
        spec: &RunSpec<'_>,
        out: &Outputs,
        info: &RunInfo,
    ) -> Result<Self, Failure> {
        let scenario = spec.scenario();
        let csv = match out.csv.as_deref() {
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
        let recorder = args
            .plot
            .as_deref()
            .map(|_| Recorder::new(scenario, spec.timing()));
        let log = match out.log.as_deref() {
            Some(log_path) => {
                let options = LogOptions {
                    flush_interval: args.log_flush,
                    scene_rate: args.scene_rate,
                    clearance_rate: args.clearance_rate,
                    compression: args.log_compression.into(),
                    ..LogOptions::default()
                };
                Some(spec.log(log_path, &options, info).map_err(|e| match e {
                    StartError::Create(CreateError::InvalidOption { .. }) => Failure::input(e),
                    e => Failure::run(e),
                })?)
            }
            None => None,
        };
        Ok(Self { csv, recorder, log })
    }

    /// A failed run's failure, naming the CSV files kept: the rows up to the failure are
    /// what shows it (complete up to there); the log is closed as aborted when dropped.
    fn failed_run(self, args: &RunArgs, failure: Failure) -> Failure {
        let mut message = failure.message;
        if let (Some(c), Some(dir)) = (self.csv, args.csv.as_deref()) {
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
        Failure::run(message)
    }

    /// Writes every output of a finished run, whatever failed before it, the log last;
    /// each failure named.
    fn write(
        self,
        path: &Path,
        args: &RunArgs,
        spec: &RunSpec<'_>,
        out: &Outputs,
        ended: &kairos_sim::Ended,
    ) -> Vec<String> {
        let summary = &ended.summary;
        let mut failed: Vec<String> = Vec::new();
        if let (Some(given), Some(p)) = (args.summary.as_deref(), out.summary.as_deref()) {
            let written = serde_json::to_string_pretty(summary)
                .map_err(|e| format!("summary: {e}"))
                .and_then(|json| write_file("summary", p, &(json + "\n")).map_err(|f| f.message));
            match written {
                Ok(()) => outln!("summary: {}", given.display()),
                Err(f) => failed.push(f),
            }
        }
        if let (Some(c), Some(dir)) = (self.csv, args.csv.as_deref()) {
            let (files, errors) = c.finish();
            if errors.is_empty() {
                outln!("csv: {} file(s) in {}", files.len(), dir.display());
            }
            failed.extend(errors.iter().map(|e| format!("csv: {e}")));
        }
        if let (Some(rec), Some(dir)) = (self.recorder, out.plot.as_deref())
            && let Err(f) = run_figures(path, args, spec, summary, &rec, dir)
        {
            failed.push(f.message);
        }
        // The log last: the other outputs are written whatever becomes of it.
        if let Some(l) = self.log {
            match l.finish(summary, ended.stopped.as_ref()) {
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
        failed
    }
}

/// The run's own exit: 0, or its failure ([`Verdict`]: 5 a limit broken, 4 an arrival
/// missed, 3 a fault, 1 real time behind, 128 + a signal).
fn verdict(
    path: &Path,
    summary: &kairos_sim::Summary,
    stopped: Option<&Stop>,
) -> Result<(), Failure> {
    match Verdict::of(summary, stopped) {
        Verdict::Done => Ok(()),
        v => Err(Failure {
            code: v.code(),
            message: format!("{}: {v}", path.display()),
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
    spec: &RunSpec<'_>,
    summary: &kairos_sim::Summary,
    rec: &Recorder,
    dir: &Path,
) -> Result<(), Failure> {
    let (scenario, timing) = (spec.scenario(), spec.timing());
    // The schedule as the log records it, so `kairos plot LOG` draws the same chart.
    let record = spec
        .schedule()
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
        let other = retime_counterpart(spec.retime(!on)).map_err(|e| run_failure(path, e))?;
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

/// The same disturbed run in-process with its re-timing the other way (the other half of
/// the re-timing figure).
fn retime_counterpart(
    spec: RunSpec<'_>,
) -> Result<(kairos_sim::Summary, kairos_sim::trace::Trace), kairos_sim::RunError> {
    let mut rec = Recorder::new(spec.scenario(), spec.timing());
    let ended = spec.execute(Parts {
        observer: Some(&mut rec),
        ..Parts::default()
    })?;
    Ok((ended.summary, rec.0))
}

/// Per arm, the arrival each task ran to.
fn arrivals(summary: &kairos_sim::Summary) -> Vec<Vec<f64>> {
    summary
        .arms
        .iter()
        .map(|a| a.tasks.iter().map(|t| t.timing.arrival).collect())
        .collect()
}
