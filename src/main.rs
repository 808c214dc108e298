//! The `kairos` command.

use clap::{Parser, Subcommand};
use kairos::csv::CsvWriter;
use kairos::metrics::Summary;
use kairos::multi::MultiOptions;
use kairos::runlog::{LogObserver, RunInfo, StartError};
use kairos::sim::{self, Local, Observer, Recorder, RunError, Stop, TickView};
use kairos::trace::Sample;
use kairos_log::{CreateError, LogOptions};
use kairos_runtime::arm::Injected;
use kairos_runtime::{Mode, OnFault, WaitStrategy, WorldOptions};
use kairos_scenario::{Coupling, Scenario};
use signal_hook::consts::{SIGINT, SIGTERM};
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicUsize};
use std::time::Duration;

#[derive(Parser)]
#[command(
    name = "kairos",
    version,
    about = "Schedule and synchronise redundant robot arms that share a workspace"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Schedule a scenario, run it — the world in this process, one `kairos arm` process
    /// per arm over iceoryx2 shared memory — and print a summary. Without a file, runs the
    /// built-in default cell (scenarios/cell/handover.toml).
    Run(RunArgs),
    /// One arm's controller process (started by `kairos run`; reads its setup on stdin).
    #[command(hide = true)]
    Arm {
        /// The arm's name (for `ps`; the setup says which arm it is).
        #[arg(long)]
        name: Option<String>,
    },
    /// Summarise a run log: channels, counts, rates, attachments, metadata, and the physics
    /// (per task arrival error, joint speed after arrival; clearances) recomputed from it.
    Inspect {
        /// The log (.mcap).
        log: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
    /// Run-log tools.
    Log {
        #[command(subcommand)]
        what: LogWhat,
    },
    /// Measure the multi-process runtime on this machine (see README, performance).
    Bench {
        #[command(subcommand)]
        what: BenchWhat,
    },
    /// Remove the iceoryx2 leftovers of killed kairos runs (runs still alive are kept).
    Clean {
        /// Also remove runs whose files changed in the last 10 s (none may be starting).
        #[arg(long)]
        now: bool,
    },
    /// Schedule a scenario and print the schedule.
    Schedule {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Write the schedule as JSON.
        #[arg(long, value_name = "PATH")]
        json: Option<PathBuf>,
    },
    /// Run a scenario and write the paper's figures (PNG).
    Plot {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output directory.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
    },
}

#[derive(Subcommand)]
enum LogWhat {
    /// Turn the .partial log of a killed run into a valid, indexed MCAP file (every complete
    /// chunk kept). Nothing is written to OUT on error.
    Recover {
        /// The damaged log.
        input: PathBuf,
        /// The file to write.
        output: PathBuf,
    },
}

#[derive(Subcommand)]
enum BenchWhat {
    /// The cost of logging: lock-step ticks/s with and without the log, bytes per
    /// arm-tick, messages/s; real-time misses with and without the log.
    Log {
        /// Arms of the lock-step runs.
        #[arg(long, default_value_t = 4)]
        arms: usize,
        /// Lock-step ticks per run.
        #[arg(long, default_value_t = 20_000)]
        ticks: u64,
        /// Runs of each kind (the best counts).
        #[arg(long, default_value_t = 3)]
        repeats: usize,
        /// Arms of the real-time runs.
        #[arg(long, default_value_t = 8)]
        realtime_arms: usize,
        /// Seconds per real-time run (0: skip).
        #[arg(long, default_value_t = 60.0)]
        realtime_secs: f64,
        /// Where the temporary log goes.
        #[arg(long, value_name = "DIR", default_value = "runs")]
        dir: PathBuf,
    },
    /// Lock-step ticks/s and round trips per wait strategy; real-time misses and latency.
    Ipc(IpcArgs),
}

