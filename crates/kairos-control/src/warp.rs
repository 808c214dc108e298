//! Re-timing a motion mid-flight by a time warp (EQUATIONS.md §3–5).
//!
//! In virtual time the closed loop is autonomous: the joint and end-effector paths are
//! functions of `s` alone. So any smooth increasing map `φ` from actual time to the planned
//! time gives **the same path**, `s_new(t) = s_old(φ(t))`, provided the controller uses the
//! map's own rates:
//!
//! - `a_new = a_old(φ) φ'`,
//! - `(ȧ/a)_new = (ȧ/a)_old(φ) φ' + φ''/φ'` (its `φ''/φ'` part adds `(φ''/φ') M q̇` to the torque).
//!
//! **The map.** The identity until the first segment. Each [`Segment`] starts at `t0` with the
//! map's value `φ0` and rate `r0` there and blends the rate to `r1` over a window `w` with the
//! quintic smootherstep `σ(u) = 10u³ − 15u⁴ + 6u⁵` (`u = (t − t0)/w`, clamped to `[0, 1]`):
//!
//! - `φ'(t) = r0 + (r1 − r0) σ(u)`,
//! - `φ(t) = φ0 + r0 (t − t0) + (r1 − r0) w S(u)`, `S(u) = ∫σ = 2.5u⁴ − 3u⁵ + u⁶`, `S(1) = ½`,
//! - `φ''(t) = (r1 − r0) σ'(u) / w`, `σ'(u) = 30u²(1 − u)²`.
//!
//! `σ`, `σ'` and `σ''` vanish at both ends of the window, so `φ'`, `φ''` and `φ'''` are
//! continuous: the torque is continuous at the switch and so is its rate (the cubic step
//! would leave a kink `6|r − 1|/w² · M q̇` in `dτ/dt`). The price is a 25 % larger peak of
//! `φ''` (`max σ' = 1.875` against 1.5), so the extra torque is at most
//! `1.875 |r1 − r0| / w · |M q̇|`.
//!
//! **Arrival, in closed form.** After the window `φ(t) = φ0 + r0 w/2 + r1 (t − t0 − w/2)`, so
//! the planned arrival `P` is reached exactly at the new arrival `T'` for
//! `r1 = (P − φ0 − r0 w/2) / (T' − t0 − w/2)`.
//!
//! **The cap.** Near its arrival a TBG motion's rate grows like `a ≈ p / ((1 − β)(t_f − t))`;
//! after the window the warped rate is `r1 a_old(φ(t))` with `t_f − φ(t) = r1 (T' − t)`, so
//! it grows like `p / ((1 − β)(T' − t))`: **the cap engages at the same distance
//! `p / ((1 − β) a_max)` before the new arrival as in an unwarped motion** (80 ms for the
//! paper's `p = 8`, `β = ½`, `a_max = 200`), whatever `r1`. The cap applies to `a_new`
//! (with `ȧ/a = 0` while capped, as unwarped). [`window_for`] ends the window
//! [`CAP_GUARD`] times that distance before `T'`, so the blend is over before the cap
//! can engage and the capped phase is the unwarped one's, compressed.
//!
//! **A stop on the path.** A [`Stop`] brakes the map's rate from `r0` to `FLOOR · r0`,
//! stands there while the arm stands, and (once it is given a resume time) rises back to
//! `r0`: `φ' = r0 (FLOOR + (1 − FLOOR) (P(t − t0) + P(t_e − t)))`, `P` the braking
//! [`Profile`] — the Erlang law `E(x) = e^(−x) (1 + x + x²/2)`, `x = k t`, then a faster tail.
//!
//! - `φ''/φ'` — the part of `(ȧ/a)` that is the controller's damping — stays within
//!   `[−K, K]` and is smooth everywhere: the stop law is the hold law's damping `−κ M q̇`
//!   applied **along the path** (the path's own terms fade with `φ'²`), so the integrator
//!   sees a bounded, smooth rate whatever the depth; a blend to a rate of zero would ask
//!   `φ''/φ' → −∞`;
//! - `E` and `E'` vanish at `x = 0` to second order (`φ''` and `φ'''` continuous when the
//!   stop begins); the floor is approached and left smoothly (no switch to it);
//! - `k` (from the torque limits) sets the deceleration at speed, `0.27 k r0` at its peak;
//!   below a few per cent of the speed the torque braking takes is small and the tail
//!   decays at `K` (the sampled damping's stability bound): the window is about
//!   `4/k + 0.4 s` instead of `19.1/k` (`STOP_DEPTH/k`, one stage);
//! - the floor is what keeps the stop on its path: in virtual time the arm's state is
//!   `(q, q̇/a)`, so the motion's direction lives in `q̇` while it stands; at a rate of zero
//!   the measured `q̇` would be all round-off and the resume would pick a direction of its
//!   own. At `FLOOR = 1e-6` an arm at 3.6 m/s stands creeping 3.6 µm/s along its path (at 1e-8 the round-off its free-floating stand accumulates turned the resumed motion 1e-8 rad per second of standing on the handover cell; at 1e-6, 1e-10).

