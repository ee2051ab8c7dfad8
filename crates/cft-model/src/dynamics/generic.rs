//! The dynamics of eq. 2.2 over any [`Real`] scalar, for exact derivatives by forward-mode
//! automatic differentiation ([`crate::Dual`]): the same evaluation as the `f64` path of
//! [`Dynamics`] (module `fast`: the harmonic series of Appendix A's M, M'_u, the bilinear
//! gradient, C q̇ = Ṁ q̇ − ½ ∇_q(q̇ᵀ M q̇), g, the friction of eq. 2.3 in exponential form, the
//! LDLᵀ solve), operation for operation, with the parameter coefficients multiplying from
//! the right (`x * c`, for `f64` the same IEEE operation as `c * x`).
//!
//! It is a second copy of that arithmetic, generic, rather than the `f64` path made generic:
//! instantiated at `f64` inside the plant's integrator step, the generic form cost 3.7 %
//! more instructions per step (the same operations, different code), so the `f64` path
//! stays as it was. The tests keep the two from drifting apart: the value part of every dual
//! evaluation equals the `f64` evaluation bit for bit (`tests/dual_dynamics.rs`,
//! and the plant's ODE tests).
//!
//! Fixed-size values only; nothing allocates.

use nalgebra::SVector;

use super::DynamicsError;
use super::fast::{Dynamics, MassFactor, all_finite, check_finite, not_positive_definite_upper};
use crate::dual::Real;

/// A joint-space 4-vector over the scalar `S`.
type V4<S> = SVector<S, 4>;

/// `v · c` component by component.
#[inline(always)]
fn scale<S: Real>(v: V4<S>, c: f64) -> V4<S> {
    v.map(|x| x * c)
}

#[inline(always)]
fn zero<S: Real>() -> S {
    S::constant(0.0)
}

/// Below this |x|, [`tanh_real`] uses `expm1` (as `fast::tanh_exp_form`).
const TANH_EXPM1_BELOW: f64 = 1.0;

/// [`crate::tanh_exp_form`] over any [`Real`] scalar (with a [`crate::Dual`] it also gives
/// the derivative (1 − tanh²) x′).
#[inline]
pub(crate) fn tanh_real<S: Real>(x: S) -> S {
    let a = x.abs();
    let t = if a.re() >= TANH_EXPM1_BELOW {
        let e = (a * -2.0).exp();
        S::constant(1.0) - e * 2.0 / (e + 1.0)
    } else {
        let m = (a * -2.0).exp_m1();
        -m / (m + 2.0)
    };
    t.copysign(x)
}

/// A symmetric 4×4 matrix by its upper triangle (row-major: 00 01 02 03 11 12 13 22 23 33).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct GSym4<S> {
    pub(super) a: [S; 10],
}

impl<S: Real> GSym4<S> {
    #[inline(always)]
    fn mul_vec(&self, x: &V4<S>) -> V4<S> {
        let a = &self.a;
        V4::new(
            a[0] * x[0] + a[1] * x[1] + a[2] * x[2] + a[3] * x[3],
            a[1] * x[0] + a[4] * x[1] + a[5] * x[2] + a[6] * x[3],
            a[2] * x[0] + a[5] * x[1] + a[7] * x[2] + a[8] * x[3],
            a[3] * x[0] + a[6] * x[1] + a[8] * x[2] + a[9] * x[3],
        )
    }

    /// M = L D Lᵀ (unit lower L); `None` unless every pivot is > 0 (so also for NaN).
    // `!(d > 0.0)` is deliberate: it is true for NaN pivots as well as for d ≤ 0.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    #[inline(always)]
    fn ldlt(&self) -> Option<MassFactor<S>> {
        let a = &self.a;
        let d0 = a[0];
        if !(d0.re() > 0.0) {
            return None;
        }
        let i0 = d0.recip();
        let (l10, l20, l30) = (a[1] * i0, a[2] * i0, a[3] * i0);
        let d1 = a[4] - l10 * a[1];
        if !(d1.re() > 0.0) {
            return None;
        }
        let i1 = d1.recip();
        let t21 = a[5] - l20 * a[1];
        let t31 = a[6] - l30 * a[1];
        let (l21, l31) = (t21 * i1, t31 * i1);
        let d2 = a[7] - l20 * a[2] - l21 * t21;
        if !(d2.re() > 0.0) {
            return None;
        }
        let i2 = d2.recip();
        let t32 = a[8] - l30 * a[2] - l31 * t21;
        let l32 = t32 * i2;
        let d3 = a[9] - l30 * a[3] - l31 * t31 - l32 * t32;
        if !(d3.re() > 0.0) {
            return None;
        }
        Some(MassFactor::from_parts([l10, l20, l21, l30, l31, l32], [i0, i1, i2, d3.recip()]))
    }
}

