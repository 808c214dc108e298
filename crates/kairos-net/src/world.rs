//! The world's end over zenoh: it listens, serves each arm its setup (asked for by name),
//! publishes states and re-timings, collects commands, and watches every arm's liveliness.
//! It admits only its own run's arms, once each, and names every peer it turns away.

use crate::error::{NetError, zenoh};
use crate::join::{JoinRequest, RECHECK, connected, unix_ns};
use crate::keys;
use crate::options::NetOptions;
use kairos_contract::{NetworkStats, Refusal, RemoteArm};
use kairos_runtime::msg::{self, CommandMsg, Kind, RetimeMsg, SCHEMA_VERSION, StateMsg};
use kairos_runtime::{LinkError, WorldTransport};
use std::collections::{HashSet, VecDeque};
use std::sync::mpsc::{Receiver, RecvTimeoutError, Sender, channel};
use std::sync::{Arc, Mutex, MutexGuard};
use std::time::{Duration, Instant};
use zenoh::Wait;
use zenoh::pubsub::Publisher;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::SampleKind;

/// How long the world waits, at an arm's hello, for its subscriptions to reach it (they
/// travel ahead of the hello on the same link; this only bounds a pathological case).
const MATCH_PATIENCE: Duration = Duration::from_secs(2);

/// What an arm told the world when it asked for its setup.
#[derive(Debug, Clone)]
struct Joined {
    host: String,
    /// Its wall clock less the world's at receipt \[ns\].
    clock_ns: i128,
    /// Its zenoh session's id, when it said.
    zid: Option<zenoh::session::ZenohId>,
}

/// What the zenoh callbacks and the world share.
#[derive(Debug)]
struct Shared {
    token: u64,
    started: Instant,
    lease: Duration,
    names: Vec<String>,
    setups: Vec<Vec<u8>>,
    joined: Vec<Option<Joined>>,
    hello: Vec<bool>,
    /// Its liveliness token deleted since it said hello: a hint until its session is gone
    /// too (zenoh may delete and re-declare a token as the mesh changes).
    gone: Vec<bool>,
    lost: Vec<Option<String>>,
    /// Faulted: never admitted again.
    released: Vec<bool>,
    refused: Vec<Refusal>,
    /// Refusals already recorded (peer and reason), so a repeating peer is named once.
    seen: HashSet<(String, String)>,
}

impl Shared {
    fn refuse(&mut self, peer: String, reason: String) {
        if self.seen.insert((peer.clone(), reason.clone())) {
            self.refused.push(Refusal {
                at_s: self.started.elapsed().as_secs_f64(),
                peer,
                reason,
            });
        }
    }

    /// Arm index by name.
    fn index(&self, name: &str) -> Option<usize> {
        self.names.iter().position(|n| n == name)
    }

    /// The answer to a setup query: the setup, or why not.
    fn admit(&mut self, name: &str, payload: Option<Vec<u8>>) -> Result<Vec<u8>, String> {
        let req: Option<JoinRequest> = payload.and_then(|p| serde_json::from_slice(&p).ok());
        let Some(req) = req else {
            let reason =
                "malformed join request (not a kairos arm of a compatible version)".to_owned();
            self.refuse(format!("arm {name}"), reason.clone());
            return Err(reason);
        };
        let peer = format!("arm {name} on {} (kairos {})", req.host, req.kairos);
        let refusal = if req.version != SCHEMA_VERSION {
            Some(format!(
                "message version {}, this run speaks {SCHEMA_VERSION}: run the same kairos on every host",
                req.version
            ))
        } else {
            match self.index(name) {
                None => Some(format!(
                    "no arm {name} in this run (its arms: {})",
                    self.names.join(", ")
                )),
                Some(i) if self.released[i] || self.lost[i].is_some() => Some(format!(
                    "arm {name} faulted in this run and is not readmitted"
                )),
                Some(i) if self.hello[i] => Some(format!(
                    "arm {name} already joined from {}; a second process for it is not admitted",
                    self.joined[i].as_ref().map_or("?", |j| j.host.as_str())
                )),
                Some(_) => None,
            }
        };
        if let Some(reason) = refusal {
            self.refuse(peer, reason.clone());
            return Err(reason);
        }
        let Some(i) = self.index(name) else {
            return Err(format!("no arm {name}"));
        };
        self.joined[i] = Some(Joined {
            host: req.host,
            clock_ns: i128::from(req.unix_ns) - i128::from(unix_ns()),
            zid: req.zid.and_then(|z| z.parse().ok()),
        });
        Ok(self.setups[i].clone())
    }

