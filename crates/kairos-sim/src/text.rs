//! The tables `kairos` prints, as text: a schedule, the reasons behind its timing, a run
//! summary, a log inspection. Library code, so a program that runs cells prints what the
//! command line prints.

use crate::Summary;
use crate::runlog::Inspection;
use kairos_scenario::Scenario;
use std::fmt::Write;
use std::path::Path;

/// `writeln!` into a `String` (which cannot fail).
macro_rules! wl {
    ($out:expr, $($arg:tt)*) => {{
        let _ = writeln!($out, $($arg)*);
    }};
}

/// The schedule as `kairos schedule` and `kairos run` print it: one line per task, then
/// the makespan against its bounds (and the optimiser's record).
pub fn schedule(s: &Scenario, sch: &kairos_schedule::Schedule) -> String {
    let mut out = String::new();
    wl!(out, "schedule of {}: margin {} m", s.name, s.margin);
    wl!(
        out,
        "  {:<12} {:>4} {:>16} {:>8} {:>8} {:>8} {:>10} {:>12}",
        "arm",
        "task",
        "goal [m]",
        "start",
        "t_f",
        "arrival",
        "min t_f",
        "clearance"
    );
    for (arm, times) in s.arms.iter().zip(&sch.tasks) {
        for (k, (t, spec)) in times.iter().zip(&arm.tasks).enumerate() {
            wl!(
                out,
                "  {:<12} {:>4} {:>16} {:>8.3} {:>8.3} {:>8.3} {:>10.3} {:>12.4}",
                arm.name,
                k + 1,
                format!("({:.3}, {:.3})", spec.goal.x, spec.goal.y),
                t.timing.start,
                t.timing.t_f,
                t.timing.arrival,
                t.min_t_f,
                t.predicted_clearance
            );
        }
    }
    wl!(
        out,
        "  makespan {:.3} s; lower bound (no collisions) {:.3} s ({:.2}x); sequential {:.3} s ({:.2}x); predicted min clearance {:.4} m",
        sch.figures.makespan,
        sch.figures.lower_bound,
        sch.figures.makespan / sch.figures.lower_bound.max(f64::MIN_POSITIVE),
        sch.figures.sequential_makespan,
        sch.figures.makespan / sch.figures.sequential_makespan.max(f64::MIN_POSITIVE),
        sch.figures.predicted_min_clearance
    );
    if let Some(o) = &sch.optimize {
        wl!(
            out,
            "  optimiser: makespan {:.3} s (greedy {:.3} s); lower bound with collisions {:.3} s, gap {:.2} %, {}{}; {} nodes over {} zones in {:.2} s",
            o.makespan,
            o.greedy_makespan,
            o.lower_bound,
            100.0 * o.gap,
            if o.proven {
                "proven optimal"
            } else {
                "not proven optimal"
            },
            if o.stopped {
                " (stopped at the time limit)"
            } else {
                ""
            },
            o.nodes,
            o.zones,
            o.seconds
        );
    }
    out
}

/// `kairos schedule --explain`: one line per task.
pub fn explain(
    p: &kairos_schedule::Problem,
    whys: &[Vec<kairos_schedule::explain::Why>],
) -> String {
    let mut out = String::new();
    wl!(out, "why each task is timed as it is:");
    for w in whys.iter().flatten() {
        wl!(out, "  {}", w.line(p));
    }
    out
}

