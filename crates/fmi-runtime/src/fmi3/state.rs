//! The Co-Simulation state machine of FMI 3.0 (§4.2 "Common States" and the Co-Simulation
//! states of §4.3) as far as this runtime enters it, and the table of states in which each
//! function may be called.
//!
//! Each [`State`] is one bit; each [`Call`] carries the mask of the states it is allowed in.
//! A call outside its mask is refused with fmi3Error and the log line
//! `"<function> called in state <State>"` (category `logStatusError`), and the state is left
//! as it was.
//!
//! | function | Instantiated | InitializationMode | StepMode | Terminated | Error |
//! |---|---|---|---|---|---|
//! | fmi3SetDebugLogging, fmi3Reset, fmi3FreeInstance | ✓ | ✓ | ✓ | ✓ | ✓ |
//! | FMU-state functions (get, set, free, size, serialize, deserialize) | ✓ | ✓ | ✓ | ✓ | ✓ |
//! | fmi3EnterInitializationMode | ✓ | | | | |
//! | fmi3ExitInitializationMode | | ✓ | | | |
//! | fmi3Get{Float64,Int32,Boolean,String} (and the other types) | ✓ | ✓ | ✓ | ✓ | ✓ |
//! | fmi3Set{Float64,Int32,Boolean,String} (and the other types) | ✓ | ✓ | ✓ | | |
//! | fmi3DoStep, fmi3Terminate | | | ✓ | | |
//!
//! In Instantiated a getter reads only the variables that have a start value (the value set
//! since instantiation, else the declared start); which ones is decided per variable by the
//! instance (`Instance::check_readable`). Which variables a setter may change in a state is
//! decided per variable by the shared rule
//! of `crate::access` (Instantiated → `Phase::Instantiated`, InitializationMode →
//! `Phase::Initialization`, StepMode → `Phase::Stepping`).
//!
//! States of the standard this runtime never enters: *ConfigurationMode* and
//! *ReconfigurationMode* (no structural parameters), *EventMode* (hasEventMode = false:
//! fmi3ExitInitializationMode leads straight to StepMode, and fmi3DoStep never asks for
//! event handling), *IntermediateUpdateMode* (providesIntermediateUpdate = false). Their
//! functions are exported and refuse with fmi3Error and a message saying why, without
//! changing the state.
//!
//! A step refused with fmi3Discard leaves the instance in StepMode at its last good time
//! (`lastSuccessfulTime`): the master may retry a smaller step from there, or restore an FMU
//! state. A step refused as unrecoverable (`terminateSimulation = true`) leaves it in
//! StepMode too, but refuses every further fmi3DoStep: the master calls fmi3Terminate,
//! restores an FMU state, or resets. [`State::Error`] is where a failure of the model (or a
//! panic) leaves the instance: only diagnostics, FMU-state functions, fmi3Reset and
//! fmi3FreeInstance are allowed there (FMI 3.0 §2.3.1: after fmi3Error, fmi3SetFMUState,
//! fmi3Reset or fmi3FreeInstance). Refused arguments leave the state unchanged.

use crate::InterfaceType;
use crate::access::Phase;
use crate::blob::Machine;
use crate::fmi3::ffi::{fmi3BooleanByte, fmi3Discard, fmi3Error, fmi3OK, fmi3Status, fmi3Warning};
use crate::fmi3::log::Logger;
use crate::version::{Calls, MeCalls, Version};

crate::__states! {
    /// Where an instance is in the Co-Simulation state machine.
    pub enum State {
        /// After fmi3InstantiateCoSimulation (and after fmi3Reset).
        Instantiated,
        /// Between fmi3EnterInitializationMode and fmi3ExitInitializationMode.
        InitializationMode,
        /// Initialized: steps, and values between steps.
        StepMode,
        /// After fmi3Terminate.
        Terminated,
        /// After a failure of the model (or a panic).
        Error,
        /// Model Exchange: after fmi3ExitInitializationMode and fmi3EnterEventMode, an event
        /// iteration (fmi3UpdateDiscreteStates).
        EventMode,
        /// Model Exchange: after fmi3EnterContinuousTimeMode, the importer integrates.
        ContinuousTimeMode,
    }
}

