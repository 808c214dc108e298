//! Checks every value of a deserialised scenario and resolves defaults.

use crate::limits::{
    MAX_ANGLE, MAX_ARMS, MAX_GRAVITY, MAX_LENGTH, MAX_MAGNITUDE, MAX_OBSTACLES, MAX_TASKS, MIN_DT,
    max_ticks, ticks_limit_words,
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
use kairos_model::{Arm, JVec, Link, MAX_JOINTS, MIN_JOINTS, Vec2, jvec};
use std::sync::Arc;

/// Default capsule radius of a link [m].
pub const DEFAULT_RADIUS: f64 = 0.05;
/// Smallest accepted clearance margin [m].
pub const MIN_MARGIN: f64 = 1e-4;
/// Default weight of the clearance potential.
pub const DEFAULT_CLEARANCE_GAIN: f64 = 0.01;
/// Default influence distance of the clearance potential [m].
pub const DEFAULT_INFLUENCE: f64 = 0.3;
/// Largest `a_max · dt · max(k3, 1/k2)` accepted: keeps the sampled (zero-order-hold)
/// hold loop well inside its stability region (≈ 2 for joint damping alone, ≈ 1 for the
/// task-space PD).
pub const MAX_SAMPLED_RATE: f64 = 0.5;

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
    Ok(Scenario {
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

/// Most substeps per tick a file may ask for (a bound on the work per tick, not physics).
pub const MAX_SUBSTEPS: i64 = 1000;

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
    let q0 = c.joints_within(&format!("{p}.q0"), &a.q0, n, Bound::Angle)?;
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

fn controller(
    c: &Check<'_>,
    p: &str,
    r: &raw::Controller,
    n: usize,
    dt: f64,
) -> Result<Controller> {
    let k1 = c.vec2(&format!("{p}.k1"), &r.k1)?;
    let k2 = c.vec2(&format!("{p}.k2"), &r.k2)?;
    for i in 0..2 {
        for (k, v) in [("k1", k1[i]), ("k2", k2[i])] {
            let f = format!("{p}.{k}[{i}]");
            c.within(&f, c.positive(&f, v)?, Bound::Magnitude)?;
        }
    }
    let k3 = c.joints_within(&format!("{p}.k3"), &r.k3, n, Bound::Magnitude)?;
    for i in 0..n {
        c.positive(&format!("{p}.k3[{i}]"), k3[i])?;
    }
    let af = format!("{p}.alpha");
    let alpha = c.within(
        &af,
        c.non_negative(&af, r.alpha.unwrap_or(1.0))?,
        Bound::Magnitude,
    )?;
    let zf = format!("{p}.zeta_rate");
    let zeta_rate = c.within(
        &zf,
        c.positive(&zf, r.zeta_rate.unwrap_or(1.0))?,
        Bound::Magnitude,
    )?;
    let gains = Gains {
        k1,
        k2,
        k3,
        alpha,
        zeta_rate,
    };
    match r.kind {
        ControllerKind::Apf => {
            let why = "by the apf controller (it has no time scaling)";
            c.unused(&format!("{p}.p"), r.p.is_some(), why)?;
            c.unused(&format!("{p}.beta"), r.beta.is_some(), why)?;
            c.unused(&format!("{p}.a_max"), r.a_max.is_some(), why)?;
            Ok(Controller::Apf(ApfController { gains }))
        }
        ControllerKind::Tbg => {
            let pf = format!("{p}.p");
            let gain = match r.p {
                Some(v) => c.within(&pf, c.positive(&pf, v)?, Bound::Magnitude)?,
                None => return Err(c.err(&pf, "the tbg controller needs p (e.g. p = 8.0)")),
            };
            let bf = format!("{p}.beta");
            let beta = c.finite(&bf, r.beta.unwrap_or(0.5))?;
            if !(beta > 0.0 && beta < 1.0) {
                return Err(c.err(&bf, format!("must lie in (0, 1), got {beta}")));
            }
            let af = format!("{p}.a_max");
            let a_max = c.within(
                &af,
                c.positive(&af, r.a_max.unwrap_or(DEFAULT_A_MAX))?,
                Bound::Magnitude,
            )?;
            let k3max = (0..n).fold(0.0_f64, |m, i| m.max(k3[i]));
            let rate = a_max * dt * k3max.max(1.0 / k2[0]).max(1.0 / k2[1]);
            if rate > MAX_SAMPLED_RATE {
                return Err(c.err(
                    &af,
                    format!(
                        "a_max * dt * max(k3, 1/k2) = {rate} exceeds {MAX_SAMPLED_RATE}: the hold loop would be unstable or ring at this dt; lower a_max or dt"
                    ),
                ));
            }
            Ok(Controller::Tbg(TbgController {
                gains,
                p: gain,
                beta,
                a_max,
            }))
        }
    }
}

fn subtask(
    c: &Check<'_>,
    p: &str,
    s: &raw::Subtask,
    model: &Arm,
    obstacles: &[Obstacle],
) -> Result<Subtask> {
    let n = model.dof();
    let why = |kind: &str| format!("by subtask kind {kind}");
    let only_limits = |kind: &str| -> Result<()> {
        c.unused(&format!("{p}.lower"), s.lower.is_some(), &why(kind))?;
        c.unused(&format!("{p}.upper"), s.upper.is_some(), &why(kind))
    };
    let only_clearance = |kind: &str| -> Result<()> {
        c.unused(&format!("{p}.gain"), s.gain.is_some(), &why(kind))?;
        c.unused(&format!("{p}.influence"), s.influence.is_some(), &why(kind))
    };
    let only_target = |kind: &str| -> Result<()> {
        c.unused(&format!("{p}.joint"), s.joint.is_some(), &why(kind))?;
        c.unused(&format!("{p}.target"), s.target.is_some(), &why(kind))?;
        c.unused(&format!("{p}.joints"), s.joints.is_some(), &why(kind))?;
        c.unused(&format!("{p}.targets"), s.targets.is_some(), &why(kind))?;
        c.unused(&format!("{p}.weights"), s.weights.is_some(), &why(kind))
    };
    match s.kind {
        SubtaskKind::None | SubtaskKind::Manipulability => {
            let kind = if s.kind == SubtaskKind::None {
                "none"
            } else {
                "manipulability"
            };
            only_limits(kind)?;
            only_target(kind)?;
            only_clearance(kind)?;
            Ok(if s.kind == SubtaskKind::None {
                Subtask::None
            } else {
                Subtask::Manipulability
            })
        }
        SubtaskKind::JointLimits => {
            only_target("joint_limits")?;
            only_clearance("joint_limits")?;
            let need = |f: &str, v: &Option<Vec<f64>>| -> Result<JVec> {
                let field = format!("{p}.{f}");
                match v {
                    Some(v) => c.joints_within(&field, v, n, Bound::Angle),
                    None => Err(c.err(&field, "joint_limits needs lower and upper, one per joint")),
                }
            };
            let lower = need("lower", &s.lower)?;
            let upper = need("upper", &s.upper)?;
            for i in 0..n {
                if lower[i] >= upper[i] {
                    return Err(c.err(
                        &format!("{p}.upper[{i}]"),
                        format!("must exceed lower[{i}] = {}, got {}", lower[i], upper[i]),
                    ));
                }
            }
            let limits = JointLimits::new(&lower.as_slice()[..n], &upper.as_slice()[..n])
                .map_err(|e| c.err(p, e.to_string()))?;
            Ok(Subtask::JointLimits(limits))
        }
        SubtaskKind::Clearance => {
            only_limits("clearance")?;
            only_target("clearance")?;
            if obstacles.is_empty() {
                return Err(c.err(
                    &format!("{p}.kind"),
                    "the clearance subtask needs [[obstacles]] in the scenario",
                ));
            }
            let gf = format!("{p}.gain");
            let gain = c.within(
                &gf,
                c.positive(&gf, s.gain.unwrap_or(DEFAULT_CLEARANCE_GAIN))?,
                Bound::Magnitude,
            )?;
            let inf = format!("{p}.influence");
            let influence = c.within(
                &inf,
                c.positive(&inf, s.influence.unwrap_or(DEFAULT_INFLUENCE))?,
                Bound::Length,
            )?;
            let radii = jvec(&model.links().iter().map(|l| l.radius).collect::<Vec<_>>());
            Ok(Subtask::Clearance(Clearance {
                obstacles: obstacles.to_vec(),
                gain,
                influence,
                radii,
            }))
        }
        SubtaskKind::JointTarget => {
            only_limits("joint_target")?;
            only_clearance("joint_target")?;
            let (joints, targets, jf, tf) = match (&s.joint, &s.target, &s.joints, &s.targets) {
                (Some(j), Some(t), None, None) => (
                    vec![*j],
                    vec![*t],
                    format!("{p}.joint"),
                    format!("{p}.target"),
                ),
                (None, None, Some(j), Some(t)) => (
                    j.clone(),
                    t.clone(),
                    format!("{p}.joints"),
                    format!("{p}.targets"),
                ),
                _ => {
                    return Err(c.err(
                        p,
                        "joint_target needs either joint and target, or joints and targets",
                    ));
                }
            };
            if joints.len() != targets.len() || joints.is_empty() {
                return Err(c.err(
                    &tf,
                    format!(
                        "needs one target per joint listed: {} joints, {} targets",
                        joints.len(),
                        targets.len()
                    ),
                ));
            }
            let weights = match &s.weights {
                Some(w) if w.len() != joints.len() => {
                    return Err(c.err(
                        &format!("{p}.weights"),
                        format!(
                            "needs one weight per joint listed: {} joints, {} weights",
                            joints.len(),
                            w.len()
                        ),
                    ));
                }
                Some(w) => w.clone(),
                None => vec![1.0; joints.len()],
            };
            let mut target = JVec::zeros();
            let mut weight = JVec::zeros();
            for (k, ((&j, &t), &w)) in joints.iter().zip(&targets).zip(&weights).enumerate() {
                let field = if s.joints.is_some() {
                    format!("{jf}[{k}]")
                } else {
                    jf.clone()
                };
                if j < 1 || j > n {
                    return Err(c.err(
                        &field,
                        format!("joint {j} does not exist: joints count from 1 to {n}"),
                    ));
                }
                if weight[j - 1] != 0.0 {
                    return Err(c.err(&field, format!("joint {j} is listed twice")));
                }
                let tfield = if s.targets.is_some() {
                    format!("{tf}[{k}]")
                } else {
                    tf.clone()
                };
                target[j - 1] = c.within(&tfield, t, Bound::Angle)?;
                let wf = format!("{p}.weights[{k}]");
                weight[j - 1] = c.within(&wf, c.positive(&wf, w)?, Bound::Magnitude)?;
            }
            Ok(Subtask::JointTarget { target, weight })
        }
    }
}

fn task(
    c: &Check<'_>,
    p: &str,
    t: &raw::Task,
    arm: &Arm,
    dt: f64,
    own: usize,
    names: &[(String, usize)],
) -> Result<TaskSpec> {
    let gf = format!("{p}.goal");
    let goal = c.vec2(&gf, &t.goal)?;
    let d = (goal - arm.base()).norm();
    let reach = arm.reach();
    if d >= reach {
        return Err(c.err(
            &gf,
            format!(
                "out of reach: the goal is {d:.6} m from the base, the arm reaches at most {reach:.6} m"
            ),
        ));
    }
    let inner = arm.inner_reach();
    if d <= inner {
        return Err(c.err(
            &gf,
            format!("out of reach: the goal is {d:.6} m from the base, the arm cannot come closer than {inner:.6} m"),
        ));
    }
    let tf_field = format!("{p}.t_f");
    let t_f = match t.t_f {
        Some(v) => {
            let v = c.time(&tf_field, c.positive(&tf_field, v)?)?;
            if dt > v {
                return Err(c.err(
                    &tf_field,
                    format!("must be at least one control period dt = {dt} s, got {v}"),
                ));
            }
            Some(v)
        }
        None => None,
    };
    let sf = format!("{p}.start");
    let start = match t.start {
        Some(v) => Some(c.time(&sf, c.non_negative(&sf, v)?)?),
        None => None,
    };
    let hf = format!("{p}.hold");
    let hold = c.time(&hf, c.non_negative(&hf, t.hold.unwrap_or(0.0))?)?;
    let df = format!("{p}.deadline");
    let deadline = match t.deadline {
        Some(v) => Some(c.time(&df, c.positive(&df, v)?)?),
        None => None,
    };
    let sync = match &t.sync {
        Some(s) if s.trim().is_empty() => {
            return Err(c.err(&format!("{p}.sync"), "a sync label must not be empty"));
        }
        Some(s) => Some(s.clone()),
        None => None,
    };
    let after = match &t.after {
        Some(text) => Some(after(c, &format!("{p}.after"), text, own, names)?),
        None => None,
    };
    let af = format!("{p}.arrival_tolerance");
    let arrival_tolerance = match t.arrival_tolerance {
        Some(v) => Some(c.within(&af, c.positive(&af, v)?, Bound::Length)?),
        None => None,
    };
    Ok(TaskSpec {
        goal,
        t_f,
        sync,
        after,
        deadline,
        start,
        hold,
        arrival_tolerance,
    })
}

fn after(
    c: &Check<'_>,
    field: &str,
    text: &str,
    own: usize,
    names: &[(String, usize)],
) -> Result<(usize, usize)> {
    let (arm, task) = task_ref(c, field, text, names)?;
    if arm == own {
        return Err(c.err(
            field,
            "refers to its own arm: an arm's tasks already run in order",
        ));
    }
    Ok((arm, task))
}

fn arm_ref(c: &Check<'_>, field: &str, name: &str, names: &[(String, usize)]) -> Result<usize> {
    names.iter().position(|(n, _)| n == name).ok_or_else(|| {
        let known: Vec<&str> = names.iter().map(|(n, _)| n.as_str()).collect();
        c.err(
            field,
            format!("unknown arm {name:?}; the arms are: {}", known.join(", ")),
        )
    })
}

/// `"arm/k"`: task k (from 1) of arm "arm", as (arm, task) from 0.
fn task_ref(
    c: &Check<'_>,
    field: &str,
    text: &str,
    names: &[(String, usize)],
) -> Result<(usize, usize)> {
    let Some((name, k)) = text.rsplit_once('/') else {
        return Err(c.err(
            field,
            format!("{text:?}: write \"arm/k\", task k (from 1) of arm \"arm\""),
        ));
    };
    let arm = arm_ref(c, field, name, names)?;
    let count = names[arm].1;
    let task = match k.parse::<usize>() {
        Ok(k) if (1..=count).contains(&k) => k - 1,
        _ => {
            return Err(c.err(
                field,
                format!("arm {name:?} has tasks 1 to {count}, got {k:?}"),
            ));
        }
    };
    Ok((arm, task))
}

fn disturbance(
    c: &Check<'_>,
    p: &str,
    d: &raw::Disturbance,
    names: &[(String, usize)],
) -> Result<Disturbance> {
    let need = |key: &str, present: bool| -> Result<()> {
        if present {
            Ok(())
        } else {
            Err(c.err(
                &format!("{p}.kind"),
                format!("this kind of disturbance needs `{key}`"),
            ))
        }
    };
    match d.kind {
        raw::DisturbanceKind::LateStart => {
            let why = "by a late_start (it names its task and delay)";
            c.unused(&format!("{p}.arm"), d.arm.is_some(), why)?;
            c.unused(&format!("{p}.at"), d.at.is_some(), why)?;
            c.unused(&format!("{p}.duration"), d.duration.is_some(), why)?;
            need("task", d.task.is_some())?;
            need("delay", d.delay.is_some())?;
            let (arm, task) = task_ref(
                c,
                &format!("{p}.task"),
                d.task.as_deref().unwrap_or(""),
                names,
            )?;
            let delay = c.non_negative(&format!("{p}.delay"), d.delay.unwrap_or(0.0))?;
            Ok(Disturbance::LateStart { arm, task, delay })
        }
        raw::DisturbanceKind::Pause => {
            let why = "by a pause (it names its arm, at and duration)";
            c.unused(&format!("{p}.task"), d.task.is_some(), why)?;
            c.unused(&format!("{p}.delay"), d.delay.is_some(), why)?;
            need("arm", d.arm.is_some())?;
            need("at", d.at.is_some())?;
            need("duration", d.duration.is_some())?;
            let arm = arm_ref(
                c,
                &format!("{p}.arm"),
                d.arm.as_deref().unwrap_or(""),
                names,
            )?;
            let at = c.non_negative(&format!("{p}.at"), d.at.unwrap_or(0.0))?;
            let duration = c.positive(&format!("{p}.duration"), d.duration.unwrap_or(0.0))?;
            Ok(Disturbance::Pause { arm, at, duration })
        }
    }
}

/// Simulated time the disturbances can add to a run [s].
pub fn extra_time(list: &[Disturbance]) -> f64 {
    list.iter().map(Disturbance::extra_time).sum()
}

/// A pause must end within the run (`run` seconds): one that ends after it would never resume.
pub fn check_disturbances_within(src: &Source, list: &[Disturbance], run: f64) -> Result<()> {
    for (i, d) in list.iter().enumerate() {
        if let Disturbance::Pause { at, duration, .. } = *d
            && at + duration > run
        {
            return Err(src.error(
                &format!("{}.duration", Disturbance::field(i)),
                format!(
                    "the pause from {at} s for {duration} s ends at {} s, after the run (duration = {run} s)",
                    at + duration
                ),
            ));
        }
    }
    Ok(())
}
