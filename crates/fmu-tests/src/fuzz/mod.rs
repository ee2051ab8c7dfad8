//! Hostile FMI masters: random call sequences against a loaded FMU, checked call by call
//! against a model of what the standard (and the runtime's documented choices) allow — one
//! framework over the FMI version.
//!
//! Written once, over the version: the [`Master`] with its two instance slots, trace,
//! FMU-state pointers (own, foreign, stale, made-up) and serialized states; the checked
//! call every call on an instance goes through (`Master::call`: status, log lines,
//! unchanged values after a refusal, no refusal by the state machine where the table
//! allows the call); the life cycle without arguments, the experiment, SetDebugLogging,
//! the FMU-state functions (get, set, free, size, serialize, deserialize), the sequence
//! loop ([`Master::step`]) and the recovery at its end ([`Master::finish`]); the [`Stats`]
//! of a run and the [`Violation`] that ends one; what a call must do (`Expect`); the
//! sequence drivers [`run_sequence`], [`run_seeds`] and [`run_bytes`]; the [`rules`] both
//! runtimes share (the time rule, the experiment rule, the rule for a restored state's
//! times, the hostile values); and the forgeries of a serialized state ([`Mutation`], on
//! either runtime's magic).
//!
//! Each version contributes, through [`Hostile`], its oracle — its own state table, encoded
//! independently of the runtime ([`fmi2::allowed`], [`fmi3::allowed`]), and its [`Belief`]
//! about a run — its constants, and its own calls ([`Instantiation`], [`Values`],
//! [`Stepping`], [`Hostile::own_call`]): [`fmi2`] drives the FMI 2.0 binaries, [`fmi3`] the
//! FMI 3.0 ones (their documentation lists what is sent and what is checked).
//!
//! Every decision is drawn from a [`Source`]: a seeded PRNG in CI, the input bytes under
//! libFuzzer. The same seeds give the same statistics within a process; across builds they
//! may differ a little, because a freed FMU state's address (which the master keeps to
//! hand back as a stale pointer) can be reused by the allocator for a new state, which the
//! oracle then rightly takes as the instance's own: the draws follow the heap layout.

use std::fmt;

use crate::blob::Format;
use crate::cases::Case;
use crate::fmu::{Fmi, Fmu};
use crate::instance::{Instance, Record};
use crate::source::{Bytes, Prng, Source};
use values::{CStrings, SetArgs};

pub mod fmi2;
pub mod fmi3;
pub(crate) mod forge;
mod master;
pub mod rules;
mod states;
pub mod values;

pub use forge::Mutation;
pub use master::{Master, Tracked};
pub(crate) use rules::NASTY;
pub use rules::{
    experiment_is_valid, point_tolerance, step_is_valid, times_are_valid, tolerance_is_taken, ulp,
};

/// What a version contributes to the hostile master: its oracle (the state table, what the
/// master believes about a run, what a serialized state holds, read independently of the
/// runtime), its constants, and the calls of a sequence that are the version's own. The
/// calls both versions make alike (the checked call, the life cycle without arguments, the
/// FMU-state functions, the sequence loop and its recovery) are written once over this trait
/// in [`Master`]; the version's calls are its [`Instantiation`], [`Values`] and [`Stepping`].
pub trait Hostile: Fmi + Instantiation + Values + Stepping {
    /// What the master believes about an instance's run (or a saved state's).
    type Run: Belief;
    /// The version's state table: may a function of the row be called where the run is?
    const STATE_TABLE: fn(Function, &Self::Run) -> bool;
    /// The option of `fmu-hostile-master` that selects this version (with its space).
    const FLAG: &'static str;
    /// Start times of a hostile experiment.
    const START_TIMES: &'static [f64];
    /// How far after the start a hostile experiment stops.
    const STOP_OFFSETS: &'static [f64];
    /// The runtime's serialized-state format (its magic and state codes).
    const FORMAT: Format;
    /// Whether the FMI 2.0 master replaces half of the forgeries that came out empty by random
    /// bytes (the FMI 3.0 one sends them as they are; both are refused).
    const REPLACE_EMPTY_FORGERIES: bool;

