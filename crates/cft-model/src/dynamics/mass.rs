//! The inertia matrix M(q) of Appendix A ("Entries of the inertia matrix") and its analytic
//! partial derivatives ∂M/∂q_i, from which the Coriolis matrix is built (Christoffel symbols).
//!
//! [`printed`] types the ten independent entries the way the appendix prints them, with the
//! repairs R1–R4, R8 and the physics corrections P1, P3 marked where they apply (the list is
//! in `crates/cft-model/docs/repairs.md`). [`InertiaSeries`] regroups the same entries as
//! trigonometric polynomials in the six (q4, q5) harmonics q5, q4, q4+q5, 2q4, 2q4+q5,
//! 2q4+2q5; the derivative of each harmonic is read off directly, which gives ∂M/∂q4 and
//! ∂M/∂q5 by hand without a term-by-term differentiation of the printed lines.
//! M₁₂ = sin q2·A₁₂ + cos q2·B₁₂, M₁₃ = cos q2·B₁₃, M₁₄ = cos q2·B₁₄ carry the q2 dependence.
//! A unit test checks that both forms agree.

use crate::parameters::{D, D6, L4, L5, L6, Parameters};
use crate::{Mat4, Trig};

/// M(q) without armature, entry by entry as printed in Appendix A (after the repairs).
pub(crate) fn printed(p: &Parameters, t: &Trig) -> Mat4 {
    let [t1, t2, t3, t4, t5, t6, t7, t8, t9, t10, t11, t12] = inertial(p);
    let d = D;
    let d6 = D6;

    let m11 = t1 + t11 + t12;

    // R1: the line ½(θ7+θ5+θ12 L6)(cos(−q2+q4) − cos(q2+q4)) is printed twice; it counts once.
    let m12 = (-t12 * d - t11 * d - t3) * t.s_q2
        + (t2 + d6 * t11) * t.c_q2
        + 0.5 * ((L4 - L5) * (t12 + t11) - t9) * (t.c_q2q45 - t.c_q45mq2)
        + 0.5 * (t7 + t5 + t12 * L6) * (t.c_q4mq2 - t.c_q2q4)
        + 0.5 * (t8 + t6) * (t.s_q2q4 - t.s_q4mq2)
        + 0.5 * (-t.s_q45mq2 + t.s_q2q45) * t10;

    let m13 = 0.5 * (-t5 - t7 - t12 * L6) * (t.c_q2q4 + t.c_q4mq2)
        + 0.5 * ((L4 - L5) * (t12 + t11) - t9) * (t.c_q45mq2 + t.c_q2q45)
        + 0.5 * (t8 + t6) * (t.s_q2q4 + t.s_q4mq2)
        + 0.5 * (t.s_q2q45 + t.s_q45mq2) * t10;

    let m14 = 0.5 * ((L4 - L5) * (t11 + t12) - t9) * (t.c_q2q45 + t.c_q45mq2)
        + 0.5 * (t.s_q2q45 + t.s_q45mq2) * t10;

    // R2: the one-line fragment "M₂₂ = ((L5−L4)(sin q5 + sin(q5−q2+q4))θ10" is dropped; this
    //     is the long M₂₂ that follows it.
    // R3: "−2cos(q4 d₂,₀')θ8" is −2 d cos(q4) θ8.
    // R4: the stray "\end{cases}" and list bullets "- +" are layout; the signs are "+".
    // P1: last line, (cos q5 + cos(q5+2q4)) L6 is (cos q5 − cos(q5+2q4)) L6.
    let m22 = ((L5 - L4) * (t.s_q5 + t.s_2q4q5) - 2.0 * d * t.c_q4) * t8
        + t4
        + (-2.0 * d * t.c_q45 - L4 * t.s_2q45) * t10
        + t12 * d * d
        + ((0.5 - 0.5 * t.c_2q45) * (L5 * L5 + L4 * L4)
            + 2.0 * L4 * d * t.s_q45
            + d6 * d6
            + d * d
            + ((t.c_2q45 - 1.0) * L4 - 2.0 * d * t.s_q45) * L5)
            * t11
        + ((t.c_2q4 - t.c_q5 - 1.0 + t.c_2q4q5) * L4 - 2.0 * d * t.s_q4) * t5
        - 2.0 * (t.s_q45 * L5 + t.s_q4 * L6) * d * t12
        + ((t.c_2q4q5 - t.c_q5) * (L4 - L5) - 2.0 * d * t.s_q4) * t7
        - 0.5 * t12 * (t.c_2q4 - 1.0) * L6 * L6
        - 0.5 * (t.c_2q45 - 1.0) * (L5 * L5 + L4 * L4) * t12
        + (-L4 * (t.s_2q4 + t.s_2q4q5 + t.s_q5) - 2.0 * t.c_q4 * d) * t6
        + ((t.c_2q45 - 1.0) * L4 + (t.c_q5 - t.c_2q4q5) * L6) * L5 * t12
        + ((t.c_2q45 - 1.0) * L4 - 2.0 * d * t.s_q45) * t9
        + (2.0 * t.s_q45 * d - (t.c_q5 - t.c_2q4q5) * L6) * L4 * t12; // P1

    let m23 = -t7 * d6 * t.c_q4 + t8 * d6 * t.s_q4 + t11 * d6 * (L4 - L5) * t.c_q45;

    let m24 = t11 * d6 * (L4 - L5) * t.c_q45;

    let m33 = (((L5 - L6) * L4 + 2.0 * L5 * L6) * t12
        + L5 * L4 * t11
        + (t9 - t5 - t7) * L4
        + 2.0 * t7 * L5)
        * t.c_q5
        + L4 * (t6 + t8) * t.s_2q4
        - L4 * ((0.5 * L4 + L6) * t12 + 0.5 * L4 * t11 + t5 + t7) * t.c_2q4
        - L4 * ((L6 + L5) * t12 + L5 * t11 + t9 + t7 + t5) * t.c_2q4q5
        + (t8 + t10 + t6) * L4 * t.s_2q4q5
        + ((2.0 * L5 - L4) * t8 - (t6 + t10) * L4) * t.s_q5
        + (L4 * L4 + (L6 - L5) * L4 + L5 * L5 + L6 * L6) * t12
        + ((0.5 * L4 - L5) * (t12 + t11) - t9) * L4 * t.c_2q45
        + (L5 * L5 - L5 * L4 + L4 * L4) * t11
        + (t7 - t9 + t.s_2q45 * t10 - t5) * L4;

    // R8: the θ11 line is θ11·(L5² + ½(cos q5 − cos(q5+2q4))L4L5 + ½(1+cos(2q5+2q4))(L4²−2L4L5)).
    // P3: the garbled last line is
    //     (cos q5 L6 − ½(2 + 2cos(2q5+2q4) + cos(q5+2q4) − cos q5) L4) L5 θ12
    //     − ½(cos q5 + cos(q5+2q4)) L6 L4 θ12.
    let m34 = 0.5 * (t.s_2q4q5 - t.s_q5) * L4 * t6
        + 0.5 * t12 * (t.c_2q45 + 1.0) * L4 * L4
        + (0.5 * t.c_q5 - t.c_2q45 - 0.5 * t.c_2q4q5 - 1.0) * L4 * t9
        + (0.5 * t.s_2q4q5 + t.s_2q45 - 0.5 * t.s_q5) * L4 * t10
        + (L5 * t.c_q5 - 0.5 * (t.c_q5 + t.c_2q4q5) * L4) * t7
        + ((L5 - 0.5 * L4) * t.s_q5 + 0.5 * L4 * t.s_2q4q5) * t8
        + t12 * L5 * L5
        + t11
            * (L5 * L5
                + 0.5 * (t.c_q5 - t.c_2q4q5) * L4 * L5
                + 0.5 * (1.0 + t.c_2q45) * (L4 * L4 - 2.0 * L4 * L5)) // R8
        - 0.5 * (t.c_q5 + t.c_2q4q5) * L4 * t5
        + (t.c_q5 * L6 - 0.5 * (2.0 + 2.0 * t.c_2q45 + t.c_2q4q5 - t.c_q5) * L4) * L5 * t12 // P3
        - 0.5 * (t.c_q5 + t.c_2q4q5) * L6 * L4 * t12; // P3

    let m44 = ((0.5 * L4 * L4 - L5 * L4) * (t12 + t11) - L4 * t9) * t.c_2q45
        + (0.5 * L4 * L4 - L5 * L4 + L5 * L5) * (t12 + t11)
        + (t.s_2q45 * t10 - t9) * L4;

    Mat4::new(
        m11, m12, m13, m14, //
        m12, m22, m23, m24, //
        m13, m23, m33, m34, //
        m14, m24, m34, m44,
    )
}

