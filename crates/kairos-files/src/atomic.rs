//! Writing one file whole: `<path>.partial`, locked while it is written, synced, renamed.

use crate::Failure;
use std::fs::{self, File, OpenOptions};
use std::io::{self, Write};
use std::os::unix::fs::OpenOptionsExt;
use std::path::{Path, PathBuf};

/// `<path>.partial`: where `path` is written until it is complete.
pub fn partial_path(path: &Path) -> PathBuf {
    let mut s = path.as_os_str().to_owned();
    s.push(".partial");
    PathBuf::from(s)
}

/// Whether a live process holds `path` locked (a `.partial` being written). A file that
/// cannot be opened is not in use.
pub fn in_use(path: &Path) -> bool {
    File::open(path).is_ok_and(|f| matches!(f.try_lock_shared(), Err(fs::TryLockError::WouldBlock)))
}

/// The directory `path` is in, if it names one.
fn parent(path: &Path) -> Option<&Path> {
    path.parent().filter(|d| !d.as_os_str().is_empty())
}

/// A file being written: `<path>.partial` until [`commit`](Self::commit) renames it onto
/// `path`; dropped uncommitted, it is removed (nothing incomplete is left behind).
#[derive(Debug)]
pub struct Partial {
    path: PathBuf,
    partial: PathBuf,
    file: Option<File>,
}

impl Partial {
    /// Creates `<path>.partial` (and any missing directory), locked for as long as it is
    /// written. A `.partial` left by a writer that stopped is taken over (its lock is
    /// free: the kernel drops a dead process's locks) and emptied; one a live process
    /// holds is refused. Writers never remove another's file: they open it and lock it,
    /// so two of them cannot both hold one.
    ///
    /// # Errors
    /// A [`Failure`] naming the file and the OS's reason (with its errno): a missing
    /// directory that cannot be created, a `.partial` a live writer holds, a symlink or
    /// special file at the `.partial` path, no permission, no space.
    pub fn create(path: &Path) -> Result<Self, Failure> {
        if let Some(dir) = parent(path) {
            fs::create_dir_all(dir).map_err(Failure::at(dir, "create the directory"))?;
        }
        let partial = partial_path(path);
        // a reader's brief shared lock (`in_use`) is waited out; a writer's is not
        for attempt in 0..20 {
            // never through a symlink, never blocking on a FIFO put in its place
            let file = OpenOptions::new()
                .write(true)
                .create(true)
                .truncate(false)
                .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
                .open(&partial)
                .map_err(Failure::at(&partial, "create"))?;
            if !file.metadata().is_ok_and(|m| m.is_file()) {
                return Err(Failure::new(
                    &partial,
                    "create",
                    io::Error::other("not a regular file"),
                ));
            }
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) if attempt < 19 => {
                    std::thread::sleep(std::time::Duration::from_millis(5));
                    continue;
                }
                Err(fs::TryLockError::WouldBlock) => return Err(busy(&partial)),
                Err(fs::TryLockError::Error(e)) => {
                    return Err(Failure::new(&partial, "lock", e));
                }
            }
            // the file locked must still be the one at the path
            if !same_file(&partial, &file) {
                continue;
            }
            // what a stopped writer left is not a result
            file.set_len(0)
                .map_err(Failure::at(&partial, "empty the stale file"))?;
            return Ok(Self {
                path: path.to_owned(),
                partial,
                file: Some(file),
            });
        }
        Err(busy(&partial))
    }

    /// The final path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// The file being written, `<path>.partial`.
    pub fn partial_path(&self) -> &Path {
        &self.partial
    }

    /// Syncs the file and renames it onto its final path (then syncs the directory, so
    /// the rename survives a power cut); returns the final path. On failure the
    /// `.partial` is removed (dropped with `self`).
    ///
    /// # Errors
    /// A [`Failure`] naming the file: a write still buffered that fails (`ENOSPC`, `EFBIG`,
    /// `EIO`), the sync, a `.partial` replaced under the writer (another inode at its
    /// path), the rename or the directory's sync.
    pub fn commit(mut self) -> Result<PathBuf, Failure> {
        let Some(file) = self.file.as_ref() else {
            return Err(Failure::new(
                &self.partial,
                "commit",
                io::Error::other("already committed"),
            ));
        };
        file.sync_all()
            .map_err(Failure::at(&self.partial, "write (sync)"))?;
        if !same_file(&self.partial, file) {
            return Err(Failure::new(
                &self.partial,
                "rename",
                io::Error::other("the file was replaced while it was written"),
            ));
        }
        fs::rename(&self.partial, &self.path)
            .map_err(Failure::at(&self.path, "rename the .partial file onto"))?;
        // renamed: nothing to remove any more (the lock goes with the handle)
        self.file = None;
        // best effort: some file systems cannot sync a directory
        if let Some(dir) = parent(&self.path).or(Some(Path::new(".")))
            && let Ok(d) = File::open(dir)
        {
            let _ = d.sync_all();
        }
        Ok(std::mem::take(&mut self.path))
    }

    fn file(&mut self) -> io::Result<&mut File> {
        self.file
            .as_mut()
            .ok_or_else(|| io::Error::other("already committed"))
    }
}

