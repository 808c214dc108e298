//! Golden outputs: what `kairos run` wrote before the architecture change, byte for byte.
//!
//! Every case under `tests/golden/` is a scenario (the three paper cases in both couplings,
//! the four shipped cells, twenty seeded random cells; the files as recorded, under
//! `tests/golden/inputs/`) and a manifest of what a run of it produced: the exit code, stdout and stderr, the summary file's bytes, and the SHA-256
//! of every CSV trajectory, of every log topic's messages (sequence, times and payload, in
//! file order), of the log's attachments and its deterministic metadata, and of
//! `kairos schedule --json`. The in-process run must reproduce the manifest exactly; the
//! multi-process lock-step run must reproduce it too, except for the parts that are
//! nondeterministic by design (the `runtime` object, the pids printed, `mode`/`wait`/
//! `wait_reason`). The same holds over the network transport (`--transport zenoh`, lock-step
//! on loopback, the world and its arm processes as separate zenoh peers): every cell and
//! paper case through zenoh, bit for bit.
//!
//! `KAIROS_GOLDEN=record cargo test --test golden` rewrites the manifests: only ever on a
//! commit whose behaviour is the reference.
#![allow(clippy::expect_used, clippy::unwrap_used)]

use serde_json::{Map, Value, json};
use sha2::{Digest, Sha256};
use std::collections::BTreeMap;
mod common;

use common::{root, scratch};
use std::path::{Path, PathBuf};

fn golden_dir() -> PathBuf {
    root().join("tests/golden")
}

fn recording() -> bool {
    std::env::var("KAIROS_GOLDEN").is_ok_and(|v| v == "record")
}

fn sha(bytes: &[u8]) -> String {
    let d = Sha256::digest(bytes);
    d.iter().map(|b| format!("{b:02x}")).collect()
}

/// One golden case: a scenario file and extra `kairos run` flags.
struct Case {
    name: String,
    scenario: PathBuf,
    flags: Vec<&'static str>,
}

fn cases() -> Vec<Case> {
    let mut out = Vec::new();
    for n in 1..=3 {
        for coupling in ["sampled", "continuous"] {
            out.push(Case {
                name: format!("paper-case{n}-{coupling}"),
                scenario: golden_dir().join(format!("inputs/paper/case{n}.toml")),
                flags: vec!["--coupling", coupling],
            });
        }
    }
    for cell in ["crossing", "handover", "four-arms", "infeasible"] {
        // The golden cases keep the files as they were recorded (crossing.toml has since
        // gained its own timing for `--as-written`, every shipped file a `#:schema` line),
        // since the scenario file is attached to the log byte for byte.
        let scenario = golden_dir().join(format!("inputs/cells/{cell}.toml"));
        out.push(Case {
            name: format!("cell-{cell}"),
            scenario,
            flags: vec![],
        });
    }
    // Disturbed cells (online re-timing): the re-timed and the not re-timed handover, a
    // pause in the four-arm cell on the path and by the hold law — multi-process must apply the re-timings bit for bit too.
    for (name, cell, flags) in [
        ("cell-handover-late", "handover-late", vec![]),
        (
            "cell-handover-late-off",
            "handover-late",
            vec!["--retime", "off"],
        ),
        ("cell-four-arms-pause", "four-arms-pause", vec![]),
        ("cell-four-arms-pause-hold", "four-arms-pause-hold", vec![]),
    ] {
        out.push(Case {
            name: name.into(),
            scenario: root().join(format!("scenarios/cell/{cell}.toml")),
            flags,
        });
    }
    for seed in 0..20 {
        out.push(Case {
            name: format!("random-{seed}"),
            scenario: golden_dir().join(format!("inputs/random-{seed}.toml")),
            flags: vec![],
        });
    }
    out
}

/// Runs `kairos` and returns (exit code, stdout, stderr) with `dir` written as `<OUT>` and
/// the repository root as `<ROOT>`.
fn kairos(args: &[&str], dir: &Path) -> (i32, String, String) {
    let (code, stdout, stderr) = common::cli().runs_dir(dir.join("runs")).run(args);
    let clean = |s: String| {
        s.replace(&dir.display().to_string(), "<OUT>")
            .replace(&root().display().to_string(), "<ROOT>")
    };
    (code, clean(stdout), clean(stderr))
}

/// The summary's JSON without the nondeterministic `runtime` object.
fn without_runtime(mut v: Value) -> Value {
    if let Some(o) = v.as_object_mut() {
        o.remove("runtime");
    }
    v
}

