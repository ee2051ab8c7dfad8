//! The Co-Simulation state machine of FMI 2.0 (§4.2.4, figure "Calling sequence of
//! Co-Simulation C functions") and the table of states in which each function may be called.
//!
//! Each [`State`] is one bit; each [`Call`] carries the mask of the states it is allowed in.
//! A call outside its mask is refused with fmi2Error and the log line
//! `"<function> called in state <State>"` (category `logStatusError`), and the state is left
//! as it was.
//!
//! States of the standard that this runtime never enters: *stepInProgress* and
//! *stepCanceled* (fmi2DoStep is synchronous, it never returns fmi2Pending, so fmi2CancelStep
//! is never legal), and *fatal* (no state is shared between instances, so no failure can
//! corrupt other instances; a failure of the model, including a panic, puts the one instance
//! into [`State::Error`], from which fmi2Reset and fmi2SetFMUstate rebuild the model wholesale).

// The fmi2 enumerators keep their C names, also in patterns.
#![allow(non_upper_case_globals)]

use crate::access::Phase;
use crate::blob::Machine;
use crate::instance::Clock;
use model_description::DefaultExperiment;

use crate::fmi2::ffi::{fmi2Boolean, fmi2Discard, fmi2Error, fmi2OK, fmi2Status, fmi2Warning};
use crate::fmi2::log::Fmi2Logger;
use crate::version::{Calls, MeCalls, Version};
use crate::{Experiment, InterfaceType};

crate::__states! {
    /// Where an instance is in the Co-Simulation state machine.
    pub enum State {
        /// After fmi2Instantiate (and after fmi2Reset).
        Instantiated,
        /// Between fmi2EnterInitializationMode and fmi2ExitInitializationMode.
        InitializationMode,
        /// Slave initialized, the last fmi2DoStep (if any) succeeded.
        StepComplete,
        /// The last fmi2DoStep returned fmi2Discard; the model holds the state at the start of
        /// that step. Only fmi2SetFMUstate (roll back) or fmi2Terminate lead on.
        StepFailed,
        /// After fmi2Terminate.
        Terminated,
        /// After an fmi2Error of the model (or a panic): only diagnostics, fmi2Reset,
        /// fmi2SetFMUstate and fmi2FreeInstance.
        Error,
        /// Model Exchange: after fmi2ExitInitializationMode and fmi2EnterEventMode, an
        /// event iteration (fmi2NewDiscreteStates).
        EventMode,
        /// Model Exchange: after fmi2EnterContinuousTimeMode, the importer integrates.
        ContinuousTimeMode,
    }
}

impl State {
    /// The phase of the access rules (`crate::access`) this state is in, if values
    /// may be set in it at all.
    pub const fn phase(self) -> Option<Phase> {
        match self {
            State::Instantiated => Some(Phase::Instantiated),
            State::InitializationMode => Some(Phase::Initialization),
            State::StepComplete | State::EventMode => Some(Phase::Stepping),
            State::ContinuousTimeMode => Some(Phase::ContinuousTime),
            State::StepFailed | State::Terminated | State::Error => None,
        }
    }

    /// The interface type whose state machine alone has this state.
    pub const fn interface(self) -> Option<InterfaceType> {
        match self {
            State::StepComplete | State::StepFailed => Some(InterfaceType::CoSimulation),
            State::EventMode | State::ContinuousTimeMode => Some(InterfaceType::ModelExchange),
            State::Instantiated | State::InitializationMode | State::Terminated | State::Error => {
                None
            }
        }
    }

    /// The [`Phase::bit`] of [`State::phase`], 0 if none: a variable whose settable mask
    /// has this bit may be set now.
    #[inline]
    pub const fn phase_bit(self) -> u8 {
        match self.phase() {
            Some(p) => p.bit(),
            None => 0,
        }
    }
}

