//! The oracle's model of an FMI 3.0 FMU: where an instance is in the FMI 3.0 Co-Simulation
//! state machine, which function may be called where (encoded here from the standard,
//! independently of the runtime's masks), what the master believes about an instance's run
//! (time, stop time, a terminal refusal), what a call must return, and how a broken
//! expectation and a run's counts are reported.
//!
//! The time rule, the experiment rule and the rule for a restored state's times are the
//! FMI 2.0 oracle's ([`crate::fuzz::step_is_valid`], [`crate::fuzz::experiment_is_valid`],
//! [`crate::fuzz::times_are_valid`]): both runtimes share them, and so does this master.

use std::fmt;

use crate::blob;
use crate::fmu3::types::*;
use crate::instance::Record;
use crate::md3::SetPhase;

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
pub enum State3 {
    Instantiated,
    InitializationMode,
    StepMode,
    Terminated,
    Error,
}

impl State3 {
    /// The state codes of the FMI 3.0 serialized-state format (1 Instantiated … 5 Error).
    pub fn from_code(code: u8) -> Option<State3> {
        Some(match code {
            1 => State3::Instantiated,
            2 => State3::InitializationMode,
            3 => State3::StepMode,
            4 => State3::Terminated,
            5 => State3::Error,
            _ => return None,
        })
    }

    /// Where setters may be called, and which variables they may set there.
    pub fn set_phase(self) -> Option<SetPhase> {
        match self {
            State3::Instantiated => Some(SetPhase::Instantiated),
            State3::InitializationMode => Some(SetPhase::InitializationMode),
            State3::StepMode => Some(SetPhase::StepMode),
            State3::Terminated | State3::Error => None,
        }
    }
}

/// The groups of fmi3 functions that share a row of the state table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function3 {
    SetDebugLogging,
    Reset,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Get,
    Set,
    FmuState,
    DoStep,
    /// Every function of what the FMU does not provide (Model Exchange, Scheduled
    /// Execution, event mode, clocks, configuration mode, derivatives, dependencies,
    /// fmi3EnterStepMode).
    NotProvided,
}

/// May `f` be called in `s`? The Co-Simulation state machine of FMI 3.0 without event
/// mode: fmi3EnterInitializationMode from Instantiated, fmi3ExitInitializationMode from
/// Initialization Mode (into Step Mode), fmi3DoStep and fmi3Terminate in Step Mode, getters
/// of every variable from Initialization Mode on (also Terminated; in Instantiated those of
/// variables with a start value, [`readable3`]), setters before Terminated (which
/// variables: [`crate::md3::Variable3::settable_in`]), the FMU-state functions, fmi3Reset
/// and fmi3SetDebugLogging everywhere. In *Error* the standard allows fmi3SetFMUState,
/// fmi3Reset and fmi3FreeInstance; this runtime also documents getters, the other
/// FMU-state functions and fmi3SetDebugLogging there (for diagnosis), and refuses
/// everything else.
pub fn allowed3(f: Function3, s: State3) -> bool {
    use State3::*;
    match f {
        Function3::SetDebugLogging | Function3::Reset | Function3::FmuState => true,
        Function3::EnterInitializationMode => s == Instantiated,
        Function3::ExitInitializationMode => s == InitializationMode,
        Function3::Terminate | Function3::DoStep => s == StepMode,
        Function3::Get => matches!(s, InitializationMode | StepMode | Terminated | Error),
        Function3::Set => matches!(s, Instantiated | InitializationMode | StepMode),
        Function3::NotProvided => false,
    }
}

/// May a getter of these variables be called in `s`? Where [`allowed3`] allows getters,
/// always; in Instantiated too if every variable named has a start value
/// (`all_have_start`; `time` has none), since FMI 3.0 lists getting start values there.
pub fn readable3(s: State3, all_have_start: bool) -> bool {
    allowed3(Function3::Get, s) || (s == State3::Instantiated && all_have_start)
}

/// Is `b` an fmi3Boolean (false = 0 or true = 1)?
pub fn is_bool(b: Bool) -> bool {
    b <= 1
}

/// What the master believes about the runtime state of an instance (or of a saved state).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Run3 {
    pub state: State3,
    /// The instance time: start time, then the end of the last accepted step.
    pub time: f64,
    pub start: f64,
    pub stop: Option<f64>,
    /// The last refused step set terminateSimulation: no fmi3DoStep until fmi3Terminate,
    /// fmi3SetFMUState of a state taken before, or fmi3Reset.
    pub terminal: bool,
}

