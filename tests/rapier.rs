//! The rapier plant under the same controllers: scheduled cells keep their certificate (the
//! scheduler certifies the exact model; rapier is not that model), the crossing cell run as
//! written collides on both plants — capsules overlap on the exact plant, bodies push each
//! other on rapier —, multi-process runs equal in-process ones, and bad plant settings are
//! refused with a located error.
#![cfg(feature = "rapier")]
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use kairos_log::LogFile;
use kairos_scenario::{PlantKind, PlantSpec, Scenario};
use kairos_sim::Summary;
use rayon::prelude::*;
use serde_json::Value;
use std::path::{Path, PathBuf};

/// Scheduled (for the exact model, as `kairos run` does) and run on rapier with its default
/// options (4 substeps, contacts on).
fn on_rapier(mut s: Scenario) -> (Scenario, Summary) {
    s.plant = PlantSpec::of(PlantKind::Rapier);
    let (timing, schedule) = common::scheduled(&s);
    let (mut summary, _) = common::run_timed(&s, &timing);
    summary.schedule = Some((&schedule).into());
    summary.shortfalls = kairos_sim::certificate::shortfalls(&s, &summary);
    (s, summary)
}

fn cells() -> Vec<(String, Scenario)> {
    let mut out: Vec<(String, Scenario)> = ["crossing", "handover", "four-arms"]
        .iter()
        .map(|c| (c.to_string(), common::scenario(&format!("cell/{c}.toml"))))
        .collect();
    for seed in 0..20 {
        let path = common::root().join(format!("tests/golden/inputs/random-{seed}.toml"));
        let s = Scenario::load(&path).unwrap();
        // the cells the scheduler refuses (7 of the 20: an arm that would fold through
        // itself or leave its joint limits, final postures too close) have no certificate
        if kairos_sim::timing::schedule(&s).is_ok() {
            out.push((format!("random-{seed}"), s));
        }
    }
    assert!(out.len() >= 3 + 10, "{} cells", out.len());
    out
}

#[test]
fn scheduled_cells_keep_their_certificate_on_rapier() {
    let results: Vec<(String, Scenario, Summary)> = cells()
        .into_par_iter()
        .map(|(name, s)| {
            let (s, summary) = on_rapier(s);
            (name, s, summary)
        })
        .collect();
    let mut worst_margin = f64::INFINITY;
    for (name, s, summary) in &results {
        // The certificate: clearance ≥ margin at every tick, torque within every limit. The
        // controllers see rapier's state and correct it: the plants differ by ~1e-3 rad over a
        // motion at 4 substeps, ~1 mm at the links, a few percent of a 4–5 cm margin.
        assert!(
            summary.shortfalls.is_empty(),
            "{name}: {:?}",
            summary.shortfalls
        );
        for c in &summary.clearance {
            assert_eq!(c.contacts, 0, "{name}: {} in contact", c.pair);
            worst_margin = worst_margin.min(c.min - s.margin);
        }
        for arm in &summary.arms {
            for t in &arm.tasks {
                // Every task arrives at its planned time: rapier's one-step error is first
                // order in the substep, and the TBG loop pulls the end effector onto the goal
                // by t_f; 1 mm is far above what it leaves and far below a miss.
                assert!(
                    t.arrival_error < 1e-3,
                    "{name}: {} arrives {} m off",
                    arm.name,
                    t.arrival_error
                );
            }
        }
        // Every sync group arrives within one tick: the planned arrivals coincide (the
        // summary's arrival is the planned one), and each member is on its goal then.
        for (i, spec) in s.arms.iter().enumerate() {
            for (k, task) in spec.tasks.iter().enumerate() {
                let Some(label) = &task.sync else { continue };
                for (j, other) in s.arms.iter().enumerate() {
                    for (m, t2) in other.tasks.iter().enumerate() {
                        if t2.sync.as_ref() == Some(label) {
                            let a = summary.arms[i].tasks[k].timing.arrival;
                            let b = summary.arms[j].tasks[m].timing.arrival;
                            assert!((a - b).abs() <= s.dt, "{name}: sync {label}: {a} vs {b}");
                        }
                    }
                }
            }
        }
    }
    eprintln!(
        "rapier: {} scheduled cells, no contact, no shortfall; smallest clearance above the margin {worst_margin:.4} m",
        results.len()
    );
}