use crate::TbgController;

/// Longest warp window \[s\]: the measured torque bump `≈ 1.5 |r − 1| |M q̇| / w` stays near
/// the unwarped torque rate for `w` of 0.2–0.5 s on the paper arm (`notes/retiming.md`);
/// a longer window only delays the re-timing's effect.
pub const WINDOW: f64 = 0.25;

/// Shortest warp window \[s\]: below it the bump grows past 3.7 N·m on the paper arm
/// (`w = 0.05 s`) and a re-timing is refused.
pub const MIN_WINDOW: f64 = 0.05;

/// The window ends this many cap distances `p / ((1 − β) a_max)` before the new arrival.
pub const CAP_GUARD: f64 = 1.5;

/// The rate an on-path [`Stop`] stands at, as a fraction of the rate it braked from.
pub const FLOOR: f64 = 1e-6;

/// `E(x) = e^(−x) (1 + x + x²/2)`, `F(x) = ∫₀ˣ E`, `E'(x) = −e^(−x) x²/2`.
#[inline]
fn erlang(x: f64) -> (f64, f64, f64) {
    let e = (-x).exp();
    let h = 0.5 * x * x;
    (e * (1.0 + x + h), 3.0 - e * (3.0 + 2.0 * x + h), -e * h)
}

/// `X` with `E(X) = FLOOR`: a single-stage stop's braking (and rising) window is `X / k`.
pub const STOP_DEPTH: f64 = 19.129_168_188_604_84;

/// The tail of a two-stage stop starts where the speed is this share of `k / K` of the
/// speed it braked from: its peak deceleration, about `0.37 K` times that speed, is then
/// `0.19 k`, below the first stage's `0.27 k` — so the torque limits that set `k` hold.
const TAIL_FROM: f64 = 0.5;

/// A rise that begins while the arm stands ([`TimeMap::go`]) starts where the profile is
/// this deep: its share of the rate then (1e-9 of the floor) is the jump it makes.
const DEEP: f64 = FLOOR * 1e-9;

/// The braking profile of a stop, `P(τ)`, the share of the rate it brakes from `τ` seconds
/// after it begins, decaying for ever (a stop adds the [`FLOOR`] to it): the Erlang stage
/// `E(k τ)` (its smooth onset and its deceleration, sized by the torque limits) down to
/// `v_a = TAIL_FROM · k / K`, then the tail `v_a e^(−K s) (1 + β s + γ s²)`, `β = K − κ_a`
/// (`κ_a` the first stage's `−P'/P` there) and `γ` such that `P'` and `P''` are
/// continuous (a jump of `P''` there costs the integrator `O(h³)`), whose `−P'/P` grows
/// from `κ_a` to `K`: below a few per cent of its speed braking takes little torque, and the
/// stability bound, not the torque, limits it. `K ≤ 2 k` is one stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Profile {
    k: f64,
    tail: f64,
    /// End of the first stage, in `x = k τ` (∞: one stage).
    x_a: f64,
    v_a: f64,
    beta: f64,
    gamma: f64,
    /// `∫ P` over the first stage \[s\].
    f_a: f64,
    /// `P(window) = FLOOR` \[s\].
    window: f64,
    /// `P(deep) = DEEP` \[s\].
    deep: f64,
}

