//! The plant's Model Exchange declaration, a **draft that no binary exports**: fmu-pack
//! packages [`crate::INTERFACE`] (Co-Simulation only), because the runtime does not
//! implement the Model Exchange functions yet and a modelDescription must never claim what
//! the binary does not do. [`ME_DRAFT_INTERFACE`] and [`ME_DRAFT`] are what the plant's
//! modelDescription will declare once it does (see `model_description::model_exchange` for
//! what each part means in FMI 2.0 and FMI 3.0); their documents are checked against the
//! official schemas in the tests.
//!
//! - States (FMI 2.0 §3.1, FMI 3.0 §3.1): `x = (q, qd)`, the state of [`crate::ode`], in
//!   that order. The derivative of `q` is the state `qd` itself (no alias variable); the
//!   derivative of `qd` is the new local `qdd` (eq. 2.2 solved for q̈, [`crate::ode::PlantOde::derivatives`]).
//! - Event indicator: the new local `pivot_M`, the smallest LDLᵀ pivot of M(q) minus the
//!   margin ([`crate::ode::PlantOde::event_indicators`]); FMI 3.0 needs it as a variable,
//!   FMI 2.0 counts it (`numberOfEventIndicators="1"`).
//! - Dependencies, exact: `der(q) = qd` element by element (constant); `qdd` on `q[2..4]`
//!   (the base translation q1 enters neither M, C, g nor the friction), every `qd` and
//!   every `tau`; the state outputs `q`, `qd` on themselves (constant), the tool
//!   coordinates `x_c` (eq. 4.1) per element, `min_eig_M` on `q[2..4]`, the energies on
//!   `q[2..4]` and `qd`. The encoder reading `q_meas` and the step diagnostic
//!   `rhs_evaluations` are left undeclared ("may depend on every known") until the Model
//!   Exchange runtime decides what they are there.
//! - Flags: directional derivatives (FMI 2.0 and 3.0) and adjoint derivatives (FMI 3.0),
//!   which [`crate::ode`] computes exactly; FMU state get/set and serialisation as in
//!   Co-Simulation.
//!
//! The two new variables come after the Co-Simulation table's, so that every FMI 2.0 and
//! FMI 3.0 value reference of the Co-Simulation table keeps its number.

use model_description::{
    Capabilities, Dependency, DependencyKind, Elements, Interface, MeCapabilities, ModelExchange,
    OutputDependencies, StateDerivative, Unit, Var,
};

use crate::INTERFACE;

const N_VARIABLES: usize = INTERFACE.variables.len();
const N_UNITS: usize = INTERFACE.units.len();

/// The joint accelerations' units (q1 translates, q2, q4, q5 rotate).
const ACCELERATION_UNITS: &[&str] = &["m/s2", "rad/s2", "rad/s2", "rad/s2"];

const NEW_VARIABLES: [Var; 2] = [
    Var::real("qdd")
        .array(4)
        .units(ACCELERATION_UNITS)
        .describe("Joint accelerations q̈ = M(q)⁻¹ (tau − C(q, qd) qd − g(q) − f(qd)) (eq. 2.2)")
        .element_notes(&cft_model::joints::JOINT_NOTES),
    Var::real("pivot_M").describe(
        "Smallest LDLᵀ pivot of M(q) (with armature) minus the margin (0): the event \
         indicator; the model is valid only while it is positive",
    ),
];

const NEW_UNITS: [Unit; 2] = [Unit::si("m/s2").m(1).s(-2), Unit::si("rad/s2").rad(1).s(-2)];

const fn variables() -> [Var; N_VARIABLES + 2] {
    let mut out = [NEW_VARIABLES[0]; N_VARIABLES + 2];
    let mut i = 0;
    while i < N_VARIABLES {
        out[i] = INTERFACE.variables[i];
        i += 1;
    }
    out[N_VARIABLES] = NEW_VARIABLES[0];
    out[N_VARIABLES + 1] = NEW_VARIABLES[1];
    out
}

const fn units() -> [Unit; N_UNITS + 2] {
    let mut out = [NEW_UNITS[0]; N_UNITS + 2];
    let mut i = 0;
    while i < N_UNITS {
        out[i] = INTERFACE.units[i];
        i += 1;
    }
    out[N_UNITS] = NEW_UNITS[0];
    out[N_UNITS + 1] = NEW_UNITS[1];
    out
}

const VARIABLES: [Var; N_VARIABLES + 2] = variables();
const UNITS: [Unit; N_UNITS + 2] = units();

/// The Co-Simulation table plus `qdd` and `pivot_M`: not exported yet (see the module).
pub const ME_DRAFT_INTERFACE: Interface =
    Interface { variables: &VARIABLES, units: &UNITS, ..INTERFACE };

/// The elements of q that M(q), C, g and the friction depend on: all but the base
/// translation q1.
const Q_WITHOUT_BASE_TRANSLATION: Elements = Elements::Listed(&[2, 3, 4]);

const fn on_q(elements: Elements) -> Dependency {
    Dependency { on: "q", elements, kind: DependencyKind::Dependent }
}

/// The plant's Model Exchange declaration over [`ME_DRAFT_INTERFACE`]: not exported yet.
pub const ME_DRAFT: ModelExchange = ModelExchange {
    capabilities: MeCapabilities {
        can_get_and_set_fmu_state: Capabilities::RUNTIME.can_get_and_set_fmu_state,
        can_serialize_fmu_state: Capabilities::RUNTIME.can_serialize_fmu_state,
        can_not_use_memory_management_functions: Capabilities::RUNTIME
            .can_not_use_memory_management_functions,
        provides_directional_derivatives: true,
        provides_adjoint_derivatives: true,
        ..MeCapabilities::NONE
    },
    states: &[
        StateDerivative {
            state: "q",
            derivative: "qd",
            dependencies: &[Dependency::same("qd", DependencyKind::Constant)],
        },
        StateDerivative {
            state: "qd",
            derivative: "qdd",
            dependencies: &[
                on_q(Q_WITHOUT_BASE_TRANSLATION),
                Dependency::all("qd"),
                Dependency::all("tau"),
            ],
        },
    ],
    event_indicators: &["pivot_M"],
    outputs: &[
        OutputDependencies {
            output: "q",
            states: &[Dependency::same("q", DependencyKind::Constant)],
        },
        OutputDependencies {
            output: "qd",
            states: &[Dependency::same("qd", DependencyKind::Constant)],
        },
        OutputDependencies {
            output: "x_c",
            // x_c1, x_c2 on the arm joints q4, q5; x_c3 on the base rotation q2; x_c4 on
            // the base translation q1 (eq. 4.1).
            states: &[on_q(Elements::PerElement(&[&[3, 4], &[3, 4], &[2], &[1]]))],
        },
        OutputDependencies { output: "min_eig_M", states: &[on_q(Q_WITHOUT_BASE_TRANSLATION)] },
        OutputDependencies {
            output: "energy",
            states: &[on_q(Q_WITHOUT_BASE_TRANSLATION), Dependency::all("qd")],
        },
        OutputDependencies {
            output: "kinetic_energy",
            states: &[on_q(Q_WITHOUT_BASE_TRANSLATION), Dependency::all("qd")],
        },
    ],
};
