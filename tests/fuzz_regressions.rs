//! The fuzz targets' committed seeds and regression inputs (`fuzz/seeds/<target>/`,
//! `fuzz/regressions/<target>/`) replayed through the same bodies the fuzzers run
//! (`fuzz/src/bodies.rs`), so a plain `cargo test --workspace` catches a regression without
//! cargo-fuzz. The MCAP inputs also go through the file API and the CLI: `inspect` and
//! `log recover` refuse each damaged file with exit 2 and one located line, or succeed.

mod common;

#[path = "../fuzz/src/bodies.rs"]
mod bodies;

use std::path::{Path, PathBuf};

fn inputs(target: &str) -> Vec<PathBuf> {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("fuzz");
    let mut files = Vec::new();
    for kind in ["seeds", "regressions"] {
        if let Ok(dir) = std::fs::read_dir(root.join(kind).join(target)) {
            files.extend(dir.filter_map(Result::ok).map(|e| e.path()));
        }
    }
    files.sort();
    assert!(!files.is_empty(), "no inputs for {target}");
    files
}

fn replay(target: &str, body: fn(&[u8])) {
    for f in inputs(target) {
        let bytes = std::fs::read(&f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        body(&bytes);
    }
}

#[test]
fn scenario_loader_survives_its_fuzz_inputs() {
    replay("scenario_parse", bodies::scenario_parse);
}

#[test]
fn sweep_loader_survives_its_fuzz_inputs() {
    replay("sweep_parse", bodies::sweep_parse);
}

#[test]
fn log_reader_survives_its_fuzz_inputs() {
    replay("mcap_open", bodies::mcap_open);
}

#[test]
fn log_recovery_survives_its_fuzz_inputs() {
    replay("mcap_recover", bodies::mcap_recover);
}

/// Defects A–I (`fuzz/regressions/mcap_*/`), through the files API and the command line:
/// each is refused with exit 2 and a one-line error naming the file (a corrupt one located
/// at a byte offset), or read cleanly; none crashes.
#[test]
fn inspect_and_recover_refuse_damaged_logs_with_exit_2() {
    let dir = common::scratch("fuzz-regressions-cli");
    for f in inputs("mcap_open")
        .into_iter()
        .filter(|f| f.to_string_lossy().contains("regressions"))
    {
        let name = f.file_name().map(|n| n.to_string_lossy().into_owned());
        let name = name.unwrap_or_default();
        let opened = kairos_log::LogFile::open(&f);
        if let Err(e) = &opened {
            assert!(!e.to_string().contains('\n'), "{name}: {e}");
        }
        let out = dir.join(format!("out-{name}"));
        let recovered = kairos_log::recover(&f, &out);
        if recovered.is_ok() {
            kairos_log::LogFile::open(&out)
                .unwrap_or_else(|e| panic!("{name}: recover wrote an unreadable log: {e}"));
        }
        let (code, _, err) = common::kairos_texts(&["inspect", f.to_str().unwrap_or_default()]);
        assert!(code == 2 || code == 0, "{name}: inspect exit {code}: {err}");
        if code == 2 {
            assert_eq!(err.trim().lines().count(), 1, "{name}: {err}");
            assert!(
                err.contains(f.to_str().unwrap_or_default()),
                "{name}: {err}"
            );
        }
        if opened.is_err() {
            assert_eq!(code, 2, "{name}: inspect accepted what the reader refuses");
        }
        if matches!(opened, Err(kairos_log::OpenError::Corrupt { .. })) {
            assert!(err.contains("corrupt MCAP at byte "), "{name}: {err}");
        }
        let out2 = dir.join(format!("cli-{name}"));
        let (code, _, err) = common::kairos_texts(&[
            "log",
            "recover",
            f.to_str().unwrap_or_default(),
            out2.to_str().unwrap_or_default(),
        ]);
        assert!(code == 2 || code == 0, "{name}: recover exit {code}: {err}");
        assert_eq!(code == 0, recovered.is_ok(), "{name}: {err}");
    }
}