impl Profile {
    /// The profile braking at `k` with a tail at `tail` [1/s].
    pub fn new(k: f64, tail: f64) -> Self {
        let tail = tail.max(k);
        let mut p = Self {
            k,
            tail,
            x_a: f64::INFINITY,
            v_a: 0.0,
            beta: 0.0,
            gamma: 0.0,
            f_a: 0.0,
            window: STOP_DEPTH / k,
            deep: 0.0,
        };
        if tail > 2.0 * k {
            let v_a = TAIL_FROM * k / tail;
            p.x_a = k * p.solve(v_a);
            let (e, f, de) = erlang(p.x_a);
            let x = p.x_a;
            let dde = (-x).exp() * (0.5 * x * x - x);
            p.v_a = e;
            p.beta = tail + k * de / e;
            // P'' continuous too: v_a (K² − 2Kβ + 2γ) = k² E''(x_a)
            p.gamma = 0.5 * (k * k * dde / e - tail * tail + 2.0 * tail * p.beta);
            p.f_a = f / k;
            p.window = p.solve(FLOOR);
        }
        p.deep = p.solve(DEEP);
        p
    }

    /// `τ` with `P(τ) = y` (bisection: `P` decreases).
    fn solve(&self, y: f64) -> f64 {
        let (mut lo, mut hi) = (0.0_f64, 1.0 / self.k);
        while self.eval(hi).1 > y {
            hi *= 2.0;
        }
        for _ in 0..200 {
            let mid = 0.5 * (lo + hi);
            if self.eval(mid).1 > y {
                lo = mid;
            } else {
                hi = mid;
            }
            if hi - lo <= 1e-14 * hi {
                break;
            }
        }
        hi
    }

    /// Braking window: from `P = 1` to [`FLOOR`] \[s\].
    pub fn window(&self) -> f64 {
        self.window
    }

    /// `(∫₀^τ P, P, P')` for `τ ≥ 0`.
    #[inline]
    pub fn eval(&self, tau: f64) -> (f64, f64, f64) {
        let x = self.k * tau;
        if x < self.x_a {
            let (e, f, de) = erlang(x);
            return (f / self.k, e, self.k * de);
        }
        let s = tau - self.x_a / self.k;
        let (kk, beta, gamma) = (self.tail, self.beta, self.gamma);
        let ex = (-kk * s).exp();
        let poly = 1.0 + s * (beta + gamma * s);
        let v = self.v_a * ex * poly;
        let dv = self.v_a * ex * (beta + 2.0 * gamma * s - kk * poly);
        // ∫₀ˢ e^(−Kσ) σⁿ dσ for n = 0, 1, 2
        let ks = kk * s;
        let i0 = (1.0 - ex) / kk;
        let i1 = (1.0 - ex * (1.0 + ks)) / (kk * kk);
        let i2 = (2.0 - ex * (2.0 + ks * (2.0 + ks))) / (kk * kk * kk);
        let f = self.f_a + self.v_a * (i0 + beta * i1 + gamma * i2);
        (f, v, dv)
    }
}

/// A stop on the path: from `t0` the rate is `r0 (FLOOR + (1 − FLOOR) (P(t − t0) + P(t_e − t)))`
/// with the [`Profile`] `P` of rates `k` and `tail` [1/s] — it brakes, stands at the floor,
/// and rises back to `r0` by the same profile mirrored, arriving at speed at `t_e` (the
/// rise's term from `rise_from` on). Every join is smooth: the floor is approached and left
/// as `P` decays, never switched to (a jump of `φ''/φ'` at the floor, where the motion's
/// direction is all in a tiny `q̇`, would turn it).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Stop {
    /// Start of the braking, absolute \[s\].
    pub t0: f64,
    /// `φ(t0)` \[s\].
    pub phi0: f64,
    /// `φ'(t0)`, the rate it brakes from and rises back to.
    pub r0: f64,
    /// Braking rate [1/s].
    pub k: f64,
    /// The tail's rate [1/s].
    pub tail: f64,
    /// Start of the rising window \[s\], which ends at `t_e = resume + window` (`None`: it
    /// stands until told, [`TimeMap::go`]).
    pub resume: Option<f64>,
    /// Where the rise's term begins \[s\].
    rise_from: f64,
    /// `F(t_e − rise_from)`, the rise's term's integral to its start (0 while open).
    f_from: f64,
    profile: Profile,
}

impl Stop {
    /// Length of the braking window, and of the rising one \[s\].
    pub fn window(&self) -> f64 {
        self.profile.window()
    }

    /// End of the braking window \[s\].
    pub fn braked(&self) -> f64 {
        self.t0 + self.window()
    }

    /// End of the rise (∞ while it stands for a time not known) \[s\].
    pub fn window_end(&self) -> f64 {
        self.resume.map_or(f64::INFINITY, |r| r + self.window())
    }

