//! A directory locked while a process works in it, as cargo locks its build directory:
//! `DIR/<name>` holds the owner's pid and host, and an exclusive `flock` on it is the
//! lock itself — so a lock left by a process that died (killed, host rebooted) is free
//! again at once and is simply taken over; nothing has to judge whether a pid is alive.

use crate::Failure;
use std::fs::{self, File, OpenOptions};
use std::io::{Read, Seek, Write};
use std::path::{Path, PathBuf};

/// Holds a directory's lock until dropped (then the lock file is removed).
#[derive(Debug)]
pub struct DirLock {
    path: PathBuf,
    _file: File,
    /// The owner the lock file named when it was taken over (a process that had
    /// stopped without releasing it), if any.
    pub stale: Option<String>,
}

/// Why a directory could not be locked.
#[derive(Debug)]
pub enum LockError {
    /// Another live process holds it.
    InUse {
        /// The lock file.
        path: PathBuf,
        /// Its owner as the lock file names it (`pid 1234 on host h`), if it says.
        owner: Option<String>,
    },
    /// The lock file could not be created or written.
    Io(Failure),
}

impl std::fmt::Display for LockError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Self::InUse { path, owner } => write!(
                f,
                "{}: in use by {} (the lock {} is held); wait for it to finish",
                path.parent().unwrap_or(Path::new(".")).display(),
                owner.as_deref().unwrap_or("another process"),
                path.display()
            ),
            Self::Io(e) => e.fmt(f),
        }
    }
}

impl std::error::Error for LockError {}

/// This process as a lock file names it.
fn me() -> String {
    let host = fs::read_to_string("/proc/sys/kernel/hostname")
        .map(|h| h.trim().to_owned())
        .unwrap_or_default();
    if host.is_empty() {
        format!("pid {}", std::process::id())
    } else {
        format!("pid {} on host {host}", std::process::id())
    }
}

impl DirLock {
    /// Locks `dir` (created if missing) through its lock file `name`; refuses at once,
    /// naming the owner, if a live process holds it.
    ///
    /// # Errors
    /// [`LockError`]: the directory is in use by a live process (its lock file's owner,
    /// `pid N on host H`), or the directory or its lock file cannot be created, opened or
    /// written (the OS's reason, with its errno).
    pub fn acquire(dir: &Path, name: &str) -> Result<Self, LockError> {
        fs::create_dir_all(dir)
            .map_err(|e| LockError::Io(Failure::new(dir, "create the directory", e)))?;
        let path = dir.join(name);
        let io = |op: &'static str| {
            let p = path.clone();
            move |e| LockError::Io(Failure::new(&p, op, e))
        };
        // The file locked must still be the one at `path`: a holder releasing the lock
        // removes it, and whoever had opened it meanwhile locked a removed file.
        loop {
            let mut file = OpenOptions::new()
                .read(true)
                .write(true)
                .create(true)
                .truncate(false)
                .open(&path)
                .map_err(io("create the lock file"))?;
            match file.try_lock() {
                Ok(()) => {}
                Err(fs::TryLockError::WouldBlock) => {
                    // the owner writes its name just after locking: give it a moment
                    let mut text = String::new();
                    for _ in 0..10 {
                        text.clear();
                        let _ = file.rewind();
                        let _ = file.read_to_string(&mut text);
                        if !text.trim().is_empty() {
                            break;
                        }
                        std::thread::sleep(std::time::Duration::from_millis(20));
                    }
                    let owner = Some(text.trim().to_owned()).filter(|t| !t.is_empty());
                    return Err(LockError::InUse { path, owner });
                }
                Err(fs::TryLockError::Error(e)) => return Err(io("lock")(e)),
            }
            if !crate::atomic::same_file(&path, &file) {
                continue;
            }
            let mut old = String::new();
            let _ = file.read_to_string(&mut old);
            let stale = Some(old.trim().to_owned()).filter(|t| !t.is_empty());
            file.set_len(0).map_err(io("write the lock file"))?;
            file.rewind().map_err(io("write the lock file"))?;
            file.write_all(format!("{}\n", me()).as_bytes())
                .map_err(io("write the lock file"))?;
            return Ok(Self {
                path,
                _file: file,
                stale,
            });
        }
    }
}

impl Drop for DirLock {
    fn drop(&mut self) {
        // removed while still locked: a waiter that opened it re-checks and retries
        let _ = fs::remove_file(&self.path);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_held_lock_refuses_naming_its_owner_a_released_one_is_free() {
        let d = std::env::temp_dir().join(format!("kairos-lock-{}", std::process::id()));
        let _ = fs::remove_dir_all(&d);
        let held = DirLock::acquire(&d, "x.lock");
        assert!(held.is_ok(), "{held:?}");
        match DirLock::acquire(&d, "x.lock") {
            Err(LockError::InUse { owner, .. }) => {
                let owner = owner.unwrap_or_default();
                assert!(
                    owner.contains(&format!("pid {}", std::process::id())),
                    "{owner}"
                );
            }
            other => panic!("a second lock was not refused: {other:?}"),
        }
        drop(held);
        assert!(!d.join("x.lock").exists());
        // a lock file left by a process that died is taken over
        let _ = fs::write(d.join("x.lock"), "pid 999999 on host gone\n");
        let again = DirLock::acquire(&d, "x.lock");
        assert_eq!(
            again.as_ref().ok().and_then(|l| l.stale.clone()).as_deref(),
            Some("pid 999999 on host gone")
        );
        drop(again);
        let _ = fs::remove_dir_all(&d);
    }
}
