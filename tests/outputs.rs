//! What a run writes is never lost, overwritten or passed off as finished (issue 22): one
//! test per way a new user found to lose it — overlapping output paths, special files and
//! symlinks, a full disk (for a run and for a sweep, then resumed), paths that cannot be
//! written, two sweeps in one directory, names that cannot name files, a finished log in
//! the way. Each asserts the exit code, the message and the state of every file after.
//!
//! A full disk is a 2 MB tmpfs where the test may mount one (root with CAP_SYS_ADMIN, as
//! on the CI machine), else a per-file size limit (`prlimit --fsize`, EFBIG instead of
//! ENOSPC); each test prints which it used.

#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{cli, kairos_texts, scratch};
use kairos_test_support::scenario_path;
use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

fn s(p: &Path) -> String {
    p.display().to_string()
}

fn four_arms() -> String {
    s(&scenario_path("cell/four-arms.toml"))
}

/// Every file under `dir`, relative, sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        let Ok(rd) = std::fs::read_dir(&d) else {
            continue;
        };
        for e in rd.flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(s(p.strip_prefix(dir).unwrap()));
            }
        }
    }
    out.sort();
    out
}

/// A file system that fills up: a tmpfs mounted at a scratch directory (unmounted when
/// dropped), or, where this process may not mount (or `KAIROS_TEST_NO_MOUNT` is set), a
/// per-file size limit on the command.
enum Disk {
    Tmpfs(common::Scratch),
    Limit(common::Scratch, u64),
}

impl Disk {
    /// `bytes` of room at a new directory `name` (or, without a tmpfs, at most `per_file`
    /// bytes per file).
    fn small(name: &str, bytes: u64, per_file: u64) -> Self {
        let dir = scratch(name);
        // KAIROS_TEST_NO_MOUNT=1 tries the fallback where mounting would work
        let may_mount = std::env::var_os("KAIROS_TEST_NO_MOUNT").is_none();
        let mounted = may_mount && mount_tmpfs(&dir, &format!("size={bytes}"));
        if mounted {
            eprintln!("{name}: a full disk is a tmpfs of {bytes} bytes");
            Self::Tmpfs(dir)
        } else {
            eprintln!("{name}: cannot mount here: a full disk is `prlimit --fsize={per_file}`");
            Self::Limit(dir, per_file)
        }
    }

    fn dir(&self) -> &Path {
        match self {
            Self::Tmpfs(d) | Self::Limit(d, _) => d,
        }
    }

    /// The error a full disk gives.
    fn errno(&self) -> &'static str {
        match self {
            Self::Tmpfs(_) => "ENOSPC",
            Self::Limit(..) => "EFBIG",
        }
    }

    /// `kairos ARGS` on the full disk.
    fn kairos(&self, args: &[&str]) -> Output {
        let mut c = match self {
            Self::Tmpfs(_) => cli().command(),
            Self::Limit(_, bytes) => {
                let mut c = Command::new("prlimit");
                c.arg(format!("--fsize={bytes}"))
                    .arg("--")
                    .arg(env!("CARGO_BIN_EXE_kairos"));
                c
            }
        };
        c.args(args).output().unwrap()
    }

    /// Frees the disk (a larger tmpfs, or no limit from now on).
    fn grow(&mut self) {
        match self {
            Self::Tmpfs(d) => {
                let ok = Command::new("mount")
                    .args(["-o", "remount,size=64m"])
                    .arg(&**d)
                    .status()
                    .is_ok_and(|st| st.success());
                assert!(ok, "cannot remount {}", d.display());
            }
            Self::Limit(_, bytes) => *bytes = u64::MAX / 2,
        }
    }
}

impl Drop for Disk {
    fn drop(&mut self) {
        if let Self::Tmpfs(d) = self {
            let _ = Command::new("umount").arg("-l").arg(&**d).status();
        }
    }
}

