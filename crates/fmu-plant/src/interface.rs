//! The plant FMU's variable table: the single source of the value references, the XML and
//! the documentation; and [`BINDINGS`], which binds each variable of the table to the
//! model's field or method (in table order, checked at compile time), from which the
//! value-reference dispatch of [`PlantModel`]'s getters and setters is built.
//!
//! A new variable is its row in [`INTERFACE`], its row in [`BINDINGS`] and the field that
//! holds it; its value references, length and position come from the table alone.
//!
//! Joint order everywhere: `[q1, q2, q4, q5]` (base translation m, base rotation rad, link-4
//! and link-5 rotations rad), as in Appendix A. The plant is eq. 2.2 with M, C, g, f of
//! Appendix A, the parameters of Table B.1 and a reflected rotor inertia ("armature") on
//! the diagonal of M; `x_c` is eq. 4.1; the default start is Table 4.1.

use model_description::binding::{Binding, Slot, integer_slots, real_slots};
use model_description::{
    BaseType, Capabilities, DefaultExperiment, Interface, STANDARD_LOG_CATEGORIES, Start,
    StepRefusal, Unit, Var,
};

use crate::encoder;
use crate::integrator::Method;
use crate::plant::PlantModel;

/// Default relative tolerance of the internal integrator (see [`crate::integrator`]). With
/// [`DEFAULT_INTEGRATOR`] it keeps the plant's accuracy contract (max |q error| ≤ 1e-8 in the
/// 2 s PD response against an independent reference) at the fewest evaluations per step; the
/// margins and costs are measured in docs/performance.md ("Accuracy against cost", with
/// `tools/plant_tolerance_sweep.py` and `cft-perf tolerance`).
pub const DEFAULT_REL_TOL: f64 = 1e-8;
/// Default absolute tolerance of the internal integrator, in the state's units (m, rad,
/// m/s, rad/s).
pub const DEFAULT_ABS_TOL: f64 = 1e-8;
/// Default limit on internal steps (accepted + rejected) per communication step.
pub const DEFAULT_MAX_SUBSTEPS: i32 = 500;
/// The integrator of a new instance (parameter `integrator`): the pair that meets the
/// accuracy contract with the fewest evaluations (see [`DEFAULT_REL_TOL`]).
pub const DEFAULT_INTEGRATOR: Method = Method::BogackiShampine32;

// The parameters' domains, declared as min/max below: the runtime refuses a value outside
// them at fmi2SetReal, the XML shows them, and every value inside is one the model accepts
// (tests/declared_ranges.rs walks each bound and the next double on either side). They are
// far wider than any use of the model (the CFT robot's links weigh kilograms, its base rail
// is a few metres long, it moves at about 1 m/s or rad/s) and narrow enough that nothing
// derived from them (θ, M, the energies, the accelerations qdd, the encoder reading) can
// overflow. Two conditions are joint, not per value, and FMI 2.0 min/max cannot state them:
// M(q) must be positive definite at q0 and along the motion (it depends on q0 and on the
// inertial factors theta_scale[1..12] together: refused by the first step, naming the
// joint), and a tight tolerance, a small max_substeps or a large tau may need a smaller
// communication step (fmi2Discard).
/// Largest armature, kg or kg·m²: three orders of magnitude above the robot's own links. A
/// negative value, down to the start −1, means the robot's default.
pub const MAX_ARMATURE: f64 = 1e3;
/// Largest relative factor on a Table B.1 parameter (0 switches the term off). Beyond it a
/// friction factor (θ22, θ30 at 1e3) makes one default step need more than the default
/// max_substeps.
pub const MAX_THETA_SCALE: f64 = 1e2;
/// Largest |q0|, m or rad (a 1 km rail, 160 turns).
pub const MAX_ABS_Q0: f64 = 1e3;
/// Largest |qd0|, m/s or rad/s: 100 times the robot's speed. At 300 rad/s on q5 the default
/// step needs more than the default max_substeps.
pub const MAX_ABS_QD0: f64 = 1e2;
/// Largest |tau|, N or N·m: a million times what the report's controllers ask of the robot
/// (at most a few hundred). Beyond it the accelerations of eq. 2.2 (`qdd`) can overflow;
/// near it a default step needs more than max_substeps (fmi2Discard: a smaller step).
pub const MAX_ABS_TAU: f64 = 1e9;
/// Coarsest encoder resolution, m or rad: one count per metre or radian. Every resolution
/// down to 0 (no quantisation) is valid; one finer than the doubles near q quantises nothing
/// (`encoder::quantise`).
pub const MAX_ENCODER_RESOLUTION: f64 = 1.0;
/// Largest encoder noise standard deviation, m or rad.
pub const MAX_NOISE_STD: f64 = 1.0;
/// Largest absolute integrator tolerance, m, rad, m/s, rad/s.
pub const MAX_ABS_TOL: f64 = 1.0;

