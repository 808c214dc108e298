//! A run's MCAP log (the records are `kairos-log`'s): the observer that writes it during a
//! run, and `kairos inspect`, which recomputes the physics summary from a log alone.
//!
//! A log carries two attachments: the scenario file as given, and `config.json`, the
//! resolved configuration — the duration and every task's start and `t_f` after scheduling,
//! exact (JSON numbers round-trip `f64`). With them and the per-tick state, command and TBG
//! records, [`recompute`] rebuilds the run's summary with the same monitors the run used,
//! so a log's recomputed summary equals the run's own.

mod contacts;
mod inspect;
mod observer;

pub use inspect::{Gap, InspectError, Inspection, LoggedRun, Recomputed, inspect, load, recompute};
pub use observer::{LogObserver, StartError};

use crate::timing::Timing;
pub use kairos_contract::{Coupling, RunMode};
use kairos_control::{Phase, TimedTask};
use kairos_geometry::Obstacle;
use kairos_log::{ArmGeometry, LayoutArm, LayoutSpec, ObstacleGeometry, SceneInfo};
use kairos_scenario::Scenario;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Name of the resolved-configuration attachment.
pub const CONFIG_ATTACHMENT: &str = "config.json";

/// The resolved configuration of a run (attachment `config.json`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunConfig {
    /// Scenario name.
    pub scenario: String,
    /// The attachment holding the scenario file as given.
    pub scenario_attachment: String,
    /// Control period \[s\].
    pub dt: f64,
    /// Simulated duration \[s\] (after scheduling).
    pub duration: f64,
    /// Coupling.
    pub coupling: Coupling,
    /// `in-process`, `lock-step` or `realtime`.
    pub mode: RunMode,
    /// Clearance margin \[m\].
    pub margin: f64,
    /// Per arm, its tasks' timing.
    pub arms: Vec<ArmConfig>,
}

/// One arm's resolved tasks.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ArmConfig {
    /// Arm name.
    pub name: String,
    /// Joints.
    pub dof: usize,
    /// Per task: goal, absolute start, `t_f`.
    pub tasks: Vec<TimedTask>,
}

/// What the run log records about the run itself (metadata `run`).
#[derive(Debug, Clone)]
pub struct RunInfo {
    /// `in-process`, `lock-step` or `realtime`.
    pub mode: RunMode,
    /// The plant and its options.
    pub plant: kairos_contract::PlantSpec,
    /// Wait strategy (multi-process) or `none`.
    pub wait: String,
    /// Why the runtime chose the wait strategy (when the user did not): the log's
    /// `wait_reason` metadata.
    pub wait_reason: Option<String>,
}

pub(crate) fn phase_name(p: Phase) -> &'static str {
    match p {
        Phase::Waiting => "waiting",
        Phase::Moving => "moving",
        Phase::Holding => "holding",
    }
}

pub(crate) fn phase_of(name: &str) -> Phase {
    match name {
        "moving" => Phase::Moving,
        "holding" => Phase::Holding,
        _ => Phase::Waiting,
    }
}

/// The resolved configuration of a run of `scenario` with `timing`.
pub fn config(scenario: &Scenario, timing: &Timing, attachment: &str, mode: RunMode) -> RunConfig {
    RunConfig {
        scenario: scenario.name.clone(),
        scenario_attachment: attachment.to_owned(),
        dt: scenario.dt,
        duration: timing.duration,
        coupling: scenario.coupling,
        mode,
        margin: scenario.margin,
        arms: scenario
            .arms
            .iter()
            .zip(&timing.arms)
            .map(|(a, tasks)| ArmConfig {
                name: a.name.clone(),
                dof: a.arm.dof(),
                tasks: tasks.clone(),
            })
            .collect(),
    }
}

