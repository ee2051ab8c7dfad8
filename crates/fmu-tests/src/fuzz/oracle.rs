//! The oracle's model of an FMU: where an instance is in the FMI 2.0 Co-Simulation state
//! machine, which function may be called where (§4.2.4, encoded here independently of the
//! runtime), what the master believes about an instance's run (time, stop time, last step),
//! what a call must return, and how a broken expectation and a run's counts are reported.

use std::fmt;

use fmi_runtime::fmi2::ffi::*;

use crate::blob;
use crate::instance::Record;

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

/// The groups of fmi2 functions that share a row of the state table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    Reset,
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Get,
    Set,
    FmuState,
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    DoStep,
    CancelStep,
    GetStatus,
}

/// May `f` be called in `p`? The Co-Simulation state table of FMI 2.0 §4.2.4.
pub fn allowed(f: Function, p: Phase) -> bool {
    use Phase::*;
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
    }
}

/// The spacing of doubles at `x`: from `|x|` to the next larger double (at the largest
/// double, to the next smaller one); NaN for a non-finite `x`.
pub fn ulp(x: f64) -> f64 {
    let a = x.abs();
    if !a.is_finite() {
        f64::NAN
    } else if a == f64::MAX {
        a - a.next_down()
    } else {
        a.next_up() - a
    }
}

/// How far a communication point may be from a reference time `x` (the instance time, or
/// stopTime) and still be `x`: `max(1e-9 s, 4·ulp(x))`. It does not grow with `|x|` beyond
/// a few ulps, so no step is ever skipped or repeated unseen.
pub fn point_tolerance(x: f64) -> f64 {
    1e-9_f64.max(4.0 * ulp(x))
}

/// Is fmi2DoStep(t, h) a valid step for an instance at time `now` with stopTime `stop`?
/// The time rule the runtime documents (`fmi_runtime::time`), written out independently:
/// finite t; finite, positive h; a finite end t + h; h at least two ulps of t (else t + h
/// is t, or t plus one ulp); |t − now| within `point_tolerance(now)` and within half a
/// step; the end not past stopTime (up to `point_tolerance(stop)`).
pub fn step_is_valid(now: f64, stop: Option<f64>, t: f64, h: f64) -> bool {
    let end = t + h;
    t.is_finite()
        && h.is_finite()
        && h > 0.0
        && end.is_finite()
        && h >= 2.0 * ulp(t)
        && (t - now).abs() <= point_tolerance(now).min(0.5 * h)
        && stop.is_none_or(|stop| end <= stop + point_tolerance(stop))
}

/// Are these the settings of a valid experiment? A finite startTime, a finite stopTime not
/// before it, a finite positive tolerance (fmi2SetupExperiment, and a restored state).
pub fn experiment_is_valid(start: f64, stop: Option<f64>, tolerance: Option<f64>) -> bool {
    start.is_finite()
        && stop.is_none_or(|s| s.is_finite() && s >= start)
        && tolerance.is_none_or(|t| t.is_finite() && t > 0.0)
}

/// Does the FMU take `tolerance` as the experiment's? The tolerance replaces the parameter
/// `rel_tol` where the FMU declares one (the plant's integrator), so it must lie in that
/// parameter's declared `[min, max]` (`rel_tol`, from the modelDescription); an FMU without
/// it takes every tolerance [`experiment_is_valid`] takes.
pub fn tolerance_is_taken(
    rel_tol: Option<(Option<f64>, Option<f64>)>,
    tolerance: Option<f64>,
) -> bool {
    match (rel_tol, tolerance) {
        (Some((min, max)), Some(t)) => min.is_none_or(|m| t >= m) && max.is_none_or(|m| t <= m),
        _ => true,
    }
}

/// May a restored state hold these runtime fields? A valid experiment, and a finite
/// instance time neither before startTime nor after stopTime (each up to
/// `point_tolerance`). The model's own checks come on top.
pub fn saved_is_valid(s: &blob::Saved) -> bool {
    times_are_valid(s.time, s.start, s.stop, s.tolerance)
}

