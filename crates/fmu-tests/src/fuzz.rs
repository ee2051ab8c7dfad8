//! A hostile FMI master: random call sequences against a loaded FMU, checked call by call
//! against a model of what the FMI 2.0 standard (and the runtime's documented choices)
//! allow.
//!
//! Every decision is drawn from a [`Source`]: a seeded PRNG in CI, the input bytes under
//! libFuzzer. A sequence works on two instance slots (so that states and pointers of one
//! instance can be handed to the other) and mixes a well-behaved master's progress
//! (instantiate, set up, initialize, step, roll back) with hostile calls: value references
//! in and out of range, NULL arrays with a non-zero count, NULL out-pointers and NULL
//! components, NaN, ±Inf, huge, tiny and negative values, negative, zero, subnormal and
//! huge step sizes, communication points that do not match, every function in every state,
//! foreign, stale and made-up FMU-state pointers, and serialized states with flipped bits,
//! truncations, appended bytes, and forged contents behind a recomputed checksum.
//!
//! # What is checked after every call (the oracle)
//!
//! 1. The call returns (no crash) and the sequence is bounded: at most a fixed number of
//!    calls, and settings that bound a step's work (`Case::work_caps`, e.g. the plant's
//!    `max_substeps`) are capped.
//! 2. The status is one of fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, and a
//!    call the master must expect to be refused — not allowed in the current state (the
//!    Co-Simulation state table of FMI 2.0 §4.2.4, encoded here independently in
//!    [`allowed`]), or with arguments that are invalid (NULL, unknown value reference, a
//!    variable not settable now, a non-finite or out-of-[min, max] value, a mismatching
//!    communication point, a non-positive step, a state that is not the instance's own, a
//!    corrupted blob, …) — returns fmi2Error and leaves the instance as it was.
//! 3. Logging: every non-OK status comes with at least one logged line of that status for
//!    that instance (fmi2Error and fmi2Fatal always; fmi2Warning and fmi2Discard when the
//!    master has their category `logStatusWarning`/`logStatusDiscard` switched on, which
//!    this runtime does by default for warnings, and for everything with loggingOn), no
//!    line is more severe than the status returned, and every line carries the instance's
//!    name and a category of the modelDescription.
//! 4. Every Real read with fmi2OK/fmi2Warning is finite (also fmi2LastSuccessfulTime),
//!    checked on every Real after every call that may change values; Booleans are 0 or 1.
//!    A runtime that refuses to show a non-finite value (fmi2Error from a valid
//!    fmi2GetReal, instance to Error) is right to, but the model then computed a
//!    non-finite value: that is a violation too.
//! 5. Time keeping and FMU states are tracked: fmi2LastSuccessfulTime is exactly the end of
//!    the last accepted step, a refused step (fmi2Discard) leaves every value bit for bit as
//!    it was, fmi2SetFMUstate and an accepted fmi2DeSerializeFMUstate restore the state
//!    machine state stored in the blob, and an error of the model puts the instance into
//!    the Error state, after which the calls that state does not allow are refused
//!    ("reports Error consistently").
//! 6. At the end of a sequence every live instance must recover: fmi2Reset, a fresh
//!    initialization and three steps succeed with finite outputs; then it is freed (once).
//!
//! Everything above is enforced without exception. The two bugs found this way (extreme
//! parameter values that overflowed derived values, forged FMU states with NaN model bytes)
//! are fixed; `crates/fmu-tests/tests/known_bugs.rs` keeps their tests as regression tests.

// The fmi2 enumerators keep their C names, also in patterns.
#![allow(non_upper_case_globals)]

use std::ffi::CString;
use std::fmt;
use std::ptr::{null, null_mut};

use fmi2_slave::ffi::*;

use crate::blob;
use crate::cases::Case;
use crate::fmu::Fmu;
use crate::instance::{Instance, LogBook, Record, callbacks};
use crate::md::{BaseType, Variable};
use crate::source::{Bytes, Prng, Source};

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

