//! The `/scene` topic: a complete `foxglove.SceneUpdate` per frame, in the world frame
//! `"world"` on the plane z = 0.
//!
//! Entities (each replaces the previous one with the same id):
//! - `arm/<name>`: a LINE_STRIP through the joint points (base → end effector), as thick as
//!   the mean link diameter, spheres at the joints (the link's diameter, so strip and spheres
//!   draw the capsules), and the arm's name as a billboard text at the base;
//! - `goals/<name>`: small spheres at the arm's goals;
//! - `obstacles`: circles as flat cylinders, boxes as flat cubes, just below z = 0.
//!
//! Every field the official schema marks required is written, poses with all four quaternion
//! components.

use serde::ser::{Serialize, SerializeSeq, Serializer};
use serde::{Deserialize, Serialize as DeriveSerialize};

/// The static geometry of the cell, given when the log is created.
#[derive(Debug, Clone, Default, PartialEq, DeriveSerialize, Deserialize)]
pub struct SceneInfo {
    /// The arms, in the order of the joint points given to
    /// [`RunLog::scene`](crate::RunLog::scene); empty, or the logged arms in their order.
    pub arms: Vec<ArmGeometry>,
    /// Fixed obstacles.
    pub obstacles: Vec<ObstacleGeometry>,
}

/// One arm's drawing parameters.
#[derive(Debug, Clone, PartialEq, DeriveSerialize, Deserialize)]
pub struct ArmGeometry {
    /// Arm name (must match the logged arm's name).
    pub name: String,
    /// Base position, m.
    pub base: [f64; 2],
    /// Capsule radius of each link, base first, m. Missing entries repeat the last one
    /// (0.02 m when empty).
    pub link_radius: Vec<f64>,
    /// Goals of the arm's tasks, m.
    pub goals: Vec<[f64; 2]>,
}

/// A fixed obstacle.
#[derive(Debug, Clone, PartialEq, DeriveSerialize, Deserialize)]
pub enum ObstacleGeometry {
    /// A disc.
    Circle {
        /// Centre, m.
        center: [f64; 2],
        /// Radius, m.
        radius: f64,
    },
    /// A rectangle.
    Box {
        /// Centre, m.
        center: [f64; 2],
        /// Half width and half height before rotation, m.
        half_extents: [f64; 2],
        /// Rotation about +z, rad.
        angle: f64,
    },
}

/// Link radius drawn when an arm gives none, m.
const DEFAULT_RADIUS: f64 = 0.02;
/// Height of the flat obstacle solids, m.
const OBSTACLE_HEIGHT: f64 = 0.01;
/// Arm colours (Tableau 10), cycled.
const PALETTE: [[f64; 3]; 10] = [
    [0.122, 0.467, 0.706],
    [1.000, 0.498, 0.055],
    [0.173, 0.627, 0.173],
    [0.839, 0.153, 0.157],
    [0.580, 0.404, 0.741],
    [0.549, 0.337, 0.294],
    [0.890, 0.467, 0.761],
    [0.498, 0.498, 0.498],
    [0.737, 0.741, 0.133],
    [0.090, 0.745, 0.812],
];

impl SceneInfo {
    /// The first NaN or infinite number, as (field, value).
    pub(crate) fn non_finite(&self) -> Option<(String, f64)> {
        use crate::records::slice;
        self.arms
            .iter()
            .enumerate()
            .find_map(|(i, a)| {
                slice(&format!("scene.arms[{i}].base"), &a.base)
                    .or_else(|| slice(&format!("scene.arms[{i}].link_radius"), &a.link_radius))
                    .or_else(|| {
                        a.goals
                            .iter()
                            .enumerate()
                            .find_map(|(j, g)| slice(&format!("scene.arms[{i}].goals[{j}]"), g))
                    })
            })
            .or_else(|| {
                self.obstacles.iter().enumerate().find_map(|(i, o)| {
                    let f = format!("scene.obstacles[{i}]");
                    match o {
                        ObstacleGeometry::Circle { center, radius } => {
                            slice(&f, &[center[0], center[1], *radius])
                        }
                        ObstacleGeometry::Box {
                            center,
                            half_extents,
                            angle,
                        } => slice(
                            &f,
                            &[
                                center[0],
                                center[1],
                                half_extents[0],
                                half_extents[1],
                                *angle,
                            ],
                        ),
                    }
                })
            })
    }
}

/// An always-empty JSON array, for the primitive lists the scene does not use.
struct NoItems;

impl Serialize for NoItems {
    fn serialize<S: Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_seq(Some(0))?.end()
    }
}

/// Foxglove `time`: seconds and nanoseconds.
#[derive(DeriveSerialize)]
pub(crate) struct Time {
    sec: u64,
    nsec: u32,
}

impl Time {
    pub(crate) fn from_ns(ns: u64) -> Self {
        Self {
            sec: ns / 1_000_000_000,
            nsec: (ns % 1_000_000_000) as u32,
        }
    }
}

#[derive(DeriveSerialize, Clone, Copy)]
struct Vector3 {
    x: f64,
    y: f64,
    z: f64,
}

