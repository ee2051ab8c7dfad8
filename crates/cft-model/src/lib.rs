//! The CFT robot model of the 2004 Eindhoven traineeship report *Adaptive mutual
//! synchronization of a CFT robot system*: dynamics of Appendix A (eq. 2.2), parameters of
//! Table B.1, friction of eq. 2.3 and its regressor (eq. 3.11), kinematics of eq. 2.1 / 4.1 and
//! the desired trajectory of Table 4.1. No FMI here.
//!
//! Joint order everywhere: q = [q1, q2, q4, q5] (m, rad, rad, rad), index 0..3.
//!
//! ```
//! use cft_model::{Parameters, Robot, SineTrajectory, Trig, Vec4, forward_dynamics, gravity};
//!
//! let p = Parameters::table_b1(Robot::One);
//! let q0 = SineTrajectory::table_4_1().joint(0.0).unwrap().q; // [-0.08, 0, -0.2439, -1.1989]
//! // Holding the arm at rest against gravity gives zero acceleration.
//! let tau = gravity(&p, &Trig::new(&q0));
//! let qdd = forward_dynamics(&p, &q0, &Vec4::zeros(), &tau).unwrap();
//! assert!(qdd.norm() < 1e-12);
//!
//! // The same with the precomputed path (build once per parameter set, evaluate often).
//! let dynamics = cft_model::Dynamics::new(&p);
//! let fast = dynamics.forward_dynamics(&q0, &Vec4::zeros(), &tau).unwrap();
//! assert!((fast - qdd).norm() < 1e-12);
//! ```
//!
//! # Repairs of the printed appendix (R1–R10, P1–P3)
//!
//! The same text is `crates/cft-model/docs/repairs.md`.
//!
#![doc = include_str!("../docs/repairs.md")]
//!
//! # Armature
#![doc = include_str!("../docs/armature.md")]
//!
//! # Modules
//!
//! - [`parameters`]: Table B.1, Table 2.1, armature defaults.
//! - [`trig`]: the shared sines and cosines of one q.
//! - [`dual`]: [`Dual`] numbers and the [`Real`] scalars for exact derivatives by
//!   forward-mode automatic differentiation ([`Dynamics::forward_dynamics_real`],
//!   [`Dynamics::inverse_dynamics_real`]).
//! - [`dynamics`]: M, C, g, forward/inverse dynamics, energies. The free functions are the
//!   reference transcription of Appendix A; [`Dynamics`] is the same model with every
//!   parameter-only quantity precomputed (one harmonic-series representation for M, Ṁ,
//!   C q̇ and C v, exp-form friction, a 4×4 LDLᵀ solve): faster per forward-dynamics
//!   evaluation (measured in docs/performance.md), equal to rounding. Use it in loops.
//! - [`friction`](mod@friction): f(q̇) and the regressor W(q̇).
//! - [`kinematics`]: eq. 4.1, its inverse, eq. 2.1.
//! - [`trajectory`]: Table 4.1 in joint space.

pub mod dual;
pub mod dynamics;
pub mod friction;
pub mod joints;
pub mod kinematics;
pub mod parameters;
pub mod trajectory;
pub mod trig;

/// A joint-space (or tool-space) 4-vector.
pub type Vec4 = nalgebra::SVector<f64, 4>;
/// A 4×4 matrix (M, C, J).
pub type Mat4 = nalgebra::SMatrix<f64, 4, 4>;
/// The friction regressor W(q̇) of eq. 3.11, 4×12, with f = W θ_lin.
pub type Regressor = nalgebra::SMatrix<f64, 4, 12>;

pub use dual::{Dual, Real};
pub use dynamics::{
    Dynamics, DynamicsError, MassFactor, Terms, coriolis_matrix, coriolis_vector, forward_dynamics,
    gravity, inverse_dynamics, kinetic_energy, mass_matrix, mass_matrix_dot, mass_matrix_partials,
    potential_energy, smallest_eigenvalue, tanh_exp_form, terms,
};
pub use friction::{friction, friction_jacobian_diagonal, friction_regressor};
pub use joints::JOINT_NAMES;
pub use kinematics::{
    Branch, ConstrainedCoordinates, KinematicsError, constrained_coordinates, joint_coordinates,
    joint_derivatives, tool_coordinates, tool_jacobian, tool_jacobian_dot_qd,
};
pub use parameters::{Parameters, Robot, default_armature};
pub use trajectory::{JointSample, SineTrajectory, ToolSample};
pub use trig::Trig;
