//! A sweep's directory: `sweep.json` (which sweep, which shard), the journal rows are
//! appended to as they complete (`journal.jsonl`, `journal-wall.csv`), and the finished
//! tables, each written as `.partial` and renamed: `results.jsonl` and `results.csv`
//! (sorted by variant index: the same bytes whatever the threads, shards or order) and
//! `wall.csv` (each variant's wall time: the one figure that is not deterministic, so it
//! is kept out of the two result files).

use crate::row::{METRICS, Row};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;
use std::io::Write;
use std::path::{Path, PathBuf};

/// The sweep's result rows, by index.
pub const RESULTS: &str = "results.jsonl";
/// The flat table.
pub const TABLE: &str = "results.csv";
/// Wall time per variant.
pub const WALL: &str = "wall.csv";
/// Which sweep and shard the directory holds.
pub const MANIFEST: &str = "sweep.json";
pub(crate) const JOURNAL: &str = "journal.jsonl";
pub(crate) const JOURNAL_WALL: &str = "journal-wall.csv";
/// The scenario inputs of the sweep (its file and bases' texts), for `kairos sweep show`.
pub const INPUTS: &str = "inputs.json";
/// Every file a sweep's directory holds (its logs aside, in `logs/`).
pub const FILES: [&str; 8] = [
    MANIFEST,
    RESULTS,
    TABLE,
    WALL,
    JOURNAL,
    JOURNAL_WALL,
    INPUTS,
    LOCK,
];

/// Which part of a sweep a process runs: variant `i` belongs to shard `i mod count`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub struct Shard {
    /// This shard (from 0).
    pub index: u64,
    /// How many.
    pub count: u64,
}

/// `sweep.json`.
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
pub struct Manifest {
    /// The sweep's name.
    pub name: String,
    /// Its fingerprint (sweep file and bases).
    pub hash: String,
    /// Variants in the whole sweep.
    pub variants: u64,
    /// The axes' paths (the table's columns).
    pub axes: Vec<String>,
    /// Whether rows name their base.
    pub bases: usize,
    /// `None`: the whole sweep.
    pub shard: Option<Shard>,
}

/// A failure of a sweep's files.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// Reading or writing a file.
    #[error("{}: {}", path.display(), kairos_files::errno::describe(source))]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
    /// Writing a file whole failed (named with its errno).
    #[error(transparent)]
    Write(#[from] kairos_files::Failure),
    /// The environment failed mid-sweep: the rows done are journaled, `--resume` runs
    /// the rest.
    #[error(
        "sweep stopped: {cause}; {done} of {total} variant(s) done and kept: fix the cause and run it again with --resume"
    )]
    Stopped {
        /// What failed.
        cause: Box<OutputError>,
        /// Rows journaled.
        done: u64,
        /// Rows of the shard.
        total: u64,
    },
    /// A variant's run log could not be written (the message names the file and errno).
    #[error("{0}")]
    Log(String),
    /// The directory, or shards given to merge, do not fit (bad input); or another
    /// process works in it.
    #[error("{0}")]
    Refused(String),
}

/// The lock file of a sweep's directory while a process works in it.
pub const LOCK: &str = "sweep.lock";

/// Locks a sweep's directory (created if missing) for this process: a second sweep,
/// resume or merge into it is refused, naming the owner.
///
/// # Errors
/// [`OutputError::Refused`] naming the owner when a live process holds `dir`;
/// [`OutputError::Write`] when the directory or its lock file cannot be created or written.
pub fn lock(dir: &Path) -> Result<kairos_files::DirLock, OutputError> {
    kairos_files::DirLock::acquire(dir, LOCK).map_err(|e| match e {
        kairos_files::LockError::Io(f) => OutputError::Write(f),
        e => OutputError::Refused(e.to_string()),
    })
}

