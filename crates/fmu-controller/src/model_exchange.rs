//! The controller's Model Exchange declaration, a **draft that no binary exports**:
//! fmu-pack packages [`crate::INTERFACE`] (Co-Simulation only). The runtime implements
//! Model Exchange (`fmi_runtime::me`, which the plant uses), but the controller's sampled
//! form ([`crate::sampled`]) is not wired to it yet, and a modelDescription must never claim
//! what the binary does not do. [`ME_DRAFT_INTERFACE`] and [`ME_DRAFT`] are what the
//! controller's modelDescription will declare once it is (see
//! `model_description::model_exchange` for what each part means in FMI 2.0 and FMI 3.0);
//! their documents are checked against the official schemas in the tests.
//!
//! - A sampled system: no continuous states, no event indicators; the controller is
//!   updated at the time events t_k = t_0 + k·`sample_period` (FMI 2.0
//!   `eventInfo.nextEventTime`, FMI 3.0 `nextEventTime`), and τ and every other output is
//!   piecewise constant between them.
//! - `sample_period`: the new fixed parameter, in seconds, default 5e-4 (the report's
//!   2 kHz), at least [`MIN_SAMPLE_PERIOD`]. It comes after the Co-Simulation table's
//!   variables, so every FMI 2.0 and FMI 3.0 value reference of that table keeps its
//!   number.
//! - **In Co-Simulation `sample_period` is ignored**: the controller samples once per
//!   communication step, at the communication points, as the Co-Simulation FMU always has.
//!   The step size is the master's choice (`canHandleVariableCommunicationStepSize`), and
//!   every scenario's result depends on sampling at exactly those points; refusing a step
//!   that differs from the period would break every scenario with another step for no gain,
//!   and sub-sampling inside a step would change its results. With step = `sample_period`
//!   both interfaces compute the same samples bit for bit.
//! - Dependencies: every output is declared ([`ModelExchange::outputs`], with no state to
//!   depend on) with exactly the table's inputs: the direct feedthrough of `tau`, `s`, `sd`,
//!   `e`, `e_sync`, `qd_est`, `friction_hat` on `q`, `q_other` (or `q` alone), none for
//!   θ̂, q_d, q̇_d, k and the indices — the Co-Simulation claims. The writers give an input
//!   dependency the kind `dependent`, the most general kind, which is true: at an event τ
//!   depends on the inputs nonlinearly, between events not at all. (The narrower kind
//!   `discrete` would need the writers to take a kind for input dependencies; it is not
//!   declared.)
//! - Flags: FMU state get/set and serialisation as in Co-Simulation; no directional
//!   derivatives (nothing continuous to differentiate); no completed-integrator-step
//!   callback needed.

use model_description::{
    Causality, Interface, MeCapabilities, ModelExchange, OutputDependencies, Start, Var,
};

use crate::INTERFACE;

/// The default sampling period of Model Exchange, s: the report's 2 kHz, the scenarios'
/// communication step.
pub const DEFAULT_SAMPLE_PERIOD: f64 = 5e-4;
/// The smallest sampling period, s (a nanosecond: far below any controller's period; a
/// positive bound, as the period must be > 0).
pub const MIN_SAMPLE_PERIOD: f64 = 1e-9;

const N_VARIABLES: usize = INTERFACE.variables.len();

const SAMPLE_PERIOD: Var = Var::real("sample_period")
    .fixed_parameter()
    .start(Start::Real(&[DEFAULT_SAMPLE_PERIOD]))
    .min(MIN_SAMPLE_PERIOD)
    .units(&["s"])
    .describe(
        "Model Exchange: the period of the time events t_k = t_0 + k sample_period at which \
         the controller samples its inputs; every output is constant between them. \
         Co-Simulation ignores it and samples once per communication step, at the \
         communication points",
    );

const fn variables() -> [Var; N_VARIABLES + 1] {
    let mut out = [SAMPLE_PERIOD; N_VARIABLES + 1];
    let mut i = 0;
    while i < N_VARIABLES {
        out[i] = INTERFACE.variables[i];
        i += 1;
    }
    out
}

const VARIABLES: [Var; N_VARIABLES + 1] = variables();

/// The Co-Simulation table plus `sample_period`: not exported yet (see the module).
pub const ME_DRAFT_INTERFACE: Interface = Interface { variables: &VARIABLES, ..INTERFACE };

/// The FMI 2.0 value reference of `sample_period` in [`ME_DRAFT_INTERFACE`].
pub const VR_SAMPLE_PERIOD: u32 = ME_DRAFT_INTERFACE.vr("sample_period");
/// The FMI 3.0 value reference of `sample_period` in [`ME_DRAFT_INTERFACE`].
pub const VR3_SAMPLE_PERIOD: u32 = ME_DRAFT_INTERFACE.vr3("sample_period");

/// The controller's Model Exchange declaration over [`ME_DRAFT_INTERFACE`]: not exported
/// yet.
pub const ME_DRAFT: ModelExchange = ModelExchange {
    capabilities: MeCapabilities::RUNTIME,
    states: &[],
    event_indicators: &[],
    outputs: &OUTPUTS,
};

const N_OUTPUTS: usize = count_outputs();

const fn count_outputs() -> usize {
    let (mut n, mut i) = (0, 0);
    while i < N_VARIABLES {
        if matches!(INTERFACE.variables[i].causality, Causality::Output) {
            n += 1;
        }
        i += 1;
    }
    n
}

/// Every output of the table, in table order, with no state dependency (its inputs are
/// the table's `depends_on`).
const fn outputs() -> [OutputDependencies; N_OUTPUTS] {
    let mut out = [OutputDependencies { output: "", states: &[] }; N_OUTPUTS];
    let (mut n, mut i) = (0, 0);
    while i < N_VARIABLES {
        let v = &INTERFACE.variables[i];
        if matches!(v.causality, Causality::Output) {
            out[n] = OutputDependencies { output: v.name, states: &[] };
            n += 1;
        }
        i += 1;
    }
    out
}

const OUTPUTS: [OutputDependencies; N_OUTPUTS] = outputs();
