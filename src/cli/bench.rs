//! `kairos bench ipc` / `kairos bench log`: the multi-process runtime's throughput and
//! latency, and the run log's cost, on this machine.
//!
//! A bench cell has `n` copies of the paper's arm, 5 m apart (no contention: the figures
//! measure the runtime, not the scheduler), each moving to its goal in 5 s. Lock-step runs
//! report ticks per second of wall time and the round trip (state sent → command in) per
//! wait strategy; real-time runs report misses and tick latency at the cell's 1 kHz.

use super::args::{BenchWhat, IpcArgs};
use super::paths::write_file;
use super::{Failure, kairos_exe};
use anyhow::{anyhow, bail};
use kairos_log::LogCompression;
use kairos_runtime::{Mode, OnFault, RuntimeStats, WaitStrategy, WorldOptions};
use kairos_scenario::Scenario;
use kairos_sim::Run;
use kairos_sim::multi::{ArmProcesses, MultiOptions};
use serde::Serialize;
use std::fmt::Write;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// The bench cell's scenario text: `arms` paper arms, `duration` seconds (at least 1 s;
/// the motion lasts `min(duration, 5 s)`).
pub fn cell(arms: usize, duration: f64) -> String {
    let mut s = format!(
        "name = \"bench-{arms}\"\ndt = 0.001\nduration = {duration}\ngravity = [0.0, -9.81]\n"
    );
    for i in 0..arms {
        let x = 5.0 * i as f64;
        let _ = write!(
            s,
            r#"
[[arms]]
name = "arm{i}"
base = [{x}, 0.0]
q0 = [3.141592653589793, -2.9670597283903604, -1.0471975511965976]
links = [
  {{ length = 1.0, mass = 0.8, com = 0.4,  inertia = 0.06666, radius = 0.05 }},
  {{ length = 1.5, mass = 1.2, com = 0.6,  inertia = 0.225,   radius = 0.05 }},
  {{ length = 0.5, mass = 0.4, com = 0.25, inertia = 0.00833, radius = 0.05 }},
]
controller = {{ kind = "tbg", p = 8.0, beta = 0.5, alpha = 1.0, k1 = [0.25, 0.25], k2 = [1.0, 1.0], k3 = [1.0, 1.0, 1.0] }}
subtask = {{ kind = "joint_target", joint = 1, target = 2.6179938779914944 }}

[[arms.tasks]]
goal = [{gx}, 1.5]
t_f = {t_f}
"#,
            gx = x,
            t_f = duration.min(5.0)
        );
    }
    s
}

/// One lock-step measurement.
#[derive(Debug, Clone, Serialize)]
pub struct LockStepRow {
    /// Arms (processes besides the world).
    pub arms: usize,
    /// Wait strategy.
    pub wait: String,
    /// Ticks run.
    pub ticks: u64,
    /// Ticks per second of wall time.
    pub ticks_per_s: f64,
    /// Round trip of arm 0: median [µs].
    pub round_trip_p50_us: f64,
    /// Round trip of arm 0: 99th percentile [µs].
    pub round_trip_p99_us: f64,
}

/// One real-time measurement.
#[derive(Debug, Clone, Serialize)]
pub struct RealTimeRow {
    /// Arms.
    pub arms: usize,
    /// Wait strategy.
    pub wait: String,
    /// Rate [Hz].
    pub rate_hz: f64,
    /// Wall time [s].
    pub seconds: f64,
    /// Ticks.
    pub ticks: u64,
    /// Misses over all arms.
    pub misses: u64,
    /// Of those, in ticks where the world itself woke more than a period late.
    pub misses_in_world_stalls: u64,
    /// Ticks where the world woke more than a period late.
    pub world_stalls: u64,
    /// The world's largest wake-up lateness [µs] (a machine stall shows here).
    pub world_lateness_max_us: f64,
    /// Tick latency (state sent → command in), median over arms' medians [µs].
    pub latency_p50_us: f64,
    /// Largest 99th percentile over arms [µs].
    pub latency_p99_us: f64,
    /// Largest latency [µs].
    pub latency_max_us: f64,
    /// The world's scheduling class (`RuntimeStats::scheduling`).
    pub scheduling: String,
}

