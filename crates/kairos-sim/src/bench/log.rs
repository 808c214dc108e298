//! `kairos bench log`: what the run log costs — lock-step wall time with and without it,
//! real-time misses with and without it, bytes and messages — per chunk compression.

use super::{BenchError, run_logged};
use kairos_log::LogCompression;
use kairos_runtime::{Mode, RuntimeStats, WaitStrategy};
use serde::Serialize;
use std::fmt::Write;
use std::path::PathBuf;
use std::time::Duration;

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
///
/// # Errors
/// The first failed run: [`BenchError::Scenario`], [`BenchError::Run`],
/// [`BenchError::Stopped`], [`BenchError::NoRuntime`]; with the log also its
/// [`BenchError::LogStart`], [`LogWrite`](BenchError::LogWrite),
/// [`LogOpen`](BenchError::LogOpen), [`Io`](BenchError::Io) or [`NoLog`](BenchError::NoLog).
pub fn log(o: &LogBenchOptions, progress: &mut dyn FnMut(&str)) -> Result<Vec<LogRow>, BenchError> {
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
            &super::Link::SharedMemory,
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
        let f = fig.ok_or(BenchError::NoLog)?;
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
                &super::Link::SharedMemory,
            )
        };
        let misses = |r: &RuntimeStats| r.arms.iter().map(|a| a.misses).sum::<u64>();
        let stalls =
            |r: &RuntimeStats| r.arms.iter().map(|a| a.misses_in_world_stalls).sum::<u64>();
        let (plain, _) = run(None)?;
        for c in compressions {
            let (logged, f) = run(Some(*c))?;
            let f = f.ok_or(BenchError::NoLog)?;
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
pub fn load_note() -> String {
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
