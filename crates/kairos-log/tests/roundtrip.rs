//! Write a synthetic 2-arm, 2 s, 1 kHz run and read it back.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;

use common::{ARMS, Written, tmp_dir, write_finished};
use kairos_log::{
    ArmCommand, ArmState, ClearanceRecord, EventRecord, LogFile, LogOptions, ScheduleRecord,
    TbgState, topics,
};
use mcap::records::Record;
use serde_json::Value;

/// Ticks 0..=2000: 2001 per arm channel; scene and clearance at 50 Hz on the grid
/// k / 50 s, k = 0..=100: 101 each.
const LAST_TICK: u64 = 2000;

/// Each test writes its own copy: tests run in parallel.
fn written(test: &str) -> (std::path::PathBuf, Written) {
    let dir = tmp_dir(&format!("roundtrip-{test}"));
    let path = dir.join("run.mcap");
    let w = write_finished(&path, &LogOptions::default(), LAST_TICK);
    (path, w)
}

fn bits(v: &[f64]) -> Vec<u64> {
    v.iter().map(|x| x.to_bits()).collect()
}

#[test]
fn counts_rates_metadata_and_attachments() {
    let (path, w) = written("counts");
    assert!(path.exists());
    assert!(!path.with_extension("mcap.partial").exists());
    let log = LogFile::open(&path).unwrap();
    let info = log.info();
    let count = |topic: &str| {
        info.channels
            .iter()
            .find(|c| c.topic == topic)
            .unwrap_or_else(|| panic!("no channel {topic}"))
            .messages
    };
    for arm in ARMS {
        assert_eq!(count(&topics::arm_state(arm)), 2001);
        assert_eq!(count(&topics::arm_command(arm)), 2001);
        assert_eq!(count(&topics::arm_tbg(arm)), 2001);
    }
    assert_eq!(count(topics::SCENE), 101);
    assert_eq!(count(topics::CLEARANCE), 101);
    assert_eq!(w.scenes, 101);
    assert_eq!(w.clearances.len(), 101);
    assert_eq!(count(topics::SCHEDULE), 1);
    assert_eq!(count(topics::EVENTS), 7);
    assert_eq!(count(topics::LOG), 7);
    assert_eq!(info.messages, 6 * 2001 + 2 * 101 + 1 + 2 * 7);
    assert_eq!(info.messages as usize, w.order.len());

    assert_eq!(info.start_time_ns, 0);
    assert_eq!(info.end_time_ns, 2_000_000_000);
    assert_eq!(info.duration_s, 2.0);
    let rate = |topic: &str| {
        info.channels
            .iter()
            .find(|c| c.topic == topic)
            .map(|c| c.rate_hz)
            .unwrap()
    };
    assert_eq!(rate("/arm/left/state"), 1000.5);
    assert_eq!(rate(topics::SCENE), 50.5);
    assert_eq!(info.compression, "zstd");
    assert!(info.chunks >= 5, "one chunk per 0.5 s flush at least");

    let ch = info
        .channels
        .iter()
        .find(|c| c.topic == "/arm/right/tbg")
        .unwrap();
    assert_eq!(ch.schema, "kairos/msg/TbgState");
    assert_eq!(ch.schema_encoding, "ros2msg");
    assert_eq!(ch.message_encoding, "cdr");
    assert_eq!(
        ch.metadata,
        BTreeMap::from([("arm".into(), "right".into())])
    );
    let scene = info.channels.iter().find(|c| c.topic == "/scene").unwrap();
    assert_eq!(scene.schema, "foxglove.SceneUpdate");
    let flog = info.channels.iter().find(|c| c.topic == "/log").unwrap();
    assert_eq!(flog.schema, "foxglove.Log");

    assert_eq!(log.metadata("run"), Some(common::run_meta()));
    assert_eq!(log.metadata("results"), Some(common::results()));
    assert_eq!(info.metadata.len(), 2);
    for a in common::attachments() {
        assert_eq!(log.attachment(&a.name), Some(a.data.clone()));
        let ai = info.attachments.iter().find(|i| i.name == a.name).unwrap();
        assert_eq!(ai.media_type, a.media_type);
        assert_eq!(ai.size, a.data.len() as u64);
    }
    assert_eq!(log.attachment("nope"), None);
    serde_json::to_string(&info).unwrap();
}