/// Everything `kairos bench ipc` measured.
#[derive(Debug, Clone, Serialize)]
pub struct IpcBench {
    /// Cores this process may use (`std::thread::available_parallelism`).
    pub cores: usize,
    /// Lock-step rows.
    pub lock_step: Vec<LockStepRow>,
    /// Real-time rows.
    pub realtime: Vec<RealTimeRow>,
}

/// Thousands as `k` for the tables.
fn rate(x: f64) -> String {
    if x >= 10_000.0 {
        format!("{:.1} k", x / 1000.0)
    } else {
        format!("{x:.0}")
    }
}

impl IpcBench {
    /// The figures as markdown tables, ready to paste into docs/performance.md: lock-step throughput,
    /// real-time misses per strategy, and per arm count the strategy that missed least
    /// beside the default `kairos run` takes on this machine.
    pub fn markdown(&self) -> String {
        let mut t = String::new();
        if !self.lock_step.is_empty() {
            let _ = writeln!(
                t,
                "Lock-step, {} cores:\n\n| arms | wait | ticks/s | round trip p50 / p99 |\n| --- | --- | --- | --- |",
                self.cores
            );
            for r in &self.lock_step {
                let _ = writeln!(
                    t,
                    "| {} | `{}` | {} | {:.0} / {:.0} µs |",
                    r.arms,
                    r.wait,
                    rate(r.ticks_per_s),
                    r.round_trip_p50_us,
                    r.round_trip_p99_us
                );
            }
            t.push('\n');
        }
        if self.realtime.is_empty() {
            return t;
        }
        let secs = self.realtime[0].ticks.saturating_sub(1) as f64 / self.realtime[0].rate_hz;
        let _ = writeln!(
            t,
            "Real time, 1 kHz, {secs:.0} s per run, {} cores:\n\n| arms | wait | misses | in world stalls | outside stalls | tick latency p50 / p99 / max | world stalls, max lateness | wall | scheduling |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- |",
            self.cores
        );
        for r in &self.realtime {
            let _ = writeln!(
                t,
                "| {} | `{}` | {} of {} | {} | {} | {:.0} / {:.0} / {:.0} µs | {}, {:.1} ms | {:.1} s | {} |",
                r.arms,
                r.wait,
                r.misses,
                r.ticks * r.arms as u64,
                r.misses_in_world_stalls,
                r.misses - r.misses_in_world_stalls,
                r.latency_p50_us,
                r.latency_p99_us,
                r.latency_max_us,
                r.world_stalls,
                r.world_lateness_max_us / 1000.0,
                r.seconds,
                r.scheduling
            );
        }
        t.push('\n');
        let mut arms: Vec<usize> = self.realtime.iter().map(|r| r.arms).collect();
        arms.dedup();
        for n in arms {
            let rows = self.realtime.iter().filter(|r| r.arms == n);
            // Fewest misses; among equals, fewest outside stalls, then the lower p99.
            let best = rows
                .min_by(|a, b| {
                    (a.misses, a.misses - a.misses_in_world_stalls)
                        .cmp(&(b.misses, b.misses - b.misses_in_world_stalls))
                        .then(a.latency_p99_us.total_cmp(&b.latency_p99_us))
                })
                .map_or("-", |r| r.wait.as_str());
            let chosen = kairos_runtime::default_wait(true, n, self.cores);
            let _ = writeln!(
                t,
                "- {n} arms: fewest misses `{best}`; the real-time default here is `{}` ({}).",
                chosen.strategy.name(),
                chosen.reason
            );
        }
        t
    }
}

/// What to measure.
#[derive(Debug, Clone)]
pub struct IpcBenchOptions {
    /// Arm counts.
    pub arms: Vec<usize>,
    /// Wait strategies for lock-step.
    pub waits: Vec<WaitStrategy>,
    /// Lock-step ticks per run, at least 1000 (busy-polling runs get a twentieth: it
    /// collapses on 2 cores).
    pub ticks: u64,
    /// Arm counts for real time.
    pub realtime_arms: Vec<usize>,
    /// Real-time seconds per run (0: none).
    pub realtime_secs: f64,
    /// Wait strategies of the real-time runs.
    pub realtime_waits: Vec<WaitStrategy>,
    /// The `kairos` executable.
    pub exe: PathBuf,
}

