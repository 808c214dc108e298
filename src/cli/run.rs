//! `kairos run` and `kairos schedule`: load, resolve the timing, build the outputs, run the
//! pipeline, print, write.

use super::args::{MethodArgs, RunArgs};
use super::paths::{default_log_path, write_file};
use super::{Failure, kairos_exe, print};
use kairos_log::{CreateError, LogOptions};
use kairos_runtime::CommandSource;
use kairos_runtime::arm::Injected;
use kairos_runtime::{Mode, WorldOptions};
use kairos_scenario::{Coupling, PlantKind, PlantSpec, Scenario, ScheduleMethod};
use kairos_sim::csv::CsvWriter;
use kairos_sim::multi::{ArmProcesses, MultiOptions};
use kairos_sim::runlog::{LogObserver, RunInfo, StartError};
use kairos_sim::{Fanout, Local, Recorder, Run, RunError, Stop, Timing};
use signal_hook::consts::{SIGINT, SIGTERM};
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::time::Duration;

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
    let stop = apply_method(&mut scenario, method)?;
    let Some(schedule) =
        kairos_sim::timing::schedule_until(&scenario, stop).map_err(Failure::input)?
    else {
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
        write_file(out, &(text + "\n"))
            .map_err(|e| Failure::run(format!("{}: cannot write schedule: {e}", out.display())))?;
        outln!("schedule: {}", out.display());
    }
    if let Some(dir) = plot {
        let file = super::plot::schedule_chart(&scenario, &schedule, dir, format)?;
        outln!("figure: {}", file.display());
    }
    Ok(())
}

