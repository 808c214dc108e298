//! Step 1 — the normalised path of one task: `q(t) = Q(t / t_f)` (EQUATIONS.md §5).
//!
//! With the TBG controller the joint path depends on `u = t/t_f` only, so one fine,
//! continuous-coupling simulation with a reference duration gives `Q(u)`, `Q'(u)` and the
//! torque split `τ(u; t_f) = A(u) / t_f² + g(Q(u))`, where `A = M Q'' + h(Q, Q')` is the
//! inertial part (velocities scale as `1/t_f`, inertial torques as `1/t_f²`, gravity not).

use crate::rollout::Rollout;
use kairos_control::{ArmController, ControlError, Controller, Subtask, TbgController, TimedTask};
use kairos_model::{Arm, JVec, JointState, MAX_JOINTS, Vec2};
use kairos_plant::PlantError;

/// Why a task's path could not be computed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PathError {
    /// The controller refused the task or could not produce a torque along it.
    #[error(transparent)]
    Control(#[from] ControlError),
    /// The simulation diverged.
    #[error(transparent)]
    Plant(#[from] PlantError),
}

/// Samples of the normalised path over `u ∈ [0, 1]`.
pub const PATH_SAMPLES: usize = 2000;

/// A task's path in normalised time.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    n: usize,
    /// Number of intervals: samples are at `u_k = k / intervals`.
    intervals: usize,
    /// `Q(u_k)`, `u_k = k / PATH_SAMPLES`.
    q: Vec<JVec>,
    /// `Q'(u_k) = dQ/du`.
    dq: Vec<JVec>,
    /// Inertial torque at unit duration `A(u_k)` [N·m·s²].
    inertial: Vec<JVec>,
    /// Gravity torque `g(Q(u_k))` [N·m].
    gravity: Vec<JVec>,
    /// Largest speed of any link point per unit `u`: `max_k Σ_j |Q'_j| R_j` \[m\].
    point_speed: f64,
    /// Smallest manipulability `√det(J Jᵀ)` along the path \[m²\].
    min_manipulability: f64,
    /// Smallest singular value of `J` along the path \[m\] and where, `u`.
    min_sigma: (f64, f64),
    /// Link-point speed per unit `u` at each sample, `Σ_j |Q'_j| R_j` \[m\].
    speeds: Vec<f64>,
}

/// `R_j`: the largest distance from joint `j` to any point of the links it moves.
pub fn lever_arms(arm: &Arm) -> [f64; MAX_JOINTS] {
    let mut r = [0.0; MAX_JOINTS];
    let mut acc = 0.0;
    for (j, l) in arm.links().iter().enumerate().rev() {
        acc += l.length;
        r[j] = acc;
    }
    r
}

impl Path {
    /// Simulates the task from `q_start` at rest to `goal` with the arm's TBG controller and
    /// subtask, in continuous coupling at `du = 1/PATH_SAMPLES` (unit duration; the rate cap
    /// is raised to the stability limit of that step so the path is not cut short).
    ///
    /// # Errors
    ///
    /// [`PathError::Control`] when the controller refuses the task or cannot give a torque
    /// along it, [`PathError::Plant`] when the simulation diverges.
    pub fn compute(
        arm: &Arm,
        controller: &TbgController,
        subtask: &Subtask,
        q_start: &JVec,
        goal: Vec2,
    ) -> Result<Self, PathError> {
        Self::compute_over(arm, controller, subtask, q_start, goal, 1.0, PATH_SAMPLES)
    }

    /// [`Path::compute`] simulated as a motion of `duration` \[s\] in `samples` steps: the
    /// same path in exact arithmetic for every duration and step (the retiming property);
    /// in floating point the difference between two such computations measures how much the
    /// path amplifies round-off and the integration error ([`Path::shape_difference`]).
    ///
    /// # Errors
    ///
    /// As [`Path::compute`]: [`PathError::Control`] or [`PathError::Plant`].
    pub fn compute_over(
        arm: &Arm,
        controller: &TbgController,
        subtask: &Subtask,
        q_start: &JVec,
        goal: Vec2,
        duration: f64,
        samples: usize,
    ) -> Result<Self, PathError> {
        let samples = samples.max(2);
        let du = 1.0 / samples as f64;
        let g = &controller.gains;
        let k3 = g.k3.iter().take(arm.dof()).fold(0.0_f64, |m, v| m.max(*v));
        let rate = k3.max(1.0 / g.k2.x).max(1.0 / g.k2.y);
        let reference = TbgController {
            a_max: 0.5 / (du * duration * rate),
            ..*controller
        };
        Self::simulate(
            arm, &reference, subtask, q_start, goal, duration, samples, true,
        )
    }

