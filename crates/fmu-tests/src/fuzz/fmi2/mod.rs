//! A hostile FMI master: random call sequences against a loaded FMU, checked call by call
//! against a model of what the FMI 2.0 standard (and the runtime's documented choices)
//! allow.
//!
//! This module is the FMI 2.0 part of [`crate::fuzz`]: its state table and its own calls.
//! What both versions share (the master's slots and state pointers, the checked call, the
//! life cycle, the experiment, the FMU-state calls, the sequence loop, the time rule
//! ([`crate::fuzz::step_is_valid`]), the experiment rule, the rule for a restored state's
//! times ([`crate::fuzz::times_are_valid`]), the forgeries of a serialized state, the
//! statistics and violations, the sequence drivers) is there.
//!
//! Every decision is drawn from a [`Source`](crate::source::Source): a seeded PRNG in CI,
//! the input bytes under libFuzzer. A sequence works on two instance slots (so that states and pointers of one
//! instance can be handed to the other) and mixes a well-behaved master's progress
//! (instantiate, set up, initialize, step, roll back) with hostile calls: value references
//! in and out of range, NULL arrays with a non-zero count, NULL out-pointers and NULL
//! components, NaN, ±Inf, huge, tiny and negative values, values at and one ulp beyond the
//! declared bounds, fmi2Boolean arguments from 2 to 255 and beyond, negative, zero,
//! subnormal, huge (1e308) and unrepresentable step sizes (t + h == t) at start times up to
//! 1e300, communication points that skip or repeat an interval, every function in every
//! state, non-ASCII and percent-encoded resource locations, foreign, stale and made-up
//! FMU-state pointers, and serialized states with flipped bits, truncations, appended
//! bytes, and forged contents behind a recomputed checksum (stopTime before now,
//! tolerance ≤ 0, time before startTime, hostile model bytes).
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
//!    variable not settable now, a non-finite or out-of-[min, max] value, an fmi2Boolean
//!    other than 0 or 1, an invalid experiment ([`crate::fuzz::experiment_is_valid`]), a step the time
//!    rule refuses ([`crate::fuzz::step_is_valid`]: t + h must advance t by at least two ulps, and the
//!    communication point must be the instance time within a tolerance that does not grow
//!    with |t|), a state that is not the instance's own, a corrupted blob or one whose
//!    runtime fields make no valid state ([`saved_is_valid`]), …) — returns fmi2Error and
//!    leaves the instance as it was. A status kind a status function does not provide gives
//!    fmi2Discard, from every status function alike.
//! 3. Logging: every non-OK status comes with at least one logged line of that status for
//!    that instance (fmi2Error and fmi2Fatal always; fmi2Warning and fmi2Discard when the
//!    master has their category `logStatusWarning`/`logStatusDiscard` switched on, which
//!    this runtime does by default, and for everything with loggingOn), no line below
//!    fmi2Error is in a category that is off (FMI 2.0 §2.1.5), no line is more severe than
//!    the status returned, and every line carries the instance's name and a category of the
//!    modelDescription. An instanceName that is NULL or blank is refused with an error.
//! 4. Every Real read with fmi2OK/fmi2Warning is finite (also fmi2LastSuccessfulTime),
//!    checked on every Real after every call that may change values; Booleans are 0 or 1.
//!    A runtime that refuses to show a non-finite value (fmi2Error from a valid
//!    fmi2GetReal, instance to Error) is right to, but the model then computed a
//!    non-finite value: that is a violation too.
//! 5. Time keeping and FMU states are tracked: fmi2LastSuccessfulTime is exactly the end of
//!    the last accepted step, a refused step (fmi2Discard) leaves every value bit for bit as
//!    it was, fmi2SetFMUstate and an accepted fmi2DeSerializeFMUstate restore the state
//!    machine state stored in the blob, a restored state holds only values the setters
//!    would accept (every settable variable within its declared bounds), fmi2Instantiate
//!    creates an instance whatever the resource location (these FMUs need none), and an
//!    error of the model puts the instance into
//!    the Error state, after which the calls that state does not allow are refused
//!    ("reports Error consistently").
//! 6. At the end of a sequence every live instance must recover: fmi2Reset, a fresh
//!    initialization and three steps succeed with finite outputs; then it is freed (once).
//!
//! Everything above is enforced without exception. The two bugs found this way (extreme
//! parameter values that overflowed derived values, forged FMU states with NaN model bytes)
//! are fixed; `crates/fmu-tests/tests/known_bugs.rs` keeps their tests as regression tests.

//!
//! # Modules
//!
//! - [`oracle`]: what the master believes (the FMI 2.0 Co-Simulation state table, the
//!   tracked run of an instance, the expected statuses);
//! - `master`: what FMI 2.0 contributes to [`crate::fuzz::Master`] ([`crate::fuzz::Hostile`]:
//!   the state table and runs, the version's own draws of a sequence, the well-behaved
//!   progress of a phase, the recovery at the end);
//! - `lifecycle`: instantiation, fmi2SetupExperiment, enter/exit initialization, terminate,
//!   reset;
//! - `values`: fmi2Get/Set of every type and the value snapshots the oracle compares;
//! - `stepping`: fmi2DoStep;
//! - `status`: fmi2SetDebugLogging, the status functions, the functions not provided, and
//!   every function with a NULL component.

// The fmi2 enumerators keep their C names, also in patterns.
#![allow(non_upper_case_globals)]

mod lifecycle;
mod master;
pub mod oracle;
mod status;
mod stepping;
mod values;

pub use oracle::{Phase, Run, allowed, is_boolean, saved_is_valid};
