//! One conformance suite for every plant: the same test bodies, generic over [`Kind`],
//! run on the exact plant and on the rapier plant (with its default contacts on, which
//! must not change the dynamics of an arm alone). Each kind states what its integrator
//! predicts (order, whether it dissipates); the bodies check the plant against
//! `kairos-model` and that prediction. Contacts, which only rapier has, follow at the end.
#![cfg(feature = "rapier")]
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{arm_at, paper_arm};
use kairos_geometry::{ArmShape, arm_arm};
use kairos_model::{Arm, JVec, JointState, Vec2, jvec};
use kairos_plant::{
    ContactBody, ExactPlant, Held, Plant, PlantError, RapierOptions, RapierPlant, TorqueLaw,
};
use kairos_test_support::rng::Rng;

/// A plant under test.
trait Kind {
    /// Builds the plant with `substeps` integrator substeps per tick.
    fn build(arms: &[Arm], states: Vec<JointState>, dt: f64, substeps: usize) -> Box<dyn Plant>;
    /// The step at which one tick from rest measures `q̈ = q̇(dt) / dt`.
    const PROBE_DT: f64;
    /// Global order of the integrator in the substep length.
    const ORDER: i32;
    /// Whether the integrator only ever loses energy (rapier) rather than wandering by its
    /// truncation error (RK4).
    const DISSIPATIVE: bool;
}

struct Exact;
struct Rapier;

impl Kind for Exact {
    fn build(arms: &[Arm], states: Vec<JointState>, dt: f64, substeps: usize) -> Box<dyn Plant> {
        Box::new(ExactPlant::new(arms.to_vec(), states, dt).with_substeps(substeps))
    }
    // From rest under a constant torque the third derivative vanishes (q̈ depends on q̇
    // only quadratically, and q̇ = 0), so q̇(dt)/dt = q̈ + dt²/6 ∂q̈/∂q q̈: at dt = 1e-7
    // ~1e-14 even where ∂q̈/∂q is ~100 (measured 3.5e-11 at 1e-6), and q̇ ≈ 1e-7 q̈ is
    // still computed to 1e-16 relative.
    const PROBE_DT: f64 = 1e-7;
    const ORDER: i32 = 4;
    const DISSIPATIVE: bool = false;
}

impl Kind for Rapier {
    fn build(arms: &[Arm], states: Vec<JointState>, dt: f64, substeps: usize) -> Box<dyn Plant> {
        let options = RapierOptions {
            substeps,
            ..RapierOptions::default()
        };
        Box::new(RapierPlant::new(arms, states, dt, options).expect("valid plant"))
    }
    // One substep from rest is v = h M⁻¹(τ − g) exactly (the semi-implicit Coriolis term is
    // 0 at q̇ = 0): exact at any step, so a control tick probes it.
    const PROBE_DT: f64 = 1e-3;
    const ORDER: i32 = 1;
    const DISSIPATIVE: bool = true;
}

/// τ = g(q) from the state the law is handed: gravity compensation.
struct GravityCompensation<'a>(&'a Arm);

impl TorqueLaw for GravityCompensation<'_> {
    fn torque(&mut self, _arm: usize, _t: f64, s: &JointState) -> Result<JVec, PlantError> {
        Ok(self.0.dynamics(&s.q, &JVec::zeros()).gravity)
    }
}

fn run(plant: &mut dyn Plant, steps: usize, tau: &[JVec]) {
    for _ in 0..steps {
        plant.step(&mut Held(tau)).expect("finite");
    }
}

fn relative(a: &JVec, b: &JVec) -> f64 {
    (a - b).amax() / b.amax()
}