    /// The path as a run executes it: the task alone from `q_start` at rest, a motion of
    /// `duration` \[s\] in steps of `dt`, with the controller's own rate cap, in continuous or
    /// sampled coupling. Its difference from [`Path::compute`] is what the execution adds:
    /// the sampled coupling's null-space drift and the rate cap's tail.
    ///
    /// # Errors
    ///
    /// As [`Path::compute`]: [`PathError::Control`] or [`PathError::Plant`].
    #[allow(clippy::too_many_arguments)]
    pub fn execute(
        arm: &Arm,
        controller: &TbgController,
        subtask: &Subtask,
        q_start: &JVec,
        goal: Vec2,
        duration: f64,
        dt: f64,
        continuous: bool,
    ) -> Result<Self, PathError> {
        let samples = ((duration / dt).round() as usize).max(2);
        Self::simulate(
            arm, controller, subtask, q_start, goal, duration, samples, continuous,
        )
    }

    #[allow(clippy::too_many_arguments)]
    fn simulate(
        arm: &Arm,
        reference: &TbgController,
        subtask: &Subtask,
        q_start: &JVec,
        goal: Vec2,
        duration: f64,
        samples: usize,
        continuous: bool,
    ) -> Result<Self, PathError> {
        // Everything the simulation reads, every number exactly (`Debug` prints each field,
        // and an `f64` in its shortest round-trip form): equal keys, equal paths.
        if !cache::on() {
            return Self::simulate_once(
                arm, reference, subtask, q_start, goal, duration, samples, continuous,
            );
        }
        let key = format!(
            "{arm:?}|{reference:?}|{subtask:?}|{q_start:?}|{goal:?}|{duration:?}|{samples}|{continuous}"
        );
        if let Some(path) = cache::get(&key) {
            return Ok(path);
        }
        let path = Self::simulate_once(
            arm, reference, subtask, q_start, goal, duration, samples, continuous,
        )?;
        cache::put(key, &path);
        Ok(path)
    }

    /// [`Path::simulate`] without the cache.
    #[allow(clippy::too_many_arguments)]
    fn simulate_once(
        arm: &Arm,
        reference: &TbgController,
        subtask: &Subtask,
        q_start: &JVec,
        goal: Vec2,
        duration: f64,
        samples: usize,
        continuous: bool,
    ) -> Result<Self, PathError> {
        let du = 1.0 / samples as f64;
        let task = TimedTask {
            goal,
            start: 0.0,
            t_f: duration,
        };
        let ctrl = ArmController::new(
            arm.clone(),
            Controller::Tbg(*reference),
            subtask.clone(),
            q_start,
            &[task],
        )?;
        let mut rollout = Rollout::new(&ctrl, *q_start, du * duration, continuous);
        let levers = lever_arms(arm);
        let n = arm.dof();
        let mut path = Path {
            n,
            intervals: samples,
            q: Vec::with_capacity(samples + 1),
            dq: Vec::with_capacity(samples + 1),
            inertial: Vec::with_capacity(samples + 1),
            gravity: Vec::with_capacity(samples + 1),
            point_speed: 0.0,
            min_manipulability: f64::INFINITY,
            min_sigma: (f64::INFINITY, 0.0),
            speeds: Vec::with_capacity(samples + 1),
        };
        for k in 0..=samples {
            let (s, tau) = rollout.sample()?;
            let gravity = arm.dynamics(&s.q, &JVec::zeros()).gravity;
            let dq = s.qd * duration;
            path.q.push(s.q);
            path.dq.push(dq);
            path.inertial.push((tau - gravity) * (duration * duration));
            path.gravity.push(gravity);
            path.measure(arm, &levers, k, &s.q, &dq);
            if k < samples {
                rollout.step(tau)?;
            }
        }
        Ok(path)
    }

    /// The figures kept per sample: link-point speed, manipulability, `σ_min(J)`.
    fn measure(&mut self, arm: &Arm, levers: &[f64; MAX_JOINTS], k: usize, q: &JVec, dq: &JVec) {
        let speed: f64 = (0..self.n).map(|j| dq[j].abs() * levers[j]).sum();
        self.point_speed = self.point_speed.max(speed);
        self.speeds.push(speed);
        let kin = arm.kinematics(q);
        self.min_manipulability = self.min_manipulability.min(kin.manipulability().value);
        let sigma = kin.sigma_min();
        if sigma < self.min_sigma.0 {
            self.min_sigma = (sigma, k as f64 / self.intervals as f64);
        }
    }

