//! `kairos sweep report` through the command line: its numbers equal those computed here
//! from `results.csv` and `wall.csv`; the figures exist (PNG and SVG, one per metric ×
//! axis and a histogram per metric); a merged shard directory reports as the one-machine
//! run; a missing or foreign directory exits 2.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{kairos_texts, root, scratch};
use serde_json::Value;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

const METRICS: [&str; 14] = [
    "arrival_error",
    "sync_error",
    "makespan_ratio",
    "min_clearance",
    "contacts",
    "peak_torque_ratio",
    "subtask_end",
    "goal_misses",
    "sync_ticks",
    "torque_violations",
    "non_finite",
    "violations",
    "min_self_clearance",
    "wall_s",
];
const AXES: [&str; 3] = ["coupling", "arms[0].tasks[0].t_f", "arms[0].controller.p"];

/// The paper case over coupling × t_f × p; p = 0.5 breaks Eq. 41 at β = 0.5 (refused rows).
fn sweep_file(dir: &Path) -> PathBuf {
    let base = root().join("scenarios/paper/case1.toml");
    let text = format!(
        "name = \"report\"\nbase = {:?}\nseed = 3\n\n[[axes]]\npath = \"coupling\"\nvalues = [\"sampled\", \"continuous\"]\n\n[[axes]]\npath = \"arms[0].tasks[0].t_f\"\nvalues = [4.0, 1.0, 2.0]\n\n[[axes]]\npath = \"arms[0].controller.p\"\nvalues = [8.0, 0.5]\n",
        base.display().to_string()
    );
    let p = dir.join("report.toml");
    std::fs::write(&p, text).unwrap();
    p
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

fn ok(args: &[&str]) -> String {
    let (code, out, err) = kairos_texts(args);
    assert_eq!(code, 0, "kairos {args:?}: {out}{err}");
    out
}

/// Splits one CSV line (fields may be quoted).
fn fields(line: &str) -> Vec<String> {
    let (mut out, mut cur, mut quoted, mut chars) =
        (Vec::new(), String::new(), false, line.chars().peekable());
    while let Some(c) = chars.next() {
        match (c, quoted) {
            ('"', true) if chars.peek() == Some(&'"') => {
                cur.push('"');
                chars.next();
            }
            ('"', _) => quoted = !quoted,
            (',', false) => out.push(std::mem::take(&mut cur)),
            _ => cur.push(c),
        }
    }
    out.push(cur);
    out
}

/// The rows of results.csv by column name, with wall.csv's `wall_s` joined by index.
fn table(dir: &Path) -> Vec<BTreeMap<String, String>> {
    let wall: BTreeMap<String, String> = std::fs::read_to_string(dir.join("wall.csv"))
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| {
            let (i, w) = l.split_once(',').unwrap();
            (i.to_owned(), w.to_owned())
        })
        .collect();
    let text = std::fs::read_to_string(dir.join("results.csv")).unwrap();
    let mut lines = text.lines();
    let header = fields(lines.next().unwrap());
    lines
        .map(|l| {
            let mut row: BTreeMap<String, String> = header.iter().cloned().zip(fields(l)).collect();
            let w = wall[&row["index"]].clone();
            row.insert("wall_s".into(), w);
            row
        })
        .collect()
}

/// min / median / p95 (nearest rank) / max of the finite values, as the report's JSON.
fn expected_stats(values: &[f64]) -> Value {
    let mut v: Vec<f64> = values.iter().copied().filter(|x| x.is_finite()).collect();
    v.sort_by(|a, b| a.partial_cmp(b).unwrap());
    let n = v.len();
    let opt = |x: Option<f64>| x.map_or(Value::Null, |x| serde_json::json!(x));
    let median = if n == 0 {
        None
    } else if n % 2 == 1 {
        Some(v[n / 2])
    } else {
        Some((v[n / 2 - 1] + v[n / 2]) / 2.0)
    };
    let rank = (95 * n).div_ceil(100);
    serde_json::json!({
        "count": n,
        "non_finite": values.len() - n,
        "min": opt(v.first().copied()),
        "median": opt(median),
        "p95": opt(rank.checked_sub(1).map(|r| v[r])),
        "max": opt(v.last().copied()),
    })
}

