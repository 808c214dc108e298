//! The CDR topics: bit-exact round trips of awkward numbers for arms of 2..=8 joints, the
//! JSON form `read_topic` gives, and the checks that keep every CDR record decodable.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;
use std::path::Path;

use common::tmp_dir;
use kairos_log::{
    ArmCommand, ArmState, LogFile, LogOptions, OpenError, RunLog, SceneInfo, TbgState, WriteError,
    schemas, topics,
};

/// Finite values that text formats and careless binary code get wrong.
const AWKWARD: [f64; 14] = [
    0.0,
    -0.0,
    f64::from_bits(1),                     // smallest subnormal, 5e-324
    -f64::from_bits(1),                    // negative subnormal
    f64::from_bits(0x000f_ffff_ffff_ffff), // largest subnormal
    f64::MIN_POSITIVE,
    1e308,
    -1e308,
    f64::MAX,
    f64::MIN,
    f64::EPSILON,
    std::f64::consts::PI,
    1.0 / 3.0,
    -123_456_789.012_345_68,
];

fn v(i: usize) -> f64 {
    AWKWARD[i % AWKWARD.len()]
}

/// Arm `a` has `2 + a` joints: 7 arms cover 2..=8.
const ARMS: usize = 7;
const TICKS: u64 = 40;

fn names() -> Vec<String> {
    (0..ARMS).map(|a| format!("j{}", a + 2)).collect()
}

fn records(a: usize, k: u64) -> (ArmState, ArmCommand, TbgState) {
    let n = a + 2;
    let i = (k as usize) * 3 + a;
    // Non-decreasing times, the first two both at log time 0; one far in the future.
    let t = match k {
        0 => 0.0,
        1 => 5e-324,
        k if k == TICKS - 1 => 1e9,
        k => k as f64 * 1e-3,
    };
    let tick = if k == TICKS - 1 { u64::MAX } else { k };
    let state = ArmState {
        t,
        tick,
        q: (0..n).map(|j| v(i + j)).collect(),
        qd: (0..n).map(|j| v(i + 2 * j + 1)).collect(),
        x: [v(i + 3), v(i + 4)],
        xd: [v(i + 5), -v(i + 6)],
        goal: (!k.is_multiple_of(3)).then(|| [v(i + 7), v(i + 8)]),
        error: match k % 3 {
            0 => None,
            1 => Some(-0.0),
            _ => Some(v(i + 9).abs()),
        },
    };
    let command = ArmCommand {
        t,
        tick,
        tau: (0..n).map(|j| -v(i + j + 10)).collect(),
    };
    let tbg = TbgState {
        t,
        tick,
        task: match k % 4 {
            0 => None,
            1 => Some(0),
            2 => Some(i64::MAX as u64),
            _ => Some(k),
        },
        phase: ["", "move", "hold", "ζ-phase ✓"][(k % 4) as usize].into(),
        xi: v(i + 1),
        s: v(i + 2),
        a: v(i + 3),
        zeta: v(i + 4),
        q_subtask: v(i + 5),
    };
    (state, command, tbg)
}

fn state_bits(s: &ArmState) -> Vec<u64> {
    let mut b = vec![s.t.to_bits(), s.tick];
    b.extend(s.q.iter().map(|x| x.to_bits()));
    b.push(u64::MAX); // separator: q and qd lengths count
    b.extend(s.qd.iter().map(|x| x.to_bits()));
    b.extend(s.x.iter().chain(&s.xd).map(|x| x.to_bits()));
    b.extend(s.goal.iter().flatten().map(|x| x.to_bits()));
    b.push(s.goal.is_some() as u64);
    b.extend(s.error.map(f64::to_bits));
    b.push(s.error.is_some() as u64);
    b
}

fn command_bits(c: &ArmCommand) -> Vec<u64> {
    let mut b = vec![c.t.to_bits(), c.tick];
    b.extend(c.tau.iter().map(|x| x.to_bits()));
    b
}

fn tbg_bits(r: &TbgState) -> (Vec<u64>, Option<u64>, String) {
    let b = [r.t, r.xi, r.s, r.a, r.zeta, r.q_subtask]
        .iter()
        .map(|x| x.to_bits())
        .chain([r.tick])
        .collect();
    (b, r.task, r.phase.clone())
}

