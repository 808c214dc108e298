//! The rapier2d plant: every arm a rapier multibody (a fixed base, one dynamic body per
//! link, revolute joints), link capsules and the cell's obstacles as colliders, so that
//! bodies that touch push each other.
//!
//! One algorithm: build the world from the arm models, then per tick apply the joint
//! torques as link torques, step rapier, read the joint coordinates back and collect the
//! step's contacts. rapier integrates the multibody semi-implicitly, first order in the
//! substep length `dt / substeps` and dissipative (`../shared/notes/rapier-parry.md`); the
//! exact plant stays the reference. It calls the torque law once per step at its start, so
//! it runs sampled coupling only.

use crate::border::{from_rapier, to_rapier};
use crate::{Contact, ContactBody, Plant, PlantError, TorqueLaw};
use kairos_geometry::Obstacle;
use kairos_model::{Arm, JVec, JointState, MAX_JOINTS, Vec2};
use rapier2d_f64::math::{Pose, Vector};
use rapier2d_f64::prelude::{
    ColliderBuilder, MassProperties, MultibodyJointHandle, PhysicsWorld, RevoluteJointBuilder,
    RigidBodyBuilder, RigidBodyHandle,
};

/// The rapier plant's options.
#[derive(Debug, Clone, PartialEq)]
pub struct RapierOptions {
    /// rapier's solver substeps per control tick (`num_solver_iterations`), its accuracy
    /// knob: the error is proportional to `dt / substeps`; ≥ 1.
    pub substeps: usize,
    /// Arm–arm and arm–obstacle contacts (on), or none: a pure multibody comparison with
    /// the exact plant (off). With contacts, the non-adjacent links of an arm with
    /// self-collision ([`Arm::self_collision`]) collide with each other too.
    pub contacts: bool,
    /// The cell's obstacles, fixed colliders (only used with `contacts`).
    pub obstacles: Vec<Obstacle>,
}

impl Default for RapierOptions {
    /// Four substeps (the notes' choice at 1 ms: ≈ 1e-3 rad against the exact plant over
    /// 5 s, about twice the cost of one), contacts on, no obstacles.
    fn default() -> Self {
        Self {
            substeps: 4,
            contacts: true,
            obstacles: Vec::new(),
        }
    }
}

/// Why a rapier plant cannot be built.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum RapierError {
    /// Not one initial state per arm.
    #[error("{arms} arms but {states} initial states")]
    StateCount {
        /// Number of arms.
        arms: usize,
        /// Number of initial states.
        states: usize,
    },
    /// The step length is not positive and finite.
    #[error("the time step must be positive and finite, got {0} s")]
    TimeStep(f64),
    /// No substeps.
    #[error("the rapier plant needs at least 1 substep, got 0")]
    Substeps,
    /// rapier has one gravity per world.
    #[error(
        "arm {arm}: its gravity differs from arm 0's (the rapier plant has one gravity per cell)"
    )]
    Gravity {
        /// The arm whose gravity differs.
        arm: usize,
    },
    /// An initial state is not finite.
    #[error("arm {arm}: non-finite initial state")]
    State {
        /// Arm index.
        arm: usize,
    },
    /// An obstacle rapier cannot take (non-finite, or not of positive size).
    #[error("obstacle {index}: its centre, size and angle must be finite, its size positive")]
    Obstacle {
        /// Obstacle index.
        index: usize,
    },
    /// rapier refused a joint (never for a serial chain built here: a guard, not a case).
    #[error("arm {arm}: rapier refused joint {joint}")]
    Joint {
        /// Arm index.
        arm: usize,
        /// Joint index, from 0.
        joint: usize,
    },
}

/// The rapier handles of one arm.
#[derive(Debug, Clone)]
struct ArmBodies {
    /// The multibody joint of each link (joint `k` holds link `k` to its parent).
    joints: Vec<MultibodyJointHandle>,
    /// The link bodies, proximal first.
    links: Vec<RigidBodyHandle>,
}

