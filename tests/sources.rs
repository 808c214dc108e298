//! One conformance suite for command sources: the same checks run against the in-process
//! controllers (`kairos_sim::Local`) and the arm processes (`kairos_sim::multi::ArmProcesses`,
//! lock-step over iceoryx2, and over zenoh on loopback: `ArmProcesses::start_net`). A source is the run loop's only view of the controllers, so
//! every one must answer exactly what the controllers compute, per tick and per integrator
//! stage, report a failing controller as that arm's error at that tick, and run a cell to the
//! same summary.
#![cfg(feature = "multi-process")]
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use kairos_control::{ArmController, Command};
use kairos_model::{JVec, JointState};
use kairos_runtime::{CommandSource, Mode, OnFault, SourceError, WaitStrategy, WorldOptions};
use kairos_scenario::{Coupling, Scenario};
use kairos_sim::multi::{ArmProcesses, MultiOptions};
use kairos_sim::{Local, Run, Summary, Timing};
use std::time::Duration;

#[derive(Debug, Clone, Copy)]
enum Kind {
    InProcess,
    MultiProcess,
    #[cfg(feature = "zenoh")]
    Zenoh,
}

#[cfg(not(feature = "zenoh"))]
const KINDS: [Kind; 2] = [Kind::InProcess, Kind::MultiProcess];
#[cfg(feature = "zenoh")]
const KINDS: [Kind; 3] = [Kind::InProcess, Kind::MultiProcess, Kind::Zenoh];

fn options(s: &Scenario) -> MultiOptions {
    MultiOptions {
        world: WorldOptions {
            wait: WaitStrategy::Hybrid,
            // Generous: a busy CI machine must not turn a slow answer into a fault.
            mode: Mode::LockStep {
                timeout: Duration::from_secs(10),
            },
            on_fault: OnFault::Stop,
            startup_timeout: Duration::from_secs(60),
            dt: s.dt,
            readmit: kairos_sim::timing::problem(s).is_some(),
        },
        exe: env!("CARGO_BIN_EXE_kairos").into(),
        exe_args: Vec::new(),
        inject: Vec::new(),
    }
}

/// Runs `body` with a fresh source of `kind` for `s` and `timing`.
fn with_source<R>(
    kind: Kind,
    s: &Scenario,
    timing: &Timing,
    body: impl FnOnce(&mut dyn CommandSource) -> R,
) -> R {
    match kind {
        Kind::InProcess => body(&mut Local::new(s, timing).expect("controllers")),
        Kind::MultiProcess => {
            let mut arms = ArmProcesses::start(s, timing, &options(s)).expect("arm processes");
            body(arms.source())
        }
        #[cfg(feature = "zenoh")]
        Kind::Zenoh => {
            let net = kairos_sim::net::NetRun {
                options: kairos_net::NetOptions::new("tcp/127.0.0.1:0", None, false, 3000)
                    .expect("loopback"),
                tls: None,
                remote: vec![false; s.arms.len()],
                relay: None,
            };
            let mut arms = ArmProcesses::start_net(s, timing, &options(s), &net, |_| {})
                .expect("arm processes over zenoh");
            body(arms.source())
        }
    }
}

fn handover() -> (Scenario, Timing) {
    let s = common::scenario("cell/handover.toml");
    let (timing, _) = common::scheduled(&s);
    (s, timing)
}

/// A deterministic state near the arm's start posture, different at every tick.
fn state_at(q0: &JVec, dof: usize, tick: u64, arm: usize) -> JointState {
    let mut q = *q0;
    let mut qd = JVec::zeros();
    for j in 0..dof {
        let phase = (tick as f64 * 0.37 + arm as f64 * 1.3 + j as f64 * 0.71).sin();
        q[j] += 0.05 * phase;
        qd[j] = 0.4 * phase;
    }
    JointState { q, qd }
}

/// Every arm's [`state_at`] `tick`.
fn states_at(s: &Scenario, tick: u64) -> Vec<JointState> {
    s.arms
        .iter()
        .enumerate()
        .map(|(i, a)| state_at(&a.q0, a.arm.dof(), tick, i))
        .collect()
}

/// Every field of two commands, bit for bit.
fn assert_same(got: &Command, want: &Command, what: &str) {
    let bits = |c: &Command| {
        let mut v: Vec<u64> = c.tau.iter().map(|x| x.to_bits()).collect();
        v.extend([c.xi, c.s, c.a, c.zeta, c.subtask].map(f64::to_bits));
        v
    };
    assert_eq!(got.task, want.task, "{what}: task");
    assert_eq!(got.phase, want.phase, "{what}: phase");
    assert_eq!(bits(got), bits(want), "{what}: values");
}

fn controllers(s: &Scenario, timing: &Timing) -> Vec<ArmController> {
    kairos_sim::local::controllers(s, timing).expect("controllers")
}

