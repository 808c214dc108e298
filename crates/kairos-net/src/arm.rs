//! An arm's end over zenoh: it connects to the world, asks for its setup by name (with its
//! message version, host and clock), then subscribes to its states and re-timings, declares
//! its liveliness and watches the world's: when the world's token lapses it stops.

use crate::error::{NetError, zenoh};
use crate::join::{JoinRequest, RECHECK, connected, host_name, unix_ns};
use crate::keys;
use crate::options::NetOptions;
use kairos_runtime::msg::{self, CommandMsg, RetimeMsg, SCHEMA_VERSION, StateMsg};
use kairos_runtime::{ArmTransport, LinkError, ServeError};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{Receiver, RecvTimeoutError, channel};
use std::time::{Duration, Instant};
use zenoh::Wait;
use zenoh::pubsub::Publisher;
use zenoh::qos::{CongestionControl, Priority};
use zenoh::sample::SampleKind;

/// A session to a world, and the setup it served this arm.
#[derive(Debug)]
pub struct Joined {
    /// The setup's bytes, as the world's caller made them.
    pub setup: Vec<u8>,
    session: zenoh::Session,
    lease: Duration,
    /// The world's zenoh id (who answered the join).
    world: Option<zenoh::session::ZenohId>,
}

/// Connects to `opts`' world and asks for arm `arm`'s setup, waiting at most `timeout` for
/// the connection and as long again for the answer.
///
/// # Errors
/// [`NetError::Open`] when the world cannot be reached in time (nothing listens there, the
/// link is down, the TLS handshake fails — a certificate of another CA); [`NetError::Join`]
/// when the world refuses this arm (another message version, an arm it does not have, one
/// already joined or faulted) or does not answer.
pub fn join(opts: &NetOptions, arm: &str, timeout: Duration) -> Result<Joined, NetError> {
    let config = opts.zenoh_config(false, timeout)?;
    let session = zenoh::open(config).wait().map_err(|e| NetError::Open {
        role: "cannot connect to",
        endpoint: opts.endpoint.to_string(),
        reason: format!(
            "{} (within {:.1} s)",
            crate::error::words(e),
            timeout.as_secs_f64()
        ),
    })?;
    let request = JoinRequest {
        version: SCHEMA_VERSION,
        kairos: env!("CARGO_PKG_VERSION").into(),
        arm: arm.into(),
        host: host_name(),
        unix_ns: unix_ns(),
        zid: Some(session.zid().to_string()),
    };
    let payload = serde_json::to_vec(&request).map_err(|e| zenoh("join request", e))?;
    let key = keys::setup(arm);
    let deadline = Instant::now() + timeout;
    // The world's queryable may not have reached this fresh session yet: ask again until
    // it answers or the time is up.
    loop {
        let replies = session
            .get(key.clone())
            .payload(payload.clone())
            .timeout(timeout.min(Duration::from_secs(1)))
            .wait()
            .map_err(|e| zenoh(&key, e))?;
        if let Ok(reply) = replies.recv() {
            let world = reply.replier_id().map(|id| id.zid());
            return match reply.into_result() {
                Ok(sample) => Ok(Joined {
                    setup: sample.payload().to_bytes().into_owned(),
                    session,
                    lease: opts.lease,
                    world,
                }),
                Err(e) => Err(NetError::Join {
                    arm: arm.into(),
                    reason: format!(
                        "refused by the world at {}: {}",
                        opts.endpoint,
                        String::from_utf8_lossy(&e.payload().to_bytes())
                    ),
                }),
            };
        }
        if Instant::now() >= deadline {
            return Err(NetError::Join {
                arm: arm.into(),
                reason: format!(
                    "connected to {}, but no world there serves arm {arm} (no answer within {:.1} s)",
                    opts.endpoint,
                    timeout.as_secs_f64()
                ),
            });
        }
        std::thread::sleep(Duration::from_millis(20));
    }
}

/// An arm's end over zenoh ([`ArmTransport`]).
pub struct NetArm {
    states: Receiver<StateMsg>,
    /// A state a wait took in (read before the channel's).
    stash: Option<StateMsg>,
    retimes: Receiver<RetimeMsg>,
    commands: Publisher<'static>,
    world_gone: Arc<AtomicBool>,
    /// While the world's token is gone and its session is not, when to look again.
    recheck: Instant,
    lease: Duration,
    /// The world's zenoh id: a lapsed token counts only once its session is gone too.
    world: Option<zenoh::session::ZenohId>,
    _subs: Vec<zenoh::pubsub::Subscriber<()>>,
    _token: zenoh::liveliness::LivelinessToken,
    session: zenoh::Session,
}

impl std::fmt::Debug for NetArm {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("NetArm")
            .field("commands", &self.commands.key_expr().as_str())
            .finish()
    }
}

