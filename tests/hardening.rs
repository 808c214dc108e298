//! Hostile inputs (issue 12; the outputs' half, issue 22, is `tests/outputs.rs`): files
//! whose counts would exhaust memory or time, absurd but finite numbers, special files, a run that misses its goal, a closed stdout. Each is
//! refused where it enters, with exit 2 and one located line, or reported as what it is —
//! never a panic, an abort, a hang or a success.

#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{cli, kairos_texts, scratch};
use kairos_test_support::scenario_path;
use std::path::Path;
use std::process::{Child, Stdio};
use std::time::{Duration, Instant};

fn shipped(rel: &str) -> String {
    std::fs::read_to_string(scenario_path(rel)).unwrap()
}

/// `text` with `from` replaced once by `to` (which must be there).
fn sub(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from:?} not in the text");
    text.replacen(from, to, 1)
}

fn write(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.display().to_string()
}

/// Waits for a child at most `limit`; kills it and fails if it is still running then.
fn finish(mut child: Child, limit: Duration, what: &str) -> (i32, String) {
    let start = Instant::now();
    loop {
        if let Some(status) = child.try_wait().unwrap() {
            let mut err = String::new();
            if let Some(mut e) = child.stderr.take() {
                std::io::Read::read_to_string(&mut e, &mut err).unwrap();
            }
            return (status.code().unwrap_or(-1), err);
        }
        if start.elapsed() > limit {
            let _ = child.kill();
            let _ = child.wait();
            panic!("{what}: still running after {limit:?}");
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// `kairos ARGS` (whose file argument is `file`) is refused: exit 2, one line
/// `kairos: FILE:LINE:COL: FIELD: REASON` with the given field and a reason holding
/// every one of `words`.
fn refused(args: &[&str], file: &str, field: &str, words: &[&str]) {
    let (code, _, err) = kairos_texts(args);
    assert_eq!(code, 2, "{args:?}: exit {code}, stderr: {err}");
    let line = err.trim_end();
    assert_eq!(line.lines().count(), 1, "{args:?}: not one line: {err}");
    let rest = line
        .strip_prefix(&format!("kairos: {file}:"))
        .unwrap_or_else(|| panic!("{args:?}: does not name {file}: {line}"));
    let mut parts = rest.splitn(4, ':');
    let l: usize = parts.next().and_then(|v| v.parse().ok()).expect("line");
    let c: usize = parts.next().and_then(|v| v.parse().ok()).expect("column");
    assert!(l >= 1 && c >= 1);
    assert_eq!(parts.next().map(str::trim), Some(field), "{line}");
    let reason = parts.next().unwrap_or_default();
    for w in words {
        assert!(
            reason.contains(w),
            "{args:?}: reason {reason:?} lacks {w:?}"
        );
    }
}

/// Refused by `kairos run --in-process` and by `kairos schedule` alike.
fn refused_everywhere(dir: &Path, name: &str, text: &str, field: &str, words: &[&str]) {
    let path = write(dir, name, text);
    refused(
        &["run", &path, "--in-process", "--no-log"],
        &path,
        field,
        words,
    );
    refused(&["schedule", &path], &path, field, words);
}

#[test]
fn counts_that_would_exhaust_memory_or_time_are_refused_at_load_naming_the_bound() {
    let dir = scratch("hard-bounds");
    let case1 = shipped("paper/case1.toml");
    let cell = shipped("cell/four-arms.toml");
    let dt = "dt = 0.001                # control period and plant step [s]";
    let cases: Vec<(&str, String, &str, Vec<&str>)> = vec![
        // The hostile tester's aborts: 6e12 and 6e8 ticks.
        (
            "dt-1e-12",
            sub(&case1, dt, "dt = 1e-12"),
            "dt",
            vec!["at least 1e-6 s", "1000000 ticks per run", "got 1e-12"],
        ),
        (
            "dt-1e-8",
            sub(&case1, dt, "dt = 1e-8"),
            "dt",
            vec!["at least 1e-6 s", "got 1e-8"],
        ),
        // The smallest dt, over a duration it cannot cover within the tick bound.
        (
            "dt-1e-6",
            sub(&case1, dt, "dt = 1e-6"),
            "duration",
            vec![
                "6 s is longer than the longest run allowed, 1 s",
                "1000000 ticks per run at dt = 1e-6 s",
            ],
        ),
        (
            "duration-1e9",
            sub(&case1, "duration = 6.0 ", "duration = 1e9 "),
            "duration",
            vec!["1e9 s is longer than the longest run allowed, 1000 s"],
        ),
        (
            "t_f-1e9",
            sub(&case1, "t_f = 5.0 ", "t_f = 1e9 "),
            "arms[0].tasks[0].t_f",
            vec!["longer than the longest run allowed"],
        ),
        // Each time below the bound, their sum over it (no duration: the run settles).
        (
            "late-start",
            sub(&case1, "t_f = 5.0 ", "t_f = 5.0\nstart = 996.0 ").replacen(
                "duration = 6.0 ",
                "",
                1,
            ),
            "arms[0].tasks[0]",
            vec!["arrives at 1001 s", "longest run allowed, 1000 s"],
        ),
        // A scheduled cell (four arms keep the whole tick bound).
        (
            "hold-1e9",
            sub(&cell, "hold = 0.3", "hold = 1e9"),
            "arms[0].tasks[1].hold",
            vec!["1e9 s is longer than the longest run allowed, 1000 s"],
        ),
        (
            "start-1e7",
            sub(
                &cell,
                "goal = [-1.9, 1.2]",
                "goal = [-1.9, 1.2]\nstart = 1e7",
            ),
            "arms[0].tasks[0].start",
            vec!["longer than the longest run allowed"],
        ),
    ];
    for (name, text, field, words) in &cases {
        refused_everywhere(&dir, &format!("{name}.toml"), text, field, words);
    }
    // Arms and tasks: each costs paths, timelines and per-tick work.
    let arm = case1.split("[[arms]]").nth(1).unwrap();
    let mut many = case1.replacen(&format!("[[arms]]{arm}"), "", 1);
    for i in 0..65 {
        many.push_str(&format!(
            "[[arms]]{}",
            arm.replacen("\"arm\"", &format!("\"a{i}\""), 1)
        ));
    }
    refused_everywhere(
        &dir,
        "arms-65.toml",
        &many,
        "arms",
        &["at most 64 arms, got 65"],
    );
    let task = "\n[[arms.tasks]]\ngoal = [0.0, 1.5]\nt_f = 0.01\n";
    let tasks = format!(
        "{}{}",
        case1.replacen("duration = 6.0 ", "", 1),
        task.repeat(100)
    );
    refused_everywhere(
        &dir,
        "tasks-101.toml",
        &tasks,
        "arms[0].tasks",
        &["at most 100 tasks per arm, got 101"],
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn absurd_but_finite_numbers_are_refused_at_load() {
    let dir = scratch("hard-numbers");
    let case1 = shipped("paper/case1.toml");
    let cell = shipped("cell/four-arms.toml");
    let q0 = "q0 = [3.141592653589793, -2.9670597283903604, -1.0471975511965976]";
    let cases: Vec<(&str, String, &str, &str)> = vec![
        // The hostile tester's "success" with an arrival error of 1.06 m.
        (
            "q0-9e18",
            sub(
                &case1,
                q0,
                "q0 = [3.141592653589793, -2.9670597283903604, -9.2e18]",
            ),
            "arms[0].q0[2]",
            "must lie within ±100 rad",
        ),
        (
            "q0-negative-angle",
            sub(&case1, q0, "q0 = [3.141592653589793, -101.0, -1.0]"),
            "arms[0].q0[1]",
            "got -101",
        ),
        (
            "link-length",
            sub(&case1, "length = 1.5", "length = 1.5e6"),
            "arms[0].links[1].length",
            "±1000 m",
        ),
        (
            "mass",
            sub(&case1, "mass = 0.8", "mass = 1e300"),
            "arms[0].links[0].mass",
            "±1e9",
        ),
        (
            "inertia",
            sub(&case1, "inertia = 0.225", "inertia = 5e12"),
            "arms[0].links[1].inertia",
            "±1e9",
        ),
        (
            "base",
            sub(&case1, "base = [0.0, 0.0]", "base = [-3e4, 0.0]"),
            "arms[0].base[0]",
            "±1000 m",
        ),
        (
            "gravity",
            sub(&case1, "gravity = [0.0, -9.81]", "gravity = [0.0, -9.81e4]"),
            "gravity[1]",
            "±1000 m/s^2",
        ),
        (
            "gain",
            sub(&case1, "k3 = [1.0, 1.0, 1.0]", "k3 = [1.0, 1e15, 1.0]"),
            "arms[0].controller.k3[1]",
            "±1e9",
        ),
        (
            "p",
            sub(&case1, "p = 8.0", "p = 1e200"),
            "arms[0].controller.p",
            "±1e9",
        ),
        (
            "joint-target",
            sub(
                &case1,
                "subtask = { kind = \"none\" }",
                "subtask = { kind = \"joint_target\", joint = 1, target = 1e10 }",
            ),
            "arms[0].subtask.target",
            "rad",
        ),
        (
            "tau_max",
            sub(
                &cell,
                "tau_max = [25.0, 8.0, 1.5]",
                "tau_max = [25.0, 8e20, 1.5]",
            ),
            "arms[0].tau_max[1]",
            "±1e9",
        ),
        (
            "obstacle",
            sub(&cell, "center = [-1.6, 1.55]", "center = [-1.6e9, 1.55]"),
            "obstacles[0].center[0]",
            "±1000 m",
        ),
        (
            "margin",
            sub(&cell, "margin = 0.05", "margin = 5e5"),
            "margin",
            "±1000 m",
        ),
        (
            "tolerance",
            sub(&case1, "t_f = 5.0 ", "t_f = 5.0\narrival_tolerance = 1e7 "),
            "arms[0].tasks[0].arrival_tolerance",
            "±1000 m",
        ),
    ];
    for (name, text, field, words) in &cases {
        refused_everywhere(&dir, &format!("{name}.toml"), text, field, &[words]);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_posture_of_1e308_is_refused_at_once_not_after_a_search() {
    let dir = scratch("hard-posture");
    let cell = shipped("cell/four-arms.toml");
    let text = sub(&cell, "q0 = [2.0, -0.8, -0.6]", "q0 = [2.0, 1e308, -0.6]");
    let path = write(&dir, "q0.toml", &text);
    let child = cli()
        .command()
        .args(["schedule", &path])
        .stdout(Stdio::null())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    // Validation reads the file and checks it: no search, no path, no simulation. A
    // minute is a hang even on a machine shared by six builds.
    let (code, err) = finish(child, Duration::from_secs(60), "schedule q0 = 1e308");
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains(&format!("{path}:")) && err.contains("arms[0].q0[1]: must lie within"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// An arm that cannot arrive by the tick bound is refused by the scheduler, located at
/// its task: the certification never simulates past the bound.
#[test]
fn a_schedule_longer_than_the_tick_bound_is_refused() {
    let dir = scratch("hard-schedule");
    let cell = shipped("cell/four-arms.toml");
    // The hold below the bound (1000 s, 999 s before the run settles), the task after it
    // beyond: only the scheduler knows its duration.
    let text = sub(&cell, "hold = 0.3", "hold = 998.5");
    let path = write(&dir, "late.toml", &text);
    let (code, _, err) = kairos_texts(&["schedule", &path]);
    assert_eq!(code, 2, "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains(&format!("kairos: {path}:")), "{err}");
    assert!(
        err.contains("arms[0].tasks[2]: cannot arrive before")
            && err.contains("after the end of the longest run allowed (")
            && err.contains("ticks of dt = 0.001 s"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn special_and_oversized_files_are_refused_without_blocking() {
    let dir = scratch("hard-files");
    let fifo = dir.join("fifo.toml");
    let made = std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap();
    assert!(made.success());
    let fifo = fifo.display().to_string();
    let big = dir.join("big.toml");
    // A comment of 5 MiB: valid TOML, over the 4 MiB bound.
    std::fs::write(&big, format!("# {}\n", "x".repeat(5 << 20))).unwrap();
    let big = big.display().to_string();
    let sweep_base = write(
        &dir,
        "fifo-base.toml",
        "base = \"fifo.toml\"\n[[axes]]\npath = \"dt\"\nvalues = [0.001]\n",
    );
    let out = dir.join("out").display().to_string();
    let cases: Vec<(Vec<&str>, String, &str, &str)> = vec![
        (
            vec!["run", &fifo],
            fifo.clone(),
            "(file)",
            "not a regular file (a FIFO)",
        ),
        (
            vec!["schedule", &fifo],
            fifo.clone(),
            "(file)",
            "not a regular file (a FIFO)",
        ),
        (
            vec!["sweep", &fifo, "--out", &out],
            fifo.clone(),
            "(file)",
            "not a regular file (a FIFO)",
        ),
        (
            vec!["run", "/dev/zero"],
            "/dev/zero".into(),
            "(file)",
            "not a regular file (a character device)",
        ),
        (
            vec!["sweep", "/dev/zero", "--out", &out],
            "/dev/zero".into(),
            "(file)",
            "not a regular file (a character device)",
        ),
        (
            vec!["run", &big],
            big.clone(),
            "(file)",
            "larger than 4194304 bytes",
        ),
        (
            vec!["sweep", &big, "--out", &out],
            big.clone(),
            "(file)",
            "larger than 4194304 bytes",
        ),
        // A sweep's base is read like a scenario; the error names the sweep file's field.
        (
            vec!["sweep", &sweep_base, "--out", &out],
            sweep_base.clone(),
            "base",
            "not a regular file (a FIFO)",
        ),
    ];
    for (args, file, field, reason) in &cases {
        // Nothing may block on the FIFO (nobody writes it): a hang fails the test.
        let child = cli()
            .command()
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (code, err) = finish(child, Duration::from_secs(60), &format!("{args:?}"));
        assert_eq!(code, 2, "{args:?}: {err}");
        let line = err.trim_end();
        assert_eq!(line.lines().count(), 1, "{args:?}: {err}");
        assert!(
            line.starts_with(&format!("kairos: {file}:")) && line.contains(&format!(": {field}: ")),
            "{args:?}: {line}"
        );
        assert!(line.contains(reason), "{args:?}: {line}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn a_task_that_misses_its_arrival_tolerance_fails_the_run_with_exit_4() {
    let dir = scratch("hard-miss");
    let case1 = shipped("paper/case1.toml");
    // The default on the exact plant (1 µm) is met with a wide margin (1.6e-14 m).
    let summary = dir.join("ok.json");
    let (code, out, err) = kairos_texts(&[
        "run",
        scenario_path("paper/case1.toml").to_str().unwrap(),
        "--in-process",
        "--no-log",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(!out.contains("missed"), "{out}");
    let task = &json(&summary)["arms"][0]["tasks"][0];
    assert_eq!(task["arrival_tolerance"], 1e-6);
    assert_eq!(task["arrived"], true);
    // On rapier its own default.
    #[cfg(feature = "rapier")]
    {
        let summary = dir.join("rapier.json");
        let (code, _, err) = kairos_texts(&[
            "run",
            scenario_path("paper/case1.toml").to_str().unwrap(),
            "--in-process",
            "--no-log",
            "--plant",
            "rapier",
            "--summary",
            summary.to_str().unwrap(),
        ]);
        assert_eq!(code, 0, "{err}");
        assert_eq!(
            json(&summary)["arms"][0]["tasks"][0]["arrival_tolerance"],
            1e-5
        );
    }
    // Below what the plant can reach (it reaches 1.6e-14 m): a miss, reported and failing
    // the run after every output is written.
    let tight = write(
        &dir,
        "tight.toml",
        &sub(
            &case1,
            "t_f = 5.0 ",
            "t_f = 5.0\narrival_tolerance = 1e-16 ",
        ),
    );
    let summary = dir.join("tight.json");
    let log = dir.join("tight.mcap");
    let (code, out, err) = kairos_texts(&[
        "run",
        &tight,
        "--in-process",
        "--log",
        log.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(code, 4, "{err}");
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(
        err.contains(&format!(
            "kairos: {tight}: 1 task(s) missed the arrival tolerance: arm arm task 1: arrival error"
        )) && err.contains("over its tolerance 1e-16 m"),
        "{err}"
    );
    assert!(
        out.contains("missed the arrival tolerance: arm arm task 1"),
        "{out}"
    );
    let task = &json(&summary)["arms"][0]["tasks"][0];
    assert_eq!(task["arrival_tolerance"], 1e-16);
    assert_eq!(task["arrived"], false);
    // The log was finished, and inspect recomputes the same verdict.
    let (code, out, err) = kairos_texts(&["inspect", log.to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    assert!(out.contains("matches the run's own summary: yes"), "{out}");
    // The classic APF controller promises no arrival time: unchecked by default, and a
    // real miss (it leaves 0.519 m at 5 s) when the file asks for a tolerance.
    let apf = sub(
        &case1,
        "kind = \"tbg\", p = 8.0, beta = 0.5,",
        "kind = \"apf\",",
    );
    let free = write(&dir, "apf.toml", &apf);
    let summary = dir.join("apf.json");
    let (code, _, err) = kairos_texts(&[
        "run",
        &free,
        "--in-process",
        "--no-log",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(code, 0, "{err}");
    let task = &json(&summary)["arms"][0]["tasks"][0];
    assert!(
        task["arrival_tolerance"].is_null() && task["arrived"].is_null(),
        "{task}"
    );
    let strict = write(
        &dir,
        "apf-strict.toml",
        &sub(&apf, "t_f = 5.0 ", "t_f = 5.0\narrival_tolerance = 0.01 "),
    );
    let (code, _, err) = kairos_texts(&["run", &strict, "--in-process", "--no-log"]);
    assert_eq!(code, 4, "{err}");
    // The linear closed loop predicts 0.519 m (docs/method.md).
    assert!(
        err.contains("arrival error 5.1") && err.contains("over its tolerance 1e-2 m"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_sweep_row_that_misses_its_tolerance_is_a_row_not_an_abort() {
    let dir = scratch("hard-sweep-miss");
    let base = scenario_path("paper/case1.toml");
    let sweep = write(
        &dir,
        "miss.toml",
        &format!(
            "base = {:?}\n[[axes]]\npath = \"arms[0].tasks[0].arrival_tolerance\"\nvalues = [1e-16, 1e-3]\n",
            base.display().to_string()
        ),
    );
    let out = dir.join("out");
    let (code, _, err) = kairos_texts(&[
        "sweep",
        &sweep,
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
    ]);
    assert_eq!(code, 0, "{err}");
    let csv = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let col = header
        .iter()
        .position(|h| *h == "goal_misses")
        .expect("goal_misses column");
    let status = header.iter().position(|h| *h == "status").unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), 2);
    assert_eq!((rows[0][status], rows[0][col]), ("ok", "1"));
    assert_eq!((rows[1][status], rows[1][col]), ("ok", "0"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sweep_files_are_bounded_in_variants() {
    let dir = scratch("hard-sweep-bounds");
    let base = scenario_path("paper/case1.toml").display().to_string();
    let out = dir.join("out").display().to_string();
    let cases = [
        (
            "repeats",
            format!("base = {base:?}\nrepeats = 1000000000000\n"),
            "repeats",
        ),
        (
            "draws",
            format!(
                "base = {base:?}\n[[axes]]\npath = \"dt\"\nuniform = [0.001, 0.002]\ncount = 1000000000000000000\n"
            ),
            "axes[0].count",
        ),
        (
            "product",
            format!(
                "base = {base:?}\nrepeats = 1000\n[[axes]]\npath = \"dt\"\nuniform = [0.001, 0.002]\ncount = 101\n"
            ),
            "axes[0].count",
        ),
        (
            "cells",
            "[cells]\ncount = 100001\n".to_owned(),
            "cells.count",
        ),
    ];
    for (name, text, field) in &cases {
        let path = write(&dir, &format!("{name}.toml"), text);
        let (code, _, err) = kairos_texts(&["sweep", &path, "--out", &out]);
        assert_eq!(code, 2, "{name}: {err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{name}: {err}");
        assert!(
            err.starts_with(&format!("kairos: {path}:")) && err.contains(&format!(": {field}: ")),
            "{name}: {err}"
        );
        assert!(err.contains("100000"), "{name}: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// Spawns `kairos ARGS` with stdout (or stderr) a pipe whose reader is already gone: every
/// write fails with EPIPE.
fn closed(args: &[&str], close_stderr: bool) -> (i32, String) {
    let mut c = cli().command();
    c.args(args);
    if close_stderr {
        c.stdout(Stdio::null()).stderr(Stdio::piped());
    } else {
        c.stdout(Stdio::piped()).stderr(Stdio::piped());
    }
    let mut child = c.spawn().unwrap();
    if close_stderr {
        drop(child.stderr.take());
    } else {
        drop(child.stdout.take());
    }
    finish(child, Duration::from_secs(600), &format!("{args:?}"))
}

#[test]
fn a_closed_stdout_or_stderr_is_a_quiet_exit_not_a_panic() {
    let dir = scratch("hard-pipe");
    let four = scenario_path("cell/four-arms.toml").display().to_string();
    let (code, err) = closed(&["schedule", &four], false);
    assert_eq!((code, err.as_str()), (0, ""), "schedule | head -0");
    // A run finishes its files although nobody reads what it prints.
    let summary = dir.join("s.json");
    let (code, err) = closed(
        &[
            "run",
            scenario_path("paper/case1.toml").to_str().unwrap(),
            "--in-process",
            "--no-log",
            "--summary",
            summary.to_str().unwrap(),
        ],
        false,
    );
    assert_eq!((code, err.as_str()), (0, ""), "run | head -0");
    assert_eq!(json(&summary)["arms"][0]["tasks"][0]["arrived"], true);
    // A refusal with nowhere to say it still exits 2.
    let bad = write(&dir, "bad.toml", "name = \"x\"\n");
    let (code, _) = closed(&["run", &bad], true);
    assert_eq!(code, 2);
    let _ = std::fs::remove_dir_all(&dir);
}
