//! Faults and holds: a dead or hung arm is killed, reaped and reported, and then held by the
//! hold law or the run ends; the re-timings of an arm on the hold law wait, merged, until
//! it answers again.

use super::{Link, OnFault, describe};
use crate::clock::Clock;
use crate::hold::hold_torque;
use crate::msg::{Header, Kind};
use crate::{ArmHold, Fault, FaultKind, SourceError};
use kairos_control::Command;
use kairos_model::JointState;

impl<C: Clock> Link<C> {
    /// How arm `i` is gone, if it is: its process exited (then it is reaped), or its
    /// transport lost its link.
    pub(super) fn gone(&mut self, i: usize) -> Option<FaultKind> {
        if let Some(child) = self.arms[i].child.as_mut() {
            let status = match child.try_wait() {
                Ok(Some(status)) => {
                    self.arms[i].child = None;
                    describe(status)
                }
                Ok(None) => {
                    return self
                        .transport
                        .lost(i)
                        .map(|reason| FaultKind::Lost { reason });
                }
                Err(e) => format!("cannot be waited for: {e}"),
            };
            return Some(FaultKind::Died { status });
        }
        self.transport
            .lost(i)
            .map(|reason| FaultKind::Lost { reason })
    }

    /// Records a fault of arm `i`: kills a hung process, applies the policy.
    pub(super) fn fault(
        &mut self,
        i: usize,
        tick: u64,
        t: f64,
        kind: FaultKind,
    ) -> Result<(), SourceError> {
        let detected_after_ms = self.since(self.sent[i]).as_secs_f64() * 1e3;
        let arm = &mut self.arms[i];
        if let Some(mut c) = arm.child.take() {
            let _ = c.kill();
            let _ = c.wait();
        } else if arm.pid == 0 {
            // An arm across the network cannot be killed from here: told to stop, it exits
            // if it ever reads again (a hung host that wakes); it is not readmitted.
            let stop = Header::new(self.token, Kind::Stop, i as u32, tick, self.seq, t);
            let m =
                crate::msg::StateMsg::new(stop, &JointState::at_rest(kairos_model::JVec::zeros()));
            let _ = self.transport.send_state(i, &m, true);
        }
        let arm = &mut self.arms[i];
        arm.held = true;
        self.pending[i] = false;
        let fault = Fault {
            arm: arm.name.clone(),
            index: i,
            tick,
            t,
            kind,
            detected_after_ms,
        };
        // Its process is gone (reaped above): the transport frees what it kept for it.
        self.transport.release(i);
        self.faults.push(fault.clone());
        match self.opts.on_fault {
            OnFault::Stop => Err(SourceError::Fault(fault)),
            OnFault::Hold => Ok(()),
        }
    }

    /// Arm `i`'s command by the hold law for `state` (its last command with the hold
    /// law's torques), counted as a held tick.
    pub(super) fn hold(&mut self, i: usize, state: &JointState) -> Command {
        let arm = &mut self.arms[i];
        arm.held_ticks += 1;
        let mut c = arm.last.unwrap_or_else(Command::idle);
        c.tau = hold_torque(&arm.model, state, self.opts.dt);
        c
    }

    /// Passes each arm its `changes`: sent at once, or, while the arm is on the hold law,
    /// kept (merged) until it answers again. A faulted arm gets none.
    pub(super) fn retime(
        &mut self,
        tick: u64,
        changes: &[(usize, kairos_control::Retime)],
    ) -> Result<(), SourceError> {
        for i in 0..self.arms.len() {
            let arm = &mut self.arms[i];
            let mut mine = changes.iter().filter(|c| c.0 == i).map(|c| c.1).peekable();
            if mine.peek().is_none() || arm.held {
                continue;
            }
            for c in mine {
                merge(&mut arm.deferred, c);
            }
            // An arm on the hold law is not reading: its re-timings wait, merged, until it
            // answers again (then `send` flushes them before its next state).
            if self.holds[i] != ArmHold::Held {
                self.flush(i, tick)?;
            }
        }
        Ok(())
    }

    /// Sends arm `i`'s deferred re-timings: one message (the next timing version), or, past
    /// [`crate::msg::MAX_CHANGES`] changes, consecutive versions that the arm applies in
    /// order.
    pub(super) fn flush(&mut self, i: usize, tick: u64) -> Result<(), SourceError> {
        let arm = &mut self.arms[i];
        for chunk in arm.deferred.chunks(crate::msg::MAX_CHANGES) {
            let h = Header::new(self.token, Kind::Retime, i as u32, tick, self.seq, 0.0);
            let msg = crate::msg::RetimeMsg::new(h, arm.timing + 1, chunk).ok_or_else(|| {
                SourceError::Retime {
                    arm: i,
                    message: format!(
                        "{} changes at once, a message carries at most {}",
                        chunk.len(),
                        crate::msg::MAX_CHANGES
                    ),
                }
            })?;
            self.transport.send_retime(i, &msg)?;
            arm.timing += 1;
        }
        arm.deferred.clear();
        Ok(())
    }
}

/// Adds `change` to an arm's pending re-timings so that applying them in order still gives
/// what applying every change would: a restart (or resume) of a task sets its whole timing,
/// so it replaces that task's earlier changes; a warp, a stop or a go composes with what
/// came before, so it is appended.
fn merge(pending: &mut Vec<kairos_control::Retime>, change: kairos_control::Retime) {
    if !change.composes() {
        pending.retain(|c| c.task() != change.task());
    }
    pending.push(change);
}

#[cfg(test)]
mod tests {
    use super::merge;
    use kairos_control::Retime;

    fn restart(task: usize, start: f64) -> Retime {
        Retime::Restart {
            task,
            start,
            t_f: 1.0,
        }
    }

    fn warp(task: usize, arrival: f64) -> Retime {
        Retime::Warp {
            task,
            t0: 0.5,
            window: 0.25,
            arrival,
        }
    }

    #[test]
    fn a_held_arms_re_timings_merge_to_what_applying_each_would_give() {
        let mut pending = Vec::new();
        // two extensions of a hold move the same tasks: only the last timing of each stays
        for change in [
            restart(0, 1.0),
            restart(1, 3.0),
            restart(0, 1.5),
            restart(1, 3.5),
        ] {
            merge(&mut pending, change);
        }
        assert_eq!(pending, vec![restart(0, 1.5), restart(1, 3.5)]);
        // a warp composes with what came before it: kept, in order
        merge(&mut pending, warp(1, 4.0));
        merge(&mut pending, warp(1, 4.5));
        assert_eq!(
            pending,
            vec![restart(0, 1.5), restart(1, 3.5), warp(1, 4.0), warp(1, 4.5)]
        );
        // and a restart of that task replaces its warps too
        merge(&mut pending, restart(1, 5.0));
        assert_eq!(pending, vec![restart(0, 1.5), restart(1, 5.0)]);
    }
}