impl NetArm {
    /// Arm `arm` of run `token` on a joined session: its subscriptions and publisher, its
    /// liveliness, and the watch on the world's (which must be there now).
    ///
    /// # Errors
    /// [`NetError::Zenoh`] when a declaration is refused; [`NetError::Join`] when the
    /// world's liveliness is already gone.
    pub fn bind(joined: Joined, token: u64, arm: usize) -> Result<Self, NetError> {
        let session = joined.session;
        let world = joined.world;
        let (stx, states) = channel();
        let skey = keys::state(token, arm);
        let state_sub = session
            .declare_subscriber(skey.clone())
            .callback(move |s| {
                if let Some(m) = msg::decode::<StateMsg>(&s.payload().to_bytes()) {
                    let _ = stx.send(m);
                }
            })
            .wait()
            .map_err(|e| zenoh(&skey, e))?;
        let (rtx, retimes) = channel();
        let rkey = keys::retime(token, arm);
        let retime_sub = session
            .declare_subscriber(rkey.clone())
            .callback(move |s| {
                if let Some(m) = msg::decode::<RetimeMsg>(&s.payload().to_bytes()) {
                    let _ = rtx.send(m);
                }
            })
            .wait()
            .map_err(|e| zenoh(&rkey, e))?;
        let world_gone = Arc::new(AtomicBool::new(false));
        let gone = Arc::clone(&world_gone);
        let wkey = keys::world_alive(token);
        let watch = session
            .liveliness()
            .declare_subscriber(wkey.clone())
            .history(true)
            .callback(move |s| gone.store(s.kind() == SampleKind::Delete, Ordering::Relaxed))
            .wait()
            .map_err(|e| zenoh(&wkey, e))?;
        let alive = session
            .liveliness()
            .get(wkey.clone())
            .timeout(Duration::from_secs(2))
            .wait()
            .map_err(|e| zenoh(&wkey, e))?;
        if alive.recv().is_err() {
            return Err(NetError::Join {
                arm: format!("{arm}"),
                reason: "the world that served the setup is already gone".into(),
            });
        }
        let ckey = keys::command(token, arm);
        let commands = session
            .declare_publisher(ckey.clone())
            .congestion_control(CongestionControl::Block)
            .priority(Priority::RealTime)
            .express(true)
            .wait()
            .map_err(|e| zenoh(&ckey, e))?;
        // The world's command subscriber is declared before it serves setups: wait until it
        // is known here, so the hello is not published to nobody.
        let deadline = Instant::now() + Duration::from_secs(2);
        while Instant::now() < deadline
            && !commands
                .matching_status()
                .wait()
                .is_ok_and(|m| m.matching())
        {
            std::thread::sleep(Duration::from_millis(1));
        }
        let akey = keys::arm_alive(token, arm);
        let token_decl = session
            .liveliness()
            .declare_token(akey.clone())
            .wait()
            .map_err(|e| zenoh(&akey, e))?;
        Ok(Self {
            states,
            stash: None,
            retimes,
            commands,
            world_gone,
            recheck: Instant::now(),
            lease: joined.lease,
            world,
            _subs: vec![state_sub, retime_sub, watch],
            _token: token_decl,
            session,
        })
    }
}

fn net(what: &str, e: impl std::fmt::Display) -> LinkError {
    crate::error::zenoh(what, e).into()
}

impl ArmTransport for NetArm {
    fn receive_state(&mut self) -> Result<Option<StateMsg>, LinkError> {
        // As the shared-memory subscriber's buffer of one: only the newest state counts.
        let mut newest = self.stash.take();
        while let Ok(m) = self.states.try_recv() {
            newest = Some(m);
        }
        Ok(newest)
    }

    fn receive_retime(&mut self) -> Result<Option<RetimeMsg>, LinkError> {
        Ok(self.retimes.try_recv().ok())
    }

    fn send_command(&mut self, m: &CommandMsg, _notify: bool) -> Result<(), LinkError> {
        self.commands
            .put(msg::encode(m).to_vec())
            .wait()
            .map_err(|e| net(self.commands.key_expr().as_str(), e))
    }

    fn block(&mut self, timeout: Duration) -> Result<(), LinkError> {
        if self.stash.is_some() {
            return Ok(());
        }
        match self.states.recv_timeout(timeout) {
            Ok(m) => {
                self.stash = Some(m);
                Ok(())
            }
            Err(RecvTimeoutError::Timeout) => Ok(()),
            Err(RecvTimeoutError::Disconnected) => Err(net("states", "the subscriber is gone")),
        }
    }

    fn alarm(&mut self) -> bool {
        self.world_gone.load(Ordering::Relaxed) && Instant::now() >= self.recheck
    }

    fn world_alive(&mut self) -> Result<(), ServeError> {
        // A token's deletion is a hint (zenoh may re-propagate a token when a peer joins:
        // a deletion, then the token again); the world is gone when its session to this one
        // is gone too. The hint stays until the token comes back: a world that closes
        // cleanly deletes its token before its session ends, and its session's end sends
        // no second sample.
        if !self.world_gone.load(Ordering::Relaxed) {
            return Ok(());
        }
        if self
            .world
            .is_some_and(|world| connected(&self.session, world))
        {
            // the session's end follows a clean close within milliseconds
            self.recheck = Instant::now() + RECHECK;
            return Ok(());
        }
        Err(ServeError::WorldLost(format!(
            "its liveliness token lapsed (its host is gone or hung, or the link is down; this arm's lease {} ms)",
            self.lease.as_millis()
        )))
    }
}
