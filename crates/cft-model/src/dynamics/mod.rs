//! Rigid-body dynamics of one CFT robot, eq. 2.2 / 3.1:
//! M(q) q̈ + C(q, q̇) q̇ + g(q) + f(q̇) = τ, with M, C, g of Appendix A and f of eq. 2.3.
//!
//! - M(q): Appendix A as printed after the repairs R1–R4, R8 and the corrections P1, P3, plus
//!   the diagonal armature of [`Parameters::armature`] (module `mass`).
//! - C(q, q̇): the Christoffel matrix of M,
//!   c_kj = Σ_i ½(∂M_kj/∂q_i + ∂M_ki/∂q_j − ∂M_ij/∂q_k) q̇_i, from the analytic partials of M.
//!   This equals the printed C of Appendix A after R5–R7 and P2 (checked in the tests), and
//!   makes Ṁ − 2C skew-symmetric (the property used in eq. 3.14).
//! - g(q) = ∇P(q) (Appendix A, "Entries of the gravity vector"; g1 = g2 = 0) with
//!   P(q) = g·[(θ9 + L5(θ11+θ12)) cos(q4+q5) − θ10 sin(q4+q5) − (θ6+θ8) sin q4
//!   + (θ5 + θ7 + L4θ11 + (L4+L6)θ12) cos q4].
//! - Forward dynamics solve M q̈ = τ − C q̇ − g − f by a Cholesky factorisation of the 4×4 M
//!   (fixed size, no allocation); a non positive definite M is reported as
//!   [`DynamicsError::NotPositiveDefinite`].
//!
//! The free functions here are the reference path (M typed as printed, C from four dense
//! ∂M/∂q_i, libm tanh). [`Dynamics`] (module `fast`) evaluates the same eq. 2.2 with everything
//! that depends on the parameters only computed once, M and its derivatives from one harmonic
//! series, C q̇ and C v assembled without dense partials, exp-form friction and a hand-written
//! LDLᵀ; it returns the factor of M ([`MassFactor`]) on request. The tests in
//! `tests/fast_dynamics.rs` check that both paths agree to rounding.

mod fast;
mod generic;
mod mass;

pub use fast::{Dynamics, MassFactor, tanh_exp_form};

use crate::friction::friction;
use crate::parameters::{GRAVITY, L4, L5, L6, Parameters};
use crate::{Mat4, Trig, Vec4};
use mass::InertiaSeries;
use nalgebra::Cholesky;

/// Why the forward dynamics could not produce accelerations.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum DynamicsError {
    /// M(q) has no Cholesky factor: it is not (numerically) positive definite at `q`.
    #[error(
        "mass matrix is not positive definite at q = {q:?} (smallest eigenvalue {min_eigenvalue:.6e}); \
         the published parameters need armature here"
    )]
    NotPositiveDefinite {
        /// Smallest eigenvalue of M(q) (mixed units; kg·m² in the rotational block).
        min_eigenvalue: f64,
        /// The configuration [q1, q2, q4, q5].
        q: [f64; 4],
    },
    /// An input (or the result) is NaN or infinite.
    #[error("non-finite {quantity} in the robot dynamics")]
    NonFinite {
        /// Which quantity: "q", "qd", "tau", "qdd", "parameters" or "accelerations".
        quantity: &'static str,
    },
}

/// Everything eq. 2.2 needs at one state, sharing one [`Trig`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Terms {
    /// M(q), armature included.
    pub m: Mat4,
    /// C(q, q̇) q̇.
    pub c_qd: Vec4,
    /// g(q).
    pub g: Vec4,
    /// f(q̇).
    pub f: Vec4,
}

impl Terms {
    /// Solves M q̈ = τ − C q̇ − g − f for q̈ (Cholesky). `q` is only used in the error value.
    pub fn accelerations(&self, q: &Vec4, tau: &Vec4) -> Result<Vec4, DynamicsError> {
        let rhs = tau - self.c_qd - self.g - self.f;
        let Some(chol) = Cholesky::new(self.m) else {
            return Err(DynamicsError::NotPositiveDefinite {
                min_eigenvalue: smallest_eigenvalue(&self.m),
                q: [q[0], q[1], q[2], q[3]],
            });
        };
        let qdd = chol.solve(&rhs);
        if qdd.iter().all(|v| v.is_finite()) {
            Ok(qdd)
        } else {
            Err(DynamicsError::NonFinite { quantity: "accelerations" })
        }
    }
}

/// M(q) of Appendix A (repaired) plus `diag(p.armature)`.
pub fn mass_matrix(p: &Parameters, t: &Trig) -> Mat4 {
    let mut m = mass::printed(p, t);
    for i in 0..4 {
        m[(i, i)] += p.armature[i];
    }
    m
}

/// The analytic partial derivatives [∂M/∂q1, ∂M/∂q2, ∂M/∂q4, ∂M/∂q5] (∂M/∂q1 = 0).
pub fn mass_matrix_partials(p: &Parameters, t: &Trig) -> [Mat4; 4] {
    InertiaSeries::new(p).partials(t)
}

/// Ṁ = Σ_i (∂M/∂q_i) q̇_i.
pub fn mass_matrix_dot(p: &Parameters, t: &Trig, qd: &Vec4) -> Mat4 {
    let dm = mass_matrix_partials(p, t);
    m_dot(&dm, qd)
}

fn m_dot(dm: &[Mat4; 4], qd: &Vec4) -> Mat4 {
    dm[1] * qd[1] + dm[2] * qd[2] + dm[3] * qd[3]
}

