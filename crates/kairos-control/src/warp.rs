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

use crate::TbgController;

/// Longest warp window [s]: the measured torque bump `≈ 1.5 |r − 1| |M q̇| / w` stays near
/// the unwarped torque rate for `w` of 0.2–0.5 s on the paper arm (`notes/retiming.md`);
/// a longer window only delays the re-timing's effect.
pub const WINDOW: f64 = 0.25;

/// Shortest warp window [s]: below it the bump grows past 3.7 N·m on the paper arm
/// (`w = 0.05 s`) and a re-timing is refused.
pub const MIN_WINDOW: f64 = 0.05;

/// The window ends this many cap distances `p / ((1 − β) a_max)` before the new arrival.
pub const CAP_GUARD: f64 = 1.5;

/// One piece of a [`TimeMap`]: from `t0` the rate blends from `r0` to `r1` over `w`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Segment {
    /// Start of the blend, absolute [s].
    pub t0: f64,
    /// `φ(t0)`, planned time [s].
    pub phi0: f64,
    /// `φ'(t0)`.
    pub r0: f64,
    /// `φ'` after the window.
    pub r1: f64,
    /// Window length [s].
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

    /// End of the blend [s].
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
        /// Requested start [s].
        t0: f64,
        /// End of the previous window [s].
        busy: f64,
    },
    /// No positive rate reaches the planned arrival at the new one with this window.
    #[error(
        "no increasing time map reaches the planned arrival at {arrival} s from t = {t0} s with a {w} s window"
    )]
    Unreachable {
        /// Start [s].
        t0: f64,
        /// Requested new arrival [s].
        arrival: f64,
        /// Window [s].
        w: f64,
    },
}

/// A time map `φ`: actual absolute time → the planned absolute time of one motion.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct TimeMap {
    segments: Vec<Segment>,
}

impl TimeMap {
    /// The identity (the motion runs as planned).
    pub fn identity() -> Self {
        Self::default()
    }

    /// Whether no warp was applied.
    pub fn is_identity(&self) -> bool {
        self.segments.is_empty()
    }

    /// The segments, in time order.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// `(φ(t), φ'(t), φ''(t))`.
    #[inline]
    pub fn eval(&self, t: f64) -> (f64, f64, f64) {
        match self.segments.iter().rposition(|s| s.t0 <= t) {
            Some(k) => self.segments[k].eval(t),
            None => (t, 1.0, 0.0),
        }
    }

    /// End of the last window (−∞ for the identity) [s].
    pub fn busy_until(&self) -> f64 {
        self.segments
            .last()
            .map_or(f64::NEG_INFINITY, Segment::window_end)
    }

    /// The rate `r1` that carries the planned arrival `planned` to `arrival`, blending from
    /// `t0` over `w`; the map itself is unchanged.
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
    pub fn warp(&mut self, t0: f64, w: f64, planned: f64, arrival: f64) -> Result<f64, WarpError> {
        let r1 = self.rate_for(t0, w, planned, arrival)?;
        let (phi0, r0, _) = self.eval(t0);
        self.segments.push(Segment {
            t0,
            phi0,
            r0,
            r1,
            w,
        });
        Ok(r1)
    }

    /// The largest rate `φ'` from `t` on (σ is monotone: the larger end of each blend).
    pub fn max_rate_from(&self, t: f64) -> f64 {
        let (_, now, _) = self.eval(t);
        self.segments
            .iter()
            .filter(|s| s.window_end() > t)
            .fold(now, |m, s| m.max(s.r0).max(s.r1))
    }
}

/// Distance before its arrival at which a TBG motion's rate reaches its cap,
/// `p / ((1 − β) a_max)` [s] (asymptotically; warped or not).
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
        let (phi_b, d_b, _) = m.segments[0].eval(1.5);
        assert_eq!(
            (phi, d),
            (phi_b, d_b),
            "the second segment starts on the first"
        );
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
