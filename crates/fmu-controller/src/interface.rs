//! The controller FMU's variable table: the single source of the value references, the XML
//! and the documentation; and [`BINDINGS`], which binds each variable of the table to the
//! model's field or method (in table order, checked at compile time), from which the
//! value-reference dispatch of [`ControllerModel`]'s getters and setters is built.
//!
//! A new variable is its row in [`INTERFACE`], its row in [`BINDINGS`] and the field that
//! holds it; its value references, length and position come from the table alone.
//!
//! Joint order everywhere: `[q1, q2, q4, q5]` (base translation m, base rotation rad, link-4
//! and link-5 rotations rad). θ̂ is in the order of eq. 3.10: B_v1, B_v2, B_v4, B_v5,
//! B_f1,1 … B_f1,5, B_f2,1 … B_f2,5 (θ13..θ24 of Table B.1).
//!
//! Robot-dependent defaults (one XML start value cannot depend on `robot`) use a sentinel
//! start value, resolved at initialization and shown in a calculated parameter:
//! `Gamma[p] = 0` is the robot's eq. 4.5 value (`Gamma_used`), `Lambda[j] = −1` the
//! robot's eq. 5.16 value (`Lambda_used`), `armature[j] = −1` the robot's default armature
//! (`armature_used`), and θ̂(0) is Table B.1 times (1 + `theta_rel_error`) unless
//! `theta_hat0_absolute` is true (`theta_hat0_used`).

use cft_control::{Coupling, FirstSample, JointMode, Law};
use cft_model::kinematics::Branch;
use cft_model::trajectory::{TABLE_4_1_AMPLITUDE, TABLE_4_1_OMEGA, TABLE_4_1_X0};
use model_description::binding::{Binding, Slot, boolean_slots, integer_slots, real_slots};
use model_description::{
    BaseType, Capabilities, Causality, DefaultExperiment, Interface, STANDARD_LOG_CATEGORIES,
    Start, StepRefusal, Unit, Var, Variability,
};

use crate::model::ControllerModel;

/// The Table 4.1 start on the q5 < 0 branch: the inverse of eq. 4.1 at
/// x_c = [−0.1343, 0.2766, 2.4, −0.265] (= q_d(0) of the default trajectory), the start
/// value of the inputs `q` and `q_other`. A test checks these digits against cft-model.
pub const DEFAULT_Q0: [f64; 4] = cft_model::trajectory::TABLE_4_1_Q0;

/// diag(K_p) of eq. 4.3.
pub const DEFAULT_KP: [f64; 4] = [1000.0, 1000.0, 12000.0, 12000.0];
/// diag(K_d) of eq. 4.4.
pub const DEFAULT_KD: [f64; 4] = [60.0, 30.0, 300.0, 300.0];
/// Joint modes of the chapter 4 introduction: q1 adaptive, q2 model-based, q4 and q5 PD.
pub const DEFAULT_JOINT_MODE: [i32; 4] = [1, 2, 3, 3];
/// Default cut-off of the low-pass velocity estimator \[Hz\] (not from the report).
pub const DEFAULT_LOWPASS_CUTOFF: f64 = 50.0;
/// Default bandwidth of the α-β-γ observer \[Hz\] (not from the report).
pub const DEFAULT_OBSERVER_BANDWIDTH: f64 = 50.0;
/// Default end of the error-index window: the largest double, i.e. "to the end of the run".
pub const DEFAULT_INDEX_TO: f64 = f64::MAX;
// The parameters' domains, declared as min/max below: the runtime refuses a value outside
// them at fmi2SetReal, the XML shows them, and every value inside is one the model accepts
// (tests/declared_ranges.rs walks each bound and the next double on either side). Each is
// orders of magnitude wider than the report's values and narrow enough that nothing derived
// from it (θ̂(0), τ, the trajectory) can overflow. What involves several parameters at once
// cannot be said by FMI 2.0 min/max and is checked at fmi2ExitInitializationMode
// (`Config::validate`, naming the variables): the desired trajectory must stay in reach
// (x0, amplitude, omega, phase, branch), the error-index window must not be empty
// (index_from < index_to), the first k_schedule_n breakpoints must increase.
/// Largest |k| (and |k_schedule_k|): the report uses 0 … 1, the chapter-3 law is unstable
/// beyond k ≈ 1.
pub const MAX_ABS_K: f64 = 100.0;
/// Largest K_p, N/m or N·m/rad (the report: 1000 … 12000).
pub const MAX_KP: f64 = 1e7;
/// Largest K_d, N·s/m or N·m·s/rad (the report: 10 … 300).
pub const MAX_KD: f64 = 1e5;
/// Largest Γ (an adaptation rate Γ⁻¹ of 1e-6; the report: 1.67e-4 … 4e-3). A tiny Γ is
/// allowed: an adaptation that leaves the doubles is refused by fmi2DoStep, naming it.
pub const MAX_GAMMA: f64 = 1e6;
/// Largest Λ, 1/s (the report: 2 … 5).
pub const MAX_LAMBDA: f64 = 1e4;
/// Largest |theta_rel_error|: θ̂(0) = θ (1 + e) stays within 1000 times the table value.
pub const MAX_ABS_THETA_REL_ERROR: f64 = 1e3;
/// Largest |theta_hat0| in the units of θ13..θ24 (Table B.1: 0.1 … 100).
pub const MAX_ABS_THETA_HAT0: f64 = 1e6;
/// Smallest estimator cut-off or observer bandwidth, Hz (a time constant of 5 years; 0 would
/// be no estimator at all).
pub const MIN_ESTIMATOR_HZ: f64 = 1e-9;
/// Largest estimator cut-off or observer bandwidth, Hz (far above any sample rate).
pub const MAX_ESTIMATOR_HZ: f64 = 1e6;
/// Largest |x0| and |amplitude| of the desired tool trajectory, m or rad (the robot reaches
/// less than 1 m).
pub const MAX_ABS_TOOL: f64 = 100.0;
/// Smallest ω, rad/s (a period of 200 years; 0 is no trajectory, and the reachability check
/// of `Config::validate` samples one period).
pub const MIN_OMEGA: f64 = 1e-9;
/// Largest ω, rad/s (section 4.1: 0.2).
pub const MAX_OMEGA: f64 = 1e4;
/// Largest armature, kg or kg·m² (as in the plant FMU).
pub const MAX_ARMATURE: f64 = 1e3;

