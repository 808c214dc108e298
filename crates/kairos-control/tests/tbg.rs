//! The time-base generator and virtual time against independent computations.

#![allow(clippy::expect_used, clippy::unwrap_used)]

use kairos_control::{Tbg, TimeScale, check_convergence};

const BETAS: [f64; 6] = [0.1, 0.3, 0.5, 0.6, 0.75, 0.9];

#[test]
fn xi_starts_at_one_ends_at_zero_and_falls_monotonically() {
    for beta in BETAS {
        for t_f in [0.5, 1.0, 3.0, 5.0] {
            let g = Tbg::new(beta, t_f).expect("valid");
            assert_eq!(g.eval(0.0).xi, 1.0);
            assert_eq!(g.eval(t_f).xi, 0.0);
            let mut prev = 1.0;
            for k in 1..=2000 {
                let p = g.eval(t_f * k as f64 / 2000.0);
                assert!(p.xi <= prev, "β = {beta}: ξ rose at step {k}");
                assert!((p.xi + p.one_minus_xi - 1.0).abs() < 1e-15);
                assert!(p.xi_dot <= 0.0);
                prev = p.xi;
            }
        }
    }
}

#[test]
fn xi_satisfies_its_differential_equation() {
    // ξ̇ from the generator equals the central difference of ξ (truncation ~ h² ξ''').
    for beta in BETAS {
        let t_f = 3.0;
        let g = Tbg::new(beta, t_f).expect("valid");
        let h = 1e-6;
        for k in 1..100 {
            let t = t_f * k as f64 / 100.0;
            let fd = (g.eval(t + h).xi - g.eval(t - h).xi) / (2.0 * h);
            let xd = g.eval(t).xi_dot;
            assert!(
                (fd - xd).abs() < 1e-7 * (1.0 + xd.abs()),
                "β = {beta}, t = {t}: {fd} vs {xd}"
            );
        }
    }
}

#[test]
fn half_beta_closed_form_keeps_relative_precision_near_both_ends() {
    let t_f = 5.0;
    let g = Tbg::new(0.5, t_f).expect("valid");
    for dt in [1e-3, 1e-6, 1e-9, 1e-12] {
        // Near t_f: ξ = sin²(π (t_f − t) / (2 t_f)) ≈ (π dt / (2 t_f))².
        let t = t_f - dt;
        let rest = t_f - t; // exact in floating point (Sterbenz), unlike `dt` itself
        let p = g.eval(t);
        let approx = (std::f64::consts::PI * rest / (2.0 * t_f)).powi(2);
        assert!(
            (p.xi / approx - 1.0).abs() < 1e-5,
            "ξ near t_f lost precision: {}",
            p.xi
        );
        // Near 0: 1 − ξ ≈ (π t / (2 t_f))².
        let p = g.eval(dt);
        let approx = (std::f64::consts::PI * dt / (2.0 * t_f)).powi(2);
        assert!((p.one_minus_xi / approx - 1.0).abs() < 1e-5);
    }
}

#[test]
fn general_beta_agrees_with_the_closed_form_at_one_half() {
    // β = 0.5 ± 1e-9 takes the incomplete-beta path; ξ depends smoothly on β.
    let t_f = 2.0;
    let exact = Tbg::new(0.5, t_f).expect("valid");
    let near = Tbg::new(0.5 + 1e-9, t_f).expect("valid");
    for k in 0..=100 {
        let t = t_f * k as f64 / 100.0;
        let (a, b) = (exact.eval(t), near.eval(t));
        assert!((a.xi - b.xi).abs() < 1e-8, "t = {t}: {} vs {}", a.xi, b.xi);
        assert!((a.xi_dot - b.xi_dot).abs() < 1e-7);
    }
}

/// Tanh-sinh quadrature on (0, 1): exact to round-off for integrable endpoint singularities.
fn tanh_sinh(f: impl Fn(f64, f64) -> f64) -> f64 {
    // f(x, 1 − x), both arguments computed without cancellation.
    let h = 1.0 / 64.0;
    let mut sum = 0.0;
    for k in -(6 * 64)..=(6 * 64) {
        let t = k as f64 * h;
        let u = std::f64::consts::FRAC_PI_2 * t.sinh();
        let cosh_u = u.cosh();
        // x = (1 + tanh u)/2 = 1/(1 + e^{−2u}),   1 − x = 1/(1 + e^{2u})
        let x = 1.0 / (1.0 + (-2.0 * u).exp());
        let y = 1.0 / (1.0 + (2.0 * u).exp());
        let w = 0.5 * std::f64::consts::FRAC_PI_2 * t.cosh() / (cosh_u * cosh_u);
        if x > 0.0 && y > 0.0 && w > 0.0 {
            sum += w * f(x, y);
        }
    }
    sum * h
}

#[test]
fn gamma_of_eq17_matches_numerical_quadrature() {
    // t_f = ∫₀¹ dξ / (γ (ξ (1 − ξ))^β): the time ξ̇ = −γ (ξ(1−ξ))^β takes from 1 to 0.
    for beta in BETAS {
        for t_f in [1.0, 5.0] {
            let g = Tbg::new(beta, t_f).expect("valid");
            let integral = tanh_sinh(|x, y| (x * y).powf(-beta));
            let t_quad = integral / g.gamma();
            assert!(
                (t_quad - t_f).abs() < 1e-10 * t_f,
                "β = {beta}: quadrature gives {t_quad}, want {t_f}"
            );
        }
    }
}