#[derive(clap::Args)]
struct IpcArgs {
    /// Arm counts for lock-step.
    #[arg(long, value_delimiter = ',', default_value = "1,4,8")]
    arms: Vec<usize>,
    /// Wait strategies for lock-step.
    #[arg(long, value_delimiter = ',', default_value = "poll,yield,block,hybrid")]
    wait: Vec<String>,
    /// Lock-step ticks per run.
    #[arg(long, default_value_t = 20_000)]
    ticks: u64,
    /// Arm counts for real time.
    #[arg(long, value_delimiter = ',', default_value = "4,8")]
    realtime_arms: Vec<usize>,
    /// Seconds per real-time run (0: skip).
    #[arg(long, default_value_t = 60.0)]
    realtime_secs: f64,
    /// Wait strategy of the real-time runs.
    #[arg(long, default_value = "yield", value_parser = ["poll", "yield", "block", "hybrid"])]
    realtime_wait: String,
    /// Write the figures as JSON.
    #[arg(long, value_name = "PATH")]
    json: Option<PathBuf>,
}

#[derive(clap::Args)]
struct RunArgs {
    /// Scenario file (TOML); the built-in default cell if omitted.
    scenario: Option<PathBuf>,
    /// Write the summary as JSON.
    #[arg(long, value_name = "PATH")]
    summary: Option<PathBuf>,
    /// Write one CSV per arm into this directory.
    #[arg(long, value_name = "DIR")]
    csv: Option<PathBuf>,
    /// Write the paper's figures into this directory.
    #[arg(long, value_name = "DIR")]
    plot: Option<PathBuf>,
    /// Override the scenario's controller–plant coupling.
    #[arg(long, value_parser = ["sampled", "continuous"])]
    coupling: Option<String>,
    /// Run every controller in this process, without IPC (the reference: lock-step
    /// multi-process runs give bit-identical results).
    #[arg(long)]
    in_process: bool,
    /// How processes wait for each other's samples; `auto`: hybrid in lock-step, yield in
    /// real time (the lowest tick latency measured; it keeps the cores busy).
    #[arg(long, default_value = "auto", value_parser = ["auto", "poll", "yield", "block", "hybrid"])]
    wait: String,
    /// Pace the run by the wall clock at HZ ticks per second (default 1/dt); commands that
    /// miss their tick are counted and replaced (last command, then the hold law).
    #[arg(long, value_name = "HZ", num_args = 0..=1)]
    realtime: Option<Option<f64>>,
    /// Lock-step: an arm that does not answer one request within this many ms is hung.
    #[arg(long, value_name = "MS", default_value_t = 1000)]
    timeout_ms: u64,
    /// Real time: an arm silent this many ms is hung.
    #[arg(long, value_name = "MS", default_value_t = 100)]
    hang_timeout_ms: u64,
    /// Real time: misses in a row during which the arm's last command is still applied
    /// (then the hold law).
    #[arg(long, value_name = "TICKS", default_value_t = 3)]
    hold_last: u32,
    /// What an arm fault does: stop the run, or hold that arm and go on.
    #[arg(long, default_value = "stop", value_parser = ["stop", "hold"])]
    on_fault: String,
    /// Write the run's MCAP log here (default: runs/<scenario>-<UTC time>.mcap).
    #[arg(long, value_name = "PATH", conflicts_with = "no_log")]
    log: Option<PathBuf>,
    /// Do not write a log.
    #[arg(long)]
    no_log: bool,
    /// Flush the log every S seconds of simulated time (a killed run loses at most that).
    #[arg(long, value_name = "S", default_value_t = 0.5)]
    log_flush: f64,
    /// Rate of the log's /scene channel [Hz of simulated time].
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    scene_rate: f64,
    /// Rate of the log's /clearance channel [Hz of simulated time].
    #[arg(long, value_name = "HZ", default_value_t = 50.0)]
    clearance_rate: f64,
    /// Tests: make arm NAME stop answering at tick TICK (NAME@TICK).
    #[arg(long, hide = true, value_name = "NAME@TICK")]
    inject_hang: Vec<String>,
}

/// A failure and the exit code it maps to: 2 for bad input, 1 for a failed run or output.
struct Failure {
    code: u8,
    message: String,
}

