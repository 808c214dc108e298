//! The run's end: every arm told to stop and given a grace to exit, then killed and reaped;
//! the run's figures summed up; the world thread's scheduling given back.

use super::deadline::RealTime;
use super::step::Stepping;
use super::{ArmStats, Remote, RuntimeStats};
use crate::clock::Clock;
use crate::msg::{Header, Kind, StateMsg};
use crate::os;
use kairos_model::{JVec, JointState};
use std::time::Duration;

/// How long stopped arms get to exit before they are killed.
const EXIT_GRACE: Duration = Duration::from_secs(2);

impl<C: Clock> Remote<C> {
    /// Stops and reaps the arms and returns the run's figures
    /// ([`CommandSource::finish`](crate::CommandSource) keeps them).
    pub(super) fn stop(&mut self) -> RuntimeStats {
        let link = &mut self.link;
        let wall = link.t0.map_or(Duration::ZERO, |t0| link.since(t0));
        let stop = Header::new(link.token, Kind::Stop, 0, link.ticks, link.seq, 0.0);
        for (i, a) in link.arms.iter().enumerate() {
            // Every arm still served (a child, or one across the network) is told.
            if a.child.is_some() || (a.pid == 0 && !a.held) {
                let m = StateMsg::new(stop, &JointState::at_rest(JVec::zeros()));
                let _ = link.transport.send_state(i, &m, true);
            }
        }
        let deadline = link.clock.now() + EXIT_GRACE;
        for a in &mut link.arms {
            if let Some(mut c) = a.child.take() {
                while link.clock.now() < deadline {
                    if matches!(c.try_wait(), Ok(Some(_))) {
                        break;
                    }
                    link.clock.sleep(Duration::from_millis(2));
                }
                let _ = c.kill();
                let _ = c.wait();
            }
        }
        let mut network = self.link.transport.network();
        let mut stats = self.stats(wall);
        if let Some(net) = network.as_mut() {
            // The transport knows each arm's clock against the world's at its hello; the
            // message took about half a round trip to arrive, give or take as much.
            for (a, s) in net.arms.iter_mut().zip(&stats.arms) {
                if let Some(offset) = a.clock_offset_ms.as_mut()
                    && s.latency.samples > 0
                {
                    let half = s.latency.p50_us / 2e3;
                    *offset += half;
                    a.clock_offset_uncertainty_ms = Some(half);
                }
            }
        }
        stats.network = network;
        if self.link.scheduling.1 {
            let _ = os::normal();
        }
        if matches!(self.stepping, Stepping::RealTime(_)) {
            os::default_timer_slack();
        }
        stats
    }

    /// The run's figures, `wall` its length by the world's clock.
    fn stats(&self, wall: Duration) -> RuntimeStats {
        let link = &self.link;
        let wall_s = wall.as_secs_f64();
        let rt = self.stepping.policy();
        RuntimeStats {
            mode: self.stepping.run_mode(),
            wait: link.opts.wait.name().to_owned(),
            scheduling: link.scheduling.0.clone(),
            rate_hz: rt.map(RealTime::rate_hz),
            ticks: link.ticks,
            wall_s,
            ticks_per_s: if wall_s > 0.0 {
                link.ticks as f64 / wall_s
            } else {
                0.0
            },
            world_lateness: link.lateness.summary(),
            world_stalls: rt.map_or(0, RealTime::world_stalls),
            world_max_gap_us: link.max_gap.as_secs_f64() * 1e6,
            arms: link
                .arms
                .iter()
                .enumerate()
                .map(|(i, a)| {
                    let (misses, misses_in_world_stalls) = rt.map_or((0, 0), |r| r.misses(i));
                    ArmStats {
                        name: a.name.clone(),
                        pid: a.pid,
                        answered: a.answered,
                        misses,
                        misses_in_world_stalls,
                        stale: a.stale,
                        held_ticks: a.held_ticks,
                        latency: a.latency.summary(),
                    }
                })
                .collect(),
            faults: link.faults.clone(),
            network: None,
        }
    }
}
