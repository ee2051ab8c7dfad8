//! `fmi-runtime`: the FMI 2.0 and FMI 3.0 Co-Simulation runtime of an FMU written in Rust.
//!
//! An FMU crate implements [`Model`] once and exports the C API of a version with
//! [`export_fmi2!`] or [`export_fmi3!`], or of both from one library with [`export_fmi!`].
//! Everything that is the same in both standards is written once, at the top of this crate;
//! a version module ([`fmi2`], [`fmi3`]) holds only what differs: the C types and
//! signatures, the state table, the status enums, the delivery of log messages, the
//! version's export table.
//!
//! | module       | what                                                                  |
//! |--------------|-----------------------------------------------------------------------|
//! | [`model`]    | the [`Model`] trait and its types ([`ModelError`], [`Log`], ...)      |
//! | [`version`]  | the [`version::Version`] trait: what distinguishes one FMI version    |
//! | [`fmi`]      | one instance, [`fmi::Instance<M, V>`], generic over the version       |
//! | [`shim`]     | the C-ABI shims of the functions both versions share                  |
//! | [`fmi2`], [`fmi3`] | per version: C types, state table, status enums, what only it does, export macro |
//! | [`names`]    | the one list of exported function names per FMI version               |
//! | `export`     | the machinery of the export tables (one entry per C function)         |
//! | [`index`]    | the compile-time value-reference index per base type ([`vr_index!`])  |
//! | [`access`]   | which variable may be set in which [`access::Phase`], min/max checks  |
//! | [`instance`] | the version-neutral core: model, time rule, FMU states, restore path  |
//! | [`fmu_state`] | the FMU-state functions of [`fmi::Instance`] (get, set, free, size, serialize, deserialize) |
//! | [`codec`]    | fields of a model's serialized state                                  |
//! | [`blob`]     | the envelope of a serialized FMU state                                |
//! | [`log`]      | categories, filtering, delivery through the version's [`log::Deliver`]  |
//! | [`machine`]  | the state-machine engine: allowed-state masks, in-call flag, firewall |
//! | [`entry`]    | the in-call flag: calls from inside a call on one instance are refused |
//! | [`resource`] | the resources folder: FMI 2.0 URI, FMI 3.0 path                       |
//! | [`ffi`]      | the master's arrays as slices                                         |
//! | [`firewall`] | the panic firewall                                                    |
//! | [`time`]     | the time rule of the step functions                                   |
//! | [`text`]     | numbers in messages                                                   |
//! | `declared_ranges` | test support (feature `test-support`): the walk over declared min/max |
//!
//! There is no global mutable state: an instance is one value that owns everything of it.
//!
//! # How a version module uses the shared parts
//!
//! 1. **Export macro.** `export_fmiN!(MyModel)` implements [`index::Indexed`] for the
//!    model with `const VR_INDEX = &fmi_runtime::vr_index!(<MyModel as Model>::INTERFACE)`
//!    and emits the `extern "C"` functions of its table through `export`, each forwarding to
//!    a generic function of the version's `abi`, or of [`shim`] where both versions share
//!    it. (`Indexed` is implemented once per
//!    type: a crate that exports both versions from one library invokes [`export_fmi!`].)
//! 2. **State machine.** The version module keeps its own states and allowed-state masks per
//!    function (they differ between the versions), and implements [`blob::Machine`] for
//!    what an FMU state saves of them (two bytes and the blob's magic). It maps each state
//!    onto an [`access::Phase`] (or none) for the settable masks of the index: a variable
//!    may be set when `slot.settable & phase.bit() != 0`.
//! 3. **Instance.** An instance is one [`fmi::Instance<M, V>`]: a [`instance::Core`]
//!    (model, [`instance::Clock`], the version's state machine, owned FMU states), a
//!    [`log::LogSink`] over the version's [`log::Deliver`] (FMI 2.0: the variadic logger
//!    with `"%s"`; FMI 3.0: `fmi3LogMessageCallback`), the instance context and the string
//!    buffer. What both standards do alike (lifecycle, debug logging, FMU states, the
//!    failure mapping, the string buffers) is written once there; a version module adds an
//!    `impl Instance<M, Fmi2>` (or `Fmi3`) block with only what it does differently. The
//!    pointer handed to the master points at an [`entry::Entry`] around the instance: every
//!    function enters through it, so that a call from inside a call on the same instance
//!    (from the master's logger) is refused. Each function checks its mask, calls the
//!    core, and maps the [`instance::Refusal`]: outside a step `Error` → Error status with
//!    the state unchanged, any other → Error status and the version's error state; in a
//!    step `Discard` → Discard; `Terminal` → Discard plus "terminated" (FMI 3.0:
//!    `terminateSimulation = true`). The message is logged with the function's name in
//!    front (`"fmi3DoStep: " + message`).
//! 4. **Value references.** FMI 2.0 value references are the per-type ones of the index,
//!    which is also what every [`Model`] method takes. FMI 3.0 numbers variables uniquely
//!    (an array is one variable with one value reference); its runtime maps each of its
//!    value references onto the variable of the table and the per-type range of its
//!    elements (`VrIndex::of(ty)` and the slot's `var`/`element`), and calls the model with
//!    the per-type value reference of each element.
//! 5. **Values.** The same rules for every setter and for every restored state:
//!    [`access::within_bounds`] / [`access::check_bounds`], finiteness, and the model's own
//!    checks.
//! 6. **Panics.** Every exported function runs its body through [`firewall::catch`]; a panic
//!    puts the instance into the error state and is reported through the master's logger.

pub mod access;
pub mod blob;
pub mod codec;
#[cfg(feature = "test-support")]
pub mod declared_ranges;
pub mod entry;
#[doc(hidden)]
pub mod export;
pub mod ffi;
pub mod firewall;
pub mod fmi;
pub mod fmi2;
pub mod fmi3;
pub mod fmu_state;
pub mod index;
pub mod instance;
pub mod log;
pub mod machine;
pub mod me;
pub mod model;
pub mod names;
pub mod resource;
pub mod shim;
/// Numbers in messages: the one formatter of the workspace, shared with the model
/// tables' refusals (`model_description::binding`).
pub use model_description::text;
pub mod time;
pub mod version;

pub use model::*;
pub use model_description;
