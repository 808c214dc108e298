//! Records the git commit the binary is built from: `KAIROS_GIT_COMMIT` for run logs,
//! `KAIROS_VERSION` for `kairos --version`.
fn main() {
    println!("cargo:rerun-if-changed=.git/HEAD");
    println!("cargo:rerun-if-changed=.git/refs/heads");
    let commit = std::process::Command::new("git")
        .args(["rev-parse", "--short=12", "HEAD"])
        .output()
        .ok()
        .filter(|o| o.status.success())
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_owned())
        .unwrap_or_default();
    println!("cargo:rustc-env=KAIROS_GIT_COMMIT={commit}");
    let version = std::env::var("CARGO_PKG_VERSION").unwrap_or_default();
    let built_from = if commit.is_empty() {
        "an unknown commit".to_owned()
    } else {
        format!("git {commit}")
    };
    println!("cargo:rustc-env=KAIROS_VERSION={version} ({built_from})");
}
