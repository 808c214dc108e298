//! Pauses on the path (issue 21): a paused arm brakes along its planned path within its
//! torque limits, stands on it and resumes on it — the same path, later — and its partners
//! are re-timed around it; `mode = "hold"` still arrives.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{q_at, to_curve};

use kairos_control::warp::TimeMap;
use kairos_scenario::Scenario;
use kairos_sim::metrics::Summary;
use kairos_sim::observer::Recorder;
use kairos_sim::trace::Trace;
use kairos_sim::{Local, Run};
use kairos_test_support::scenario_path;

/// The handover cell with `coupling`, `plant` (a TOML value) and `extra` appended.
fn cell(coupling: &str, plant: &str, extra: &str) -> Scenario {
    let path = scenario_path("cell/handover.toml");
    let text = std::fs::read_to_string(&path).unwrap().replacen(
        "name = ",
        &format!("coupling = \"{coupling}\"\nplant = {plant}\nname = "),
        1,
    ) + extra;
    Scenario::parse(&path, text).unwrap_or_else(|e| panic!("{e}"))
}

const EXACT: &str = "\"exact\"";

fn pause(arm: &str, at: f64, duration: f64, mode: &str) -> String {
    format!(
        "\n[[disturbances]]\nkind = \"pause\"\narm = \"{arm}\"\nat = {at}\nduration = {duration}\nmode = \"{mode}\"\n"
    )
}

/// Runs a scheduled scenario in-process; also returns task 1's final time map per arm.
fn run(s: &Scenario) -> (Summary, Trace, Vec<TimeMap>) {
    let resolved = kairos_sim::resolve(s).unwrap_or_else(|e| panic!("{e}"));
    let mut rec = Recorder::new(s, &resolved.timing);
    let mut local = Local::new(s, &resolved.timing).unwrap();
    let ended = Run::new(s, &resolved.timing)
        .schedule(resolved.schedule.as_ref())
        .source(&mut local)
        .observer(&mut rec)
        .execute()
        .unwrap_or_else(|e| panic!("{e}"));
    let maps = local
        .0
        .iter()
        .map(|c| c.time_map(0).unwrap().clone())
        .collect();
    (ended.summary, rec.0, maps)
}

/// The paused arm's largest joint distance from its unpaused run: at equal planned time,
/// and from the unpaused curve (its posture anywhere near that time), over its first motion.
fn deviation(plain: &Trace, paused: &Trace, map: &TimeMap, arrival: f64, dt: f64) -> (f64, f64) {
    paused.arms[0]
        .samples
        .iter()
        .take_while(|x| x.t <= arrival)
        .map(|x| {
            let phi = map.eval(x.t).0;
            let at = (x.state.q - q_at(&plain.arms[0], dt, phi)).norm();
            (at, to_curve(&plain.arms[0], dt, &x.state.q, phi, 0.02))
        })
        .fold((0.0, 0.0), |m, v| (m.0.max(v.0), m.1.max(v.1)))
}

fn assert_kept(s: &Scenario, summary: &Summary) {
    for p in &summary.clearance {
        assert_eq!(p.contacts, 0, "{}: contacts", p.pair);
    }
    assert!(summary.violations.is_empty(), "{:?}", summary.violations);
    for (a, spec) in summary.arms.iter().zip(&s.arms) {
        let lim = spec.tau_max.unwrap();
        for (j, m) in a.max_torque.iter().enumerate() {
            assert!(*m <= lim[j], "{} joint {}: {m} > {}", a.name, j + 1, lim[j]);
        }
        for t in &a.tasks {
            let e = t.arrival_error;
            assert!(e < 1e-6, "{}: arrival error {e}", a.name);
        }
    }
    for g in &summary.sync {
        assert!(g.sync_error <= s.dt + 1e-12, "{g:?}");
    }
}

#[test]
fn an_on_path_pause_keeps_the_paused_arm_on_its_path_and_its_partner_in_sync() {
    let plain = cell("continuous", EXACT, "");
    let (base, plain_trace, _) = run(&plain);
    let peak = base.arms[0].tasks[0].peak_speed_time;
    let at = (peak / plain.dt).round() * plain.dt;
    for duration in [0.05, 0.1, 0.3, 1.0] {
        let s = cell("continuous", EXACT, &pause("left", at, duration, "on_path"));
        let (summary, trace, maps) = run(&s);
        let r = &summary.retimes[0];
        let stop = r.stop.as_ref().unwrap_or_else(|| panic!("{}", r.cause));
        let arrival = summary.arms[0].tasks[0].timing.arrival;
        let (at_time, dq) = deviation(&plain_trace, &trace, &maps[0], arrival, s.dt);
        println!(
            "pause {duration} s at {at:.3} s: braking {:.3} s at {:.1} /s (peak torque {:.2}), arrival {:.3} -> {arrival:.3} s, from the path {dq:.2e} rad ({at_time:.2e} at equal planned time)",
            stop.braking[1] - stop.braking[0],
            stop.rate,
            stop.peak_torque.unwrap(),
            base.arms[0].tasks[0].timing.arrival,
        );
        assert!(dq <= 1e-9, "pause {duration}: {dq} rad off its path");
        assert_kept(&s, &summary);
        // it stood: the arrival is later by at least the standing time
        assert!(arrival >= base.arms[0].tasks[0].timing.arrival + duration);
    }
}

