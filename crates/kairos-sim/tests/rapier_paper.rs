//! The paper's three cases on the rapier plant (sampled coupling, dt = 1 ms, solver substeps
//! 1, 4 and 16, contacts off — one arm, nothing to touch) against the exact plant (one RK4
//! step per tick): the end-effector path converges to the exact one at first order in the
//! substep length, while the arrival itself stays at the round-off floor on every plant.
//!
//! `cargo test -p kairos-sim --test rapier_paper -- --nocapture` prints the table of docs/rapier.md.
//!
//! Every figure here is a deterministic function of the scenario and the code (no timing,
//! no threads inside a run), so the bounds guard the numbers, not the machine: their margins
//! only absorb round-off differences across compilers and platforms (libm's `sin`/`cos`).
#![cfg(feature = "rapier")]
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use kairos_plant::{PlantKind, PlantSpec};
use kairos_scenario::Scenario;
use kairos_sim::trace::{Sample, Trace};
use rayon::prelude::*;
use std::sync::OnceLock;

/// rapier solver substeps per 1 ms tick: each ×4, so first order means ÷4 per row.
const SUBSTEPS: [usize; 3] = [1, 4, 16];

/// How long after the arrival the hold is checked \[s\].
const AFTER: f64 = 0.5;

/// One case on one plant, measured against the exact plant on the same ticks.
#[derive(Debug, Clone)]
struct Figures {
    case: usize,
    /// `None`: the exact plant itself (the reference row).
    substeps: Option<usize>,
    /// Control period \[s\].
    dt: f64,
    /// `|x(t_f) − x*|` \[m\].
    arrival: f64,
    /// `|x(t_f + 0.5 s) − x*|` \[m\].
    after: f64,
    /// Largest `‖q̇‖` (Euclidean) from `t_f` to the end of the run (6 s) [rad/s].
    qd_after: f64,
    /// Largest `|x_rapier(t) − x_exact(t)|` over every tick of the run \[m\].
    path: f64,
    /// When that largest distance occurs \[s\].
    path_at: f64,
}

impl Figures {
    /// The substep length `dt / substeps` \[s\].
    fn h(&self) -> f64 {
        self.dt / self.substeps.unwrap_or(1) as f64
    }
}

fn run(s: &Scenario, spec: PlantSpec) -> Trace {
    let timing = kairos_sim::Timing::as_written(s).unwrap();
    let mut plant = kairos_sim::plant(s, spec).unwrap();
    let mut recorder = kairos_sim::Recorder::new(s, &timing);
    kairos_sim::Run::new(s, &timing)
        .plant(&mut *plant)
        .observer(&mut recorder)
        .execute()
        .unwrap();
    recorder.0
}

fn figures(
    case: usize,
    substeps: Option<usize>,
    s: &Scenario,
    run: &[Sample],
    exact: &[Sample],
) -> Figures {
    let task = s.arms[0].timed_tasks().unwrap()[0];
    let tick = |t: f64| (t / s.dt).round() as usize;
    let (k_f, k_after) = (tick(task.arrival()), tick(task.arrival() + AFTER));
    assert!(
        k_after < run.len(),
        "the run must last past t_f + {AFTER} s"
    );
    assert_eq!(run.len(), exact.len());
    let (k_path, path) = run
        .iter()
        .zip(exact)
        .map(|(a, b)| (a.x - b.x).norm())
        .enumerate()
        .fold((0, 0.0), |m, (k, d)| if d > m.1 { (k, d) } else { m });
    Figures {
        case,
        substeps,
        dt: s.dt,
        arrival: (run[k_f].x - task.goal).norm(),
        after: (run[k_after].x - task.goal).norm(),
        qd_after: run[k_f..]
            .iter()
            .map(|x| x.state.qd.norm())
            .fold(0.0, f64::max),
        path,
        path_at: run[k_path].t,
    }
}

/// Every case on the exact plant and on rapier at each substep count, measured once for
/// all the tests (12 runs of 6 000 ticks).
fn table() -> &'static [Figures] {
    static TABLE: OnceLock<Vec<Figures>> = OnceLock::new();
    TABLE.get_or_init(|| {
        let runs: Vec<(usize, Option<usize>)> = (1..=3)
            .flat_map(|c| std::iter::once((c, None)).chain(SUBSTEPS.map(|n| (c, Some(n)))))
            .collect();
        let scenarios: Vec<Scenario> = (1..=3)
            .map(|c| common::scenario(&format!("paper/case{c}.toml")))
            .collect();
        let traces: Vec<Trace> = runs
            .par_iter()
            .map(|&(c, n)| {
                let spec = match n {
                    None => PlantSpec::of(PlantKind::Exact),
                    Some(substeps) => PlantSpec {
                        kind: PlantKind::Rapier,
                        substeps,
                        contacts: false,
                    },
                };
                run(&scenarios[c - 1], spec)
            })
            .collect();
        runs.iter()
            .zip(&traces)
            .map(|(&(c, n), trace)| {
                let exact = traces
                    .iter()
                    .zip(&runs)
                    .find(|(_, r)| **r == (c, None))
                    .map(|(t, _)| &t.arms[0].samples)
                    .unwrap();
                figures(c, n, &scenarios[c - 1], &trace.arms[0].samples, exact)
            })
            .collect()
    })
}

fn rapier(case: usize) -> Vec<&'static Figures> {
    table()
        .iter()
        .filter(|f| f.case == case && f.substeps.is_some())
        .collect()
}