    /// The path a task actually took in a sampled execution: `states[k]` and `torques[k]`
    /// at ticks `k = 0 … K` of a motion of duration `t_f` (`K ≥ 1`).
    pub fn from_execution(arm: &Arm, states: &[JointState], torques: &[JVec], t_f: f64) -> Self {
        let n = arm.dof();
        let levers = lever_arms(arm);
        let intervals = states.len().saturating_sub(1).max(1);
        let mut path = Path {
            n,
            intervals,
            q: Vec::with_capacity(intervals + 1),
            dq: Vec::with_capacity(intervals + 1),
            inertial: Vec::with_capacity(intervals + 1),
            gravity: Vec::with_capacity(intervals + 1),
            point_speed: 0.0,
            min_manipulability: f64::INFINITY,
            min_sigma: (f64::INFINITY, 0.0),
            speeds: Vec::with_capacity(intervals + 1),
        };
        for k in 0..=intervals {
            let s = states[k.min(states.len() - 1)];
            let tau = torques[k.min(torques.len() - 1)];
            let gravity = arm.dynamics(&s.q, &JVec::zeros()).gravity;
            let dq = s.qd * t_f;
            path.q.push(s.q);
            path.dq.push(dq);
            path.inertial.push((tau - gravity) * (t_f * t_f));
            path.gravity.push(gravity);
            path.measure(arm, &levers, k, &s.q, &dq);
        }
        path
    }

    /// Smallest singular value of `J` along the path \[m\] and where (`u`): how close the
    /// motion comes to a kinematic singularity.
    pub fn min_sigma(&self) -> (f64, f64) {
        self.min_sigma
    }

    /// The largest joint-angle difference between this path and `other` over `u ∈ [0, 1]`
    /// \[rad\], at this path's samples, and where: `(difference, u, joint from 0)`.
    pub fn shape_difference(&self, other: &Path) -> (f64, f64, usize) {
        let mut worst = (0.0, 0.0, 0);
        for (k, q) in self.q.iter().enumerate() {
            let u = k as f64 / self.intervals as f64;
            let o = other.posture(u);
            for j in 0..self.n {
                let d = (q[j] - o[j]).abs();
                // NaN compares false: a non-finite path is as different as it gets
                if !(d <= worst.0) {
                    worst = (if d.is_nan() { f64::INFINITY } else { d }, u, j);
                }
            }
        }
        worst
    }

    /// Number of sample intervals over `u ∈ [0, 1]`.
    pub fn intervals(&self) -> usize {
        self.intervals
    }

    /// Number of joints.
    pub fn dof(&self) -> usize {
        self.n
    }

    /// Posture at the start.
    pub fn start(&self) -> JVec {
        self.q[0]
    }

    /// Posture at the arrival, held afterwards.
    pub fn end(&self) -> JVec {
        self.q[self.intervals]
    }

    /// Samples `(u, Q, Q', A, g)`.
    pub fn samples(&self) -> impl Iterator<Item = (f64, &JVec, &JVec, &JVec, &JVec)> {
        (0..=self.intervals).map(move |k| {
            (
                k as f64 / self.intervals as f64,
                &self.q[k],
                &self.dq[k],
                &self.inertial[k],
                &self.gravity[k],
            )
        })
    }

    /// Largest link-point speed per unit `u` \[m\]; at duration `t_f` the speed bound is this
    /// divided by `t_f` [m/s]. The cubic interpolant's speed between samples exceeds the
    /// sampled maximum by `O(du²)`; callers inflate it by [`SPEED_SAFETY`].
    pub fn point_speed(&self) -> f64 {
        self.point_speed * SPEED_SAFETY
    }

    /// [`Path::point_speed`] over `u ∈ [u0, u1]` only: the largest sampled speed of the
    /// samples bracketing the interval, inflated by [`SPEED_SAFETY`] \[m\].
    pub fn point_speed_between(&self, u0: f64, u1: f64) -> f64 {
        let k = self.intervals as f64;
        let lo = ((u0.clamp(0.0, 1.0) * k).floor() as usize).min(self.intervals);
        let hi = ((u1.clamp(0.0, 1.0) * k).ceil() as usize).min(self.intervals);
        let sampled = self.speeds[lo..=hi.max(lo)]
            .iter()
            .fold(0.0_f64, |m, v| m.max(*v));
        sampled * SPEED_SAFETY
    }

