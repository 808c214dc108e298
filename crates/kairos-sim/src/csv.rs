//! One CSV file per arm: `t,x,y,vx,vy,q1..qn,qd1..qdn,tau1..taun,xi,s`, one row per tick.

use crate::observer::Observer;
use crate::trace::Sample;
use std::fs::File;
use std::io::{BufWriter, Write};
use std::path::{Path, PathBuf};

/// Writes samples to `DIR/<arm name>.csv` as they come.
#[derive(Debug)]
pub struct CsvWriter {
    files: Vec<(PathBuf, BufWriter<File>, usize)>,
    error: Option<std::io::Error>,
}

impl CsvWriter {
    /// Creates `dir` if needed and one file per arm, with its header.
    pub fn create(dir: &Path, arms: &[(String, usize)]) -> std::io::Result<Self> {
        std::fs::create_dir_all(dir)?;
        let mut files = Vec::with_capacity(arms.len());
        for (name, dof) in arms {
            let path = dir.join(format!("{name}.csv"));
            let mut w = BufWriter::new(File::create(&path)?);
            let mut header = String::from("t,x,y,vx,vy");
            for prefix in ["q", "qd", "tau"] {
                for i in 1..=*dof {
                    header.push_str(&format!(",{prefix}{i}"));
                }
            }
            header.push_str(",xi,s");
            writeln!(w, "{header}")?;
            files.push((path, w, *dof));
        }
        Ok(Self { files, error: None })
    }

    /// Flushes every file; reports the first write error, if any.
    pub fn finish(mut self) -> std::io::Result<Vec<PathBuf>> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        let mut paths = Vec::with_capacity(self.files.len());
        for (path, mut w, _) in self.files {
            w.flush()?;
            paths.push(path);
        }
        Ok(paths)
    }
}

fn row(w: &mut impl Write, s: &Sample, dof: usize) -> std::io::Result<()> {
    write!(w, "{},{},{},{},{}", s.t, s.x.x, s.x.y, s.v.x, s.v.y)?;
    for v in [&s.state.q, &s.state.qd, &s.command.tau] {
        for x in v.iter().take(dof) {
            write!(w, ",{x}")?;
        }
    }
    writeln!(w, ",{},{}", s.command.xi, s.command.s)
}

impl Observer for CsvWriter {
    fn observe(&mut self, arm: usize, sample: &Sample) {
        if self.error.is_some() {
            return;
        }
        if let Some((_, w, dof)) = self.files.get_mut(arm)
            && let Err(e) = row(w, sample, *dof)
        {
            self.error = Some(e);
        }
    }
}
