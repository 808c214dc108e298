//! The incomplete beta function and the inverse of its symmetric case.
//!
//! The time-base generator needs `I_x(a, a)`, the regularized incomplete beta function
//! with equal parameters, and its inverse, for `a = 1 − β` with `β ∈ (0, 1)`. This module
//! provides:
//!
//! * [`beta`]: the complete beta function `B(a, b) = Γ(a) Γ(b) / Γ(a + b)`;
//! * [`reg_inc_beta`]: `I_x(a, b) = B(a, b)⁻¹ ∫₀ˣ t^(a−1) (1 − t)^(b−1) dt`, by the
//!   continued fraction of Numerical Recipes (`betacf`, evaluated with Lentz's method);
//! * [`inv_reg_inc_beta_sym`]: the `x ∈ [0, ½]` with `I_x(a, a) = y` for `y ∈ [0, ½]`.
//!
//! The inverse is restricted to the lower half on purpose: by symmetry
//! `I_x(a, a) = 1 − I_{1−x}(a, a)`, so the caller gets the upper half as `1 − x`, and
//! solving only for the half that touches zero lets the result keep full *relative*
//! precision when `x` is tiny (`x ≈ (y · a · B(a, a))^(1/a)`, far below `1e-16` for small
//! `y`). It is a Newton iteration kept inside a proven bracket: on `ln x` against
//! `ln(I_x(a, a) / y)` for `x ≤ ¼`, with the ratio formed in linear space so that nothing
//! loses precision to the size of `ln y`, and on `x` against `(½ − y) − (½ − I_x(a, a))`
//! above, so that `y` close to `½` keeps its precision too. There, `I_x(a, a)` comes from
//! its power series about `0` and about `½`, which are more accurate than the continued
//! fraction (and an independent check on it in the tests).
//!
//! Pure functions of their arguments: no allocation, no global state, no panics. Invalid
//! arguments give `f64::NAN`; each function documents its domain.

use std::f64::consts::LN_2;

/// `ln √(2π)`.
const LN_SQRT_2PI: f64 = 0.918_938_533_204_672_8;

/// Cap on the continued-fraction terms in [`betacf`]. Convergence takes about
/// `O(√max(a, b))` terms away from the switch point; this bounds the work for huge
/// parameters, where the result is then less accurate but still finite.
const CF_MAX_ITER: usize = 10_000;

/// Cap on the Newton/bisection steps of [`inv_reg_inc_beta_sym`]. From the initial guess
/// Newton needs a handful; the cap only guards against pathological input.
const INV_MAX_ITER: usize = 200;

/// Newton steps smaller than this, relative to `x`, end the iteration: convergence is
/// quadratic, so the remaining error after such a step is of order its square, far below
/// `f64` resolution.
const INV_STEP_TOL: f64 = 1e-9;

/// Factors below this (subnormal) have lost precision: products involving them are done
/// in log space instead.
const SAFE_MIN: f64 = f64::MIN_POSITIVE;

/// Regularized incomplete beta function `I_x(a, b)`.
///
/// Domain: `a > 0`, `b > 0` (finite), `x ∈ [0, 1]`; anything else, NaN included, gives
/// `f64::NAN`. `I_0 = 0` and `I_1 = 1` exactly.
///
/// Method: the continued fraction of Numerical Recipes (`betacf`, Lentz's method) for
/// `x < (a + 1) / (a + b + 2)`, and `1 − I_{1−x}(b, a)` otherwise. The prefactor
/// `x^a (1 − x)^b / (a B(a, b))` is formed directly when that is safe and via logarithms
/// (`lgamma`) otherwise, so it neither overflows nor underflows early.
///
/// Accuracy: relative error below about `3e-15` for moderate parameters (`a, b ≲ 20`)
/// while `x^a` and `(1 − x)^b` are normal numbers. When one of them underflows (results
/// near `1e-300` and below), the prefactor comes from logarithms and the relative error is
/// about `1e-16 · |ln I_x|`, at most about `1e-13`. When the result comes from the
/// `1 − I_{1−x}(b, a)` branch, the error is relative to `1` rather than to the result, so
/// a small result there (possible when `b ≪ a`) has a larger relative error. For large
/// parameters the relative error grows roughly like `1e-16 · max(a, b)`.
#[must_use]
pub fn reg_inc_beta(x: f64, a: f64, b: f64) -> f64 {
    if !valid_param(a) || !valid_param(b) || !(0.0..=1.0).contains(&x) {
        return f64::NAN;
    }
    if x == 0.0 {
        return 0.0;
    }
    if x == 1.0 {
        return 1.0;
    }
    // x^a (1 − x)^b / B(a, b) is the same for I_x(a, b) and I_{1−x}(b, a).
    let front = prefactor(x, a, b);
    if x < (a + 1.0) / (a + b + 2.0) {
        (front * betacf(x, a, b) / a).clamp(0.0, 1.0)
    } else {
        (1.0 - front * betacf(1.0 - x, b, a) / b).clamp(0.0, 1.0)
    }
}