impl Run3 {
    pub(super) fn fresh(start: f64) -> Run3 {
        Run3 { state: State3::Instantiated, time: start, start, stop: None, terminal: false }
    }

    pub(super) fn from_header(h: &blob::Header) -> Option<Run3> {
        Some(Run3 {
            state: State3::from_code(h.codes[0])?,
            time: h.time,
            start: h.start,
            stop: h.stop,
            terminal: h.terminal,
        })
    }
}

/// Two runs are the same state (times compared bit for bit).
pub(super) fn runs_match(a: &Run3, b: &Run3) -> bool {
    a.state == b.state
        && a.time.to_bits() == b.time.to_bits()
        && a.start.to_bits() == b.start.to_bits()
        && a.stop.map(f64::to_bits) == b.stop.map(f64::to_bits)
        && a.terminal == b.terminal
}

/// A broken expectation, with what led to it.
#[derive(Debug)]
pub struct Violation3 {
    pub what: String,
    /// The last calls of the sequence, oldest first.
    pub trace: Vec<String>,
    /// What the instance logged during the offending call.
    pub log: Vec<Record>,
}

impl fmt::Display for Violation3 {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}", self.what)?;
        writeln!(f, "last calls (oldest first):")?;
        for t in &self.trace {
            writeln!(f, "  {t}")?;
        }
        writeln!(f, "logged during the offending call:")?;
        for r in &self.log {
            writeln!(f, "  [{} {}] {}", status_name(r.status), r.category, r.message)?;
        }
        Ok(())
    }
}

/// Counts of what a fuzz run did, to show that it reached deep states.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stats3 {
    pub sequences: u64,
    pub calls: u64,
    /// Returned statuses, indexed by fmi3Status (OK … Fatal).
    pub statuses: [u64; 5],
    /// Calls the oracle predicted to be refused (all returned fmi3Error).
    pub refused: u64,
    pub steps_ok: u64,
    /// fmi3Discard with terminateSimulation = false (a smaller step may succeed).
    pub steps_discarded: u64,
    /// fmi3Discard with terminateSimulation = true.
    pub steps_terminal: u64,
    /// Model errors: fmi3Error from a call with valid arguments.
    pub model_errors: u64,
    pub deserialized: u64,
    pub forged_accepted: u64,
    pub instantiations: u64,
    pub recoveries: u64,
}

impl Stats3 {
    pub fn add(&mut self, o: &Stats3) {
        self.sequences += o.sequences;
        self.calls += o.calls;
        for (a, b) in self.statuses.iter_mut().zip(o.statuses) {
            *a += b;
        }
        self.refused += o.refused;
        self.steps_ok += o.steps_ok;
        self.steps_discarded += o.steps_discarded;
        self.steps_terminal += o.steps_terminal;
        self.model_errors += o.model_errors;
        self.deserialized += o.deserialized;
        self.forged_accepted += o.forged_accepted;
        self.instantiations += o.instantiations;
        self.recoveries += o.recoveries;
    }
}

/// What a call must do.
#[derive(Clone, Copy, Debug)]
pub(super) enum Expect {
    /// Refused: fmi3Error, nothing changes.
    Refused,
    /// Carried out: one of these statuses.
    Done(&'static [fmi3Status]),
    /// A setter with valid arguments: carried out (fmi3OK, fmi3Warning), or refused by the
    /// model with fmi3Error, which then changes no value. Never fmi3Discard.
    SetOrRefused,
}

pub(super) const ANY_OUTCOME: &[fmi3Status] = &[fmi3OK, fmi3Warning, fmi3Discard, fmi3Error];
pub(super) const OK_ONLY: &[fmi3Status] = &[fmi3OK];
pub(super) const NO_DISCARD: &[fmi3Status] = &[fmi3OK, fmi3Warning, fmi3Error];
pub(super) const ACCEPT_OR_REFUSE: &[fmi3Status] = &[fmi3OK, fmi3Error];

pub(super) fn severity(s: fmi3Status) -> u32 {
    if s <= fmi3Fatal { s } else { u32::MAX }
}

pub(super) fn names(statuses: &[fmi3Status]) -> Vec<String> {
    statuses.iter().map(|&s| status_name(s)).collect()
}
