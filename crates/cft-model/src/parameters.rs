//! Model parameters: the identified vector θ1..θ32 of Table B.1 (meaning in Table 2.3),
//! the dimensions of Table 2.1, and the reflected rotor inertia ("armature") this crate adds
//! to the diagonal of M(q) (see the crate documentation for why and how much).
//!
//! θ1..θ12 are the inertial base parameters of Appendix A (masses, first moments, one lumped
//! inertia), θ13..θ24 the linear friction parameters of eq. 3.10 (B_v, B_f1, B_f2 per joint),
//! θ25..θ32 the friction "widths" w_{1,j}, w_{2,j} of eq. 2.3. Joint order is q1, q2, q4, q5.

/// Base rotation axis to link-4 pivot offset L4 (m) (Table 2.1).
pub const L4: f64 = 0.05;
/// Length L5 of link 5 (m) (Table 2.1).
pub const L5: f64 = 0.35;
/// Length L6 of link 6 (m) (Table 2.1).
pub const L6: f64 = 0.30;
/// Out-of-plane offset d6 of link 6 (m) (Table 2.1, printed "D6").
pub const D6: f64 = 0.04;
/// Offset d = d_{2,0'} (m) (Table 2.1, printed "D_{2 0'}"), the slider offset of eq. 2.1.
pub const D: f64 = 0.0916;
/// Offset d_s (m) of the tool coordinates (Table 2.1, eq. 4.1).
pub const DS: f64 = 0.185;
/// L2 = d_{1,2} (m) (Table 2.1): the constant in x_c1 of eq. 4.1.
pub const L2: f64 = 0.25;
/// Acceleration of gravity (m/s²) used by Appendix A.
pub const GRAVITY: f64 = 9.81;

/// Which of the two identified robots (the two columns of Table B.1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Robot {
    /// Robot 1, plate number 669358.
    One,
    /// Robot 2, plate number 677528.
    Two,
}

impl Robot {
    /// The robot with report number `n` (1 or 2); `None` otherwise.
    pub fn from_number(n: i64) -> Option<Robot> {
        match n {
            1 => Some(Robot::One),
            2 => Some(Robot::Two),
            _ => None,
        }
    }

    /// The report's number of this robot (1 or 2).
    pub fn number(self) -> u8 {
        match self {
            Robot::One => 1,
            Robot::Two => 2,
        }
    }
}

/// Names of θ1..θ32 (index 0 is θ1), as in Table 2.3 / Table B.1.
pub const THETA_NAMES: [&str; 32] = [
    "m1+m2",
    "m2*l_xc2",
    "m2*l_yc2",
    "I_2 (lumped inertia about the q2 axis)",
    "m4*l_xc4",
    "m4*l_yc4",
    "m6*l_xc6",
    "m6*l_yc6",
    "m5*l_xc5",
    "m5*l_yc5",
    "m6",
    "m7+m8",
    "B_v1",
    "B_v2",
    "B_v4",
    "B_v5",
    "B_f1,1",
    "B_f1,2",
    "B_f1,4",
    "B_f1,5",
    "B_f2,1",
    "B_f2,2",
    "B_f2,4",
    "B_f2,5",
    "w_{1,1}",
    "w_{1,2}",
    "w_{1,4}",
    "w_{1,5}",
    "w_{2,1}",
    "w_{2,2}",
    "w_{2,4}",
    "w_{2,5}",
];

/// SI units of θ1..θ32 (index 0 is θ1). Joint 1 is a translation, joints 2, 4, 5 rotations.
pub const THETA_UNITS: [&str; 32] = [
    "kg",
    "kg.m",
    "kg.m",
    "kg.m2",
    "kg.m",
    "kg.m",
    "kg.m",
    "kg.m",
    "kg.m",
    "kg.m",
    "kg",
    "kg",
    "N.s/m",
    "N.m.s/rad",
    "N.m.s/rad",
    "N.m.s/rad",
    "N",
    "N.m",
    "N.m",
    "N.m",
    "N",
    "N.m",
    "N.m",
    "N.m",
    "s/m",
    "s/rad",
    "s/rad",
    "s/rad",
    "s/m",
    "s/rad",
    "s/rad",
    "s/rad",
];

/// Table B.1, robot 1 (index 0 is θ1).
const TABLE_B1_ROBOT_1: [f64; 32] = [
    147.0161, 2.1448, -0.6363, 0.5931, 0.1701, -0.0561, 0.8392, 1.9397, -0.1428, 1.7807, 0.1498,
    4.4844, // θ1..θ12
    83.2946, 11.2104, 16.6527, 13.6684, // B_v
    -72.6918, -32.9333, 5.2337, -3.0435, // B_f1
    -85.4138, -42.4819, -4.3254, 5.5640, // B_f2
    149.9624, 142.7894, 8.6392, 27.6979, // w_1
    -100.2648, -142.2786, -1.8278, 12.0224, // w_2
];

