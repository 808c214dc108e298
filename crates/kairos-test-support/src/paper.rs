//! The three-link arm of the paper's simulation (`scenarios/paper/case1.toml`: the paper's
//! Table 1, its initial posture and its controller gains), as model values and as scenario
//! text.

use kairos_model::{Arm, Link, Vec2};

/// The arm's links, base to end effector (capsule radius 5 cm).
pub const LINKS: [Link; 3] = [
    Link {
        length: 1.0,
        mass: 0.8,
        com: 0.4,
        inertia: 0.06666,
        radius: 0.05,
    },
    Link {
        length: 1.5,
        mass: 1.2,
        com: 0.6,
        inertia: 0.225,
        radius: 0.05,
    },
    Link {
        length: 0.5,
        mass: 0.4,
        com: 0.25,
        inertia: 0.00833,
        radius: 0.05,
    },
];

/// Standard gravity of the paper's plane [m/s²].
pub const GRAVITY: [f64; 2] = [0.0, -9.81];

/// The paper arm based at `base`, under [`GRAVITY`].
pub fn arm(base: Vec2) -> Arm {
    match Arm::new(base, &LINKS, Vec2::new(GRAVITY[0], GRAVITY[1])) {
        Ok(arm) => arm,
        Err(e) => panic!("the paper arm is valid: {e}"),
    }
}

/// The core benches' arm of `n` links (`benches/core.rs`, `benches/peers/model_terms.rs`):
/// link `i` 1 − 0.05 i m long, 1 kg, its centre of mass 0.4 m along it, 0.05 kg·m², under
/// 9.81 m/s² along −y.
pub fn bench_arm(n: usize) -> Arm {
    let links: Vec<Link> = (0..n)
        .map(|i| Link {
            length: 1.0 - 0.05 * i as f64,
            mass: 1.0,
            com: 0.4,
            inertia: 0.05,
            radius: 0.05,
        })
        .collect();
    match Arm::new(Vec2::zeros(), &links, Vec2::new(0.0, -9.81)) {
        Ok(arm) => arm,
        Err(e) => panic!("the bench arm is valid: {e}"),
    }
}

/// The arm's `q0`, `links` and `controller` lines of an `[[arms]]` table, as in
/// `scenarios/paper/case1.toml` (a literal, for `concat!` in constant scenario texts).
#[macro_export]
macro_rules! paper_arm_toml {
    () => {
        r#"q0 = [3.141592653589793, -2.9670597283903604, -1.0471975511965976]
links = [
  { length = 1.0, mass = 0.8, com = 0.4,  inertia = 0.06666, radius = 0.05 },
  { length = 1.5, mass = 1.2, com = 0.6,  inertia = 0.225,   radius = 0.05 },
  { length = 0.5, mass = 0.4, com = 0.25, inertia = 0.00833, radius = 0.05 },
]
controller = { kind = "tbg", p = 8.0, beta = 0.5, alpha = 1.0, k1 = [0.25, 0.25], k2 = [1.0, 1.0], k3 = [1.0, 1.0, 1.0] }
self_collision = false
"#
    };
}

/// [`paper_arm_toml!`] as a constant.
pub const ARM_TOML: &str = paper_arm_toml!();
