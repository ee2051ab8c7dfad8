//! `Dynamics` (the precomputed harmonic-series path) equals the reference free functions —
//! printed M, Christoffel C from the dense partials, g, tanh friction — to rounding, keeps the
//! structural properties (Ṁ − 2C skew, forward ∘ inverse = id) and the error semantics.

mod common;

use cft_model::{
    Dynamics, DynamicsError, Mat4, Parameters, Robot, SineTrajectory, Trig, Vec4, coriolis_matrix,
    coriolis_vector, forward_dynamics, friction, friction_regressor, gravity, inverse_dynamics,
    mass_matrix, mass_matrix_dot, smallest_eigenvalue, tanh_exp_form, terms,
};
use common::{Rng, random_inertial_parameters};

/// Relative tolerance of "equal to rounding" for the series against the printed entries.
const REL: f64 = 1e-13;

/// The parameter sets of the comparisons: both robots literal, with armature, and with
/// random θ1..θ12 multipliers.
fn parameter_sets(rng: &mut Rng) -> Vec<Parameters> {
    let mut sets = vec![];
    for robot in [Robot::One, Robot::Two] {
        sets.push(Parameters::published(robot));
        sets.push(Parameters::table_b1(robot));
    }
    for _ in 0..4 {
        let mut p = random_inertial_parameters(rng);
        p.armature = [
            rng.uniform(0.0, 1.0),
            rng.uniform(0.0, 1.0),
            rng.uniform(0.0, 1.0),
            rng.uniform(0.0, 1.0),
        ];
        sets.push(p);
    }
    sets
}

fn random_state(rng: &mut Rng) -> (Vec4, Vec4) {
    (rng.vec4([1.0, 3.5, 3.5, 3.5]), rng.vec4([0.5, 3.0, 3.0, 3.0]))
}

fn max_abs_m(m: &Mat4) -> f64 {
    m.abs().max()
}

#[test]
fn fast_mass_coriolis_gravity_friction_equal_the_reference_path() {
    let mut rng = Rng::new(101);
    let mut worst = [0.0f64; 5];
    for p in parameter_sets(&mut rng) {
        let dynamics = Dynamics::new(&p);
        for _ in 0..1000 {
            let (q, qd) = random_state(&mut rng);
            let t = Trig::new(&q);
            let m_ref = mass_matrix(&p, &t);
            let m_scale = max_abs_m(&m_ref);
            let m = dynamics.mass_matrix(&t);
            assert_eq!(m, m.transpose(), "fast M not symmetric");
            let e_m = max_abs_m(&(m - m_ref)) / m_scale;
            assert!(e_m <= REL, "M at q = {q:?}: {e_m:.2e}\n{m}\n{m_ref}");

            // C q̇ is quadratic in q̇; its natural scale is |M| |q̇|².
            let v_scale = qd.abs().max();
            let c_ref = coriolis_vector(&p, &t, &qd);
            let c = dynamics.coriolis_vector(&t, &qd);
            let e_c = (c - c_ref).abs().max() / (m_scale * v_scale * v_scale);
            assert!(e_c <= REL, "C q̇ at q = {q:?}, q̇ = {qd:?}: {e_c:.2e}: {c} vs {c_ref}");

            let md_ref = mass_matrix_dot(&p, &t, &qd);
            let e_md =
                max_abs_m(&(dynamics.mass_matrix_dot(&t, &qd) - md_ref)) / (m_scale * v_scale);
            assert!(e_md <= REL, "Ṁ: {e_md:.2e}");

            let g_ref = gravity(&p, &t);
            let e_g = (dynamics.gravity(&t) - g_ref).abs().max() / g_ref.abs().max().max(1e-300);
            assert!(e_g <= REL, "g: {e_g:.2e}");

            let f_ref = friction(&p, &qd);
            let f_scale =
                p.theta[12..24].iter().fold(0.0f64, |a, x| a.max(x.abs())) * (1.0 + v_scale);
            let e_f = (dynamics.friction(&qd) - f_ref).abs().max() / f_scale;
            assert!(e_f <= 1e-15, "f: {e_f:.2e}");

            let all = dynamics.terms(&q, &qd);
            assert_eq!(all.m, m);
            assert_eq!(all.c_qd, c);
            assert_eq!(all.g, dynamics.gravity(&t));
            assert_eq!(all.f, dynamics.friction(&qd));
            let e_t = max_abs_m(&(all.m - terms(&p, &q, &qd).m)) / m_scale;
            for (w, e) in worst.iter_mut().zip([e_m, e_c, e_md, e_g, e_f.max(e_t)]) {
                *w = w.max(e);
            }
        }
    }
    println!(
        "largest relative differences M, C q̇, Ṁ, g, f: {:.2e} {:.2e} {:.2e} {:.2e} {:.2e}",
        worst[0], worst[1], worst[2], worst[3], worst[4]
    );
}

