//! Seeded random cells, for the randomized tests, the benchmarks and sweeps: arms on a line with
//! overlapping workspaces, goals in the upper half plane, circle obstacles above the arms,
//! occasional sync pairs between neighbours.

use crate::rng::Rng;
use std::fmt::Write;

/// The scenario text of a random cell with `arms` arms and up to `tasks` tasks each
/// (`fixed_tasks`: exactly `tasks`).
pub fn random_cell(seed: u64, arms: usize, tasks: usize, fixed_tasks: bool) -> String {
    let mut rng = Rng(seed);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "name = \"random-{seed}\"\ndt = 0.001\ngravity = [0.0, -9.81]\nmargin = 0.04\n"
    );
    let spacing = rng.range(1.9, 2.5);
    let x0 = -spacing * (arms as f64 - 1.0) / 2.0;
    let obstacles = (rng.uniform() * 3.0) as usize;
    let mut obs = Vec::new();
    for _ in 0..obstacles {
        let c = (rng.range(x0 - 0.5, -x0 + 0.5), rng.range(1.9, 2.3));
        let r = rng.range(0.05, 0.15);
        obs.push((c, r));
        let _ = writeln!(
            s,
            "[[obstacles]]\nshape = \"circle\"\ncenter = [{:.4}, {:.4}]\nradius = {r:.4}\n",
            c.0, c.1
        );
    }
    let mut sync_next: Option<String> = None;
    for a in 0..arms {
        let bx = x0 + a as f64 * spacing;
        let _ = writeln!(
            s,
            "[[arms]]\nname = \"a{a}\"\nbase = [{bx:.4}, 0.0]\nq0 = [{:.4}, {:.4}, {:.4}]",
            rng.range(1.7, 2.1),
            rng.range(-1.0, -0.6),
            rng.range(-0.8, -0.4)
        );
        s.push_str(
            "links = [\n  { length = 0.8, mass = 1.0, com = 0.4, inertia = 0.0533, radius = 0.04 },\n  { length = 0.6, mass = 0.7, com = 0.3, inertia = 0.0210, radius = 0.04 },\n  { length = 0.4, mass = 0.4, com = 0.2, inertia = 0.0053, radius = 0.04 },\n]\n",
        );
        if rng.uniform() < 0.7 {
            // a slow ζ decay lets manipulability steer the whole motion away from singularities
            s.push_str("controller = { kind = \"tbg\", p = 8.0, alpha = 2.0, k1 = [0.25, 0.25], k2 = [1.0, 1.0], k3 = [1.0, 1.0, 1.0] }\n");
            s.push_str("subtask = { kind = \"manipulability\" }\n");
        } else {
            s.push_str("controller = { kind = \"tbg\", p = 8.0, k1 = [0.25, 0.25], k2 = [1.0, 1.0], k3 = [1.0, 1.0, 1.0] }\n");
        }
        s.push_str("tau_max = [25.0, 8.0, 1.5]\n\n");
        let count = if fixed_tasks {
            tasks
        } else {
            1 + (rng.uniform() * tasks as f64) as usize
        };
        for k in 0..count {
            // a goal 0.7–1.5 m from the base, above the base line, outside the obstacles
            let (gx, gy) = loop {
                let ang = rng.range(0.5, std::f64::consts::PI - 0.5);
                let r = rng.range(0.85, 1.35);
                let g = (bx + r * ang.cos(), r * ang.sin());
                if obs.iter().all(|((cx, cy), rr)| {
                    ((g.0 - cx).powi(2) + (g.1 - cy).powi(2)).sqrt() > rr + 0.2
                }) {
                    break g;
                }
            };
            let _ = writeln!(s, "[[arms.tasks]]\ngoal = [{gx:.4}, {gy:.4}]");
            if k == 0 {
                if let Some(label) = sync_next.take() {
                    let _ = writeln!(s, "sync = \"{label}\"");
                } else if a + 1 < arms && rng.uniform() < 0.3 {
                    let label = format!("s{a}");
                    let _ = writeln!(s, "sync = \"{label}\"");
                    sync_next = Some(label);
                }
            }
            if rng.uniform() < 0.3 {
                let _ = writeln!(s, "hold = {:.3}", rng.range(0.1, 0.5));
            }
            s.push('\n');
        }
    }
    s
}
