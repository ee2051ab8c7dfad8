//! Forward-mode automatic differentiation for the dynamics of eq. 2.2: the [`Real`]
//! scalars the generic evaluation of [`crate::Dynamics`] is written over
//! ([`crate::Dynamics::forward_dynamics_real`], [`crate::Dynamics::inverse_dynamics_real`]),
//! and [`Dual`], a dual number with `N` derivative directions.
//!
//! A dual number a + Σ_i b_i ε_i (ε_i ε_j = 0) carries a value and its derivatives along `N`
//! directions; evaluating M(q), C(q, q̇) q̇, g(q) and f(q̇) of Appendix A and eq. 2.3, and the
//! LDLᵀ solve of eq. 2.2, with duals gives the exact derivatives of the computed expression
//! (no truncation error, no step size: rounding only), e.g. ∂q̈/∂(q, q̇, τ) of the forward
//! dynamics. The value part of a dual evaluation is the `f64` evaluation of the same
//! operations, bit for bit (tested against the `f64` path).
//!
//! Fixed size (`[f64; N]`), `Copy`, no allocation.

use core::fmt::Debug;
use core::ops::{Add, AddAssign, Div, DivAssign, Mul, MulAssign, Neg, Sub, SubAssign};

/// The scalar the dynamics are evaluated in: `f64`, or [`Dual`] for derivatives.
///
/// The arithmetic with an `f64` on the right (`x * c`, `x + c`, `x - c`) is what the
/// parameter-only coefficients of [`crate::Dynamics`] enter by; the operations used are the
/// four of arithmetic and the functions below, each with its exact derivative for [`Dual`].
pub trait Real:
    Copy
    + Debug
    + PartialEq
    + 'static
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Mul<f64, Output = Self>
    + Add<f64, Output = Self>
    + Sub<f64, Output = Self>
    + AddAssign
    + SubAssign
    + MulAssign
    + DivAssign
{
    /// The constant `c` (no derivative).
    fn constant(c: f64) -> Self;
    /// The value (the real part).
    fn re(self) -> f64;
    /// True when the value and every derivative are finite.
    fn is_finite(self) -> bool;
    /// 1 / x.
    fn recip(self) -> Self;
    /// (sin x, cos x).
    fn sin_cos(self) -> (Self, Self);
    /// e^x.
    fn exp(self) -> Self;
    /// e^x − 1.
    fn exp_m1(self) -> Self;
    /// |x| (the sign of the value cleared, as `f64::abs`; the derivative follows the branch).
    fn abs(self) -> Self;
    /// x with the sign of `sign`'s value (as `f64::copysign`).
    fn copysign(self, sign: Self) -> Self;
}

impl Real for f64 {
    #[inline(always)]
    fn constant(c: f64) -> Self {
        c
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        f64::is_finite(self)
    }
    #[inline(always)]
    fn recip(self) -> Self {
        1.0 / self
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        f64::sin_cos(self)
    }
    #[inline(always)]
    fn exp(self) -> Self {
        f64::exp(self)
    }
    #[inline(always)]
    fn exp_m1(self) -> Self {
        f64::exp_m1(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        f64::abs(self)
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        f64::copysign(self, sign)
    }
}

/// A dual number `re + Σ_i eps[i] ε_i` with `N` derivative directions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Dual<const N: usize> {
    /// The value.
    pub re: f64,
    /// The derivatives along the `N` directions.
    pub eps: [f64; N],
}

impl<const N: usize> Dual<N> {
    /// A value with the given derivatives.
    #[inline]
    pub const fn new(re: f64, eps: [f64; N]) -> Self {
        Dual { re, eps }
    }

    /// The independent variable of direction `i`: value `re`, derivative 1 along `i`.
    #[inline]
    pub fn variable(re: f64, i: usize) -> Self {
        let mut eps = [0.0; N];
        eps[i] = 1.0;
        Dual { re, eps }
    }

    /// The derivatives with `f` applied to each.
    #[inline(always)]
    fn map_eps(self, f: impl Fn(f64) -> f64) -> [f64; N] {
        let mut eps = self.eps;
        for e in &mut eps {
            *e = f(*e);
        }
        eps
    }
}

impl<const N: usize> From<f64> for Dual<N> {
    /// The constant `c`.
    #[inline(always)]
    fn from(c: f64) -> Self {
        Dual { re: c, eps: [0.0; N] }
    }
}

impl<const N: usize> Add for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, b: Self) -> Self {
        Dual { re: self.re + b.re, eps: core::array::from_fn(|i| self.eps[i] + b.eps[i]) }
    }
}

impl<const N: usize> Sub for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, b: Self) -> Self {
        Dual { re: self.re - b.re, eps: core::array::from_fn(|i| self.eps[i] - b.eps[i]) }
    }
}

impl<const N: usize> Mul for Dual<N> {
    type Output = Self;
    // The product rule: (a + a′ε)(b + b′ε) = ab + (a′b + ab′)ε.
    #[allow(clippy::suspicious_arithmetic_impl)]
    #[inline(always)]
    fn mul(self, b: Self) -> Self {
        let eps = core::array::from_fn(|i| self.eps[i] * b.re + self.re * b.eps[i]);
        Dual { re: self.re * b.re, eps }
    }
}

