//! The messages between the world and the arms: fixed-size `#[repr(C)]` payloads in shared
//! memory, each with a [`Header`]. The type names carry the schema version, so a binary of
//! another version cannot even open the services; the header repeats it, with the run token,
//! so a stale or foreign sample is rejected, never applied. Every payload is plain data
//! without padding ([`bytemuck::Pod`]): a network transport sends its bytes as they are and
//! reads them back only when the length matches ([`decode`]).

use iceoryx2::prelude::ZeroCopySend;
use kairos_control::{Command, Phase, Retime};
use kairos_model::{JVec, JointState, MAX_JOINTS};

/// A payload from its bytes (any alignment), `None` unless they are exactly one `T`.
pub fn decode<T: bytemuck::Pod>(bytes: &[u8]) -> Option<T> {
    (bytes.len() == std::mem::size_of::<T>()).then(|| bytemuck::pod_read_unaligned(bytes))
}

/// A payload's bytes, as a network transport sends them.
pub fn encode<T: bytemuck::Pod>(m: &T) -> &[u8] {
    bytemuck::bytes_of(m)
}

/// Version of every payload layout; bump it with any change to this file.
/// 2: the header's `timing` (was padding) and the re-timing message.
pub const SCHEMA_VERSION: u32 = 2;

/// What a sample is.
#[repr(u32)]
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// Arm → world: the arm's node and ports are up (handshake).
    Hello = 1,
    /// World → arm: the state to answer; arm → world: the command for it.
    Tick = 2,
    /// World → arm: the run is over, exit.
    Stop = 3,
    /// Arm → world: the controller failed on this state (the reason in `message`).
    Error = 4,
    /// World → arm: new timing ([`RetimeMsg`]).
    Retime = 5,
}

impl Kind {
    fn from_u32(v: u32) -> Option<Self> {
        match v {
            1 => Some(Self::Hello),
            2 => Some(Self::Tick),
            3 => Some(Self::Stop),
            4 => Some(Self::Error),
            5 => Some(Self::Retime),
            _ => None,
        }
    }
}

/// Leads every sample.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("kairos::Header.v2")]
pub struct Header {
    /// Random per run: a sample of another run (a stale process, a foreign prefix) differs.
    pub token: u64,
    /// Tick the sample belongs to.
    pub tick: u64,
    /// Simulated time the state was sampled at (the RK4 stage time in continuous coupling) \[s\].
    pub t: f64,
    /// Request number within the run: the world answers only the request it is waiting for.
    pub seq: u64,
    /// [`SCHEMA_VERSION`].
    pub version: u32,
    /// [`Kind`] as a number.
    pub kind: u32,
    /// Arm index (scenario order).
    pub arm: u32,
    /// World → arm states: how many re-timing messages this arm must have applied before
    /// it answers (they take effect at this tick); otherwise 0.
    pub timing: u32,
}

impl Header {
    /// A header of this schema version.
    pub fn new(token: u64, kind: Kind, arm: u32, tick: u64, seq: u64, t: f64) -> Self {
        Self {
            token,
            tick,
            t,
            seq,
            version: SCHEMA_VERSION,
            kind: kind as u32,
            arm,
            timing: 0,
        }
    }

    /// The kind, if the sample belongs to this run (`token`) and this schema version.
    pub fn check(&self, token: u64) -> Option<Kind> {
        if self.token != token || self.version != SCHEMA_VERSION {
            return None;
        }
        Kind::from_u32(self.kind)
    }
}

/// World → arm: the sampled joint state.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("kairos::ArmState.v1")]
pub struct StateMsg {
    /// Header.
    pub header: Header,
    /// Joint angles (relative) \[rad\]; unused joints 0.
    pub q: [f64; MAX_JOINTS],
    /// Joint rates [rad/s].
    pub qd: [f64; MAX_JOINTS],
}

impl StateMsg {
    /// A state sample.
    pub fn new(header: Header, state: &JointState) -> Self {
        Self {
            header,
            q: state.q.into(),
            qd: state.qd.into(),
        }
    }

    /// The joint state it carries.
    pub fn state(&self) -> JointState {
        JointState {
            q: JVec::from(self.q),
            qd: JVec::from(self.qd),
        }
    }
}

impl Default for StateMsg {
    fn default() -> Self {
        Self::new(
            Header::new(0, Kind::Tick, 0, 0, 0, 0.0),
            &JointState::at_rest(JVec::zeros()),
        )
    }
}

/// Length of [`CommandMsg::message`].
pub const MESSAGE_LEN: usize = 192;

/// Arm → world: the command for one state, with the controller's internals.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("kairos::ArmCommand.v1")]
pub struct CommandMsg {
    /// Header (the state's tick, seq and time).
    pub header: Header,
    /// Joint torques [N·m].
    pub tau: [f64; MAX_JOINTS],
    /// `ξ`.
    pub xi: f64,
    /// Virtual time `s`.
    pub s: f64,
    /// Time-scale rate `a` [1/s].
    pub a: f64,
    /// Subtask weight `ζ`.
    pub zeta: f64,
    /// Subtask objective `Q`.
    pub subtask: f64,
    /// Active task + 1 (0: none).
    pub task: u32,
    /// Phase: 0 waiting, 1 moving, 2 holding.
    pub phase: u32,
    /// Bytes used in `message`.
    pub message_len: u32,
    /// Padding, zero.
    pub reserved: u32,
    /// UTF-8 reason of a [`Kind::Error`] sample.
    pub message: [u8; MESSAGE_LEN],
}