/// At rest, one tick under a random torque gives the model's `q̈` (postures beyond ±π
/// included).
fn torque_at_rest_gives_forward_dynamics<K: Kind>() -> f64 {
    let arm = paper_arm();
    let mut rng = Rng(7);
    let mut worst = 0.0_f64;
    for _ in 0..100 {
        let q = jvec(&[
            rng.range(-7.0, 7.0),
            rng.range(-3.1, 3.1),
            rng.range(-3.1, 3.1),
        ]);
        let tau = jvec(&[
            rng.range(-10.0, 10.0),
            rng.range(-5.0, 5.0),
            rng.range(-2.0, 2.0),
        ]);
        let mut plant = K::build(
            std::slice::from_ref(&arm),
            vec![JointState::at_rest(q)],
            K::PROBE_DT,
            1,
        );
        run(plant.as_mut(), 1, &[tau]);
        let measured = plant.state(0).qd / K::PROBE_DT;
        let model = arm.forward_dynamics(&q, &JVec::zeros(), &tau).unwrap();
        worst = worst.max(relative(&measured, &model));
    }
    assert!(worst < 1e-11, "worst relative q̈ error {worst:e}");
    worst
}

/// The largest |E(t) − E₀| of a passive swing from rest, and E − E₀ at its end.
fn swing_energy<K: Kind>(substeps: usize) -> (f64, f64) {
    let arm = paper_arm();
    let q0 = jvec(&[-1.2, 0.5, 0.3]);
    let dt = 4e-3;
    let mut plant = K::build(
        std::slice::from_ref(&arm),
        vec![JointState::at_rest(q0)],
        dt,
        substeps,
    );
    let e0 = arm.energy(&q0, &JVec::zeros());
    let (mut worst, mut last) = (0.0_f64, 0.0);
    for _ in 0..500 {
        run(plant.as_mut(), 1, &[JVec::zeros()]);
        let s = plant.state(0);
        last = arm.energy(&s.q, &s.qd) - e0;
        worst = worst.max(last.abs());
    }
    (worst, last)
}

/// A passive swing (2 s, E_swing ≈ 6.5 J, dt = 4 ms) changes energy only as the
/// integrator predicts: doubling the substeps divides the error by 2^order; rapier ends
/// with less energy than it started with, RK4 stays within its (tiny) truncation error.
fn passive_swing_energy_follows_the_integrator<K: Kind>() -> [(f64, f64); 3] {
    let e = [1, 2, 4].map(|s| swing_energy::<K>(s));
    let ratio = e[0].0 / e[1].0;
    let expected = 2f64.powi(K::ORDER);
    // ±25 %: the leading error term dominates once the substep is well below the swing's
    // time scale (~0.5 s); the next term shifts the ratio by O(h / T).
    assert!(
        (0.75 * expected..1.25 * expected).contains(&ratio),
        "error ratio {ratio} for substeps 1 → 2 (expected {expected}); errors {e:?}"
    );
    if K::DISSIPATIVE {
        // Never a gain beyond round-off on the energy (1e-12 of 6.5 J).
        assert!(
            e.iter().all(|(_, gain)| *gain < 1e-9),
            "energy gained: {e:?}"
        );
        // rapier's loss is ≈ 6·h relative to E_swing per 5 s (notes): ≤ 5 % at h = 4 ms.
        assert!(e[0].0 < 0.05 * 6.5, "loss {e:?}");
    } else {
        // RK4's energy error ∝ h⁴: 1e-13 J at 0.1 ms over 5 s (notes) → ~1e-7 J at 4 ms.
        assert!(e[0].0 < 1e-5, "energy error {e:?}");
    }
    e
}

/// τ = g(q), sampled every tick, holds the arm where it is: the plant's gravity is the
/// model's. Away from rest the accelerations are round-off (~1e-15 rad/s²), so over 2 s
/// the arm moves by ≪ 1e-9 rad.
fn gravity_compensated_arm_stays_put<K: Kind>() -> f64 {
    let arm = paper_arm();
    let mut rng = Rng(11);
    let mut worst = 0.0_f64;
    for _ in 0..5 {
        let q0 = jvec(&[
            rng.range(-3.1, 3.1),
            rng.range(-3.1, 3.1),
            rng.range(-3.1, 3.1),
        ]);
        let mut plant = K::build(
            std::slice::from_ref(&arm),
            vec![JointState::at_rest(q0)],
            1e-3,
            4,
        );
        for _ in 0..2000 {
            plant.step(&mut GravityCompensation(&arm)).expect("finite");
        }
        worst = worst.max((plant.state(0).q - q0).amax());
    }
    assert!(worst < 1e-9, "moved by {worst:e} rad");
    worst
}