/// The triangular solves of a factor over any [`Real`] scalar.
trait SolveReal<S> {
    fn solve(&self, b: &V4<S>) -> V4<S>;
}

impl<S: Real> SolveReal<S> for MassFactor<S> {
    #[inline(always)]
    fn solve(&self, b: &V4<S>) -> V4<S> {
        let [l10, l20, l21, l30, l31, l32] = self.lower();
        let y0 = b[0];
        let y1 = b[1] - l10 * y0;
        let y2 = b[2] - l20 * y0 - l21 * y1;
        let y3 = b[3] - l30 * y0 - l31 * y1 - l32 * y2;
        let x3 = y3 * self.inverse_pivots()[3];
        let x2 = y2 * self.inverse_pivots()[2] - l32 * x3;
        let x1 = y1 * self.inverse_pivots()[1] - l21 * x2 - l31 * x3;
        let x0 = y0 * self.inverse_pivots()[0] - l10 * x1 - l20 * x2 - l30 * x3;
        V4::new(x0, x1, x2, x3)
    }
}

/// sin q2, cos q2 and the six (q4, q5) harmonics, by the same addition theorems as [`Trig`].
#[derive(Clone, Copy)]
struct GAngles<S> {
    s2: S,
    c2: S,
    sh: [S; 6],
    ch: [S; 6],
}

impl<S: Real> GAngles<S> {
    #[inline(always)]
    fn new(q: &V4<S>) -> Self {
        let (s2, c2) = q[1].sin_cos();
        let (s4, c4) = q[2].sin_cos();
        let (s5, c5) = q[3].sin_cos();
        let (sh, ch) = harmonics(s4, c4, s5, c5);
        GAngles { s2, c2, sh, ch }
    }
}

/// The six (q4, q5) harmonics by the addition theorems of `trig::harmonics`, over `S`
/// (`2.0 * x` written `x * 2.0`, the same IEEE operation).
#[inline(always)]
fn harmonics<S: Real>(s4: S, c4: S, s5: S, c5: S) -> ([S; 6], [S; 6]) {
    let s45 = s4 * c5 + c4 * s5;
    let c45 = c4 * c5 - s4 * s5;
    let s2q4 = s4 * 2.0 * c4;
    let c2q4 = c4 * c4 - s4 * s4;
    let s2q4q5 = s4 * c45 + c4 * s45;
    let c2q4q5 = c4 * c45 - s4 * s45;
    let s2q45 = s45 * 2.0 * c45;
    let c2q45 = c45 * c45 - s45 * s45;
    ([s5, s4, s45, s2q4, s2q4q5, s2q45], [c5, c4, c45, c2q4, c2q4q5, c2q45])
}

/// The q2-free series values: A₁₂, B₁₃, B₁₄ and the (q2, q4, q5) block of M (or of M'_u).
#[derive(Clone, Copy)]
struct GBlock<S> {
    a12: S,
    b13: S,
    b14: S,
    m22: S,
    m23: S,
    m24: S,
    m33: S,
    m34: S,
    m44: S,
}

/// Multiples of q4 and q5 in the harmonics [q5, q4, q4+q5, 2q4, 2q4+q5, 2q4+2q5].
const N4: [f64; 6] = [0.0, 1.0, 1.0, 2.0, 2.0, 2.0];
const N5: [f64; 6] = [1.0, 0.0, 1.0, 0.0, 1.0, 2.0];

