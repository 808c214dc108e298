//! Checks every value of a deserialised scenario and resolves defaults.

use crate::limits::{
    MAX_ANGLE, MAX_ARMS, MAX_GRAVITY, MAX_LENGTH, MAX_MAGNITUDE, MAX_OBSTACLES, MAX_SAMPLED_RATE,
    MAX_SUBSTEPS, MAX_TASKS, MIN_DT, MIN_MARGIN, max_ticks, ticks_limit_words,
};
use crate::raw::{self, ControllerKind, SubtaskKind};
use crate::{
    ArmSpec, Coupling, DEFAULT_MARGIN, Disturbance, Obstacle, Origin, PlantKind, PlantSpec,
    Scenario, ScenarioError, Source, TaskSpec,
};
use kairos_control::{
    ApfController, Clearance, Controller, DEFAULT_A_MAX, Gains, JointLimits, Subtask,
    TbgController, check_convergence,
};
use kairos_model::JointLimits as PositionLimits;
use kairos_model::{Arm, JVec, Link, MAX_JOINTS, MIN_JOINTS, Vec2, jvec};
use std::sync::Arc;

/// Default capsule radius of a link [m].
pub const DEFAULT_RADIUS: f64 = 0.05;
/// Default weight of the clearance potential.
pub const DEFAULT_CLEARANCE_GAIN: f64 = 0.01;
/// Default influence distance of the clearance potential [m].
pub const DEFAULT_INFLUENCE: f64 = 0.3;

mod controller;
mod task;

use controller::{controller, subtask};
pub use task::{check_disturbances_within, extra_time};
use task::{disturbance, task};

type Result<T> = std::result::Result<T, ScenarioError>;

struct Check<'a> {
    src: &'a Source,
    /// The longest run the tick bounds allow [s] (infinite until `dt` is known).
    max_time: f64,
    /// That bound in words, for refusals.
    max_time_words: String,
}

impl Check<'_> {
    fn err(&self, field: &str, reason: impl Into<String>) -> ScenarioError {
        self.src.error(field, reason)
    }

    fn finite(&self, field: &str, v: f64) -> Result<f64> {
        if v.is_finite() {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be a finite number, got {v}")))
        }
    }

    fn positive(&self, field: &str, v: f64) -> Result<f64> {
        if self.finite(field, v)? > 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must be positive, got {v}")))
        }
    }

    fn non_negative(&self, field: &str, v: f64) -> Result<f64> {
        if self.finite(field, v)? >= 0.0 {
            Ok(v)
        } else {
            Err(self.err(field, format!("must not be negative, got {v}")))
        }
    }

    /// `v` within `±max` of its `kind` (a bound of [`crate::limits`]).
    fn within(&self, field: &str, v: f64, kind: Bound) -> Result<f64> {
        let (max, words) = kind.limit();
        if self.finite(field, v)?.abs() <= max {
            Ok(v)
        } else {
            Err(self.err(
                field,
                format!("must lie within ±{} {words}, got {}", num(max), num(v)),
            ))
        }
    }

    /// A time of the run [s]: no later than the longest run the tick bounds allow.
    fn time(&self, field: &str, v: f64) -> Result<f64> {
        if v <= self.max_time {
            Ok(v)
        } else {
            Err(self.err(
                field,
                format!(
                    "{} s is longer than the longest run allowed, {}",
                    num(v),
                    self.max_time_words
                ),
            ))
        }
    }

    fn vec2(&self, field: &str, v: &[f64]) -> Result<Vec2> {
        if v.len() != 2 {
            return Err(self.err(field, format!("needs 2 values (x, y), got {}", v.len())));
        }
        for (i, x) in v.iter().enumerate() {
            self.finite(&format!("{field}[{i}]"), *x)?;
        }
        Ok(Vec2::new(v[0], v[1]))
    }

    /// A position or extent [m], each coordinate within [`MAX_LENGTH`].
    fn point(&self, field: &str, v: &[f64]) -> Result<Vec2> {
        let p = self.vec2(field, v)?;
        for i in 0..2 {
            self.within(&format!("{field}[{i}]"), p[i], Bound::Length)?;
        }
        Ok(p)
    }

    fn joints(&self, field: &str, v: &[f64], n: usize) -> Result<JVec> {
        if v.len() != n {
            return Err(self.err(
                field,
                format!("needs one value per joint: {n} values, got {}", v.len()),
            ));
        }
        for (i, x) in v.iter().enumerate() {
            self.finite(&format!("{field}[{i}]"), *x)?;
        }
        Ok(jvec(v))
    }

    /// One value per joint, each within `kind`'s bound.
    fn joints_within(&self, field: &str, v: &[f64], n: usize, kind: Bound) -> Result<JVec> {
        let j = self.joints(field, v, n)?;
        for i in 0..n {
            self.within(&format!("{field}[{i}]"), j[i], kind)?;
        }
        Ok(j)
    }

    /// At most `max` entries of a list.
    fn count(&self, field: &str, n: usize, max: usize, what: &str) -> Result<()> {
        if n <= max {
            Ok(())
        } else {
            Err(self.err(field, format!("at most {max} {what}, got {n}")))
        }
    }

    fn unused(&self, field: &str, present: bool, why: &str) -> Result<()> {
        if present {
            Err(self.err(field, format!("not used {why}")))
        } else {
            Ok(())
        }
    }
}