/// Complete beta function `B(a, b) = Γ(a) Γ(b) / Γ(a + b)`.
///
/// Domain: `a > 0`, `b > 0` (finite); anything else, NaN included, gives `f64::NAN`.
/// The result overflows to `+∞` only when `B(a, b)` itself exceeds `f64::MAX` (a
/// parameter below about `1e-308`) and underflows to `0` only when it is below the
/// smallest `f64`.
///
/// Accuracy: relative error below about `2e-15` for `a, b < 10` (reduced to `(0, 1]` by
/// `B(a, b + 1) = B(a, b) · b / (a + b)`, then `ln Γ(1 + z)` near `z = 0`, which keeps
/// full relative precision even for tiny parameters); for larger parameters, from
/// Stirling's series, it grows roughly like `1e-16 · |ln B(a, b)|`. Results in the
/// subnormal range (below about `2.2e-308`) have correspondingly fewer significant bits.
#[must_use]
pub fn beta(a: f64, b: f64) -> f64 {
    if !valid_param(a) || !valid_param(b) {
        return f64::NAN;
    }
    let (p, q) = if a <= b { (a, b) } else { (b, a) };
    if q < STIRLING_FROM {
        small_beta(p, q)
    } else {
        ln_beta(p, q).exp()
    }
}

/// Inverse of the symmetric regularized incomplete beta function, lower half.
///
/// For `a > 0` (finite) and `y ∈ [0, ½]`, returns the `x ∈ [0, ½]` with `I_x(a, a) = y`.
/// `y = 0` gives `0` and `y = ½` gives `½` exactly. The upper half follows from symmetry:
/// the `x` with `I_x(a, a) = 1 − y` is `1 − inv_reg_inc_beta_sym(y, a)`. Invalid input
/// (`a ≤ 0`, `a` not finite, `y` outside `[0, ½]`, NaN) gives `f64::NAN`; callers are
/// expected to validate first.
///
/// Accuracy: relative error in `x` below `1e-13` for `a ∈ [0.01, 5]` and every `y` whose
/// result is a normal `f64`, down to `y = 1e-300`; typically a few `1e-16 / a`, and
/// about `1e-15` for `a ≥ 0.3`. The `1/a` is the conditioning of the problem, not of the
/// method: `x ∝ y^(1/a)` near zero, so one unit in the last place of `I_x(a, a)` (or of
/// `y` itself) is `1/a` units in `x`. The result underflows when the true `x` is below
/// `f64::MIN_POSITIVE` (≈ `2.2e-308`), which for small `a` happens already for moderate
/// `y` (for `a = 0.01`, for `y` below about `4e-4`): it is then the subnormal or zero
/// value of the small-`x` asymptotic `(y · a · B(a, a))^(1/a)`. For `a > 6` the residual
/// comes from the continued fraction and the accuracy is a few `1e-15`.
///
/// Cost: typically 1–4 Newton steps, each one short series (or continued-fraction)
/// evaluation; the step count is capped, so the function always terminates.
#[must_use]
pub fn inv_reg_inc_beta_sym(y: f64, a: f64) -> f64 {
    if !valid_param(a) || !(0.0..=0.5).contains(&y) {
        return f64::NAN;
    }
    if y == 0.0 {
        return 0.0;
    }
    if y == 0.5 {
        return 0.5;
    }
    let p = SymInverse::new(y, a);
    // Small-x asymptotic: I_x(a, a) = x^a / (a B(a, a)) · (1 + O(x)).
    let x0 = ((p.ln_y + p.ln_c) / a).exp();
    if x0 < f64::MIN_POSITIVE {
        // The O(x) correction is far below rounding here; the result is subnormal or 0.
        return x0;
    }

    // Bracket. On [0, ½], (1 − t)^(a−1) lies between 1 and 2^(1−a), so I_x(a, a) lies
    // between x^a / (aB) and 2^(1−a) x^a / (aB): the root is within a factor
    // 2^(|1−a|/a) of x0, on the low side for a < 1 and on the high side for a > 1.
    // The small margins absorb the rounding of x0.
    let spread = (-(1.0 - a).abs() / a).exp2();
    let (mut lo, mut hi) = if a < 1.0 {
        (x0 * spread * (1.0 - 1e-12), x0 * (1.0 + 1e-12))
    } else {
        (x0 * (1.0 - 1e-12), x0 / spread * (1.0 + 1e-12))
    };
    lo = lo.clamp(0.0, 0.5);
    hi = hi.clamp(0.0, 0.5);
    if lo >= hi || lo.is_nan() || hi.is_nan() {
        lo = 0.0;
        hi = 0.5;
    }

    // Start from the small-x asymptotic, or, when that lands in the upper region, from the
    // linearisation about ½: ½ − I_x(a, a) ≈ f(½) · (½ − x).
    let mut x = if x0 > CENTRAL_FROM {
        0.5 - p.w / p.central_scale
    } else {
        x0
    };
    x = if x.is_nan() {
        0.5 * (lo + hi)
    } else {
        x.clamp(lo, hi)
    };
    for _ in 0..INV_MAX_ITER {
        let Some(step) = p.newton(x) else {
            return x; // Exact root.
        };
        if step.above {
            hi = x;
        } else {
            lo = x;
        }
        if step.rel_size <= INV_STEP_TOL {
            return step.proposal.clamp(0.0, 0.5);
        }
        x = if step.proposal > lo && step.proposal < hi {
            step.proposal
        } else if lo > 0.0 && hi > 4.0 * lo {
            lo.sqrt() * hi.sqrt()
        } else {
            0.5 * (lo + hi)
        };
        if hi - lo <= f64::EPSILON * hi {
            return x;
        }
    }
    x
}

