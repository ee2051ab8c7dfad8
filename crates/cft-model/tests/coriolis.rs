//! C(q, q̇): the Christoffel matrix computed from the analytic ∂M/∂q equals the Coriolis
//! matrix printed in Appendix A (typed below, with the repairs R5–R7 and the correction P2) —
//! a transcription check of both M and C — and Ṁ − 2C is skew-symmetric.

mod common;

use cft_model::parameters::{D, D6, L4, L5, L6};
use cft_model::{
    Mat4, Parameters, Trig, Vec4, coriolis_matrix, coriolis_vector, mass_matrix, mass_matrix_dot,
};
use common::Rng;

/// The 16 entries of C(q, q̇) as printed in Appendix A ("Entries of the Coriolis matrix"),
/// with R5 (unbalanced ")" in C₁₃, C₁₄ dropped), R6 (C₂₂'s garbled last line), R7 (C₄₃:
/// "θ5 ÷ θ9" is θ5 + θ9) and P2 (C₂₂: + d (q̇4+q̇5) θ10 sin(q4+q5)).
fn printed_coriolis(p: &Parameters, q: &Vec4, qd: &Vec4) -> Mat4 {
    let [_t1, t2, t3, _t4, t5, t6, t7, t8, t9, t10, t11, t12] =
        <[f64; 12]>::try_from(&p.theta[..12]).unwrap();
    let (d, d6) = (D, D6);
    let (q2, a, b) = (q[1], q[2], q[3]); // a = q4, b = q5
    let (dq2, da, db) = (qd[1], qd[2], qd[3]); // q̇2, q̇4, q̇5
    let s = f64::sin;
    let c = f64::cos;
    let h = 0.5;
    let mut m = Mat4::zeros(); // C_{k,1} = 0

    m[(0, 1)] = h * (t7 + t5 + L6 * t12) * ((dq2 - da) * s(a - q2) + (dq2 + da) * s(q2 + a))
        - ((t12 + t11) * d + t3) * dq2 * c(q2)
        + h * (t9 + (L5 - L4) * (t12 + t11))
            * ((da + dq2 + db) * s(b + q2 + a) + (dq2 - da - db) * s(b - q2 + a))
        - (t2 + d6 * t11) * dq2 * s(q2)
        + h * (t8 + t6) * ((dq2 - da) * c(a - q2) + (dq2 + da) * c(q2 + a))
        + h * ((dq2 - da - db) * c(b - q2 + a) + (da + dq2 + db) * c(b + q2 + a)) * t10;

    // R5
    m[(0, 2)] = h * (t8 + t6) * ((da - dq2) * c(a - q2) + (dq2 + da) * c(q2 + a))
        + h * (t9 + (L5 - L4) * (t12 + t11))
            * ((da + dq2 + db) * s(b + q2 + a) + (da - dq2 + db) * s(b - q2 + a))
        + h * (t5 + t7 + L6 * t12) * ((da - dq2) * s(a - q2) + (dq2 + da) * s(q2 + a))
        + h * ((da + dq2 + db) * c(b + q2 + a) + (da + db - dq2) * c(b - q2 + a)) * t10;

    // R5
    m[(0, 3)] = h * ((da + dq2 + db) * c(b + q2 + a) + (da - dq2 + db) * c(b - q2 + a)) * t10
        + h * (t9 + (L5 - L4) * (t12 + t11))
            * ((da + dq2 + db) * s(b + q2 + a) + (da + db - dq2) * s(b - q2 + a));

    m[(1, 1)] = -h * (L4 * t6 - L5 * t8 + t8 * L4) * ((2.0 * da + db) * c(2.0 * a + b) + db * c(b))
        - da * d * (t5 + t7 + L6 * t12) * c(a)
        - (da + db) * (t9 + (L5 - L4) * (t12 + t11)) * d * c(a + b)
        - h * (da + db) * (2.0 * L4 * t9 - (L5 - L4).powi(2) * (t12 + t11)) * s(2.0 * b + 2.0 * a)
        - h * da * (2.0 * L4 * t5 - L6 * L6 * t12) * s(2.0 * a)
        - da * L4 * t6 * c(2.0 * a)
        // R6: the garbled last line
        + h * (L4 * (t5 + t7) + L6 * t12 * (L4 - L5) - L5 * t7)
            * (db * s(b) - (2.0 * da + db) * s(2.0 * a + b))
        - (da + db) * c(2.0 * b + 2.0 * a) * L4 * t10
        + d * da * (t8 + t6) * s(a)
        // P2: the lost term
        + d * (da + db) * t10 * s(a + b);

    m[(1, 2)] = h * dq2 * (L6 * L6 * t12 - 2.0 * L4 * t5) * s(2.0 * a)
        - dq2 * c(2.0 * b + 2.0 * a) * L4 * t10
        + h * dq2 * ((L5 - L4).powi(2) * (t12 + t11) - 2.0 * L4 * t9) * s(2.0 * b + 2.0 * a)
        + (dq2 * d * t10 + d6 * t11 * (da + db) * (L5 - L4)) * s(a + b)
        - (((L5 - L4) * (t12 + t11) + t9) * d) * dq2 * c(a + b)
        + dq2 * ((L5 - L4) * (L6 * t12 + t7) - L4 * t5) * s(2.0 * a + b)
        + (da * d6 * t8 - dq2 * (L6 * t12 + t7 + t5) * d) * c(a)
        + (dq2 * (t8 + t6) * d + da * d6 * t7) * s(a)
        + dq2 * ((L5 - L4) * t8 - L4 * t6) * c(2.0 * a + b)
        - dq2 * L4 * t6 * c(2.0 * a);

    m[(1, 3)] = ((da + db) * (L5 - L4) * d6 * t11 + dq2 * d * t10) * s(a + b)
        + h * dq2 * ((L5 - L4).powi(2) * (t12 + t11) - 2.0 * L4 * t9) * s(2.0 * b + 2.0 * a)
        - ((L5 - L4) * (t12 + t11) + t9) * d * dq2 * c(a + b)
        - dq2 * L4 * t10 * c(2.0 * b + 2.0 * a)
        - h * dq2 * (L4 * t6 + t8 * (L4 - L5)) * (c(b) + c(2.0 * a + b))
        + h * dq2 * ((L5 - L4) * (L6 * t12 + t7) - L4 * t5) * (s(2.0 * a + b) - s(b));

    m[(2, 1)] = dq2 * L4 * t10 * c(2.0 * b + 2.0 * a)
        + dq2 * L4 * t6 * c(2.0 * a)
        + dq2 * d * (t9 + (L5 - L4) * (t12 + t11)) * c(a + b)
        - dq2 * d * s(a + b) * t10
        + h * dq2 * (2.0 * L4 * t5 - L6 * L6 * t12) * s(2.0 * a)
        + dq2 * (L4 * t5 - (L5 - L4) * (L6 * t12 + t7)) * s(2.0 * a + b)
        + h * dq2 * (-(L5 - L4).powi(2) * (t12 + t11) + 2.0 * L4 * t9) * s(2.0 * b + 2.0 * a)
        + dq2 * d * (t5 + t7 + L6 * t12) * c(a)
        - dq2 * d * (t8 + t6) * s(a)
        + dq2 * (L4 * t6 + t8 * (L4 - L5)) * c(2.0 * a + b);

    m[(2, 2)] = h
        * L4
        * (da + db)
        * ((2.0 * L5 - L4) * (t12 + t11) + 2.0 * t9)
        * s(2.0 * b + 2.0 * a)
        - h * db
            * ((2.0 * L5 * L6 - L6 * L4 + L5 * L4) * t12
                + (2.0 * L5 - L4) * t7
                + t11 * L5 * L4
                + L4 * (t9 - t5))
            * s(b)
        + L4 * (da + db) * t10 * c(2.0 * b + 2.0 * a)
        + h * L4 * (2.0 * da + db) * ((L5 + L6) * t12 + t7 + L5 * t11 + t5 + t9) * s(2.0 * a + b)
        + L4 * da * (t8 + t6) * c(2.0 * a)
        + h * L4 * da * ((L4 + 2.0 * L6) * t12 + 2.0 * t7 + L4 * t11 + 2.0 * t5) * s(2.0 * a)
        + h * L4 * (2.0 * da + db) * (t8 + t6 + t10) * c(2.0 * a + b)
        - h * db * (L4 * (t6 + t10) + t8 * (L4 - 2.0 * L5)) * c(b);

    m[(2, 3)] = (h * (t8 + t10 + t6) * c(2.0 * a + b) + t10 * c(2.0 * b + 2.0 * a))
        * L4
        * (da + db)
        - h * (da + db)
            * (L5 * L4 * t12 + (2.0 * L5 - L4) * (t7 + L6 * t12) + t11 * L5 * L4 + L4 * (t9 - t5))
            * s(b)
        + h * L4 * (da + db) * ((L5 + L6) * t12 + t7 + L5 * t11 + t5 + t9) * s(2.0 * a + b)
        + h * L4 * (da + db) * ((2.0 * L5 - L4) * (t12 + t11) + 2.0 * t9) * s(2.0 * b + 2.0 * a)
        + h * (da + db) * ((2.0 * L5 - L4) * t8 - L4 * (t10 + t6)) * c(b);

    m[(3, 1)] = dq2 * d * ((L5 - L4) * (t12 + t11) + t9) * c(a + b)
        + h * dq2 * ((L5 - L4) * (L6 * t12 + t7) - L4 * t5) * (s(b) - s(2.0 * a + b))
        + h * dq2 * (2.0 * L4 * t9 - (t12 + t11) * (L5 - L4).powi(2)) * s(2.0 * b + 2.0 * a)
        + dq2 * L4 * t10 * c(2.0 * b + 2.0 * a)
        - dq2 * d * t10 * s(a + b)
        + h * dq2 * (L4 * t6 - (L5 - L4) * t8) * (c(b) + c(2.0 * a + b));

    m[(3, 2)] = h * da
        * (L4 * (t9 - t5 + t11 * L5) + (2.0 * L5 * L6 - L6 * L4 + L5 * L4) * t12 + (2.0 * L5 - L4) * t7)
        * s(b)
        + L4 * (da + db) * t10 * c(2.0 * b + 2.0 * a)
        // R7: θ5 ÷ θ9 is θ5 + θ9
        + h * da * L4 * ((L5 + L6) * t12 + t7 + L5 * t11 + t5 + t9) * s(2.0 * a + b)
        + h * da * L4 * (t8 + t6 + t10) * c(2.0 * a + b)
        + h * L4 * (da + db) * ((2.0 * L5 - L4) * (t12 + t11) + 2.0 * t9) * s(2.0 * b + 2.0 * a)
        + h * da * (L4 * (t6 + t10) + t8 * (L4 - 2.0 * L5)) * c(b);

    m[(3, 3)] =
        h * L4 * (da + db) * ((2.0 * L5 - L4) * (t12 + t11) + 2.0 * t9) * s(2.0 * b + 2.0 * a)
            + L4 * (da + db) * t10 * c(2.0 * b + 2.0 * a);
    m
}