impl Failure {
    fn input(message: impl ToString) -> Self {
        Self {
            code: 2,
            message: message.to_string(),
        }
    }
    fn run(message: impl ToString) -> Self {
        Self {
            code: 1,
            message: message.to_string(),
        }
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Run(args) => run(&args),
        Command::Arm { .. } => arm(),
        Command::Clean { now } => clean(now),
        Command::Bench { what } => bench(what),
        Command::Inspect { log, json } => inspect(&log, json),
        Command::Log {
            what: LogWhat::Recover { input, output },
        } => recover(&input, &output),
        Command::Schedule { scenario, json } => schedule_only(&scenario, json.as_deref()),
        Command::Plot { scenario, out } => run(&RunArgs {
            scenario: Some(scenario),
            plot: Some(out),
            in_process: true,
            no_log: true,
            ..RunArgs::default()
        }),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(f) => {
            eprintln!("kairos: {}", f.message);
            ExitCode::from(f.code)
        }
    }
}

/// Every output of a run, fed tick by tick.
struct Outputs<'a> {
    csv: Option<&'a mut CsvWriter>,
    recorder: Option<&'a mut Recorder>,
    log: Option<&'a mut LogObserver>,
}

impl Observer for Outputs<'_> {
    fn observe(&mut self, arm: usize, sample: &Sample) {
        if let Some(c) = self.csv.as_deref_mut() {
            c.observe(arm, sample);
        }
        if let Some(r) = self.recorder.as_deref_mut() {
            r.observe(arm, sample);
        }
        if let Some(l) = self.log.as_deref_mut() {
            l.observe(arm, sample);
        }
    }

    fn end_tick(&mut self, tick: &TickView<'_>) {
        if let Some(l) = self.log.as_deref_mut() {
            l.end_tick(tick);
        }
    }
}

/// `runs/<scenario>-<UTC time>.mcap` (`$KAIROS_RUNS_DIR` instead of `runs` if set), not
/// overwriting an existing log.
fn default_log_path(scenario: &str) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let stamp = format!(
        "{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    );
    let safe: String = scenario
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect();
    let dir =
        std::env::var_os("KAIROS_RUNS_DIR").map_or_else(|| PathBuf::from("runs"), PathBuf::from);
    let mut path = dir.join(format!("{safe}-{stamp}.mcap"));
    let mut k = 1;
    while path.exists() || path.with_extension("mcap.partial").exists() {
        path = dir.join(format!("{safe}-{stamp}-{k}.mcap"));
        k += 1;
    }
    path
}

/// The built-in default cell: a synchronised handover between two arms.
const DEFAULT_CELL: &str = include_str!("../scenarios/cell/handover.toml");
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

fn schedule_only(path: &Path, json: Option<&Path>) -> Result<(), Failure> {
    let (mut scenario, _) = load(Some(path))?;
    let Some(schedule) = kairos::plan::schedule(&mut scenario).map_err(Failure::input)? else {
        return Err(Failure::input(format!(
            "{}: an arm uses the apf controller, which cannot be retimed: nothing to schedule",
            path.display()
        )));
    };
    print_schedule(&scenario, &schedule);
    if let Some(p) = json {
        let report = kairos::report::ScheduleReport::new(&scenario, &schedule);
        let text = serde_json::to_string_pretty(&report)
            .map_err(|e| Failure::run(format!("schedule: {e}")))?;
        write_file(p, &(text + "\n"))
            .map_err(|e| Failure::run(format!("{}: cannot write schedule: {e}", p.display())))?;
        println!("schedule: {}", p.display());
    }
    Ok(())
}

/// Writes an output file, creating its directory if needed.
fn write_file(path: &Path, text: &str) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, text)
}

fn print_schedule(s: &Scenario, sch: &kairos_schedule::Schedule) {
    println!("schedule of {}: margin {} m", s.name, s.margin);
    println!(
        "  {:<12} {:>4} {:>16} {:>8} {:>8} {:>8} {:>10} {:>12}",
        "arm", "task", "goal [m]", "start", "t_f", "arrival", "min t_f", "clearance"
    );
    for (arm, times) in s.arms.iter().zip(&sch.tasks) {
        for (k, (t, spec)) in times.iter().zip(&arm.tasks).enumerate() {
            println!(
                "  {:<12} {:>4} {:>16} {:>8.3} {:>8.3} {:>8.3} {:>10.3} {:>12.4}",
                arm.name,
                k + 1,
                format!("({:.3}, {:.3})", spec.goal.x, spec.goal.y),
                t.start,
                t.t_f,
                t.arrival,
                t.min_t_f,
                t.predicted_clearance
            );
        }
    }
    println!(
        "  makespan {:.3} s; lower bound (no collisions) {:.3} s ({:.2}x); sequential {:.3} s ({:.2}x); predicted min clearance {:.4} m",
        sch.makespan,
        sch.lower_bound,
        sch.makespan / sch.lower_bound.max(f64::MIN_POSITIVE),
        sch.sequential_makespan,
        sch.makespan / sch.sequential_makespan.max(f64::MIN_POSITIVE),
        sch.predicted_min_clearance
    );
}