fn create(path: &Path) -> RunLog {
    RunLog::create(
        path,
        &LogOptions::default(),
        &common::run_meta(),
        &[],
        SceneInfo::default(),
        &names(),
    )
    .unwrap()
}

fn write(path: &Path) {
    let mut log = create(path);
    for k in 0..TICKS {
        for a in 0..ARMS {
            let (s, c, t) = records(a, k);
            log.arm_state(a, &s).unwrap();
            log.arm_command(a, &c).unwrap();
            log.tbg(a, &t).unwrap();
        }
    }
    log.finish(&common::results()).unwrap();
}

#[test]
fn decoding_cdr_gives_bit_exact_records_for_awkward_values_and_2_to_8_joints() {
    let dir = tmp_dir("cdr-exact");
    let path = dir.join("run.mcap");
    write(&path);
    let log = LogFile::open(&path).unwrap();
    for (a, name) in names().iter().enumerate() {
        let want: Vec<_> = (0..TICKS).map(|k| records(a, k)).collect();
        let states: Vec<ArmState> = log.read_topic(&topics::arm_state(name)).unwrap();
        let commands: Vec<ArmCommand> = log.read_topic(&topics::arm_command(name)).unwrap();
        let tbgs: Vec<TbgState> = log.read_topic(&topics::arm_tbg(name)).unwrap();
        assert_eq!(states.len(), TICKS as usize);
        for (k, (s, c, t)) in want.iter().enumerate() {
            assert_eq!(states[k].q.len(), a + 2);
            assert_eq!(state_bits(&states[k]), state_bits(s), "{name} state {k}");
            assert_eq!(
                command_bits(&commands[k]),
                command_bits(c),
                "{name} command {k}"
            );
            assert_eq!(tbg_bits(&tbgs[k]), tbg_bits(t), "{name} tbg {k}");
        }
        let raw = log.topic_messages(&topics::arm_state(name)).unwrap();
        assert_eq!(raw[1].log_time, 0, "t = 5e-324 s rounds to 0 ns");
        assert_eq!(raw[TICKS as usize - 1].log_time, 1_000_000_000_000_000_000);
        assert_eq!(raw[0].data[..4], [0, 1, 0, 0], "CDR_LE header");
        // Header + t, tick, 2 counts (+ padding), 2n joints, x, xd, goal, error.
        assert_eq!(raw[0].data.len(), 4 + 16 + 16 + 16 * (a + 2) + 56);
    }
    let info = log.info();
    let ch = info
        .channels
        .iter()
        .find(|c| c.topic == "/arm/j5/state")
        .unwrap();
    assert_eq!(
        (
            ch.schema.as_str(),
            ch.schema_encoding.as_str(),
            ch.message_encoding.as_str()
        ),
        ("kairos/msg/ArmState", "ros2msg", "cdr")
    );
}

#[test]
fn json_form_of_cdr_records_matches_their_serde_form() {
    let dir = tmp_dir("cdr-json");
    let path = dir.join("run.mcap");
    write(&path);
    let log = LogFile::open(&path).unwrap();
    let tbg = log.json_messages(&topics::arm_tbg("j3")).unwrap();
    let want: Vec<serde_json::Value> = (0..TICKS)
        .map(|k| serde_json::to_value(records(1, k).2).unwrap())
        .collect();
    assert_eq!(tbg, want);
    assert!(tbg[1].get("Q").is_some() && tbg[0].get("task").is_none());
    let states = log.json_messages(&topics::arm_state("j2")).unwrap();
    assert!(states[0].get("goal").is_none() && states[0].get("error").is_none());
    assert_eq!(
        states[1]["error"].as_f64().unwrap().to_bits(),
        (-0.0f64).to_bits()
    );
    // A JSON topic still reads as before; the wrong type for a CDR topic names the message.
    let e = log
        .read_topic::<ArmCommand>(&topics::arm_state("j2"))
        .unwrap_err();
    assert!(matches!(e, OpenError::Decode { index: 0, .. }), "{e:?}");
}