/// θ1..θ12 as an array (the inertial base parameters).
#[inline]
fn inertial(p: &Parameters) -> [f64; 12] {
    let mut out = [0.0; 12];
    out.copy_from_slice(&p.theta[..12]);
    out
}

/// Multiples of q4 in the six harmonics [q5, q4, q4+q5, 2q4, 2q4+q5, 2q4+2q5].
const N4: [f64; 6] = [0.0, 1.0, 1.0, 2.0, 2.0, 2.0];
/// Multiples of q5 in the six harmonics [q5, q4, q4+q5, 2q4, 2q4+q5, 2q4+2q5].
const N5: [f64; 6] = [1.0, 0.0, 1.0, 0.0, 1.0, 2.0];

/// c0 + Σ_h (s_h sin φ_h + c_h cos φ_h) over φ = [q5, q4, q4+q5, 2q4, 2q4+q5, 2q4+2q5].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Series {
    pub c0: f64,
    pub s: [f64; 6],
    pub c: [f64; 6],
}

impl Series {
    fn value(&self, sh: &[f64; 6], ch: &[f64; 6]) -> f64 {
        let mut v = self.c0;
        for h in 0..6 {
            v += self.s[h] * sh[h] + self.c[h] * ch[h];
        }
        v
    }

    /// ∂/∂q_k with `n` the multiples of q_k in each harmonic:
    /// ∂(s sin φ + c cos φ)/∂q_k = n (s cos φ − c sin φ).
    fn derivative(&self, n: &[f64; 6], sh: &[f64; 6], ch: &[f64; 6]) -> f64 {
        let mut v = 0.0;
        for h in 0..6 {
            v += n[h] * (self.s[h] * ch[h] - self.c[h] * sh[h]);
        }
        v
    }
}

