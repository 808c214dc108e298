//! Post-analysis: the figures of a run from its log alone equal those of the run itself
//! (the plotted data, and the SVG files); the schedule's Gantt chart on the shipped cells,
//! checked at the data level; the Foxglove layout against real logs (every topic exists,
//! every message path resolves in its channel's schema to a number, and in the data).
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{kairos_texts, scenario, scheduled, shipped};
use kairos_log::LogFile;
use kairos_plot::{ClearanceCurve, Gantt, gantt_of_run};
use kairos_sim::trace::Trace;
use serde_json::Value;
use std::collections::BTreeSet;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// `kairos run SCENARIO --log LOG` (multi-process, lock-step) into `dir`.
fn run_logged(dir: &Path, scenario: &str) -> PathBuf {
    let log = dir.join("run.mcap");
    let (code, _, err) = kairos_texts(&["run", scenario, "--log", log.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    log
}

/// One lock-step log of each cell, shared by the tests of this file.
fn log_of(rel: &'static str) -> &'static Path {
    static LOGS: OnceLock<std::sync::Mutex<Vec<(&'static str, &'static Path)>>> = OnceLock::new();
    let logs = LOGS.get_or_init(Default::default);
    let mut logs = logs.lock().unwrap();
    if let Some((_, p)) = logs.iter().find(|(r, _)| *r == rel) {
        return p;
    }
    let dir = common::fixture_dir(&format!("post-{}", rel.replace('/', "-")));
    let path: &'static Path = Box::leak(run_logged(&dir, &shipped(rel)).into_boxed_path());
    logs.push((rel, path));
    path
}

/// The Recorder's trace as the log stores it: an infinite virtual time `s` (the hold law's)
/// is logged as `±f64::MAX`, every other number bit for bit.
fn as_logged(mut trace: Trace) -> Trace {
    for arm in &mut trace.arms {
        for s in &mut arm.samples {
            if s.command.s.is_infinite() {
                s.command.s = f64::MAX.copysign(s.command.s);
            }
        }
    }
    trace
}

#[test]
fn a_logs_figures_equal_the_runs_own() {
    let rel = "cell/handover.toml";
    let log = log_of(rel);
    let logged = kairos_sim::runlog::load(&LogFile::open(log).unwrap()).unwrap();
    assert!(!logged.truncated);

    // What `kairos plot SCENARIO` draws: the scenario run in this process, recorded.
    let s = scenario(rel);
    let (timing, schedule) = scheduled(&s);
    let (_, recorded) = common::run_timed(&s, &timing);
    assert_eq!(logged.timing, timing);
    // The log is lossless (CDR float64 of every tick, not decimated): every plotted series
    // — t, q, q̇, x, v, τ, ξ, a, ζ, Q, task, phase — is equal bit for bit.
    assert_eq!(logged.trace, as_logged(recorded.clone()));
    let ticks = logged.trace.arms[0].samples.len() as u64;
    assert_eq!(
        ticks,
        timing.ticks() + 1,
        "one sample per tick, t = 0 to the end"
    );

    // The Gantt chart's data, from the log's /schedule and from the schedule itself.
    let record = kairos_sim::report::finite(kairos_sim::report::schedule_record(&s, &schedule));
    assert_eq!(logged.schedule.as_ref(), Some(&record));
    let from_log = gantt_of_run(
        &logged.scenario,
        &logged.timing,
        logged.schedule.as_ref(),
        kairos_plot::smallest_clearance(&logged.scenario, &logged.trace),
    );
    let from_run = gantt_of_run(
        &s,
        &timing,
        Some(&record),
        kairos_plot::smallest_clearance(&s, &recorded),
    );
    assert_eq!(from_log, from_run);

    // And the files: `kairos plot LOG` and `kairos plot SCENARIO` write the same SVGs.
    let dir = common::scratch("post-plot-cli");
    let (a, b) = (dir.join("from-log"), dir.join("from-scenario"));
    for (input, out) in [(log.to_str().unwrap(), &a), (&shipped(rel)[..], &b)] {
        let (code, _, err) = kairos_texts(&[
            "plot",
            input,
            "--out",
            out.to_str().unwrap(),
            "--format",
            "svg",
        ]);
        assert_eq!(code, 0, "{err}");
    }
    let names = |d: &Path| -> BTreeSet<String> {
        std::fs::read_dir(d)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect()
    };
    let expected: BTreeSet<String> = [
        "fig_cell",
        "fig2_tbg",
        "fig3_left",
        "fig4_left",
        "fig5_left",
        "fig3_right",
        "fig4_right",
        "fig5_right",
        "gantt",
    ]
    .iter()
    .map(|s| format!("{s}.svg"))
    .collect();
    assert_eq!(names(&a), expected);
    assert_eq!(names(&b), expected);
    for name in &expected {
        let (x, y) = (
            std::fs::read(a.join(name)).unwrap(),
            std::fs::read(b.join(name)).unwrap(),
        );
        assert!(x.starts_with(b"<svg"), "{name}");
        assert!(x == y, "{name}: the log's figure differs from the run's");
    }
}

#[test]
fn plot_refuses_a_bad_log_with_exit_2_and_writes_nothing() {
    let dir = common::scratch("post-bad-log");
    let bad = dir.join("bad.mcap");
    std::fs::write(&bad, b"not a log").unwrap();
    let out = dir.join("figures");
    let (code, _, err) = kairos_texts(&[
        "plot",
        bad.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("bad.mcap"), "{err}");
    assert!(!out.exists());
}

/// The data a schedule's chart draws, checked against the schedule: bars, sync groups,
/// dependencies, references, and the predicted clearance against the margin.
fn check_schedule_chart(rel: &str) -> Gantt {
    let s = scenario(rel);
    let (timing, schedule) = scheduled(&s);
    let record = kairos_sim::report::finite(kairos_sim::report::schedule_record(&s, &schedule));
    let points = kairos_sim::monitor::predicted_clearance(
        &s,
        &schedule,
        timing.duration,
        s.dt,
        kairos_sim::monitor::Between::Bodies,
    );
    let chart = gantt_of_run(
        &s,
        &timing,
        Some(&record),
        Some(ClearanceCurve {
            label: "predicted".into(),
            points,
        }),
    );
    assert_eq!(chart.rows.len(), s.arms.len());
    let tol = 1e-9;
    for (((row, arm), times), timed) in chart
        .rows
        .iter()
        .zip(&s.arms)
        .zip(&schedule.tasks)
        .zip(&timing.arms)
    {
        assert_eq!(row.arm, arm.name);
        assert_eq!(row.tasks.len(), arm.tasks.len());
        for (((bar, task), t), run) in row.tasks.iter().zip(&arm.tasks).zip(times).zip(timed) {
            // The bars are what runs (start + t_f): the schedule's times, to rounding.
            assert_eq!(
                (bar.timing.start, bar.timing.arrival),
                (run.start, run.arrival())
            );
            assert_eq!(bar.timing.start, t.timing.start, "{rel}: {}", arm.name);
            assert!(
                (bar.timing.arrival - t.timing.arrival).abs() < tol,
                "{rel}: {}",
                arm.name
            );
            assert_eq!(bar.hold, task.hold);
            // The minimal duration fits in the bar: a task is never faster than torque allows.
            let m = bar.min_t_f.expect("shipped cells have torque limits");
            assert!(
                m > 0.0 && m <= bar.timing.arrival - bar.timing.start + tol,
                "{rel}: {m}"
            );
        }
    }
    for g in &chart.syncs {
        assert!(g.members.len() >= 2, "{rel}: sync {}", g.label);
        for &(i, k) in &g.members {
            let a = chart.rows[i].tasks[k].timing.arrival;
            assert!(
                (a - g.arrival).abs() < tol,
                "{rel}: sync {} arrives at {a}",
                g.label
            );
        }
    }
    for d in &chart.afters {
        let from = &chart.rows[d.from.0].tasks[d.from.1];
        let to = &chart.rows[d.to.0].tasks[d.to.1];
        assert!(to.timing.start >= from.timing.arrival - tol, "{rel}: {d:?}");
    }
    let last = chart
        .rows
        .iter()
        .flat_map(|r| r.tasks.iter().map(|t| t.timing.arrival))
        .fold(0.0, f64::max);
    assert!((chart.makespan - last).abs() < tol);
    assert!(chart.lower_bound.unwrap() <= chart.makespan + tol);
    // The schedule certifies the margin at every instant: its planned postures, sampled
    // every tick to the run's end, never come closer.
    let curve = chart.clearance.as_ref().expect("a cell has pairs");
    assert_eq!(curve.points.len() as u64, timing.ticks() + 1);
    let smallest = curve
        .points
        .iter()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min);
    assert!(
        smallest >= s.margin,
        "{rel}: {smallest} < margin {}",
        s.margin
    );
    chart
}

const PNG_SIGNATURE: [u8; 8] = [137, 80, 78, 71, 13, 10, 26, 10];

/// `kairos schedule CELL --plot DIR`: one chart, a PNG of the chart's size.
fn schedule_plot_cli(rel: &str, arms: usize) {
    let dir = common::scratch(&format!("post-gantt-{}", rel.replace('/', "-")));
    let (code, out, err) =
        kairos_texts(&["schedule", &shipped(rel), "--plot", dir.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let file = dir.join("gantt.png");
    assert!(out.contains("gantt.png"), "{out}");
    let bytes = std::fs::read(&file).unwrap();
    assert!(bytes.starts_with(&PNG_SIGNATURE));
    let size = (
        u32::from_be_bytes(bytes[16..20].try_into().unwrap()),
        u32::from_be_bytes(bytes[20..24].try_into().unwrap()),
    );
    assert_eq!(size, kairos_plot::gantt_size(arms), "{rel}");
}

#[test]
fn the_gantt_chart_of_each_feasible_cell_draws_its_schedule() {
    for rel in [
        "cell/crossing.toml",
        "cell/handover.toml",
        "cell/four-arms.toml",
    ] {
        let chart = check_schedule_chart(rel);
        schedule_plot_cli(rel, chart.rows.len());
    }
    // four-arms has every element: a sync pair, dependencies and holds.
    let chart = check_schedule_chart("cell/four-arms.toml");
    assert_eq!(chart.syncs.len(), 1);
    assert_eq!(chart.afters.len(), 2);
    assert!(
        chart
            .rows
            .iter()
            .flat_map(|r| &r.tasks)
            .any(|t| t.hold > 0.0)
    );
    // The handover's sync group joins both arms at one arrival.
    let chart = check_schedule_chart("cell/handover.toml");
    assert_eq!(chart.syncs[0].members.len(), 2);
}

#[test]
fn the_infeasible_cell_gets_no_chart_and_exit_2() {
    let dir = common::scratch("post-gantt-infeasible");
    let out = dir.join("plots");
    let (code, _, err) = kairos_texts(&[
        "schedule",
        &shipped("cell/infeasible.toml"),
        "--plot",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("infeasible.toml:") && err.contains("infeasible"),
        "{err}"
    );
    assert!(!out.exists());
}

#[test]
fn a_runs_chart_measures_the_clearance_it_reports() {
    // The run's chart draws the monitor's own clearance at every tick: its smallest value
    // is the summary's smallest pair minimum, exactly.
    let rel = "cell/four-arms.toml";
    let logged = kairos_sim::runlog::load(&LogFile::open(log_of(rel)).unwrap()).unwrap();
    let curve = kairos_plot::smallest_clearance(&logged.scenario, &logged.trace).unwrap();
    let summary: Value = serde_json::from_str(
        &LogFile::open(log_of(rel))
            .unwrap()
            .metadata("results")
            .unwrap()["summary"],
    )
    .unwrap();
    let reported = summary["clearance"]
        .as_array()
        .unwrap()
        .iter()
        // the chart draws the clearance between bodies, against the margin (not an arm's
        // links with each other, its `-self` pair)
        .filter(|p| !p["pair"].as_str().unwrap().ends_with("-self"))
        .map(|p| p["min"].as_f64().unwrap())
        .fold(f64::INFINITY, f64::min);
    let drawn = curve
        .points
        .iter()
        .map(|p| p.1)
        .fold(f64::INFINITY, f64::min);
    assert_eq!(drawn, reported);
    assert!(drawn >= logged.scenario.margin);

    // A lone arm has nothing to clear: the chart says so instead of drawing a curve.
    let dir = common::scratch("post-gantt-lone");
    let (code, _, err) = kairos_texts(&[
        "plot",
        &shipped("paper/case1.toml"),
        "--out",
        dir.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        std::fs::read(dir.join("gantt.png"))
            .unwrap()
            .starts_with(&PNG_SIGNATURE)
    );
    let s = scenario("paper/case1.toml");
    let (timing, _) = scheduled(&s);
    let (_, trace) = common::run_timed(&s, &timing);
    assert!(kairos_plot::smallest_clearance(&s, &trace).is_none());
}

// ---------------------------------------------------------------------------------------
// The Foxglove layout.

/// A message path's segments after the topic: `.field`, `[n]`, `[:]`, `{key=="value"}`.
#[derive(Debug, Clone, PartialEq)]
enum Seg {
    Field(String),
    Index(usize),
    Slice,
    Filter(String, String),
}

/// Splits `/topic.a.b[1]` into the topic and its segments (topic names hold no `.`).
fn parse_path(path: &str) -> (String, Vec<Seg>) {
    let (topic, mut rest) = path.split_at(path.find('.').unwrap_or(path.len()));
    let mut segs = Vec::new();
    while !rest.is_empty() {
        if let Some(r) = rest.strip_prefix('.') {
            let end = r.find(['.', '[', '{']).unwrap_or(r.len());
            segs.push(Seg::Field(r[..end].to_string()));
            rest = &r[end..];
        } else if let Some(r) = rest.strip_prefix('[') {
            let end = r.find(']').expect("closing ]");
            let inner = &r[..end];
            segs.push(if inner == ":" {
                Seg::Slice
            } else {
                Seg::Index(inner.parse().expect("an index"))
            });
            rest = &r[end + 1..];
        } else if let Some(r) = rest.strip_prefix('{') {
            let end = r.find('}').expect("closing }");
            let (key, value) = r[..end].split_once("==").expect("a filter key==value");
            let value: String = serde_json::from_str(value).expect("a quoted string");
            segs.push(Seg::Filter(key.to_string(), value));
            rest = &r[end + 1..];
        } else {
            panic!("{path}: cannot parse at {rest}");
        }
    }
    (topic.to_string(), segs)
}

/// The type of a path in a ros2msg schema: `Ok(true)` when it ends on a number.
fn ros2msg_numeric(schema: &str, segs: &[Seg]) -> Result<bool, String> {
    let fields: Vec<(String, String)> = schema
        .lines()
        .map(|l| l.split('#').next().unwrap_or("").trim())
        .filter(|l| !l.is_empty())
        .map(|l| {
            let mut w = l.split_whitespace();
            (w.next().unwrap().to_string(), w.next().unwrap().to_string())
        })
        .collect();
    let Some(Seg::Field(name)) = segs.first() else {
        return Err("no field".into());
    };
    let (ty, _) = fields
        .iter()
        .find(|(_, n)| n == name)
        .ok_or_else(|| format!("no field {name} in the schema"))?;
    let (base, array) = match ty.find('[') {
        Some(i) => (
            &ty[..i],
            Some(ty[i + 1..ty.len() - 1].parse::<usize>().ok()),
        ),
        None => (&ty[..], None),
    };
    match (array, &segs[1..]) {
        (None, []) => {}
        (Some(_), [Seg::Slice]) => {}
        (Some(Some(len)), [Seg::Index(j)]) if j < &len => {}
        (Some(None), [Seg::Index(_)]) => {}
        (a, rest) => return Err(format!("{ty} {name}: cannot apply {rest:?} (array {a:?})")),
    }
    Ok(matches!(
        base,
        "float64"
            | "float32"
            | "int64"
            | "uint64"
            | "int32"
            | "uint32"
            | "int16"
            | "uint16"
            | "int8"
            | "uint8"
    ))
}

/// The type of a path in a JSON schema: `Ok(true)` when it ends on a number.
fn json_schema_numeric(schema: &Value, segs: &[Seg]) -> Result<bool, String> {
    let mut node = schema;
    for seg in segs {
        node = match seg {
            Seg::Field(name) => node["properties"]
                .get(name)
                .ok_or_else(|| format!("no property {name}"))?,
            Seg::Index(_) | Seg::Slice => {
                if node["type"] != "array" {
                    return Err(format!("{seg:?} on a non-array"));
                }
                &node["items"]
            }
            Seg::Filter(key, _) => {
                if node["properties"].get(key).is_none() {
                    return Err(format!("filter on a missing key {key}"));
                }
                node
            }
        };
    }
    Ok(node["type"] == "number" || node["type"] == "integer")
}

/// The values a path picks from one message's JSON form.
fn pick(message: &Value, segs: &[Seg]) -> Vec<Value> {
    let mut now = vec![message.clone()];
    for seg in segs {
        now = now
            .into_iter()
            .flat_map(|v| match seg {
                Seg::Field(n) => v.get(n).cloned().into_iter().collect::<Vec<_>>(),
                Seg::Index(j) => v.get(*j).cloned().into_iter().collect(),
                Seg::Slice => v.as_array().cloned().unwrap_or_default(),
                Seg::Filter(k, want) => {
                    if v.get(k).and_then(Value::as_str) == Some(want.as_str()) {
                        vec![v]
                    } else {
                        Vec::new()
                    }
                }
            })
            .collect();
    }
    now
}

/// Every topic and message path of `layout`, checked against `log`: topics exist with the
/// schema their panel needs, every plot series resolves in its channel's schema to a
/// number and picks a number out of at least one logged message, every reference line is
/// a finite number. Returns the number of series checked.
fn check_layout(layout: &Value, log: &LogFile) -> usize {
    let channels: Vec<_> = log.summary().channels.values().cloned().collect();
    let channel = |topic: &str| {
        channels
            .iter()
            .find(|c| c.topic == topic)
            .unwrap_or_else(|| panic!("the layout names {topic}, which the log does not have"))
            .clone()
    };
    let schema_of = |topic: &str| channel(topic).schema.clone().expect("a schema");
    let configs = layout["configById"].as_object().unwrap();
    let mut series = 0;
    for (id, config) in configs {
        match id.split('!').next().unwrap() {
            "3D" => {
                for topic in config["topics"].as_object().unwrap().keys() {
                    assert_eq!(schema_of(topic).name, "foxglove.SceneUpdate", "{id}");
                }
            }
            "RosOut" => {
                let topic = config["topicToRender"].as_str().unwrap();
                assert_eq!(schema_of(topic).name, "foxglove.Log", "{id}");
            }
            "Tab" => {}
            "Plot" => {
                for p in config["paths"].as_array().unwrap() {
                    let value = p["value"].as_str().unwrap();
                    if let Ok(v) = value.parse::<f64>() {
                        assert!(v.is_finite(), "{id}: reference line {value}");
                        continue;
                    }
                    assert_eq!(p["timestampMethod"], "receiveTime", "{id}: {value}");
                    let (topic, segs) = parse_path(value);
                    let schema = schema_of(&topic);
                    let numeric = match schema.encoding.as_str() {
                        "ros2msg" => {
                            ros2msg_numeric(std::str::from_utf8(&schema.data).unwrap(), &segs)
                        }
                        "jsonschema" => json_schema_numeric(
                            &serde_json::from_slice(&schema.data).unwrap(),
                            &segs,
                        ),
                        other => Err(format!("schema encoding {other}")),
                    };
                    assert_eq!(
                        numeric,
                        Ok(true),
                        "{id}: {value} is not a number in {}",
                        schema.name
                    );
                    let messages = log.json_messages(&topic).unwrap();
                    assert!(
                        messages.iter().any(|m| {
                            let got = pick(m, &segs);
                            !got.is_empty() && got.iter().all(Value::is_number)
                        }),
                        "{id}: {value} picks no number from any message"
                    );
                    series += 1;
                }
            }
            other => panic!("{id}: unexpected panel type {other}"),
        }
    }
    series
}

#[test]
fn the_shipped_layout_is_generated_and_resolves_in_a_real_log() {
    // The file in docs/ is the generator's output for the four-arm cell.
    let shipped_layout = common::root().join("docs/foxglove/kairos.json");
    let dir = common::scratch("post-layout");
    let generated = dir.join("kairos.json");
    let (code, _, err) = kairos_texts(&[
        "foxglove-layout",
        &shipped("cell/four-arms.toml"),
        "--out",
        generated.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert_eq!(
        std::fs::read_to_string(&generated).unwrap(),
        std::fs::read_to_string(&shipped_layout).unwrap(),
        "docs/foxglove/kairos.json is stale: regenerate it with `kairos foxglove-layout scenarios/cell/four-arms.toml --out docs/foxglove/kairos.json`"
    );
    let layout: Value =
        serde_json::from_str(&std::fs::read_to_string(&shipped_layout).unwrap()).unwrap();
    let log = LogFile::open(log_of("cell/four-arms.toml")).unwrap();
    // Per arm: error, ξ, a, 3 torques with their limits, joint speeds (3); 6 arm pairs and
    // 12 arm–obstacle pairs.
    let series = check_layout(&layout, &log);
    assert_eq!(series, 4 * (1 + 1 + 1 + 3 + 3) + 6 + 12);
    for arm in ["a1", "a2", "a3", "a4"] {
        let tabs = layout["configById"]["Tab!arms"]["tabs"].as_array().unwrap();
        assert!(tabs.iter().any(|t| t["title"] == arm), "no tab for {arm}");
    }
    // Torque limits as reference lines: a1's joint 3 at ±1.5 N m.
    let limits: Vec<&str> = layout["configById"]["Plot!arm1-tau3"]["paths"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|p| p["value"].as_str())
        .collect();
    assert_eq!(limits, ["/arm/a1/command.tau[2]", "1.5", "-1.5"]);
}

#[test]
fn a_layout_made_from_a_log_resolves_in_that_log() {
    let log_path = log_of("cell/handover.toml");
    let dir = common::scratch("post-layout-handover");
    let out = dir.join("handover.json");
    let (code, _, err) = kairos_texts(&[
        "foxglove-layout",
        log_path.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let layout: Value = serde_json::from_str(&std::fs::read_to_string(&out).unwrap()).unwrap();
    let log = LogFile::open(log_path).unwrap();
    // Two arms of 3 joints, one pair, no obstacles.
    assert_eq!(check_layout(&layout, &log), 2 * 9 + 1);
    assert!(
        layout["configById"]
            .get("Plot!clearance-obstacles")
            .is_none()
    );
}