#[test]
fn cdr_records_must_fit_their_arm_and_the_encoding() {
    let dir = tmp_dir("cdr-refused");
    let path = dir.join("run.mcap");
    let mut log = create(&path);
    let (s, c, t) = records(0, 5);
    let refused = |r: Result<(), WriteError>, words: &str| match r {
        Err(e @ WriteError::InvalidRecord { .. }) => {
            assert!(e.to_string().contains(words), "{e}");
        }
        other => panic!("expected InvalidRecord with {words:?}, got {other:?}"),
    };
    let mut short_qd = s.clone();
    short_qd.qd.pop();
    refused(log.arm_state(0, &short_qd), "qd has 1 entries, q has 2");
    log.arm_state(0, &s).unwrap();
    let mut three = s.clone();
    three.q.push(0.0);
    three.qd.push(0.0);
    refused(
        log.arm_state(0, &three),
        "q has 3 entries, the arm has 2 joints",
    );
    let mut tau = c.clone();
    tau.tau.push(1.0);
    refused(log.arm_command(0, &tau), "tau has 3 entries");
    log.arm_command(0, &c).unwrap();
    // The first command fixes an arm's joint count too.
    log.arm_command(1, &records(1, 5).1).unwrap();
    refused(log.arm_state(1, &s), "the arm has 3 joints");
    let huge = TbgState {
        task: Some(u64::MAX),
        ..t.clone()
    };
    refused(log.tbg(0, &huge), "task");
    let nul = TbgState {
        phase: "mo\0ve".into(),
        ..t.clone()
    };
    refused(log.tbg(0, &nul), "NUL");
    let mut nan = s.clone();
    nan.goal = Some([f64::NAN, 0.0]);
    assert!(matches!(
        log.arm_state(0, &nan),
        Err(WriteError::NonFinite { ref field, .. }) if field == "goal[0]"
    ));
    log.tbg(0, &t).unwrap();
    let p = log.finish(&BTreeMap::new()).unwrap();
    assert_eq!(LogFile::open(&p).unwrap().info().messages, 4);
}

#[test]
fn ros2msg_schemas_name_the_fields_of_the_json_form_in_order() {
    // Field names of each `.msg` text, comments stripped.
    let fields = |text: &str| -> Vec<String> {
        text.lines()
            .map(|l| l.split('#').next().unwrap().trim())
            .filter(|l| !l.is_empty())
            .map(|l| l.split_whitespace().nth(1).unwrap().to_string())
            .collect()
    };
    let (s, c, mut t) = records(1, 1);
    t.task = Some(1);
    let keys = |v: serde_json::Value| -> Vec<String> {
        let mut k: Vec<String> = v.as_object().unwrap().keys().cloned().collect();
        k.sort();
        k
    };
    let sorted = |mut v: Vec<String>| {
        v.sort();
        v
    };
    assert_eq!(
        sorted(fields(schemas::ARM_STATE)),
        keys(serde_json::to_value(&s).unwrap())
    );
    assert_eq!(
        sorted(fields(schemas::ARM_COMMAND)),
        keys(serde_json::to_value(&c).unwrap())
    );
    let tbg_fields: Vec<String> = fields(schemas::TBG_STATE)
        .into_iter()
        .map(|f| if f == "q_subtask" { "Q".into() } else { f })
        .collect();
    assert_eq!(sorted(tbg_fields), keys(serde_json::to_value(&t).unwrap()));
    for (name, text) in schemas::ROS2MSG {
        assert!(name.starts_with("kairos/msg/"), "{name}");
        for f in fields(text) {
            assert!(
                f.chars()
                    .all(|c| c.is_ascii_lowercase() || c.is_ascii_digit() || c == '_'),
                "{name}: ROS 2 field names are lower case: {f}"
            );
        }
    }
}

/// Opt-in: `KAIROS_LOG_PYCHECK=1 cargo test -p kairos-log --test cdr python` decodes this
/// file with `mcap-ros2-support` and re-encodes every CDR message (`tests/python/check_log.py`).
#[test]
fn python_decodes_and_reencodes_awkward_values() {
    if std::env::var_os("KAIROS_LOG_PYCHECK").is_none() {
        eprintln!("skipped: set KAIROS_LOG_PYCHECK=1 to run the Python checker");
        return;
    }
    let dir = tmp_dir("cdr-pycheck");
    let path = dir.join("run.mcap");
    write(&path);
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../tests/python/check_log.py");
    let out = std::process::Command::new("python3")
        .arg(&script)
        .arg(&path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}\n{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    let report: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let n = 3 * ARMS as u64 * TICKS;
    assert_eq!(report["decoded_cdr"], n);
    assert_eq!(report["reencoded_cdr"], n);
}
