//! The disturbed arm's own change: an on-path stop of its motion (or its next task later),
//! and, with re-timing off or where no plan is kept, the change to its own tasks alone (a
//! late start, a restart after a pause); the path a restarted motion follows from where
//! the arm stands.

use super::*;

impl Retimer {
    /// An on-path pause of `arm` at `t` standing `duration`: a stop of its motion under way
    /// on its path, or — between motions, or too close to an arrival to stop before it —
    /// its next task later (it stands where its controller holds it). `None` without a plan
    /// to stop on (then the hold law).
    pub(super) fn on_path(
        &self,
        t: f64,
        arm: usize,
        duration: f64,
    ) -> Option<(Cause, String, Option<StopRecord>)> {
        let (problem, plan) = (self.problem.as_ref()?, self.plan.as_ref()?);
        let name = &self.names[arm];
        let line = &self.timing[arm];
        let later = |next: usize, earliest: f64, text: String| {
            let cause = match line.get(next) {
                Some(m) if m.0 < earliest => Cause::LateStart {
                    arm,
                    task: next,
                    earliest,
                },
                // nothing to move: a pause with no effect on the timing
                _ => Cause::LateStart {
                    arm,
                    task: line.len(),
                    earliest,
                },
            };
            Some((cause, text, None))
        };
        let Some(task) = self.under_way(arm, t) else {
            // standing already: its next task waits out the pause
            let next = line.iter().position(|m| m.0 > t).unwrap_or(line.len());
            return later(
                next,
                t + duration,
                format!(
                    "pause: {name} stands from {t:.3} s for {duration} s (no motion under way)"
                ),
            );
        };
        match kairos_schedule::stop::plan_stop(problem, plan, arm, task, t, Some(duration)) {
            Ok(sp) => {
                let rise = sp.stop.resume.unwrap_or(sp.stop.braked());
                let record = StopRecord {
                    task: format!("{name}/{}", task + 1),
                    rate: sp.rate,
                    braking: [sp.stop.t0, sp.stop.braked()],
                    rising: Some([rise, rise + sp.window]),
                    peak_torque: sp.peak,
                    torque_limited: sp.limited,
                };
                let peak = sp
                    .peak
                    .map(|p| format!(", peak torque {:.0} % of its limit", 100.0 * p))
                    .unwrap_or_default();
                let text = format!(
                    "pause: {name}/{} stops on its path from {:.3} s (braking {:.3} s at {:.1} /s{peak}), stands {duration} s, resumes on it from {rise:.3} s",
                    task + 1,
                    sp.stop.t0,
                    sp.window,
                    sp.rate
                );
                Some((
                    Cause::Stop {
                        arm,
                        task,
                        change: sp.change,
                    },
                    text,
                    Some(record),
                ))
            }
            Err(why) => {
                let arrival = line[task].2;
                later(
                    task + 1,
                    arrival + duration,
                    format!(
                        "pause: {name}/{} {why}: it arrives at {arrival:.3} s and stands at its goal for {duration} s",
                        task + 1
                    ),
                )
            }
        }
    }

    /// Re-timing off (or no schedule to re-time): only the disturbed arm's own tasks move,
    /// each no earlier than the previous arrival plus its hold.
    pub(super) fn own_arm(&self, now: f64, cause: &Cause) -> online::Outcome {
        let dt = self.dt;
        let snap = |t: f64| (t / dt - 1e-9).ceil() * dt;
        if let Cause::Stop { arm, task, change } | Cause::Assume { arm, task, change } = cause {
            let mut out = online::Outcome::default();
            if matches!(cause, Cause::Stop { .. }) {
                out.changes.push((*arm, *change));
            }
            let mut plan = self.plan.clone();
            let mut free = match plan.as_mut() {
                Some(p) => {
                    p.apply(*arm, change, None);
                    p.arms[*arm][*task].timing.arrival
                }
                None => return out,
            };
            for (k, &(start, t_f, _)) in self.timing[*arm].iter().enumerate().skip(task + 1) {
                let s = start.max(snap(free + self.holds[*arm][k - 1]));
                free = s + t_f;
                if s != start {
                    out.changes.push((
                        *arm,
                        Retime::Restart {
                            task: k,
                            start: s,
                            t_f,
                        },
                    ));
                }
            }
            return out;
        }
        let (arm, first, start0, tf0, resume) = match cause {
            Cause::LateStart {
                arm,
                task,
                earliest,
            } => (*arm, *task, snap(*earliest), None, None),
            Cause::Pause { arm, resume, .. } => {
                let line = &self.timing[*arm];
                match line
                    .iter()
                    .position(|m| m.0 <= now + 1e-9 * dt && now < m.2)
                {
                    Some(k) => (*arm, k, snap(*resume), Some(snap(line[k].2 - now)), None),
                    None => match line.iter().position(|m| m.0 > now) {
                        Some(k) => (*arm, k, snap(*resume).max(line[k].0), None, None),
                        None => return online::Outcome::default(),
                    },
                }
            }
            Cause::Resume {
                arm,
                task,
                min_t_f,
                residual,
                rate,
                ..
            } => {
                let tf = snap(min_t_f.max(self.timing[*arm][*task].2 - now));
                (*arm, *task, now, Some(tf), Some((*residual, *rate)))
            }
            Cause::Stop { .. } | Cause::Assume { .. } => return online::Outcome::default(),
        };
        let mut out = online::Outcome::default();
        let mut free = f64::NEG_INFINITY;
        for (k, &(start, t_f, arrival)) in self.timing[arm].iter().enumerate() {
            if k < first {
                free = arrival;
                continue;
            }
            let (s, tf) = if k == first {
                (start0, tf0.unwrap_or(t_f))
            } else {
                (start.max(snap(free + self.holds[arm][k - 1])), t_f)
            };
            free = s + tf;
            let change = match (k == first, resume) {
                (true, Some((r, rate))) => Retime::Resume {
                    task: k,
                    start: s,
                    t_f: tf,
                    residual: r.into(),
                    rate,
                },
                _ if s == start && tf == t_f => continue,
                _ => Retime::Restart {
                    task: k,
                    start: s,
                    t_f: tf,
                },
            };
            out.changes.push((arm, change));
        }
        out
    }
}

/// The rest of an interrupted task: a new path from the arm's posture now (at rest up to
/// the hold law's residual) and its minimal duration — torque-limited with the scheduler's
/// reserve, and no shorter than the rate cap allows.
pub(super) fn resume_path(
    scenario: &Scenario,
    arm: usize,
    task: usize,
    c: &TbgController,
    state: &JointState,
) -> (Arc<Path>, f64) {
    let a = &scenario.arms[arm];
    let goal = a.tasks[task].goal;
    let path = Path::compute(&a.arm, c, &a.subtask, &state.q, goal);
    let cap = cap_limited(c);
    match path {
        Ok(path) => {
            let torque = a
                .tau_max
                .and_then(|lim| min_duration(&path, &(lim * (1.0 - TORQUE_RESERVE))).ok())
                .unwrap_or(0.0);
            (Arc::new(path), torque.max(cap))
        }
        // a path that cannot be computed: the straight hold of the posture, its
        // certification then fails loudly in the clearance check's speed bound
        Err(_) => (Arc::new(hold_path(a, state)), cap),
    }
}

fn hold_path(a: &kairos_scenario::ArmSpec, state: &JointState) -> Path {
    let states = [JointState::at_rest(state.q), JointState::at_rest(state.q)];
    let g = a.arm.dynamics(&state.q, &JVec::zeros()).gravity;
    Path::from_execution(&a.arm, &states, &[g, g], 1.0)
}
