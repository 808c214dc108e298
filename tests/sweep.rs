//! `kairos sweep` through the command line: deterministic bytes whatever the threads or
//! shards, the paper case over t_f × β, bad sweep files, a killed sweep resumed.
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::{Scratch, cli, kairos_texts, root};
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// A fresh scratch directory for one test, removed when it passes.
fn scratch(name: &str) -> Scratch {
    Scratch::new(&format!("kairos-sweep-test-{}-{name}", std::process::id()))
}

/// A sweep file in `dir` over the paper case (its base by absolute path).
fn sweep_file(dir: &Path, name: &str, repeats: u32, extra: &str) -> PathBuf {
    let base = root().join("scenarios/paper/case1.toml");
    let text = format!(
        "name = \"{name}\"\nbase = {:?}\nrepeats = {repeats}\nseed = 7\n\n[[axes]]\npath = \"arms[0].controller.p\"\nvalues = [2.0, 8.0]\n\n[[axes]]\npath = \"arms[0].tasks[0].t_f\"\nvalues = [2.0, 4.0]\n\n[[axes]]\npath = \"arms[*].controller.beta\"\nuniform = [0.3, 0.8]\ncount = 3\n{extra}",
        base.display().to_string()
    );
    let p = dir.join(format!("{name}.toml"));
    std::fs::write(&p, text).unwrap();
    p
}

fn ok(args: &[&str]) -> String {
    let (code, out, err) = kairos_texts(args);
    assert_eq!(code, 0, "kairos {args:?}: {out}{err}");
    out
}