impl CommandMsg {
    /// A command sample.
    pub fn new(header: Header, c: &Command) -> Self {
        Self {
            header,
            tau: c.tau.into(),
            xi: c.xi,
            s: c.s,
            a: c.a,
            zeta: c.zeta,
            subtask: c.subtask,
            task: c.task.map_or(0, |k| k as u32 + 1),
            phase: match c.phase {
                Phase::Waiting => 0,
                Phase::Moving => 1,
                Phase::Holding => 2,
            },
            message_len: 0,
            reserved: 0,
            message: [0; MESSAGE_LEN],
        }
    }

    /// A sample without a command (hello, error), with a text cut to [`MESSAGE_LEN`] bytes.
    pub fn with_message(header: Header, text: &str) -> Self {
        let mut m = Self::new(header, &Command::idle());
        let mut n = text.len().min(MESSAGE_LEN);
        while !text.is_char_boundary(n) {
            n -= 1;
        }
        m.message[..n].copy_from_slice(&text.as_bytes()[..n]);
        m.message_len = n as u32;
        m
    }

    /// The command it carries.
    pub fn command(&self) -> Command {
        Command {
            tau: JVec::from(self.tau),
            task: self.task.checked_sub(1).map(|k| k as usize),
            phase: match self.phase {
                0 => Phase::Waiting,
                1 => Phase::Moving,
                _ => Phase::Holding,
            },
            xi: self.xi,
            s: self.s,
            a: self.a,
            zeta: self.zeta,
            subtask: self.subtask,
        }
    }

    /// The text of an error sample.
    pub fn text(&self) -> String {
        let n = (self.message_len as usize).min(MESSAGE_LEN);
        String::from_utf8_lossy(&self.message[..n]).into_owned()
    }
}

impl Default for CommandMsg {
    fn default() -> Self {
        Self::new(Header::new(0, Kind::Tick, 0, 0, 0, 0.0), &Command::idle())
    }
}

/// Most timing changes one [`RetimeMsg`] carries (for one arm, one tick).
pub const MAX_CHANGES: usize = 16;

/// One timing change ([`Retime`]) as plain numbers, bit for bit.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("kairos::RetimeChange.v1")]
pub struct ChangeMsg {
    /// 1 warp (`a` = t0, `b` = window, `c` = arrival), 2 restart (`a` = start, `b` = t_f),
    /// 3 resume (restart with `c` = rate and `residual`), 4 stop (`a` = t0, `b` = braking
    /// rate, `c` = resume, NaN while open, `residual[0]` = the tail's rate), 5 go (`a` = the rise's start).
    pub kind: u32,
    /// Task index.
    pub task: u32,
    /// First number.
    pub a: f64,
    /// Second number.
    pub b: f64,
    /// Third number.
    pub c: f64,
    /// Joint rates of a resume [rad/s].
    pub residual: [f64; MAX_JOINTS],
}

impl ChangeMsg {
    /// The change as numbers.
    pub fn new(r: &Retime) -> Self {
        let (kind, task, a, b, c, residual) = match *r {
            Retime::Warp {
                task,
                t0,
                window,
                arrival,
            } => (1, task, t0, window, arrival, [0.0; MAX_JOINTS]),
            Retime::Restart { task, start, t_f } => (2, task, start, t_f, 0.0, [0.0; MAX_JOINTS]),
            Retime::Resume {
                task,
                start,
                t_f,
                residual,
                rate,
            } => (3, task, start, t_f, rate, residual),
            Retime::Stop {
                task,
                t0,
                rate,
                tail,
                resume,
            } => {
                let mut extra = [0.0; MAX_JOINTS];
                extra[0] = tail;
                (4, task, t0, rate, resume.unwrap_or(f64::NAN), extra)
            }
            Retime::Go { task, at } => (5, task, at, 0.0, 0.0, [0.0; MAX_JOINTS]),
        };
        Self {
            kind,
            task: task as u32,
            a,
            b,
            c,
            residual,
        }
    }

    /// The change back (`None` for an unknown kind).
    pub fn retime(&self) -> Option<Retime> {
        let task = self.task as usize;
        match self.kind {
            1 => Some(Retime::Warp {
                task,
                t0: self.a,
                window: self.b,
                arrival: self.c,
            }),
            2 => Some(Retime::Restart {
                task,
                start: self.a,
                t_f: self.b,
            }),
            3 => Some(Retime::Resume {
                task,
                start: self.a,
                t_f: self.b,
                residual: self.residual,
                rate: self.c,
            }),
            4 => Some(Retime::Stop {
                task,
                t0: self.a,
                rate: self.b,
                tail: self.residual[0],
                resume: (!self.c.is_nan()).then_some(self.c),
            }),
            5 => Some(Retime::Go { task, at: self.a }),
            _ => None,
        }
    }
}

