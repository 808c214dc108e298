//! Leftovers of killed runs. A run killed by SIGKILL leaves its shared-memory objects
//! (`/dev/shm/kairos_<token>_…`) and files under iceoryx2's root (`/tmp/iceoryx2/…`).
//! They cannot break a later run — every run has its own prefix — but they take space.
//! [`clean`] removes the resources of every kairos prefix that has no live node (after
//! letting iceoryx2 clean its dead nodes), skipping prefixes touched within `min_age`
//! (a run that is just starting has files before its first node holds its lock).

use crate::ipc::{Ipc, PREFIX_HEAD, RunId};
use iceoryx2::prelude::*;
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::time::{Duration, SystemTime};

/// Where iceoryx2 0.10 keeps a run's resources on Linux.
pub const ROOTS: [&str; 2] = ["/dev/shm", "/tmp/iceoryx2"];

/// What [`clean`] found and did.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct CleanReport {
    /// Prefixes whose resources were removed.
    pub removed_runs: Vec<String>,
    /// Files removed.
    pub removed_files: usize,
    /// Prefixes with a live node (running runs), left alone.
    pub live_runs: Vec<String>,
    /// Prefixes younger than the minimum age, left alone.
    pub young_runs: Vec<String>,
    /// Files that could not be removed, with the reason.
    pub errors: Vec<String>,
}

fn walk(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        match e.file_type() {
            Ok(t) if t.is_dir() => walk(&p, out),
            Ok(_) => out.push(p),
            Err(_) => {}
        }
    }
}

/// The kairos prefix a file belongs to.
fn prefix_of(path: &Path) -> Option<String> {
    let name = path.file_name()?.to_str()?;
    let i = name.find(PREFIX_HEAD)?;
    let rest = &name[i..];
    let end = PREFIX_HEAD.len() + 17;
    let prefix = rest.get(..end)?;
    RunId::from_prefix(prefix).map(|_| prefix.to_owned())
}

/// Live nodes of a run's domain, after removing its dead nodes' resources.
fn live_nodes(run: RunId) -> usize {
    let Ok(cfg) = run.config() else {
        return 0;
    };
    let mut alive = 0;
    let _ = Node::<Ipc>::list(&cfg, |state| {
        match state {
            NodeState::Alive(_) => alive += 1,
            NodeState::Dead(view) => {
                let _ = view.try_remove_stale_resources();
            }
            NodeState::Inaccessible(_) | NodeState::Undefined(_) => alive += 1,
        }
        CallbackProgression::Continue
    });
    alive
}

/// Removes the resources of every kairos run without a live node, except runs whose files
/// changed within `min_age`.
pub fn clean(min_age: Duration) -> CleanReport {
    let mut files = Vec::new();
    for root in ROOTS {
        walk(Path::new(root), &mut files);
    }
    let mut runs: BTreeMap<String, Vec<PathBuf>> = BTreeMap::new();
    for f in files {
        if let Some(p) = prefix_of(&f) {
            runs.entry(p).or_default().push(f);
        }
    }
    let now = SystemTime::now();
    let mut report = CleanReport::default();
    for (prefix, files) in runs {
        let Some(run) = RunId::from_prefix(&prefix) else {
            continue;
        };
        let young = files.iter().any(|f| {
            std::fs::metadata(f)
                .and_then(|m| m.modified())
                .ok()
                .and_then(|m| now.duration_since(m).ok())
                .is_none_or(|age| age < min_age)
        });
        if young {
            report.young_runs.push(prefix);
            continue;
        }
        if live_nodes(run) > 0 {
            report.live_runs.push(prefix);
            continue;
        }
        for f in files {
            match std::fs::remove_file(&f) {
                Ok(()) => report.removed_files += 1,
                Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                Err(e) => report.errors.push(format!("{}: {e}", f.display())),
            }
        }
        report.removed_runs.push(prefix);
    }
    report
}

/// Removes what is left of a finished run (iceoryx2 keeps a small management file per
/// prefix after its last node is gone). Returns the files it could not remove.
pub fn remove_run(run: RunId) -> Vec<String> {
    files_of(run)
        .into_iter()
        .filter_map(|f| match std::fs::remove_file(&f) {
            Ok(()) => None,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => None,
            Err(e) => Some(format!("{}: {e}", f.display())),
        })
        .collect()
}

/// Files of one run still on the machine (tests: a finished run leaves none).
pub fn files_of(run: RunId) -> Vec<PathBuf> {
    let prefix = run.prefix();
    let mut files = Vec::new();
    for root in ROOTS {
        walk(Path::new(root), &mut files);
    }
    files.retain(|f| prefix_of(f).as_deref() == Some(prefix.as_str()));
    files
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn prefixes_are_found_in_iceoryx2_file_names() {
        let run = RunId {
            token: 0xabcdef0123456789,
        };
        let p = run.prefix();
        assert_eq!(
            prefix_of(Path::new(&format!("/dev/shm/{p}abc.service"))),
            Some(p.clone())
        );
        assert_eq!(
            prefix_of(Path::new(&format!(
                "/tmp/iceoryx2/nodes/x/{p}1234.node_monitor"
            ))),
            Some(p)
        );
        assert_eq!(prefix_of(Path::new("/dev/shm/iox2_abc")), None);
        assert_eq!(prefix_of(Path::new("/dev/shm/kairos_short_")), None);
    }
}