impl Dynamics {
    /// The series values at the given harmonics (with the constant terms or without).
    #[inline(always)]
    fn g_block<S: Real, const WITH_CONST: bool>(&self, sh: &[S; 6], ch: &[S; 6]) -> GBlock<S> {
        let s = &self.s;
        let c0 = |c: f64, sum: S| if WITH_CONST { sum + c } else { sum };
        let a12 = c0(
            s.a12.c0,
            sh[1] * s.a12.s[1] + ch[1] * s.a12.c[1] + sh[2] * s.a12.s[2] + ch[2] * s.a12.c[2],
        );
        let b13 = sh[1] * s.b13.s[1] + ch[1] * s.b13.c[1] + sh[2] * s.b13.s[2] + ch[2] * s.b13.c[2];
        let b14 = sh[2] * s.b14.s[2] + ch[2] * s.b14.c[2];
        let m = &s.m22;
        let m22 = c0(
            m.c0,
            (sh[0] * m.s[0] + ch[0] * m.c[0])
                + (sh[1] * m.s[1] + ch[1] * m.c[1])
                + (sh[2] * m.s[2] + ch[2] * m.c[2])
                + (sh[3] * m.s[3] + ch[3] * m.c[3])
                + (sh[4] * m.s[4] + ch[4] * m.c[4])
                + (sh[5] * m.s[5] + ch[5] * m.c[5]),
        );
        let m23 = sh[1] * s.m23.s[1] + ch[1] * s.m23.c[1] + ch[2] * s.m23.c[2];
        let m24 = ch[2] * s.m24.c[2];
        let m = &s.m33;
        let m33 = c0(
            m.c0,
            (sh[0] * m.s[0] + ch[0] * m.c[0])
                + (sh[3] * m.s[3] + ch[3] * m.c[3])
                + (sh[4] * m.s[4] + ch[4] * m.c[4])
                + (sh[5] * m.s[5] + ch[5] * m.c[5]),
        );
        let m = &s.m34;
        let m34 = c0(
            m.c0,
            (sh[0] * m.s[0] + ch[0] * m.c[0])
                + (sh[4] * m.s[4] + ch[4] * m.c[4])
                + (sh[5] * m.s[5] + ch[5] * m.c[5]),
        );
        let m44 = c0(s.m44.c0, sh[5] * s.m44.s[5] + ch[5] * s.m44.c[5]);
        GBlock { a12, b13, b14, m22, m23, m24, m33, m34, m44 }
    }

    /// M(q) from the series values at q.
    #[inline(always)]
    fn g_assemble<S: Real>(&self, a: &GAngles<S>, b: &GBlock<S>) -> GSym4<S> {
        GSym4 {
            a: [
                S::constant(self.s.m11),
                a.s2 * b.a12 + a.c2 * self.s.b12,
                a.c2 * b.b13,
                a.c2 * b.b14,
                b.m22,
                b.m23,
                b.m24,
                b.m33,
                b.m34,
                b.m44,
            ],
        }
    }

    /// M'_u = Σ_i (∂M/∂q_i) u_i (Ṁ for u = q̇); `b` is the series at q (with constants).
    #[inline(always)]
    fn g_rate<S: Real>(&self, a: &GAngles<S>, b: &GBlock<S>, u: &V4<S>) -> GSym4<S> {
        let (u4, u5) = (u[2], u[3]);
        let u45 = u4 + u5;
        let w = [u5, u4, u45, u4 * 2.0, u4 * 2.0 + u5, u45 * 2.0];
        let mut sd = [zero::<S>(); 6];
        let mut cd = [zero::<S>(); 6];
        for h in 0..6 {
            sd[h] = w[h] * a.ch[h];
            cd[h] = -w[h] * a.sh[h];
        }
        let d = self.g_block::<S, false>(&sd, &cd);
        let u2 = u[1];
        GSym4 {
            a: [
                zero(),
                u2 * (a.c2 * b.a12 - a.s2 * self.s.b12) + a.s2 * d.a12,
                a.c2 * d.b13 - u2 * a.s2 * b.b13,
                a.c2 * d.b14 - u2 * a.s2 * b.b14,
                d.m22,
                d.m23,
                d.m24,
                d.m33,
                d.m34,
                d.m44,
            ],
        }
    }

