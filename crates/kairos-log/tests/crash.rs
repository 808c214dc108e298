//! A killed run, a truncated file, a dropped writer, a panic: recovery and `Drop`.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use std::collections::BTreeMap;

use common::{ARMS, Written, create, tick, tmp_dir, write_finished};
use kairos_log::{ArmState, LogFile, LogOptions, OpenError, WriteError, recover, topics};

/// Simulates SIGKILL: the writer vanishes without destructors, so the file holds exactly
/// what the last flush handed to the OS. (`wait_written` first: a real kill also loses
/// whatever the writer thread had not reached, which a test cannot pin down.)
#[test]
fn killed_run_recovers_everything_up_to_the_last_flush() {
    let dir = tmp_dir("killed");
    let path = dir.join("run.mcap");
    let mut log = create(&path, &LogOptions::default());
    let mut w = Written::new();
    for k in 0..=1234 {
        tick(&mut log, k, &mut w);
    }
    log.wait_written().unwrap();
    let stats = log.stats();
    let partial = log.partial_path().to_path_buf();
    std::mem::forget(log);

    // Flushes at creation and every half interval: at the first message with t ≥ 0.25,
    // 0.5, 0.75 and 1.0 s.
    assert_eq!(stats.last_flush_t, 1.0);
    assert_eq!(stats.flushes, 5);
    assert!(stats.flushed_messages < stats.messages);
    assert!(!path.exists());
    match LogFile::open(&partial) {
        Err(OpenError::NotFinished { .. }) => {}
        other => panic!("expected NotFinished, got {other:?}"),
    }
    let msg = LogFile::open(&partial).unwrap_err().to_string();
    assert!(
        msg.contains("kairos log recover") && msg.contains("run.mcap.partial"),
        "{msg}"
    );

    let out = dir.join("recovered.mcap");
    let report = recover(&partial, &out).unwrap();
    eprintln!("{}", serde_json::to_string(&report).unwrap());
    assert!(report.lossy);
    assert!(!report.finished);
    assert_eq!(report.messages, stats.flushed_messages);
    assert_eq!(
        report.metadata, 1,
        "`run` survives, `results` never written"
    );
    assert_eq!(report.attachments, 2);
    assert_eq!(report.schemas, 8);
    assert_eq!(report.channels, 11);
    assert_eq!(report.dropped_chunks, 0);

    let rec = LogFile::open(&out).unwrap();
    assert_eq!(rec.metadata("run"), Some(common::run_meta()));
    assert_eq!(rec.metadata("results"), None);
    for a in common::attachments() {
        assert_eq!(rec.attachment(&a.name), Some(a.data));
    }
    // The kept messages are exactly the first `flushed_messages` written, in order.
    let order: Vec<String> = rec.messages().map(|m| m.unwrap().topic).collect();
    assert_eq!(order, w.order[..stats.flushed_messages as usize]);
    let end = rec.info().end_time_ns;
    assert_eq!(end, 1_000_000_000);
    for (arm, name) in ARMS.iter().enumerate() {
        let states: Vec<ArmState> = rec.read_topic(&topics::arm_state(name)).unwrap();
        assert!(states.len() >= 1000);
        assert_eq!(states[..], w.states[arm][..states.len()]);
    }
}

/// A file cut inside its last chunk (the chunk's length says more than there is).
#[test]
fn file_cut_mid_chunk_keeps_the_complete_chunks() {
    let dir = tmp_dir("cut");
    let path = dir.join("run.mcap");
    let w = write_finished(&path, &LogOptions::default(), 1600);
    let full = LogFile::open(&path).unwrap();
    let last = full
        .summary()
        .chunk_indexes
        .iter()
        .max_by_key(|c| c.chunk_start_offset)
        .unwrap()
        .clone();
    let in_last = full
        .summary()
        .stream_chunk(full.data(), &last)
        .unwrap()
        .count() as u64;
    assert!(in_last > 0);
    let total = full.info().messages;
    let cut_at = (last.chunk_start_offset + last.chunk_length / 2) as usize;
    let cut = dir.join("cut.mcap.partial");
    std::fs::write(&cut, &full.data()[..cut_at]).unwrap();

    let out = dir.join("recovered.mcap");
    let report = recover(&cut, &out).unwrap();
    assert!(report.lossy);
    assert_eq!(
        report.dropped_bytes,
        (cut_at as u64) - last.chunk_start_offset
    );
    assert_eq!(report.messages, total - in_last);
    let rec = LogFile::open(&out).unwrap();
    assert_eq!(rec.info().messages, total - in_last);
    let order: Vec<String> = rec.messages().map(|m| m.unwrap().topic).collect();
    assert_eq!(order, w.order[..order.len()]);
    assert_eq!(rec.metadata("run"), Some(common::run_meta()));
}

