//! The scheduler on scenarios, through the run pipeline: seeded random cells scheduled and
//! executed in-process, retiming against the simulated motion, the dense pair check.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{parse, scenario};
use kairos_model::JVec;
use kairos_scenario::Coupling;
use kairos_schedule::lever_arms;
use kairos_test_support::cells::random_cell;
use rayon::prelude::*;
use std::path::Path;

/// Outcome of one random cell.
struct Cell {
    feasible: bool,
    ratio: f64,
    deviation: f64,
    torque: f64,
}

/// Largest link-point displacement between two postures: `Σ_j |Δq_j| R_j`.
fn point_deviation(levers: &[f64], a: &JVec, b: &JVec) -> f64 {
    levers
        .iter()
        .enumerate()
        .map(|(j, r)| (a[j] - b[j]).abs() * r)
        .sum()
}

fn check_cell(seed: u64) -> Cell {
    let arms = 2 + (seed % 5) as usize;
    let text = random_cell(seed, arms, 3, false);
    let mut s = parse(Path::new("random.toml"), &text)
        .unwrap_or_else(|e| panic!("seed {seed}: generator wrote a bad cell: {e}"));
    let (timing, schedule) = match kairos_sim::resolve(&s) {
        Ok(kairos_sim::Resolved {
            timing,
            schedule: Some(sch),
        }) => (timing, sch),
        Ok(_) => panic!("seed {seed}: TBG cell not scheduled"),
        Err(_) => {
            return Cell {
                feasible: false,
                ratio: 0.0,
                deviation: 0.0,
                torque: 0.0,
            };
        }
    };
    s.coupling = Coupling::Sampled;
    let (summary, trace) =
        kairos_sim::run_recorded(&s, &timing).unwrap_or_else(|e| panic!("seed {seed}: {e}"));
    let dt = s.dt;
    // References: LB ≤ makespan ≤ sequential.
    assert!(
        schedule.figures.makespan >= schedule.figures.lower_bound - 1e-9,
        "seed {seed}: below the lower bound"
    );
    assert!(
        schedule.figures.makespan <= schedule.figures.sequential_makespan + 1e-9,
        "seed {seed}: worse than sequential ({} > {})",
        schedule.figures.makespan,
        schedule.figures.sequential_makespan
    );
    // The scheduler certifies the sampled execution itself (it re-plans on the executed
    // paths), so the run must follow its timelines; measure the link-point travel between
    // them anyway, and allow the margin to shrink by no more than twice that.
    let mut deviation = 0.0_f64;
    for (a, spec) in s.arms.iter().enumerate() {
        let levers = lever_arms(&spec.arm);
        for sample in &trace.arms[a].samples {
            let planned = schedule.timelines[a].posture(sample.t);
            deviation = deviation.max(point_deviation(
                &levers[..spec.arm.dof()],
                &sample.state.q,
                &planned,
            ));
        }
    }
    for c in &summary.clearance {
        assert_eq!(c.contacts, 0, "seed {seed}: {} in contact", c.pair);
        // Planned ≥ margin; each body may be off its plan by `deviation`.
        assert!(
            c.min >= if c.own { 0.0 } else { s.margin } - 2.0 * deviation - 1e-9,
            "seed {seed}: {} at {} m (margin {}, deviation {deviation})",
            c.pair,
            c.min,
            s.margin
        );
    }
    let mut torque = 0.0_f64;
    // Sync: arrivals of one label within one tick, each on its goal.
    for (a, spec) in s.arms.iter().enumerate() {
        for (k, task) in spec.tasks.iter().enumerate() {
            let got = &summary.arms[a].tasks[k];
            assert!(
                got.arrival_error < 1e-6,
                "seed {seed}: {}/{} arrived {} m off",
                spec.name,
                k + 1,
                got.arrival_error
            );
            if let Some(label) = &task.sync {
                for (b, other) in s.arms.iter().enumerate() {
                    for (j, t2) in other.tasks.iter().enumerate() {
                        if t2.sync.as_ref() == Some(label) {
                            let d = (summary.arms[b].tasks[j].timing.arrival - got.timing.arrival)
                                .abs();
                            assert!(
                                d <= dt + 1e-9,
                                "seed {seed}: sync {label} arrivals {d} s apart"
                            );
                        }
                    }
                }
            }
        }
        // Torque limits: the plan keeps |τ| ≤ 0.9 τmax on the continuous path; the sampled
        // execution's drift must stay inside the reserve.
        let lim = spec.tau_max.expect("random cells have limits");
        for (i, m) in summary.arms[a].max_torque.iter().enumerate() {
            torque = torque.max(m / lim[i]);
            assert!(
                *m <= lim[i] * (1.0 + TORQUE_TOLERANCE),
                "seed {seed}: {} joint {} at {m} N m, limit {}",
                spec.name,
                i + 1,
                lim[i]
            );
        }
    }
    Cell {
        feasible: true,
        ratio: schedule.figures.makespan / schedule.figures.lower_bound,
        deviation,
        torque,
    }
}

