//! Every sine and cosine that M(q), C(q, q̇) and g(q) of Appendix A need for one q, computed
//! once (three `sin_cos` calls; every other angle by the addition theorems).
//!
//! M depends on q2, q4 and q5 only. The angles of Appendix A are q2, q4, q5, q4+q5, 2q4,
//! 2q4+q5, 2q4+2q5, and in M₁₂..M₁₄ (and C₁ⱼ) also q2±q4 and q4+q5±q2.

use crate::Vec4;

/// Sines and cosines of the angles of Appendix A at one configuration q = [q1, q2, q4, q5].
///
/// Field names spell the angle: `s_q45` is sin(q4+q5), `c_2q4q5` is cos(2q4+q5),
/// `s_2q45` is sin(2q4+2q5), `s_q4mq2` is sin(q4−q2), `c_q45mq2` is cos(q4+q5−q2).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Trig {
    /// sin q2
    pub s_q2: f64,
    /// cos q2
    pub c_q2: f64,
    /// sin q4
    pub s_q4: f64,
    /// cos q4
    pub c_q4: f64,
    /// sin q5
    pub s_q5: f64,
    /// cos q5
    pub c_q5: f64,
    /// sin(q4+q5)
    pub s_q45: f64,
    /// cos(q4+q5)
    pub c_q45: f64,
    /// sin 2q4
    pub s_2q4: f64,
    /// cos 2q4
    pub c_2q4: f64,
    /// sin(2q4+q5)
    pub s_2q4q5: f64,
    /// cos(2q4+q5)
    pub c_2q4q5: f64,
    /// sin(2q4+2q5)
    pub s_2q45: f64,
    /// cos(2q4+2q5)
    pub c_2q45: f64,
    /// sin(q2+q4)
    pub s_q2q4: f64,
    /// cos(q2+q4)
    pub c_q2q4: f64,
    /// sin(q4−q2)
    pub s_q4mq2: f64,
    /// cos(q4−q2)
    pub c_q4mq2: f64,
    /// sin(q2+q4+q5)
    pub s_q2q45: f64,
    /// cos(q2+q4+q5)
    pub c_q2q45: f64,
    /// sin(q4+q5−q2)
    pub s_q45mq2: f64,
    /// cos(q4+q5−q2)
    pub c_q45mq2: f64,
}

/// Sines and cosines of the six (q4, q5) harmonics [q5, q4, q4+q5, 2q4, 2q4+q5, 2q4+2q5]
/// from those of q4 and q5, by the addition theorems (the one place they are written; the
/// fast dynamics path uses it directly).
#[inline(always)]
pub(crate) fn harmonics(s4: f64, c4: f64, s5: f64, c5: f64) -> ([f64; 6], [f64; 6]) {
    // q4 + q5
    let s45 = s4 * c5 + c4 * s5;
    let c45 = c4 * c5 - s4 * s5;
    // 2 q4
    let s2q4 = 2.0 * s4 * c4;
    let c2q4 = c4 * c4 - s4 * s4;
    // 2 q4 + q5 = q4 + (q4 + q5)
    let s2q4q5 = s4 * c45 + c4 * s45;
    let c2q4q5 = c4 * c45 - s4 * s45;
    // 2 q4 + 2 q5
    let s2q45 = 2.0 * s45 * c45;
    let c2q45 = c45 * c45 - s45 * s45;
    ([s5, s4, s45, s2q4, s2q4q5, s2q45], [c5, c4, c45, c2q4, c2q4q5, c2q45])
}

impl Trig {
    /// All sines and cosines at `q` (`q[0]` = q1 is not used: nothing depends on it).
    pub fn new(q: &Vec4) -> Self {
        let (s_q2, c_q2) = q[1].sin_cos();
        let (s_q4, c_q4) = q[2].sin_cos();
        let (s_q5, c_q5) = q[3].sin_cos();
        let ([_, _, s_q45, s_2q4, s_2q4q5, s_2q45], [_, _, c_q45, c_2q4, c_2q4q5, c_2q45]) =
            harmonics(s_q4, c_q4, s_q5, c_q5);
        // q4 ± q2 and q4 + q5 ± q2
        let s_q2q4 = s_q4 * c_q2 + c_q4 * s_q2;
        let c_q2q4 = c_q4 * c_q2 - s_q4 * s_q2;
        let s_q4mq2 = s_q4 * c_q2 - c_q4 * s_q2;
        let c_q4mq2 = c_q4 * c_q2 + s_q4 * s_q2;
        let s_q2q45 = s_q45 * c_q2 + c_q45 * s_q2;
        let c_q2q45 = c_q45 * c_q2 - s_q45 * s_q2;
        let s_q45mq2 = s_q45 * c_q2 - c_q45 * s_q2;
        let c_q45mq2 = c_q45 * c_q2 + s_q45 * s_q2;
        Trig {
            s_q2,
            c_q2,
            s_q4,
            c_q4,
            s_q5,
            c_q5,
            s_q45,
            c_q45,
            s_2q4,
            c_2q4,
            s_2q4q5,
            c_2q4q5,
            s_2q45,
            c_2q45,
            s_q2q4,
            c_q2q4,
            s_q4mq2,
            c_q4mq2,
            s_q2q45,
            c_q2q45,
            s_q45mq2,
            c_q45mq2,
        }
    }

    /// Sines of the six (q4, q5) harmonics [q5, q4, q4+q5, 2q4, 2q4+q5, 2q4+2q5].
    #[inline]
    pub(crate) fn harmonic_sines(&self) -> [f64; 6] {
        [self.s_q5, self.s_q4, self.s_q45, self.s_2q4, self.s_2q4q5, self.s_2q45]
    }

    /// Cosines of the six (q4, q5) harmonics [q5, q4, q4+q5, 2q4, 2q4+q5, 2q4+2q5].
    #[inline]
    pub(crate) fn harmonic_cosines(&self) -> [f64; 6] {
        [self.c_q5, self.c_q4, self.c_q45, self.c_2q4, self.c_2q4q5, self.c_2q45]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn addition_theorem_values_match_direct_evaluation() {
        let q = Vec4::new(0.3, -0.7, 1.1, -2.3);
        let t = Trig::new(&q);
        let (q2, q4, q5) = (q[1], q[2], q[3]);
        let pairs = [
            (t.s_q45, (q4 + q5).sin()),
            (t.c_q45, (q4 + q5).cos()),
            (t.s_2q4, (2.0 * q4).sin()),
            (t.c_2q4, (2.0 * q4).cos()),
            (t.s_2q4q5, (2.0 * q4 + q5).sin()),
            (t.c_2q4q5, (2.0 * q4 + q5).cos()),
            (t.s_2q45, (2.0 * q4 + 2.0 * q5).sin()),
            (t.c_2q45, (2.0 * q4 + 2.0 * q5).cos()),
            (t.s_q2q4, (q2 + q4).sin()),
            (t.c_q2q4, (q2 + q4).cos()),
            (t.s_q4mq2, (q4 - q2).sin()),
            (t.c_q4mq2, (q4 - q2).cos()),
            (t.s_q2q45, (q2 + q4 + q5).sin()),
            (t.c_q2q45, (q2 + q4 + q5).cos()),
            (t.s_q45mq2, (q4 + q5 - q2).sin()),
            (t.c_q45mq2, (q4 + q5 - q2).cos()),
        ];
        for (i, (a, b)) in pairs.iter().enumerate() {
            assert!((a - b).abs() < 1e-15, "pair {i}: {a} vs {b}");
        }
    }
}
