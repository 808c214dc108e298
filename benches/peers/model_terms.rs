//! kairos's model terms for the peer benchmark (`benches/peers/peers.py`): the two 3-link
//! arms the core benches time — the model bench's arm and the paper's (case 3) — with the
//! joint state each is timed at, their links, gravity, and `M(q)`, `h(q, q̇)`, `g(q)` and the
//! end-effector Jacobian `J(q)` as JSON on stdout, every number with all its digits (Rust's
//! shortest round-trip form), so the peers can be built from the same numbers and checked
//! against kairos before anything is timed.
//!
//! `cargo run --release --example model_terms`

use kairos::model::{Arm, JVec, jvec};
use kairos::scenario::Scenario;
use std::path::Path;

/// One arm, its state and its terms.
fn terms(name: &str, arm: &Arm, q: &JVec, qd: &JVec) -> serde_json::Value {
    let n = arm.dof();
    let d = arm.dynamics(q, qd);
    let links: Vec<serde_json::Value> = arm
        .links()
        .iter()
        .map(|l| {
            serde_json::json!({
                "length": l.length, "mass": l.mass, "com": l.com, "inertia": l.inertia
            })
        })
        .collect();
    serde_json::json!({
        "name": name,
        "base": [arm.base().x, arm.base().y],
        "gravity": [arm.gravity().x, arm.gravity().y],
        "links": links,
        "q": (0..n).map(|i| q[i]).collect::<Vec<_>>(),
        "qd": (0..n).map(|i| qd[i]).collect::<Vec<_>>(),
        "M": (0..n).map(|i| (0..n).map(|j| d.mass[(i, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
        "h": (0..n).map(|i| d.bias[i]).collect::<Vec<_>>(),
        "g": (0..n).map(|i| d.gravity[i]).collect::<Vec<_>>(),
        "J": (0..2).map(|r| (0..n).map(|j| d.jacobian[(r, j)]).collect::<Vec<_>>()).collect::<Vec<_>>(),
    })
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    // The model bench's arm and state (benches/core.rs, `model/3-link …`).
    let bench = kairos_test_support::paper::bench_arm(3);
    // The paper's arm (case 3) at the tick bench's start, moving as in the controller bench.
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let s = Scenario::load(&root.join("scenarios/paper/case3.toml"))?;
    let paper = &s.arms[0];
    let out = serde_json::json!({
        "dt": s.dt,
        "arms": [
            terms("model bench", &bench, &jvec(&[0.3, -0.7, 0.4]), &jvec(&[0.5, -0.2, 0.1])),
            terms(
                "paper case 3",
                &paper.arm,
                &(paper.q0 + jvec(&[0.2, 0.3, -0.1])),
                &jvec(&[0.3, -0.2, 0.4]),
            ),
        ],
    });
    println!("{}", serde_json::to_string_pretty(&out)?);
    Ok(())
}
