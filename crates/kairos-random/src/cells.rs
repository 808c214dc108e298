//! Seeded random cells, for the randomized tests, the benchmarks and sweeps: arms on a line with
//! overlapping workspaces, goals in the upper half plane, circle obstacles above the arms,
//! occasional sync pairs between neighbours. [`CellParams`] holds every number the generator
//! uses. Its defaults changed once, for physical truth (goals 1.2–1.6 m away, `min_chord`,
//! joint limits): the cells drawn before folded their arms through themselves.

use crate::rng::{Rng, mix};
use std::fmt::Write;

/// The generator's parameters (`[cells]` in a sweep file). Ranges are `[lo, hi]`: counts
/// are drawn uniformly from the integers `lo..=hi` (no draw when `lo == hi`), lengths
/// uniformly from `[lo, hi)`.
#[derive(Debug, Clone, PartialEq)]
pub struct CellParams {
    /// Arms in the cell.
    pub arms: [usize; 2],
    /// Tasks of each arm.
    pub tasks: [usize; 2],
    /// Circle obstacles above the arms.
    pub obstacles: [usize; 2],
    /// The scenario's tick \[s\].
    pub dt: f64,
    /// The clearance margin \[m\].
    pub margin: f64,
    /// Distance between neighbouring bases \[m\].
    pub spacing: [f64; 2],
    /// Height of an obstacle's centre \[m\].
    pub obstacle_height: [f64; 2],
    /// An obstacle's radius \[m\].
    pub obstacle_radius: [f64; 2],
    /// A goal's distance from its arm's base \[m\].
    pub reach: [f64; 2],
    /// Every arm's torque limits, joint by joint [N m].
    pub tau_max: [f64; 3],
    /// Chance that an arm runs the manipulability subtask.
    pub manipulability: f64,
    /// Chance that an arm's first task is synchronised with its right neighbour's.
    pub sync: f64,
    /// Chance that a task holds its goal before the next.
    pub hold: f64,
    /// Whether each arm gets joint limits (drawn from a stream of its own, so the rest of
    /// the cell is the same with or without): joint 1 in `[−d, π + d]`, joints 2 and 3
    /// within `±m`, `d ∈ [0, 0.3)`, `m ∈ [2.4, 2.9)` rad — the ±140–165° of industrial
    /// elbows. Every arm's links collide with each other (the scenario's default).
    pub joint_limits: bool,
    /// Smallest distance from an arm's base to the straight line its end effector takes to
    /// a goal (from its start or the previous goal) \[m\]: goals behind a line that grazes
    /// the base are drawn again (after 10 000 tries with the obstacles, the last goal drawn
    /// is kept: the scheduler then judges it). The TBG controller moves the end effector on that line,
    /// and to pass near its own base a 3-link arm folds its links over each other.
    pub min_chord: f64,
}

impl Default for CellParams {
    fn default() -> Self {
        Self {
            arms: [3, 3],
            tasks: [1, 3],
            obstacles: [0, 2],
            dt: 0.001,
            margin: 0.04,
            spacing: [1.9, 2.5],
            obstacle_height: [1.9, 2.3],
            obstacle_radius: [0.05, 0.15],
            reach: [1.2, 1.6],
            tau_max: [25.0, 8.0, 1.5],
            manipulability: 0.7,
            sync: 0.3,
            hold: 0.3,
            joint_limits: true,
            min_chord: 0.75,
        }
    }
}

/// The scenario text of a random cell with `arms` arms and up to `tasks` tasks each
/// (`fixed_tasks`: exactly `tasks`).
pub fn random_cell(seed: u64, arms: usize, tasks: usize, fixed_tasks: bool) -> String {
    let params = CellParams {
        arms: [arms, arms],
        tasks: if fixed_tasks {
            [tasks, tasks]
        } else {
            [1, tasks]
        },
        ..CellParams::default()
    };
    // Unfixed, the count is always drawn (even from 1..=1): the stream the golden inputs hold.
    generate(seed, &params, !fixed_tasks)
}

/// The scenario text of the random cell `seed` drawn with `params`.
pub fn cell(seed: u64, params: &CellParams) -> String {
    generate(seed, params, params.tasks[0] != params.tasks[1])
}

/// A count from `lo..=hi`, consuming one draw.
fn count(rng: &mut Rng, [lo, hi]: [usize; 2]) -> usize {
    lo + (rng.uniform() * (hi - lo + 1) as f64) as usize
}

