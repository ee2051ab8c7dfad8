//! The dynamics over dual numbers (forward-mode automatic differentiation through the same
//! generic code as the `f64` path): the values are the `f64` evaluation bit for bit, and the
//! derivatives satisfy the identities of eq. 2.2 exactly (to rounding): ∂τ/∂q̈ = M(q),
//! ∂τ/∂q̇ = 2 C(q, q̇) + ∂f/∂q̇ (the Christoffel symbols are symmetric, so C(q, q̇) q̇ is a
//! quadratic form whose gradient is 2C), ∂g/∂q is symmetric (g = ∇P), and the forward
//! dynamics' derivative is the inverse dynamics' one solved with M: ∂q̈/∂q̇ = −M⁻¹ ∂τ/∂q̇.

use cft_model::{Dual, Dynamics, Parameters, Robot, Trig, Vec4, friction_jacobian_diagonal};
use nalgebra::SVector;

type D4 = Dual<4>;

fn states() -> Vec<(Vec4, Vec4, Vec4)> {
    (0..50)
        .map(|k| {
            let x = f64::from(k);
            let q = Vec4::new(
                0.1 * x.sin(),
                (0.37 * x).sin() * 3.0,
                -0.5 + 0.6 * (0.91 * x).cos(),
                (1.3 * x).sin(),
            );
            let qd = Vec4::new((0.7 * x).cos(), (0.3 * x).sin(), (1.1 * x).cos(), (0.5 * x).sin());
            let tau = Vec4::new(10.0 * (0.2 * x).sin(), 3.0, -2.0 * x.cos(), 1.0);
            (q, qd, tau)
        })
        .collect()
}

fn seeded(v: &Vec4) -> SVector<D4, 4> {
    SVector::from_fn(|i, _| D4::variable(v[i], i))
}

fn constant(v: &Vec4) -> SVector<D4, 4> {
    v.map(D4::from)
}

fn close(a: f64, b: f64, scale: f64) -> bool {
    (a - b).abs() <= 1e-12 * scale
}

#[test]
fn the_value_part_of_the_dual_forward_dynamics_is_the_f64_evaluation_bit_for_bit() {
    for robot in [Robot::One, Robot::Two] {
        let d = Dynamics::new(&Parameters::table_b1(robot));
        for (q, qd, tau) in states() {
            let (qdd, factor) = d.forward_dynamics_factored(&q, &qd, &tau).unwrap();
            let (dual, dual_factor) =
                d.forward_dynamics_real(&seeded(&q), &seeded(&qd), &constant(&tau)).unwrap();
            for i in 0..4 {
                assert_eq!(dual[i].re.to_bits(), qdd[i].to_bits());
            }
            assert_eq!(dual_factor.value(), factor);
        }
    }
}

#[test]
fn inverse_dynamics_derivatives_are_the_mass_matrix_and_twice_the_christoffel_matrix() {
    for robot in [Robot::One, Robot::Two] {
        let p = Parameters::table_b1(robot);
        let d = Dynamics::new(&p);
        for (q, qd, qdd) in states() {
            let t = Trig::new(&q);
            let m = d.mass_matrix(&t);
            let c = d.coriolis_matrix(&t, &qd);
            let fprime = friction_jacobian_diagonal(&p, &qd);
            let by_qdd = d.inverse_dynamics_real(&constant(&q), &constant(&qd), &seeded(&qdd));
            let by_qd = d.inverse_dynamics_real(&constant(&q), &seeded(&qd), &constant(&qdd));
            let scale_m = m.amax();
            let scale_c = (2.0 * c).amax() + fprime.amax();
            for i in 0..4 {
                assert_eq!(by_qdd[i].re.to_bits(), d.inverse_dynamics(&q, &qd, &qdd)[i].to_bits());
                for j in 0..4 {
                    assert!(close(by_qdd[i].eps[j], m[(i, j)], scale_m), "M {i}{j}");
                    let expected = 2.0 * c[(i, j)] + if i == j { fprime[i] } else { 0.0 };
                    assert!(close(by_qd[i].eps[j], expected, scale_c), "2C + f' {i}{j}");
                }
            }
            // At q̇ = 0 and q̈ = 0, ∂τ/∂q = ∂g/∂q: symmetric (g = ∇P).
            let g = d.inverse_dynamics_real(
                &seeded(&q),
                &constant(&Vec4::zeros()),
                &constant(&Vec4::zeros()),
            );
            let scale_g = g.iter().flat_map(|x| x.eps).fold(0.0f64, |a, b| a.max(b.abs()));
            for i in 0..4 {
                for j in 0..4 {
                    assert!(close(g[i].eps[j], g[j].eps[i], scale_g), "g' {i}{j}");
                }
            }
        }
    }
}

#[test]
fn forward_dynamics_derivative_is_the_inverse_dynamics_derivative_solved_with_m() {
    for robot in [Robot::One, Robot::Two] {
        let d = Dynamics::new(&Parameters::table_b1(robot));
        for (q, qd, tau) in states() {
            let (qdd, factor) = d.forward_dynamics_factored(&q, &qd, &tau).unwrap();
            for seed_velocity in [false, true] {
                let (sq, sqd) = if seed_velocity {
                    (constant(&q), seeded(&qd))
                } else {
                    (seeded(&q), constant(&qd))
                };
                let (fd, _) = d.forward_dynamics_real(&sq, &sqd, &constant(&tau)).unwrap();
                let id = d.inverse_dynamics_real(&sq, &sqd, &constant(&qdd));
                for j in 0..4 {
                    let column = -factor.solve(&Vec4::from_fn(|i, _| id[i].eps[j]));
                    let forward = Vec4::from_fn(|i, _| fd[i].eps[j]);
                    let scale = forward.amax().max(column.amax()).max(1e-300);
                    assert!((forward - column).amax() <= 1e-10 * scale, "{forward} vs {column}");
                }
            }
        }
    }
}
