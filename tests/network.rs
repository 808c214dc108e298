//! Arms across hosts over zenoh, with real processes on this machine's loopback: remote arms
//! joining with `kairos arm --connect` over mutual TLS, bit-identical to the in-process run;
//! peers of another CA kept out; a killed or stopped remote arm a named fault, the run
//! finishing its summary and log; bad endpoints refused with exit 2. Then as on a LAN, where
//! root can make one: the arm in a network namespace of its own, joined to the world's by a
//! veth pair, through a delaying relay on the link (this kernel has no `netem`); without
//! root that test says so and the loopback ones stand. No test asserts a duration beyond
//! generous bounds.
#![cfg(feature = "zenoh")]
#![allow(clippy::expect_used, clippy::unwrap_used)]

mod common;

use common::with_duration;
use kairos_net::relay::{Delay, Relay};
use kairos_test_support::cli::texts;
use kairos_test_support::scenario_path;
use serde_json::Value;
use std::io::{BufRead, BufReader};
use std::net::SocketAddr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::sync::mpsc;
use std::time::{Duration, Instant};

fn json(path: &Path) -> Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn physics(mut v: Value) -> Value {
    v.as_object_mut().unwrap().remove("runtime");
    v
}

/// A `kairos` process whose stderr is read line by line.
struct Proc {
    child: Child,
    lines: mpsc::Receiver<String>,
    seen: Vec<String>,
}

