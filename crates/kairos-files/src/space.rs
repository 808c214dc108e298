//! Free space on a file system (`statvfs`), for the outputs whose size can be known.
#![allow(unsafe_code)]

use std::ffi::CString;
use std::os::unix::ffi::OsStrExt;
use std::path::Path;

/// Bytes an unprivileged writer may still use on the file system holding `path`, if it
/// says.
pub fn available(path: &Path) -> Option<u64> {
    let c = CString::new(path.as_os_str().as_bytes()).ok()?;
    // SAFETY: `statvfs` is plain data, all zeros is a valid value; `c` is a valid
    // NUL-terminated string that outlives the call, and `s` a valid out-pointer.
    let mut s: libc::statvfs = unsafe { std::mem::zeroed() };
    let r = unsafe { libc::statvfs(c.as_ptr(), &mut s) };
    // a file system that reports no blocks at all (some FUSE mounts) does not know
    (r == 0 && s.f_blocks > 0).then(|| (s.f_bavail as u64).saturating_mul(s.f_frsize as u64))
}