pub(crate) fn scene(s: &Scenario) -> SceneInfo {
    SceneInfo {
        arms: s
            .arms
            .iter()
            .map(|a| ArmGeometry {
                name: a.name.clone(),
                base: [a.arm.base().x, a.arm.base().y],
                link_radius: a.arm.links().iter().map(|l| l.radius).collect(),
                goals: a.tasks.iter().map(|t| [t.goal.x, t.goal.y]).collect(),
            })
            .collect(),
        obstacles: s
            .obstacles
            .iter()
            .map(|o| match *o {
                Obstacle::Circle { center, radius } => ObstacleGeometry::Circle {
                    center: [center.x, center.y],
                    radius,
                },
                Obstacle::Box {
                    center,
                    half_extents,
                    angle,
                } => ObstacleGeometry::Box {
                    center: [center.x, center.y],
                    half_extents: [half_extents.x, half_extents.y],
                    angle,
                },
            })
            .collect(),
    }
}

/// What the Foxglove layout of a scenario's logs needs: arm names, joint counts, torque
/// limits, the margin, the pairs on `/clearance` (the collision monitor's names), and the
/// cell's centre and extent (bases with their reach, obstacles) for the 3D view.
pub fn layout_spec(s: &Scenario) -> LayoutSpec {
    let monitor = crate::monitor::ClearanceMonitor::new(s);
    let (mut lo, mut hi) = ([f64::INFINITY; 2], [f64::NEG_INFINITY; 2]);
    let mut cover = |c: [f64; 2], r: f64| {
        for k in 0..2 {
            lo[k] = lo[k].min(c[k] - r);
            hi[k] = hi[k].max(c[k] + r);
        }
    };
    for a in &s.arms {
        let reach: f64 = a.arm.links().iter().map(|l| l.length + l.radius).sum();
        cover([a.arm.base().x, a.arm.base().y], reach);
    }
    for o in &s.obstacles {
        match *o {
            Obstacle::Circle { center, radius } => cover([center.x, center.y], radius),
            Obstacle::Box {
                center,
                half_extents,
                ..
            } => {
                cover([center.x, center.y], half_extents.norm());
            }
        }
    }
    let (centre, extent) = if lo[0] <= hi[0] && lo[1] <= hi[1] {
        (
            [0.5 * (lo[0] + hi[0]), 0.5 * (lo[1] + hi[1])],
            (hi[0] - lo[0]).max(hi[1] - lo[1]),
        )
    } else {
        ([0.0, 0.0], 1.0)
    };
    LayoutSpec {
        scenario: s.name.clone(),
        arms: s
            .arms
            .iter()
            .map(|a| LayoutArm {
                name: a.name.clone(),
                dof: a.arm.dof(),
                tau_max: a
                    .tau_max
                    .map(|t| t.iter().take(a.arm.dof()).copied().collect()),
            })
            .collect(),
        margin: s.margin,
        arm_pairs: monitor.names_of(true).map(String::from).collect(),
        obstacle_pairs: monitor.names_of(false).map(String::from).collect(),
        centre,
        extent,
    }
}

/// The scenario attachment's name: the file name of the scenario's label (the built-in
/// cell's label is `<built-in default cell: scenarios/cell/handover.toml>`), or
/// `scenario.toml` when the label names no `.toml` file.
pub(crate) fn attachment_name(label: &str) -> String {
    Path::new(label.trim_end_matches('>'))
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .filter(|n| n.ends_with(".toml"))
        .unwrap_or_else(|| "scenario.toml".to_owned())
}

/// The git commit this binary was built from, if the build knew it.
pub fn git_commit() -> Option<&'static str> {
    option_env!("KAIROS_GIT_COMMIT").filter(|c| !c.is_empty())
}

#[cfg(test)]
mod tests {
    use super::attachment_name;

    #[test]
    fn the_scenario_attachment_is_named_after_its_file() {
        assert_eq!(
            attachment_name("scenarios/cell/crossing.toml"),
            "crossing.toml"
        );
        assert_eq!(
            attachment_name("<built-in default cell: scenarios/cell/handover.toml>"),
            "handover.toml"
        );
        assert_eq!(attachment_name("<bench cell, 4 arms>"), "scenario.toml");
    }
}
