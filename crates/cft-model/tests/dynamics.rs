//! Forward and inverse dynamics of eq. 2.2 invert each other; `terms` shares one evaluation;
//! bad inputs come back as error values, never as NaN.

mod common;

use cft_model::{
    DynamicsError, Parameters, Robot, SineTrajectory, Trig, Vec4, coriolis_vector,
    forward_dynamics, friction, gravity, inverse_dynamics, mass_matrix, terms,
};
use common::Rng;

#[test]
fn forward_dynamics_inverts_inverse_dynamics() {
    let mut rng = Rng::new(31);
    let traj = SineTrajectory::table_4_1();
    let mut worst: f64 = 0.0;
    for k in 0..1000 {
        let robot = if k % 2 == 0 { Robot::One } else { Robot::Two };
        let p = Parameters::table_b1(robot);
        // near the Table 4.1 path, where M is positive definite with the default armature
        let base = traj.joint(rng.uniform(0.0, traj.period())).unwrap().q;
        let q = base + rng.vec4([0.05, 0.2, 0.2, 0.2]);
        let qd = rng.vec4([0.2, 1.0, 1.0, 1.0]);
        let qdd = rng.vec4([1.0, 5.0, 5.0, 5.0]);
        let tau = inverse_dynamics(&p, &q, &qd, &qdd);
        let back = forward_dynamics(&p, &q, &qd, &tau).expect("M positive definite near the path");
        let err = (back - qdd).abs().max() / qdd.abs().max();
        worst = worst.max(err);
        assert!(err < 1e-9, "q̈ {qdd} vs {back} at q = {q:?}");
    }
    println!("largest relative |forward(inverse(q̈)) − q̈|: {worst:.2e}");
}

#[test]
fn terms_are_the_separate_evaluations() {
    let mut rng = Rng::new(37);
    for _ in 0..200 {
        let p = Parameters::table_b1(Robot::One);
        let q = rng.vec4([1.0, 3.0, 3.0, 3.0]);
        let qd = rng.vec4([0.5, 2.0, 2.0, 2.0]);
        let t = Trig::new(&q);
        let all = terms(&p, &q, &qd);
        assert_eq!(all.m, mass_matrix(&p, &t));
        assert_eq!(all.g, gravity(&p, &t));
        assert_eq!(all.f, friction(&p, &qd));
        assert!(
            (all.c_qd - coriolis_vector(&p, &t, &qd)).abs().max()
                <= 1e-15 * (1.0 + all.c_qd.abs().max())
        );
    }
}

#[test]
fn forward_dynamics_reports_non_finite_inputs() {
    let p = Parameters::table_b1(Robot::One);
    let q = SineTrajectory::table_4_1().joint(0.0).unwrap().q;
    let ok = Vec4::zeros();
    let nan = Vec4::new(0.0, f64::NAN, 0.0, 0.0);
    let inf = Vec4::new(0.0, 0.0, f64::INFINITY, 0.0);
    assert_eq!(
        forward_dynamics(&p, &nan, &ok, &ok),
        Err(DynamicsError::NonFinite { quantity: "q" })
    );
    assert_eq!(
        forward_dynamics(&p, &q, &inf, &ok),
        Err(DynamicsError::NonFinite { quantity: "qd" })
    );
    assert_eq!(
        forward_dynamics(&p, &q, &ok, &nan),
        Err(DynamicsError::NonFinite { quantity: "tau" })
    );
    let mut bad = p;
    bad.armature[2] = f64::NAN;
    assert_eq!(
        forward_dynamics(&bad, &q, &ok, &ok),
        Err(DynamicsError::NonFinite { quantity: "parameters" })
    );
    assert!(forward_dynamics(&p, &q, &ok, &ok).unwrap().iter().all(|v| v.is_finite()));
}