/// The entries of M as harmonic series; the coefficients depend on θ1..θ12 only.
/// Harmonic order in every `s`/`c` array: [q5, q4, q4+q5, 2q4, 2q4+q5, 2q4+2q5].
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct InertiaSeries {
    pub m11: f64,
    /// M₁₂ = sin q2·A₁₂ + cos q2·B₁₂
    pub a12: Series,
    pub b12: f64,
    /// M₁₃ = cos q2·B₁₃
    pub b13: Series,
    /// M₁₄ = cos q2·B₁₄
    pub b14: Series,
    pub m22: Series,
    pub m23: Series,
    pub m24: Series,
    pub m33: Series,
    pub m34: Series,
    pub m44: Series,
}

impl InertiaSeries {
    /// Regroups the printed entries (after the repairs) by harmonic.
    pub(crate) fn new(p: &Parameters) -> Self {
        let [t1, t2, t3, t4, t5, t6, t7, t8, t9, t10, t11, t12] = inertial(p);
        let d = D;
        let d6 = D6;
        let t11_12 = t11 + t12;
        // Recurring groups of M₁₂..M₁₄.
        let ka = (L4 - L5) * t11_12 - t9;
        let kb = t5 + t7 + L6 * t12;
        let kc = t6 + t8;

        let a12 = Series {
            c0: -(t3 + d * t11_12),
            s: [0.0, kb, -ka, 0.0, 0.0, 0.0],
            c: [0.0, kc, t10, 0.0, 0.0, 0.0],
        };
        let b12 = t2 + d6 * t11;
        let b13 =
            Series { c0: 0.0, s: [0.0, kc, t10, 0.0, 0.0, 0.0], c: [0.0, -kb, ka, 0.0, 0.0, 0.0] };
        let b14 =
            Series { c0: 0.0, s: [0.0, 0.0, t10, 0.0, 0.0, 0.0], c: [0.0, 0.0, ka, 0.0, 0.0, 0.0] };

        let m22 = Series {
            c0: t4
                + t12 * d * d
                + t11 * (0.5 * (L5 * L5 + L4 * L4) + d6 * d6 + d * d - L4 * L5)
                + t12 * (0.5 * L6 * L6 + 0.5 * (L5 * L5 + L4 * L4) - L4 * L5)
                - L4 * (t5 + t9),
            s: [
                (L5 - L4) * t8 - L4 * t6,
                -2.0 * d * (t5 + t7 + L6 * t12),
                2.0 * d * (L4 - L5) * t11_12 - 2.0 * d * t9,
                -L4 * t6,
                (L5 - L4) * t8 - L4 * t6,
                -L4 * t10,
            ],
            c: [
                -L4 * t5 - (L4 - L5) * t7 + L6 * (L5 - L4) * t12,
                -2.0 * d * (t6 + t8),
                -2.0 * d * t10,
                L4 * t5 - 0.5 * L6 * L6 * t12,
                L4 * t5 + (L4 - L5) * t7 - L6 * (L5 - L4) * t12,
                (L4 * L5 - 0.5 * (L5 * L5 + L4 * L4)) * t11_12 + L4 * t9,
            ],
        };
        let m23 = Series {
            c0: 0.0,
            s: [0.0, d6 * t8, 0.0, 0.0, 0.0, 0.0],
            c: [0.0, -d6 * t7, d6 * (L4 - L5) * t11, 0.0, 0.0, 0.0],
        };
        let m24 =
            Series { c0: 0.0, s: [0.0; 6], c: [0.0, 0.0, d6 * (L4 - L5) * t11, 0.0, 0.0, 0.0] };
        let m33 = Series {
            c0: (L4 * L4 + (L6 - L5) * L4 + L5 * L5 + L6 * L6) * t12
                + (L5 * L5 - L5 * L4 + L4 * L4) * t11
                + (t7 - t9 - t5) * L4,
            s: [
                (2.0 * L5 - L4) * t8 - (t6 + t10) * L4,
                0.0,
                0.0,
                L4 * (t6 + t8),
                L4 * (t6 + t8 + t10),
                L4 * t10,
            ],
            c: [
                ((L5 - L6) * L4 + 2.0 * L5 * L6) * t12
                    + L5 * L4 * t11
                    + (t9 - t5 - t7) * L4
                    + 2.0 * L5 * t7,
                0.0,
                0.0,
                -L4 * ((0.5 * L4 + L6) * t12 + 0.5 * L4 * t11 + t5 + t7),
                -L4 * ((L6 + L5) * t12 + L5 * t11 + t9 + t7 + t5),
                ((0.5 * L4 - L5) * t11_12 - t9) * L4,
            ],
        };
        let m34 = Series {
            c0: 0.5 * L4 * L4 * t12 - L4 * t9
                + L5 * L5 * t12
                + t11 * (L5 * L5 + 0.5 * (L4 * L4 - 2.0 * L4 * L5))
                - L4 * L5 * t12,
            s: [
                -0.5 * L4 * (t6 + t10) + (L5 - 0.5 * L4) * t8,
                0.0,
                0.0,
                0.0,
                0.5 * L4 * (t6 + t10 + t8),
                L4 * t10,
            ],
            c: [
                0.5 * L4 * t9 + (L5 - 0.5 * L4) * t7 + 0.5 * L4 * L5 * t11 - 0.5 * L4 * t5
                    + (L6 + 0.5 * L4) * L5 * t12
                    - 0.5 * L6 * L4 * t12,
                0.0,
                0.0,
                0.0,
                -0.5 * L4 * (t9 + t7 + t5 + L5 * t11 + (L5 + L6) * t12),
                0.5 * L4 * L4 * t12 - L4 * t9 + 0.5 * (L4 * L4 - 2.0 * L4 * L5) * t11
                    - L4 * L5 * t12,
            ],
        };
        let m44 = Series {
            c0: (0.5 * L4 * L4 - L5 * L4 + L5 * L5) * t11_12 - L4 * t9,
            s: [0.0, 0.0, 0.0, 0.0, 0.0, L4 * t10],
            c: [0.0, 0.0, 0.0, 0.0, 0.0, (0.5 * L4 * L4 - L5 * L4) * t11_12 - L4 * t9],
        };
        InertiaSeries { m11: t1 + t11_12, a12, b12, b13, b14, m22, m23, m24, m33, m34, m44 }
    }

