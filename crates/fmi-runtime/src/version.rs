//! What distinguishes one FMI version from the other, as one trait: the runtime is written
//! once over [`Version`], and each version module implements it for its marker type
//! ([`crate::fmi2::Fmi2`], [`crate::fmi3::Fmi3`]).
//!
//! A version supplies its status codes, its state machine (the states, what an FMU state
//! saves of them, and the table of the functions both versions have, [`Calls`]), the
//! delivery of log messages, the C type of a scalar Boolean argument, and how its standard
//! spells a few words in messages. Everything else (the instance, its lifecycle, logging,
//! FMU states, the failure mapping, the shims of the shared functions) is generic over it.
//! A new interface type (Model Exchange) adds rows to [`Calls`] and to the version's state
//! table, not a new trait.

use std::fmt::{Debug, Display};

use crate::blob::Machine;
use crate::log::Deliver;
use crate::machine::{Call, StateBit};

/// The functions both versions have, each with its name and allowed-state mask from the
/// version's state table: the shared code takes both from here.
#[derive(Clone, Copy, Debug)]
pub struct Calls {
    pub set_debug_logging: Call,
    pub free_instance: Call,
    pub exit_initialization_mode: Call,
    pub terminate: Call,
    pub reset: Call,
    pub get_fmu_state: Call,
    pub set_fmu_state: Call,
    pub free_fmu_state: Call,
    pub serialized_fmu_state_size: Call,
    pub serialize_fmu_state: Call,
    pub deserialize_fmu_state: Call,
}

/// The Model Exchange functions both versions have (FMI 2.0 §3.2, FMI 3.0 §3.2), each with
/// its name and allowed-state mask from the version's state table.
#[derive(Clone, Copy, Debug)]
pub struct MeCalls {
    pub enter_event_mode: Call,
    /// fmi2NewDiscreteStates, fmi3UpdateDiscreteStates.
    pub update_discrete_states: Call,
    pub enter_continuous_time_mode: Call,
    pub completed_integrator_step: Call,
    pub set_time: Call,
    pub set_continuous_states: Call,
    /// fmi2GetDerivatives, fmi3GetContinuousStateDerivatives.
    pub get_derivatives: Call,
    pub get_event_indicators: Call,
    pub get_continuous_states: Call,
    pub get_nominals: Call,
    pub get_directional_derivative: Call,
}

/// One FMI version, as the shared runtime sees it.
pub trait Version: Sized + 'static {
    /// `fmi2Status` / `fmi3Status`.
    type Status: Copy + PartialEq + Debug;
    /// The states of the state machine.
    type State: StateBit + PartialEq + Debug;
    /// What an FMU state saves of the state machine (the state, and for FMI 2.0 the status
    /// of the last step).
    type Machine: Machine;
    /// How a message reaches the master's logger.
    type Deliver: Deliver + Clone;
    /// A scalar Boolean argument as the FMU receives it (`fmi2Boolean`, an `int`; FMI 3.0:
    /// the byte of a C `bool`), checked by [`flag`] to be 0 or 1.
    type Flag: Copy + Display + Into<i32>;

    const OK: Self::Status;
    const WARNING: Self::Status;
    const DISCARD: Self::Status;
    const ERROR: Self::Status;

    /// The functions both versions have.
    const CALLS: Calls;
    /// The Model Exchange functions both versions have.
    const ME_CALLS: MeCalls;
    /// The machine of a new (or reset) instance: state Instantiated.
    const INSTANTIATED: Self::Machine;
    /// Where a successful exit of initialization leads (FMI 2.0 StepComplete, FMI 3.0
    /// StepMode).
    const STEPPING: Self::State;
    const INITIALIZATION_MODE: Self::State;
    /// Model Exchange: where a successful exit of initialization and fmi*EnterEventMode
    /// lead.
    const EVENT_MODE: Self::State;
    /// Model Exchange: between events.
    const CONTINUOUS_TIME_MODE: Self::State;
    const TERMINATED: Self::State;
    /// Where a failure of the model or a panic leaves the instance.
    const ERROR_STATE: Self::State;

    /// How the standard spells an FMU state in names and messages: `FMUstate` (FMI 2.0),
    /// `FMUState` (FMI 3.0).
    const FMU_STATE: &'static str;
    /// The names of a getter's or setter's two arrays in the version's header: the value
    /// references and the values.
    const ARRAYS: [&'static str; 2];
    /// Why a Boolean argument other than 0 or 1 is refused: completes
    /// `"<function>: <argument> <value> "`.
    const NOT_A_BOOLEAN: &'static str;

    /// The state of a machine.
    fn state(machine: &Self::Machine) -> Self::State;
    /// Moves a machine into `state`.
    fn set_state(machine: &mut Self::Machine, state: Self::State);
}

/// The status type of version `V` (`fmi2Status`, `fmi3Status`), for the export tables.
pub type Status<V> = <V as Version>::Status;
/// The scalar Boolean argument type of version `V` (`fmi2Boolean`, FMI 3.0's byte).
pub type Flag<V> = <V as Version>::Flag;

/// A scalar Boolean argument as `bool`; anything but 0 (false) and 1 (true) is refused
/// with `"<function>: <what> <value> <V::NOT_A_BOOLEAN>"`.
#[inline(always)]
pub fn flag<V: Version>(function: &str, what: &str, value: V::Flag) -> Result<bool, String> {
    match value.into() {
        0 => Ok(false),
        1 => Ok(true),
        _ => Err(not_a_boolean::<V>(function, what, value)),
    }
}

/// The refusal of [`flag`] (kept out of the callers' path).
#[cold]
#[inline(never)]
fn not_a_boolean<V: Version>(function: &str, what: &str, value: V::Flag) -> String {
    format!("{function}: {what} {value} {}", V::NOT_A_BOOLEAN)
}