fn run_cell(
    arms: usize,
    duration: f64,
    wait: WaitStrategy,
    mode: Mode,
    exe: &Path,
) -> anyhow::Result<RuntimeStats> {
    run_logged(arms, duration, wait, mode, exe, None).map(|(rt, _)| rt)
}

/// A bench-cell run, logged to the path given with that compression: the runtime figures
/// and the log's size.
fn run_logged(
    arms: usize,
    duration: f64,
    wait: WaitStrategy,
    mode: Mode,
    exe: &Path,
    log: Option<(&Path, LogCompression)>,
) -> anyhow::Result<(RuntimeStats, Option<LogFigures>)> {
    let label = PathBuf::from(format!("<bench cell, {arms} arms>"));
    let s = Scenario::parse(&label, cell(arms, duration))?;
    let kairos_sim::Resolved { timing, schedule } = kairos_sim::resolve(&s)?;
    let mut plant = kairos_sim::exact_plant(&s);
    let mut observer = match log {
        Some((p, compression)) => Some(kairos_sim::runlog::LogObserver::create(
            p,
            &kairos_log::LogOptions {
                compression,
                ..kairos_log::LogOptions::default()
            },
            &s,
            &timing,
            schedule.as_ref(),
            &kairos_sim::runlog::RunInfo {
                mode: mode.run_mode(),
                plant: s.plant,
                wait: wait.name().into(),
                wait_reason: None,
            },
        )?),
        None => None,
    };
    let opts = MultiOptions {
        world: WorldOptions {
            wait,
            mode,
            on_fault: OnFault::Stop,
            startup_timeout: Duration::from_secs(30),
            dt: s.dt,
            readmit: kairos_sim::timing::problem(&s).is_some(),
        },
        exe: exe.to_owned(),
        inject: Vec::new(),
    };
    let mut processes = ArmProcesses::start(&s, &timing, &opts)?;
    let mut run = Run::new(&s, &timing)
        .plant(&mut plant)
        .source(processes.source());
    if let Some(o) = observer.as_mut() {
        run = run.observer(o);
    }
    let ended = run.execute()?;
    drop(processes);
    if let Some(stop) = ended.stopped {
        bail!("bench run stopped: {stop:?}");
    }
    let figures = match observer {
        Some(o) => {
            let path = o.finish(&ended.summary, None)?;
            let bytes = std::fs::metadata(&path).map_or(0, |m| m.len());
            let file = kairos_log::LogFile::open(&path)?;
            let info = file.info();
            std::fs::remove_file(&path)?;
            Some(LogFigures {
                bytes,
                messages: info.messages,
                arm_ticks: (ended.summary.ticks + 1) * arms as u64,
            })
        }
        None => None,
    };
    let rt = ended
        .summary
        .runtime
        .ok_or_else(|| anyhow!("no runtime figures"))?;
    Ok((rt, figures))
}

/// A log's size.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct LogFigures {
    /// File size [bytes].
    pub bytes: u64,
    /// Messages.
    pub messages: u64,
    /// Arm-ticks logged.
    pub arm_ticks: u64,
}

/// One logging-overhead measurement.
#[derive(Debug, Clone, Serialize)]
pub struct LogRow {
    /// Chunk compression.
    pub compression: String,
    /// Arms.
    pub arms: usize,
    /// `lock-step` or `realtime`.
    pub mode: String,
    /// Ticks per second without / with the log (lock-step).
    pub ticks_per_s: [f64; 2],
    /// Overhead of logging on the wall time [%] (lock-step).
    pub overhead_pct: f64,
    /// Misses without / with the log (real time).
    pub misses: [u64; 2],
    /// Of those, in world stalls.
    pub misses_in_world_stalls: [u64; 2],
    /// Bytes on disk per arm-tick (whole file / arm-ticks).
    pub bytes_per_arm_tick: f64,
    /// Messages written per second of wall time.
    pub messages_per_s: f64,
    /// Messages.
    pub messages: u64,
}

