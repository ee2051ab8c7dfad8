//! Kinematics: the tool coordinates of eq. 4.1, their inverse, the tool Jacobian, and the
//! constrained joint coordinates q3, q6, q7 of eq. 2.1.
//!
//! Eq. 4.1:
//! x_c1 = L2 − (L4+L6)(cos(q4+q5) + cos q4),  x_c2 = d − d_s − L6(sin(q4+q5) + sin q4),
//! x_c3 = q2 + 2.4,  x_c4 = q1 − d_s  (L2 = d_{1,2} = 0.25, d = d_{2,0'}).
//! Since L4 + L6 = L5 and L5 − L4 = L6 (Table 2.1), this is exactly the point mass θ12 (tool)
//! of the model: height L5 cos(q4+q5) + (L4+L6) cos q4 above the q4 pivot and radial distance
//! d − L6(sin(q4+q5) + sin q4) from the q2 axis.
//!
//! Inverse: with Cs = (L2 − x_c1)/(L4+L6) = 2 cos(q4 + q5/2) cos(q5/2) and
//! Ss = (d − d_s − x_c2)/L6 = 2 sin(q4 + q5/2) cos(q5/2), ρ = √(Cs² + Ss²) ≤ 2 is required and
//! cos(q5/2) = ρ/2, q4 + q5/2 = atan2(Ss, Cs); the two solutions differ in the sign of q5.
//!
//! Eq. 2.1: q3 = L4(cos(−q4−q5+π/2) + cos(−q4+π/2)) + d = d + L4(sin(q4+q5) + sin q4),
//! q6 = −q5, q7 = π − q4.

use crate::parameters::{D, DS, L2, L4, L6};
use crate::{Mat4, Vec4};

/// Constant of x_c3 = q2 + 2.4 in eq. 4.1 (rad).
pub const X_C3_OFFSET: f64 = 2.4;

/// Which of the two inverse-kinematics solutions of eq. 4.1 (they differ in the sign of q5;
/// the Table 4.1 scenario uses [`Branch::Q5Negative`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub enum Branch {
    /// q5 < 0 (q5 ∈ (−π, 0]); the branch of the Table 4.1 start q0 = [−0.08, 0, −0.2439, −1.1989].
    #[default]
    Q5Negative,
    /// q5 > 0 (q5 ∈ [0, π)); Table 4.1 start q0 = [−0.08, 0, −1.4428, +1.1989].
    Q5Positive,
}

impl Branch {
    /// The branch a configuration lies on (q5 = 0 counts as [`Branch::Q5Positive`]).
    pub fn of(q: &Vec4) -> Branch {
        if q[3] < 0.0 { Branch::Q5Negative } else { Branch::Q5Positive }
    }
}

/// Why an inverse-kinematics evaluation failed.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum KinematicsError {
    /// The tool point is out of reach: ρ = √(Cs² + Ss²) > 2.
    #[error("tool point out of reach: rho = {rho} > 2 (x_c1 = {x_c1}, x_c2 = {x_c2})")]
    OutOfReach {
        /// The reach measure ρ (≤ 2 when reachable).
        rho: f64,
        /// The requested x_c1 (m).
        x_c1: f64,
        /// The requested x_c2 (m).
        x_c2: f64,
    },
    /// The arm is stretched (sin q5 = 0): the tool Jacobian is singular, joint velocities are
    /// undefined.
    #[error("singular arm configuration: q5 = {q5} (sin q5 = 0)")]
    Singular {
        /// The elbow angle q5.
        q5: f64,
    },
    /// An input is NaN or infinite.
    #[error("non-finite {quantity} in the kinematics")]
    NonFinite {
        /// Which input: "x", "xd", "xdd", "q" or "qd".
        quantity: &'static str,
    },
}

/// The constrained joint coordinates of eq. 2.1.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ConstrainedCoordinates {
    /// Slider translation q3 = d + L4(sin(q4+q5) + sin q4) (m).
    pub q3: f64,
    /// q6 = −q5 (rad).
    pub q6: f64,
    /// q7 = π − q4 (rad).
    pub q7: f64,
}

/// q3, q6, q7 of eq. 2.1 at `q` = [q1, q2, q4, q5].
pub fn constrained_coordinates(q: &Vec4) -> ConstrainedCoordinates {
    let (q4, q5) = (q[2], q[3]);
    ConstrainedCoordinates {
        q3: L4
            * ((-q4 - q5 + core::f64::consts::FRAC_PI_2).cos()
                + (-q4 + core::f64::consts::FRAC_PI_2).cos())
            + D,
        q6: -q5,
        q7: core::f64::consts::PI - q4,
    }
}

/// The tool coordinates x_c = [x_c1, x_c2, x_c3, x_c4] of eq. 4.1.
pub fn tool_coordinates(q: &Vec4) -> Vec4 {
    let (s4, c4) = q[2].sin_cos();
    let (s45, c45) = (q[2] + q[3]).sin_cos();
    Vec4::new(L2 - (L4 + L6) * (c45 + c4), D - DS - L6 * (s45 + s4), q[1] + X_C3_OFFSET, q[0] - DS)
}