#[test]
fn coriolis_times_v_equals_the_christoffel_matrix_product_for_v_not_qd() {
    let mut rng = Rng::new(103);
    let mut worst: f64 = 0.0;
    for p in parameter_sets(&mut rng) {
        let dynamics = Dynamics::new(&p);
        for _ in 0..1000 {
            let (q, qd) = random_state(&mut rng);
            let v = rng.vec4([1.0, 4.0, 4.0, 4.0]);
            let t = Trig::new(&q);
            let c_ref = coriolis_matrix(&p, &t, &qd);
            let scale = mass_matrix(&p, &t).abs().max() * qd.abs().max() * v.abs().max();
            let cv = dynamics.coriolis_times(&t, &qd, &v);
            let e = (cv - c_ref * v).abs().max() / scale;
            worst = worst.max(e);
            assert!(e <= REL, "C v at q = {q:?}: {cv} vs {}", c_ref * v);
            // With v = q̇ it is C q̇.
            let e_qd = (dynamics.coriolis_times(&t, &qd, &qd) - dynamics.coriolis_vector(&t, &qd))
                .abs()
                .max()
                / (scale / v.abs().max() * qd.abs().max());
            assert!(e_qd <= REL, "C q̇ two ways: {e_qd:.2e}");
            // The whole matrix.
            let c = dynamics.coriolis_matrix(&t, &qd);
            assert!((c - c_ref).abs().max() <= REL * scale / v.abs().max(), "C: {c} vs {c_ref}");
            // C(q, q̇) v differs from C(q, v) v in general: the product is really the
            // Christoffel C of q̇ applied to v.
            let (ff, g) = dynamics.inverse_terms(&t, &qd, &qd, &v);
            let ff_ref = mass_matrix(&p, &t) * qd + c_ref * v;
            assert!((ff - ff_ref).abs().max() <= REL * (scale + ff_ref.abs().max()), "M a + C v");
            assert_eq!(g, dynamics.gravity(&t));
        }
    }
    println!("largest relative |C v − coriolis_matrix·v|: {worst:.2e}");
}

#[test]
fn fast_m_dot_minus_two_c_is_skew_symmetric() {
    let mut rng = Rng::new(107);
    for p in parameter_sets(&mut rng) {
        let dynamics = Dynamics::new(&p);
        for _ in 0..500 {
            let (q, qd) = random_state(&mut rng);
            let t = Trig::new(&q);
            let n = dynamics.mass_matrix_dot(&t, &qd) - 2.0 * dynamics.coriolis_matrix(&t, &qd);
            let scale = dynamics.mass_matrix(&t).abs().max() * qd.abs().max();
            assert!((n + n.transpose()).abs().max() <= 1e-13 * scale, "Ṁ − 2C not skew: {n}");
            // Hence q̇ᵀ(Ṁ − 2C)q̇ = 0 for the fast C q̇ as well.
            let power = qd.dot(&(dynamics.mass_matrix_dot(&t, &qd) * qd))
                - 2.0 * qd.dot(&dynamics.coriolis_vector(&t, &qd));
            assert!(power.abs() <= 1e-13 * scale * qd.norm_squared());
        }
    }
}

#[test]
fn fast_forward_dynamics_inverts_fast_inverse_dynamics_and_equals_the_reference() {
    let mut rng = Rng::new(109);
    let traj = SineTrajectory::table_4_1();
    let mut worst: f64 = 0.0;
    for k in 0..2000 {
        let robot = if k % 2 == 0 { Robot::One } else { Robot::Two };
        let p = Parameters::table_b1(robot);
        let dynamics = Dynamics::new(&p);
        let base = traj.joint(rng.uniform(0.0, traj.period())).unwrap().q;
        let q = base + rng.vec4([0.05, 0.2, 0.2, 0.2]);
        let qd = rng.vec4([0.2, 1.0, 1.0, 1.0]);
        let qdd = rng.vec4([1.0, 5.0, 5.0, 5.0]);
        let tau = dynamics.inverse_dynamics(&q, &qd, &qdd);
        let tau_ref = inverse_dynamics(&p, &q, &qd, &qdd);
        assert!(
            (tau - tau_ref).abs().max() <= 1e-12 * tau_ref.abs().max().max(1.0),
            "τ {tau} vs {tau_ref}"
        );
        let (back, factor) = dynamics
            .forward_dynamics_factored(&q, &qd, &tau)
            .expect("M positive definite near the path");
        assert_eq!(dynamics.forward_dynamics(&q, &qd, &tau), Ok(back));
        let err = (back - qdd).abs().max() / qdd.abs().max();
        worst = worst.max(err);
        assert!(err < 1e-9, "q̈ {qdd} vs {back} at q = {q:?}");
        let reference = forward_dynamics(&p, &q, &qd, &tau).unwrap();
        assert!((back - reference).abs().max() <= 1e-9 * reference.abs().max().max(1.0));
        // The factor is M(q) and solves with it.
        let m = dynamics.mass_matrix(&Trig::new(&q));
        assert!((factor.matrix() - m).abs().max() <= 1e-13 * m.abs().max());
        let b = rng.vec4([10.0, 10.0, 10.0, 10.0]);
        let x = factor.solve(&b);
        assert!((m * x - b).abs().max() <= 1e-11 * b.abs().max(), "M⁻¹ b");
        let f2 = dynamics.mass_factor(&q).unwrap();
        assert_eq!(f2, factor);
        // M⁻¹ Δτ from the factor is the change of q̈ for a change of τ.
        let dtau = rng.vec4([1.0, 1.0, 1.0, 1.0]);
        let shifted = dynamics.forward_dynamics(&q, &qd, &(tau + dtau)).unwrap();
        assert!(
            (shifted - back - factor.solve(&dtau)).abs().max()
                <= 1e-9 * shifted.abs().max().max(1.0)
        );
    }
    println!("largest relative |forward(inverse(q̈)) − q̈| (fast): {worst:.2e}");
}