/// World → arm: new timing, taking effect at the tick of its header. `version` counts this
/// arm's re-timing messages from 1; a state whose header's `timing` is `v` is answered only
/// after messages 1 … `v` are applied.
#[repr(C)]
#[derive(Debug, Clone, Copy, PartialEq, ZeroCopySend, bytemuck::Pod, bytemuck::Zeroable)]
#[type_name("kairos::Retime.v1")]
pub struct RetimeMsg {
    /// Header (kind [`Kind::Retime`]).
    pub header: Header,
    /// This arm's message number, from 1.
    pub version: u32,
    /// Changes used.
    pub count: u32,
    /// The changes, in order.
    pub changes: [ChangeMsg; MAX_CHANGES],
}

impl RetimeMsg {
    /// A message of up to [`MAX_CHANGES`] changes (`None` if there are more).
    pub fn new(header: Header, version: u32, changes: &[Retime]) -> Option<Self> {
        if changes.len() > MAX_CHANGES {
            return None;
        }
        let blank = ChangeMsg::new(&Retime::Restart {
            task: 0,
            start: 0.0,
            t_f: 0.0,
        });
        let mut m = Self {
            header,
            version,
            count: changes.len() as u32,
            changes: [ChangeMsg { kind: 0, ..blank }; MAX_CHANGES],
        };
        for (slot, c) in m.changes.iter_mut().zip(changes) {
            *slot = ChangeMsg::new(c);
        }
        Some(m)
    }

    /// The changes (`None` if one is malformed).
    pub fn changes(&self) -> Option<Vec<Retime>> {
        let n = (self.count as usize).min(MAX_CHANGES);
        self.changes[..n].iter().map(ChangeMsg::retime).collect()
    }
}

impl Default for RetimeMsg {
    fn default() -> Self {
        Self {
            header: Header::new(0, Kind::Retime, 0, 0, 0, 0.0),
            version: 0,
            count: 0,
            changes: [ChangeMsg {
                kind: 0,
                task: 0,
                a: 0.0,
                b: 0.0,
                c: 0.0,
                residual: [0.0; MAX_JOINTS],
            }; MAX_CHANGES],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn command_round_trips_bit_exactly() {
        let c = Command {
            tau: JVec::from_fn(|i, _| (i as f64 + 0.1).sin()),
            task: Some(2),
            phase: Phase::Moving,
            xi: 0.123456789,
            s: 1.0 / 3.0,
            a: 7.0,
            zeta: -0.5,
            subtask: 1e-300,
        };
        let m = CommandMsg::new(Header::new(9, Kind::Tick, 1, 5, 6, 0.005), &c);
        assert_eq!(m.command(), c);
        assert_eq!(m.header.check(9), Some(Kind::Tick));
        assert_eq!(m.header.check(8), None, "foreign token rejected");
    }

    #[test]
    fn retime_changes_round_trip_bit_exactly() {
        let mut residual = [0.0; MAX_JOINTS];
        residual[1] = -1e-3 / 3.0;
        let changes = [
            Retime::Warp {
                task: 2,
                t0: 1.0 / 3.0,
                window: 0.25,
                arrival: 5.1,
            },
            Retime::Restart {
                task: 3,
                start: 5.2,
                t_f: 1.7,
            },
            Retime::Resume {
                task: 0,
                start: 1.6,
                t_f: 2.0,
                residual,
                rate: 10.0,
            },
            Retime::Stop {
                task: 1,
                t0: 0.4,
                rate: 1.0 / 7.0,
                tail: 250.0,
                resume: Some(1.1 / 3.0 + 1.0),
            },
            Retime::Stop {
                task: 1,
                t0: 0.4,
                rate: 250.0,
                tail: 250.0,
                resume: None,
            },
            Retime::Go {
                task: 1,
                at: 2.0 / 3.0,
            },
        ];
        let m = RetimeMsg::new(Header::new(1, Kind::Retime, 0, 7, 0, 0.007), 1, &changes).unwrap();
        assert_eq!(m.changes().unwrap(), changes);
        assert!(RetimeMsg::new(m.header, 1, &[changes[0]; MAX_CHANGES + 1]).is_none());
    }

    #[test]
    fn header_of_another_version_is_rejected() {
        let mut h = Header::new(1, Kind::Tick, 0, 0, 0, 0.0);
        h.version += 1;
        assert_eq!(h.check(1), None);
        h.version = SCHEMA_VERSION;
        h.kind = 99;
        assert_eq!(h.check(1), None);
    }

    #[test]
    fn long_messages_are_cut_on_a_char_boundary() {
        let text = "é".repeat(200);
        let m = CommandMsg::with_message(Header::new(1, Kind::Error, 0, 0, 0, 0.0), &text);
        assert!(m.text().len() <= MESSAGE_LEN);
        assert!(m.text().chars().all(|c| c == 'é'));
    }
}