/// Joint angles are the model's relative, unwrapped angles: random postures far beyond
/// ±π read back as given, and a straight arm spun at 10 rad/s about its base without
/// gravity (a relative equilibrium: centrifugal forces act along the links) reaches
/// q₀ = 10 rad after 1 s, with the distal joints staying at 0.
fn joint_angles_are_the_models<K: Kind>() -> f64 {
    let arm = paper_arm();
    let mut rng = Rng(3);
    for _ in 0..50 {
        let q = jvec(&[
            rng.range(-20.0, 20.0),
            rng.range(-20.0, 20.0),
            rng.range(-20.0, 20.0),
        ]);
        let plant = K::build(
            std::slice::from_ref(&arm),
            vec![JointState::at_rest(q)],
            1e-3,
            1,
        );
        assert_eq!(plant.state(0).q, q);
    }
    let free = arm_at(Vec2::zeros(), Vec2::zeros());
    let start = JointState {
        q: JVec::zeros(),
        qd: jvec(&[10.0, 0.0, 0.0]),
    };
    let mut plant = K::build(std::slice::from_ref(&free), vec![start], 1e-3, 1);
    run(plant.as_mut(), 1000, &[JVec::zeros()]);
    let s = plant.state(0);
    let error = (s.q - jvec(&[10.0, 0.0, 0.0])).amax();
    // Both integrators are exact for uniform rotation up to round-off over 1000 steps.
    assert!(error < 1e-9, "q = {:?}", &s.q.as_slice()[..3]);
    error
}