/// Arms as rapier multibodies, with contacts between arms and with obstacles.
pub struct RapierPlant {
    world: PhysicsWorld,
    bodies: Vec<ArmBodies>,
    states: Vec<JointState>,
    contacts: Vec<Contact>,
    /// Scratch for the torques of a step, so that a failed law leaves rapier untouched.
    torques: Vec<JVec>,
    options: RapierOptions,
    dt: f64,
    tick: u64,
}

impl std::fmt::Debug for RapierPlant {
    // rapier's world has no Debug; the arms' states and the options say what matters.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("RapierPlant")
            .field("states", &self.states)
            .field("options", &self.options)
            .field("dt", &self.dt)
            .field("tick", &self.tick)
            .field("contacts", &self.contacts)
            .finish_non_exhaustive()
    }
}

/// Collider user data: the top bit marks an obstacle, else `arm << 32 | link`.
const OBSTACLE_BIT: u128 = 1 << 127;

fn encode(body: ContactBody) -> u128 {
    match body {
        ContactBody::Link { arm, link } => ((arm as u128) << 32) | link as u128,
        ContactBody::Obstacle(index) => OBSTACLE_BIT | index as u128,
    }
}

fn decode(data: u128) -> ContactBody {
    if data & OBSTACLE_BIT != 0 {
        ContactBody::Obstacle((data & !OBSTACLE_BIT) as usize)
    } else {
        ContactBody::Link {
            arm: (data >> 32) as usize,
            link: (data & 0xffff_ffff) as usize,
        }
    }
}

fn finite_state(s: &JointState) -> bool {
    s.q.iter().chain(s.qd.iter()).all(|v| v.is_finite())
}

impl RapierPlant {
    /// A plant at `t = 0`: the arms `arms` in their initial states `states`, stepped by
    /// `dt > 0` \[s\] with `options`. The arms must share one gravity.
    ///
    /// # Errors
    /// A [`RapierError`]: `StateCount` unless there is one state per arm, `TimeStep` for a
    /// `dt` not positive and finite, `Substeps` for 0 substeps, `Gravity` for an arm whose
    /// gravity differs from arm 0's, `State` for a non-finite initial state, `Obstacle` for
    /// an obstacle rapier cannot take (with contacts on), `Joint` if rapier refuses a joint.
    pub fn new(
        arms: &[Arm],
        states: Vec<JointState>,
        dt: f64,
        options: RapierOptions,
    ) -> Result<Self, RapierError> {
        if arms.len() != states.len() {
            return Err(RapierError::StateCount {
                arms: arms.len(),
                states: states.len(),
            });
        }
        if !(dt > 0.0 && dt.is_finite()) {
            return Err(RapierError::TimeStep(dt));
        }
        if options.substeps == 0 {
            return Err(RapierError::Substeps);
        }
        let gravity = arms
            .first()
            .map_or(kairos_model::Vec2::zeros(), Arm::gravity);
        if let Some(arm) = arms.iter().position(|a| a.gravity() != gravity) {
            return Err(RapierError::Gravity { arm });
        }
        if let Some(arm) = states.iter().position(|s| !finite_state(s)) {
            return Err(RapierError::State { arm });
        }
        let mut world = PhysicsWorld {
            gravity: to_rapier(gravity),
            ..PhysicsWorld::default()
        };
        world.integration_parameters.dt = dt;
        world.integration_parameters.num_solver_iterations = options.substeps;
        let mut bodies = Vec::with_capacity(arms.len());
        for (index, (arm, state)) in arms.iter().zip(&states).enumerate() {
            bodies.push(build_arm(&mut world, index, arm, state, options.contacts)?);
        }
        if options.contacts {
            for (index, obstacle) in options.obstacles.iter().enumerate() {
                let collider = obstacle_collider(obstacle)
                    .ok_or(RapierError::Obstacle { index })?
                    .user_data(encode(ContactBody::Obstacle(index)));
                world.colliders.insert(collider);
            }
        }
        Ok(Self {
            world,
            bodies,
            torques: vec![JVec::zeros(); states.len()],
            states,
            contacts: Vec::new(),
            options,
            dt,
            tick: 0,
        })
    }

    /// The options the plant was built with.
    pub fn options(&self) -> &RapierOptions {
        &self.options
    }

