//! [`Dynamics`]: eq. 2.2 with everything that depends on the parameters only computed once.
//!
//! The free functions of [`crate::dynamics`] are the reference path: M(q) typed entry by entry
//! as Appendix A prints it (`mass::printed`, after R1–R4, R8, P1, P3), C(q, q̇) from four dense
//! ∂M/∂q_i and the Christoffel symbols, f of eq. 2.3 with libm `tanh`. [`Dynamics`] computes the
//! same quantities (equal to rounding; checked in the tests) from one representation, the
//! harmonic series of `mass::InertiaSeries`, built once from θ1..θ12 and the armature:
//!
//! - M(q): every entry of the (q2, q4, q5) block is c0 + Σ_h s_h sin φ_h + c_h cos φ_h over the
//!   six harmonics φ = [q5, q4, q4+q5, 2q4, 2q4+q5, 2q4+2q5] (the armature folded into c0);
//!   M₁₂ = sin q2·A₁₂ + cos q2·B₁₂, M₁₃ = cos q2·B₁₃, M₁₄ = cos q2·B₁₄. Only the coefficients
//!   that are structurally non-zero are read (the pattern is checked by a test).
//! - The directional derivative M'_u = Σ_i (∂M/∂q_i) u_i is the same series evaluated with
//!   sin φ_h → ω_h cos φ_h, cos φ_h → −ω_h sin φ_h, where ω_h = n4_h u4 + n5_h u5 (n4, n5 the
//!   multiples of q4, q5 in φ_h), plus the explicit q2 terms of the first row. Ṁ = M'_{q̇}.
//! - ∇_q(uᵀ M w): the velocity products weight the coefficient arrays of every entry into one
//!   series per harmonic, S_h and C_h, so ∂/∂q4 = Σ_h n4_h (S_h cos φ_h − C_h sin φ_h) (and
//!   likewise q5) needs one derivative per harmonic instead of four dense 4×4 partials.
//! - C(q, q̇) q̇ = Ṁ q̇ − ½ ∇_q(q̇ᵀ M q̇), and for any v the Christoffel product
//!   C(q, q̇) v = ½ (Ṁ v + M'_v q̇ − ∇_q(vᵀ M q̇)), i.e. C = ½(Ṁ + E − Eᵀ) with
//!   E = [∂M/∂q_j q̇]_j as in [`crate::coriolis_matrix`] (E v = M'_v q̇, Eᵀ v = ∇_q(vᵀ M q̇)).
//! - g(q) of Appendix A with its two constant groups precomputed.
//! - f(q̇) of eq. 2.3 with tanh in the exponential form the report prints (R9),
//!   1 − 2/(1 + e^{2x}), written so that it is finite for every input and keeps full relative
//!   accuracy near x = 0 ([`tanh_exp_form`]).
//! - M q̈ = rhs by a hand-written 4×4 LDLᵀ factorisation ([`MassFactor`]); a non-positive pivot
//!   is reported as [`DynamicsError::NotPositiveDefinite`] with the smallest eigenvalue.
//!
//! The same evaluation over any [`crate::Real`] scalar (e.g. [`crate::Dual`] numbers, for
//! exact derivatives by forward-mode automatic differentiation) is module `generic`:
//! [`Dynamics::forward_dynamics_real`], [`Dynamics::inverse_dynamics_real`].
//!
//! Fixed-size values only; nothing allocates.

use super::mass::InertiaSeries;
use super::{DynamicsError, Terms, smallest_eigenvalue};
use crate::dual::Real;
use crate::parameters::{GRAVITY, L4, L5, L6, Parameters};
use crate::{Mat4, Regressor, Trig, Vec4};

/// Below this |x|, [`tanh_exp_form`] uses `expm1` (relative accuracy near 0); above, one `exp`.
const TANH_EXPM1_BELOW: f64 = 1.0;

/// tanh(x) in the exponential form of eq. 2.3 as printed, 1 − 2/(1 + e^{2x}) (R9), rearranged
/// with e = e^{−2|x|} ∈ (0, 1] so that nothing overflows:
/// tanh x = sign(x)·(1 − 2e/(1 + e)) for |x| ≥ 1, and, where 1 − e would cancel,
/// tanh x = sign(x)·(−m/(2 + m)) with m = e^{−2|x|} − 1 from `expm1`.
///
/// Finite for every finite or infinite x (±1 for |x| ≳ 19, exactly 0 at 0, odd); NaN stays
/// NaN. Agrees with libm `tanh` to ~1 ulp relative (tested).
#[inline]
pub fn tanh_exp_form(x: f64) -> f64 {
    let a = x.abs();
    let t = if a >= TANH_EXPM1_BELOW {
        let e = (-2.0 * a).exp();
        1.0 - 2.0 * e / (1.0 + e)
    } else {
        let m = (-2.0 * a).exp_m1();
        -m / (2.0 + m)
    };
    t.copysign(x)
}