fn run_cli(dir: &Path, tag: &str, extra: &[&str]) -> (PathBuf, Value) {
    let log = dir.join(format!("{tag}.mcap"));
    let summary = dir.join(format!("{tag}.json"));
    let crossing = kairos_test_support::scenario_path("cell/crossing.toml");
    let mut args = vec![
        "run",
        crossing.to_str().unwrap(),
        "--as-written",
        "--in-process",
        "--log",
        log.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
    ];
    args.extend(extra);
    let (code, _, err) = common::kairos_texts(&args);
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    (log, v)
}

fn contact_events(log: &Path) -> Vec<Value> {
    let file = LogFile::open(log).unwrap();
    file.json_messages("/events")
        .unwrap()
        .into_iter()
        .filter(|e| e["kind"] == "contact")
        .collect()
}

fn min_clearance(summary: &Value) -> f64 {
    summary["clearance"][0]["min"].as_f64().unwrap()
}

#[test]
fn crossing_as_written_overlaps_on_the_exact_plant_and_collides_on_rapier() {
    let dir = common::scratch("rapier-crossing");
    let (exact_log, exact) = run_cli(&dir, "exact", &["--plant", "exact"]);
    let (rapier_log, rapier) = run_cli(&dir, "rapier", &["--plant", "rapier"]);
    // As written, no schedule: nothing is certified.
    assert!(exact["schedule"].is_null() && rapier["schedule"].is_null());
    // The exact plant has no contacts: the capsules pass through each other (−1.1 cm, twice
    // rapier's allowed linear error).
    assert!(min_clearance(&exact) < -0.01, "{}", min_clearance(&exact));
    assert!(exact["clearance"][0]["contacts"].as_u64().unwrap() > 100);
    let onsets = contact_events(&exact_log);
    assert!(!onsets.is_empty());
    assert!(onsets[0]["message"].as_str().unwrap().contains("clearance"));
    // rapier: the bodies push each other. Overlap stays within rapier's allowed linear
    // error (5 mm by default: penetration up to that is left to the solver's correction).
    let m = min_clearance(&rapier);
    assert!(m > -0.005, "rapier lets the arms overlap by {m} m");
    let hits = contact_events(&rapier_log);
    assert!(!hits.is_empty(), "no contact event on rapier");
    for e in &hits {
        let msg = e["message"].as_str().unwrap();
        assert!(
            msg.contains("left link") && msg.contains("right link"),
            "{msg}"
        );
        assert!(msg.contains("largest impulse"), "{msg}");
    }
    // The hit deflects the arms: their final postures differ from the pass-through ones.
    let final_q = |v: &Value, arm: usize| -> Vec<f64> {
        v["arms"][arm]["final_q"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect()
    };
    let moved = final_q(&exact, 0)
        .iter()
        .zip(final_q(&rapier, 0))
        .map(|(a, b)| (a - b).abs())
        .fold(0.0_f64, f64::max);
    // (a glancing hit since crossing.toml's right arm keeps its links apart: 4e-4 rad)
    assert!(moved > 1e-4, "left arm deflected by only {moved} rad");
    // `kairos inspect` recomputes the rapier run's physics from its log alone.
    let (code, out, err) =
        common::kairos_texts(&["inspect", rapier_log.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let ins: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(ins["matches_run_summary"], true);
    let run = LogFile::open(&rapier_log).unwrap().metadata("run").unwrap();
    assert_eq!(run["plant"], "rapier");
    assert_eq!(run["plant_substeps"], "4");
    assert_eq!(run["plant_contacts"], "on");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn multi_process_runs_equal_in_process_runs_on_rapier() {
    let dir = common::scratch("rapier-mp");
    let handover = kairos_test_support::scenario_path("cell/handover.toml");
    let run = |tag: &str, extra: &[&str]| {
        let log = dir.join(format!("{tag}.mcap"));
        let summary = dir.join(format!("{tag}.json"));
        let csv = dir.join(format!("{tag}-csv"));
        let mut args = vec![
            "run",
            handover.to_str().unwrap(),
            "--plant",
            "rapier",
            "--log",
            log.to_str().unwrap(),
            "--summary",
            summary.to_str().unwrap(),
            "--csv",
            csv.to_str().unwrap(),
        ];
        args.extend(extra);
        let (code, _, err) = common::kairos_texts(&args);
        assert_eq!(code, 0, "{err}");
        let mut v: Value =
            serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
        v.as_object_mut().unwrap().remove("runtime");
        let messages: Vec<(String, u64, Vec<u8>)> = LogFile::open(&log)
            .unwrap()
            .messages()
            .map(|m| {
                let m = m.unwrap();
                (m.topic, m.log_time, m.data)
            })
            .collect();
        let csvs: Vec<Vec<u8>> = ["left.csv", "right.csv"]
            .iter()
            .map(|f| std::fs::read(csv.join(f)).unwrap())
            .collect();
        (v, messages, csvs)
    };
    let (sa, ma, ca) = run("mp", &[]);
    let (sb, mb, cb) = run("ip", &["--in-process"]);
    assert_eq!(sa, sb, "summaries differ");
    assert!(ca == cb, "CSV trajectories differ");
    assert_eq!(ma.len(), mb.len());
    assert!(ma == mb, "log messages differ");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_plant_settings_are_refused_with_a_located_error() {
    let dir = common::scratch("rapier-bad");
    let base =
        std::fs::read_to_string(kairos_test_support::scenario_path("paper/case1.toml")).unwrap();
    let cases: [(&str, &str, &str); 5] = [
        ("plant = \"bogus\"\n", "plant", "unknown variant"),
        (
            "plant = { kind = \"rapier\", substeps = 0 }\n",
            "plant.substeps",
            "from 1 to 1000",
        ),
        (
            "plant = { contacts = true }\n",
            "plant.contacts",
            "exact plant has no contacts",
        ),
        (
            "plant = { kind = \"rapier\", solver = 3 }\n",
            "plant",
            "solver",
        ),
        // case1.toml says coupling = "sampled": made continuous below.
        ("plant = \"rapier\"\n", "coupling", "rapier plant cannot"),
    ];
    for (k, (line, field, reason)) in cases.iter().enumerate() {
        let mut text = base.replacen("dt = ", &format!("{line}dt = "), 1);
        if *field == "coupling" {
            text = text.replacen("coupling = \"sampled\"", "coupling = \"continuous\"", 1);
        }
        let path = dir.join(format!("bad-{k}.toml"));
        std::fs::write(&path, text).unwrap();
        let (code, _, err) = common::kairos_texts(&["run", path.to_str().unwrap(), "--no-log"]);
        assert_eq!(code, 2, "{line}: {err}");
        let first = err.lines().next().unwrap_or_default();
        let located = format!("{}:", path.display());
        assert!(first.contains(&located), "{line}: {first}");
        assert!(first.contains(field), "{line}: {first}");
        assert!(first.contains(reason), "{line}: {first}");
    }
    // The same combination from the command line.
    let case1 = kairos_test_support::scenario_path("paper/case1.toml");
    let (code, _, err) = common::kairos_texts(&[
        "run",
        case1.to_str().unwrap(),
        "--plant",
        "rapier",
        "--coupling",
        "continuous",
        "--no-log",
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("--coupling sampled"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_real_time_run_steps_rapier_too() {
    let dir = common::scratch("rapier-rt");
    let summary = dir.join("rt.json");
    let handover = kairos_test_support::scenario_path("cell/handover.toml");
    let (code, _, err) = common::kairos_texts(&[
        "run",
        handover.to_str().unwrap(),
        "--plant",
        "rapier",
        "--realtime",
        // A busy test machine must not turn a descheduled arm into a hang.
        "--hang-timeout-ms",
        "5000",
        "--no-log",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    // Commands a busy machine missed (each held over its tick) may leave an arrival outside
    // its tolerance, exit 4, or push a joint past its limit (seen on a loaded CI run when the
    // plan kept the wrist 0.06 rad inside; it now keeps 0.26 rad), exit 5 — with every
    // output written.
    assert!(code == 0 || code == 4 || code == 5, "exit {code}: {err}");
    let v: Value = serde_json::from_str(&std::fs::read_to_string(&summary).unwrap()).unwrap();
    assert_eq!(v["runtime"]["mode"], "realtime");
    // Paced by the wall clock on a busy machine, misses may replace commands: every planned
    // tick ran, and more only where the runtime held an arm long enough for the re-timer
    // to move its arrivals (the run then extends to the re-timed last arrival).
    let ticks = v["ticks"].as_u64().unwrap();
    let retimed = v["retimes"].as_array().is_some_and(|r| !r.is_empty());
    assert!(
        ticks == 4334 || (ticks > 4334 && retimed),
        "{ticks} ticks, retimes {}",
        v["retimes"]
    );
    let _ = std::fs::remove_dir_all(&dir);
}
