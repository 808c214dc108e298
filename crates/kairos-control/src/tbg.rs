//! The time-base generator (Eq. 16–18) and the virtual time it induces (Eq. 14, 15, 19).
//!
//! `ξ(0) = 1`, `ξ̇ = −γ (ξ (1 − ξ))^β`, reaching `ξ = 0` exactly at `t_f` with
//! `γ = Γ(1−β)² / (t_f Γ(2−2β)) = B(1−β, 1−β) / t_f`. The ODE is never integrated (ξ = 1 is
//! an equilibrium of it): `ξ(t) = I⁻¹(1 − t/t_f; 1−β, 1−β)`, with `sin²` closed forms at
//! `β = ½`. Both `ξ` and `1 − ξ` are computed directly so that neither cancels near an end.

use crate::ControlError;
use crate::betainc::{beta as beta_fn, inv_reg_inc_beta_sym};
use std::f64::consts::FRAC_PI_2;

/// Default bound on the time-scale rate `a(t)` [1/s].
///
/// Measured on the paper's case 3 (`RK4`, `dt = 1 ms`): a cap of 200 /s keeps the arrival
/// error at the round-off level in both couplings, while `a·dt = 0.2` keeps the sampled
/// (zero-order-hold) loop far inside its stability region. See the table in docs/method.md.
pub const DEFAULT_A_MAX: f64 = 200.0;

/// A time-base generator for one motion of duration `t_f`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Tbg {
    beta: f64,
    t_f: f64,
    gamma: f64,
}

/// The generator at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TbgPoint {
    /// `ξ(t)`, from 1 at `t = 0` to 0 at `t_f`.
    pub xi: f64,
    /// `1 − ξ(t)`, computed without cancellation.
    pub one_minus_xi: f64,
    /// `ξ̇(t)` [1/s].
    pub xi_dot: f64,
}

impl Tbg {
    /// A generator with exponent `β ∈ (0, 1)` reaching zero at `t_f > 0` \[s\].
    ///
    /// # Errors
    /// [`ControlError::Parameter`] when `beta` does not lie in `(0, 1)` or `t_f` is not positive
    /// and finite.
    pub fn new(beta: f64, t_f: f64) -> Result<Self, ControlError> {
        if !(beta > 0.0 && beta < 1.0) {
            return Err(ControlError::Parameter {
                field: "beta",
                value: beta,
                reason: "must lie in (0, 1)",
            });
        }
        if !(t_f > 0.0 && t_f.is_finite()) {
            return Err(ControlError::Parameter {
                field: "t_f",
                value: t_f,
                reason: "must be positive and finite",
            });
        }
        Ok(Self {
            beta,
            t_f,
            gamma: Self::gamma_for(beta, t_f),
        })
    }

    /// Eq. 18: `γ = Γ(1−β)² / (t_f Γ(2−2β))`.
    pub fn gamma_for(beta: f64, t_f: f64) -> f64 {
        if beta == 0.5 {
            std::f64::consts::PI / t_f
        } else {
            beta_fn(1.0 - beta, 1.0 - beta) / t_f
        }
    }

    /// The exponent `β`.
    pub fn beta(&self) -> f64 {
        self.beta
    }

    /// The arrival time `t_f` \[s\].
    pub fn t_f(&self) -> f64 {
        self.t_f
    }

    /// The rate constant `γ` [1/s].
    pub fn gamma(&self) -> f64 {
        self.gamma
    }

    /// `ξ`, `1 − ξ` and `ξ̇` at time `t` from the motion's start; clamped to the end
    /// values outside `[0, t_f]`.
    #[inline]
    pub fn eval(&self, t: f64) -> TbgPoint {
        if t <= 0.0 {
            return TbgPoint {
                xi: 1.0,
                one_minus_xi: 0.0,
                xi_dot: 0.0,
            };
        }
        if t >= self.t_f {
            return TbgPoint {
                xi: 0.0,
                one_minus_xi: 1.0,
                xi_dot: 0.0,
            };
        }
        let u = t / self.t_f;
        let rest = (self.t_f - t) / self.t_f;
        let (xi, eta) = if self.beta == 0.5 {
            let c = (FRAC_PI_2 * rest).sin();
            let s = (FRAC_PI_2 * u).sin();
            (c * c, s * s)
        } else {
            let a = 1.0 - self.beta;
            if u <= 0.5 {
                let eta = inv_reg_inc_beta_sym(u, a);
                (1.0 - eta, eta)
            } else {
                let xi = inv_reg_inc_beta_sym(rest, a);
                (xi, 1.0 - xi)
            }
        };
        let prod = xi * eta;
        let xi_dot = -self.gamma
            * if self.beta == 0.5 {
                prod.sqrt()
            } else {
                prod.powf(self.beta)
            };
        TbgPoint {
            xi,
            one_minus_xi: eta,
            xi_dot,
        }
    }
}