/// The rule of [`saved_is_valid`] on the fields themselves (shared by both FMI versions,
/// whose runtimes restore states through the same path).
pub fn times_are_valid(time: f64, start: f64, stop: Option<f64>, tolerance: Option<f64>) -> bool {
    experiment_is_valid(start, stop, tolerance)
        && time.is_finite()
        && time >= start - point_tolerance(start)
        && stop.is_none_or(|stop| time <= stop + point_tolerance(stop))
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
    pub(super) fn fresh(start: f64) -> Run {
        Run {
            phase: Phase::Instantiated,
            time: start,
            start,
            stop: None,
            last_step: fmi2OK,
            terminal: Some(false),
        }
    }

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

/// A broken expectation, with what led to it.
#[derive(Debug)]
pub struct Violation {
    pub what: String,
    /// The last calls of the sequence, oldest first.
    pub trace: Vec<String>,
    /// What the instance logged during the offending call.
    pub log: Vec<Record>,
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        writeln!(f, "{}", self.what)?;
        writeln!(f, "last calls (oldest first):")?;
        for t in &self.trace {
            writeln!(f, "  {t}")?;
        }
        writeln!(f, "logged during the offending call:")?;
        for r in &self.log {
            writeln!(
                f,
                "  [{} {} {}] {}",
                r.instance,
                status_name(r.status),
                r.category,
                r.message
            )?;
        }
        Ok(())
    }
}

/// Counts of what a fuzz run did, to show that it reached deep states.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stats {
    pub sequences: u64,
    pub calls: u64,
    /// Returned statuses, indexed by fmi2Status (OK … Pending).
    pub statuses: [u64; 6],
    /// Calls the oracle predicted to be refused (all returned fmi2Error).
    pub refused: u64,
    pub steps_ok: u64,
    pub steps_discarded: u64,
    /// Model errors: fmi2Error from a call with valid arguments.
    pub model_errors: u64,
    pub deserialized: u64,
    pub forged_accepted: u64,
    pub instantiations: u64,
    pub recoveries: u64,
}

impl Stats {
    pub fn add(&mut self, o: &Stats) {
        self.sequences += o.sequences;
        self.calls += o.calls;
        for (a, b) in self.statuses.iter_mut().zip(o.statuses) {
            *a += b;
        }
        self.refused += o.refused;
        self.steps_ok += o.steps_ok;
        self.steps_discarded += o.steps_discarded;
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
    /// Refused: fmi2Error, nothing changes.
    Refused,
    /// Carried out: one of these statuses.
    Done(&'static [fmi2Status]),
    /// A setter with valid arguments: carried out (fmi2OK, fmi2Warning), or refused by the
    /// model with fmi2Error, which then changes nothing (values and state as they were: the
    /// runtime puts back what the call stored). Never fmi2Discard.
    SetOrRefused,
}

pub(super) const ANY_OUTCOME: &[fmi2Status] =
    &[fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal];
pub(super) const OK_ONLY: &[fmi2Status] = &[fmi2OK];
pub(super) const NO_DISCARD: &[fmi2Status] = &[fmi2OK, fmi2Warning, fmi2Error, fmi2Fatal];
pub(super) const ACCEPT_OR_REFUSE: &[fmi2Status] = &[fmi2OK, fmi2Error];
/// A status kind a status function does not provide: fmi2Discard (FMI 2.0 §4.2.3), the same
/// from every status function (also fmi2PendingStatus, since nothing is ever pending).
pub(super) const NOT_PROVIDED: &[fmi2Status] = &[fmi2Discard];

pub(super) fn severity(s: fmi2Status) -> u32 {
    // fmi2Status is ordered by severity up to fmi2Fatal; fmi2Pending is not a severity.
    if s <= fmi2Fatal { s } else { u32::MAX }
}

/// Two runs are the same state (times compared bit for bit).
pub(super) fn runs_match(a: &Run, b: &Run) -> bool {
    a.phase == b.phase
        && a.time.to_bits() == b.time.to_bits()
        && a.start.to_bits() == b.start.to_bits()
        && a.stop.map(f64::to_bits) == b.stop.map(f64::to_bits)
        && a.last_step == b.last_step
        && match (a.terminal, b.terminal) {
            (Some(x), Some(y)) => x == y,
            _ => true,
        }
}

pub(super) fn names(statuses: &[fmi2Status]) -> Vec<&'static str> {
    statuses.iter().map(|&s| status_name(s)).collect()
}
