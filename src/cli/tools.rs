//! The small subcommands: `arm`, `inspect`, `log recover`, `clean`.

use super::Failure;
#[cfg(feature = "multi-process")]
use signal_hook::consts::{SIGINT, SIGTERM};
use std::path::Path;
#[cfg(feature = "multi-process")]
use std::{sync::Arc, sync::atomic::AtomicBool, time::Duration};

/// `kairos arm`: serve one arm for the world that started this process.
#[cfg(feature = "multi-process")]
pub fn arm() -> Result<(), Failure> {
    // Ctrl-C (and `timeout`, systemd, `kill -TERM -PGID`) reach the whole process group;
    // the world stops the arms itself, after its own clean stop. SIGKILL still kills.
    let ignored = Arc::new(AtomicBool::new(false));
    for sig in [SIGINT, SIGTERM] {
        signal_hook::flag::register(sig, Arc::clone(&ignored))
            .map_err(|e| Failure::run(format!("arm: cannot install the signal handler: {e}")))?;
    }
    kairos_sim::multi::serve_arm(std::io::stdin().lock())
        .map_err(|e| Failure::run(format!("arm: {e}")))
}

pub fn recover(input: &Path, output: &Path, force: bool) -> Result<(), Failure> {
    let target = super::paths::check(
        kairos_files::Plan::new()
            .record("OUTPUT", output, force)
            .own_temporary("OUTPUT"),
    )?
    .target("OUTPUT")
    .unwrap_or(output)
    .to_owned();
    let r = kairos_log::recover(input, &target).map_err(|e| {
        if e.is_input_error() {
            Failure::input(e)
        } else {
            Failure::run(e)
        }
    })?;
    outln!(
        "{} -> {}: {} message(s), {} attachment(s), {} metadata record(s){}",
        input.display(),
        output.display(),
        r.messages,
        r.attachments,
        r.metadata,
        if r.lossy { "; lossy:" } else { "" }
    );
    for d in &r.dropped {
        outln!("  dropped {d}");
    }
    if r.dropped_records > 0 {
        outln!(
            "  dropped {} unreadable record(s) outside chunks",
            r.dropped_records
        );
    }
    if r.dropped_bytes > 0 {
        outln!(
            "  dropped an unfinished tail of {} byte(s) (the writer never finished the file)",
            r.dropped_bytes
        );
    } else if !r.finished {
        outln!("  the input has no data-end record: its writer never finished it");
    }
    Ok(())
}

#[cfg(feature = "multi-process")]
pub fn clean(now: bool) -> Result<(), Failure> {
    let min_age = if now {
        Duration::ZERO
    } else {
        Duration::from_secs(10)
    };
    let r = kairos_runtime::clean::clean(min_age);
    outln!(
        "removed {} file(s) of {} dead run(s); {} run(s) alive, {} too recent to judge",
        r.removed_files,
        r.removed_runs.len(),
        r.live_runs.len(),
        r.young_runs.len()
    );
    if r.errors.is_empty() {
        Ok(())
    } else {
        Err(Failure::run(format!(
            "could not remove: {}",
            r.errors.join("; ")
        )))
    }
}

pub fn inspect(path: &Path, json: bool) -> Result<(), Failure> {
    let ins = kairos_sim::runlog::inspect(path).map_err(Failure::input)?;
    if json {
        let text = serde_json::to_string_pretty(&ins)
            .map_err(|e| Failure::run(format!("inspect: {e}")))?;
        outln!("{text}");
        return Ok(());
    }
    out!("{}", kairos_sim::text::inspection(path, &ins));
    Ok(())
}
