//! Properties of the arm model, each checked against an independent computation
//! (finite differences, the textbook 2-link closed form, a Jacobian-based Lagrangian).

#![allow(clippy::expect_used, clippy::unwrap_used)]

use kairos_model::{Arm, JMat, JVec, Link, MassFactor, OpSpace, Vec2, jvec};
use kairos_test_support::paper;
use kairos_test_support::rng::Rng;

/// Random joint vectors from the shared fixed-seed generator, so every run checks the
/// same configurations.
trait Joints {
    fn joints(&mut self, n: usize, amp: f64) -> JVec;
}

impl Joints for Rng {
    fn joints(&mut self, n: usize, amp: f64) -> JVec {
        let mut v = JVec::zeros();
        for i in 0..n {
            v[i] = self.range(-amp, amp);
        }
        v
    }
}

fn paper_arm() -> Arm {
    paper::arm(Vec2::new(0.3, -0.2))
}

fn random_arm(rng: &mut Rng, n: usize) -> Arm {
    let links: Vec<Link> = (0..n)
        .map(|_| {
            let length = rng.range(0.2, 1.5);
            Link {
                length,
                mass: rng.range(0.2, 3.0),
                com: rng.range(0.0, length),
                inertia: rng.range(0.005, 0.3),
                radius: 0.05,
            }
        })
        .collect();
    let g = Vec2::new(rng.range(-2.0, 2.0), rng.range(-10.0, 0.0));
    Arm::new(
        Vec2::new(rng.range(-1.0, 1.0), rng.range(-1.0, 1.0)),
        &links,
        g,
    )
    .expect("valid arm")
}

fn arms() -> Vec<Arm> {
    let mut rng = Rng(7);
    let mut v = vec![paper_arm()];
    for n in 2..=8 {
        v.push(random_arm(&mut rng, n));
    }
    v
}

fn max_abs(m: &JMat) -> f64 {
    m.iter().fold(0.0_f64, |a, v| a.max(v.abs()))
}

#[test]
fn mass_matrix_is_symmetric_positive_definite() {
    let mut rng = Rng(1);
    for arm in arms() {
        let n = arm.dof();
        for _ in 0..200 {
            let q = rng.joints(n, 3.2);
            let m = arm.mass_matrix(&q);
            assert!(
                max_abs(&(m - m.transpose())) <= 1e-15 * max_abs(&m),
                "asymmetric M"
            );
            let block = m.view((0, 0), (n, n)).into_owned();
            let eig = block.symmetric_eigen();
            let min = eig.eigenvalues.min();
            assert!(min > 0.0, "M not positive definite: min eigenvalue {min}");
            assert!(MassFactor::new(&m, n).is_some());
        }
    }
}

/// Mass matrix assembled the textbook way, `M = Σ m_i Jv_iᵀ Jv_i + I_i Jw_iᵀ Jw_i`, with
/// the COM Jacobians built from joint positions: an independent `O(n³)` computation.
fn mass_by_jacobians(arm: &Arm, q: &JVec) -> JMat {
    let n = arm.dof();
    let kin = arm.kinematics(q);
    let pts = kin.points();
    let mut m = JMat::zeros();
    for (i, link) in arm.links().iter().enumerate() {
        let com = pts[i] + link.com * kin.direction(i);
        for j in 0..=i {
            for k in 0..=i {
                let rj = com - pts[j];
                let rk = com - pts[k];
                m[(j, k)] += link.mass * rj.dot(&rk) + link.inertia;
            }
        }
    }
    let _ = n;
    m
}

#[test]
fn mass_matrix_matches_jacobian_lagrangian() {
    let mut rng = Rng(2);
    for arm in arms() {
        for _ in 0..50 {
            let q = rng.joints(arm.dof(), 3.2);
            let m = arm.mass_matrix(&q);
            let r = mass_by_jacobians(&arm, &q);
            assert!(
                max_abs(&(m - r)) <= 1e-13 * max_abs(&r).max(1.0),
                "M differs from the Jacobian form"
            );
        }
    }
}

#[test]
fn jacobian_equals_finite_differences_of_forward_kinematics() {
    let mut rng = Rng(3);
    // Central differences: truncation ~ h² |x'''| ≈ 1e-12 m, round-off ~ ε |x| / h ≈ 1e-9.
    let h = 1e-6;
    for arm in arms() {
        let n = arm.dof();
        for _ in 0..50 {
            let q = rng.joints(n, 3.2);
            let j = arm.kinematics(&q).jacobian();
            for k in 0..n {
                let mut qp = q;
                let mut qm = q;
                qp[k] += h;
                qm[k] -= h;
                let fd = (arm.end_effector(&qp) - arm.end_effector(&qm)) / (2.0 * h);
                assert!(
                    (fd - j.column(k)).norm() < 1e-8,
                    "column {k}: {fd} vs {}",
                    j.column(k)
                );
            }
        }
    }
}