/// A symmetric 4×4 matrix by its upper triangle (row-major: 00 01 02 03 11 12 13 22 23 33).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Sym4 {
    a: [f64; 10],
}

impl Sym4 {
    #[inline(always)]
    fn mul_vec(&self, x: &Vec4) -> Vec4 {
        let a = &self.a;
        Vec4::new(
            a[0] * x[0] + a[1] * x[1] + a[2] * x[2] + a[3] * x[3],
            a[1] * x[0] + a[4] * x[1] + a[5] * x[2] + a[6] * x[3],
            a[2] * x[0] + a[5] * x[1] + a[7] * x[2] + a[8] * x[3],
            a[3] * x[0] + a[6] * x[1] + a[8] * x[2] + a[9] * x[3],
        )
    }

    #[inline(always)]
    fn to_mat4(self) -> Mat4 {
        let a = self.a;
        Mat4::new(
            a[0], a[1], a[2], a[3], //
            a[1], a[4], a[5], a[6], //
            a[2], a[5], a[7], a[8], //
            a[3], a[6], a[8], a[9],
        )
    }

    /// M = L D Lᵀ (unit lower L); `None` unless every pivot is > 0 (so also for NaN).
    // `!(d > 0.0)` is deliberate: it is true for NaN pivots as well as for d ≤ 0.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    #[inline(always)]
    fn ldlt(&self) -> Option<MassFactor> {
        let a = &self.a;
        let d0 = a[0];
        if !(d0 > 0.0) {
            return None;
        }
        let i0 = 1.0 / d0;
        let (l10, l20, l30) = (a[1] * i0, a[2] * i0, a[3] * i0);
        let d1 = a[4] - l10 * a[1];
        if !(d1 > 0.0) {
            return None;
        }
        let i1 = 1.0 / d1;
        let t21 = a[5] - l20 * a[1];
        let t31 = a[6] - l30 * a[1];
        let (l21, l31) = (t21 * i1, t31 * i1);
        let d2 = a[7] - l20 * a[2] - l21 * t21;
        if !(d2 > 0.0) {
            return None;
        }
        let i2 = 1.0 / d2;
        let t32 = a[8] - l30 * a[2] - l31 * t21;
        let l32 = t32 * i2;
        let d3 = a[9] - l30 * a[3] - l31 * t31 - l32 * t32;
        if !(d3 > 0.0) {
            return None;
        }
        Some(MassFactor { l: [l10, l20, l21, l30, l31, l32], inv_d: [i0, i1, i2, 1.0 / d3] })
    }
}

impl Sym4 {
    /// The smallest pivot of the LDLᵀ factorisation, by the arithmetic of [`Sym4::ldlt`]:
    /// the first pivot that is not > 0 if there is one (the later ones do not exist), the
    /// smallest of the four otherwise. So it is > 0 exactly when `ldlt` succeeds.
    #[allow(clippy::neg_cmp_op_on_partial_ord)]
    fn smallest_pivot(&self) -> f64 {
        let a = &self.a;
        let d0 = a[0];
        if !(d0 > 0.0) {
            return d0;
        }
        let i0 = 1.0 / d0;
        let (l10, l20, l30) = (a[1] * i0, a[2] * i0, a[3] * i0);
        let d1 = a[4] - l10 * a[1];
        if !(d1 > 0.0) {
            return d1;
        }
        let i1 = 1.0 / d1;
        let t21 = a[5] - l20 * a[1];
        let t31 = a[6] - l30 * a[1];
        let (l21, l31) = (t21 * i1, t31 * i1);
        let d2 = a[7] - l20 * a[2] - l21 * t21;
        if !(d2 > 0.0) {
            return d2;
        }
        let i2 = 1.0 / d2;
        let t32 = a[8] - l30 * a[2] - l31 * t21;
        let l32 = t32 * i2;
        let d3 = a[9] - l30 * a[3] - l31 * t31 - l32 * t32;
        d0.min(d1).min(d2).min(d3)
    }
}

