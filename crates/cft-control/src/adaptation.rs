//! Adaptation of the linear friction parameters, eqs. 3.15, 5.5, 5.7, 5.11, with Γ of
//! eqs. 4.5 / 5.14 / 5.15 and the initial estimates of §4.1.
//!
//! θ = (B_v1, B_v2, B_v4, B_v5, B_f1,1, B_f1,2, B_f1,4, B_f1,5, B_f2,1, B_f2,2, B_f2,4,
//! B_f2,5) (eq. 3.10, θ13..θ24 of Table B.1). The friction estimate is F̂ = W(v)·θ̂ with the
//! regressor W of eq. 3.11. The law (3.15, with ė_θ = θ̂̇ since θ is constant):
//!
//! ```text
//! θ̂̇ = −Γ⁻¹ W(v)ᵀ ε,   ε = ṡ (3.15)   or   ε = ż = ṡ + Λ s (5.5, 5.7, 5.11)
//! ```
//!
//! Γ is the diagonal of eq. 3.12's Lyapunov weight, as printed in eq. 4.5; its inverse is
//! the rate. Row j of W has its non-zeros in columns j, 4 + j, 8 + j, so joint j's
//! parameters are driven by ε_j only; the entries of non-adaptive joints are held
//! (θ̂̇ = 0 there), which realises recommendation 6.2's "adapt one direction, freeze the
//! others" as well as the all-adaptive set-up.
//!
//! Discretization: explicit Euler at the controller's sample, θ̂_{n+1} = θ̂_n + h·θ̂̇_n,
//! with θ̂̇_n computed from the signals at t_n (as a discrete controller running at 2 kHz
//! would). The τ of sample n uses θ̂_n.
//!
//! Behaviour (closed-loop tests, robot 1, k = 0, +50 % error in q1's three parameters):
//! with 3.15 the Lyapunov function 3.12 decreases by the dissipated ∫ṡᵀK_dṡ, and the s1
//! error index falls well below its value without adaptation (where the over-compensated
//! Coulomb friction drives q1 into a limit cycle); `tests/closed_loop.rs` checks both, and
//! docs/reproduction.md gives the measured figures.
//! The parameters themselves are poorly excited: where tanh(w q̇) saturates, W is constant
//! and 3.15 stops (ṡ ≈ 0 at a constant offset K_p s = W e_θ), and across a velocity
//! reversal the quasi-static change of e_θ integrates to about zero; after 60 s the
//! estimated friction along the visited velocities is further from the truth than at the
//! start. The ż variants (Λ s in the error) keep adapting on a constant offset.
//!
//! Γ defaults ([`gamma_eq_4_5`]): eq. 4.5 gives only q1's three entries,
//! robot 1: Γ(B_v1) = 2.5e−4, Γ(B_f1,1) = Γ(B_f2,1) = 4e−3;
//! robot 2: Γ(B_v1) = 1.67e−4, Γ(B_f1,1) = Γ(B_f2,1) = 4e−3.
//! The other nine copy the q1 value of the same kind (every B_v,j gets Γ(B_v1), every
//! B_f1,j and B_f2,j gets 4e−3). They matter only when those joints are adaptive and are
//! not tuned: in the linearised error dynamics an adaptive joint adds a stiffness of about
//! |W_j|²/Γ (≤ 250 N/m per Coulomb-like term for |tanh| ≤ 1, and q̇²/Γ(B_v) ≈ 150 for
//! q̇2 ≈ 0.19 rad/s), small beside the eq. 4.3 gains K_p = 1000…12000, so copying keeps the
//! adaptation slower than the feedback loop on every joint.

use cft_model::{Regressor, Robot, Vec4};

use crate::law::JointMode;

/// A 12-vector in the order of eq. 3.10.
pub type Theta = nalgebra::SVector<f64, 12>;

/// The indices in θ of joint `j`'s (B_v, B_f1, B_f2) (j = 0..3 for q1, q2, q4, q5).
pub const fn entries_of_joint(j: usize) -> [usize; 3] {
    [j, 4 + j, 8 + j]
}

/// Γ of eq. 4.5 (= 5.14, 5.15) for q1, and the documented copies for the other joints.
pub fn gamma_eq_4_5(robot: Robot) -> Theta {
    let gv = match robot {
        Robot::One => 2.5e-4,
        Robot::Two => 1.67e-4,
    };
    let gf = 4e-3;
    Theta::from_column_slice(&[gv, gv, gv, gv, gf, gf, gf, gf, gf, gf, gf, gf])
}

/// The initial estimate θ̂(0).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum InitialEstimate {
    /// θ̂(0)_p = θ_p·(1 + rel_p), θ the controller's Table B.1 values (θ13..θ24).
    Relative([f64; 12]),
    /// θ̂(0) given directly.
    Absolute([f64; 12]),
}

impl InitialEstimate {
    /// §4.1: "B_v1, B_f1,1 and B_f2,1 contain an initial error of 50 percent" (taken as
    /// +50 %); the others exact.
    pub fn section_4_1() -> Self {
        let mut rel = [0.0; 12];
        for p in entries_of_joint(0) {
            rel[p] = 0.5;
        }
        Self::Relative(rel)
    }

    /// θ̂(0) = θ (Table B.1, the §5.2/§5.3 start).
    pub fn exact() -> Self {
        Self::Relative([0.0; 12])
    }

    /// θ̂(0) for the true linear friction parameters `theta`.
    pub fn resolve(&self, theta: &[f64; 12]) -> Theta {
        match self {
            Self::Relative(rel) => Theta::from_fn(|p, _| theta[p] * (1.0 + rel[p])),
            Self::Absolute(abs) => Theta::from_column_slice(abs),
        }
    }
}

