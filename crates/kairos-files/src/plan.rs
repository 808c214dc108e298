//! A command's outputs, planned and checked together before any work is done.

use crate::atomic::{in_use, partial_path};
use crate::space::available;
use std::collections::BTreeMap;
use std::fs;
use std::io;
use std::os::unix::fs::{FileTypeExt, MetadataExt};
use std::path::{Component, Path, PathBuf};

/// What an output is.
#[derive(Debug, Clone)]
enum Kind {
    /// One file.
    File,
    /// A directory and the files it will hold (by name).
    Dir(Vec<String>),
    /// A directory that is only read, whose files (by name) no output may take.
    Kept(Vec<String>),
}

#[derive(Debug, Clone)]
struct Item {
    /// The flag that named it (`--summary`), for messages.
    flag: String,
    path: PathBuf,
    kind: Kind,
    /// A record of a run (a log): an existing file is not replaced unless `force`.
    record: bool,
    force: bool,
    /// A lower bound of the bytes it needs.
    need: u64,
    /// Written through `<path>.partial` (else through a temporary of its own).
    via_partial: bool,
}

/// The outputs of one command; [`Plan::check`] refuses any that cannot be written.
#[derive(Debug, Clone, Default)]
pub struct Plan {
    items: Vec<Item>,
}

/// Why the outputs cannot be written (bad paths: nothing has been done yet).
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Refusal(pub String);

impl std::fmt::Display for Refusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

impl std::error::Error for Refusal {}

/// The checked outputs: where each is written (a symlink's target instead of the link).
#[derive(Debug, Clone, Default)]
pub struct Checked {
    targets: BTreeMap<String, PathBuf>,
    /// What the check decided that a user should know (a symlink resolved).
    pub notes: Vec<String>,
}

impl Checked {
    /// Where the output named by `flag` is written.
    pub fn target(&self, flag: &str) -> Option<&Path> {
        self.targets.get(flag).map(PathBuf::as_path)
    }
}

impl Plan {
    /// An empty plan.
    pub fn new() -> Self {
        Self::default()
    }

    fn push(&mut self, flag: &str, path: &Path, kind: Kind, record: bool, force: bool) {
        self.items.push(Item {
            flag: flag.to_owned(),
            path: path.to_owned(),
            kind,
            record,
            force,
            need: 0,
            via_partial: true,
        });
    }

    /// A file (replaced whole if it exists).
    pub fn file(&mut self, flag: &str, path: &Path) -> &mut Self {
        self.push(flag, path, Kind::File, false, false);
        self
    }

    /// A record of a run (a log): an existing file at `path` is refused unless `force`.
    pub fn record(&mut self, flag: &str, path: &Path, force: bool) -> &mut Self {
        self.push(flag, path, Kind::File, true, force);
        self
    }

    /// A directory and the names of the files it will hold (each replaced whole).
    pub fn dir(&mut self, flag: &str, path: &Path, names: Vec<String>) -> &mut Self {
        self.push(flag, path, Kind::Dir(names), false, false);
        self
    }

    /// A directory the command only reads (a sweep's, for its report): no output may take
    /// one of its files `names`; nothing else is checked (it need not be writable).
    pub fn keep(&mut self, flag: &str, path: &Path, names: Vec<String>) -> &mut Self {
        self.push(flag, path, Kind::Kept(names), false, false);
        self
    }

    /// The output named `flag` is written through a temporary file of its own, not
    /// `<path>.partial` (a log recovered from that very `.partial`).
    pub fn own_temporary(&mut self, flag: &str) -> &mut Self {
        if let Some(i) = self.items.iter_mut().find(|i| i.flag == flag) {
            i.via_partial = false;
        }
        self
    }

    /// The output named `flag` needs at least `bytes` (checked against the free space).
    pub fn need(&mut self, flag: &str, bytes: u64) -> &mut Self {
        if let Some(i) = self.items.iter_mut().find(|i| i.flag == flag) {
            i.need = i.need.saturating_add(bytes);
        }
        self
    }