/// Refuses a directory a live sweep holds, as [`lock`] would, before anything in it is
/// checked or created: its owner is the reason (`in use by pid N`), not one of the files
/// it is writing. Free (or no lock file): nothing is done, nothing created.
///
/// # Errors
/// [`lock`]'s refusal of a directory in use.
pub fn refuse_in_use(dir: &Path) -> Result<(), OutputError> {
    if kairos_files::in_use(&dir.join(LOCK)) {
        // its owner may have just finished: then the lock is free and this takes nothing
        lock(dir).map(drop)
    } else {
        Ok(())
    }
}

pub(crate) fn io(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_owned(),
        source,
    }
}

impl Manifest {
    /// Reads `DIR/sweep.json`; `None` if absent.
    ///
    /// # Errors
    /// [`OutputError::Io`] when the file exists but cannot be read, [`OutputError::Refused`]
    /// when it is not a sweep manifest.
    pub fn read(dir: &Path) -> Result<Option<Self>, OutputError> {
        let p = dir.join(MANIFEST);
        match std::fs::read_to_string(&p) {
            Ok(t) => serde_json::from_str(&t).map(Some).map_err(|e| {
                OutputError::Refused(format!("{}: not a sweep manifest: {e}", p.display()))
            }),
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
            Err(e) => Err(io(&p)(e)),
        }
    }

    pub(crate) fn write(&self, dir: &Path) -> Result<(), OutputError> {
        let text = serde_json::to_string_pretty(self).unwrap_or_default() + "\n";
        write_atomic(&dir.join(MANIFEST), text.as_bytes())
    }
}

/// Writes the sweep's inputs into its directory (what `kairos sweep show` loads).
pub(crate) fn write_inputs(dir: &Path, inputs: &crate::file::Inputs) -> Result<(), OutputError> {
    let text = serde_json::to_string(inputs).unwrap_or_default() + "\n";
    write_atomic(&dir.join(INPUTS), text.as_bytes())
}

/// `kairos sweep show DIR INDEX`: the scenario of variant `index` of the sweep in `dir`,
/// as the sweep ran it — from the inputs the directory keeps, refused if they are not the
/// sweep's (its fingerprint differs) or the index is out of range. A comment header says
/// which variant it is.
///
/// # Errors
/// [`OutputError::Refused`] for a directory without a sweep manifest or kept inputs, inputs
/// that do not load or are not the sweep's, an index out of range; [`OutputError::Io`] when
/// a file cannot be read.
pub fn show(dir: &Path, index: u64) -> Result<String, OutputError> {
    let refuse = |m: String| Err(OutputError::Refused(m));
    let Some(m) = Manifest::read(dir)? else {
        return refuse(format!(
            "{}: no {MANIFEST}: not a sweep's output",
            dir.display()
        ));
    };
    let p = dir.join(INPUTS);
    let text = match std::fs::read_to_string(&p) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return refuse(format!(
                "{}: missing: this sweep was run by a kairos that did not keep its inputs",
                p.display()
            ));
        }
        Err(e) => return Err(io(&p)(e)),
    };
    let inputs: crate::file::Inputs = serde_json::from_str(&text)
        .map_err(|e| OutputError::Refused(format!("{}: not a sweep's inputs: {e}", p.display())))?;
    let sweep = crate::file::Sweep::from_inputs(&inputs)
        .map_err(|e| OutputError::Refused(format!("{}: {e}", p.display())))?;
    if sweep.hash != m.hash {
        return refuse(format!(
            "{}: its inputs (fingerprint {}) are not the sweep's ({})",
            p.display(),
            sweep.hash,
            m.hash
        ));
    }
    if index >= sweep.variants() {
        return refuse(format!(
            "INDEX {index}: the sweep has variants 0 to {}",
            sweep.variants().saturating_sub(1)
        ));
    }
    let v = sweep.variant(index);
    let scenario = sweep
        .text(&v)
        .map_err(|e| OutputError::Refused(format!("variant {index}: {e}")))?;
    let mut head = format!(
        "# variant {index} of sweep {:?} ({}): base {}, repeat {}, seed {}\n",
        sweep.name, sweep.hash, v.base.label, v.repeat, v.seed
    );
    for (a, val) in sweep.axes.iter().zip(&v.values) {
        head.push_str(&format!("# {} = {val}\n", a.path));
    }
    Ok(head + &scenario)
}