/// Up to this `a`, [`inv_reg_inc_beta_sym`] evaluates `I_x(a, a)` by the two power series
/// of [`SymInverse`]; above it their terms start to cancel and the continued fraction is
/// used instead.
const SERIES_MAX_A: f64 = 6.0;

/// From this `x` on, [`inv_reg_inc_beta_sym`] works with `½ − I_x(a, a)` from the series
/// about `x = ½` instead of `I_x(a, a)` from the series about 0; both then converge at
/// least like `4^(−n)`.
const CENTRAL_FROM: f64 = 0.25;

/// The problem `I_x(a, a) = y` with everything that does not depend on `x`.
struct SymInverse {
    a: f64,
    /// `ln y`.
    ln_y: f64,
    /// `ln c` with `c = a · B(a, a)`.
    ln_c: f64,
    /// `y`.
    y: f64,
    /// `c = a · B(a, a)` (0 when it underflows, for huge `a`).
    c: f64,
    /// `c · y`.
    cy: f64,
    /// `½ − y`.
    w: f64,
    /// `a / c = 1 / B(a, a)`.
    inv_b: f64,
    /// `f(½) = 4^(1−a) / B(a, a)`, the density at the centre.
    central_scale: f64,
    /// Whether the series are used (`a ≤ SERIES_MAX_A`).
    series: bool,
}

/// One Newton step of [`SymInverse`].
struct NewtonStep {
    /// Whether `I_x(a, a) > y` at the current point.
    above: bool,
    /// The Newton iterate.
    proposal: f64,
    /// Size of the step relative to the current point.
    rel_size: f64,
}

impl SymInverse {
    fn new(y: f64, a: f64) -> Self {
        let ln_c = ln_a_beta_sym(a);
        let c = ln_c.exp();
        let series = a <= SERIES_MAX_A;
        // c and 4^(1−a) neither overflow nor underflow for a ≤ SERIES_MAX_A; the product
        // form is the more accurate one, and the scale enters the residual there.
        let (inv_b, central_scale) = if series {
            (a / c, a / c * (2.0 - 2.0 * a).exp2())
        } else {
            (
                (a.ln() - ln_c).exp(),
                (a.ln() - ln_c + (2.0 - 2.0 * a) * LN_2).exp(),
            )
        };
        SymInverse {
            a,
            ln_y: y.ln(),
            ln_c,
            y,
            c,
            cy: c * y,
            w: 0.5 - y,
            inv_b,
            central_scale,
            series,
        }
    }

    /// `I_x(a, a) / y = x^a m / (c y)` in linear space, or `None` if some factor is
    /// subnormal or the ratio is out of range (then the caller works with logarithms, which
    /// cost accuracy in proportion to `|ln x^a|`). Falls back to `(x^(a/2) / c)(x^(a/2) / y)`
    /// when `x^a` or `c y` underflows but their ratio does not.
    fn ratio(&self, x: f64, m: f64) -> Option<f64> {
        if m < SAFE_MIN {
            return None;
        }
        let x_pow_a = x.powf(self.a);
        if x_pow_a >= SAFE_MIN && self.cy >= SAFE_MIN {
            let q = x_pow_a / self.cy * m;
            return q.is_normal().then_some(q);
        }
        let half = x.powf(0.5 * self.a);
        let q = half / self.c * (half / self.y) * m;
        (half >= SAFE_MIN && self.c >= SAFE_MIN && q.is_normal()).then_some(q)
    }