    /// Where rapier holds link `link` (from 0) of arm `arm`: its proximal joint \[m\] and its
    /// absolute angle \[rad\], wrapped to `(−π, π]` (the body's rotation, unlike `q`).
    pub fn link_pose(&self, arm: usize, link: usize) -> Option<(Vec2, f64)> {
        let handle = *self.bodies.get(arm)?.links.get(link)?;
        let pose = self.world.bodies.get(handle)?.position();
        Some((from_rapier(pose.translation), pose.rotation.angle()))
    }

    /// Moves arm `arm` to `state` (a reset): the joint coordinates and velocities are
    /// written into rapier and the link bodies placed accordingly. Coordinates are set by
    /// a displacement from the current ones, so `q` reads back to within rounding.
    ///
    /// # Errors
    /// [`PlantError::NonFinite`] when `state` is not finite; the plant is then unchanged.
    pub fn set_state(&mut self, arm: usize, state: JointState) -> Result<(), PlantError> {
        if !finite_state(&state) {
            return Err(PlantError::NonFinite {
                arm,
                what: "state",
                t: self.time(),
            });
        }
        write_state(&mut self.world, &self.bodies[arm], &state);
        self.states[arm] = read_state(&self.world, &self.bodies[arm]);
        Ok(())
    }

    /// The torques of the step, read from the law at its start; the rapier world is not
    /// touched if the law fails or a torque is not finite.
    fn sample_torques(&mut self, law: &mut dyn TorqueLaw) -> Result<(), PlantError> {
        let t = self.time();
        for (i, s) in self.states.iter().enumerate() {
            let tau = law.torque(i, t, s)?;
            if !tau.iter().all(|v| v.is_finite()) {
                return Err(PlantError::NonFinite {
                    arm: i,
                    what: "torque",
                    t,
                });
            }
            self.torques[i] = tau;
        }
        Ok(())
    }

    /// The commanded joint torques as equal and opposite link torques: joint `k` turns
    /// link `k` by `+τ_k` and its parent by `−τ_k`, so link `k` gets `τ_k − τ_{k+1}` (the
    /// reaction on the fixed base is dropped, harmlessly). Exact: the multibody maps each
    /// link torque through `Jᵀ`, whose angular row of link `k` is 1 on joints `0..=k`.
    fn apply_torques(&mut self) {
        for (arm, tau) in self.bodies.iter().zip(&self.torques) {
            let n = arm.links.len();
            for (k, &handle) in arm.links.iter().enumerate() {
                let next = if k + 1 < n { tau[k + 1] } else { 0.0 };
                let body = &mut self.world.bodies[handle];
                // User torques persist across steps in rapier: reset, then set this tick's.
                body.reset_torques(false);
                body.add_torque(tau[k] - next, false);
            }
        }
    }

    /// The step's touching collider pairs, deepest penetration and summed impulse.
    fn collect_contacts(&mut self) {
        self.contacts.clear();
        for pair in self.world.narrow_phase.contact_pairs() {
            if !pair.has_any_active_contact() {
                continue;
            }
            let impulse = pair.total_impulse_magnitude();
            let distance = pair
                .find_deepest_contact()
                .map_or(f64::INFINITY, |(_, c)| c.dist);
            // Speculative contacts within the prediction distance that did not act are no
            // contact; a pair that pushed (impulse) or overlaps is one.
            if !(impulse > 0.0 || distance <= 0.0) {
                continue;
            }
            let (Some(c1), Some(c2)) = (
                self.world.colliders.get(pair.collider1),
                self.world.colliders.get(pair.collider2),
            ) else {
                continue;
            };
            let (x, y) = (decode(c1.user_data), decode(c2.user_data));
            let (a, b) = if x <= y { (x, y) } else { (y, x) };
            self.contacts.push(Contact {
                a,
                b,
                penetration: (-distance).max(0.0),
                impulse,
            });
        }
        // The narrow phase's pair order follows its graph; sort so a step's list is
        // deterministic to read and compare.
        self.contacts.sort_by_key(|c| (c.a, c.b));
    }

