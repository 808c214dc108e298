//! The optimiser (`[schedule] method = "optimal"`, `--optimize`) on seeded cells where two
//! arms of two tasks each share their workspace: never worse than the greedy, its lower
//! bound below its makespan and above the collision-free bound, its schedules executed
//! without contact, margin or torque limit broken — and cross-checked by an exhaustive
//! search over a grid of timings, each candidate run with its own timing.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{parse, run_as_written, run_timed};
use kairos_geometry::{ArmShape, arm_arm};
use kairos_scenario::{Scenario, ScheduleMethod};
use kairos_schedule::Schedule;
use kairos_sim::Timing;
use kairos_sim::metrics::Summary;
use kairos_test_support::cells::{CellParams, cell};
use std::path::PathBuf;
use std::sync::OnceLock;

/// Cells drawn (about one in twelve has a conflict the greedy must resolve).
const SEEDS: u64 = 200;
/// The exhaustive search's grid step on every wait [s], and its largest wait.
const STEP: f64 = 0.1;
const MAX_WAIT: f64 = 1.0;

/// Two arms close enough (1.1–1.5 m apart) that their tasks meet, no obstacles.
fn params() -> CellParams {
    CellParams {
        arms: [2, 2],
        tasks: [2, 2],
        obstacles: [0, 0],
        spacing: [1.1, 1.5],
        ..CellParams::default()
    }
}

/// A scheduled cell: the scenario, the greedy's and the optimiser's schedules.
struct Cell {
    seed: u64,
    scenario: Scenario,
    greedy: Schedule,
    optimal: Schedule,
}

fn schedule(s: &Scenario, method: ScheduleMethod) -> Option<Schedule> {
    let mut s = s.clone();
    s.schedule.method = method;
    kairos_sim::timing::schedule(&s).ok().flatten()
}

/// Every seeded cell the greedy can schedule, with both schedules (computed once).
fn cells() -> &'static [Cell] {
    static CELLS: OnceLock<Vec<Cell>> = OnceLock::new();
    CELLS.get_or_init(|| {
        let seeds: Vec<u64> = (0..SEEDS).collect();
        use rayon::prelude::*;
        seeds
            .par_iter()
            .filter_map(|&seed| {
                let path = PathBuf::from(format!("cell-{seed}.toml"));
                let scenario = parse(&path, &cell(seed, &params())).ok()?;
                let greedy = schedule(&scenario, ScheduleMethod::Greedy)?;
                let optimal = schedule(&scenario, ScheduleMethod::Optimal)
                    .expect("the optimiser schedules every cell the greedy does");
                Some(Cell {
                    seed,
                    scenario,
                    greedy,
                    optimal,
                })
            })
            .collect()
    })
}

/// Cells where collisions cost time: the greedy's makespan is above the collision-free bound.
fn conflicted() -> impl Iterator<Item = &'static Cell> {
    cells()
        .iter()
        .filter(|c| c.greedy.figures.makespan > c.greedy.figures.lower_bound + 1e-9)
}

fn assert_sound(c: &Cell, s: &Summary) {
    let name = format!("cell {}", c.seed);
    assert!(
        s.clearance.iter().all(|p| p.contacts == 0),
        "{name}: contact"
    );
    for p in &s.clearance {
        let need = if p.own { 0.0 } else { c.scenario.margin };
        assert!(p.min >= need, "{name}: {} at {} < {need}", p.pair, p.min);
    }
    assert!(s.violations.is_empty(), "{name}: {:?}", s.violations);
}

#[test]
fn the_optimiser_is_never_worse_than_the_greedy_and_brackets_its_optimum() {
    let all = cells();
    assert!(all.len() >= 40, "only {} cells scheduled", all.len());
    let mut improved = 0;
    for c in all {
        let o = c.optimal.optimize.as_ref().expect("the optimiser reports");
        let dt = c.scenario.dt;
        assert!(c.greedy.optimize.is_none());
        assert!(
            c.optimal.figures.makespan <= c.greedy.figures.makespan + 1e-9,
            "cell {}: optimal {} > greedy {}",
            c.seed,
            c.optimal.figures.makespan,
            c.greedy.figures.makespan
        );
        assert_eq!(o.makespan, c.optimal.figures.makespan);
        assert!((o.greedy_makespan - c.greedy.figures.makespan).abs() < 1e-9);
        // The bound: at least the collision-free one, at most the makespan found.
        assert!(
            o.lower_bound >= c.greedy.figures.lower_bound - 0.5 * dt,
            "cell {}",
            c.seed
        );
        assert!(o.lower_bound <= o.makespan + 1e-9, "cell {}", c.seed);
        assert!((o.gap - (o.makespan - o.lower_bound) / o.makespan).abs() < 1e-9);
        // proven: the bound, a whole number of ticks, reaches the makespan
        assert_eq!(
            o.proven,
            o.lower_bound >= o.makespan - 0.5 * dt,
            "cell {}",
            c.seed
        );
        if c.greedy.figures.makespan == c.greedy.figures.lower_bound {
            assert!(
                o.proven,
                "cell {}: the greedy met the collision-free bound",
                c.seed
            );
        }
        if c.optimal.figures.makespan < c.greedy.figures.makespan - 1e-9 {
            improved += 1;
        }
    }
    assert!(improved >= 1, "the optimiser improved no cell");
}