    /// The Newton step at `x ∈ (0, ½]`, or `None` if `x` is an exact root.
    fn newton(&self, x: f64) -> Option<NewtonStep> {
        let a = self.a;
        if self.series && x > CENTRAL_FROM {
            // g = I_x − y = (½ − y) − (½ − I_x), in x; g' = f(x).
            let d = 0.5 - x; // Exact for x ∈ [¼, ½].
            let g = self.w - self.central_scale * d * central_series(d, a);
            if g == 0.0 {
                return None;
            }
            let density = self.inv_b * (x * (1.0 - x)).powf(a - 1.0);
            let dx = -g / density;
            return Some(NewtonStep {
                above: g > 0.0,
                proposal: x + dx,
                rel_size: (dx / x).abs(),
            });
        }
        // I_x = x^a · m / c with m = S(x) (series) or (1 − x)^a · betacf (continued
        // fraction). r = ln(I_x / y), in ln x; dr/d(ln x) = x f(x) / I_x = a (1 − x)^(a−1) / m.
        let ln_1mx = (-x).ln_1p();
        let (m, ln_m, slope) = if self.series {
            let m = lower_series(x, a);
            (m, m.ln(), a * ((a - 1.0) * ln_1mx).exp() / m)
        } else {
            let cf = betacf(x, a, a);
            let m = (a * ln_1mx).exp() * cf;
            (m, a * ln_1mx + cf.ln(), a / ((1.0 - x) * cf))
        };
        let r = self
            .ratio(x, m)
            .map_or_else(|| a * x.ln() + ln_m - self.ln_c - self.ln_y, f64::ln);
        if r == 0.0 {
            return None;
        }
        let step = -r / slope;
        Some(NewtonStep {
            above: r > 0.0,
            proposal: x * step.exp(),
            rel_size: step.abs(),
        })
    }
}

/// `S(x) = Σₙ (1 − a)ₙ / n! · a / (a + n) · xⁿ`, so that `I_x(a, a) = x^a S(x) / (a B(a, a))`
/// (the hypergeometric series `₂F₁(a, 1 − a; a + 1; x)`). For `x ≤ ¼` and `a ≤ 6`: all
/// terms after the first have one sign when `a < 1`, and the cancellation is bounded by
/// `(5/4)^(a−1)` otherwise.
fn lower_series(x: f64, a: f64) -> f64 {
    let mut t = 1.0;
    let mut sum = 1.0;
    for n in 1..SERIES_MAX_TERMS {
        let n = n as f64;
        t *= (n - a) / n * x;
        let term = t * a / (a + n);
        sum += term;
        if n > a && term.abs() <= 0.5 * f64::EPSILON * sum.abs() {
            break;
        }
    }
    sum
}

/// `T(d) = Σₙ (1 − a)ₙ / n! · (4d²)ⁿ / (2n + 1)`, so that
/// `½ − I_{½−d}(a, a) = 4^(1−a) d T(d) / B(a, a)` (integrate the density
/// `(¼ − s²)^(a−1) / B` from `½ − d` to `½`). For `d ≤ ¼` the ratio of terms is at most ¼.
fn central_series(d: f64, a: f64) -> f64 {
    let z = 4.0 * d * d;
    let mut t = 1.0;
    let mut sum = 1.0;
    for n in 1..SERIES_MAX_TERMS {
        let n = n as f64;
        t *= (n - a) / n * z;
        let term = t / (2.0 * n + 1.0);
        sum += term;
        if n > a && term.abs() <= 0.5 * f64::EPSILON * sum.abs() {
            break;
        }
    }
    sum
}

/// Cap on the terms of [`lower_series`] and [`central_series`]; with a ratio of at most
/// ¼ past `n = a ≤ 6`, about 35 are ever needed.
const SERIES_MAX_TERMS: usize = 200;

/// `true` for a finite, strictly positive parameter (false for NaN).
fn valid_param(a: f64) -> bool {
    a > 0.0 && a.is_finite()
}

/// From this parameter on, [`beta`] and [`ln_beta`] use Stirling's series; below it,
/// [`small_beta`].
const STIRLING_FROM: f64 = 10.0;

/// Continued fraction of `I_x(a, b)` (Numerical Recipes `betacf`, modified Lentz):
/// `I_x(a, b) = x^a (1 − x)^b / (a B(a, b)) · betacf(x, a, b)`. Converges fast for
/// `x < (a + 1) / (a + b + 2)`; `x ∈ (0, 1)`.
fn betacf(x: f64, a: f64, b: f64) -> f64 {
    const FPMIN: f64 = f64::MIN_POSITIVE / f64::EPSILON;
    let guard = |v: f64| if v.abs() < FPMIN { FPMIN } else { v };
    let qab = a + b;
    let qap = a + 1.0;
    let qam = a - 1.0;
    let mut c = 1.0;
    let mut d = 1.0 / guard(1.0 - qab * x / qap);
    let mut h = d;
    for m in 1..=CF_MAX_ITER {
        let m = m as f64;
        let m2 = 2.0 * m;
        // Even step.
        let aa = m * (b - m) * x / ((qam + m2) * (a + m2));
        d = 1.0 / guard(1.0 + aa * d);
        c = guard(1.0 + aa / c);
        h *= d * c;
        // Odd step.
        let aa = -(a + m) * (qab + m) * x / ((a + m2) * (qap + m2));
        d = 1.0 / guard(1.0 + aa * d);
        c = guard(1.0 + aa / c);
        let del = d * c;
        h *= del;
        if (del - 1.0).abs() <= f64::EPSILON {
            break;
        }
    }
    h
}