    /// `(φ, φ', φ'')` at `t ≥ t0`.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        let te = self.window_end();
        if t >= te {
            let (phi, ..) = self.before(te);
            return (phi + self.r0 * (t - te), self.r0, 0.0);
        }
        self.before(t)
    }

    /// `F(t_e − rise_from)` (0 while the stop stands open).
    fn rise_integral(&self) -> f64 {
        let te = self.window_end();
        if te.is_finite() {
            self.profile.eval(te - self.rise_from).0
        } else {
            0.0
        }
    }

    /// `(φ, φ', φ'')` at `t0 ≤ t ≤ t_e` by the braking and rising terms.
    #[inline]
    fn before(&self, t: f64) -> (f64, f64, f64) {
        let (r0, c) = (self.r0, 1.0 - FLOOR);
        let tb = t - self.t0;
        let (fb, vb, db) = self.profile.eval(tb);
        let mut phi = self.phi0 + r0 * (FLOOR * tb + c * fb);
        let (mut v, mut d) = (FLOOR + c * vb, c * db);
        let te = self.window_end();
        if te.is_finite() && t >= self.rise_from {
            let (fr, vr, dr) = self.profile.eval(te - t);
            phi += r0 * c * (self.f_from - fr);
            v += c * vr;
            d -= c * dr;
        }
        (phi, r0 * v, r0 * d)
    }
}

/// One piece of a [`TimeMap`]: a blend to a new rate, or a stop on the path.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Piece {
    /// A blend ([`Segment`]).
    Blend(Segment),
    /// A stop ([`Stop`]).
    Stop(Stop),
}

impl Piece {
    /// Start \[s\].
    pub fn t0(&self) -> f64 {
        match self {
            Piece::Blend(s) => s.t0,
            Piece::Stop(s) => s.t0,
        }
    }

    /// End of its changing rate: the blend's window, the stop's rise (∞ while it stands).
    pub fn window_end(&self) -> f64 {
        match self {
            Piece::Blend(s) => s.window_end(),
            Piece::Stop(s) => s.window_end(),
        }
    }

    /// The rate after it.
    pub fn final_rate(&self) -> f64 {
        match self {
            Piece::Blend(s) => s.r1,
            Piece::Stop(s) if s.resume.is_some() => s.r0,
            Piece::Stop(s) => s.r0 * FLOOR,
        }
    }

    /// Its largest rate.
    fn max_rate(&self) -> f64 {
        match self {
            Piece::Blend(s) => s.r0.max(s.r1),
            Piece::Stop(s) => s.r0,
        }
    }

    #[inline]
    fn eval(&self, t: f64) -> (f64, f64, f64) {
        match self {
            Piece::Blend(s) => s.eval(t),
            Piece::Stop(s) => s.eval(t),
        }
    }
}

/// One piece of a [`TimeMap`]: from `t0` the rate blends from `r0` to `r1` over `w`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start of the blend, absolute \[s\].
    pub t0: f64,
    /// `φ(t0)`, planned time \[s\].
    pub phi0: f64,
    /// `φ'(t0)`.
    pub r0: f64,
    /// `φ'` after the window.
    pub r1: f64,
    /// Window length \[s\].
    pub w: f64,
}

impl Segment {
    /// `(φ, φ', φ'')` at `t ≥ t0`.
    #[inline]
    fn eval(&self, t: f64) -> (f64, f64, f64) {
        let dt = t - self.t0;
        let u = (dt / self.w).clamp(0.0, 1.0);
        let (u2, u3) = (u * u, u * u * u);
        let sigma = u3 * (10.0 - 15.0 * u + 6.0 * u2);
        let big_s = u2 * u2 * (2.5 - 3.0 * u + u2);
        let dsigma = 30.0 * u2 * (1.0 - u) * (1.0 - u);
        let dr = self.r1 - self.r0;
        let phi = if u < 1.0 {
            self.phi0 + self.r0 * dt + dr * self.w * big_s
        } else {
            // the closed form the arrival is solved with: φ(T') = P to round-off
            self.phi0 + 0.5 * self.r0 * self.w + self.r1 * (dt - 0.5 * self.w)
        };
        (phi, self.r0 + dr * sigma, dr * dsigma / self.w)
    }

    /// End of the blend \[s\].
    pub fn window_end(&self) -> f64 {
        self.t0 + self.w
    }
}