    /// A command sample on `key`: `Some` for one of this run's arms to hand on.
    fn command(&mut self, key: &str, bytes: &[u8]) -> Option<(usize, CommandMsg)> {
        let Some((token, arm)) = keys::parse_command(key) else {
            self.refuse(
                format!("a peer publishing on {key}"),
                "not a kairos key".into(),
            );
            return None;
        };
        if token != self.token {
            self.refuse(
                format!("a peer publishing as arm {arm} of run {token:016x}"),
                format!(
                    "another run's setup (this run is {:016x}): replayed, or a stale arm of an earlier run",
                    self.token
                ),
            );
            return None;
        }
        let name = self.names.get(arm).cloned();
        let Some(name) = name else {
            self.refuse(
                format!("a peer publishing as arm {arm}"),
                format!("this run has {} arms", self.names.len()),
            );
            return None;
        };
        let Some(m) = msg::decode::<CommandMsg>(bytes) else {
            self.refuse(
                format!("a peer publishing as arm {name}"),
                format!(
                    "a message of {} bytes where this run's are {}: another kairos version",
                    bytes.len(),
                    std::mem::size_of::<CommandMsg>()
                ),
            );
            return None;
        };
        if m.header.version != SCHEMA_VERSION || m.header.token != self.token {
            self.refuse(
                format!("a peer publishing as arm {name}"),
                format!(
                    "message version {} of run {:016x}, this run speaks {SCHEMA_VERSION} as {:016x}",
                    m.header.version, m.header.token, self.token
                ),
            );
            return None;
        }
        if m.header.check(self.token) == Some(Kind::Hello) {
            if self.joined[arm].is_none() {
                self.refuse(
                    format!("a peer publishing as arm {name}"),
                    "a hello without asking for its setup".into(),
                );
                return None;
            }
            self.hello[arm] = true;
        }
        Some((arm, m))
    }

    /// A change of arm `arm`'s liveliness.
    fn liveliness(&mut self, arm: usize, kind: SampleKind) {
        let Some(name) = self.names.get(arm).cloned() else {
            return;
        };
        match kind {
            SampleKind::Delete if self.hello[arm] && self.lost[arm].is_none() => {
                self.gone[arm] = true;
            }
            SampleKind::Put if self.released[arm] || self.lost[arm].is_some() => self.refuse(
                format!("arm {name}'s host"),
                "came back after its arm faulted: not readmitted".into(),
            ),
            SampleKind::Put => self.gone[arm] = false,
            SampleKind::Delete => {}
        }
    }
}

/// The world's end over zenoh ([`WorldTransport`]).
pub struct NetWorld {
    shared: Arc<Mutex<Shared>>,
    state_pubs: Vec<Publisher<'static>>,
    retime_pubs: Vec<Publisher<'static>>,
    queues: Vec<VecDeque<CommandMsg>>,
    rx: Receiver<(usize, CommandMsg)>,
    endpoint: String,
    security: String,
    lease: Duration,
    /// Per arm: while its token is deleted but its session is not, when to look again.
    recheck: Vec<Instant>,
    // Declarations live as long as the world; the session last.
    _commands: zenoh::pubsub::Subscriber<()>,
    _setups: zenoh::query::Queryable<()>,
    _alive: zenoh::pubsub::Subscriber<()>,
    _token: zenoh::liveliness::LivelinessToken,
    session: zenoh::Session,
}

impl std::fmt::Debug for NetWorld {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NetWorld")
            .field("endpoint", &self.endpoint)
            .field("security", &self.security)
            .finish()
    }
}