    /// ∇_q (uᵀ M(q) w) (component 0, ∂/∂q1, is zero); `b` is the series at q.
    #[inline(always)]
    fn g_bilinear_gradient<S: Real>(
        &self,
        a: &GAngles<S>,
        b: &GBlock<S>,
        u: &V4<S>,
        w: &V4<S>,
    ) -> V4<S> {
        let s = &self.s;
        // Weights of the entries of M in uᵀ M w (off-diagonal entries count twice).
        let p01 = u[0] * w[1] + u[1] * w[0];
        let p02 = u[0] * w[2] + u[2] * w[0];
        let p03 = u[0] * w[3] + u[3] * w[0];
        let p11 = u[1] * w[1];
        let p12 = u[1] * w[2] + u[2] * w[1];
        let p13 = u[1] * w[3] + u[3] * w[1];
        let p22 = u[2] * w[2];
        let p23 = u[2] * w[3] + u[3] * w[2];
        let p33 = u[3] * w[3];
        // ∂/∂q2 acts on the first row only.
        let g2 = p01 * (a.c2 * b.a12 - a.s2 * s.b12) - a.s2 * (p02 * b.b13 + p03 * b.b14);
        // First-row weights of the q4/q5-dependent series A₁₂, B₁₃, B₁₄.
        let r12 = a.s2 * p01;
        let r13 = a.c2 * p02;
        let r14 = a.c2 * p03;
        // One combined series per harmonic: S_h sin φ_h + C_h cos φ_h.
        let (m22, m33, m34) = (&s.m22, &s.m33, &s.m34);
        let sw = [
            p11 * m22.s[0] + p22 * m33.s[0] + p23 * m34.s[0],
            r12 * s.a12.s[1] + r13 * s.b13.s[1] + p11 * m22.s[1] + p12 * s.m23.s[1],
            r12 * s.a12.s[2] + r13 * s.b13.s[2] + r14 * s.b14.s[2] + p11 * m22.s[2],
            p11 * m22.s[3] + p22 * m33.s[3],
            p11 * m22.s[4] + p22 * m33.s[4] + p23 * m34.s[4],
            p11 * m22.s[5] + p22 * m33.s[5] + p23 * m34.s[5] + p33 * s.m44.s[5],
        ];
        let cw = [
            p11 * m22.c[0] + p22 * m33.c[0] + p23 * m34.c[0],
            r12 * s.a12.c[1] + r13 * s.b13.c[1] + p11 * m22.c[1] + p12 * s.m23.c[1],
            r12 * s.a12.c[2]
                + r13 * s.b13.c[2]
                + r14 * s.b14.c[2]
                + p11 * m22.c[2]
                + p12 * s.m23.c[2]
                + p13 * s.m24.c[2],
            p11 * m22.c[3] + p22 * m33.c[3],
            p11 * m22.c[4] + p22 * m33.c[4] + p23 * m34.c[4],
            p11 * m22.c[5] + p22 * m33.c[5] + p23 * m34.c[5] + p33 * s.m44.c[5],
        ];
        // d/dφ_h of the harmonic h.
        let mut dh = [zero::<S>(); 6];
        for h in 0..6 {
            dh[h] = sw[h] * a.ch[h] - cw[h] * a.sh[h];
        }
        let mut g4 = zero::<S>();
        let mut g5 = zero::<S>();
        for h in 0..6 {
            g4 += dh[h] * N4[h];
            g5 += dh[h] * N5[h];
        }
        V4::new(zero(), g2, g4, g5)
    }

    /// C(q, q̇) q̇ = Ṁ q̇ − ½ ∇_q(q̇ᵀ M q̇).
    #[inline(always)]
    fn g_coriolis_qd<S: Real>(&self, a: &GAngles<S>, b: &GBlock<S>, qd: &V4<S>) -> V4<S> {
        let mdot = self.g_rate(a, b, qd);
        mdot.mul_vec(qd) - scale(self.g_bilinear_gradient(a, b, qd, qd), 0.5)
    }

