//! The log writer's size and speed figures, measured and printed (a measurement, not a
//! test: nothing here can fail but the writer itself): `cargo bench -p kairos-log --bench
//! measure`. Each figure is a ratio's two sides measured in the same run (JSON serialisation
//! alone is the reference of the caller's cost); docs/logs.md quotes them.
#![allow(clippy::expect_used, clippy::unwrap_used)]

#[path = "../tests/common/mod.rs"]
mod common;

use std::path::Path;
use std::time::Instant;

use common::{ARMS, Written, arm_records, create, tick, tmp_dir};
use kairos_log::{
    ArmCommand, ArmState, LogCompression, LogFile, LogOptions, RunLog, SceneInfo, TbgState,
    WriterStats,
};

/// Ticks of the 4-arm runs (5 s at 1 kHz).
const TICKS: u64 = 5000;
/// Arms of the simulator's measured lock-step run.
const N_ARMS: usize = 4;
/// Ticks of the short run that fits the writer queue (128 batches of 10 ticks each), so the
/// caller never waits for the writer thread: the caller's own cost.
const QUEUED_TICKS: u64 = 1000;

type Records = Vec<(ArmState, ArmCommand, TbgState)>;

fn records(ticks: u64) -> Records {
    (0..ticks)
        .flat_map(|k| {
            (0..N_ARMS).map(move |a| {
                let (s, c, t, _) = arm_records(a, k);
                (s, c, t)
            })
        })
        .collect()
}

fn four_arm_log(path: &Path, options: &LogOptions) -> RunLog {
    let names: Vec<String> = (0..N_ARMS).map(|i| format!("arm{i}")).collect();
    RunLog::create(
        path,
        options,
        &common::run_meta(),
        &common::attachments(),
        SceneInfo::default(),
        &names,
    )
    .unwrap()
}

/// Writes state + command + TBG of every arm-tick; returns (seconds in the calls, stats).
fn write_arms(log: &mut RunLog, recs: &Records) -> (f64, WriterStats) {
    let start = Instant::now();
    for (i, (s, c, t)) in recs.iter().enumerate() {
        let arm = i % N_ARMS;
        log.arm_state(arm, s).unwrap();
        log.arm_command(arm, c).unwrap();
        log.tbg(arm, t).unwrap();
    }
    (start.elapsed().as_secs_f64(), log.stats())
}

fn main() {
    let dir = tmp_dir("measure");
    let recs = records(TICKS);
    let queued = records(QUEUED_TICKS);
    let us = 1e6;

    // Reference: what JSON serialisation alone of the same records would cost the caller.
    let mut buf = Vec::with_capacity(1 << 16);
    let start = Instant::now();
    let mut json_bytes = 0;
    for (s, c, t) in &recs {
        buf.clear();
        serde_json::to_writer(&mut buf, s).unwrap();
        serde_json::to_writer(&mut buf, c).unwrap();
        serde_json::to_writer(&mut buf, t).unwrap();
        json_bytes += buf.len();
    }
    let json_secs = start.elapsed().as_secs_f64();
    println!(
        "reference: JSON serialisation alone of state+command+tbg: {:.2} µs/arm-tick, {:.0} B/arm-tick",
        json_secs * us / recs.len() as f64,
        json_bytes as f64 / recs.len() as f64
    );

    let choices = [
        ("zstd-1", LogCompression::Zstd, 1),
        ("zstd-3", LogCompression::Zstd, 0),
        ("lz4", LogCompression::Lz4, 0),
        ("none", LogCompression::None, 0),
    ];
    for (label, compression, compression_level) in choices {
        let options = LogOptions {
            compression,
            compression_level,
            ..LogOptions::default()
        };
        let empty = dir.join(format!("empty4-{label}.mcap"));
        four_arm_log(&empty, &options)
            .finish(&common::results())
            .unwrap();
        let empty_bytes = std::fs::metadata(&empty).unwrap().len();

        // Caller's cost: a run that fits the queue.
        let path = dir.join(format!("queued-{label}.mcap"));
        let mut log = four_arm_log(&path, &options);
        let start = Instant::now();
        let (caller, stats) = write_arms(&mut log, &queued);
        log.wait_written().unwrap();
        let written = start.elapsed().as_secs_f64();
        log.finish(&common::results()).unwrap();
        let n = queued.len() as f64;
        println!(
            "{label}, {N_ARMS} arms, {QUEUED_TICKS} ticks (fits the queue): caller {:.2} µs/arm-tick \
             ({:.2} µs/msg, {:.0} msgs/s); all written after {:.2} µs/arm-tick; {:.0} B CDR payload/arm-tick",
            caller * us / n,
            caller * us / stats.messages as f64,
            stats.messages as f64 / caller,
            written * us / n,
            stats.payload_bytes as f64 / n,
        );

        // End to end: a longer run, the caller waiting whenever the queue is full.
        let path = dir.join(format!("arms4-{label}.mcap"));
        let mut log = four_arm_log(&path, &options);
        let start = Instant::now();
        let (caller, stats) = write_arms(&mut log, &recs);
        log.finish(&common::results()).unwrap();
        let total = start.elapsed().as_secs_f64();
        let n = recs.len() as f64;
        let bytes = std::fs::metadata(&path).unwrap().len() - empty_bytes;
        println!(
            "  {TICKS} ticks: calls returned after {:.2} µs/arm-tick (incl. waiting on a full queue), \
             finished after {:.2} µs/arm-tick = {:.0} msgs/s end to end, {:.0} arm-ticks/s; \
             {:.1} B on disk/arm-tick ({:.1} B/msg)",
            caller * us / n,
            total * us / n,
            stats.messages as f64 / total,
            n / total,
            bytes as f64 / n,
            bytes as f64 / stats.messages as f64,
        );

        // The full synthetic 2-arm run: + clearance and scene at 50 Hz, events.
        let path = dir.join(format!("run-{label}.mcap"));
        let mut log = create(&path, &options);
        let mut w = Written::new();
        let start = Instant::now();
        for k in 0..TICKS {
            tick(&mut log, k, &mut w);
        }
        let calls = start.elapsed().as_secs_f64();
        let full = log.stats();
        log.finish(&common::results()).unwrap();
        let secs = start.elapsed().as_secs_f64();
        let info = LogFile::open(&path).unwrap().info();
        println!(
            "  full synthetic run ({} s sim, {} arms, 1 kHz, scene + clearance 50 Hz): {} msgs, calls {calls:.3} s, \
             finished {secs:.3} s = {:.0} msgs/s incl. building the records, {:.0}x real time; \
             file {} B, {} chunks, compressed/uncompressed {:.3}",
            TICKS as f64 * common::DT,
            ARMS.len(),
            full.messages,
            full.messages as f64 / secs,
            TICKS as f64 * common::DT / secs,
            info.file_bytes,
            info.chunks,
            info.compressed_bytes as f64 / info.uncompressed_bytes as f64,
        );
    }
    let log = LogFile::open(&dir.join("run-none.mcap")).unwrap();
    let size = |topic: &str| log.topic_messages(topic).unwrap()[0].data.len();
    println!(
        "  message sizes: /arm/left/state {} B, /command {} B, /tbg {} B (CDR, 3 joints); /scene {} B (JSON)",
        size("/arm/left/state"),
        size("/arm/left/command"),
        size("/arm/left/tbg"),
        size("/scene"),
    );
}