    /// M(q) without armature, evaluated from the series.
    #[cfg(test)]
    pub(crate) fn value(&self, t: &Trig) -> Mat4 {
        let (sh, ch) = (t.harmonic_sines(), t.harmonic_cosines());
        let m12 = t.s_q2 * self.a12.value(&sh, &ch) + t.c_q2 * self.b12;
        let m13 = t.c_q2 * self.b13.value(&sh, &ch);
        let m14 = t.c_q2 * self.b14.value(&sh, &ch);
        let m22 = self.m22.value(&sh, &ch);
        let m23 = self.m23.value(&sh, &ch);
        let m24 = self.m24.value(&sh, &ch);
        let m33 = self.m33.value(&sh, &ch);
        let m34 = self.m34.value(&sh, &ch);
        let m44 = self.m44.value(&sh, &ch);
        Mat4::new(
            self.m11, m12, m13, m14, //
            m12, m22, m23, m24, //
            m13, m23, m33, m34, //
            m14, m24, m34, m44,
        )
    }

    /// [∂M/∂q1, ∂M/∂q2, ∂M/∂q4, ∂M/∂q5] (∂M/∂q1 = 0; the armature is constant).
    pub(crate) fn partials(&self, t: &Trig) -> [Mat4; 4] {
        let (sh, ch) = (t.harmonic_sines(), t.harmonic_cosines());
        let (s2, c2) = (t.s_q2, t.c_q2);
        let a12 = self.a12.value(&sh, &ch);
        let b13 = self.b13.value(&sh, &ch);
        let b14 = self.b14.value(&sh, &ch);

        // ∂/∂q2: only the first row/column depends on q2.
        let mut d2 = Mat4::zeros();
        set_sym(&mut d2, 0, 1, c2 * a12 - s2 * self.b12);
        set_sym(&mut d2, 0, 2, -s2 * b13);
        set_sym(&mut d2, 0, 3, -s2 * b14);

        let partial = |n: &[f64; 6]| {
            let mut d = Mat4::zeros();
            set_sym(&mut d, 0, 1, s2 * self.a12.derivative(n, &sh, &ch));
            set_sym(&mut d, 0, 2, c2 * self.b13.derivative(n, &sh, &ch));
            set_sym(&mut d, 0, 3, c2 * self.b14.derivative(n, &sh, &ch));
            d[(1, 1)] = self.m22.derivative(n, &sh, &ch);
            set_sym(&mut d, 1, 2, self.m23.derivative(n, &sh, &ch));
            set_sym(&mut d, 1, 3, self.m24.derivative(n, &sh, &ch));
            d[(2, 2)] = self.m33.derivative(n, &sh, &ch);
            set_sym(&mut d, 2, 3, self.m34.derivative(n, &sh, &ch));
            d[(3, 3)] = self.m44.derivative(n, &sh, &ch);
            d
        };
        [Mat4::zeros(), d2, partial(&N4), partial(&N5)]
    }
}

#[inline]
fn set_sym(m: &mut Mat4, i: usize, j: usize, v: f64) {
    m[(i, j)] = v;
    m[(j, i)] = v;
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{Robot, Vec4};

    #[test]
    fn harmonic_series_equals_the_printed_entries() {
        for robot in [Robot::One, Robot::Two] {
            let p = Parameters::published(robot);
            let series = InertiaSeries::new(&p);
            for k in 0..200 {
                let x = f64::from(k);
                let q = Vec4::new(
                    0.1 * x,
                    (0.37 * x).sin() * 3.0,
                    (0.91 * x).cos() * 3.0,
                    (1.3 * x).sin() * 3.0,
                );
                let t = Trig::new(&q);
                let a = printed(&p, &t);
                let b = series.value(&t);
                let scale = a.abs().max();
                assert!((a - b).abs().max() <= 1e-13 * scale, "q = {q:?}: {a} vs {b}");
            }
        }
    }
}
