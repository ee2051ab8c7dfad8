//! Friction f(q̇) of eq. 2.3 / Appendix A and its linear-in-parameters form W(q̇)·θ_lin
//! (eq. 3.8–3.11).
//!
//! Per joint j ∈ {1, 2, 4, 5}:
//! f_j = B_vj q̇_j + B_f1,j tanh(w_1,j q̇_j) + B_f2,j tanh(w_2,j q̇_j).
//! Repairs: eq. 2.3 prints B_v·q, Appendix A uses B_v·q̇ (R10); the printed
//! 1 − 2/(1 + e^{2wq̇}) is exactly tanh(w q̇) and is evaluated as tanh, which cannot overflow
//! for the large widths of Table B.1 (|w| up to 170) (R9). [`crate::Dynamics::friction`] and
//! [`crate::Dynamics::friction_regressor`] use the printed exponential form instead,
//! rearranged so that it is finite for every input and keeps relative accuracy near 0
//! ([`crate::tanh_exp_form`]; equal to libm tanh to 2e-16 relative, tested); it is cheaper.
//!
//! θ_lin = θ13..θ24 in the order of eq. 3.10 (B_v1, B_v2, B_v4, B_v5, B_f1,1 … B_f2,5). The
//! printed W of eq. 3.11 is its 12×4 transpose; here W is 4×12 so that f = W θ_lin.

use crate::parameters::Parameters;
use crate::{Regressor, Vec4};

/// f(q̇) (eq. 2.3 with R9, R10).
pub fn friction(p: &Parameters, qd: &Vec4) -> Vec4 {
    let mut f = Vec4::zeros();
    for j in 0..4 {
        let v = qd[j];
        let bv = p.theta[12 + j];
        let bf1 = p.theta[16 + j];
        let bf2 = p.theta[20 + j];
        let w1 = p.theta[24 + j];
        let w2 = p.theta[28 + j];
        f[j] = bv * v + bf1 * (w1 * v).tanh() + bf2 * (w2 * v).tanh();
    }
    f
}

/// The diagonal of ∂f/∂q̇ (friction is decoupled per joint):
/// B_vj + B_f1,j w_1,j sech²(w_1,j q̇_j) + B_f2,j w_2,j sech²(w_2,j q̇_j).
///
/// The identified parameters make this reach the order of 10⁴ near q̇ = 0, with a negative
/// sign on some joints: an integrator should treat friction as stiff.
pub fn friction_jacobian_diagonal(p: &Parameters, qd: &Vec4) -> Vec4 {
    let mut d = Vec4::zeros();
    for j in 0..4 {
        let v = qd[j];
        let w1 = p.theta[24 + j];
        let w2 = p.theta[28 + j];
        let sech2 = |x: f64| {
            let th = x.tanh();
            1.0 - th * th
        };
        d[j] = p.theta[12 + j]
            + p.theta[16 + j] * w1 * sech2(w1 * v)
            + p.theta[20 + j] * w2 * sech2(w2 * v);
    }
    d
}

/// The regressor W(q̇) of eq. 3.11 (4×12), such that f(q̇) = W(q̇) θ_lin.
///
/// `widths` are θ25..θ32 ([`Parameters::friction_widths`]). Columns 0..4 hold q̇_j (B_v),
/// columns 4..8 tanh(w_1,j q̇_j) (B_f1), columns 8..12 tanh(w_2,j q̇_j) (B_f2).
pub fn friction_regressor(widths: &[f64; 8], qd: &Vec4) -> Regressor {
    let mut w = Regressor::zeros();
    for j in 0..4 {
        w[(j, j)] = qd[j];
        w[(j, 4 + j)] = (widths[j] * qd[j]).tanh();
        w[(j, 8 + j)] = (widths[4 + j] * qd[j]).tanh();
    }
    w
}
