//! Size and speed figures, printed, never asserted (`--nocapture` to see them).
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use std::time::Instant;

use common::{ARMS, Written, arm_records, create, tick, tmp_dir};
use kairos_log::{LogFile, LogOptions};

const LAST_TICK: u64 = 4999;

#[test]
fn print_bytes_per_arm_tick_and_write_rate() {
    let dir = tmp_dir("measure");
    let arm_ticks = (LAST_TICK + 1) * ARMS.len() as u64;
    for level in [0, 1] {
        let options = LogOptions {
            compression_level: level,
            ..LogOptions::default()
        };
        // A log with no messages: the fixed part (metadata, attachments, schemas twice, summary).
        let empty = dir.join(format!("empty-{level}.mcap"));
        create(&empty, &options).finish(&common::results()).unwrap();
        let empty_bytes = std::fs::metadata(&empty).unwrap().len();

        // Only state + command + TBG: their exact cost on disk.
        let arms_only = dir.join(format!("arms-{level}.mcap"));
        let records: Vec<_> = (0..=LAST_TICK)
            .flat_map(|k| (0..ARMS.len()).map(move |a| (a, arm_records(a, k))))
            .collect();
        let mut log = create(&arms_only, &options);
        let start = Instant::now();
        for (arm, (state, command, tbg, _)) in &records {
            log.arm_state(*arm, state).unwrap();
            log.arm_command(*arm, command).unwrap();
            log.tbg(*arm, tbg).unwrap();
        }
        let stats = log.stats();
        log.finish(&common::results()).unwrap();
        let arm_secs = start.elapsed().as_secs_f64();
        let arm_bytes = std::fs::metadata(&arms_only).unwrap().len() - empty_bytes;

        // The full synthetic run: + clearance and scene at 50 Hz, events.
        let path = dir.join(format!("run-{level}.mcap"));
        let mut log = create(&path, &options);
        let mut w = Written::new();
        let start = Instant::now();
        for k in 0..=LAST_TICK {
            tick(&mut log, k, &mut w);
        }
        let full = log.stats();
        log.finish(&common::results()).unwrap();
        let secs = start.elapsed().as_secs_f64();
        let info = LogFile::open(&path).unwrap().info();

        println!(
            "zstd level {level}: state+command+tbg only: {} msgs in {arm_secs:.3} s = {:.0} msgs/s \
             (serialise + write + finish); {:.1} B payload/arm-tick, {:.1} B on disk/arm-tick \
             ({:.1} B/msg on disk)",
            stats.messages,
            stats.messages as f64 / arm_secs,
            stats.payload_bytes as f64 / arm_ticks as f64,
            arm_bytes as f64 / arm_ticks as f64,
            arm_bytes as f64 / stats.messages as f64,
        );
        println!(
            "  full run ({} s sim, 2 arms, 1 kHz, scene + clearance 50 Hz): {} msgs in {secs:.3} s \
             = {:.0} msgs/s incl. building the records, {:.0}x real time; file {} B ({} B fixed), \
             {} chunks, chunks compressed/uncompressed {:.3}",
            (LAST_TICK + 1) as f64 * common::DT,
            full.messages,
            full.messages as f64 / secs,
            (LAST_TICK + 1) as f64 * common::DT / secs,
            info.file_bytes,
            empty_bytes,
            info.chunks,
            info.compressed_bytes as f64 / info.uncompressed_bytes as f64,
        );
    }
    let scene = LogFile::open(&dir.join("run-0.mcap"))
        .unwrap()
        .topic_messages("/scene")
        .unwrap();
    println!(
        "  /scene message: {} B (2 arms x 4 joints, 2 obstacles)",
        scene[0].data.len()
    );
}