/// What an FMU state saves of the FMI 2.0 state machine: the state and the status of the
/// last fmi2DoStep.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Fmi2Machine {
    pub state: State,
    /// What the last fmi2DoStep returned (fmi2OK before the first step), for
    /// fmi2GetStatus(fmi2DoStepStatus).
    pub last_step: fmi2Status,
}

impl Fmi2Machine {
    pub const INSTANTIATED: Fmi2Machine =
        Fmi2Machine { state: State::Instantiated, last_step: fmi2OK };
}

impl Machine for Fmi2Machine {
    const MAGIC: [u8; 8] = *b"FMI2SLV\0";

    fn codes(&self) -> [u8; 2] {
        [self.state.code(), self.last_step as u8]
    }

    fn from_codes([state_code, last_step]: [u8; 2]) -> Result<Self, String> {
        let state = State::from_code(state_code).ok_or(format!("state code {state_code}"))?;
        let last_step = match u32::from(last_step) {
            s @ (fmi2OK | fmi2Discard) => s,
            s => return Err(format!("last step status {s}")),
        };
        Ok(Fmi2Machine { state, last_step })
    }

    fn interface(&self) -> Option<InterfaceType> {
        self.state.interface()
    }
}

/// The runtime's own part of an instance's state: what an FMU state saves besides the model
/// (the [`Clock`] of the core and the [`Fmi2Machine`], in one record).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run {
    pub state: State,
    /// The instance time: the start time, then the end of the last successful step.
    /// It is also fmi2LastSuccessfulTime.
    pub time: f64,
    pub experiment: Experiment,
    /// What the last fmi2DoStep returned (fmi2OK before the first step), for
    /// fmi2GetStatus(fmi2DoStepStatus).
    pub last_step: fmi2Status,
    /// The last fmi2DoStep was refused with [`crate::ModelError::Terminal`]: no smaller step
    /// can repair it, so fmi2GetBooleanStatus(fmi2Terminated) answers fmi2True.
    pub terminal: bool,
}

impl Run {
    /// The record of a core's clock and state machine.
    pub fn of(clock: Clock, machine: Fmi2Machine) -> Run {
        Run {
            state: machine.state,
            time: clock.time,
            experiment: clock.experiment,
            last_step: machine.last_step,
            terminal: clock.terminal,
        }
    }

    /// The clock and the state machine of this record.
    pub fn parts(self) -> (Clock, Fmi2Machine) {
        let clock = Clock { time: self.time, experiment: self.experiment, terminal: self.terminal };
        (clock, Fmi2Machine { state: self.state, last_step: self.last_step })
    }
}

impl Run {
    /// A freshly instantiated (or reset) instance; the experiment is the model's default one
    /// until fmi2SetupExperiment says otherwise.
    pub fn new(default_experiment: &DefaultExperiment) -> Run {
        let experiment = Experiment {
            start_time: default_experiment.start_time,
            stop_time: None,
            tolerance: None,
        };
        Run {
            state: State::Instantiated,
            time: experiment.start_time,
            experiment,
            last_step: fmi2OK,
            terminal: false,
        }
    }
}

const INSTANTIATED: u32 = State::Instantiated.bit();
const INIT: u32 = State::InitializationMode.bit();
const STEP_COMPLETE: u32 = State::StepComplete.bit();
const STEP_FAILED: u32 = State::StepFailed.bit();
const TERMINATED: u32 = State::Terminated.bit();
const ERROR: u32 = State::Error.bit();
const EVENT: u32 = State::EventMode.bit();
const CONTINUOUS: u32 = State::ContinuousTimeMode.bit();

/// Every state an instance can be in.
const ANY: u32 =
    INSTANTIATED | INIT | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR | EVENT | CONTINUOUS;