/// Breakpoints a k schedule can hold (cft-control's `schedule::MAX_BREAKPOINTS`).
pub const K_SCHEDULE_LEN: usize = cft_control::schedule::MAX_BREAKPOINTS;

/// One table per enumeration-valued Integer parameter: each code with the typed value it
/// stands for and its label. The labels are the variable's `choices` in the modelDescription
/// (`NAME_CHOICES`), the values are what [`decode`] returns (`NAME_CODES`); both come from
/// the one list, so a code cannot have a label without a value or the reverse.
macro_rules! codes {
    ($(#[$doc:meta])* $choices:ident, $codes:ident: $ty:ty = [
        $(($code:literal, $value:expr, $label:expr)),+ $(,)?
    ]) => {
        $(#[$doc])*
        pub const $choices: &[(i32, &str)] = &[$(($code, $label)),+];
        #[doc = concat!("The value of each code of [`", stringify!($choices), "`], in its order.")]
        pub const $codes: &[(i32, $ty)] = &[$(($code, $value)),+];
    };
}

/// The value a code stands for in `codes`, `None` if it stands for none.
pub fn decode<T: Copy>(codes: &[(i32, T)], code: i32) -> Option<T> {
    codes.iter().find(|&&(c, _)| c == code).map(|&(_, value)| value)
}

/// How velocities and accelerations are estimated (`velocity_estimator`); the frequency of
/// each estimator is its own parameter (`lowpass_cutoff`, `observer_bandwidth`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EstimatorKind {
    /// Backward differences of the measured positions (section 4.1).
    BackwardDifference,
    /// Backward differences through a first-order low pass (section 5.1).
    LowPass,
    /// An alpha-beta-gamma observer (recommendation 6.2).
    Observer,
}

codes! {
    /// Integer codes of `law`.
    LAW_CHOICES, LAW_CODES: Law = [
        (1, Law::Chapter3, "Chapter3: eq. 3.6 with adaptation 3.15 (q̈_r, C(q, q̇) q̇_r, F̂(q̇), adapt with ṡ)"),
        (2, Law::RobustQr, "RobustQr: eqs. 5.6 and 5.7 (q̈_r, C(q, q̇_r) q̇_r, F̂(q̇_r), adapt with ż = ṡ + Λ s, eq. 5.5)"),
        (3, Law::RobustQd, "RobustQd: eq. 5.8 (q̈_r, C(q, q̇_d) q̇_d, F̂(q̇_d), adapt with ż)"),
        (4, Law::RobustQddD, "RobustQddD: eqs. 5.10 and 5.11 (q̈_d, C(q, q̇_r) q̇_r, F̂(q̇_r), adapt with ż)"),
        (5, Law::RobustQdQddD, "RobustQdQddD: eq. 5.8 combined with 5.10 (q̈_d, C(q, q̇_d) q̇_d, F̂(q̇_d), adapt with ż)"),
    ]
}
codes! {
    /// Integer codes of `joint_mode`.
    JOINT_MODE_CHOICES, JOINT_MODE_CODES: JointMode = [
        (1, JointMode::Adaptive, "Adaptive: full model row of the law, θ̂ of the joint adapted (eqs. 3.15, 5.7, 5.11)"),
        (2, JointMode::ModelBased, "ModelBased: full model row, θ̂ of the joint frozen at θ̂(0) (chapter 4, q2)"),
        (3, JointMode::Pd, "Pd: τ_j = g_j(q) − K_d,j ṡ_j − K_p,j s_j, PD with gravity compensation (chapter 4, q4, q5)"),
        (4, JointMode::PurePd, "PurePd: τ_j = −K_d,j ṡ_j − K_p,j s_j"),
    ]
}
codes! {
    /// Integer codes of `coupling`.
    COUPLING_CHOICES, COUPLING_CODES: Coupling = [
        (1, Coupling::Mutual, "Mutual: q_r = q_d − k Σ_j (q_i − q_j) (eqs. 3.2, 4.6)"),
        (2, Coupling::Leader, "Leader: q_r = q_d, the neighbours are ignored and k is 0 (section 3.1)"),
        (3, Coupling::Follower, "Follower: q_r = the neighbours' mean position q_other and its estimated derivatives (section 3.1)"),
    ]
}
codes! {
    /// Integer codes of `velocity_estimator`.
    VELOCITY_ESTIMATOR_CHOICES, VELOCITY_ESTIMATOR_CODES: EstimatorKind = [
        (1, EstimatorKind::BackwardDifference, "BackwardDifference: the measured position differenced twice (section 4.1)"),
        (2, EstimatorKind::LowPass, "LowPass: backward differences through a first-order low pass of cut-off lowpass_cutoff (section 5.1, recommendation 6.2)"),
        (3, EstimatorKind::Observer, "Observer: alpha-beta-gamma observer with a triple error pole at exp(-2 pi observer_bandwidth h) (recommendation 6.2)"),
    ]
}
codes! {
    /// Integer codes of `first_sample`.
    FIRST_SAMPLE_CHOICES, FIRST_SAMPLE_CODES: FirstSample = [
        (1, FirstSample::Trajectory, "Trajectory: at the first sample the velocity and acceleration estimates are q̇_d(t0), q̈_d(t0)"),
        (2, FirstSample::Zero, "Zero: at the first sample the estimates are zero"),
    ]
}
codes! {
    /// Integer codes of `branch`.
    BRANCH_CHOICES, BRANCH_CODES: Branch = [
        (1, Branch::Q5Negative, "q5 < 0 (the Table 4.1 start q0 = [-0.08, 0, -0.2439, -1.1989])"),
        (2, Branch::Q5Positive, "q5 > 0 (q0 = [-0.08, 0, -1.4428, 1.1989])"),
    ]
}

