//! The optimiser measured against the greedy on seeded random cells (docs/optimiser.md,
//! "Figures"): `cargo run --release --example optimiser_suite -- suite [CELLS]` prints the
//! table of greedy / optimal, optimal / collision-free bound, proofs and their time, and
//! runs every optimal schedule in-process at 1 ms (contacts, margin, limits, sync);
//! `… -- anytime [CELLS]` prints the gap against time of 8 arms × 3 tasks (10 s each) as
//! CSV, `docs/figures/anytime.csv`.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use kairos_scenario::{Scenario, ScheduleMethod};
use kairos_test_support::cells::{CellParams, cell};
use std::path::PathBuf;

/// Bases 1.1–1.5 m apart (the generator's default 1.9–2.5 m rarely makes arms take turns).
fn params(arms: [usize; 2], tasks: [usize; 2]) -> CellParams {
    CellParams {
        arms,
        tasks,
        spacing: [1.1, 1.5],
        ..CellParams::default()
    }
}

fn scenario(seed: u64, p: &CellParams) -> Option<Scenario> {
    Scenario::parse(&PathBuf::from(format!("cell-{seed}.toml")), cell(seed, p)).ok()
}

fn quantile(v: &mut [f64], q: f64) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        return f64::NAN;
    }
    v[((v.len() - 1) as f64 * q).round() as usize]
}

fn stats(name: &str, v: &mut [f64]) {
    let mean = v.iter().sum::<f64>() / v.len().max(1) as f64;
    let p95 = quantile(v, 0.95);
    let max = v.iter().copied().fold(f64::NAN, f64::max);
    println!("| {name} | {mean:.4} | {p95:.4} | {max:.4} |");
}

fn suite(cells: usize) {
    let p = params([2, 4], [1, 3]);
    let (mut ratio, mut to_bound, mut proof, mut gaps) = (vec![], vec![], vec![], vec![]);
    let (mut feasible, mut proven, mut improved, mut conflicted, mut unsound) = (0, 0, 0, 0, 0);
    let mut stopped = 0;
    let (mut drawn, mut seed) = (0, 0);
    let (mut c_ratio, mut c_bound, mut c_gap) = (vec![], vec![], vec![]);
    while feasible < cells {
        seed += 1;
        let Some(mut s) = scenario(seed, &p) else {
            continue;
        };
        drawn += 1;
        let Ok(Some(greedy)) = kairos_sim::timing::schedule(&s) else {
            continue;
        };
        s.schedule.method = ScheduleMethod::Optimal;
        let optimal = kairos_sim::timing::schedule(&s)
            .expect("the optimiser schedules what the greedy does")
            .expect("tbg");
        let o = optimal.optimize.clone().expect("report");
        feasible += 1;
        if greedy.figures.makespan > greedy.figures.lower_bound + 1e-9 {
            conflicted += 1;
            c_ratio.push(greedy.figures.makespan / optimal.figures.makespan);
            c_bound.push(optimal.figures.makespan / greedy.figures.lower_bound);
            c_gap.push(o.gap);
        }
        improved += usize::from(optimal.figures.makespan < greedy.figures.makespan - 1e-9);
        ratio.push(greedy.figures.makespan / optimal.figures.makespan);
        to_bound.push(optimal.figures.makespan / greedy.figures.lower_bound);
        gaps.push(o.gap);
        stopped += usize::from(o.stopped);
        if o.proven {
            proven += 1;
            proof.push(o.seconds);
        }
        let timing = kairos_sim::Timing::scheduled(&s, &optimal).expect("timing");
        let (summary, _) = kairos_sim::run_recorded(&s, &timing).expect("run");
        let sync_ok = summary.sync.iter().all(|g| {
            let lo = g.arrivals.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = g.arrivals.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            hi - lo <= 1.5 * s.dt
        });
        let sound = summary.clearance.iter().all(|c| c.contacts == 0)
            && summary
                .clearance
                .iter()
                .all(|c| c.min >= if c.own { 0.0 } else { s.margin })
            && summary.violations.is_empty()
            && sync_ok;
        if !sound {
            unsound += 1;
            println!("cell {seed}: the optimal schedule's run is not sound");
        }
    }
    println!(
        "{drawn} cells drawn, {feasible} scheduled, {conflicted} where collisions cost the greedy time, {improved} improved by the optimiser, {proven} proven optimal ({:.1} %), {stopped} stopped by the time limit, {unsound} unsound runs",
        100.0 * proven as f64 / feasible.max(1) as f64
    );
    println!("| figure | mean | p95 | max |\n| --- | --- | --- | --- |");
    stats("greedy / optimal makespan", &mut ratio);
    stats("optimal / collision-free bound", &mut to_bound);
    stats("gap (optimal − proven bound) / optimal", &mut gaps);
    println!("where collisions cost the greedy time ({conflicted} cells):");
    stats("greedy / optimal makespan", &mut c_ratio);
    stats("optimal / collision-free bound", &mut c_bound);
    stats("gap (optimal − proven bound) / optimal", &mut c_gap);
    let p50 = quantile(&mut proof, 0.5);
    let p95 = quantile(&mut proof, 0.95);
    println!("time to proof: p50 {p50:.3} s, p95 {p95:.3} s");
}

fn anytime(cells: usize) {
    let p = params([8, 8], [3, 3]);
    println!("cell,seconds,makespan,lower_bound,gap");
    let mut done = 0;
    let mut seed = 0;
    while done < cells {
        seed += 1;
        let Some(mut s) = scenario(seed, &p) else {
            continue;
        };
        let Ok(Some(greedy)) = kairos_sim::timing::schedule(&s) else {
            continue;
        };
        if greedy.figures.makespan <= greedy.figures.lower_bound + 1e-9 {
            continue;
        }
        s.schedule.method = ScheduleMethod::Optimal;
        s.schedule.time_limit = 10.0;
        let optimal = kairos_sim::timing::schedule(&s)
            .expect("schedules")
            .expect("tbg");
        for (t, m, lb) in optimal.optimize.expect("report").progress {
            println!("{seed},{t:.4},{m:.4},{lb:.4},{:.6}", (m - lb) / m);
        }
        done += 1;
    }
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let n: Option<usize> = args.get(2).and_then(|s| s.parse().ok());
    match args.get(1).map(String::as_str) {
        Some("anytime") => anytime(n.unwrap_or(20)),
        _ => suite(n.unwrap_or(500)),
    }
}