/// Writes `path` whole (`path.partial`, synced, renamed).
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), OutputError> {
    kairos_files::write_atomic(path, bytes)?;
    Ok(())
}

/// The complete lines of a file by their leading number (a JSON row's `index`, a CSV
/// line's first field); a line cut by a kill is dropped, the first of duplicates kept.
pub(crate) fn lines_by_index(
    path: &Path,
    json: bool,
    into: &mut BTreeMap<u64, String>,
) -> Result<(), OutputError> {
    let text = match std::fs::read_to_string(path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(io(path)(e)),
    };
    for line in text.split_inclusive('\n').filter(|l| l.ends_with('\n')) {
        let index = if json {
            serde_json::from_str::<Row>(line).ok().map(|r| r.index)
        } else {
            line.split(',').next().and_then(|f| f.parse().ok())
        };
        if let Some(i) = index {
            into.entry(i).or_insert_with(|| line.to_owned());
        }
    }
    Ok(())
}

/// Appends lines to the journal files.
#[derive(Debug)]
pub(crate) struct Journal {
    rows_file: std::fs::File,
    wall: std::fs::File,
    /// Rows it holds.
    pub(crate) rows: usize,
}

impl Journal {
    /// Opens the journal afresh with the rows already done.
    pub(crate) fn create(
        dir: &Path,
        rows: &BTreeMap<u64, String>,
        wall: &BTreeMap<u64, String>,
    ) -> Result<Self, OutputError> {
        let open =
            |name: &str, lines: &BTreeMap<u64, String>| -> Result<std::fs::File, OutputError> {
                let p = dir.join(name);
                let text: String = lines.values().map(String::as_str).collect();
                write_atomic(&p, text.as_bytes())?;
                std::fs::OpenOptions::new()
                    .append(true)
                    .open(&p)
                    .map_err(io(&p))
            };
        Ok(Self {
            rows_file: open(JOURNAL, rows)?,
            wall: open(JOURNAL_WALL, wall)?,
            rows: rows.len(),
        })
    }

    /// One finished variant; each line is one write, so a kill cuts at most the last,
    /// and a write that fails (a full disk) is cut back off, so the next line starts on a
    /// line of its own. The wall time first: a row is only journaled whole.
    pub(crate) fn add(&mut self, dir: &Path, row: &Row, wall_s: f64) -> Result<(), OutputError> {
        let w = format!("{},{wall_s}\n", row.index);
        append(&mut self.wall, w.as_bytes(), &dir.join(JOURNAL_WALL))?;
        let line = serde_json::to_string(row).unwrap_or_default() + "\n";
        append(&mut self.rows_file, line.as_bytes(), &dir.join(JOURNAL))?;
        self.rows += 1;
        Ok(())
    }
}

/// Appends `bytes` whole, or cuts the file back to where it was.
fn append(file: &mut std::fs::File, bytes: &[u8], path: &Path) -> Result<(), OutputError> {
    let before = file.metadata().map_err(io(path))?.len();
    file.write_all(bytes).map_err(|e| {
        let _ = file.set_len(before);
        io(path)(e)
    })
}

/// Lines of a file by variant index.
pub(crate) type Lines = BTreeMap<u64, String>;

/// The rows done in a directory: its finished tables and its journal.
pub(crate) fn done(dir: &Path) -> Result<(Lines, Lines), OutputError> {
    let (mut rows, mut wall) = (BTreeMap::new(), BTreeMap::new());
    lines_by_index(&dir.join(RESULTS), true, &mut rows)?;
    lines_by_index(&dir.join(JOURNAL), true, &mut rows)?;
    lines_by_index(&dir.join(WALL), false, &mut wall)?;
    lines_by_index(&dir.join(JOURNAL_WALL), false, &mut wall)?;
    Ok((rows, wall))
}

/// How many of `shard`'s rows `dir` holds done already (what `--resume` keeps): where a
/// progress bar starts.
///
/// # Errors
/// [`OutputError::Io`] when one of the tables or journals exists but cannot be read.
pub fn rows_done(dir: &Path, shard: Option<Shard>) -> Result<u64, OutputError> {
    let (rows, _) = done(dir)?;
    Ok(rows
        .keys()
        .filter(|i| shard.is_none_or(|s| *i % s.count == s.index))
        .count() as u64)
}