/// Digests of a run log: per topic (messages in file order: sequence, log and publish
/// time, payload), attachments, and the metadata records (minus the build identity, and
/// `mode`/`wait`/`wait_reason` and the summary's `runtime`, which depend on the run mode).
fn log_digest(path: &Path) -> Value {
    let buf = std::fs::read(path).unwrap();
    let mut topics: BTreeMap<String, (u64, Sha256)> = BTreeMap::new();
    for m in mcap::MessageStream::new(&buf).unwrap() {
        let m = m.unwrap();
        let e = topics
            .entry(m.channel.topic.clone())
            .or_insert_with(|| (0, Sha256::new()));
        e.0 += 1;
        let schema = m.channel.schema.as_ref().map_or("", |s| s.name.as_str());
        e.1.update(schema.as_bytes());
        e.1.update(m.channel.message_encoding.as_bytes());
        e.1.update(m.sequence.to_le_bytes());
        e.1.update(m.log_time.to_le_bytes());
        e.1.update(m.publish_time.to_le_bytes());
        e.1.update((m.data.len() as u64).to_le_bytes());
        e.1.update(&m.data);
    }
    let mut attachments = Map::new();
    let mut metadata = Map::new();
    for r in mcap::read::LinearReader::new(&buf).unwrap() {
        match r.unwrap() {
            mcap::records::Record::Attachment { header, data, .. } => {
                attachments.insert(
                    header.name.clone(),
                    json!(format!("{} {}", header.media_type, sha(&data))),
                );
                // The resolved configuration names the run mode; the rest must not depend on it.
                if let Ok(Value::Object(mut cfg)) = serde_json::from_slice::<Value>(&data) {
                    cfg.remove("mode");
                    let canonical = serde_json::to_string(&cfg).unwrap();
                    attachments.insert(
                        format!("{}#without-mode", header.name),
                        json!(sha(canonical.as_bytes())),
                    );
                }
            }
            mcap::records::Record::Metadata(m) => {
                let mut kv = Map::new();
                for (k, v) in &m.metadata {
                    if [
                        "kairos_version",
                        "git_commit",
                        "mode",
                        "wait",
                        "wait_reason",
                    ]
                    .contains(&k.as_str())
                    {
                        continue;
                    }
                    let v = if k == "summary" {
                        let s: Value = serde_json::from_str(v).unwrap();
                        serde_json::to_string(&without_runtime(s)).unwrap()
                    } else {
                        v.clone()
                    };
                    kv.insert(k.clone(), json!(v));
                }
                metadata.insert(m.name.clone(), Value::Object(kv));
            }
            _ => {}
        }
    }
    let topics: Map<String, Value> = topics
        .into_iter()
        .map(|(t, (n, h))| {
            let d: String = h.finalize().iter().map(|b| format!("{b:02x}")).collect();
            (t, json!(format!("{n} {d}")))
        })
        .collect();
    json!({ "topics": topics, "attachments": attachments, "metadata": metadata })
}

/// Everything deterministic one run of `case` produced, run in `mode`.
/// How a case is run: in-process (the reference), or arm processes over iceoryx2 or zenoh.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Mode {
    InProcess,
    SharedMemory,
    #[cfg(feature = "zenoh")]
    Zenoh,
}

impl Mode {
    fn name(self) -> &'static str {
        match self {
            Mode::InProcess => "in-process",
            Mode::SharedMemory => "multi-process",
            #[cfg(feature = "zenoh")]
            Mode::Zenoh => "zenoh",
        }
    }

    fn flags(self) -> &'static [&'static str] {
        match self {
            Mode::InProcess => &["--in-process"],
            Mode::SharedMemory => &[],
            // any free port: the world says which to its arms; a lease that a 2-core machine
            // busy with the other tests keeps (150 ms is not, there: docs/network.md)
            #[cfg(feature = "zenoh")]
            Mode::Zenoh => &[
                "--transport",
                "zenoh",
                "--listen",
                "tcp/127.0.0.1:0",
                "--lease-ms",
                "3000",
            ],
        }
    }
}

fn outputs(case: &Case, mode: Mode) -> Value {
    let in_process = mode == Mode::InProcess;
    let dir = scratch(&format!("{}-{}", case.name, mode.name()));
    let summary = dir.join("summary.json");
    let csv = dir.join("csv");
    let log = dir.join("run.mcap");
    let scenario = case.scenario.display().to_string();
    let mut args = vec![
        "run",
        scenario.as_str(),
        "--summary",
        summary.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
    ];
    args.extend(&case.flags);
    args.extend(mode.flags());
    let (code, stdout, stderr) = kairos(&args, &dir);
    let mut v = Map::new();
    v.insert("exit".into(), json!(code));
    if in_process {
        v.insert("stdout".into(), json!(stdout));
        v.insert("stderr".into(), json!(stderr));
    }
    if let Ok(text) = std::fs::read_to_string(&summary) {
        if in_process {
            v.insert("summary_sha256".into(), json!(sha(text.as_bytes())));
        }
        let parsed: Value = serde_json::from_str(&text).unwrap();
        v.insert("summary".into(), without_runtime(parsed));
    }
    if let Ok(entries) = std::fs::read_dir(&csv) {
        let mut files = Map::new();
        for e in entries {
            let p = e.unwrap().path();
            let bytes = std::fs::read(&p).unwrap();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            files.insert(name, json!(format!("{} {}", bytes.len(), sha(&bytes))));
        }
        v.insert("csv".into(), Value::Object(files));
    }
    if log.exists() {
        v.insert("log".into(), log_digest(&log));
    }
    if in_process {
        let sched = dir.join("schedule.json");
        let (code, stdout, stderr) = kairos(
            &[
                "schedule",
                scenario.as_str(),
                "--json",
                sched.to_str().unwrap(),
            ],
            &dir,
        );
        let mut s = Map::new();
        s.insert("exit".into(), json!(code));
        s.insert("stdout".into(), json!(stdout));
        s.insert("stderr".into(), json!(stderr));
        if let Ok(text) = std::fs::read_to_string(&sched) {
            s.insert("json_sha256".into(), json!(sha(text.as_bytes())));
        }
        v.insert("schedule".into(), Value::Object(s));
    }
    let _ = std::fs::remove_dir_all(&dir);
    Value::Object(v)
}