    /// Checks every output; the first that cannot be written is refused, naming its flag,
    /// its path and why. Nothing is created.
    ///
    /// # Errors
    /// A [`Refusal`] of the first output that cannot be written: two outputs that overlap
    /// (equal paths, one the other's `.partial`, one inside the other), a directory or a
    /// special file where a file goes, a symlink among a directory output's files, a
    /// finished log not to be replaced (no `--force`), a live or stale `.partial`, a
    /// directory that cannot be created or written (read-only, no permission), or too
    /// little free space for what the output [needs](Plan::need).
    pub fn check(&self) -> Result<Checked, Refusal> {
        let cwd = std::env::current_dir().unwrap_or_default();
        let mut checked = Checked::default();
        // every file written (with its .partial), and every output directory
        let mut names: Vec<Name> = Vec::new();
        let mut probed: BTreeMap<PathBuf, ()> = BTreeMap::new();
        let mut need: BTreeMap<u64, (u64, PathBuf, Vec<String>)> = BTreeMap::new();
        for (k, item) in self.items.iter().enumerate() {
            let shown = item.path.display();
            let at = |why: String| Refusal(format!("{} {shown}: {why}", item.flag));
            if let Kind::Kept(list) = &item.kind {
                for n in list {
                    let abs = normalize(&cwd.join(item.path.join(n)));
                    names.push(Name::file(abs, k, item.path.join(n)));
                }
                continue;
            }
            let target = resolve_link(&item.path).map_err(at)?;
            if target != item.path {
                checked.notes.push(format!(
                    "{} {shown} is a symlink: writing its target {}",
                    item.flag,
                    target.display()
                ));
            }
            let full = normalize(&cwd.join(&target));
            let files: Vec<PathBuf> = match &item.kind {
                Kind::File => {
                    file_kind_ok(&target, item.record && !item.force).map_err(at)?;
                    vec![target.clone()]
                }
                Kind::Dir(list) | Kind::Kept(list) => {
                    match fs::metadata(&target) {
                        Ok(m) if !m.is_dir() => {
                            return Err(at(format!(
                                "is {}, not a directory",
                                kind_words(&m.file_type())
                            )));
                        }
                        _ => {}
                    }
                    names.push(Name::dir(full.clone(), k, target.clone()));
                    let mut v = Vec::new();
                    for n in list {
                        let f = target.join(n);
                        let bad = |why: String| {
                            Refusal(format!("{} {shown}: {}: {why}", item.flag, f.display()))
                        };
                        // a directory's files are written where they are: a link among
                        // them is refused, not followed
                        if fs::symlink_metadata(&f).is_ok_and(|m| m.file_type().is_symlink()) {
                            return Err(bad(
                                "is a symlink: the files of a directory output are not written through links (remove it)".into(),
                            ));
                        }
                        file_kind_ok(&f, false).map_err(bad)?;
                        v.push(f);
                    }
                    v
                }
            };
            for f in &files {
                let abs = normalize(&cwd.join(f));
                if item.via_partial {
                    let p = partial_path(f);
                    check_partial(&p, item.record).map_err(|why| {
                        Refusal(format!("{} {shown}: {}: {why}", item.flag, p.display()))
                    })?;
                    names.push(Name::file(
                        partial_path(&abs),
                        k,
                        PathBuf::from(format!("{} (its .partial)", f.display())),
                    ));
                }
                names.push(Name::file(abs, k, f.clone()));
            }
            // the directory it goes in: the nearest existing ancestor must be a writable
            // directory (the rest is created)
            let start = match item.kind {
                Kind::File => full.parent().map(Path::to_path_buf).unwrap_or_default(),
                Kind::Dir(_) | Kind::Kept(_) => full.clone(),
            };
            let ancestor = existing_ancestor(&start).map_err(at)?;
            if probed.insert(ancestor.clone(), ()).is_none() {
                probe(&ancestor).map_err(|e| {
                    at(format!(
                        "cannot write in {}: {}",
                        ancestor.display(),
                        crate::errno::describe(&e)
                    ))
                })?;
            }
            if item.need > 0
                && let Ok(m) = fs::metadata(&ancestor)
            {
                let e = need
                    .entry(m.dev())
                    .or_insert_with(|| (0, ancestor.clone(), Vec::new()));
                e.0 = e.0.saturating_add(item.need);
                e.2.push(item.flag.clone());
            }
            checked.targets.insert(item.flag.clone(), target);
        }
        overlaps(&self.items, &mut names)?;
        for (bytes, dir, flags) in need.values() {
            if let Some(free) = available(dir)
                && free < *bytes
            {
                return Err(Refusal(format!(
                    "{}: {} has {free} byte(s) free, and these outputs need at least {bytes}",
                    flags.join(", "),
                    dir.display()
                )));
            }
        }
        Ok(checked)
    }
}