/// The Table 4.1 start on the q5 < 0 branch, at rest: the inverse of eq. 4.1 at
/// x_c = [−0.1343, 0.2766, 2.4, −0.265], evaluated in f64. A test checks these digits
/// against cft-model's inverse kinematics.
pub const DEFAULT_Q0: [f64; 4] = cft_model::trajectory::TABLE_4_1_Q0;

const JOINTS: &[&str] = &cft_model::joints::JOINT_NOTES;
const POSITION_UNITS: &[&str] = &cft_model::joints::POSITION_UNITS;
const VELOCITY_UNITS: &[&str] = &cft_model::joints::VELOCITY_UNITS;
const FORCE_UNITS: &[&str] = &cft_model::joints::FORCE_UNITS;
const INERTIA_UNITS: &[&str] = &cft_model::joints::INERTIA_UNITS;

const THETA_UNITS: &[&str] = &cft_model::parameters::THETA_UNITS;
const THETA_NOTES: &[&str] = &cft_model::parameters::THETA_NAMES;

const UNITS: &[Unit] = &[
    Unit::si("m").m(1),
    Unit::si("rad").rad(1),
    Unit::si("m/s").m(1).s(-1),
    Unit::si("rad/s").rad(1).s(-1),
    Unit::si("N").kg(1).m(1).s(-2),
    Unit::si("N.m").kg(1).m(2).s(-2),
    Unit::si("J").kg(1).m(2).s(-2),
    Unit::si("kg").kg(1),
    Unit::si("kg.m").kg(1).m(1),
    Unit::si("kg.m2").kg(1).m(2),
    Unit::si("N.s/m").kg(1).s(-1),
    Unit::si("N.m.s/rad").kg(1).m(2).s(-1).rad(-1),
    Unit::si("s/m").s(1).m(-1),
    Unit::si("s/rad").s(1).rad(-1),
    Unit::si("m/s2").m(1).s(-2),
    Unit::si("rad/s2").rad(1).s(-2),
];

/// The joint accelerations' units (q1 translates, q2, q4, q5 rotate).
const ACCELERATION_UNITS: &[&str] = &["m/s2", "rad/s2", "rad/s2", "rad/s2"];