#[test]
fn bias_acceleration_equals_time_derivative_of_jacobian() {
    let mut rng = Rng(4);
    let h = 1e-6;
    for arm in arms() {
        let n = arm.dof();
        for _ in 0..50 {
            let q = rng.joints(n, 3.2);
            let qd = rng.joints(n, 2.0);
            let jp = arm.kinematics(&(q + h * qd)).jacobian();
            let jm = arm.kinematics(&(q - h * qd)).jacobian();
            let fd = (jp - jm) / (2.0 * h) * qd;
            let d = arm.dynamics(&q, &qd);
            assert!((fd - d.jdot_qdot).norm() < 1e-7 * (1.0 + fd.norm()));
        }
    }
}

#[test]
fn mdot_minus_two_c_is_skew_symmetric_and_c_qdot_is_h() {
    let mut rng = Rng(5);
    let h = 1e-6;
    for arm in arms() {
        let n = arm.dof();
        for _ in 0..50 {
            let q = rng.joints(n, 3.2);
            let qd = rng.joints(n, 2.0);
            let mdot =
                (arm.mass_matrix(&(q + h * qd)) - arm.mass_matrix(&(q - h * qd))) / (2.0 * h);
            let c = arm.coriolis_matrix(&q, &qd);
            let n_mat = mdot - 2.0 * c;
            let scale = max_abs(&mdot).max(1.0);
            assert!(
                max_abs(&(n_mat + n_mat.transpose())) < 1e-7 * scale,
                "Ṁ − 2C not skew"
            );
            let d = arm.dynamics(&q, &qd);
            assert!(
                (c * qd - d.bias).norm() < 1e-12 * (1.0 + d.bias.norm()),
                "C q̇ ≠ h"
            );
        }
    }
}

#[test]
fn bias_matches_christoffel_symbols_of_the_mass_matrix() {
    // h_i = Σ_jk (∂M_ij/∂q_k − ½ ∂M_jk/∂q_i) q̇_j q̇_k, with ∂M by central differences.
    let mut rng = Rng(6);
    let h = 1e-6;
    for arm in arms() {
        let n = arm.dof();
        for _ in 0..20 {
            let q = rng.joints(n, 3.2);
            let qd = rng.joints(n, 2.0);
            let dm: Vec<JMat> = (0..n)
                .map(|k| {
                    let mut qp = q;
                    let mut qm = q;
                    qp[k] += h;
                    qm[k] -= h;
                    (arm.mass_matrix(&qp) - arm.mass_matrix(&qm)) / (2.0 * h)
                })
                .collect();
            let mut href = JVec::zeros();
            for i in 0..n {
                for j in 0..n {
                    for k in 0..n {
                        href[i] += (dm[k][(i, j)] - 0.5 * dm[i][(j, k)]) * qd[j] * qd[k];
                    }
                }
            }
            let d = arm.dynamics(&q, &qd);
            assert!(
                (href - d.bias).norm() < 1e-6 * (1.0 + href.norm()),
                "{href} vs {}",
                d.bias
            );
        }
    }
}

#[test]
fn gravity_is_the_gradient_of_potential_energy() {
    let mut rng = Rng(8);
    let h = 1e-6;
    for arm in arms() {
        let n = arm.dof();
        for _ in 0..50 {
            let q = rng.joints(n, 3.2);
            let g = arm.dynamics(&q, &JVec::zeros()).gravity;
            for k in 0..n {
                let mut qp = q;
                let mut qm = q;
                qp[k] += h;
                qm[k] -= h;
                let fd =
                    (arm.energy(&qp, &JVec::zeros()) - arm.energy(&qm, &JVec::zeros())) / (2.0 * h);
                assert!(
                    (fd - g[k]).abs() < 1e-6 * (1.0 + fd.abs()),
                    "joint {k}: {fd} vs {}",
                    g[k]
                );
            }
        }
    }
}

