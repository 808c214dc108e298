//! Starting the arm processes and waiting for their hello.

use super::{RemoteArm, describe};
use crate::clock::Clock;
use crate::error::IpcError;
use crate::msg::Kind;
use crate::transport::{LinkError, WorldTransport};
use kairos_model::Arm;
use std::io::Write;
use std::process::{Child, Stdio};
use std::time::Duration;

/// One arm process to start.
#[derive(Debug)]
pub struct ArmSpawn {
    /// Arm name.
    pub name: String,
    /// Its model (for the hold law).
    pub model: Arm,
    /// The process (`kairos arm …`); stdin, stdout are set by the world. `None`: the arm
    /// joins over the network, started on its own host.
    pub command: Option<std::process::Command>,
    /// Written to the process's stdin, then closed: its setup (empty where the setup
    /// travels over the transport).
    pub stdin: Vec<u8>,
}

/// Why the world could not start its arms.
#[derive(Debug, thiserror::Error)]
pub enum SpawnError {
    /// iceoryx2 refused the run's services.
    #[error(transparent)]
    Ipc(#[from] IpcError),
    /// A network transport failed.
    #[error(transparent)]
    Link(LinkError),
    /// The process could not be started.
    #[error("arm {arm}: cannot start {program:?}: {source}")]
    Start {
        /// Arm name.
        arm: String,
        /// The program.
        program: std::ffi::OsString,
        /// The OS's reason.
        source: std::io::Error,
    },
    /// Its setup could not be written to its stdin.
    #[error("arm {arm}: cannot send its setup: {source}")]
    Setup {
        /// Arm name.
        arm: String,
        /// The OS's reason.
        source: std::io::Error,
    },
    /// Its process exited before it said hello.
    #[error("arm {arm}: its process exited before connecting: {status}")]
    Exited {
        /// Arm name.
        arm: String,
        /// The exit status in words.
        status: String,
    },
    /// Arms that did not say hello within the startup timeout.
    #[error("arm {arms}: did not connect within {:.1} s", .timeout.as_secs_f64())]
    Timeout {
        /// Their names, comma-separated.
        arms: String,
        /// The startup timeout.
        timeout: Duration,
    },
}

/// Kills and reaps every child; used on every early exit so nothing is left running.
pub(super) fn kill_all(children: &mut [Option<Child>]) {
    for c in children.iter_mut().flatten() {
        let _ = c.kill();
        let _ = c.wait();
    }
}

impl From<LinkError> for SpawnError {
    fn from(e: LinkError) -> Self {
        match e {
            LinkError::Ipc(e) => Self::Ipc(e),
            e => Self::Link(e),
        }
    }
}

/// Starts the process of `s` (if it has one) and writes its setup.
pub(super) fn spawn(s: &ArmSpawn) -> Result<Option<Child>, SpawnError> {
    let Some(command) = &s.command else {
        return Ok(None);
    };
    let mut cmd = std::process::Command::new(command.get_program());
    cmd.args(command.get_args());
    for (k, v) in command.get_envs() {
        match v {
            Some(v) => cmd.env(k, v),
            None => cmd.env_remove(k),
        };
    }
    cmd.stdin(Stdio::piped()).stdout(Stdio::null());
    let mut child = cmd.spawn().map_err(|source| SpawnError::Start {
        arm: s.name.clone(),
        program: command.get_program().to_owned(),
        source,
    })?;
    let written = child
        .stdin
        .take()
        .map(|mut stdin| stdin.write_all(&s.stdin));
    if let Some(Err(source)) = written {
        let _ = child.kill();
        let _ = child.wait();
        return Err(SpawnError::Setup {
            arm: s.name.clone(),
            source,
        });
    }
    Ok(Some(child))
}

/// Waits for every arm's hello, at most `timeout`.
pub(super) fn handshake(
    token: u64,
    arms: &mut [RemoteArm],
    transport: &mut dyn WorldTransport,
    timeout: Duration,
    clock: &impl Clock,
) -> Result<(), SpawnError> {
    let deadline = clock.now() + timeout;
    let mut connected = vec![false; arms.len()];
    while connected.iter().any(|c| !c) {
        for (i, arm) in arms.iter_mut().enumerate() {
            while let Some(s) = transport.receive(i)? {
                if s.header.check(token) == Some(Kind::Hello) && s.header.arm == i as u32 {
                    connected[i] = true;
                }
            }
            if !connected[i]
                && let Some(c) = arm.child.as_mut()
                && let Ok(Some(status)) = c.try_wait()
            {
                arm.child = None;
                return Err(SpawnError::Exited {
                    arm: arm.name.clone(),
                    status: describe(status),
                });
            }
        }
        if clock.now() >= deadline {
            let late: Vec<_> = arms
                .iter()
                .zip(&connected)
                .filter(|(_, c)| !**c)
                .map(|(a, _)| a.name.as_str())
                .collect();
            return Err(SpawnError::Timeout {
                arms: late.join(", "),
                timeout,
            });
        }
        transport.block(Duration::from_millis(5))?;
    }
    Ok(())
}