/// The plant FMU's interface.
pub const INTERFACE: Interface = Interface {
    model_name: "CFT robot plant",
    model_identifier: "cft_plant",
    description: "One CFT robot (2004 Eindhoven report, eq. 2.2, Appendix A, Table B.1): \
        4-DOF rigid-body dynamics with the identified friction, integrated inside each \
        communication step by an error-controlled embedded Runge-Kutta pair (Bogacki-Shampine \
        3(2) by default, Dormand-Prince 5(4) on request), with an encoder \
        model (section 2.1)",
    author: "cft-sync",
    version: "0.1.0",
    units: UNITS,
    log_categories: STANDARD_LOG_CATEGORIES,
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: None,
        tolerance: Some(DEFAULT_REL_TOL),
        step_size: 5e-4,
    },
    capabilities: Capabilities::RUNTIME,
    // The classification is made where the refusal is produced: plant::refusal_is_terminal.
    step_refusals: &[
        StepRefusal {
            cause: "the mass matrix M(q) is not positive definite at the state the step \
                starts from, or the trajectory reaches such a state within the step (the \
                published model is not valid there; robot 2 with tau = 0 falls into such a \
                configuration after about 0.4 s). A trial stage of the internal integrator \
                that leaves the valid region only shortens its internal step",
            terminal: true,
        },
        StepRefusal {
            cause: "the dynamics or a state derivative are not finite (NaN or infinite)",
            terminal: true,
        },
        StepRefusal {
            cause: "the integrator's step size fell to the resolution of the time axis \
                without meeting its tolerance (rel_tol, abs_tol) inside the communication \
                step: the dynamics are too stiff to integrate at that state, whatever the \
                communication step (robot 1 with tau = 0 reaches such a state, M(q) close to \
                singular, after about 0.65 s)",
            terminal: true,
        },
        StepRefusal {
            cause: "the integrator could not meet its tolerance (rel_tol, abs_tol) within \
                max_substeps internal steps",
            terminal: false,
        },
    ],
    variables: &[
        // ---- inputs
        Var::real("tau")
            .array(4)
            .input()
            .start(Start::Real(&[0.0]))
            .min(-MAX_ABS_TAU)
            .max(MAX_ABS_TAU)
            .units(FORCE_UNITS)
            .describe("Joint force/torques (eq. 2.2), held constant over a communication step")
            .element_notes(JOINTS),
        // ---- outputs (none depends directly on an input: the state at t depends on tau
        // only through the step, so depends_on is empty for all of them)
        Var::real("q")
            .array(4)
            .output()
            .units(POSITION_UNITS)
            .describe("Joint positions, true state")
            .element_notes(JOINTS),
        Var::real("qd")
            .array(4)
            .output()
            .units(VELOCITY_UNITS)
            .describe("Joint velocities, true state")
            .element_notes(JOINTS),
        Var::real("q_meas")
            .array(4)
            .output()
            .units(POSITION_UNITS)
            .describe(
                "Encoder reading of q: (q + noise_std·n) rounded to the nearest multiple \
                of encoder_resolution, n ~ N(0,1) drawn once per communication point",
            )
            .element_notes(JOINTS),
        Var::real("x_c")
            .array(4)
            .output()
            .units(&["m", "m", "rad", "m"])
            .describe("Cartesian coordinates of the tool (eq. 4.1)")
            .element_notes(&[
                "x_c1: up/down",
                "x_c2: forward/backward of the arm",
                "x_c3: rotation of the arm",
                "x_c4: forward/backward of the robot",
            ]),
        Var::real("min_eig_M").output().describe(
            "Smallest eigenvalue of M(q) (with armature) at the current state, in SI \
                units (M mixes kg and kg.m2); the model is valid only while it is positive",
        ),
        Var::real("energy")
            .output()
            .units(&["J"])
            .describe("Total energy K + P = ½ qdᵀ M(q) qd + P(q) (g = ∇P)"),
        Var::real("kinetic_energy").output().units(&["J"]).describe("K = ½ qdᵀ M(q) qd"),
        // ---- parameters
        Var::real("armature")
            .array(4)
            .fixed_parameter()
            .start(Start::Real(&[-1.0]))
            .min(-1.0)
            .max(MAX_ARMATURE)
            .units(INERTIA_UNITS)
            .describe(
                "Reflected rotor inertia added to the diagonal of M. A negative value (the \
                start, -1) means the robot's documented default (cft-model's \
                Parameters::table_b1, shown in armature_used); 0 gives the literal published \
                model, whose M is indefinite in much of the workspace",
            )
            .element_notes(JOINTS),
        Var::real("theta_scale")
            .array(32)
            .fixed_parameter()
            .start(Start::Real(&[1.0]))
            .min(0.0)
            .max(MAX_THETA_SCALE)
            .describe(
                "Relative factor on each Table B.1 parameter: theta[i] = Table B.1 θi · \
                theta_scale[i] (the values in effect are in theta); 0 switches the term off",
            )
            .element_notes(THETA_NOTES),
        Var::real("q0")
            .array(4)
            .fixed_parameter()
            .start(Start::Real(&DEFAULT_Q0))
            .min(-MAX_ABS_Q0)
            .max(MAX_ABS_Q0)
            .units(POSITION_UNITS)
            .describe(
                "Initial joint positions; the default is the Table 4.1 start on the \
                q5 < 0 branch (inverse of eq. 4.1)",
            )
            .element_notes(JOINTS),
        Var::real("qd0")
            .array(4)
            .fixed_parameter()
            .start(Start::Real(&[0.0]))
            .min(-MAX_ABS_QD0)
            .max(MAX_ABS_QD0)
            .units(VELOCITY_UNITS)
            .describe("Initial joint velocities")
            .element_notes(JOINTS),
        Var::real("encoder_resolution")
            .array(4)
            .fixed_parameter()
            .start(Start::Real(&encoder::DEFAULT_RESOLUTION))
            .min(0.0)
            .max(MAX_ENCODER_RESOLUTION)
            .units(POSITION_UNITS)
            .describe(
                "Joint motion per encoder count, 0 for no quantisation (a resolution finer than \
                the doubles near q quantises nothing). Default from \
                section 2.1: 2000 counts per motor revolution and ±0.5 mm accuracy, i.e. one \
                count moves the tool 1 mm: 1 mm / lever, levers 1, 0.70 m, 0.70 m, 0.35 m \
                (transmissions: 2 m per motor revolution for q1; 2.20, 2.20, 1.10 motor \
                revolutions per joint revolution)",
            )
            .element_notes(JOINTS),
        Var::real("noise_std")
            .array(4)
            .fixed_parameter()
            .start(Start::Real(&[0.0]))
            .min(0.0)
            .max(MAX_NOISE_STD)
            .units(POSITION_UNITS)
            .describe("Standard deviation of the zero-mean Gaussian encoder noise (0: off)")
            .element_notes(JOINTS),
        Var::real("rel_tol")
            .fixed_parameter()
            .start(Start::Real(&[DEFAULT_REL_TOL]))
            .min(1e-15)
            .max(1.0)
            .describe(
                "Relative tolerance of the internal integrator: every internal step keeps \
                |x_hi - x_lo|_i <= abs_tol + rel_tol·|x_i| for every state component (max norm). \
                A tolerance given in {SetupExperiment} replaces rel_tol and must lie in this \
                range (another is refused when initialization mode is entered), and abs_tol is \
                scaled by the same factor (abs_tol·tolerance/rel_tol)",
            ),
        Var::real("abs_tol")
            .fixed_parameter()
            .start(Start::Real(&[DEFAULT_ABS_TOL]))
            .min(0.0)
            .max(MAX_ABS_TOL)
            .describe(
                "Absolute tolerance of the internal integrator, in the state's units \
                (m, rad, m/s, rad/s); scaled with rel_tol when {SetupExperiment} gives a \
                tolerance",
            ),
        // ---- calculated parameters: what is in effect
        Var::real("theta")
            .array(32)
            .causality(model_description::Causality::CalculatedParameter)
            .variability(model_description::Variability::Fixed)
            .units(THETA_UNITS)
            .describe("The parameters in effect: Table B.1 column of `robot` times theta_scale")
            .element_notes(THETA_NOTES),
        Var::real("armature_used")
            .array(4)
            .causality(model_description::Causality::CalculatedParameter)
            .variability(model_description::Variability::Fixed)
            .units(INERTIA_UNITS)
            .describe("The armature in effect (armature, or the robot's default where negative)")
            .element_notes(JOINTS),
        // ---- integer parameters and diagnostics
        Var::integer("robot")
            .fixed_parameter()
            .start(Start::Integer(&[1]))
            .min(1.0)
            .max(2.0)
            .describe("Which robot: the Table B.1 column")
            .choices(&[(1, "robot 1 (plate number 669358)"), (2, "robot 2 (plate number 677528)")]),
        Var::integer("noise_seed").fixed_parameter().start(Start::Integer(&[1])).describe(
            "Seed of the instance's own noise generator (xoshiro256**, seeded by \
                splitmix64); the same seed reproduces the same noise",
        ),
        Var::integer("max_substeps")
            .fixed_parameter()
            .start(Start::Integer(&[DEFAULT_MAX_SUBSTEPS]))
            .min(1.0)
            .describe(
                "Most internal steps (accepted + rejected) in one communication step; \
                more makes {DoStep} return {Discard}",
            ),
        Var::integer("rhs_evaluations").output().describe(
            "Right-hand-side evaluations used by the last communication step (the first \
                stage is derived from the previous step's last one when the state was not reset)",
        ),
        Var::integer("integrator")
            .fixed_parameter()
            .start(Start::Integer(&[DEFAULT_INTEGRATOR.number()]))
            .min(1.0)
            .max(2.0)
            .describe("The embedded Runge-Kutta pair inside each communication step")
            .choices(&[
                (1, "Dormand-Prince 5(4), 6 evaluations per internal step"),
                (2, "Bogacki-Shampine 3(2), 3 evaluations per internal step"),
            ]),
        // ---- Model Exchange (crate::model_exchange): the derivative of the state qd and
        // the event indicator; in Co-Simulation two more diagnostics of the current state.
        Var::real("qdd")
            .array(4)
            .units(ACCELERATION_UNITS)
            .describe(
                "Joint accelerations q̈ = M(q)⁻¹ (tau − C(q, qd) qd − g(q) − f(qd)) (eq. 2.2) at \
                 the current state and inputs; in Model Exchange the derivative of qd",
            )
            .element_notes(JOINTS),
        Var::real("pivot_M").describe(
            "Smallest LDLᵀ pivot of M(q) (with armature) at the current state: the model is \
             valid only while it is positive; in Model Exchange the event indicator",
        ),
    ],
};

