//! The zenoh link on loopback, world and arm in this process as separate zenoh peers: the
//! runtime's messages arrive bit for bit, every peer the world turns away is named, and each
//! end learns within a lease that the other is gone.
#![allow(clippy::unwrap_used, clippy::expect_used)]

use kairos_net::{NetArm, NetOptions, NetWorld, join, keys};
use kairos_runtime::msg::{self, CommandMsg, Header, Kind, RetimeMsg, SCHEMA_VERSION, StateMsg};
use kairos_runtime::{ArmTransport, WorldTransport};
use std::time::{Duration, Instant};
use zenoh::Wait;

const TOKEN: u64 = 0x00c0_ffee_1234_5678;
/// The lease both ends announce here [ms].
const LEASE_MS: u64 = 100;

fn loopback(endpoint: &str) -> NetOptions {
    NetOptions::new(endpoint, None, false, LEASE_MS).unwrap()
}

fn world() -> NetWorld {
    NetWorld::listen(
        &loopback("tcp/127.0.0.1:0"),
        TOKEN,
        vec![("a".into(), b"setup of a".to_vec())],
    )
    .unwrap()
}

/// A bare zenoh peer on `endpoint`: not a kairos arm.
fn intruder(endpoint: &str) -> zenoh::Session {
    let mut c = zenoh::Config::default();
    for (k, v) in [
        ("mode", "\"peer\"".to_owned()),
        ("scouting/multicast/enabled", "false".into()),
        ("listen/endpoints", "[]".into()),
        ("connect/endpoints", format!("[\"{endpoint}\"]")),
    ] {
        c.insert_json5(k, &v).unwrap();
    }
    zenoh::open(c).wait().unwrap()
}

/// Waits up to 5 s for `f` to give `Some`.
fn eventually<T>(mut f: impl FnMut() -> Option<T>) -> T {
    let end = Instant::now() + Duration::from_secs(5);
    loop {
        if let Some(v) = f() {
            return v;
        }
        assert!(Instant::now() < end, "not within 5 s");
        std::thread::sleep(Duration::from_millis(2));
    }
}

fn state(tick: u64) -> StateMsg {
    let mut m = StateMsg {
        header: Header::new(TOKEN, Kind::Tick, 0, tick, tick + 1, tick as f64 * 1e-3),
        ..StateMsg::default()
    };
    for (j, q) in m.q.iter_mut().enumerate() {
        *q = (j as f64 + 0.1).sin() / 3.0;
    }
    m.qd[0] = -1e-300;
    m
}