/// The table of docs/rapier.md is what this file computes: every row, digit for digit (the
/// runs are deterministic), so a change to the plant or the controller that moves a figure
/// fails here until the documentation says the new figure.
#[test]
fn the_documented_table_is_the_computed_one() {
    let mut rows = Vec::new();
    let mut previous: Option<&Figures> = None;
    for f in table() {
        let errors = format!(
            "{:.1e} / {:.1e} m | {:.1e} rad/s",
            f.arrival, f.after, f.qd_after
        );
        rows.push(match f.substeps {
            None => format!("| {} | exact | {errors} | (reference) | |", f.case),
            Some(n) => {
                let mm = f.path * 1e3;
                match previous.filter(|p| p.substeps.is_some()) {
                    None => format!(
                        "| {} | rapier {n} | {errors} | {mm:.3} mm at {:.2} s | |",
                        f.case, f.path_at
                    ),
                    Some(p) => format!(
                        "| {} | rapier {n} | {errors} | {mm:.3} mm | {:.2} |",
                        f.case,
                        p.path / f.path
                    ),
                }
            }
        });
        previous = Some(f);
    }
    let doc = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../docs/rapier.md"),
    )
    .unwrap();
    let missing: Vec<&String> = rows.iter().filter(|r| !doc.contains(r.as_str())).collect();
    assert!(
        missing.is_empty(),
        "docs/rapier.md lacks these computed rows:\n{}",
        rows.join("\n")
    );
}

/// First order: the distance is `C h + O(h²)`, so ×4 substeps divides it by
/// `4 (1 + c h) / (1 + c h / 4)`, which tends to 4. Measured: 3.99–4.02 for both steps of
/// every case (the O(h²) term is below 0.5 % already at one substep). The band 3.8–4.2
/// is ±5 %: it admits orders `p` with `4^p ∈ [3.8, 4.2]`, i.e. `p ∈ [0.96, 1.04]`, and
/// refuses a second-order integrator (16), half order (2), or an error floor that stops
/// the convergence (→ 1), with ten times the largest measured deviation from 4 (0.02) as
/// margin.
#[test]
fn path_distance_to_the_exact_plant_is_first_order_in_the_substep() {
    for case in 1..=3 {
        let rows = rapier(case);
        for w in rows.windows(2) {
            let ratio = w[0].path / w[1].path;
            assert!(
                (3.8..=4.2).contains(&ratio),
                "case {case}: substeps {:?} → {:?} divide the path distance by {ratio}, not ≈ 4",
                w[0].substeps,
                w[1].substeps
            );
        }
    }
}

/// The constant of the first-order law, `distance / h`: measured 1.10 (case 1),
/// 0.65 (case 2), 1.11 (case 3) m per second of substep, i.e. 1.1e-3 m at one substep of
/// 1 ms and 6.9e-5 m at sixteen. The band 0.3–1.6 m/s keeps 40 % above the largest
/// measured and a factor two below the smallest: rapier's default joint damping (0.1 per
/// joint, which the plant must zero) or a torque applied to the wrong link would add an
/// error that does not shrink with h and break the upper bound at 16 substeps; a rapier
/// plant that silently became the exact model would break the lower one (≈ 1e-12 m).
#[test]
fn path_distance_to_the_exact_plant_is_bounded_by_the_first_order_law() {
    for case in 1..=3 {
        for f in rapier(case) {
            let per_h = f.path / f.h();
            assert!(
                (0.3..=1.6).contains(&per_h),
                "case {case}, {:?} substeps: path distance {} m is {per_h} m per second of substep",
                f.substeps,
                f.path
            );
        }
    }
}

/// The arrival does *not* follow the first-order law: on every plant and substep count the
/// error at `t_f` and 0.5 s later is at the round-off floor (measured ≤ 8.4e-14 m, the exact
/// plant 1.5–1.9e-14 m), and so is `‖q̇‖` after `t_f` (≤ 2.1e-11 rad/s). The TBG loop is
/// closed: a plant mismatch is a disturbance that the loop forgets at the rate `a(t)`, which
/// grows without bound towards `t_f` (capped at `a_max` = 200 /s in the last 80 ms). The
/// path distance peaks mid-motion (1.8–2.6 s, near the peak speed) and is squeezed with the
/// tracking error itself: 1e-4 m at 4 s, 2e-6 m at 4.5 s, 1e-10 m at 4.9 s, 7e-14 m at 5 s
/// (one substep). And rapier's own error vanishes as the arm comes to rest (rapier is
/// exact at `q̇ = 0`), so the hold after `t_f` sees nothing left to correct.
///
/// Bounds: 1e-10 m and 1e-8 rad/s, over a thousand times the measured floor (round-off
/// may differ across platforms) and still more than five orders of magnitude below the
/// path distance at sixteen substeps (6.9e-5 m): a loop that let the plant's first-order
/// error through to the arrival would break them.
#[test]
fn arrival_and_hold_are_at_the_round_off_floor_on_every_plant() {
    for f in table() {
        let which = format!("case {}, substeps {:?}", f.case, f.substeps);
        assert!(f.arrival < 1e-10, "{which}: arrival error {} m", f.arrival);
        assert!(
            f.after < 1e-10,
            "{which}: error {AFTER} s after t_f {} m",
            f.after
        );
        assert!(
            f.qd_after < 1e-8,
            "{which}: ‖q̇‖ after t_f {} rad/s",
            f.qd_after
        );
    }
}
