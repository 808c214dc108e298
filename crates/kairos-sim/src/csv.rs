//! One CSV file per arm: `t,x,y,vx,vy,q1..qn,qd1..qdn,tau1..taun,xi,s`, one row per tick.
//! Each is written as `<arm>.csv.partial` while the run goes and renamed when complete
//! (`kairos_files::Partial`): a file under its final name is never cut short.

use crate::observer::Observer;
use crate::trace::Sample;
use kairos_files::{Failure, Partial};
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// One arm's file: its writer, joints, and the first error writing it.
#[derive(Debug)]
struct ArmFile {
    w: BufWriter<Partial>,
    dof: usize,
    error: Option<std::io::Error>,
}

/// Writes samples to `DIR/<arm name>.csv` as they come.
#[derive(Debug)]
pub struct CsvWriter {
    files: Vec<ArmFile>,
}

/// The file name of an arm's CSV.
pub fn file_name(arm: &str) -> String {
    format!("{arm}.csv")
}

/// The columns of an arm's file with `dof` joints, in order: `t, x, y, vx, vy, q1…, qd1…,
/// tau1…, xi, s` (the header).
pub fn columns(dof: usize) -> Vec<String> {
    let mut c: Vec<String> = ["t", "x", "y", "vx", "vy"].map(String::from).to_vec();
    for prefix in ["q", "qd", "tau"] {
        c.extend((1..=dof).map(|i| format!("{prefix}{i}")));
    }
    c.extend(["xi", "s"].map(String::from));
    c
}

/// A sample's values in the order of [`columns`]: one row of the file.
pub fn values(s: &Sample, dof: usize) -> impl Iterator<Item = f64> + '_ {
    [s.t, s.x.x, s.x.y, s.v.x, s.v.y]
        .into_iter()
        .chain(s.state.q.iter().take(dof).copied())
        .chain(s.state.qd.iter().take(dof).copied())
        .chain(s.command.tau.iter().take(dof).copied())
        .chain([s.command.xi, s.command.s])
}

/// A lower bound of the bytes a CSV row of an arm with `dof` joints takes (every field
/// at least a digit and its comma): what the free space must at least hold.
pub fn min_row_bytes(dof: usize) -> u64 {
    2 * (7 + 3 * dof as u64)
}

impl CsvWriter {
    /// Creates `dir` if needed and one file per arm (as `.partial`), with its header.
    ///
    /// # Errors
    /// A [`Failure`] naming the file and its errno when the directory or a file cannot be
    /// created (or a live writer holds its `.partial`).
    pub fn create(dir: &Path, arms: &[(String, usize)]) -> Result<Self, Failure> {
        let mut files = Vec::with_capacity(arms.len());
        for (name, dof) in arms {
            let path = dir.join(file_name(name));
            let mut w = BufWriter::new(Partial::create(&path)?);
            let header = columns(*dof).join(",");
            let error = writeln!(w, "{header}").err();
            files.push(ArmFile {
                w,
                dof: *dof,
                error,
            });
        }
        Ok(Self { files })
    }

    /// Completes every file that was written whole (flushed, synced, renamed onto its
    /// final name); a file that failed is removed and its failure returned, named.
    pub fn finish(self) -> (Vec<PathBuf>, Vec<Failure>) {
        let (mut done, mut failed) = (Vec::new(), Vec::new());
        for f in self.files {
            let partial = f.w.get_ref().partial_path().to_owned();
            if let Some(e) = f.error {
                failed.push(Failure::new(&partial, "write", e));
                continue;
            }
            match f.w.into_inner() {
                Ok(p) => match p.commit() {
                    Ok(path) => done.push(path),
                    Err(e) => failed.push(e),
                },
                Err(e) => failed.push(Failure::new(&partial, "write", e.into_error())),
            }
        }
        (done, failed)
    }
}

fn row(w: &mut impl Write, s: &Sample, dof: usize) -> std::io::Result<()> {
    for (i, v) in values(s, dof).enumerate() {
        if i > 0 {
            w.write_all(b",")?;
        }
        write!(w, "{v}")?;
    }
    writeln!(w)
}

impl Observer for CsvWriter {
    fn observe(&mut self, arm: usize, sample: &Sample) {
        if let Some(f) = self.files.get_mut(arm)
            && f.error.is_none()
            && let Err(e) = row(&mut f.w, sample, f.dof)
        {
            f.error = Some(e);
        }
    }
}