impl State {
    /// Where setters may change which variables (`None`: nothing may be set).
    pub const fn phase(self) -> Option<Phase> {
        match self {
            State::Instantiated => Some(Phase::Instantiated),
            State::InitializationMode => Some(Phase::Initialization),
            State::StepMode | State::EventMode => Some(Phase::Stepping),
            State::ContinuousTimeMode => Some(Phase::ContinuousTime),
            State::Terminated | State::Error => None,
        }
    }
}

impl Machine for State {
    /// `cft-fmi3`: blobs of the FMI 2.0 runtime are refused by magic, and vice versa.
    const MAGIC: [u8; 8] = *b"cft-fmi3";

    fn codes(&self) -> [u8; 2] {
        [self.code(), 0]
    }

    fn from_codes(codes: [u8; 2]) -> Result<State, String> {
        match (State::from_code(codes[0]), codes[1]) {
            (Some(state), 0) => Ok(state),
            (None, _) => Err(format!("{} is not an FMI 3.0 state code", codes[0])),
            (Some(_), flags) => Err(format!("unknown state flags {flags:#04x}")),
        }
    }

    fn interface(&self) -> Option<InterfaceType> {
        match self {
            State::StepMode => Some(InterfaceType::CoSimulation),
            State::EventMode | State::ContinuousTimeMode => Some(InterfaceType::ModelExchange),
            State::Instantiated | State::InitializationMode | State::Terminated | State::Error => {
                None
            }
        }
    }
}

const INSTANTIATED: u32 = State::Instantiated.bit();
const INIT: u32 = State::InitializationMode.bit();
const STEP_MODE: u32 = State::StepMode.bit();
const TERMINATED: u32 = State::Terminated.bit();
const ERROR: u32 = State::Error.bit();
const EVENT: u32 = State::EventMode.bit();
const CONTINUOUS: u32 = State::ContinuousTimeMode.bit();
/// Model Exchange, initialized: an event or between events.
const ME_RUNNING: u32 = EVENT | CONTINUOUS;

/// Every state an instance can be in.
pub const ANY: u32 = INSTANTIATED | INIT | STEP_MODE | TERMINATED | ERROR | ME_RUNNING;
/// Where values can be read: everywhere (in Instantiated only the variables with a start
/// value; which ones is decided per variable).
pub const READABLE: u32 = ANY;
/// Where some variables can be written; which ones is decided per variable.
pub const WRITABLE: u32 = INSTANTIATED | INIT | STEP_MODE | ME_RUNNING;

/// An fmi3 function with an instance argument: its name and the states it is allowed in (the
/// engine is shared: [`crate::machine`]).
pub use crate::machine::Call;

pub const SET_DEBUG_LOGGING: Call = Call { name: "fmi3SetDebugLogging", allowed: ANY };
pub const FREE_INSTANCE: Call = Call { name: "fmi3FreeInstance", allowed: ANY };
pub const ENTER_INITIALIZATION_MODE: Call =
    Call { name: "fmi3EnterInitializationMode", allowed: INSTANTIATED };
pub const EXIT_INITIALIZATION_MODE: Call =
    Call { name: "fmi3ExitInitializationMode", allowed: INIT };
pub const TERMINATE: Call = Call { name: "fmi3Terminate", allowed: STEP_MODE | ME_RUNNING };
pub const RESET: Call = Call { name: "fmi3Reset", allowed: ANY };
pub const DO_STEP: Call = Call { name: "fmi3DoStep", allowed: STEP_MODE };
pub const GET_FMU_STATE: Call = Call { name: "fmi3GetFMUState", allowed: ANY };
pub const SET_FMU_STATE: Call = Call { name: "fmi3SetFMUState", allowed: ANY };
pub const FREE_FMU_STATE: Call = Call { name: "fmi3FreeFMUState", allowed: ANY };
pub const SERIALIZED_FMU_STATE_SIZE: Call =
    Call { name: "fmi3SerializedFMUStateSize", allowed: ANY };