/// Mounts a tmpfs with `opts` at `dir`; whether this process could.
fn mount_tmpfs(dir: &Path, opts: &str) -> bool {
    Command::new("mount")
        .args(["-t", "tmpfs", "-o", opts, "tmpfs"])
        .arg(dir)
        .stderr(Stdio::null())
        .status()
        .is_ok_and(|st| st.success())
}

fn texts(out: &Output) -> (i32, String, String) {
    kairos_test_support::cli::texts(out)
}

/// The summary without what differs between runs (wall time).
fn summary_json(path: &Path) -> serde_json::Value {
    let mut v: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    if let Some(o) = v.as_object_mut() {
        o.remove("runtime");
    }
    v
}

#[test]
fn overlapping_outputs_are_refused_before_the_run() {
    let d = scratch("out-overlap");
    let o = d.join("o");
    let cell = four_arms();
    for (args, words) in [
        (
            vec!["--log", "o/e.mcap", "--summary", "o/e.mcap.partial"],
            "--summary and --log overlap: o/e.mcap.partial and o/e.mcap (its .partial) are the same file: give them different paths",
        ),
        (
            vec!["--log", "o/x", "--summary", "o/x"],
            "--summary and --log overlap: o/x and o/x are the same file: give them different paths",
        ),
        (
            vec!["--csv", "o/c", "--summary", "o/c/a1.csv", "--no-log"],
            "--summary and --csv overlap: o/c/a1.csv and o/c/a1.csv are the same file: give them different paths",
        ),
        (
            vec!["--summary", "o/s", "--csv", "o/s", "--no-log"],
            "--csv and --summary overlap: o/s is --csv's directory, and --summary would write it as a file",
        ),
    ] {
        let mut all = vec!["run", cell.as_str(), "--in-process"];
        all.extend(args.iter().copied());
        let out = cli().command().args(&all).current_dir(&d).output().unwrap();
        let (code, stdout, err) = texts(&out);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert_eq!(err.trim_end(), format!("kairos: {words}"));
        assert!(stdout.is_empty(), "{args:?}: ran before refusing: {stdout}");
        assert!(!o.exists(), "{args:?}: left {:?}", files(&o));
    }
}

