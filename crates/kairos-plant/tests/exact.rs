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

/// Counts the law's calls and returns a torque that depends on time and state.
struct Counting(usize);

impl kairos_plant::TorqueLaw for Counting {
    fn torque(
        &mut self,
        _arm: usize,
        t: f64,
        s: &JointState,
    ) -> Result<JVec, kairos_plant::PlantError> {
        self.0 += 1;
        Ok(-2.0 * s.qd + jvec(&[t.sin(), 0.0, 0.0]))
    }
}

#[test]
fn substeps_are_rk4_steps_of_dt_over_substeps() {
    let arm = paper_arm();
    let start = vec![JointState::at_rest(jvec(&[-1.2, 0.5, 0.3]))];
    // One substep is the plant of `new`, bit for bit.
    let mut one = ExactPlant::new(vec![arm.clone()], start.clone(), 1e-3);
    let mut same = ExactPlant::new(vec![arm.clone()], start.clone(), 1e-3).with_substeps(1);
    // Four substeps of a 2 ms tick are the 0.5 ms plant's four ticks (h = 2e-3 / 4 exactly),
    // under a held command and under a law re-evaluated at every stage alike.
    let mut fine = ExactPlant::new(vec![arm.clone()], start.clone(), 5e-4);
    let mut coarse = ExactPlant::new(vec![arm], start, 2e-3).with_substeps(4);
    assert_eq!(coarse.substeps(), 4);
    let (mut fine_law, mut coarse_law) = (Counting(0), Counting(0));
    for _ in 0..200 {
        one.step(&mut Held(&[jvec(&[1.0, -0.5, 0.2])])).unwrap();
        same.step(&mut Held(&[jvec(&[1.0, -0.5, 0.2])])).unwrap();
        coarse.step(&mut coarse_law).unwrap();
        for _ in 0..4 {
            fine.step(&mut fine_law).unwrap();
        }
    }
    assert_eq!(one.state(0), same.state(0));
    // The substep times t + j·h and the fine plant's tick·h round alike to within an ulp,
    // so the states agree to round-off rather than bit for bit.
    assert!((coarse.state(0).q - fine.state(0).q).amax() < 1e-12);
    assert!((coarse.state(0).qd - fine.state(0).qd).amax() < 1e-12);
    // Continuous coupling: 4 stages × 4 substeps per tick.
    assert_eq!(coarse_law.0, 200 * 16);
    assert_eq!(fine_law.0, coarse_law.0);
}