#[derive(DeriveSerialize, Clone, Copy)]
struct Quaternion {
    x: f64,
    y: f64,
    z: f64,
    w: f64,
}

#[derive(DeriveSerialize, Clone, Copy)]
struct Pose {
    position: Vector3,
    orientation: Quaternion,
}

#[derive(DeriveSerialize, Clone, Copy)]
struct Color {
    r: f64,
    g: f64,
    b: f64,
    a: f64,
}

#[derive(DeriveSerialize)]
struct KeyValuePair<'a> {
    key: &'a str,
    value: String,
}

#[derive(DeriveSerialize)]
struct LinePrimitive {
    #[serde(rename = "type")]
    kind: u8,
    pose: Pose,
    thickness: f64,
    scale_invariant: bool,
    points: Vec<Vector3>,
    color: Color,
    colors: NoItems,
    indices: NoItems,
}

/// Sphere and cube primitives have the same fields.
#[derive(DeriveSerialize)]
struct SolidPrimitive {
    pose: Pose,
    size: Vector3,
    color: Color,
}

#[derive(DeriveSerialize)]
struct CylinderPrimitive {
    pose: Pose,
    size: Vector3,
    bottom_scale: f64,
    top_scale: f64,
    color: Color,
}

#[derive(DeriveSerialize)]
struct TextPrimitive<'a> {
    pose: Pose,
    billboard: bool,
    font_size: f64,
    scale_invariant: bool,
    color: Color,
    text: &'a str,
}

#[derive(DeriveSerialize)]
struct Duration {
    sec: i64,
    nsec: u32,
}

#[derive(DeriveSerialize)]
struct SceneEntity<'a> {
    timestamp: Time,
    frame_id: &'static str,
    id: String,
    lifetime: Duration,
    frame_locked: bool,
    metadata: Vec<KeyValuePair<'a>>,
    arrows: NoItems,
    cubes: Vec<SolidPrimitive>,
    spheres: Vec<SolidPrimitive>,
    cylinders: Vec<CylinderPrimitive>,
    lines: Vec<LinePrimitive>,
    triangles: NoItems,
    texts: Vec<TextPrimitive<'a>>,
    models: NoItems,
}

#[derive(DeriveSerialize)]
struct SceneUpdate<'a> {
    deletions: NoItems,
    entities: Vec<SceneEntity<'a>>,
}

const IDENTITY: Quaternion = Quaternion {
    x: 0.0,
    y: 0.0,
    z: 0.0,
    w: 1.0,
};

fn at(x: f64, y: f64, z: f64) -> Pose {
    Pose {
        position: Vector3 { x, y, z },
        orientation: IDENTITY,
    }
}

fn color(i: usize, a: f64) -> Color {
    let [r, g, b] = PALETTE[i % PALETTE.len()];
    Color { r, g, b, a }
}

fn cube(d: f64) -> Vector3 {
    Vector3 { x: d, y: d, z: d }
}

fn radius(arm: &ArmGeometry, link: usize) -> f64 {
    arm.link_radius
        .get(link)
        .or(arm.link_radius.last())
        .copied()
        .unwrap_or(DEFAULT_RADIUS)
}

fn mean_radius(arm: &ArmGeometry) -> f64 {
    if arm.link_radius.is_empty() {
        DEFAULT_RADIUS
    } else {
        arm.link_radius.iter().sum::<f64>() / arm.link_radius.len() as f64
    }
}