    /// The part of [`Plant::step`] around rapier's own `step`, split out so a benchmark can
    /// time the plant's overhead: before.
    ///
    /// # Errors
    /// The law's error ([`PlantError::Law`]), or [`PlantError::NonFinite`] for a non-finite
    /// torque; rapier is then untouched.
    #[doc(hidden)]
    pub fn prepare(&mut self, law: &mut dyn TorqueLaw) -> Result<(), PlantError> {
        self.sample_torques(law)?;
        self.apply_torques();
        Ok(())
    }

    /// rapier's `step` alone (benchmarks).
    #[doc(hidden)]
    pub fn step_world(&mut self) {
        self.world.step();
    }

    /// The part of [`Plant::step`] after rapier's `step` (benchmarks): reads the state
    /// back, collects contacts, counts the tick.
    ///
    /// # Errors
    /// [`PlantError::NonFinite`] when rapier quarantined a body of an arm or an arm's state
    /// read back is not finite.
    #[doc(hidden)]
    pub fn finish(&mut self) -> Result<(), PlantError> {
        let t = (self.tick + 1) as f64 * self.dt;
        if let Some(&handle) = self.world.quarantine().bodies().first() {
            let arm = self
                .bodies
                .iter()
                .position(|a| a.links.contains(&handle))
                .unwrap_or(0);
            return Err(PlantError::NonFinite {
                arm,
                what: "rapier body",
                t,
            });
        }
        for (i, arm) in self.bodies.iter().enumerate() {
            let s = read_state(&self.world, arm);
            if !finite_state(&s) {
                return Err(PlantError::NonFinite {
                    arm: i,
                    what: "state",
                    t,
                });
            }
            self.states[i] = s;
        }
        if self.options.contacts {
            self.collect_contacts();
        }
        self.tick += 1;
        Ok(())
    }
}

/// Builds arm `index` as a multibody at joint coordinates 0 (every link along +x), then
/// displaces it to `state`: from zero the coordinates become exactly `q`.
fn build_arm(
    world: &mut PhysicsWorld,
    index: usize,
    arm: &Arm,
    state: &JointState,
    contacts: bool,
) -> Result<ArmBodies, RapierError> {
    let base = to_rapier(arm.base());
    let mut parent = world.insert_body(RigidBodyBuilder::fixed().translation(base));
    let mut anchor = Vector::ZERO;
    let mut x = base.x;
    let mut joints = Vec::with_capacity(arm.dof());
    let mut links = Vec::with_capacity(arm.dof());
    for (k, link) in arm.links().iter().enumerate() {
        let mass = MassProperties::new(Vector::new(link.com, 0.0), link.mass, link.inertia);
        // An arm at rest would fall asleep and then ignore written state and torques.
        let mut builder = RigidBodyBuilder::dynamic()
            .can_sleep(false)
            .translation(Vector::new(x, base.y));
        if !contacts {
            builder = builder.additional_mass_properties(mass);
        }
        let body = world.insert_body(builder);
        if contacts {
            let collider = ColliderBuilder::capsule_from_endpoints(
                Vector::ZERO,
                Vector::new(link.length, 0.0),
                link.radius,
            )
            .mass_properties(mass)
            .user_data(encode(ContactBody::Link {
                arm: index,
                link: k,
            }));
            world
                .colliders
                .insert_with_parent(collider, body, &mut world.bodies);
        }
        let joint = RevoluteJointBuilder::new()
            .local_anchor1(anchor)
            .local_anchor2(Vector::ZERO)
            .contacts_enabled(false);
        let handle =
            world
                .insert_multibody_joint(parent, body, joint)
                .ok_or(RapierError::Joint {
                    arm: index,
                    joint: k,
                })?;
        joints.push(handle);
        links.push(body);
        parent = body;
        anchor = Vector::new(link.length, 0.0);
        x += link.length;
    }
    let arm_bodies = ArmBodies { joints, links };
    let PhysicsWorld {
        bodies,
        multibody_joints,
        ..
    } = world;
    let first = arm_bodies.joints[0];
    let (mb, _) = multibody_joints.get_mut(first).ok_or(RapierError::Joint {
        arm: index,
        joint: 0,
    })?;
    // Resolves the fixed root (until then the root is a free 3-DoF joint and every
    // generalised index is shifted by 3).
    mb.forward_kinematics(bodies, true);
    // Links of one arm collide where the arm says so (not adjacent ones: their joints
    // disable contacts — the hinge, where their capsules always overlap; the fold limit of
    // adjacent links is watched by the run's monitor, not simulated).
    mb.set_self_contacts_enabled(contacts && arm.self_collision());
    // rapier sets 0.1 per joint by default: ~100 % one-step q̈ error; the model has none.
    mb.damping_mut().fill(0.0);
    write_state(world, &arm_bodies, state);
    Ok(arm_bodies)
}