/// Where values can be read (FMI 2.0 tables in §3.2.3 and §4.2.4: not before
/// initialization mode).
const READABLE: u32 = INIT | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR | EVENT | CONTINUOUS;
/// Where some variables can be written; which ones is decided per variable
/// ([`crate::access::may_set`]).
const WRITABLE: u32 = INSTANTIATED | INIT | STEP_COMPLETE | EVENT | CONTINUOUS;
/// Model Exchange, initialized: an event or between events.
const ME_RUNNING: u32 = EVENT | CONTINUOUS;

/// FMI 2.0, as the shared runtime sees it ([`Version`]).
#[derive(Clone, Copy, Debug)]
pub struct Fmi2;

impl Version for Fmi2 {
    type Status = fmi2Status;
    type State = State;
    type Machine = Fmi2Machine;
    type Deliver = Fmi2Logger;
    type Flag = fmi2Boolean;

    const OK: fmi2Status = fmi2OK;
    const WARNING: fmi2Status = fmi2Warning;
    const DISCARD: fmi2Status = fmi2Discard;
    const ERROR: fmi2Status = fmi2Error;

    const CALLS: Calls = Calls {
        set_debug_logging: SET_DEBUG_LOGGING,
        free_instance: FREE_INSTANCE,
        exit_initialization_mode: EXIT_INITIALIZATION_MODE,
        terminate: TERMINATE,
        reset: RESET,
        get_fmu_state: GET_FMU_STATE,
        set_fmu_state: SET_FMU_STATE,
        free_fmu_state: FREE_FMU_STATE,
        serialized_fmu_state_size: SERIALIZED_FMU_STATE_SIZE,
        serialize_fmu_state: SERIALIZE_FMU_STATE,
        deserialize_fmu_state: DESERIALIZE_FMU_STATE,
    };
    const INSTANTIATED: Fmi2Machine = Fmi2Machine::INSTANTIATED;
    const STEPPING: State = State::StepComplete;
    const ME_CALLS: MeCalls = MeCalls {
        enter_event_mode: ENTER_EVENT_MODE,
        update_discrete_states: NEW_DISCRETE_STATES,
        enter_continuous_time_mode: ENTER_CONTINUOUS_TIME_MODE,
        completed_integrator_step: COMPLETED_INTEGRATOR_STEP,
        set_time: SET_TIME,
        set_continuous_states: SET_CONTINUOUS_STATES,
        get_derivatives: GET_DERIVATIVES,
        get_event_indicators: GET_EVENT_INDICATORS,
        get_continuous_states: GET_CONTINUOUS_STATES,
        get_nominals: GET_NOMINALS_OF_CONTINUOUS_STATES,
        get_directional_derivative: GET_DIRECTIONAL_DERIVATIVE,
    };
    const INITIALIZATION_MODE: State = State::InitializationMode;
    const EVENT_MODE: State = State::EventMode;
    const CONTINUOUS_TIME_MODE: State = State::ContinuousTimeMode;
    const TERMINATED: State = State::Terminated;
    const ERROR_STATE: State = State::Error;