    /// Smallest manipulability `√det(J Jᵀ)` along the path \[m²\]: how close the motion comes
    /// to a kinematic singularity, where the operational-space inertia blows up and small
    /// posture errors change the null-space motion a lot.
    pub fn min_manipulability(&self) -> f64 {
        self.min_manipulability
    }

    /// `Q(u)` by cubic Hermite interpolation of the samples (`u` clamped to `[0, 1]`).
    pub fn posture(&self, u: f64) -> JVec {
        if !(u > 0.0) {
            return self.q[0];
        }
        if u >= 1.0 {
            return self.q[self.intervals];
        }
        let x = u * self.intervals as f64;
        let k = (x.floor() as usize).min(self.intervals - 1);
        let s = x - k as f64;
        let h = 1.0 / self.intervals as f64;
        let (s2, s3) = (s * s, s * s * s);
        let h00 = 2.0 * s3 - 3.0 * s2 + 1.0;
        let h10 = s3 - 2.0 * s2 + s;
        let h01 = -2.0 * s3 + 3.0 * s2;
        let h11 = s3 - s2;
        self.q[k] * h00 + self.dq[k] * (h10 * h) + self.q[k + 1] * h01 + self.dq[k + 1] * (h11 * h)
    }

    /// Joint torque at sample `k` for duration `t_f`: `A / t_f² + g`.
    pub fn torque(&self, k: usize, t_f: f64) -> JVec {
        self.inertial[k] / (t_f * t_f) + self.gravity[k]
    }
}

/// Factor on the sampled link-point speed bound (see [`Path::point_speed`]).
pub const SPEED_SAFETY: f64 = 1.05;

/// Keeps the paths this process simulates from now on, by everything a simulation depends
/// on (the arm, the controller, the subtask, the start, the goal, the duration, the
/// samples, the coupling), so that the variants of a sweep that share an arm problem —
/// repeats, or axes no path reads — simulate each path once. A kept path is the same bits
/// the simulation would give (it is deterministic), so no result depends on it; at most 64
/// paths (0.5–1.5 MB each) are kept, a full cache is emptied. Off by default: one run
/// reuses nothing. `kairos_sweep::execute` turns it on.
pub fn share_paths() {
    cache::ON.store(true, std::sync::atomic::Ordering::Relaxed);
}

/// The shared paths of [`share_paths`]: single simulations, and the executions of a whole
/// timed task list (the certification's, cut into one path per task).
pub(crate) mod cache {
    use super::Path;
    use std::collections::HashMap;
    use std::sync::atomic::{AtomicBool, Ordering};
    use std::sync::{Mutex, OnceLock};

    /// Most paths kept.
    const CAPACITY: usize = 64;
    /// Most executions kept (an arm's whole task list each).
    const EXECUTIONS: usize = 32;

    /// Whether paths are kept ([`super::share_paths`]).
    pub(super) static ON: AtomicBool = AtomicBool::new(false);

    fn paths() -> &'static Mutex<HashMap<String, Path>> {
        static PATHS: OnceLock<Mutex<HashMap<String, Path>>> = OnceLock::new();
        PATHS.get_or_init(|| Mutex::new(HashMap::new()))
    }

    fn executions() -> &'static Mutex<HashMap<String, Vec<Path>>> {
        static EXECUTIONS: OnceLock<Mutex<HashMap<String, Vec<Path>>>> = OnceLock::new();
        EXECUTIONS.get_or_init(|| Mutex::new(HashMap::new()))
    }

    /// Whether anything is kept ([`super::share_paths`]): the callers ask before they
    /// build a key, so the accessors below do not ask again.
    pub(crate) fn on() -> bool {
        ON.load(Ordering::Relaxed)
    }

    /// The execution stored under `key`, if any.
    pub(crate) fn execution(key: &str) -> Option<Vec<Path>> {
        executions().lock().ok()?.get(key).cloned()
    }

    /// Stores an execution under `key`.
    pub(crate) fn keep_execution(key: String, paths: &[Path]) {
        if let Ok(mut kept) = executions().lock() {
            if kept.len() >= EXECUTIONS {
                kept.clear();
            }
            kept.insert(key, paths.to_vec());
        }
    }

    /// The path stored under `key`, if any.
    pub(super) fn get(key: &str) -> Option<Path> {
        paths().lock().ok()?.get(key).cloned()
    }

    /// Stores `path` under `key`.
    pub(super) fn put(key: String, path: &Path) {
        if let Ok(mut paths) = paths().lock() {
            if paths.len() >= CAPACITY {
                paths.clear();
            }
            paths.insert(key, path.clone());
        }
    }
}
