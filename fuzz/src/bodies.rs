//! What each fuzz target does with one input, and the invariants it checks: never a panic,
//! every refusal a non-empty one-line error, a corrupt log located inside the file, and
//! every log `recover` writes readable again. Shared (by `#[path]`) between the fuzz crate
//! and the workspace test `tests/fuzz_regressions.rs`, which replays the committed seeds and
//! regressions under a plain `cargo test`.

use std::fmt::Display;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

use kairos_log::{LogFile, OpenError, recover_bytes};
use kairos_scenario::Scenario;
use kairos_sweep::Sweep;

/// At most this many variants of a sweep are expanded and parsed per input.
const MAX_VARIANTS: u64 = 16;
/// At most this many generated cells per sweep input (each is a scheduled scenario).
const MAX_CELLS: i64 = 8;

/// Panics unless `e` is a refusal a user can read: one non-empty line.
fn one_line(what: &str, e: &impl Display) {
    let msg = e.to_string();
    assert!(!msg.trim().is_empty(), "{what}: empty error message");
    assert!(!msg.contains('\n'), "{what}: multi-line error: {msg}");
}

/// Panics unless a log error is one line and, when it locates damage, inside the file.
fn log_error(what: &str, e: &OpenError, len: usize) {
    one_line(what, e);
    if let OpenError::Corrupt { offset, .. } = e {
        assert!(*offset <= len as u64, "{what}: located past the end: {e}");
    }
}

/// `scenario_parse`: the scenario loader (TOML, then validation), then what a run computes
/// from a valid scenario before its first tick.
pub fn scenario_parse(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    match Scenario::parse(Path::new("fuzz.toml"), text.to_string()) {
        Ok(s) => {
            let _ = s.ticks();
            for arm in &s.arms {
                let _ = arm.timed_tasks();
                if let Err(e) = arm.arm_controller() {
                    one_line("arm_controller", &e);
                }
            }
        }
        Err(e) => one_line("Scenario::parse", &e),
    }
}

/// A scratch directory laid out like `scenarios/`, so a sweep's relative `base` paths
/// (`../paper/case1.toml`, `../cell/crossing.toml`) resolve to real scenarios.
fn sweep_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| {
        let shm = Path::new("/dev/shm");
        let root = if shm.is_dir() {
            shm.to_path_buf()
        } else {
            std::env::temp_dir()
        };
        // One tree for every fuzzer process (fork mode starts many): files are written only
        // when missing or different, so concurrent processes never see a half-written base.
        let dir = root.join("kairos-fuzz-sweep");
        let files: [(&str, &str); 5] = [
            (
                "paper/case1.toml",
                include_str!("../../scenarios/paper/case1.toml"),
            ),
            (
                "paper/case2.toml",
                include_str!("../../scenarios/paper/case2.toml"),
            ),
            (
                "paper/case3.toml",
                include_str!("../../scenarios/paper/case3.toml"),
            ),
            (
                "cell/crossing.toml",
                include_str!("../../scenarios/cell/crossing.toml"),
            ),
            (
                "cell/handover.toml",
                include_str!("../../scenarios/cell/handover.toml"),
            ),
        ];
        for (name, text) in files {
            let path = dir.join(name);
            if let Some(parent) = path.parent() {
                let _ = std::fs::create_dir_all(parent);
            }
            if std::fs::read_to_string(&path).ok().as_deref() != Some(text) {
                let tmp = path.with_extension(format!("{}.tmp", std::process::id()));
                let _ = std::fs::write(&tmp, text);
                let _ = std::fs::rename(&tmp, &path);
            }
        }
        let _ = std::fs::create_dir_all(dir.join("sweeps"));
        dir
    })
}

/// Whether the harness skips a sweep input: one naming paths outside the scratch tree's
/// scenarios (special files such as `/dev/zero` are the scenario loader's own bound, not the
/// sweep file's), or generating more cells than an input should cost.
fn skip_sweep(text: &str) -> bool {
    if ["/dev", "/proc", "/sys", "fd/"]
        .iter()
        .any(|p| text.contains(p))
    {
        return true;
    }
    let Ok(top) = toml::from_str::<toml::Table>(text) else {
        return false;
    };
    top.get("cells")
        .and_then(|c| c.get("count"))
        .and_then(toml::Value::as_integer)
        .is_some_and(|n| n > MAX_CELLS)
}

/// `sweep_parse`: the sweep-file loader (bases, axes, cells, draws), then the first
/// variants expanded into scenario text and parsed, as `kairos sweep` does.
pub fn sweep_parse(data: &[u8]) {
    let Ok(text) = std::str::from_utf8(data) else {
        return;
    };
    if skip_sweep(text) {
        return;
    }
    let thread = format!("{:?}", std::thread::current().id()).replace(['(', ')'], "");
    let path = sweep_dir()
        .join("sweeps")
        .join(format!("fuzz-{}-{thread}.toml", std::process::id()));
    if std::fs::write(&path, text).is_err() {
        return;
    }
    let sweep = Sweep::load(&path);
    let _ = std::fs::remove_file(&path);
    let sweep = match sweep {
        Ok(s) => s,
        Err(e) => return one_line("Sweep::load", &e),
    };
    for index in 0..sweep.variants().min(MAX_VARIANTS) {
        let v = sweep.variant(index);
        match sweep.text(&v) {
            Ok(text) => {
                if let Err(e) = Scenario::parse(Path::new("variant.toml"), text) {
                    one_line("variant", &e);
                }
            }
            Err(e) => one_line("Sweep::text", &e),
        }
    }
}

/// Everything a reader of an open log can ask, each answer checked.
fn read_everything(what: &str, log: &LogFile, len: usize) {
    let info = log.info();
    for m in log.messages() {
        if let Err(e) = m {
            log_error(what, &e, len);
        }
    }
    if let Err(e) = log.messages_by_log_time() {
        log_error(what, &e, len);
    }
    for topic in log.topics() {
        if let Err(e) = log.topic_messages(&topic) {
            log_error(what, &e, len);
        }
        if let Err(e) = log.json_messages(&topic) {
            log_error(what, &e, len);
        }
    }
    for name in info.metadata.keys() {
        let _ = log.metadata(name);
    }
    for a in &info.attachments {
        let _ = log.attachment(&a.name);
    }
}

/// `mcap_open`: the log reader on a file in memory, then every accessor.
pub fn mcap_open(data: &[u8]) {
    match LogFile::from_bytes(Path::new("fuzz.mcap"), data.to_vec()) {
        Ok(log) => read_everything("open", &log, data.len()),
        Err(e) => log_error("LogFile::from_bytes", &e, data.len()),
    }
}

/// `mcap_recover`: recovery in memory; whatever it writes must open, hold the messages it
/// reports, and read through.
pub fn mcap_recover(data: &[u8]) {
    match recover_bytes(Path::new("fuzz.mcap"), data) {
        Ok((out, report)) => {
            let len = out.len();
            let log = match LogFile::from_bytes(Path::new("recovered.mcap"), out) {
                Ok(log) => log,
                Err(e) => panic!("recover wrote a log that does not open: {e}"),
            };
            assert_eq!(
                log.info().messages,
                report.messages,
                "the recovered log does not hold the messages recover reports"
            );
            read_everything("recovered", &log, len);
        }
        Err(e) => one_line("recover_bytes", &e),
    }
}