/// The virtual time of one motion: `ds/dt = a(t) = −p ξ̇/ξ`, `s = −p ln ξ`, with `a`
/// bounded by `a_max` near `t_f` (EQUATIONS.md §5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct TimeScale {
    tbg: Tbg,
    p: f64,
    a_max: f64,
}

/// The time scaling at one instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Warp {
    /// The generator.
    pub tbg: TbgPoint,
    /// Virtual time `s = −p ln ξ` (infinite from `t_f` on).
    pub s: f64,
    /// Rate `a = ds/dt` as applied, i.e. `min(a(t), a_max)` [1/s].
    pub a: f64,
    /// `ȧ/a` as applied [1/s]: zero where `a` is capped (it is constant there), and zero at
    /// `t = 0`, the limit of `(ȧ/a) q̇` for a motion that starts at rest.
    pub adot_over_a: f64,
    /// Whether `a` is at its cap (always from `t_f` on).
    pub capped: bool,
}

impl TimeScale {
    /// Virtual time with gain `p > 0` and cap `a_max > 0` [1/s].
    ///
    /// # Errors
    /// [`ControlError::Parameter`] when `p` or `a_max` is not positive and finite.
    pub fn new(tbg: Tbg, p: f64, a_max: f64) -> Result<Self, ControlError> {
        if !(p > 0.0 && p.is_finite()) {
            return Err(ControlError::Parameter {
                field: "p",
                value: p,
                reason: "must be positive and finite",
            });
        }
        if !(a_max > 0.0 && a_max.is_finite()) {
            return Err(ControlError::Parameter {
                field: "a_max",
                value: a_max,
                reason: "must be positive and finite",
            });
        }
        Ok(Self { tbg, p, a_max })
    }

    /// The generator.
    pub fn tbg(&self) -> &Tbg {
        &self.tbg
    }

    /// The gain `p`.
    pub fn p(&self) -> f64 {
        self.p
    }

    /// The cap on `a` [1/s].
    pub fn a_max(&self) -> f64 {
        self.a_max
    }

    /// The scaling at time `t` from the motion's start.
    ///
    /// `a = p γ ξ^(β−1) (1−ξ)^β` and `ȧ/a = γ [(1−β) ξ^(β−1) (1−ξ)^β + β ξ^β (1−ξ)^(β−1)]`.
    #[inline]
    pub fn eval(&self, t: f64) -> Warp {
        let point = self.tbg.eval(t);
        let beta = self.tbg.beta;
        let gamma = self.tbg.gamma;
        let (xi, eta) = (point.xi, point.one_minus_xi);
        let s = -self.p * xi.ln();
        if t <= 0.0 {
            return Warp {
                tbg: point,
                s: 0.0,
                a: 0.0,
                adot_over_a: 0.0,
                capped: false,
            };
        }
        if xi <= 0.0 {
            return Warp {
                tbg: point,
                s: f64::INFINITY,
                a: self.a_max,
                adot_over_a: 0.0,
                capped: true,
            };
        }
        // For β = ½ every power is a square root (the common case: 4× cheaper than powf).
        let pow = |x: f64, e: f64| if beta == 0.5 { x.sqrt() } else { x.powf(e) };
        let (eta_b, xi_b) = (pow(eta, beta), pow(xi, beta));
        let (eta_c, xi_c) = (pow(eta, 1.0 - beta), pow(xi, 1.0 - beta));
        let a = self.p * gamma * eta_b / xi_c;
        if a >= self.a_max {
            return Warp {
                tbg: point,
                s,
                a: self.a_max,
                adot_over_a: 0.0,
                capped: true,
            };
        }
        let adot_over_a = gamma * ((1.0 - beta) * eta_b / xi_c + beta * xi_b / eta_c);
        Warp {
            tbg: point,
            s,
            a,
            adot_over_a,
            capped: false,
        }
    }

    /// The scaling of a warped motion (`crate::warp`): at planned local time `t`, with the
    /// warp's rate `φ' > 0` and `φ''`, `a = a_old(t) φ'` and
    /// `ȧ/a = (ȧ/a)_old(t) φ' + φ''/φ'`, the cap applied to the warped `a` (`ȧ/a = 0`
    /// while capped, as unwarped).
    #[inline]
    pub fn eval_warped(&self, t: f64, rate: f64, accel: f64) -> Warp {
        let unwarped = TimeScale {
            a_max: f64::INFINITY,
            ..*self
        }
        .eval(t);
        if t <= 0.0 || unwarped.tbg.xi <= 0.0 {
            return self.eval(t);
        }
        let a = unwarped.a * rate;
        if a >= self.a_max {
            return Warp {
                a: self.a_max,
                adot_over_a: 0.0,
                capped: true,
                ..unwarped
            };
        }
        Warp {
            a,
            adot_over_a: unwarped.adot_over_a * rate + accel / rate,
            ..unwarped
        }
    }
}
