//! Names and units of the four joints, q = [q1, q2, q4, q5] (the order of Appendix A): q1
//! the base translation (m), q2 the base rotation, q4 and q5 the rotations of links 4 and 5
//! (rad). Written once here for every crate that names a joint in a message or a variable
//! table (the two FMUs, the master), so that the names cannot drift apart.

/// Joint names in vector order, for messages.
pub const JOINT_NAMES: [&str; 4] = ["q1", "q2", "q4", "q5"];
/// What each joint is, one note per vector element (variable tables, documentation).
pub const JOINT_NOTES: [&str; 4] =
    ["q1: base translation", "q2: base rotation", "q4: link 4", "q5: link 5"];
/// Units of a joint position.
pub const POSITION_UNITS: [&str; 4] = ["m", "rad", "rad", "rad"];
/// Units of a joint velocity.
pub const VELOCITY_UNITS: [&str; 4] = ["m/s", "rad/s", "rad/s", "rad/s"];
/// Units of a joint force or torque.
pub const FORCE_UNITS: [&str; 4] = ["N", "N.m", "N.m", "N.m"];
/// Units of an inertia on the diagonal of M (mass for the translation, moment of inertia for
/// the rotations).
pub const INERTIA_UNITS: [&str; 4] = ["kg", "kg.m2", "kg.m2", "kg.m2"];