/// `path`, or the file the symlink it is points to (through a chain of links): written
/// there, never replacing the link. A link whose target's directory does not exist is
/// refused.
fn resolve_link(path: &Path) -> Result<PathBuf, String> {
    let mut p = path.to_owned();
    for _ in 0..40 {
        match fs::symlink_metadata(&p) {
            Ok(m) if m.file_type().is_symlink() => {
                let to = fs::read_link(&p).map_err(|e| crate::errno::describe(&e))?;
                let dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
                p = dir.join(&to);
                let target_dir = p.parent().map(Path::to_path_buf).unwrap_or_default();
                let dir_ok = target_dir.as_os_str().is_empty() || target_dir.is_dir();
                if !dir_ok {
                    return Err(format!(
                        "is a symlink to {}, whose directory does not exist: give the target itself",
                        to.display()
                    ));
                }
            }
            _ => return Ok(p),
        }
    }
    Err("is a symlink in a loop of symlinks (ELOOP)".into())
}

/// What kind of file it is, in words (`a FIFO`, `a character device`, …).
pub fn kind_words(t: &fs::FileType) -> &'static str {
    if t.is_file() {
        "a regular file"
    } else if t.is_dir() {
        "a directory"
    } else if t.is_fifo() {
        "a FIFO"
    } else if t.is_char_device() {
        "a character device"
    } else if t.is_block_device() {
        "a block device"
    } else if t.is_socket() {
        "a socket"
    } else if t.is_symlink() {
        "a symlink"
    } else {
        "a special file"
    }
}

/// A file output must be absent or a regular file (a record: absent).
fn file_kind_ok(path: &Path, keep_existing: bool) -> Result<(), String> {
    match fs::metadata(path) {
        Ok(m) if m.is_file() && keep_existing => Err(
            "exists, and a run log is never replaced: give another path, or --force to replace it"
                .into(),
        ),
        Ok(m) if m.is_file() => Ok(()),
        Ok(m) if m.is_dir() => Err("is a directory".into()),
        Ok(m) => Err(format!(
            "is {}: kairos writes only regular files and never replaces a special file",
            kind_words(&m.file_type())
        )),
        Err(_) => Ok(()),
    }
}

/// A `.partial` at the place of a new one: free when its writer stopped (a record's is
/// kept: it is recoverable data), refused while a live writer holds it.
fn check_partial(p: &Path, record: bool) -> Result<(), String> {
    let Ok(m) = fs::symlink_metadata(p) else {
        return Ok(());
    };
    if !m.is_file() {
        return Err(format!(
            "is {}, where kairos would write its .partial file",
            kind_words(&m.file_type())
        ));
    }
    if in_use(p) {
        return Err("is being written by another process (it holds the file's lock)".into());
    }
    if record {
        return Err(format!(
            "the unfinished log of a run that stopped: recover it (kairos log recover {} OUT) or remove it (--force does not discard it)",
            p.display()
        ));
    }
    Ok(())
}

/// The nearest ancestor of `dir` (itself included) that exists: it must be a directory.
fn existing_ancestor(dir: &Path) -> Result<PathBuf, String> {
    let mut d = dir.to_path_buf();
    loop {
        match fs::metadata(&d) {
            Ok(m) if m.is_dir() => return Ok(d),
            Ok(m) => {
                return Err(format!(
                    "{} is {}, not a directory",
                    d.display(),
                    kind_words(&m.file_type())
                ));
            }
            Err(_) => {
                if !d.pop() {
                    return Ok(PathBuf::from("/"));
                }
            }
        }
    }
}