/// One plant variable bound to [`PlantModel`].
pub type Bind = Binding<PlantModel>;

/// How [`PlantModel`] reads and writes each variable of [`INTERFACE`], in table order
/// (`i` is the element). Setting an input stores it; setting a parameter stores it and
/// starts over from the parameters (`PlantModel::set_parameter`).
pub const BINDINGS: &[Bind] = &[
    Bind::real("tau", |m, i| m.tau[i], |m, i, v| m.tau[i] = v), // an input: no restart
    Bind::real_out("q", |m, i| m.x[i]),
    Bind::real_out("qd", |m, i| m.x[4 + i]),
    Bind::real_out("q_meas", |m, i| m.out.q_meas[i]),
    Bind::real_out("x_c", |m, i| m.x_c()[i]),
    Bind::real_out("min_eig_M", |m, _| m.min_eig_m()),
    Bind::real_out("energy", |m, _| m.energy()),
    Bind::real_out("kinetic_energy", |m, _| m.kinetic_energy()),
    Bind::real(
        "armature",
        |m, i| m.set.armature[i],
        |m, i, v| m.set_parameter(|s| s.armature[i] = v),
    ),
    Bind::real(
        "theta_scale",
        |m, i| m.set.theta_scale[i],
        |m, i, v| m.set_parameter(|s| s.theta_scale[i] = v),
    ),
    Bind::real("q0", |m, i| m.set.q0[i], |m, i, v| m.set_parameter(|s| s.q0[i] = v)),
    Bind::real("qd0", |m, i| m.set.qd0[i], |m, i, v| m.set_parameter(|s| s.qd0[i] = v)),
    Bind::real(
        "encoder_resolution",
        |m, i| m.set.encoder.resolution[i],
        |m, i, v| m.set_parameter(|s| s.encoder.resolution[i] = v),
    )
    .domain(non_negative),
    Bind::real(
        "noise_std",
        |m, i| m.set.encoder.noise_std[i],
        |m, i, v| m.set_parameter(|s| s.encoder.noise_std[i] = v),
    )
    .domain(non_negative),
    Bind::real("rel_tol", |m, _| m.set.rel_tol, |m, _, v| m.set_parameter(|s| s.rel_tol = v))
        .domain(|v| if v > 0.0 { Ok(()) } else { Err("must be > 0") }),
    Bind::real("abs_tol", |m, _| m.set.abs_tol, |m, _, v| m.set_parameter(|s| s.abs_tol = v))
        .domain(non_negative),
    Bind::real_out("theta", |m, i| m.params.theta[i]),
    Bind::real_out("armature_used", |m, i| m.params.armature[i]),
    Bind::integer("robot", |m, _| m.set.robot, |m, _, v| m.set_parameter(|s| s.robot = v)),
    Bind::integer(
        "noise_seed",
        |m, _| m.set.noise_seed,
        |m, _, v| m.set_parameter(|s| s.noise_seed = v),
    ),
    Bind::integer(
        "max_substeps",
        |m, _| m.set.max_substeps,
        |m, _, v| m.set_parameter(|s| s.max_substeps = v),
    ),
    Bind::integer_out("rhs_evaluations", |m, _| m.out.rhs_evaluations),
    Bind::integer(
        "integrator",
        |m, _| m.set.integrator.number(),
        |m, _, v| {
            // Within the declared [1, 2] (checked before any setter), so always a method.
            let method = Method::from_number(v).unwrap_or(DEFAULT_INTEGRATOR);
            m.set_parameter(|s| s.integrator = method)
        },
    ),
    Bind::real_out("qdd", |m, i| m.qdd()[i]),
    Bind::real_out("pivot_M", |m, _| m.pivot_m()),
];