fn lock(m: &Mutex<Shared>) -> MutexGuard<'_, Shared> {
    m.lock().unwrap_or_else(std::sync::PoisonError::into_inner)
}

impl NetWorld {
    /// Listens on `opts`' endpoint for run `token`'s arms, each given by name with the
    /// setup it is served.
    ///
    /// # Errors
    /// [`NetError::Open`] when zenoh cannot listen there (a port in use, an address not of
    /// this host, unreadable certificates); [`NetError::Zenoh`] when it refuses a declaration.
    pub fn listen(
        opts: &NetOptions,
        token: u64,
        arms: Vec<(String, Vec<u8>)>,
    ) -> Result<Self, NetError> {
        let config = opts.zenoh_config(true, Duration::ZERO)?;
        let session = zenoh::open(config).wait().map_err(|e| NetError::Open {
            role: "cannot listen on",
            endpoint: opts.endpoint.to_string(),
            reason: crate::error::words(e),
        })?;
        let n = arms.len();
        let (names, setups): (Vec<_>, Vec<_>) = arms.into_iter().unzip();
        let shared = Arc::new(Mutex::new(Shared {
            token,
            started: Instant::now(),
            lease: opts.lease,
            names,
            setups,
            joined: vec![None; n],
            hello: vec![false; n],
            gone: vec![false; n],
            lost: vec![None; n],
            released: vec![false; n],
            refused: Vec::new(),
            seen: HashSet::new(),
        }));
        // Drop, not Block: the world must never wait on one arm's link (a link that went
        // down held a blocking `put` for the transport's 5 s close timeout). In lock-step at
        // most a re-timing and a state per arm are in flight, within the queue's two batches,
        // so nothing is dropped on a live link; on a dead one the lease names the arm.
        let publisher = |key: String| {
            session
                .declare_publisher(key.clone())
                .congestion_control(CongestionControl::Drop)
                .priority(Priority::RealTime)
                .express(true)
                .wait()
                .map_err(|e| zenoh(&key, e))
        };
        let state_pubs = (0..n)
            .map(|i| publisher(keys::state(token, i)))
            .collect::<Result<Vec<_>, _>>()?;
        let retime_pubs = (0..n)
            .map(|i| publisher(keys::retime(token, i)))
            .collect::<Result<Vec<_>, _>>()?;
        let (tx, rx): (Sender<(usize, CommandMsg)>, _) = channel();
        let s = Arc::clone(&shared);
        let commands = session
            .declare_subscriber(keys::COMMANDS)
            .callback(move |sample| {
                let bytes = sample.payload().to_bytes();
                let got = lock(&s).command(sample.key_expr().as_str(), &bytes);
                if let Some(m) = got {
                    let _ = tx.send(m);
                }
            })
            .wait()
            .map_err(|e| zenoh(keys::COMMANDS, e))?;
        let s = Arc::clone(&shared);
        let setups = session
            .declare_queryable(keys::SETUPS)
            .callback(move |query| {
                let key = query.key_expr().as_str().to_owned();
                let name = key.rsplit('/').next().unwrap_or_default().to_owned();
                let payload = query.payload().map(|p| p.to_bytes().into_owned());
                let answer = lock(&s).admit(&name, payload);
                let _ = match answer {
                    Ok(setup) => query.reply(key, setup).wait(),
                    Err(reason) => query.reply_err(reason).wait(),
                };
            })
            .wait()
            .map_err(|e| zenoh(keys::SETUPS, e))?;
        let s = Arc::clone(&shared);
        let alive_key = keys::arms_alive(token);
        let alive = session
            .liveliness()
            .declare_subscriber(alive_key.clone())
            .callback(move |sample| {
                if let Some(i) = keys::parse_arm_alive(sample.key_expr().as_str()) {
                    lock(&s).liveliness(i, sample.kind());
                }
            })
            .wait()
            .map_err(|e| zenoh(&alive_key, e))?;
        let world_key = keys::world_alive(token);
        let token_decl = session
            .liveliness()
            .declare_token(world_key.clone())
            .wait()
            .map_err(|e| zenoh(&world_key, e))?;
        let endpoint = listening(&session, opts);
        Ok(Self {
            shared,
            state_pubs,
            retime_pubs,
            queues: vec![VecDeque::new(); n],
            rx,
            endpoint,
            security: opts.describe(),
            lease: opts.lease,
            recheck: vec![Instant::now(); n],
            _commands: commands,
            _setups: setups,
            _alive: alive,
            _token: token_decl,
            session,
        })
    }

