//! The file's schema as serde reads it, before validation. Every table denies unknown
//! keys; optional keys get their defaults in `validate`.

use crate::Coupling;
use kairos_plant::PlantKind;
use serde::Deserialize;

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    pub name: String,
    pub dt: f64,
    pub duration: Option<f64>,
    pub gravity: Option<Vec<f64>>,
    #[serde(default)]
    pub coupling: Coupling,
    pub plant: Option<Plant>,
    pub margin: Option<f64>,
    #[serde(default)]
    pub obstacles: Vec<Obstacle>,
    pub arms: Vec<Arm>,
    #[serde(default)]
    pub disturbances: Vec<Disturbance>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DisturbanceKind {
    LateStart,
    Pause,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Disturbance {
    pub kind: DisturbanceKind,
    /// `late_start`: "arm/k".
    pub task: Option<String>,
    /// `late_start`: [s].
    pub delay: Option<f64>,
    /// `pause`: arm name.
    pub arm: Option<String>,
    /// `pause`: absolute time [s].
    pub at: Option<f64>,
    /// `pause`: [s].
    pub duration: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    Circle,
    Box,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    pub shape: Shape,
    pub center: Vec<f64>,
    pub radius: Option<f64>,
    pub half_extents: Option<Vec<f64>>,
    pub angle: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Arm {
    pub name: String,
    pub base: Option<Vec<f64>>,
    pub q0: Vec<f64>,
    pub links: Vec<Link>,
    pub controller: Controller,
    pub subtask: Option<Subtask>,
    pub tau_max: Option<Vec<f64>>,
    #[serde(default)]
    pub tasks: Vec<Task>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Link {
    pub length: f64,
    pub mass: f64,
    pub com: f64,
    pub inertia: f64,
    pub radius: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum ControllerKind {
    Tbg,
    Apf,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Controller {
    pub kind: ControllerKind,
    pub p: Option<f64>,
    pub beta: Option<f64>,
    pub alpha: Option<f64>,
    pub k1: Vec<f64>,
    pub k2: Vec<f64>,
    pub k3: Vec<f64>,
    pub zeta_rate: Option<f64>,
    pub a_max: Option<f64>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SubtaskKind {
    None,
    Manipulability,
    JointLimits,
    JointTarget,
    Clearance,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Subtask {
    pub kind: SubtaskKind,
    /// `joint_target`: one joint (from 1) …
    pub joint: Option<usize>,
    /// … and its target [rad].
    pub target: Option<f64>,
    /// `joint_target`: several joints (from 1) …
    pub joints: Option<Vec<usize>>,
    /// … their targets [rad] …
    pub targets: Option<Vec<f64>>,
    /// … and weights (default 1).
    pub weights: Option<Vec<f64>>,
    /// `joint_limits`: lower limits per joint [rad].
    pub lower: Option<Vec<f64>>,
    /// `joint_limits`: upper limits per joint [rad].
    pub upper: Option<Vec<f64>>,
    /// `clearance`: weight of the obstacle potential.
    pub gain: Option<f64>,
    /// `clearance`: distance beyond which an obstacle has no effect [m].
    pub influence: Option<f64>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Task {
    pub goal: Vec<f64>,
    pub t_f: Option<f64>,
    pub start: Option<f64>,
    pub hold: Option<f64>,
    pub sync: Option<String>,
    pub after: Option<String>,
    pub deadline: Option<f64>,
    pub arrival_tolerance: Option<f64>,
}

/// `plant = "rapier"`, or a table: `plant = { kind = "rapier", substeps = 4 }` / `[plant]`.
#[derive(Debug, Default)]
pub struct Plant {
    pub kind: Option<PlantKind>,
    pub substeps: Option<i64>,
    pub contacts: Option<bool>,
}

impl<'de> Deserialize<'de> for Plant {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        struct V;
        impl<'de> serde::de::Visitor<'de> for V {
            type Value = Plant;

            fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
                f.write_str("a plant name (\"exact\" or \"rapier\") or a table with kind, substeps, contacts")
            }

            fn visit_str<E: serde::de::Error>(self, v: &str) -> Result<Plant, E> {
                let kind = PlantKind::deserialize(serde::de::value::StrDeserializer::<E>::new(v))?;
                Ok(Plant {
                    kind: Some(kind),
                    ..Plant::default()
                })
            }

            fn visit_map<A: serde::de::MapAccess<'de>>(
                self,
                mut map: A,
            ) -> Result<Plant, A::Error> {
                const FIELDS: &[&str] = &["kind", "substeps", "contacts"];
                let mut p = Plant::default();
                while let Some(key) = map.next_key::<String>()? {
                    match key.as_str() {
                        "kind" => p.kind = Some(map.next_value()?),
                        "substeps" => p.substeps = Some(map.next_value()?),
                        "contacts" => p.contacts = Some(map.next_value()?),
                        other => return Err(serde::de::Error::unknown_field(other, FIELDS)),
                    }
                }
                Ok(p)
            }
        }
        d.deserialize_any(V)
    }
}