/// ε of the adaptation law: ṡ (3.15) or ż = ṡ + Λ s (5.5).
pub fn adaptation_error(with_z: bool, s: &Vec4, sd: &Vec4, lambda: &Vec4) -> Vec4 {
    if with_z { sd + lambda.component_mul(s) } else { *sd }
}

/// θ̂̇ = −Γ⁻¹ Wᵀ ε, zero in the entries of joints that are not [`JointMode::Adaptive`].
pub fn theta_dot(w: &Regressor, gamma: &Theta, eps: &Vec4, modes: &[JointMode; 4]) -> Theta {
    let mut rate = -(w.transpose() * eps).component_div(gamma);
    for (j, mode) in modes.iter().enumerate() {
        if *mode != JointMode::Adaptive {
            for p in entries_of_joint(j) {
                rate[p] = 0.0;
            }
        }
    }
    rate
}

/// One explicit Euler step of the adaptation: θ̂ + h·θ̂̇.
pub fn euler_step(theta_hat: &Theta, theta_dot: &Theta, h: f64) -> Theta {
    theta_hat + theta_dot * h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn regressor_by_hand(widths: &[f64; 8], v: &Vec4) -> Regressor {
        // Eq. 3.11: row j = (v_j at column j, tanh(w1_j v_j) at 4 + j, tanh(w2_j v_j) at 8 + j).
        let mut w = Regressor::zeros();
        for j in 0..4 {
            w[(j, j)] = v[j];
            w[(j, 4 + j)] = 1.0 - 2.0 / (1.0 + (2.0 * widths[j] * v[j]).exp());
            w[(j, 8 + j)] = 1.0 - 2.0 / (1.0 + (2.0 * widths[4 + j] * v[j]).exp());
        }
        w
    }

    #[test]
    fn theta_dot_is_minus_gamma_inverse_w_transpose_eps_on_adaptive_joints_only() {
        let widths = [149.96, 142.79, 8.64, 27.70, -100.26, -142.28, -1.83, 12.02];
        let v = Vec4::new(0.01, -0.002, 0.3, -0.05);
        let w = regressor_by_hand(&widths, &v);
        let gamma = gamma_eq_4_5(Robot::One);
        let eps = Vec4::new(1e-3, -2e-3, 3e-3, -4e-3);
        let modes =
            [JointMode::Adaptive, JointMode::ModelBased, JointMode::Adaptive, JointMode::Pd];
        let rate = theta_dot(&w, &gamma, &eps, &modes);
        for j in 0..4 {
            let [pv, p1, p2] = entries_of_joint(j);
            let adaptive = modes[j] == JointMode::Adaptive;
            let expect = |col: usize, g: f64| {
                if adaptive { -w[(j, col)] * eps[j] / g } else { 0.0 }
            };
            assert!((rate[pv] - expect(pv, gamma[pv])).abs() < 1e-12);
            assert!((rate[p1] - expect(p1, gamma[p1])).abs() < 1e-12);
            assert!((rate[p2] - expect(p2, gamma[p2])).abs() < 1e-12);
        }
        // q1's B_v1 rate by hand: −v1·ε1/Γ = −0.01·1e−3/2.5e−4.
        assert!((rate[0] + 0.04).abs() < 1e-15);
    }

    #[test]
    fn cft_model_regressor_is_eq_3_11() {
        let p = cft_model::Parameters::table_b1(Robot::Two);
        for v in [Vec4::new(0.01, -0.002, 0.3, -0.05), Vec4::new(-0.02, 0.19, 0.0, 1e-4)] {
            let widths = p.friction_widths();
            let diff = cft_model::friction_regressor(&widths, &v) - regressor_by_hand(&widths, &v);
            assert!(diff.amax() < 1e-12);
        }
    }

    #[test]
    fn gamma_has_eq_4_5_values_for_q1() {
        let g1 = gamma_eq_4_5(Robot::One);
        let g2 = gamma_eq_4_5(Robot::Two);
        assert_eq!([g1[0], g1[4], g1[8]], [2.5e-4, 4e-3, 4e-3]);
        assert_eq!([g2[0], g2[4], g2[8]], [1.67e-4, 4e-3, 4e-3]);
        assert!(g1.iter().chain(g2.iter()).all(|g| *g > 0.0));
    }

    #[test]
    fn section_4_1_initial_estimate_has_50_percent_error_in_q1_linear_friction_only() {
        let theta: [f64; 12] = std::array::from_fn(|p| 10.0 + p as f64);
        let th = InitialEstimate::section_4_1().resolve(&theta);
        for p in 0..12 {
            let expected = if [0, 4, 8].contains(&p) { 1.5 * theta[p] } else { theta[p] };
            assert_eq!(th[p], expected);
        }
        let abs = InitialEstimate::Absolute(theta).resolve(&[0.0; 12]);
        assert_eq!(abs.as_slice(), &theta);
    }

    #[test]
    fn z_dot_adds_lambda_times_s() {
        let s = Vec4::new(1.0, 2.0, 3.0, 4.0);
        let sd = Vec4::new(0.1, 0.1, 0.1, 0.1);
        let lambda = Vec4::repeat(5.0);
        assert_eq!(adaptation_error(false, &s, &sd, &lambda), sd);
        assert_eq!(adaptation_error(true, &s, &sd, &lambda), Vec4::new(5.1, 10.1, 15.1, 20.1));
    }

    #[test]
    fn euler_step_advances_by_h_times_rate() {
        let th = Theta::repeat(1.0);
        let rate = Theta::from_fn(|p, _| p as f64);
        let next = euler_step(&th, &rate, 0.5e-3);
        for p in 0..12 {
            assert_eq!(next[p], 1.0 + 0.5e-3 * p as f64);
        }
    }
}
