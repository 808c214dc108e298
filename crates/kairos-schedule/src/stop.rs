//! Step 5a — a stop on the path: how fast a paused arm may brake along its planned path
//! (`kairos_control::warp::Stop`) within its torque limits, and whether the stop fits
//! before the motion's arrival.
//!
//! Along the path `Q(v)` of a motion of planned duration `t_f`, any time map `φ` asks the
//! torque `τ = A(v) φ'²/t_f² + M(Q) Q'(v) φ''/t_f + g(Q)` (`v = (φ − start)/t_f`; `A` the
//! path's inertial torque at unit duration). A stop at rate `k` has `φ'' = −k r0 e^(−x) x²/2`
//! while braking and its mirror while rising, so a larger `k` is a shorter stop and a larger
//! torque: the rate is the largest in `[MIN_STOP_RATE, max_stop_rate(dt)]` whose braking and
//! rising torques stay within the limits less the scheduler's reserve, found by bisection.

use crate::assign::TORQUE_RESERVE;
use crate::online::{Plan, PlanTask};
use crate::problem::Problem;
use kairos_control::Retime;
use kairos_control::warp::{CAP_GUARD, Profile, Stop, cap_distance};
use kairos_model::JVec;

/// The fastest braking rate, and the rate of a stop's tail, as `k dt`: the damping rate
/// `φ''/φ'` the integrator must follow while the arm's speed falls by six orders. Its
/// accuracy sets how well the resumed motion keeps its path (measured on the handover cell,
/// continuous coupling, a pause at peak speed: `K dt` = 0.05 leaves it 2.7e-10 rad from its
/// unpaused path, 0.1 5.8e-9 rad, 0.25 1.2e-7 rad).
pub const STOP_RATE_DT: f64 = 0.05;

/// The slowest braking rate tried [1/s] (a 24 s braking window).
pub const MIN_STOP_RATE: f64 = 1.0;

/// The largest `|τ_j| / τ_max_j` a stop may plan: its limit less half the scheduler's
/// reserve (the sampled execution's drift from the plan, measured under 9 %, takes the rest).
pub const PEAK_ALLOWED: f64 = 1.0 - 0.5 * TORQUE_RESERVE;

/// Samples of the braking (and of the rise) at which the torque is checked.
const TORQUE_SAMPLES: usize = 100;

/// The fastest braking rate for control period `dt` [1/s] ([`STOP_RATE_DT`]` / dt`).
pub fn max_stop_rate(dt: f64) -> f64 {
    STOP_RATE_DT / dt
}

/// An on-path stop, planned.
#[derive(Debug, Clone, PartialEq)]
pub struct StopPlan {
    /// The change to apply (a [`Retime::Stop`]).
    pub change: Retime,
    /// The stop on the map.
    pub stop: Stop,
    /// Braking rate [1/s].
    pub rate: f64,
    /// Length of the braking window, and of the rising window \[s\].
    pub window: f64,
    /// The motion's arrival with the stop (∞ while it stands open) \[s\].
    pub arrival: f64,
    /// The largest `|τ_j| / τ_max_j` in the braking and the rise (`None`: no limits).
    pub peak: Option<f64>,
    /// Whether the torque limits set the rate (else the stability bound did).
    pub limited: bool,
}

/// Why a motion cannot stop on its path.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum StopRefusal {
    /// No braking rate within the torque limits ends the stop early enough before the
    /// arrival (the rate cap's phase).
    #[error(
        "cannot stop on its path before its arrival: at the fastest braking within its torque limits ({rate:.1} /s) braking and rising take {needs:.3} s and end {left:.3} s before the arrival, {guard:.3} s are needed{}",
        peak.filter(|p| *p > PEAK_ALLOWED).map(|p| format!(" (and even the slowest braking needs {:.0} % of a torque limit)", 100.0 * p)).unwrap_or_default()
    )]
    TooLate {
        /// The braking rate tried [1/s].
        rate: f64,
        /// The largest torque fraction at that rate.
        peak: Option<f64>,
        /// Braking plus rising windows \[s\].
        needs: f64,
        /// Time left after the rise at speed \[s\].
        left: f64,
        /// Time needed (the rate cap's guard) \[s\].
        guard: f64,
    },
    /// The map cannot take the stop.
    #[error("{0}")]
    Map(#[from] kairos_control::warp::WarpError),
}