const JOINTS: &[&str] = &cft_model::joints::JOINT_NOTES;
const POSITION_UNITS: &[&str] = &cft_model::joints::POSITION_UNITS;
const VELOCITY_UNITS: &[&str] = &cft_model::joints::VELOCITY_UNITS;
const FORCE_UNITS: &[&str] = &cft_model::joints::FORCE_UNITS;
const SQUARED_POSITION_UNITS: &[&str] = &["m2", "rad2", "rad2", "rad2"];
const KP_UNITS: &[&str] = &["N/m", "N.m/rad", "N.m/rad", "N.m/rad"];
const KD_UNITS: &[&str] = &["N.s/m", "N.m.s/rad", "N.m.s/rad", "N.m.s/rad"];
const INERTIA_UNITS: &[&str] = &cft_model::joints::INERTIA_UNITS;
const TOOL_UNITS: &[&str] = &["m", "m", "rad", "m"];
const TOOL_NOTES: &[&str] = &[
    "x_c1: up/down",
    "x_c2: forward/backward of the arm",
    "x_c3: rotation of the arm",
    "x_c4: forward/backward of the robot",
];
/// Units of θ13..θ24 (eq. 3.10): cft-model's table of all 32.
const THETA_UNITS: &[&str] = cft_model::parameters::THETA_UNITS.split_at(12).1.split_at(12).0;
/// Which parameter each θ̂ element is (eq. 3.10), with its joint.
const THETA_NOTES: &[&str] = &[
    "B_v1 (θ13), q1",
    "B_v2 (θ14), q2",
    "B_v4 (θ15), q4",
    "B_v5 (θ16), q5",
    "B_f1,1 (θ17), q1",
    "B_f1,2 (θ18), q2",
    "B_f1,4 (θ19), q4",
    "B_f1,5 (θ20), q5",
    "B_f2,1 (θ21), q1",
    "B_f2,2 (θ22), q2",
    "B_f2,4 (θ23), q4",
    "B_f2,5 (θ24), q5",
];
/// Units of Γ: ½ e_θᵀ Γ e_θ is an energy (eq. 3.12), so Γ_p is J per (unit of θ_p)².
const GAMMA_UNITS: &[&str] = &[
    "m2/kg",
    "rad2/(kg.m2)",
    "rad2/(kg.m2)",
    "rad2/(kg.m2)",
    "s2/kg",
    "s2/(kg.m2)",
    "s2/(kg.m2)",
    "s2/(kg.m2)",
    "s2/kg",
    "s2/(kg.m2)",
    "s2/(kg.m2)",
    "s2/(kg.m2)",
];

const UNITS: &[Unit] = &[
    Unit::si("m").m(1),
    Unit::si("rad").rad(1),
    Unit::si("m/s").m(1).s(-1),
    Unit::si("rad/s").rad(1).s(-1),
    Unit::si("m2").m(2),
    Unit::si("rad2").rad(2),
    Unit::si("N").kg(1).m(1).s(-2),
    Unit::si("N.m").kg(1).m(2).s(-2),
    Unit::si("N/m").kg(1).s(-2),
    Unit::si("N.m/rad").kg(1).m(2).s(-2).rad(-1),
    Unit::si("N.s/m").kg(1).s(-1),
    Unit::si("N.m.s/rad").kg(1).m(2).s(-1).rad(-1),
    Unit::si("m2/kg").kg(-1).m(2),
    Unit::si("rad2/(kg.m2)").kg(-1).m(-2).rad(2),
    Unit::si("s2/kg").kg(-1).s(2),
    Unit::si("s2/(kg.m2)").kg(-1).m(-2).s(2),
    Unit::si("kg").kg(1),
    Unit::si("kg.m2").kg(1).m(2),
    Unit::si("s").s(1),
    Unit::si("Hz").s(-1),
    Unit::si("1/s").s(-1),
];

const FEEDTHROUGH: &[&str] = &["q", "q_other"];

const fn calculated(v: Var) -> Var {
    v.causality(Causality::CalculatedParameter).variability(Variability::Fixed)
}