#[test]
fn two_link_arm_matches_textbook_closed_form() {
    let (l1, m1, c1, i1) = (1.1, 2.0, 0.45, 0.2);
    let (l2, m2, c2, i2) = (0.8, 1.3, 0.35, 0.07);
    let g0 = 9.81;
    let arm = Arm::new(
        Vec2::zeros(),
        &[
            Link {
                length: l1,
                mass: m1,
                com: c1,
                inertia: i1,
                radius: 0.05,
            },
            Link {
                length: l2,
                mass: m2,
                com: c2,
                inertia: i2,
                radius: 0.05,
            },
        ],
        Vec2::new(0.0, -g0),
    )
    .expect("valid arm");
    let mut rng = Rng(9);
    for _ in 0..100 {
        let q = rng.joints(2, 3.2);
        let qd = rng.joints(2, 3.0);
        let (q1, q2) = (q[0], q[1]);
        let (d1, d2) = (qd[0], qd[1]);
        let m11 = i1 + i2 + m1 * c1 * c1 + m2 * (l1 * l1 + c2 * c2 + 2.0 * l1 * c2 * q2.cos());
        let m12 = i2 + m2 * (c2 * c2 + l1 * c2 * q2.cos());
        let m22 = i2 + m2 * c2 * c2;
        let hh = m2 * l1 * c2 * q2.sin();
        let h1 = -hh * (2.0 * d1 * d2 + d2 * d2);
        let h2 = hh * d1 * d1;
        let g1 = (m1 * c1 + m2 * l1) * g0 * q1.cos() + m2 * c2 * g0 * (q1 + q2).cos();
        let g2 = m2 * c2 * g0 * (q1 + q2).cos();
        let d = arm.dynamics(&q, &qd);
        let tol = 1e-13;
        assert!((d.mass[(0, 0)] - m11).abs() < tol);
        assert!((d.mass[(0, 1)] - m12).abs() < tol);
        assert!((d.mass[(1, 0)] - m12).abs() < tol);
        assert!((d.mass[(1, 1)] - m22).abs() < tol);
        assert!((d.bias[0] - h1).abs() < 1e-12);
        assert!((d.bias[1] - h2).abs() < 1e-12);
        assert!((d.gravity[0] - g1).abs() < 1e-12);
        assert!((d.gravity[1] - g2).abs() < 1e-12);
    }
}

#[test]
fn null_space_torque_never_accelerates_the_end_effector() {
    let mut rng = Rng(10);
    for arm in arms() {
        let n = arm.dof();
        for _ in 0..50 {
            let q = rng.joints(n, 3.0);
            let d = arm.dynamics(&q, &JVec::zeros());
            let f = d.factor().expect("SPD");
            let Some(op) = OpSpace::new(&d, &f) else {
                continue;
            };
            let g = op.null_space(&d);
            // J̄ᵀ G = 0 and J J̄ = I.
            let jg = op.jbar.transpose() * g;
            assert!(
                jg.iter().all(|v| v.abs() < 1e-9 * (1.0 + max_abs(&g))),
                "J̄ᵀ G ≠ 0"
            );
            let jj = d.jacobian * op.jbar;
            assert!(
                (jj - nalgebra::Matrix2::identity()).norm() < 1e-9,
                "J J̄ ≠ I"
            );
            // A random torque through G changes q̈ but not ẍ = J q̈ + J̇ q̇ (q̇ = 0 here).
            let tau = rng.joints(n, 10.0);
            let qdd = f.solve(&(g * tau));
            assert!((d.jacobian * qdd).norm() < 1e-9 * (1.0 + tau.norm()));
        }
    }
}

#[test]
fn manipulability_gradient_equals_finite_differences() {
    let mut rng = Rng(11);
    let h = 1e-6;
    for arm in arms() {
        let n = arm.dof();
        for _ in 0..50 {
            let q = rng.joints(n, 3.0);
            let m = arm.kinematics(&q).manipulability();
            let j = arm.kinematics(&q).jacobian();
            let w_ref = (j * j.transpose()).determinant().sqrt();
            assert!((m.value - w_ref).abs() < 1e-12 * (1.0 + w_ref));
            if m.value < 1e-3 {
                continue; // √det is not smooth at a singularity
            }
            for k in 0..n {
                let mut qp = q;
                let mut qm = q;
                qp[k] += h;
                qm[k] -= h;
                let fd = (arm.kinematics(&qp).manipulability().value
                    - arm.kinematics(&qm).manipulability().value)
                    / (2.0 * h);
                assert!(
                    (fd - m.gradient[k]).abs() < 1e-6 * (1.0 + fd.abs()),
                    "joint {k}: {fd} vs {}",
                    m.gradient[k]
                );
            }
        }
    }
}

#[test]
fn bad_parameters_are_refused() {
    let good = Link {
        length: 1.0,
        mass: 1.0,
        com: 0.5,
        inertia: 0.1,
        radius: 0.05,
    };
    let g = Vec2::new(0.0, -9.81);
    assert!(Arm::new(Vec2::zeros(), &[good], g).is_err());
    assert!(Arm::new(Vec2::zeros(), &[good; 9], g).is_err());
    for bad in [
        Link {
            length: 0.0,
            ..good
        },
        Link { mass: -1.0, ..good },
        Link {
            inertia: f64::NAN,
            ..good
        },
        Link { com: 1.5, ..good },
        Link {
            radius: f64::INFINITY,
            ..good
        },
    ] {
        assert!(
            Arm::new(Vec2::zeros(), &[good, bad], g).is_err(),
            "{bad:?} accepted"
        );
    }
    assert!(Arm::new(Vec2::new(f64::NAN, 0.0), &[good, good], g).is_err());
    let arm = Arm::new(
        Vec2::zeros(),
        &[
            good,
            good,
            Link {
                length: 3.0,
                ..good
            },
        ],
        g,
    )
    .expect("valid");
    assert!((arm.reach() - 5.0).abs() < 1e-15);
    assert!((arm.inner_reach() - 1.0).abs() < 1e-15);
    let _ = jvec(&[1.0, 2.0]);
}

