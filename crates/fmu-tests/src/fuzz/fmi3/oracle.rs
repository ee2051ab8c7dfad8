//! The oracle's model of an FMI 3.0 FMU: where an instance is in the FMI 3.0 Co-Simulation
//! state machine, which function may be called where (encoded here from the standard,
//! independently of the runtime's masks), what the master believes about an instance's run
//! (time, stop time, a terminal refusal), what a call must return, and how a broken
//! expectation and a run's counts are reported.
//!
//! The time rule, the experiment rule and the rule for a restored state's times are the
//! FMI 2.0 oracle's ([`crate::fuzz::step_is_valid`], [`crate::fuzz::experiment_is_valid`],
//! [`crate::fuzz::times_are_valid`]): both runtimes share them, and so does this master.

use crate::blob;
use crate::fmi3::types::*;
use crate::fuzz::rules::same_times;
use crate::md::SetPhase;

pub(crate) use crate::fuzz::{Belief, Expect, Function, OK_ONLY, Violation};

/// Scalar `fmi3Boolean` arguments other than 0 and 1 (`visible`, `loggingOn`,
/// `eventModeUsed`, `earlyReturnAllowed`, `toleranceDefined`, `stopTimeDefined`,
/// `noSetFMUStatePriorToCurrentPoint`, fmi3SetDebugLogging's `loggingOn`): sent, and
/// expected to be refused with fmi3Error and a message naming the argument, only when this
/// is on. Off, the master sends 0 and 1 only (an FMU that reads such an argument as a Rust
/// `bool` has undefined behaviour for other bytes). Arrays of booleans (fmi3SetBoolean) are
/// always hostile.
pub const STRICT_SCALAR_BOOLEANS: bool = true;

/// Where an instance is in the Co-Simulation state machine (FMI 3.0 §4.3 with the common
/// states of §2.3), as the master believes it to be. The FMU has no event mode, no
/// configuration mode and no intermediate update (its modelDescription says so), so those
/// states are never entered; *Error* is where fmi3Error of the model leaves it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum State {
    Instantiated,
    InitializationMode,
    StepMode,
    Terminated,
    Error,
}

impl State {
    /// The state codes of the FMI 3.0 serialized-state format (1 Instantiated … 5 Error).
    pub fn from_code(code: u8) -> Option<State> {
        Some(match code {
            1 => State::Instantiated,
            2 => State::InitializationMode,
            3 => State::StepMode,
            4 => State::Terminated,
            5 => State::Error,
            _ => return None,
        })
    }

    /// Where setters may be called, and which variables they may set there.
    pub fn set_phase(self) -> Option<SetPhase> {
        match self {
            State::Instantiated => Some(SetPhase::Instantiated),
            State::InitializationMode => Some(SetPhase::InitializationMode),
            State::StepMode => Some(SetPhase::StepMode),
            State::Terminated | State::Error => None,
        }
    }
}

/// May `f` be called where `run` is? The Co-Simulation state machine of FMI 3.0 without event
/// mode: fmi3EnterInitializationMode from Instantiated, fmi3ExitInitializationMode from
/// Initialization Mode (into Step Mode), fmi3DoStep and fmi3Terminate in Step Mode, getters
/// of every variable from Initialization Mode on (also Terminated; in Instantiated those of
/// variables with a start value, [`readable`]), setters before Terminated (which
/// variables: [`crate::md::Variable::settable_in`]), the FMU-state functions, fmi3Reset
/// and fmi3SetDebugLogging everywhere. In *Error* the standard allows fmi3SetFMUState,
/// fmi3Reset and fmi3FreeInstance; this runtime also documents getters, the other
/// FMU-state functions and fmi3SetDebugLogging there (for diagnosis), and refuses
/// everything else.
pub fn allowed(f: Function, run: &Run) -> bool {
    use State::*;
    let s = run.state;
    match f {
        Function::SetDebugLogging | Function::Reset | Function::FmuState => true,
        Function::EnterInitializationMode => s == Instantiated,
        Function::ExitInitializationMode => s == InitializationMode,
        Function::Terminate | Function::DoStep => s == StepMode,
        Function::Get => matches!(s, InitializationMode | StepMode | Terminated | Error),
        Function::Set => matches!(s, Instantiated | InitializationMode | StepMode),
        // What the FMU does not provide, and the functions of FMI 2.0 only (its derivative
        // functions are FMI 3.0's too, and among those not provided).
        Function::NotProvided
        | Function::SetupExperiment
        | Function::GetDirectionalDerivative
        | Function::SetRealInputDerivatives
        | Function::GetRealOutputDerivatives
        | Function::CancelStep
        | Function::GetStatus => false,
    }
}

/// May a getter of these variables be called where `run` is? Where [`allowed`] allows getters,
/// always; in Instantiated too if every variable named has a start value
/// (`all_have_start`; `time` has none), since FMI 3.0 lists getting start values there.
pub fn readable(run: &Run, all_have_start: bool) -> bool {
    allowed(Function::Get, run) || (run.state == State::Instantiated && all_have_start)
}

/// Is `b` an fmi3Boolean (false = 0 or true = 1)?
pub fn is_bool(b: Bool) -> bool {
    b <= 1
}

/// What the master believes about the runtime state of an instance (or of a saved state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run {
    pub state: State,
    /// The instance time: start time, then the end of the last accepted step.
    pub time: f64,
    pub start: f64,
    pub stop: Option<f64>,
    /// The last refused step set terminateSimulation: no fmi3DoStep until fmi3Terminate,
    /// fmi3SetFMUState of a state taken before, or fmi3Reset.
    pub terminal: bool,
}

impl Run {
    pub(super) fn from_header(h: &blob::Header) -> Option<Run> {
        Some(Run {
            state: State::from_code(h.codes[0])?,
            time: h.time,
            start: h.start,
            stop: h.stop,
            terminal: h.terminal,
        })
    }
}

impl Belief for Run {
    fn fresh(start: f64) -> Run {
        Run { state: State::Instantiated, time: start, start, stop: None, terminal: false }
    }

    fn matches(&self, b: &Run) -> bool {
        self.state == b.state
            && same_times((self.time, self.start, self.stop), (b.time, b.start, b.stop))
            && self.terminal == b.terminal
    }
}

pub(super) const ANY_OUTCOME: &[fmi3Status] = &[fmi3OK, fmi3Warning, fmi3Discard, fmi3Error];
pub(crate) const NO_DISCARD: &[fmi3Status] = &[fmi3OK, fmi3Warning, fmi3Error];
