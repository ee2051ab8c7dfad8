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
//! # Repairs of the printed appendix
//!
//! The report is available as an OCR copy; Appendix A has defects. This crate uses the
//! following readings (ids as in the project note `cft-model.md`).
//!
//! Plain OCR repairs:
//!
//! | id | entry | reading used |
//! |---|---|---|
//! | R1 | M₁₂ | the line ½(θ7+θ5+θ12L6)(cos(−q2+q4) − cos(q2+q4)) is printed twice; it counts once |
//! | R2 | M₂₂ | the one-line fragment "M₂₂ = ((L5−L4)(sin q5 + sin(q5−q2+q4))θ10" is dropped; the long M₂₂ is used |
//! | R3 | M₂₂ | −2cos(q4 d₂,₀')θ8 is −2 d cos(q4) θ8 |
//! | R4 | M₂₂ | stray `\end{cases}` and bullets "- +" are layout; the sign is + |
//! | R5 | C₁₃, C₁₄ | unbalanced ")" at the "×" line breaks are dropped |
//! | R6 | C₂₂ | the garbled last line is ½(L4(θ5+θ7) + L6θ12(L4−L5) − L5θ7)(q̇5 sin q5 − (2q̇4+q̇5) sin(2q4+q5)) − (q̇4+q̇5) cos(2q5+2q4) L4θ10 + d q̇4 (θ8+θ6) sin q4 |
//! | R7 | C₄₃ | θ5 ÷ θ9 is θ5 + θ9 |
//! | R8 | M₃₄ | θ11·(L5² + ½(cos q5 − cos(q5+2q4))L4L5 + ½(1+cos(2q5+2q4))(L4²−2L4L5)) |
//! | R9 | f | 1 − 2/(1+e^{2wq̇}) = tanh(w q̇); the free functions evaluate it as libm tanh, [`Dynamics`] in the printed exponential form rearranged to be finite everywhere ([`tanh_exp_form`]) |
//! | R10 | eq. 2.3 | B_v·q is B_v·q̇ |
//!
//! Corrections proved by the physics (printed C must be the Christoffel matrix of printed M):
//!
//! | id | entry | correction |
//! |---|---|---|
//! | P1 | M₂₂ | +(2 sin(q4+q5) d − (cos q5 **−** cos(q5+2q4)) L6) L4 θ12 (printed +) |
//! | P2 | C₂₂ | add + d (q̇4+q̇5) θ10 sin(q4+q5) (lost in the R6 garble) |
//! | P3 | M₃₄ | the last line is (cos q5 L6 − ½(2 + 2cos(2q5+2q4) + cos(q5+2q4) − cos q5) L4) L5 θ12 − ½(cos q5 + cos(q5+2q4)) L6 L4 θ12 |
//!
//! With these, the printed C (typed into the tests, R5–R7 and P2 applied) equals the
//! Christoffel matrix computed here from the analytic ∂M/∂q (to rounding), Ṁ − 2C is
//! skew-symmetric, g = ∇P, and M is the kinetic energy of a simple reconstruction (slider
//! q3 = d + L4(sin(q4+q5) + sin q4), first moments θ5..θ10 on links 4, 6, 5, point masses θ11
//! at the end of link 5 (offset d6 out of the arm plane) and θ12 at the tool, base mass θ1
//! with first moments θ2, θ3 and inertia θ4): all checked in `tests/`.
//!
//! # Armature
#![doc = include_str!("../docs/armature.md")]
//!
//! # Modules
//!
//! - [`parameters`]: Table B.1, Table 2.1, armature defaults.
//! - [`trig`]: the shared sines and cosines of one q.
//! - [`dynamics`]: M, C, g, forward/inverse dynamics, energies. The free functions are the
//!   reference transcription of Appendix A; [`Dynamics`] is the same model with every
//!   parameter-only quantity precomputed (one harmonic-series representation for M, Ṁ,
//!   C q̇ and C v, exp-form friction, a 4×4 LDLᵀ solve): about 2.2× faster per
//!   forward-dynamics evaluation, equal to rounding. Use it in loops.
//! - [`friction`](mod@friction): f(q̇) and the regressor W(q̇).
//! - [`kinematics`]: eq. 4.1, its inverse, eq. 2.1.
//! - [`trajectory`]: Table 4.1 in joint space.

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