    #[inline(always)]
    fn g_gravity_at<S: Real>(&self, s4: S, c4: S, s45: S, c45: S) -> V4<S> {
        let g4 = s45 * -self.ga - c45 * self.gb;
        let g3 = g4 - c4 * self.gc - s4 * self.gd;
        V4::new(zero(), zero(), g3, g4)
    }

    /// f(q̇) of eq. 2.3 (R9, R10) with [`tanh_exp_form`]; equals [`crate::friction()`] to ~1 ulp
    /// of the friction scale.
    ///
    /// Generic over the scalar (e.g. [`crate::Dual`] velocities for ∂f/∂q̇).
    #[inline]
    fn g_friction<S: Real>(&self, qd: &V4<S>) -> V4<S> {
        V4::from_fn(|j, _| {
            let v = qd[j];
            v * self.bv[j]
                + tanh_real(v * self.w1[j]) * self.bf1[j]
                + tanh_real(v * self.w2[j]) * self.bf2[j]
        })
    }

    /// τ = M(q) q̈ + C(q, q̇) q̇ + g(q) + f(q̇) (eq. 2.2); equals [`crate::inverse_dynamics`].
    ///
    /// Generic over the scalar: over [`crate::Dual`] it gives the exact derivatives of τ, e.g.
    /// ∂τ/∂(q, q̇) at a fixed q̈.
    #[inline]
    pub fn inverse_dynamics_real<S: Real>(&self, q: &V4<S>, qd: &V4<S>, qdd: &V4<S>) -> V4<S> {
        let a = GAngles::new(q);
        let b = self.g_block::<S, true>(&a.sh, &a.ch);
        self.g_assemble(&a, &b).mul_vec(qdd)
            + self.g_coriolis_qd(&a, &b, qd)
            + self.g_gravity_at(a.sh[1], a.ch[1], a.sh[2], a.ch[2])
            + self.g_friction(qd)
    }

    /// M(q) and τ − C(q, q̇) q̇ − g(q) − f(q̇): the two sides of eq. 2.2 before the solve.
    #[inline(always)]
    fn g_mass_and_rhs<S: Real>(&self, q: &V4<S>, qd: &V4<S>, tau: &V4<S>) -> (GSym4<S>, V4<S>) {
        let a = GAngles::new(q);
        let b = self.g_block::<S, true>(&a.sh, &a.ch);
        let m = self.g_assemble(&a, &b);
        let rhs = tau
            - self.g_coriolis_qd(&a, &b, qd)
            - self.g_gravity_at(a.sh[1], a.ch[1], a.sh[2], a.ch[2])
            - self.g_friction(qd);
        (m, rhs)
    }

    /// [`Dynamics::forward_dynamics_factored`] over any [`Real`] scalar: over
    /// [`crate::Dual`] the accelerations carry their exact derivatives along the seeded
    /// directions of q, q̇ and τ (forward-mode automatic differentiation through M, C q̇, g,
    /// f and the LDLᵀ solve), and the factor carries those of M. The values are the `f64`
    /// evaluation bit for bit; the errors are those of the `f64` path, decided on the
    /// values (the derivatives are not checked: the caller knows what they are).
    pub fn forward_dynamics_real<S: Real>(
        &self,
        q: &V4<S>,
        qd: &V4<S>,
        tau: &V4<S>,
    ) -> Result<(V4<S>, MassFactor<S>), DynamicsError> {
        let values = |v: &V4<S>| v.map(Real::re);
        let (q_re, qd_re, tau_re) = (values(q), values(qd), values(tau));
        check_finite(&q_re, "q")?;
        check_finite(&qd_re, "qd")?;
        check_finite(&tau_re, "tau")?;
        if !self.finite {
            return Err(DynamicsError::NonFinite { quantity: "parameters" });
        }
        let (m, rhs) = self.g_mass_and_rhs(q, qd, tau);
        let Some(factor) = m.ldlt() else {
            let m_re = m.a.map(Real::re);
            return Err(not_positive_definite_upper(m_re, &q_re));
        };
        let qdd = factor.solve(&rhs);
        if !all_finite(&values(&qdd)) {
            return Err(DynamicsError::NonFinite { quantity: "accelerations" });
        }
        Ok((qdd, factor))
    }
}
