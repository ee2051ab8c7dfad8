//! The plant's Model Exchange declaration, beside Co-Simulation in the same modelDescription
//! (see `model_description::model_exchange` for what each part means in FMI 2.0 and FMI
//! 3.0); the runtime's Model Exchange functions (`fmi_runtime::me`) run it over
//! [`crate::PlantModel`]'s Model Exchange methods, the same binary as Co-Simulation.
//!
//! - States (FMI 2.0 §3.1, FMI 3.0 §3.1): `x = (q, qd)`, the state of [`crate::ode`], in
//!   that order. The derivative of `q` is the state `qd` itself (no alias variable); the
//!   derivative of `qd` is the local `qdd` (eq. 2.2 solved for q̈, [`crate::ode::PlantOde::derivatives`]).
//!   τ is held by the importer (a continuous input).
//! - Event indicator: the local `pivot_M`, the smallest LDLᵀ pivot of M(q)
//!   ([`crate::ode::PlantOde::event_indicators`]); FMI 3.0 needs it as a variable, FMI 2.0
//!   counts it (`numberOfEventIndicators="1"`). Where it reaches zero the model stops being
//!   valid: the event update ends the run (terminateSimulation) with the Co-Simulation
//!   refusal's message, and a derivative asked beyond it is refused with Discard.
//! - Dependencies, exact: `der(q) = qd` element by element (constant); `qdd` on `q[2..4]`
//!   (the base translation q1 enters neither M, C, g nor the friction), every `qd` and
//!   every `tau`; the state outputs `q`, `qd` on themselves (constant), the tool
//!   coordinates `x_c` (eq. 4.1) per element, `min_eig_M` on `q[2..4]`, the energies on
//!   `q[2..4]` and `qd`. The encoder reading `q_meas` and the step diagnostic
//!   `rhs_evaluations` are left undeclared ("may depend on every known"): in Model Exchange
//!   `q_meas` is the noise-free quantised reading of the current q (noise is drawn per
//!   communication step, which Model Exchange has not), and `rhs_evaluations` counts the
//!   Co-Simulation integrator's evaluations (0).
//! - Flags: directional derivatives (FMI 2.0 and 3.0) and adjoint derivatives (FMI 3.0),
//!   which [`crate::ode`] computes exactly; FMU state get/set and serialisation as in
//!   Co-Simulation.

use model_description::{
    Capabilities, Dependency, DependencyKind, Elements, MeCapabilities, ModelExchange,
    OutputDependencies, StateDerivative,
};

/// The elements of q that M(q), C, g and the friction depend on: all but the base
/// translation q1.
const Q_WITHOUT_BASE_TRANSLATION: Elements = Elements::Listed(&[2, 3, 4]);

const fn on_q(elements: Elements) -> Dependency {
    Dependency { on: "q", elements, kind: DependencyKind::Dependent }
}

/// The plant's Model Exchange declaration over [`crate::INTERFACE`].
pub const MODEL_EXCHANGE: ModelExchange = ModelExchange {
    capabilities: MeCapabilities {
        can_get_and_set_fmu_state: Capabilities::RUNTIME.can_get_and_set_fmu_state,
        can_serialize_fmu_state: Capabilities::RUNTIME.can_serialize_fmu_state,
        can_not_use_memory_management_functions: Capabilities::RUNTIME
            .can_not_use_memory_management_functions,
        provides_directional_derivatives: true,
        provides_adjoint_derivatives: true,
        // fmi*CompletedIntegratorStep ends the run where an accepted step left the valid
        // model and the importer's event detection did not see it.
        needs_completed_integrator_step: true,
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