#[test]
fn fast_forward_dynamics_reports_the_same_errors_as_the_free_function() {
    let p = Parameters::table_b1(Robot::One);
    let dynamics = Dynamics::new(&p);
    let q = SineTrajectory::table_4_1().joint(0.0).unwrap().q;
    let ok = Vec4::zeros();
    let nan = Vec4::new(0.0, f64::NAN, 0.0, 0.0);
    let inf = Vec4::new(0.0, 0.0, f64::INFINITY, 0.0);
    let ninf = Vec4::new(0.0, 0.0, 0.0, f64::NEG_INFINITY);
    for (q_, qd_, tau_) in
        [(&nan, &ok, &ok), (&q, &inf, &ok), (&q, &ok, &nan), (&ninf, &nan, &ok), (&q, &ok, &ninf)]
    {
        assert_eq!(
            dynamics.forward_dynamics(q_, qd_, tau_),
            forward_dynamics(&p, q_, qd_, tau_),
            "at {q_:?} {qd_:?} {tau_:?}"
        );
        assert!(matches!(
            dynamics.forward_dynamics(q_, qd_, tau_),
            Err(DynamicsError::NonFinite { .. })
        ));
    }
    let mut bad = p;
    bad.armature[2] = f64::NAN;
    let bad_dynamics = Dynamics::new(&bad);
    assert!(!bad_dynamics.parameters_are_finite());
    assert_eq!(
        bad_dynamics.forward_dynamics(&q, &ok, &ok),
        Err(DynamicsError::NonFinite { quantity: "parameters" })
    );
    bad.armature[2] = 0.0;
    bad.theta[30] = f64::INFINITY;
    assert_eq!(
        Dynamics::new(&bad).forward_dynamics(&q, &ok, &ok),
        Err(DynamicsError::NonFinite { quantity: "parameters" })
    );
    // A torque so large that the accelerations overflow.
    let huge = Vec4::new(f64::MAX, -f64::MAX, f64::MAX, f64::MAX);
    assert_eq!(
        dynamics.forward_dynamics(&q, &ok, &huge),
        Err(DynamicsError::NonFinite { quantity: "accelerations" })
    );
    // Huge finite velocities: friction saturates, nothing becomes NaN inside tanh.
    let huge_qd = Vec4::new(1e6, -1e6, 1e300, -1e300);
    let fast = dynamics.friction(&huge_qd);
    assert!(fast.iter().all(|x| x.is_finite()), "{fast}");
    assert_eq!(fast, friction(&p, &huge_qd));
}

#[test]
fn fast_forward_dynamics_reports_not_positive_definite_for_published_robot_2_at_the_start() {
    let q = SineTrajectory::table_4_1().joint(0.0).unwrap().q;
    let p = Parameters::published(Robot::Two);
    let dynamics = Dynamics::new(&p);
    let tau = gravity(&p, &Trig::new(&q));
    let err = dynamics.forward_dynamics(&q, &Vec4::zeros(), &tau).unwrap_err();
    let reference = forward_dynamics(&p, &q, &Vec4::zeros(), &tau).unwrap_err();
    match (err, reference) {
        (
            DynamicsError::NotPositiveDefinite { min_eigenvalue, q: at },
            DynamicsError::NotPositiveDefinite { min_eigenvalue: e_ref, q: at_ref },
        ) => {
            assert!(min_eigenvalue < 0.0);
            assert!(
                (min_eigenvalue - e_ref).abs() <= 1e-12 * e_ref.abs().max(1.0),
                "{min_eigenvalue} vs {e_ref}"
            );
            assert_eq!(at, at_ref);
            assert_eq!(at, [q[0], q[1], q[2], q[3]]);
        }
        other => panic!("expected NotPositiveDefinite twice, got {other:?}"),
    }
    assert!(matches!(dynamics.mass_factor(&q), Err(DynamicsError::NotPositiveDefinite { .. })));
    assert!(
        Dynamics::new(&Parameters::table_b1(Robot::Two))
            .forward_dynamics(&q, &Vec4::zeros(), &tau)
            .is_ok()
    );
}