/// The model's own rule where a value must not be negative (the declared minimum, which the
/// runtime checks, is the same or stricter; this keeps the model sound for direct callers of
/// the `Model` trait).
fn non_negative(v: f64) -> Result<(), &'static str> {
    if v >= 0.0 { Ok(()) } else { Err("must be >= 0") }
}

/// The Real value references, each bound to its accessors (built from [`BINDINGS`] at
/// compile time).
pub static REAL: [Slot<PlantModel, f64>; INTERFACE.count(BaseType::Real)] =
    real_slots(&INTERFACE, BINDINGS);
/// The Integer value references, each bound to its accessors.
pub static INTEGER: [Slot<PlantModel, i32>; INTERFACE.count(BaseType::Integer)] =
    integer_slots(&INTERFACE, BINDINGS);

pub const VR_TAU: u32 = INTERFACE.vr("tau");
pub const VR_Q: u32 = INTERFACE.vr("q");
pub const VR_QD: u32 = INTERFACE.vr("qd");
pub const VR_Q_MEAS: u32 = INTERFACE.vr("q_meas");
pub const VR_X_C: u32 = INTERFACE.vr("x_c");
pub const VR_MIN_EIG_M: u32 = INTERFACE.vr("min_eig_M");
pub const VR_ENERGY: u32 = INTERFACE.vr("energy");
pub const VR_KINETIC_ENERGY: u32 = INTERFACE.vr("kinetic_energy");
pub const VR_ARMATURE: u32 = INTERFACE.vr("armature");
pub const VR_THETA_SCALE: u32 = INTERFACE.vr("theta_scale");
pub const VR_Q0: u32 = INTERFACE.vr("q0");
pub const VR_QD0: u32 = INTERFACE.vr("qd0");
pub const VR_ENCODER_RESOLUTION: u32 = INTERFACE.vr("encoder_resolution");
pub const VR_NOISE_STD: u32 = INTERFACE.vr("noise_std");
pub const VR_REL_TOL: u32 = INTERFACE.vr("rel_tol");
pub const VR_ABS_TOL: u32 = INTERFACE.vr("abs_tol");
pub const VR_THETA: u32 = INTERFACE.vr("theta");
pub const VR_ARMATURE_USED: u32 = INTERFACE.vr("armature_used");
pub const VR_ROBOT: u32 = INTERFACE.vr("robot");
pub const VR_NOISE_SEED: u32 = INTERFACE.vr("noise_seed");
pub const VR_MAX_SUBSTEPS: u32 = INTERFACE.vr("max_substeps");
pub const VR_RHS_EVALUATIONS: u32 = INTERFACE.vr("rhs_evaluations");
pub const VR_INTEGRATOR: u32 = INTERFACE.vr("integrator");
pub const VR_QDD: u32 = INTERFACE.vr("qdd");
pub const VR_PIVOT_M: u32 = INTERFACE.vr("pivot_M");