/// `x^a (1 − x)^b / B(a, b)` for `x ∈ (0, 1)`: as a plain product when no factor is
/// subnormal, else as the square of the half-power product (`x^a` underflows long before
/// the prefactor does when `B(a, b)` is tiny), else via logarithms.
fn prefactor(x: f64, a: f64, b: f64) -> f64 {
    // The smaller of x and 1 − x is exact (Sterbenz for x ≥ ½); the other factor is formed
    // from it with ln_1p. (t, its exponent, exponent of 1 − t.)
    let (t, pt, pc) = if x <= 0.5 { (x, a, b) } else { (1.0 - x, b, a) };
    let ln_1mt = (-t).ln_1p();
    let complete = beta(a, b);
    if complete.is_normal() && complete.is_finite() {
        let small_part = t.powf(pt);
        let large_part = (pc * ln_1mt).exp();
        let direct = small_part * large_part / complete;
        if small_part >= SAFE_MIN && large_part >= SAFE_MIN && direct.is_normal() {
            return direct;
        }
        let half = t.powf(0.5 * pt) * (0.5 * pc * ln_1mt).exp();
        let squared = half / complete * half;
        if half >= SAFE_MIN && squared.is_normal() {
            return squared;
        }
    }
    (pt * t.ln() + pc * ln_1mt - ln_beta(a, b)).exp()
}

/// `ln B(a, b)` for valid parameters, without overflow.
fn ln_beta(a: f64, b: f64) -> f64 {
    let (p, q) = if a <= b { (a, b) } else { (b, a) };
    if q < STIRLING_FROM {
        let v = small_beta(p, q);
        // B(p, q) = 1/p + O(1) overflows only for subnormal p.
        if v.is_finite() { v.ln() } else { -p.ln() }
    } else if p < STIRLING_FROM {
        // ln Γ(q) − ln Γ(p + q) from Stirling's series, q ≥ 10.
        libm::lgamma(p) - (q - 0.5) * (p / q).ln_1p() - p * (p + q).ln() + p + stirling_tail(q)
            - stirling_tail(p + q)
    } else {
        let s = p + q;
        LN_SQRT_2PI + (p - 0.5) * (p / s).ln() - (q - 0.5) * (p / q).ln_1p() - 0.5 * s.ln()
            + stirling_tail(p)
            + stirling_tail(q)
            - stirling_tail(s)
    }
}

/// `B(p, q)` for `0 < p, q < 10`: the recurrence `B(p, q) = B(p, q − 1) · (q − 1) /
/// (p + q − 1)` (and the same in `p`, each step exact in its argument) brings both into
/// `(0, 1]`, where `B(p, q) = (1/p + 1/q) · Γ(1 + p) Γ(1 + q) / Γ(1 + p + q)` with all
/// three `ln Γ` small and accurate.
fn small_beta(mut p: f64, mut q: f64) -> f64 {
    let mut factor = 1.0;
    while q > 1.0 {
        q -= 1.0;
        factor *= q / (p + q);
    }
    while p > 1.0 {
        p -= 1.0;
        factor *= p / (p + q);
    }
    let s = p + q;
    let s_lo = p.min(q) - (s - p.max(q)); // Fast2Sum: p + q = s + s_lo exactly.
    let ln_ratio = ln_gamma_1p(p, 0.0) + ln_gamma_1p(q, 0.0) - ln_gamma_1p(s, s_lo);
    factor * (1.0 / p + 1.0 / q) * ln_ratio.exp()
}

/// `ln(a · B(a, a)) = ln 2 + 2 ln Γ(1 + a) − ln Γ(1 + 2a)`, accurate in relative terms to
/// the constant itself (its error, divided by `a`, is the floor of the inverse's accuracy).
/// Large `a` goes through Stirling's series, which avoids the large cancelling `ln Γ`s.
fn ln_a_beta_sym(a: f64) -> f64 {
    if a < STIRLING_FROM {
        LN_2 + 2.0 * ln_gamma_1p(a, 0.0) - ln_gamma_1p(2.0 * a, 0.0)
    } else {
        a.ln() + ln_beta(a, a)
    }
}