/// `kairos ARGS` with environment variables set; it must succeed.
fn ok_env(args: &[&str], env: &[(&str, &str)]) {
    let out = cli()
        .command()
        .args(args)
        .envs(env.iter().copied())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "kairos {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

const FILES: [&str; 3] = ["results.jsonl", "results.csv", "sweep.json"];

fn assert_same(a: &Path, b: &Path) {
    for f in FILES {
        let (x, y) = (
            std::fs::read(a.join(f)).unwrap(),
            std::fs::read(b.join(f)).unwrap(),
        );
        assert!(
            x == y,
            "{f} differs between {} and {}",
            a.display(),
            b.display()
        );
    }
}

#[test]
fn one_thread_two_threads_and_three_merged_shards_write_the_same_bytes() {
    let d = scratch("determinism");
    let file = sweep_file(&d, "det", 2, "");
    let (one, two) = (d.join("one"), d.join("two"));
    ok(&["sweep", s(&file), "--out", s(&one), "--threads", "1"]);
    ok(&["sweep", s(&file), "--out", s(&two), "--threads", "2"]);
    assert_same(&one, &two);
    let rows = std::fs::read_to_string(one.join("results.jsonl")).unwrap();
    assert_eq!(rows.lines().count(), 24);
    let csv = std::fs::read_to_string(one.join("results.csv")).unwrap();
    assert!(csv.starts_with("index,arms[0].controller.p,arms[0].tasks[0].t_f,arms[*].controller.beta,repeat,status,arrival_error,"), "{csv}");
    assert!(csv.contains(",ok,") && csv.contains("e-15,"), "{csv}");
    // wall time is kept out of the deterministic files
    assert!(!rows.contains("wall") && !rows.contains("runtime"));
    let wall = std::fs::read_to_string(one.join("wall.csv")).unwrap();
    assert_eq!(wall.lines().count(), 25);

    // Three shards as a Slurm array 10-12 would run them, the last as a Kubernetes Indexed Job.
    let shards = d.join("shards");
    for i in 0..2 {
        let id = (10 + i).to_string();
        let env = [
            ("SLURM_ARRAY_TASK_ID", id.as_str()),
            ("SLURM_ARRAY_TASK_MIN", "10"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
        ];
        ok_env(
            &["sweep", s(&file), "--out", s(&shards), "--threads", "2"],
            &env,
        );
    }
    ok_env(
        &["sweep", s(&file), "--out", s(&shards), "--shard-count", "3"],
        &[("JOB_COMPLETION_INDEX", "2")],
    );
    let sh: Vec<PathBuf> = (0..3).map(|i| shards.join(format!("shard-{i}"))).collect();
    let merged = d.join("merged");
    ok(&[
        "sweep",
        "merge",
        s(&sh[2]),
        s(&sh[0]),
        s(&sh[1]),
        "--out",
        s(&merged),
    ]);
    assert_same(&one, &merged);

    // A missing, a duplicated shard, and a shard of another sweep are refused.
    let (code, _, err) = kairos_texts(&[
        "sweep",
        "merge",
        s(&sh[0]),
        s(&sh[1]),
        "--out",
        s(&d.join("m2")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("shard 2/3 is missing"), "{err}");
    let (code, _, err) = kairos_texts(&[
        "sweep",
        "merge",
        s(&sh[0]),
        s(&sh[0]),
        s(&sh[1]),
        "--out",
        s(&d.join("m3")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("duplicate of shard 0/3"), "{err}");
    let other = sweep_file(&d, "other", 1, "");
    ok(&[
        "sweep",
        s(&other),
        "--out",
        s(&d.join("o")),
        "--shard",
        "1/3",
    ]);
    let (code, _, err) = kairos_texts(&[
        "sweep",
        "merge",
        s(&sh[0]),
        s(&d.join("o/shard-1")),
        s(&sh[2]),
        "--out",
        s(&d.join("m4")),
    ]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("shard of another sweep"), "{err}");
    // A directory holding a sweep is not overwritten.
    let (code, _, err) = kairos_texts(&["sweep", s(&file), "--out", s(&one)]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("use --resume"), "{err}");
}

#[test]
fn the_paper_case_over_t_f_and_beta() {
    let d = scratch("paper");
    let out = d.join("out");
    let file = root().join("scenarios/sweeps/paper-tf-beta.toml");
    ok(&["sweep", s(&file), "--out", s(&out), "--threads", "2"]);
    let text = std::fs::read_to_string(out.join("results.jsonl")).unwrap();
    let rows: Vec<serde_json::Value> = text
        .lines()
        .map(|l| serde_json::from_str(l).unwrap())
        .collect();
    assert_eq!(rows.len(), 2 * 10 * 6);
    let (mut refused, mut exact) = (0, 0);
    for r in &rows {
        let p = r["params"]["arms[0].controller.p"].as_f64().unwrap();
        let t_f = r["params"]["arms[0].tasks[0].t_f"].as_f64().unwrap();
        let beta = r["params"]["arms[*].controller.beta"].as_f64().unwrap();
        let bound = 4.0 * (1.0 - beta);
        let status = r["status"].as_str().unwrap();
        let reason = r["reason"].as_str().unwrap_or("");
        if !(p > bound) {
            // Eq. 41 with k1 k2 = 1/4: p > 4 k2 (1 − β); the row states the bound.
            assert_eq!(status, "refused", "{r}");
            assert!(
                reason.contains(&format!("so p > 4 k2 (1 - beta) = {bound} is required")),
                "{reason}"
            );
            refused += 1;
            continue;
        }
        if status == "infeasible" {
            // t_f below the shortest motion the rate cap allows: the scheduler says so.
            assert!(reason.contains("rate cap"), "{reason}");
            continue;
        }
        assert_eq!(status, "ok", "{r}");
        let err = r["metrics"]["arrival_error"].as_f64().unwrap();
        // At the paper's gain and t_f >= 3 s the arrival is exact to 1e-9 m.
        if p == 8.0 && t_f >= 3.0 {
            assert!(err <= 1e-9, "t_f {t_f}, beta {beta}: arrival error {err}");
            exact += 1;
        }
        assert!(
            err <= 1e-3,
            "t_f {t_f}, beta {beta}, p {p}: arrival error {err}"
        );
    }
    assert_eq!(refused, 30);
    assert_eq!(exact, 8 * 6);
}

/// Runs a bad sweep file (BASE: the paper case); its one-line error with the file as
/// `bad.toml`, its directory as `DIR` and the paper case as `CASE1`.
fn bad(name: &str, text: &str, args: &[&str]) -> String {
    let d = scratch(&format!("bad-{name}"));
    let p = d.join("bad.toml");
    let case1 = root()
        .join("scenarios/paper/case1.toml")
        .display()
        .to_string();
    std::fs::write(&p, text.replace("BASE", &format!("{case1:?}"))).unwrap();
    let out = d.join("out");
    let mut all = vec!["sweep", s(&p), "--out", s(&out)];
    all.extend_from_slice(args);
    let (code, _, err) = kairos_texts(&all);
    assert_eq!(code, 2, "{name}: {err}");
    assert_eq!(err.lines().count(), 1, "{name}: {err}");
    assert!(!out.exists(), "{name}: output written");
    err.trim_end()
        .replace(&p.display().to_string(), "bad.toml")
        .replace(&d.display().to_string(), "DIR")
        .replace(&case1, "CASE1")
}

#[test]
fn bad_sweep_files_are_located_one_line_errors() {
    let axis = |path: &str, values: &str| {
        format!("base = BASE\n\n[[axes]]\npath = \"{path}\"\n{values}\n")
    };
    let e = bad(
        "path",
        &axis("arms[0].controller.gamma", "values = [1.0]"),
        &[],
    );
    assert!(
        e.starts_with("kairos: bad.toml:4:8: axes[0].path: unknown field path in CASE1: arms[0].controller.gamma: unknown key; expected"),
        "{e}"
    );
    assert_eq!(
        bad(
            "type",
            &axis("arms[0].tasks[0].t_f", "values = [1.0, \"soon\"]"),
            &[]
        ),
        "kairos: bad.toml:5:16: axes[0].values[1]: arms[0].tasks[0].t_f: expected a float, found string \"soon\""
    );
    assert_eq!(
        bad("empty", &axis("dt", "values = []"), &[]),
        "kairos: bad.toml:5:10: axes[0].values: empty axis: give at least one value"
    );
    assert_eq!(
        bad("index", &axis("arms[3].q0", "values = [1.0]"), &[]),
        "kairos: bad.toml:4:8: axes[0].path: CASE1: arms[3]: index out of range, the base scenario has 1 element(s)"
    );
    assert_eq!(
        bad("unknown", "base = BASE\nrepeat = 2\n", &[]),
        "kairos: bad.toml:2:1: repeat: unknown key; expected one of: name, base, seed, repeats, axes"
    );
    assert_eq!(
        bad(
            "shard",
            &axis("dt", "values = [0.001]"),
            &["--shard", "3/3"]
        ),
        "kairos: --shard: shard 3 out of range: the shards are 0 to 2"
    );
    assert_eq!(
        bad("base", "base = \"nope/missing.toml\"\n", &[]),
        "kairos: bad.toml:1:8: base: DIR/nope/missing.toml: cannot read: no such file"
    );
}

/// Starts a sweep, waits until its journal holds `rows` rows, signals it (`None`: SIGKILL).
fn interrupt(
    file: &Path,
    out: &Path,
    rows: usize,
    signal: Option<&str>,
) -> std::process::ExitStatus {
    let mut child = cli()
        .command()
        .args(["sweep", s(file), "--out", s(out), "--threads", "1"])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .unwrap();
    let journal = out.join("journal.jsonl");
    let t0 = Instant::now();
    while std::fs::read_to_string(&journal).map_or(0, |t| t.lines().count()) < rows {
        assert!(
            t0.elapsed() < Duration::from_secs(120),
            "the sweep made no progress"
        );
        assert!(
            child.try_wait().unwrap().is_none(),
            "the sweep ended before it was interrupted"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
    match signal {
        None => child.kill().unwrap(),
        Some(sig) => {
            let pid = child.id().to_string();
            assert!(
                std::process::Command::new("kill")
                    .args([sig, &pid])
                    .status()
                    .unwrap()
                    .success()
            );
        }
    }
    child.wait().unwrap()
}

#[test]
fn a_killed_or_interrupted_sweep_resumed_writes_the_same_bytes() {
    let d = scratch("resume");
    let file = sweep_file(&d, "resume", 10, "");
    let whole = d.join("whole");
    ok(&["sweep", s(&file), "--out", s(&whole), "--threads", "2"]);

    let killed = d.join("killed");
    let status = interrupt(&file, &killed, 20, None);
    assert_eq!(status.code(), None, "not killed");
    assert!(!killed.join("results.jsonl").exists());
    let out = ok(&["sweep", s(&file), "--out", s(&killed), "--resume"]);
    assert!(!out.contains("(0 resumed)"), "{out}");
    assert_same(&whole, &killed);
    assert!(!killed.join("journal.jsonl").exists());

    // Ctrl-C: the tables are written with the rows done, exit 130; --resume completes them.
    let stopped = d.join("stopped");
    let status = interrupt(&file, &stopped, 20, Some("-INT"));
    assert_eq!(status.code(), Some(130));
    let part = std::fs::read_to_string(stopped.join("results.jsonl")).unwrap();
    let n = part.lines().count();
    assert!((20..120).contains(&n), "{n} rows");
    let csv = std::fs::read_to_string(stopped.join("results.csv")).unwrap();
    assert_eq!(csv.lines().count(), n + 1);
    ok(&["sweep", s(&file), "--out", s(&stopped), "--resume"]);
    assert_same(&whole, &stopped);
}

#[test]
fn logs_on_request_hold_each_variants_run_and_change_no_result() {
    let dir = scratch("logs");
    let file = sweep_file(&dir, "logged", 1, "");
    let (plain, logged) = (dir.join("plain"), dir.join("logged"));
    ok(&["sweep", s(&file), "--out", s(&plain), "--threads", "2"]);
    ok(&[
        "sweep",
        s(&file),
        "--out",
        s(&logged),
        "--threads",
        "2",
        "--logs",
    ]);
    assert_same(&plain, &logged);
    assert!(!plain.join("logs").exists(), "logs written without --logs");
    let rows = std::fs::read_to_string(logged.join("results.jsonl")).unwrap();
    let mut ran = 0;
    for line in rows.lines() {
        let row: serde_json::Value = serde_json::from_str(line).unwrap();
        let index = row["index"].as_u64().unwrap();
        let log = logged.join(format!("logs/variant-{index}.mcap"));
        if row["status"] != "ok" {
            // A refused or infeasible variant never ran: nothing to log.
            assert!(!log.exists(), "variant {index}: a log without a run");
            continue;
        }
        ran += 1;
        let (code, out, err) = kairos_texts(&["inspect", s(&log), "--json"]);
        assert_eq!(code, 0, "variant {index}: {err}");
        let ins: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(ins["matches_run_summary"], true, "variant {index}");
    }
    assert!(ran >= 6, "only {ran} variants ran");
    let _ = std::fs::remove_dir_all(&dir);
}