impl Default for RunArgs {
    fn default() -> Self {
        Self {
            scenario: None,
            summary: None,
            csv: None,
            plot: None,
            coupling: None,
            in_process: false,
            wait: "auto".into(),
            realtime: None,
            timeout_ms: 1000,
            hang_timeout_ms: 100,
            hold_last: 3,
            on_fault: "stop".into(),
            inject_hang: Vec::new(),
            log: None,
            no_log: false,
            log_flush: 0.5,
            scene_rate: 50.0,
            clearance_rate: 50.0,
        }
    }
}

/// The multi-process options of `kairos run`, checked.
fn multi_options(args: &RunArgs, scenario: &Scenario) -> Result<MultiOptions, Failure> {
    let wait = match args.wait.as_str() {
        "auto" if args.realtime.is_some() => WaitStrategy::Yield,
        "auto" => WaitStrategy::Hybrid,
        w => WaitStrategy::parse(w)
            .ok_or_else(|| Failure::input(format!("--wait {w}: unknown strategy")))?,
    };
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
    let on_fault = match args.on_fault.as_str() {
        "hold" => OnFault::Hold,
        _ => OnFault::Stop,
    };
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
    let exe = kairos_exe()?;
    Ok(MultiOptions {
        world: WorldOptions {
            wait,
            mode,
            on_fault,
            startup_timeout: Duration::from_secs(30),
            dt: scenario.dt,
        },
        exe,
        inject,
    })
}

/// SIGINT and SIGTERM set this to their number: the run stops cleanly at the next tick.
fn stop_flag() -> Result<Arc<AtomicUsize>, Failure> {
    let flag = Arc::new(AtomicUsize::new(0));
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register_usize(sig, Arc::clone(&flag), sig as usize)
            .map_err(|e| Failure::run(format!("cannot install the signal handler: {e}")))?;
    }
    Ok(flag)
}