/// The first path at which two JSON values differ.
fn first_difference(path: &str, a: &Value, b: &Value) -> Option<String> {
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            for k in x.keys().chain(y.keys()) {
                let p = format!("{path}.{k}");
                match (x.get(k), y.get(k)) {
                    (Some(u), Some(v)) => {
                        if let Some(d) = first_difference(&p, u, v) {
                            return Some(d);
                        }
                    }
                    (u, v) => return Some(format!("{p}: {u:?} vs {v:?}")),
                }
            }
            None
        }
        (Value::Array(x), Value::Array(y)) if x.len() == y.len() => x
            .iter()
            .zip(y)
            .enumerate()
            .find_map(|(i, (u, v))| first_difference(&format!("{path}[{i}]"), u, v)),
        _ if a == b => None,
        _ => Some(format!("{path}: golden {a} vs now {b}")),
    }
}

/// The parts of a manifest a multi-process run must reproduce.
fn multi_process_view(manifest: &Value) -> Value {
    let mut v = manifest.clone();
    if let Some(o) = v.as_object_mut() {
        o.remove("stdout");
        o.remove("stderr");
        o.remove("summary_sha256");
        o.remove("schedule");
        if let Some(Value::Object(a)) = o.get_mut("log").and_then(|l| l.get_mut("attachments")) {
            a.remove("config.json");
        }
    }
    v
}

fn check(case: &Case, mode: Mode) -> Result<(), String> {
    let in_process = mode == Mode::InProcess;
    let file = golden_dir().join(format!("{}.json", case.name));
    let now = outputs(case, mode);
    if recording() && in_process {
        let text = serde_json::to_string_pretty(&now).unwrap() + "\n";
        std::fs::write(&file, text).unwrap();
        return Ok(());
    }
    let golden: Value = serde_json::from_str(
        &std::fs::read_to_string(&file).map_err(|e| format!("{}: {e}", file.display()))?,
    )
    .map_err(|e| format!("{}: {e}", file.display()))?;
    let (golden, now) = if in_process {
        (golden, now)
    } else {
        (multi_process_view(&golden), multi_process_view(&now))
    };
    match first_difference("", &golden, &now) {
        None => Ok(()),
        Some(d) => Err(format!("{} ({}): {d}", case.name, mode.name())),
    }
}

fn check_all(mode: Mode) {
    let failures: Vec<String> = cases()
        .iter()
        .filter_map(|c| check(c, mode).err())
        .collect();
    assert!(
        failures.is_empty(),
        "{} case(s) differ from the golden outputs:\n{}",
        failures.len(),
        failures.join("\n")
    );
}

#[test]
fn in_process_runs_reproduce_the_golden_outputs() {
    check_all(Mode::InProcess);
}

#[test]
fn multi_process_runs_reproduce_the_golden_outputs() {
    if recording() {
        return;
    }
    check_all(Mode::SharedMemory);
}

#[cfg(feature = "zenoh")]
#[test]
fn lock_step_runs_over_zenoh_reproduce_the_golden_outputs() {
    if recording() {
        return;
    }
    check_all(Mode::Zenoh);
}

#[test]
fn every_golden_case_has_a_manifest_and_every_manifest_a_case() {
    let names: Vec<String> = cases().into_iter().map(|c| c.name).collect();
    let mut files: Vec<String> = std::fs::read_dir(golden_dir())
        .unwrap()
        .filter_map(|e| {
            let p = e.unwrap().path();
            let stem = p.file_stem()?.to_string_lossy().into_owned();
            (p.extension()? == "json").then_some(stem)
        })
        .collect();
    files.sort();
    let mut expected = names.clone();
    expected.sort();
    assert_eq!(files, expected);
    assert_eq!(names.len(), 34);
}