#[test]
fn optimal_schedules_run_without_contact_within_the_margin_and_the_limits() {
    let mut ran = 0;
    for c in conflicted() {
        let timing = Timing::scheduled(&c.scenario, &c.optimal).unwrap();
        let (summary, _) = run_timed(&c.scenario, &timing);
        assert_sound(c, &summary);
        ran += 1;
    }
    assert!(ran >= 5, "only {ran} cells with a conflict");
}

/// A timing of the grid: every task at its shortest duration, after waiting `waits[k]`
/// (task by task, arm by arm) past the previous arrival and its hold.
struct Candidate {
    /// Per arm, per task: (start, duration).
    times: Vec<Vec<(f64, f64)>>,
    makespan: f64,
}

fn candidates(c: &Cell) -> Vec<Candidate> {
    let tasks: Vec<(usize, usize)> = c
        .scenario
        .arms
        .iter()
        .enumerate()
        .flat_map(|(a, arm)| (0..arm.tasks.len()).map(move |k| (a, k)))
        .collect();
    let levels = (MAX_WAIT / STEP).round() as usize + 1;
    let total = levels.pow(tasks.len() as u32);
    let dt = c.scenario.dt;
    let mut out = Vec::with_capacity(total);
    for mut code in 0..total {
        let mut times: Vec<Vec<(f64, f64)>> = c.scenario.arms.iter().map(|_| Vec::new()).collect();
        for &(a, k) in &tasks {
            let wait = (code % levels) as f64 * STEP;
            code /= levels;
            let spec = &c.scenario.arms[a].tasks[k];
            let free = match times[a].last() {
                Some(&(s, d)) => s + d + c.scenario.arms[a].tasks[k - 1].hold,
                None => spec.start.unwrap_or(0.0),
            };
            let d = c.optimal.tasks[a][k].shortest;
            times[a].push((((free + wait) / dt).round() * dt, d));
        }
        let makespan = times
            .iter()
            .flatten()
            .map(|(s, d)| s + d)
            .fold(0.0, f64::max);
        out.push(Candidate { times, makespan });
    }
    out.sort_by(|a, b| a.makespan.total_cmp(&b.makespan));
    out
}

/// Whether the candidate keeps the margin at samples every 5 ms along the optimiser's
/// paths (a quick necessary test before a run: it refuses only timings that collide).
fn plausible(c: &Cell, k: &Candidate) -> bool {
    let lines: Vec<kairos_schedule::Timeline> = c
        .optimal
        .timelines
        .iter()
        .enumerate()
        .map(|(a, tl)| {
            let mut line = kairos_schedule::Timeline::new(c.scenario.arms[a].q0);
            for (m, &(s, d)) in tl.motions().iter().zip(&k.times[a]) {
                line.push(kairos_schedule::Motion::new(s, d, m.path.clone()));
            }
            line
        })
        .collect();
    let (a, b) = (&c.scenario.arms[0].arm, &c.scenario.arms[1].arm);
    let mut t = 0.0;
    while t <= k.makespan {
        let d = arm_arm(
            &ArmShape::new(a, &lines[0].posture(t)),
            &ArmShape::new(b, &lines[1].posture(t)),
        )
        .distance;
        if d < c.scenario.margin {
            return false;
        }
        t += 0.005;
    }
    true
}