#[test]
fn ldlt_succeeds_exactly_where_m_is_positive_definite() {
    // Over random configurations of the literal models (M indefinite in places): the fast
    // factorisation fails exactly when the smallest eigenvalue is negative (away from a thin
    // band around 0 where rounding decides).
    let mut rng = Rng::new(113);
    let (mut failures, mut successes) = (0, 0);
    for robot in [Robot::One, Robot::Two] {
        let p = Parameters::published(robot);
        let dynamics = Dynamics::new(&p);
        for _ in 0..2000 {
            let (q, _) = random_state(&mut rng);
            let m = mass_matrix(&p, &Trig::new(&q));
            let e = smallest_eigenvalue(&m);
            if e.abs() < 1e-9 * m.abs().max() {
                continue;
            }
            let ok = dynamics.mass_factor(&q).is_ok();
            assert_eq!(ok, e > 0.0, "at {q:?}: smallest eigenvalue {e}");
            if ok { successes += 1 } else { failures += 1 }
        }
    }
    assert!(failures > 0 && successes > 0, "{failures} / {successes}");
}

#[test]
fn exp_form_tanh_equals_libm_tanh_to_two_ulps_relative_from_tiny_to_huge_arguments() {
    let mut worst: f64 = 0.0;
    let mut at = 0.0;
    let mut check = |x: f64| {
        for x in [x, -x] {
            let a = x.tanh();
            let b = tanh_exp_form(x);
            let e = if a == 0.0 { b.abs() } else { (a - b).abs() / a.abs() };
            if e > worst {
                worst = e;
                at = x;
            }
            assert!(e <= 2e-16, "tanh({x:e}): libm {a:e}, exp form {b:e}, relative {e:.2e}");
            assert_eq!(b.is_sign_negative(), x.is_sign_negative(), "odd at {x}");
        }
    };
    // Logarithmically from 1e-300 to 1e3, densely around the switch at |x| = 1.
    let n = 200_000;
    for k in 0..=n {
        check(10f64.powf(-300.0 + 303.0 * k as f64 / n as f64));
    }
    for k in 0..=100_000 {
        check(0.5 + 19.5 * k as f64 / 100_000.0);
    }
    for x in [
        0.0,
        f64::MIN_POSITIVE,
        5e-324,
        1.0,
        1.0 - f64::EPSILON,
        1.0 + f64::EPSILON,
        19.0,
        20.0,
        1e300,
        f64::MAX,
    ] {
        check(x);
    }
    assert_eq!(tanh_exp_form(f64::INFINITY), 1.0);
    assert_eq!(tanh_exp_form(f64::NEG_INFINITY), -1.0);
    assert!(tanh_exp_form(f64::NAN).is_nan());
    println!("largest relative |tanh − exp form|: {worst:.2e} at x = {at:e}");
}

#[test]
fn fast_friction_and_regressor_equal_the_tanh_reference_on_a_wide_velocity_range() {
    let mut rng = Rng::new(127);
    for robot in [Robot::One, Robot::Two] {
        let p = Parameters::table_b1(robot);
        let dynamics = Dynamics::new(&p);
        let widths = p.friction_widths();
        let lin = nalgebra::SVector::<f64, 12>::from_column_slice(&p.linear_friction());
        for k in 0..4000 {
            // velocities from 1e-12 to 1e3 in magnitude, both signs
            let mag = 10f64.powf(rng.uniform(-12.0, 3.0));
            let qd = rng.vec4([1.0; 4]) * mag;
            let qd = if k % 97 == 0 { Vec4::zeros() } else { qd };
            let w_ref = friction_regressor(&widths, &qd);
            let w = dynamics.friction_regressor(&qd);
            for (a, b) in w.iter().zip(w_ref.iter()) {
                assert!((a - b).abs() <= 2e-16 * b.abs(), "W at q̇ = {qd:?}: {a:e} vs {b:e}");
            }
            let f_scale = lin.abs().max() * (1.0 + qd.abs().max());
            assert!((dynamics.friction(&qd) - friction(&p, &qd)).abs().max() <= 1e-15 * f_scale);
            assert!((w * lin - dynamics.friction(&qd)).abs().max() <= 1e-15 * f_scale);
        }
    }
}
