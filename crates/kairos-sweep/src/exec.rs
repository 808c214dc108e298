//! Running a sweep (or one shard of it) on a rayon pool: the variants not yet done are
//! handed out in index order from one counter, so a row finishes near its turn; every row
//! goes to the journal as it completes, and the sorted tables are written at the end —
//! also after a stop, with what is done.

use crate::file::Sweep;
use crate::output::{Journal, Manifest, OutputError, Shard, done, finish};
use crate::row::{self, Row};
use std::path::Path;
use std::sync::Mutex;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::time::Instant;

/// How to run a sweep.
#[derive(Debug, Clone, Copy)]
pub struct Options {
    /// Worker threads.
    pub threads: usize,
    /// The part to run (`None`: all).
    pub shard: Option<Shard>,
    /// Keep the rows a directory already holds and run the rest.
    pub resume: bool,
    /// Write each variant's MCAP run log to `DIR/logs/variant-<index>.mcap`.
    pub logs: bool,
}

/// What a sweep run did.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Finished {
    /// Variants this shard holds.
    pub total: u64,
    /// Rows done now (including those resumed).
    pub done: u64,
    /// Rows kept from before (`--resume`).
    pub resumed: u64,
    /// A stop signal ended it early: the signal's number.
    pub stopped: Option<usize>,
    /// The owner of a lock this sweep took over (a sweep that had stopped without
    /// releasing it), as its lock file named it.
    pub took_over: Option<String>,
}

/// Runs the variants of `shard` not yet in `dir`; `each` sees every new row (progress).
///
/// # Errors
/// [`OutputError::Refused`] when another process holds `dir`, it holds another sweep's
/// output (or any, without `resume`) or the pool cannot start; [`OutputError::Io`] or
/// [`OutputError::Write`] when its files cannot be read or written; [`OutputError::Stopped`]
/// when a run log or the journal fails mid-sweep (the rows done are kept).
pub fn execute(
    sweep: &Sweep,
    dir: &Path,
    opts: Options,
    stop: &AtomicUsize,
    each: &(dyn Fn(&Row) + Sync),
) -> Result<Finished, OutputError> {
    // Variants that share an arm problem share its paths (the same bits: no row changes).
    kairos_schedule::share_paths();
    let shard = opts.shard.filter(|s| s.count > 1);
    let manifest = Manifest {
        name: sweep.name.clone(),
        hash: sweep.hash.clone(),
        variants: sweep.variants(),
        axes: sweep.axes.iter().map(|a| a.path.clone()).collect(),
        bases: sweep.bases.len(),
        shard,
    };
    // One process at a time in a directory: a second sweep or resume is refused.
    let lock = crate::output::lock(dir)?;
    let logs = opts.logs.then(|| dir.join("logs"));
    if let Some(l) = &logs {
        std::fs::create_dir_all(l).map_err(crate::output::io(l))?;
    }
    let existing = Manifest::read(dir)?;
    let (rows, wall) = if opts.resume {
        if let Some(m) = &existing
            && m != &manifest
        {
            return Err(OutputError::Refused(format!(
                "{}: holds another sweep or shard ({} {}{}): cannot resume this one into it",
                dir.display(),
                m.name,
                m.hash,
                m.shard
                    .map_or_else(String::new, |s| format!(", shard {}/{}", s.index, s.count))
            )));
        }
        done(dir)?
    } else {
        if existing.is_some() {
            return Err(OutputError::Refused(format!(
                "{}: holds a sweep's output already: use --resume, or another --out",
                dir.display()
            )));
        }
        Default::default()
    };
    manifest.write(dir)?;
    crate::output::write_inputs(dir, &sweep.inputs)?;
    let mine = |i: &u64| shard.is_none_or(|s| i % s.count == s.index);
    let (rows, wall): (
        std::collections::BTreeMap<_, _>,
        std::collections::BTreeMap<_, _>,
    ) = (
        rows.into_iter()
            .filter(|(i, _)| mine(i) && *i < manifest.variants)
            .collect(),
        wall.into_iter().filter(|(i, _)| mine(i)).collect(),
    );
    let resumed = rows.len() as u64;
    let journal = Mutex::new(Journal::create(dir, &rows, &wall)?);
    let todo: Vec<u64> = (0..manifest.variants)
        .filter(|i| mine(i) && !rows.contains_key(i))
        .collect();
    let total = resumed + todo.len() as u64;
    let next = AtomicU64::new(0);
    let failure: Mutex<Option<OutputError>> = Mutex::new(None);
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(opts.threads.max(1))
        .build()
        .map_err(|e| OutputError::Refused(format!("--threads: {e}")))?;
    pool.scope(|s| {
        for _ in 0..opts.threads.max(1) {
            s.spawn(|_| {
                loop {
                    if stop.load(Ordering::Relaxed) != 0
                        || failure.lock().is_ok_and(|f| f.is_some())
                    {
                        return;
                    }
                    let k = next.fetch_add(1, Ordering::Relaxed) as usize;
                    let Some(&i) = todo.get(k) else { return };
                    let t0 = Instant::now();
                    let log = logs.as_ref().map(|l| l.join(format!("variant-{i}.mcap")));
                    let row = match row::run(sweep, &sweep.variant(i), stop, log.as_deref()) {
                        Ok(Some(row)) => row,
                        Ok(None) => return,
                        // the environment failed (a log that cannot be written): the
                        // sweep stops; the variant is not a row, --resume runs it again
                        Err(e) => {
                            if let Ok(mut f) = failure.lock() {
                                f.get_or_insert(e);
                            }
                            return;
                        }
                    };
                    let wall_s = t0.elapsed().as_secs_f64();
                    // after a failure nothing more is journaled: the rows kept are
                    // those before it
                    if failure.lock().is_ok_and(|f| f.is_some()) {
                        return;
                    }
                    let written = match journal.lock() {
                        Ok(mut j) => j.add(dir, &row, wall_s),
                        Err(_) => return,
                    };
                    if let Err(e) = written {
                        if let Ok(mut f) = failure.lock() {
                            f.get_or_insert(e);
                        }
                        return;
                    }
                    each(&row);
                }
            });
        }
    });
    if let Some(e) = failure.into_inner().ok().flatten() {
        let kept = journal.lock().map_or(0, |j| j.rows) as u64;
        return Err(OutputError::Stopped {
            cause: Box::new(e),
            done: kept,
            total,
        });
    }
    drop(journal);
    let (rows, wall) = done(dir)?;
    let rows: std::collections::BTreeMap<_, _> =
        rows.into_iter().filter(|(i, _)| mine(i)).collect();
    let wall = wall
        .into_iter()
        .filter(|(i, _)| rows.contains_key(i))
        .collect();
    finish(dir, &manifest, &rows, &wall)?;
    let sig = stop.load(Ordering::Relaxed);
    Ok(Finished {
        total,
        done: rows.len() as u64,
        resumed,
        stopped: (sig != 0).then_some(sig),
        took_over: lock.stale.clone(),
    })
}
