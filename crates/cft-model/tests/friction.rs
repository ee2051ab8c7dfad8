//! Friction of eq. 2.3 (tanh form, R9) and the regressor W(q̇) of eq. 3.11: f = W θ_lin.

mod common;

use cft_model::{
    Parameters, Robot, Vec4, friction, friction_jacobian_diagonal, friction_regressor,
};
use common::Rng;

#[test]
fn regressor_times_linear_parameters_equals_friction() {
    let mut rng = Rng::new(41);
    for robot in [Robot::One, Robot::Two] {
        let p = Parameters::table_b1(robot);
        let theta_lin = nalgebra::SVector::<f64, 12>::from(p.linear_friction());
        for k in 0..2000 {
            // velocities from the stiff zone (|q̇| ~ 1/w) up to fast motion
            let r = if k % 2 == 0 { 0.05 } else { 2.0 };
            let qd = rng.vec4([r, r, r, r]);
            let w = friction_regressor(&p.friction_widths(), &qd);
            let f = friction(&p, &qd);
            let wt = w * theta_lin;
            assert!((wt - f).abs().max() <= 1e-12 * (1.0 + f.abs().max()), "{wt} vs {f}");
        }
    }
}

#[test]
fn friction_is_odd_finite_and_has_the_stated_jacobian() {
    let mut rng = Rng::new(43);
    let p = Parameters::table_b1(Robot::Two);
    for _ in 0..500 {
        let qd = rng.vec4([0.2, 0.2, 0.2, 0.2]);
        let f = friction(&p, &qd);
        assert_eq!(friction(&p, &(-qd)), -f);
        let h = 1e-7;
        let jac = friction_jacobian_diagonal(&p, &qd);
        for j in 0..4 {
            let mut e = Vec4::zeros();
            e[j] = h;
            let fd = (friction(&p, &(qd + e))[j] - friction(&p, &(qd - e))[j]) / (2.0 * h);
            assert!(
                (fd - jac[j]).abs() <= 1e-5 * (1.0 + jac[j].abs()),
                "joint {j}: {fd} vs {}",
                jac[j]
            );
        }
    }
    // huge velocities do not overflow (the printed 1 − 2/(1 + e^{2wq̇}) form would)
    let fast = friction(&p, &Vec4::repeat(1e3));
    assert!(fast.iter().all(|v| v.is_finite()));
    // the identified slope at rest: negative on q1 for both robots (docs/repairs.md)
    for robot in [Robot::One, Robot::Two] {
        let slope = friction_jacobian_diagonal(&Parameters::table_b1(robot), &Vec4::zeros());
        println!("{robot:?}: ∂f/∂q̇ at q̇ = 0: {:.1?}", slope.as_slice());
        assert!(slope[0] < 0.0);
    }
}