/// No flush for a long time: closed chunks still reach the file (closing a chunk seeks back
/// to patch its length, which flushes the buffer); the open chunk is lost.
#[test]
fn killed_without_periodic_flush_keeps_a_prefix() {
    let dir = tmp_dir("noflush");
    let path = dir.join("run.mcap");
    let options = LogOptions {
        flush_interval: 1000.0,
        ..LogOptions::default()
    };
    let mut log = create(&path, &options);
    let mut w = Written::new();
    for k in 0..=3300 {
        tick(&mut log, k, &mut w);
    }
    log.wait_written().unwrap();
    let partial = log.partial_path().to_path_buf();
    std::mem::forget(log);
    let out = dir.join("recovered.mcap");
    let report = recover(&partial, &out).unwrap();
    assert!(report.lossy);
    let rec = LogFile::open(&out).unwrap();
    let order: Vec<String> = rec.messages().map(|m| m.unwrap().topic).collect();
    assert_eq!(order.len() as u64, report.messages);
    assert!(
        !order.is_empty() && order.len() < w.order.len(),
        "{}",
        order.len()
    );
    assert_eq!(order, w.order[..order.len()]);
}

#[test]
fn recovering_a_finished_file_copies_everything() {
    let dir = tmp_dir("refinish");
    let path = dir.join("run.mcap");
    write_finished(&path, &LogOptions::default(), 900);
    let out = dir.join("copy.mcap");
    let report = recover(&path, &out).unwrap();
    assert!(!report.lossy && report.finished);
    assert_eq!(report.dropped_bytes, 0);
    assert_eq!(report.metadata, 2);
    let a = LogFile::open(&path).unwrap();
    let b = LogFile::open(&out).unwrap();
    assert_eq!(b.metadata("results"), Some(common::results()));
    let ma: Vec<_> = a.messages().map(Result::unwrap).collect();
    let mb: Vec<_> = b.messages().map(Result::unwrap).collect();
    assert_eq!(ma, mb);
    serde_json::to_string(&report).unwrap();
}

#[test]
fn dropping_without_finish_finishes_with_status_aborted() {
    let dir = tmp_dir("dropped");
    let path = dir.join("run.mcap");
    {
        let mut log = create(&path, &LogOptions::default());
        let mut w = Written::new();
        for k in 0..=300 {
            tick(&mut log, k, &mut w);
        }
    }
    assert!(path.exists());
    assert!(!dir.join("run.mcap.partial").exists());
    let log = LogFile::open(&path).unwrap();
    assert_eq!(
        log.metadata("results"),
        Some(BTreeMap::from([
            ("status".into(), "aborted".into()),
            ("panicking".into(), "false".into()),
        ]))
    );
    assert_eq!(log.info().end_time_ns, 300_000_000);
}

#[test]
fn a_panic_unwinding_through_the_writer_leaves_a_finished_file() {
    let dir = tmp_dir("panicked");
    let path = dir.join("run.mcap");
    let result = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
        let mut log = create(&path, &LogOptions::default());
        let mut w = Written::new();
        for k in 0..=250 {
            tick(&mut log, k, &mut w);
        }
        panic!("controller diverged (test)");
    }));
    assert!(result.is_err());
    let log = LogFile::open(&path).unwrap();
    let results = log.metadata("results").unwrap();
    assert_eq!(results["status"], "aborted");
    assert_eq!(results["panicking"], "true");
    assert_eq!(log.info().end_time_ns, 250_000_000);
}

/// Env var that turns [`child_writes_until_the_file_size_limit`] on (its value: the
/// directory to write in).
const FSIZE_CHILD: &str = "KAIROS_LOG_FSIZE_CHILD";

/// A write error inside the writer thread (here EFBIG: the file-size limit of `ulimit -f`,
/// with SIGXFSZ ignored) reaches the caller: one call returns it, later calls and `finish`
/// say the log stopped, and the `.partial` file stays, recoverable.
#[test]
fn a_writer_thread_error_surfaces_on_the_next_call_and_on_finish() {
    let dir = tmp_dir("fsize");
    let exe = std::env::current_exe().unwrap();
    // 2048 blocks: 1 MiB (dash counts 512-byte blocks) or 2 MiB (bash, 1 KiB).
    let out = std::process::Command::new("sh")
        .arg("-c")
        .arg("trap '' XFSZ; ulimit -f 2048 && exec \"$0\" \"$@\"")
        .arg(&exe)
        .args([
            "--exact",
            "child_writes_until_the_file_size_limit",
            "--nocapture",
            "--test-threads=1",
        ])
        .env(FSIZE_CHILD, &dir)
        .output()
        .unwrap();
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "{stdout}\n{stderr}");
    assert!(stdout.contains("child: done"), "{stdout}\n{stderr}");
    let first = stdout
        .lines()
        .find_map(|l| l.split_once("child: first error: ").map(|(_, e)| e))
        .unwrap_or_else(|| panic!("{stdout}"));
    assert!(
        first.contains("run.mcap.partial") && first.contains("File too large"),
        "{first}"
    );

    let partial = dir.join("run.mcap.partial");
    assert!(partial.exists() && !dir.join("run.mcap").exists());
    let out = dir.join("recovered.mcap");
    let report = recover(&partial, &out).unwrap();
    assert!(report.lossy && report.messages > 0, "{report:?}");
    let rec = LogFile::open(&out).unwrap();
    assert_eq!(rec.metadata("run"), Some(common::run_meta()));
}