fn generate(seed: u64, p: &CellParams, draw_tasks: bool) -> String {
    let mut rng = Rng(seed);
    let mut s = String::new();
    let _ = writeln!(
        s,
        "name = \"random-{seed}\"\ndt = {:?}\ngravity = [0.0, -9.81]\nmargin = {:?}\n",
        p.dt, p.margin
    );
    let arms = if p.arms[0] == p.arms[1] {
        p.arms[0]
    } else {
        count(&mut rng, p.arms)
    };
    let spacing = rng.range(p.spacing[0], p.spacing[1]);
    let x0 = -spacing * (arms as f64 - 1.0) / 2.0;
    let obstacles = count(&mut rng, p.obstacles);
    let mut obs = Vec::new();
    for _ in 0..obstacles {
        let c = (
            rng.range(x0 - 0.5, -x0 + 0.5),
            rng.range(p.obstacle_height[0], p.obstacle_height[1]),
        );
        let r = rng.range(p.obstacle_radius[0], p.obstacle_radius[1]);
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
        let q0 = [
            rng.range(1.7, 2.1),
            rng.range(-1.0, -0.6),
            rng.range(-0.8, -0.4),
        ];
        let _ = writeln!(
            s,
            "[[arms]]\nname = \"a{a}\"\nbase = [{bx:.4}, 0.0]\nq0 = [{:.4}, {:.4}, {:.4}]",
            q0[0], q0[1], q0[2]
        );
        s.push_str(
            "links = [\n  { length = 0.8, mass = 1.0, com = 0.4, inertia = 0.0533, radius = 0.04 },\n  { length = 0.6, mass = 0.7, com = 0.3, inertia = 0.0210, radius = 0.04 },\n  { length = 0.4, mass = 0.4, com = 0.2, inertia = 0.0053, radius = 0.04 },\n]\n",
        );
        if rng.uniform() < p.manipulability {
            // a slow ζ decay lets manipulability steer the whole motion away from singularities
            s.push_str("controller = { kind = \"tbg\", p = 8.0, alpha = 2.0, k1 = [0.25, 0.25], k2 = [1.0, 1.0], k3 = [1.0, 1.0, 1.0] }\n");
            s.push_str("subtask = { kind = \"manipulability\" }\n");
        } else {
            s.push_str("controller = { kind = \"tbg\", p = 8.0, k1 = [0.25, 0.25], k2 = [1.0, 1.0], k3 = [1.0, 1.0, 1.0] }\n");
        }
        if p.joint_limits {
            let mut lim = Rng(mix(seed, 1 << 32 | a as u64));
            let d = lim.range(0.0, 0.3);
            let (m2, m3) = (lim.range(2.4, 2.9), lim.range(2.4, 2.9));
            let _ = writeln!(
                s,
                "joint_limits = [[{:.4}, {:.4}], [{:.4}, {m2:.4}], [{:.4}, {m3:.4}]]",
                -d,
                std::f64::consts::PI + d,
                -m2,
                -m3
            );
        }
        let [t1, t2, t3] = p.tau_max;
        let _ = writeln!(s, "tau_max = [{t1:?}, {t2:?}, {t3:?}]\n");
        let mut from = start_point(bx, &q0);
        let tasks = if draw_tasks {
            count(&mut rng, p.tasks)
        } else {
            p.tasks[0]
        };
        for k in 0..tasks {
            // a goal at `reach` from the base, above the base line, outside the obstacles;
            // parameters that leave no room give up after many tries (the cell is then
            // refused or infeasible, a result, not a hang)
            let mut tries = 0;
            let (gx, gy) = loop {
                let ang = rng.range(0.5, std::f64::consts::PI - 0.5);
                let r = rng.range(p.reach[0], p.reach[1]);
                let g = (bx + r * ang.cos(), r * ang.sin());
                tries += 1;
                if tries >= 10_000
                    || (obs.iter().all(|((cx, cy), rr)| {
                        ((g.0 - cx).powi(2) + (g.1 - cy).powi(2)).sqrt() > rr + 0.2
                    }) && chord_distance(from, g, (bx, 0.0)) >= p.min_chord)
                {
                    break g;
                }
            };
            from = (gx, gy);
            let _ = writeln!(s, "[[arms.tasks]]\ngoal = [{gx:.4}, {gy:.4}]");
            if k == 0 {
                if let Some(label) = sync_next.take() {
                    let _ = writeln!(s, "sync = \"{label}\"");
                } else if a + 1 < arms && rng.uniform() < p.sync {
                    let label = format!("s{a}");
                    let _ = writeln!(s, "sync = \"{label}\"");
                    sync_next = Some(label);
                }
            }
            if rng.uniform() < p.hold {
                let _ = writeln!(s, "hold = {:.3}", rng.range(0.1, 0.5));
            }
            s.push('\n');
        }
    }
    s
}

/// The link lengths every generated arm has \[m\].
const LINKS: [f64; 3] = [0.8, 0.6, 0.4];

/// The end effector of an arm at `(bx, 0)` in posture `q` (its start, `{:.4}` as written).
fn start_point(bx: f64, q: &[f64; 3]) -> (f64, f64) {
    let (mut x, mut y, mut th) = (bx, 0.0, 0.0);
    for (l, qi) in LINKS.iter().zip(q) {
        th += (qi * 1e4).round() / 1e4;
        x += l * th.cos();
        y += l * th.sin();
    }
    (x, y)
}

/// Distance from `c` to the segment `a b`.
fn chord_distance(a: (f64, f64), b: (f64, f64), c: (f64, f64)) -> f64 {
    let (dx, dy) = (b.0 - a.0, b.1 - a.1);
    let len2 = dx * dx + dy * dy;
    let u = if len2 > 0.0 {
        (((c.0 - a.0) * dx + (c.1 - a.1) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    ((a.0 + u * dx - c.0).powi(2) + (a.1 + u * dy - c.1).powi(2)).sqrt()
}

#[cfg(test)]
mod tests {
    use super::{CellParams, cell, random_cell};

    #[test]
    fn the_defaults_are_the_old_generator() {
        for seed in 0..50 {
            let p = CellParams {
                arms: [4, 4],
                tasks: [3, 3],
                ..CellParams::default()
            };
            assert_eq!(cell(seed, &p), random_cell(seed, 4, 3, true));
        }
    }

    #[test]
    fn ranges_are_kept() {
        let p = CellParams {
            arms: [2, 6],
            tasks: [1, 2],
            obstacles: [1, 1],
            tau_max: [30.0, 9.0, 2.0],
            ..CellParams::default()
        };
        for seed in 0..200 {
            let text = cell(seed, &p);
            let arms = text.matches("[[arms]]").count();
            let tasks = text.matches("[[arms.tasks]]").count();
            assert!((2..=6).contains(&arms), "{arms}");
            assert!(arms <= tasks && tasks <= 2 * arms);
            assert_eq!(text.matches("[[obstacles]]").count(), 1);
            assert!(text.contains("tau_max = [30.0, 9.0, 2.0]"));
        }
    }
}