/// Writes joint coordinates and velocities and places the link bodies.
fn write_state(world: &mut PhysicsWorld, arm: &ArmBodies, state: &JointState) {
    let PhysicsWorld {
        bodies,
        multibody_joints,
        ..
    } = world;
    let mut index = [0usize; MAX_JOINTS];
    for (k, &handle) in arm.joints.iter().enumerate() {
        if let Some((_, id)) = multibody_joints.get(handle) {
            index[k] = id;
        }
    }
    let Some((mb, _)) = multibody_joints.get_mut(arm.joints[0]) else {
        return;
    };
    let mut disp = [0.0; MAX_JOINTS];
    let mut vel = [0.0; MAX_JOINTS];
    for k in 0..arm.joints.len() {
        if let Some(link) = mb.link(index[k]) {
            disp[link.assembly_id()] = state.q[k] - link.joint().coords().z;
            vel[link.assembly_id()] = state.qd[k];
        }
    }
    let ndofs = mb.ndofs();
    mb.apply_displacements(&disp[..ndofs]);
    mb.generalized_velocity_mut().copy_from_slice(&vel[..ndofs]);
    mb.forward_kinematics(bodies, false);
    mb.update_rigid_bodies(bodies, true);
}

/// The joint coordinates (which do not wrap, unlike the bodies' angles) and velocities.
fn read_state(world: &PhysicsWorld, arm: &ArmBodies) -> JointState {
    let mut s = JointState::at_rest(JVec::zeros());
    for (k, &handle) in arm.joints.iter().enumerate() {
        let Some((mb, id)) = world.multibody_joints.get(handle) else {
            s.q[k] = f64::NAN;
            continue;
        };
        match mb.link(id) {
            Some(link) => {
                s.q[k] = link.joint().coords().z;
                s.qd[k] = mb.joint_velocity(link)[0];
            }
            None => s.q[k] = f64::NAN,
        }
    }
    s
}

fn obstacle_collider(obstacle: &Obstacle) -> Option<ColliderBuilder> {
    match *obstacle {
        Obstacle::Circle { center, radius } => {
            let ok = center.iter().all(|v| v.is_finite()) && radius > 0.0 && radius.is_finite();
            ok.then(|| {
                ColliderBuilder::ball(radius).position(Pose::from_translation(to_rapier(center)))
            })
        }
        Obstacle::Box {
            center,
            half_extents,
            angle,
        } => {
            let ok = center.iter().all(|v| v.is_finite())
                && half_extents.iter().all(|v| *v > 0.0 && v.is_finite())
                && angle.is_finite();
            ok.then(|| {
                ColliderBuilder::cuboid(half_extents.x, half_extents.y)
                    .position(Pose::new(to_rapier(center), angle))
            })
        }
    }
}

impl Plant for RapierPlant {
    fn name(&self) -> &'static str {
        "rapier"
    }

    fn reevaluates_within_step(&self) -> bool {
        false
    }

    fn arms(&self) -> usize {
        self.states.len()
    }

    fn state(&self, arm: usize) -> &JointState {
        &self.states[arm]
    }

    fn tick(&self) -> u64 {
        self.tick
    }

    fn dt(&self) -> f64 {
        self.dt
    }

    fn step(&mut self, law: &mut dyn TorqueLaw) -> Result<(), PlantError> {
        self.prepare(law)?;
        self.step_world();
        self.finish()
    }

    fn contacts(&self) -> &[Contact] {
        &self.contacts
    }
}
