//! The execution-limit monitor: every tick, per arm, joint torques above `tau_max`, joints
//! outside their `joint_limits` and links of one arm overlapping each other (the
//! self-collision of [`kairos_geometry::arm_self`]). The scheduler plans inside every one
//! of these; this is the watch on what was executed — a plant that is not the planner's
//! model, a run `--as-written`, a sampled controller leaving its path near a singular
//! posture. Any violation fails the run (exit 5) after every output is written.

use crate::monitor::ClearanceMonitor;
use crate::trace::Sample;
use kairos_geometry::{ArmShape, self_pairs};
use kairos_model::{JVec, JointLimits};
use kairos_scenario::Scenario;
use serde::Serialize;

/// What was broken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum ViolationKind {
    /// A joint torque above its `tau_max`.
    Torque,
    /// A joint outside its `joint_limits`.
    JointLimit,
    /// Two links of one arm overlapping.
    SelfCollision,
}

/// One limit an arm broke during a run, over every tick it was broken.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Violation {
    /// The arm's name.
    pub arm: String,
    /// What was broken.
    pub kind: ViolationKind,
    /// The joint, from 1 (torque and joint limits); for a self-collision the lower link.
    pub joint: usize,
    /// For a self-collision, the other link (from 1); otherwise equal to `joint`.
    pub other: usize,
    /// Ticks on which it was broken.
    pub ticks: u64,
    /// The first such tick's time \[s\].
    pub first: f64,
    /// When it was worst \[s\].
    pub worst_at: f64,
    /// How badly, at worst: torque `|τ| / τ_max` (> 1), joint limit the excess \[rad\],
    /// self-collision the overlap \[m\].
    pub worst: f64,
    /// The value at worst: `|τ|` [N·m], the joint angle \[rad\], the overlap \[m\].
    pub value: f64,
    /// The limit it broke: `τ_max` [N·m], the joint limit \[rad\], 0 m for a self-collision.
    pub limit: f64,
}

impl std::fmt::Display for Violation {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        let from = format!(
            "{} tick(s) from {:.3} s, worst at {:.3} s",
            self.ticks, self.first, self.worst_at
        );
        match self.kind {
            ViolationKind::Torque => write!(
                f,
                "arm {} joint {}: torque {:.4} N m, {:.3}x its limit tau_max = {} N m ({from})",
                self.arm, self.joint, self.value, self.worst, self.limit
            ),
            ViolationKind::JointLimit => write!(
                f,
                "arm {} joint {}: angle {:.4} rad, {:.4} rad beyond its joint limit {} rad ({from})",
                self.arm, self.joint, self.value, self.worst, self.limit
            ),
            ViolationKind::SelfCollision => write!(
                f,
                "arm {} links {} and {}: overlap by {:.4} m (self-collision; {from})",
                self.arm, self.joint, self.other, self.worst
            ),
        }
    }
}

/// A torque within this relative amount of its limit is at the limit (the hold law
/// saturates at exactly `τ_max`; its rounding is no violation).
const TORQUE_ROUNDING: f64 = 1e-9;

#[derive(Debug, Clone)]
struct ArmLimits {
    name: String,
    dof: usize,
    tau_max: Option<JVec>,
    limits: JointLimits,
}

/// Accumulates every arm's violations.
#[derive(Debug, Clone)]
pub struct ViolationMonitor {
    arms: Vec<ArmLimits>,
    /// In order of first occurrence, one per (arm, kind, joint or link pair).
    found: Vec<(usize, Violation)>,
}

impl ViolationMonitor {
    /// Watches every arm of the scenario against its own limits.
    pub fn new(s: &Scenario) -> Self {
        Self {
            arms: s
                .arms
                .iter()
                .map(|a| ArmLimits {
                    name: a.name.clone(),
                    dof: a.arm.dof(),
                    tau_max: a.tau_max,
                    limits: *a.arm.limits(),
                })
                .collect(),
            found: Vec::new(),
        }
    }

    #[allow(clippy::too_many_arguments)]
    fn note(
        &mut self,
        arm: usize,
        kind: ViolationKind,
        joint: usize,
        other: usize,
        t: f64,
        worst: f64,
        value: f64,
        limit: f64,
    ) {
        let hit = self
            .found
            .iter_mut()
            .find(|(a, v)| *a == arm && v.kind == kind && v.joint == joint && v.other == other);
        match hit {
            Some((_, v)) => {
                v.ticks += 1;
                // NaN compares false: a non-finite value is the worst
                if !(worst <= v.worst) {
                    v.worst = worst;
                    v.worst_at = t;
                    v.value = value;
                }
            }
            None => self.found.push((
                arm,
                Violation {
                    arm: self.arms[arm].name.clone(),
                    kind,
                    joint,
                    other,
                    ticks: 1,
                    first: t,
                    worst_at: t,
                    worst,
                    value,
                    limit,
                },
            )),
        }
    }

    /// Takes one tick at `t`: every arm's sample and shape, in scenario order, and the
    /// collision monitor that has just observed them (its self-clearances tell which arms
    /// overlap, so their link pairs are listed only then).
    pub fn observe(
        &mut self,
        t: f64,
        samples: &[Sample],
        shapes: &[ArmShape],
        clearance: &ClearanceMonitor,
    ) {
        for i in 0..self.arms.len().min(samples.len()) {
            let s = &samples[i];
            let (dof, tau_max, limits) = {
                let a = &self.arms[i];
                (a.dof, a.tau_max, a.limits)
            };
            if let Some(lim) = tau_max {
                for j in 0..dof {
                    let tau = s.command.tau[j].abs();
                    if !(tau <= lim[j] * (1.0 + TORQUE_ROUNDING)) {
                        self.note(
                            i,
                            ViolationKind::Torque,
                            j + 1,
                            j + 1,
                            t,
                            tau / lim[j],
                            tau,
                            lim[j],
                        );
                    }
                }
            }
            // (a non-finite state never gets here: the plant refuses it)
            for j in 0..dof {
                let q = s.state.q[j];
                let excess = limits.excess(j, q);
                if excess > 0.0 {
                    let (lo, hi) = limits.get(j);
                    let limit = if q < lo { lo } else { hi };
                    self.note(
                        i,
                        ViolationKind::JointLimit,
                        j + 1,
                        j + 1,
                        t,
                        excess,
                        q,
                        limit,
                    );
                }
            }
            // every overlapping pair of links, not only the deepest
            if clearance.last_own(i) < 0.0
                && let Some(shape) = shapes.get(i)
            {
                for p in self_pairs(shape).filter(|p| p.distance < 0.0) {
                    self.note(
                        i,
                        ViolationKind::SelfCollision,
                        p.link + 1,
                        p.other + 1,
                        t,
                        -p.distance,
                        -p.distance,
                        0.0,
                    );
                }
            }
        }
    }

    /// The violations, in arm order, then in order of first occurrence.
    pub fn finish(self) -> Vec<Violation> {
        let mut found = self.found;
        found.sort_by_key(|(a, _)| *a);
        found.into_iter().map(|(_, v)| v).collect()
    }
}