#[test]
fn special_files_are_never_replaced_and_symlinks_are_written_through() {
    use std::os::unix::fs::FileTypeExt;
    let d = scratch("out-special");
    let cell = four_arms();
    // a character device
    let (code, _, err) = kairos_texts(&["run", &cell, "--in-process", "--log", "/dev/null"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--log /dev/null: is a character device: kairos writes only regular files and never replaces a special file"),
        "{err}"
    );
    assert!(
        std::fs::metadata("/dev/null")
            .unwrap()
            .file_type()
            .is_char_device()
    );
    // a FIFO: refused at once, not opened (which would block)
    let fifo = d.join("fifo");
    assert!(
        Command::new("mkfifo")
            .arg(&fifo)
            .status()
            .unwrap()
            .success()
    );
    let f = s(&fifo);
    for args in [
        vec!["run", &cell, "--in-process", "--log", &f],
        vec!["run", &cell, "--in-process", "--no-log", "--summary", &f],
        vec!["run", &cell, "--in-process", "--no-log", "--csv", &f],
    ] {
        let t0 = Instant::now();
        let (code, _, err) = kairos_texts(&args);
        let flag = args.join(" ");
        assert_eq!(code, 2, "{flag}: {err}");
        assert!(err.contains("is a FIFO"), "{err}");
        assert!(t0.elapsed() < Duration::from_secs(60));
        assert!(std::fs::metadata(&fifo).unwrap().file_type().is_fifo());
    }
    // a symlink: the log goes to its target (said on stderr), the link stays a link
    let target = d.join("target.mcap");
    let link = d.join("link.mcap");
    std::os::unix::fs::symlink("target.mcap", &link).unwrap();
    let (code, stdout, err) = kairos_texts(&["run", &cell, "--in-process", "--log", &s(&link)]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains(&format!(
            "--log {} is a symlink: writing its target {}",
            link.display(),
            target.display()
        )),
        "{err}"
    );
    assert!(
        stdout.contains(&format!("log: {}", target.display())),
        "{stdout}"
    );
    assert!(
        std::fs::symlink_metadata(&link)
            .unwrap()
            .file_type()
            .is_symlink()
    );
    let (code, out, err) = kairos_texts(&["inspect", &s(&link)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("matches the run's own summary: yes"), "{out}");
}

#[test]
fn a_full_disk_fails_the_run_naming_every_output_and_leaves_no_file_cut_short() {
    let cell = four_arms();
    // the same run with room: what every complete file holds
    let clean = scratch("out-full-clean");
    let args = |dir: &Path| {
        vec![
            "run".to_owned(),
            cell.clone(),
            "--in-process".into(),
            "--log".into(),
            s(&dir.join("e.mcap")),
            "--summary".into(),
            s(&dir.join("s.json")),
            "--csv".into(),
            s(&dir.join("c")),
        ]
    };
    let a: Vec<String> = args(&clean);
    let (code, _, err) = kairos_texts(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(code, 0, "{err}");
    let disk = Disk::small("out-full", 2 << 20, 2 << 20);
    let a = args(disk.dir());
    let out = disk.kairos(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (code, _, err) = texts(&out);
    assert_eq!(code, 1, "{err}");
    let line = err.lines().last().unwrap_or_default();
    assert!(line.contains("output(s) could not be written"), "{err}");
    // every output that is not complete under its final name is named, with its errno
    let mut failed = 0;
    for (name, label) in [
        ("s.json", "summary: "),
        ("c/a1.csv", "csv: "),
        ("c/a2.csv", "csv: "),
        ("c/a3.csv", "csv: "),
        ("c/a4.csv", "csv: "),
        ("e.mcap", "log: "),
    ] {
        let p = disk.dir().join(name);
        if p.exists() {
            // complete: the same bytes as with room (the summary: the same figures; the
            // log: a log that inspects clean)
            match name {
                "s.json" => assert_eq!(summary_json(&p), summary_json(&clean.join(name))),
                "e.mcap" => {
                    let (code, out, err) = kairos_texts(&["inspect", &s(&p)]);
                    assert_eq!(code, 0, "{err}");
                    assert!(out.contains("matches the run's own summary: yes"));
                }
                _ => assert_eq!(
                    std::fs::read(&p).unwrap(),
                    std::fs::read(clean.join(name)).unwrap(),
                    "{name} is not complete"
                ),
            }
        } else {
            failed += 1;
            let partial = format!("{}.partial", p.display());
            assert!(
                line.contains(&format!("{label}{partial}: cannot write"))
                    || line.contains(&format!("{label}{partial}: flush"))
                    || line.contains(&format!("{label}{partial}: finish")),
                "{name} missing and not named: {line}"
            );
        }
    }
    assert!(failed > 0, "nothing failed on a full disk: {err}");
    // where the free space is known (a tmpfs), CSV files that cannot fit are refused
    // before the run
    if let Disk::Tmpfs(_) = disk {
        let tiny = Disk::small("out-tiny", 64 << 10, 64 << 10);
        let csv = s(&tiny.dir().join("c"));
        let (code, _, err) =
            texts(&tiny.kairos(&["run", &cell, "--in-process", "--no-log", "--csv", &csv]));
        assert_eq!(code, 2, "{err}");
        assert!(
            err.contains("--csv: ")
                && err.contains("byte(s) free, and these outputs need at least"),
            "{err}"
        );
        assert!(files(tiny.dir()).is_empty());
    }
    assert!(line.contains(disk.errno()), "{line}");
    // no .partial is left but the log's (kept, recoverable, and said so)
    for f in files(disk.dir()) {
        if f.ends_with(".partial") {
            assert_eq!(f, "e.mcap.partial", "left {f}");
            assert!(line.contains("kairos log recover"), "{line}");
        }
    }
}

/// A sweep file over the paper case: 6 variants, each with a run log of ~0.9 MB.
fn sweep_file(dir: &Path, name: &str, repeats: u32) -> PathBuf {
    let text = format!(
        "name = \"{name}\"\nbase = {:?}\nrepeats = {repeats}\nseed = 7\n\n[[axes]]\npath = \"arms[0].tasks[0].t_f\"\nvalues = [2.0, 3.0, 4.0]\n\n[[axes]]\npath = \"arms[0].controller.p\"\nvalues = [2.0, 8.0]\n",
        s(&scenario_path("paper/case1.toml"))
    );
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_sweep_stops_on_a_full_disk_and_resumed_equals_a_clean_run() {
    let d = scratch("out-sweep-full");
    let file = sweep_file(&d, "disk", 1);
    let clean = d.join("clean");
    let (code, _, err) = kairos_texts(&[
        "sweep",
        &s(&file),
        "--out",
        &s(&clean),
        "--logs",
        "--threads",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    // the tmpfs fills at the third log; the size limit stops the first
    let mut disk = Disk::small("out-sweep-disk", 2 << 20, 300 << 10);
    let out_dir = disk.dir().join("s");
    let args = [
        "sweep",
        &s(&file),
        "--out",
        &s(&out_dir),
        "--logs",
        "--threads",
        "2",
    ];
    let (code, stdout, err) = texts(&disk.kairos(&args));
    assert_eq!(code, 1, "{stdout}{err}");
    assert!(
        err.contains("kairos: sweep stopped: ")
            && err.contains(disk.errno())
            && err.contains("run it again with --resume"),
        "{err}"
    );
    // not finished: no result table under its final name, no row blaming the variant
    for f in ["results.jsonl", "results.csv", "wall.csv"] {
        assert!(!out_dir.join(f).exists(), "{f} written by a stopped sweep");
    }
    let journal = std::fs::read_to_string(out_dir.join("journal.jsonl")).unwrap_or_default();
    assert!(
        !journal.contains("log: "),
        "a failed log became a row: {journal}"
    );
    disk.grow();
    let mut resume = args.to_vec();
    resume.push("--resume");
    let (code, _, err) = texts(&disk.kairos(&resume));
    assert_eq!(code, 0, "{err}");
    for f in ["results.jsonl", "results.csv", "sweep.json", "inputs.json"] {
        assert_eq!(
            std::fs::read(out_dir.join(f)).unwrap(),
            std::fs::read(clean.join(f)).unwrap(),
            "{f} differs from a clean run"
        );
    }
    assert_eq!(files(&out_dir.join("logs")), files(&clean.join("logs")));
}

#[test]
fn an_output_path_that_cannot_be_written_is_refused_before_the_run() {
    let d = scratch("out-unwritable");
    let cell = four_arms();
    let plain = d.join("plain");
    std::fs::write(&plain, "x").unwrap();
    let cases: Vec<(String, String)> = vec![
        (s(&d), format!("--summary {}: is a directory", d.display())),
        (
            s(&plain.join("s.json")),
            format!(
                "--summary {}: {} is a regular file, not a directory",
                plain.join("s.json").display(),
                plain.display()
            ),
        ),
    ];
    for (path, words) in &cases {
        let (code, stdout, err) =
            kairos_texts(&["run", &cell, "--in-process", "--no-log", "--summary", path]);
        assert_eq!(code, 2, "{err}");
        assert_eq!(err.trim_end(), format!("kairos: {words}"));
        assert!(stdout.is_empty(), "ran first: {stdout}");
    }
    // a read-only mount (root writes through permissions; a read-only mount stops it)
    let ro = d.join("ro");
    std::fs::create_dir_all(&ro).unwrap();
    let mounted = mount_tmpfs(&ro, "ro,size=1m");
    if !mounted {
        // not root: a directory without write permission
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&ro, std::fs::Permissions::from_mode(0o555)).unwrap();
        eprintln!("cannot mount: a read-only directory (mode 555) instead");
    }
    let target = ro.join("sub/s.json");
    let (code, stdout, err) = kairos_texts(&[
        "run",
        &cell,
        "--in-process",
        "--no-log",
        "--summary",
        &s(&target),
    ]);
    if mounted {
        let _ = Command::new("umount").arg("-l").arg(&ro).status();
    }
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!(
            "--summary {}: cannot write in {}",
            target.display(),
            ro.display()
        )) && (err.contains("EROFS") || err.contains("EACCES")),
        "{err}"
    );
    assert!(stdout.is_empty(), "ran first: {stdout}");
}

#[test]
fn a_sweep_directory_is_locked_while_in_use_and_a_dead_owners_lock_is_taken_over() {
    let d = scratch("out-lock");
    let file = sweep_file(&d, "locked", 15);
    let out_dir = d.join("s");
    let mut first = cli()
        .command()
        .args(["sweep", &s(&file), "--out", &s(&out_dir), "--threads", "1"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let lock = out_dir.join("sweep.lock");
    let t0 = Instant::now();
    while !std::fs::read_to_string(&lock).is_ok_and(|t| t.contains("pid")) {
        assert!(t0.elapsed() < Duration::from_secs(120), "no lock file");
        std::thread::sleep(Duration::from_millis(20));
    }
    // held still (not finishing on a fast machine) while the second is tried
    let pid = first.id().to_string();
    assert!(
        Command::new("kill")
            .args(["-STOP", &pid])
            .status()
            .unwrap()
            .success()
    );
    let (code, _, err) = kairos_texts(&["sweep", &s(&file), "--out", &s(&out_dir), "--resume"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!("{}: in use by pid {pid}", out_dir.display())),
        "{err}"
    );
    // killed, it cannot release anything: its lock is free, and the resume takes it
    first.kill().unwrap();
    first.wait().unwrap();
    assert!(lock.exists());
    let (code, out, err) = kairos_texts(&[
        "sweep",
        &s(&file),
        "--out",
        &s(&out_dir),
        "--resume",
        "--threads",
        "2",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        err.contains(&format!("took over the lock of pid {pid}")),
        "{err}"
    );
    assert!(out.contains("sweep locked: 90/90 variant(s)"), "{out}");
    assert!(!lock.exists(), "the lock outlived its sweep");
}

#[test]
fn names_that_cannot_name_a_file_are_refused_at_load_by_check_and_run_alike() {
    let d = scratch("out-names");
    let text = std::fs::read_to_string(scenario_path("cell/handover.toml")).unwrap();
    for (escaped, shown) in [("\\n", "'\\n'"), ("\\t", "'\\t'"), ("\\u0000", "'\\0'")] {
        let bad = text.replacen("name = \"left\"", &format!("name = \"le{escaped}ft\""), 1);
        assert_ne!(bad, text);
        let p = d.join("names.toml");
        std::fs::write(&p, &bad).unwrap();
        let line = bad
            .lines()
            .position(|l| l.contains(&format!("le{escaped}ft")))
            .unwrap()
            + 1;
        let want = format!(
            "kairos: {}:{line}:8: arms[0].name: holds the control character {shown}: a name is one line of printable text (it names files and channels)",
            p.display()
        );
        for args in [
            vec!["check", p.to_str().unwrap()],
            vec![
                "run",
                p.to_str().unwrap(),
                "--in-process",
                "--no-log",
                "--csv",
            ],
        ] {
            let mut args = args;
            let csv = s(&d.join("csv"));
            if args[0] == "run" {
                args.push(&csv);
            }
            let (code, stdout, err) = kairos_texts(&args);
            assert_eq!(code, 2, "{args:?}: {err}");
            assert_eq!(err.lines().next(), Some(want.as_str()), "{args:?}");
            assert!(stdout.is_empty() || args[0] == "check", "{stdout}");
            assert!(!d.join("csv").exists());
        }
    }
}

#[test]
fn a_finished_log_is_not_replaced_without_force() {
    let d = scratch("out-force");
    let log = d.join("run.mcap");
    let cell = four_arms();
    let (code, _, err) = kairos_texts(&["run", &cell, "--in-process", "--log", &s(&log)]);
    assert_eq!(code, 0, "{err}");
    let before = std::fs::read(&log).unwrap();
    let (code, stdout, err) = kairos_texts(&["run", &cell, "--in-process", "--log", &s(&log)]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(
        err.trim_end(),
        format!(
            "kairos: --log {}: exists, and a run log is never replaced: give another path, or --force to replace it",
            log.display()
        )
    );
    assert!(stdout.is_empty());
    assert_eq!(std::fs::read(&log).unwrap(), before, "the log was touched");
    let (code, _, err) =
        kairos_texts(&["run", &cell, "--in-process", "--log", &s(&log), "--force"]);
    assert_eq!(code, 0, "{err}");
    let (code, out, err) = kairos_texts(&["inspect", &s(&log)]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("matches the run's own summary: yes"), "{out}");
    assert_eq!(files(&d), vec!["run.mcap".to_owned()]);
}

#[test]
fn a_sweep_row_is_reproduced_by_running_the_scenario_sweep_show_prints() {
    let d = scratch("out-show");
    let file = sweep_file(&d, "show", 1);
    let out_dir = d.join("s");
    let (code, _, err) = kairos_texts(&["sweep", &s(&file), "--out", &s(&out_dir)]);
    assert_eq!(code, 0, "{err}");
    // the file may go: the directory keeps what the sweep ran
    std::fs::remove_file(&file).unwrap();
    let rows = std::fs::read_to_string(out_dir.join("results.jsonl")).unwrap();
    let mut ok = 0;
    for line in rows.lines() {
        let row: serde_json::Value = serde_json::from_str(line).unwrap();
        if row["status"] != "ok" {
            continue;
        }
        ok += 1;
        let i = row["index"].as_u64().unwrap();
        let (code, text, err) = kairos_texts(&["sweep", "show", &s(&out_dir), &i.to_string()]);
        assert_eq!(code, 0, "{err}");
        assert!(
            text.starts_with(&format!("# variant {i} of sweep \"show\"")),
            "{text}"
        );
        let v = d.join(format!("v{i}.toml"));
        std::fs::write(&v, &text).unwrap();
        let sum = d.join(format!("v{i}.json"));
        let (code, _, err) = kairos_texts(&[
            "run",
            &s(&v),
            "--in-process",
            "--no-log",
            "--summary",
            &s(&sum),
        ]);
        assert_eq!(code, 0, "{err}");
        let mine = summary_json(&sum);
        assert_eq!(mine, row["summary"], "variant {i}: the run is not the row");
    }
    assert!(ok > 0, "no ok row to reproduce: {rows}");
    let (code, _, err) = kairos_texts(&["sweep", "show", &s(&out_dir), "6"]);
    assert_eq!(code, 2);
    assert_eq!(
        err.trim_end(),
        "kairos: INDEX 6: the sweep has variants 0 to 5"
    );
}

#[test]
fn inspect_of_a_partial_log_says_unfinished_and_whether_its_writer_lives() {
    let d = scratch("out-unfinished");
    // the handover, run on long after its arrivals: a log being written for seconds
    let text = std::fs::read_to_string(scenario_path("cell/handover.toml")).unwrap();
    let long = format!("duration = 300.0\n{text}");
    let cell = d.join("long.toml");
    std::fs::write(&cell, long).unwrap();
    let log = d.join("long.mcap");
    let mut run = cli()
        .command()
        .args(["run", &s(&cell), "--in-process", "--log", &s(&log)])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let partial = d.join("long.mcap.partial");
    let t0 = Instant::now();
    // its preamble flushed: the writer holds the lock from before its first byte
    while std::fs::metadata(&partial).map_or(0, |m| m.len()) == 0 {
        assert!(t0.elapsed() < Duration::from_secs(120), "no .partial");
        std::thread::sleep(Duration::from_millis(20));
    }
    let (code, _, live) = kairos_texts(&["inspect", &s(&partial)]);
    run.kill().unwrap();
    run.wait().unwrap();
    assert_eq!(code, 2, "{live}");
    assert!(
        live.contains("unfinished") && live.contains("a run is still writing it"),
        "{live}"
    );
    let (code, _, dead) = kairos_texts(&["inspect", &s(&partial)]);
    assert_eq!(code, 2, "{dead}");
    assert!(
        dead.contains("unfinished") && dead.contains("its writer stopped before finishing it"),
        "{dead}"
    );
    // and the next run to that log is told what the file is
    let (code, _, err) = kairos_texts(&["run", &s(&cell), "--in-process", "--log", &s(&log)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("the unfinished log of a run that stopped: recover it"),
        "{err}"
    );
}

/// A sweep over `count` values of the paper case's t_f, `repeats` each.
fn tf_sweep(dir: &Path, name: &str, count: usize, repeats: u32) -> PathBuf {
    let values: Vec<String> = (0..count)
        .map(|i| format!("{:.1}", 2.0 + 0.1 * i as f64))
        .collect();
    let text = format!(
        "name = \"{name}\"\nbase = {:?}\nrepeats = {repeats}\nseed = 3\n\n[[axes]]\npath = \"arms[0].tasks[0].t_f\"\nvalues = [{}]\n",
        s(&scenario_path("paper/case1.toml")),
        values.join(", ")
    );
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn a_sweep_report_fits_a_screen_whatever_the_number_of_axis_values() {
    let d = scratch("out-report");
    let mut lengths = Vec::new();
    for (name, count, repeats, note) in [
        ("few", 3, 1, "3 value(s) of one row each: not listed"),
        ("many", 25, 1, "25 value(s) of one row each: not listed"),
        (
            "many-repeated",
            25,
            2,
            "25 value(s) of several rows each: more than 20, not listed",
        ),
    ] {
        let file = tf_sweep(&d, name, count, repeats);
        let out_dir = d.join(name);
        let (code, out, err) = kairos_texts(&["sweep", &s(&file), "--out", &s(&out_dir)]);
        assert_eq!(code, 0, "{err}");
        assert!(out.contains(note), "{name}: {out}");
        lengths.push(out.lines().count());
        // the JSON report keeps every value
        let json = d.join(format!("{name}.json"));
        let (code, _, err) = kairos_texts(&["sweep", "report", &s(&out_dir), "--json", &s(&json)]);
        assert_eq!(code, 0, "{err}");
        let report: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(&json).unwrap()).unwrap();
        assert_eq!(report["axes"][0]["groups"].as_array().unwrap().len(), count);
    }
    assert!(
        lengths.iter().all(|&n| n == lengths[0]),
        "the report grows with the values: {lengths:?}"
    );
}

#[test]
fn merge_of_the_parent_of_the_shards_takes_the_shards_in_it() {
    let d = scratch("out-merge");
    let file = sweep_file(&d, "sharded", 1);
    let whole = d.join("whole");
    let (code, _, err) = kairos_texts(&["sweep", &s(&file), "--out", &s(&whole)]);
    assert_eq!(code, 0, "{err}");
    let parts = d.join("parts");
    for i in 0..2 {
        let shard = format!("{i}/2");
        let (code, _, err) =
            kairos_texts(&["sweep", &s(&file), "--out", &s(&parts), "--shard", &shard]);
        assert_eq!(code, 0, "{err}");
    }
    // into the parent itself, then again elsewhere: the shards inside are taken each time
    for merged in [parts.clone(), d.join("merged")] {
        let (code, out, err) = kairos_texts(&["sweep", "merge", &s(&parts), "--out", &s(&merged)]);
        assert_eq!(code, 0, "{err}");
        assert!(out.starts_with("merged 2 shard(s), 6 variant(s)"), "{out}");
        for f in ["results.jsonl", "results.csv", "sweep.json"] {
            assert_eq!(
                std::fs::read(merged.join(f)).unwrap(),
                std::fs::read(whole.join(f)).unwrap(),
                "{f}"
            );
        }
    }
    // never into one of the shards
    let shard0 = parts.join("shard-0");
    let (code, _, err) = kairos_texts(&["sweep", "merge", &s(&parts), "--out", &s(&shard0)]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("a shard to merge: merge into another --out"),
        "{err}"
    );
}

#[test]
fn a_sweep_report_reads_a_read_only_directory_and_outputs_never_collide() {
    let d = scratch("out-report-ro");
    let file = sweep_file(&d, "ro", 1);
    let out_dir = d.join("s");
    let (code, _, err) = kairos_texts(&["sweep", &s(&file), "--out", &s(&out_dir)]);
    assert_eq!(code, 0, "{err}");
    // a sweep's --json and --plot at one path: refused before the sweep runs
    let (code, stdout, err) = kairos_texts(&[
        "sweep",
        &s(&file),
        "--out",
        &s(&d.join("s2")),
        "--json",
        &s(&d.join("x")),
        "--plot",
        &s(&d.join("x")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("--plot and --json overlap") || err.contains("--json and --plot overlap"),
        "{err}"
    );
    assert!(stdout.is_empty() && !d.join("s2").exists());
    // the report's JSON cannot take one of the sweep's own files
    let (code, _, err) = kairos_texts(&[
        "sweep",
        "report",
        &s(&out_dir),
        "--json",
        &s(&out_dir.join("results.jsonl")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("DIR and --json overlap"), "{err}");
    // an archived sweep (read-only) still reports
    let ro = d.join("ro");
    std::fs::create_dir_all(&ro).unwrap();
    let mounted = mount_tmpfs(&ro, "size=4m");
    let archived = ro.join("s");
    std::fs::create_dir_all(&archived).unwrap();
    for f in ["sweep.json", "results.jsonl", "results.csv", "wall.csv"] {
        std::fs::copy(out_dir.join(f), archived.join(f)).unwrap();
    }
    if mounted {
        let ok = Command::new("mount")
            .args(["-o", "remount,ro"])
            .arg(&ro)
            .status()
            .is_ok_and(|st| st.success());
        assert!(ok);
    } else {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(&archived, std::fs::Permissions::from_mode(0o555)).unwrap();
        eprintln!("cannot mount: a read-only directory (mode 555) instead");
    }
    let (code, out, err) = kairos_texts(&["sweep", "report", &s(&archived)]);
    if mounted {
        let _ = Command::new("umount").arg("-l").arg(&ro).status();
    }
    assert_eq!(code, 0, "{err}");
    assert!(out.starts_with("report ro (6 variant(s))"), "{out}");
}

#[test]
fn a_symlink_among_a_directory_outputs_files_is_refused() {
    let d = scratch("out-csv-link");
    let csv = d.join("c");
    std::fs::create_dir_all(&csv).unwrap();
    let elsewhere = d.join("elsewhere.csv");
    std::fs::write(&elsewhere, "keep me\n").unwrap();
    std::os::unix::fs::symlink(&elsewhere, csv.join("a2.csv")).unwrap();
    let (code, stdout, err) = kairos_texts(&[
        "run",
        &four_arms(),
        "--in-process",
        "--no-log",
        "--csv",
        &s(&csv),
    ]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(
        err.trim_end(),
        format!(
            "kairos: --csv {}: {}: is a symlink: the files of a directory output are not written through links (remove it)",
            csv.display(),
            csv.join("a2.csv").display()
        )
    );
    assert!(stdout.is_empty());
    assert_eq!(std::fs::read_to_string(&elsewhere).unwrap(), "keep me\n");
}