/// The tool Jacobian J(q) = ∂x_c/∂q (rows x_c1..x_c4, columns q1, q2, q4, q5).
pub fn tool_jacobian(q: &Vec4) -> Mat4 {
    let (s4, c4) = q[2].sin_cos();
    let (s45, c45) = (q[2] + q[3]).sin_cos();
    let k = L4 + L6;
    Mat4::new(
        0.0,
        0.0,
        k * (s45 + s4),
        k * s45, //
        0.0,
        0.0,
        -L6 * (c45 + c4),
        -L6 * c45, //
        0.0,
        1.0,
        0.0,
        0.0, //
        1.0,
        0.0,
        0.0,
        0.0,
    )
}

/// J̇(q, q̇) q̇, the velocity-product part of ẍ_c = J q̈ + J̇ q̇.
pub fn tool_jacobian_dot_qd(q: &Vec4, qd: &Vec4) -> Vec4 {
    jacobian_dot_qd(&ArmAngles::new(q), qd)
}

/// sin/cos of q4 and q4 + q5, the only angles of eq. 4.1's arm block.
#[derive(Clone, Copy)]
struct ArmAngles {
    s4: f64,
    c4: f64,
    s45: f64,
    c45: f64,
}

impl ArmAngles {
    fn new(q: &Vec4) -> Self {
        let (s4, c4) = q[2].sin_cos();
        let (s45, c45) = (q[2] + q[3]).sin_cos();
        ArmAngles { s4, c4, s45, c45 }
    }
}

fn jacobian_dot_qd(a: &ArmAngles, qd: &Vec4) -> Vec4 {
    let ArmAngles { s4, c4, s45, c45 } = *a;
    let w4 = qd[2];
    let w45 = qd[2] + qd[3];
    Vec4::new(
        (L4 + L6) * (c45 * w45 * w45 + c4 * w4 * w4),
        L6 * (s45 * w45 * w45 + s4 * w4 * w4),
        0.0,
        0.0,
    )
}

/// The joint coordinates q with tool coordinates `x` (inverse of eq. 4.1) on `branch`.
pub fn joint_coordinates(x: &Vec4, branch: Branch) -> Result<Vec4, KinematicsError> {
    if !x.iter().all(|v| v.is_finite()) {
        return Err(KinematicsError::NonFinite { quantity: "x" });
    }
    let cs = (L2 - x[0]) / (L4 + L6);
    let ss = (D - DS - x[1]) / L6;
    let rho = cs.hypot(ss);
    if rho > 2.0 {
        return Err(KinematicsError::OutOfReach { rho, x_c1: x[0], x_c2: x[1] });
    }
    let half = (0.5 * rho).min(1.0).acos(); // |q5| / 2
    let q5 = match branch {
        Branch::Q5Negative => -2.0 * half,
        Branch::Q5Positive => 2.0 * half,
    };
    let q4 = ss.atan2(cs) - 0.5 * q5;
    Ok(Vec4::new(x[3] + DS, x[2] - X_C3_OFFSET, q4, q5))
}

/// Joint velocities and accelerations from tool velocities and accelerations at `q`:
/// q̇ = J⁻¹ ẋ, q̈ = J⁻¹ (ẍ − J̇ q̇). Exact (no differencing); fails where sin q5 = 0.
pub fn joint_derivatives(q: &Vec4, xd: &Vec4, xdd: &Vec4) -> Result<(Vec4, Vec4), KinematicsError> {
    for (v, quantity) in [(q, "q"), (xd, "xd"), (xdd, "xdd")] {
        if !v.iter().all(|x| x.is_finite()) {
            return Err(KinematicsError::NonFinite { quantity });
        }
    }
    // One set of sines and cosines for J(q) (twice) and J̇ q̇.
    let a = ArmAngles::new(q);
    let qd = solve_jacobian(&a, q, xd)?;
    let qdd = solve_jacobian(&a, q, &(xdd - jacobian_dot_qd(&a, &qd)))?;
    Ok((qd, qdd))
}

/// Solves J(q) v = rhs (J is block diagonal: a 2×2 arm block and a permutation); `a` holds
/// the angles of `q` (used for the error value).
fn solve_jacobian(a: &ArmAngles, q: &Vec4, rhs: &Vec4) -> Result<Vec4, KinematicsError> {
    let ArmAngles { s4, c4, s45, c45 } = *a;
    let k = L4 + L6;
    // [a b; c e] [v4; v5] = [rhs0; rhs1]
    let (a, b) = (k * (s45 + s4), k * s45);
    let (c, e) = (-L6 * (c45 + c4), -L6 * c45);
    let det = a * e - b * c; // = k L6 sin q5
    if det.abs() <= 1e-12 * k * L6 {
        return Err(KinematicsError::Singular { q5: q[3] });
    }
    let v4 = (e * rhs[0] - b * rhs[1]) / det;
    let v5 = (a * rhs[1] - c * rhs[0]) / det;
    Ok(Vec4::new(rhs[3], rhs[2], v4, v5))
}
