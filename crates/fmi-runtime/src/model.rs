//! The contract between an FMI runtime and a model: the [`Model`] trait.
//!
//! The runtime owns everything FMI (C types, the state machine, value-reference and
//! causality checks, logging, time keeping, FMU-state blobs); a model only stores values,
//! steps and (de)serializes itself. Every value reference passed to a `Model` method has
//! already been checked against `Model::INTERFACE` (in range, right type, settable in the
//! current state, finite for Reals).
//!
//! A value reference here is the one of FMI 2.0: numbered from 0 per base type, one per
//! scalar element (see [`crate::index`]). The FMI 3.0 runtime maps its own value references
//! onto these, so a model is written once for both versions.

use model_description::{BaseType, Interface, ModelExchange};

/// Where and as what an instance runs (from fmi2Instantiate / fmi3InstantiateCoSimulation).
#[derive(Clone, Debug, PartialEq)]
pub struct InstanceContext {
    pub instance_name: String,
    /// The FMU's resources/ folder, decoded from resourceLocation, if it was given.
    pub resource_dir: Option<std::path::PathBuf>,
}

/// The experiment the master set up (fmi2SetupExperiment; in FMI 3.0 the arguments of
/// fmi3EnterInitializationMode).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Experiment {
    pub start_time: f64,
    pub stop_time: Option<f64>,
    /// The relative tolerance for the model's integrator, if the master defined one.
    pub tolerance: Option<f64>,
}

/// Why a model call failed, in the same words for FMI 2.0 and FMI 3.0.
///
/// - `Discard`: this step was refused, the state is the last good one, and a smaller step
///   may succeed (e.g. the integrator could not meet its tolerance): fmi2DoStep returns
///   fmi2Discard with fmi2GetBooleanStatus(fmi2Terminated) = fmi2False; fmi3DoStep returns
///   fmi3Discard with `terminateSimulation = false`.
/// - `Terminal`: this step was refused and no smaller step can repair it (M(q) not positive
///   definite, a non-finite state, the model's valid region left); the state is the last
///   good one, and the step returns fmi2Discard with fmi2GetBooleanStatus(fmi2Terminated) =
///   fmi2True, or fmi3Discard with `terminateSimulation = true`, so that a generic master
///   stops cleanly.
/// - `Error`: the instance is unusable until reset (fmi2Error or fmi3Error, and the
///   version's state Error). In a setter, any refusal is rolled back by the runtime and
///   leaves the instance usable (fmi2Error or fmi3Error with the state unchanged).
///
/// This is not a copy of the runtime's [`Refusal`](crate::instance::Refusal): a model says
/// what went wrong in the model (three outcomes), and the runtime decides what that means
/// for the instance in the call it was made in (four outcomes). A model cannot say "refused,
/// nothing changed" for a step or an initialization, since only the runtime knows whether
/// it can undo what the model did (it can in a setter: `Error` there becomes the runtime's
/// `Refusal::Error`; it cannot in a step: `Error` becomes `Refusal::Broken`); and the
/// runtime's own refusals (arguments, the time rule, FMU states) are not the model's.
/// `From<ModelError> for Refusal` is the one mapping outside setters.
///
/// Not `#[non_exhaustive]`: models and their tests match on it, and a new kind of refusal
/// would be a change of the contract every runtime and model must handle.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum ModelError {
    #[error("{0}")]
    Discard(String),
    #[error("{0}")]
    Terminal(String),
    #[error("{0}")]
    Error(String),
}

/// The interface type an instance was instantiated as (FMI 2.0 `fmi2Type`, FMI 3.0 the
/// instantiate function). It is fixed for the life of the instance: an FMU state of the
/// other interface type is refused where its state-machine state belongs to that type only.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InterfaceType {
    CoSimulation,
    ModelExchange,
}

/// What a model says at the end of an event iteration (FMI 2.0 `fmi2NewDiscreteStates`'
/// `fmi2EventInfo`, FMI 3.0 `fmi3UpdateDiscreteStates`): the simulation must end (with the
/// reason, logged as a warning), and when the next time event is, if there is one. The
/// models of this project need no further event iteration and never change the values or
/// nominals of their continuous states at an event.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct EventUpdate {
    pub terminate: Option<String>,
    pub next_event_time: Option<f64>,
}

/// The refusal of a Model Exchange method by a model that does not provide the interface
/// (the runtime never calls one: it refuses to instantiate such a model as Model Exchange).
pub fn no_model_exchange() -> ModelError {
    ModelError::Error("this model provides no Model Exchange interface".into())
}