/// `ln Γ(1 + z)` for `z = z_hi + z_lo ≥ 0`, correcting for the rounding of `1 + z` to
/// first order (`ψ(t) · (1 + z − t)`, with `t` the rounded sum), so that for small `z`
/// the result keeps the full relative precision `lgamma` has near 1 and 2.
fn ln_gamma_1p(z_hi: f64, z_lo: f64) -> f64 {
    let t = 1.0 + z_hi;
    // t − 1 is exact for 1 ≤ t < 2^53, so this is the rounding error of 1 + z.
    let err = (z_hi - (t - 1.0)) + z_lo;
    libm::lgamma(t) + digamma(t) * err
}

/// Digamma `ψ(z)` for `z ≥ 1`, to about `1e-9` relative: only used to scale rounding
/// errors of order `1e-16`.
fn digamma(mut z: f64) -> f64 {
    let mut acc = 0.0;
    while z < 6.0 {
        acc -= 1.0 / z;
        z += 1.0;
    }
    let r = 1.0 / (z * z);
    acc + z.ln() - 0.5 / z - r * (1.0 / 12.0 - r * (1.0 / 120.0 - r / 252.0))
}

/// Stirling remainder `ω(z) = ln Γ(z) − ((z − ½) ln z − z + ln √(2π))` for `z ≥ 10`,
/// to below `1e-16` absolute.
fn stirling_tail(z: f64) -> f64 {
    let r = 1.0 / (z * z);
    let poly = 1.0 / 12.0
        - r * (1.0 / 360.0
            - r * (1.0 / 1260.0
                - r * (1.0 / 1680.0 - r * (1.0 / 1188.0 - r * (691.0 / 360_360.0 - r / 156.0)))));
    poly / z
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    fn rel_err(got: f64, want: f64) -> f64 {
        if want == 0.0 {
            got.abs()
        } else {
            ((got - want) / want).abs()
        }
    }

    /// `n` points log-spaced from `lo` to `hi` inclusive.
    fn log_space(lo: f64, hi: f64, n: usize) -> Vec<f64> {
        let (l0, l1) = (lo.ln(), hi.ln());
        (0..n)
            .map(|i| (l0 + (l1 - l0) * i as f64 / (n - 1) as f64).exp())
            .map(|v| v.clamp(lo, hi))
            .collect()
    }

    #[test]
    fn beta_matches_gamma_values() {
        // (a, b, B(a, b)) from 40-digit references.
        let cases = [
            (0.5, 0.5, PI),
            (1.0, 1.0, 1.0),
            (2.0, 3.0, 1.0 / 12.0),
            (1.0, 7.5, 1.0 / 7.5),
            (0.01, 0.01, 199.967_577_315_886_33),
            (0.3, 0.7, 3.883_222_077_450_933_4),
            (2.5, 2.5, 0.073_631_077_818_510_78),
            (1e-200, 1.0, 1e200),
            (0.5, 30.0, 0.324_955_420_394_830_2),
            (100.0, 200.0, 3.607_285_449_794_666_1e-84),
            (15.0, 15.0, 8.595_633_383_858_466e-10),
        ];
        for (a, b, want) in cases {
            let got = beta(a, b);
            assert!(
                rel_err(got, want) < 5e-15 * (1.0 + a.max(b) / 10.0),
                "beta({a}, {b}) = {got:e}, want {want:e}"
            );
            assert_eq!(got, beta(b, a), "beta must be symmetric");
        }
        // Γ-based cross-check on a grid of small parameters.
        for &a in &[0.05, 0.2, 0.9, 1.7, 3.3] {
            for &b in &[0.1, 0.6, 2.2, 4.0] {
                let want = libm::tgamma(a) * libm::tgamma(b) / libm::tgamma(a + b);
                assert!(rel_err(beta(a, b), want) < 2e-14, "beta({a}, {b})");
            }
        }
    }

    #[test]
    fn ln_gamma_1p_keeps_relative_precision_near_zero() {
        // (z, ln Γ(1 + z)) from 40-digit references. Without the correction for the
        // rounding of 1 + z the first cases are off by up to ~1e-7 relative.
        let cases = [
            (1e-9, -5.772_156_640_790_658e-10),
            (1e-3, -5.763_935_982_833_696e-4),
            (0.0123, -6.976_061_128_047_583e-3),
            (0.07, -0.036_506_276_329_562_573),
            (0.3, -0.108_174_809_507_860_47),
            (1.7, 0.434_820_553_655_104_5),
        ];
        for (z, want) in cases {
            let got = ln_gamma_1p(z, 0.0);
            assert!(
                rel_err(got, want) < 1e-14,
                "ln Γ(1 + {z}) = {got:e}, want {want:e}"
            );
        }
    }

    #[test]
    fn reg_inc_beta_closed_forms() {
        for x in log_space(1e-300, 0.999_999, 400) {
            // a = b = 1: uniform.
            assert!(rel_err(reg_inc_beta(x, 1.0, 1.0), x) < 1e-14, "I_{x}(1,1)");
            // a = b = 2: 3x² − 2x³.
            let want = x * x * (3.0 - 2.0 * x);
            if want >= f64::MIN_POSITIVE {
                assert!(
                    rel_err(reg_inc_beta(x, 2.0, 2.0), want) < 1e-14,
                    "I_{x}(2,2)"
                );
            }
            // a = b = ½: (2/π) asin(√x).
            // (asin is ill-conditioned near 1, so use the complement for x > ½.)
            let want = if x <= 0.5 {
                2.0 / PI * x.sqrt().asin()
            } else {
                1.0 - 2.0 / PI * (1.0 - x).sqrt().asin()
            };
            assert!(
                rel_err(reg_inc_beta(x, 0.5, 0.5), want) < 2e-14,
                "I_{x}(½,½)"
            );
            // b = 1: x^a; a = 1: 1 − (1 − x)^b.
            let want = x.powf(0.3);
            assert!(
                rel_err(reg_inc_beta(x, 0.3, 1.0), want) < 1e-14,
                "I_{x}(0.3,1)"
            );
            let want = -(4.5 * (-x).ln_1p()).exp_m1();
            assert!(
                rel_err(reg_inc_beta(x, 1.0, 4.5), want) < 1e-13,
                "I_{x}(1,4.5)"
            );
        }
    }

    #[test]
    fn reg_inc_beta_reference_values() {
        // (x, a, b, I_x(a, b)) from 40-digit references.
        let cases = [
            (0.3, 2.5, 0.7, 0.029_814_024_845_250_466),
            (0.9, 2.5, 0.7, 0.623_932_172_900_793_7),
            (1e-10, 0.05, 0.05, 0.158_721_208_203_111_8),
            (0.25, 0.05, 0.05, 0.474_400_659_515_895_34),
            (0.5, 7.0, 3.0, 0.089_843_75),
            (0.4, 40.0, 60.0, 0.505_437_001_115_594_9),
        ];
        for (x, a, b, want) in cases {
            let got = reg_inc_beta(x, a, b);
            assert!(
                rel_err(got, want) < 1e-14,
                "I_{x}({a}, {b}) = {got:e}, want {want:e}"
            );
        }
    }

    #[test]
    fn reg_inc_beta_symmetry_and_edges() {
        for &(a, b) in &[(0.2, 0.7), (3.0, 0.4), (1.5, 1.5), (25.0, 8.0)] {
            for x in [0.01, 0.2, 0.5, 0.77, 0.99] {
                let s = reg_inc_beta(x, a, b) + reg_inc_beta(1.0 - x, b, a);
                assert!((s - 1.0).abs() < 1e-14, "symmetry at ({x}, {a}, {b}): {s}");
            }
            assert_eq!(reg_inc_beta(0.0, a, b), 0.0);
            assert_eq!(reg_inc_beta(1.0, a, b), 1.0);
        }
        for (x, a, b) in [
            (0.5, 0.0, 1.0),
            (0.5, 1.0, -1.0),
            (-0.1, 1.0, 1.0),
            (1.1, 1.0, 1.0),
            (f64::NAN, 1.0, 1.0),
            (0.5, f64::NAN, 1.0),
            (0.5, f64::INFINITY, 1.0),
        ] {
            assert!(
                reg_inc_beta(x, a, b).is_nan(),
                "({x}, {a}, {b}) must be NaN"
            );
        }
        assert!(beta(0.0, 1.0).is_nan() && beta(1.0, f64::NAN).is_nan());
    }

    #[test]
    fn inverse_half_matches_arcsine_closed_form() {
        // I_x(½, ½) = (2/π) asin(√x)  ⇒  x = sin²(πy/2).
        let mut worst: f64 = 0.0;
        for y in log_space(1e-300, 0.5, 3000) {
            let want = (0.5 * PI * y).sin().powi(2);
            let got = inv_reg_inc_beta_sym(y, 0.5);
            assert!((0.0..=0.5).contains(&got), "y = {y:e}: {got:e}");
            if want >= f64::MIN_POSITIVE {
                let e = rel_err(got, want);
                worst = worst.max(e);
                assert!(
                    e <= 1e-13,
                    "y = {y:e}: got {got:e}, want {want:e}, rel {e:e}"
                );
            } else {
                assert!(got < 1e-300, "y = {y:e}: underflowing result {got:e}");
            }
        }
        eprintln!("a = 1/2: max relative error {worst:e}");
    }

    #[test]
    fn inverse_integer_closed_forms() {
        for y in log_space(1e-300, 0.5, 1000) {
            // a = 1: I_x = x.
            assert!(
                rel_err(inv_reg_inc_beta_sym(y, 1.0), y) < 1e-14,
                "a = 1, y = {y:e}"
            );
            // a = 2: 3x² − 2x³ = y  ⇒  x = ½ − sin(asin(1 − 2y) / 3), rewritten without
            // cancellation as x = 2 sin(φ/3) cos(π/6 − φ/3) with φ = asin(√y).
            let got = inv_reg_inc_beta_sym(y, 2.0);
            let phi = y.sqrt().asin();
            let want = 2.0 * (phi / 3.0).sin() * (PI / 6.0 - phi / 3.0).cos();
            assert!(
                rel_err(got, want) < 1e-14,
                "a = 2, y = {y:e}: {got:e} vs {want:e}"
            );
        }
    }

    #[test]
    fn inverse_reference_values() {
        // (y, a, x) from 40-digit references.
        let cases = [
            (0.01, 0.01, 1.247_264_321_227_782_5e-170),
            (0.3, 0.01, 6.428_119_935_718_613e-23),
            (0.49, 0.01, 0.115_681_655_014_871_18),
            (0.499_9, 0.01, 0.494_931_196_399_514_6),
            (1e-100, 0.3, 0.0 /* 3.3e-333 underflows */),
            (1e-50, 0.3, 1.536_603_347_777_407_8e-166),
            (0.2, 0.7, 0.146_631_972_460_684_63),
            (1e-200, 0.99, 9.642_250_356_416_547e-203),
            (0.123, 5.0, 0.318_444_940_515_348_82),
        ];
        for (y, a, want) in cases {
            let got = inv_reg_inc_beta_sym(y, a);
            if want < f64::MIN_POSITIVE {
                assert!(got < 1e-300, "y = {y:e}, a = {a}: {got:e}");
            } else {
                assert!(
                    rel_err(got, want) < 1e-13,
                    "y = {y:e}, a = {a}: got {got:e}, want {want:e}"
                );
            }
        }
    }

    #[test]
    fn inverse_round_trips() {
        let mut worst: f64 = 0.0;
        for &a in &[
            0.01, 0.05, 0.1, 0.3, 0.5, 0.7, 0.9, 0.99, 2.5, 5.0, 20.0, 200.0,
        ] {
            for y in log_space(1e-200, 0.5, 600) {
                let x = inv_reg_inc_beta_sym(y, a);
                assert!((0.0..=0.5).contains(&x), "a = {a}, y = {y:e}: x = {x:e}");
                if x < f64::MIN_POSITIVE {
                    // Underflowed: the true root is below the normal range.
                    assert!(
                        reg_inc_beta(f64::MIN_POSITIVE, a, a) > y,
                        "a = {a}, y = {y:e}"
                    );
                    continue;
                }
                let e = rel_err(reg_inc_beta(x, a, a), y);
                worst = worst.max(e);
                assert!(e < 1e-12, "a = {a}, y = {y:e}: x = {x:e}, rel {e:e}");
            }
        }
        eprintln!("round trip: max relative error in y {worst:e}");
    }

    #[test]
    fn inverse_is_monotone() {
        for &a in &[0.01, 0.1, 0.5, 0.9, 1.0, 3.0, 5.0] {
            let mut ys = log_space(1e-300, 0.49, 800);
            ys.extend((1..=100).map(|k| 0.49 + 0.01 * k as f64 / 100.0));
            let mut prev = 0.0;
            for y in ys {
                let x = inv_reg_inc_beta_sym(y, a);
                assert!(
                    x >= prev,
                    "a = {a}: not monotone at y = {y:e} ({x:e} < {prev:e})"
                );
                prev = x;
            }
            assert_eq!(prev, 0.5);
        }
    }

    #[test]
    fn inverse_edges_and_invalid_input() {
        for &a in &[0.01, 0.5, 0.99, 5.0, 50.0] {
            assert_eq!(inv_reg_inc_beta_sym(0.0, a), 0.0);
            assert_eq!(inv_reg_inc_beta_sym(0.5, a), 0.5);
            let x = inv_reg_inc_beta_sym(0.5 - 1e-16, a);
            assert!(x > 0.0 && x <= 0.5, "a = {a}: {x:e}");
            let x = inv_reg_inc_beta_sym(f64::MIN_POSITIVE * 1e-10, a);
            assert!((0.0..=0.5).contains(&x), "a = {a}: {x:e}");
        }
        for &(y, a) in &[
            (0.1, 0.0),
            (0.1, -1.0),
            (0.1, f64::NAN),
            (0.1, f64::INFINITY),
            (-1e-300, 0.5),
            (0.500_000_000_000_1, 0.5),
            (f64::NAN, 0.5),
        ] {
            assert!(
                inv_reg_inc_beta_sym(y, a).is_nan(),
                "({y}, {a}) must be NaN"
            );
        }
        // Large and tiny parameters stay finite and in range.
        for &a in &[1e-6, 1e-3, 200.0, 1e4] {
            for y in [1e-300, 1e-20, 0.1, 0.4999] {
                let x = inv_reg_inc_beta_sym(y, a);
                assert!((0.0..=0.5).contains(&x), "a = {a}, y = {y:e}: {x:e}");
            }
        }
    }
}
