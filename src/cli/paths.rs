//! Where outputs go: the default log path, output files with their directories.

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
    while path.exists() || path.with_extension("mcap.partial").exists() {
        path = dir.join(format!("{safe}-{stamp}-{k}.mcap"));
        k += 1;
    }
    path
}

/// Writes an output file, creating its directory if needed.
pub fn write_file(path: &Path, text: &str) -> std::io::Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir)?;
    }
    std::fs::write(path, text)
}