/// Messages a model sends to the master's logger (category `logModel` unless stated).
pub trait Log {
    /// Debug/info message, only delivered when debug logging is on for `logModel`.
    fn model(&mut self, message: &str);
    /// A warning (status fmi2Warning, category `logStatusWarning`); the fmi2 call that
    /// logged it returns fmi2Warning instead of fmi2OK.
    fn warning(&mut self, message: &str);
    /// Whether [`Log::model`] messages are delivered at all, so that a model can skip
    /// formatting them (and allocating) in its hot path when they are not.
    fn model_enabled(&self) -> bool {
        true
    }
}

/// A log that drops everything (for models used outside FMI, and for tests).
pub struct NoLog;

impl Log for NoLog {
    fn model(&mut self, _: &str) {}
    fn warning(&mut self, _: &str) {}
    fn model_enabled(&self) -> bool {
        false
    }
}

/// A model as seen by the runtime. One value of `Self` is one FMU instance; it must hold
/// all of the instance's state (no globals), so that `Clone` is fmi2GetFMUstate.
pub trait Model: Sized + Send + Clone + 'static {
    /// The variable table; the single source of truth for value references.
    const INTERFACE: &'static Interface;

    /// A new instance with every variable at its start value (also used by fmi2Reset).
    fn instantiate(context: &InstanceContext) -> Result<Self, ModelError>;

    fn get_real(&self, vr: u32) -> f64;
    fn get_integer(&self, vr: u32) -> i32;
    fn get_boolean(&self, vr: u32) -> bool;
    fn get_string(&self, vr: u32) -> &str;

    /// Store a value. The runtime has checked that `vr` is in range and may be set now;
    /// the model checks the value's domain (e.g. `robot` must be 1 or 2). On `Err` it
    /// stores nothing.
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError>;
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), ModelError>;
    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), ModelError>;
    fn set_string(&mut self, vr: u32, value: &str) -> Result<(), ModelError>;

    /// Called once after every successful fmi2Set* call (all values stored): update what
    /// depends directly on inputs, so that a following fmi2Get* sees it (direct feedthrough,
    /// declared in ModelStructure). The default does nothing.
    ///
    /// On `Err` it must leave the model as it was (compute, then commit): the runtime then
    /// puts back the values the call stored, so that a refused call changes nothing.
    fn values_set(&mut self) -> Result<(), ModelError> {
        Ok(())
    }

    /// Whether a setter call that stores the value reference `vr` of base type `ty` can be
    /// refused by the model once the runtime has accepted the value (settable now, finite,
    /// within the declared `min`/`max`): by its `set_*` or by [`Model::values_set`].
    ///
    /// The runtime reads the previous value of each element of a call before storing it,
    /// so that a refused call can be put back, only when this is `true` for some element
    /// of the call (see `instance::Core::store`). The default, `true`, is always right; a
    /// model answers `false` only where neither can refuse (e.g. an input without a domain
    /// of its own, with the default `values_set`). A model that refuses such a call anyway
    /// leaves its instance unusable (the runtime's `Broken`), never silently changed.
    fn may_refuse(ty: BaseType, vr: u32) -> bool {
        let _ = (ty, vr);
        true
    }

    /// fmi2SetupExperiment (in FMI 3.0 the experiment comes with
    /// fmi3EnterInitializationMode): refuse, before anything changes, an experiment this
    /// model cannot run, e.g. a tolerance outside the range of the parameter it replaces.
    /// The runtime has already applied the rules every experiment obeys (finite times, a
    /// positive finite tolerance). The default accepts every such experiment.
    fn check_experiment(experiment: &Experiment) -> Result<(), String> {
        let _ = experiment;
        Ok(())
    }

    /// fmi2EnterInitializationMode: parameters are now those the master set.
    fn enter_initialization(
        &mut self,
        experiment: &Experiment,
        log: &mut dyn Log,
    ) -> Result<(), ModelError>;

    /// fmi2ExitInitializationMode: compute the initial outputs from parameters and inputs.
    fn exit_initialization(&mut self, log: &mut dyn Log) -> Result<(), ModelError>;

    /// Advance from `t` to `t + h` with the inputs now set; on `Discard` the model must
    /// keep (or restore) the state it had at `t`.
    fn do_step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> Result<(), ModelError>;

    /// Append the complete instance state to `out` (the runtime adds the envelope:
    /// magic, format version, model identity, length, checksum).
    fn serialize(&self, out: &mut Vec<u8>);

    /// Rebuild an instance from bytes written by [`Model::serialize`]; reject anything else
    /// with an error, never panic.
    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError>;

    /// Check a complete state that fmi2SetFMUstate or fmi2DeSerializeFMUstate is about to
    /// restore, by the same rules as the setters and fmi2ExitInitializationMode (value
    /// domains, every derived quantity finite). On `Err` the runtime refuses the restore and
    /// the instance stays as it was. The default accepts every state; a model whose
    /// parameters have domains or derived quantities must override it.
    fn validate_state(&self) -> Result<(), ModelError> {
        Ok(())
    }

    // --- Model Exchange (FMI 2.0 §3, FMI 3.0 §3) -------------------------------------------
    //
    // A model provides Model Exchange by declaring it ([`Model::MODEL_EXCHANGE`]) and
    // implementing the methods below; the defaults are those of a Co-Simulation-only model,
    // which the runtime never instantiates as Model Exchange. Vectors are the declaration's:
    // the continuous states in the order of its `states` (elements of each, in order), the
    // event indicators in the order of its `event_indicators`. The runtime has checked every
    // length, pointer and number before a call: `x` and the derivatives have
    // `ModelExchange::number_of_states` elements, the indicators
    // `ModelExchange::number_of_event_indicators`, every value is finite.

    /// The Model Exchange declaration (states, derivatives, event indicators, dependencies,
    /// capabilities) over [`Model::INTERFACE`], if the model provides Model Exchange. The
    /// modelDescription and the instance's identity (GUID, instantiation token) are derived
    /// from both.
    const MODEL_EXCHANGE: Option<&'static ModelExchange> = None;

    /// The continuous states, into `x`.
    fn continuous_states(&self, x: &mut [f64]) {
        x.fill(0.0);
    }

    /// Sets the continuous states (finite, checked by the runtime); a model refuses states
    /// outside its domain with `Error`, storing nothing.
    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        let _ = x;
        Err(no_model_exchange())
    }

    /// The time of the next evaluations (fmi2SetTime, fmi3SetTime); a model whose equations
    /// do not depend on time ignores it.
    fn set_time(&mut self, t: f64) {
        let _ = t;
    }

    /// The derivatives of the continuous states at the current states, time and inputs.
    /// `Discard` where the model is not defined (the importer may retry closer to the last
    /// accepted point); never a non-finite value.
    fn derivatives(&self, dx: &mut [f64]) -> Result<(), ModelError> {
        let _ = dx;
        Err(no_model_exchange())
    }

    /// The event indicators at the current states, time and inputs.
    fn event_indicators(&self, z: &mut [f64]) -> Result<(), ModelError> {
        let _ = z;
        Err(no_model_exchange())
    }

    /// The nominal values of the continuous states (their typical magnitudes, for the
    /// importer's error control). The default is 1 for every state.
    fn nominals(&self, nominals: &mut [f64]) {
        nominals.fill(1.0);
    }

    /// An event iteration at time `t` (fmi2NewDiscreteStates, fmi3UpdateDiscreteStates).
    fn update_discrete_states(&mut self, t: f64, log: &mut dyn Log) -> EventUpdate {
        let _ = (t, log);
        EventUpdate::default()
    }

    /// After an accepted integrator step (fmi2CompletedIntegratorStep,
    /// fmi3CompletedIntegratorStep): `Some(reason)` if the simulation must end here (the
    /// importer's event detection may not have seen the model leave its valid region).
    fn completed_integrator_step(&mut self) -> Option<String> {
        None
    }

    /// The directional derivative `Σ_j ∂unknowns/∂knowns_j · seed_j` (FMI 2.0 §2.1.9, FMI
    /// 3.0 §2.3.11) at the current point, by per-element Real value references (the
    /// runtime has checked that each is a Real of the table; the model refuses, with
    /// `Error`, an unknown or known it provides no derivative for). `seed` has one value
    /// per known, `sensitivity` one per unknown.
    fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Result<(), ModelError> {
        let _ = (unknowns, knowns, seed, sensitivity);
        Err(no_model_exchange())
    }

    /// The adjoint derivative `Σ_i seed_i · ∂unknowns_i/∂knowns` (FMI 3.0 §2.3.11): `seed`
    /// has one value per unknown, `sensitivity` one per known.
    fn adjoint_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Result<(), ModelError> {
        let _ = (unknowns, knowns, seed, sensitivity);
        Err(no_model_exchange())
    }
}

/// The FMI 2.0 GUID of model `M`: that of its table, with its Model Exchange declaration if
/// it has one (the modelDescription's `guid`).
pub fn guid_of<M: Model>() -> String {
    match M::MODEL_EXCHANGE {
        Some(me) => model_description::guid_with_me(M::INTERFACE, me),
        None => M::INTERFACE.guid(),
    }
}

/// The FMI 3.0 instantiation token of model `M` (the modelDescription's
/// `instantiationToken`), as [`guid_of`].
pub fn instantiation_token_of<M: Model>() -> String {
    match M::MODEL_EXCHANGE {
        Some(me) => model_description::instantiation_token_with_me(M::INTERFACE, me),
        None => M::INTERFACE.instantiation_token(),
    }
}
