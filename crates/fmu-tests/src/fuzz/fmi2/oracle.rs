//! The oracle's model of an FMU: where an instance is in the FMI 2.0 Co-Simulation state
//! machine, which function may be called where (§4.2.4, encoded here independently of the
//! runtime), what the master believes about an instance's run (time, stop time, last step),
//! what a call must return, and how a broken expectation and a run's counts are reported.

use crate::fmi2::types::*;

use crate::blob;
use crate::fmi2::Fmi2;
use crate::fuzz::rules::same_times;
use crate::md::{SetPhase, Variable};

pub use crate::fuzz::rules::{
    experiment_is_valid, point_tolerance, step_is_valid, times_are_valid, tolerance_is_taken, ulp,
};
pub(crate) use crate::fuzz::{Belief, Expect, Function, OK_ONLY, Violation};

/// Where an instance is in the Co-Simulation state machine (FMI 2.0 §4.2.4), as the master
/// believes it to be. (*stepInProgress* and *stepCanceled* do not occur: the slave never
/// returns fmi2Pending.)
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    Instantiated,
    InitializationMode,
    StepComplete,
    StepFailed,
    Terminated,
    Error,
    Fatal,
}

impl Phase {
    /// The phase as far as setting values goes (`None`: no variable may be set).
    pub fn set_phase(self) -> Option<SetPhase> {
        match self {
            Phase::Instantiated => Some(SetPhase::Instantiated),
            Phase::InitializationMode => Some(SetPhase::InitializationMode),
            Phase::StepComplete => Some(SetPhase::StepMode),
            _ => None,
        }
    }

    /// May a setter set `var` in this phase?
    pub fn may_set(self, var: &Variable<Fmi2>) -> bool {
        self.set_phase().is_some_and(|p| var.settable_in(p))
    }

    /// The state codes of the serialized-state format (1 Instantiated … 6 Error).
    pub fn from_code(code: u8) -> Option<Phase> {
        Some(match code {
            1 => Phase::Instantiated,
            2 => Phase::InitializationMode,
            3 => Phase::StepComplete,
            4 => Phase::StepFailed,
            5 => Phase::Terminated,
            6 => Phase::Error,
            _ => return None,
        })
    }
}

/// May `f` be called where `run` is? The Co-Simulation state table of FMI 2.0 §4.2.4.
pub fn allowed(f: Function, run: &Run) -> bool {
    use Phase::*;
    let p = run.phase;
    match f {
        Function::SetDebugLogging | Function::Reset | Function::FmuState => p != Fatal,
        Function::SetupExperiment | Function::EnterInitializationMode => p == Instantiated,
        Function::ExitInitializationMode => p == InitializationMode,
        Function::Terminate => matches!(p, StepComplete | StepFailed),
        Function::Get | Function::GetDirectionalDerivative => {
            matches!(p, InitializationMode | StepComplete | StepFailed | Terminated | Error)
        }
        Function::Set | Function::SetRealInputDerivatives => {
            matches!(p, Instantiated | InitializationMode | StepComplete)
        }
        Function::GetRealOutputDerivatives => {
            matches!(p, StepComplete | StepFailed | Terminated | Error)
        }
        Function::DoStep => p == StepComplete,
        Function::CancelStep => false,
        Function::GetStatus => matches!(p, StepComplete | StepFailed | Terminated),
        // FMI 3.0's group.
        Function::NotProvided => false,
    }
}

/// May a restored state hold these runtime fields? A valid experiment, and a finite
/// instance time neither before startTime nor after stopTime (each up to
/// `point_tolerance`). The model's own checks come on top.
pub fn saved_is_valid(s: &blob::Saved) -> bool {
    crate::fuzz::rules::times_are_valid(s.time, s.start, s.stop, s.tolerance)
}

/// Is `b` an fmi2Boolean (fmi2False = 0 or fmi2True = 1)? Anything else is refused.
pub fn is_boolean(b: fmi2Boolean) -> bool {
    b == fmi2False || b == fmi2True
}

/// What the master believes about the runtime state of an instance (or of a saved state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run {
    pub phase: Phase,
    /// The instance time: start time, then the end of the last accepted step.
    pub time: f64,
    pub start: f64,
    pub stop: Option<f64>,
    /// What fmi2GetStatus(fmi2DoStepStatus) reports: fmi2OK or fmi2Discard.
    pub last_step: fmi2Status,
    /// Whether the last refused step was terminal (fmi2Terminated answers true without
    /// fmi2Terminate); `None` after a discard, whose kind only the model knows.
    pub terminal: Option<bool>,
}

impl Run {
    pub(super) fn from_saved(s: &blob::Saved) -> Run {
        Run {
            phase: s.phase,
            time: s.time,
            start: s.start,
            stop: s.stop,
            last_step: s.last_step,
            terminal: Some(s.terminal),
        }
    }
}

impl Belief for Run {
    fn fresh(start: f64) -> Run {
        Run {
            phase: Phase::Instantiated,
            time: start,
            start,
            stop: None,
            last_step: fmi2OK,
            terminal: Some(false),
        }
    }

    /// A terminal flag that only the model knows (`None`) matches either.
    fn matches(&self, b: &Run) -> bool {
        self.phase == b.phase
            && same_times((self.time, self.start, self.stop), (b.time, b.start, b.stop))
            && self.last_step == b.last_step
            && self.terminal.zip(b.terminal).is_none_or(|(x, y)| x == y)
    }
}

pub(super) const ANY_OUTCOME: &[fmi2Status] =
    &[fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal];
pub(crate) const NO_DISCARD: &[fmi2Status] = &[fmi2OK, fmi2Warning, fmi2Error, fmi2Fatal];
/// A status kind a status function does not provide: fmi2Discard (FMI 2.0 §4.2.3), the same
/// from every status function (also fmi2PendingStatus, since nothing is ever pending).
pub(super) const NOT_PROVIDED: &[fmi2Status] = &[fmi2Discard];
