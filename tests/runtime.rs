//! The multi-process runtime, with real processes: determinism against the in-process
//! run, faults (kill -9, hang), world death, signals, concurrent runs, leftovers.
//! No test asserts a duration: bounds that are part of the contract (an arm gone within
//! 2 s of the world's death) are checked with generous waits and reported figures.
#![cfg(feature = "multi-process")]
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::with_duration;

use kairos_test_support::cli::texts;
use kairos_test_support::scenario_path;
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The deterministic part of a summary (everything but the runtime figures).
fn physics(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("runtime");
    v
}

/// Runs `kairos run` to the end; returns (exit code, stdout, stderr).
fn run(args: &[&str]) -> (i32, String, String) {
    let out = common::cli()
        .command()
        .arg("run")
        .args(args)
        .arg("--no-log")
        .output()
        .unwrap();
    texts(&out)
}

fn csv_files(dir: &Path) -> Vec<(String, String)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| {
            let p = e.unwrap().path();
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read_to_string(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

/// Multi-process and in-process runs of one scenario: summaries and trajectories.
fn assert_identical(scenario: &Path, extra: &[&str], tag: &str) {
    let dir = common::scratch(tag);
    let s = scenario.to_str().unwrap();
    let (mp_sum, ip_sum) = (dir.join("mp.json"), dir.join("ip.json"));
    let (mp_csv, ip_csv) = (dir.join("mp"), dir.join("ip"));
    let mut a = vec![
        s,
        "--summary",
        mp_sum.to_str().unwrap(),
        "--csv",
        mp_csv.to_str().unwrap(),
    ];
    a.extend_from_slice(extra);
    let (code, _, err) = run(&a);
    assert_eq!(code, 0, "multi-process run of {s} failed: {err}");
    assert!(err.contains("arm process(es)"), "{err}");
    let mut b = vec![
        s,
        "--in-process",
        "--summary",
        ip_sum.to_str().unwrap(),
        "--csv",
        ip_csv.to_str().unwrap(),
    ];
    b.extend_from_slice(extra);
    let (code, _, err) = run(&b);
    assert_eq!(code, 0, "in-process run of {s} failed: {err}");
    let mp = json(&mp_sum);
    let rt = &mp["runtime"];
    assert_eq!(rt["mode"], "lock-step");
    // One request per tick, plus one per RK4 stage in continuous coupling.
    let requests = (mp["ticks"].as_u64().unwrap() + 1)
        + if mp["coupling"] == "continuous" {
            4 * mp["ticks"].as_u64().unwrap()
        } else {
            0
        };
    for arm in rt["arms"].as_array().unwrap() {
        assert_eq!(arm["answered"], requests, "{arm}");
        assert_eq!(arm["misses"], 0);
    }
    assert_eq!(physics(mp), physics(json(&ip_sum)), "{s}: summaries differ");
    let (m, i) = (csv_files(&mp_csv), csv_files(&ip_csv));
    assert!(!m.is_empty());
    assert_eq!(m, i, "{s}: trajectories differ");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn multi_process_is_bit_identical_to_in_process_on_the_paper_cases() {
    for case in ["case1", "case2", "case3"] {
        assert_identical(
            &scenario_path(&format!("paper/{case}.toml")),
            &[],
            &format!("ident-{case}"),
        );
    }
    // Continuous coupling: one request per arm and RK4 stage, still the same numbers.
    assert_identical(
        &scenario_path("paper/case3.toml"),
        &["--coupling", "continuous"],
        "ident-cont",
    );
}

#[test]
fn multi_process_is_bit_identical_on_four_arms_with_three_tasks_each() {
    let s = kairos_scenario::Scenario::load(&scenario_path("cell/four-arms.toml")).unwrap();
    assert_eq!(s.arms.len(), 4);
    assert!(s.arms.iter().all(|a| a.tasks.len() == 3));
    for wait in ["hybrid", "block", "yield"] {
        assert_identical(
            &scenario_path("cell/four-arms.toml"),
            &["--wait", wait],
            &format!("ident-4-{wait}"),
        );
    }
}

/// A running `kairos run` whose stderr is watched for the arms' pids.
struct Live {
    child: Child,
    pids: Vec<(String, u32)>,
    stderr: mpsc::Receiver<String>,
}

impl Live {
    fn start(args: &[&str]) -> Self {
        let mut child = common::cli()
            .command()
            .arg("run")
            .args(args)
            .arg("--no-log")
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (tx, rx) = mpsc::channel();
        let err = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        let first = rx
            .recv_timeout(Duration::from_secs(120))
            .expect("no pid line");
        let list = first.split(": ").last().unwrap();
        let pids = list
            .split(", ")
            .map(|p| {
                let (name, pid) = p.split_once(" pid ").unwrap();
                (name.to_owned(), pid.parse().unwrap())
            })
            .collect();
        Self {
            child,
            pids,
            stderr: rx,
        }
    }

    fn pid(&self, arm: &str) -> u32 {
        self.pids.iter().find(|(n, _)| n == arm).unwrap().1
    }

    /// Waits for the exit; returns the code and the rest of stderr.
    fn wait(mut self) -> (i32, String, Vec<u32>) {
        let status = self.child.wait().unwrap();
        let rest: Vec<String> = self.stderr.iter().collect();
        let pids = self.pids.iter().map(|p| p.1).collect();
        (status.code().unwrap_or(-1), rest.join("\n"), pids)
    }
}

fn alive(pid: u32) -> bool {
    // A zombie has exited; only its parent's wait is missing.
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => stat
            .rsplit(')')
            .next()
            .is_some_and(|s| !s.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

fn kill9(pid: u32) {
    let ok = Command::new("kill")
        .arg("-9")
        .arg(pid.to_string())
        .status()
        .unwrap();
    assert!(ok.success());
}

fn assert_none_left(pids: &[u32]) {
    let deadline = Instant::now() + Duration::from_secs(10);
    while pids.iter().any(|&p| alive(p)) && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    let left: Vec<_> = pids.iter().filter(|&&p| alive(p)).collect();
    assert!(left.is_empty(), "processes left running: {left:?}");
}

/// Waits, up to a minute, until the run's CSV file of `arm` in `dir` (written as `.partial`
/// while the run lasts) holds `bytes`: the run is under way, its arms answering.
fn wait_under_way(dir: &Path, arm: &str, bytes: u64) {
    let path = dir.join(format!("{arm}.csv.partial"));
    let deadline = Instant::now() + Duration::from_secs(60);
    while std::fs::metadata(&path).map_or(0, |m| m.len()) < bytes {
        assert!(
            Instant::now() < deadline,
            "{} never grew to {bytes} bytes",
            path.display()
        );
        std::thread::sleep(Duration::from_millis(10));
    }
}

/// The CSV rows of one arm up to (excluding) tick `n`.
fn rows(dir: &Path, arm: &str, n: usize) -> Vec<String> {
    let text = std::fs::read_to_string(dir.join(format!("{arm}.csv"))).unwrap();
    text.lines().take(n + 1).map(str::to_owned).collect()
}

#[test]
fn a_killed_arm_stops_the_run_and_the_others_were_unaffected_until_then() {
    let dir = common::scratch("kill-arm");
    // 600 s of simulated time: far longer than the test waits before the kill.
    let long = with_duration(&dir, "cell/four-arms.toml", 600.0);
    let csv = dir.join("mp");
    let summary = dir.join("summary.json");
    let live = Live::start(&[
        long.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
    ]);
    wait_under_way(&csv, "a1", 64 * 1024);
    kill9(live.pid("a2"));
    let (code, err, pids) = live.wait();
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("arm a2 died at tick"), "{err}");
    assert!(err.contains("SIGKILL"), "{err}");
    assert_none_left(&pids);
    let s = json(&summary);
    let fault = &s["faults"][0];
    assert_eq!(fault["arm"], "a2");
    assert_eq!(fault["kind"], "died");
    let tick = fault["tick"].as_u64().unwrap();
    assert!(tick > 0 && tick < 600_000, "{fault}");
    // Detected within one liveness slice (20 ms) of the request it did not answer;
    // 2 s allows for a machine that stalls the world itself.
    let after = fault["detected_after_ms"].as_f64().unwrap();
    assert!(after < 2000.0, "{fault}");
    eprintln!("kill -9 of a2 at tick {tick}: detected {after:.1} ms after the request");
    // The others ran exactly as in-process up to the stop.
    let short = with_duration(&dir, "cell/four-arms.toml", 20.0);
    let ip = dir.join("ip");
    let (c, _, e) = run(&[
        short.to_str().unwrap(),
        "--in-process",
        "--csv",
        ip.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    let n = (tick as usize).min(20_000);
    for arm in ["a1", "a3", "a4"] {
        assert_eq!(
            rows(&csv, arm, n),
            rows(&ip, arm, n),
            "{arm} deviated before the stop"
        );
    }
    // And a new run on this machine starts and completes normally.
    let (c, _, e) = run(&[scenario_path("paper/case1.toml").to_str().unwrap()]);
    assert_eq!(c, 0, "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_hung_arm_is_caught_by_the_deadline() {
    let (code, _, err) = run(&[
        scenario_path("cell/handover.toml").to_str().unwrap(),
        "--inject-hang",
        "right@700",
        "--timeout-ms",
        "300",
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("arm right hung at tick 700"), "{err}");
    assert!(err.contains("killed"), "{err}");
}

#[test]
fn real_time_hold_keeps_the_others_running_and_reports_the_fault() {
    let dir = common::scratch("rt-hold");
    let summary = dir.join("s.json");
    let (code, _, err) = run(&[
        scenario_path("cell/handover.toml").to_str().unwrap(),
        "--realtime",
        "--inject-hang",
        "right@500",
        "--on-fault",
        "hold",
        // A test machine runs other tests at once: a generous silence bound.
        "--hang-timeout-ms",
        "500",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(code, 3, "{err}");
    assert!(err.contains("held to the end"), "{err}");
    assert!(err.contains("arm right hung"), "{err}");
    let s = json(&summary);
    let rt = &s["runtime"];
    assert_eq!(rt["mode"], "realtime");
    assert_eq!(rt["rate_hz"], 1000.0);
    // No --wait: the run says which strategy it chose for its mode, arms and cores, and why.
    let chosen = rt["wait"].as_str().unwrap();
    assert!(
        err.contains(&format!("kairos: wait {chosen}: real time, 2 arm(s)")),
        "{err}"
    );
    assert!(rt["scheduling"].as_str().unwrap().contains("SCHED_FIFO") == (chosen != "yield"));
    let ticks = s["ticks"].as_u64().unwrap();
    let total = 4334; // the handover cell's schedule: makespan 3.334 s + 1 s settling
    assert_eq!(ticks, total, "the run went on to its end");
    let right = &rt["arms"][1];
    let fault = &s["faults"][0];
    assert_eq!(fault["kind"], "hung");
    // Silent for the hang timeout (500 ms), so found ~500 ticks after the hang.
    let at = fault["tick"].as_u64().unwrap();
    assert!(at > 500 && at < total, "{fault}");
    assert!(right["held_ticks"].as_u64().unwrap() >= total - at);
    assert!(rt["arms"][0]["answered"].as_u64().unwrap() > 0);
    for key in ["p50_us", "p99_us", "max_us"] {
        assert!(rt["arms"][0]["latency"][key].as_f64().unwrap() > 0.0);
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The handover cell in real time with arm right stalled for 300 ms at tick 400 (mid-motion);
/// returns the summary.
fn stalled_handover(dir: &Path, retime: &str) -> Value {
    let summary = dir.join(format!("s-{retime}.json"));
    let (code, _, err) = run(&[
        scenario_path("cell/handover.toml").to_str().unwrap(),
        "--realtime",
        "--inject-stall",
        "right@400+300",
        // the stall is a run of misses, not a hang
        "--hang-timeout-ms",
        "2000",
        "--retime",
        retime,
        "--summary",
        summary.to_str().unwrap(),
    ]);
    // 4: an arrival outside its 1 µm tolerance — on a busy machine other misses may push an
    // arm off its path for a tick or two; the millimetre bound below still holds
    assert!(code == 0 || code == 4, "exit {code}: {err}");
    json(&summary)
}

#[test]
fn real_time_an_arm_held_by_its_misses_is_waited_for_by_its_partner() {
    let dir = common::scratch("rt-stall");
    let on = stalled_handover(&dir, "on");
    let off = stalled_handover(&dir, "off");
    let sync = |s: &Value| s["sync"][0]["sync_error"].as_f64().unwrap();
    eprintln!(
        "sync error after a 300 ms stall: {} s re-timed, {} s not",
        sync(&on),
        sync(&off)
    );
    // re-timed: together within a tick (other, random holds are re-timed the same way)
    assert!(sync(&on) <= 1e-3 + 1e-9, "{}", on["sync"]);
    // not re-timed: right is late by at least the stall, left arrives alone
    assert!(sync(&off) >= 0.3 - 1e-3, "{}", off["sync"]);
    let causes: Vec<&str> = on["retimes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["cause"].as_str().unwrap())
        .collect();
    assert!(
        causes.iter().any(|c| c.starts_with("held: right")),
        "{causes:?}"
    );
    assert!(
        causes
            .iter()
            .any(|c| c.starts_with("back: right rises on its path")),
        "{causes:?}"
    );
    let right = &on["runtime"]["arms"][1];
    assert!(right["held_ticks"].as_u64().unwrap() >= 250, "{right}");
    // no fault: the summary has no faults (the key is left out when there are none)
    assert!(
        on["faults"].as_array().is_none_or(Vec::is_empty),
        "{}",
        on["faults"]
    );
    for s in [&on, &off] {
        for a in s["arms"].as_array().unwrap() {
            for t in a["tasks"].as_array().unwrap() {
                // Not re-timed, the held arm is late by the stall and the misses after it
                // (0.75–1.25 s measured under load): more than the 1 s the run settles
                // after the planned last arrival, its last task may not have arrived when
                // the run ends (no arrival error). Re-timed, every task arrives.
                let Some(e) = t["arrival_error"].as_f64() else {
                    assert!(std::ptr::eq(s, &off), "{}: never arrived: {t}", a["name"]);
                    continue;
                };
                assert!(e < 1e-3, "{}: {t}", a["name"]);
            }
        }
        for p in s["clearance"].as_array().unwrap() {
            assert_eq!(p["contacts"], 0, "{p}");
        }
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_killed_world_takes_every_arm_with_it() {
    let dir = common::scratch("kill-world");
    let long = with_duration(&dir, "cell/four-arms.toml", 600.0);
    let csv = dir.join("csv");
    let mut live = Live::start(&[long.to_str().unwrap(), "--csv", csv.to_str().unwrap()]);
    wait_under_way(&csv, "a1", 64 * 1024);
    let arms: Vec<u32> = live.pids.iter().map(|p| p.1).collect();
    kill9(live.child.id());
    let _ = live.child.wait();
    let killed = Instant::now();
    while arms.iter().any(|&p| alive(p)) && killed.elapsed() < Duration::from_secs(10) {
        std::thread::sleep(Duration::from_millis(10));
    }
    let gone_after = killed.elapsed();
    eprintln!(
        "all arms gone {:.0} ms after the world's SIGKILL",
        gone_after.as_secs_f64() * 1e3
    );
    // The contract: the kernel signals each arm when the world dies, and an arm checks its
    // parent every 100 ms regardless; leaving takes ~20 ms of iceoryx2 cleanup. Measured
    // 15-220 ms from the SIGKILL at a machine load of 10-18 on 2 cores (docs/runtime.md,
    // "Faults"); the test waits up to 10 s, for a machine that gives the arms no CPU for a
    // while, and fails on an arm still alive then (the time is printed above, not asserted).
    assert_none_left(&arms);
    // The killed run's leftovers never break a new run, and `kairos clean` removes them.
    let (c, _, e) = run(&[scenario_path("paper/case1.toml").to_str().unwrap()]);
    assert_eq!(c, 0, "{e}");
    // (Not `--now`: other tests' runs may be starting; their files are younger than 10 s.)
    let out = common::cli().command().arg("clean").output().unwrap();
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("dead run(s)"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sigterm_stops_cleanly_with_a_summary() {
    let dir = common::scratch("sigterm");
    let long = with_duration(&dir, "cell/four-arms.toml", 600.0);
    let summary = dir.join("s.json");
    let csv = dir.join("csv");
    let live = Live::start(&[
        long.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    wait_under_way(&csv, "a1", 64 * 1024);
    let ok = Command::new("kill")
        .arg("-TERM")
        .arg(live.child.id().to_string())
        .status()
        .unwrap();
    assert!(ok.success());
    let (code, err, pids) = live.wait();
    assert_eq!(code, 128 + 15, "{err}");
    assert!(err.contains("interrupted by signal 15"), "{err}");
    assert_none_left(&pids);
    let s = json(&summary);
    assert!(s["ticks"].as_u64().unwrap() < 600_000);
    assert_eq!(s["arms"].as_array().unwrap().len(), 4);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn concurrent_runs_do_not_cross_talk() {
    let dir = common::scratch("concurrent");
    let s = scenario_path("cell/four-arms.toml");
    let outs: Vec<PathBuf> = (0..3).map(|k| dir.join(format!("{k}.json"))).collect();
    let mut children: Vec<Child> = outs[..2]
        .iter()
        .map(|o| {
            common::cli()
                .command()
                .arg("run")
                .arg(&s)
                .arg("--summary")
                .arg(o)
                .arg("--no-log")
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .unwrap()
        })
        .collect();
    for c in &mut children {
        assert!(c.wait().unwrap().success());
    }
    let (code, _, err) = run(&[s.to_str().unwrap(), "--summary", outs[2].to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let lone = physics(json(&outs[2]));
    assert_eq!(physics(json(&outs[0])), lone);
    assert_eq!(physics(json(&outs[1])), lone);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_finished_run_leaves_no_shared_memory_behind() {
    let (code, _, err) = run(&[scenario_path("cell/handover.toml").to_str().unwrap()]);
    assert_eq!(code, 0, "{err}");
    let line = err.lines().find(|l| l.contains("arm process(es)")).unwrap();
    let prefix = line
        .split_whitespace()
        .find(|w| w.starts_with("kairos_"))
        .unwrap()
        .trim_end_matches(',');
    let run = kairos_runtime::ipc::RunId::from_prefix(prefix).unwrap();
    let left = kairos_runtime::clean::files_of(run);
    assert!(left.is_empty(), "run {prefix} left {left:?}");
}

#[test]
fn bad_runtime_flags_are_refused_with_exit_2() {
    let s = scenario_path("paper/case1.toml");
    let s = s.to_str().unwrap();
    for (args, needle) in [
        (vec![s, "--realtime", "0"], "--realtime"),
        (vec![s, "--realtime=-5"], "--realtime"),
        (vec![s, "--realtime=inf"], "--realtime"),
        (vec![s, "--in-process", "--realtime"], "multi-process"),
        (
            vec![s, "--realtime", "--coupling", "continuous"],
            "continuous",
        ),
        (vec![s, "--inject-hang", "nobody@3"], "no arm nobody"),
        (vec![s, "--timeout-ms", "0"], "positive"),
    ] {
        let (code, _, err) = run(&args);
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: {err}");
    }
}

#[test]
fn bench_ipc_measures_each_strategy_and_real_time() {
    let dir = common::scratch("bench-ipc");
    let json_path = dir.join("bench.json");
    let out = common::cli()
        .command()
        .args([
            "bench",
            "ipc",
            "--arms",
            "1,2",
            "--wait",
            "hybrid,block",
            "--ticks",
            "1000",
            "--realtime-arms",
            "2",
            "--realtime-secs",
            "1",
            "--json",
        ])
        .arg(&json_path)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let b = json(&json_path);
    let rows = b["lock_step"].as_array().unwrap();
    assert_eq!(rows.len(), 4, "{b}");
    for r in rows {
        assert!(r["ticks_per_s"].as_f64().unwrap() > 0.0);
        assert!(r["ticks"].as_u64().unwrap() >= 1000);
    }
    let rt = &b["realtime"][0];
    assert_eq!(rt["arms"], 2);
    assert!(rt["ticks"].as_u64().unwrap() >= 1000);
    assert!(rt["misses_in_world_stalls"].as_u64().unwrap() <= rt["misses"].as_u64().unwrap());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn real_time_poll_with_more_processes_than_cores_is_refused_up_front() {
    let s = scenario_path("cell/four-arms.toml");
    let cores = std::thread::available_parallelism().map_or(1, usize::from);
    if 4 + 1 > cores {
        let (code, _, err) = run(&[s.to_str().unwrap(), "--realtime", "--wait", "poll"]);
        assert_eq!(code, 2, "{err}");
        assert!(err.contains("--wait poll in real time"), "{err}");
        assert!(err.contains("--wait block"), "{err}");
    }
    // lock-step polls fine (no deadline), and real time with block is not refused
    let (code, _, err) = run(&[
        scenario_path("paper/case1.toml").to_str().unwrap(),
        "--wait",
        "poll",
    ]);
    assert_eq!(code, 0, "{err}");
}

/// Both arms of the handover stalled at once for 1.5 s: every tick short, the machine (not
/// one arm) cannot keep the rate — the run ends once a second of ticks shows it, with the
/// cause and the fix, its summary written.
#[test]
fn real_time_that_falls_behind_stops_and_says_why() {
    let dir = common::scratch("rt-behind");
    let summary = dir.join("s.json");
    let (code, _, err) = run(&[
        scenario_path("cell/handover.toml").to_str().unwrap(),
        "--realtime",
        "--inject-stall",
        "left@400+1500",
        "--inject-stall",
        "right@400+1500",
        // a stall, not a hang
        "--hang-timeout-ms",
        "5000",
        "--summary",
        summary.to_str().unwrap(),
    ]);
    assert_eq!(code, 1, "{err}");
    assert!(err.contains("real time cannot keep up"), "{err}");
    assert!(
        err.contains("two or more arms miss their deadline"),
        "{err}"
    );
    assert!(err.contains("--wait") && err.contains("core"), "{err}");
    let s = json(&summary);
    // the rule fires with the first full second of ticks, 600 of them short: at tick 999
    // (a tick or two later if other misses came first)
    let ticks = s["ticks"].as_u64().unwrap();
    assert!((990..=1001).contains(&ticks), "stopped at tick {ticks}");
    assert!(s["runtime"]["arms"][0]["misses"].as_u64().unwrap() >= 500);
    let _ = std::fs::remove_dir_all(&dir);
}
