//! `kairos bench ipc`: the runtime's lock-step throughput and round trip per wait
//! strategy, and its real-time misses and tick latency, as rows and markdown tables.

use super::{BenchError, Link, run_cell};
use kairos_runtime::{Mode, WaitStrategy};
use serde::Serialize;
use std::fmt::Write;
use std::path::PathBuf;
use std::time::Duration;

/// One lock-step measurement.
#[derive(Debug, Clone, Serialize)]
pub struct LockStepRow {
    /// The transport ([`Link::name`]).
    pub transport: String,
    /// Arms (processes besides the world).
    pub arms: usize,
    /// Wait strategy.
    pub wait: String,
    /// Ticks run.
    pub ticks: u64,
    /// Ticks per second of wall time.
    pub ticks_per_s: f64,
    /// Round trip of arm 0: median \[µs\].
    pub round_trip_p50_us: f64,
    /// Round trip of arm 0: 99th percentile \[µs\].
    pub round_trip_p99_us: f64,
}

/// One real-time measurement.
#[derive(Debug, Clone, Serialize)]
pub struct RealTimeRow {
    /// The transport ([`Link::name`]).
    pub transport: String,
    /// Arms.
    pub arms: usize,
    /// Wait strategy.
    pub wait: String,
    /// Rate \[Hz\].
    pub rate_hz: f64,
    /// Wall time \[s\].
    pub seconds: f64,
    /// Ticks.
    pub ticks: u64,
    /// Misses over all arms.
    pub misses: u64,
    /// Of those, in ticks where the world itself woke more than a period late.
    pub misses_in_world_stalls: u64,
    /// Ticks where the world woke more than a period late.
    pub world_stalls: u64,
    /// The world's largest wake-up lateness \[µs\] (a machine stall shows here).
    pub world_lateness_max_us: f64,
    /// Tick latency (state sent → command in), median over arms' medians \[µs\].
    pub latency_p50_us: f64,
    /// Largest 99th percentile over arms \[µs\].
    pub latency_p99_us: f64,
    /// Largest latency \[µs\].
    pub latency_max_us: f64,
    /// The world's scheduling class (`RuntimeStats::scheduling`).
    pub scheduling: String,
}