/// With sampled coupling the motion leaves its continuous path by O(dt) anyway (the torque
/// is held over the tick): a paused arm stays within that of its unpaused sampled path.
#[test]
fn an_on_path_pause_with_sampled_coupling_stays_within_the_sampling_deviation() {
    let continuous = run(&cell("continuous", EXACT, "")).1;
    let plants: &[&str] = if cfg!(feature = "rapier") {
        &[EXACT, "\"rapier\""]
    } else {
        &[EXACT]
    };
    for &plant in plants {
        let plain = cell("sampled", plant, "");
        let (base, plain_trace, _) = run(&plain);
        // the sampling's own deviation: the unpaused sampled run from the continuous one
        let sampling = plain_trace.arms[0]
            .samples
            .iter()
            .take_while(|x| x.t <= base.arms[0].tasks[0].timing.arrival)
            .map(|x| (x.state.q - q_at(&continuous.arms[0], plain.dt, x.t)).norm())
            .fold(0.0, f64::max);
        let at = (base.arms[0].tasks[0].peak_speed_time / plain.dt).round() * plain.dt;
        for duration in [0.05, 0.3] {
            let s = cell("sampled", plant, &pause("left", at, duration, "on_path"));
            let (summary, trace, maps) = run(&s);
            assert!(
                summary.retimes[0].stop.is_some(),
                "{}",
                summary.retimes[0].cause
            );
            let arrival = summary.arms[0].tasks[0].timing.arrival;
            let (_, dq) = deviation(&plain_trace, &trace, &maps[0], arrival, s.dt);
            let (_, dc) = deviation(&continuous, &trace, &maps[0], arrival, s.dt);
            println!(
                "{plant} sampled, pause {duration} s: {dq:.2e} rad from the unpaused sampled path, {dc:.2e} from the continuous one (sampling itself {sampling:.2e} rad)"
            );
            // the stop changes the speed profile, and with it the sampled law's O(dt) drift:
            // a drift of the same order as the unpaused one's
            assert!(
                dq <= 1.25 * sampling,
                "{plant}, pause {duration}: {dq} vs {sampling}"
            );
            assert_kept(&s, &summary);
        }
    }
}

/// `mode = "hold"`: the hold law where the arm is, then a new motion from where it came to
/// rest. A pause shorter than the arm's braking (it still moves at 30 % of its peak speed
/// when the pause ends) arrives within the default tolerance: the restart waits for rest.
#[test]
fn a_hold_mode_pause_shorter_than_the_braking_still_arrives() {
    let plain = cell("sampled", EXACT, "");
    let (base, _, _) = run(&plain);
    let at = (base.arms[0].tasks[0].peak_speed_time / plain.dt).round() * plain.dt;
    let s = cell("sampled", EXACT, &pause("left", at, 0.05, "hold"));
    let (summary, trace, _) = run(&s);
    // still moving when the pause ends: the case a restart from rest would miss
    let end = trace.arms[0]
        .samples
        .iter()
        .find(|x| x.t >= at + 0.05 - 1e-9)
        .unwrap();
    let peak = base.arms[0].tasks[0].peak_speed;
    assert!(end.v.norm() >= 0.05 * peak, "{} of {peak}", end.v.norm());
    let resume = summary
        .retimes
        .iter()
        .find(|r| r.cause.starts_with("resume"))
        .unwrap();
    assert!(
        resume.time > at + 0.05,
        "it waited for rest: {}",
        resume.time
    );
    for r in &summary.retimes {
        println!("{}", r.cause);
    }
    assert_kept(&s, &summary);
}

#[test]
fn bad_and_edge_pauses_are_located_errors_or_stated_behaviour() {
    // an unknown mode: a located error naming the choices
    let path = scenario_path("cell/handover.toml");
    let text = std::fs::read_to_string(&path).unwrap() + &pause("left", 0.4, 0.3, "stop");
    let e = Scenario::parse(&path, text).unwrap_err().to_string();
    assert!(
        e.contains("disturbances[0].mode") || e.contains("mode"),
        "{e}"
    );
    assert!(e.contains("on_path") && e.contains("hold"), "{e}");
    // a mode on a late start is refused
    let text = std::fs::read_to_string(&path).unwrap()
        + "\n[[disturbances]]\nkind = \"late_start\"\ntask = \"left/1\"\ndelay = 0.1\nmode = \"hold\"\n";
    let e = Scenario::parse(&path, text).unwrap_err().to_string();
    assert!(e.contains("disturbances[0].mode"), "{e}");
    // too close to the arrival to stop on the path: it arrives as planned, stands at its
    // goal for the pause, its next task later
    let plain = cell("sampled", EXACT, "");
    let (base, _, _) = run(&plain);
    let arrival = base.arms[0].tasks[0].timing.arrival;
    let late = ((arrival - 0.05) / plain.dt).round() * plain.dt;
    let s = cell("sampled", EXACT, &pause("left", late, 0.4, "on_path"));
    let (summary, _, _) = run(&s);
    let r = &summary.retimes[0];
    assert!(
        r.stop.is_none() && r.cause.contains("cannot stop on its path"),
        "{}",
        r.cause
    );
    assert!(r.cause.contains("stands at its goal"), "{}", r.cause);
    assert!((summary.arms[0].tasks[0].timing.arrival - arrival).abs() < 1e-12);
    assert!(summary.arms[0].tasks[1].timing.start >= arrival + 0.4 - 1e-9);
    assert_kept(&s, &summary);
    // no motion under way (it holds its first goal): it stands, its next task waits
    let hold_at = ((arrival + 0.1) / plain.dt).round() * plain.dt;
    let s = cell("sampled", EXACT, &pause("left", hold_at, 1.0, "on_path"));
    let (summary, _, _) = run(&s);
    let r = &summary.retimes[0];
    assert!(r.cause.contains("no motion under way"), "{}", r.cause);
    assert!(summary.arms[0].tasks[1].timing.start >= hold_at + 1.0 - 1e-9);
    assert_kept(&s, &summary);
}
