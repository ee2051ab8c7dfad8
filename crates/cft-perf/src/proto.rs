//! A prototype of one cheaper `cft_model::forward_dynamics` (docs/performance.md, item 3):
//! the same M, C q̇, g (cft-model's own functions, one shared [`Trig`]) with the friction of
//! eq. 2.3 evaluated in the report's printed form 1 − 2/(1 + e^{2wq̇}) (R9) instead of libm's
//! `tanh`. Both forms are exactly ±1 in the limits and never NaN (e^{2wq̇} = ∞ gives 1); the
//! printed form differs from tanh by a few ulps of 1, i.e. absolutely, not relatively, near
//! q̇ = 0 (an error of the order of 1e-16 · B_f in f).

use cft_model::{DynamicsError, Parameters, Terms, Trig, Vec4};

/// f(q̇) of eq. 2.3 with tanh(x) written as 1 − 2/(1 + e^{2x}).
pub fn friction_exp_form(p: &Parameters, qd: &Vec4) -> Vec4 {
    let th = |x: f64| 1.0 - 2.0 / (1.0 + (2.0 * x).exp());
    Vec4::from_fn(|j, _| {
        let v = qd[j];
        p.theta[12 + j] * v
            + p.theta[16 + j] * th(p.theta[24 + j] * v)
            + p.theta[20 + j] * th(p.theta[28 + j] * v)
    })
}

/// q̈ from cft-model's M, C q̇, g and [`friction_exp_form`] (no input checks).
pub fn forward_dynamics_exp_friction(
    p: &Parameters,
    q: &Vec4,
    qd: &Vec4,
    tau: &Vec4,
) -> Result<Vec4, DynamicsError> {
    let t = Trig::new(q);
    let terms = Terms {
        m: cft_model::mass_matrix(p, &t),
        c_qd: cft_model::coriolis_vector(p, &t, qd),
        g: cft_model::gravity(p, &t),
        f: friction_exp_form(p, qd),
    };
    terms.accelerations(q, tau)
}

#[cfg(test)]
mod tests {
    use super::*;
    use cft_model::Robot;

    #[test]
    fn exp_form_friction_equals_tanh_friction_to_rounding_even_at_huge_velocities() {
        for robot in [Robot::One, Robot::Two] {
            let p = Parameters::table_b1(robot);
            for k in -400i32..=400 {
                let v = f64::from(k) * 1e-3 * (1.0 + f64::from(k.abs()) * 0.05);
                let qd = Vec4::new(v, -0.7 * v, 1.3 * v, -2.0 * v);
                let a = cft_model::friction(&p, &qd);
                let b = friction_exp_form(&p, &qd);
                let scale = p.theta[12..24].iter().fold(0.0f64, |m, x| m.max(x.abs()))
                    * (1.0 + qd.abs().max());
                assert!((a - b).abs().max() <= 1e-14 * scale, "qd = {qd:?}: {a} vs {b}");
            }
            let huge = Vec4::new(1e6, -1e6, 1e300, -1e300);
            let b = friction_exp_form(&p, &huge);
            assert!(b.iter().all(|x| x.is_finite()), "{b}");
        }
    }

    #[test]
    fn prototype_forward_dynamics_equals_cft_model_to_rounding() {
        let p = Parameters::table_b1(Robot::Two);
        let trajectory = cft_model::SineTrajectory::table_4_1();
        for k in 0..100 {
            let s = trajectory.joint(0.05 * f64::from(k)).expect("reachable");
            let tau = Vec4::new(3.0, -1.0, 2.0, 0.5);
            let a = cft_model::forward_dynamics(&p, &s.q, &s.qd, &tau).expect("valid");
            let b = forward_dynamics_exp_friction(&p, &s.q, &s.qd, &tau).expect("valid");
            assert!((a - b).abs().max() <= 1e-10 * a.abs().max().max(1.0), "{a} vs {b}");
        }
    }
}