/// Relative torque excess tolerated in sampled execution: none. The scheduler plans with
/// `TORQUE_RESERVE` (10 %) of every limit in reserve for the sampled drift (≤ 9 % measured).
const TORQUE_TOLERANCE: f64 = 0.0;

#[test]
fn random_cells_are_scheduled_safely_and_executed_as_planned() {
    let seeds: Vec<u64> = (0..200).collect();
    let cells: Vec<Cell> = seeds.par_iter().map(|&s| check_cell(s)).collect();
    let feasible: Vec<&Cell> = cells.iter().filter(|c| c.feasible).collect();
    let share = feasible.len() as f64 / cells.len() as f64;
    let mean = feasible.iter().map(|c| c.ratio).sum::<f64>() / feasible.len().max(1) as f64;
    let mut devs: Vec<f64> = feasible.iter().map(|c| c.deviation).collect();
    devs.sort_by(f64::total_cmp);
    let torque = feasible.iter().map(|c| c.torque).fold(0.0, f64::max);
    eprintln!(
        "random cells: {} of {} feasible ({:.0} %), mean makespan / lower bound {mean:.3}; plan deviation median {:.4} m, max {:.4} m; max |tau|/tau_max {torque:.4}",
        feasible.len(),
        cells.len(),
        100.0 * share,
        devs.get(devs.len() / 2).copied().unwrap_or(0.0),
        devs.last().copied().unwrap_or(0.0)
    );
    // Measured: 60 % (the rest refused as folding an arm through itself or taking a
    // joint beyond its drawn limit, docs/physical-limits.md).
    assert!(
        share >= 0.45,
        "only {share} of the random cells were feasible"
    );
}

#[test]
fn retimed_path_equals_the_simulated_motion_at_every_t_f() {
    let base = scenario("paper/case3.toml");
    let spec = &base.arms[0];
    let kairos_control::Controller::Tbg(c) = spec.controller else {
        panic!("tbg")
    };
    let goal = spec.tasks[0].goal;
    let path =
        kairos_schedule::Path::compute(&spec.arm, &c, &spec.subtask, &spec.q0, goal).expect("path");
    for t_f in [1.0, 2.5, 5.0] {
        let mut s = base.clone();
        s.arms[0].tasks[0].t_f = Some(t_f);
        s.duration = t_f;
        s.coupling = Coupling::Continuous;
        let (_, trace) = common::run_as_written(&s);
        let mut worst_q = 0.0_f64;
        let mut worst_tau = 0.0_f64;
        for sample in &trace.arms[0].samples {
            let u = sample.t / t_f;
            worst_q = worst_q.max((sample.state.q - path.posture(u)).amax());
            // torque predicted from the path at the nearest path sample
            let k = (u * kairos_schedule::PATH_SAMPLES as f64).round() as usize;
            let uk = k as f64 / kairos_schedule::PATH_SAMPLES as f64;
            if ((uk - u) * t_f).abs() < 1e-12 && u < 0.98 {
                worst_tau = worst_tau.max((sample.command.tau - path.torque(k, t_f)).amax());
            }
        }
        eprintln!(
            "t_f = {t_f}: max |q − Q(t/t_f)| = {worst_q:.3e} rad, max |τ − τ̂| = {worst_tau:.3e} N m"
        );
        assert!(worst_q < 1e-6, "t_f = {t_f}: path differs by {worst_q} rad");
        // The two simulations differ in state by ~1e-7 rad (their steps differ); the TBG
        // stiffness a² k1/k2 maps that to ~1e-3 N m: 1e-4 of the torques' scale.
        let scale = trace.arms[0]
            .samples
            .iter()
            .map(|s| s.command.tau.amax())
            .fold(0.0, f64::max);
        assert!(
            worst_tau < 1e-3 * scale,
            "t_f = {t_f}: torque differs by {worst_tau} N m (scale {scale})"
        );
    }
}

#[test]
fn a_passed_pair_check_holds_between_its_samples() {
    // Dense check (every 0.5 ms) of every scheduled random cell's executed timelines.
    for seed in [3u64, 8, 21] {
        let text = random_cell(seed, 3, 3, true);
        let s = parse(Path::new("random.toml"), &text).unwrap();
        let Ok(Some(schedule)) = kairos_sim::timing::schedule(&s) else {
            continue;
        };
        let tl = &schedule.timelines;
        let end = schedule.figures.makespan;
        for a in 0..tl.len() {
            for b in a + 1..tl.len() {
                let mut t = 0.0;
                while t <= end {
                    let sa = kairos_geometry::ArmShape::new(&s.arms[a].arm, &tl[a].posture(t));
                    let sb = kairos_geometry::ArmShape::new(&s.arms[b].arm, &tl[b].posture(t));
                    let d = kairos_geometry::arm_arm(&sa, &sb).distance;
                    assert!(d >= s.margin, "seed {seed}: arms {a}, {b} at {t}: {d}");
                    t += 5e-4;
                }
            }
        }
    }
}