/// Writes the finished tables from sorted rows and removes the journal.
pub(crate) fn finish(
    dir: &Path,
    m: &Manifest,
    rows: &BTreeMap<u64, String>,
    wall: &BTreeMap<u64, String>,
) -> Result<(), OutputError> {
    let jsonl: String = rows.values().map(String::as_str).collect();
    write_atomic(&dir.join(RESULTS), jsonl.as_bytes())?;
    let mut csv = String::from("index");
    if m.bases > 1 {
        csv.push_str(",base");
    }
    for a in &m.axes {
        csv.push(',');
        csv.push_str(&field(a));
    }
    csv.push_str(",repeat,status");
    for k in METRICS {
        csv.push(',');
        csv.push_str(k);
    }
    csv.push_str(",reason\n");
    for line in rows.values() {
        let row: Row = serde_json::from_str(line).map_err(|e| {
            OutputError::Refused(format!("{}: a row is not a result: {e}", dir.display()))
        })?;
        csv.push_str(&row.index.to_string());
        if m.bases > 1 {
            csv.push(',');
            csv.push_str(&field(row.base.as_deref().unwrap_or("")));
        }
        for a in &m.axes {
            csv.push(',');
            csv.push_str(&field(&match row.params.get(a) {
                Some(serde_json::Value::String(s)) => s.clone(),
                Some(v) => v.to_string(),
                None => String::new(),
            }));
        }
        csv.push_str(&format!(",{},{}", row.repeat, row.status.name()));
        for v in row.metrics.values() {
            csv.push(',');
            if let Some(v) = v {
                csv.push_str(&number(v));
            }
        }
        csv.push(',');
        csv.push_str(&field(row.reason.as_deref().unwrap_or("")));
        csv.push('\n');
    }
    write_atomic(&dir.join(TABLE), csv.as_bytes())?;
    let mut w = String::from("index,wall_s\n");
    w.extend(wall.values().map(String::as_str));
    write_atomic(&dir.join(WALL), w.as_bytes())?;
    for name in [JOURNAL, JOURNAL_WALL] {
        let p = dir.join(name);
        match std::fs::remove_file(&p) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => return Err(io(&p)(e)),
            _ => {}
        }
    }
    Ok(())
}

/// A metric in the table: shortest round-trip digits, in exponent form when small or
/// huge (an arrival error of 1e-15 m is not thirty digits).
fn number(v: f64) -> String {
    if v != 0.0 && v.is_finite() && !(1e-4..1e15).contains(&v.abs()) {
        format!("{v:e}")
    } else {
        v.to_string()
    }
}

/// A CSV field, quoted when it must be.
fn field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_owned()
    }
}

/// The shard directories given: a directory that is no sweep's output but holds
/// `shard-*` directories (where `--shard` wrote them) stands for those, in index order.
///
/// # Errors
/// [`OutputError::Io`] when a directory given cannot be listed.
pub fn shard_dirs(dirs: &[PathBuf]) -> Result<Vec<PathBuf>, OutputError> {
    let mut out = Vec::new();
    for d in dirs {
        if !d.is_dir() {
            out.push(d.clone());
            continue;
        }
        // the shards inside, if any (also after a merge into this very directory)
        let mut shards: Vec<(u64, PathBuf)> = std::fs::read_dir(d)
            .map_err(io(d))?
            .filter_map(Result::ok)
            .filter_map(|e| {
                let name = e.file_name().to_string_lossy().into_owned();
                let i = name.strip_prefix("shard-")?.parse().ok()?;
                Some((i, e.path()))
            })
            .filter(|(_, p)| p.join(MANIFEST).exists())
            .collect();
        if shards.is_empty() {
            out.push(d.clone());
        } else {
            shards.sort();
            out.extend(shards.into_iter().map(|(_, p)| p));
        }
    }
    Ok(out)
}