#[test]
fn christoffel_coriolis_equals_repaired_printed_coriolis() {
    let mut rng = Rng::new(2024);
    let mut worst_vec: f64 = 0.0;
    let mut worst_mat: f64 = 0.0;
    for _ in 0..2000 {
        let p = common::random_inertial_parameters(&mut rng);
        let q = rng.vec4([1.0, 3.2, 3.2, 3.2]);
        let qd = rng.vec4([1.0, 2.0, 2.0, 2.0]);
        let t = Trig::new(&q);
        let c = coriolis_matrix(&p, &t, &qd);
        let printed = printed_coriolis(&p, &q, &qd);
        // Relative to the size of the entries (no cancellation in the scale).
        let scale_m = printed.abs().max().max(1e-300);
        let rel_m = (c - printed).abs().max() / scale_m;
        let scale_v = (printed.abs() * qd.abs()).max();
        let rel_v = (c * qd - printed * qd).abs().max() / scale_v;
        worst_vec = worst_vec.max(rel_v);
        worst_mat = worst_mat.max(rel_m);
        assert!(rel_v <= 1e-12, "C·q̇ at q = {q:?}, q̇ = {qd:?}: {} vs {}", c * qd, printed * qd);
        assert!(rel_m <= 1e-12, "C at q = {q:?}, q̇ = {qd:?}: {c} vs {printed}");
    }
    println!(
        "2000 random states: largest relative difference Christoffel vs printed: C·q̇ {worst_vec:.2e}, C {worst_mat:.2e}"
    );
}