fn new_entity(t_ns: u64, id: String, metadata: Vec<KeyValuePair<'_>>) -> SceneEntity<'_> {
    SceneEntity {
        timestamp: Time::from_ns(t_ns),
        frame_id: "world",
        id,
        lifetime: Duration { sec: 0, nsec: 0 },
        frame_locked: false,
        metadata,
        arrows: NoItems,
        cubes: Vec::new(),
        spheres: Vec::new(),
        cylinders: Vec::new(),
        lines: Vec::new(),
        triangles: NoItems,
        texts: Vec::new(),
        models: NoItems,
    }
}

/// Serialises the scene at log time `t_ns` into `out`; `points[i]` are the joint points of
/// `info.arms[i]`, base first (the caller checks the counts and finiteness).
pub(crate) fn write_scene(
    out: &mut Vec<u8>,
    info: &SceneInfo,
    t_ns: u64,
    tick: u64,
    points: &[Vec<[f64; 2]>],
) -> serde_json::Result<()> {
    let entity = |id: String, metadata| new_entity(t_ns, id, metadata);

    let mut entities = Vec::with_capacity(2 * info.arms.len() + 1);
    for (i, (arm, pts)) in info.arms.iter().zip(points).enumerate() {
        let c = color(i, 1.0);
        let mut e = entity(
            format!("arm/{}", arm.name),
            vec![
                KeyValuePair {
                    key: "arm",
                    value: arm.name.clone(),
                },
                KeyValuePair {
                    key: "tick",
                    value: tick.to_string(),
                },
            ],
        );
        e.lines.push(LinePrimitive {
            kind: 0,
            pose: at(0.0, 0.0, 0.0),
            thickness: 2.0 * mean_radius(arm),
            scale_invariant: false,
            points: pts
                .iter()
                .map(|p| Vector3 {
                    x: p[0],
                    y: p[1],
                    z: 0.0,
                })
                .collect(),
            color: c,
            colors: NoItems,
            indices: NoItems,
        });
        // Joint j joins links j - 1 and j: draw it as wide as the wider of the two.
        e.spheres = pts
            .iter()
            .enumerate()
            .map(|(j, p)| {
                let r = radius(arm, j).max(if j > 0 { radius(arm, j - 1) } else { 0.0 });
                SolidPrimitive {
                    pose: at(p[0], p[1], 0.0),
                    size: cube(2.0 * r),
                    color: c,
                }
            })
            .collect();
        e.texts.push(TextPrimitive {
            pose: at(arm.base[0], arm.base[1], 4.0 * mean_radius(arm)),
            billboard: true,
            font_size: 14.0,
            scale_invariant: true,
            color: c,
            text: &arm.name,
        });
        entities.push(e);

        let mut g = entity(format!("goals/{}", arm.name), Vec::new());
        let d = 3.0 * mean_radius(arm);
        g.spheres = arm
            .goals
            .iter()
            .map(|p| SolidPrimitive {
                pose: at(p[0], p[1], 0.0),
                size: cube(d),
                color: color(i, 0.5),
            })
            .collect();
        entities.push(g);
    }

    let grey = Color {
        r: 0.35,
        g: 0.35,
        b: 0.35,
        a: 1.0,
    };
    let z = -OBSTACLE_HEIGHT / 2.0;
    let mut o = entity("obstacles".to_string(), Vec::new());
    for ob in &info.obstacles {
        match *ob {
            ObstacleGeometry::Circle { center, radius } => o.cylinders.push(CylinderPrimitive {
                pose: at(center[0], center[1], z),
                size: Vector3 {
                    x: 2.0 * radius,
                    y: 2.0 * radius,
                    z: OBSTACLE_HEIGHT,
                },
                bottom_scale: 1.0,
                top_scale: 1.0,
                color: grey,
            }),
            ObstacleGeometry::Box {
                center,
                half_extents,
                angle,
            } => o.cubes.push(SolidPrimitive {
                pose: Pose {
                    position: Vector3 {
                        x: center[0],
                        y: center[1],
                        z,
                    },
                    orientation: Quaternion {
                        x: 0.0,
                        y: 0.0,
                        z: (angle / 2.0).sin(),
                        w: (angle / 2.0).cos(),
                    },
                },
                size: Vector3 {
                    x: 2.0 * half_extents[0],
                    y: 2.0 * half_extents[1],
                    z: OBSTACLE_HEIGHT,
                },
                color: grey,
            }),
        }
    }
    entities.push(o);

    serde_json::to_writer(
        out,
        &SceneUpdate {
            deletions: NoItems,
            entities,
        },
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde_json::Value;

    fn info() -> SceneInfo {
        SceneInfo {
            arms: vec![ArmGeometry {
                name: "a".into(),
                base: [0.0, 0.0],
                link_radius: vec![0.05, 0.04],
                goals: vec![[1.0, 1.0]],
            }],
            obstacles: vec![
                ObstacleGeometry::Circle {
                    center: [0.5, 0.5],
                    radius: 0.1,
                },
                ObstacleGeometry::Box {
                    center: [-0.5, 0.5],
                    half_extents: [0.1, 0.2],
                    angle: std::f64::consts::FRAC_PI_2,
                },
            ],
        }
    }

    #[test]
    fn scene_has_arm_goal_and_obstacle_entities_with_full_poses() {
        let mut out = Vec::new();
        let pts = vec![vec![[0.0, 0.0], [0.5, 0.0], [0.5, 0.5]]];
        write_scene(&mut out, &info(), 1_500_000_000, 1500, &pts).unwrap();
        let v: Value = serde_json::from_slice(&out).unwrap();
        let ents = v["entities"].as_array().unwrap();
        let ids: Vec<_> = ents.iter().map(|e| e["id"].as_str().unwrap()).collect();
        assert_eq!(ids, ["arm/a", "goals/a", "obstacles"]);
        let arm = &ents[0];
        assert_eq!(
            arm["timestamp"],
            serde_json::json!({"sec": 1, "nsec": 500_000_000})
        );
        assert_eq!(arm["lines"][0]["points"].as_array().unwrap().len(), 3);
        assert_eq!(arm["spheres"].as_array().unwrap().len(), 3);
        // The elbow joins a 0.05 and a 0.04 link: drawn 0.1 wide.
        assert_eq!(arm["spheres"][1]["size"]["x"], 0.1);
        assert_eq!(arm["lines"][0]["pose"]["orientation"]["w"], 1.0);
        let cube = &ents[2]["cubes"][0];
        let q = &cube["pose"]["orientation"];
        assert!((q["z"].as_f64().unwrap() - 0.5f64.sqrt()).abs() < 1e-12);
        assert!((q["w"].as_f64().unwrap() - 0.5f64.sqrt()).abs() < 1e-12);
        assert_eq!(ents[2]["cylinders"][0]["size"]["x"], 0.2);
    }
}
