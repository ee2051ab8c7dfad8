//! The desired trajectory of Table 4.1: x_d(t) = x0 + A sin(ω t + φ) in the tool coordinates
//! of eq. 4.1 (ω = 0.2 rad/s, zero phase in the report), mapped to joint space by the inverse
//! kinematics with exact derivatives q̇ = J⁻¹ ẋ, q̈ = J⁻¹ (ẍ − J̇ q̇).
//!
//! Table 4.1: amplitudes [0.08, 0.1, 0.9420, 0.1], initial positions
//! [−0.1343, 0.2766, 2.4, −0.265] for x_c1..x_c4. The path stays reachable over the whole
//! period (ρ ∈ [1.603, 1.792] < 2). On the q5 < 0 branch it visits q1 ∈ [−0.18, 0.02] m,
//! q2 ∈ [−0.942, 0.942], q4 ∈ [−0.604, 0.045], q5 ∈ [−1.282, −0.921] rad.

use crate::Vec4;
use crate::kinematics::{Branch, KinematicsError, joint_coordinates, joint_derivatives};

/// Initial positions x0 of Table 4.1 [m, m, rad, m].
pub const TABLE_4_1_X0: [f64; 4] = [-0.1343, 0.2766, 2.4, -0.265];
/// Amplitudes A of Table 4.1 [m, m, rad, m].
pub const TABLE_4_1_AMPLITUDE: [f64; 4] = [0.08, 0.1, 0.9420, 0.1];
/// Angular frequency of the Table 4.1 sine (rad/s).
pub const TABLE_4_1_OMEGA: f64 = 0.2;
/// The Table 4.1 start on the q5 < 0 branch, at rest: the inverse of eq. 4.1 at x0 (the
/// digits of [`crate::kinematics::joint_coordinates`] in f64, checked by a test), i.e.
/// q_d(0) of the Table 4.1 trajectory.
pub const TABLE_4_1_Q0: [f64; 4] =
    [-0.08000000000000002, 0.0, -0.24391931045853377, -1.1989270730660655];

/// Tool-space sample of the desired trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ToolSample {
    /// x_d(t)
    pub x: Vec4,
    /// ẋ_d(t)
    pub xd: Vec4,
    /// ẍ_d(t)
    pub xdd: Vec4,
}

/// Joint-space sample of the desired trajectory.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct JointSample {
    /// q_d(t) = [q1, q2, q4, q5]
    pub q: Vec4,
    /// q̇_d(t)
    pub qd: Vec4,
    /// q̈_d(t)
    pub qdd: Vec4,
}

/// x_d(t) = x0 + A sin(ω t + φ) per tool coordinate, on one inverse-kinematics branch.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SineTrajectory {
    /// Offsets x0 [m, m, rad, m].
    pub x0: Vec4,
    /// Amplitudes A [m, m, rad, m].
    pub amplitude: Vec4,
    /// Angular frequency ω (rad/s).
    pub omega: f64,
    /// Phase φ (rad) (common to all four coordinates).
    pub phase: f64,
    /// Inverse-kinematics branch.
    pub branch: Branch,
}

impl Default for SineTrajectory {
    fn default() -> Self {
        Self::table_4_1()
    }
}

impl SineTrajectory {
    /// Table 4.1 on the q5 < 0 branch, zero phase.
    pub fn table_4_1() -> Self {
        SineTrajectory {
            x0: Vec4::from(TABLE_4_1_X0),
            amplitude: Vec4::from(TABLE_4_1_AMPLITUDE),
            omega: TABLE_4_1_OMEGA,
            phase: 0.0,
            branch: Branch::Q5Negative,
        }
    }

    /// The period 2π/ω (s).
    pub fn period(&self) -> f64 {
        core::f64::consts::TAU / self.omega
    }

    /// x_d, ẋ_d, ẍ_d at time `t`.
    pub fn tool(&self, t: f64) -> ToolSample {
        let (s, c) = (self.omega * t + self.phase).sin_cos();
        let w = self.omega;
        ToolSample {
            x: self.x0 + self.amplitude * s,
            xd: self.amplitude * (w * c),
            xdd: self.amplitude * (-w * w * s),
        }
    }

    /// q_d, q̇_d, q̈_d at time `t` (exact derivatives through the tool Jacobian).
    pub fn joint(&self, t: f64) -> Result<JointSample, KinematicsError> {
        let ts = self.tool(t);
        let q = joint_coordinates(&ts.x, self.branch)?;
        let (qd, qdd) = joint_derivatives(&q, &ts.xd, &ts.xdd)?;
        Ok(JointSample { q, qd, qdd })
    }
}