#[test]
fn m_dot_minus_two_c_is_skew_symmetric() {
    let mut rng = Rng::new(99);
    let mut worst: f64 = 0.0;
    for _ in 0..1000 {
        let p = common::random_inertial_parameters(&mut rng);
        let q = rng.vec4([1.0, 3.2, 3.2, 3.2]);
        let qd = rng.vec4([1.0, 2.0, 2.0, 2.0]);
        let t = Trig::new(&q);
        let n = mass_matrix_dot(&p, &t, &qd) - coriolis_matrix(&p, &t, &qd) * 2.0;
        let scale = mass_matrix_dot(&p, &t, &qd).abs().max().max(1e-300);
        let asym = (n + n.transpose()).abs().max() / scale;
        worst = worst.max(asym);
        assert!(asym <= 1e-14, "Ṁ − 2C not skew at q = {q:?}: {n}");
        // Ṁ from the analytic partials agrees with differencing M along q̇.
        let h = 1e-6;
        let fd = (mass_matrix(&p, &Trig::new(&(q + qd * h)))
            - mass_matrix(&p, &Trig::new(&(q - qd * h))))
            / (2.0 * h);
        let mdot = mass_matrix_dot(&p, &t, &qd);
        assert!((fd - mdot).abs().max() <= 1e-7 * (1.0 + mdot.abs().max()), "{fd} vs {mdot}");
    }
    println!("largest |(Ṁ−2C) + (Ṁ−2C)ᵀ| / |Ṁ|: {worst:.2e}");
}

#[test]
fn coriolis_vector_equals_coriolis_matrix_times_velocity() {
    let mut rng = Rng::new(1);
    for _ in 0..500 {
        let p = common::random_inertial_parameters(&mut rng);
        let q = rng.vec4([1.0, 3.2, 3.2, 3.2]);
        let qd = rng.vec4([1.0, 2.0, 2.0, 2.0]);
        let t = Trig::new(&q);
        let a = coriolis_vector(&p, &t, &qd);
        let c = coriolis_matrix(&p, &t, &qd);
        let b = c * qd;
        assert!((a - b).abs().max() <= 1e-13 * (c.abs() * qd.abs()).max(), "{a} vs {b}");
    }
}