#[test]
fn run_metadata_and_attachments_come_before_the_first_message_results_after_the_last() {
    let (path, _) = written("order");
    let log = LogFile::open(&path).unwrap();
    let mut kinds = Vec::new();
    for rec in mcap::read::ChunkFlattener::new(log.data()).unwrap() {
        match rec.unwrap() {
            Record::Metadata(m) => kinds.push(format!("metadata:{}", m.name)),
            Record::Attachment { header, .. } => kinds.push(format!("attachment:{}", header.name)),
            Record::Message { .. } => kinds.push("message".into()),
            Record::Schema { .. } => kinds.push("schema".into()),
            Record::Channel(_) => kinds.push("channel".into()),
            Record::DataEnd(_) => break,
            _ => {}
        }
    }
    let first = |k: &str| kinds.iter().position(|x| x == k).unwrap();
    let first_message = first("message");
    let last_message = kinds.iter().rposition(|x| x == "message").unwrap();
    assert_eq!(first("metadata:run"), 0, "{:?}", &kinds[..12]);
    assert!(first("attachment:scenario.toml") < first_message);
    assert!(first("attachment:run_config.json") < first_message);
    assert!(kinds.iter().rposition(|x| x == "channel").unwrap() < first_message);
    assert!(first("metadata:results") > last_message);
}

#[test]
fn records_read_back_bit_exact_in_order() {
    let (path, w) = written("records");
    let log = LogFile::open(&path).unwrap();
    for (arm, name) in ARMS.iter().enumerate() {
        let states: Vec<ArmState> = log.read_topic(&topics::arm_state(name)).unwrap();
        assert_eq!(states, w.states[arm]);
        for (a, b) in states.iter().zip(&w.states[arm]) {
            assert_eq!(a.t.to_bits(), b.t.to_bits());
            assert_eq!(bits(&a.q), bits(&b.q));
            assert_eq!(bits(&a.qd), bits(&b.qd));
            assert_eq!(bits(&a.x), bits(&b.x));
            assert_eq!(a.error.map(f64::to_bits), b.error.map(f64::to_bits));
        }
        let commands: Vec<ArmCommand> = log.read_topic(&topics::arm_command(name)).unwrap();
        assert_eq!(commands, w.commands[arm]);
        for (a, b) in commands.iter().zip(&w.commands[arm]) {
            assert_eq!(bits(&a.tau), bits(&b.tau));
        }
        let tbgs: Vec<TbgState> = log.read_topic(&topics::arm_tbg(name)).unwrap();
        assert_eq!(tbgs, w.tbgs[arm]);
        for (a, b) in tbgs.iter().zip(&w.tbgs[arm]) {
            assert_eq!(a.q_subtask.to_bits(), b.q_subtask.to_bits());
            assert_eq!(a.xi.to_bits(), b.xi.to_bits());
        }
        // Log time = round(t · 1e9); sequence counts per channel.
        let raw = log.topic_messages(&topics::arm_state(name)).unwrap();
        for (k, m) in raw.iter().enumerate() {
            assert_eq!(m.sequence, k as u32);
            assert_eq!(m.log_time, (w.states[arm][k].t * 1e9).round() as u64);
            assert_eq!(m.publish_time, m.log_time);
        }
    }
    let clearances: Vec<ClearanceRecord> = log.read_topic(topics::CLEARANCE).unwrap();
    assert_eq!(clearances, w.clearances);
    let ticks: Vec<u64> = clearances.iter().map(|c| c.tick).collect();
    assert_eq!(ticks, (0..=100).map(|k| k * 20).collect::<Vec<_>>());
    let events: Vec<EventRecord> = log.read_topic(topics::EVENTS).unwrap();
    assert_eq!(events, w.events);
    let schedule: Vec<ScheduleRecord> = log.read_topic(topics::SCHEDULE).unwrap();
    assert_eq!(schedule, vec![common::schedule()]);
    assert_eq!(
        schedule[0].figures.predicted_min_clearance.to_bits(),
        common::schedule().figures.predicted_min_clearance.to_bits()
    );

    // File order is call order.
    let order: Vec<String> = log.messages().map(|m| m.unwrap().topic).collect();
    assert_eq!(order, w.order);
    let sorted = log.messages_by_log_time().unwrap();
    assert!(sorted.windows(2).all(|p| p[0].log_time <= p[1].log_time));
    assert!(log.topic_messages("/nope").is_err());
}

