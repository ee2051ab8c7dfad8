//! The Model Exchange declaration of an FMU: which table variables are continuous states,
//! which variable is each state's derivative, which are event indicators, the true
//! dependencies of the derivatives and outputs, and the Model Exchange capability flags.
//!
//! It is kept beside the [`Interface`] table, not in it: a Co-Simulation-only FMU has no
//! declaration, and its modelDescription.xml (and its `guid`/`instantiationToken`) stays
//! exactly what the table alone gives. With a declaration, both writers
//! ([`crate::model_description_xml_with_me`], [`crate::model_description_xml3_with_me`])
//! write one document with `<ModelExchange>` beside `<CoSimulation>`, with the same
//! modelIdentifier: one binary exports both interfaces.
//!
//! # What the declaration means in each version
//!
//! | declaration | FMI 2.0 (§2.2.7, §2.2.8, §3.3.1) | FMI 3.0 (§2.4.7, §2.4.8, §3.4.1) |
//! |---|---|---|
//! | [`StateDerivative`] `{state, derivative}` | each element of `derivative` is a `ScalarVariable` whose `<Real derivative="i">` is the 1-based index of the same element of `state`; one `<Derivatives>/<Unknown>` per element, in declaration order (the order of the state vector of `fmi2GetContinuousStates`) | the `<Float64>` array `derivative` has `derivative="vr"`, the value reference of `state`; one `<ContinuousStateDerivative>` per declaration, in declaration order |
//! | [`StateDerivative::dependencies`] | `dependencies`/`dependenciesKind` per element, exactly as declared ([`Elements`]: all, element i on element i, listed elements, a list per element) | `dependencies`/`dependenciesKind` per variable (`providesPerElementDependencies="false"`) |
//! | [`ModelExchange::event_indicators`] | `numberOfEventIndicators` = their number of elements (FMI 2.0 names no variable for them; the variables are ordinary ScalarVariables, in the order of `fmi2GetEventIndicators`) | one `<EventIndicator valueReference>` per variable, without `dependencies` ("may depend on every known") |
//! | [`ModelExchange::outputs`] | `<Outputs>` dependencies: the table's `depends_on` inputs plus the declared states | the same, per variable |
//! | an output not in [`ModelExchange::outputs`] | no `dependencies` attribute: "may depend on every known" | the same |
//! | [`MeCapabilities`] | `<ModelExchange>` attributes; `providesAdjointDerivatives` and `providesEvaluateDiscreteStates` have no FMI 2.0 counterpart and are not written | `<fmi3ModelExchange>` attributes |
//!
//! `InitialUnknowns` (FMI 2.0 §2.2.8) and `<InitialUnknown>` (FMI 3.0 §2.4.8) follow the
//! rule both standards state alike: outputs with initial approx or calculated, calculated
//! parameters, and the continuous states and state derivatives with initial approx or
//! calculated, each once, in index (value reference) order. A state with initial exact (its
//! start is the initial value) is not an unknown; a derivative computed from the states
//! (initial calculated, the default of a local or output) is.
//!
//! # States and derivatives: the second-order convention
//!
//! A mechanical model `q̈ = f(q, q̇, u)` has states `q` and `q̇`; the derivative of `q` is
//! the state `q̇` itself. Both standards allow this: a variable with a `derivative`
//! attribute may itself be a state (the Modelica Reference-FMUs' BouncingBall declares
//! `v` as the derivative of `h` and `der(v)` as that of `v`), so the table needs no alias
//! variable `der(q)` whose value would always equal `q̇`, and only the accelerations are a
//! new variable. An importer (fmpy, Dymola, OpenModelica) reads the states off the
//! `derivative` attributes of the `<Derivatives>` (`<ContinuousStateDerivative>`)
//! entries and finds `q̇` among both states and derivatives, as in any model exported by
//! a Modelica tool after alias elimination.
//!
//! # Event indicators
//!
//! FMI 3.0 requires each event indicator to be a variable (`<EventIndicator valueReference>`,
//! §2.4.8); FMI 2.0 only counts them. So the declaration names table variables (Real,
//! continuous, local or output): the same variables in both versions, which also makes the
//! indicators' values observable in FMI 2.0.

use crate::interface::{BaseType, Capabilities, Causality, Initial, Interface, Var, Variability};
use crate::validate::DescriptionError;
use std::collections::HashSet;

