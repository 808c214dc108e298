//! The symbolic names of the errors a write meets (`ENOSPC`), so a message says which.

/// The symbolic name of an OS error number, if it is one a file operation meets.
pub fn name(code: i32) -> Option<&'static str> {
    Some(match code {
        libc::EPERM => "EPERM",
        libc::ENOENT => "ENOENT",
        libc::EIO => "EIO",
        libc::EBADF => "EBADF",
        libc::EAGAIN => "EAGAIN",
        libc::EACCES => "EACCES",
        libc::EBUSY => "EBUSY",
        libc::EEXIST => "EEXIST",
        libc::EXDEV => "EXDEV",
        libc::ENODEV => "ENODEV",
        libc::ENOTDIR => "ENOTDIR",
        libc::EISDIR => "EISDIR",
        libc::EINVAL => "EINVAL",
        libc::ENFILE => "ENFILE",
        libc::EMFILE => "EMFILE",
        libc::ETXTBSY => "ETXTBSY",
        libc::EFBIG => "EFBIG",
        libc::ENOSPC => "ENOSPC",
        libc::ESPIPE => "ESPIPE",
        libc::EROFS => "EROFS",
        libc::EMLINK => "EMLINK",
        libc::EPIPE => "EPIPE",
        libc::ENAMETOOLONG => "ENAMETOOLONG",
        libc::ENOTEMPTY => "ENOTEMPTY",
        libc::ELOOP => "ELOOP",
        libc::EDQUOT => "EDQUOT",
        libc::ESTALE => "ESTALE",
        _ => return None,
    })
}

/// An I/O error as a message names it: `No space left on device (ENOSPC, os error 28)`.
pub fn describe(e: &std::io::Error) -> String {
    match e.raw_os_error() {
        Some(code) => {
            let text = std::io::Error::from_raw_os_error(code).to_string();
            // std's text ends in "(os error N)": put the name beside the number
            let plain = text
                .strip_suffix(&format!(" (os error {code})"))
                .unwrap_or(&text);
            match name(code) {
                Some(n) => format!("{plain} ({n}, os error {code})"),
                None => format!("{plain} (os error {code})"),
            }
        }
        None => e.to_string(),
    }
}

#[cfg(test)]
mod tests {
    use super::describe;

    #[test]
    fn an_errno_is_named_beside_its_number() {
        let e = std::io::Error::from_raw_os_error(libc::ENOSPC);
        assert_eq!(
            describe(&e),
            "No space left on device (ENOSPC, os error 28)"
        );
        let other = std::io::Error::other("boom");
        assert_eq!(describe(&other), "boom");
    }
}