fn run(args: &RunArgs) -> Result<(), Failure> {
    let (mut scenario, path) = load(args.scenario.as_deref())?;
    let path = path.as_path();
    match args.coupling.as_deref() {
        Some("continuous") => scenario.coupling = Coupling::Continuous,
        Some(_) => scenario.coupling = Coupling::Sampled,
        None => {}
    }
    if args.in_process && (args.realtime.is_some() || !args.inject_hang.is_empty()) {
        return Err(Failure::input(
            "--realtime and fault injection need the multi-process runtime (drop --in-process)",
        ));
    }
    let multi = if args.in_process {
        None
    } else {
        Some(multi_options(args, &scenario)?)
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
    let schedule = kairos::plan::schedule(&mut scenario).map_err(Failure::input)?;
    if let Some(sch) = &schedule {
        print_schedule(&scenario, sch);
    }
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
    let mut recorder = args.plot.as_deref().map(|_| Recorder::new(&scenario));
    let mut log = if args.no_log {
        None
    } else {
        let options = LogOptions {
            flush_interval: args.log_flush,
            scene_rate: args.scene_rate,
            clearance_rate: args.clearance_rate,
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
            plant: "exact".into(),
            wait: multi
                .as_ref()
                .map_or_else(|| "none".into(), |m| m.world.wait.name().into()),
        };
        let obs = LogObserver::create(&log_path, &options, &scenario, schedule.as_ref(), &info)
            .map_err(|e| match e {
                StartError::Create(CreateError::InvalidOption { .. }) => Failure::input(e),
                e => Failure::run(e),
            })?;
        Some(obs)
    };
    let flag = stop_flag()?;
    let mut observer = Outputs {
        csv: csv.as_mut(),
        recorder: recorder.as_mut(),
        log: log.as_mut(),
    };
    let coupling = scenario.coupling;
    let ended = match &multi {
        None => {
            let mut local = Local(sim::controllers(&scenario).map_err(|e| run_failure(path, e))?);
            sim::run_source(&scenario, coupling, &mut local, &mut observer, Some(&flag))
        }
        Some(opts) => {
            let mut announce = |prefix: &str, pids: &[(String, u32)]| {
                let list: Vec<String> = pids.iter().map(|(n, p)| format!("{n} pid {p}")).collect();
                eprintln!(
                    "kairos: run {prefix}, world pid {}, {} arm process(es): {}",
                    std::process::id(),
                    pids.len(),
                    list.join(", ")
                );
            };
            kairos::multi::run(
                &scenario,
                coupling,
                opts,
                &mut observer,
                Some(&flag),
                &mut announce,
            )
        }
    }
    .map_err(|e| run_failure(path, e))?;
    let mut summary = ended.summary;
    summary.schedule = schedule.as_ref().map(Into::into);
    print_summary(&summary);
    if let Some(p) = args.summary.as_deref() {
        let json = serde_json::to_string_pretty(&summary)
            .map_err(|e| Failure::run(format!("summary: {e}")))?;
        write_file(p, &(json + "\n"))
            .map_err(|e| Failure::run(format!("{}: cannot write summary: {e}", p.display())))?;
        println!("summary: {}", p.display());
    }
    if let (Some(c), Some(dir)) = (csv, args.csv.as_deref()) {
        let files = c
            .finish()
            .map_err(|e| Failure::run(format!("{}: cannot write CSV files: {e}", dir.display())))?;
        println!("csv: {} file(s) in {}", files.len(), dir.display());
    }
    if let (Some(rec), Some(dir)) = (recorder, args.plot.as_deref()) {
        let files = kairos::plot::figures(&scenario, &rec.0, dir)
            .map_err(|e| Failure::run(format!("{}: cannot write figures: {e}", dir.display())))?;
        for f in files {
            println!("figure: {}", f.display());
        }
    }
    // The log last: a log that cannot be written must not cost the other outputs.
    if let Some(l) = log {
        let written = l
            .finish(&summary, ended.stopped.as_ref())
            .map_err(|e| Failure::run(format!("log: {e}")))?;
        println!("log: {}", written.display());
    }
    match ended.stopped {
        None if summary.faults.is_empty() => Ok(()),
        None => Err(Failure {
            code: 3,
            message: format!(
                "{}: {} arm fault(s), held to the end: {}",
                path.display(),
                summary.faults.len(),
                summary
                    .faults
                    .iter()
                    .map(ToString::to_string)
                    .collect::<Vec<_>>()
                    .join("; ")
            ),
        }),
        Some(Stop::Fault(f)) => Err(Failure {
            code: 3,
            message: format!("{}: run stopped: {f}", path.display()),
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

/// `kairos arm`: serve one arm for the world that started this process.
fn arm() -> Result<(), Failure> {
    // Ctrl-C (and `timeout`, systemd, `kill -TERM -PGID`) reach the whole process group;
    // the world stops the arms itself, after its own clean stop. SIGKILL still kills.
    let ignored = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&ignored))
            .map_err(|e| Failure::run(format!("arm: cannot install the signal handler: {e}")))?;
    }
    kairos::multi::serve_arm(std::io::stdin().lock()).map_err(|e| Failure::run(format!("arm: {e}")))
}

fn recover(input: &Path, output: &Path) -> Result<(), Failure> {
    let r = kairos_log::recover(input, output).map_err(|e| {
        if e.is_input_error() {
            Failure::input(e)
        } else {
            Failure::run(e)
        }
    })?;
    println!(
        "{} -> {}: {} message(s), {} attachment(s), {} metadata record(s){}",
        input.display(),
        output.display(),
        r.messages,
        r.attachments,
        r.metadata,
        if r.lossy {
            format!(
                "; lossy: dropped an unfinished tail of {} byte(s)",
                r.dropped_bytes
            )
        } else {
            String::new()
        }
    );
    Ok(())
}

fn inspect(path: &Path, json: bool) -> Result<(), Failure> {
    let ins = kairos::runlog::inspect(path).map_err(Failure::input)?;
    if json {
        let text = serde_json::to_string_pretty(&ins)
            .map_err(|e| Failure::run(format!("inspect: {e}")))?;
        println!("{text}");
        return Ok(());
    }
    let i = &ins.info;
    println!("{}", path.display());
    println!(
        "  duration {:.3} s, {} messages, {} chunks ({}), {} bytes",
        i.duration_s, i.messages, i.chunks, i.compression, i.file_bytes
    );
    println!("  channels:");
    for c in &i.channels {
        println!(
            "    {:<28} {:>9} msgs {:>9.1} Hz  {} ({})",
            c.topic, c.messages, c.rate_hz, c.schema, c.message_encoding
        );
    }
    println!("  attachments:");
    for a in &i.attachments {
        println!("    {:<28} {:>9} bytes  {}", a.name, a.size, a.media_type);
    }
    println!("  metadata:");
    for (name, m) in &i.metadata {
        let keys: Vec<String> = m
            .iter()
            .filter(|(k, _)| k.as_str() != "summary")
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        println!("    {name}: {}", keys.join(", "));
    }
    println!(
        "  physics recomputed from the log ({} ticks):",
        ins.physics.ticks
    );
    for arm in &ins.physics.arms {
        for (k, t) in arm.tasks.iter().enumerate() {
            println!(
                "    {:<10} task {:>2}: arrival {:>8.3} s, error {:>10.3e} m, max |qd| after {:>10.3e} rad/s",
                arm.name,
                k + 1,
                t.arrival,
                t.arrival_error,
                t.max_joint_speed_after
            );
        }
    }
    for c in &ins.physics.clearance {
        println!(
            "    {:<28} min clearance {:>9.4} m at {:>7.3} s, {} tick(s) in contact",
            c.pair, c.min, c.time, c.contacts
        );
    }
    match ins.matches_run_summary {
        Some(true) => println!("  matches the run's own summary: yes"),
        Some(false) => println!("  matches the run's own summary: NO"),
        None => println!("  no run summary in the log (crashed run?)"),
    }
    Ok(())
}

fn bench(what: BenchWhat) -> Result<(), Failure> {
    match what {
        BenchWhat::Ipc(args) => bench_ipc(args),
        BenchWhat::Log {
            arms,
            ticks,
            repeats,
            realtime_arms,
            realtime_secs,
            dir,
        } => {
            if arms == 0 || arms > 16 || realtime_arms == 0 || realtime_arms > 16 || ticks < 1000 {
                return Err(Failure::input("--arms 1 to 16, --ticks at least 1000"));
            }
            let opts = kairos::bench::LogBenchOptions {
                arms,
                ticks,
                repeats,
                realtime_arms,
                realtime_secs,
                exe: kairos_exe()?,
                dir,
            };
            kairos::bench::log(&opts, &mut |l| println!("{l}"))
                .map_err(|e| Failure::run(format!("bench log: {e}")))?;
            Ok(())
        }
    }
}

fn kairos_exe() -> Result<PathBuf, Failure> {
    std::env::current_exe()
        .map_err(|e| Failure::run(format!("cannot find the kairos executable: {e}")))
}

fn bench_ipc(args: IpcArgs) -> Result<(), Failure> {
    let IpcArgs {
        arms,
        wait,
        ticks,
        realtime_arms,
        realtime_secs,
        realtime_wait,
        json,
    } = args;
    let waits = wait
        .iter()
        .map(|w| {
            WaitStrategy::parse(w)
                .ok_or_else(|| Failure::input(format!("--wait {w}: unknown strategy")))
        })
        .collect::<Result<Vec<_>, _>>()?;
    if arms.iter().chain(&realtime_arms).any(|&n| n == 0 || n > 16) {
        return Err(Failure::input("--arms, --realtime-arms: 1 to 16 arms"));
    }
    if ticks == 0 || !(realtime_secs >= 0.0 && realtime_secs.is_finite()) {
        return Err(Failure::input(
            "--ticks must be positive, --realtime-secs finite and not negative",
        ));
    }
    let exe = kairos_exe()?;
    let opts = kairos::bench::IpcBenchOptions {
        arms,
        waits,
        ticks,
        realtime_arms,
        realtime_secs,
        realtime_wait: WaitStrategy::parse(&realtime_wait).unwrap_or(WaitStrategy::Yield),
        exe,
    };
    let result = kairos::bench::ipc(&opts, &mut |line| println!("{line}"))
        .map_err(|e| Failure::run(format!("bench ipc: {e}")))?;
    if let Some(p) = json {
        let text = serde_json::to_string_pretty(&result)
            .map_err(|e| Failure::run(format!("bench: {e}")))?;
        write_file(&p, &(text + "\n"))
            .map_err(|e| Failure::run(format!("{}: cannot write: {e}", p.display())))?;
    }
    Ok(())
}

fn clean(now: bool) -> Result<(), Failure> {
    let min_age = if now {
        Duration::ZERO
    } else {
        Duration::from_secs(10)
    };
    let r = kairos_runtime::clean::clean(min_age);
    println!(
        "removed {} file(s) of {} dead run(s); {} run(s) alive, {} too recent to judge",
        r.removed_files,
        r.removed_runs.len(),
        r.live_runs.len(),
        r.young_runs.len()
    );
    if r.errors.is_empty() {
        Ok(())
    } else {
        Err(Failure::run(format!(
            "could not remove: {}",
            r.errors.join("; ")
        )))
    }
}

fn print_summary(s: &Summary) {
    println!(
        "{}: {} ticks of {} s ({} coupling)",
        s.scenario, s.ticks, s.dt, s.coupling
    );
    for arm in &s.arms {
        println!("arm {}", arm.name);
        println!(
            "  {:>4} {:>16} {:>8} {:>8} {:>8} {:>12} {:>10} {:>11} {:>12} {:>10} {:>10}",
            "task",
            "goal [m]",
            "start",
            "t_f",
            "arrival",
            "error [m]",
            "<1mm at",
            "peak [m/s]",
            "|qd| after",
            "Q start",
            "Q end"
        );
        for (k, t) in arm.tasks.iter().enumerate() {
            let within = t
                .time_within_1mm
                .map_or_else(|| "never".to_owned(), |v| format!("{v:.3}"));
            println!(
                "  {:>4} {:>16} {:>8.3} {:>8.3} {:>8.3} {:>12.3e} {:>10} {:>5.3}@{:<5.3} {:>12.3e} {:>10.4} {:>10.4}",
                k + 1,
                format!("({:.3}, {:.3})", t.goal[0], t.goal[1]),
                t.start,
                t.t_f,
                t.arrival,
                t.arrival_error,
                within,
                t.peak_speed,
                t.peak_speed_time,
                t.max_joint_speed_after,
                t.subtask_start,
                t.subtask_end
            );
        }
        let q: Vec<String> = arm.final_q.iter().map(|v| format!("{v:.6}")).collect();
        println!("  final q = [{}] rad", q.join(", "));
    }
    if let Some(rt) = &s.runtime {
        println!(
            "runtime: {} ({} wait), {:.0} ticks/s; world stalls {}, world wake-up lateness max {:.0} µs",
            rt.mode, rt.wait, rt.ticks_per_s, rt.world_stalls, rt.world_lateness.max_us
        );
        for a in &rt.arms {
            println!(
                "  {:<12} pid {:>7}: {} answered, {} missed ({} in world stalls), {} stale, {} held; latency p50 {:.0} / p99 {:.0} / max {:.0} µs",
                a.name,
                a.pid,
                a.answered,
                a.misses,
                a.misses_in_world_stalls,
                a.stale,
                a.held_ticks,
                a.latency.p50_us,
                a.latency.p99_us,
                a.latency.max_us
            );
        }
    }
    if !s.clearance.is_empty() {
        println!("clearance (measured every tick)");
        for c in &s.clearance {
            println!(
                "  {:<28} min {:>9.4} m at {:>7.3} s, {} tick(s) in contact",
                c.pair, c.min, c.time, c.contacts
            );
        }
    }
}
