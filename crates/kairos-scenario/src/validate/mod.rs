//! Checks every value of a deserialised scenario and resolves defaults.
//!
//! [`scenario`] is the driver: it checks the cell, then each arm, then the cell's timing,
//! plant, disturbances and `[schedule]`, in that order (the first value refused is the
//! error). Each room does one job:
//!
//! - `check`: the vocabulary of every check (`Check`: a refusal names file, line, column
//!   and field; the magnitudes of `Bound`; `num` for numbers in words);
//! - `names`: the scenario's and arms' names, references to arms and tasks by name;
//! - `cell`: `dt`, `duration`, `gravity`, `margin` and the obstacles;
//! - `arm`: one arm, its links, joint limits, torque limits and tasks;
//! - `posture`: its start posture (within limits, links apart, not singular);
//! - `controller`: its controller and subtask tables;
//! - `task`: one task (goal, times, sync, `after`);
//! - `timing`: the cell's timing as a whole (an apf cell is not scheduled, the run within
//!   the tick bounds and its duration) and `[schedule]`;
//! - `plant`: the physics plant and its options;
//! - `disturbance`: `[[disturbances]]`.
//!
//! Every bound a value is checked against is a constant of [`crate::limits`].

mod arm;
mod cell;
mod check;
mod controller;
mod disturbance;
mod names;
mod plant;
mod posture;
mod task;
mod timing;

pub use arm::DEFAULT_RADIUS;
pub use controller::{DEFAULT_CLEARANCE_GAIN, DEFAULT_INFLUENCE};
pub use disturbance::{check_disturbances_within, extra_time};

use crate::limits::{MAX_ARMS, MAX_OBSTACLES};
use crate::{Origin, Scenario, Source, raw};
use check::{Check, Result};
use std::sync::Arc;

/// Checks `raw`, read from `source`, and resolves its defaults; the first value refused
/// is the error.
pub fn scenario(source: Arc<Source>, raw: raw::Scenario) -> Result<Scenario> {
    let src = &*source;
    let mut c = Check::new(src);
    names::scenario_name(&c, &raw.name)?;
    let dt = cell::dt(&c, raw.dt)?;
    c.count("arms", raw.arms.len(), MAX_ARMS, "arms")?;
    c.count("obstacles", raw.obstacles.len(), MAX_OBSTACLES, "obstacles")?;
    c.limit_run(raw.arms.len(), dt);
    let duration = cell::duration(&c, raw.duration, dt)?;
    let gravity = cell::gravity(&c, raw.gravity.as_deref())?;
    let margin = cell::margin(&c, raw.margin)?;
    let obstacles = cell::obstacles(&c, &raw.obstacles)?;
    if raw.arms.is_empty() {
        return Err(c.err("arms", "a scenario needs at least one arm"));
    }
    names::unique_arm_names(&c, &raw.arms)?;
    let names = names::known(&raw.arms);
    let mut arms = Vec::with_capacity(raw.arms.len());
    for (i, a) in raw.arms.into_iter().enumerate() {
        let p = format!("arms[{i}]");
        arms.push(arm::arm(&c, &p, i, a, gravity, dt, &obstacles, &names)?);
    }
    timing::apf_not_scheduled(&c, &arms)?;
    let fixed_end = timing::fixed_end(&arms);
    match duration {
        None => timing::settles_within_bounds(&c, &arms, dt)?,
        Some(d) => timing::arrives_within(&c, &arms, d, fixed_end, dt)?,
    }
    let plant = plant::plant(&c, raw.plant.as_ref(), raw.coupling)?;
    let disturbances = disturbance::disturbances(&c, &raw.disturbances, &names, duration, &arms)?;
    let schedule = timing::schedule_settings(&c, raw.schedule.as_ref())?;
    Ok(Scenario {
        schedule,
        name: raw.name,
        dt,
        duration: duration.unwrap_or(fixed_end + extra_time(&disturbances) + crate::SETTLE_TIME),
        duration_given: duration.is_some(),
        margin,
        obstacles,
        gravity,
        coupling: raw.coupling,
        plant,
        arms,
        disturbances,
        origin: Origin(source.clone()),
    })
}