/// Why a warp cannot be applied.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum WarpError {
    /// The window would start inside the previous one (`φ''` would jump).
    #[error("a re-timing at t = {t0} s starts inside the previous warp window (until {busy} s)")]
    Overlap {
        /// Requested start \[s\].
        t0: f64,
        /// End of the previous window \[s\].
        busy: f64,
    },
    /// No positive rate reaches the planned arrival at the new one with this window.
    #[error(
        "no increasing time map reaches the planned arrival at {arrival} s from t = {t0} s with a {w} s window"
    )]
    Unreachable {
        /// Start \[s\].
        t0: f64,
        /// Requested new arrival \[s\].
        arrival: f64,
        /// Window \[s\].
        w: f64,
    },
    /// A stop's braking rate or resume time is not usable.
    #[error(
        "a stop at t = {t0} s needs a positive finite braking rate and a resume after it (rate {k} /s)"
    )]
    BadStop {
        /// Requested start \[s\].
        t0: f64,
        /// Requested braking rate [1/s].
        k: f64,
    },
    /// A resume with no stop standing.
    #[error("a resume at t = {at} s, but the motion is not standing on an open stop")]
    NotStopped {
        /// Requested resume \[s\].
        at: f64,
    },
}

/// A time map `φ`: actual absolute time → the planned absolute time of one motion.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TimeMap {
    pieces: Vec<Piece>,
}

impl TimeMap {
    /// The identity (the motion runs as planned).
    pub fn identity() -> Self {
        Self::default()
    }

    /// Whether no warp was applied.
    pub fn is_identity(&self) -> bool {
        self.pieces.is_empty()
    }

    /// The pieces, in time order.
    pub fn pieces(&self) -> &[Piece] {
        &self.pieces
    }