    const FMU_STATE: &'static str = "FMUstate";
    const ARRAYS: [&'static str; 2] = ["vr", "value"];
    const NOT_A_BOOLEAN: &'static str = "is not an fmi2Boolean (fmi2False = 0 or fmi2True = 1)";

    #[inline]
    fn state(machine: &Fmi2Machine) -> State {
        machine.state
    }
    fn set_state(machine: &mut Fmi2Machine, state: State) {
        machine.state = state;
    }
}

/// An fmi2 function with a component argument: its name and the states it is allowed in (the
/// engine is shared: [`crate::machine`]).
pub use crate::machine::Call;

pub const SET_DEBUG_LOGGING: Call = Call { name: "fmi2SetDebugLogging", allowed: ANY };
pub const FREE_INSTANCE: Call = Call { name: "fmi2FreeInstance", allowed: ANY };
pub const SETUP_EXPERIMENT: Call = Call { name: "fmi2SetupExperiment", allowed: INSTANTIATED };
pub const ENTER_INITIALIZATION_MODE: Call =
    Call { name: "fmi2EnterInitializationMode", allowed: INSTANTIATED };
pub const EXIT_INITIALIZATION_MODE: Call =
    Call { name: "fmi2ExitInitializationMode", allowed: INIT };
pub const TERMINATE: Call =
    Call { name: "fmi2Terminate", allowed: STEP_COMPLETE | STEP_FAILED | ME_RUNNING };
pub const RESET: Call = Call { name: "fmi2Reset", allowed: ANY };
pub const GET_REAL: Call = Call { name: "fmi2GetReal", allowed: READABLE };
pub const GET_INTEGER: Call = Call { name: "fmi2GetInteger", allowed: READABLE };
pub const GET_BOOLEAN: Call = Call { name: "fmi2GetBoolean", allowed: READABLE };
pub const GET_STRING: Call = Call { name: "fmi2GetString", allowed: READABLE };
pub const SET_REAL: Call = Call { name: "fmi2SetReal", allowed: WRITABLE };
pub const SET_INTEGER: Call = Call { name: "fmi2SetInteger", allowed: WRITABLE };
pub const SET_BOOLEAN: Call = Call { name: "fmi2SetBoolean", allowed: WRITABLE };
pub const SET_STRING: Call = Call { name: "fmi2SetString", allowed: WRITABLE };
pub const GET_FMU_STATE: Call = Call { name: "fmi2GetFMUstate", allowed: ANY };
pub const SET_FMU_STATE: Call = Call { name: "fmi2SetFMUstate", allowed: ANY };
pub const FREE_FMU_STATE: Call = Call { name: "fmi2FreeFMUstate", allowed: ANY };
pub const SERIALIZED_FMU_STATE_SIZE: Call =
    Call { name: "fmi2SerializedFMUstateSize", allowed: ANY };
pub const SERIALIZE_FMU_STATE: Call = Call { name: "fmi2SerializeFMUstate", allowed: ANY };
pub const DESERIALIZE_FMU_STATE: Call = Call { name: "fmi2DeSerializeFMUstate", allowed: ANY };
pub const GET_DIRECTIONAL_DERIVATIVE: Call =
    Call { name: "fmi2GetDirectionalDerivative", allowed: READABLE };

// Model Exchange (FMI 2.0 §3.2.3, the state table of the Model Exchange functions).
pub const ENTER_EVENT_MODE: Call = Call { name: "fmi2EnterEventMode", allowed: ME_RUNNING };
pub const NEW_DISCRETE_STATES: Call = Call { name: "fmi2NewDiscreteStates", allowed: EVENT };
pub const ENTER_CONTINUOUS_TIME_MODE: Call =
    Call { name: "fmi2EnterContinuousTimeMode", allowed: EVENT };
pub const COMPLETED_INTEGRATOR_STEP: Call =
    Call { name: "fmi2CompletedIntegratorStep", allowed: CONTINUOUS };
pub const SET_TIME: Call = Call { name: "fmi2SetTime", allowed: ME_RUNNING };
pub const SET_CONTINUOUS_STATES: Call =
    Call { name: "fmi2SetContinuousStates", allowed: ME_RUNNING };
pub const GET_DERIVATIVES: Call =
    Call { name: "fmi2GetDerivatives", allowed: ME_RUNNING | TERMINATED | ERROR };
pub const GET_EVENT_INDICATORS: Call =
    Call { name: "fmi2GetEventIndicators", allowed: INIT | ME_RUNNING | TERMINATED | ERROR };
pub const GET_CONTINUOUS_STATES: Call =
    Call { name: "fmi2GetContinuousStates", allowed: INIT | ME_RUNNING | TERMINATED | ERROR };
pub const GET_NOMINALS_OF_CONTINUOUS_STATES: Call = Call {
    name: "fmi2GetNominalsOfContinuousStates",
    allowed: INSTANTIATED | ME_RUNNING | TERMINATED | ERROR,
};
pub const SET_REAL_INPUT_DERIVATIVES: Call =
    Call { name: "fmi2SetRealInputDerivatives", allowed: WRITABLE };
pub const GET_REAL_OUTPUT_DERIVATIVES: Call = Call {
    name: "fmi2GetRealOutputDerivatives",
    allowed: STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR,
};
pub const DO_STEP: Call = Call { name: "fmi2DoStep", allowed: STEP_COMPLETE };
/// Only legal in *stepInProgress*, which a synchronous slave never enters.
pub const CANCEL_STEP: Call = Call { name: "fmi2CancelStep", allowed: 0 };
pub const GET_STATUS: Call =
    Call { name: "fmi2GetStatus", allowed: STEP_COMPLETE | STEP_FAILED | TERMINATED };
pub const GET_REAL_STATUS: Call =
    Call { name: "fmi2GetRealStatus", allowed: STEP_COMPLETE | STEP_FAILED | TERMINATED };
pub const GET_INTEGER_STATUS: Call =
    Call { name: "fmi2GetIntegerStatus", allowed: STEP_COMPLETE | STEP_FAILED | TERMINATED };
pub const GET_BOOLEAN_STATUS: Call =
    Call { name: "fmi2GetBooleanStatus", allowed: STEP_COMPLETE | STEP_FAILED | TERMINATED };
pub const GET_STRING_STATUS: Call =
    Call { name: "fmi2GetStringStatus", allowed: STEP_COMPLETE | STEP_FAILED | TERMINATED };

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_bits_are_distinct_and_codes_round_trip() {
        let mut seen = 0;
        for s in State::ALL {
            assert_eq!(seen & s.bit(), 0, "{s:?}");
            seen |= s.bit();
            assert_eq!(State::from_code(s.code()), Some(s));
        }
        assert_eq!(seen, ANY);
        assert_eq!(State::from_code(0), None);
        assert_eq!(State::from_code(State::ALL.len() as u8 + 1), None);
    }

