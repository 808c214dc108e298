//! The `[cells]` table of a sweep file: random cells from the seeded generator
//! ([`kairos_random::cells`]) as the sweep's bases, one per cell, each with its own seed
//! from the sweep's seed and the cell's index.

use crate::file::Base;
use kairos_random::{CellParams, cells, mix};
use kairos_scenario::{Scenario, ScenarioError, Source};
use schemars::JsonSchema;
use serde::Deserialize;
use std::path::Path;

/// The stream of the cells' seeds (the axes' draws use streams 0, 1, … of the same seed).
const CELL_STREAM: u64 = 0xCE11_5EED;

/// More cells than this is a typo, not a study (and a memory bill: cells are held, and
/// each is a variant at least).
const MAX_CELLS: u64 = crate::file::MAX_VARIANTS;

/// More arms than this is a typo (the generator puts them on one line).
const MAX_ARMS: usize = 64;

/// The `[cells]` table as written; absent keys take the generator's defaults. Ranges are
/// `[lo, hi]`, inclusive, drawn per cell.
#[derive(Debug, Deserialize, JsonSchema)]
#[serde(deny_unknown_fields)]
#[schemars(rename = "Cells")]
pub(crate) struct RawCells {
    /// Number of cells, 1 to 1 000 000.
    #[schemars(range(min = 1, max = MAX_CELLS))]
    count: u64,
    /// Arms per cell [lo, hi] (default [2, 6]; at most 64).
    arms: Option<[usize; 2]>,
    /// Tasks per arm [lo, hi] (default [1, 3]; 1 to 100).
    tasks: Option<[usize; 2]>,
    /// Obstacles per cell [lo, hi] (default [0, 2]; at most 100).
    obstacles: Option<[usize; 2]>,
    /// Control period of every cell [s] (default 0.001).
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    dt: Option<f64>,
    /// Clearance margin of every cell [m] (default 0.04).
    #[schemars(extend("exclusiveMinimum" = 0.0))]
    margin: Option<f64>,
    /// Distance between neighbouring bases [lo, hi] [m] (default [1.9, 2.5]).
    spacing: Option<[f64; 2]>,
    /// Obstacle centre height [lo, hi] [m] (default [1.9, 2.3]).
    obstacle_height: Option<[f64; 2]>,
    /// Obstacle radius [lo, hi] [m] (default [0.05, 0.15]).
    obstacle_radius: Option<[f64; 2]>,
    /// Goal distance from its base [lo, hi] [m] (default [1.2, 1.6]).
    reach: Option<[f64; 2]>,
    /// Every arm's torque limits, joints 1 to 3 [N m] (default [25, 8, 1.5]).
    tau_max: Option<[f64; 3]>,
    /// Chance that an arm runs the manipulability subtask, in [0, 1] (default 0.7).
    #[schemars(range(min = 0.0, max = 1.0))]
    manipulability: Option<f64>,
    /// Chance of a sync pair with the right neighbour, in [0, 1] (default 0.3).
    #[schemars(range(min = 0.0, max = 1.0))]
    sync: Option<f64>,
    /// Chance that a task holds its goal, in [0, 1] (default 0.3).
    #[schemars(range(min = 0.0, max = 1.0))]
    hold: Option<f64>,
    /// Whether every arm gets drawn joint limits (default true).
    joint_limits: Option<bool>,
    /// Smallest distance from a base to its end effector's straight line to a goal [m]
    /// (default 0.75; 0 draws every goal the old way).
    #[schemars(range(min = 0.0))]
    min_chord: Option<f64>,
}

/// The seed of cell `index` of a sweep seeded by `seed`.
pub fn cell_seed(seed: u64, index: u64) -> u64 {
    mix(mix(seed, CELL_STREAM), index)
}