/// The controller FMU's interface.
pub const INTERFACE: Interface = Interface {
    model_name: "CFT adaptive mutual synchronization controller",
    model_identifier: "cft_controller",
    description: "The controller of one CFT robot (2004 Eindhoven report, chapters 3-5): \
        mutual synchronization reference (eqs. 3.2-3.5, 4.6), control law 3.6 or one of the \
        noise-robust variants 5.6, 5.8, 5.10, adaptation of the linear friction parameters \
        (eqs. 3.15, 5.7, 5.11), weight k(t), running error indices (eq. 4.7). Sampled: the \
        torque applied over [t_n, t_n + h) is computed from the positions at t_n (direct \
        feedthrough); the memories advance in {DoStep}; a Jacobi master that reads tau \
        before setting the inputs gets it one sample late. Defaults: the chapter 4 simulation \
        (eqs. 4.3-4.5, Table 4.1, joint_mode 1, 2, 3, 3, law 1, k = 0) with an exact initial \
        friction estimate. Presets: section 4.1 = theta_rel_error[1], [5], [9] = 0.5 with the \
        Fig. 4.1 k schedule (k_schedule_n = 6, k_schedule_t = 0, 50, ..., 250, k_schedule_k = 0, \
        0.2, ..., 1.0); section 4.2 = the same error with k_schedule_n = 2, t = 0, 200, k = 0, \
        0.1; section 5.3 = Kp = 2000, 1000, 12000, 12000 (5.12), Kd = 10, 30, 300, 300 (5.13), \
        law = 4 (5.10, 5.11), Gamma = 0 (5.14, 5.15), Lambda = -1 (5.16), theta_rel_error = 0, \
        k_schedule_n = 2, t = 0, 600, k = 0, 0.1; recommendation 6.2 = section 4.1 with \
        joint_mode = 1, 1, 1, 1",
    author: "cft-sync",
    version: "0.1.0",
    units: UNITS,
    log_categories: STANDARD_LOG_CATEGORIES,
    default_experiment: DefaultExperiment { start_time: 0.0, stop_time: None, tolerance: None, step_size: 5e-4 },
    capabilities: Capabilities::RUNTIME,
    // The classification is made where the refusal is produced: ControllerModel::do_step.
    step_refusals: &[
        StepRefusal {
            cause: "the controller's own state is no longer finite after the step: the \
                friction estimate theta_hat (the adaptation diverged) or an error index \
                (eq. 4.7) overflowed",
            terminal: true,
        },
        StepRefusal {
            cause: "the desired trajectory or the torque for the held inputs is not finite at \
                the new time (inputs that make tau non-finite are refused when they are set, \
                by {SetReal} with {Discard}, and the last good inputs stay)",
            terminal: true,
        },
    ],
    variables: &[
        // ---- inputs
        Var::real("q").array(4).input().start(Start::Real(&DEFAULT_Q0)).units(POSITION_UNITS)
            .describe("Robot i's measured joint position q_i at the current communication point \
                (eqs. 3.3, 3.4); start: the Table 4.1 start")
            .element_notes(JOINTS),
        Var::real("q_other").array(4).input().start(Start::Real(&DEFAULT_Q0)).units(POSITION_UNITS)
            .describe("The neighbours' measured joint positions: with two robots robot j's q_j \
                (eq. 3.5); with n_neighbours = n > 1 the MEAN of the n neighbours' positions, \
                since the coupling needs only Σ_j (q_i − q_j) = n (q_i − mean_j q_j). Ignored \
                when n_neighbours = 0 and by a Leader")
            .element_notes(JOINTS),
        // ---- outputs depending directly on the inputs (computed from q, q_other at t_n)
        Var::real("tau").array(4).output().depends_on(FEEDTHROUGH).units(FORCE_UNITS)
            .describe("Joint force/torque τ_i for robot i's plant over [t_n, t_n + h), computed \
                from the positions at t_n (eq. 3.6 or 5.6/5.8/5.10 per `law`, rows per \
                `joint_mode`)")
            .element_notes(JOINTS),
        Var::real("s").array(4).output().depends_on(FEEDTHROUGH).units(POSITION_UNITS)
            .describe("Synchronization error s_i = q_i − q_r = e_ii + k Σ_j e_ij (eqs. 3.3.a, 4.6)")
            .element_notes(JOINTS),
        Var::real("sd").array(4).output().depends_on(FEEDTHROUGH).units(VELOCITY_UNITS)
            .describe("Estimated synchronization velocity error ṡ_i = q̇_i − q̇_r (eq. 3.3.b), from \
                the velocity estimates")
            .element_notes(JOINTS),
        Var::real("e").array(4).output().depends_on(&["q"]).units(POSITION_UNITS)
            .describe("Tracking error e_ii = q_i − q_d (eq. 3.4.a)")
            .element_notes(JOINTS),
        Var::real("e_sync").array(4).output().depends_on(FEEDTHROUGH).units(POSITION_UNITS)
            .describe("Synchronization error to the neighbours Σ_j e_ij = Σ_j (q_i − q_j) = \
                n_neighbours (q_i − q_other) (eq. 3.5.a; = q_i − q_j for two robots)")
            .element_notes(JOINTS),
        Var::real("qd_est").array(4).output().depends_on(&["q"]).units(VELOCITY_UNITS)
            .describe("Estimated own velocity q̇_i (per velocity_estimator; section 4.1)")
            .element_notes(JOINTS),
        Var::real("friction_hat").array(4).output().depends_on(FEEDTHROUGH).units(FORCE_UNITS)
            .describe("Friction compensation F̂ = W(v) θ̂ as applied in τ (eqs. 3.6, 3.8-3.11; v per \
                `law`; zero on Pd/PurePd joints)")
            .element_notes(JOINTS),
        // ---- outputs without direct feedthrough (memories and time)
        Var::real("theta_hat").array(12).output().units(THETA_UNITS)
            .describe("Estimated linear friction parameters θ̂ (eq. 3.10) in use at the current \
                communication point; adapted by eq. 3.15, 5.7 or 5.11 on Adaptive joints only \
                (explicit Euler at the sample rate)")
            .element_notes(THETA_NOTES),
        Var::real("q_d").array(4).output().units(POSITION_UNITS)
            .describe("Desired joint position q_d(t): Table 4.1 sine in the tool coordinates of eq. \
                4.1, mapped by the inverse kinematics")
            .element_notes(JOINTS),
        Var::real("qd_d").array(4).output().units(VELOCITY_UNITS)
            .describe("Desired joint velocity q̇_d(t) (exact derivative of q_d; a plant started \
                on the trajectory has qd0 = qd_d at the start time)")
            .element_notes(JOINTS),
        Var::real("k_now").output()
            .describe("The weight k in force at the current communication point (eqs. 3.2, 4.6): \
                the parameter k, or the k schedule's value; 0 for a Leader"),
        Var::real("index_s").array(4).output().units(SQUARED_POSITION_UNITS)
            .describe("Running error index of s (eq. 4.7) per joint over the samples committed \
                within [index_from, index_to] so far: (1/T) ∫ s_j² dt, T the covered time")
            .element_notes(JOINTS),
        Var::real("index_e").array(4).output().units(SQUARED_POSITION_UNITS)
            .describe("Running error index of e_ii = q_i − q_d (eqs. 4.7, 3.4.a) per joint over \
                [index_from, index_to]")
            .element_notes(JOINTS),
        Var::real("index_e_sync").array(4).output().units(SQUARED_POSITION_UNITS)
            .describe("Running error index of e_sync = Σ_j (q_i − q_j) (eqs. 4.7, 3.5.a) per joint \
                over [index_from, index_to]")
            .element_notes(JOINTS),
        Var::real("index_covered").output().units(&["s"])
            .describe("The time covered by the error indices so far (the T of eq. 4.7)"),
        // ---- parameters: gains (chapter 4 defaults)
        Var::real("k").tunable_parameter().start(Start::Real(&[0.0])).min(-MAX_ABS_K).max(MAX_ABS_K)
            .describe("Constant weight k between e_ii and e_ij (eqs. 3.2, 4.6), used when \
                k_schedule_n = 0; tunable between steps. Default 0 (section 4.2 before 200 s)"),
        Var::real("Kp").array(4).fixed_parameter().start(Start::Real(&DEFAULT_KP)).min(0.0).max(MAX_KP).units(KP_UNITS)
            .describe("diag(K_p), the position gain (eq. 4.3; eq. 5.12 for chapter 5)")
            .element_notes(JOINTS),
        Var::real("Kd").array(4).fixed_parameter().start(Start::Real(&DEFAULT_KD)).min(0.0).max(MAX_KD).units(KD_UNITS)
            .describe("diag(K_d), the velocity gain (eq. 4.4; eq. 5.13 for chapter 5)")
            .element_notes(JOINTS),
        Var::real("Gamma").array(12).fixed_parameter().start(Start::Real(&[0.0])).min(0.0).max(MAX_GAMMA).units(GAMMA_UNITS)
            .describe("diag(Γ) of the Lyapunov function 3.12; the adaptation rate is Γ⁻¹ (eq. \
                3.15). 0 (the start) means the robot's value: eq. 4.5 (= 5.14, 5.15) for q1's \
                B_v1, B_f1,1, B_f2,1 (robot 1: 2.5e-4, 4e-3, 4e-3; robot 2: 1.67e-4, 4e-3, 4e-3), \
                copied to the other joints by kind (every B_v gets Γ(B_v1), every B_f 4e-3); \
                otherwise the value, which must be > 0. In effect: Gamma_used")
            .element_notes(THETA_NOTES),
        Var::real("Lambda").array(4).fixed_parameter().start(Start::Real(&[-1.0])).min(-1.0).max(MAX_LAMBDA).units(&["1/s"])
            .describe("diag(Λ) of ż = ṡ + Λ s (eq. 5.5), used by the robust laws (law 2-5). −1 (the \
                start) means the robot's eq. 5.16 value on every joint (robot 1: 5, robot 2: 2), as does \
                every negative value; otherwise the value. In effect: Lambda_used")
            .element_notes(JOINTS),
        Var::real("k_schedule_t").array(16).fixed_parameter().start(Start::Real(&[0.0])).units(&["s"])
            .describe("Breakpoint times of the k schedule (strictly increasing over the first \
                k_schedule_n entries): k = k_schedule_k[i] from k_schedule_t[i] on, \
                k_schedule_k[1] before k_schedule_t[1] (Fig. 4.1: t = 0, 50, ..., 250; section \
                4.2: t = 0, 200; section 5.3: t = 0, 600)"),
        Var::real("k_schedule_k").array(16).fixed_parameter().start(Start::Real(&[0.0])).min(-MAX_ABS_K).max(MAX_ABS_K)
            .describe("Values of the k schedule, one per breakpoint (Fig. 4.1: 0, 0.2, ..., 1.0; \
                sections 4.2 and 5.3: 0, 0.1)"),
        // ---- parameters: initial friction estimate (section 4.1)
        Var::real("theta_rel_error").array(12).fixed_parameter().start(Start::Real(&[0.0]))
            .min(-MAX_ABS_THETA_REL_ERROR).max(MAX_ABS_THETA_REL_ERROR)
            .describe("Relative initial error of θ̂(0) w.r.t. the robot's Table B.1 value: \
                θ̂(0)_p = θ_p (1 + theta_rel_error[p]) (used unless theta_hat0_absolute). Default 0 \
                (exact, sections 5.2, 5.3); the 50 percent error of section 4.1 is 0.5 on \
                elements 1, 5, 9 (B_v1, B_f1,1, B_f2,1)")
            .element_notes(THETA_NOTES),
        Var::real("theta_hat0").array(12).fixed_parameter().start(Start::Real(&[0.0]))
            .min(-MAX_ABS_THETA_HAT0).max(MAX_ABS_THETA_HAT0).units(THETA_UNITS)
            .describe("Absolute initial estimate θ̂(0) (eq. 3.10), used when theta_hat0_absolute is \
                true")
            .element_notes(THETA_NOTES),
        Var::boolean("theta_hat0_absolute").fixed_parameter().start(Start::Boolean(&[false]))
            .describe("true: θ̂(0) = theta_hat0; false (the start): θ̂(0) from theta_rel_error"),
        // ---- parameters: velocity estimation (sections 4.1, 5.1, 6.2)
        Var::real("lowpass_cutoff").fixed_parameter().start(Start::Real(&[DEFAULT_LOWPASS_CUTOFF]))
            .min(MIN_ESTIMATOR_HZ).max(MAX_ESTIMATOR_HZ).units(&["Hz"])
            .describe("Cut-off frequency of the low-pass velocity estimator (velocity_estimator = 2), \
                > 0; the default is not from the report"),
        Var::real("observer_bandwidth").fixed_parameter().start(Start::Real(&[DEFAULT_OBSERVER_BANDWIDTH]))
            .min(MIN_ESTIMATOR_HZ).max(MAX_ESTIMATOR_HZ).units(&["Hz"])
            .describe("Bandwidth of the alpha-beta-gamma observer (velocity_estimator = 3): its error \
                dynamics have a triple pole at exp(-2 pi bandwidth h), > 0; the default is not from \
                the report"),
        // ---- parameters: desired trajectory (Table 4.1)
        Var::real("x0").array(4).fixed_parameter().start(Start::Real(&TABLE_4_1_X0))
            .min(-MAX_ABS_TOOL).max(MAX_ABS_TOOL).units(TOOL_UNITS)
            .describe("Offsets of the desired tool trajectory x_d = x0 + A sin(ω t + φ) (Table 4.1 \
                'initial position', tool coordinates of eq. 4.1)")
            .element_notes(TOOL_NOTES),
        Var::real("amplitude").array(4).fixed_parameter().start(Start::Real(&TABLE_4_1_AMPLITUDE))
            .min(-MAX_ABS_TOOL).max(MAX_ABS_TOOL)
            .units(TOOL_UNITS)
            .describe("Amplitudes A of the desired tool trajectory (Table 4.1)")
            .element_notes(TOOL_NOTES),
        Var::real("omega").fixed_parameter().start(Start::Real(&[TABLE_4_1_OMEGA])).min(MIN_OMEGA).max(MAX_OMEGA)
            .units(&["rad/s"])
            .describe("Angular frequency ω of the desired trajectory, > 0 (section 4.1: 0.2 rad/s)"),
        Var::real("phase").fixed_parameter().start(Start::Real(&[0.0])).units(&["rad"])
            .describe("Phase φ of the desired trajectory, common to the four coordinates (0 in the \
                report)"),
        // ---- parameters: error indices (eq. 4.7)
        Var::real("index_from").fixed_parameter().start(Start::Real(&[0.0])).units(&["s"])
            .describe("Start t1 of the error-index window (eq. 4.7); a sample held over [t_n, t_n + h) \
                counts with the part of that interval inside [index_from, index_to]"),
        Var::real("index_to").fixed_parameter().start(Start::Real(&[DEFAULT_INDEX_TO])).units(&["s"])
            .describe("End t2 of the error-index window (eq. 4.7), > index_from; the default (the \
                largest double) means the end of the run"),
        // ---- parameters: the robot model
        Var::real("armature").array(4).fixed_parameter().start(Start::Real(&[-1.0])).min(-1.0).max(MAX_ARMATURE)
            .units(INERTIA_UNITS)
            .describe("Reflected rotor inertia the controller's model adds to the diagonal of M (as \
                in the plant FMU). −1 (the start) means the robot's documented default (cft-model \
                Parameters::table_b1), as does every negative value; otherwise the value. In effect: \
                armature_used")
            .element_notes(JOINTS),
        // ---- calculated parameters: what is in effect
        calculated(Var::real("Gamma_used").array(12)).units(GAMMA_UNITS)
            .describe("diag(Γ) in effect (Gamma, with the robot's eq. 4.5 value where Gamma is 0)")
            .element_notes(THETA_NOTES),
        calculated(Var::real("Lambda_used").array(4)).units(&["1/s"])
            .describe("diag(Λ) in effect (Lambda, with the robot's eq. 5.16 value where Lambda is −1)")
            .element_notes(JOINTS),
        calculated(Var::real("theta_hat0_used").array(12)).units(THETA_UNITS)
            .describe("θ̂(0) in effect (eq. 3.10)")
            .element_notes(THETA_NOTES),
        calculated(Var::real("armature_used").array(4)).units(INERTIA_UNITS)
            .describe("The armature in effect in the controller's model")
            .element_notes(JOINTS),
        // ---- integer parameters
        Var::integer("robot").fixed_parameter().start(Start::Integer(&[1])).min(1.0).max(2.0)
            .describe("Which robot: the Table B.1 column used for M, C, g, the friction widths and \
                the base of theta_rel_error, and the robot's Γ (eq. 4.5) and Λ (eq. 5.16) defaults")
            .choices(&[(1, "robot 1 (plate number 669358)"), (2, "robot 2 (plate number 677528)")]),
        Var::integer("n_neighbours").fixed_parameter().start(Start::Integer(&[1])).min(0.0)
            .describe("Number n of neighbours whose mean position is q_other (1 for the report's two \
                robots; 0: no neighbour, q_other is ignored)"),
        Var::integer("k_schedule_n").fixed_parameter().start(Start::Integer(&[0])).min(0.0).max(16.0)
            .describe("Number of k schedule breakpoints in use (k_schedule_t/k_schedule_k[1..n]); 0 \
                (the start): the constant k"),
        Var::integer("law").fixed_parameter().start(Start::Integer(&[1])).min(1.0).max(5.0)
            .describe("The control and adaptation law")
            .choices(LAW_CHOICES),
        Var::integer("joint_mode").array(4).fixed_parameter().start(Start::Integer(&DEFAULT_JOINT_MODE))
            .min(1.0).max(4.0)
            .describe("How each joint is controlled (chapter 4: q1 Adaptive, q2 ModelBased, q4 and \
                q5 Pd)")
            .element_notes(JOINTS)
            .choices(JOINT_MODE_CHOICES),
        Var::integer("coupling").fixed_parameter().start(Start::Integer(&[1])).min(1.0).max(3.0)
            .describe("The synchronization scheme (section 3.1)")
            .choices(COUPLING_CHOICES),
        Var::integer("velocity_estimator").fixed_parameter().start(Start::Integer(&[1])).min(1.0).max(3.0)
            .describe("How velocities and accelerations are estimated from the sampled positions, \
                for the own and the neighbours' positions alike")
            .choices(VELOCITY_ESTIMATOR_CHOICES),
        Var::integer("first_sample").fixed_parameter().start(Start::Integer(&[1])).min(1.0).max(2.0)
            .describe("The velocity and acceleration estimates at the first sample (no history yet)")
            .choices(FIRST_SAMPLE_CHOICES),
        Var::integer("branch").fixed_parameter().start(Start::Integer(&[1])).min(1.0).max(2.0)
            .describe("Inverse-kinematics branch of the desired trajectory (eq. 4.1)")
            .choices(BRANCH_CHOICES),
    ],
};