/// The factorisation M(q) = L D Lᵀ of a positive definite mass matrix (L unit lower
/// triangular, D diagonal > 0), as returned by [`Dynamics::forward_dynamics_factored`]: keeps
/// M(q)⁻¹ at hand, e.g. for an integrator that only changes τ (M⁻¹ Δτ for 32 flops).
/// Over [`crate::Dual`] scalars (from [`Dynamics::forward_dynamics_real`]) it carries the
/// derivatives of the factor.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MassFactor<S = f64> {
    /// Strict lower triangle of L, row by row: l10, l20, l21, l30, l31, l32.
    l: [S; 6],
    /// 1 / D_ii.
    inv_d: [S; 4],
}

impl<S: Real> MassFactor<S> {
    /// The factor from the strict lower triangle of L (row by row) and 1 / D_ii.
    #[inline(always)]
    pub(super) fn from_parts(l: [S; 6], inv_d: [S; 4]) -> Self {
        MassFactor { l, inv_d }
    }

    /// The strict lower triangle of L, row by row.
    #[inline(always)]
    pub(super) fn lower(&self) -> [S; 6] {
        self.l
    }

    /// 1 / D_ii.
    #[inline(always)]
    pub(super) fn inverse_pivots(&self) -> [S; 4] {
        self.inv_d
    }

    /// The values of the factor (for a factor over [`crate::Dual`]: the `f64` factor of the
    /// same M, bit for bit).
    pub fn value(&self) -> MassFactor {
        MassFactor { l: self.l.map(Real::re), inv_d: self.inv_d.map(Real::re) }
    }
}

impl MassFactor {
    /// x = M⁻¹ b.
    #[inline]
    pub fn solve(&self, b: &Vec4) -> Vec4 {
        let [l10, l20, l21, l30, l31, l32] = self.l;
        let y0 = b[0];
        let y1 = b[1] - l10 * y0;
        let y2 = b[2] - l20 * y0 - l21 * y1;
        let y3 = b[3] - l30 * y0 - l31 * y1 - l32 * y2;
        let x3 = y3 * self.inv_d[3];
        let x2 = y2 * self.inv_d[2] - l32 * x3;
        let x1 = y1 * self.inv_d[1] - l21 * x2 - l31 * x3;
        let x0 = y0 * self.inv_d[0] - l10 * x1 - l20 * x2 - l30 * x3;
        Vec4::new(x0, x1, x2, x3)
    }

    /// The pivots D_ii of M = L D Lᵀ (all > 0; their product is det M).
    pub fn pivots(&self) -> Vec4 {
        Vec4::from_fn(|i, _| 1.0 / self.inv_d[i])
    }

    /// M = L D Lᵀ reassembled (for checks).
    pub fn matrix(&self) -> Mat4 {
        let [l10, l20, l21, l30, l31, l32] = self.l;
        let l = Mat4::new(
            1.0, 0.0, 0.0, 0.0, //
            l10, 1.0, 0.0, 0.0, //
            l20, l21, 1.0, 0.0, //
            l30, l31, l32, 1.0,
        );
        l * Mat4::from_diagonal(&self.pivots()) * l.transpose()
    }
}

/// sin q2, cos q2 and the six (q4, q5) harmonics, by the same addition theorems as [`Trig`].
#[derive(Clone, Copy)]
struct Angles {
    s2: f64,
    c2: f64,
    sh: [f64; 6],
    ch: [f64; 6],
}

impl Angles {
    #[inline(always)]
    fn new(q: &Vec4) -> Self {
        let (s2, c2) = q[1].sin_cos();
        let (s4, c4) = q[2].sin_cos();
        let (s5, c5) = q[3].sin_cos();
        let (sh, ch) = crate::trig::harmonics(s4, c4, s5, c5);
        Angles { s2, c2, sh, ch }
    }

    #[inline(always)]
    fn from_trig(t: &Trig) -> Self {
        Angles { s2: t.s_q2, c2: t.c_q2, sh: t.harmonic_sines(), ch: t.harmonic_cosines() }
    }
}

/// The q2-free series values: A₁₂, B₁₃, B₁₄ and the (q2, q4, q5) block of M (or of M'_u).
#[derive(Clone, Copy)]
struct Block {
    a12: f64,
    b13: f64,
    b14: f64,
    m22: f64,
    m23: f64,
    m24: f64,
    m33: f64,
    m34: f64,
    m44: f64,
}