/// Whether `path` names the file `file` is open on.
pub(crate) fn same_file(path: &Path, file: &File) -> bool {
    use std::os::unix::fs::MetadataExt;
    match (fs::metadata(path), file.metadata()) {
        (Ok(a), Ok(b)) => a.dev() == b.dev() && a.ino() == b.ino(),
        _ => false,
    }
}

fn busy(partial: &Path) -> Failure {
    Failure::new(
        partial,
        "create",
        io::Error::new(
            io::ErrorKind::ResourceBusy,
            "another process is writing it (it holds the file's lock)",
        ),
    )
}

impl Write for Partial {
    fn write(&mut self, buf: &[u8]) -> io::Result<usize> {
        self.file()?.write(buf)
    }
    fn flush(&mut self) -> io::Result<()> {
        self.file()?.flush()
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        // still ours (locked, and the file at the path): remove it, then let go
        if let Some(file) = self.file.take()
            && same_file(&self.partial, &file)
        {
            let _ = fs::remove_file(&self.partial);
        }
    }
}

/// Writes `bytes` to `path` whole: `<path>.partial`, synced, renamed. On failure nothing
/// is left under either name (an earlier file at `path` stays as it was).
///
/// # Errors
/// Those of [`Partial::create`], of the write (`ENOSPC`, `EFBIG`, `EIO`) and of
/// [`Partial::commit`], each a [`Failure`] naming the file and its errno.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<PathBuf, Failure> {
    let mut p = Partial::create(path)?;
    p.write_all(bytes)
        .map_err(|e| Failure::new(p.partial_path(), "write", e))?;
    p.commit()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn dir(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("kairos-files-{name}-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        fs::create_dir_all(&d).unwrap_or_else(|e| panic!("{}: {e}", d.display()));
        d
    }

    #[test]
    fn a_file_appears_whole_and_an_abandoned_one_not_at_all() -> Result<(), Failure> {
        let d = dir("atomic");
        let out = d.join("sub/a.json");
        write_atomic(&out, b"{}\n")?;
        assert_eq!(fs::read(&out).ok().as_deref(), Some(&b"{}\n"[..]));
        assert!(!partial_path(&out).exists());
        // an abandoned write leaves the earlier file and no .partial
        let mut p = Partial::create(&out)?;
        p.write_all(b"half")
            .map_err(|e| Failure::new(&out, "write", e))?;
        assert!(in_use(p.partial_path()));
        drop(p);
        assert_eq!(fs::read(&out).ok().as_deref(), Some(&b"{}\n"[..]));
        assert!(!partial_path(&out).exists());
        let _ = fs::remove_dir_all(&d);
        Ok(())
    }

    #[test]
    fn a_stale_partial_is_replaced_a_live_one_refused() -> Result<(), Failure> {
        let d = dir("stale");
        let out = d.join("b.csv");
        fs::write(partial_path(&out), b"left by a killed run")
            .map_err(|e| Failure::new(&out, "write", e))?;
        assert!(!in_use(&partial_path(&out)));
        let live = Partial::create(&out)?;
        // taken over and emptied
        assert_eq!(fs::read(partial_path(&out)).map(|b| b.len()).ok(), Some(0));
        let second = Partial::create(&out);
        let msg = second.err().map(|e| e.to_string()).unwrap_or_default();
        assert!(msg.contains("another process is writing it"), "{msg}");
        live.commit()?;
        assert!(out.exists());
        let _ = fs::remove_dir_all(&d);
        Ok(())
    }
}