/// Runs the candidate with its own timing (`--as-written`): whether it keeps every rule.
fn feasible(c: &Cell, k: &Candidate) -> bool {
    let mut s = c.scenario.clone();
    for (arm, times) in s.arms.iter_mut().zip(&k.times) {
        for (task, &(start, d)) in arm.tasks.iter_mut().zip(times) {
            task.start = Some(start);
            task.t_f = Some(d);
            task.sync = None;
        }
    }
    // sync: a candidate whose synchronised tasks do not arrive together is not a timing
    // of the cell
    for g in c
        .scenario
        .arms
        .iter()
        .flat_map(|a| a.tasks.iter())
        .filter_map(|t| t.sync.as_ref())
    {
        let arrivals: Vec<f64> = c
            .scenario
            .arms
            .iter()
            .zip(&k.times)
            .flat_map(|(a, ts)| a.tasks.iter().zip(ts))
            .filter(|(t, _)| t.sync.as_ref() == Some(g))
            .map(|(_, (s, d))| s + d)
            .collect();
        if arrivals
            .iter()
            .any(|x| (x - arrivals[0]).abs() > 1.5 * s.dt)
        {
            return false;
        }
    }
    s.duration = k.makespan + kairos_scenario::SETTLE_TIME;
    let (summary, _) = run_as_written(&s);
    summary.clearance.iter().all(|p| p.contacts == 0)
        && summary
            .clearance
            .iter()
            .all(|p| p.min >= if p.own { 0.0 } else { s.margin })
        && summary.violations.is_empty()
}

/// The shortest feasible candidate shorter than `than`, trying at most `runs` runs.
fn best_candidate(c: &Cell, than: f64, runs: usize) -> Option<f64> {
    let mut tried = 0;
    for k in candidates(c).iter().take_while(|k| k.makespan < than) {
        if !plausible(c, k) {
            continue;
        }
        if feasible(c, k) {
            return Some(k.makespan);
        }
        tried += 1;
        if tried >= runs {
            return None;
        }
    }
    None
}

/// The grid: every task at its shortest duration, waits of 0–1 s in steps of 0.1 s
/// before each of the four tasks (11⁴ = 14 641 timings per cell), so every wait-only
/// timing of the cell with waits below 1 s has a grid point within 0.1 s of each wait
/// (stretching a motion instead of waiting never brings its arrival earlier; it only
/// changes where along its path the arm lingers — the optimiser may stretch, the grid
/// does not, so the grid cannot beat the optimiser by stretching either). Candidates are
/// tried shortest first, skipping those that collide at a 5 ms sample of the optimiser's
/// paths, each survivor run with its own timing and the exact monitors. A feasible
/// candidate shorter than the optimiser's makespan by more than the step would be a
/// better schedule it missed.
#[test]
fn no_timing_of_the_grid_beats_the_optimiser_by_more_than_its_step() {
    let mut checked = 0;
    let mut caught = 0;
    for c in conflicted() {
        let o = c.optimal.figures.makespan;
        let better = best_candidate(c, o - STEP, 40);
        assert!(
            better.is_none(),
            "cell {}: a timing of the grid arrives at {:.3} s, the optimiser's at {o:.3} s",
            c.seed,
            better.unwrap_or(0.0)
        );
        checked += 1;
        // Where the optimiser beat the greedy by more than the step, the grid must hold a
        // feasible timing that does too: returning the greedy's schedule would fail here.
        if o < c.greedy.figures.makespan - STEP
            && best_candidate(c, c.greedy.figures.makespan - STEP, 200).is_some()
        {
            caught += 1;
        }
    }
    assert!(checked >= 5, "only {checked} cells with a conflict");
    assert!(
        caught >= 1,
        "no cell where the grid would catch the greedy's schedule"
    );
}

#[test]
fn the_optimiser_refuses_what_the_greedy_refuses_with_the_same_reason() {
    let path = common::root().join("scenarios/cell/infeasible.toml");
    let s = Scenario::load(&path).unwrap();
    let greedy = kairos_sim::timing::schedule(&s).unwrap_err();
    let mut o = s.clone();
    o.schedule.method = ScheduleMethod::Optimal;
    let optimal = kairos_sim::timing::schedule(&o).unwrap_err();
    assert_eq!(greedy.to_string(), optimal.to_string());
}

#[test]
fn bad_budgets_and_methods_are_refused_where_they_are_written() {
    let cell = common::shipped("cell/four-arms.toml");
    for t in ["0", "-1", "NaN", "inf", "7200"] {
        let (code, _, err) =
            common::kairos_texts(&["schedule", &cell, "--optimize", "--time-limit", t]);
        assert_eq!(code, 2, "--time-limit {t}: {err}");
        assert!(err.contains(&format!("--time-limit {t}")), "{err}");
    }
    let dir = common::scratch("optimize-bad");
    let text = std::fs::read_to_string(&cell).unwrap();
    for (extra, field, why) in [
        (
            "[schedule]\nmethod = \"best\"\n",
            "schedule.method",
            "unknown variant",
        ),
        (
            "[schedule]\ntime_limit = -2\n",
            "schedule.time_limit",
            "above 0",
        ),
        (
            "[schedule]\ntime_limit = nan\n",
            "schedule.time_limit",
            "above 0",
        ),
        ("[schedule]\nlimit = 2\n", "schedule.limit", "unknown key"),
    ] {
        let f = dir.join("cell.toml");
        std::fs::write(&f, format!("{text}\n{extra}")).unwrap();
        let (code, _, err) = common::kairos_texts(&["schedule", f.to_str().unwrap()]);
        assert_eq!(code, 2, "{extra}: {err}");
        assert!(
            err.contains("cell.toml:") && err.contains(field) && err.contains(why),
            "{err}"
        );
    }
}