/// Structurally non-zero harmonics (bit h) of the sine and cosine coefficients of each series,
/// in the order a12, b13, b14, m22, m23, m24, m33, m34, m44; the fast path reads only these.
#[cfg(test)]
pub(crate) const SPARSITY: [(u8, u8); 9] = [
    (0b000110, 0b000110), // A₁₂: q4, q4+q5
    (0b000110, 0b000110), // B₁₃
    (0b000100, 0b000100), // B₁₄: q4+q5
    (0b111111, 0b111111), // M₂₂: all
    (0b000010, 0b000110), // M₂₃: sin q4, cos q4, cos(q4+q5)
    (0b000000, 0b000100), // M₂₄: cos(q4+q5)
    (0b111001, 0b111001), // M₃₃: q5, 2q4, 2q4+q5, 2q4+2q5
    (0b110001, 0b110001), // M₃₄: q5, 2q4+q5, 2q4+2q5
    (0b100000, 0b100000), // M₄₄: 2q4+2q5
];

/// Multiples of q4 and q5 in the harmonics [q5, q4, q4+q5, 2q4, 2q4+q5, 2q4+2q5].
const N4: [f64; 6] = [0.0, 1.0, 1.0, 2.0, 2.0, 2.0];
const N5: [f64; 6] = [1.0, 0.0, 1.0, 0.0, 1.0, 2.0];

/// M(q) q̈ + C(q, q̇) q̇ + g(q) + f(q̇) = τ (eq. 2.2, Appendix A, f of eq. 2.3) with every
/// parameter-only quantity precomputed once from a [`Parameters`]: the harmonic series of M
/// (armature included), the gravity groups, the friction coefficients and widths, and whether
/// the parameters are finite. `Copy`, fixed size, no allocation; build it once per parameter
/// set and evaluate it as often as needed.
///
/// Equal to the free functions ([`crate::forward_dynamics`], [`crate::mass_matrix`],
/// [`crate::coriolis_matrix`], [`crate::gravity`], [`crate::friction()`], …) to rounding; see the
/// module documentation for how it is organised.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dynamics {
    /// Series of M with the armature added to the constant terms of the diagonal.
    pub(super) s: InertiaSeries,
    /// g4 = −ga sin(q4+q5) − gb cos(q4+q5); g3 = g4 − gc cos q4 − gd sin q4.
    pub(super) ga: f64,
    pub(super) gb: f64,
    pub(super) gc: f64,
    pub(super) gd: f64,
    /// B_v, B_f1, B_f2, w_1, w_2 per joint (θ13..θ32).
    pub(super) bv: [f64; 4],
    pub(super) bf1: [f64; 4],
    pub(super) bf2: [f64; 4],
    pub(super) w1: [f64; 4],
    pub(super) w2: [f64; 4],
    /// Every θ and armature value is finite.
    pub(super) finite: bool,
}

impl Dynamics {
    /// Precomputes everything that depends on `p` only.
    pub fn new(p: &Parameters) -> Self {
        let mut s = InertiaSeries::new(p);
        s.m11 += p.armature[0];
        s.m22.c0 += p.armature[1];
        s.m33.c0 += p.armature[2];
        s.m44.c0 += p.armature[3];
        let (t5, t6, t7, t8, t9, t10) = (p.th(5), p.th(6), p.th(7), p.th(8), p.th(9), p.th(10));
        let (t11, t12) = (p.th(11), p.th(12));
        let th4 = |k: usize| [p.theta[k], p.theta[k + 1], p.theta[k + 2], p.theta[k + 3]];
        Dynamics {
            s,
            ga: GRAVITY * (t9 + t12 * L5 + L5 * t11),
            gb: GRAVITY * t10,
            gc: GRAVITY * (t6 + t8),
            gd: GRAVITY * (t5 + t12 * (L6 + L4) + L4 * t11 + t7),
            bv: th4(12),
            bf1: th4(16),
            bf2: th4(20),
            w1: th4(24),
            w2: th4(28),
            finite: p.is_finite(),
        }
    }

    /// True when every parameter it was built from is finite.
    pub fn parameters_are_finite(&self) -> bool {
        self.finite
    }

