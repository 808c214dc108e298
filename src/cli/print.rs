//! What `kairos` prints: the schedule, the run summary, a log inspection.

use kairos_scenario::Scenario;
use kairos_sim::Summary;
use kairos_sim::runlog::Inspection;
use std::path::Path;

pub fn schedule(s: &Scenario, sch: &kairos_schedule::Schedule) {
    outln!("schedule of {}: margin {} m", s.name, s.margin);
    outln!(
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
            outln!(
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
    outln!(
        "  makespan {:.3} s; lower bound (no collisions) {:.3} s ({:.2}x); sequential {:.3} s ({:.2}x); predicted min clearance {:.4} m",
        sch.makespan,
        sch.lower_bound,
        sch.makespan / sch.lower_bound.max(f64::MIN_POSITIVE),
        sch.sequential_makespan,
        sch.makespan / sch.sequential_makespan.max(f64::MIN_POSITIVE),
        sch.predicted_min_clearance
    );
    if let Some(o) = &sch.optimize {
        outln!(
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
}

/// `kairos schedule --explain`: one line per task.
pub fn explain(p: &kairos_schedule::Problem, whys: &[Vec<kairos_schedule::explain::Why>]) {
    outln!("why each task is timed as it is:");
    for w in whys.iter().flatten() {
        outln!("  {}", w.line(p));
    }
}

pub fn summary(s: &Summary) {
    outln!(
        "{}: {} ticks of {} s ({} coupling)",
        s.scenario,
        s.ticks,
        s.dt,
        s.coupling.name()
    );
    for arm in &s.arms {
        outln!("arm {}", arm.name);
        outln!(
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
            outln!(
                "  {:>4} {:>16} {:>8.3} {:>8.3} {:>8.3} {:>12} {:>10} {:>5.3}@{:<5.3} {:>12.3e} {:>10} {:>10}",
                k + 1,
                format!("({:.3}, {:.3})", t.goal[0], t.goal[1]),
                t.start,
                t.t_f,
                t.arrival,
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
                outln!(
                    "  task {} did not arrive: the run ended before its arrival at {:.3} s, {left:.3e} m from its goal",
                    k + 1,
                    t.arrival
                );
            }
        }
        let q: Vec<String> = arm.final_q.iter().map(|v| format!("{v:.6}")).collect();
        outln!("  final q = [{}] rad", q.join(", "));
    }
    if let Some(rt) = &s.runtime {
        outln!(
            "runtime: {} ({} wait, {}), {:.0} ticks/s; world stalls {}, world wake-up lateness max {:.0} µs",
            rt.mode.name(),
            rt.wait,
            rt.scheduling,
            rt.ticks_per_s,
            rt.world_stalls,
            rt.world_lateness.max_us
        );
        for a in &rt.arms {
            outln!(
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
        outln!("missed the arrival tolerance: {m}");
    }
    for v in &s.violations {
        outln!("limit violated: {v}");
    }
    for f in &s.shortfalls {
        outln!(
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
        outln!("clearance (measured every tick)");
        for c in &s.clearance {
            outln!(
                "  {:<28} min {:>9.4} m at {:>7.3} s, {} tick(s) in contact",
                c.pair,
                c.min,
                c.time,
                c.contacts
            );
        }
    }
}

/// A log inspection as text.
pub fn inspection(path: &Path, ins: &Inspection) {
    let i = &ins.info;
    outln!("{}", path.display());
    outln!(
        "  duration {:.3} s, {} messages, {} chunks ({}), {} bytes",
        i.duration_s,
        i.messages,
        i.chunks,
        i.compression,
        i.file_bytes
    );
    outln!("  channels:");
    for c in &i.channels {
        outln!(
            "    {:<28} {:>9} msgs {:>9.1} Hz  {} ({})",
            c.topic,
            c.messages,
            c.rate_hz,
            c.schema,
            c.message_encoding
        );
    }
    outln!("  attachments:");
    for a in &i.attachments {
        outln!("    {:<28} {:>9} bytes  {}", a.name, a.size, a.media_type);
    }
    outln!("  metadata:");
    for (name, m) in &i.metadata {
        let keys: Vec<String> = m
            .iter()
            .filter(|(k, _)| k.as_str() != "summary")
            .map(|(k, v)| format!("{k}={v}"))
            .collect();
        outln!("    {name}: {}", keys.join(", "));
    }
    outln!(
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
        outln!(
            "    GAPS (records missing, e.g. chunks dropped by recovery; figures from the ticks present): {}",
            gaps.join(", ")
        );
    }
    for arm in &ins.physics.arms {
        for (k, t) in arm.tasks.iter().enumerate() {
            outln!(
                "    {:<10} task {:>2}: arrival {:>8.3} s, error {:>10} m, max |qd| after {:>10.3e} rad/s",
                arm.name,
                k + 1,
                t.arrival,
                error_cell(t.arrival_error),
                t.max_joint_speed_after
            );
        }
    }
    for c in &ins.physics.clearance {
        outln!(
            "    {:<28} min clearance {:>9.4} m at {:>7.3} s, {} tick(s) in contact",
            c.pair,
            c.min,
            c.time,
            c.contacts
        );
    }
    for v in &ins.physics.violations {
        outln!("    limit violated: {v}");
    }
    match ins.matches_run_summary {
        Some(true) => outln!("  matches the run's own summary: yes"),
        Some(false) => outln!("  matches the run's own summary: NO"),
        None if kairos_files::in_use(path) => {
            outln!("  no run summary in the log yet (unfinished: a run is still writing it)")
        }
        None => outln!(
            "  no run summary in the log (unfinished: its writer stopped before finishing it)"
        ),
    }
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