impl Proc {
    fn start(args: &[&str]) -> Self {
        let mut child = common::cli()
            .command()
            .args(args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        let (tx, lines) = mpsc::channel();
        let err = child.stderr.take().unwrap();
        std::thread::spawn(move || {
            for line in BufReader::new(err).lines().map_while(Result::ok) {
                if tx.send(line).is_err() {
                    break;
                }
            }
        });
        Self {
            child,
            lines,
            seen: Vec::new(),
        }
    }

    /// The first stderr line containing `what` (within two minutes).
    fn line(&mut self, what: &str) -> String {
        let end = Instant::now() + Duration::from_secs(120);
        loop {
            let left = end.saturating_duration_since(Instant::now());
            let line = self.lines.recv_timeout(left).unwrap_or_else(|_| {
                panic!("no line with {what:?}; stderr so far: {:#?}", self.seen)
            });
            self.seen.push(line.clone());
            if line.contains(what) {
                return line;
            }
        }
    }

    /// The endpoint a world said it listens on.
    fn endpoint(&mut self) -> String {
        let line = self.line("listening on ");
        line.split("listening on ")
            .nth(1)
            .unwrap()
            .split(' ')
            .next()
            .unwrap()
            .to_owned()
    }

    fn wait(mut self) -> (i32, String) {
        let status = self.child.wait().unwrap();
        self.seen.extend(self.lines.iter());
        (status.code().unwrap_or(-1), self.seen.join("\n"))
    }
}

fn kairos(args: &[&str]) -> (i32, String, String) {
    texts(&common::cli().command().args(args).output().unwrap())
}

/// The reference: `scenario` in-process, its summary and CSV directory under `dir`.
fn in_process(dir: &Path, scenario: &Path) -> (PathBuf, PathBuf) {
    let (summary, csv) = (dir.join("ip.json"), dir.join("ip-csv"));
    let (c, _, e) = kairos(&[
        "run",
        scenario.to_str().unwrap(),
        "--in-process",
        "--no-log",
        "--summary",
        summary.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    (summary, csv)
}

fn signal(sig: &str, pid: u32) {
    assert!(
        Command::new("kill")
            .arg(sig)
            .arg(pid.to_string())
            .status()
            .unwrap()
            .success()
    );
}

/// How long arm `i` of a real-time run was silent before its fault: the ticks it missed,
/// one period each.
fn silence_ms(summary: &Value, i: usize) -> f64 {
    let rt = &summary["runtime"];
    rt["arms"][i]["misses"].as_u64().unwrap() as f64 * 1e3 / rt["rate_hz"].as_f64().unwrap()
}

/// Whether a run ended because this host could not keep real time (exit 1, "real time
/// cannot keep up").
fn too_busy(code: i32, err: &str) -> bool {
    code == 1 && err.contains("real time cannot keep up")
}

/// The run's end after a fault: its exit code and stderr, or `Err(stderr)` if it ended
/// because this host could not keep real time.
fn ended(world: Proc) -> Result<(i32, String), String> {
    let (code, err) = world.wait();
    if too_busy(code, &err) {
        Err(err)
    } else {
        Ok((code, err))
    }
}

/// A real-time run started by `start` (its world, its remote arm, what else `start` gives),
/// once `warm` says it is far enough in (asked every 10 ms, with the time it started; up to a
/// minute), given to `fault`: it injects the fault and returns what the test goes on with,
/// or `Err(stderr)` when the run then ended for want of real time. A host too busy for real
/// time stops a run and says so — right of kairos, but no test of the fault — before the
/// fault or while a cut-off arm's lease runs out (it misses every tick, so any miss of
/// another arm counts): up to three attempts. Returns `fault`'s result, the arm and `start`'s
/// rest.
fn keeping_up<T, R>(
    mut start: impl FnMut() -> (Proc, Child, T),
    warm: impl Fn(&T, Instant) -> bool,
    mut fault: impl FnMut(Proc, &mut Child) -> Result<R, String>,
) -> (R, Child, T) {
    for attempt in 1..=3 {
        let (mut world, mut arm, t) = start();
        let (t0, end) = (Instant::now(), Instant::now() + Duration::from_secs(60));
        let mut warmed = false;
        while world.child.try_wait().unwrap().is_none() {
            warmed = warm(&t, t0);
            if warmed {
                break;
            }
            assert!(Instant::now() < end, "the run never got far enough in");
            std::thread::sleep(Duration::from_millis(10));
        }
        let err = if warmed {
            match fault(world, &mut arm) {
                Ok(r) => return (r, arm, t),
                Err(err) => err,
            }
        } else {
            let (code, err) = world.wait();
            assert!(
                too_busy(code, &err),
                "the run ended before its fault: {err}"
            );
            err
        };
        let _ = arm.kill();
        let _ = arm.wait();
        assert!(
            attempt < 3,
            "three attempts could not keep real time: {err}"
        );
        eprintln!("attempt {attempt}: this host could not keep real time: once more");
    }
    unreachable!("the third attempt returns or fails")
}

/// Whether the CSV file `path` (being written) holds `bytes`.
fn holds(path: &Path, bytes: u64) -> bool {
    std::fs::metadata(path).is_ok_and(|m| m.len() >= bytes)
}

#[test]
fn remote_arms_over_mutual_tls_run_bit_identical_and_strangers_stay_out() {
    let dir = common::scratch("net-tls");
    let lab = dir.join("lab");
    let other = dir.join("other");
    let (c, out, e) = kairos(&[
        "certs",
        "--out",
        lab.to_str().unwrap(),
        "--host",
        "world",
        "--host",
        "cell-b",
    ]);
    assert_eq!(c, 0, "{e}");
    assert!(out.contains("cert.pem"), "{out}");
    assert_eq!(
        kairos(&["certs", "--out", other.to_str().unwrap(), "--host", "x"]).0,
        0
    );
    // a lab's CA is never replaced
    let (c, _, e) = kairos(&["certs", "--out", lab.to_str().unwrap(), "--host", "y"]);
    assert_eq!(c, 2, "{e}");
    let scenario = scenario_path("cell/handover.toml");
    let (summary, csv, log) = (
        dir.join("net.json"),
        dir.join("net-csv"),
        dir.join("net.mcap"),
    );
    let tls_world = lab.join("world");
    let mut world = Proc::start(&[
        "run",
        scenario.to_str().unwrap(),
        "--transport",
        "zenoh",
        "--listen",
        "tls/127.0.0.1:0",
        "--tls",
        tls_world.to_str().unwrap(),
        "--arm",
        "right=remote",
        "--summary",
        summary.to_str().unwrap(),
        "--csv",
        csv.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
        // a loaded 2-core machine running the other tests may stall an answer, or a
        // keep-alive, for a second: neither is what this test is about
        "--timeout-ms",
        "20000",
        "--lease-ms",
        "3000",
    ]);
    let endpoint = world.endpoint();
    assert!(endpoint.starts_with("tls/127.0.0.1:"), "{endpoint}");
    // a peer with a certificate of another CA: the TLS handshake refuses it
    let t = Instant::now();
    let stranger = other.join("x");
    let (c, _, e) = kairos(&[
        "arm",
        "--connect",
        &endpoint,
        "--tls",
        stranger.to_str().unwrap(),
        "--arm",
        "right",
        "--join-timeout-s",
        "2",
    ]);
    assert_eq!(c, 2, "{e}");
    assert!(e.contains("cannot connect to tls/127.0.0.1"), "{e}");
    assert!(t.elapsed() < Duration::from_secs(30), "{:?}", t.elapsed());
    // a peer without any certificate, in plain TCP on the TLS port
    let plain = endpoint.replacen("tls/", "tcp/", 1);
    let (c, _, e) = kairos(&[
        "arm",
        "--connect",
        &plain,
        "--arm",
        "right",
        "--join-timeout-s",
        "2",
    ]);
    assert_eq!(c, 2, "{e}");
    // the lab's own arm host joins; the run goes on as if nothing happened
    let cell_b = lab.join("cell-b");
    let (c, _, e) = kairos(&[
        "arm",
        "--connect",
        &endpoint,
        "--tls",
        cell_b.to_str().unwrap(),
        "--arm",
        "right",
        "--lease-ms",
        "3000",
    ]);
    assert_eq!(c, 0, "{e}");
    let (code, err) = world.wait();
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("right remote"), "{err}");
    let (ip_summary, ip_csv) = in_process(&dir, &scenario);
    let net = json(&summary);
    assert_eq!(physics(net.clone()), physics(json(&ip_summary)));
    for arm in ["left", "right"] {
        let a = std::fs::read(csv.join(format!("{arm}.csv"))).unwrap();
        let b = std::fs::read(ip_csv.join(format!("{arm}.csv"))).unwrap();
        assert!(a == b, "{arm}.csv differs over zenoh");
    }
    let n = &net["runtime"]["network"];
    assert_eq!(n["transport"], "zenoh");
    assert!(
        n["security"].as_str().unwrap().starts_with("mutual TLS"),
        "{n}"
    );
    assert_eq!(n["refused"].as_array().unwrap().len(), 0, "{n}");
    let right = &n["arms"][1];
    assert_eq!(right["name"], "right");
    // one machine, one clock: the estimate is within its own uncertainty of zero, give or
    // take a scheduling delay of the busy test machine
    let offset = right["clock_offset_ms"].as_f64().unwrap();
    let within = right["clock_offset_uncertainty_ms"].as_f64().unwrap();
    assert!(offset.abs() < within + 250.0, "{right}");
    // and the log is complete, with the network in its results
    let file = kairos_log::LogFile::open(&log).unwrap();
    let results = file.metadata("results").unwrap();
    assert_eq!(results["status"], "completed");
    let logged: Value = serde_json::from_str(&results["summary"]).unwrap();
    assert_eq!(logged["runtime"]["network"]["security"], n["security"]);
    let _ = std::fs::remove_dir_all(&dir);
}

/// A world over zenoh on loopback with `right` remote, real time, and the remote arm
/// process announcing a lease of `arm_lease_ms`; returns both and the CSV directory. The
/// world and its local arm announce 3 s: a 2-core machine busy with the other tests can
/// starve keep-alives for longer than the default 150 ms (docs/network.md), and only the
/// remote arm's faults are under test.
fn remote_handover(
    dir: &Path,
    extra: &[&str],
    arm_lease_ms: &str,
) -> (Proc, Child, std::path::PathBuf) {
    let long = with_duration(dir, "cell/handover.toml", 60.0);
    let csv = dir.join("csv");
    let summary = dir.join("summary.json");
    let log = dir.join("run.mcap");
    let mut args = vec![
        "run",
        long.to_str().unwrap(),
        "--transport",
        "zenoh",
        "--listen",
        "tcp/127.0.0.1:0",
        "--arm",
        "right=remote",
        "--realtime",
        "--csv",
        csv.to_str().unwrap(),
        "--summary",
        summary.to_str().unwrap(),
        "--log",
        log.to_str().unwrap(),
        "--lease-ms",
        "3000",
    ];
    args.extend(extra);
    let mut world = Proc::start(&args);
    let endpoint = world.endpoint();
    let arm = common::cli()
        .command()
        .args([
            "arm",
            "--connect",
            &endpoint,
            "--arm",
            "right",
            "--lease-ms",
            arm_lease_ms,
        ])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    world.line("arm(s) joined");
    (world, arm, csv)
}

#[test]
fn a_killed_remote_arm_is_a_named_fault_and_hold_goes_on_to_the_end() {
    let dir = common::scratch("net-kill");
    // early in the first motion (~0.05 s of its 1.07 s), so that braking on the path fits
    let (mut world, _, _) = keeping_up(
        || remote_handover(&dir, &["--on-fault", "hold"], "3000"),
        |csv, _| holds(&csv.join("right.csv.partial"), 16 * 1024),
        |world, arm| {
            signal("-9", arm.id());
            let _ = arm.wait();
            Ok(world)
        },
    );
    assert!(
        world
            .seen
            .iter()
            .any(|l| l.contains("250 Hz") || l.contains("listening"))
    );
    // held to the end: the run goes on (60 s of simulated time at 250 Hz is too long to
    // wait for, so it is stopped cleanly a second after the kill, the fault long in)
    std::thread::sleep(Duration::from_secs(1));
    assert!(world.child.try_wait().unwrap().is_none(), "the run went on");
    signal("-TERM", world.child.id());
    let (code, err) = world.wait();
    assert_ne!(code, 0, "{err}");
    let s = json(&dir.join("summary.json"));
    let f = &s["faults"][0];
    assert_eq!(f["arm"], "right");
    assert_eq!(f["kind"], "lost");
    let after = f["detected_after_ms"].as_f64().unwrap();
    eprintln!("kill -9 of the remote arm: detected {after:.1} ms after the request");
    assert!(after < 2000.0, "{f}");
    // held: the re-timer brakes the lost arm on its path (the world's stop law), and re-times
    // its partner around it — unless the arm's last re-timing (after deadline misses of a
    // loaded host) is still under way, when it takes the hold law and says so
    let held = s["retimes"].as_array().unwrap().iter().any(|r| {
        let cause = r["cause"].as_str().unwrap_or_default();
        r["tick"].as_u64() >= f["tick"].as_u64()
            && (cause.starts_with("held: right") && cause.contains("brakes on its path")
                || cause.starts_with("held: right on the hold law (lost")
                    && cause.contains("its last re-timing is still under way"))
    });
    assert!(held, "{}", s["retimes"]);
    // the first fault is the killed arm's (on a machine this loaded by parallel tests, the
    // local arm may miss deadlines of its own afterwards: zenoh's threads are not real
    // time); the log is finished
    let (c, _, e) = kairos(&["inspect", dir.join("run.mcap").to_str().unwrap()]);
    assert_eq!(c, 0, "{e}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_stopped_remote_host_is_a_named_fault_within_its_lease_and_the_run_ends_whole() {
    let dir = common::scratch("net-stop");
    // a hung host: alive, silent; its lease (300 ms) runs out before the hang timeout (5 s)
    let ((code, err), mut arm, _) = keeping_up(
        || remote_handover(&dir, &["--hang-timeout-ms", "5000"], "300"),
        |csv, _| holds(&csv.join("right.csv.partial"), 16 * 1024),
        |world, arm| {
            signal("-STOP", arm.id());
            ended(world)
        },
    );
    assert_eq!(code, 3, "{err}");
    let s = json(&dir.join("summary.json"));
    let f = &s["faults"][0];
    assert_eq!(f["arm"], "right", "{err}");
    assert_eq!(f["kind"], "lost", "{f}");
    let silent = silence_ms(&s, 1);
    eprintln!(
        "SIGSTOP of the remote arm: a named fault after {silent:.0} ms of silence (lease 300 ms)"
    );
    assert!(silent < 5000.0, "before the hang timeout: {f}");
    let (c, _, e) = kairos(&["inspect", dir.join("run.mcap").to_str().unwrap()]);
    assert_eq!(c, 0, "{e}");
    // woken, the arm finds its world gone and exits on its own
    signal("-CONT", arm.id());
    let end = Instant::now() + Duration::from_secs(10);
    while arm.try_wait().unwrap().is_none() {
        assert!(Instant::now() < end, "the woken arm did not exit");
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_network_input_is_refused_with_exit_2_and_a_located_error() {
    let cell = scenario_path("cell/handover.toml");
    let cell = cell.to_str().unwrap();
    let zen = ["run", cell, "--no-log", "--transport", "zenoh"];
    let run = |extra: &[&str]| kairos(&[&zen[..], extra].concat());
    for (extra, says) in [
        (&["--listen", "tcp/127.0.0.1"][..], "no port"),
        (&["--listen", "udp/127.0.0.1:7447"][..], "protocol `udp`"),
        (&["--listen", "tcp/10.9.8.7:7447"][..], "--insecure"),
        (&["--listen", "tls/127.0.0.1:0"][..], "--tls DIR"),
        (&["--arm", "nobody=remote"][..], "no arm nobody"),
        (&["--arm", "right=elsewhere"][..], "NAME=remote"),
        (&["--lease-ms", "1"][..], "lease"),
    ] {
        let (c, _, e) = run(extra);
        assert_eq!(c, 2, "{extra:?}: {e}");
        assert!(e.contains(says), "{extra:?}: {e}");
    }
    let (c, _, e) = kairos(&["run", cell, "--no-log", "--arm", "right=remote"]);
    assert_eq!(c, 2, "{e}");
    // a port in use
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port();
    let listen = format!("tcp/127.0.0.1:{port}");
    let (c, _, e) = run(&["--listen", &listen]);
    assert_eq!(c, 2, "{e}");
    assert!(e.contains(&format!("cannot listen on {listen}")), "{e}");
    // nothing listening: a located error within the join timeout
    drop(taken);
    let t = Instant::now();
    let (c, _, e) = kairos(&[
        "arm",
        "--connect",
        &listen,
        "--arm",
        "right",
        "--join-timeout-s",
        "1",
    ]);
    assert_eq!(c, 2, "{e}");
    assert!(e.contains(&format!("cannot connect to {listen}")), "{e}");
    assert!(!e.contains(".rs:"), "{e}");
    assert!(t.elapsed() < Duration::from_secs(20), "{:?}", t.elapsed());
    let (c, _, e) = kairos(&["arm", "--connect", "tcp/nowhere"]);
    assert_eq!(c, 2, "{e}");
}

/// The relay on the LAN test's link: 0.5 ± 0.1 ms each way, 20 ms stalls every 2 s.
const LAN_DELAY: Delay = Delay {
    delay: Duration::from_micros(500),
    jitter: Duration::from_micros(100),
    stall_every: Duration::from_secs(2),
    stall: Duration::from_millis(20),
};

/// Two network namespaces' worth of LAN on this machine: this (the world's) and a
/// namespace of the test's own, joined by a veth pair with addresses of a private /24; all
/// removed when dropped. `None` where it cannot be made (not root, no `ip`).
struct Lan {
    ns: String,
    host_if: String,
}

impl Lan {
    fn create() -> Option<Self> {
        let id = std::process::id() % 100_000;
        let lan = Self {
            ns: format!("kairos-{id}"),
            host_if: format!("kv{id}a"),
        };
        let peer = format!("kv{id}b");
        let net = 16 + (id % 200);
        let ok = |args: &[&str]| {
            Command::new("ip")
                .args(args)
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .status()
                .is_ok_and(|s| s.success())
        };
        let world_addr = format!("10.{net}.0.1/24");
        let arm_addr = format!("10.{net}.0.2/24");
        let steps: [&[&str]; 8] = [
            &["netns", "add", &lan.ns],
            &[
                "link",
                "add",
                &lan.host_if,
                "type",
                "veth",
                "peer",
                "name",
                &peer,
            ],
            &["link", "set", &peer, "netns", &lan.ns],
            &["addr", "add", &world_addr, "dev", &lan.host_if],
            &["link", "set", &lan.host_if, "up"],
            &[
                "netns", "exec", &lan.ns, "ip", "addr", "add", &arm_addr, "dev", &peer,
            ],
            &["netns", "exec", &lan.ns, "ip", "link", "set", &peer, "up"],
            &["netns", "exec", &lan.ns, "ip", "link", "set", "lo", "up"],
        ];
        // a namespace of a killed earlier run under this pid's name: removed first
        let _ = ok(&["link", "del", &lan.host_if]);
        let _ = ok(&["netns", "del", &lan.ns]);
        for step in steps {
            if !ok(step) {
                return None; // dropped: whatever was made is removed
            }
        }
        Some(lan)
    }

    /// The world's address on the LAN.
    fn world(&self) -> String {
        let id = std::process::id() % 100_000;
        format!("10.{}.0.1", 16 + (id % 200))
    }

    /// `kairos ARGS` inside the arm's namespace.
    fn kairos(&self, args: &[&str]) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.ns, env!("CARGO_BIN_EXE_kairos")])
            .args(args);
        c
    }

    fn link(&self, up: bool) {
        let state = if up { "up" } else { "down" };
        assert!(
            Command::new("ip")
                .args(["link", "set", &self.host_if, state])
                .status()
                .unwrap()
                .success()
        );
    }
}

impl Drop for Lan {
    fn drop(&mut self) {
        let _ = Command::new("ip")
            .args(["link", "del", &self.host_if])
            .status();
        let _ = Command::new("ip").args(["netns", "del", &self.ns]).status();
    }
}

#[test]
fn across_a_veth_lan_an_arm_runs_bit_identical_and_a_downed_link_is_a_named_fault() {
    let Some(lan) = Lan::create() else {
        eprintln!(
            "network namespaces cannot be made here (not root, or no `ip`): the remote-arm tests above ran over loopback only"
        );
        return;
    };
    let dir = common::scratch("net-lan");
    let scenario = scenario_path("cell/handover.toml");
    let listen = format!("tcp/{}:0", lan.world());
    let summary = dir.join("lan.json");
    let run = |scenario: &Path, extra: &[&str], summary: &Path| {
        let mut args = vec![
            "run",
            scenario.to_str().unwrap(),
            "--no-log",
            "--transport",
            "zenoh",
            "--listen",
            &listen,
            "--insecure",
            "--arm",
            "right=remote",
            "--summary",
            summary.to_str().unwrap(),
            "--lease-ms",
            "3000",
        ];
        args.extend(extra);
        let mut world = Proc::start(&args);
        // the link as a loaded LAN has it: the relay on the world's address delays each
        // direction 0.5 ± 0.1 ms and stalls 20 ms every 2 s (a congested switch)
        let upstream: SocketAddr = world.endpoint().trim_start_matches("tcp/").parse().unwrap();
        let relay = Relay::bind(SocketAddr::new(upstream.ip(), 0), upstream, LAN_DELAY).unwrap();
        let endpoint = format!("tcp/{}", relay.addr());
        let arm = lan
            .kairos(&[
                "arm",
                "--connect",
                &endpoint,
                "--insecure",
                "--arm",
                "right",
                "--lease-ms",
                "300",
            ])
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        world.line("arm(s) joined");
        (world, arm, relay)
    };
    // lock-step across the LAN: the in-process run, bit for bit
    let (world, arm, _relay) = run(&scenario, &[], &summary);
    let (code, err) = world.wait();
    assert_eq!(code, 0, "{err}");
    let out = arm.wait_with_output().unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let (ip, _) = in_process(&dir, &scenario);
    let s = json(&summary);
    assert_eq!(physics(s.clone()), physics(json(&ip)));
    assert!(
        s["runtime"]["network"]["security"]
            .as_str()
            .unwrap()
            .contains("--insecure")
    );
    // the link taken down mid-run (real time): the remote arm is a named fault within its
    // lease, and the arm, cut off from its world, stops on its own
    let long = with_duration(&dir, "cell/handover.toml", 60.0);
    let rt_summary = dir.join("down.json");
    // 2.5 s at the default rate, a stall in it, before the link goes down
    let ((code, err), mut arm, _relay) = keeping_up(
        || {
            run(
                &long,
                &["--realtime", "--hang-timeout-ms", "5000"],
                &rt_summary,
            )
        },
        |_, t0| t0.elapsed() >= Duration::from_millis(2500),
        |world, _| {
            lan.link(false);
            let end = ended(world);
            lan.link(true);
            end
        },
    );
    assert_eq!(code, 3, "{err}");
    let s = json(&rt_summary);
    let f = &s["faults"][0];
    assert_eq!(f["arm"], "right", "{s}");
    assert_eq!(f["kind"], "lost", "{f}");
    let rt = &s["runtime"];
    let right = &rt["arms"][1];
    eprintln!(
        "real time over the veth LAN and the relay at {} Hz: {} answered, {} missed, latency p50 {:.0} µs, p99 {:.0} µs",
        rt["rate_hz"],
        right["answered"],
        right["misses"],
        right["latency"]["p50_us"],
        right["latency"]["p99_us"]
    );
    // the relay's two delays are in every answer
    assert!(
        right["latency"]["p50_us"].as_f64().unwrap() >= 800.0,
        "{right}"
    );
    let silent = silence_ms(&s, 1);
    eprintln!(
        "veth link down: the remote arm a named fault after {silent:.0} ms of silence (lease 300 ms)"
    );
    assert!(silent < 5000.0, "before the hang timeout: {f}");
    let end = Instant::now() + Duration::from_secs(10);
    while arm.try_wait().unwrap().is_none() {
        assert!(Instant::now() < end, "the cut-off arm did not stop");
        std::thread::sleep(Duration::from_millis(20));
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_ipc_measures_zenoh_beside_iceoryx2_and_through_a_delayed_link() {
    let dir = common::scratch("net-bench");
    let out = dir.join("bench.json");
    let (c, text, e) = kairos(&[
        "bench",
        "ipc",
        "--transport",
        "iceoryx2,zenoh",
        // not the lease under test: 3 s, so a loaded machine's stall ends no run
        "--lease-ms",
        "3000",
        "--delay-ms",
        "0.5",
        "--arms",
        "1",
        "--wait",
        "hybrid",
        "--ticks",
        "1000",
        "--realtime-arms",
        "1",
        "--realtime-wait",
        "block",
        "--realtime-rates",
        "250",
        "--realtime-secs",
        "1",
        "--json",
        out.to_str().unwrap(),
    ]);
    assert_eq!(c, 0, "{e}");
    assert!(text.contains("| zenoh, relay 0.50 ± 0.10 ms |"), "{text}");
    let b = json(&out);
    let rows = b["lock_step"].as_array().unwrap();
    let names: Vec<&str> = rows
        .iter()
        .map(|r| r["transport"].as_str().unwrap())
        .collect();
    assert_eq!(names, ["iceoryx2", "zenoh", "zenoh, relay 0.50 ± 0.10 ms"]);
    // the relay's delay is in the round trip: 2 × 0.5 ms at least
    assert!(
        rows[2]["round_trip_p50_us"].as_f64().unwrap() >= 1000.0,
        "{}",
        rows[2]
    );
    // Each real-time measurement is a row or, where this host could not hold the rate (a
    // busy machine), a failure that says so; the shared-memory one is always a row.
    let (done, failed) = (
        b["realtime"].as_array().unwrap(),
        b["realtime_failed"].as_array().unwrap(),
    );
    assert_eq!(done.len() + failed.len(), 3, "{b}");
    assert_eq!(done[0]["transport"], "iceoryx2", "{b}");
    assert!(done.iter().all(|r| r["rate_hz"] == 250.0), "{b}");
    for f in failed {
        let reason = f["reason"].as_str().unwrap();
        assert!(reason.contains("real time cannot keep up"), "{f}");
        let row = format!(
            "- not measured: {} at 250 Hz, 1 arm(s), `block`: ",
            f["transport"].as_str().unwrap()
        );
        assert!(text.contains(&row), "{text}");
    }
    let (c, _, e) = kairos(&["bench", "ipc", "--delay-ms", "0.5", "--realtime-secs", "0"]);
    assert_eq!(c, 2, "{e}");
    assert!(e.contains("--transport zenoh"), "{e}");
    let (c, _, e) = kairos(&[
        "bench",
        "ipc",
        "--transport",
        "zenoh",
        "--lease-ms",
        "5",
        "--realtime-secs",
        "0",
    ]);
    assert_eq!(c, 2, "{e}");
    assert!(
        e.contains("--lease-ms 5") && e.contains("20 to 10000 ms"),
        "{e}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}