/// The Model Exchange capability flags (FMI 2.0 §3.3.1, FMI 3.0 §3.4.1). They must tell the
/// truth about the binary: a flag set here is a promise that the function exists and works.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct MeCapabilities {
    pub needs_execution_tool: bool,
    /// FMI 3.0 `needsCompletedIntegratorStep`; FMI 2.0 writes its negation,
    /// `completedIntegratorStepNotNeeded`.
    pub needs_completed_integrator_step: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    /// FMI 2.0 only (FMI 3.0 has no memory-management callbacks).
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    /// FMI 2.0 `providesDirectionalDerivative`, FMI 3.0 `providesDirectionalDerivatives`.
    pub provides_directional_derivatives: bool,
    /// FMI 3.0 only: `providesAdjointDerivatives`.
    pub provides_adjoint_derivatives: bool,
    /// FMI 3.0 only: `providesEvaluateDiscreteStates`.
    pub provides_evaluate_discrete_states: bool,
}

impl MeCapabilities {
    /// Nothing beyond the mandatory Model Exchange functions.
    pub const NONE: MeCapabilities = MeCapabilities {
        needs_execution_tool: false,
        needs_completed_integrator_step: false,
        can_be_instantiated_only_once_per_process: false,
        can_not_use_memory_management_functions: false,
        can_get_and_set_fmu_state: false,
        can_serialize_fmu_state: false,
        provides_directional_derivatives: false,
        provides_adjoint_derivatives: false,
        provides_evaluate_discrete_states: false,
    };

    /// What the runtime provides for every model, as in Co-Simulation
    /// ([`Capabilities::RUNTIME`]): FMU state get/set and serialisation, no use of the
    /// memory-management callbacks. A model adds what it computes itself (derivatives).
    pub const RUNTIME: MeCapabilities = MeCapabilities {
        can_get_and_set_fmu_state: Capabilities::RUNTIME.can_get_and_set_fmu_state,
        can_serialize_fmu_state: Capabilities::RUNTIME.can_serialize_fmu_state,
        can_not_use_memory_management_functions: Capabilities::RUNTIME
            .can_not_use_memory_management_functions,
        ..MeCapabilities::NONE
    };
}

/// `dependenciesKind` (FMI 2.0 §2.2.8, FMI 3.0 §2.4.8): how an unknown depends on a known.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum DependencyKind {
    /// Any dependence (nonlinear, or linear with a factor that changes at any time).
    Dependent,
    /// Linear with a constant factor (e.g. `der(q) = q̇`: factor 1).
    Constant,
    /// Linear with a factor that changes only at initialization (fixed parameters).
    Fixed,
    /// Linear with a factor that changes only at events of tunable parameters.
    Tunable,
    /// Linear with a factor that changes only at events.
    Discrete,
}

impl DependencyKind {
    /// The attribute value, the same in both versions.
    pub const fn name(self) -> &'static str {
        match self {
            DependencyKind::Dependent => "dependent",
            DependencyKind::Constant => "constant",
            DependencyKind::Fixed => "fixed",
            DependencyKind::Tunable => "tunable",
            DependencyKind::Discrete => "discrete",
        }
    }
}

/// Which elements of the known an element of the unknown depends on. In FMI 3.0 without
/// per-element dependencies (`providesPerElementDependencies="false"`), every pattern is a
/// dependence on the whole known variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Elements {
    /// Every element of the known.
    All,
    /// Element i of the unknown on element i of the known only (both have the same length):
    /// e.g. `der(q)[i] = q̇[i]`.
    Same,
    /// Every element of the unknown on these elements of the known (1-based, as in the
    /// element names `q[1]`…): e.g. accelerations that do not depend on a base translation.
    Listed(&'static [u32]),
    /// Element i of the unknown on the elements `rows[i]` of the known (1-based; one list
    /// per element of the unknown, possibly empty).
    PerElement(&'static [&'static [u32]]),
}

/// One known (a state or an input) an unknown depends on, and how.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct Dependency {
    /// A variable of the table declared as a continuous state, or an input.
    pub on: &'static str,
    pub elements: Elements,
    pub kind: DependencyKind,
}

impl Dependency {
    /// Every element of `on`, nonlinearly.
    pub const fn all(on: &'static str) -> Dependency {
        Dependency { on, elements: Elements::All, kind: DependencyKind::Dependent }
    }
    /// Element i on element i of `on`, with `kind`.
    pub const fn same(on: &'static str, kind: DependencyKind) -> Dependency {
        Dependency { on, elements: Elements::Same, kind }
    }
}