    /// What the serialized state `bytes` holds: `None` if its envelope is not one of this
    /// runtime's, `Err` (the fields shown) if its runtime fields make no valid state.
    fn saved_run(bytes: &[u8]) -> Option<Result<Self::Run, String>>;
    /// The life-cycle call `which` (no arguments: one of the rows above, or a version's own)
    /// on `inst`.
    fn lifecycle_call(inst: &Instance<Self>, which: Function) -> u32;
    /// What `which` may return when the state table allows it.
    fn lifecycle_outcomes(which: Function) -> &'static [u32];
    /// Where an accepted life-cycle call `which` leaves `run` (`fresh`: a reset's run).
    fn after_lifecycle(run: &mut Self::Run, which: Function, fresh: Self::Run);
    /// Where a model failure (`status` Error or Fatal from a call with valid arguments)
    /// leaves `run`.
    fn after_failure(run: &mut Self::Run, status: u32);
    /// Where an accepted experiment ([`Hostile::EXPERIMENT`]) leaves `run`.
    fn take_experiment(run: &mut Self::Run, start: f64, stop: Option<f64>);
    /// Is the instance lost (FMI 2.0's Fatal): not worth a call, not to be recovered?
    fn lost(run: &Self::Run) -> bool;
    /// The row and the field of the function table of the call that takes the experiment
    /// (fmi2SetupExperiment, fmi3EnterInitializationMode).
    const EXPERIMENT: (Function, &'static str);
    /// A toleranceDefined or stopTimeDefined flag for a value that is (`is`) or is not given:
    /// mostly 0 or 1, unless `good` now and then another byte.
    fn defined_flag(src: &mut impl Source, good: bool, is: bool) -> i32;
    /// The experiment call on `inst` with the flags `defined` (toleranceDefined,
    /// stopTimeDefined, cast to the version's boolean).
    fn experiment_call(
        inst: &Instance<Self>,
        defined: [i32; 2],
        tolerance: f64,
        start: f64,
        stop: f64,
    ) -> u32;
    /// SetDebugLogging on `inst` with `on` (cast to the version's boolean) and the category
    /// names `names` (as a NULL array, with their count, if `null_array`).
    fn set_logging(inst: &Instance<Self>, on: i32, names: &CStrings, null_array: bool) -> u32;

    /// What a well-behaved master would do next where the instance in `slot` is.
    fn progress(m: &mut Master<Self>, slot: usize, src: &mut impl Source) -> Checked;
    /// The draws `which` of [`Master::step`] that make the version's own calls (the
    /// experiment and the entry into initialization mode, fmi3SetDebugLogging or
    /// fmi2SetDebugLogging, the status functions or the functions not provided, a NULL
    /// instance).
    fn own_call(m: &mut Master<Self>, slot: usize, which: usize, src: &mut impl Source) -> Checked;
    /// After fmi2Reset/fmi3Reset at the end of a sequence: a fresh initialization and three
    /// steps must succeed with finite values.
    fn recover(m: &mut Master<Self>, slot: usize) -> Checked;
}

/// What the master believes about an instance's run (or a saved state's), in a version's
/// terms: where it is in the version's state table, its times, ….
pub trait Belief: Copy + fmt::Debug {
    /// A new instance's run, at the default start time `start`.
    fn fresh(start: f64) -> Self;
    /// Is it the same state as `other` (times compared bit for bit)?
    fn matches(&self, other: &Self) -> bool;
}

/// The version's instantiation (its arguments differ): fmi2Instantiate,
/// fmi3InstantiateCoSimulation.
pub trait Instantiation: Fmi {
    /// Instantiates into `slot` (freeing what is there), with hostile arguments unless
    /// `good`.
    fn create(m: &mut Master<Self>, slot: usize, src: &mut impl Source, good: bool) -> Checked
    where
        Self: Hostile;
}

/// The version's getters and setters, and the reads the oracle makes.
pub trait Values: Fmi {
    /// The variable type of the master's well-behaved Real/Float64 inputs and parameters.
    const FLOAT: Self::Type;
    /// The variable type of Integer/Int32 values.
    const INTEGER: Self::Type;
    /// The variable type of Boolean values.
    const BOOLEAN: Self::Type;
    /// The percentage of hostile draws of a value that keep near the start value anyway.
    const KEEP_START: usize;
    /// The special Integer (Int32) values a hostile draw picks from.
    const INTEGERS: &'static [i32];
    /// The version's Boolean as a setter sends it (fmi2Boolean, fmi3Boolean as a byte).
    type Bool: Copy + fmt::Debug;
    /// The strings a setter sends (`None`: NULL): the first [`Values::TEXTS_ACCEPTED`] are
    /// accepted, the others must be refused.
    const TEXTS: &'static [Option<&'static [u8]>];
    const TEXTS_ACCEPTED: usize;
    /// The prefix of the setters' names (`"fmi2Set"`, `"fmi3Set"`), for the trace.
    const SET: &'static str;
    /// A Boolean a hostile setter sends: mostly false or true, else another value.
    fn draw_bool(src: &mut impl Source) -> Self::Bool;
    /// Must a setter refuse the Boolean `b`?
    fn bool_refused(b: Self::Bool) -> bool;
    /// The setter of type `ty` (FLOAT, INTEGER, BOOLEAN or a String) on `inst`, with the
    /// arguments `args` (it passes the values of its type).
    ///
    /// # Safety
    /// Each pointer of `args` is NULL or valid for its count.
    unsafe fn set_raw(inst: &Instance<Self>, ty: Self::Type, args: SetArgs<Self>) -> u32;
    /// A getter of a type drawn by `src`, with valid or hostile arguments.
    fn get_values(m: &mut Master<Self>, slot: usize, src: &mut impl Source) -> Checked
    where
        Self: Hostile;
    /// A setter, with well-behaved values if `sane`.
    fn set_values(m: &mut Master<Self>, slot: usize, src: &mut impl Source, sane: bool) -> Checked
    where
        Self: Hostile;
    /// Every Real/Float64, Integer/Int32 and Boolean value as bits, in table order, if values
    /// can be read where the instance is (`None` if not, or where the version's reads have
    /// judged a refusal already); every read is checked.
    fn snapshot(m: &mut Master<Self>, slot: usize) -> Result<Option<Vec<u64>>, Violation>
    where
        Self: Hostile;
    /// After a call that may change values: the values that can be read now are checked.
    fn check_now(m: &mut Master<Self>, slot: usize) -> Checked
    where
        Self: Hostile;
    /// The values of `vrs` (of type `ty`, FLOAT or INTEGER) as numbers, element by element;
    /// `None` where the version's reads have judged a refusal already.
    fn numbers(inst: &Instance<Self>, ty: Self::Type, vrs: &[u32]) -> Option<Vec<f64>>;
}

