//! The world-side stop law of an arm the runtime holds: from its first held tick it brakes
//! along its planned path — its own controller's law, on the re-timer's mirror of it, with
//! an open stop — stands on it, and rises on it again when it is back (`Retimer::fire`).

use super::{Retimer, StopRecord};
use kairos_contract::ArmHold;
use kairos_control::Retime;
use kairos_model::{JVec, JointState};
use kairos_schedule::online::{Cause, Plan};

/// A held arm farther than this from its planned path \[rad\] (any joint) is not braked on
/// it: its plant was disturbed (the sampled law's own drift is 1e-3 rad on the shipped
/// cells), and the hold law holds it where it is.
pub const OFF_PATH: f64 = 0.05;

impl Retimer {
    /// The world-side stop law of an arm the command source holds at this tick (`hold`:
    /// [`ArmHold::Held`] or `Back`): from its first held tick it brakes **along its planned
    /// path** — its own controller's law, mirrored here, with an open stop
    /// (`kairos_schedule::stop::plan_stop`, within its torque limits) — and stands on it
    /// until it answers again; its torque at `t` for `state`. `None`: the hold law stays (no
    /// motion under way, no plan, the arm off its path by more than [`OFF_PATH`] — its plant
    /// was disturbed — or the stop does not fit before its arrival), the reason kept for
    /// the re-timing's record.
    pub fn hold_law(
        &mut self,
        t: f64,
        arm: usize,
        state: &JointState,
        hold: ArmHold,
    ) -> Option<JVec> {
        if self.braking.get(arm)?.is_none()
            && hold == ArmHold::Held
            && !self.paused[arm]
            && self.no_brake[arm].is_none()
            && let Err(why) = self.begin_brake(t, arm, state)
        {
            self.no_brake[arm] = Some(why);
        }
        self.brake_torque(arm, t, state)
    }

    /// The stop law's torque of a braking arm ([`Self::hold_law`]); `None` if it is not.
    pub fn brake_torque(&self, arm: usize, t: f64, state: &JointState) -> Option<JVec> {
        self.braking.get(arm).copied().flatten()?;
        let c = self.mirror.as_ref()?.get(arm)?;
        c.command(t, state).ok().map(|c| c.tau)
    }

    fn begin_brake(&mut self, t: f64, arm: usize, state: &JointState) -> Result<(), String> {
        let task = self.under_way(arm, t);
        let (Some(problem), Some(plan), Some(mirror)) = (
            self.problem.as_ref(),
            self.plan.as_mut(),
            self.mirror.as_mut(),
        ) else {
            return Err("no schedule to brake along".into());
        };
        let Some(task) = task else {
            return Err("no motion under way".into());
        };
        let p = &plan.arms[arm][task];
        if p.map.busy_until() > t {
            return Err(format!(
                "its last re-timing is still under way (until {:.3} s)",
                p.map.busy_until()
            ));
        }
        let u = ((p.map.eval(t).0 - p.timing.start) / p.timing.t_f).clamp(0.0, 1.0);
        let off = (state.q - p.path.posture(u)).amax();
        if off > OFF_PATH {
            return Err(format!(
                "{off:.3} rad off its planned path (its plant was disturbed)"
            ));
        }
        let sp = kairos_schedule::stop::plan_stop(problem, plan, arm, task, t, None)
            .map_err(|e| e.to_string())?;
        let mut trial = mirror[arm].clone();
        trial.retime(&[sp.change]).map_err(|e| e.to_string())?;
        mirror[arm] = trial;
        plan.apply(arm, &sp.change, None);
        // it stands where the braking ends: every certification from now on sees it there
        let (phi, ..) = sp.stop.eval(sp.stop.braked());
        let p = &plan.arms[arm][task];
        let q = p
            .path
            .posture(((phi - p.timing.start) / p.timing.t_f).clamp(0.0, 1.0));
        plan.stand(arm, Some(q));
        self.braking[arm] = Some(task);
        let text = format!(
            "held: {}/{} brakes on its path from {:.3} s ({:.3} s at {:.1} /s{}), the world's stop law",
            self.names[arm],
            task + 1,
            sp.stop.t0,
            sp.window,
            sp.rate,
            sp.peak
                .map(|p| format!(", peak torque {:.0} % of its limit", 100.0 * p))
                .unwrap_or_default()
        );
        let record = StopRecord {
            task: format!("{}/{}", self.names[arm], task + 1),
            rate: sp.rate,
            braking: [sp.stop.t0, sp.stop.braked()],
            rising: None,
            peak_torque: sp.peak,
            torque_limited: sp.limited,
        };
        self.begun.push((arm, sp.change, t, text, record));
        Ok(())
    }

    /// `plan` with every other arm that stands on an open stop risen as last assumed (its
    /// partners were re-timed for that): the re-timing propagates through finite arrivals.
    pub(super) fn assuming(&self, plan: &Plan, t: f64, cause: &Cause) -> Plan {
        let mut basis = plan.clone();
        let own = match cause {
            Cause::Stop { arm, .. } | Cause::Assume { arm, .. } => Some(*arm),
            _ => None,
        };
        for (arm, task) in self.braking.iter().enumerate() {
            if let Some(task) = *task
                && Some(arm) != own
            {
                let go = Retime::Go {
                    task,
                    at: self.assumed[arm].max(t),
                };
                basis.apply(arm, &go, None);
            }
        }
        basis
    }
}