#[test]
fn foxglove_messages_carry_required_fields() {
    let (path, w) = written("foxglove");
    let log = LogFile::open(&path).unwrap();
    let logs = log.json_messages(topics::LOG).unwrap();
    assert_eq!(logs.len(), w.events.len());
    for (l, e) in logs.iter().zip(&w.events) {
        for k in ["timestamp", "level", "message", "name", "file", "line"] {
            assert!(l.get(k).is_some(), "foxglove.Log without {k}: {l}");
        }
        assert_eq!(l["level"], e.level.foxglove());
        assert_eq!(l["name"], "kairos");
        let ns = (e.t * 1e9).round() as u64;
        assert_eq!(l["timestamp"]["sec"], ns / 1_000_000_000);
        assert_eq!(l["timestamp"]["nsec"], ns % 1_000_000_000);
    }
    assert_eq!(logs[2]["message"], "arrival arm left task 0: reached goal");

    let scenes = log.json_messages(topics::SCENE).unwrap();
    let last = &scenes[100];
    let ents = last["entities"].as_array().unwrap();
    let ids: Vec<&str> = ents.iter().map(|e| e["id"].as_str().unwrap()).collect();
    assert_eq!(
        ids,
        [
            "arm/left",
            "goals/left",
            "arm/right",
            "goals/right",
            "obstacles"
        ]
    );
    let required = [
        "timestamp",
        "frame_id",
        "id",
        "lifetime",
        "frame_locked",
        "metadata",
        "arrows",
        "cubes",
        "spheres",
        "cylinders",
        "lines",
        "triangles",
        "texts",
        "models",
    ];
    for e in ents {
        for k in required {
            assert!(e.get(k).is_some(), "entity without {k}");
        }
        assert_eq!(e["timestamp"], serde_json::json!({"sec": 2, "nsec": 0}));
        assert_eq!(e["frame_id"], "world");
    }
    assert_eq!(ents[0]["lines"][0]["points"].as_array().unwrap().len(), 4);
    assert_eq!(ents[0]["spheres"].as_array().unwrap().len(), 4);
    assert_eq!(last["deletions"], Value::Array(vec![]));
}

#[test]
fn same_calls_give_a_byte_identical_file() {
    let dir = tmp_dir("determinism");
    let a = dir.join("a.mcap");
    let b = dir.join("b.mcap");
    write_finished(&a, &LogOptions::default(), 700);
    write_finished(&b, &LogOptions::default(), 700);
    assert_eq!(std::fs::read(&a).unwrap(), std::fs::read(&b).unwrap());
}

/// Opt-in: `KAIROS_LOG_PYCHECK=1 cargo test -p kairos-log --test roundtrip python` runs
/// `tests/python/check_log.py` (needs `pip install mcap mcap-ros2-support jsonschema`) on a
/// finished log.
#[test]
fn python_checker_validates_every_message() {
    if std::env::var_os("KAIROS_LOG_PYCHECK").is_none() {
        eprintln!("skipped: set KAIROS_LOG_PYCHECK=1 to run the Python checker");
        return;
    }
    let dir = tmp_dir("pycheck");
    let path = dir.join("run.mcap");
    write_finished(&path, &LogOptions::default(), LAST_TICK);
    let script =
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/check_log.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(&path)
        .args(["--expect-topic", "/scene", "--expect-topic", "/log"])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let report: Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(report["messages"], 6 * 2001 + 2 * 101 + 1 + 2 * 7);
    assert_eq!(report["decoded_cdr"], 6 * 2001);
    assert_eq!(report["reencoded_cdr"], 6 * 2001);
    assert_eq!(report["validated_json"], 2 * 101 + 1 + 2 * 7);
    assert_eq!(report["encodings"]["/arm/left/state"], "cdr");
    assert_eq!(report["schemas"]["/arm/left/state"], "kairos/msg/ArmState");
}
