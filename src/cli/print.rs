//! What `kairos` prints: the schedule, the run summary, a log inspection.

use kairos_scenario::Scenario;
use kairos_sim::Summary;
use kairos_sim::runlog::Inspection;
use std::path::Path;

pub fn schedule(s: &Scenario, sch: &kairos_schedule::Schedule) {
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

pub fn summary(s: &Summary) {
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
            "runtime: {} ({} wait, {}), {:.0} ticks/s; world stalls {}, world wake-up lateness max {:.0} µs",
            rt.mode,
            rt.wait,
            rt.scheduling,
            rt.ticks_per_s,
            rt.world_stalls,
            rt.world_lateness.max_us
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
    for f in &s.shortfalls {
        println!(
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
        println!("clearance (measured every tick)");
        for c in &s.clearance {
            println!(
                "  {:<28} min {:>9.4} m at {:>7.3} s, {} tick(s) in contact",
                c.pair, c.min, c.time, c.contacts
            );
        }
    }
}

/// A log inspection as text.
pub fn inspection(path: &Path, ins: &Inspection) {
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
}