/// A number in words: plain where that is short, in exponent form when very large or
/// small (`1e9`, `1e-12`).
fn num(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e6).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        format!("{v}")
    }
}

/// The magnitudes a value may have (see [`crate::limits`]).
#[derive(Debug, Clone, Copy)]
enum Bound {
    /// A joint angle [rad].
    Angle,
    /// A coordinate or a length [m].
    Length,
    /// Gravity [m/s²].
    Gravity,
    /// A mass, inertia, torque or gain.
    Magnitude,
}

impl Bound {
    fn limit(self) -> (f64, &'static str) {
        match self {
            Self::Angle => (
                MAX_ANGLE,
                "rad (about 16 turns: a joint wound further means nothing, and angles that large lose the precision the controller needs)",
            ),
            Self::Length => (MAX_LENGTH, "m (1 km: no arm's workspace is larger)"),
            Self::Gravity => (MAX_GRAVITY, "m/s^2 (100 g)"),
            Self::Magnitude => (
                MAX_MAGNITUDE,
                "(no arm's masses, inertias, torques or gains are larger, and larger products overflow the dynamics)",
            ),
        }
    }
}

pub fn scenario(source: Arc<Source>, raw: raw::Scenario) -> Result<Scenario> {
    let src = &*source;
    let mut c = Check {
        src,
        max_time: f64::INFINITY,
        max_time_words: String::new(),
    };
    if raw.name.trim().is_empty() {
        return Err(c.err("name", "must not be empty"));
    }
    if let Some(ch) = raw.name.chars().find(|ch| ch.is_control()) {
        return Err(c.err(
            "name",
            format!(
                "holds the control character {ch:?}: a name is one line of printable text (it names the run's log and outputs)"
            ),
        ));
    }
    let dt = c.positive("dt", raw.dt)?;
    if dt < MIN_DT {
        return Err(c.err(
            "dt",
            format!(
                "must be at least {} s (no controller runs faster, and a second of it would be over {}), got {}",
                num(MIN_DT),
                ticks_limit_words(1),
                num(dt)
            ),
        ));
    }
    c.count("arms", raw.arms.len(), MAX_ARMS, "arms")?;
    c.count("obstacles", raw.obstacles.len(), MAX_OBSTACLES, "obstacles")?;
    let arm_count = raw.arms.len();
    let ticks = max_ticks(arm_count);
    c.max_time = ticks as f64 * dt;
    c.max_time_words = format!(
        "{} s ({} at dt = {} s)",
        num(c.max_time),
        ticks_limit_words(arm_count),
        num(dt)
    );
    let duration = match raw.duration {
        Some(d) => Some(c.time("duration", c.positive("duration", d)?)?),
        None => None,
    };
    if let Some(duration) = duration
        && dt > duration
    {
        return Err(c.err(
            "dt",
            format!("must not exceed duration = {duration} s, got {dt}"),
        ));
    }
    let gravity = c.vec2("gravity", raw.gravity.as_deref().unwrap_or(&[0.0, -9.81]))?;
    for i in 0..2 {
        c.within(&format!("gravity[{i}]"), gravity[i], Bound::Gravity)?;
    }
    let margin = c.positive("margin", raw.margin.unwrap_or(DEFAULT_MARGIN))?;
    c.within("margin", margin, Bound::Length)?;
    if margin < MIN_MARGIN {
        return Err(c.err(
            "margin",
            format!("must be at least {MIN_MARGIN} m (the clearance certificate steps by a tenth of it), got {margin}"),
        ));
    }
    let obstacles = raw
        .obstacles
        .iter()
        .enumerate()
        .map(|(i, o)| obstacle(&c, &format!("obstacles[{i}]"), o))
        .collect::<Result<Vec<_>>>()?;
    if raw.arms.is_empty() {
        return Err(c.err("arms", "a scenario needs at least one arm"));
    }
    for (i, a) in raw.arms.iter().enumerate() {
        if raw.arms[..i].iter().any(|x| x.name == a.name) {
            return Err(c.err(
                &format!("arms[{i}].name"),
                format!("arm name {:?} is used twice", a.name),
            ));
        }
    }
    let names: Vec<(String, usize)> = raw
        .arms
        .iter()
        .map(|a| (a.name.clone(), a.tasks.len()))
        .collect();
    let mut arms = Vec::with_capacity(raw.arms.len());
    for (i, a) in raw.arms.into_iter().enumerate() {
        let p = format!("arms[{i}]");
        arms.push(arm(&c, &p, i, a, gravity, dt, &obstacles, &names)?);
    }
    // The classic APF controller cannot be retimed, so a cell with an apf arm is not
    // scheduled: every task needs its t_f, and scheduling constraints would be ignored.
    if let Some(apf) = arms
        .iter()
        .position(|a| matches!(a.controller, Controller::Apf(_)))
    {
        for (i, arm) in arms.iter().enumerate() {
            for (k, t) in arm.tasks.iter().enumerate() {
                let tp = format!("arms[{i}].tasks[{k}]");
                let why = format!(
                    "arm {:?} uses the apf controller, which cannot be retimed, so this cell is not scheduled",
                    arms[apf].name
                );
                if t.t_f.is_none() {
                    return Err(c.err(&format!("{tp}.goal"), format!("t_f is required: {why}")));
                }
                for (key, present) in [
                    ("sync", t.sync.is_some()),
                    ("after", t.after.is_some()),
                    ("deadline", t.deadline.is_some()),
                ] {
                    if present {
                        return Err(
                            c.err(&format!("{tp}.{key}"), format!("cannot be honoured: {why}"))
                        );
                    }
                }
            }
        }
    }
    let fixed_end = arms
        .iter()
        .map(|a| {
            a.timed_tasks()
                .and_then(|t| t.last().map(|l| l.arrival()))
                .unwrap_or(0.0)
        })
        .fold(0.0_f64, f64::max);
    // A run without a duration lasts until its last arrival and settles: it may not
    // outlast the tick bounds, even one the scheduler times. Its tasks arrive no earlier
    // than their starts, fixed durations and holds allow (a task the scheduler times
    // takes at least one tick). A given duration is bounded itself.
    if duration.is_none() {
        let end_allowed = c.max_time - crate::SETTLE_TIME;
        for (i, a) in arms.iter().enumerate() {
            let times: Vec<(Option<f64>, f64)> = a
                .tasks
                .iter()
                .map(|t| (t.start, t.t_f.unwrap_or(dt)))
                .collect();
            if let Some(k) = a
                .sequence(&times)
                .iter()
                .position(|t| t.arrival() > end_allowed)
            {
                return Err(c.err(
                    &format!("arms[{i}].tasks[{k}]"),
                    format!(
                        "arrives at {} s at the earliest (its start, and the durations and holds before it), so the run, which settles for {} s after the last arrival, would be longer than the longest run allowed, {}",
                        num(a.sequence(&times)[k].arrival()),
                        crate::SETTLE_TIME,
                        c.max_time_words
                    ),
                ));
            }
        }
    }
    let all_fixed = arms.iter().all(|a| a.timed_tasks().is_some());
    if let Some(d) = duration
        && all_fixed
        && fixed_end > d + 0.5 * dt
    {
        return Err(c.err(
            "duration",
            format!("the tasks arrive until {fixed_end} s, after the run ends (duration = {d} s)"),
        ));
    }
    let plant = plant(&c, raw.plant.as_ref(), raw.coupling)?;
    let disturbances = raw
        .disturbances
        .iter()
        .enumerate()
        .map(|(i, d)| disturbance(&c, &Disturbance::field(i), d, &names))
        .collect::<Result<Vec<_>>>()?;
    if let Some(d) = duration {
        check_disturbances_within(src, &disturbances, d)?;
    }
    if let Some(apf) = arms
        .iter()
        .find(|a| matches!(a.controller, Controller::Apf(_)))
        && !disturbances.is_empty()
    {
        return Err(c.err(
            &format!("{}.kind", Disturbance::field(0)),
            format!(
                "cannot be honoured: arm {:?} uses the apf controller, which cannot be retimed",
                apf.name
            ),
        ));
    }
    let schedule = schedule_settings(&c, raw.schedule.as_ref())?;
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

/// `[schedule]`, checked.
fn schedule_settings(
    c: &Check<'_>,
    raw: Option<&raw::ScheduleTable>,
) -> Result<crate::ScheduleSettings> {
    let mut out = crate::ScheduleSettings::default();
    let Some(raw) = raw else {
        return Ok(out);
    };
    if let Some(m) = raw.method {
        out.method = m;
    }
    if let Some(t) = raw.time_limit {
        out.time_limit =
            crate::check_time_limit(t).map_err(|why| c.err("schedule.time_limit", why))?;
    }
    Ok(out)
}

fn plant(c: &Check<'_>, raw: Option<&raw::Plant>, coupling: Coupling) -> Result<PlantSpec> {
    let Some(raw) = raw else {
        return Ok(PlantSpec::default());
    };
    let kind = raw.kind.unwrap_or_default();
    let mut spec = PlantSpec::of(kind);
    if let Some(n) = raw.substeps {
        if !(1..=MAX_SUBSTEPS).contains(&n) {
            return Err(c.err(
                "plant.substeps",
                format!("must be a whole number from 1 to {MAX_SUBSTEPS}, got {n}"),
            ));
        }
        spec.substeps = n as usize;
    }
    if let Some(on) = raw.contacts {
        if kind == PlantKind::Exact {
            return Err(c.err(
                "plant.contacts",
                "the exact plant has no contacts (bodies pass through each other): use kind = \"rapier\"",
            ));
        }
        spec.contacts = on;
    }
    if !kind.supports(coupling) {
        return Err(c.err(
            "coupling",
            format!(
                "continuous coupling re-evaluates the controller within a step, which the {} plant cannot: use coupling = \"sampled\"",
                kind.name()
            ),
        ));
    }
    Ok(spec)
}

fn obstacle(c: &Check<'_>, p: &str, o: &raw::Obstacle) -> Result<Obstacle> {
    let center = c.point(&format!("{p}.center"), &o.center)?;
    match o.shape {
        raw::Shape::Circle => {
            let why = "by a circle (it has radius only)";
            c.unused(&format!("{p}.half_extents"), o.half_extents.is_some(), why)?;
            c.unused(&format!("{p}.angle"), o.angle.is_some(), why)?;
            let rf = format!("{p}.radius");
            let radius = match o.radius {
                Some(r) => c.within(&rf, c.positive(&rf, r)?, Bound::Length)?,
                None => return Err(c.err(&rf, "a circle needs its radius [m]")),
            };
            Ok(Obstacle::Circle { center, radius })
        }
        raw::Shape::Box => {
            c.unused(
                &format!("{p}.radius"),
                o.radius.is_some(),
                "by a box (it has half_extents)",
            )?;
            let hf = format!("{p}.half_extents");
            let half = match &o.half_extents {
                Some(h) => c.point(&hf, h)?,
                None => return Err(c.err(&hf, "a box needs half_extents = [hx, hy] [m]")),
            };
            for i in 0..2 {
                c.positive(&format!("{hf}[{i}]"), half[i])?;
            }
            let angle = c.within(&format!("{p}.angle"), o.angle.unwrap_or(0.0), Bound::Angle)?;
            Ok(Obstacle::Box {
                center,
                half_extents: half,
                angle,
            })
        }
    }
}

/// `joint_limits = [[lo, hi], [], …]`: one entry per joint, `[]` for an unlimited one.
fn joint_limits(
    c: &Check<'_>,
    f: &str,
    v: Option<&[Vec<f64>]>,
    n: usize,
) -> Result<PositionLimits> {
    let Some(v) = v else {
        return Ok(PositionLimits::none());
    };
    if v.len() != n {
        return Err(c.err(
            f,
            format!(
                "needs one entry per joint ([lo, hi] in rad, or [] for an unlimited joint): {n} entries, got {}",
                v.len()
            ),
        ));
    }
    let mut out = Vec::with_capacity(n);
    for (j, e) in v.iter().enumerate() {
        let ef = format!("{f}[{j}]");
        match e.as_slice() {
            [] => out.push(None),
            [lo, hi] => {
                let lo = c.within(&format!("{ef}[0]"), *lo, Bound::Angle)?;
                let hi = c.within(&format!("{ef}[1]"), *hi, Bound::Angle)?;
                if !(lo < hi) {
                    return Err(c.err(
                        &ef,
                        format!(
                            "the lower limit must be below the upper one, got [{}, {}]",
                            num(lo),
                            num(hi)
                        ),
                    ));
                }
                out.push(Some((lo, hi)));
            }
            _ => {
                return Err(c.err(
                    &ef,
                    format!(
                        "needs [lo, hi] (rad) or [] for an unlimited joint, got {} values",
                        e.len()
                    ),
                ));
            }
        }
    }
    Ok(PositionLimits::new(&out))
}

/// Links whose capsules overlap in every posture: adjacent ones when the shorter is no
/// longer than their radii together (its far end never leaves the other capsule), links two
/// apart when the link between them is no longer than theirs (its ends join them).
fn links_apart(c: &Check<'_>, f: &str, model: &Arm) -> Result<()> {
    let links = model.links();
    let why = "their capsules overlap in every posture; thinner or longer links, or self_collision = false if the links move in parallel planes";
    for i in 0..links.len().saturating_sub(1) {
        let (a, b) = (&links[i], &links[i + 1]);
        let reach = a.length.min(b.length);
        if reach <= a.radius + b.radius {
            return Err(c.err(
                &format!("{f}[{}]", i + 1),
                format!(
                    "links {} and {} are {} m and {} m long with radii {} m and {} m: the shorter is no longer than their radii together, so {why}",
                    i + 1,
                    i + 2,
                    num(a.length),
                    num(b.length),
                    num(a.radius),
                    num(b.radius)
                ),
            ));
        }
        if let Some(n) = links.get(i + 2)
            && b.length <= a.radius + n.radius
        {
            return Err(c.err(
                &format!("{f}[{}]", i + 1),
                format!(
                    "link {} is {} m long, no longer than the radii of links {} and {} together ({} m): {why}",
                    i + 2,
                    num(b.length),
                    i + 1,
                    i + 3,
                    num(a.radius + n.radius)
                ),
            ));
        }
    }
    Ok(())
}

/// The start posture lies inside the joint limits and, for an arm with self-collision, its
/// links do not overlap.
fn start_posture(c: &Check<'_>, f: &str, model: &Arm, q0: &JVec) -> Result<()> {
    if model.self_collision() {
        links_apart(c, &f.replace(".q0", ".links"), model)?;
    }
    if let Some(v) = model.limits().violation(q0, model.dof()) {
        let (lo, hi) = model.limits().get(v.joint);
        return Err(c.err(
            &format!("{f}[{}]", v.joint),
            format!(
                "joint {} starts at {} rad, outside its joint_limits [{}, {}]",
                v.joint + 1,
                num(v.value),
                num(lo),
                num(hi)
            ),
        ));
    }
    if let Some(s) = kairos_geometry::arm_self(&kairos_geometry::ArmShape::new(model, q0))
        && s.distance < 0.0
    {
        return Err(c.err(
            f,
            format!(
                "the start posture folds the arm through itself: links {} and {} overlap by {:.4} m; change q0, or set self_collision = false if the links move in parallel planes",
                s.link + 1,
                s.other + 1,
                -s.distance
            ),
        ));
    }
    Ok(())
}

#[allow(clippy::too_many_arguments)]
fn arm(
    c: &Check<'_>,
    p: &str,
    index: usize,
    a: raw::Arm,
    gravity: Vec2,
    dt: f64,
    obstacles: &[Obstacle],
    names: &[(String, usize)],
) -> Result<ArmSpec> {
    if a.name.trim().is_empty() || a.name.contains(['/', '\\']) {
        return Err(c.err(
            &format!("{p}.name"),
            "must be a non-empty name without slashes (it names files and channels)",
        ));
    }
    if let Some(ch) = a.name.chars().find(|ch| ch.is_control()) {
        return Err(c.err(
            &format!("{p}.name"),
            format!(
                "holds the control character {ch:?}: a name is one line of printable text (it names files and channels)"
            ),
        ));
    }
    c.count(
        &format!("{p}.tasks"),
        a.tasks.len(),
        MAX_TASKS,
        "tasks per arm",
    )?;
    let n = a.links.len();
    if !(MIN_JOINTS..=MAX_JOINTS).contains(&n) {
        return Err(c.err(
            &format!("{p}.links"),
            format!("an arm needs {MIN_JOINTS} to {MAX_JOINTS} links, got {n}"),
        ));
    }
    let mut links = Vec::with_capacity(n);
    for (k, l) in a.links.iter().enumerate() {
        let lp = format!("{p}.links[{k}]");
        let lf = format!("{lp}.length");
        let length = c.within(&lf, c.positive(&lf, l.length)?, Bound::Length)?;
        let mf = format!("{lp}.mass");
        let mass = c.within(&mf, c.positive(&mf, l.mass)?, Bound::Magnitude)?;
        let jf = format!("{lp}.inertia");
        let inertia = c.within(&jf, c.positive(&jf, l.inertia)?, Bound::Magnitude)?;
        let com = c.non_negative(&format!("{lp}.com"), l.com)?;
        if com > length {
            return Err(c.err(
                &format!("{lp}.com"),
                format!(
                    "the centre of mass must lie on the link, in [0, length = {length}], got {com}"
                ),
            ));
        }
        let rf = format!("{lp}.radius");
        let radius = c.non_negative(&rf, l.radius.unwrap_or(DEFAULT_RADIUS))?;
        c.within(&rf, radius, Bound::Length)?;
        links.push(Link {
            length,
            mass,
            com,
            inertia,
            radius,
        });
    }
    let base = c.point(
        &format!("{p}.base"),
        a.base.as_deref().unwrap_or(&[0.0, 0.0]),
    )?;
    let model = Arm::new(base, &links, gravity).map_err(|e| c.err(p, e.to_string()))?;
    let limits = joint_limits(
        c,
        &format!("{p}.joint_limits"),
        a.joint_limits.as_deref(),
        n,
    )?;
    let model = model
        .with_limits(limits)
        .with_self_collision(a.self_collision.unwrap_or(true));
    let q0 = c.joints_within(&format!("{p}.q0"), &a.q0, n, Bound::Angle)?;
    start_posture(c, &format!("{p}.q0"), &model, &q0)?;
    let w0 = model.kinematics(&q0).manipulability().value;
    let reach = model.reach();
    if w0 < 1e-6 * reach * reach {
        return Err(c.err(
            &format!("{p}.q0"),
            format!(
                "the initial posture is at a kinematic singularity (manipulability {w0:.3e} m^2): the end effector cannot move in every direction there; bend a joint"
            ),
        ));
    }
    let controller = controller(c, &format!("{p}.controller"), &a.controller, n, dt)?;
    let subtask = match &a.subtask {
        Some(s) => subtask(c, &format!("{p}.subtask"), s, &model, obstacles)?,
        None => Subtask::None,
    };
    let tau_max = match &a.tau_max {
        Some(v) => {
            let f = format!("{p}.tau_max");
            let t = c.joints_within(&f, v, n, Bound::Magnitude)?;
            for i in 0..n {
                c.positive(&format!("{f}[{i}]"), t[i])?;
            }
            Some(t)
        }
        None => None,
    };
    if let Controller::Tbg(t) = &controller {
        let k3: Vec<f64> = t.gains.k3.iter().take(n).copied().collect();
        let zeta = (subtask != Subtask::None).then_some(t.gains.zeta_rate);
        let k1 = [t.gains.k1.x, t.gains.k1.y];
        let k2 = [t.gains.k2.x, t.gains.k2.y];
        check_convergence(t.p, t.beta, k1, k2, &k3, zeta)
            .map_err(|e| c.err(&format!("{p}.controller.{}", e.parameter), e.message))?;
    }
    let mut tasks = Vec::with_capacity(a.tasks.len());
    for (k, t) in a.tasks.iter().enumerate() {
        let tp = format!("{p}.tasks[{k}]");
        let spec = task(c, &tp, t, &model, dt, index, names)?;
        if spec.t_f.is_none() {
            if tau_max.is_none() {
                return Err(c.err(
                    &format!("{tp}.goal"),
                    "t_f is omitted, so the scheduler chooses it from the torque limits, but the arm has no tau_max: give t_f or tau_max",
                ));
            }
            if matches!(controller, Controller::Apf(_)) {
                return Err(c.err(
                    &format!("{tp}.goal"),
                    "t_f is omitted but the apf controller cannot arrive at a chosen time: give t_f or use kind = \"tbg\"",
                ));
            }
        }
        tasks.push(spec);
    }
    Ok(ArmSpec {
        name: a.name,
        arm: model,
        q0,
        controller,
        subtask,
        tau_max,
        tasks,
    })
}