/// Table B.1, robot 2 (index 0 is θ1).
const TABLE_B1_ROBOT_2: [f64; 32] = [
    121.3049, 0.3107, 4.1955, 1.7453, 0.8316, 0.8687, 0.8105, 1.6721, -0.1879, 1.7850, 0.8759,
    4.1328, // θ1..θ12
    97.2600, 9.0999, 11.6257, 9.6257, // B_v
    -54.9912, 18.4710, -3.5232, -5.8564, // B_f1
    -46.5915, 11.1605, 2.2684, 8.2304, // B_f2
    150.3190, 136.8945, -35.3699, 36.0641, // w_1
    -98.9881, -170.4702, -89.3236, 16.2942, // w_2
];

/// Default armature of robot 1 [kg, kg·m², kg·m², kg·m²] on [q1, q2, q4, q5].
/// See the crate documentation ("Armature") for how it was chosen.
pub const DEFAULT_ARMATURE_ROBOT_1: [f64; 4] = [0.0, 0.75, 0.55, 0.55];
/// Default armature of robot 2 [kg, kg·m², kg·m², kg·m²] on [q1, q2, q4, q5].
/// See the crate documentation ("Armature") for how it was chosen.
pub const DEFAULT_ARMATURE_ROBOT_2: [f64; 4] = [0.0, 0.0, 0.40, 0.40];

/// The parameters of one robot: θ1..θ32 and the armature added to the diagonal of M.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Parameters {
    /// θ1..θ32 of Table B.1; `theta[0]` is θ1.
    pub theta: [f64; 32],
    /// Reflected rotor inertia added to M_jj (joint order q1, q2, q4, q5). Zero gives the
    /// literal published model.
    pub armature: [f64; 4],
}

impl Parameters {
    /// Table B.1 for `robot` with that robot's default armature.
    pub fn table_b1(robot: Robot) -> Self {
        Parameters { armature: default_armature(robot), ..Self::published(robot) }
    }

    /// Table B.1 for `robot` with zero armature: the literal published model (whose M is not
    /// positive definite everywhere, see the crate documentation).
    pub fn published(robot: Robot) -> Self {
        let theta = match robot {
            Robot::One => TABLE_B1_ROBOT_1,
            Robot::Two => TABLE_B1_ROBOT_2,
        };
        Parameters { theta, armature: [0.0; 4] }
    }

    /// θ_i with the report's 1-based index (`th(1)` is θ1).
    ///
    /// # Panics
    /// If `i` is not in 1..=32.
    #[inline]
    pub fn th(&self, i: usize) -> f64 {
        self.theta[i - 1]
    }

    /// The linear friction parameters θ13..θ24 in the order of eq. 3.10:
    /// B_v1, B_v2, B_v4, B_v5, B_f1,1, B_f1,2, B_f1,4, B_f1,5, B_f2,1, B_f2,2, B_f2,4, B_f2,5.
    pub fn linear_friction(&self) -> [f64; 12] {
        let mut out = [0.0; 12];
        out.copy_from_slice(&self.theta[12..24]);
        out
    }

    /// The friction widths θ25..θ32: w_{1,1}, w_{1,2}, w_{1,4}, w_{1,5}, w_{2,1}, w_{2,2},
    /// w_{2,4}, w_{2,5}.
    pub fn friction_widths(&self) -> [f64; 8] {
        let mut out = [0.0; 8];
        out.copy_from_slice(&self.theta[24..32]);
        out
    }

    /// Replaces θ13..θ24 (e.g. with adapted estimates), order of eq. 3.10.
    pub fn set_linear_friction(&mut self, linear: &[f64; 12]) {
        self.theta[12..24].copy_from_slice(linear);
    }

    /// True when every θ and armature value is finite.
    pub fn is_finite(&self) -> bool {
        self.theta.iter().chain(self.armature.iter()).all(|v| v.is_finite())
    }
}

/// The default armature of `robot` ([`DEFAULT_ARMATURE_ROBOT_1`] or
/// [`DEFAULT_ARMATURE_ROBOT_2`]).
pub fn default_armature(robot: Robot) -> [f64; 4] {
    match robot {
        Robot::One => DEFAULT_ARMATURE_ROBOT_1,
        Robot::Two => DEFAULT_ARMATURE_ROBOT_2,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_b1_values_land_on_their_documented_indices() {
        let p = Parameters::published(Robot::One);
        assert_eq!(p.th(1), 147.0161);
        assert_eq!(p.th(12), 4.4844);
        assert_eq!(p.linear_friction()[0], p.th(13));
        assert_eq!(p.linear_friction()[11], p.th(24));
        assert_eq!(p.friction_widths()[0], p.th(25));
        assert_eq!(p.friction_widths()[7], p.th(32));
        assert_eq!(THETA_NAMES[12], "B_v1");
        assert_eq!(THETA_NAMES[24], "w_{1,1}");
        let q = Parameters::table_b1(Robot::Two);
        assert_eq!(q.theta, Parameters::published(Robot::Two).theta);
        assert_eq!(q.armature, DEFAULT_ARMATURE_ROBOT_2);
        assert_eq!(Parameters::published(Robot::Two).armature, [0.0; 4]);
    }

    #[test]
    fn robot_numbers_round_trip() {
        for r in [Robot::One, Robot::Two] {
            assert_eq!(Robot::from_number(i64::from(r.number())), Some(r));
        }
        assert_eq!(Robot::from_number(3), None);
    }
}