    /// The series values at the given harmonics (with the constant terms or without).
    #[inline(always)]
    fn block<const WITH_CONST: bool>(&self, sh: &[f64; 6], ch: &[f64; 6]) -> Block {
        let s = &self.s;
        let c0 = |c: f64, sum: f64| if WITH_CONST { c + sum } else { sum };
        let a12 = c0(
            s.a12.c0,
            s.a12.s[1] * sh[1] + s.a12.c[1] * ch[1] + s.a12.s[2] * sh[2] + s.a12.c[2] * ch[2],
        );
        let b13 = s.b13.s[1] * sh[1] + s.b13.c[1] * ch[1] + s.b13.s[2] * sh[2] + s.b13.c[2] * ch[2];
        let b14 = s.b14.s[2] * sh[2] + s.b14.c[2] * ch[2];
        let m = &s.m22;
        let m22 = c0(
            m.c0,
            (m.s[0] * sh[0] + m.c[0] * ch[0])
                + (m.s[1] * sh[1] + m.c[1] * ch[1])
                + (m.s[2] * sh[2] + m.c[2] * ch[2])
                + (m.s[3] * sh[3] + m.c[3] * ch[3])
                + (m.s[4] * sh[4] + m.c[4] * ch[4])
                + (m.s[5] * sh[5] + m.c[5] * ch[5]),
        );
        let m23 = s.m23.s[1] * sh[1] + s.m23.c[1] * ch[1] + s.m23.c[2] * ch[2];
        let m24 = s.m24.c[2] * ch[2];
        let m = &s.m33;
        let m33 = c0(
            m.c0,
            (m.s[0] * sh[0] + m.c[0] * ch[0])
                + (m.s[3] * sh[3] + m.c[3] * ch[3])
                + (m.s[4] * sh[4] + m.c[4] * ch[4])
                + (m.s[5] * sh[5] + m.c[5] * ch[5]),
        );
        let m = &s.m34;
        let m34 = c0(
            m.c0,
            (m.s[0] * sh[0] + m.c[0] * ch[0])
                + (m.s[4] * sh[4] + m.c[4] * ch[4])
                + (m.s[5] * sh[5] + m.c[5] * ch[5]),
        );
        let m44 = c0(s.m44.c0, s.m44.s[5] * sh[5] + s.m44.c[5] * ch[5]);
        Block { a12, b13, b14, m22, m23, m24, m33, m34, m44 }
    }