    /// `(φ(t), φ'(t), φ''(t))`.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        match self.pieces.iter().rposition(|s| s.t0() <= t) {
            Some(k) => self.pieces[k].eval(t),
            None => (t, 1.0, 0.0),
        }
    }

    /// End of the last window (−∞ for the identity, ∞ while a stop stands open) \[s\].
    pub fn busy_until(&self) -> f64 {
        self.pieces
            .last()
            .map_or(f64::NEG_INFINITY, Piece::window_end)
    }

    /// When `φ` reaches `planned` (at or after the last window) at the final rate: the
    /// motion's arrival for its planned arrival `planned` (∞ while a stop stands open).
    pub fn arrival_for(&self, planned: f64) -> f64 {
        let Some(last) = self.pieces.last() else {
            return planned;
        };
        let end = last.window_end();
        if !end.is_finite() {
            return f64::INFINITY;
        }
        let (phi, rate, _) = last.eval(end);
        end + (planned - phi) / rate
    }

    /// The rate `r1` that carries the planned arrival `planned` to `arrival`, blending from
    /// `t0` over `w`; the map itself is unchanged.
    ///
    /// # Errors
    /// [`WarpError::Overlap`] when `t0` lies before the end of the last window
    /// ([`TimeMap::busy_until`]); [`WarpError::Unreachable`] when `w` is not positive, the window
    /// does not fit before `arrival`, or the rate `r1` is not positive and finite.
    pub fn rate_for(&self, t0: f64, w: f64, planned: f64, arrival: f64) -> Result<f64, WarpError> {
        if t0 < self.busy_until() {
            return Err(WarpError::Overlap {
                t0,
                busy: self.busy_until(),
            });
        }
        let (phi0, r0, _) = self.eval(t0);
        let r1 = (planned - phi0 - 0.5 * r0 * w) / (arrival - t0 - 0.5 * w);
        if !(w > 0.0 && arrival - t0 >= w && r1 > 0.0 && r1.is_finite()) {
            return Err(WarpError::Unreachable { t0, arrival, w });
        }
        Ok(r1)
    }

    /// Appends the warp that carries `planned` to `arrival` from `t0` over `w`; the map is
    /// unchanged on error.
    ///
    /// # Errors
    /// As [`TimeMap::rate_for`]: [`WarpError::Overlap`] or [`WarpError::Unreachable`].
    pub fn warp(&mut self, t0: f64, w: f64, planned: f64, arrival: f64) -> Result<f64, WarpError> {
        let r1 = self.rate_for(t0, w, planned, arrival)?;
        let (phi0, r0, _) = self.eval(t0);
        self.pieces.push(Piece::Blend(Segment {
            t0,
            phi0,
            r0,
            r1,
            w,
        }));
        Ok(r1)
    }

    /// The stop that [`TimeMap::stop`] would append (the map unchanged).
    ///
    /// # Errors
    /// [`WarpError::BadStop`] when `k` is not positive and finite or `tail` is not finite; then
    /// as [`TimeMap::stop_with`].
    pub fn stop_at(
        &self,
        t0: f64,
        k: f64,
        tail: f64,
        resume: Option<f64>,
    ) -> Result<Stop, WarpError> {
        if !(k > 0.0 && k.is_finite() && tail.is_finite()) {
            return Err(WarpError::BadStop { t0, k });
        }
        self.stop_with(t0, Profile::new(k, tail), resume)
    }

    /// [`TimeMap::stop_at`] with its profile made already.
    ///
    /// # Errors
    /// [`WarpError::Overlap`] when `t0` lies before the end of the last window;
    /// [`WarpError::BadStop`] when the profile's rates are unusable, `t0` or `resume` is not
    /// finite, the map's rate at `t0` is not positive, or `resume` comes before the braking ends.
    pub fn stop_with(
        &self,
        t0: f64,
        profile: Profile,
        resume: Option<f64>,
    ) -> Result<Stop, WarpError> {
        let (k, tail) = (profile.k, profile.tail);
        if t0 < self.busy_until() {
            return Err(WarpError::Overlap {
                t0,
                busy: self.busy_until(),
            });
        }
        let usable = k > 0.0
            && k.is_finite()
            && tail.is_finite()
            && t0.is_finite()
            && resume.is_none_or(f64::is_finite);
        if !usable {
            return Err(WarpError::BadStop { t0, k });
        }
        let (phi0, r0, _) = self.eval(t0);
        let stop = Stop {
            t0,
            phi0,
            r0,
            k,
            tail,
            resume,
            rise_from: t0,
            f_from: 0.0,
            profile,
        };
        if !(r0 > 0.0 && resume.is_none_or(|r| r >= stop.braked())) {
            return Err(WarpError::BadStop { t0, k });
        }
        let mut stop = stop;
        stop.f_from = stop.rise_integral();
        Ok(stop)
    }

    /// Appends a stop on the path from `t0` braking at `k` with a tail at `tail` [1/s],
    /// rising again from `resume` (at or after the braking's end; `None`: it stands until
    /// [`TimeMap::go`]).
    ///
    /// # Errors
    /// As [`TimeMap::stop_at`]: [`WarpError::BadStop`] or [`WarpError::Overlap`].
    pub fn stop(
        &mut self,
        t0: f64,
        k: f64,
        tail: f64,
        resume: Option<f64>,
    ) -> Result<Stop, WarpError> {
        let stop = self.stop_at(t0, k, tail, resume)?;
        self.pieces.push(Piece::Stop(stop));
        Ok(stop)
    }

    /// Resumes the open stop from `at`: the rise's term begins there, deep enough that its
    /// share of the rate is 1e-9 of the floor, so the arm is back at speed a little over a
    /// window later (at [`Stop::window_end`]); returns the start of its rising window.
    ///
    /// # Errors
    /// [`WarpError::NotStopped`] when the last piece is not a stop standing open, or `at` is not
    /// finite or lies before that stop's start.
    pub fn go(&mut self, at: f64) -> Result<f64, WarpError> {
        match self.pieces.last_mut() {
            Some(Piece::Stop(s)) if s.resume.is_none() && at.is_finite() && at >= s.t0 => {
                let from = at + s.profile.deep - s.window();
                s.resume = Some(from);
                s.rise_from = at;
                s.f_from = s.rise_integral();
                Ok(from)
            }
            _ => Err(WarpError::NotStopped { at }),
        }
    }

    /// The largest rate `φ'` from `t` on (σ is monotone: the larger end of each blend).
    pub fn max_rate_from(&self, t: f64) -> f64 {
        let (_, now, _) = self.eval(t);
        self.pieces
            .iter()
            .filter(|s| s.window_end() > t)
            .fold(now, |m, s| m.max(s.max_rate()))
    }
}

/// Distance before its arrival at which a TBG motion's rate reaches its cap,
/// `p / ((1 − β) a_max)` \[s\] (asymptotically; warped or not).
pub fn cap_distance(c: &TbgController) -> f64 {
    c.p / ((1.0 - c.beta) * c.a_max)
}