/// What `kairos bench log` measures.
#[derive(Debug, Clone)]
pub struct LogBenchOptions {
    /// Arms of the lock-step runs.
    pub arms: usize,
    /// Lock-step ticks per run.
    pub ticks: u64,
    /// Runs of each kind.
    pub repeats: usize,
    /// Arms of the real-time runs.
    pub realtime_arms: usize,
    /// Seconds per real-time run.
    pub realtime_secs: f64,
    /// The compressions measured, one row each.
    pub compressions: Vec<LogCompression>,
    /// The `kairos` executable.
    pub exe: PathBuf,
    /// Where the temporary log goes.
    pub dir: PathBuf,
}

/// `kairos bench log`: per compression, lock-step runs of `arms` arms with and without the
/// log (best of `repeats` each; the runs without the log are shared, all interleaved so a
/// change in the machine's load hits every row alike), and real-time runs of
/// `realtime_arms` for `realtime_secs` (one without the log, one per compression).
pub fn log(o: &LogBenchOptions, progress: &mut dyn FnMut(&str)) -> anyhow::Result<Vec<LogRow>> {
    let LogBenchOptions {
        arms,
        ticks,
        repeats,
        realtime_arms,
        realtime_secs,
        ref compressions,
        ref exe,
        ref dir,
    } = *o;
    let lock = Mode::LockStep {
        timeout: Duration::from_secs(10),
    };
    let path = dir.join("bench-log.mcap");
    let run = |log: Option<LogCompression>| {
        run_logged(
            arms,
            ticks as f64 * 1e-3,
            WaitStrategy::Hybrid,
            lock,
            exe,
            log.map(|c| (path.as_path(), c)),
        )
    };
    let mut best = 0.0_f64;
    let mut best_logged = vec![(0.0_f64, None); compressions.len()];
    for _ in 0..repeats.max(1) {
        best = best.max(run(None)?.0.ticks_per_s);
        for (c, slot) in compressions.iter().zip(&mut best_logged) {
            let (rt, f) = run(Some(*c))?;
            if rt.ticks_per_s > slot.0 {
                *slot = (rt.ticks_per_s, f);
            }
        }
    }
    let mut rows = Vec::new();
    for (c, (logged, fig)) in compressions.iter().zip(best_logged) {
        let f = fig.ok_or_else(|| anyhow!("no log written"))?;
        let wall = f.arm_ticks as f64 / arms as f64 / logged;
        let row = LogRow {
            compression: c.name().into(),
            arms,
            mode: "lock-step".into(),
            ticks_per_s: [best, logged],
            overhead_pct: (best / logged - 1.0) * 100.0,
            misses: [0, 0],
            misses_in_world_stalls: [0, 0],
            bytes_per_arm_tick: f.bytes as f64 / f.arm_ticks as f64,
            messages_per_s: f.messages as f64 / wall,
            messages: f.messages,
        };
        progress(&format!(
            "lock-step {arms} arms, {}: {:.0} ticks/s without the log, {:.0} with ({:+.1} %); {:.0} B per arm-tick; {:.0} messages/s",
            row.compression,
            row.ticks_per_s[0],
            row.ticks_per_s[1],
            row.overhead_pct,
            row.bytes_per_arm_tick,
            row.messages_per_s
        ));
        rows.push(row);
    }
    if realtime_secs > 0.0 {
        let rt_mode = Mode::RealTime {
            rate_hz: 1000.0,
            hold_last: 3,
            hang_timeout: Duration::from_millis(500),
        };
        let run = |log: Option<LogCompression>| {
            run_logged(
                realtime_arms,
                realtime_secs,
                WaitStrategy::Yield,
                rt_mode,
                exe,
                log.map(|c| (path.as_path(), c)),
            )
        };
        let misses = |r: &RuntimeStats| r.arms.iter().map(|a| a.misses).sum::<u64>();
        let stalls =
            |r: &RuntimeStats| r.arms.iter().map(|a| a.misses_in_world_stalls).sum::<u64>();
        let (plain, _) = run(None)?;
        for c in compressions {
            let (logged, f) = run(Some(*c))?;
            let f = f.ok_or_else(|| anyhow!("no log written"))?;
            let row = LogRow {
                compression: c.name().into(),
                arms: realtime_arms,
                mode: "realtime".into(),
                ticks_per_s: [plain.ticks_per_s, logged.ticks_per_s],
                overhead_pct: 0.0,
                misses: [misses(&plain), misses(&logged)],
                misses_in_world_stalls: [stalls(&plain), stalls(&logged)],
                bytes_per_arm_tick: f.bytes as f64 / f.arm_ticks as f64,
                messages_per_s: f.messages as f64 / logged.wall_s,
                messages: f.messages,
            };
            progress(&format!(
                "realtime 1 kHz {realtime_arms} arms, {realtime_secs} s, {}: misses {} without the log ({} in world stalls), {} with ({} in world stalls)",
                row.compression,
                row.misses[0],
                row.misses_in_world_stalls[0],
                row.misses[1],
                row.misses_in_world_stalls[1]
            ));
            rows.push(row);
        }
    }
    Ok(rows)
}