fn expected_group(rows: &[&BTreeMap<String, String>]) -> (Value, Value) {
    let mut by_status: BTreeMap<&str, usize> = ["ok", "refused", "infeasible", "failed"]
        .into_iter()
        .map(|k| (k, 0))
        .collect();
    for r in rows {
        *by_status.get_mut(r["status"].as_str()).unwrap() += 1;
    }
    let status = serde_json::json!({
        "rows": rows.len(),
        "by_status": by_status,
        "feasible_share": if rows.is_empty() { 0.0 } else { by_status["ok"] as f64 / rows.len() as f64 },
    });
    let metrics: serde_json::Map<String, Value> = METRICS
        .iter()
        .map(|m| {
            let v: Vec<f64> = rows
                .iter()
                .filter(|r| !r[*m].is_empty())
                .map(|r| r[*m].parse().unwrap())
                .collect();
            ((*m).to_owned(), expected_stats(&v))
        })
        .collect();
    (status, Value::Object(metrics))
}

fn report_json(dir: &Path, json: &Path) -> Value {
    ok(&["sweep", "report", s(dir), "--json", s(json)]);
    serde_json::from_str(&std::fs::read_to_string(json).unwrap()).unwrap()
}

#[test]
fn the_report_equals_the_statistics_of_the_results_table() {
    let d = scratch("report-numbers");
    let file = sweep_file(&d);
    let out = d.join("out");
    let json = d.join("report.json");
    let figs = d.join("figs");
    let printed = ok(&[
        "sweep",
        s(&file),
        "--out",
        s(&out),
        "--threads",
        "2",
        "--json",
        s(&json),
        "--plot",
        s(&figs),
    ]);
    assert!(
        printed.starts_with("sweep report: 12/12 variant(s)"),
        "{printed}"
    );
    assert!(
        printed.contains("report report (12 variant(s)): 12 row(s): ok "),
        "{printed}"
    );
    assert!(
        printed.contains("by arms[0].tasks[0].t_f:\n  = 1.0: 4 row(s)"),
        "{printed}"
    );
    assert!(figs.join("arrival_error_hist.svg").exists());
    let r: Value = serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();

    // The same report, printed and as JSON, by `kairos sweep report`.
    let again = ok(&["sweep", "report", s(&out)]);
    let first_line = printed.find('\n').unwrap() + 1;
    let end = printed.rfind("\nreport: ").unwrap() + 1;
    assert_eq!(again, printed[first_line..end]);
    assert_eq!(report_json(&out, &d.join("again.json")), r);

    let rows = table(&out);
    assert_eq!(rows.len(), 12);
    assert_eq!(r["name"], "report");
    assert_eq!(r["variants"], 12);
    let all: Vec<&BTreeMap<String, String>> = rows.iter().collect();
    let (status, metrics) = expected_group(&all);
    assert_eq!(r["status"], status);
    assert_eq!(r["metrics"], metrics);
    // Some refused (Eq. 41), some ran: the share is neither 0 nor 1.
    assert_eq!(r["status"]["by_status"]["refused"], 6);
    assert_eq!(r["status"]["feasible_share"], 0.5);
    assert!(r["metrics"]["arrival_error"]["count"] == 6);

    let axes = r["axes"].as_array().unwrap();
    assert_eq!(axes.len(), AXES.len());
    for (a, name) in axes.iter().zip(AXES) {
        assert_eq!(a["axis"], name);
        let groups = a["groups"].as_array().unwrap();
        let mut values: Vec<&str> = groups
            .iter()
            .map(|g| g["value"].as_str().unwrap())
            .collect();
        let mut seen: Vec<&str> = rows.iter().map(|r| r[name].as_str()).collect();
        seen.sort_unstable();
        seen.dedup();
        // numeric axes in numeric order, the string axis in order of appearance
        if name == "coupling" {
            assert_eq!(values, ["sampled", "continuous"]);
        } else if name.ends_with("t_f") {
            assert_eq!(values, ["1.0", "2.0", "4.0"]);
        }
        values.sort_unstable();
        assert_eq!(values, seen, "{name}");
        for g in groups {
            let v = g["value"].as_str().unwrap();
            let sub: Vec<&BTreeMap<String, String>> =
                rows.iter().filter(|r| r[name] == v).collect();
            let (status, metrics) = expected_group(&sub);
            assert_eq!(g["status"], status, "{name} = {v}");
            assert_eq!(g["metrics"], metrics, "{name} = {v}");
        }
    }
}

