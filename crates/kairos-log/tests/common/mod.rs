//! A synthetic two-arm run, shared by the integration tests.
#![allow(dead_code, clippy::unwrap_used, clippy::expect_used)]

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use kairos_log::{
    ArmCommand, ArmGeometry, ArmState, AttachmentSpec, ClearanceRecord, EventRecord, Level,
    LogOptions, ObstacleGeometry, PairDistance, RunLog, SceneInfo, ScheduleEntry, ScheduleRecord,
    TbgState,
};

pub const DT: f64 = 1e-3;
pub const ARMS: [&str; 2] = ["left", "right"];
pub const LINKS: [f64; 3] = [0.5, 0.4, 0.3];

/// A fresh directory under cargo's per-target temp dir; files stay after the test.
pub fn tmp_dir(name: &str) -> PathBuf {
    let dir = Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join("kairos-log")
        .join(name);
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

pub fn arm_names() -> Vec<String> {
    ARMS.iter().map(|s| s.to_string()).collect()
}

pub fn run_meta() -> BTreeMap<String, String> {
    BTreeMap::from([
        ("run_id".into(), "test-0001".into()),
        ("seed".into(), "42".into()),
        ("dt".into(), "0.001".into()),
        ("time_base".into(), "sim ns since start".into()),
    ])
}

pub fn attachments() -> Vec<AttachmentSpec> {
    vec![
        AttachmentSpec {
            name: "scenario.toml".into(),
            media_type: "application/toml".into(),
            data: b"[cell]\nname = \"test\"\n".to_vec(),
        },
        AttachmentSpec {
            name: "run_config.json".into(),
            media_type: "application/json".into(),
            data: br#"{"dt":0.001}"#.to_vec(),
        },
    ]
}

fn base(arm: usize) -> [f64; 2] {
    [if arm == 0 { -0.8 } else { 0.8 }, 0.0]
}

fn goal(arm: usize) -> [f64; 2] {
    [if arm == 0 { -0.3 } else { 0.3 }, 0.9]
}

pub fn scene_info() -> SceneInfo {
    SceneInfo {
        arms: (0..ARMS.len())
            .map(|i| ArmGeometry {
                name: ARMS[i].into(),
                base: base(i),
                link_radius: vec![0.05, 0.04, 0.03],
                goals: vec![goal(i)],
            })
            .collect(),
        obstacles: vec![
            ObstacleGeometry::Circle {
                center: [0.0, 0.5],
                radius: 0.1,
            },
            ObstacleGeometry::Box {
                center: [0.0, 1.4],
                half_extents: [0.3, 0.05],
                angle: 0.3,
            },
        ],
    }
}

pub fn create(path: &Path, options: &LogOptions) -> RunLog {
    RunLog::create(
        path,
        options,
        &run_meta(),
        &attachments(),
        scene_info(),
        &arm_names(),
    )
    .unwrap()
}

pub fn schedule() -> ScheduleRecord {
    ScheduleRecord {
        scenario: "scenarios/test.toml".into(),
        margin: 0.05,
        figures: kairos_log::ScheduleFigures {
            makespan: 1.0,
            lower_bound: 0.9,
            sequential_makespan: 2.0,
            predicted_min_clearance: 0.123_456_789_012_345_6,
        },
        tasks: (0..ARMS.len())
            .map(|i| ScheduleEntry {
                arm: ARMS[i].into(),
                task: 1,
                goal: goal(i),
                timing: kairos_log::TaskTiming {
                    start: 0.0,
                    t_f: 1.0,
                    arrival: 1.0,
                },
                min_t_f: 0.7,
                predicted_clearance: 0.2 + i as f64 / 3.0,
            })
            .collect(),
        optimize: None,
    }
}

/// Everything written, in call order.
#[derive(Debug, Default)]
pub struct Written {
    pub states: Vec<Vec<ArmState>>,
    pub commands: Vec<Vec<ArmCommand>>,
    pub tbgs: Vec<Vec<TbgState>>,
    pub clearances: Vec<ClearanceRecord>,
    pub scenes: usize,
    pub events: Vec<EventRecord>,
    /// Topic of every message, in call order.
    pub order: Vec<String>,
}

impl Written {
    pub fn new() -> Self {
        Self {
            states: vec![Vec::new(); ARMS.len()],
            commands: vec![Vec::new(); ARMS.len()],
            tbgs: vec![Vec::new(); ARMS.len()],
            ..Self::default()
        }
    }
}

fn joint_points(arm: usize, q: &[f64]) -> Vec<[f64; 2]> {
    let mut p = base(arm);
    let mut angle = 0.0;
    let mut pts = vec![p];
    for (l, qi) in LINKS.iter().zip(q) {
        angle += qi;
        p = [p[0] + l * angle.cos(), p[1] + l * angle.sin()];
        pts.push(p);
    }
    pts
}

/// The state, command, TBG record and joint points of `arm` at `tick`.
pub fn arm_records(arm: usize, tick: u64) -> (ArmState, ArmCommand, TbgState, Vec<[f64; 2]>) {
    let t = tick as f64 * DT;
    let phase = t * (1.3 + arm as f64) + 0.1;
    let q: Vec<f64> = (0..3).map(|j| (phase + j as f64).sin() / 3.0).collect();
    let qd: Vec<f64> = (0..3)
        .map(|j| (phase + j as f64).cos() * (1.3 + arm as f64) / 3.0)
        .collect();
    let joints = joint_points(arm, &q);
    let x = joints[3];
    let active = t < 1.0;
    let g = goal(arm);
    let state = ArmState {
        t,
        tick,
        q: q.clone(),
        qd,
        x,
        xd: [phase.cos() * 0.1, -phase.sin() * 0.1],
        goal: active.then_some(g),
        error: active.then(|| ((x[0] - g[0]).powi(2) + (x[1] - g[1]).powi(2)).sqrt()),
    };
    let command = ArmCommand {
        t,
        tick,
        tau: q.iter().map(|v| -3.7 * v + 1e-7 * t).collect(),
    };
    let tbg = TbgState {
        t,
        tick,
        task: active.then_some(0),
        phase: if active { "move" } else { "hold" }.into(),
        xi: (t.min(1.0) * std::f64::consts::PI).sin(),
        s: t.min(1.0),
        a: 1.0 / (1.0 + t),
        zeta: 0.5,
        q_subtask: q.iter().map(|v| v * v).sum(),
    };
    (state, command, tbg, joints)
}

/// Writes one control tick of both arms (state, command, TBG), a clearance and a scene
/// (both decimated by the log), and the events of the synthetic run.
pub fn tick(log: &mut RunLog, tick: u64, w: &mut Written) {
    let t = tick as f64 * DT;
    if tick == 0 {
        log.schedule(&schedule()).unwrap();
        w.order.push("/schedule".into());
    }
    let mut pts = Vec::new();
    for arm in 0..ARMS.len() {
        let (state, command, tbg, joints) = arm_records(arm, tick);
        log.arm_state(arm, &state).unwrap();
        log.arm_command(arm, &command).unwrap();
        log.tbg(arm, &tbg).unwrap();
        w.states[arm].push(state);
        w.commands[arm].push(command);
        w.tbgs[arm].push(tbg);
        for topic in ["state", "command", "tbg"] {
            w.order.push(format!("/arm/{}/{topic}", ARMS[arm]));
        }
        pts.push(joints);
    }
    if log.clearance_due(t) {
        let rec = ClearanceRecord {
            t,
            tick,
            pairs: vec![
                PairDistance {
                    pair: "left-right".into(),
                    clearance: 0.3 + 0.1 * (t * 2.0).sin(),
                },
                PairDistance {
                    pair: "left-obstacle0".into(),
                    clearance: -0.01 + t / 7.0,
                },
            ],
        };
        log.clearance(&rec).unwrap();
        w.clearances.push(rec);
        w.order.push("/clearance".into());
    }
    if log.scene_due(t) {
        w.scenes += 1;
        w.order.push("/scene".into());
    }
    log.scene(t, tick, &pts).unwrap();

    let mut event = |kind: &str, arm: Option<usize>, level: Level, message: &str| {
        let rec = EventRecord {
            t,
            kind: kind.into(),
            arm: arm.map(|a| ARMS[a].to_string()),
            task: arm.map(|_| 0),
            level,
            message: message.into(),
        };
        log.event(&rec).unwrap();
        w.events.push(rec);
        w.order.push("/events".into());
        w.order.push("/log".into());
    };
    match tick {
        0 => {
            event("task_start", Some(0), Level::Info, "start");
            event("task_start", Some(1), Level::Info, "start");
        }
        1000 => {
            event("arrival", Some(0), Level::Info, "reached goal");
            event("arrival", Some(1), Level::Info, "reached goal");
        }
        1500 => event(
            "contact",
            None,
            Level::Warning,
            "near miss \"left-obstacle0\"",
        ),
        1800 => event("fault", Some(1), Level::Error, "late answer"),
        2000 => event("stop", None, Level::Debug, "end of run"),
        _ => {}
    }
}

pub fn results() -> BTreeMap<String, String> {
    BTreeMap::from([
        ("status".into(), "ok".into()),
        ("max_error".into(), "1.5e-6".into()),
    ])
}

/// Writes ticks `0..=last` to a finished log at `path`.
pub fn write_finished(path: &Path, options: &LogOptions, last: u64) -> Written {
    let mut log = create(path, options);
    let mut w = Written::new();
    for k in 0..=last {
        tick(&mut log, k, &mut w);
    }
    log.finish(&results()).unwrap();
    w
}