#[test]
fn virtual_time_rate_is_the_derivative_of_s() {
    for beta in BETAS {
        let t_f = 4.0;
        let scale = TimeScale::new(Tbg::new(beta, t_f).expect("valid"), 8.0, 1e12).expect("valid");
        let h = 1e-6;
        for k in 1..50 {
            let t = t_f * k as f64 / 50.0;
            let w = scale.eval(t);
            // a = −p ξ̇/ξ
            assert!((w.a + 8.0 * w.tbg.xi_dot / w.tbg.xi).abs() < 1e-10 * w.a.max(1.0));
            let fd_s = (scale.eval(t + h).s - scale.eval(t - h).s) / (2.0 * h);
            assert!(
                (fd_s - w.a).abs() < 1e-6 * (1.0 + w.a),
                "ds/dt: {fd_s} vs {}",
                w.a
            );
            let fd_ln_a = (scale.eval(t + h).a.ln() - scale.eval(t - h).a.ln()) / (2.0 * h);
            assert!(
                (fd_ln_a - w.adot_over_a).abs() < 1e-5 * (1.0 + w.adot_over_a),
                "ȧ/a: {fd_ln_a} vs {}",
                w.adot_over_a
            );
        }
    }
}

#[test]
fn rate_is_capped_and_defined_at_both_ends() {
    let scale = TimeScale::new(Tbg::new(0.5, 5.0).expect("valid"), 8.0, 200.0).expect("valid");
    let w0 = scale.eval(0.0);
    assert_eq!((w0.a, w0.adot_over_a, w0.s), (0.0, 0.0, 0.0));
    let wf = scale.eval(5.0);
    assert_eq!(wf.a, 200.0);
    assert!(wf.capped && wf.s.is_infinite());
    // a ≈ 2p / (t_f − t) reaches 200 at about t_f − 0.08 s.
    assert!(!scale.eval(5.0 - 0.09).capped);
    assert!(scale.eval(5.0 - 0.07).capped);
    for k in 0..=5000 {
        let w = scale.eval(k as f64 * 1e-3);
        assert!(w.a <= 200.0 && w.a.is_finite() && w.adot_over_a.is_finite());
    }
}

#[test]
fn bad_generator_parameters_are_refused() {
    for beta in [0.0, 1.0, -0.5, 1.5, f64::NAN] {
        assert!(Tbg::new(beta, 1.0).is_err(), "β = {beta} accepted");
    }
    for t_f in [0.0, -1.0, f64::INFINITY, f64::NAN] {
        assert!(Tbg::new(0.5, t_f).is_err(), "t_f = {t_f} accepted");
    }
    let g = Tbg::new(0.5, 1.0).expect("valid");
    assert!(TimeScale::new(g, 0.0, 100.0).is_err());
    assert!(TimeScale::new(g, 8.0, f64::INFINITY).is_err());
}

#[test]
fn convergence_condition_states_its_bound() {
    // Paper gains: D = 4·0.25·1 − 1 = 0 ≥ 0 → p > 4 k2 (1 − β) = 2.
    let ok = check_convergence(2.01, 0.5, [0.25, 0.25], [1.0, 1.0], &[1.0; 3], Some(1.0));
    assert!(ok.is_ok());
    let err = check_convergence(1.99, 0.5, [0.25, 0.25], [1.0, 1.0], &[1.0; 3], Some(1.0))
        .expect_err("p below the bound");
    assert_eq!(err.parameter, "p");
    assert!(err.message.contains("= 2"), "{}", err.message);
    // D < 0: k1 = 0.1, k2 = 1 → bound 4·0.5 / (1 − √0.6) ≈ 8.873.
    let bound = 2.0 / (1.0 - 0.6_f64.sqrt());
    assert!(
        check_convergence(bound * 1.001, 0.5, [0.1, 0.25], [1.0, 1.0], &[1.0; 3], None).is_ok()
    );
    let err = check_convergence(bound * 0.999, 0.5, [0.1, 0.25], [1.0, 1.0], &[1.0; 3], None)
        .expect_err("below the D < 0 bound");
    assert!(
        err.message.contains("axis 1") && err.message.contains("8.87"),
        "{}",
        err.message
    );
    // Joint damping: k3 p > 2 (1 − β) = 1 → k3 > 1/8.
    let err = check_convergence(8.0, 0.5, [0.25, 0.25], [1.0, 1.0], &[1.0, 0.1, 1.0], None)
        .expect_err("k3 too small");
    assert_eq!(err.parameter, "k3");
    let err = check_convergence(8.0, 0.5, [0.25, 0.25], [1.0, 1.0], &[1.0; 3], Some(0.1))
        .expect_err("ζ rate too small");
    assert_eq!(err.parameter, "zeta_rate");
    assert!(check_convergence(8.0, 0.5, [0.25, 0.25], [1.0, 1.0], &[1.0; 3], None).is_ok());
}