    /// M(q) from the series values at q.
    #[inline(always)]
    fn assemble(&self, a: &Angles, b: &Block) -> Sym4 {
        Sym4 {
            a: [
                self.s.m11,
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
    fn rate(&self, a: &Angles, b: &Block, u: &Vec4) -> Sym4 {
        let (u4, u5) = (u[2], u[3]);
        let u45 = u4 + u5;
        let w = [u5, u4, u45, 2.0 * u4, 2.0 * u4 + u5, 2.0 * u45];
        let mut sd = [0.0; 6];
        let mut cd = [0.0; 6];
        for h in 0..6 {
            sd[h] = w[h] * a.ch[h];
            cd[h] = -w[h] * a.sh[h];
        }
        let d = self.block::<false>(&sd, &cd);
        let u2 = u[1];
        Sym4 {
            a: [
                0.0,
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
    fn bilinear_gradient(&self, a: &Angles, b: &Block, u: &Vec4, w: &Vec4) -> Vec4 {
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
        let mut dh = [0.0; 6];
        for h in 0..6 {
            dh[h] = sw[h] * a.ch[h] - cw[h] * a.sh[h];
        }
        let mut g4 = 0.0;
        let mut g5 = 0.0;
        for h in 0..6 {
            g4 += N4[h] * dh[h];
            g5 += N5[h] * dh[h];
        }
        Vec4::new(0.0, g2, g4, g5)
    }

    /// C(q, q̇) q̇ = Ṁ q̇ − ½ ∇_q(q̇ᵀ M q̇).
    #[inline(always)]
    fn coriolis_qd(&self, a: &Angles, b: &Block, qd: &Vec4) -> Vec4 {
        let mdot = self.rate(a, b, qd);
        mdot.mul_vec(qd) - 0.5 * self.bilinear_gradient(a, b, qd, qd)
    }

    /// C(q, q̇) v = ½ (Ṁ v + M'_v q̇ − ∇_q(vᵀ M q̇)).
    #[inline(always)]
    fn coriolis_v(&self, a: &Angles, b: &Block, qd: &Vec4, v: &Vec4) -> Vec4 {
        let mdot_v = self.rate(a, b, qd).mul_vec(v);
        let mv_qd = self.rate(a, b, v).mul_vec(qd);
        0.5 * (mdot_v + mv_qd - self.bilinear_gradient(a, b, v, qd))
    }

    #[inline(always)]
    fn gravity_at(&self, s4: f64, c4: f64, s45: f64, c45: f64) -> Vec4 {
        let g4 = -self.ga * s45 - self.gb * c45;
        let g3 = g4 - self.gc * c4 - self.gd * s4;
        Vec4::new(0.0, 0.0, g3, g4)
    }

    /// M(q) of Appendix A (repaired) plus the armature; equals [`crate::mass_matrix`].
    #[inline]
    pub fn mass_matrix(&self, t: &Trig) -> Mat4 {
        let a = Angles::from_trig(t);
        self.assemble(&a, &self.block::<true>(&a.sh, &a.ch)).to_mat4()
    }

    /// Ṁ(q, q̇) = Σ_i (∂M/∂q_i) q̇_i; equals [`crate::mass_matrix_dot`].
    pub fn mass_matrix_dot(&self, t: &Trig, qd: &Vec4) -> Mat4 {
        let a = Angles::from_trig(t);
        let b = self.block::<true>(&a.sh, &a.ch);
        self.rate(&a, &b, qd).to_mat4()
    }

    /// C(q, q̇) q̇ (Christoffel C, Appendix A); equals [`crate::coriolis_vector`].
    #[inline]
    pub fn coriolis_vector(&self, t: &Trig, qd: &Vec4) -> Vec4 {
        let a = Angles::from_trig(t);
        let b = self.block::<true>(&a.sh, &a.ch);
        self.coriolis_qd(&a, &b, qd)
    }

    /// C(q, q̇) v with the Christoffel matrix C of [`crate::coriolis_matrix`] (for v ≠ q̇ this is
    /// not the same as C(q, v) v or C(q, q̇) q̇): equals `coriolis_matrix(p, t, qd) * v`.
    #[inline]
    pub fn coriolis_times(&self, t: &Trig, qd: &Vec4, v: &Vec4) -> Vec4 {
        let a = Angles::from_trig(t);
        let b = self.block::<true>(&a.sh, &a.ch);
        self.coriolis_v(&a, &b, qd, v)
    }

    /// The matrix C(q, q̇) = ½(Ṁ + E − Eᵀ) (four products C e_j); equals
    /// [`crate::coriolis_matrix`]. Prefer [`Dynamics::coriolis_times`] for one product.
    pub fn coriolis_matrix(&self, t: &Trig, qd: &Vec4) -> Mat4 {
        let a = Angles::from_trig(t);
        let b = self.block::<true>(&a.sh, &a.ch);
        let mut c = Mat4::zeros();
        for j in 0..4 {
            let e = Vec4::from_fn(|i, _| if i == j { 1.0 } else { 0.0 });
            c.set_column(j, &self.coriolis_v(&a, &b, qd, &e));
        }
        c
    }

    /// g(q) of Appendix A; equals [`crate::gravity`].
    #[inline]
    pub fn gravity(&self, t: &Trig) -> Vec4 {
        self.gravity_at(t.s_q4, t.c_q4, t.s_q45, t.c_q45)
    }

    /// f(q̇) of eq. 2.3 (R9, R10) with [`tanh_exp_form`]; equals [`crate::friction()`] to ~1 ulp
    /// of the friction scale.
    #[inline]
    pub fn friction(&self, qd: &Vec4) -> Vec4 {
        Vec4::from_fn(|j, _| {
            let v = qd[j];
            self.bv[j] * v
                + self.bf1[j] * tanh_exp_form(self.w1[j] * v)
                + self.bf2[j] * tanh_exp_form(self.w2[j] * v)
        })
    }

    /// The regressor W(q̇) of eq. 3.11 (f = W θ_lin) with the widths θ25..θ32 of the
    /// parameters and [`tanh_exp_form`]; equals [`crate::friction_regressor`] to ~1 ulp.
    pub fn friction_regressor(&self, qd: &Vec4) -> Regressor {
        let mut w = Regressor::zeros();
        for j in 0..4 {
            w[(j, j)] = qd[j];
            w[(j, 4 + j)] = tanh_exp_form(self.w1[j] * qd[j]);
            w[(j, 8 + j)] = tanh_exp_form(self.w2[j] * qd[j]);
        }
        w
    }

    /// M, C q̇, g and f at one state (as [`crate::terms`]).
    pub fn terms(&self, q: &Vec4, qd: &Vec4) -> Terms {
        let a = Angles::new(q);
        let b = self.block::<true>(&a.sh, &a.ch);
        Terms {
            m: self.assemble(&a, &b).to_mat4(),
            c_qd: self.coriolis_qd(&a, &b, qd),
            g: self.gravity_at(a.sh[1], a.ch[1], a.sh[2], a.ch[2]),
            f: self.friction(qd),
        }
    }

    /// The model-based part of a control law at the configuration of `t`:
    /// [M(q) acc + C(q, qd) v, g(q)] with the Christoffel C, sharing one series evaluation
    /// (the terms of eq. 3.6 without the friction estimate).
    #[inline]
    pub fn inverse_terms(&self, t: &Trig, qd: &Vec4, acc: &Vec4, v: &Vec4) -> (Vec4, Vec4) {
        let a = Angles::from_trig(t);
        let b = self.block::<true>(&a.sh, &a.ch);
        let m = self.assemble(&a, &b);
        let ff = m.mul_vec(acc) + self.coriolis_v(&a, &b, qd, v);
        (ff, self.gravity(t))
    }

    /// τ = M(q) q̈ + C(q, q̇) q̇ + g(q) + f(q̇) (eq. 2.2); equals [`crate::inverse_dynamics`].
    #[inline]
    pub fn inverse_dynamics(&self, q: &Vec4, qd: &Vec4, qdd: &Vec4) -> Vec4 {
        let a = Angles::new(q);
        let b = self.block::<true>(&a.sh, &a.ch);
        self.assemble(&a, &b).mul_vec(qdd)
            + self.coriolis_qd(&a, &b, qd)
            + self.gravity_at(a.sh[1], a.ch[1], a.sh[2], a.ch[2])
            + self.friction(qd)
    }

    /// q̈ = M(q)⁻¹ (τ − C(q, q̇) q̇ − g(q) − f(q̇)) (eq. 2.2), with the error semantics of
    /// [`crate::forward_dynamics`]: [`DynamicsError::NonFinite`] for a non-finite q, q̇, τ (in
    /// that order), parameters or result, [`DynamicsError::NotPositiveDefinite`] (with the
    /// smallest eigenvalue) when M(q) has no LDLᵀ factor with positive pivots.
    #[inline]
    pub fn forward_dynamics(&self, q: &Vec4, qd: &Vec4, tau: &Vec4) -> Result<Vec4, DynamicsError> {
        self.forward_dynamics_factored(q, qd, tau).map(|(qdd, _)| qdd)
    }

    /// [`Dynamics::forward_dynamics`] that also returns the factorisation of M(q), so that a
    /// caller can later compute M(q)⁻¹ Δτ ([`MassFactor::solve`]) without re-evaluating M.
    ///
    /// Always inlined: in the plant FMU's crate, which also holds the FMI runtime's code, LLVM
    /// otherwise stopped inlining it into the plant's right-hand side, unlike in the native
    /// build, and returned the factor through memory (docs/performance.md, section 1).
    #[inline(always)]
    pub fn forward_dynamics_factored(
        &self,
        q: &Vec4,
        qd: &Vec4,
        tau: &Vec4,
    ) -> Result<(Vec4, MassFactor), DynamicsError> {
        check_finite(q, "q")?;
        check_finite(qd, "qd")?;
        check_finite(tau, "tau")?;
        if !self.finite {
            return Err(DynamicsError::NonFinite { quantity: "parameters" });
        }
        let a = Angles::new(q);
        let b = self.block::<true>(&a.sh, &a.ch);
        let m = self.assemble(&a, &b);
        let rhs = tau
            - self.coriolis_qd(&a, &b, qd)
            - self.gravity_at(a.sh[1], a.ch[1], a.sh[2], a.ch[2])
            - self.friction(qd);
        let Some(factor) = m.ldlt() else {
            return Err(not_positive_definite(&m, q));
        };
        let qdd = factor.solve(&rhs);
        if all_finite(&qdd) {
            Ok((qdd, factor))
        } else {
            Err(DynamicsError::NonFinite { quantity: "accelerations" })
        }
    }

    /// ∇_q(uᵀ M(q) w) (component 0, ∂/∂q1, is zero), e.g. ∂K/∂q = ½ ∇_q(q̇ᵀ M q̇) for the
    /// kinetic energy, or ∂λ/∂q = ∇_q(vᵀ M v) for a simple eigenvalue λ of M with unit
    /// eigenvector v.
    pub fn bilinear_gradient_at(&self, t: &Trig, u: &Vec4, w: &Vec4) -> Vec4 {
        let a = Angles::from_trig(t);
        let b = self.block::<true>(&a.sh, &a.ch);
        self.bilinear_gradient(&a, &b, u, w)
    }

    /// The smallest pivot of the LDLᵀ factorisation of M(q) (mixed units: kg for q1,
    /// kg·m² for the rotations), continuous in q while M(q) is positive definite: > 0
    /// exactly when [`Dynamics::forward_dynamics`] factors M(q) (the same arithmetic), and
    /// otherwise the first pivot that is not > 0. An event indicator for leaving the valid
    /// model: it crosses zero where M(q) loses positive definiteness.
    pub fn smallest_pivot(&self, q: &Vec4) -> f64 {
        let a = Angles::new(q);
        self.assemble(&a, &self.block::<true>(&a.sh, &a.ch)).smallest_pivot()
    }

    /// The factorisation of M(q) alone (e.g. to apply M⁻¹ to several right-hand sides).
    pub fn mass_factor(&self, q: &Vec4) -> Result<MassFactor, DynamicsError> {
        let a = Angles::new(q);
        let m = self.assemble(&a, &self.block::<true>(&a.sh, &a.ch));
        m.ldlt().ok_or_else(|| not_positive_definite(&m, q))
    }
}

#[cold]
#[inline(never)]
fn not_positive_definite(m: &Sym4, q: &Vec4) -> DynamicsError {
    DynamicsError::NotPositiveDefinite {
        min_eigenvalue: smallest_eigenvalue(&m.to_mat4()),
        q: [q[0], q[1], q[2], q[3]],
    }
}

/// [`DynamicsError::NotPositiveDefinite`] for the upper triangle `a` of M at `q`.
#[cold]
pub(super) fn not_positive_definite_upper(a: [f64; 10], q: &Vec4) -> DynamicsError {
    not_positive_definite(&Sym4 { a }, q)
}

/// x − x is 0 for finite x and NaN otherwise; the sum is 0 exactly when all four are finite.
// `x - x` is the deliberate branch-free finiteness test described above, not a typo.
#[allow(clippy::eq_op)]
#[inline(always)]
pub(super) fn all_finite(v: &Vec4) -> bool {
    (v[0] - v[0]) + (v[1] - v[1]) + (v[2] - v[2]) + (v[3] - v[3]) == 0.0
}

#[inline(always)]
pub(super) fn check_finite(v: &Vec4, quantity: &'static str) -> Result<(), DynamicsError> {
    if all_finite(v) { Ok(()) } else { Err(DynamicsError::NonFinite { quantity }) }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Robot;

    #[test]
    fn series_coefficients_outside_the_fast_path_sparsity_pattern_are_zero() {
        // The fast path reads only the coefficients in SPARSITY; every other one must be an
        // exact zero for any θ (here: both robots and θ scaled by non-round factors).
        for robot in [Robot::One, Robot::Two] {
            let mut p = Parameters::published(robot);
            for (i, th) in p.theta.iter_mut().take(12).enumerate() {
                *th *= 1.0 + 0.137 * (i as f64 + 1.0);
            }
            let s = InertiaSeries::new(&p);
            let series = [s.a12, s.b13, s.b14, s.m22, s.m23, s.m24, s.m33, s.m34, s.m44];
            for (k, (ser, (smask, cmask))) in series.iter().zip(SPARSITY).enumerate() {
                for h in 0..6 {
                    if smask & (1 << h) == 0 {
                        assert_eq!(ser.s[h], 0.0, "series {k}, sin harmonic {h}");
                    }
                    if cmask & (1 << h) == 0 {
                        assert_eq!(ser.c[h], 0.0, "series {k}, cos harmonic {h}");
                    }
                }
            }
            // b13, b14, m23, m24 have no constant term either (the fast path skips it).
            for ser in [s.b13, s.b14, s.m23, s.m24] {
                assert_eq!(ser.c0, 0.0);
            }
        }
    }
}