/// Checks the table and draws its cells, the sweep's bases (`cell-I`, located at the
/// sweep file).
pub(crate) fn bases(
    source: &Source,
    path: &Path,
    seed: u64,
    raw: RawCells,
) -> Result<Vec<Base>, ScenarioError> {
    let params = params(source, &raw)?;
    let mut out = Vec::with_capacity(raw.count as usize);
    for i in 0..raw.count {
        let text = cells::cell(cell_seed(seed, i), &params);
        // The generator writes valid scenarios; a parameter that breaks one is the file's error.
        Scenario::parse(path, text.clone())
            .map_err(|e| source.error("cells", format!("cell {i}: {}: {}", e.field, e.reason)))?;
        let doc =
            toml::from_str(&text).map_err(|e| source.error("cells", format!("cell {i}: {e}")))?;
        out.push(Base {
            label: format!("cell-{i}"),
            path: path.to_path_buf(),
            text,
            doc,
        });
    }
    Ok(out)
}

fn params(source: &Source, raw: &RawCells) -> Result<CellParams, ScenarioError> {
    let d = CellParams::default();
    let err = |k: &str, reason: String| source.error(&format!("cells.{k}"), reason);
    if raw.count == 0 || raw.count > MAX_CELLS {
        return Err(err(
            "count",
            format!("expected 1 to {MAX_CELLS}, got {}", raw.count),
        ));
    }
    let counts = |k: &str, v: Option<[usize; 2]>, def: [usize; 2], min: usize, max: usize| {
        let r = v.unwrap_or(def);
        if !(min <= r[0] && r[0] <= r[1] && r[1] <= max) {
            return Err(err(
                k,
                format!(
                    "expected [lo, hi] with {min} <= lo <= hi <= {max}, got [{}, {}]",
                    r[0], r[1]
                ),
            ));
        }
        Ok(r)
    };
    let lengths = |k: &str, v: Option<[f64; 2]>, def: [f64; 2]| {
        let r = v.unwrap_or(def);
        if !(r[0].is_finite() && r[1].is_finite() && 0.0 < r[0] && r[0] <= r[1]) {
            return Err(err(
                k,
                format!(
                    "expected [lo, hi] with 0 < lo <= hi, both finite, got [{}, {}]",
                    r[0], r[1]
                ),
            ));
        }
        Ok(r)
    };
    let chance = |k: &str, v: Option<f64>, def: f64| {
        let x = v.unwrap_or(def);
        if !(0.0..=1.0).contains(&x) {
            return Err(err(k, format!("expected a probability in [0, 1], got {x}")));
        }
        Ok(x)
    };
    let positive = |k: &str, v: Option<f64>, def: f64| {
        let x = v.unwrap_or(def);
        if !(x.is_finite() && x > 0.0) {
            return Err(err(k, format!("expected a finite number > 0, got {x}")));
        }
        Ok(x)
    };
    let tau_max = raw.tau_max.unwrap_or(d.tau_max);
    if let Some(t) = tau_max.iter().find(|t| !(t.is_finite() && **t > 0.0)) {
        return Err(err(
            "tau_max",
            format!("expected finite limits > 0, got {t}"),
        ));
    }
    Ok(CellParams {
        arms: counts("arms", raw.arms, [2, 6], 1, MAX_ARMS)?,
        tasks: counts("tasks", raw.tasks, d.tasks, 1, 100)?,
        obstacles: counts("obstacles", raw.obstacles, d.obstacles, 0, 100)?,
        dt: positive("dt", raw.dt, d.dt)?,
        margin: positive("margin", raw.margin, d.margin)?,
        spacing: lengths("spacing", raw.spacing, d.spacing)?,
        obstacle_height: lengths("obstacle_height", raw.obstacle_height, d.obstacle_height)?,
        obstacle_radius: lengths("obstacle_radius", raw.obstacle_radius, d.obstacle_radius)?,
        reach: lengths("reach", raw.reach, d.reach)?,
        tau_max,
        manipulability: chance("manipulability", raw.manipulability, d.manipulability)?,
        sync: chance("sync", raw.sync, d.sync)?,
        hold: chance("hold", raw.hold, d.hold)?,
        joint_limits: raw.joint_limits.unwrap_or(d.joint_limits),
        min_chord: match raw.min_chord {
            Some(x) if !(x.is_finite() && x >= 0.0) => {
                return Err(err(
                    "min_chord",
                    format!("expected a finite number >= 0, got {x}"),
                ));
            }
            Some(x) => x,
            None => d.min_chord,
        },
    })
}