/// One controller variable bound to [`ControllerModel`].
pub type Bind = Binding<ControllerModel>;

/// How [`ControllerModel`] reads and writes each variable of [`INTERFACE`], in table order
/// (`i` is the element). Setting an input stores it (`ControllerModel::set_input`); setting
/// a parameter stores it in the settings, from which the controller is rebuilt before its
/// next use (`ControllerModel::set_parameter`).
pub const BINDINGS: &[Bind] = &[
    // ---- inputs
    Bind::real("q", |m, i| m.q[i], |m, i, v| m.set_input(|m| m.q[i] = v)),
    Bind::real("q_other", |m, i| m.q_other[i], |m, i, v| m.set_input(|m| m.q_other[i] = v)),
    // ---- outputs
    Bind::real_out("tau", |m, i| m.shown.tau[i]),
    Bind::real_out("s", |m, i| m.shown.s[i]),
    Bind::real_out("sd", |m, i| m.shown.sd[i]),
    Bind::real_out("e", |m, i| m.shown.e[i]),
    Bind::real_out("e_sync", |m, i| m.shown.e_sync[i]),
    Bind::real_out("qd_est", |m, i| m.shown.qd_est[i]),
    Bind::real_out("friction_hat", |m, i| m.shown.friction_hat[i]),
    Bind::real_out("theta_hat", |m, i| m.shown.theta_hat[i]),
    Bind::real_out("q_d", |m, i| m.shown.q_d[i]),
    Bind::real_out("qd_d", |m, i| m.shown.qd_d[i]),
    Bind::real_out("k_now", |m, _| m.shown.k),
    Bind::real_out("index_s", |m, i| m.shown.indices.s[i]),
    Bind::real_out("index_e", |m, i| m.shown.indices.e[i]),
    Bind::real_out("index_e_sync", |m, i| m.shown.indices.e_sync[i]),
    Bind::real_out("index_covered", |m, _| m.shown.indices.covered),
    // ---- parameters
    Bind::real("k", |m, _| m.set.k, |m, _, v| m.set_parameter(|s| s.k = v)),
    Bind::real("Kp", |m, i| m.set.kp[i], |m, i, v| m.set_parameter(|s| s.kp[i] = v))
        .domain(non_negative),
    Bind::real("Kd", |m, i| m.set.kd[i], |m, i, v| m.set_parameter(|s| s.kd[i] = v))
        .domain(non_negative),
    Bind::real("Gamma", |m, i| m.set.gamma[i], |m, i, v| m.set_parameter(|s| s.gamma[i] = v))
        .domain(|v| {
            if v >= 0.0 { Ok(()) } else { Err("must be 0 (the robot's eq. 4.5 value) or > 0") }
        }),
    Bind::real("Lambda", |m, i| m.set.lambda[i], |m, i, v| m.set_parameter(|s| s.lambda[i] = v))
        .domain(robot_value_or_non_negative),
    Bind::real(
        "k_schedule_t",
        |m, i| m.set.k_schedule_t[i],
        |m, i, v| m.set_parameter(|s| s.k_schedule_t[i] = v),
    ),
    Bind::real(
        "k_schedule_k",
        |m, i| m.set.k_schedule_k[i],
        |m, i, v| m.set_parameter(|s| s.k_schedule_k[i] = v),
    ),
    Bind::real(
        "theta_rel_error",
        |m, i| m.set.theta_rel_error[i],
        |m, i, v| m.set_parameter(|s| s.theta_rel_error[i] = v),
    ),
    Bind::real(
        "theta_hat0",
        |m, i| m.set.theta_hat0[i],
        |m, i, v| m.set_parameter(|s| s.theta_hat0[i] = v),
    ),
    Bind::boolean(
        "theta_hat0_absolute",
        |m, _| m.set.theta_hat0_absolute,
        |m, _, v| m.set_parameter(|s| s.theta_hat0_absolute = v),
    ),
    Bind::real(
        "lowpass_cutoff",
        |m, _| m.set.lowpass_cutoff,
        |m, _, v| m.set_parameter(|s| s.lowpass_cutoff = v),
    )
    .domain(positive),
    Bind::real(
        "observer_bandwidth",
        |m, _| m.set.observer_bandwidth,
        |m, _, v| m.set_parameter(|s| s.observer_bandwidth = v),
    )
    .domain(positive),
    Bind::real("x0", |m, i| m.set.x0[i], |m, i, v| m.set_parameter(|s| s.x0[i] = v)),
    Bind::real(
        "amplitude",
        |m, i| m.set.amplitude[i],
        |m, i, v| m.set_parameter(|s| s.amplitude[i] = v),
    ),
    Bind::real("omega", |m, _| m.set.omega, |m, _, v| m.set_parameter(|s| s.omega = v))
        .domain(positive),
    Bind::real("phase", |m, _| m.set.phase, |m, _, v| m.set_parameter(|s| s.phase = v)),
    Bind::real(
        "index_from",
        |m, _| m.set.index_from,
        |m, _, v| m.set_parameter(|s| s.index_from = v),
    ),
    Bind::real("index_to", |m, _| m.set.index_to, |m, _, v| m.set_parameter(|s| s.index_to = v)),
    Bind::real(
        "armature",
        |m, i| m.set.armature[i],
        |m, i, v| m.set_parameter(|s| s.armature[i] = v),
    )
    .domain(robot_value_or_non_negative),
    // ---- calculated parameters
    Bind::real_out("Gamma_used", |m, i| m.set.gamma_used()[i]),
    Bind::real_out("Lambda_used", |m, i| m.set.lambda_used()[i]),
    Bind::real_out("theta_hat0_used", |m, i| m.set.theta_hat0_used()[i]),
    Bind::real_out("armature_used", |m, i| m.set.parameters().armature[i]),
    // ---- integer parameters (their domain is the declared [min, max])
    Bind::integer("robot", |m, _| m.set.robot, |m, _, v| m.set_parameter(|s| s.robot = v)),
    Bind::integer(
        "n_neighbours",
        |m, _| m.set.n_neighbours,
        |m, _, v| m.set_parameter(|s| s.n_neighbours = v),
    ),
    Bind::integer(
        "k_schedule_n",
        |m, _| m.set.k_schedule_n,
        |m, _, v| m.set_parameter(|s| s.k_schedule_n = v),
    ),
    Bind::integer("law", |m, _| m.set.law, |m, _, v| m.set_parameter(|s| s.law = v)),
    Bind::integer(
        "joint_mode",
        |m, i| m.set.joint_mode[i],
        |m, i, v| m.set_parameter(|s| s.joint_mode[i] = v),
    ),
    Bind::integer("coupling", |m, _| m.set.coupling, |m, _, v| m.set_parameter(|s| s.coupling = v)),
    Bind::integer(
        "velocity_estimator",
        |m, _| m.set.velocity_estimator,
        |m, _, v| m.set_parameter(|s| s.velocity_estimator = v),
    ),
    Bind::integer(
        "first_sample",
        |m, _| m.set.first_sample,
        |m, _, v| m.set_parameter(|s| s.first_sample = v),
    ),
    Bind::integer("branch", |m, _| m.set.branch, |m, _, v| m.set_parameter(|s| s.branch = v)),
];