/// The machine's load when the bench ended (figures from a loaded machine are upper bounds).
fn load_note() -> String {
    let cores = std::thread::available_parallelism().map_or(0, usize::from);
    match std::fs::read_to_string("/proc/loadavg") {
        Ok(l) => format!(
            "{cores} cores, load average {} at the end",
            l.split_whitespace().take(3).collect::<Vec<_>>().join(" ")
        ),
        Err(_) => format!("{cores} cores"),
    }
}

/// The rows as docs/performance.md's log-cost table (Markdown): one line per compression.
pub fn log_table(rows: &[LogRow], o: &LogBenchOptions) -> String {
    let mut t = format!(
        "| compression | bytes per arm-tick | messages/s | lock-step {} arms, ticks/s without / with the log | overhead (target ≤ 25 %) | real time 1 kHz, {} arms, {} s: misses without / with |\n| --- | --- | --- | --- | --- | --- |\n",
        o.arms, o.realtime_arms, o.realtime_secs
    );
    for r in rows.iter().filter(|r| r.mode == "lock-step") {
        let rt = rows
            .iter()
            .find(|x| x.mode == "realtime" && x.compression == r.compression)
            .map_or_else(
                || "not measured".to_owned(),
                |x| format!("{} / {}", x.misses[0], x.misses[1]),
            );
        let _ = writeln!(
            t,
            "| {} | {:.0} B | {:.0} k | {:.1} k / {:.1} k | {:+.0} % | {rt} |",
            r.compression,
            r.bytes_per_arm_tick,
            r.messages_per_s / 1e3,
            r.ticks_per_s[0] / 1e3,
            r.ticks_per_s[1] / 1e3,
            r.overhead_pct
        );
    }
    t
}

/// Runs the measurements; `progress` is told each finished row.
pub fn ipc(opts: &IpcBenchOptions, progress: &mut dyn FnMut(&str)) -> anyhow::Result<IpcBench> {
    let mut lock_step = Vec::new();
    for &n in &opts.arms {
        for &wait in &opts.waits {
            let ticks = if wait == WaitStrategy::Poll {
                (opts.ticks / 20).max(1000)
            } else {
                opts.ticks
            };
            let mode = Mode::LockStep {
                timeout: Duration::from_secs(10),
            };
            let rt = run_cell(n, ticks.max(1000) as f64 * 1e-3, wait, mode, &opts.exe)?;
            let a0 = &rt.arms[0].latency;
            let row = LockStepRow {
                arms: n,
                wait: wait.name().into(),
                ticks: rt.ticks,
                ticks_per_s: rt.ticks_per_s,
                round_trip_p50_us: a0.p50_us,
                round_trip_p99_us: a0.p99_us,
            };
            progress(&format!(
                "lock-step {n} arm(s) {:<6} {:>9.0} ticks/s, round trip p50 {:.0} µs p99 {:.0} µs",
                row.wait, row.ticks_per_s, row.round_trip_p50_us, row.round_trip_p99_us
            ));
            lock_step.push(row);
        }
    }
    let mut realtime = Vec::new();
    if opts.realtime_secs > 0.0 {
        for (n, wait) in opts
            .realtime_arms
            .iter()
            .flat_map(|&n| opts.realtime_waits.iter().map(move |&w| (n, w)))
        {
            // Only a real hang ends a bench run: a loaded machine stalls arms for seconds.
            let mode = Mode::RealTime {
                rate_hz: 1000.0,
                hold_last: 3,
                hang_timeout: Duration::from_secs(10),
            };
            let rt = match run_cell(n, opts.realtime_secs, wait, mode, &opts.exe) {
                Ok(rt) => rt,
                Err(e) => {
                    progress(&format!(
                        "realtime 1 kHz {n} arm(s) {}: failed: {e}",
                        wait.name()
                    ));
                    continue;
                }
            };
            let mut p50s: Vec<f64> = rt.arms.iter().map(|a| a.latency.p50_us).collect();
            p50s.sort_by(f64::total_cmp);
            let row = RealTimeRow {
                arms: n,
                wait: wait.name().into(),
                rate_hz: 1000.0,
                seconds: rt.wall_s,
                ticks: rt.ticks,
                misses: rt.arms.iter().map(|a| a.misses).sum(),
                misses_in_world_stalls: rt.arms.iter().map(|a| a.misses_in_world_stalls).sum(),
                world_stalls: rt.world_stalls,
                world_lateness_max_us: rt.world_lateness.max_us,
                latency_p50_us: p50s[p50s.len() / 2],
                latency_p99_us: rt.arms.iter().map(|a| a.latency.p99_us).fold(0.0, f64::max),
                latency_max_us: rt.arms.iter().map(|a| a.latency.max_us).fold(0.0, f64::max),
                scheduling: rt.scheduling.clone(),
            };
            progress(&format!(
                "realtime 1 kHz {n} arm(s) {}: {} ticks in {:.1} s, {} misses ({} in world stalls), latency p50 {:.0} µs p99 {:.0} µs max {:.0} µs; world stalls {}, max lateness {:.0} µs",
                row.wait,
                row.ticks,
                row.seconds,
                row.misses,
                row.misses_in_world_stalls,
                row.latency_p50_us,
                row.latency_p99_us,
                row.latency_max_us,
                row.world_stalls,
                row.world_lateness_max_us
            ));
            realtime.push(row);
        }
    }
    Ok(IpcBench {
        cores: kairos_runtime::cores(),
        lock_step,
        realtime,
    })
}