/// Whether a file can be created in `dir` (a read-only mount, a directory without write
/// permission): by creating one and removing it.
fn probe(dir: &Path) -> io::Result<()> {
    static N: std::sync::atomic::AtomicU64 = std::sync::atomic::AtomicU64::new(0);
    let n = N.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let p = dir.join(format!(".kairos-probe-{}-{n}", std::process::id()));
    fs::OpenOptions::new()
        .write(true)
        .create_new(true)
        .open(&p)?;
    fs::remove_file(&p)
}

/// An absolute path with `.` and `..` resolved against the file system where it exists
/// (symlinked directories followed) and lexically below that.
fn normalize(abs: &Path) -> PathBuf {
    let mut existing = abs.to_path_buf();
    let mut rest = Vec::new();
    let base = loop {
        if let Ok(c) = fs::canonicalize(&existing) {
            break c;
        }
        // the last component, whatever it is (a `..` after a missing directory too)
        match existing.components().next_back() {
            Some(Component::RootDir | Component::Prefix(_)) | None => break existing.clone(),
            Some(c) => {
                rest.push(c.as_os_str().to_owned());
                existing = existing.parent().map(Path::to_path_buf).unwrap_or_default();
            }
        }
    };
    let mut out = base;
    for n in rest.iter().rev() {
        for c in Path::new(n).components() {
            match c {
                Component::ParentDir => {
                    out.pop();
                }
                Component::CurDir => {}
                c => out.push(c),
            }
        }
    }
    out
}

/// A path an output takes: a file it writes, or a directory it writes in.
#[derive(Debug)]
struct Name {
    /// Absolute and normalized.
    abs: PathBuf,
    /// The output (index in the plan).
    item: usize,
    /// As the user gave it.
    shown: PathBuf,
    dir: bool,
}

impl Name {
    fn file(abs: PathBuf, item: usize, shown: PathBuf) -> Self {
        Self {
            abs,
            item,
            shown,
            dir: false,
        }
    }
    fn dir(abs: PathBuf, item: usize, shown: PathBuf) -> Self {
        Self {
            abs,
            item,
            shown,
            dir: true,
        }
    }
}