fn non_negative(v: f64) -> Result<(), &'static str> {
    if v >= 0.0 { Ok(()) } else { Err("must be >= 0") }
}

fn positive(v: f64) -> Result<(), &'static str> {
    if v > 0.0 { Ok(()) } else { Err("must be > 0") }
}

/// A sentinel −1 (and every negative value above it) for the robot's value, else the value.
fn robot_value_or_non_negative(v: f64) -> Result<(), &'static str> {
    if v >= -1.0 { Ok(()) } else { Err("must be >= -1 (negative: the robot's value)") }
}

/// The Real value references, each bound to its accessors (built from [`BINDINGS`] at
/// compile time).
pub static REAL: [Slot<ControllerModel, f64>; INTERFACE.count(BaseType::Real)] =
    real_slots(&INTERFACE, BINDINGS);
/// The Integer value references, each bound to its accessors.
pub static INTEGER: [Slot<ControllerModel, i32>; INTERFACE.count(BaseType::Integer)] =
    integer_slots(&INTERFACE, BINDINGS);
/// The Boolean value references, each bound to its accessors.
pub static BOOLEAN: [Slot<ControllerModel, bool>; INTERFACE.count(BaseType::Boolean)] =
    boolean_slots(&INTERFACE, BINDINGS);

pub const VR_Q: u32 = INTERFACE.vr("q");
pub const VR_Q_OTHER: u32 = INTERFACE.vr("q_other");
pub const VR_TAU: u32 = INTERFACE.vr("tau");
pub const VR_S: u32 = INTERFACE.vr("s");
pub const VR_SD: u32 = INTERFACE.vr("sd");
pub const VR_E: u32 = INTERFACE.vr("e");
pub const VR_E_SYNC: u32 = INTERFACE.vr("e_sync");
pub const VR_QD_EST: u32 = INTERFACE.vr("qd_est");
pub const VR_FRICTION_HAT: u32 = INTERFACE.vr("friction_hat");
pub const VR_THETA_HAT: u32 = INTERFACE.vr("theta_hat");
pub const VR_Q_D: u32 = INTERFACE.vr("q_d");
pub const VR_QD_D: u32 = INTERFACE.vr("qd_d");
pub const VR_K_NOW: u32 = INTERFACE.vr("k_now");
pub const VR_INDEX_S: u32 = INTERFACE.vr("index_s");
pub const VR_INDEX_E: u32 = INTERFACE.vr("index_e");
pub const VR_INDEX_E_SYNC: u32 = INTERFACE.vr("index_e_sync");
pub const VR_INDEX_COVERED: u32 = INTERFACE.vr("index_covered");
pub const VR_K: u32 = INTERFACE.vr("k");
pub const VR_KP: u32 = INTERFACE.vr("Kp");
pub const VR_KD: u32 = INTERFACE.vr("Kd");
pub const VR_GAMMA: u32 = INTERFACE.vr("Gamma");
pub const VR_LAMBDA: u32 = INTERFACE.vr("Lambda");
pub const VR_K_SCHEDULE_T: u32 = INTERFACE.vr("k_schedule_t");
pub const VR_K_SCHEDULE_K: u32 = INTERFACE.vr("k_schedule_k");
pub const VR_THETA_REL_ERROR: u32 = INTERFACE.vr("theta_rel_error");
pub const VR_THETA_HAT0: u32 = INTERFACE.vr("theta_hat0");
pub const VR_LOWPASS_CUTOFF: u32 = INTERFACE.vr("lowpass_cutoff");
pub const VR_OBSERVER_BANDWIDTH: u32 = INTERFACE.vr("observer_bandwidth");
pub const VR_X0: u32 = INTERFACE.vr("x0");
pub const VR_AMPLITUDE: u32 = INTERFACE.vr("amplitude");
pub const VR_OMEGA: u32 = INTERFACE.vr("omega");
pub const VR_PHASE: u32 = INTERFACE.vr("phase");
pub const VR_INDEX_FROM: u32 = INTERFACE.vr("index_from");
pub const VR_INDEX_TO: u32 = INTERFACE.vr("index_to");
pub const VR_ARMATURE: u32 = INTERFACE.vr("armature");
pub const VR_GAMMA_USED: u32 = INTERFACE.vr("Gamma_used");
pub const VR_LAMBDA_USED: u32 = INTERFACE.vr("Lambda_used");
pub const VR_THETA_HAT0_USED: u32 = INTERFACE.vr("theta_hat0_used");
pub const VR_ARMATURE_USED: u32 = INTERFACE.vr("armature_used");
pub const VR_ROBOT: u32 = INTERFACE.vr("robot");
pub const VR_N_NEIGHBOURS: u32 = INTERFACE.vr("n_neighbours");
pub const VR_K_SCHEDULE_N: u32 = INTERFACE.vr("k_schedule_n");
pub const VR_LAW: u32 = INTERFACE.vr("law");
pub const VR_JOINT_MODE: u32 = INTERFACE.vr("joint_mode");
pub const VR_COUPLING: u32 = INTERFACE.vr("coupling");
pub const VR_VELOCITY_ESTIMATOR: u32 = INTERFACE.vr("velocity_estimator");
pub const VR_FIRST_SAMPLE: u32 = INTERFACE.vr("first_sample");
pub const VR_BRANCH: u32 = INTERFACE.vr("branch");
pub const VR_THETA_HAT0_ABSOLUTE: u32 = INTERFACE.vr("theta_hat0_absolute");