/// A run summary as `kairos run` prints it: per arm its tasks, then the runtime's figures,
/// the misses, violations, shortfalls and clearances.
pub fn summary(s: &Summary) -> String {
    let mut out = String::new();
    wl!(
        out,
        "{}: {} ticks of {} s ({} coupling)",
        s.scenario,
        s.ticks,
        s.dt,
        s.coupling.name()
    );
    for arm in &s.arms {
        wl!(out, "arm {}", arm.name);
        wl!(
            out,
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
            wl!(
                out,
                "  {:>4} {:>16} {:>8.3} {:>8.3} {:>8.3} {:>12} {:>10} {:>5.3}@{:<5.3} {:>12.3e} {:>10} {:>10}",
                k + 1,
                format!("({:.3}, {:.3})", t.goal[0], t.goal[1]),
                t.timing.start,
                t.timing.t_f,
                t.timing.arrival,
                error_cell(t.arrival_error),
                within,
                t.peak_speed,
                t.peak_speed_time,
                t.max_joint_speed_after,
                figure_cell(t.subtask_start, 4),
                figure_cell(t.subtask_end, 4)
            );
        }
        for (k, t) in arm.tasks.iter().enumerate() {
            if let Some(left) = t.distance_left {
                wl!(
                    out,
                    "  task {} did not arrive: the run ended before its arrival at {:.3} s, {left:.3e} m from its goal",
                    k + 1,
                    t.timing.arrival
                );
            }
        }
        let q: Vec<String> = arm.final_q.iter().map(|v| format!("{v:.6}")).collect();
        wl!(out, "  final q = [{}] rad", q.join(", "));
    }
    if let Some(rt) = &s.runtime {
        wl!(
            out,
            "runtime: {} ({} wait, {}), {:.0} ticks/s; world stalls {}, world wake-up lateness max {:.0} µs",
            rt.mode.name(),
            rt.wait,
            rt.scheduling,
            rt.ticks_per_s,
            rt.world_stalls,
            rt.world_lateness.max_us
        );
        for a in &rt.arms {
            wl!(
                out,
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
    for m in s.misses() {
        wl!(out, "missed the arrival tolerance: {m}");
    }
    for v in &s.violations {
        wl!(out, "limit violated: {v}");
    }
    for f in &s.shortfalls {
        wl!(
            out,
            "certificate not held on this plant: {} {}: measured {:.4}, certified {:.4}{}",
            f.kind,
            f.what,
            f.measured,
            f.limit,
            f.time
                .map_or_else(String::new, |t| format!(" (at {t:.3} s)"))
        );
    }
    if !s.clearance.is_empty() {
        wl!(out, "clearance (measured every tick)");
        for c in &s.clearance {
            wl!(
                out,
                "  {:<28} min {:>9.4} m at {:>7.3} s, {} tick(s) in contact",
                c.pair,
                c.min,
                c.time,
                c.contacts
            );
        }
    }
    out
}

/// A log inspection (`kairos inspect`): its channels, attachments, metadata and the
/// physics recomputed from it.
pub fn inspection(path: &Path, ins: &Inspection) -> String {
    let mut out = String::new();
    let i = &ins.info;
    wl!(out, "{}", path.display());
    wl!(
        out,
        "  duration {:.3} s, {} messages, {} chunks ({}), {} bytes",
        i.duration_s,
        i.messages,
        i.chunks,
        i.compression,
        i.file_bytes
    );
    wl!(out, "  channels:");
    for c in &i.channels {
        wl!(
            out,
            "    {:<28} {:>9} msgs {:>9.1} Hz  {} ({})",
            c.topic,
            c.messages,
            c.rate_hz,
            c.schema,
            c.message_encoding
        );
    }
    wl!(out, "  attachments:");
    for a in &i.attachments {
        wl!(
            out,
            "    {:<28} {:>9} bytes  {}",
            a.name,
            a.size,
            a.media_type
        );
    }
    wl!(out, "  metadata:");
    for (name, m) in &i.metadata {
        let keys: Vec<String> = m
            .iter()
            .filter(|(k, _)| k.as_str() != "summary")
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        wl!(out, "    {name}: {}", keys.join(", "));
    }
    wl!(
        out,
        "  physics recomputed from the log ({} ticks):",
        ins.physics.ticks
    );
    if !ins.physics.gaps.is_empty() {
        let gaps: Vec<String> = ins
            .physics
            .gaps
            .iter()
            .map(|g| {
                format!(
                    "ticks {}..={} ({:.3}..{:.3} s)",
                    g.first_tick, g.last_tick, g.from_s, g.to_s
                )
            })
            .collect();
        wl!(
            out,
            "    GAPS (records missing, e.g. chunks dropped by recovery; figures from the ticks present): {}",
            gaps.join(", ")
        );
    }
    for arm in &ins.physics.arms {
        for (k, t) in arm.tasks.iter().enumerate() {
            wl!(
                out,
                "    {:<10} task {:>2}: arrival {:>8.3} s, error {:>10} m, max |qd| after {:>10.3e} rad/s",
                arm.name,
                k + 1,
                t.timing.arrival,
                error_cell(t.arrival_error),
                t.max_joint_speed_after
            );
        }
    }
    for c in &ins.physics.clearance {
        wl!(
            out,
            "    {:<28} min clearance {:>9.4} m at {:>7.3} s, {} tick(s) in contact",
            c.pair,
            c.min,
            c.time,
            c.contacts
        );
    }
    for v in &ins.physics.violations {
        wl!(out, "    limit violated: {v}");
    }
    match ins.matches_run_summary {
        Some(true) => wl!(out, "  matches the run's own summary: yes"),
        Some(false) => wl!(out, "  matches the run's own summary: NO"),
        None if kairos_files::in_use(path) => {
            wl!(
                out,
                "  no run summary in the log yet (unfinished: a run is still writing it)"
            )
        }
        None => wl!(
            out,
            "  no run summary in the log (unfinished: its writer stopped before finishing it)"
        ),
    }
    out
}

/// An arrival error, or "not arrived" for one never sampled (NaN in memory).
fn error_cell(e: f64) -> String {
    if e.is_finite() {
        format!("{e:.3e}")
    } else {
        "not arrived".to_owned()
    }
}

/// A figure with `digits` decimals, or "-" for one the run never reached (NaN in memory).
fn figure_cell(v: f64, digits: usize) -> String {
    if v.is_finite() {
        format!("{v:.digits$}")
    } else {
        "-".to_owned()
    }
}
