//! What a re-timing reports: the tasks it moved, what it could not keep, a stop's figures
//! (the summary's and the log's `retimes`).

use serde::Serialize;

/// One task's timing change in a re-timing.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Moved {
    /// Arm name.
    pub arm: String,
    /// Task (from 1, as in `arm/k`).
    pub task: usize,
    /// How: `warp` (the same path, a new rate), `shift` (starts later), `restart` (a new motion).
    pub how: &'static str,
    /// Start of its motion now \[s\].
    pub start: f64,
    /// Planned duration of its motion now \[s\] (a warp keeps it: only the rate changes).
    pub t_f: f64,
    /// Arrival before \[s\].
    pub old_arrival: f64,
    /// Arrival now \[s\].
    pub new_arrival: f64,
}

/// What a re-timing could not keep (a deadline, a sync, a certificate).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RetimeNote {
    /// When \[s\].
    pub time: f64,
    /// `deadline`, `sync` or `uncertified`.
    pub kind: &'static str,
    /// `arm/k`.
    pub task: String,
    /// Why.
    pub reason: String,
}

/// An on-path stop, as planned (`kairos_schedule::stop`): its windows and its torque.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct StopRecord {
    /// `arm/k`, the motion that stops.
    pub task: String,
    /// Braking rate [1/s] (the largest its torque limits allow, at most the stability bound).
    pub rate: f64,
    /// Braking window `[from, to]` \[s\].
    pub braking: [f64; 2],
    /// Rising window `[from, to]` \[s\] (the arm stands on its path between the windows;
    /// absent while it stands for a time not known: a hold by the runtime).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rising: Option<[f64; 2]>,
    /// The largest `|τ_j| / τ_max_j` planned in the braking and rising windows (absent
    /// without torque limits).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub peak_torque: Option<f64>,
    /// Whether the torque limits set the rate.
    pub torque_limited: bool,
}

/// One re-timing, as logged (`retime` event) and summarised.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RetimeRecord {
    /// Tick.
    pub tick: u64,
    /// Time \[s\].
    pub time: f64,
    /// The disturbance, in words.
    pub cause: String,
    /// Timing version after it (the arm processes' message version).
    pub version: u32,
    /// Delay added beyond the disturbance's own to certify the new timing \[s\].
    pub extra: f64,
    /// The tasks that moved.
    pub moved: Vec<Moved>,
    /// What could not be kept.
    pub notes: Vec<RetimeNote>,
    /// The on-path stop it made (pauses with `mode = "on_path"`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub stop: Option<StopRecord>,
}