    /// The endpoint an arm connects to (the port zenoh chose when asked for port 0; this
    /// machine's loopback for an unspecified address).
    pub fn endpoint(&self) -> &str {
        &self.endpoint
    }

    /// Peers refused so far.
    pub fn refused(&self) -> Vec<Refusal> {
        lock(&self.shared).refused.clone()
    }

    fn drain(&mut self) {
        while let Ok((i, m)) = self.rx.try_recv() {
            self.queues[i].push_back(m);
        }
    }

    /// Waits (bounded) until arm `i`'s subscriptions have reached this session, so its
    /// first state is not published to nobody.
    fn matched(&self, i: usize) {
        let deadline = Instant::now() + MATCH_PATIENCE;
        let ok = |p: &Publisher<'_>| p.matching_status().wait().is_ok_and(|m| m.matching());
        while Instant::now() < deadline && !(ok(&self.state_pubs[i]) && ok(&self.retime_pubs[i])) {
            std::thread::sleep(Duration::from_millis(1));
        }
    }
}

/// The endpoint arms reach the session at: as given, with the port zenoh bound and a
/// reachable host for an unspecified address.
fn listening(session: &zenoh::Session, opts: &NetOptions) -> String {
    let mut e = opts.endpoint.clone();
    if e.port == 0 {
        let locators = session.info().locators().wait();
        if let Some(port) = locators
            .iter()
            .filter_map(|l| {
                l.address()
                    .as_str()
                    .rsplit_once(':')
                    .map(|(_, p)| p.to_owned())
            })
            .find_map(|p| p.parse::<u16>().ok())
        {
            e.port = port;
        }
    }
    match e.host.parse::<std::net::IpAddr>() {
        Ok(a) if a.is_unspecified() => {
            e.host = if a.is_ipv4() { "127.0.0.1" } else { "::1" }.into();
        }
        _ => {}
    }
    e.locator()
}

fn net(what: &str, e: impl std::fmt::Display) -> LinkError {
    crate::error::zenoh(what, e).into()
}

impl WorldTransport for NetWorld {
    fn send_state(&mut self, arm: usize, m: &StateMsg, _notify: bool) -> Result<(), LinkError> {
        let p = &self.state_pubs[arm];
        p.put(msg::encode(m).to_vec())
            .wait()
            .map_err(|e| net(p.key_expr().as_str(), e))
    }

    fn send_retime(&mut self, arm: usize, m: &RetimeMsg) -> Result<(), LinkError> {
        let p = &self.retime_pubs[arm];
        p.put(msg::encode(m).to_vec())
            .wait()
            .map_err(|e| net(p.key_expr().as_str(), e))
    }

    fn receive(&mut self, arm: usize) -> Result<Option<CommandMsg>, LinkError> {
        self.drain();
        let m = self.queues[arm].pop_front();
        if let Some(m) = &m
            && m.header.kind == Kind::Hello as u32
        {
            self.matched(arm);
        }
        Ok(m)
    }

    fn block(&mut self, timeout: Duration) -> Result<(), LinkError> {
        self.drain();
        if self.queues.iter().any(|q| !q.is_empty()) {
            return Ok(());
        }
        match self.rx.recv_timeout(timeout) {
            Ok((i, m)) => self.queues[i].push_back(m),
            Err(RecvTimeoutError::Timeout) => {}
            Err(RecvTimeoutError::Disconnected) => {
                return Err(net("commands", "the subscriber is gone"));
            }
        }
        Ok(())
    }