macro_rules! conformance {
    ($($name:ident),* $(,)?) => {
        mod exact {
            $(#[test] fn $name() { println!("exact {}: {:?}", stringify!($name), super::$name::<super::Exact>()); })*
        }
        mod rapier {
            $(#[test] fn $name() { println!("rapier {}: {:?}", stringify!($name), super::$name::<super::Rapier>()); })*
        }
    };
}

conformance!(
    torque_at_rest_gives_forward_dynamics,
    passive_swing_energy_follows_the_integrator,
    gravity_compensated_arm_stays_put,
    joint_angles_are_the_models,
);

#[test]
fn rapier_link_poses_are_the_models_kinematics() {
    // Body k sits at joint k with the cumulative angle (wrapped: the body's rotation).
    let arm = paper_arm();
    let mut rng = Rng(5);
    for _ in 0..50 {
        let q = jvec(&[
            rng.range(-9.0, 9.0),
            rng.range(-9.0, 9.0),
            rng.range(-9.0, 9.0),
        ]);
        let plant = RapierPlant::new(
            std::slice::from_ref(&arm),
            vec![JointState::at_rest(q)],
            1e-3,
            RapierOptions::default(),
        )
        .unwrap();
        let kin = arm.kinematics(&q);
        let mut theta = 0.0;
        for k in 0..3 {
            theta += q[k];
            let (p, angle) = plant.link_pose(0, k).unwrap();
            assert!((p - kin.points()[k]).norm() < 1e-12, "link {k}: {p:?}");
            let wrapped = (theta - angle) / std::f64::consts::TAU;
            assert!(
                (wrapped - wrapped.round()).abs() < 1e-12,
                "link {k}: {angle}"
            );
            assert!(angle.abs() <= std::f64::consts::PI + 1e-12);
        }
    }
}

#[test]
fn rapier_set_state_writes_the_state_back() {
    let arm = paper_arm();
    let mut plant = RapierPlant::new(
        std::slice::from_ref(&arm),
        vec![JointState::at_rest(jvec(&[0.3, 0.2, 0.1]))],
        1e-3,
        RapierOptions::default(),
    )
    .unwrap();
    run(&mut plant, 10, &[JVec::zeros()]);
    let target = JointState {
        q: jvec(&[4.0, -1.0, 2.5]),
        qd: jvec(&[0.5, -0.25, 1.0]),
    };
    plant.set_state(0, target).unwrap();
    assert!((plant.state(0).q - target.q).amax() < 1e-14);
    assert_eq!(plant.state(0).qd, target.qd);
    let (p, _) = plant.link_pose(0, 2).unwrap();
    assert!((p - arm.kinematics(&target.q).points()[2]).norm() < 1e-12);
}

#[test]
fn rapier_refuses_continuous_coupling_and_bad_input() {
    use kairos_plant::{Coupling, RapierError};
    let arm = paper_arm();
    let rest = || vec![JointState::at_rest(JVec::zeros())];
    let plant = RapierPlant::new(
        std::slice::from_ref(&arm),
        rest(),
        1e-3,
        RapierOptions::default(),
    )
    .unwrap();
    assert!(Coupling::Continuous.check(&plant).is_err());
    assert!(Coupling::Sampled.check(&plant).is_ok());
    let bad = |dt, substeps, states: Vec<JointState>| {
        let options = RapierOptions {
            substeps,
            ..RapierOptions::default()
        };
        RapierPlant::new(std::slice::from_ref(&arm), states, dt, options).unwrap_err()
    };
    assert_eq!(bad(0.0, 1, rest()), RapierError::TimeStep(0.0));
    assert_eq!(bad(1e-3, 0, rest()), RapierError::Substeps);
    assert_eq!(
        bad(1e-3, 1, vec![]),
        RapierError::StateCount { arms: 1, states: 0 }
    );
    let other = arm_at(Vec2::new(2.0, 0.0), Vec2::zeros());
    let err = RapierPlant::new(
        &[arm, other],
        [rest(), rest()].concat(),
        1e-3,
        RapierOptions::default(),
    );
    assert_eq!(err.unwrap_err(), RapierError::Gravity { arm: 1 });
}

#[test]
fn rapier_non_finite_torque_is_an_error_and_leaves_the_state_unchanged() {
    let start = JointState::at_rest(jvec(&[0.1, 0.2, 0.3]));
    let mut plant =
        RapierPlant::new(&[paper_arm()], vec![start], 1e-3, RapierOptions::default()).unwrap();
    let tau = [jvec(&[f64::NAN, 0.0, 0.0])];
    assert!(plant.step(&mut Held(&tau)).is_err());
    assert_eq!(*plant.state(0), start);
    assert_eq!(plant.tick(), 0);
}

/// Two arms in a horizontal cell (no gravity), bases 4 m apart, both starting upright and
/// driven towards each other by a constant shoulder torque: their links meet after ~0.6 s.
struct Collision {
    /// The smallest signed clearance between the arms' capsules over the run \[m\].
    min_clearance: f64,
    /// The deepest penetration the plant reported.
    max_reported: f64,
    /// Steps with at least one arm–arm contact.
    contact_steps: usize,
    /// Arm 0's shoulder angle at the end.
    final_q0: f64,
    /// The clearance at the end, the arms pressing on each other \[m\].
    final_clearance: f64,
}

/// A constant shoulder torque; the distal joints held straight by a PD servo (stiff
/// enough that the arm swings as one piece and reaches the other arm).
struct Swing;

impl TorqueLaw for Swing {
    fn torque(&mut self, arm: usize, _t: f64, s: &JointState) -> Result<JVec, PlantError> {
        let mut tau = -100.0 * s.q - 5.0 * s.qd;
        tau[0] = if arm == 0 { -20.0 } else { 20.0 };
        Ok(tau)
    }
}

fn collide(contacts: bool) -> Collision {
    let arms = [
        arm_at(Vec2::new(0.0, 0.0), Vec2::zeros()),
        arm_at(Vec2::new(4.0, 0.0), Vec2::zeros()),
    ];
    let up = JointState::at_rest(jvec(&[std::f64::consts::FRAC_PI_2, 0.0, 0.0]));
    let options = RapierOptions {
        substeps: 4,
        contacts,
        obstacles: Vec::new(),
    };
    let mut plant = RapierPlant::new(&arms, vec![up, up], 1e-3, options).unwrap();
    let mut out = Collision {
        min_clearance: f64::INFINITY,
        max_reported: 0.0,
        contact_steps: 0,
        final_q0: 0.0,
        final_clearance: 0.0,
    };
    for _ in 0..1500 {
        plant.step(&mut Swing).unwrap();
        let shapes = [0, 1].map(|i| ArmShape::new(&arms[i], &plant.state(i).q));
        out.min_clearance = out
            .min_clearance
            .min(arm_arm(&shapes[0], &shapes[1]).distance);
        let mut touched = false;
        for c in plant.contacts() {
            assert!(matches!(
                (c.a, c.b),
                (
                    ContactBody::Link { arm: 0, .. },
                    ContactBody::Link { arm: 1, .. }
                )
            ));
            assert!(c.impulse >= 0.0 && c.penetration >= 0.0);
            out.max_reported = out.max_reported.max(c.penetration);
            touched = true;
        }
        out.contact_steps += usize::from(touched);
    }
    out.final_q0 = plant.state(0).q[0];
    out
}

#[test]
fn rapier_arms_driven_into_each_other_push_each_other() {
    let on = collide(true);
    let off = collide(false);
    println!(
        "contacts on: min clearance {:e} m, final {:e} m, reported {:e} m, {} contact steps, q0 {}; off: min clearance {} m, q0 {}",
        on.min_clearance,
        on.final_clearance,
        on.max_reported,
        on.contact_steps,
        on.final_q0,
        off.min_clearance,
        off.final_q0
    );
    // rapier keeps penetration near its allowed linear error (1 mm by default) while the
    // arms press with 20 N·m: a centimetre would be a failed contact.
    assert!(
        on.min_clearance > -0.01,
        "penetration {}",
        -on.min_clearance
    );
    assert!(on.max_reported < 0.01);
    assert!(on.contact_steps > 100, "{} contact steps", on.contact_steps);
    // Without contacts the arms sweep through each other: deep overlap, and arm 0 turns
    // well past where the other arm stopped it.
    assert!(
        off.min_clearance < -0.05,
        "min clearance {}",
        off.min_clearance
    );
    assert_eq!(off.contact_steps, 0);
    assert!(
        on.final_q0 - off.final_q0 > 0.3,
        "{} vs {}",
        on.final_q0,
        off.final_q0
    );
}

#[test]
fn rapier_arm_rests_on_an_obstacle() {
    use kairos_geometry::Obstacle;
    // Under gravity a limp arm released horizontally falls onto a box below it.
    let arm = paper_arm();
    let obstacle = Obstacle::Box {
        center: Vec2::new(1.5, -0.6),
        half_extents: Vec2::new(1.0, 0.2),
        angle: 0.0,
    };
    let options = RapierOptions {
        substeps: 4,
        contacts: true,
        obstacles: vec![obstacle],
    };
    let mut plant = RapierPlant::new(
        std::slice::from_ref(&arm),
        vec![JointState::at_rest(JVec::zeros())],
        1e-3,
        options,
    )
    .unwrap();
    let mut seen = false;
    let mut worst = f64::INFINITY;
    for _ in 0..2000 {
        plant.step(&mut Held(&[JVec::zeros()])).unwrap();
        let shape = ArmShape::new(&arm, &plant.state(0).q);
        worst = worst.min(kairos_geometry::arm_obstacle(&shape, &obstacle).distance);
        for c in plant.contacts() {
            assert!(matches!(c.b, ContactBody::Obstacle(0)), "{c:?}");
            seen = true;
        }
    }
    println!("arm on obstacle: min clearance {worst:e} m");
    assert!(seen);
    assert!(worst > -0.01, "penetration {}", -worst);
}
