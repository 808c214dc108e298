//! Online re-timing latency (issue 13): a warp-only re-time of the four-arm cell (a late
//! start of one member of the "pass" sync group: its partner is warped mid-motion, the
//! tasks after them shift, every pair re-certified) and a re-plan after a pause (a new
//! path from the stopped arm's posture, its minimal duration, the same propagation and
//! certification). Targets: warp-only p99 ≤ 1 ms (one control period at 1 kHz), re-plan
//! ≤ 10 ms. Also the re-time of a hold of unknown length (an arm the runtime holds), which
//! must fit between two ticks like a warp, and an on-path pause (issue 21: the stop's
//! braking rate from the torque limits by bisection, then the same propagation and
//! certification; target p99 ≤ 1 ms).
//!
//! `cargo bench --bench retime` (criterion, then p50 / p99 / max of 300 timed calls each)
#![allow(clippy::expect_used, clippy::unwrap_used)]

use criterion::{Criterion, criterion_group};
use kairos_control::Controller;
use kairos_scenario::Scenario;
use kairos_schedule::online::{self, Cause, Plan};
use kairos_schedule::{Path, Problem, TORQUE_RESERVE, cap_limited, min_duration};
use std::hint::black_box;
use std::sync::Arc;
use std::time::Instant;

struct Cell {
    s: Scenario,
    problem: Problem,
    plan: Plan,
}

fn cell() -> Cell {
    let path = kairos_test_support::scenario_path("cell/four-arms.toml");
    let s = Scenario::load(&path).expect("four-arms");
    let resolved = kairos_sim::resolve(&s).expect("schedule");
    let problem = kairos_sim::timing::problem(&s).expect("tbg cell");
    let schedule = resolved.schedule.expect("scheduled");
    let plan = Plan::new(&problem, &resolved.timing.arms, &schedule);
    Cell { s, problem, plan }
}

/// The later-starting member of the "pass" sync (task 2 of a1 and a2) 0.3 s late, at its
/// scheduled start: its partner, already moving, is warped.
fn late(c: &Cell) -> (f64, Cause) {
    let arm = if c.plan.arms[0][1].timing.start >= c.plan.arms[1][1].timing.start {
        0
    } else {
        1
    };
    let now = c.plan.arms[arm][1].timing.start;
    let cause = Cause::LateStart {
        arm,
        task: 1,
        earliest: now + 0.3,
    };
    (now, cause)
}

/// a1 stopped mid-motion in its task 2 resumes at 1.6 s: its new path from where it is.
fn resume(c: &Cell) -> (f64, Cause) {
    let now = 1.6;
    let a = &c.s.arms[0];
    let Controller::Tbg(ctrl) = a.controller else {
        unreachable!("a tbg cell")
    };
    let line = c.plan.timeline(0);
    let q = line.posture(1.2);
    let path = Path::compute(&a.arm, &ctrl, &a.subtask, &q, a.tasks[1].goal).expect("path");
    let lim = a.tau_max.expect("limits") * (1.0 - TORQUE_RESERVE);
    let min_t_f = min_duration(&path, &lim)
        .expect("torque")
        .max(cap_limited(&ctrl));
    let cause = Cause::Resume {
        arm: 0,
        task: 1,
        path: Arc::new(path),
        min_t_f,
        residual: kairos_model::JVec::zeros(),
        rate: 10.0,
    };
    (now, cause)
}

/// a1 held by the runtime at 1.2 s, mid-motion in its task 2, for a time not known: assumed
/// to stand where it is for `HOLD_HORIZON` (its partner warped, the rest shifted, every
/// pair certified against a1 standing there).
fn held(c: &Cell) -> (f64, Plan, Cause) {
    let now = 1.2;
    let mut plan = c.plan.clone();
    plan.stand(0, Some(c.plan.timeline(0).posture(now)));
    let cause = Cause::Pause {
        arm: 0,
        resume: now + kairos_sim::retimer::HOLD_HORIZON,
    };
    (now, plan, cause)
}

