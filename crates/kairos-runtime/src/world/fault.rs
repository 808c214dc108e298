//! An arm process's exit status in words, for its [`Fault`](kairos_contract::Fault).

/// An exit status in words (`signal 9 (SIGKILL)`, `exit code 3`).
pub fn describe(status: std::process::ExitStatus) -> String {
    use std::os::unix::process::ExitStatusExt;
    if let Some(sig) = status.signal() {
        let name = match sig {
            9 => " (SIGKILL)",
            15 => " (SIGTERM)",
            2 => " (SIGINT)",
            6 => " (SIGABRT)",
            11 => " (SIGSEGV)",
            _ => "",
        };
        format!("killed by signal {sig}{name}")
    } else {
        match status.code() {
            Some(c) => format!("exited with code {c}"),
            None => "exited".to_owned(),
        }
    }
}
