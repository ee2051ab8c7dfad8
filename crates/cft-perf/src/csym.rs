//! The dynamics of eq. 2.2 compiled from a symbolic export: `csrc/dynamics_cse.c`, written by
//! `tools/dynamics_codegen.py` (sympy: M(q) of Appendix A with the repairs R1–R4, R8, P1, P3
//! and the armature, C(q, q̇) q̇ from the Christoffel symbols, g = ∇P, f of eq. 2.3;
//! `sympy.cse`; a plain 4×4 Cholesky solve), compiled with -O2 by `build.rs`.
//!
//! Two variants ([`Variant`]): `Trig` keeps every sin/cos argument of the appendix as its
//! own libm call; `Poly` expands all of them to sin/cos of q2, q4, q5 (as `cft_model::Trig`).
//! This module is the only FFI of the crate; it is a benchmark reference, not a model.

use cft_model::{Mat4, Parameters, Vec4};

unsafe extern "C" {
    fn cft_cse_terms_trig(
        q: *const f64,
        qd: *const f64,
        th: *const f64,
        arm: *const f64,
        m: *mut f64,
        cqd: *mut f64,
        g: *mut f64,
        f: *mut f64,
    );
    fn cft_cse_terms_poly(
        q: *const f64,
        qd: *const f64,
        th: *const f64,
        arm: *const f64,
        m: *mut f64,
        cqd: *mut f64,
        g: *mut f64,
        f: *mut f64,
    );
    fn cft_cse_forward_dynamics_trig(
        q: *const f64,
        qd: *const f64,
        tau: *const f64,
        th: *const f64,
        arm: *const f64,
        qdd: *mut f64,
    ) -> i32;
    fn cft_cse_forward_dynamics_poly(
        q: *const f64,
        qd: *const f64,
        tau: *const f64,
        th: *const f64,
        arm: *const f64,
        qdd: *mut f64,
    ) -> i32;
}

/// Which generated function.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Variant {
    /// One libm sin/cos per distinct angle of the appendix.
    Trig,
    /// sin/cos of q2, q4, q5 only; every other angle by the addition theorems.
    Poly,
}

/// M, C q̇, g, f at one state, from the generated C.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CTerms {
    pub m: Mat4,
    pub c_qd: Vec4,
    pub g: Vec4,
    pub f: Vec4,
}

/// The generated M (armature included), C q̇, g and f.
pub fn terms(variant: Variant, p: &Parameters, q: &Vec4, qd: &Vec4) -> CTerms {
    let mut m = [0.0f64; 16];
    let (mut c_qd, mut g, mut f) = ([0.0f64; 4], [0.0f64; 4], [0.0f64; 4]);
    let function = match variant {
        Variant::Trig => cft_cse_terms_trig,
        Variant::Poly => cft_cse_terms_poly,
    };
    // SAFETY: the generated function reads q[0..4], qd[0..4], th[0..32], arm[0..4] and writes
    // m[0..16], cqd/g/f[0..4] only (see csrc/dynamics_cse.c); every pointer is to a live,
    // distinct array of at least that length (nalgebra's 4-vectors are contiguous).
    unsafe {
        function(
            q.as_ptr(),
            qd.as_ptr(),
            p.theta.as_ptr(),
            p.armature.as_ptr(),
            m.as_mut_ptr(),
            c_qd.as_mut_ptr(),
            g.as_mut_ptr(),
            f.as_mut_ptr(),
        )
    };
    CTerms {
        m: Mat4::from_row_slice(&m),
        c_qd: Vec4::from(c_qd),
        g: Vec4::from(g),
        f: Vec4::from(f),
    }
}

/// q̈ = M⁻¹ (τ − C q̇ − g − f) from the generated C; `None` if M is not positive definite.
#[inline]
pub fn forward_dynamics(
    variant: Variant,
    p: &Parameters,
    q: &Vec4,
    qd: &Vec4,
    tau: &Vec4,
) -> Option<Vec4> {
    let mut qdd = [0.0f64; 4];
    let function = match variant {
        Variant::Trig => cft_cse_forward_dynamics_trig,
        Variant::Poly => cft_cse_forward_dynamics_poly,
    };
    // SAFETY: the generated function reads q, qd, tau [0..4], th[0..32], arm[0..4] and writes
    // qdd[0..4] only; every pointer is to a live array of at least that length.
    let status = unsafe {
        function(
            q.as_ptr(),
            qd.as_ptr(),
            tau.as_ptr(),
            p.theta.as_ptr(),
            p.armature.as_ptr(),
            qdd.as_mut_ptr(),
        )
    };
    (status == 0).then(|| Vec4::from(qdd))
}

#[cfg(test)]
mod tests {
    use super::*;
    use cft_model::Robot;

    /// Deterministic pseudo-random numbers in [−1, 1) (no dependency).
    fn uniform(state: &mut u64) -> f64 {
        *state = state.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        ((*state >> 11) as f64 / (1u64 << 53) as f64) * 2.0 - 1.0
    }

    #[test]
    fn generated_c_terms_equal_cft_model_terms_at_random_states() {
        let mut seed = 2004;
        for robot in [Robot::One, Robot::Two] {
            let p = Parameters::table_b1(robot);
            for _ in 0..200 {
                let q = Vec4::from_fn(|_, _| 3.0 * uniform(&mut seed));
                let qd = Vec4::from_fn(|_, _| 2.0 * uniform(&mut seed));
                let rust = cft_model::terms(&p, &q, &qd);
                for variant in [Variant::Trig, Variant::Poly] {
                    let c = terms(variant, &p, &q, &qd);
                    let close =
                        |a: f64, b: f64, scale: f64| (a - b).abs() <= 1e-11 * scale.max(1.0);
                    let m_scale = rust.m.abs().max();
                    assert!(
                        rust.m.iter().zip(c.m.iter()).all(|(a, b)| close(*a, *b, m_scale)),
                        "{variant:?} M at q = {q:?}"
                    );
                    for (name, a, b) in
                        [("C qd", rust.c_qd, c.c_qd), ("g", rust.g, c.g), ("f", rust.f, c.f)]
                    {
                        let scale = a.abs().max();
                        assert!(
                            a.iter().zip(b.iter()).all(|(x, y)| close(*x, *y, scale)),
                            "{variant:?} {name}: {a} vs {b}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn generated_c_forward_dynamics_equals_cft_model_forward_dynamics() {
        let mut seed = 7;
        let p = Parameters::table_b1(Robot::One);
        for _ in 0..200 {
            let q = Vec4::from_fn(|_, _| 3.0 * uniform(&mut seed));
            let qd = Vec4::from_fn(|_, _| 2.0 * uniform(&mut seed));
            let tau = Vec4::from_fn(|_, _| 20.0 * uniform(&mut seed));
            let rust = cft_model::forward_dynamics(&p, &q, &qd, &tau);
            for variant in [Variant::Trig, Variant::Poly] {
                let c = forward_dynamics(variant, &p, &q, &qd, &tau);
                match (&rust, c) {
                    (Ok(a), Some(b)) => {
                        let scale = a.abs().max().max(1.0);
                        assert!(
                            (a - b).abs().max() <= 1e-9 * scale,
                            "{variant:?} at q = {q:?}: {a} vs {b}"
                        );
                    }
                    (Err(_), None) => {}
                    (a, b) => panic!("{variant:?} at q = {q:?}: Rust {a:?}, C {b:?}"),
                }
            }
        }
    }
}