/// a1 paused on its path at 1.2 s for 0.4 s, mid-motion in its task 2 (four-arms-pause):
/// its stop planned within its torque limits, the cell re-timed around it.
fn on_path(c: &Cell) -> online::Outcome {
    let now = 1.2;
    let sp = kairos_schedule::stop::plan_stop(&c.problem, &c.plan, 0, 1, now, Some(0.4))
        .expect("the stop fits");
    let cause = Cause::Stop {
        arm: 0,
        task: 1,
        change: sp.change,
    };
    online::retime(&c.problem, &c.plan, now, &cause)
}

fn replan(c: &Cell) -> online::Outcome {
    let (now, cause) = resume(c);
    online::retime(&c.problem, &c.plan, now, &cause)
}

fn benches(cr: &mut Criterion) {
    let c = cell();
    let (now, cause) = late(&c);
    let out = online::retime(&c.problem, &c.plan, now, &cause);
    assert!(
        out.changes
            .iter()
            .any(|(_, r)| matches!(r, kairos_control::Retime::Warp { .. }))
    );
    assert!(out.notes.is_empty(), "{:?}", out.notes);
    let mut g = cr.benchmark_group("retime");
    g.sample_size(30);
    g.bench_function("warp-only, 4-arm cell", |b| {
        b.iter(|| black_box(online::retime(&c.problem, &c.plan, now, &cause)))
    });
    g.bench_function("re-plan after a pause (new path), 4-arm cell", |b| {
        b.iter(|| black_box(replan(&c)))
    });
    let out = on_path(&c);
    assert!(out.notes.is_empty(), "{:?}", out.notes);
    g.bench_function(
        "on-path pause (stop planned, cell re-timed), 4-arm cell",
        |b| b.iter(|| black_box(on_path(&c))),
    );
    let (held_now, held_plan, held_cause) = held(&c);
    g.bench_function("hold of unknown length, 4-arm cell", |b| {
        b.iter(|| {
            black_box(online::retime(
                &c.problem,
                &held_plan,
                held_now,
                &held_cause,
            ))
        })
    });
    g.finish();
}

fn percentiles() {
    let c = cell();
    let (now, cause) = late(&c);
    let time = |f: &dyn Fn()| {
        let mut v: Vec<f64> = (0..300)
            .map(|_| {
                let t = Instant::now();
                f();
                t.elapsed().as_secs_f64() * 1e3
            })
            .collect();
        v.sort_by(f64::total_cmp);
        (v[150], v[296], v[299])
    };
    let (p50, p99, max) = time(&|| {
        black_box(online::retime(&c.problem, &c.plan, now, &cause));
    });
    println!(
        "warp-only re-time, 4-arm cell: p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms (target p99 <= 1 ms)"
    );
    let (p50, p99, max) = time(&|| {
        black_box(replan(&c));
    });
    println!(
        "re-plan after a pause, 4-arm cell: p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms (target <= 10 ms)"
    );
    let (p50, p99, max) = time(&|| {
        black_box(on_path(&c));
    });
    println!(
        "on-path pause (stop planned, cell re-timed), 4-arm cell: p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms (target p99 <= 1 ms)"
    );
    let (p50, p99, max) = time(&|| {
        black_box(kairos_schedule::stop::plan_stop(&c.problem, &c.plan, 0, 1, 1.2, Some(0.4)).ok());
    });
    println!(
        "  of which the stop planned (its braking rate by bisection): p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms"
    );
    let (now, plan, cause) = held(&c);
    let (p50, p99, max) = time(&|| {
        black_box(online::retime(&c.problem, &plan, now, &cause));
    });
    println!(
        "hold of unknown length (re-time at its onset), 4-arm cell: p50 {p50:.3} ms, p99 {p99:.3} ms, max {max:.3} ms (target p99 <= 1 ms)"
    );
}

criterion_group!(group, benches);

fn main() {
    group();
    Criterion::default().configure_from_args().final_summary();
    percentiles();
}
