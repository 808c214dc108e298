//! Where outputs go and how they are written: the default log path; every command's
//! outputs planned and checked together before any work (`kairos_files::Plan`: overlap,
//! kind of file, writability, free space — a refusal is bad input, exit 2), each written
//! whole (`.partial`, synced, renamed) with its failure named by path and errno (exit 1).

use super::Failure;
use kairos_files::{Checked, Plan};
use std::path::{Path, PathBuf};

/// `runs/<scenario>-<UTC time>.mcap` (`$KAIROS_RUNS_DIR` instead of `runs` if set), not
/// overwriting an existing log.
pub fn default_log_path(scenario: &str) -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    let (days, rem) = ((secs / 86_400) as i64, secs % 86_400);
    // Civil date from days since 1970-01-01 (Howard Hinnant's algorithm).
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    let stamp = format!(
        "{y:04}{m:02}{d:02}T{:02}{:02}{:02}Z",
        rem / 3600,
        rem / 60 % 60,
        rem % 60
    );
    let safe = kairos_scenario::file_safe(scenario);
    let dir =
        std::env::var_os("KAIROS_RUNS_DIR").map_or_else(|| PathBuf::from("runs"), PathBuf::from);
    let mut path = dir.join(format!("{safe}-{stamp}.mcap"));
    let mut k = 1;
    while path.exists() || kairos_files::partial_path(&path).exists() {
        path = dir.join(format!("{safe}-{stamp}-{k}.mcap"));
        k += 1;
    }
    path
}

/// Checks a command's outputs before it does anything; what the check resolved (a
/// symlink written through to its target) is said on stderr.
pub fn check(plan: &Plan) -> Result<Checked, Failure> {
    let checked = plan.check().map_err(Failure::input)?;
    for n in &checked.notes {
        errln!("kairos: {n}");
    }
    Ok(checked)
}

/// Checks one output file alone; returns where it is written.
pub fn check_file(flag: &str, path: &Path) -> Result<PathBuf, Failure> {
    let checked = check(Plan::new().file(flag, path))?;
    Ok(checked.target(flag).unwrap_or(path).to_owned())
}

/// Writes an output file whole (creating its directory if needed); `what` names it in
/// the failure (`summary: o/s.json: cannot write: No space left on device (ENOSPC, …)`).
pub fn write_file(what: &str, path: &Path, text: &str) -> Result<(), Failure> {
    kairos_files::write_atomic(path, text.as_bytes())
        .map(|_| ())
        .map_err(|e| Failure::run(format!("{what}: {e}")))
}