#[cfg(test)]
mod tests {
    use super::*;

    /// The variable named `name` of the table.
    fn var(name: &str) -> &'static Var {
        INTERFACE.variables.iter().find(|v| v.name == name).expect(name)
    }

    /// An enumeration parameter's codes and labels, whatever the value type.
    fn check<T: Copy + PartialEq + std::fmt::Debug>(
        name: &str,
        choices: &[(i32, &str)],
        codes: &[(i32, T)],
    ) {
        let v = var(name);
        assert_eq!(v.choices, choices, "{name}: the modelDescription lists the table's labels");
        let listed: Vec<i32> = choices.iter().map(|c| c.0).collect();
        let valued: Vec<i32> = codes.iter().map(|c| c.0).collect();
        assert_eq!(listed, valued, "{name}: a value for every label, in the same order");
        let (lo, hi) = (v.min.expect("min") as i32, v.max.expect("max") as i32);
        assert_eq!(
            valued,
            (lo..=hi).collect::<Vec<_>>(),
            "{name}: [min, max] is exactly its codes"
        );
        for &(code, value) in codes {
            assert_eq!(decode(codes, code), Some(value), "{name} = {code}");
        }
        assert_eq!(decode(codes, lo - 1), None);
        assert_eq!(decode(codes, hi + 1), None);
        for (i, a) in codes.iter().enumerate() {
            assert!(codes[i + 1..].iter().all(|b| b.1 != a.1), "{name}: {a:?} has a twin");
        }
    }

    #[test]
    fn every_enumeration_parameter_declares_exactly_its_codes_and_each_code_one_typed_value() {
        check("law", LAW_CHOICES, LAW_CODES);
        check("joint_mode", JOINT_MODE_CHOICES, JOINT_MODE_CODES);
        check("coupling", COUPLING_CHOICES, COUPLING_CODES);
        check("velocity_estimator", VELOCITY_ESTIMATOR_CHOICES, VELOCITY_ESTIMATOR_CODES);
        check("first_sample", FIRST_SAMPLE_CHOICES, FIRST_SAMPLE_CODES);
        check("branch", BRANCH_CHOICES, BRANCH_CODES);
        let with_choices: Vec<&str> = INTERFACE
            .variables
            .iter()
            .filter(|v| !v.choices.is_empty() && v.name != "robot")
            .map(|v| v.name)
            .collect();
        assert_eq!(
            with_choices,
            ["law", "joint_mode", "coupling", "velocity_estimator", "first_sample", "branch"],
            "every enumeration parameter but robot (decoded by cft_model::Robot) has a code table"
        );
    }
}