/// One continuous state (an array is one declaration for all of its elements) and the
/// variable that is its time derivative.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct StateDerivative {
    /// A Real, continuous, local or output variable.
    pub state: &'static str,
    /// A Real, continuous, local or output variable with as many elements as `state`; it
    /// may itself be a state (see the module documentation).
    pub derivative: &'static str,
    /// What the derivative depends on in Continuous-Time Mode: states and inputs only.
    pub dependencies: &'static [Dependency],
}

/// An output's dependencies on the continuous states, beside the inputs of its
/// `depends_on` (which are direct feedthrough, of kind dependent).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct OutputDependencies {
    pub output: &'static str,
    /// States only (inputs are the table's `depends_on`).
    pub states: &'static [Dependency],
}

/// The Model Exchange declaration of an FMU (see the module documentation).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ModelExchange {
    pub capabilities: MeCapabilities,
    /// The continuous states, in the order of the state vector.
    pub states: &'static [StateDerivative],
    /// The event-indicator variables, in the order of the indicator vector.
    pub event_indicators: &'static [&'static str],
    /// The outputs whose dependencies are declared exactly; the others are written as
    /// depending on every known.
    pub outputs: &'static [OutputDependencies],
}

impl ModelExchange {
    /// The number of continuous states (elements).
    pub fn number_of_states(&self, iface: &Interface) -> u32 {
        self.states.iter().filter_map(|s| find(iface, s.state)).map(|(_, v)| v.count()).sum()
    }

    /// The number of event indicators (elements): FMI 2.0 `numberOfEventIndicators`.
    pub fn number_of_event_indicators(&self, iface: &Interface) -> u32 {
        self.event_indicators.iter().filter_map(|n| find(iface, n)).map(|(_, v)| v.count()).sum()
    }

    /// The state a variable is the derivative of, if it is a declared derivative.
    pub fn state_of(&self, derivative: &str) -> Option<&'static str> {
        self.states.iter().find(|s| s.derivative == derivative).map(|s| s.state)
    }

    /// Whether a variable is a declared continuous state.
    pub fn is_state(&self, name: &str) -> bool {
        self.states.iter().any(|s| s.state == name)
    }

    /// Whether a variable is a declared state derivative.
    pub fn is_derivative(&self, name: &str) -> bool {
        self.states.iter().any(|s| s.derivative == name)
    }

    /// The exact state dependencies declared for an output, if any.
    pub fn output(&self, name: &str) -> Option<&OutputDependencies> {
        self.outputs.iter().find(|o| o.output == name)
    }

    /// Whether `v` belongs in InitialUnknowns beyond the Co-Simulation rule: a state or a
    /// state derivative with initial approx or calculated.
    pub fn is_initial_unknown(&self, v: &Var) -> bool {
        (self.is_state(v.name) || self.is_derivative(v.name))
            && matches!(v.effective_initial(), Some(Initial::Approx | Initial::Calculated))
    }
}

/// The index in the table and the variable of a name.
pub fn find<'a>(iface: &'a Interface, name: &str) -> Option<(usize, &'a Var)> {
    iface.variables.iter().enumerate().find(|(_, v)| v.name == name)
}

/// The GUID (FMI 2.0) of the table with a Model Exchange declaration: like
/// [`Interface::guid`], from the declaration too, so that it differs from the
/// Co-Simulation-only one.
pub fn guid_with_me(iface: &Interface, me: &ModelExchange) -> String {
    crate::interface::uuid_of_rendered(&format!("{iface:?} {me:?}"), crate::FmiVersion::Fmi2)
}

/// The FMI 3.0 instantiationToken of the table with a Model Exchange declaration.
pub fn instantiation_token_with_me(iface: &Interface, me: &ModelExchange) -> String {
    crate::interface::uuid_of_rendered(&format!("fmi3 {iface:?} {me:?}"), crate::FmiVersion::Fmi3)
}

/// A variable a state, derivative or event indicator may be: Real, continuous, local or
/// output (not a parameter, input or the independent variable).
fn is_continuous_unknown(v: &Var) -> bool {
    v.ty == BaseType::Real
        && v.variability == Variability::Continuous
        && matches!(v.causality, Causality::Local | Causality::Output)
}