/// `kairos bench …`.
pub fn command(what: BenchWhat) -> Result<(), Failure> {
    match what {
        BenchWhat::Ipc(args) => bench_ipc(args),
        BenchWhat::Log {
            arms,
            ticks,
            repeats,
            realtime_arms,
            realtime_secs,
            dir,
            compression,
        } => {
            if arms == 0 || arms > 16 || realtime_arms == 0 || realtime_arms > 16 || ticks < 1000 {
                return Err(Failure::input("--arms 1 to 16, --ticks at least 1000"));
            }
            if compression.is_empty() {
                return Err(Failure::input("--compression: give at least one"));
            }
            let opts = LogBenchOptions {
                arms,
                ticks,
                repeats,
                realtime_arms,
                realtime_secs,
                compressions: compression.into_iter().map(Into::into).collect(),
                exe: kairos_exe()?,
                dir,
            };
            let rows = log(&opts, &mut |l| outln!("{l}"))
                .map_err(|e| Failure::run(format!("bench log: {e}")))?;
            outln!(
                "\n(best of {repeats} lock-step runs of {ticks} ticks each; {})\n",
                load_note()
            );
            print!("{}", log_table(&rows, &opts));
            Ok(())
        }
    }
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
    let waits: Vec<WaitStrategy> = wait.into_iter().map(Into::into).collect();
    if arms.iter().chain(&realtime_arms).any(|&n| n == 0 || n > 16) {
        return Err(Failure::input("--arms, --realtime-arms: 1 to 16 arms"));
    }
    if ticks == 0 || !(realtime_secs >= 0.0 && realtime_secs.is_finite()) {
        return Err(Failure::input(
            "--ticks must be positive, --realtime-secs finite and not negative",
        ));
    }
    let exe = kairos_exe()?;
    let opts = IpcBenchOptions {
        arms,
        waits,
        ticks,
        realtime_arms,
        realtime_secs,
        realtime_waits: realtime_wait.into_iter().map(Into::into).collect(),
        exe,
    };
    let result = ipc(&opts, &mut |line| outln!("{line}"))
        .map_err(|e| Failure::run(format!("bench ipc: {e}")))?;
    print!("\n{}", result.markdown());
    if let Some(p) = json {
        let text = serde_json::to_string_pretty(&result)
            .map_err(|e| Failure::run(format!("bench: {e}")))?;
        write_file("bench", &p, &(text + "\n"))?;
    }
    Ok(())
}