/// The version's communication step: fmi2DoStep, fmi3DoStep (with its out-arguments).
pub trait Stepping: Fmi {
    /// A step from the instance's time, by the default step size if `good`.
    fn do_step(m: &mut Master<Self>, slot: usize, src: &mut impl Source, good: bool) -> Checked
    where
        Self: Hostile;
}

/// The groups of FMI functions that share a row of a state table, of either version. Each
/// version's table ([`fmi2::allowed`], [`fmi3::allowed`]) answers every row: it refuses the
/// rows of functions the version does not have.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Function {
    SetDebugLogging,
    Reset,
    /// FMI 2.0 (FMI 3.0 passes the experiment to fmi3EnterInitializationMode).
    SetupExperiment,
    EnterInitializationMode,
    ExitInitializationMode,
    Terminate,
    Get,
    Set,
    FmuState,
    DoStep,
    /// FMI 2.0's derivative functions, fmi2CancelStep and the status functions.
    GetDirectionalDerivative,
    SetRealInputDerivatives,
    GetRealOutputDerivatives,
    CancelStep,
    GetStatus,
    /// FMI 3.0: every function of what the FMU does not provide (Model Exchange, Scheduled
    /// Execution, event mode, clocks, configuration mode, derivatives, dependencies,
    /// fmi3EnterStepMode).
    NotProvided,
}

