//! States out, commands in: the world's messages to and from its arms, and its wait for
//! their answers.

use super::Link;
use super::deadline::RealTime;
use crate::clock::Clock;
use crate::msg::{Header, Kind, StateMsg};
use crate::wait::{Pacer, Step};
use crate::{ArmHold, FaultKind, SourceError};
use kairos_control::Command;
use kairos_model::JointState;
use std::time::{Duration, Instant};

/// How often a waiting world checks that its arms are alive.
const LIVENESS_SLICE: Duration = Duration::from_millis(20);

impl<C: Clock> Link<C> {
    /// Sends request `seq` for `tick` to arm `i`.
    pub(super) fn send(
        &mut self,
        i: usize,
        tick: u64,
        t: f64,
        state: &JointState,
    ) -> Result<(), SourceError> {
        if self.holds[i] != ArmHold::Held && !self.arms[i].deferred.is_empty() {
            self.flush(i, tick)?;
        }
        let arm = &mut self.arms[i];
        let mut h = Header::new(self.token, Kind::Tick, i as u32, tick, self.seq, t);
        h.timing = arm.timing;
        self.transport
            .send_state(i, &StateMsg::new(h, state), self.opts.wait.notifies())?;
        self.pending[i] = true;
        self.sent[i] = self.clock.now();
        Ok(())
    }

    /// Drains arm `i`'s commands; `Some` once the answer to the current request is in.
    fn receive(
        &mut self,
        i: usize,
        tick: u64,
        realtime: Option<&mut RealTime>,
    ) -> Result<Option<Command>, SourceError> {
        let seq = self.seq;
        let token = self.token;
        let mut answer = None;
        while let Some(m) = self.transport.receive(i)? {
            let current = m.header.seq == seq && m.header.arm == i as u32;
            match m.header.check(token) {
                Some(Kind::Tick) if current => {
                    let c = m.command();
                    if !c.tau.iter().all(|v| v.is_finite()) {
                        return Err(SourceError::Control {
                            arm: i,
                            tick,
                            message: format!("non-finite torque command {:?}", &m.tau),
                        });
                    }
                    answer = Some(c);
                }
                Some(Kind::Error) if current => {
                    return Err(SourceError::Control {
                        arm: i,
                        tick,
                        message: m.text(),
                    });
                }
                _ => self.arms[i].stale += 1,
            }
        }
        if let Some(c) = answer {
            let latency = self.clock.now().saturating_duration_since(self.sent[i]);
            let arm = &mut self.arms[i];
            arm.latency.add(latency);
            arm.answered += 1;
            arm.last = Some(c);
            if let Some(rt) = realtime {
                rt.answered(i, self.clock.now());
            }
            self.pending[i] = false;
        }
        Ok(answer)
    }

    /// Waits until every pending arm answered (their commands into `out`) or `deadline`.
    /// Dead arms are reported at once; arms still pending at the deadline stay pending.
    pub(super) fn collect(
        &mut self,
        tick: u64,
        deadline: Instant,
        mut realtime: Option<&mut RealTime>,
        mut out: impl FnMut(usize, Command),
    ) -> Result<Vec<(usize, FaultKind)>, SourceError> {
        let mut dead = Vec::new();
        let pacer = Pacer::new(self.opts.wait, LIVENESS_SLICE, self.clock.now());
        let mut next_check = self.clock.now() + LIVENESS_SLICE;
        loop {
            for i in 0..self.arms.len() {
                if self.pending[i]
                    && let Some(c) = self.receive(i, tick, realtime.as_deref_mut())?
                {
                    out(i, c);
                }
            }
            if !self.pending.iter().any(|&p| p) {
                return Ok(dead);
            }
            let now = self.clock.now();
            if now >= next_check {
                next_check = now + LIVENESS_SLICE;
                for i in 0..self.arms.len() {
                    if self.pending[i]
                        && let Some(kind) = self.gone(i)
                    {
                        self.pending[i] = false;
                        dead.push((i, kind));
                    }
                }
                if !self.pending.iter().any(|&p| p) {
                    return Ok(dead);
                }
            }
            if now >= deadline {
                return Ok(dead);
            }
            match pacer.step(now, deadline) {
                // A yield or a short sleep that returns much later than asked means this
                // thread was not running: a stall of the machine, seen by the world.
                Step::Spin => self.gap = self.gap.max(self.since(now)),
                Step::Sleep(d) => {
                    self.clock.sleep(d);
                    self.gap = self.gap.max(self.since(now).saturating_sub(d));
                }
                Step::Block(d) => self.transport.block(d)?,
            }
        }
    }
}
