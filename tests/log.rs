//! Run logs end to end: written by `kairos run`, read back by the Rust reader (the physics
//! recomputed from the log equals the run's summary) and by the reference Python reader
//! (every message against its schema), crash safety, determinism, bad inputs.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{kairos_texts, shipped};
#[cfg(feature = "multi-process")]
use kairos_log::ArmState;
use kairos_log::LogFile;
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;
#[cfg(feature = "multi-process")]
use std::{process::Stdio, time::Duration};

/// `kairos log recover INPUT OUTPUT`.
fn recover_cli(input: &Path, output: &Path) -> (i32, String, String) {
    kairos_texts(&[
        "log",
        "recover",
        input.to_str().unwrap(),
        output.to_str().unwrap(),
    ])
}

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// `python3 tests/python/check_log.py …`: the reference reader (installed by `.ci/run`).
fn python_check(log: &Path, extra: &[&str]) -> Value {
    let script = common::root().join("tests/python/check_log.py");
    let out = Command::new("python3")
        .arg(script)
        .arg(log)
        .args(extra)
        .output()
        .expect("python3 (with `pip install mcap mcap-ros2-support jsonschema`, see .ci/run)");
    assert!(
        out.status.success(),
        "python reader refused {}: {}",
        log.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

fn run_logged(dir: &Path, scenario: &str, extra: &[&str]) -> (PathBuf, PathBuf) {
    let log = dir.join("run.mcap");
    let summary = dir.join("summary.json");
    let mut args = vec![
        "run",
        scenario,
        "--log",
        log.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
    ];
    args.extend_from_slice(extra);
    let (code, _, err) = kairos_texts(&args);
    assert_eq!(code, 0, "{err}");
    (log, summary)
}

#[test]
fn a_log_read_back_recomputes_the_runs_own_summary() {
    let dir = common::scratch("log-roundtrip");
    let (log, summary) = run_logged(&dir, &shipped("cell/four-arms.toml"), &[]);
    let run = json(&summary);
    let file = LogFile::open(&log).unwrap();
    let physics = kairos_sim::runlog::recompute(&file).unwrap();
    let ours = serde_json::to_value(&physics).unwrap();
    assert_eq!(ours["arms"], run["arms"], "per-arm and per-task figures");
    assert_eq!(ours["clearance"], run["clearance"], "clearances");
    assert_eq!(ours["ticks"], run["ticks"]);
    // The CLI says so too.
    let (code, out, err) = kairos_texts(&["inspect", log.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let ins: Value = serde_json::from_str(&out).unwrap();
    assert_eq!(ins["matches_run_summary"], true);
    let channels = ins["info"]["channels"].as_array().unwrap();
    let count = |topic: &str| {
        channels
            .iter()
            .find(|c| c["topic"] == topic)
            .map(|c| c["messages"].as_u64().unwrap())
    };
    let ticks = run["ticks"].as_u64().unwrap();
    for arm in ["a1", "a2", "a3", "a4"] {
        for kind in ["state", "command", "tbg"] {
            assert_eq!(
                count(&format!("/arm/{arm}/{kind}")),
                Some(ticks + 1),
                "{arm} {kind}"
            );
        }
    }
    // 50 Hz over 6.16 s of simulated time, both ends included.
    assert_eq!(count("/scene"), Some(309));
    assert_eq!(count("/clearance"), Some(309));
    assert_eq!(count("/schedule"), Some(1));
    // 12 task starts + 12 arrivals, each on /events and /log.
    assert_eq!(count("/events"), Some(24));
    assert_eq!(count("/log"), Some(24));
    // Records written first / last.
    let run_meta = file.metadata("run").unwrap();
    assert_eq!(run_meta["scenario"], "four-arms");
    // A run is multi-process (lock-step) unless this build has no multi-process runtime.
    let mode = if cfg!(feature = "multi-process") {
        "lock-step"
    } else {
        "in-process"
    };
    assert_eq!(run_meta["mode"], mode);
    assert_eq!(file.metadata("results").unwrap()["status"], "completed");
    let scenario = file.attachment("four-arms.toml").unwrap();
    assert_eq!(
        scenario,
        std::fs::read(shipped("cell/four-arms.toml")).unwrap()
    );
    assert!(file.attachment("config.json").is_some());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_disturbed_runs_log_recomputes_its_re_timed_summary_and_logs_each_re_timing() {
    let dir = common::scratch("log-retime");
    for rel in ["cell/handover-late.toml", "cell/four-arms-pause.toml"] {
        // a log is never replaced: each run its own directory
        let each = dir.join(rel.replace('/', "-"));
        let (log, summary) = run_logged(&each, &shipped(rel), &["--in-process"]);
        let run = json(&summary);
        let file = LogFile::open(&log).unwrap();
        let ours = serde_json::to_value(kairos_sim::runlog::recompute(&file).unwrap()).unwrap();
        assert_eq!(
            ours["arms"], run["arms"],
            "{rel}: per-task figures at the new timing"
        );
        // one retime event per re-timing, and /schedule once more after each
        let events = file.json_messages("/events").unwrap();
        let retimes = events.iter().filter(|e| e["kind"] == "retime").count();
        let count = run["retimes"].as_array().unwrap().len();
        assert_eq!(retimes, count, "{rel}");
        assert_eq!(
            file.json_messages("/schedule").unwrap().len(),
            1 + count,
            "{rel}"
        );
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn the_python_reader_validates_every_message_and_reads_the_records() {
    let dir = common::scratch("log-python");
    let (log, _) = run_logged(&dir, &shipped("cell/handover.toml"), &[]);
    let report = python_check(&log, &[]);
    let channels = report["channels"].as_object().unwrap();
    for topic in [
        "/arm/left/state",
        "/arm/right/tbg",
        "/scene",
        "/log",
        "/events",
        "/schedule",
        "/clearance",
    ] {
        assert!(
            channels.get(topic).and_then(Value::as_u64).unwrap_or(0) > 0,
            "{topic}: {report}"
        );
    }
    assert_eq!(report["metadata"]["run"]["scenario"], "handover");
    assert!(report["metadata"]["results"]["summary"].is_string());
    let attachments: Vec<&str> = report["attachments"]
        .as_array()
        .unwrap()
        .iter()
        .map(|a| a.as_str().unwrap())
        .collect();
    assert!(attachments.contains(&"handover.toml") && attachments.contains(&"config.json"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[cfg(feature = "multi-process")]
fn multi_process_and_in_process_logs_hold_identical_messages() {
    let dir = common::scratch("log-ident");
    let s = shipped("cell/handover.toml");
    let mp = dir.join("mp.mcap");
    let ip = dir.join("ip.mcap");
    let (c, _, e) = kairos_texts(&["run", &s, "--log", mp.to_str().unwrap()]);
    assert_eq!(c, 0, "{e}");
    let (c, _, e) = kairos_texts(&["run", &s, "--in-process", "--log", ip.to_str().unwrap()]);
    assert_eq!(c, 0, "{e}");
    let (a, b) = (LogFile::open(&mp).unwrap(), LogFile::open(&ip).unwrap());
    let msgs = |f: &LogFile| -> Vec<(String, u64, Vec<u8>)> {
        f.messages()
            .map(|m| {
                let m = m.unwrap();
                (m.topic, m.log_time, m.data)
            })
            .collect()
    };
    let (ma, mb) = (msgs(&a), msgs(&b));
    assert!(ma.len() > 20_000);
    assert_eq!(ma.len(), mb.len());
    assert!(ma == mb, "the logs' messages differ");
    assert_eq!(a.metadata("run").unwrap()["mode"], "lock-step");
    assert_eq!(b.metadata("run").unwrap()["mode"], "in-process");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn every_log_compression_is_read_by_inspect_recover_and_python() {
    let dir = common::scratch("log-compression");
    let s = shipped("cell/handover.toml");
    let mut all = Vec::new();
    for c in ["zstd", "lz4", "none"] {
        let sub = dir.join(c);
        let (log, _) = run_logged(&sub, &s, &["--in-process", "--log-compression", c]);
        // `inspect` recomputes the run's own figures from the log.
        let (code, out, err) = kairos_texts(&["inspect", log.to_str().unwrap(), "--json"]);
        assert_eq!(code, 0, "{c}: {err}");
        let ins: Value = serde_json::from_str(&out).unwrap();
        assert_eq!(ins["matches_run_summary"], true, "{c}: {out}");
        // `log recover` reads it (a finished file: everything kept).
        let copy = sub.join("recovered.mcap");
        let (code, out, err) = recover_cli(&log, &copy);
        assert_eq!(code, 0, "{c}: {out}{err}");
        let file = LogFile::open(&log).unwrap();
        let n = file.info().messages;
        assert!(out.contains(&format!(": {n} message(s)")), "{c}: {out}");
        // The reference reader decodes and validates every message.
        let report = python_check(&log, &[]);
        assert_eq!(report["messages"].as_u64(), Some(n), "{c}: {report}");
        all.push(
            file.messages()
                .map(|m| m.unwrap())
                .map(|m| (m.topic, m.log_time, m.data))
                .collect::<Vec<_>>(),
        );
    }
    assert!(
        all.windows(2).all(|w| w[0] == w[1]),
        "messages depend on the compression"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// A long real-time run: (child, log path).
#[cfg(feature = "multi-process")]
fn start_long(dir: &Path) -> (std::process::Child, PathBuf) {
    let text = std::fs::read_to_string(shipped("cell/handover.toml")).unwrap();
    let text = text.replacen("dt = 0.001", "dt = 0.001\nduration = 600.0", 1);
    assert!(text.contains("duration = 600.0"));
    let scenario = dir.join("long.toml");
    std::fs::write(&scenario, text).unwrap();
    let log = dir.join("long.mcap");
    let child = common::cli()
        .command()
        .args([
            "run",
            scenario.to_str().unwrap(),
            "--realtime",
            "--log",
            log.to_str().unwrap(),
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    (child, log)
}

#[cfg(feature = "multi-process")]
fn partial(log: &Path) -> PathBuf {
    let mut p = log.as_os_str().to_owned();
    p.push(".partial");
    PathBuf::from(p)
}

/// Waits until the run has flushed at least `bytes` of log.
#[cfg(feature = "multi-process")]
fn wait_for_log(log: &Path, bytes: u64) {
    let p = partial(log);
    for _ in 0..6000 {
        if std::fs::metadata(&p).map(|m| m.len()).unwrap_or(0) >= bytes {
            return;
        }
        std::thread::sleep(Duration::from_millis(10));
    }
    panic!("{} never grew to {bytes} bytes", p.display());
}

#[test]
#[cfg(feature = "multi-process")]
fn a_killed_run_leaves_a_partial_log_that_recovers_up_to_the_last_flush() {
    let dir = common::scratch("log-crash");
    let (mut child, log) = start_long(&dir);
    // Several flushes (every 0.5 s of simulated time) are on disk.
    wait_for_log(&log, 400_000);
    child.kill().unwrap(); // SIGKILL
    let _ = child.wait();
    assert!(
        !log.exists(),
        "a killed run must not leave a finished-looking file"
    );
    let part = partial(&log);
    assert!(part.exists());
    // The partial file is not a valid indexed file: inspect refuses it and says why.
    let (code, _, err) = kairos_texts(&["inspect", part.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("recover"), "{err}");
    let fixed = dir.join("fixed.mcap");
    let (code, out, err) = recover_cli(&part, &fixed);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("lossy"), "{out}");
    let file = LogFile::open(&fixed).unwrap();
    assert!(
        file.metadata("run").is_some(),
        "run metadata is written first"
    );
    assert!(file.attachment("config.json").is_some());
    assert!(
        file.metadata("results").is_none(),
        "results die with the run"
    );
    // Everything up to the last flush: a contiguous prefix of ticks, the same on every arm
    // channel, at least one flush interval long.
    let states: Vec<ArmState> = file.read_topic("/arm/left/state").unwrap();
    assert!(states.len() >= 500, "{} ticks", states.len());
    for (k, s) in states.iter().enumerate() {
        assert_eq!(s.tick, k as u64);
    }
    let right: Vec<ArmState> = file.read_topic("/arm/right/state").unwrap();
    // The flush falls between two messages of one tick at most.
    assert!(
        right.len().abs_diff(states.len()) <= 1,
        "{} vs {}",
        right.len(),
        states.len()
    );
    for (k, s) in right.iter().enumerate() {
        assert_eq!(s.tick, k as u64);
    }
    let report = python_check(&fixed, &[]);
    assert!(report["messages"].as_u64().unwrap() > 1000);
    // `inspect` recomputes the physics of the complete ticks of a recovered log.
    let (code, out, err) = kairos_texts(&["inspect", fixed.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let ins: Value = serde_json::from_str(&out).unwrap();
    let complete = ins["physics"]["ticks"].as_u64().unwrap();
    assert!(
        complete + 1 >= states.len().min(right.len()) as u64,
        "{}",
        ins["physics"]
    );
    assert_eq!(
        ins["matches_run_summary"],
        Value::Null,
        "no summary in a crashed log"
    );
    // Recovering again refuses to overwrite its input and writes nothing on bad input.
    let (code, _, _) = recover_cli(&fixed, &fixed);
    assert_eq!(code, 2);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
#[cfg(feature = "multi-process")]
fn sigterm_finishes_a_valid_log() {
    let dir = common::scratch("log-term");
    let (child, log) = start_long(&dir);
    wait_for_log(&log, 200_000);
    let ok = Command::new("kill")
        .arg("-TERM")
        .arg(child.id().to_string())
        .status()
        .unwrap();
    assert!(ok.success());
    let out = child.wait_with_output().unwrap();
    assert_eq!(
        out.status.code(),
        Some(143),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert!(!partial(&log).exists());
    let file = LogFile::open(&log).unwrap();
    assert_eq!(file.metadata("results").unwrap()["status"], "interrupted");
    let events = file.json_messages("/events").unwrap();
    assert!(events.iter().any(|e| e["kind"] == "stop"), "{events:?}");
    let report = python_check(&log, &[]);
    assert!(report["messages"].as_u64().unwrap() > 1000);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_logs_are_refused_with_exit_2_and_nothing_written() {
    let dir = common::scratch("log-bad");
    let text = dir.join("text.mcap");
    std::fs::write(&text, "not an mcap file at all\n").unwrap();
    let empty = dir.join("empty.mcap");
    std::fs::write(&empty, "").unwrap();
    let (log, _) = run_logged(&dir, &shipped("paper/case1.toml"), &[]);
    let header = dir.join("header.mcap");
    std::fs::write(&header, &std::fs::read(&log).unwrap()[..5]).unwrap();
    let directory = dir.join("a-directory");
    std::fs::create_dir_all(&directory).unwrap();
    let missing = dir.join("missing.mcap");
    let fifo = dir.join("fifo.mcap");
    let made = Command::new("mkfifo").arg(&fifo).status().unwrap();
    assert!(made.success());
    let zero = PathBuf::from("/dev/zero");
    for bad in [&text, &empty, &header, &directory, &missing, &fifo, &zero] {
        let (code, _, err) = kairos_texts(&["inspect", bad.to_str().unwrap()]);
        assert_eq!(code, 2, "inspect {}: {err}", bad.display());
        assert!(
            err.contains(bad.to_str().unwrap()),
            "the error names the file: {err}"
        );
        if bad == &fifo || bad == &zero {
            assert!(err.contains("not a regular file"), "{err}");
        }
        let out = dir.join("out.mcap");
        let (code, _, err) = recover_cli(bad, &out);
        assert_eq!(code, 2, "recover {}: {err}", bad.display());
        if bad == &fifo || bad == &zero {
            assert!(err.contains("not a regular file"), "{err}");
        }
        assert!(
            !out.exists(),
            "recover wrote {} from {}",
            out.display(),
            bad.display()
        );
    }
    // Bad log options are refused before the run, as bad input.
    let (code, _, err) = kairos_texts(&["run", &shipped("paper/case1.toml"), "--log-flush", "0"]);
    assert_eq!(code, 2, "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// An output path that cannot be written is refused before any work (exit 2), naming it.
#[test]
fn recover_refuses_an_output_that_cannot_be_written() {
    let dir = common::scratch("log-recover-out");
    let (log, _) = run_logged(&dir, &shipped("paper/case1.toml"), &[]);
    // A regular file as the output's parent: no directory can be made there, even by root
    // (tests may run as root, which a read-only directory would not stop).
    let file = dir.join("a-file");
    std::fs::write(&file, "").unwrap();
    let out = file.join("out.mcap");
    let (code, _, err) = recover_cli(&log, &out);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!(
            "{} is a regular file, not a directory",
            file.display()
        )),
        "names the path: {err}"
    );
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

/// A flipped byte in a chunk in the middle of a finished log: `log recover` keeps every other
/// chunk and names the one it dropped (offset, log-time range, message count); `inspect`
/// summarises the recovered log, naming the gap in simulated time.
#[test]
fn a_log_with_a_damaged_middle_chunk_recovers_naming_the_gap() {
    let dir = common::scratch("log-mid-chunk");
    let (log, _) = run_logged(&dir, &shipped("paper/case1.toml"), &[]);
    let file = LogFile::open(&log).unwrap();
    let mut chunks = file.summary().chunk_indexes.clone();
    chunks.sort_by_key(|c| c.chunk_start_offset);
    assert!(chunks.len() >= 5, "{} chunks", chunks.len());
    let mid = chunks[chunks.len() / 2].clone();
    let held = file
        .summary()
        .stream_chunk(file.data(), &mid)
        .unwrap()
        .count() as u64;
    let total = file.info().messages;
    let mut bytes = file.data().to_vec();
    let at = (mid.chunk_start_offset + mid.chunk_length / 2) as usize;
    bytes[at] ^= 0x5a;
    let damaged = dir.join("damaged.mcap");
    std::fs::write(&damaged, &bytes).unwrap();
    // The reader refuses it, locating the damaged chunk.
    let (code, _, err) = kairos_texts(&["inspect", damaged.to_str().unwrap()]);
    assert_eq!(code, 2, "{err}");
    let here = format!("corrupt MCAP at byte {}", mid.chunk_start_offset);
    assert!(err.contains(&here), "{err}");

    let fixed = dir.join("fixed.mcap");
    let (code, out, err) = recover_cli(&damaged, &fixed);
    assert_eq!(code, 0, "{err}");
    let ns = |t: u64| t as f64 * 1e-9;
    let named = format!(
        "dropped chunk at byte {}, log time {:.3}..{:.3} s, {held} message(s)",
        mid.chunk_start_offset,
        ns(mid.message_start_time),
        ns(mid.message_end_time)
    );
    assert!(out.contains("lossy"), "{out}");
    assert!(out.contains(&named), "{out}\nexpected: {named}");
    assert_eq!(out.matches("dropped chunk").count(), 1, "{out}");
    assert!(!out.contains("unfinished tail"), "{out}");
    let recovered = LogFile::open(&fixed).unwrap();
    assert_eq!(recovered.info().messages, total - held);
    let note = recovered.metadata(kairos_log::RECOVERY_METADATA).unwrap();
    assert_eq!(note["dropped_chunks"], "1");
    assert!(
        note["dropped"].contains(&named["dropped ".len()..]),
        "{note:?}"
    );

    let (code, out, err) = kairos_texts(&["inspect", fixed.to_str().unwrap(), "--json"]);
    assert_eq!(code, 0, "{err}");
    let ins: Value = serde_json::from_str(&out).unwrap();
    let gaps = ins["physics"]["gaps"].as_array().unwrap();
    assert_eq!(gaps.len(), 1, "{gaps:?}");
    // The missing ticks lie inside the dropped chunk's time range (dt = 1 ms, ticks at k dt;
    // a tick's records may straddle a chunk boundary, so allow one tick either side).
    let dt = 1e-3;
    let (from, to) = (
        gaps[0]["from_s"].as_f64().unwrap(),
        gaps[0]["to_s"].as_f64().unwrap(),
    );
    assert!(from >= ns(mid.message_start_time) - dt - 1e-9, "{from}");
    assert!(to <= ns(mid.message_end_time) + dt + 1e-9, "{to}");
    assert!(to > from, "{from}..{to}");
    assert_eq!(ins["physics"]["truncated"], false);
    let (code, out, err) = kairos_texts(&["inspect", fixed.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("GAPS"), "{out}");
    assert!(out.contains(&format!("({from:.3}..{to:.3} s)")), "{out}");
    let _ = std::fs::remove_dir_all(&dir);
}