#[test]
fn lean_forward_dynamics_matches_the_full_terms() {
    let mut rng = Rng(12);
    for arm in arms() {
        let n = arm.dof();
        for _ in 0..50 {
            let q = rng.joints(n, 3.2);
            let qd = rng.joints(n, 2.0);
            let tau = rng.joints(n, 10.0);
            let d = arm.dynamics(&q, &qd);
            let reference = d.factor().expect("SPD").solve(&(tau - d.bias - d.gravity));
            let qdd = arm.forward_dynamics(&q, &qd, &tau).expect("finite");
            assert!((qdd - reference).amax() < 1e-10 * (1.0 + reference.amax()));
            // M q̈ + h + g = τ
            let resid = d.mass * qdd + d.bias + d.gravity - tau;
            assert!(resid.amax() < 1e-10 * (1.0 + tau.amax()));
        }
    }
}

#[test]
fn task_space_torque_realises_the_commanded_accelerations() {
    // τ = Jᵀ M_x (ẍ_c − J̇q̇ − J q̈_c) + M q̈_c + h + g must give J q̈ + J̇ q̇ = ẍ_c, and equal the
    // same formula assembled from the general terms (Dynamics, OpSpace).
    let mut rng = Rng(13);
    for arm in arms() {
        let n = arm.dof();
        for _ in 0..50 {
            let q = rng.joints(n, 3.0);
            let qd = rng.joints(n, 2.0);
            let xdd = Vec2::new(rng.range(-3.0, 3.0), rng.range(-3.0, 3.0));
            let qdd_c = rng.joints(n, 2.0);
            let d = arm.dynamics(&q, &qd);
            let f = d.factor().expect("SPD");
            let Some(op) = OpSpace::new(&d, &f) else {
                continue;
            };
            let kin = arm.kinematics(&q);
            let tau = arm
                .task_space_torque(&kin, &qd, xdd, &qdd_c)
                .expect("regular");
            let reference = d.jacobian.transpose()
                * (op.mx * (xdd - d.jdot_qdot - d.jacobian * qdd_c))
                + d.mass * qdd_c
                + d.bias
                + d.gravity;
            assert!((tau - reference).amax() < 1e-9 * (1.0 + reference.amax()));
            let qdd = arm.forward_dynamics(&q, &qd, &tau).expect("finite");
            let x_acc = d.jacobian * qdd + d.jdot_qdot;
            assert!(
                (x_acc - xdd).norm() < 1e-8 * (1.0 + xdd.norm()),
                "ẍ = {x_acc}, wanted {xdd}"
            );
        }
    }
}

#[test]
fn sigma_min_is_the_smallest_singular_value_of_j() {
    // σ_min² is the smallest eigenvalue of J Jᵀ: checked against nalgebra's SVD, and zero
    // with the arm on one line.
    let mut rng = Rng(19);
    for arm in arms() {
        let n = arm.dof();
        for _ in 0..50 {
            let q = rng.joints(n, 3.0);
            let kin = arm.kinematics(&q);
            let j = kin.jacobian();
            let svd = j.columns(0, n).into_owned().svd(false, false);
            let smallest = svd
                .singular_values
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            assert!(
                (kin.sigma_min() - smallest).abs() < 1e-12 * (1.0 + smallest),
                "{q:?}"
            );
        }
        assert!(arm.kinematics(&JVec::zeros()).sigma_min() < 1e-12);
    }
}

#[test]
fn joint_limits_name_the_joint_furthest_outside() {
    let lim = kairos_model::JointLimits::new(&[Some((-1.0, 1.0)), None, Some((0.0, 2.0))]);
    assert!(lim.any());
    assert_eq!(lim.violation(&jvec(&[0.5, 9.0, 1.0]), 3), None);
    let v = lim.violation(&jvec(&[1.2, 0.0, -0.5]), 3).unwrap();
    assert_eq!((v.joint, v.limit), (2, 0.0));
    assert!((v.excess - 0.5).abs() < 1e-15 && v.value == -0.5);
    assert_eq!(lim.excess(0, 1.25), 0.25);
    assert_eq!(lim.excess(1, -1e9), 0.0);
    assert!(!kairos_model::JointLimits::none().any());
}