#[test]
fn schedule_optimize_prints_and_writes_the_bound() {
    let cell = common::shipped("cell/four-arms.toml");
    let dir = common::scratch("optimize-json");
    let json = dir.join("schedule.json");
    let (code, out, err) = common::kairos_texts(&[
        "schedule",
        &cell,
        "--optimize",
        "--time-limit",
        "5",
        "--json",
        json.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("optimiser: makespan 5.160 s (greedy 5.160 s)"),
        "{out}"
    );
    assert!(out.contains("proven optimal"), "{out}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    let o = &v["optimize"];
    assert_eq!(o["proven"], true);
    assert_eq!(o["makespan"], v["makespan"]);
    assert_eq!(o["lower_bound"], v["makespan"]);
    // The greedy's schedule has no optimiser's record.
    let (code, _, err) =
        common::kairos_texts(&["schedule", &cell, "--json", json.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
    assert!(v.get("optimize").is_none());
}

/// No task lasts more than 1.5x its torque-limited minimum unless a named constraint forces
/// it: `--explain` names the file's t_f, the rate cap, its sync group or a collision — never
/// "nothing in the schedule".
#[test]
fn every_stretch_beyond_one_and_a_half_is_named() {
    let mut stretched = 0;
    for c in cells() {
        let p = kairos_sim::timing::problem(&c.scenario).unwrap();
        for sch in [&c.greedy, &c.optimal] {
            for w in kairos_schedule::explain::explain(&p, sch).iter().flatten() {
                if w.stretch <= kairos_schedule::explain::STRETCH_NOTE {
                    continue;
                }
                stretched += 1;
                let named = matches!(
                    w.limited_by,
                    kairos_schedule::explain::Shortest::Fixed
                        | kairos_schedule::explain::Shortest::RateCap
                ) || w
                    .delayed_by
                    .as_ref()
                    .is_some_and(|d| !matches!(d, kairos_schedule::explain::Delay::Order));
                assert!(named, "cell {}: {}", c.seed, w.line(&p));
            }
        }
    }
    eprintln!("{stretched} tasks stretched beyond 1.5x, every one named");
}

#[test]
fn run_optimize_records_the_bound_in_its_summary() {
    let cell = common::shipped("cell/crossing.toml");
    let dir = common::scratch("optimize-run");
    let summary = dir.join("summary.json");
    let (code, out, err) = common::kairos_texts(&[
        "run",
        &cell,
        "--optimize",
        "--time-limit",
        "5",
        "--in-process",
        "--no-log",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        out.contains("optimiser: makespan 5.440 s (greedy 5.440 s)"),
        "{out}"
    );
    let v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    let o = &v["schedule"]["optimize"];
    // both tasks have fixed durations and the right arm's 5.44 s sets the makespan
    assert_eq!(o["proven"], true, "{o}");
    assert_eq!(o["lower_bound"], v["schedule"]["makespan"]);
    assert_eq!(o["greedy_makespan"], 5.44);
}

#[test]
fn a_sweep_takes_the_method_and_the_budget_as_axes() {
    let dir = common::scratch("optimize-sweep");
    let sweep = dir.join("method.toml");
    std::fs::write(
        &sweep,
        format!(
            "name = \"method\"\nbase = {:?}\n\n[[axes]]\npath = \"schedule.method\"\nvalues = [\"greedy\", \"optimal\"]\n\n[[axes]]\npath = \"schedule.time_limit\"\nvalues = [2.0]\n",
            common::shipped("cell/crossing.toml")
        ),
    )
    .unwrap();
    let out = dir.join("out");
    let (code, _, err) = common::kairos_texts(&[
        "sweep",
        sweep.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let rows: Vec<serde_json::Value> = std::fs::read_to_string(out.join("results.jsonl"))
        .unwrap()
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 2);
    for r in &rows {
        assert_eq!(r["status"], "ok", "{r}");
        let o = &r["summary"]["schedule"]["optimize"];
        if r["params"]["schedule.method"] == "optimal" {
            assert_eq!(o["proven"], true, "{o}");
            // wall time is not a result: the table stays deterministic
            assert_eq!(o["seconds"], 0.0);
        } else {
            assert!(o.is_null(), "{o}");
        }
    }
}