impl<const N: usize> Div for Dual<N> {
    type Output = Self;
    // The quotient rule: (a/b)′ = (a′ − (a/b) b′) / b.
    #[allow(clippy::suspicious_arithmetic_impl)]
    #[inline(always)]
    fn div(self, b: Self) -> Self {
        let re = self.re / b.re;
        let eps = core::array::from_fn(|i| (self.eps[i] - re * b.eps[i]) / b.re);
        Dual { re, eps }
    }
}

impl<const N: usize> Neg for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Dual { re: -self.re, eps: self.map_eps(|e| -e) }
    }
}

impl<const N: usize> Mul<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, c: f64) -> Self {
        Dual { re: self.re * c, eps: self.map_eps(|e| e * c) }
    }
}

impl<const N: usize> Add<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, c: f64) -> Self {
        Dual { re: self.re + c, eps: self.eps }
    }
}

impl<const N: usize> Sub<f64> for Dual<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, c: f64) -> Self {
        Dual { re: self.re - c, eps: self.eps }
    }
}

impl<const N: usize> Mul<Dual<N>> for f64 {
    type Output = Dual<N>;
    #[inline(always)]
    fn mul(self, x: Dual<N>) -> Dual<N> {
        x * self
    }
}

macro_rules! assign {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<const N: usize> $tr for Dual<N> {
            #[inline(always)]
            fn $f(&mut self, b: Self) {
                *self = *self $op b;
            }
        }
    };
}
assign!(AddAssign, add_assign, +);
assign!(SubAssign, sub_assign, -);
assign!(MulAssign, mul_assign, *);
assign!(DivAssign, div_assign, /);

impl<const N: usize> Real for Dual<N> {
    #[inline(always)]
    fn constant(c: f64) -> Self {
        Dual { re: c, eps: [0.0; N] }
    }
    #[inline(always)]
    fn re(self) -> f64 {
        self.re
    }
    #[inline]
    fn is_finite(self) -> bool {
        self.re.is_finite() && self.eps.iter().all(|e| e.is_finite())
    }
    #[inline(always)]
    fn recip(self) -> Self {
        let re = 1.0 / self.re;
        let d = -re * re;
        Dual { re, eps: self.map_eps(|e| d * e) }
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = self.re.sin_cos();
        (
            Dual { re: s, eps: self.map_eps(|e| c * e) },
            Dual { re: c, eps: self.map_eps(|e| -s * e) },
        )
    }
    #[inline(always)]
    fn exp(self) -> Self {
        let e = self.re.exp();
        Dual { re: e, eps: self.map_eps(|x| e * x) }
    }
    #[inline(always)]
    fn exp_m1(self) -> Self {
        let d = self.re.exp();
        Dual { re: self.re.exp_m1(), eps: self.map_eps(|x| d * x) }
    }
    #[inline(always)]
    fn abs(self) -> Self {
        if self.re.is_sign_negative() { -self } else { self }
    }
    #[inline(always)]
    fn copysign(self, sign: Self) -> Self {
        if self.re.is_sign_negative() == sign.re.is_sign_negative() { self } else { -self }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type D2 = Dual<2>;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-14 * (1.0 + b.abs())
    }

    #[test]
    fn arithmetic_carries_the_product_and_quotient_rules() {
        let x = D2::variable(1.5, 0);
        let y = D2::variable(-0.7, 1);
        let p = x * y;
        assert_eq!(p.re, 1.5 * -0.7);
        assert_eq!(p.eps, [-0.7, 1.5]);
        let q = x / y;
        assert!(close(q.eps[0], 1.0 / -0.7) && close(q.eps[1], -1.5 / (0.7 * 0.7)));
        let r = x.recip();
        assert!(close(r.eps[0], -1.0 / (1.5 * 1.5)) && r.eps[1] == 0.0);
        let s = (x - y) * 3.0 + 2.0 - 1.0;
        assert_eq!(s.eps, [3.0, -3.0]);
        assert_eq!((-x).eps, [-1.0, 0.0]);
    }

    #[test]
    fn functions_carry_their_derivatives() {
        let x = D2::variable(0.3, 0);
        let (s, c) = x.sin_cos();
        assert!(close(s.eps[0], 0.3f64.cos()) && close(c.eps[0], -(0.3f64.sin())));
        assert!(close(x.exp().eps[0], 0.3f64.exp()));
        assert!(close(x.exp_m1().eps[0], 0.3f64.exp()));
        let n = D2::variable(-2.0, 1);
        assert_eq!(n.abs(), D2::new(2.0, [0.0, -1.0]));
        assert_eq!(x.copysign(n), D2::new(-0.3, [-1.0, 0.0]));
        assert_eq!(x.copysign(x), x);
    }

    #[test]
    fn the_value_part_is_the_f64_evaluation_bit_for_bit() {
        let f64_path = |x: f64, y: f64| {
            let (s, c) = Real::sin_cos(x * y);
            (s / (c + 3.0)).exp() - Real::exp_m1(x).abs().recip() * 0.25
        };
        let dual_path = |x: D2, y: D2| {
            let (s, c) = Real::sin_cos(x * y);
            (s / (c + 3.0)).exp() - Real::exp_m1(x).abs().recip() * 0.25
        };
        for (a, b) in [(0.1, 2.0), (-1.3, 0.7), (2.5, -3.1)] {
            let d = dual_path(D2::variable(a, 0), D2::variable(b, 1));
            assert_eq!(d.re.to_bits(), f64_path(a, b).to_bits());
        }
    }
}