/// The child of the test above; does nothing unless [`FSIZE_CHILD`] is set.
#[test]
fn child_writes_until_the_file_size_limit() {
    let Some(dir) = std::env::var_os(FSIZE_CHILD) else {
        return;
    };
    let path = std::path::Path::new(&dir).join("run.mcap");
    let mut log = create(&path, &LogOptions::default());
    let mut first = None;
    // Far more than the limit: ~20 MB of chunks for 100 s at 1 kHz.
    'ticks: for k in 0..100_000 {
        for arm in 0..ARMS.len() {
            let (state, command, tbg, _) = common::arm_records(arm, k);
            for r in [
                log.arm_state(arm, &state),
                log.arm_command(arm, &command),
                log.tbg(arm, &tbg),
            ] {
                if let Err(e) = r {
                    first = Some(e);
                    break 'ticks;
                }
            }
        }
    }
    let first = first.expect("the file-size limit was never hit");
    println!("child: first error: {first}");
    assert!(
        matches!(first.cause(), WriteError::Mcap(_) | WriteError::Io(_)),
        "{first:?}"
    );
    let (state, ..) = common::arm_records(0, 0);
    let again = log.arm_state(0, &state).unwrap_err().to_string();
    assert!(
        again.contains("stopped at an earlier write error"),
        "{again}"
    );
    assert!(log.wait_written().is_err());
    let e = log.finish(&common::results()).unwrap_err().to_string();
    assert!(e.contains("stopped at an earlier write error"), "{e}");
    println!("child: done");
}

/// The compressions of every complete chunk of a file (`""`: none), from its records (a
/// `.partial` file too: the walk stops at the first incomplete record).
fn chunk_compressions(path: &std::path::Path) -> Vec<String> {
    let buf = std::fs::read(path).unwrap();
    let mut out = Vec::new();
    let mut at = 8; // the magic
    while at + 9 <= buf.len() {
        let opcode = buf[at];
        let len = u64::from_le_bytes(buf[at + 1..at + 9].try_into().unwrap()) as usize;
        let Some(body) = buf.get(at + 9..(at + 9).saturating_add(len)) else {
            break;
        };
        if opcode == mcap::records::op::CHUNK
            && let Ok(mcap::records::Record::Chunk { header, .. }) =
                mcap::parse_record(opcode, body)
        {
            out.push(header.compression);
        }
        at += 9 + len;
    }
    out
}

/// zstd, lz4 and none: each writes the same messages, which the reader reads back and
/// recovery keeps after a kill; the chunks say their compression.
#[test]
fn every_compression_reads_back_and_recovers_the_same_messages() {
    use kairos_log::LogCompression;
    let dir = tmp_dir("compressions");
    let mut payloads = Vec::new();
    for c in LogCompression::ALL {
        let options = LogOptions {
            compression: c,
            ..LogOptions::default()
        };
        let path = dir.join(format!("{}.mcap", c.name()));
        let w = write_finished(&path, &options, 700);
        let expected = match c {
            LogCompression::None => "",
            c => c.name(),
        };
        let chunks = chunk_compressions(&path);
        assert!(chunks.len() >= 3, "{chunks:?}");
        assert!(
            chunks.iter().all(|x| x == expected),
            "{}: {chunks:?}",
            c.name()
        );
        let log = LogFile::open(&path).unwrap();
        for (arm, name) in ARMS.iter().enumerate() {
            let states: Vec<ArmState> = log.read_topic(&topics::arm_state(name)).unwrap();
            assert_eq!(states, w.states[arm], "{}", c.name());
        }
        payloads.push(
            log.messages()
                .map(|m| m.unwrap())
                .map(|m| (m.topic, m.sequence, m.log_time, m.data))
                .collect::<Vec<_>>(),
        );

        // Killed mid-run: recovery keeps everything up to the last flush.
        let killed = dir.join(format!("killed-{}.mcap", c.name()));
        let mut log = create(&killed, &options);
        let mut w = Written::new();
        for k in 0..=600 {
            tick(&mut log, k, &mut w);
        }
        log.wait_written().unwrap();
        let stats = log.stats();
        let partial = log.partial_path().to_path_buf();
        std::mem::forget(log);
        assert!(chunk_compressions(&partial).iter().all(|x| x == expected));
        let out = dir.join(format!("recovered-{}.mcap", c.name()));
        let report = recover(&partial, &out).unwrap();
        assert_eq!(report.messages, stats.flushed_messages, "{}", c.name());
        let rec = LogFile::open(&out).unwrap();
        let order: Vec<String> = rec.messages().map(|m| m.unwrap().topic).collect();
        assert_eq!(order, w.order[..stats.flushed_messages as usize]);
    }
    // The messages do not depend on the compression.
    assert!(payloads.windows(2).all(|p| p[0] == p[1]));
}