/// The multi-process options of `kairos run`, checked, and why the wait strategy was
/// chosen when `--wait` was not given.
fn multi_options(
    args: &RunArgs,
    scenario: &Scenario,
) -> Result<(MultiOptions, Option<String>), Failure> {
    let (wait, wait_reason) = args
        .wait
        .strategy(args.realtime.is_some(), scenario.arms.len());
    let (processes, cores) = (scenario.arms.len() + 1, kairos_runtime::cores());
    if args.realtime.is_some() && wait == kairos_runtime::WaitStrategy::Poll && processes > cores {
        return Err(Failure::input(format!(
            "--wait poll in real time: {} arm process(es) + the world = {processes} spinning processes on {cores} core(s); a spinner keeps its core until the kernel preempts it, so the others miss their deadlines (4 arms on 2 cores missed 167 227 of 240 000 in 60 s). Use --wait block (the default here) or run at most {} arm(s) per host",
            scenario.arms.len(),
            cores.saturating_sub(1)
        )));
    }
    if args.timeout_ms == 0 || args.hang_timeout_ms == 0 {
        return Err(Failure::input(
            "--timeout-ms and --hang-timeout-ms must be positive",
        ));
    }
    let mode = match args.realtime {
        None => Mode::LockStep {
            timeout: Duration::from_millis(args.timeout_ms),
        },
        Some(rate) => {
            let rate_hz = rate.unwrap_or(1.0 / scenario.dt);
            if !(rate_hz > 0.0 && rate_hz.is_finite() && rate_hz <= 100_000.0) {
                return Err(Failure::input(format!(
                    "--realtime {rate_hz}: the rate must be a positive number of ticks per second, at most 100000"
                )));
            }
            if scenario.coupling == Coupling::Continuous {
                return Err(Failure::input(
                    "--realtime: continuous coupling asks the arms four times per tick, which a paced run cannot; use --coupling sampled",
                ));
            }
            Mode::RealTime {
                rate_hz,
                hold_last: args.hold_last,
                hang_timeout: Duration::from_millis(args.hang_timeout_ms),
            }
        }
    };
    let on_fault = args.on_fault.into();
    let mut inject = Vec::new();
    for spec in &args.inject_hang {
        let (name, tick) = spec
            .split_once('@')
            .ok_or_else(|| Failure::input(format!("--inject-hang {spec}: expected NAME@TICK")))?;
        let i = scenario
            .arms
            .iter()
            .position(|a| a.name == name)
            .ok_or_else(|| Failure::input(format!("--inject-hang {spec}: no arm {name}")))?;
        let tick = tick
            .parse()
            .map_err(|_| Failure::input(format!("--inject-hang {spec}: bad tick")))?;
        inject.push((i, Injected::HangAt(tick)));
    }
    for spec in &args.inject_stall {
        let bad = || Failure::input(format!("--inject-stall {spec}: expected NAME@TICK+MS"));
        let (name, rest) = spec.split_once('@').ok_or_else(bad)?;
        let (tick, ms) = rest.split_once('+').ok_or_else(bad)?;
        let i = scenario
            .arms
            .iter()
            .position(|a| a.name == name)
            .ok_or_else(|| Failure::input(format!("--inject-stall {spec}: no arm {name}")))?;
        let (Ok(tick), Ok(ms)) = (tick.parse(), ms.parse()) else {
            return Err(bad());
        };
        inject.push((i, Injected::StallAt { tick, ms }));
    }
    let exe = kairos_exe()?;
    let opts = MultiOptions {
        world: WorldOptions {
            wait,
            mode,
            on_fault,
            startup_timeout: Duration::from_secs(30),
            dt: scenario.dt,
            readmit: kairos_sim::timing::problem(scenario).is_some(),
        },
        exe,
        inject,
    };
    Ok((opts, wait_reason))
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
    if args.in_process
        && (args.realtime.is_some()
            || !args.inject_hang.is_empty()
            || !args.inject_stall.is_empty())
    {
        return Err(Failure::input(
            "--realtime and fault injection need the multi-process runtime (drop --in-process)",
        ));
    }
    let (multi, wait_reason) = if args.in_process {
        (None, None)
    } else {
        let (m, why) = multi_options(args, &scenario)?;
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
    if let Some(p) = args.log.as_deref().filter(|p| p.is_dir()) {
        return Err(Failure::input(format!(
            "--log {}: is a directory",
            p.display()
        )));
    }
    // Scheduled for the coupling it will run with: the scheduler certifies that execution.
    let kairos_sim::Resolved { timing, schedule } = if args.as_written {
        kairos_sim::Resolved {
            timing: Timing::as_written(&scenario).map_err(Failure::input)?,
            schedule: None,
        }
    } else {
        kairos_sim::timing::resolve_until(&scenario, stop).map_err(Failure::input)?
    };
    if let Some(sch) = &schedule {
        print::schedule(&scenario, sch);
    }
    let mut plant =
        kairos_sim::plant(&scenario, scenario.plant).map_err(|e| run_failure(path, e))?;
    scenario
        .coupling
        .check(&*plant)
        .map_err(|e| Failure::input(format!("{}: {e}", path.display())))?;
    let mut csv = match args.csv.as_deref() {
        Some(dir) => {
            let arms: Vec<_> = scenario
                .arms
                .iter()
                .map(|a| (a.name.clone(), a.arm.dof()))
                .collect();
            Some(CsvWriter::create(dir, &arms).map_err(|e| {
                Failure::run(format!("{}: cannot write CSV files: {e}", dir.display()))
            })?)
        }
        None => None,
    };
    let mut recorder = args
        .plot
        .as_deref()
        .map(|_| Recorder::new(&scenario, &timing));
    let mut log = if args.no_log {
        None
    } else {
        let options = LogOptions {
            flush_interval: args.log_flush,
            scene_rate: args.scene_rate,
            clearance_rate: args.clearance_rate,
            compression: args.log_compression.into(),
            ..LogOptions::default()
        };
        let log_path = args
            .log
            .clone()
            .unwrap_or_else(|| default_log_path(&scenario.name));
        let info = RunInfo {
            mode: match &multi {
                None => "in-process".into(),
                Some(m) => m.world.mode.name().into(),
            },
            plant: scenario.plant,
            wait: multi
                .as_ref()
                .map_or_else(|| "none".into(), |m| m.world.wait.name().into()),
            wait_reason: wait_reason.clone(),
        };
        let obs = LogObserver::create(
            &log_path,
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
    let mut arms = match &multi {
        None => None,
        Some(opts) => {
            let arms =
                ArmProcesses::start(&scenario, &timing, opts).map_err(|e| run_failure(path, e))?;
            let list: Vec<String> = arms
                .pids()
                .iter()
                .map(|(n, p)| format!("{n} pid {p}"))
                .collect();
            errln!(
                "kairos: run {}, world pid {}, {} arm process(es): {}",
                arms.prefix(),
                std::process::id(),
                list.len(),
                list.join(", ")
            );
            let why = wait_reason.as_deref().unwrap_or("given by --wait");
            errln!("kairos: wait {}: {why}", opts.world.wait.name());
            Some(arms)
        }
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
    drop(arms);
    let ended = ended.map_err(|e| run_failure(path, e))?;
    let mut summary = ended.summary;
    summary.schedule = schedule.as_ref().map(Into::into);
    summary.shortfalls = kairos_sim::certificate::shortfalls(&scenario, &summary);
    print::summary(&summary);
    if let Some(p) = args.summary.as_deref() {
        let json = serde_json::to_string_pretty(&summary)
            .map_err(|e| Failure::run(format!("summary: {e}")))?;
        write_file(p, &(json + "\n"))
            .map_err(|e| Failure::run(format!("{}: cannot write summary: {e}", p.display())))?;
        outln!("summary: {}", p.display());
    }
    if let (Some(c), Some(dir)) = (csv, args.csv.as_deref()) {
        let files = c
            .finish()
            .map_err(|e| Failure::run(format!("{}: cannot write CSV files: {e}", dir.display())))?;
        outln!("csv: {} file(s) in {}", files.len(), dir.display());
    }
    if let (Some(rec), Some(dir)) = (recorder, args.plot.as_deref()) {
        // The schedule as the log records it, so `kairos plot LOG` draws the same chart.
        let record = schedule.as_ref().map(|sch| {
            kairos_sim::report::finite(kairos_sim::report::schedule_record(&scenario, sch))
        });
        super::plot::write_run_figures(
            &scenario,
            &timing,
            record.as_ref(),
            &rec.0,
            dir,
            args.plot_format.into(),
        )?;
        if !scenario.disturbances.is_empty() {
            let on = args.retime == super::args::OnOff::On;
            let other = retime_counterpart(&scenario, &timing, schedule.as_ref(), !on)
                .map_err(|e| run_failure(path, e))?;
            let mine: Vec<Vec<f64>> = arrivals(&summary);
            let theirs: Vec<Vec<f64>> = arrivals(&other.0);
            let (with, without) = if on {
                ((&rec.0, &mine[..]), (&other.1, &theirs[..]))
            } else {
                ((&other.1, &theirs[..]), (&rec.0, &mine[..]))
            };
            let f =
                kairos_plot::retime_figure(&scenario, with, without, dir, args.plot_format.into())
                    .map_err(|e| {
                        Failure::run(format!("{}: cannot write figures: {e}", dir.display()))
                    })?;
            outln!("figure: {}", f.display());
        }
    }
    // The log last: a log that cannot be written must not cost the other outputs.
    if let Some(l) = log {
        let written = l
            .finish(&summary, ended.stopped.as_ref())
            .map_err(|e| Failure::run(format!("log: {e}")))?;
        outln!("log: {}", written.display());
    }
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
    match ended.stopped {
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