pub const SERIALIZE_FMU_STATE: Call = Call { name: "fmi3SerializeFMUState", allowed: ANY };
pub const DESERIALIZE_FMU_STATE: Call = Call { name: "fmi3DeserializeFMUState", allowed: ANY };

// Model Exchange (FMI 3.0 §3.2, the state machine of figure "Calling sequence of Model
// Exchange C functions"; the masks of the Reference-FMUs' fmi3Functions.c).
pub const ENTER_EVENT_MODE: Call = Call { name: "fmi3EnterEventMode", allowed: CONTINUOUS };
pub const UPDATE_DISCRETE_STATES: Call = Call { name: "fmi3UpdateDiscreteStates", allowed: EVENT };
pub const ENTER_CONTINUOUS_TIME_MODE: Call =
    Call { name: "fmi3EnterContinuousTimeMode", allowed: EVENT };
pub const COMPLETED_INTEGRATOR_STEP: Call =
    Call { name: "fmi3CompletedIntegratorStep", allowed: CONTINUOUS };
pub const SET_TIME: Call = Call { name: "fmi3SetTime", allowed: ME_RUNNING };
pub const SET_CONTINUOUS_STATES: Call =
    Call { name: "fmi3SetContinuousStates", allowed: ME_RUNNING };
pub const GET_CONTINUOUS_STATE_DERIVATIVES: Call = Call {
    name: "fmi3GetContinuousStateDerivatives",
    allowed: INIT | ME_RUNNING | TERMINATED | ERROR,
};
pub const GET_EVENT_INDICATORS: Call =
    Call { name: "fmi3GetEventIndicators", allowed: INIT | ME_RUNNING | TERMINATED | ERROR };
pub const GET_CONTINUOUS_STATES: Call =
    Call { name: "fmi3GetContinuousStates", allowed: INIT | ME_RUNNING | TERMINATED | ERROR };
pub const GET_NOMINALS_OF_CONTINUOUS_STATES: Call = Call {
    name: "fmi3GetNominalsOfContinuousStates",
    allowed: INSTANTIATED | ME_RUNNING | TERMINATED | ERROR,
};
pub const GET_NUMBER_OF_EVENT_INDICATORS: Call =
    Call { name: "fmi3GetNumberOfEventIndicators", allowed: ANY };
pub const GET_NUMBER_OF_CONTINUOUS_STATES: Call =
    Call { name: "fmi3GetNumberOfContinuousStates", allowed: ANY };
/// Directional and adjoint derivatives: wherever the model's equations are evaluated.
const DERIVATIVES: u32 = INIT | STEP_MODE | ME_RUNNING | TERMINATED | ERROR;
pub const GET_DIRECTIONAL_DERIVATIVE: Call =
    Call { name: "fmi3GetDirectionalDerivative", allowed: DERIVATIVES };
pub const GET_ADJOINT_DERIVATIVE: Call =
    Call { name: "fmi3GetAdjointDerivative", allowed: DERIVATIVES };

pub const GET_FLOAT64: Call = getter("fmi3GetFloat64");
pub const GET_INT32: Call = getter("fmi3GetInt32");
pub const GET_BOOLEAN: Call = getter("fmi3GetBoolean");
pub const GET_STRING: Call = getter("fmi3GetString");
pub const SET_FLOAT64: Call = setter("fmi3SetFloat64");
pub const SET_INT32: Call = setter("fmi3SetInt32");
pub const SET_BOOLEAN: Call = setter("fmi3SetBoolean");
pub const SET_STRING: Call = setter("fmi3SetString");

/// FMI 3.0, as the shared runtime sees it ([`Version`]).
#[derive(Clone, Copy, Debug)]
pub struct Fmi3;

impl Version for Fmi3 {
    type Status = fmi3Status;
    type State = State;
    type Machine = State;
    type Deliver = Logger;
    type Flag = fmi3BooleanByte;