/// `kairos sweep merge`: the shards' outputs combined into `out`, exactly the bytes of a
/// one-machine run. Refuses shards of different sweeps, a missing, duplicated or
/// unfinished shard.
///
/// # Errors
/// [`OutputError::Refused`] for those shards, no shard, `out` among them or in use by
/// another process; [`OutputError::Io`] or [`OutputError::Write`] for a file read or written.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<u64, OutputError> {
    let dirs = &shard_dirs(dirs)?;
    let refuse = |m: String| Err(OutputError::Refused(m));
    let same = |a: &Path, b: &Path| match (std::fs::canonicalize(a), std::fs::canonicalize(b)) {
        (Ok(a), Ok(b)) => a == b,
        _ => false,
    };
    if let Some(d) = dirs.iter().find(|d| same(d, out)) {
        return refuse(format!(
            "{}: a shard to merge: merge into another --out",
            d.display()
        ));
    }
    let mut first: Option<Manifest> = None;
    let mut seen: BTreeMap<u64, PathBuf> = BTreeMap::new();
    let (mut rows, mut wall) = (BTreeMap::new(), BTreeMap::new());
    for d in dirs {
        let Some(m) = Manifest::read(d)? else {
            return refuse(format!(
                "{}: no {MANIFEST}: not a sweep's output",
                d.display()
            ));
        };
        let Some(shard) = m.shard else {
            return refuse(format!("{}: a whole sweep, not a shard", d.display()));
        };
        if let Some(f) = &first {
            if (f.name.as_str(), f.hash.as_str(), f.variants)
                != (m.name.as_str(), m.hash.as_str(), m.variants)
            {
                return refuse(format!(
                    "{}: shard of another sweep ({} {}, not {} {})",
                    d.display(),
                    m.name,
                    m.hash,
                    f.name,
                    f.hash
                ));
            }
            if f.shard.map(|s| s.count) != Some(shard.count) {
                return refuse(format!(
                    "{}: shard {}/{} of a split into {} shards",
                    d.display(),
                    shard.index,
                    shard.count,
                    f.shard.map_or(0, |s| s.count)
                ));
            }
        }
        if let Some(p) = seen.insert(shard.index, d.clone()) {
            return refuse(format!(
                "{}: duplicate of shard {}/{} ({})",
                d.display(),
                shard.index,
                shard.count,
                p.display()
            ));
        }
        if d.join(JOURNAL).exists() || !d.join(RESULTS).exists() {
            return refuse(format!(
                "{}: shard {}/{} has not finished (run it again with --resume)",
                d.display(),
                shard.index,
                shard.count
            ));
        }
        let (mut r, mut w) = (BTreeMap::new(), BTreeMap::new());
        lines_by_index(&d.join(RESULTS), true, &mut r)?;
        lines_by_index(&d.join(WALL), false, &mut w)?;
        let expected = (shard.index..m.variants)
            .step_by(shard.count.max(1) as usize)
            .count();
        if r.len() != expected || r.keys().any(|i| i % shard.count != shard.index) {
            return refuse(format!(
                "{}: shard {}/{} holds {} of its {expected} variants (run it again with --resume)",
                d.display(),
                shard.index,
                shard.count,
                r.len()
            ));
        }
        rows.append(&mut r);
        wall.append(&mut w);
        first.get_or_insert(m);
    }
    let Some(mut m) = first else {
        return refuse("merge: no shard given".into());
    };
    let count = m.shard.map_or(0, |s| s.count);
    if let Some(missing) = (0..count).find(|i| !seen.contains_key(i)) {
        return refuse(format!("merge: shard {missing}/{count} is missing"));
    }
    m.shard = None;
    let _lock = lock(out)?;
    m.write(out)?;
    // the shards' inputs are the sweep's (their fingerprints agree): the first one's
    if let Some(first) = dirs.first()
        && let Ok(text) = std::fs::read(first.join(INPUTS))
    {
        write_atomic(&out.join(INPUTS), &text)?;
    }
    finish(out, &m, &rows, &wall)?;
    Ok(rows.len() as u64)
}