    fn lost(&mut self, arm: usize) -> Option<String> {
        let zid = {
            let s = lock(&self.shared);
            if s.lost[arm].is_some() || !s.gone[arm] {
                return s.lost[arm].clone();
            }
            s.joined[arm].as_ref().and_then(|j| j.zid)
        };
        // Its token is deleted: gone once its session is gone too, looked at every RECHECK
        // (not every tick). Asked without the lock: zenoh's callbacks take it.
        let now = Instant::now();
        if now < self.recheck[arm] {
            return None;
        }
        if zid.is_some_and(|zid| connected(&self.session, zid)) {
            self.recheck[arm] = now + RECHECK;
            return None;
        }
        let mut s = lock(&self.shared);
        if s.gone[arm] && s.lost[arm].is_none() {
            s.lost[arm] = Some(format!(
                "its host's liveliness lapsed (lease {} ms): the process was killed, its host hung, or the link went down",
                s.lease.as_millis()
            ));
        }
        s.lost[arm].clone()
    }

    fn release(&mut self, arm: usize) {
        lock(&self.shared).released[arm] = true;
    }

    fn network(&mut self) -> Option<NetworkStats> {
        let s = lock(&self.shared);
        Some(NetworkStats {
            transport: "zenoh".into(),
            endpoint: self.endpoint.clone(),
            security: self.security.clone(),
            lease_ms: self.lease.as_secs_f64() * 1e3,
            arms: s
                .names
                .iter()
                .zip(&s.joined)
                .map(|(name, j)| RemoteArm {
                    name: name.clone(),
                    host: j
                        .as_ref()
                        .map_or_else(|| "never joined".into(), |j| j.host.clone()),
                    clock_offset_ms: j.as_ref().map(|j| j.clock_ns as f64 / 1e6),
                    clock_offset_uncertainty_ms: None,
                })
                .collect(),
            refused: s.refused.clone(),
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Waits up to 5 s for `f`.
    fn eventually(mut f: impl FnMut() -> bool) {
        let end = Instant::now() + Duration::from_secs(5);
        while !f() {
            assert!(Instant::now() < end, "not within 5 s");
            std::thread::sleep(Duration::from_millis(2));
        }
    }

    #[test]
    fn an_arm_is_lost_when_its_token_and_its_session_are_gone_not_its_token_alone() {
        let opts = NetOptions::new("tcp/127.0.0.1:0", None, false, 3000).unwrap();
        let mut world = NetWorld::listen(&opts, 7, vec![("a".into(), Vec::new())]).unwrap();
        let peer = NetOptions::new(world.endpoint(), None, false, 3000).unwrap();
        let config = peer.zenoh_config(false, Duration::from_secs(5)).unwrap();
        let arm = zenoh::open(config).wait().unwrap();
        let zid = arm.zid();
        // joined and said hello, as an arm does
        {
            let mut s = lock(&world.shared);
            s.joined[0] = Some(Joined {
                host: "here".into(),
                clock_ns: 0,
                zid: Some(zid),
            });
            s.hello[0] = true;
        }
        eventually(|| connected(&world.session, zid));
        // a deletion of its token while its session lives (zenoh may send one as its mesh
        // changes): not lost; the token's return clears the hint
        lock(&world.shared).liveliness(0, SampleKind::Delete);
        assert_eq!(world.lost(0), None);
        lock(&world.shared).liveliness(0, SampleKind::Put);
        assert!(!lock(&world.shared).gone[0]);
        // the deletion that comes with the end of its session: lost, and it stays lost
        lock(&world.shared).liveliness(0, SampleKind::Delete);
        arm.close().wait().unwrap();
        eventually(|| world.lost(0).is_some());
        assert!(world.lost(0).unwrap().contains("liveliness lapsed"));
        lock(&world.shared).liveliness(0, SampleKind::Put);
        assert!(world.lost(0).is_some());
        assert!(
            world
                .refused()
                .iter()
                .any(|r| r.reason.contains("not readmitted"))
        );
    }
}