/// The tolerance of the runtime for communication points (documented in
/// `fmi2_slave::instance`): `1e-9·max(1, |t|)`.
pub fn time_tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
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

    fn from_saved(s: &blob::Saved) -> Run {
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
enum Expect {
    /// Refused: fmi2Error, nothing changes.
    Refused,
    /// Carried out: one of these statuses.
    Done(&'static [fmi2Status]),
}

const ANY_OUTCOME: &[fmi2Status] = &[fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal];
const OK_ONLY: &[fmi2Status] = &[fmi2OK];
const NO_DISCARD: &[fmi2Status] = &[fmi2OK, fmi2Warning, fmi2Error, fmi2Fatal];
const ACCEPT_OR_REFUSE: &[fmi2Status] = &[fmi2OK, fmi2Error];
const NOT_PROVIDED: &[fmi2Status] = &[fmi2Discard, fmi2Error];

fn severity(s: fmi2Status) -> u32 {
    // fmi2Status is ordered by severity up to fmi2Fatal; fmi2Pending is not a severity.
    if s <= fmi2Fatal { s } else { u32::MAX }
}

/// Values a hostile master likes.
const NASTY: [f64; 20] = [
    0.0,
    -0.0,
    1.0,
    -1.0,
    0.5,
    2.0,
    1e3,
    -1e3,
    1e6,
    1e300,
    -1e300,
    1e-300,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    5e-324,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::EPSILON,
];

const STEP_SIZES: [f64; 20] = [
    5e-4,
    5e-4,
    1e-3,
    2.5e-4,
    1e-6,
    1e-9,
    1e-2,
    0.1,
    1.0,
    10.0,
    1e3,
    1e300,
    0.0,
    -0.0,
    -5e-4,
    5e-324,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
];

const GARBAGE_POINTERS: [usize; 4] = [1, 8, 0xd_eadb_eef0, usize::MAX - 7];

/// One instance and what the master knows about it.
struct Tracked {
    inst: Instance,
    run: Run,
    /// Which log categories (in the order of the modelDescription) are switched on.
    logging: Vec<bool>,
    /// The FMU states this instance owns, with the state each one holds.
    states: Vec<(usize, Run)>,
}

/// How a pointer argument for an FMU state is chosen.
#[derive(Clone, Copy, Debug)]
enum Pointer {
    Null,
    Own,
    Other,
    Stale,
    Garbage,
}

/// A hostile master working on one FMU.
pub struct Master {
    fmu: &'static Fmu,
    case: &'static Case,
    slots: [Option<Tracked>; 2],
    /// FMU-state pointers that were freed (directly or with their instance).
    stale: Vec<usize>,
    /// Serialized states, with what they hold.
    blobs: Vec<(Vec<u8>, Run)>,
    trace: Vec<String>,
    pub stats: Stats,
    /// Real inputs and parameters, for the well-behaved part of the sequence.
    settable_reals: Vec<&'static Variable>,
    /// Print every call to stderr (`CFT_FUZZ_ECHO=1`), to follow a sequence.
    echo: bool,
    /// Count non-finite Reals instead of failing (`CFT_FUZZ_TOLERATE_NON_FINITE=1`), to
    /// look for other kinds of violations behind a known one (the `survey` command).
    tolerate_non_finite: bool,
}

const TRACE_LEN: usize = 40;

impl Master {
    pub fn new(fmu: &'static Fmu, case: &'static Case) -> Master {
        let settable_reals = fmu
            .md
            .of_type(BaseType::Real)
            .filter(|v| v.causality == "input" || v.causality == "parameter")
            .collect();
        Master {
            fmu,
            case,
            slots: [None, None],
            stale: Vec::new(),
            blobs: Vec::new(),
            trace: Vec::new(),
            stats: Stats::default(),
            settable_reals,
            echo: std::env::var_os("CFT_FUZZ_ECHO").is_some(),
            tolerate_non_finite: std::env::var_os("CFT_FUZZ_TOLERATE_NON_FINITE").is_some(),
        }
    }

    fn note(&mut self, what: String) {
        if self.echo {
            eprintln!("{what}");
        }
        if self.trace.len() == TRACE_LEN {
            self.trace.remove(0);
        }
        self.trace.push(what);
    }

    fn violation(&self, what: String, log: Vec<Record>) -> Violation {
        Violation { what, trace: self.trace.clone(), log }
    }

    fn tracked(&self, slot: usize) -> &Tracked {
        self.slots[slot].as_ref().expect("the slot is occupied")
    }

    fn tracked_mut(&mut self, slot: usize) -> &mut Tracked {
        self.slots[slot].as_mut().expect("the slot is occupied")
    }

    fn category_on(&self, slot: usize, name: &str) -> bool {
        let t = self.tracked(slot);
        self.fmu.md.log_categories.iter().zip(&t.logging).any(|(c, &on)| c == name && on)
    }

    /// Is a line of `status` required in the log?
    fn line_required(&self, slot: usize, status: fmi2Status) -> bool {
        match status {
            fmi2Error | fmi2Fatal => true,
            fmi2Warning => self.category_on(slot, "logStatusWarning"),
            fmi2Discard => self.category_on(slot, "logStatusDiscard"),
            _ => false,
        }
    }

    /// Runs one call on the instance in `slot` and checks status and log against `expect`.
    fn call(
        &mut self,
        slot: usize,
        what: String,
        expect: Expect,
        f: impl FnOnce(&Instance) -> fmi2Status,
    ) -> Result<fmi2Status, Violation> {
        self.note(format!("[{slot}] {what}"));
        // A refused call must leave every value as it was.
        let refused = matches!(expect, Expect::Refused);
        let unchanged = if refused && allowed(Function::Get, self.phase(slot)) {
            Some(self.snapshot(slot)?)
        } else {
            None
        };
        let (status, new, name) = {
            let t = self.tracked(slot);
            let before = t.inst.log().len();
            let status = f(&t.inst);
            (status, t.inst.log().since(before), t.inst.name().to_string())
        };
        self.stats.calls += 1;
        if let Some(n) = self.stats.statuses.get_mut(status as usize) {
            *n += 1;
        }
        let fail =
            |m: &Master, why: String| Err(m.violation(format!("{what}: {why}"), new.clone()));
        match expect {
            Expect::Refused => {
                self.stats.refused += 1;
                if status != fmi2Error {
                    return fail(
                        self,
                        format!("must be refused with fmi2Error, returned {}", status_name(status)),
                    );
                }
            }
            Expect::Done(ok) => {
                if !ok.contains(&status) {
                    return fail(
                        self,
                        format!(
                            "returned {}, expected one of {:?}",
                            status_name(status),
                            names(ok)
                        ),
                    );
                }
            }
        }
        for r in &new {
            if r.instance != name {
                return fail(
                    self,
                    format!("logged under the instance name {:?}, not {name:?}", r.instance),
                );
            }
            if !self.fmu.md.log_categories.contains(&r.category) {
                return fail(
                    self,
                    format!("logged under the undeclared category {:?}", r.category),
                );
            }
            if r.message.is_empty() {
                return fail(self, "logged an empty message".into());
            }
            if severity(r.status) > severity(status) {
                return fail(
                    self,
                    format!(
                        "logged a line of status {} but returned {}",
                        status_name(r.status),
                        status_name(status)
                    ),
                );
            }
        }
        if self.line_required(slot, status) && !new.iter().any(|r| r.status == status) {
            return fail(
                self,
                format!("returned {} without logging a line of that status", status_name(status)),
            );
        }
        if let Some(Some(before)) = unchanged
            && self.snapshot(slot)? != Some(before)
        {
            return fail(self, "was refused but changed values".into());
        }
        Ok(status)
    }

    /// A model failure (fmi2Error or fmi2Fatal from a call with valid arguments) changes the
    /// state; everything else is handled by the caller.
    fn after_model_call(&mut self, slot: usize, status: fmi2Status) {
        match status {
            fmi2Error => {
                self.stats.model_errors += 1;
                self.tracked_mut(slot).run.phase = Phase::Error;
            }
            fmi2Fatal => self.tracked_mut(slot).run.phase = Phase::Fatal,
            _ => {}
        }
    }

    fn phase(&self, slot: usize) -> Phase {
        self.tracked(slot).run.phase
    }

    // --- instantiation ------------------------------------------------------------------

    /// fmi2Instantiate into `slot` (freeing what is there), with hostile arguments unless
    /// `good`.
    fn instantiate(
        &mut self,
        slot: usize,
        src: &mut impl Source,
        good: bool,
    ) -> Result<(), Violation> {
        self.free(slot);
        let md = &self.fmu.md;
        let long = "n".repeat(300);
        let names: [Option<&str>; 6] =
            [Some("fuzz"), Some(""), None, Some(&long), Some("%s%n%d%%"), Some("ünïcode name")];
        let name = if good { Some("fuzz") } else { src.pick(&names) };
        let fmu_type = if good || src.chance(85) {
            fmi2CoSimulation
        } else {
            src.pick(&[fmi2ModelExchange, 7, u32::MAX])
        };
        let mut wrong_guid = md.guid.clone().into_bytes();
        if let Some(b) = wrong_guid.get_mut(3) {
            *b = if *b == b'0' { b'1' } else { b'0' };
        }
        let guids: [Option<Vec<u8>>; 5] = [
            Some(md.guid.clone().into_bytes()),
            Some(wrong_guid),
            None,
            Some(Vec::new()),
            Some(b"\xff\xfe{".to_vec()),
        ];
        let guid_choice = if good || src.chance(85) { 0 } else { src.below(guids.len()) };
        let guid = guids[guid_choice].clone();
        let resources: [Option<&[u8]>; 6] = [
            None,
            Some(b"file:///tmp/fmu-tests-no-such-folder/resources"),
            Some(b""),
            Some(b"http://example.com/resources"),
            Some(b"file:%zz%"),
            Some(b"file:///\xff\xfe"),
        ];
        let resource = if good { None } else { src.pick(&resources) };
        let functions = if good || src.chance(94) { 0 } else { 1 + src.below(2) };
        let visible = src.pick(&[fmi2False, fmi2True, 5]);
        let logging_on = if src.chance(50) { fmi2False } else { src.pick(&[fmi2True, 7]) };

        let c_name = name.map(|n| CString::new(n).expect("no NUL"));
        let c_guid = guid.as_ref().map(|g| CString::new(g.clone()).expect("no NUL"));
        let c_resource = resource.map(|r| CString::new(r).expect("no NUL"));
        let ptr = |s: &Option<CString>| s.as_ref().map_or(null(), |s| s.as_ptr());
        let book = Box::<LogBook>::default();
        let mut cb = callbacks(&book);
        if functions == 2 {
            cb.logger = None;
        }
        let cb_ptr: *const fmi2CallbackFunctions = if functions == 1 { null() } else { &cb };
        let what = format!(
            "fmi2Instantiate(name={name:?}, type={fmu_type}, guid#{guid_choice}, resource={:?}, functions#{functions}, visible={visible}, loggingOn={logging_on})",
            resource.map(String::from_utf8_lossy)
        );
        self.note(format!("[{slot}] {what}"));
        // SAFETY: every pointer is NULL or valid for the call; the FMU copies `cb`, and
        // `book` lives as long as the instance (it moves into the `Instance` below).
        let c = unsafe {
            (self.fmu.api.instantiate)(
                ptr(&c_name),
                fmu_type,
                ptr(&c_guid),
                ptr(&c_resource),
                cb_ptr,
                visible,
                logging_on,
            )
        };
        self.stats.calls += 1;
        let valid = fmu_type == fmi2CoSimulation && guid_choice == 0 && functions == 0;
        let log = book.all();
        if !valid {
            if !c.is_null() {
                // Free it, so the violation does not leak.
                // SAFETY: a live component that nobody else holds.
                unsafe { (self.fmu.api.free_instance)(c) };
                return Err(self.violation(
                    format!("{what}: invalid arguments, yet an instance was created"),
                    log,
                ));
            }
            if functions == 0 && !log.iter().any(|r| r.status == fmi2Error) {
                return Err(
                    self.violation(format!("{what}: refused without logging an error"), log)
                );
            }
            return Ok(());
        }
        if c.is_null() {
            return Err(self.violation(format!("{what}: valid arguments, yet no instance"), log));
        }
        if let Some(r) = log.iter().find(|r| r.status > fmi2Warning) {
            let r = r.clone();
            // SAFETY: as above.
            unsafe { (self.fmu.api.free_instance)(c) };
            return Err(self.violation(format!("{what}: succeeded but logged {r:?}"), log));
        }
        self.stats.instantiations += 1;
        let seen_name = name.unwrap_or("").to_string();
        // SAFETY: `c` is a live component whose callbacks point at `book`; only the
        // `Instance` frees it.
        let inst = unsafe { Instance::adopt(self.fmu, c, book, seen_name) };
        let on = logging_on != fmi2False;
        // The runtime's documented default (fmi2_slave::log): everything with loggingOn,
        // else warnings only.
        let logging = md.log_categories.iter().map(|c| on || c == "logStatusWarning").collect();
        self.slots[slot] =
            Some(Tracked { inst, run: Run::fresh(md.default_start), logging, states: Vec::new() });
        Ok(())
    }

    /// fmi2FreeInstance of `slot` (if occupied): exactly once, by dropping the `Instance`.
    fn free(&mut self, slot: usize) {
        if let Some(t) = self.slots[slot].take() {
            self.note(format!("[{slot}] fmi2FreeInstance"));
            self.stats.calls += 1;
            self.stale.extend(t.states.iter().map(|(p, _)| *p));
            drop(t);
        }
    }

    // --- life cycle ---------------------------------------------------------------------

    fn setup_experiment(
        &mut self,
        slot: usize,
        src: &mut impl Source,
        good: bool,
    ) -> Result<(), Violation> {
        let tolerance = if good || src.chance(50) {
            None
        } else {
            Some(src.pick(&[
                1e-6,
                1e-9,
                1e-3,
                0.0,
                -1.0,
                f64::NAN,
                f64::INFINITY,
                1e-15,
                1.0,
                1e-300,
            ]))
        };
        let start = if good || src.chance(60) {
            self.fmu.md.default_start
        } else {
            src.pick(&[0.0, 1.5, -10.0, 1e9, 1e300, -1e300, f64::NAN, f64::INFINITY, 5e-324])
        };
        let stop = if good || src.chance(50) {
            None
        } else {
            Some(start + src.pick(&[1e-3, 1.0, 10.0, 1e6, 0.0, -1.0, f64::NAN, f64::INFINITY]))
        };
        let invalid = !start.is_finite()
            || stop.is_some_and(|s| !s.is_finite() || s < start)
            || tolerance.is_some_and(|t| !(t.is_finite() && t > 0.0));
        let legal = allowed(Function::SetupExperiment, self.phase(slot));
        let expect = if !legal || invalid { Expect::Refused } else { Expect::Done(NO_DISCARD) };
        let s = self.call(
            slot,
            format!("fmi2SetupExperiment(tol={tolerance:?}, start={start}, stop={stop:?})"),
            expect,
            |i| i.setup(tolerance, start, stop),
        )?;
        if matches!(expect, Expect::Done(_)) {
            if s <= fmi2Warning {
                let run = &mut self.tracked_mut(slot).run;
                run.start = start;
                run.time = start;
                run.stop = stop;
            }
            self.after_model_call(slot, s);
        }
        Ok(())
    }

    /// Enter/exit initialization mode, terminate, reset: no arguments.
    fn lifecycle(&mut self, slot: usize, which: Function) -> Result<(), Violation> {
        let legal = allowed(which, self.phase(slot));
        let expect = if legal { Expect::Done(NO_DISCARD) } else { Expect::Refused };
        let s = self.call(slot, format!("{which:?}"), expect, |i| match which {
            Function::EnterInitializationMode => i.enter(),
            Function::ExitInitializationMode => i.exit(),
            Function::Terminate => i.terminate(),
            _ => i.reset(),
        })?;
        if !legal {
            return Ok(());
        }
        if s <= fmi2Warning {
            let default_start = self.fmu.md.default_start;
            let run = &mut self.tracked_mut(slot).run;
            match which {
                Function::EnterInitializationMode => {
                    run.phase = Phase::InitializationMode;
                    run.time = run.start;
                }
                Function::ExitInitializationMode => run.phase = Phase::StepComplete,
                Function::Terminate => run.phase = Phase::Terminated,
                _ => *run = Run::fresh(default_start),
            }
        }
        self.after_model_call(slot, s);
        self.check_reals(slot)
    }

    // --- values -------------------------------------------------------------------------

    /// A value reference of type `ty`: mostly a valid one, sometimes out of range, of
    /// another type, or huge.
    fn pick_vr(&self, src: &mut impl Source, ty: BaseType) -> u32 {
        let md = &self.fmu.md;
        let of = |t: BaseType| md.all(t);
        match src.below(10) {
            0..=6 => {
                let valid = of(ty);
                if valid.is_empty() { src.below(4) as u32 } else { src.pick(&valid) }
            }
            7 => md.vr_end(ty) + src.below(3) as u32,
            8 => src.pick(&[u32::MAX, u32::MAX - 1, 1 << 31, 1 << 16]),
            _ => {
                let other = of(src.pick(&BaseType::ALL));
                if other.is_empty() { 0 } else { src.pick(&other) }
            }
        }
    }

    /// A settable variable of type `ty` in the current phase, if there is one.
    fn pick_settable(&self, slot: usize, src: &mut impl Source, ty: BaseType) -> Option<u32> {
        let phase = self.phase(slot);
        let vars: Vec<u32> =
            self.fmu.md.of_type(ty).filter(|v| v.settable_in(phase)).map(|v| v.vr).collect();
        (!vars.is_empty()).then(|| src.pick(&vars))
    }

    fn vrs(&self, slot: usize, src: &mut impl Source, ty: BaseType, for_set: bool) -> Vec<u32> {
        let n = match src.below(20) {
            0 => 0,
            1 => 40 + src.below(200),
            _ => 1 + src.below(6),
        };
        (0..n)
            .map(|_| {
                if for_set && src.chance(50) {
                    self.pick_settable(slot, src, ty).unwrap_or_else(|| self.pick_vr(src, ty))
                } else {
                    self.pick_vr(src, ty)
                }
            })
            .collect()
    }

    /// Caps a value that would make a step's work unbounded (see `Case::work_caps`).
    fn capped(&self, var: Option<&Variable>, x: f64) -> f64 {
        let Some(var) = var else { return x };
        match self.case.work_caps.iter().find(|(name, _)| *name == var.name) {
            Some(&(_, cap)) if x > cap => cap,
            _ => x,
        }
    }

    fn pick_real(&self, src: &mut impl Source, var: Option<&Variable>, sane: bool) -> f64 {
        let start = var.and_then(Variable::start_number).unwrap_or(0.0);
        let x = if sane || src.chance(30) {
            start * (1.0 + 0.02 * (src.unit() - 0.5)) + 1e-3 * (src.unit() - 0.5)
        } else {
            match src.below(6) {
                0 => var
                    .and_then(|v| v.min)
                    .map_or(start, |m| if src.chance(50) { m } else { m - 1.0 }),
                1 => var
                    .and_then(|v| v.max)
                    .map_or(start, |m| if src.chance(50) { m } else { m + 1.0 }),
                2 => 20.0 * (src.unit() - 0.5),
                _ => src.pick(&NASTY),
            }
        };
        self.capped(var, x)
    }

    fn pick_integer(&self, src: &mut impl Source, var: Option<&Variable>, sane: bool) -> i32 {
        let start = var.and_then(Variable::start_number).unwrap_or(0.0) as i32;
        let x = if sane || src.chance(30) {
            start
        } else {
            match src.below(5) {
                0 => var.and_then(|v| v.min).map_or(start, |m| m as i32 - src.below(2) as i32),
                1 => var.and_then(|v| v.max).map_or(start, |m| m as i32 + src.below(2) as i32),
                2 => src.below(20) as i32 - 2,
                _ => src.pick(&[0, 1, 2, 3, 4, 5, -1, i32::MIN, i32::MAX, 1 << 20]),
            }
        };
        self.capped(var, f64::from(x)) as i32
    }

    fn get_values(&mut self, slot: usize, src: &mut impl Source) -> Result<(), Violation> {
        let ty = src.pick(&BaseType::ALL);
        // Often every variable of the type (nothing escapes the finiteness check), else a
        // hostile selection.
        let vrs = if src.chance(40) { self.fmu.md.all(ty) } else { self.vrs(slot, src, ty, false) };
        let null_vr = src.chance(5);
        let null_values = src.chance(5);
        let md = &self.fmu.md;
        let n = vrs.len();
        let invalid = (n > 0 && (null_vr || null_values))
            || vrs.iter().any(|&vr| md.lookup(ty, vr).is_none());
        let legal = allowed(Function::Get, self.phase(slot));
        let expect = if !legal || invalid {
            Expect::Refused
        } else if ty == BaseType::Real {
            // fmi2Error: the runtime refuses to show a non-finite model value.
            Expect::Done(ACCEPT_OR_REFUSE)
        } else {
            Expect::Done(OK_ONLY)
        };
        let vr_ptr = if null_vr { null() } else { vrs.as_ptr() };
        let log_before = self.tracked(slot).inst.log().len();
        let mut reals = vec![f64::NAN; n];
        let mut ints = vec![i32::MIN; n];
        let mut strings: Vec<fmi2String> = vec![null(); n];
        let what =
            format!("fmi2Get{ty:?}(vr={vrs:?}, null_vr={null_vr}, null_values={null_values})");
        let api = self.fmu.api;
        let s = self.call(slot, what.clone(), expect, |i| {
            let c = i.component();
            // SAFETY: `c` is live; the arrays have `n` elements unless passed as NULL, which
            // the FMU must refuse for n > 0.
            unsafe {
                match ty {
                    BaseType::Real => (api.get_real)(
                        c,
                        vr_ptr,
                        n,
                        if null_values { null_mut() } else { reals.as_mut_ptr() },
                    ),
                    BaseType::Integer => (api.get_integer)(
                        c,
                        vr_ptr,
                        n,
                        if null_values { null_mut() } else { ints.as_mut_ptr() },
                    ),
                    BaseType::Boolean => (api.get_boolean)(
                        c,
                        vr_ptr,
                        n,
                        if null_values { null_mut() } else { ints.as_mut_ptr() },
                    ),
                    BaseType::String => (api.get_string)(
                        c,
                        vr_ptr,
                        n,
                        if null_values { null_mut() } else { strings.as_mut_ptr() },
                    ),
                }
            }
        })?;
        if s == fmi2Error && matches!(expect, Expect::Done(_)) {
            let new = self.tracked(slot).inst.log().since(log_before);
            return self.non_finite_refused(slot, &new);
        }
        if s != fmi2OK {
            return Ok(());
        }
        let bad = match ty {
            BaseType::Real => reals
                .iter()
                .zip(&vrs)
                .find(|(x, _)| !x.is_finite())
                .map(|(x, vr)| format!("vr {vr} = {x}")),
            BaseType::Boolean => ints
                .iter()
                .zip(&vrs)
                .find(|(b, _)| !matches!(**b, 0 | 1))
                .map(|(b, vr)| format!("Boolean vr {vr} = {b}")),
            BaseType::String => strings
                .iter()
                .zip(&vrs)
                .find(|(p, _)| p.is_null())
                .map(|(_, vr)| format!("String vr {vr} is NULL")),
            BaseType::Integer => None,
        };
        if let Some(b) = bad.filter(|_| !self.tolerate_non_finite) {
            let name = |vr: u32| md.lookup(ty, vr).map_or("?".into(), |v| v.name.clone());
            let vr: u32 = b.split_whitespace().nth(1).and_then(|x| x.parse().ok()).unwrap_or(0);
            return Err(self.violation(
                format!("{what}: returned fmi2OK with {b} ({})", name(vr)),
                Vec::new(),
            ));
        }
        Ok(())
    }

    fn set_values(
        &mut self,
        slot: usize,
        src: &mut impl Source,
        sane: bool,
    ) -> Result<(), Violation> {
        let ty = if sane { BaseType::Real } else { src.pick(&BaseType::ALL) };
        let md = &self.fmu.md;
        let phase = self.phase(slot);
        let vrs = if sane {
            let vars: Vec<u32> =
                self.settable_reals.iter().filter(|v| v.settable_in(phase)).map(|v| v.vr).collect();
            if vars.is_empty() {
                return Ok(());
            }
            (0..1 + src.below(4)).map(|_| src.pick(&vars)).collect()
        } else if src.chance(40) {
            // One settable variable: a hostile value then meets the model, not a refusal
            // caused by a neighbour in the same call.
            self.pick_settable(slot, src, ty).into_iter().collect()
        } else {
            self.vrs(slot, src, ty, true)
        };
        let n = vrs.len();
        let null_vr = !sane && src.chance(4);
        let null_values = !sane && src.chance(4);
        let vars: Vec<Option<&Variable>> = vrs.iter().map(|&vr| md.lookup(ty, vr)).collect();
        let mut invalid = (n > 0 && (null_vr || null_values)) || vars.iter().any(Option::is_none);
        invalid |= vars.iter().flatten().any(|v| !v.settable_in(phase));
        let reals: Vec<f64> = vars.iter().map(|v| self.pick_real(src, *v, sane)).collect();
        let ints: Vec<i32> = vars.iter().map(|v| self.pick_integer(src, *v, sane)).collect();
        let bools: Vec<fmi2Boolean> =
            (0..n).map(|_| src.pick(&[0, 1, 1, 2, -1, i32::MIN])).collect();
        let texts: [Option<&[u8]>; 4] =
            [Some(b""), Some(b"text"), Some(b"\xff\xfe not UTF-8"), None];
        let string_choice: Vec<usize> = (0..n).map(|_| src.below(texts.len())).collect();
        match ty {
            BaseType::Real => {
                invalid |= vars
                    .iter()
                    .zip(&reals)
                    .any(|(v, x)| !x.is_finite() || v.is_some_and(|v| !v.within_bounds(*x)));
            }
            BaseType::Integer => {
                invalid |= vars
                    .iter()
                    .zip(&ints)
                    .any(|(v, x)| v.is_some_and(|v| !v.within_bounds(f64::from(*x))));
            }
            BaseType::Boolean => {}
            BaseType::String => invalid |= string_choice.iter().any(|&c| c >= 2),
        }
        let legal = allowed(Function::Set, phase);
        let expect = if !legal || invalid { Expect::Refused } else { Expect::Done(ANY_OUTCOME) };
        let owned: Vec<Option<CString>> = string_choice
            .iter()
            .map(|&c| texts[c].map(|t| CString::new(t).expect("no NUL")))
            .collect();
        let ptrs: Vec<fmi2String> =
            owned.iter().map(|s| s.as_ref().map_or(null(), |s| s.as_ptr())).collect();
        let vr_ptr = if null_vr { null() } else { vrs.as_ptr() };
        let shown = match ty {
            BaseType::Real => format!("{reals:?}"),
            BaseType::Integer => format!("{ints:?}"),
            BaseType::Boolean => format!("{bools:?}"),
            BaseType::String => format!("{string_choice:?}"),
        };
        let what = format!(
            "fmi2Set{ty:?}(vr={vrs:?}, value={shown}, null_vr={null_vr}, null_values={null_values})"
        );
        let api = self.fmu.api;
        let s = self.call(slot, what, expect, |i| {
            let c = i.component();
            // SAFETY: `c` is live; the arrays have `n` elements unless passed as NULL, which
            // the FMU must refuse for n > 0.
            unsafe {
                match ty {
                    BaseType::Real => (api.set_real)(
                        c,
                        vr_ptr,
                        n,
                        if null_values { null() } else { reals.as_ptr() },
                    ),
                    BaseType::Integer => (api.set_integer)(
                        c,
                        vr_ptr,
                        n,
                        if null_values { null() } else { ints.as_ptr() },
                    ),
                    BaseType::Boolean => (api.set_boolean)(
                        c,
                        vr_ptr,
                        n,
                        if null_values { null() } else { bools.as_ptr() },
                    ),
                    BaseType::String => (api.set_string)(
                        c,
                        vr_ptr,
                        n,
                        if null_values { null() } else { ptrs.as_ptr() },
                    ),
                }
            }
        })?;
        if matches!(expect, Expect::Done(_)) {
            self.after_model_call(slot, s);
            self.check_reals(slot)?;
        }
        Ok(())
    }

    // --- stepping -----------------------------------------------------------------------

    /// Every Real, Integer and Boolean value as bits (reads must succeed in `phase`).
    fn snapshot(&mut self, slot: usize) -> Result<Option<Vec<u64>>, Violation> {
        let Some(reals) = self.read_reals(slot)? else {
            return Ok(None);
        };
        let t = self.tracked(slot);
        let md = &self.fmu.md;
        let (s2, n) = t.inst.get_integers(&md.all(BaseType::Integer));
        let (s3, b) = t.inst.get_booleans(&md.all(BaseType::Boolean));
        if [s2, s3] != [fmi2OK; 2] {
            return Err(self.violation(
                format!(
                    "reading every Integer and Boolean returned {:?}",
                    [s2, s3].map(status_name)
                ),
                Vec::new(),
            ));
        }
        let mut out: Vec<u64> = reals.iter().map(|x| x.to_bits()).collect();
        out.extend(n.iter().chain(&b).map(|&x| u64::from(x as u32)));
        Ok(Some(out))
    }

    /// Every Real of `slot` (which must be readable). `None` if the FMU refused to show a
    /// non-finite value (fmi2Error, see [`Master::non_finite_refused`]).
    fn read_reals(&mut self, slot: usize) -> Result<Option<Vec<f64>>, Violation> {
        let md = &self.fmu.md;
        let vrs = md.all(BaseType::Real);
        let t = self.tracked(slot);
        let before = t.inst.log().len();
        let (s, values) = t.inst.get_reals(&vrs);
        let new = t.inst.log().since(before);
        match s {
            fmi2OK => {}
            fmi2Error => {
                self.note(format!("[{slot}] (reading every Real: fmi2Error)"));
                self.non_finite_refused(slot, &new)?;
                return Ok(None);
            }
            _ => {
                return Err(
                    self.violation(format!("reading every Real returned {}", status_name(s)), new)
                );
            }
        }
        let bad: Vec<String> = vrs
            .iter()
            .zip(&values)
            .filter(|(_, x)| !x.is_finite())
            .map(|(&vr, x)| {
                format!("{} = {x}", md.lookup(BaseType::Real, vr).map_or("?", |v| v.name.as_str()))
            })
            .collect();
        if bad.is_empty() || self.tolerate_non_finite {
            Ok(Some(values))
        } else {
            Err(self.violation(
                format!("fmi2GetReal returned fmi2OK with non-finite values: {bad:?}"),
                Vec::new(),
            ))
        }
    }

    /// fmi2GetReal with valid arguments returned fmi2Error: the runtime refuses to show a
    /// non-finite model value (no silent NaN) and puts the instance into Error. That is
    /// right, but the model computed a non-finite value: a violation.
    fn non_finite_refused(&mut self, slot: usize, new: &[Record]) -> Result<(), Violation> {
        self.tracked_mut(slot).run.phase = Phase::Error;
        if !new.iter().any(|r| r.status == fmi2Error) {
            return Err(self.violation(
                "fmi2GetReal returned fmi2Error without logging why".into(),
                new.to_vec(),
            ));
        }
        if self.tolerate_non_finite {
            Ok(())
        } else {
            Err(self.violation(
                "fmi2GetReal with valid arguments returned fmi2Error: the model computed a non-finite value".into(),
                new.to_vec(),
            ))
        }
    }

    /// After a call that may change values: if values can be read now, every Real must be
    /// finite (the invariant "no silent NaN", checked on all Reals, not only those the
    /// sequence happens to read).
    fn check_reals(&mut self, slot: usize) -> Result<(), Violation> {
        if allowed(Function::Get, self.phase(slot)) {
            self.read_reals(slot)?;
        }
        Ok(())
    }

    fn do_step(&mut self, slot: usize, src: &mut impl Source, good: bool) -> Result<(), Violation> {
        let run = self.tracked(slot).run;
        let now = run.time;
        let tol = time_tolerance(now);
        let default_h = self.fmu.md.default_step.unwrap_or(1e-3);
        let t = if good {
            now
        } else {
            match src.below(100) {
                0..=69 => now,
                70..=74 => now + tol * 0.1 * (src.unit() - 0.5),
                75..=84 => now + src.pick(&[1e-6, -1e-6, 1e-3, 1.0]) * now.abs().max(1.0),
                85..=89 => run.start,
                _ => src.pick(&NASTY),
            }
        };
        let h = if good || src.chance(50) { default_h } else { src.pick(&STEP_SIZES) };
        let no_prior = src.pick(&[fmi2False, fmi2True, 3]);
        let end = t + h;
        let invalid = !(t.is_finite() && h.is_finite() && h > 0.0)
            || (t - now).abs() > tol
            || run.stop.is_some_and(|stop| end > stop + time_tolerance(stop));
        let legal = allowed(Function::DoStep, run.phase);
        let expect = if !legal || invalid { Expect::Refused } else { Expect::Done(ANY_OUTCOME) };
        let before =
            if matches!(expect, Expect::Done(_)) { Some(self.snapshot(slot)?) } else { None };
        let s = self.call(
            slot,
            format!("fmi2DoStep(t={t:e}, h={h:e}, noSetPrior={no_prior}) at time {now:e}"),
            expect,
            |i| {
                // SAFETY: `c` is live.
                unsafe { (i.api().do_step)(i.component(), t, h, no_prior) }
            },
        )?;
        let Some(before) = before else { return Ok(()) };
        match s {
            fmi2OK | fmi2Warning => {
                self.stats.steps_ok += 1;
                let run = &mut self.tracked_mut(slot).run;
                run.time = end;
                run.last_step = fmi2OK;
                run.terminal = Some(false);
            }
            fmi2Discard => {
                self.stats.steps_discarded += 1;
                let run = &mut self.tracked_mut(slot).run;
                run.phase = Phase::StepFailed;
                run.last_step = fmi2Discard;
                run.terminal = None;
                let after = self.snapshot(slot)?;
                if let (Some(before), Some(after)) = (&before, &after)
                    && after != before
                {
                    let md = &self.fmu.md;
                    let names: Vec<String> = md
                        .all(BaseType::Real)
                        .iter()
                        .chain(&md.all(BaseType::Integer))
                        .zip(before.iter().zip(after))
                        .filter(|(_, (a, b))| a != b)
                        .map(|(vr, _)| format!("vr {vr}"))
                        .collect();
                    return Err(self.violation(
                        format!(
                            "a discarded step changed values it must leave as they were: {names:?}"
                        ),
                        Vec::new(),
                    ));
                }
            }
            _ => self.after_model_call(slot, s),
        }
        self.check_reals(slot)
    }

    // --- FMU states ---------------------------------------------------------------------

    fn pointer(&self, slot: usize, src: &mut impl Source, choice: Pointer) -> usize {
        let own = &self.tracked(slot).states;
        let other = self.slots[1 - slot].as_ref().map(|t| &t.states);
        match choice {
            Pointer::Null => 0,
            Pointer::Own if !own.is_empty() => own[src.below(own.len())].0,
            Pointer::Other if other.is_some_and(|o| !o.is_empty()) => {
                let o = other.expect("checked");
                o[src.below(o.len())].0
            }
            Pointer::Stale if !self.stale.is_empty() => self.stale[src.below(self.stale.len())],
            Pointer::Garbage => src.pick(&GARBAGE_POINTERS),
            _ => 0,
        }
    }

    fn pick_pointer(&self, slot: usize, src: &mut impl Source, null_weight: usize) -> usize {
        let choice = if src.chance(null_weight) {
            Pointer::Null
        } else {
            src.pick(&[
                Pointer::Own,
                Pointer::Own,
                Pointer::Own,
                Pointer::Other,
                Pointer::Stale,
                Pointer::Garbage,
            ])
        };
        self.pointer(slot, src, choice)
    }

    fn owned(&self, slot: usize, p: usize) -> Option<Run> {
        self.tracked(slot).states.iter().find(|(q, _)| *q == p).map(|(_, r)| *r)
    }

    fn get_fmu_state(&mut self, slot: usize, src: &mut impl Source) -> Result<(), Violation> {
        let null_out = src.chance(5);
        let mut var = self.pick_pointer(slot, src, 60) as fmi2FMUstate;
        let start = var as usize;
        let legal = allowed(Function::FmuState, self.phase(slot));
        let valid = !null_out && (start == 0 || self.owned(slot, start).is_some());
        let expect = if legal && valid { Expect::Done(OK_ONLY) } else { Expect::Refused };
        let s = self.call(
            slot,
            format!("fmi2GetFMUstate(*state={start:#x}, null_out={null_out})"),
            expect,
            |i| {
                let out: *mut fmi2FMUstate = if null_out { null_mut() } else { &mut var };
                // SAFETY: `c` is live; `out` is NULL or our variable.
                unsafe { (i.api().get_fmu_state)(i.component(), out) }
            },
        )?;
        let got = var as usize;
        if s != fmi2OK {
            if got != start {
                return Err(self.violation(
                    format!("a refused fmi2GetFMUstate changed *FMUstate to {got:#x}"),
                    Vec::new(),
                ));
            }
            return Ok(());
        }
        let run = self.tracked(slot).run;
        let t = self.tracked_mut(slot);
        if start == 0 {
            if got == 0 || t.states.iter().any(|(p, _)| *p == got) {
                return Err(self.violation(
                    format!("fmi2GetFMUstate gave {got:#x}, not a new state"),
                    Vec::new(),
                ));
            }
            t.states.push((got, run));
        } else if got != start {
            return Err(self.violation(
                format!("fmi2GetFMUstate into {start:#x} replaced it by {got:#x}"),
                Vec::new(),
            ));
        } else if let Some(entry) = t.states.iter_mut().find(|(p, _)| *p == got) {
            entry.1 = run;
        }
        Ok(())
    }

    fn set_fmu_state(
        &mut self,
        slot: usize,
        src: &mut impl Source,
        good: bool,
    ) -> Result<(), Violation> {
        let p = if good {
            self.pointer(slot, src, Pointer::Own)
        } else {
            self.pick_pointer(slot, src, 10)
        };
        let saved = self.owned(slot, p);
        let legal = allowed(Function::FmuState, self.phase(slot));
        let expect = if legal && saved.is_some() { Expect::Done(OK_ONLY) } else { Expect::Refused };
        let s = self.call(slot, format!("fmi2SetFMUstate({p:#x})"), expect, |i| {
            i.set_state(p as fmi2FMUstate)
        })?;
        if let (fmi2OK, Some(run)) = (s, saved) {
            self.tracked_mut(slot).run = run;
            self.check_reals(slot)?;
        }
        Ok(())
    }

    fn free_fmu_state(&mut self, slot: usize, src: &mut impl Source) -> Result<(), Violation> {
        let null_out = src.chance(5);
        let p = self.pick_pointer(slot, src, 10);
        let mut var = p as fmi2FMUstate;
        let owned = self.owned(slot, p).is_some();
        let legal = allowed(Function::FmuState, self.phase(slot));
        let expect = if legal && !null_out && (p == 0 || owned) {
            Expect::Done(OK_ONLY)
        } else {
            Expect::Refused
        };
        let s = self.call(
            slot,
            format!("fmi2FreeFMUstate(*state={p:#x}, null_out={null_out})"),
            expect,
            |i| {
                let out: *mut fmi2FMUstate = if null_out { null_mut() } else { &mut var };
                // SAFETY: `c` is live; `out` is NULL or our variable.
                unsafe { (i.api().free_fmu_state)(i.component(), out) }
            },
        )?;
        if s == fmi2OK {
            if !var.is_null() {
                return Err(self.violation(
                    format!("fmi2FreeFMUstate left *FMUstate = {var:?}, not NULL"),
                    Vec::new(),
                ));
            }
            if owned {
                self.tracked_mut(slot).states.retain(|(q, _)| *q != p);
                self.stale.push(p);
            }
        }
        Ok(())
    }

    /// fmi2SerializedFMUstateSize and fmi2SerializeFMUstate with various buffers.
    fn serialize(&mut self, slot: usize, src: &mut impl Source) -> Result<(), Violation> {
        let p = self.pick_pointer(slot, src, 5);
        let saved = self.owned(slot, p);
        let legal = allowed(Function::FmuState, self.phase(slot));
        let null_size = src.chance(5);
        let mut size = usize::MAX;
        let expect = if legal && saved.is_some() && !null_size {
            Expect::Done(OK_ONLY)
        } else {
            Expect::Refused
        };
        let s = self.call(
            slot,
            format!("fmi2SerializedFMUstateSize({p:#x}, null_out={null_size})"),
            expect,
            |i| {
                let out: *mut usize = if null_size { null_mut() } else { &mut size };
                // SAFETY: `c` is live; `out` is NULL or our variable.
                unsafe {
                    (i.api().serialized_fmu_state_size)(i.component(), p as fmi2FMUstate, out)
                }
            },
        )?;
        let Some(saved) = saved.filter(|_| s == fmi2OK) else {
            return Ok(());
        };
        if size == 0 || size > 1 << 24 {
            return Err(
                self.violation(format!("fmi2SerializedFMUstateSize gave {size}"), Vec::new())
            );
        }
        let (len, null_buf) = match src.below(10) {
            0 => (size - 1, false),
            1 => (0, false),
            2 => (size, true),
            3 => (size + 16, false),
            _ => (size, false),
        };
        let mut buf = vec![0xa5u8; len.max(1)];
        let expect = if len >= size && !null_buf { Expect::Done(OK_ONLY) } else { Expect::Refused };
        let s = self.call(
            slot,
            format!("fmi2SerializeFMUstate({p:#x}, size={len}, null={null_buf})"),
            expect,
            |i| {
                let out: *mut fmi2Byte =
                    if null_buf { null_mut() } else { buf.as_mut_ptr().cast() };
                // SAFETY: `c` is live; `out` is NULL or has `len` writable bytes.
                unsafe { (i.api().serialize_fmu_state)(i.component(), p as fmi2FMUstate, out, len) }
            },
        )?;
        if s != fmi2OK {
            return Ok(());
        }
        buf.truncate(size);
        match blob::decode(&buf) {
            Some(d) if runs_match(&Run::from_saved(&d), &saved) => {}
            other => {
                return Err(self.violation(
                    format!("the serialized state does not hold what it was taken from: decoded {other:?}, saved {saved:?}"),
                    Vec::new(),
                ));
            }
        }
        if self.blobs.len() >= 8 {
            let i = src.below(self.blobs.len());
            self.blobs.swap_remove(i);
        }
        self.blobs.push((buf, saved));
        Ok(())
    }

    fn deserialize(
        &mut self,
        slot: usize,
        src: &mut impl Source,
        good: bool,
    ) -> Result<(), Violation> {
        if self.blobs.is_empty() && !src.chance(10) {
            return Ok(());
        }
        let base = if self.blobs.is_empty() {
            Vec::new()
        } else {
            self.blobs[src.below(self.blobs.len())].0.clone()
        };
        let (bytes, kind, outcome) = if base.is_empty() {
            (random_bytes(src), "random bytes", Outcome::Refuse)
        } else if good {
            (base, "as serialized", Outcome::Accept)
        } else {
            forge(&base, src)
        };
        let (bytes, kind) = if bytes.is_empty() && src.chance(50) {
            (random_bytes(src), "random bytes")
        } else {
            (bytes, kind)
        };
        let null_bytes = !good && src.chance(4);
        let null_out = !good && src.chance(4);
        let mut var = if good { 0 } else { self.pick_pointer(slot, src, 70) } as fmi2FMUstate;
        let start = var as usize;
        let slot_ok = start == 0 || self.owned(slot, start).is_some();
        let outcome = if bytes.is_empty() || null_bytes || null_out || !slot_ok {
            Outcome::Refuse
        } else {
            outcome
        };
        let legal = allowed(Function::FmuState, self.phase(slot));
        let expect = match outcome {
            _ if !legal => Expect::Refused,
            Outcome::Refuse => Expect::Refused,
            Outcome::Accept => Expect::Done(OK_ONLY),
            Outcome::Either => Expect::Done(ACCEPT_OR_REFUSE),
        };
        let what = format!(
            "fmi2DeSerializeFMUstate({kind}, {} bytes, null={null_bytes}, *state={start:#x}, null_out={null_out})",
            bytes.len()
        );
        let s = self.call(slot, what, expect, |i| {
            let data: *const fmi2Byte = if null_bytes { null() } else { bytes.as_ptr().cast() };
            let out: *mut fmi2FMUstate = if null_out { null_mut() } else { &mut var };
            // SAFETY: `c` is live; `data` is NULL or has `bytes.len()` readable bytes; `out`
            // is NULL or our variable.
            unsafe { (i.api().de_serialize_fmu_state)(i.component(), data, bytes.len(), out) }
        })?;
        let got = var as usize;
        if s != fmi2OK {
            if got != start {
                return Err(self.violation(
                    format!("a refused deserialization changed *FMUstate to {got:#x}"),
                    Vec::new(),
                ));
            }
            return Ok(());
        }
        let Some(decoded) = blob::decode(&bytes) else {
            return Err(self.violation(
                format!(
                    "fmi2DeSerializeFMUstate accepted a blob whose envelope is invalid ({kind})"
                ),
                Vec::new(),
            ));
        };
        self.stats.deserialized += 1;
        if matches!(outcome, Outcome::Either) {
            self.stats.forged_accepted += 1;
        }
        let run = Run::from_saved(&decoded);
        let t = self.tracked_mut(slot);
        if start == 0 {
            if got == 0 || t.states.iter().any(|(p, _)| *p == got) {
                return Err(self.violation(
                    format!("fmi2DeSerializeFMUstate gave {got:#x}, not a new state"),
                    Vec::new(),
                ));
            }
            t.states.push((got, run));
        } else if let Some(entry) = t.states.iter_mut().find(|(p, _)| *p == got) {
            entry.1 = run;
        } else {
            return Err(self.violation(
                format!("deserializing into {start:#x} replaced it by {got:#x}"),
                Vec::new(),
            ));
        }
        Ok(())
    }

    // --- logging, status, the rest --------------------------------------------------------

    fn set_debug_logging(&mut self, slot: usize, src: &mut impl Source) -> Result<(), Violation> {
        let on = src.pick(&[fmi2False, fmi2True, 9]);
        let cats = &self.fmu.md.log_categories;
        let mode = src.below(10);
        let mut names: Vec<Option<CString>> = Vec::new();
        let n = if mode == 0 { 0 } else { 1 + src.below(4) };
        for _ in 0..n {
            let name = match src.below(20) {
                0 => None,
                1 => Some("logNonsense".to_string()),
                _ => Some(cats[src.below(cats.len())].clone()),
            };
            names.push(name.map(|s| CString::new(s).expect("no NUL")));
        }
        let null_array = n > 0 && src.chance(5);
        let ptrs: Vec<fmi2String> =
            names.iter().map(|s| s.as_ref().map_or(null(), |s| s.as_ptr())).collect();
        let listed: Vec<Option<String>> =
            names.iter().map(|s| s.as_ref().map(|s| s.to_string_lossy().into_owned())).collect();
        let invalid =
            null_array || listed.iter().any(|l| l.as_ref().is_none_or(|l| !cats.contains(l)));
        let legal = allowed(Function::SetDebugLogging, self.phase(slot));
        let expect = if legal && !invalid { Expect::Done(OK_ONLY) } else { Expect::Refused };
        let s = self.call(
            slot,
            format!("fmi2SetDebugLogging(on={on}, {listed:?}, null_array={null_array})"),
            expect,
            |i| {
                let arr = if null_array { null() } else { ptrs.as_ptr() };
                // SAFETY: `c` is live; `arr` is NULL or has `n` string pointers, each NULL or a
                // C string.
                unsafe { (i.api().set_debug_logging)(i.component(), on, n, arr) }
            },
        )?;
        if s == fmi2OK {
            let cats = cats.clone();
            let t = self.tracked_mut(slot);
            for (c, flag) in cats.iter().zip(t.logging.iter_mut()) {
                if listed.is_empty() || listed.iter().any(|l| l.as_deref() == Some(c.as_str())) {
                    *flag = on != fmi2False;
                }
            }
        }
        Ok(())
    }

    fn get_status(&mut self, slot: usize, src: &mut impl Source) -> Result<(), Violation> {
        let which = src.below(5);
        let kind = src.pick(&[
            fmi2DoStepStatus,
            fmi2PendingStatus,
            fmi2LastSuccessfulTime,
            fmi2Terminated,
            4,
            99,
            u32::MAX,
        ]);
        let null_out = src.chance(8);
        let run = self.tracked(slot).run;
        let legal = allowed(Function::GetStatus, run.phase);
        let provided = matches!(
            (which, kind),
            (0, fmi2DoStepStatus) | (1, fmi2LastSuccessfulTime) | (3, fmi2Terminated)
        );
        let expect = if !legal || null_out || kind > fmi2Terminated {
            Expect::Refused
        } else if provided {
            Expect::Done(OK_ONLY)
        } else {
            Expect::Done(NOT_PROVIDED)
        };
        let names = [
            "fmi2GetStatus",
            "fmi2GetRealStatus",
            "fmi2GetIntegerStatus",
            "fmi2GetBooleanStatus",
            "fmi2GetStringStatus",
        ];
        let mut status_value: fmi2Status = 99;
        let mut real_value = f64::NAN;
        let mut int_value: i32 = -7;
        let mut string_value: fmi2String = null();
        let s = self.call(
            slot,
            format!("{}(kind={kind}, null_out={null_out})", names[which]),
            expect,
            |i| {
                let c = i.component();
                let api = i.api();
                // SAFETY: `c` is live; every out-pointer is NULL or our variable.
                unsafe {
                    match which {
                        0 => (api.get_status)(
                            c,
                            kind,
                            if null_out { null_mut() } else { &mut status_value },
                        ),
                        1 => (api.get_real_status)(
                            c,
                            kind,
                            if null_out { null_mut() } else { &mut real_value },
                        ),
                        2 => (api.get_integer_status)(
                            c,
                            kind,
                            if null_out { null_mut() } else { &mut int_value },
                        ),
                        3 => (api.get_boolean_status)(
                            c,
                            kind,
                            if null_out { null_mut() } else { &mut int_value },
                        ),
                        _ => (api.get_string_status)(
                            c,
                            kind,
                            if null_out { null_mut() } else { &mut string_value },
                        ),
                    }
                }
            },
        )?;
        if s != fmi2OK || !provided {
            return Ok(());
        }
        let wrong = match which {
            0 if status_value != run.last_step => Some(format!(
                "fmi2DoStepStatus = {status_value}, the last step gave {}",
                run.last_step
            )),
            1 if real_value.to_bits() != run.time.to_bits() => Some(format!(
                "fmi2LastSuccessfulTime = {real_value:e}, the last accepted step ended at {:e}",
                run.time
            )),
            3 if run.phase != Phase::Terminated && run.terminal.is_none() => None,
            3 if int_value
                != fmi2Boolean::from(
                    run.phase == Phase::Terminated || run.terminal == Some(true),
                ) =>
            {
                Some(format!(
                    "fmi2Terminated = {int_value} in phase {:?} (terminal step: {:?})",
                    run.phase, run.terminal
                ))
            }
            _ => None,
        };
        match wrong {
            Some(w) => Err(self.violation(w, Vec::new())),
            None => Ok(()),
        }
    }

    /// The functions this FMU does not provide, and fmi2CancelStep: always refused.
    fn unprovided(&mut self, slot: usize, src: &mut impl Source) -> Result<(), Violation> {
        let which = src.below(4);
        let f = [
            Function::CancelStep,
            Function::GetDirectionalDerivative,
            Function::SetRealInputDerivatives,
            Function::GetRealOutputDerivatives,
        ][which];
        let vr = [0u32, 1];
        let order = [1i32, 1];
        let mut out = [0.0f64; 2];
        let n = src.below(3);
        let null_arrays = src.chance(30);
        let s =
            self.call(slot, format!("{f:?}(n={n}, null={null_arrays})"), Expect::Refused, |i| {
                let c = i.component();
                let api = i.api();
                let vrp = if null_arrays { null() } else { vr.as_ptr() };
                let op = if null_arrays { null() } else { order.as_ptr() };
                let outp = if null_arrays { null_mut() } else { out.as_mut_ptr() };
                // SAFETY: `c` is live; arrays have 2 ≥ n elements or are NULL (never read by an
                // FMU that does not provide the function, which is what is checked).
                unsafe {
                    match which {
                        0 => (api.cancel_step)(c),
                        1 => (api.get_directional_derivative)(c, vrp, n, vrp, n, outp, outp),
                        2 => (api.set_real_input_derivatives)(c, vrp, n, op, outp),
                        _ => (api.get_real_output_derivatives)(c, vrp, n, op, outp),
                    }
                }
            })?;
        debug_assert_eq!(s, fmi2Error);
        Ok(())
    }

    /// A function called with a NULL component: fmi2Error (fmi2FreeInstance: nothing), no
    /// log line anywhere.
    fn null_component(&mut self, src: &mut impl Source) -> Result<(), Violation> {
        let which = src.below(30);
        let api = self.fmu.api;
        let c = null_mut();
        let vr = [0u32];
        let mut real = [0.0f64];
        let mut int = [0i32];
        let mut string: [fmi2String; 1] = [null()];
        let mut state: fmi2FMUstate = null_mut();
        let mut size = 0usize;
        let mut status_out: fmi2Status = 0;
        let bytes = [0u8; 4];
        let books: Vec<usize> = self.slots.iter().flatten().map(|t| t.inst.log().len()).collect();
        self.note(format!("NULL component, function #{which}"));
        self.stats.calls += 1;
        // SAFETY: a NULL component must be refused before anything is read; every other
        // pointer is valid anyway.
        let s = unsafe {
            match which {
                0 => (api.set_debug_logging)(c, fmi2True, 0, null()),
                1 => (api.setup_experiment)(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                2 => (api.enter_initialization_mode)(c),
                3 => (api.exit_initialization_mode)(c),
                4 => (api.terminate)(c),
                5 => (api.reset)(c),
                6 => (api.get_real)(c, vr.as_ptr(), 1, real.as_mut_ptr()),
                7 => (api.get_integer)(c, vr.as_ptr(), 1, int.as_mut_ptr()),
                8 => (api.get_boolean)(c, vr.as_ptr(), 1, int.as_mut_ptr()),
                9 => (api.get_string)(c, vr.as_ptr(), 1, string.as_mut_ptr()),
                10 => (api.set_real)(c, vr.as_ptr(), 1, real.as_ptr()),
                11 => (api.set_integer)(c, vr.as_ptr(), 1, int.as_ptr()),
                12 => (api.set_boolean)(c, vr.as_ptr(), 1, int.as_ptr()),
                13 => (api.set_string)(c, vr.as_ptr(), 1, string.as_ptr()),
                14 => (api.get_fmu_state)(c, &mut state),
                15 => (api.set_fmu_state)(c, state),
                16 => (api.free_fmu_state)(c, &mut state),
                17 => (api.serialized_fmu_state_size)(c, state, &mut size),
                18 => (api.serialize_fmu_state)(c, state, bytes.as_ptr().cast_mut().cast(), 0),
                19 => {
                    (api.de_serialize_fmu_state)(c, bytes.as_ptr().cast(), bytes.len(), &mut state)
                }
                20 => (api.get_directional_derivative)(
                    c,
                    vr.as_ptr(),
                    1,
                    vr.as_ptr(),
                    1,
                    real.as_ptr(),
                    real.as_mut_ptr(),
                ),
                21 => {
                    (api.set_real_input_derivatives)(c, vr.as_ptr(), 1, int.as_ptr(), real.as_ptr())
                }
                22 => (api.get_real_output_derivatives)(
                    c,
                    vr.as_ptr(),
                    1,
                    int.as_ptr(),
                    real.as_mut_ptr(),
                ),
                23 => (api.do_step)(c, 0.0, 1e-3, fmi2False),
                24 => (api.cancel_step)(c),
                25 => (api.get_status)(c, fmi2DoStepStatus, &mut status_out),
                26 => (api.get_real_status)(c, fmi2LastSuccessfulTime, real.as_mut_ptr()),
                27 => (api.get_integer_status)(c, fmi2DoStepStatus, int.as_mut_ptr()),
                28 => (api.get_boolean_status)(c, fmi2Terminated, int.as_mut_ptr()),
                _ => {
                    (api.free_instance)(c);
                    fmi2Error
                }
            }
        };
        if s != fmi2Error {
            return Err(self.violation(
                format!("function #{which} with a NULL component returned {}", status_name(s)),
                Vec::new(),
            ));
        }
        if !state.is_null() || size != 0 {
            return Err(self.violation(
                format!("function #{which} with a NULL component wrote an out-argument"),
                Vec::new(),
            ));
        }
        let now: Vec<usize> = self.slots.iter().flatten().map(|t| t.inst.log().len()).collect();
        if now != books {
            return Err(self.violation(
                format!("function #{which} with a NULL component logged into an instance"),
                Vec::new(),
            ));
        }
        Ok(())
    }

    // --- the sequence ---------------------------------------------------------------------

    /// One call, chosen by `src`.
    pub fn step(&mut self, src: &mut impl Source) -> Result<(), Violation> {
        let slot = if src.chance(75) { 0 } else { 1 };
        if self.slots[slot].is_none() {
            let good = src.chance(80);
            return self.instantiate(slot, src, good);
        }
        if src.chance(40) {
            return self.progress(slot, src);
        }
        match src.below(22) {
            0 => {
                let good = src.chance(20);
                self.instantiate(slot, src, good)
            }
            1 => {
                self.free(slot);
                Ok(())
            }
            2 => self.setup_experiment(slot, src, false),
            3 => self.lifecycle(slot, Function::EnterInitializationMode),
            4 => self.lifecycle(slot, Function::ExitInitializationMode),
            5 => self.lifecycle(slot, Function::Terminate),
            6 => self.lifecycle(slot, Function::Reset),
            7 | 8 => self.get_values(slot, src),
            9 | 10 => self.set_values(slot, src, false),
            11 | 12 => self.do_step(slot, src, false),
            13 => self.get_fmu_state(slot, src),
            14 => self.set_fmu_state(slot, src, false),
            15 => self.free_fmu_state(slot, src),
            16 => self.serialize(slot, src),
            17 => self.deserialize(slot, src, false),
            18 => self.set_debug_logging(slot, src),
            19 => self.get_status(slot, src),
            20 => self.unprovided(slot, src),
            _ => self.null_component(src),
        }
    }

    /// What a well-behaved master would do next in this phase.
    fn progress(&mut self, slot: usize, src: &mut impl Source) -> Result<(), Violation> {
        let has_states = !self.tracked(slot).states.is_empty();
        match self.phase(slot) {
            Phase::Instantiated => match src.below(4) {
                0 => self.set_values(slot, src, true),
                1 => self.setup_experiment(slot, src, true),
                _ => self.lifecycle(slot, Function::EnterInitializationMode),
            },
            Phase::InitializationMode => {
                if src.chance(30) {
                    self.set_values(slot, src, true)
                } else {
                    self.lifecycle(slot, Function::ExitInitializationMode)
                }
            }
            Phase::StepComplete => match src.below(10) {
                0..=2 => self.set_values(slot, src, true),
                3 if self.tracked(slot).states.len() < 6 => self.get_fmu_state(slot, src),
                4 => self.serialize(slot, src),
                5 if !self.blobs.is_empty() => self.deserialize(slot, src, true),
                _ => self.do_step(slot, src, true),
            },
            Phase::StepFailed | Phase::Terminated | Phase::Error
                if has_states && src.chance(70) =>
            {
                self.set_fmu_state(slot, src, true)
            }
            Phase::Fatal => {
                self.free(slot);
                Ok(())
            }
            _ => self.lifecycle(slot, Function::Reset),
        }
    }

    /// The end of a sequence: every live instance must recover through fmi2Reset and run
    /// again; then it is freed.
    pub fn finish(mut self) -> Result<Stats, Violation> {
        for slot in 0..2 {
            if self.slots[slot].as_ref().is_none_or(|t| t.run.phase == Phase::Fatal) {
                self.free(slot);
                continue;
            }
            self.lifecycle(slot, Function::Reset)?;
            let t = self.tracked(slot);
            let h = self.fmu.md.default_step.unwrap_or(1e-3);
            let start = self.fmu.md.default_start;
            let statuses = [
                t.inst.setup(None, start, None),
                t.inst.enter(),
                t.inst.exit(),
                t.inst.step(start, h),
                t.inst.step(start + h, h),
                t.inst.step(start + 2.0 * h, h),
            ];
            let (s, values) = t.inst.get_reals(&self.fmu.md.all(BaseType::Real));
            let log = t.inst.log().all();
            if statuses.iter().any(|&s| s > fmi2Warning)
                || s != fmi2OK
                || values.iter().any(|x| !x.is_finite())
            {
                let n = log.len();
                return Err(self.violation(
                    format!(
                        "the instance did not recover after fmi2Reset: statuses {:?}, read {}, values {values:?}",
                        statuses.map(status_name),
                        status_name(s)
                    ),
                    log[n.saturating_sub(10)..].to_vec(),
                ));
            }
            self.stats.recoveries += 1;
            self.free(slot);
        }
        self.stats.sequences += 1;
        Ok(self.stats)
    }
}

/// Two runs are the same state (times compared bit for bit).
fn runs_match(a: &Run, b: &Run) -> bool {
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

fn names(statuses: &[fmi2Status]) -> Vec<&'static str> {
    statuses.iter().map(|&s| status_name(s)).collect()
}

/// What the runtime must do with a (possibly altered) blob.
#[derive(Clone, Copy, Debug)]
enum Outcome {
    Accept,
    Refuse,
    /// A forged blob with a valid envelope whose model bytes were altered: the model may
    /// accept them (a different but valid state) or refuse them.
    Either,
}

fn random_bytes(src: &mut impl Source) -> Vec<u8> {
    let n = src.below(200);
    let mut b: Vec<u8> = (0..n).map(|_| src.byte()).collect();
    if src.chance(30) && b.len() >= 8 {
        b[..8].copy_from_slice(blob::MAGIC);
    }
    b
}

/// An altered copy of a valid blob, what was done, and what the runtime must do with it.
fn forge(base: &[u8], src: &mut impl Source) -> (Vec<u8>, &'static str, Outcome) {
    let mut b = base.to_vec();
    let layout = blob::layout(&b).expect("blobs in the pool are valid");
    let n = b.len();
    match src.below(16) {
        0 => {
            for _ in 0..1 + src.below(3) {
                let i = src.below(n);
                b[i] ^= 1 << src.below(8);
            }
            if b == base {
                b[0] ^= 1;
            }
            (b, "bits flipped", Outcome::Refuse)
        }
        1 => {
            b.truncate(src.below(n));
            (b, "truncated", Outcome::Refuse)
        }
        2 => {
            b.extend((0..1 + src.below(16)).map(|_| src.byte()));
            (b, "bytes appended", Outcome::Refuse)
        }
        3 => {
            let i = src.below(n);
            b[i] = b[i].wrapping_add(1 + src.below(255) as u8);
            (b, "one byte changed", Outcome::Refuse)
        }
        4 => (Vec::new(), "empty", Outcome::Refuse),
        5 => {
            // Forged: an arbitrary state-machine code.
            let code = src.below(10) as u8;
            b[layout.field(0)] = code;
            blob::reseal(&mut b);
            let ok = Phase::from_code(code).is_some();
            (b, "forged state code", if ok { Outcome::Accept } else { Outcome::Refuse })
        }
        6 => {
            let v = src.below(6) as u8;
            b[layout.field(1)] = v;
            blob::reseal(&mut b);
            (
                b,
                "forged last-step status",
                if v == 0 || v == 2 { Outcome::Accept } else { Outcome::Refuse },
            )
        }
        7 => {
            // Bits 0..2 are defined (stopTime set, tolerance set, terminal step); bit 3 is not.
            let flags = src.below(16) as u8;
            b[layout.field(2)] = flags;
            if src.chance(30) {
                b[layout.field(3)] = 1;
                blob::reseal(&mut b);
                return (b, "forged reserved byte", Outcome::Refuse);
            }
            blob::reseal(&mut b);
            (b, "forged flags", if flags <= 7 { Outcome::Accept } else { Outcome::Refuse })
        }
        8 | 9 => {
            let field = src.pick(&[4, 12, 20, 28]);
            let x = src.pick(&NASTY);
            let at = layout.field(field);
            b[at..at + 8].copy_from_slice(&x.to_bits().to_le_bytes());
            blob::reseal(&mut b);
            (b, "forged time field", if x.is_finite() { Outcome::Accept } else { Outcome::Refuse })
        }
        10 => {
            let at = layout.field(36);
            let m = layout.model_len as u64;
            let wrong = src.pick(&[m + 1, m.saturating_sub(1), 0, u64::MAX, 1 << 40]);
            b[at..at + 8].copy_from_slice(&wrong.to_le_bytes());
            blob::reseal(&mut b);
            (b, "forged model length", if wrong == m { Outcome::Accept } else { Outcome::Refuse })
        }
        11 => {
            let cut = 1 + src.below(layout.model_len.max(1));
            if blob::resize_model_bytes(&mut b, -(cut.min(layout.model_len) as isize)).is_none() {
                return (Vec::new(), "empty", Outcome::Refuse);
            }
            (b, "model bytes truncated (resealed)", Outcome::Refuse)
        }
        12 => {
            let _ = blob::resize_model_bytes(&mut b, 1 + src.below(16) as isize);
            (b, "model bytes extended (resealed)", Outcome::Refuse)
        }
        13 | 14 => {
            if layout.model_len < 8 {
                return (b, "as serialized", Outcome::Accept);
            }
            let at = layout.model_at + src.below(layout.model_len - 7);
            let x = src.pick(&NASTY);
            b[at..at + 8].copy_from_slice(&x.to_bits().to_le_bytes());
            blob::reseal(&mut b);
            (b, "model bytes overwritten (resealed)", Outcome::Either)
        }
        _ => {
            if layout.model_len == 0 {
                return (b, "as serialized", Outcome::Accept);
            }
            let at = layout.model_at + src.below(layout.model_len);
            b[at] ^= 1 << src.below(8);
            blob::reseal(&mut b);
            (b, "model bit flipped (resealed)", Outcome::Either)
        }
    }
}

/// The longest sequence a byte input can drive (bounds the work of one fuzzer input).
pub const MAX_CALLS_PER_INPUT: usize = 2000;

/// One sequence of at most `max_calls` calls drawn from `src`, then the recovery check.
pub fn run_sequence(
    fmu: &'static Fmu,
    case: &'static Case,
    src: &mut impl Source,
    max_calls: usize,
) -> Result<Stats, Violation> {
    let mut m = Master::new(fmu, case);
    m.instantiate(0, src, true)?;
    for _ in 0..max_calls {
        if src.exhausted() {
            break;
        }
        m.step(src)?;
    }
    m.finish()
}

/// `count` sequences from the seeds `first_seed..`, each of 1 to `max_calls` calls. The
/// error names the seed that failed (rerun it with `count = 1`).
pub fn run_seeds(
    fmu: &'static Fmu,
    case: &'static Case,
    first_seed: u64,
    count: u64,
    max_calls: usize,
) -> Result<Stats, (u64, Violation)> {
    let mut total = Stats::default();
    for seed in first_seed..first_seed + count {
        let mut src = Prng::new(seed);
        let n = 1 + src.below(max_calls);
        let stats = run_sequence(fmu, case, &mut src, n).map_err(|v| (seed, v))?;
        total.add(&stats);
    }
    Ok(total)
}

/// The libFuzzer entry: the input bytes are the decisions of one sequence.
pub fn run_bytes(fmu: &'static Fmu, case: &'static Case, data: &[u8]) -> Result<Stats, Violation> {
    run_sequence(fmu, case, &mut Bytes::new(data), MAX_CALLS_PER_INPUT)
}
