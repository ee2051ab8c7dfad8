//! g(q) = ∇P(q) (Appendix A gravity vector, P from docs/repairs.md), the symmetry of ∂g/∂q,
//! and energy conservation of eq. 2.2 without friction: with τ = g(q) the kinetic energy is
//! constant, with τ = 0 the total energy ½q̇ᵀMq̇ + P is constant (accurate RK4 integration).

mod common;

use cft_model::{
    Parameters, Robot, SineTrajectory, Trig, Vec4, gravity, kinetic_energy, mass_matrix,
    potential_energy, smallest_eigenvalue,
};
use common::Rng;

#[test]
fn gravity_is_the_gradient_of_the_potential_energy() {
    let mut rng = Rng::new(17);
    let h = 1e-6;
    for _ in 0..500 {
        let p = common::random_inertial_parameters(&mut rng);
        let q = rng.vec4([1.0, 3.2, 3.2, 3.2]);
        let g = gravity(&p, &Trig::new(&q));
        let scale = g.abs().max().max(1.0);
        for i in 0..4 {
            let mut step = Vec4::zeros();
            step[i] = h;
            let fd =
                (potential_energy(&p, &(q + step)) - potential_energy(&p, &(q - step))) / (2.0 * h);
            assert!(
                (g[i] - fd).abs() <= 1e-8 * scale,
                "g[{i}] = {} vs ∂P/∂q = {fd} at {q:?}",
                g[i]
            );
        }
    }
}

#[test]
fn gravity_jacobian_is_symmetric() {
    let mut rng = Rng::new(23);
    let h = 1e-6;
    let mut worst: f64 = 0.0;
    for _ in 0..500 {
        let p = common::random_inertial_parameters(&mut rng);
        let q = rng.vec4([1.0, 3.2, 3.2, 3.2]);
        let g_of = |q: &Vec4| gravity(&p, &Trig::new(q));
        let mut jac = cft_model::Mat4::zeros();
        for j in 0..4 {
            let mut dir = Vec4::zeros();
            dir[j] = 1.0;
            jac.set_column(j, &common::central_difference(&g_of, &q, &dir, h));
        }
        let scale = jac.abs().max().max(1.0);
        let asym = (jac - jac.transpose()).abs().max() / scale;
        worst = worst.max(asym);
        assert!(asym <= 1e-8, "∂g/∂q not symmetric at {q:?}: {jac}");
        // q1 and q2 do not enter the potential energy
        assert!(jac.column(0).abs().max() == 0.0 && jac.column(1).abs().max() == 0.0);
    }
    println!("largest asymmetry of the finite-difference ∂g/∂q (relative): {worst:.2e}");
}

/// Integrates 5 s with RK4 (step `h`), returns (largest relative drift of `conserved`,
/// smallest eigenvalue of M met).
fn run(
    p: &Parameters,
    q0: Vec4,
    qd0: Vec4,
    h: f64,
    tau: &dyn Fn(&Vec4, &Vec4) -> Vec4,
    conserved: &dyn Fn(&Vec4, &Vec4) -> f64,
    scale: f64,
) -> (f64, f64, Vec4) {
    let (mut q, mut qd) = (q0, qd0);
    let e0 = conserved(&q, &qd);
    let mut drift: f64 = 0.0;
    let mut min_eig = f64::INFINITY;
    let steps = (5.0 / h).round() as usize;
    for k in 0..steps {
        (q, qd) = common::rk4_step(p, &q, &qd, h, tau).expect("M stays positive definite");
        drift = drift.max((conserved(&q, &qd) - e0).abs() / scale);
        if k % 10 == 0 {
            min_eig = min_eig.min(smallest_eigenvalue(&mass_matrix(p, &Trig::new(&q))));
        }
    }
    (drift, min_eig, q)
}

#[test]
fn kinetic_energy_is_conserved_with_gravity_held() {
    let start = SineTrajectory::table_4_1().joint(0.0).unwrap().q;
    for robot in [Robot::One, Robot::Two] {
        let p = common::without_friction(Parameters::table_b1(robot));
        let qd0 = Vec4::new(0.02, 0.15, 0.03, -0.04);
        let hold = |q: &Vec4, _: &Vec4| gravity(&p, &Trig::new(q));
        let ke = |q: &Vec4, qd: &Vec4| kinetic_energy(&p, q, qd);
        let k0 = ke(&start, &qd0);
        let (drift, min_eig, q_end) = run(&p, start, qd0, 1e-3, &hold, &ke, k0);
        println!(
            "{robot:?}, τ = g(q), 5 s RK4 h = 1 ms: K0 = {k0:.4e} J, max |K − K0|/K0 = {drift:.2e}, \
             smallest eig(M) met {min_eig:.4}, q(5 s) = {:.3?}",
            q_end.as_slice()
        );
        assert!(drift <= 1e-8, "{robot:?}: kinetic energy drift {drift:e}");
        assert!((q_end - start).norm() > 0.1, "the arm moved");
    }
}

/// The stable rest configuration (P minimal, arm hanging): with
/// P = g[A cos(q4+q5) − B sin(q4+q5) − C sin q4 + D cos q4], q4+q5 = π − atan2(B, A) and
/// q4 = π − atan2(C, D).
fn hanging_rest(p: &Parameters) -> Vec4 {
    use cft_model::parameters::{L4, L5, L6};
    let th = |i: usize| p.theta[i - 1];
    let a = th(9) + L5 * (th(11) + th(12));
    let b = th(10);
    let c = th(6) + th(8);
    let d = th(5) + th(7) + L4 * th(11) + (L4 + L6) * th(12);
    let q4 = std::f64::consts::PI - c.atan2(d);
    let q45 = std::f64::consts::PI - b.atan2(a);
    Vec4::new(0.0, 0.0, q4, q45 - q4)
}

#[test]
fn total_energy_is_conserved_without_torque() {
    for robot in [Robot::One, Robot::Two] {
        let p = common::without_friction(Parameters::table_b1(robot));
        // A swing about the hanging rest configuration, so that M stays positive definite
        // (a free fall from the Table 4.1 start leaves the region where the identified model
        // is positive definite, see the crate documentation).
        let rest = hanging_rest(&p);
        assert!(gravity(&p, &Trig::new(&rest)).norm() < 1e-12, "rest is an equilibrium");
        let qd0 = Vec4::new(0.05, 0.4, 0.8, -0.6);
        let free = |_: &Vec4, _: &Vec4| Vec4::zeros();
        let energy = |q: &Vec4, qd: &Vec4| kinetic_energy(&p, q, qd) + potential_energy(&p, q);
        let k0 = kinetic_energy(&p, &rest, &qd0);
        let (drift, min_eig, q_end) = run(&p, rest, qd0, 1e-3, &free, &energy, k0);
        println!(
            "{robot:?}, τ = 0, 5 s RK4 h = 1 ms from rest q = {:.3?} with K0 = {k0:.3} J: \
             max |E − E0|/K0 = {drift:.2e}, smallest eig(M) met {min_eig:.4}, q(5 s) = {:.3?}",
            rest.as_slice(),
            q_end.as_slice()
        );
        assert!(min_eig > 0.0);
        assert!(drift <= 1e-8, "{robot:?}: energy drift {drift:e}");
        assert!((q_end - rest).norm() > 0.1, "the arm moved");
    }
}