    const OK: fmi3Status = fmi3OK;
    const WARNING: fmi3Status = fmi3Warning;
    const DISCARD: fmi3Status = fmi3Discard;
    const ERROR: fmi3Status = fmi3Error;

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
    const INSTANTIATED: State = State::Instantiated;
    const STEPPING: State = State::StepMode;
    const ME_CALLS: MeCalls = MeCalls {
        enter_event_mode: ENTER_EVENT_MODE,
        update_discrete_states: UPDATE_DISCRETE_STATES,
        enter_continuous_time_mode: ENTER_CONTINUOUS_TIME_MODE,
        completed_integrator_step: COMPLETED_INTEGRATOR_STEP,
        set_time: SET_TIME,
        set_continuous_states: SET_CONTINUOUS_STATES,
        get_derivatives: GET_CONTINUOUS_STATE_DERIVATIVES,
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

    const FMU_STATE: &'static str = "FMUState";
    const ARRAYS: [&'static str; 2] = ["valueReferences", "values"];
    const NOT_A_BOOLEAN: &'static str = "is not an fmi3Boolean (false = 0 or true = 1)";

    #[inline]
    fn state(machine: &State) -> State {
        *machine
    }
    fn set_state(machine: &mut State, state: State) {
        *machine = state;
    }
}

/// A getter of a type (`fmi3GetFloat64`, …): readable states.
pub const fn getter(name: &'static str) -> Call {
    Call { name, allowed: READABLE }
}

/// A setter of a type (`fmi3SetFloat64`, …): writable states.
pub const fn setter(name: &'static str) -> Call {
    Call { name, allowed: WRITABLE }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn state_bits_are_distinct_and_codes_round_trip_through_the_blob_machine() {
        let mut seen = 0;
        for s in State::ALL {
            assert_eq!(seen & s.bit(), 0, "{s:?}");
            seen |= s.bit();
            assert_eq!(State::from_code(s.code()), Some(s));
            assert_eq!(State::from_codes(s.codes()), Ok(s));
        }
        assert_eq!(seen, ANY);
        assert!(State::from_codes([0, 0]).is_err());
        assert!(State::from_codes([State::ALL.len() as u8 + 1, 0]).is_err());
        assert!(State::from_codes([State::StepMode.code(), 1]).is_err());
    }

    #[test]
    fn do_step_is_allowed_only_in_step_mode_and_terminate_where_a_run_is_going_on() {
        for s in State::ALL {
            assert_eq!(DO_STEP.allows(s), s == State::StepMode, "{s:?}");
            let running =
                matches!(s, State::StepMode | State::EventMode | State::ContinuousTimeMode);
            assert_eq!(TERMINATE.allows(s), running, "{s:?}");
        }
    }

    #[test]
    fn initialization_is_entered_from_instantiated_and_left_from_initialization_mode() {
        for s in State::ALL {
            assert_eq!(ENTER_INITIALIZATION_MODE.allows(s), s == State::Instantiated, "{s:?}");
            assert_eq!(EXIT_INITIALIZATION_MODE.allows(s), s == State::InitializationMode);
        }
    }

    #[test]
    fn error_state_allows_only_diagnostics_reset_and_the_fmu_state_functions() {
        let allowed = [
            SET_DEBUG_LOGGING,
            RESET,
            getter("fmi3GetFloat64"),
            GET_FMU_STATE,
            SET_FMU_STATE,
            FREE_FMU_STATE,
            SERIALIZED_FMU_STATE_SIZE,
            SERIALIZE_FMU_STATE,
            DESERIALIZE_FMU_STATE,
        ];
        let refused = [
            ENTER_INITIALIZATION_MODE,
            EXIT_INITIALIZATION_MODE,
            TERMINATE,
            DO_STEP,
            setter("fmi3SetFloat64"),
        ];
        assert!(allowed.iter().all(|c| c.allows(State::Error)));
        assert!(refused.iter().all(|c| !c.allows(State::Error)));
    }

    #[test]
    fn setters_work_where_a_phase_exists_and_nowhere_else() {
        for s in State::ALL {
            assert_eq!(setter("x").allows(s), s.phase().is_some(), "{s:?}");
        }
        assert_eq!(State::StepMode.phase(), Some(Phase::Stepping));
    }
}