#[test]
fn figures_exist_png_and_svg_per_metric_and_axis_and_a_histogram_per_metric() {
    let d = scratch("report-figures");
    let file = sweep_file(&d);
    let out = d.join("out");
    ok(&["sweep", s(&file), "--out", s(&out), "--threads", "2"]);
    let figs = d.join("figs");
    let printed = ok(&["sweep", "report", s(&out), "--plot", s(&figs)]);
    let n = METRICS.len() * (AXES.len() + 1) * 2;
    assert!(
        printed.ends_with(&format!("{n} figure(s): {}\n", figs.display())),
        "{printed}"
    );
    let mut stems: Vec<String> = Vec::new();
    for m in METRICS {
        for a in AXES {
            stems.push(format!("{m}_vs_{}", kairos_scenario::file_safe(a)));
        }
        stems.push(format!("{m}_hist"));
    }
    for stem in &stems {
        let png = std::fs::read(figs.join(format!("{stem}.png"))).unwrap();
        assert!(png.starts_with(b"\x89PNG\r\n\x1a\n"), "{stem}.png");
        let svg = std::fs::read_to_string(figs.join(format!("{stem}.svg"))).unwrap();
        assert!(
            svg.contains("<svg") && svg.trim_end().ends_with("</svg>"),
            "{stem}.svg"
        );
    }
    assert_eq!(std::fs::read_dir(&figs).unwrap().count(), n);
}

/// The report without the wall times (the one figure that differs between two runs).
fn without_wall(mut r: Value) -> Value {
    r["metrics"].as_object_mut().unwrap().remove("wall_s");
    for a in r["axes"].as_array_mut().unwrap() {
        for g in a["groups"].as_array_mut().unwrap() {
            g["metrics"].as_object_mut().unwrap().remove("wall_s");
        }
    }
    r
}

#[test]
fn a_merged_shard_directory_reports_as_the_one_machine_run() {
    let d = scratch("report-merged");
    let file = sweep_file(&d);
    let one = d.join("one");
    ok(&["sweep", s(&file), "--out", s(&one), "--threads", "1"]);
    let shards = d.join("shards");
    for i in 0..3 {
        let shard = format!("{i}/3");
        let printed = ok(&["sweep", s(&file), "--out", s(&shards), "--shard", &shard]);
        // each shard reports on its own rows
        assert!(
            printed.contains("report report (12 variant(s)): 4 row(s)"),
            "{printed}"
        );
    }
    let merged = d.join("merged");
    let dirs: Vec<String> = (0..3)
        .map(|i| s(&shards.join(format!("shard-{i}"))).to_owned())
        .collect();
    ok(&[
        "sweep",
        "merge",
        &dirs[0],
        &dirs[1],
        &dirs[2],
        "--out",
        s(&merged),
    ]);
    let a = report_json(&one, &d.join("one.json"));
    let b = report_json(&merged, &d.join("merged.json"));
    assert_eq!(a["metrics"]["wall_s"]["count"], 12);
    assert_eq!(b["metrics"]["wall_s"]["count"], 12);
    assert_eq!(without_wall(a), without_wall(b));
}

#[test]
fn a_missing_or_foreign_directory_exits_2_with_a_clear_message() {
    let d = scratch("report-bad");
    let missing = d.join("nothing-here");
    let (code, out, err) = kairos_texts(&["sweep", "report", s(&missing)]);
    assert_eq!(code, 2, "{out}{err}");
    assert!(
        err.contains(&format!("{}: no such directory", missing.display())),
        "{err}"
    );

    let foreign = d.join("foreign");
    std::fs::create_dir_all(&foreign).unwrap();
    std::fs::write(foreign.join("notes.txt"), "not a sweep\n").unwrap();
    let (code, _, err) = kairos_texts(&["sweep", "report", s(&foreign)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("no sweep.json: not a sweep's output"), "{err}");

    std::fs::write(foreign.join("sweep.json"), "{\"hello\": 1}\n").unwrap();
    let (code, _, err) = kairos_texts(&["sweep", "report", s(&foreign)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("not a sweep manifest"), "{err}");
    assert_eq!(err.lines().count(), 1, "{err}");
}