/// The window of a warp from `t0` to the new arrival `arrival`: [`WINDOW`], shortened so it
/// ends [`CAP_GUARD`] cap distances before the arrival; `None` when that leaves less than
/// [`MIN_WINDOW`] (too close to the arrival to re-time).
pub fn window_for(c: &TbgController, t0: f64, arrival: f64) -> Option<f64> {
    let w = WINDOW.min(arrival - t0 - CAP_GUARD * cap_distance(c));
    (w >= MIN_WINDOW).then_some(w)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_warp_reaches_the_planned_arrival_at_the_new_one() {
        for (t0, planned, arrival) in [(1.5, 5.0, 5.6), (1.5, 5.0, 4.6), (4.0, 5.0, 4.8)] {
            let mut m = TimeMap::identity();
            m.warp(t0, 0.3, planned, arrival).unwrap();
            let (phi, _, _) = m.eval(arrival);
            assert!(
                (phi - planned).abs() < 1e-14,
                "φ(T') − P = {}",
                phi - planned
            );
        }
    }

    #[test]
    fn the_map_joins_the_identity_smoothly_and_is_continuous_at_the_window_end() {
        let mut m = TimeMap::identity();
        let r1 = m.warp(1.0, 0.25, 5.0, 5.8).unwrap();
        let (phi, d1, d2) = m.eval(1.0);
        assert_eq!((phi, d1, d2), (1.0, 1.0, 0.0));
        let h = 1e-7;
        for t in [1.0 + 0.25, 1.1] {
            let (a, _, _) = m.eval(t - h);
            let (b, _, _) = m.eval(t + h);
            let (_, d, dd) = m.eval(t);
            assert!(((b - a) / (2.0 * h) - d).abs() < 1e-7, "φ' at {t}");
            let (_, da, _) = m.eval(t - h);
            let (_, db, _) = m.eval(t + h);
            assert!(((db - da) / (2.0 * h) - dd).abs() < 1e-6, "φ'' at {t}");
        }
        let (_, d, dd) = m.eval(2.0);
        assert!((d - r1).abs() < 1e-15 && dd == 0.0);
    }

    #[test]
    fn a_second_warp_composes_and_overlaps_are_refused() {
        let mut m = TimeMap::identity();
        m.warp(1.0, 0.25, 5.0, 5.5).unwrap();
        assert!(matches!(
            m.warp(1.1, 0.25, 5.0, 6.0),
            Err(WarpError::Overlap { .. })
        ));
        m.warp(1.5, 0.25, 5.0, 6.0).unwrap();
        let (phi, _, _) = m.eval(6.0);
        assert!((phi - 5.0).abs() < 1e-14);
        let (phi, d, _) = m.eval(1.5);
        let (phi_b, d_b, _) = match m.pieces[0] {
            Piece::Blend(s) => s.eval(1.5),
            Piece::Stop(_) => unreachable!(),
        };
        assert_eq!(
            (phi, d),
            (phi_b, d_b),
            "the second segment starts on the first"
        );
    }

    #[test]
    fn the_stop_depth_is_where_the_braking_reaches_the_floor() {
        let (e, _, _) = erlang(STOP_DEPTH);
        assert!(
            (e / FLOOR - 1.0).abs() < 1e-12,
            "E(X)/FLOOR = {}",
            e / FLOOR
        );
    }

    /// φ' and φ'' are the derivatives of φ, φ and φ' continuous everywhere (the floor's
    /// joins leave a jump of φ'' of k·FLOOR·r0 only), and φ reaches the planned arrival at
    /// the arrival the map reports.
    #[test]
    fn a_stop_is_a_consistent_increasing_map_that_arrives_where_it_says() {
        let mut m = TimeMap::identity();
        m.warp(0.5, 0.25, 5.0, 5.5).unwrap();
        let w = Profile::new(40.0, 250.0).window();
        let stop = m.stop(1.0, 40.0, 250.0, Some(1.0 + w + 0.3)).unwrap();
        let end = stop.window_end();
        let (h, mut prev) = (1e-6, m.eval(0.99).0);
        let mut t = 0.99;
        while t < end + 0.1 {
            let (phi, d1, d2) = m.eval(t);
            assert!(phi >= prev - 1e-15 && d1 > 0.0, "increasing at {t}");
            let (a, da, _) = m.eval(t - h);
            let (b, db, _) = m.eval(t + h);
            assert!(
                ((b - a) / (2.0 * h) - d1).abs() < 1e-7 * (1.0 + d1),
                "φ' at {t}"
            );
            let tol = 1e-4 * (1.0 + d2.abs()) + 2.0 * 250.0 * FLOOR;
            assert!(((db - da) / (2.0 * h) - d2).abs() < tol, "φ'' at {t}");
            prev = phi;
            t += 1.3e-3;
        }
        let (_, r, _) = m.eval(end + 0.01);
        let (_, r0, _) = m.eval(0.999);
        assert!((r - r0).abs() < 1e-15, "back to its rate: {r} vs {r0}");
        let arrival = m.arrival_for(5.0);
        assert!((m.eval(arrival).0 - 5.0).abs() < 1e-13);
        // it stood: the arrival is later by about the standing time and the windows,
        // less the planned time covered while braking and rising (3 r0/k each)
        let lost = arrival - 5.5;
        let (covered, ..) = Profile::new(40.0, 250.0).eval(w);
        let expect = 0.3 + 2.0 * (w - covered);
        assert!((lost - expect).abs() < 1e-6, "lost {lost} vs {expect}");
        assert!(
            w < 0.3 && covered < 3.0 / 40.0,
            "window {w}, covered {covered}"
        );
    }

    #[test]
    fn the_two_stage_profile_is_continuous_and_reaches_the_floor() {
        for (k, tail) in [(10.0, 250.0), (40.0, 250.0), (200.0, 250.0), (14.2, 100.0)] {
            let p = Profile::new(k, tail);
            let w = p.window();
            let (_, v, _) = p.eval(w);
            assert!((v / FLOOR - 1.0).abs() < 1e-9, "v(w) = {v} at k {k}");
            let h = 1e-7;
            let mut tau = 0.0;
            while tau < w {
                let (f, v, dv) = p.eval(tau);
                let (fa, va, _) = p.eval((tau - h).max(0.0));
                let (fb, vb, _) = p.eval(tau + h);
                let span = tau + h - (tau - h).max(0.0);
                assert!(((fb - fa) / span - v).abs() < 1e-7, "F' at {tau}");
                assert!(((vb - va) / span - dv).abs() < 1e-5 * k, "v' at {tau}");
                assert!(-dv / v <= tail * (1.0 + 1e-9), "rate {} > {tail}", -dv / v);
                assert!(f >= 0.0 && v > 0.0);
                tau += w / 997.0;
            }
            // the tail's deceleration stays below the first stage's peak 0.27 k
            let peak = (0..2000)
                .map(|i| -p.eval(w * i as f64 / 2000.0).2)
                .fold(0.0_f64, f64::max);
            assert!(peak <= 0.271 * k, "peak deceleration {peak} at k {k}");
        }
    }

    #[test]
    fn an_open_stop_stands_until_it_is_told_to_go() {
        let mut m = TimeMap::identity();
        let stop = m.stop(1.0, 50.0, 50.0, None).unwrap();
        assert_eq!(m.arrival_for(3.0), f64::INFINITY);
        assert_eq!(m.busy_until(), f64::INFINITY);
        let (_, r, _) = m.eval(100.0);
        assert!((r - FLOOR).abs() < 1e-20, "stands at the floor");
        assert!(matches!(
            m.warp(2.0, 0.25, 3.0, 4.0),
            Err(WarpError::Overlap { .. })
        ));
        // told early: the rise begins at once, deep, and ends a little over a window later
        let from = m.go(1.01).unwrap();
        // the rising window begins a little later than the rise's deep start
        assert!(from > 1.01, "{from}");
        assert!(m.arrival_for(3.0) > 1.01 + stop.window());
        assert!(matches!(m.go(3.0), Err(WarpError::NotStopped { .. })));
        assert!(m.arrival_for(3.0).is_finite());
    }

    #[test]
    fn bad_stops_are_refused_and_leave_the_map_unchanged() {
        let mut m = TimeMap::identity();
        for (k, resume) in [(0.0, None), (f64::NAN, None), (10.0, Some(1.0))] {
            assert!(matches!(
                m.stop(1.0, k, 250.0, resume),
                Err(WarpError::BadStop { .. })
            ));
        }
        assert!(m.is_identity());
    }

    #[test]
    fn an_arrival_before_the_window_ends_is_unreachable() {
        let mut m = TimeMap::identity();
        assert!(matches!(
            m.warp(4.9, 0.25, 5.0, 5.0),
            Err(WarpError::Unreachable { .. })
        ));
        assert!(m.is_identity());
    }
}