#[test]
fn sampled_commands_are_exactly_the_controllers() {
    let (s, timing) = handover();
    let reference = controllers(&s, &timing);
    let n = s.arms.len();
    for kind in KINDS {
        with_source(kind, &s, &timing, |source| {
            let mut out = vec![Command::idle(); n];
            // Ticks spread over the whole run: before, during and after every motion.
            for tick in (0..timing.ticks()).step_by(97) {
                let t = tick as f64 * s.dt;
                let states = states_at(&s, tick);
                source
                    .commands(tick, t, &states, &mut out)
                    .unwrap_or_else(|e| panic!("{kind:?}: tick {tick}: {e}"));
                for (i, ctrl) in reference.iter().enumerate() {
                    let want = ctrl.command(t, &states[i]).expect("reference command");
                    assert_same(&out[i], &want, &format!("{kind:?}, arm {i}, tick {tick}"));
                }
            }
            assert!(source.faults().is_empty(), "{kind:?}: faults");
            assert!(
                source.missed().iter().all(|m| !m),
                "{kind:?}: a lock-step answer missed"
            );
        });
    }
}

#[test]
fn stage_torques_are_exactly_the_controllers() {
    let (s, timing) = handover();
    let reference = controllers(&s, &timing);
    let n = s.arms.len();
    for kind in KINDS {
        with_source(kind, &s, &timing, |source| {
            let mut out = vec![Command::idle(); n];
            for tick in (0..timing.ticks()).step_by(211) {
                let t = tick as f64 * s.dt;
                let states = states_at(&s, tick);
                source.commands(tick, t, &states, &mut out).unwrap();
                // An RK4 stage: half a step on, another state.
                let th = t + 0.5 * s.dt;
                for (i, ctrl) in reference.iter().enumerate() {
                    let st = state_at(&s.arms[i].q0, s.arms[i].arm.dof(), tick + 1, i);
                    let tau = source.torque(i, th, &st).expect("stage torque");
                    let want = ctrl.command(th, &st).expect("reference").tau;
                    let bits = |v: &JVec| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                    assert_eq!(bits(&tau), bits(&want), "{kind:?}, arm {i}, tick {tick}");
                }
            }
            assert!(source.take_error().is_none());
        });
    }
}

#[test]
fn a_failing_controller_is_that_arms_error_at_that_tick() {
    let (s, timing) = handover();
    let n = s.arms.len();
    for kind in KINDS {
        with_source(kind, &s, &timing, |source| {
            let mut out = vec![Command::idle(); n];
            let mut states: Vec<JointState> =
                s.arms.iter().map(|a| JointState::at_rest(a.q0)).collect();
            source.commands(0, 0.0, &states, &mut out).unwrap();
            states[1].q[0] = f64::NAN;
            match source.commands(1, s.dt, &states, &mut out) {
                Err(SourceError::Control { arm, tick, message }) => {
                    assert_eq!((arm, tick), (1, 1), "{kind:?}: {message}");
                    assert!(!message.is_empty());
                }
                other => panic!("{kind:?}: a NaN state gave {other:?}"),
            }
        });
    }
}

fn run_with(kind: Kind, s: &Scenario, timing: &Timing, coupling: Coupling) -> Summary {
    with_source(kind, s, timing, |source| {
        let ended = Run::new(s, timing)
            .coupling(coupling)
            .source(source)
            .execute()
            .unwrap_or_else(|e| panic!("{kind:?}: {e}"));
        assert!(
            ended.stopped.is_none(),
            "{kind:?}: stopped {:?}",
            ended.stopped
        );
        let mut summary = ended.summary;
        assert!(summary.faults.is_empty());
        // The only nondeterministic part of a summary; in-process runs have none.
        summary.runtime = None;
        summary
    })
}

#[test]
fn a_cell_runs_to_the_same_summary_through_every_source() {
    let (s, timing) = handover();
    for coupling in [Coupling::Sampled, Coupling::Continuous] {
        let summaries: Vec<Summary> = KINDS
            .iter()
            .map(|&k| run_with(k, &s, &timing, coupling))
            .collect();
        for (kind, summary) in KINDS.iter().zip(&summaries) {
            for arm in &summary.arms {
                for t in &arm.tasks {
                    // The TBG controller lands on the goal at t_f: a sampled 1 ms loop leaves
                    // ~1e-9 m on this cell (the golden summaries), far below a millimetre.
                    assert!(
                        t.arrival_error < 1e-6,
                        "{kind:?} {coupling:?}: {} arrives {} m off",
                        arm.name,
                        t.arrival_error
                    );
                }
            }
        }
        for (kind, summary) in KINDS.iter().zip(&summaries).skip(1) {
            assert_eq!(
                &summaries[0], summary,
                "{coupling:?}: {kind:?} differs from in-process"
            );
        }
    }
}