/// What a checked call (or a step of a sequence) comes to: nothing, or the violation that
/// ends the sequence.
pub type Checked = Result<(), Violation>;

/// A broken expectation, with what led to it.
#[derive(Debug)]
pub struct Violation {
    pub what: String,
    /// The last calls of the sequence, oldest first.
    pub trace: Vec<String>,
    /// What the instance logged during the offending call.
    pub log: Vec<Record>,
    /// The version's status names, for the log.
    pub(crate) status_name: fn(u32) -> String,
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
            // An FMI 3.0 logger is not given the instance name.
            let instance =
                if r.instance.is_empty() { String::new() } else { r.instance.clone() + " " };
            let status = (self.status_name)(r.status);
            writeln!(f, "  [{instance}{status} {}] {}", r.category, r.message)?;
        }
        Ok(())
    }
}

/// Counts of what a fuzz run did, to show that it reached deep states.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Stats {
    pub sequences: u64,
    pub calls: u64,
    /// Returned statuses, indexed by status (OK … Fatal, and FMI 2.0's Pending; a version
    /// counts the enumerators of its [`Fmi::STATUS`]).
    pub statuses: [u64; 6],
    /// Calls the oracle predicted to be refused (all returned Error).
    pub refused: u64,
    pub steps_ok: u64,
    /// Discarded steps (FMI 3.0: with terminateSimulation = false, a smaller step may
    /// succeed).
    pub steps_discarded: u64,
    /// FMI 3.0: fmi3Discard with terminateSimulation = true (0 in FMI 2.0).
    pub steps_terminal: u64,
    /// Model errors: Error from a call with valid arguments.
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
pub enum Expect {
    /// Refused: Error, nothing changes.
    Refused,
    /// Carried out: one of these statuses.
    Done(&'static [u32]),
    /// A setter with valid arguments: carried out (OK, Warning), or refused by the model
    /// with Error, which then changes nothing (values and state as they were: the runtime
    /// puts back what the call stored). Never Discard.
    SetOrRefused,
}

/// Only OK (fmi2OK and fmi3OK are both 0).
pub(crate) const OK_ONLY: &[u32] = &[0];
/// Accepted (OK) or refused (Error: fmi2Error and fmi3Error are both 3).
pub(crate) const ACCEPT_OR_REFUSE: &[u32] = &[0, 3];
const _: () = assert!(crate::fmi2::types::fmi2OK == 0 && crate::fmi3::types::fmi3OK == 0);
const _: () = assert!(crate::fmi2::types::fmi2Error == 3 && crate::fmi3::types::fmi3Error == 3);

/// A status's severity: both versions order their statuses by severity up to Fatal (4);
/// anything beyond (FMI 2.0's Pending, a number that is no status) is not a severity.
pub(crate) fn severity(s: u32) -> u32 {
    if s <= 4 { s } else { u32::MAX }
}

/// The names of `statuses`, for messages.
pub(crate) fn names<V: Fmi>(statuses: &[u32]) -> Vec<String> {
    statuses.iter().map(|&s| V::status_name(s)).collect()
}

/// The longest sequence a byte input can drive (bounds the work of one fuzzer input).
pub const MAX_CALLS_PER_INPUT: usize = 2000;

/// One sequence of at most `max_calls` calls drawn from `src`, then the recovery check.
pub fn run_sequence<V: Hostile>(
    fmu: &'static Fmu<V>,
    case: &'static Case<V>,
    src: &mut impl Source,
    max_calls: usize,
) -> Result<Stats, Violation> {
    let mut m = Master::new(fmu, case);
    V::create(&mut m, 0, src, true)?;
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
pub fn run_seeds<V: Hostile>(
    fmu: &'static Fmu<V>,
    case: &'static Case<V>,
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
pub fn run_bytes<V: Hostile>(
    fmu: &'static Fmu<V>,
    case: &'static Case<V>,
    data: &[u8],
) -> Result<Stats, Violation> {
    run_sequence(fmu, case, &mut Bytes::new(data), MAX_CALLS_PER_INPUT)
}
