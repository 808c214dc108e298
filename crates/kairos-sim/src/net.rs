//! `kairos run --transport zenoh`: the world listens on an endpoint, and every arm joins it
//! over the network — the remote ones started on their own hosts (`kairos arm --connect`),
//! the others started here as child processes that connect to the same endpoint. One run
//! uses one transport: a local arm of a zenoh run talks zenoh over loopback too, so every
//! arm is served, timed and faulted by the same rules.
//!
//! Each arm's setup is the one a local arm process reads on stdin ([`ArmSetup`]), served
//! over the session when the arm asks for it by name; its link carries no world pid
//! (`world_pid` 0): the arm watches the world's liveliness instead.

use crate::multi::{
    ArmError, ArmPid, ArmProcesses, ArmSetup, MultiOptions, RunFiles, encoded_setup,
};
use crate::run::RunError;
use crate::timing::Timing;
use kairos_net::{NetArm, NetOptions, NetWorld};
use kairos_runtime::ipc::RunId;
use kairos_runtime::world::ArmSpawn;
use kairos_runtime::{Remote, SystemClock};
use kairos_scenario::Scenario;
use std::path::PathBuf;
use std::time::Duration;

/// A run's network: the world's end, and which arms join from other hosts.
#[derive(Debug, Clone)]
pub struct NetRun {
    /// Where the world listens, how the link is secured, its lease.
    pub options: NetOptions,
    /// The certificates' directory (`--tls`), handed to the local arms.
    pub tls: Option<PathBuf>,
    /// Per arm, scenario order: started on another host (it joins on its own).
    pub remote: Vec<bool>,
    /// Measurements only: the local arms reach the world through a relay of this machine
    /// that delays the link as a LAN would ([`kairos_net::relay`]).
    pub relay: Option<kairos_net::relay::Delay>,
}

impl ArmProcesses {
    /// Listens for `scenario`'s arms over the network and starts the local ones; returns
    /// once every arm has said hello. `listening` is told the endpoint first (so a caller can
    /// say where remote arms connect before the wait for them).
    ///
    /// # Errors
    /// [`RunError::Setup`] for a controller the scenario cannot build, [`RunError::Net`]
    /// when the world cannot listen, [`RunError::ArmSetup`] for a setup that does not
    /// encode, [`RunError::Spawn`] when a local arm process cannot start or an arm does not
    /// join in time.
    pub fn start_net(
        scenario: &Scenario,
        timing: &Timing,
        opts: &MultiOptions,
        net: &NetRun,
        listening: impl FnOnce(&str),
    ) -> Result<Self, RunError> {
        crate::local::controllers(scenario, timing)?;
        let run = RunId::fresh();
        let arms = (0..scenario.arms.len())
            .map(|i| {
                let bytes = encoded_setup(scenario, timing, opts, run.token, i, 0)?;
                Ok((scenario.arms[i].name.clone(), bytes))
            })
            .collect::<Result<Vec<_>, RunError>>()?;
        let world = NetWorld::listen(&net.options, run.token, arms).map_err(RunError::Net)?;
        let mut endpoint = world.endpoint().to_owned();
        listening(&endpoint);
        let relay = match net.relay {
            None => None,
            Some(delay) => {
                let relay = relayed(&endpoint, delay).map_err(|e| {
                    RunError::Net(kairos_net::NetError::Open {
                        role: "cannot relay to",
                        endpoint: endpoint.clone(),
                        reason: e.to_string(),
                    })
                })?;
                endpoint = format!("tcp/{}", relay.addr());
                Some(relay)
            }
        };
        let lease_ms = net.options.lease.as_millis().to_string();
        let spawns = scenario
            .arms
            .iter()
            .enumerate()
            .map(|(i, a)| {
                let command = (!net.remote.get(i).copied().unwrap_or(false)).then(|| {
                    let mut c = std::process::Command::new(&opts.exe);
                    c.args(&opts.exe_args)
                        .arg("arm")
                        .arg("--connect")
                        .arg(&endpoint)
                        .arg("--arm")
                        .arg(&a.name)
                        .arg("--lease-ms")
                        .arg(&lease_ms);
                    match &net.tls {
                        Some(dir) => c.arg("--tls").arg(dir),
                        None if !net.options.endpoint.is_loopback() => c.arg("--insecure"),
                        None => &mut c,
                    };
                    c
                });
                ArmSpawn {
                    name: a.name.clone(),
                    model: a.arm.clone(),
                    command,
                    stdin: Vec::new(),
                }
            })
            .collect();
        let remote = Remote::start_on(run.token, Box::new(world), spawns, opts.world, SystemClock)
            .map_err(RunError::Spawn)?;
        let pids: Vec<ArmPid> = scenario
            .arms
            .iter()
            .map(|a| a.name.clone())
            .zip(remote.pids())
            .collect();
        Ok(Self {
            remote,
            files: RunFiles(run),
            pids,
            _relay: relay,
        })
    }
}

/// A delaying relay to the world at `endpoint` (a `tcp/` endpoint of this machine).
fn relayed(
    endpoint: &str,
    delay: kairos_net::relay::Delay,
) -> std::io::Result<kairos_net::relay::Relay> {
    let addr = endpoint
        .strip_prefix("tcp/")
        .and_then(|a| a.parse().ok())
        .ok_or_else(|| std::io::Error::other("the relay needs a tcp/ADDRESS:PORT endpoint"))?;
    kairos_net::relay::Relay::start(addr, delay)
}

/// Serves arm `name` of the world at `options`' endpoint (the body of `kairos arm
/// --connect`): joins, rebuilds the controller from the setup the world serves, answers
/// until the world says stop or is gone.
///
/// # Errors
/// [`ArmError::Net`] when the world cannot be reached or refuses this arm (within
/// `timeout`), [`ArmError::Setup`] for a setup that does not decode or fit,
/// [`ArmError::Runtime`] when the link fails or the world is gone.
pub fn serve_remote_arm(
    options: &NetOptions,
    name: &str,
    timeout: Duration,
) -> Result<(), ArmError> {
    let joined = kairos_net::join(options, name, timeout)?;
    let setup: ArmSetup =
        serde_json::from_slice(&joined.setup).map_err(|e| ArmError::Setup(e.to_string()))?;
    let mut ctrl = crate::multi::controller(&setup)?;
    let mut link = NetArm::bind(joined, setup.link.token, setup.link.arm)?;
    kairos_runtime::arm::serve_on(&mut link, &setup.link, &mut ctrl)?;
    Ok(())
}
