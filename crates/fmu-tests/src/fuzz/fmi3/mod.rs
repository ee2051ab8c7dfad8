//! The FMI 3.0 part of the hostile master of [`crate::fuzz`]: random call sequences against
//! a loaded FMI 3.0 FMU, checked call by call against a model of what the FMI 3.0 standard
//! (and the runtime's documented choices) allow, with its own oracle ([`oracle`]: the
//! Co-Simulation state machine of FMI 3.0, encoded independently of the runtime's masks).
//! What both versions share is in [`crate::fuzz`] (the master's slots and state pointers,
//! the checked call, the life cycle, the experiment, the FMU-state calls, the sequence loop,
//! the time rule, the experiment rule, the mutations of a serialized state — the envelope
//! of both runtimes is one format —, the statistics, the sequence drivers).
//!
//! Every decision is drawn from a [`Source`](crate::source::Source): a seeded PRNG in CI,
//! the input bytes under libFuzzer. A sequence works on two instance slots and mixes a well-behaved master's
//! progress (instantiate, enter and exit initialization, step, save and restore states)
//! with hostile calls: fmi3InstantiateCoSimulation with bad tokens, NULL and non-UTF-8
//! names, odd resource paths, a NULL logger, eventModeUsed and earlyReturnAllowed true,
//! requiredIntermediateVariables (also NULL with a count); fmi3EnterInitializationMode with
//! non-finite or negative tolerances and start times, stop before start; every function in
//! every state, also all of those the FMU does not provide (Model Exchange, Scheduled
//! Execution, event mode, clocks, configuration mode, derivatives, dependencies) and the
//! getters and setters of the types it has no variable of; fmi3Get/Set of Float64, Int32,
//! Boolean and String with value-reference arrays that mix arrays, scalars and `time`,
//! nValues too small or too large, unknown value references and those of another type,
//! NULL arrays with non-zero counts, NaN, ±Inf, huge and out-of-[min, max] values, boolean
//! bytes 2..255, Strings NULL, long or not UTF-8; fmi3DoStep under the time rule (starts up
//! to 1e300, t + h == t, skipped and repeated intervals) with NULL out-pointers;
//! fmi3SetDebugLogging with unknown, NULL and non-UTF-8 categories; FMU states with
//! foreign, stale and made-up pointers and forged blobs; and every function with a NULL
//! instance. Scalar boolean arguments other than 0 and 1 are sent only under
//! [`oracle::STRICT_SCALAR_BOOLEANS`].
//!
//! # What is checked after every call (the oracle)
//!
//! 1. The call returns (no crash), the status is fmi3OK, fmi3Warning, fmi3Discard or
//!    fmi3Error (never fmi3Fatal: nothing is shared between instances), and a call the
//!    master must expect to be refused — not allowed in the current state ([`allowed`]),
//!    or with invalid arguments — returns fmi3Error and leaves every value as it was, bit
//!    for bit; so does a setter the model refuses. fmi3Discard only from fmi3DoStep.
//! 2. Logging: every line has a category of the modelDescription and a message, none is
//!    more severe than the status returned, none below fmi3Error is in a category that is
//!    off (FMI 3.0 §2.3.1: with `loggingOn = false` every category is off and only errors
//!    arrive, until fmi3SetDebugLogging switches some on), and every non-OK status comes
//!    with a line of that status (fmi3Error always; fmi3Warning and fmi3Discard while
//!    their categories are on); a refused instantiation logs an error (so do an
//!    instanceName that is NULL or blank and eventModeUsed = true, which are refused); a
//!    refused function that is not provided names itself.
//! 3. Every Float64 read with fmi3OK is finite (all of them, after every call that may
//!    change values), Booleans are 0 or 1, no getter writes beyond nValues, no refused
//!    call writes an out-argument.
//! 4. fmi3DoStep: accepted ⇒ eventHandlingNeeded, earlyReturn and terminateSimulation
//!    false and lastSuccessfulTime = t + h exactly; fmi3Discard ⇒ no value changed and
//!    lastSuccessfulTime = the end of the last accepted step; terminateSimulation = true ⇒
//!    every further fmi3DoStep is refused until fmi3Terminate, fmi3SetFMUState (of a state
//!    taken before) or fmi3Reset.
//! 5. FMU states: a serialized state holds the state machine state, times and terminal
//!    flag it was taken with; fmi3SetFMUState and an accepted deserialization restore
//!    them; a forged blob is accepted only if its envelope and runtime fields make a valid
//!    state, and a restored state holds only values the setters would accept.
//! 6. At the end of a sequence every live instance recovers through fmi3Reset: a fresh
//!    initialization and three steps succeed with finite values.
//!
//! # Modules
//!
//! - [`oracle`]: the state table, the tracked run, statistics, violations;
//! - `master`: what FMI 3.0 contributes to [`crate::fuzz::Master`]
//!   ([`crate::fuzz::Hostile`]: the state table and runs, the version's own draws of a
//!   sequence, the well-behaved progress of a state, the recovery at the end);
//! - `lifecycle`: instantiation, fmi3EnterInitializationMode, fmi3SetDebugLogging;
//! - `values`: fmi3Get/Set of every type, and the reads of every value the oracle makes;
//! - `stepping`: fmi3DoStep;
//! - `others`: the functions not provided, and the NULL instance.

// The fmi3 enumerators keep their C names, also in patterns.
#![allow(non_upper_case_globals)]

mod lifecycle;
mod master;
pub mod oracle;
mod others;
mod stepping;
mod values;

pub use oracle::{Run, STRICT_SCALAR_BOOLEANS, State, allowed};
pub use others::not_provided;
