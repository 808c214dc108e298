//! Joint-space terms for an arm of exactly `N` joints, on the stack: the shared core of the
//! monomorphised hot paths ([`Arm::forward_dynamics`], [`Arm::task_space_torque`]).

use crate::Arm;

/// Absolute-angle rates `θ̇_a = q̇_1 + … + q̇_a`.
#[inline]
pub(crate) fn absolute_rates<const N: usize>(qd: &crate::JVec) -> [f64; N] {
    let mut thd = [0.0; N];
    let mut rate = 0.0;
    for a in 0..N {
        rate += qd[a];
        thd[a] = rate;
    }
    thd
}

/// `M(q)` (full, by suffix sums of the absolute-angle form) and `h + g` for link angle
/// cosines/sines `cos`, `sin` and absolute rates `thd`.
#[inline]
pub(crate) fn mass_and_bias<const N: usize>(
    arm: &Arm,
    cos: &[f64],
    sin: &[f64],
    thd: &[f64; N],
) -> ([[f64; N]; N], [f64; N]) {
    let g = arm.gravity;
    let mut m = [[0.0; N]; N];
    let mut hg = [0.0; N];
    for a in 0..N {
        let mut ha = 0.0;
        for b in 0..N {
            let hab = arm.h[a][b];
            m[a][b] = hab * (cos[a] * cos[b] + sin[a] * sin[b]);
            ha += hab * (sin[a] * cos[b] - cos[a] * sin[b]) * thd[b] * thd[b];
        }
        hg[a] = ha + arm.mu[a] * (g.x * sin[a] - g.y * cos[a]);
    }
    for a in (0..N - 1).rev() {
        hg[a] += hg[a + 1];
    }
    for row in m.iter_mut() {
        for c in (0..N - 1).rev() {
            row[c] += row[c + 1];
        }
    }
    for r in (0..N - 1).rev() {
        for c in 0..N {
            m[r][c] += m[r + 1][c];
        }
    }
    (m, hg)
}

/// Cholesky `M = L Lᵀ` in place on the top-left `N × N` block of an `S × S` array (lower
/// triangle); `false` if not positive definite.
#[inline]
pub(crate) fn cholesky<const N: usize, const S: usize>(m: &mut [[f64; S]; S]) -> bool {
    for j in 0..N {
        let mut d = m[j][j];
        for k in 0..j {
            d -= m[j][k] * m[j][k];
        }
        if !(d > 0.0 && d.is_finite()) {
            return false;
        }
        let d = d.sqrt();
        m[j][j] = d;
        for i in j + 1..N {
            let mut s = m[i][j];
            for k in 0..j {
                s -= m[i][k] * m[j][k];
            }
            m[i][j] = s / d;
        }
    }
    true
}

/// Solves `L Lᵀ x = b` in place for the top-left `N × N` block.
#[inline]
pub(crate) fn solve<const N: usize, const S: usize>(l: &[[f64; S]; S], b: &mut [f64; S]) {
    for i in 0..N {
        let mut s = b[i];
        for k in 0..i {
            s -= l[i][k] * b[k];
        }
        b[i] = s / l[i][i];
    }
    for i in (0..N).rev() {
        let mut s = b[i];
        for k in i + 1..N {
            s -= l[k][i] * b[k];
        }
        b[i] = s / l[i][i];
    }
}