#[test]
fn messages_arrive_bit_for_bit_and_every_refused_peer_is_named() {
    let mut world = world();
    let endpoint = world.endpoint().to_owned();
    let opts = loopback(&endpoint);
    // an arm this run does not have
    let e = join(&opts, "zz", Duration::from_secs(5))
        .unwrap_err()
        .to_string();
    assert!(e.contains("no arm zz in this run"), "{e}");
    // a peer of another message version
    let bad = intruder(&endpoint);
    let old = serde_json::json!({"version": SCHEMA_VERSION - 1, "kairos": "0.0.1", "arm": "a", "host": "old", "unix_ns": 0});
    let reason = eventually(|| {
        let r = bad
            .get(keys::setup("a"))
            .payload(old.to_string())
            .timeout(Duration::from_secs(1))
            .wait()
            .unwrap();
        r.recv().ok().map(|reply| {
            reply
                .into_result()
                .unwrap_err()
                .payload()
                .to_bytes()
                .into_owned()
        })
    });
    let reason = String::from_utf8(reason).unwrap();
    assert!(
        reason.contains(&format!("message version {}", SCHEMA_VERSION - 1)),
        "{reason}"
    );
    // the arm itself
    let joined = join(&opts, "a", Duration::from_secs(5)).unwrap();
    assert_eq!(joined.setup, b"setup of a");
    let mut arm = NetArm::bind(joined, TOKEN, 0).unwrap();
    let hello = CommandMsg::with_message(Header::new(TOKEN, Kind::Hello, 0, 0, 0, 0.0), "hello");
    arm.send_command(&hello, true).unwrap();
    let got = eventually(|| {
        world.block(Duration::from_millis(10)).unwrap();
        world.receive(0).unwrap()
    });
    assert_eq!(got, hello);
    // once joined, a second process for the same arm is turned away
    let e = join(&opts, "a", Duration::from_secs(5))
        .unwrap_err()
        .to_string();
    assert!(e.contains("already joined"), "{e}");
    // states, re-timings and commands, bit for bit
    for tick in 0..50 {
        let s = state(tick);
        world.send_state(0, &s, true).unwrap();
        let m = eventually(|| {
            arm.block(Duration::from_millis(10)).unwrap();
            arm.receive_state().unwrap()
        });
        assert_eq!(msg::encode(&m), msg::encode(&s));
        let mut c = CommandMsg::new(m.header, &kairos_control::Command::idle());
        c.tau[1] = f64::from_bits(0x3ff0_0000_0000_0001);
        c.xi = tick as f64 / 7.0;
        arm.send_command(&c, true).unwrap();
        let back = eventually(|| {
            world.block(Duration::from_millis(10)).unwrap();
            world.receive(0).unwrap()
        });
        assert_eq!(msg::encode(&back), msg::encode(&c));
    }
    let r = RetimeMsg::new(
        Header::new(TOKEN, Kind::Retime, 0, 9, 9, 0.0),
        1,
        &[kairos_control::Retime::Go {
            task: 0,
            at: 1.0 / 3.0,
        }],
    )
    .unwrap();
    world.send_retime(0, &r).unwrap();
    let back = eventually(|| arm.receive_retime().unwrap());
    assert_eq!(msg::encode(&back), msg::encode(&r));
    // a replayed setup of another run, a message of another version, one of another size
    let other = CommandMsg::with_message(Header::new(TOKEN ^ 1, Kind::Hello, 0, 0, 0, 0.0), "hi");
    bad.put(keys::command(TOKEN ^ 1, 0), msg::encode(&other).to_vec())
        .wait()
        .unwrap();
    let mut v1 = hello;
    v1.header.version = SCHEMA_VERSION + 1;
    bad.put(keys::command(TOKEN, 0), msg::encode(&v1).to_vec())
        .wait()
        .unwrap();
    bad.put(keys::command(TOKEN, 0), vec![0_u8; 17])
        .wait()
        .unwrap();
    // six refusals, each named; the last three race the world's subscriber on a busy machine
    let says = [
        "no arm zz",
        "message version",
        "already joined",
        "another run's setup",
        "a message of 17 bytes",
    ];
    let end = Instant::now() + Duration::from_secs(5);
    loop {
        let text: Vec<String> = world
            .refused()
            .iter()
            .map(|r| format!("{}: {}", r.peer, r.reason))
            .collect();
        let missing: Vec<&str> = says
            .iter()
            .copied()
            .filter(|says| !text.iter().any(|t| t.contains(says)))
            .collect();
        if missing.is_empty() {
            break;
        }
        assert!(
            Instant::now() < end,
            "{missing:?} not within 5 s in {text:#?}"
        );
        std::thread::sleep(Duration::from_millis(2));
    }
    // none of them reached the world's queue
    world.block(Duration::from_millis(50)).unwrap();
    assert_eq!(world.receive(0).unwrap(), None);
    let stats = world.network().unwrap();
    assert_eq!(stats.arms[0].host, kairos_net::join::host_name());
    assert!(stats.security.contains("loopback"));
    // a peer declares arm a's token and withdraws it: the arm's own token and session live
    // on, and the arm is not lost (a stranger cannot fault an arm so)
    let forged = bad
        .liveliness()
        .declare_token(keys::arm_alive(TOKEN, 0))
        .wait()
        .unwrap();
    std::thread::sleep(Duration::from_millis(2 * LEASE_MS));
    forged.undeclare().wait().unwrap();
    std::thread::sleep(Duration::from_millis(3 * LEASE_MS));
    assert_eq!(world.lost(0), None, "a withdrawn token of a live arm");
    // the arm's process ends (its session closes): the world knows within a lease
    let t = Instant::now();
    drop(arm);
    let why = eventually(|| world.lost(0));
    assert!(why.contains("liveliness lapsed"), "{why}");
    assert!(
        t.elapsed() < Duration::from_millis(3 * LEASE_MS),
        "{:?}",
        t.elapsed()
    );
}

#[test]
fn an_arm_knows_within_a_lease_that_its_world_is_gone() {
    let world = world();
    let opts = loopback(world.endpoint());
    let joined = join(&opts, "a", Duration::from_secs(5)).unwrap();
    let mut arm = NetArm::bind(joined, TOKEN, 0).unwrap();
    assert!(arm.world_alive().is_ok());
    let t = Instant::now();
    drop(world);
    let e = eventually(|| arm.world_alive().err());
    assert!(e.to_string().contains("the world is gone"), "{e}");
    assert!(
        t.elapsed() < Duration::from_millis(3 * LEASE_MS),
        "{:?}",
        t.elapsed()
    );
}

#[test]
fn nothing_listening_is_a_located_error_within_the_timeout() {
    // a port nothing listens on: bind one, note it, free it
    let port = std::net::TcpListener::bind("127.0.0.1:0")
        .unwrap()
        .local_addr()
        .unwrap()
        .port();
    let t = Instant::now();
    let e = join(
        &loopback(&format!("tcp/127.0.0.1:{port}")),
        "a",
        Duration::from_secs(1),
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains(&format!("cannot connect to tcp/127.0.0.1:{port}")),
        "{e}"
    );
    assert!(
        !e.contains(".rs:"),
        "no source locations in a user's error: {e}"
    );
    assert!(t.elapsed() < Duration::from_secs(5), "{:?}", t.elapsed());
    // a port in use
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let port = taken.local_addr().unwrap().port();
    let e = NetWorld::listen(&loopback(&format!("tcp/127.0.0.1:{port}")), TOKEN, vec![])
        .unwrap_err()
        .to_string();
    assert!(
        e.contains(&format!("cannot listen on tcp/127.0.0.1:{port}")),
        "{e}"
    );
}
