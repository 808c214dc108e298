//! Writes the MCAP seeds of `fuzz/seeds/mcap_*`: small logs shaped like kairos's (a JSON
//! topic with a JSON schema, a CDR topic with a kairos schema name, metadata, attachments),
//! uncompressed and zstd-chunked, unchunked, each also cut at 2/3, and a crashed writer's
//! file. Small and mostly uncompressed on purpose: byte mutation gets nowhere inside zstd.
//!
//! `cargo run --example mcap_seeds -- DIR` (declared in the root manifest, to build with the
//! workspace's dependencies).
#![allow(clippy::unwrap_used, clippy::expect_used)]

use std::borrow::Cow;
use std::collections::BTreeMap;
use std::io::Cursor;
use std::path::Path;

use mcap::records::{MessageHeader, Metadata};
use mcap::{Attachment, Compression, WriteOptions};

fn log(opts: WriteOptions, finish: bool) -> Vec<u8> {
    let mut w = opts.create(Cursor::new(Vec::new())).unwrap();
    w.write_metadata(&Metadata {
        name: "run".into(),
        metadata: BTreeMap::from([("seed".into(), "1".into()), ("dt".into(), "0.001".into())]),
    })
    .unwrap();
    w.attach(&Attachment {
        log_time: 0,
        create_time: 0,
        name: "scenario.toml".into(),
        media_type: "application/toml".into(),
        data: Cow::Borrowed(b"name = \"seed\"\ndt = 0.001\n"),
    })
    .unwrap();
    let schema = br#"{"type":"object","properties":{"t":{"type":"number"}}}"#;
    let json = w.add_schema("kairos.Event", "jsonschema", schema).unwrap();
    let events = w
        .add_channel(json, "/events", "json", &BTreeMap::new())
        .unwrap();
    let cdr = w
        .add_schema(
            kairos_log::schemas::ARM_STATE_NAME,
            "ros2msg",
            b"float64 t\nuint64 tick\n",
        )
        .unwrap();
    let state = w
        .add_channel(cdr, "/arm/a/state", "cdr", &BTreeMap::new())
        .unwrap();
    for k in 0..40u32 {
        let t = u64::from(k) * 1_000_000;
        let mut body = vec![0, 1, 0, 0];
        body.extend_from_slice(&(f64::from(k) * 1e-3).to_le_bytes());
        body.extend_from_slice(&u64::from(k).to_le_bytes());
        let header = |channel_id| MessageHeader {
            channel_id,
            sequence: k,
            log_time: t,
            publish_time: t,
        };
        w.write_to_known_channel(&header(state), &body).unwrap();
        if k % 8 == 0 {
            let text = format!("{{\"t\":{}}}", f64::from(k) * 1e-3);
            w.write_to_known_channel(&header(events), text.as_bytes())
                .unwrap();
        }
        if k == 20 {
            w.flush().unwrap();
        }
    }
    if finish {
        w.finish().unwrap();
        return w.into_inner().into_inner();
    }
    // A crashed writer: whatever reached the sink, no summary, no footer.
    w.flush().unwrap();
    w.into_inner().into_inner()
}

fn main() {
    let dir = std::env::args().nth(1).expect("usage: mcap_seeds DIR");
    let dir = Path::new(&dir);
    std::fs::create_dir_all(dir).unwrap();
    let small = || {
        WriteOptions::new()
            .compression_threads(0)
            .chunk_size(Some(2048))
    };
    let files = [
        ("plain", log(small().compression(None), true)),
        (
            "zstd",
            log(small().compression(Some(Compression::Zstd)), true),
        ),
        ("unchunked", log(small().use_chunks(false), true)),
    ];
    for (name, bytes) in &files {
        std::fs::write(dir.join(format!("{name}.mcap")), bytes).unwrap();
        let cut = bytes.len() * 2 / 3;
        std::fs::write(dir.join(format!("{name}-cut.mcap")), &bytes[..cut]).unwrap();
    }
    let partial = log(small().compression(None), false);
    std::fs::write(dir.join("crashed-partial.mcap"), partial).unwrap();
}