/// Refuses two outputs that write the same file (or one's `.partial`), a file where
/// another output needs a directory, and a file one output writes inside another's
/// directory under a name that output writes (which the first check catches) — two
/// directory outputs may share a directory when their files differ.
fn overlaps(items: &[Item], names: &mut [Name]) -> Result<(), Refusal> {
    names.sort_by(|a, b| a.abs.cmp(&b.abs).then(a.item.cmp(&b.item)));
    for w in names.windows(2) {
        let (a, b) = (&w[0], &w[1]);
        if a.abs != b.abs || (a.dir && b.dir) {
            continue;
        }
        let (fa, fb) = (&items[a.item].flag, &items[b.item].flag);
        return Err(Refusal(if a.item == b.item {
            format!(
                "{fa}: two of its files are the same file, {}",
                a.abs.display()
            )
        } else if a.dir || b.dir {
            let (d, f) = if a.dir { (a, b) } else { (b, a) };
            format!(
                "{} and {} overlap: {} is {}'s directory, and {} would write it as a file",
                items[d.item].flag,
                items[f.item].flag,
                d.shown.display(),
                items[d.item].flag,
                items[f.item].flag
            )
        } else {
            format!(
                "{fa} and {fb} overlap: {} and {} are the same file: give them different paths",
                a.shown.display(),
                b.shown.display()
            )
        }));
    }
    for p in names.iter().filter(|n| !n.dir) {
        for q in names.iter() {
            if q.abs != p.abs && q.abs.starts_with(&p.abs) {
                return Err(Refusal(format!(
                    "{} and {} overlap: {} would be inside {}, a file",
                    items[q.item].flag,
                    items[p.item].flag,
                    q.shown.display(),
                    p.shown.display()
                )));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn tmp(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("kairos-plan-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        let _ = fs::create_dir_all(&d);
        d
    }

    fn refused(plan: &Plan) -> String {
        match plan.check() {
            Err(r) => r.0,
            Ok(c) => panic!("not refused: {c:?}"),
        }
    }

    #[test]
    fn overlapping_outputs_are_refused() {
        let d = tmp("overlap");
        let log = d.join("o/e.mcap");
        let msg = refused(
            Plan::new()
                .record("--log", &log, false)
                .file("--summary", &partial_path(&log)),
        );
        assert!(msg.contains("--log and --summary overlap"), "{msg}");
        let msg = refused(Plan::new().file("--log", &log).file("--summary", &log));
        assert!(msg.contains("overlap"), "{msg}");
        // `..` after a directory that does not exist yet
        let msg = refused(
            Plan::new()
                .file("--log", &d.join("new/../e.mcap"))
                .file("--summary", &d.join("e.mcap")),
        );
        assert!(msg.contains("are the same file"), "{msg}");
        // a file where a directory output goes
        let msg = refused(
            Plan::new()
                .dir("--plot", &d.join("x"), Vec::new())
                .file("--json", &d.join("x")),
        );
        assert!(msg.contains("is --plot's directory"), "{msg}");
        // two directory outputs in one directory, their files apart: fine
        assert!(
            Plan::new()
                .dir("--csv", &d.join("out"), vec!["a.csv".into()])
                .dir("--plot", &d.join("out"), vec!["gantt.png".into()])
                .check()
                .is_ok()
        );
        let msg = refused(
            Plan::new()
                .dir(
                    "--csv",
                    &d.join("c"),
                    vec!["a1.csv".into(), "a2.csv".into()],
                )
                .file("--summary", &d.join("c/./a1.csv")),
        );
        assert!(msg.contains("--csv and --summary overlap"), "{msg}");
        let msg = refused(
            Plan::new()
                .file("--summary", &d.join("s"))
                .file("--json", &d.join("s/x.json")),
        );
        assert!(msg.contains("inside"), "{msg}");
        let msg = refused(Plan::new().dir("--plot", &d, vec!["f.png".into(), "f.png".into()]));
        assert!(msg.contains("two of its files"), "{msg}");
        assert!(
            Plan::new()
                .file("--summary", &d.join("s.json"))
                .dir("--csv", &d.join("c"), vec!["a.csv".into()])
                .check()
                .is_ok()
        );
        let _ = fs::remove_dir_all(&d);
    }

    #[test]
    fn special_files_directories_and_files_as_directories_are_refused() {
        let d = tmp("kinds");
        let msg = refused(Plan::new().file("--summary", Path::new("/dev/null")));
        assert!(msg.contains("a character device"), "{msg}");
        let msg = refused(Plan::new().file("--summary", &d));
        assert!(msg.contains("is a directory"), "{msg}");
        let f = d.join("plain");
        let _ = fs::write(&f, "x");
        let msg = refused(Plan::new().file("--summary", &f.join("s.json")));
        assert!(msg.contains("not a directory"), "{msg}");
        let msg = refused(Plan::new().record("--log", &f, false));
        assert!(msg.contains("--force"), "{msg}");
        assert!(Plan::new().record("--log", &f, true).check().is_ok());
        // a symlink is written through to its target
        let link = d.join("link");
        let _ = std::os::unix::fs::symlink(&f, &link);
        let c = Plan::new().file("--summary", &link).check();
        let target = c
            .as_ref()
            .ok()
            .and_then(|c| c.target("--summary").map(Path::to_path_buf));
        assert_eq!(target.as_deref(), Some(f.as_path()));
        // a link to a file not yet there: written there
        let new = d.join("new-link");
        let _ = std::os::unix::fs::symlink("new-target", &new);
        let c = Plan::new().file("--summary", &new).check();
        let target = c
            .as_ref()
            .ok()
            .and_then(|c| c.target("--summary").map(Path::to_path_buf));
        assert_eq!(target, Some(d.join("new-target")));
        let dangling = d.join("dangling");
        let _ = std::os::unix::fs::symlink(d.join("nowhere/x"), &dangling);
        let msg = refused(Plan::new().file("--summary", &dangling));
        assert!(msg.contains("whose directory does not exist"), "{msg}");
        let _ = fs::remove_dir_all(&d);
    }
}