/// The Coriolis/centrifugal matrix C(q, q̇) from the Christoffel symbols of M.
///
/// With E = [∂M/∂q1·q̇, ∂M/∂q2·q̇, ∂M/∂q4·q̇, ∂M/∂q5·q̇] (columns),
/// c_kj = Σ_i ½(∂_i M_kj + ∂_j M_ki − ∂_k M_ij) q̇_i is C = ½(Ṁ + E − Eᵀ).
pub fn coriolis_matrix(p: &Parameters, t: &Trig, qd: &Vec4) -> Mat4 {
    let dm = mass_matrix_partials(p, t);
    let mdot = m_dot(&dm, qd);
    let mut e = Mat4::zeros();
    for (j, dmj) in dm.iter().enumerate() {
        e.set_column(j, &(dmj * qd));
    }
    (mdot + e - e.transpose()) * 0.5
}

/// C(q, q̇) q̇ = Ṁ q̇ − ½ [q̇ᵀ (∂M/∂q_j) q̇]_j (cheaper than forming C).
pub fn coriolis_vector(p: &Parameters, t: &Trig, qd: &Vec4) -> Vec4 {
    coriolis_vector_from_partials(&mass_matrix_partials(p, t), qd)
}

fn coriolis_vector_from_partials(dm: &[Mat4; 4], qd: &Vec4) -> Vec4 {
    let mut v = m_dot(dm, qd) * qd;
    for j in 1..4 {
        v[j] -= 0.5 * qd.dot(&(dm[j] * qd));
    }
    v
}

/// g(q) of Appendix A: g1 = g2 = 0, g3 = ∂P/∂q4, g4 = ∂P/∂q5.
pub fn gravity(p: &Parameters, t: &Trig) -> Vec4 {
    let (t5, t6, t7, t8, t9, t10) = (p.th(5), p.th(6), p.th(7), p.th(8), p.th(9), p.th(10));
    let (t11, t12) = (p.th(11), p.th(12));
    let g = GRAVITY;
    let g4 = -g * (t9 + t12 * L5 + L5 * t11) * t.s_q45 - g * t10 * t.c_q45;
    let g3 = -g * (t9 + t12 * L5 + L5 * t11) * t.s_q45
        - g * (t6 + t8) * t.c_q4
        - g * (t5 + t12 * (L6 + L4) + L4 * t11 + t7) * t.s_q4
        - g * t10 * t.c_q45;
    Vec4::new(0.0, 0.0, g3, g4)
}

/// The potential energy P(q) whose gradient is [`gravity`] (zero level: q4 and q5 pivots'
/// horizontal plane; only differences matter).
pub fn potential_energy(p: &Parameters, q: &Vec4) -> f64 {
    let (t5, t6, t7, t8, t9, t10) = (p.th(5), p.th(6), p.th(7), p.th(8), p.th(9), p.th(10));
    let (t11, t12) = (p.th(11), p.th(12));
    let (s4, c4) = q[2].sin_cos();
    let (s45, c45) = (q[2] + q[3]).sin_cos();
    GRAVITY
        * ((t9 + L5 * (t11 + t12)) * c45 - t10 * s45 - (t6 + t8) * s4
            + (t5 + t7 + L4 * t11 + (L4 + L6) * t12) * c4)
}

/// The kinetic energy ½ q̇ᵀ M(q) q̇ (armature included).
pub fn kinetic_energy(p: &Parameters, q: &Vec4, qd: &Vec4) -> f64 {
    let m = mass_matrix(p, &Trig::new(q));
    0.5 * qd.dot(&(m * qd))
}

/// M, C q̇, g and f at one state with one shared [`Trig`].
pub fn terms(p: &Parameters, q: &Vec4, qd: &Vec4) -> Terms {
    let t = Trig::new(q);
    let dm = InertiaSeries::new(p).partials(&t);
    Terms {
        m: mass_matrix(p, &t),
        c_qd: coriolis_vector_from_partials(&dm, qd),
        g: gravity(p, &t),
        f: friction(p, qd),
    }
}

/// q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q) − f(q̇)), by Cholesky.
///
/// Errors: [`DynamicsError::NonFinite`] for a NaN/infinite input or result,
/// [`DynamicsError::NotPositiveDefinite`] when M(q) has no Cholesky factor.
pub fn forward_dynamics(
    p: &Parameters,
    q: &Vec4,
    qd: &Vec4,
    tau: &Vec4,
) -> Result<Vec4, DynamicsError> {
    check_finite(q, "q")?;
    check_finite(qd, "qd")?;
    check_finite(tau, "tau")?;
    if !p.is_finite() {
        return Err(DynamicsError::NonFinite { quantity: "parameters" });
    }
    terms(p, q, qd).accelerations(q, tau)
}

/// τ = M(q) q̈ + C(q, q̇) q̇ + g(q) + f(q̇).
pub fn inverse_dynamics(p: &Parameters, q: &Vec4, qd: &Vec4, qdd: &Vec4) -> Vec4 {
    let tm = terms(p, q, qd);
    tm.m * qdd + tm.c_qd + tm.g + tm.f
}

/// The smallest eigenvalue of a symmetric 4×4 matrix (e.g. M(q)); allocation-free.
pub fn smallest_eigenvalue(m: &Mat4) -> f64 {
    m.symmetric_eigenvalues().min()
}

fn check_finite(v: &Vec4, quantity: &'static str) -> Result<(), DynamicsError> {
    if v.iter().all(|x| x.is_finite()) {
        Ok(())
    } else {
        Err(DynamicsError::NonFinite { quantity })
    }
}