/// Plans a stop of `arm`'s task `task` (under way) braking from the tick `t0` and standing
/// `stand` seconds after its braking (`None`: until told): the fastest rate its torque
/// limits allow. A stop asked inside a warp's blend starts at the first tick after it.
///
/// # Errors
///
/// [`StopRefusal::TooLate`] when the braking within the torque limits ends too close to the
/// arrival (or even the slowest braking exceeds them), [`StopRefusal::Map`] when the time
/// map cannot take the stop.
pub fn plan_stop(
    problem: &Problem,
    plan: &Plan,
    arm: usize,
    task: usize,
    t0: f64,
    stand: Option<f64>,
) -> Result<StopPlan, StopRefusal> {
    let a = &problem.arms[arm];
    let p = &plan.arms[arm][task];
    let dt = problem.dt;
    let t0 = (t0.max(p.map.busy_until()) / dt - 1e-9).ceil() * dt;
    let planned = p.timing.start + p.timing.t_f;
    let guard = CAP_GUARD * cap_distance(&a.controller);
    let tail = max_stop_rate(dt);
    let build = |k: f64| -> Result<Stop, StopRefusal> {
        let profile = Profile::new(k, tail);
        let braked = t0 + profile.window();
        Ok(p.map
            .stop_with(t0, profile, Some(braked + stand.unwrap_or(0.0)))?)
    };
    // the largest rate within the torque limits (the torque grows with the rate)
    let k_max = max_stop_rate(dt);
    let (k, peak, limited) = match a.tau_max {
        None => (k_max, None, false),
        Some(lim) => {
            // `M(Q) Q'` per path sample, computed once for all the rates tried
            let mut along = Along::new(p);
            let mut peak_at = |k: f64| build(k).map(|s| along.peak(problem, arm, p, &lim, &s));
            let top = peak_at(k_max)?;
            if top <= PEAK_ALLOWED {
                (k_max, Some(top), false)
            } else {
                let (mut lo, mut hi, mut at_lo) = (MIN_STOP_RATE, k_max, peak_at(MIN_STOP_RATE)?);
                if at_lo <= PEAK_ALLOWED {
                    // to 1/2¹² of the range: about a hundredth of a 1/s
                    for _ in 0..30 {
                        let mid = 0.5 * (lo + hi);
                        let f = peak_at(mid)?;
                        if f <= PEAK_ALLOWED {
                            (lo, at_lo) = (mid, f);
                        } else {
                            hi = mid;
                        }
                    }
                }
                (lo, Some(at_lo), true)
            }
        }
    };
    let stop = build(k)?;
    // it must end before the rate cap's phase, and at its rate within the limits
    let (phi, ..) = stop.eval(stop.window_end());
    let left = (planned - phi) / stop.r0;
    if left < guard || peak.is_some_and(|p| p > PEAK_ALLOWED) {
        return Err(StopRefusal::TooLate {
            rate: k,
            needs: 2.0 * stop.window(),
            left,
            guard,
            peak,
        });
    }
    let stop = p
        .map
        .stop_at(t0, k, tail, stand.map(|s| stop.braked() + s))?;
    let mut map = p.map.clone();
    map.stop(stop.t0, stop.k, tail, stop.resume)?;
    Ok(StopPlan {
        change: Retime::Stop {
            task,
            t0,
            rate: k,
            tail,
            resume: stop.resume,
        },
        stop,
        rate: k,
        window: stop.window(),
        arrival: map.arrival_for(planned),
        peak,
        limited,
    })
}

/// A motion's path samples with `M(Q) Q'` computed where a stop's torque needs it.
struct Along<'a> {
    samples: Vec<(f64, &'a JVec, &'a JVec, &'a JVec, &'a JVec)>,
    mdq: Vec<Option<JVec>>,
}

impl<'a> Along<'a> {
    fn new(p: &'a PlanTask) -> Self {
        let samples: Vec<_> = p.path.samples().collect();
        let mdq = vec![None; samples.len()];
        Self { samples, mdq }
    }

    /// The largest `|τ_j| / lim_j` of the stop's braking and rise along the path.
    fn peak(
        &mut self,
        problem: &Problem,
        arm: usize,
        p: &PlanTask,
        lim: &JVec,
        stop: &Stop,
    ) -> f64 {
        let a = &problem.arms[arm];
        let n = a.arm.dof();
        let last = self.samples.len() - 1;
        let w = stop.window();
        let rise = stop.resume.unwrap_or(stop.braked());
        let mut worst = 0.0_f64;
        for from in [stop.t0, rise] {
            for i in 0..=TORQUE_SAMPLES {
                let t = from + w * i as f64 / TORQUE_SAMPLES as f64;
                let (phi, d1, d2) = stop.eval(t);
                let u = ((phi - p.timing.start) / p.timing.t_f).clamp(0.0, 1.0);
                let k = ((u * last as f64).round() as usize).min(last);
                let (_, q, dq, inertial, gravity) = self.samples[k];
                let mdq =
                    *self.mdq[k].get_or_insert_with(|| a.arm.dynamics(q, &JVec::zeros()).mass * dq);
                let tau = inertial * (d1 * d1 / (p.timing.t_f * p.timing.t_f))
                    + gravity
                    + mdq * (d2 / p.timing.t_f);
                for j in 0..n {
                    worst = worst.max(tau[j].abs() / lim[j]);
                }
            }
        }
        worst
    }
}
