//! The exact-model plant: energy conservation of a passive swing and RK4's order.

#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::paper_arm;
use kairos_model::{JVec, JointState, jvec};
use kairos_plant::{ExactPlant, Held, Plant};

fn swing(dt: f64, duration: f64, q0: JVec) -> (ExactPlant, Vec<f64>) {
    let arm = paper_arm();
    let mut plant = ExactPlant::new(vec![arm.clone()], vec![JointState::at_rest(q0)], dt);
    let zero = [JVec::zeros()];
    let mut energy = vec![arm.energy(&q0, &JVec::zeros())];
    let steps = (duration / dt).round() as usize;
    for _ in 0..steps {
        plant.step(&mut Held(&zero)).expect("finite");
        let s = plant.state(0);
        energy.push(arm.energy(&s.q, &s.qd));
    }
    (plant, energy)
}

#[test]
fn passive_swing_keeps_its_energy_under_rk4() {
    // Moderate swing from rest: E_swing = E0 − E_rest ≈ 6.5 J. RK4's energy error per step is
    // O(dt⁵); at dt = 1e-4 s over 3 s it stays near round-off (reference: 1e-13 J).
    let q0 = jvec(&[-1.2, 0.5, 0.3]);
    let (_, energy) = swing(1e-4, 3.0, q0);
    let e0 = energy[0];
    let drift = energy
        .iter()
        .map(|e| (e - e0).abs())
        .fold(0.0_f64, f64::max);
    assert!(drift < 1e-9, "energy drifted by {drift} J");
    // The swing is not trivial: the arm falls through most of its swing energy.
    let (plant, _) = swing(1e-4, 0.5, q0);
    let arm = paper_arm();
    let s = plant.state(0);
    let kinetic = 0.5 * s.qd.dot(&(arm.mass_matrix(&s.q) * s.qd));
    assert!(kinetic > 1.0, "kinetic energy after 0.5 s: {kinetic} J");
}

#[test]
fn rk4_is_fourth_order() {
    // Errors against a dt/8 reference: halving dt divides the error by ≈ 16.
    let q0 = jvec(&[-1.2, 0.5, 0.3]);
    let (reference, _) = swing(2.5e-4 / 8.0, 1.0, q0);
    let err = |dt: f64| {
        let (p, _) = swing(dt, 1.0, q0);
        (p.state(0).q - reference.state(0).q).amax()
    };
    let (e1, e2) = (err(2e-3), err(1e-3));
    let ratio = e1 / e2;
    assert!(
        (12.0..20.0).contains(&ratio),
        "error ratio {ratio} ({e1}, {e2})"
    );
}

#[test]
fn time_counts_ticks_without_drift() {
    let arm = paper_arm();
    let mut plant = ExactPlant::new(vec![arm], vec![JointState::at_rest(JVec::zeros())], 1e-3);
    let tau = [JVec::zeros()];
    for _ in 0..5000 {
        plant.step(&mut Held(&tau)).expect("finite");
    }
    assert_eq!(plant.tick(), 5000);
    assert_eq!(plant.time(), 5.0);
}

#[test]
fn non_finite_torque_is_an_error_and_leaves_the_state_unchanged() {
    let arm = paper_arm();
    let start = JointState::at_rest(jvec(&[0.1, 0.2, 0.3]));
    let mut plant = ExactPlant::new(vec![arm], vec![start], 1e-3);
    let tau = [jvec(&[f64::NAN, 0.0, 0.0])];
    assert!(plant.step(&mut Held(&tau)).is_err());
    assert_eq!(*plant.state(0), start);
    assert_eq!(plant.tick(), 0);
}