/// A real-time measurement that did not finish: a rate the machine or the link could not
/// hold stops its run ("real time cannot keep up"), and that is a result too.
#[derive(Debug, Clone, Serialize)]
pub struct RealTimeFailure {
    /// The transport ([`Link::name`]).
    pub transport: String,
    /// Arms.
    pub arms: usize,
    /// Wait strategy.
    pub wait: String,
    /// Rate \[Hz\].
    pub rate_hz: f64,
    /// Why the run ended, as the run said it.
    pub reason: String,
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
    /// Real-time measurements whose run stopped before its end, in the order asked.
    pub realtime_failed: Vec<RealTimeFailure>,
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
                "Lock-step, {} cores:\n\n| transport | arms | wait | ticks/s | round trip p50 / p99 |\n| --- | --- | --- | --- | --- |",
                self.cores
            );
            for r in &self.lock_step {
                let _ = writeln!(
                    t,
                    "| {} | {} | `{}` | {} | {:.0} / {:.0} µs |",
                    r.transport,
                    r.arms,
                    r.wait,
                    rate(r.ticks_per_s),
                    r.round_trip_p50_us,
                    r.round_trip_p99_us
                );
            }
            t.push('\n');
        }
        for f in &self.realtime_failed {
            let _ = writeln!(
                t,
                "- not measured: {} at {} Hz, {} arm(s), `{}`: {}",
                f.transport, f.rate_hz, f.arms, f.wait, f.reason
            );
        }
        if !self.realtime_failed.is_empty() {
            t.push('\n');
        }
        if self.realtime.is_empty() {
            return t;
        }
        let secs = self.realtime[0].ticks.saturating_sub(1) as f64 / self.realtime[0].rate_hz;
        let _ = writeln!(
            t,
            "Real time, {secs:.0} s per run, {} cores:\n\n| transport | rate | arms | wait | misses | in world stalls | outside stalls | tick latency p50 / p99 / max | world stalls, max lateness | wall | scheduling |\n| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
            self.cores
        );
        for r in &self.realtime {
            let _ = writeln!(
                t,
                "| {} | {} Hz | {} | `{}` | {} of {} | {} | {} | {:.0} / {:.0} / {:.0} µs | {}, {:.1} ms | {:.1} s | {} |",
                r.transport,
                r.rate_hz,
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
        arms.sort_unstable();
        arms.dedup();
        // the strategies compared on the first transport at its first rate
        let (first, rate) = (&self.realtime[0].transport, self.realtime[0].rate_hz);
        for n in arms {
            let rows = self
                .realtime
                .iter()
                .filter(|r| r.arms == n && &r.transport == first && r.rate_hz == rate);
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
    /// The transports, each measured in full (in this order, one run after the other).
    pub links: Vec<Link>,
    /// Real-time rates \[Hz\].
    pub realtime_rates: Vec<f64>,
}

/// Runs the measurements; `progress` is told each finished row.
///
/// # Errors
/// The first failed lock-step run: [`BenchError::Scenario`], [`BenchError::Run`],
/// [`BenchError::Stopped`] or [`BenchError::NoRuntime`] (a failed real-time run is a
/// [`RealTimeFailure`] of the result, and told to `progress`).
pub fn ipc(opts: &IpcBenchOptions, progress: &mut dyn FnMut(&str)) -> Result<IpcBench, BenchError> {
    let mut lock_step = Vec::new();
    for link in &opts.links {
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
                let rt = run_cell(
                    n,
                    ticks.max(1000) as f64 * 1e-3,
                    wait,
                    mode,
                    &opts.exe,
                    link,
                )?;
                let a0 = &rt.arms[0].latency;
                let row = LockStepRow {
                    transport: link.name(),
                    arms: n,
                    wait: wait.name().into(),
                    ticks: rt.ticks,
                    ticks_per_s: rt.ticks_per_s,
                    round_trip_p50_us: a0.p50_us,
                    round_trip_p99_us: a0.p99_us,
                };
                progress(&format!(
                    "lock-step {} {n} arm(s) {:<6} {:>9.0} ticks/s, round trip p50 {:.0} µs p99 {:.0} µs",
                    row.transport,
                    row.wait,
                    row.ticks_per_s,
                    row.round_trip_p50_us,
                    row.round_trip_p99_us
                ));
                lock_step.push(row);
            }
        }
    }
    let mut realtime = Vec::new();
    let mut realtime_failed = Vec::new();
    if opts.realtime_secs > 0.0 {
        for (link, rate, n, wait) in opts.links.iter().flat_map(|l| {
            opts.realtime_rates.iter().flat_map(move |&r| {
                opts.realtime_arms
                    .iter()
                    .flat_map(move |&n| opts.realtime_waits.iter().map(move |&w| (l, r, n, w)))
            })
        }) {
            // Only a real hang ends a bench run: a loaded machine stalls arms for seconds.
            let mode = Mode::RealTime {
                rate_hz: rate,
                hold_last: 3,
                hang_timeout: Duration::from_secs(10),
            };
            // the cell's simulated time for `realtime_secs` of wall time at `rate`
            let sim_secs = opts.realtime_secs * rate * 1e-3;
            let rt = match run_cell(n, sim_secs.max(1.0), wait, mode, &opts.exe, link) {
                Ok(rt) => rt,
                Err(e) => {
                    progress(&format!(
                        "realtime {} {rate} Hz {n} arm(s) {}: failed: {e}",
                        link.name(),
                        wait.name()
                    ));
                    realtime_failed.push(RealTimeFailure {
                        transport: link.name(),
                        arms: n,
                        wait: wait.name().into(),
                        rate_hz: rate,
                        reason: e.to_string(),
                    });
                    continue;
                }
            };
            let mut p50s: Vec<f64> = rt.arms.iter().map(|a| a.latency.p50_us).collect();
            p50s.sort_by(f64::total_cmp);
            let row = RealTimeRow {
                transport: link.name(),
                arms: n,
                wait: wait.name().into(),
                rate_hz: rate,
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
                "realtime {} {} Hz {n} arm(s) {}: {} ticks in {:.1} s, {} misses ({} in world stalls), latency p50 {:.0} µs p99 {:.0} µs max {:.0} µs; world stalls {}, max lateness {:.0} µs",
                row.transport,
                row.rate_hz,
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
        realtime_failed,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::run::Stop;

    #[test]
    fn a_real_time_measurement_that_stopped_is_listed_with_its_reason() {
        let bench = IpcBench {
            cores: 2,
            lock_step: Vec::new(),
            realtime: Vec::new(),
            realtime_failed: vec![RealTimeFailure {
                transport: "zenoh".into(),
                arms: 4,
                wait: "block".into(),
                rate_hz: 1000.0,
                reason: "bench run stopped: real time cannot keep up: at tick 250".into(),
            }],
        };
        let md = bench.markdown();
        assert!(
            md.contains(
                "- not measured: zenoh at 1000 Hz, 4 arm(s), `block`: bench run stopped: real time cannot keep up: at tick 250"
            ),
            "{md}"
        );
        let json = serde_json::to_value(&bench).unwrap();
        assert_eq!(json["realtime_failed"][0]["rate_hz"], 1000.0);
    }

    #[test]
    fn a_stopped_bench_run_says_why_in_words() {
        let e = BenchError::Stopped(Stop::Behind("at tick 9".into()));
        assert_eq!(
            e.to_string(),
            "bench run stopped: real time cannot keep up: at tick 9"
        );
    }
}