    #[test]
    fn do_step_is_allowed_only_in_step_complete() {
        for s in State::ALL {
            assert_eq!(DO_STEP.allows(s), s == State::StepComplete, "{s:?}");
        }
    }

    #[test]
    fn cancel_step_is_never_allowed_by_a_synchronous_slave() {
        assert!(State::ALL.iter().all(|&s| !CANCEL_STEP.allows(s)));
    }

    #[test]
    fn error_state_allows_only_diagnostics_reset_state_restore_and_free() {
        let allowed_in_error = [
            SET_DEBUG_LOGGING,
            FREE_INSTANCE,
            RESET,
            GET_REAL,
            GET_INTEGER,
            GET_BOOLEAN,
            GET_STRING,
            GET_FMU_STATE,
            SET_FMU_STATE,
            FREE_FMU_STATE,
            SERIALIZED_FMU_STATE_SIZE,
            SERIALIZE_FMU_STATE,
            DESERIALIZE_FMU_STATE,
            GET_DIRECTIONAL_DERIVATIVE,
            GET_REAL_OUTPUT_DERIVATIVES,
        ];
        let refused_in_error = [
            SETUP_EXPERIMENT,
            ENTER_INITIALIZATION_MODE,
            EXIT_INITIALIZATION_MODE,
            TERMINATE,
            SET_REAL,
            SET_INTEGER,
            SET_BOOLEAN,
            SET_STRING,
            SET_REAL_INPUT_DERIVATIVES,
            DO_STEP,
            CANCEL_STEP,
            GET_STATUS,
            GET_REAL_STATUS,
            GET_INTEGER_STATUS,
            GET_BOOLEAN_STATUS,
            GET_STRING_STATUS,
        ];
        assert!(allowed_in_error.iter().all(|c| c.allows(State::Error)));
        assert!(refused_in_error.iter().all(|c| !c.allows(State::Error)));
    }
}