/// Checks the declaration against its (already validated) table; the first problem found
/// is returned, naming the variable.
pub fn validate_model_exchange(
    iface: &Interface,
    me: &ModelExchange,
) -> Result<(), DescriptionError> {
    let lookup = |role: &'static str, name: &str| {
        find(iface, name)
            .map(|(_, v)| v)
            .ok_or(DescriptionError::MeUnknownVariable { role, variable: name.to_string() })
    };
    let check_kind = |role: &'static str, v: &Var| {
        if is_continuous_unknown(v) {
            Ok(())
        } else {
            Err(DescriptionError::MeNotContinuousUnknown {
                role,
                variable: v.name.to_string(),
                ty: v.ty,
                causality: v.causality,
                variability: v.variability,
            })
        }
    };
    let mut states = HashSet::new();
    let mut derivatives = HashSet::new();
    for s in me.states {
        let state = lookup("state", s.state)?;
        let derivative = lookup("derivative", s.derivative)?;
        check_kind("state", state)?;
        check_kind("derivative", derivative)?;
        if !states.insert(s.state) {
            return Err(DescriptionError::MeStateTwice { variable: s.state.to_string() });
        }
        if !derivatives.insert(s.derivative) {
            return Err(DescriptionError::MeDerivativeTwice { variable: s.derivative.to_string() });
        }
        if s.state == s.derivative {
            return Err(DescriptionError::MeOwnDerivative { variable: s.state.to_string() });
        }
        if state.count() != derivative.count() {
            return Err(DescriptionError::MeLengthMismatch {
                variable: s.derivative.to_string(),
                of: s.state.to_string(),
                elements: derivative.count(),
                expected: state.count(),
            });
        }
    }
    for s in me.states {
        validate_dependencies(iface, me, s.derivative, s.dependencies, true)?;
    }
    let mut indicators = HashSet::new();
    for &name in me.event_indicators {
        let v = lookup("event indicator", name)?;
        check_kind("event indicator", v)?;
        if !indicators.insert(name) {
            return Err(DescriptionError::MeEventIndicatorTwice { variable: name.to_string() });
        }
    }
    let mut outputs = HashSet::new();
    for o in me.outputs {
        let v = lookup("output", o.output)?;
        if v.causality != Causality::Output {
            return Err(DescriptionError::MeNotAnOutput { variable: o.output.to_string() });
        }
        if !outputs.insert(o.output) {
            return Err(DescriptionError::MeOutputTwice { variable: o.output.to_string() });
        }
        validate_dependencies(iface, me, o.output, o.states, false)?;
    }
    Ok(())
}

/// The knowns of one unknown: declared states (and, for a derivative, inputs), each once,
/// with [`Elements::Same`] only between variables of equal length.
fn validate_dependencies(
    iface: &Interface,
    me: &ModelExchange,
    unknown: &str,
    dependencies: &[Dependency],
    inputs_allowed: bool,
) -> Result<(), DescriptionError> {
    let unknown_len = find(iface, unknown).map_or(1, |(_, v)| v.count());
    let mut seen = HashSet::new();
    for d in dependencies {
        let bad = || DescriptionError::MeBadDependency {
            variable: unknown.to_string(),
            on: d.on.to_string(),
            inputs_allowed,
        };
        let (_, on) = find(iface, d.on).ok_or_else(bad)?;
        let is_input = on.causality == Causality::Input;
        if !(me.is_state(d.on) || (inputs_allowed && is_input)) {
            return Err(bad());
        }
        if !seen.insert(d.on) {
            return Err(DescriptionError::MeDependencyTwice {
                variable: unknown.to_string(),
                on: d.on.to_string(),
            });
        }
        let mismatch = |elements, expected| DescriptionError::MeLengthMismatch {
            variable: unknown.to_string(),
            of: d.on.to_string(),
            elements,
            expected,
        };
        let check_list = |list: &[u32]| {
            let mut seen = HashSet::new();
            match list.iter().find(|&&n| n == 0 || n > on.count() || !seen.insert(n)) {
                Some(&element) => Err(DescriptionError::MeBadElement {
                    variable: unknown.to_string(),
                    on: d.on.to_string(),
                    element,
                    elements: on.count(),
                }),
                None => Ok(()),
            }
        };
        match d.elements {
            Elements::All => {}
            Elements::Same if on.count() != unknown_len => {
                return Err(mismatch(unknown_len, on.count()));
            }
            Elements::Same => {}
            Elements::Listed(list) => check_list(list)?,
            Elements::PerElement(rows) => {
                if rows.len() != unknown_len as usize {
                    return Err(DescriptionError::MeRowCount {
                        variable: unknown.to_string(),
                        on: d.on.to_string(),
                        rows: rows.len(),
                        elements: unknown_len,
                    });
                }
                rows.iter().try_for_each(|r| check_list(r))?;
            }
        }
    }
    Ok(())
}
