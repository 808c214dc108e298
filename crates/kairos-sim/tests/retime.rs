//! Online re-timing (issues 13 and 21): disturbances in scenarios, the time warp keeping its path,
//! the re-timer keeping sync groups together and clearances certified.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use kairos_contract::hold::hold_torque;
use kairos_contract::{ArmHold, CommandSource, SourceError};
use kairos_control::Retime;
use kairos_model::JVec;
use kairos_scenario::Scenario;
use kairos_sim::metrics::Summary;
use kairos_sim::observer::Recorder;
use kairos_sim::retimer::HOLD_HORIZON;
use kairos_sim::trace::Trace;
use kairos_sim::{Local, Run, Timing};
use kairos_test_support::scenario_path;
use std::path::Path;

fn with(rel: &str, extra: &str) -> Scenario {
    let path = scenario_path(rel);
    let text = std::fs::read_to_string(&path).unwrap() + extra;
    Scenario::parse(&path, text).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs a scheduled scenario in-process with re-timing on or off.
fn run(s: &Scenario, retime: bool) -> (Summary, Trace) {
    let resolved = kairos_sim::resolve(s).unwrap_or_else(|e| panic!("{e}"));
    let mut rec = Recorder::new(s, &resolved.timing);
    let ended = Run::new(s, &resolved.timing)
        .schedule(resolved.schedule.as_ref())
        .retime(retime)
        .observer(&mut rec)
        .execute()
        .unwrap_or_else(|e| panic!("{e}"));
    let mut summary = ended.summary;
    summary.schedule = resolved.schedule.as_ref().map(Into::into);
    (summary, rec.0)
}

const LATE: &str = "\n[[disturbances]]\nkind = \"late_start\"\ntask = \"right/1\"\ndelay = 0.3\n";

fn assert_safe(s: &Scenario, summary: &Summary) {
    for p in &summary.clearance {
        assert_eq!(p.contacts, 0, "{}: contacts", p.pair);
        assert!(
            p.min >= if p.own { 0.0 } else { s.margin } - 1e-9,
            "{}: clearance {} < margin",
            p.pair,
            p.min
        );
    }
    for (a, spec) in summary.arms.iter().zip(&s.arms) {
        if let Some(lim) = spec.tau_max {
            for (j, m) in a.max_torque.iter().enumerate() {
                assert!(
                    *m <= lim[j] + 1e-9,
                    "{} joint {}: {m} > {}",
                    a.name,
                    j + 1,
                    lim[j]
                );
            }
        }
        for (k, t) in a.tasks.iter().enumerate().skip(1) {
            let before = &a.tasks[k - 1];
            let hold = spec.tasks[k - 1].hold;
            assert!(
                t.timing.start >= before.timing.arrival + hold - 1e-9,
                "{}/{} starts at {} before {}/{}'s arrival {} + hold {hold}",
                a.name,
                k + 1,
                t.timing.start,
                a.name,
                k,
                before.timing.arrival
            );
        }
        for (k, t) in a.tasks.iter().enumerate() {
            // the TBG arrival: exact to far below a micrometre at the (new) arrival
            assert!(
                t.arrival_error < 1e-6,
                "{}/{}: arrival error {}",
                a.name,
                k + 1,
                t.arrival_error
            );
        }
    }
}

#[test]
fn handover_with_a_late_start_arrives_together_with_re_timing_and_the_delay_apart_without() {
    let s = with("cell/handover.toml", LATE);
    let (on, _) = run(&s, true);
    let (off, _) = run(&s, false);
    let sync_on = &on.sync[0];
    let sync_off = &off.sync[0];
    println!(
        "sync error: re-timed {} s, not re-timed {} s",
        sync_on.sync_error, sync_off.sync_error
    );
    assert!(sync_on.sync_error <= s.dt + 1e-12, "{sync_on:?}");
    assert!((sync_off.sync_error - 0.3).abs() < 1e-9, "{sync_off:?}");
    assert_safe(&s, &on);
    // the late task's planned arrival stays in the summary beside the actual one
    let right = &on.arms[1].tasks[0];
    assert!((right.timing.arrival - right.planned_arrival - 0.3).abs() < 1e-9);
    let left = &on.arms[0].tasks[0];
    assert!((left.timing.arrival - right.timing.arrival).abs() <= s.dt + 1e-12);
    assert_eq!(on.retimes.len(), 1);
    assert!(
        on.retimes[0]
            .moved
            .iter()
            .any(|m| m.arm == "left" && m.how == "warp")
    );
    assert!(on.retimes[0].notes.is_empty(), "{:?}", on.retimes[0].notes);
}

/// The paper arm (case 3) warped from 1.5 s to arrive at 5.6 s instead of 5 s: the largest
/// joint and end-effector distance from the unwarped run at equal planned time, over the
/// warped motion.
fn warped_path_deviation(coupling: &str, dt: f64) -> (f64, f64) {
    let path = scenario_path("paper/case3.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("dt = 0.001", &format!("dt = {dt}"))
        .replace("coupling = \"sampled\"", "")
        .replacen("name = ", &format!("coupling = \"{coupling}\"\nname = "), 1);
    let s = Scenario::parse(&path, text).unwrap_or_else(|e| panic!("{e}"));
    let mut timing = Timing::as_written(&s).unwrap();
    timing.duration = 6.6;
    let record = |local: &mut Local| {
        let mut rec = Recorder::new(&s, &timing);
        Run::new(&s, &timing)
            .source(local)
            .observer(&mut rec)
            .execute()
            .unwrap_or_else(|e| panic!("{e}"));
        rec.0
    };
    let plain = record(&mut Local::new(&s, &timing).unwrap());
    let mut warped = Local::new(&s, &timing).unwrap();
    let warp = Retime::Warp {
        task: 0,
        t0: 1.5,
        window: 0.25,
        arrival: 5.6,
    };
    warped.0[0].retime(&[warp]).unwrap();
    let map = warped.0[0].time_map(0).unwrap().clone();
    let b = record(&mut warped);
    let arm = &s.arms[0].arm;
    let (mut dq, mut dx) = (0.0_f64, 0.0_f64);
    for sample in &b.arms[0].samples {
        if sample.t > 5.6 {
            break;
        }
        let (phi, ..) = map.eval(sample.t);
        let qa = common::q_at(&plain.arms[0], dt, phi);
        dq = dq.max((sample.state.q - qa).amax());
        dx = dx.max((arm.end_effector(&sample.state.q) - arm.end_effector(&qa)).norm());
    }
    (dq, dx)
}

#[test]
fn a_warped_motion_keeps_its_path_with_continuous_coupling() {
    let (dq, dx) = warped_path_deviation("continuous", 1e-3);
    println!("continuous: joint path {dq:.2e} rad, end effector {dx:.2e} m");
    assert!(dq < 1e-8 && dx < 1e-8, "{dq} rad, {dx} m");
}

#[test]
fn a_warped_motion_leaves_its_path_by_order_dt_with_sampled_coupling() {
    let (q1, x1) = warped_path_deviation("sampled", 1e-3);
    let (q2, x2) = warped_path_deviation("sampled", 5e-4);
    println!("sampled: dt 1 ms {q1:.2e} rad {x1:.2e} m; 0.5 ms {q2:.2e} rad {x2:.2e} m");
    // first order: halving dt halves the deviation (0.4–0.6 allows for the higher orders)
    assert!(q1 < 1e-2 && x1 < 1e-2);
    assert!(q2 / q1 > 0.35 && q2 / q1 < 0.65, "{q1} -> {q2}");
}

/// Largest tick-to-tick change of any joint torque of arm `i`.
fn max_torque_step(trace: &Trace, i: usize) -> f64 {
    trace.arms[i]
        .samples
        .windows(2)
        .map(|w| (w[1].command.tau - w[0].command.tau).amax())
        .fold(0.0, f64::max)
}

#[test]
fn re_timing_adds_no_torque_jump_beyond_the_warp_bound() {
    let s = with("cell/handover.toml", LATE);
    let plain = Scenario::parse(
        &scenario_path("cell/handover.toml"),
        std::fs::read_to_string(scenario_path("cell/handover.toml")).unwrap(),
    )
    .unwrap();
    let (_, undisturbed) = run(&plain, true);
    let (summary, retimed) = run(&s, true);
    let warp = summary.retimes[0]
        .moved
        .iter()
        .find(|m| m.how == "warp")
        .expect("the partner is warped")
        .clone();
    // φ' ends at r; the extra torque (φ''/φ') M q̇ changes per tick by at most
    // dt · (max|φ'''| |M q̇| + max|φ''| |d(M q̇)/dt|) / φ'_min, with max|σ''| = 10/√3 ≈ 5.77
    // and max|σ'| = 1.875 for the quintic step (`kairos_control::warp`).
    let planned = warp.old_arrival;
    let w = kairos_control::warp::WINDOW;
    let r = (planned - 0.5 * w) / (warp.new_arrival - 0.5 * w);
    let arm = &s.arms[0].arm;
    let mq: Vec<JVec> = undisturbed.arms[0]
        .samples
        .iter()
        .map(|x| arm.dynamics(&x.state.q, &x.state.qd).mass * x.state.qd)
        .collect();
    let mq_max = mq.iter().map(|v| v.amax()).fold(0.0, f64::max);
    let dmq_max = mq
        .windows(2)
        .map(|p| (p[1] - p[0]).amax())
        .fold(0.0, f64::max);
    let dt = s.dt;
    let bound = ((10.0 / 3f64.sqrt()) * (1.0 - r).abs() * dt / (w * w) * mq_max
        + 1.875 * (1.0 - r).abs() / w * dmq_max)
        / r;
    for i in 0..2 {
        let (before, after) = (
            max_torque_step(&undisturbed, i),
            max_torque_step(&retimed, i),
        );
        println!("arm {i}: largest torque step {before:.4} -> {after:.4} N m (bound +{bound:.4})");
        assert!(
            after <= before + bound,
            "arm {i}: {after} > {before} + {bound}"
        );
    }
    assert_safe(&s, &summary);
}

#[test]
fn a_pause_in_the_four_arm_cell_keeps_every_task_group_and_margin() {
    let pause = "\n[[disturbances]]\nkind = \"pause\"\narm = \"a1\"\nat = 1.2\nduration = 0.4\n";
    let s = with("cell/four-arms.toml", pause);
    let (summary, trace) = run(&s, true);
    let (mut peak, mut when) = (0.0_f64, 0.0);
    for x in &trace.arms[0].samples {
        if x.command.tau[1].abs() > peak {
            peak = x.command.tau[1].abs();
            when = x.t;
        }
    }
    println!("a1 joint 2 peak {peak:.3} N m at {when:.3} s");
    let planned = summary.schedule.as_ref().unwrap().figures.makespan;
    let actual = summary
        .arms
        .iter()
        .flat_map(|a| a.tasks.iter().map(|t| t.timing.arrival))
        .fold(0.0, f64::max);
    let slack = actual - planned - 0.4;
    let extra: f64 = summary.retimes.iter().map(|r| r.extra).sum();
    println!(
        "makespan {planned:.3} -> {actual:.3} s: pause 0.4 s + slack {slack:.3} s (certifying {extra:.3} s)"
    );
    for r in &summary.retimes {
        println!("{}: {:?} {:?}", r.cause, r.moved, r.notes);
        assert!(r.notes.is_empty(), "{:?}", r.notes);
    }
    assert_safe(&s, &summary);
    for g in &summary.sync {
        assert!(g.sync_error <= s.dt + 1e-12, "{g:?}");
    }
    // the resumed motion starts from rest at the minimal duration of its new path; its
    // partners and successors follow it: growth is the pause plus that path's difference
    assert!(slack <= 1.0, "slack {slack}");
}

#[test]
fn bad_disturbances_are_located_one_line_errors() {
    let cases = [
        (
            "kind = \"late_start\"\ntask = \"nobody/1\"\ndelay = 0.3",
            "disturbances[0].task",
            "unknown arm",
        ),
        (
            "kind = \"late_start\"\ntask = \"left/7\"\ndelay = 0.3",
            "disturbances[0].task",
            "has tasks 1 to 2",
        ),
        (
            "kind = \"late_start\"\ntask = \"left/1\"\ndelay = -0.3",
            "disturbances[0].delay",
            "must not be negative",
        ),
        (
            "kind = \"pause\"\narm = \"nobody\"\nat = 1.0\nduration = 0.4",
            "disturbances[0].arm",
            "unknown arm",
        ),
        (
            "kind = \"pause\"\narm = \"left\"\nat = 1.0\nduration = 0.0",
            "disturbances[0].duration",
            "must be positive",
        ),
        (
            "kind = \"pause\"\narm = \"left\"\nat = 1.0",
            "disturbances[0].kind",
            "needs `duration`",
        ),
        (
            "kind = \"pause\"\narm = \"left\"\nat = 1.0\nduration = 1.0\ndelay = 2.0",
            "disturbances[0].delay",
            "not used",
        ),
        ("kind = \"stop\"", "disturbances[0].kind", ""),
    ];
    for (entry, field, reason) in cases {
        let path = scenario_path("cell/handover.toml");
        let text = std::fs::read_to_string(&path).unwrap() + "\n[[disturbances]]\n" + entry + "\n";
        let err = Scenario::parse(Path::new("x.toml"), text)
            .expect_err(entry)
            .to_string();
        assert!(err.starts_with("x.toml:"), "{err}");
        assert!(
            err.contains(field) && err.contains(reason),
            "{entry}: {err}"
        );
        assert_eq!(err.lines().count(), 1, "{err}");
    }
    // the classic APF controller cannot be re-timed
    let path = scenario_path("paper/case1.toml");
    let text = std::fs::read_to_string(&path)
        .unwrap()
        .replace("kind = \"tbg\", p = 8.0, beta = 0.5,", "kind = \"apf\",")
        + "\n[[disturbances]]\nkind = \"pause\"\narm = \"arm\"\nat = 1.0\nduration = 0.4\n";
    let err = Scenario::parse(Path::new("x.toml"), text)
        .expect_err("apf")
        .to_string();
    assert!(
        err.contains("disturbances[0].kind") && err.contains("apf"),
        "{err}"
    );
    // a pause beyond the run: the run's duration comes from the schedule
    let path = scenario_path("cell/handover.toml");
    let text = std::fs::read_to_string(&path).unwrap()
        + "\n[[disturbances]]\nkind = \"pause\"\narm = \"left\"\nat = 100.0\nduration = 0.4\n";
    let s = Scenario::parse(Path::new("x.toml"), text).unwrap();
    let err = kairos_sim::resolve(&s)
        .expect_err("beyond the run")
        .to_string();
    assert!(
        err.contains("disturbances[0].duration") && err.contains("after the run"),
        "{err}"
    );
}

/// The in-process controllers with arms held by the hold law over tick spans `[from, to)`
/// — as the world holds an arm that misses its deadlines; `to = u64::MAX`: to the end, as a
/// faulted arm with `--on-fault hold` — reported through `holds` as the world reports it:
/// held, then back for one more held tick, then its own commands again.
struct Holding {
    inner: Local,
    /// Per arm, its held spans in order.
    spans: Vec<Vec<(u64, u64)>>,
    dt: f64,
    models: Vec<kairos_model::Arm>,
    holds: Vec<ArmHold>,
}

impl Holding {
    fn new(s: &Scenario, timing: &Timing, arm: usize, from: u64, to: Option<u64>) -> Self {
        let mut spans = vec![Vec::new(); s.arms.len()];
        spans[arm].push((from, to.unwrap_or(u64::MAX)));
        Self::spans(s, timing, spans)
    }

    fn spans(s: &Scenario, timing: &Timing, spans: Vec<Vec<(u64, u64)>>) -> Self {
        Self {
            inner: Local::new(s, timing).unwrap(),
            spans,
            dt: s.dt,
            models: s.arms.iter().map(|a| a.arm.clone()).collect(),
            holds: vec![ArmHold::Commanded; s.arms.len()],
        }
    }

    /// Random spans per arm from `seed`: holds of 1 tick to 1.5 s, gaps of 1 tick (back to
    /// back) to 1 s, over `ticks`.
    fn random(s: &Scenario, timing: &Timing, seed: u64) -> Self {
        let ticks = timing.ticks();
        let mut rng = kairos_test_support::rng::Rng(seed);
        let spans = (0..s.arms.len())
            .map(|_| {
                let mut out = Vec::new();
                let mut t = (rng.range(0.0, 0.3) * ticks as f64) as u64;
                while t < ticks {
                    let len = 1 + (rng.uniform().powi(2) * 1500.0) as u64;
                    out.push((t, t + len));
                    t += len + 1 + (rng.uniform().powi(3) * 1000.0) as u64;
                }
                out
            })
            .collect();
        Self::spans(s, timing, spans)
    }
}

impl kairos_plant::TorqueLaw for Holding {
    fn torque(
        &mut self,
        arm: usize,
        t: f64,
        state: &kairos_model::JointState,
    ) -> Result<JVec, kairos_plant::PlantError> {
        self.inner.torque(arm, t, state)
    }
}

impl CommandSource for Holding {
    fn commands(
        &mut self,
        tick: u64,
        t: f64,
        states: &[kairos_model::JointState],
        out: &mut [kairos_control::Command],
    ) -> Result<(), SourceError> {
        self.inner.commands(tick, t, states, out)?;
        for (arm, spans) in self.spans.iter().enumerate() {
            let held = spans.iter().any(|&(a, b)| (a..b).contains(&tick));
            let h = match (held, self.holds[arm]) {
                (true, _) => ArmHold::Held,
                (false, ArmHold::Held) => ArmHold::Back,
                (false, _) => ArmHold::Commanded,
            };
            if h != ArmHold::Commanded {
                out[arm].tau = hold_torque(&self.models[arm], &states[arm], self.dt);
            }
            self.holds[arm] = h;
        }
        Ok(())
    }

    fn retime(
        &mut self,
        tick: u64,
        version: u32,
        changes: &[(usize, Retime)],
    ) -> Result<(), SourceError> {
        self.inner.retime(tick, version, changes)
    }

    fn holds(&self) -> &[ArmHold] {
        &self.holds
    }
}

/// Runs the handover cell with `right` held by the runtime over `[from, to)` ticks.
fn run_held(from: u64, to: Option<u64>, retime: bool) -> (Scenario, Summary) {
    run_held_with("", from, to, retime)
}

/// [`run_held`] with `extra` appended to the scenario (disturbances).
fn run_held_with(extra: &str, from: u64, to: Option<u64>, retime: bool) -> (Scenario, Summary) {
    let s = with("cell/handover.toml", extra);
    let resolved = kairos_sim::resolve(&s).unwrap_or_else(|e| panic!("{e}"));
    let mut source = Holding::new(&s, &resolved.timing, 1, from, to);
    let ended = Run::new(&s, &resolved.timing)
        .schedule(resolved.schedule.as_ref())
        .retime(retime)
        .source(&mut source)
        .execute()
        .unwrap_or_else(|e| panic!("{e}"));
    (s, ended.summary)
}

#[test]
fn an_arm_held_by_the_runtime_is_waited_for_by_its_partner() {
    // right held by the runtime (as for deadline misses) from 0.4 s to 0.8 s, mid-motion
    let (s, on) = run_held(400, Some(800), true);
    let (_, off) = run_held(400, Some(800), false);
    let hold = 0.4;
    println!(
        "sync error: re-timed {} s, not re-timed {} s",
        on.sync[0].sync_error, off.sync[0].sync_error
    );
    assert!(on.sync[0].sync_error <= s.dt + 1e-12, "{:?}", on.sync);
    assert!(off.sync[0].sync_error >= hold - s.dt, "{:?}", off.sync);
    assert_safe(&s, &on);
    let causes: Vec<&str> = on.retimes.iter().map(|r| r.cause.as_str()).collect();
    // the world's stop law begins at the first held tick: right brakes on its path
    assert!(
        causes[0].starts_with("held: right/1 brakes on its path"),
        "{causes:?}"
    );
    assert!(
        on.retimes
            .iter()
            .any(|r| r.moved.iter().any(|m| m.arm == "left" && m.how == "warp"))
    );
    // re-timed again while the hold lasted, then once when right came back
    assert!(causes.len() >= 3, "{causes:?}");
    assert!(
        causes
            .last()
            .unwrap()
            .starts_with("back: right rises on its path"),
        "{causes:?}"
    );
    let (left, right) = (&on.arms[0].tasks[0], &on.arms[1].tasks[0]);
    assert!(right.timing.arrival >= right.planned_arrival + hold - s.dt);
    // the partner waited: it arrives with right, not when planned
    assert!((left.timing.arrival - right.timing.arrival).abs() <= s.dt + 1e-12);
    // the price of not knowing the hold's length: at most one horizon beyond the hold
    let makespan = |m: &Summary| {
        m.arms
            .iter()
            .flat_map(|a| a.tasks.iter().map(|t| t.timing.arrival))
            .fold(0.0, f64::max)
    };
    let (planned, actual) = (3.334, makespan(&on));
    // back at 0.8 s, it rises on its path again no earlier than its partner was re-timed
    // for (at most one horizon later); the stop's braking and rising windows add the rest
    let restart = on.retimes.last().unwrap().time;
    assert!(restart >= 0.8, "{restart}");
    let stop = on.retimes[0].stop.as_ref().expect("the world's stop law");
    let window = stop.braking[1] - stop.braking[0];
    println!(
        "makespan {planned} s planned, {actual} s after the hold (back at {restart} s, windows {window:.3} s)"
    );
    assert!(
        actual <= planned + (restart - 0.4) + HOLD_HORIZON + 2.0 * window + 2.0 * s.dt,
        "{actual}"
    );
}

#[test]
fn a_partner_keeps_waiting_for_an_arm_held_to_the_end() {
    // right faulted at 0.4 s and held to the end (`--on-fault hold`): left is re-timed again
    // and again instead of arriving alone at 1.07 s
    let (s, on) = run_held(400, None, true);
    for r in &on.retimes {
        println!("{:.3} {} {:?}", r.time, r.cause, r.notes);
    }
    let left = &on.arms[0].tasks[0];
    let end = on.ticks as f64 * s.dt;
    println!(
        "left/1 planned {} s, due at {} s after the run's end at {end} s",
        left.planned_arrival, left.timing.arrival
    );
    assert!(
        on.retimes
            .iter()
            .all(|r| r.cause.starts_with("held: right"))
    );
    // still waiting when the run ends: its arrival is never sampled
    assert!(left.timing.arrival > end, "{left:?}");
    assert!(left.arrival_error.is_nan(), "{left:?}");
    // right brakes on its path from its first held tick (0.400 s); the hold was assumed to
    // last as long again as it had (at least `HOLD_HORIZON`, 0.5 s), re-timed when half of
    // that had passed: at 0.40, 0.65, 0.90, 1.15, 1.53, 2.09, 2.93, 4.20 s (the run lasts
    // 4.33 s: a hold of unknown length does not extend it)
    assert_eq!(HOLD_HORIZON, 0.5);
    let times: Vec<f64> = on.retimes.iter().map(|r| r.time).collect();
    let expected = [
        0.400, 0.401, 0.651, 0.901, 1.151, 1.526, 2.089, 2.933, 4.199,
    ];
    assert_eq!(times.len(), expected.len(), "{times:?}");
    for (t, e) in times.iter().zip(expected) {
        assert!((t - e).abs() < 1e-9, "{times:?}");
    }
    for p in &on.clearance {
        assert_eq!(p.contacts, 0, "{}", p.pair);
        assert!(
            p.min >= if p.own { 0.0 } else { s.margin } - 1e-9,
            "{}: {}",
            p.pair,
            p.min
        );
    }
}

#[test]
fn a_hold_by_the_runtime_inside_a_scenario_pause_leaves_the_pause_in_charge() {
    // right paused by the scenario 0.4 → 0.8 s, and held by the runtime 0.5 → 0.6 s inside
    // it: the runtime's hold and its end change nothing, the pause's resume restarts the
    // motion, and the pair still arrives together, every task at its goal
    const PAUSE: &str = "\n[[disturbances]]\nkind = \"pause\"\narm = \"right\"\nat = 0.4\nduration = 0.4\nmode = \"hold\"\n";
    let (s, both) = run_held_with(PAUSE, 500, Some(600), true);
    let (_, pause) = run_held_with(PAUSE, 10_000, Some(10_000), true);
    let causes: Vec<&str> = both.retimes.iter().map(|r| r.cause.as_str()).collect();
    assert!(
        causes
            .iter()
            .all(|c| !c.starts_with("held") && !c.starts_with("back")),
        "{causes:?}"
    );
    assert_eq!(both.retimes.len(), pause.retimes.len(), "{causes:?}");
    assert!(both.sync[0].sync_error <= s.dt + 1e-12, "{:?}", both.sync);
    assert_safe(&s, &both);
}

/// The re-timer under random runtime holds (issue 21): whatever the holds do — sustained,
/// back to back, several arms at once, an arm held while its partner is re-timed — every
/// re-timing handed to the controllers is valid (the in-process controllers refuse an
/// invalid one, and the run would end), the run ends with its summary, and no figure in it
/// is NaN. The holds come from a fake source (no clock): the same pattern every run.
/// Every figure of a summary is a finite number: serde writes NaN as `null`, so a `null`
/// is a figure the summary could not give — allowed only where the field says so (an
/// optional figure, or the figures of a task the run ended before it reached — its
/// arrival, its subtask's values — `distance_left` beside them).
fn check_figures(v: &serde_json::Value, path: &str, bad: &mut Vec<String>) {
    const OPTIONAL: [&str; 5] = [
        "time_within_1mm",
        "arrival_tolerance",
        "arrived",
        "peak_torque",
        "schedule",
    ];
    match v {
        serde_json::Value::Object(m) => {
            let unreached = m
                .get("distance_left")
                .is_some_and(serde_json::Value::is_number);
            for (k, x) in m {
                let p = format!("{path}.{k}");
                let allowed = OPTIONAL.contains(&k.as_str())
                    || (unreached
                        && ["arrival_error", "subtask_start", "subtask_end"].contains(&k.as_str()));
                if x.is_null() && !allowed {
                    bad.push(format!("{p}: null"));
                }
                check_figures(x, &p, bad);
            }
        }
        serde_json::Value::Array(a) => {
            for (i, x) in a.iter().enumerate() {
                if x.is_null() {
                    bad.push(format!("{path}[{i}]: null"));
                }
                check_figures(x, &format!("{path}[{i}]"), bad);
            }
        }
        _ => {}
    }
}

#[test]
fn random_holds_never_end_a_run_and_every_re_timing_applied_is_valid() {
    let mut retimings = 0;
    let mut refused = 0;
    for (k, rel) in ["cell/four-arms.toml", "cell/handover.toml"]
        .iter()
        .enumerate()
    {
        let path = scenario_path(rel);
        let s = Scenario::parse(&path, std::fs::read_to_string(&path).unwrap()).unwrap();
        let resolved = kairos_sim::resolve(&s).unwrap_or_else(|e| panic!("{e}"));
        for seed in 0..12 {
            let mut source = Holding::random(
                &s,
                &resolved.timing,
                kairos_test_support::rng::mix(21, seed + 100 * k as u64),
            );
            let ended = Run::new(&s, &resolved.timing)
                .schedule(resolved.schedule.as_ref())
                .source(&mut source)
                .execute()
                .unwrap_or_else(|e| panic!("{rel}, seed {seed}: {e}"));
            let summary = ended.summary;
            // ran to its end: the planned one, or later where the re-timed last arrival
            // (plus the settling second) moved it
            assert!(
                summary.ticks >= resolved.timing.ticks(),
                "{rel}, seed {seed}"
            );
            assert!(summary.ticks <= s.max_ticks(), "{rel}, seed {seed}");
            retimings += summary.retimes.len();

            refused += summary
                .retimes
                .iter()
                .flat_map(|r| &r.notes)
                .filter(|n| n.kind == "refused")
                .count();
            let json = serde_json::to_value(&summary).unwrap();
            let mut bad = Vec::new();
            check_figures(&json, "summary", &mut bad);
            assert!(bad.is_empty(), "{rel}, seed {seed}: {bad:?}");
            for a in &summary.arms {
                for t in &a.tasks {
                    assert_eq!(t.arrival_error.is_nan(), t.distance_left.is_some(), "{t:?}");
                }
            }
        }
    }
    println!("{retimings} re-timings, {refused} refused (named in the summary)");
    assert!(retimings > 50, "the holds were followed: {retimings}");
    // every re-timing the propagation made was valid for the controllers
    assert_eq!(refused, 0);
}

/// An arm the runtime holds mid-motion (right, 0.4 s to 0.8 s, as for deadline misses):
/// without a schedule to brake along, the world's hold law stops it where it is and it
/// coasts off its path; with one, the world's stop law brakes it along its planned path.
/// The largest joint distance from its unheld path while held, in docs/retiming.md.
#[test]
fn a_held_arm_brakes_on_its_planned_path_where_the_hold_law_left_it() {
    let path = scenario_path("cell/handover.toml");
    let text =
        std::fs::read_to_string(&path)
            .unwrap()
            .replacen("name = ", "duration = 6.0\nname = ", 1);
    let s = Scenario::parse(&path, text).unwrap_or_else(|e| panic!("{e}"));
    let resolved = kairos_sim::resolve(&s).unwrap_or_else(|e| panic!("{e}"));
    let record = |schedule: bool, held: bool| {
        let mut rec = Recorder::new(&s, &resolved.timing);
        let (from, to) = if held {
            (400, Some(800))
        } else {
            (u64::MAX, None)
        };
        let mut source = Holding::new(&s, &resolved.timing, 1, from, to);
        let ended = Run::new(&s, &resolved.timing)
            .schedule(if schedule {
                resolved.schedule.as_ref()
            } else {
                None
            })
            .source(&mut source)
            .observer(&mut rec)
            .execute()
            .unwrap_or_else(|e| panic!("{e}"));
        (ended.summary, rec.0)
    };
    let (_, plain) = record(true, false);
    let off_path = |trace: &Trace| {
        trace.arms[1]
            .samples
            .iter()
            .filter(|x| (0.4..0.8).contains(&x.t))
            .map(|x| common::to_curve(&plain.arms[1], s.dt, &x.state.q, x.t, 0.6))
            .fold(0.0, f64::max)
    };
    let (law, law_trace) = record(false, true);
    let (brake, brake_trace) = record(true, true);
    let (before, after) = (off_path(&law_trace), off_path(&brake_trace));
    println!(
        "held right, largest distance from its path: hold law {before:.2e} rad, on-path brake {after:.2e} rad"
    );
    assert!(
        brake.retimes[0]
            .cause
            .starts_with("held: right/1 brakes on its path")
    );
    assert!(law.retimes.is_empty() || !law.retimes[0].cause.contains("brakes on its path"));
    // the sampled law's own drift from the unheld run is below 1e-3 rad; the hold law
    // leaves the path by its coasting
    assert!(after < 1e-3, "{after}");
    assert!(before > 10.0 * after, "{before} vs {after}");
    for p in &brake.clearance {
        assert_eq!(p.contacts, 0, "{}", p.pair);
    }
}
