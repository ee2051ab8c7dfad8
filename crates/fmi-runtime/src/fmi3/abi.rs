//! The generic implementations behind the exported fmi3 functions (FMI 3.0 §2.3, §4)
//! whose signatures or rules are FMI 3.0's own; those of the functions both versions share
//! are in [`crate::shim`].
//!
//! [`crate::export_fmi3!`] emits, for a model type `M`, one `#[unsafe(no_mangle)] extern "C"`
//! function per name of `fmi3Functions.h` that calls the function here (or in
//! [`crate::shim`]) with `M`. Every function:
//! 1. returns fmi3Error (without logging: there is no logger) for a NULL `fmi3Instance`;
//! 2. checks the state machine ([`crate::fmi3::state`]): a call in a state where it is not allowed
//!    is refused with fmi3Error and the log line `"fmi3Xxx called in state Yyy"`;
//! 3. checks pointer arguments (NULL with a non-zero count, NULL out-pointers: fmi3Error)
//!    and scalar fmi3Boolean arguments, received as bytes ([`fmi3BooleanByte`]): anything
//!    but 0 and 1 is refused with fmi3Error (fmi3Instantiate*: NULL) and a message naming
//!    the argument;
//! 4. runs inside the panic firewall (`crate::firewall`): a panic is logged as
//!    `"panic in fmi3Xxx: <message>"`, returns fmi3Error and puts the instance into state
//!    Error (fmi3Reset or fmi3SetFMUState recover it). No panic crosses the C boundary.
//!
//! A call that returns fmi3OK after the model logged a warning returns fmi3Warning.
//!
//! The functions of what this FMU does not provide (Model Exchange, Scheduled Execution,
//! event mode, clocks, configuration mode, derivatives, dependencies, Binary and the
//! integer and float types other than Int32 and Float64) are exported too, because a master
//! may look every symbol up; they go through [`unsupported`] (fmi3Error with a message, the
//! state unchanged), and the getters and setters of the absent types find no variable of
//! their type (every value reference is unknown to them; zero value references is a call
//! that does nothing, fmi3OK).
//!
//! # Safety contract (the FMI standard's, which the master upholds)
//!
//! * `instance` is NULL or a pointer returned by this FMU's fmi3InstantiateCoSimulation and
//!   not yet passed to fmi3FreeInstance; calls on one instance are not concurrent (FMI 3.0
//!   §2.2.1; distinct instances may run on distinct threads).
//! * An array argument with a count `n > 0` points to `n` valid elements (we check it is
//!   non-NULL); a string argument is NULL or NUL-terminated; an out-pointer is NULL or
//!   writable.
//!
//! The runtime keeps no global state: everything lives in the `Instance` behind `instance`.

use std::ffi::{CStr, c_char};
use std::ptr::null_mut;

use crate::InterfaceType;
use crate::ffi::{slice, slice_mut};
use crate::firewall::catch;
use crate::machine::{check_array, check_out};
use crate::shim::{self, c_str, into_component, with_instance};
use crate::version::flag;

use crate::fmi3::ffi::*;
use crate::fmi3::instance::Instance;
use crate::fmi3::log::{Logger, sink};
use crate::fmi3::state::{self, Call, Fmi3};
use crate::fmi3::vr3::{Indexed3, Target};
use crate::me::EventInfo;
use model_description::BaseType;

/// A scalar fmi3Boolean argument as `bool`. It arrives as the byte the master passed
/// ([`fmi3BooleanByte`]); anything but 0 (false) and 1 (true) is refused with a message
/// naming the argument.
fn boolean(function: &str, what: &str, value: fmi3BooleanByte) -> Result<bool, String> {
    flag::<Fmi3>(function, what, value)
}

// --- common functions (FMI 3.0 §2.3) -------------------------------------------------------

pub fn get_version() -> *const c_char {
    c"3.0".as_ptr()
}

/// The resource folder of `resourcePath` (FMI 3.0 §2.3.1: a native absolute path, not a
/// URI), or `None` for NULL or empty; a path the shared rule refuses gives no folder and a
/// warning.
fn resource_dir(
    function: &str,
    log: &mut crate::fmi3::log::Sink,
    raw: Option<Result<&str, &CStr>>,
) -> Option<std::path::PathBuf> {
    let bytes = match raw? {
        Ok("") => return None,
        Ok(text) => text.as_bytes(),
        Err(raw) => raw.to_bytes(),
    };
    match crate::resource::parse_resource_path(bytes) {
        Ok(path) => Some(path),
        Err(e) => {
            crate::Log::warning(
                log,
                &format!("{function}: {e}; the model gets no resource folder"),
            );
            None
        }
    }
}

/// What the two instantiate functions this FMU provides share: the C strings, the
/// callback, the interface type.
struct Instantiate {
    function: &'static str,
    interface: InterfaceType,
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
}

impl Instantiate {
    /// A new instance, or NULL (after logging why, if there is a logger). `flags` are the
    /// function's scalar fmi3Boolean arguments by name, in the order of its signature; `check` refuses
    /// (by its message) what the function's other arguments ask that this FMU cannot do,
    /// and may warn.
    ///
    /// # Safety
    /// Every string is NULL or NUL-terminated; `log_message` is NULL or the master's
    /// callback, callable with `environment` until fmi3FreeInstance.
    unsafe fn run<M: Indexed3, const N: usize>(
        self,
        flags: [(&str, fmi3BooleanByte); N],
        check: impl FnOnce(&mut crate::fmi3::log::Sink, [bool; N]) -> Result<(), String>,
    ) -> fmi3Instance {
        let Instantiate { function: f, interface, environment, log_message, .. } = self;
        // SAFETY: each string is NULL or NUL-terminated by the contract, valid during this
        // call.
        let (name, token, resource) = unsafe {
            (c_str(self.instance_name), c_str(self.instantiation_token), c_str(self.resource_path))
        };
        let lossy = |s: Result<&str, &CStr>| {
            s.map_or_else(|raw| raw.to_string_lossy().into_owned(), str::to_string)
        };
        let name_text = name.map(lossy).unwrap_or_default();
        let logging_on = flags.iter().any(|&(what, byte)| what == "loggingOn" && byte == 1);
        let outcome = catch(|| {
            let mut log = sink(Logger { environment, callback: log_message }, logging_on);
            let mut values = [false; N];
            for (value, (what, byte)) in values.iter_mut().zip(flags) {
                match boolean(f, what, byte) {
                    Ok(b) => *value = b,
                    Err(why) => {
                        log.error(&why);
                        return None;
                    }
                }
            }
            if let Err(why) = check(&mut log, values) {
                log.error(&format!("{f}: {why}"));
                return None;
            }
            // FMI 3.0 §2.3.1: "The argument instanceName must be a non empty string (in
            // other words, must have at least one character that is not a white space)."
            if let Some(why) = crate::instance::unusable_name(name.is_some(), &name_text) {
                log.error(&format!("{f}: instanceName {why}"));
                return None;
            }
            let token = token.map(lossy);
            let resource = resource_dir(f, &mut log, resource);
            Instance::<M>::create(interface, log, name_text.clone(), token.as_deref(), resource)
        });
        match outcome {
            Ok(Some(instance)) => into_component(instance),
            Ok(None) => null_mut(),
            Err(text) => {
                let _ = catch(|| {
                    sink(Logger { environment, callback: log_message }, false)
                        .error(&format!("panic in {f}: {text}"))
                });
                null_mut()
            }
        }
    }
}

/// fmi3InstantiateCoSimulation: a new instance, or NULL (after logging why, if there is a
/// logger).
///
/// # Safety
/// Every string argument is NULL or NUL-terminated; `required_intermediate` points to
/// `n_required` value references (or is NULL with 0); `log_message` is NULL or the
/// master's callback, callable with `environment` until fmi3FreeInstance.
#[allow(clippy::too_many_arguments)]
pub unsafe fn instantiate_co_simulation<M: Indexed3>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    visible: fmi3BooleanByte,
    logging_on: fmi3BooleanByte,
    event_mode_used: fmi3BooleanByte,
    early_return_allowed: fmi3BooleanByte,
    required_intermediate: *const fmi3ValueReference,
    n_required: usize,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
    _intermediate_update: fmi3IntermediateUpdateCallback,
) -> fmi3Instance {
    let f = "fmi3InstantiateCoSimulation";
    let call = Instantiate {
        function: f,
        interface: InterfaceType::CoSimulation,
        instance_name,
        instantiation_token,
        resource_path,
        environment,
        log_message,
    };
    let flags = [
        ("visible", visible),
        ("loggingOn", logging_on),
        ("eventModeUsed", event_mode_used),
        ("earlyReturnAllowed", early_return_allowed),
    ];
    let check = |log: &mut crate::fmi3::log::Sink, values: [bool; 4]| {
        let [visible, logging_on, event_mode_used, early_return_allowed] = values;
        // FMI 3.0 §2.3.1 (eventModeUsed): "The flag may only be fmi3True, if hasEventMode =
        // true, otherwise the FMU must raise an error."
        if event_mode_used {
            return Err("eventModeUsed = true, but this FMU has no event mode (hasEventMode = \
                        false); instantiate with eventModeUsed = false"
                .to_string());
        }
        if required_intermediate.is_null() && n_required > 0 {
            return Err(format!(
                "requiredIntermediateVariables is NULL but nRequiredIntermediateVariables is \
                 {n_required}"
            ));
        }
        log.call(|| {
            format!(
                "{f}: visible={visible}, loggingOn={logging_on}, \
                 eventModeUsed={event_mode_used}, earlyReturnAllowed={early_return_allowed}, \
                 nRequiredIntermediateVariables={n_required}"
            )
        });
        if n_required > 0 {
            crate::Log::warning(
                log,
                "fmi3InstantiateCoSimulation: requiredIntermediateVariables are ignored: this \
                 FMU provides no intermediate update (providesIntermediateUpdate = false)",
            );
        }
        Ok(())
    };
    // SAFETY: this function's contract is `run`'s.
    unsafe { call.run::<M, 4>(flags, check) }
}

/// fmi3InstantiateModelExchange: a new Model Exchange instance if the FMU provides Model
/// Exchange (its model declares it), else NULL after logging why.
///
/// # Safety
/// Every string argument is NULL or NUL-terminated; `log_message` is NULL or the master's
/// callback, callable with `environment` until fmi3FreeInstance.
pub unsafe fn instantiate_model_exchange<M: Indexed3>(
    instance_name: fmi3String,
    instantiation_token: fmi3String,
    resource_path: fmi3String,
    visible: fmi3BooleanByte,
    logging_on: fmi3BooleanByte,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let f = "fmi3InstantiateModelExchange";
    let call = Instantiate {
        function: f,
        interface: InterfaceType::ModelExchange,
        instance_name,
        instantiation_token,
        resource_path,
        environment,
        log_message,
    };
    let check = |log: &mut crate::fmi3::log::Sink, [visible, logging_on]: [bool; 2]| {
        log.call(|| format!("{f}: visible={visible}, loggingOn={logging_on}"));
        Ok(())
    };
    // SAFETY: this function's contract is `run`'s.
    unsafe { call.run::<M, 2>([("visible", visible), ("loggingOn", logging_on)], check) }
}

/// fmi3InstantiateScheduledExecution: NULL, after telling the master why (this FMU has no
/// Scheduled Execution; and `visible` or `loggingOn` if either is not 0 or 1).
///
/// # Safety
/// `log_message` is NULL or the master's callback, callable with `environment`.
pub unsafe fn instantiate_other(
    function: &str,
    visible: fmi3BooleanByte,
    logging_on: fmi3BooleanByte,
    environment: fmi3InstanceEnvironment,
    log_message: fmi3LogMessageCallback,
) -> fmi3Instance {
    let _ = catch(|| {
        let log = sink(Logger { environment, callback: log_message }, false);
        for (what, value) in [("visible", visible), ("loggingOn", logging_on)] {
            if let Err(why) = boolean(function, what, value) {
                log.error(&why);
            }
        }
        log.error(&format!(
            "{function}: this FMU provides no Scheduled Execution (fmi3InstantiateCoSimulation, \
             fmi3InstantiateModelExchange)"
        ))
    });
    null_mut()
}

/// fmi3EnterInitializationMode.
///
/// # Safety
/// See the module documentation.
pub unsafe fn enter_initialization_mode<M: Indexed3>(
    c: fmi3Instance,
    tolerance_defined: fmi3BooleanByte,
    tolerance: fmi3Float64,
    start_time: fmi3Float64,
    stop_time_defined: fmi3BooleanByte,
    stop_time: fmi3Float64,
) -> fmi3Status {
    let f = "fmi3EnterInitializationMode";
    let (tolerance, stop_time) = ((tolerance_defined, tolerance), (stop_time_defined, stop_time));
    let body = |inst: &mut Instance<M>| match shim::experiment::<Fmi3>(
        f, tolerance, start_time, stop_time,
    ) {
        Ok((tolerance, start_time, stop_time)) => {
            inst.enter_initialization_mode(tolerance, start_time, stop_time)
        }
        Err(why) => inst.refuse(&why),
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::ENTER_INITIALIZATION_MODE, body) }
}

/// A function this FMU does not provide: fmi3Error and the message `"<function>: <why>"`,
/// the state unchanged.
///
/// # Safety
/// `c` is NULL or a live instance of `M` (see the module documentation).
pub unsafe fn unsupported<M: Indexed3>(
    c: fmi3Instance,
    function: &'static str,
    why: &str,
) -> fmi3Status {
    let call = Call { name: function, allowed: state::ANY };
    // SAFETY: `c` per the module contract.
    unsafe {
        with_instance(c, call, |inst: &mut Instance<M>| inst.refuse(&format!("{function}: {why}")))
    }
}

// --- getting and setting values (FMI 3.0 §2.3.6.2) -----------------------------------------
//
// The getters and the Float64 and Int32 setters are `shim::get` and `shim::set` over the
// instance's methods (the export table's `values` entries); fmi3SetBoolean reads its
// values as bytes, fmi3SetString its C strings.

/// fmi3SetBoolean. The values are read as bytes, so that a byte other than 0 or 1 from a
/// master is refused instead of becoming an invalid Rust `bool`.
///
/// # Safety
/// See the module documentation.
pub unsafe fn set_boolean<M: Indexed3>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3Boolean,
    n_values: usize,
) -> fmi3Status {
    let call = &state::SET_BOOLEAN;
    // A C bool is one byte, so the values are read as the bytes they are (`u8` has no
    // invalid bit patterns).
    let bytes = values.cast::<u8>();
    // SAFETY: `c` and the arrays per the module contract.
    unsafe { shim::set(c, call, (vr, nvr), (bytes, n_values), Instance::<M>::set_boolean) }
}

/// fmi3SetString.
///
/// # Safety
/// See the module documentation.
pub unsafe fn set_string<M: Indexed3>(
    c: fmi3Instance,
    vr: *const fmi3ValueReference,
    nvr: usize,
    values: *const fmi3String,
    n_values: usize,
) -> fmi3Status {
    let body = |inst: &mut Instance<M>, vrs: &[u32], raw: &[fmi3String]| {
        let mut texts = Vec::with_capacity(raw.len());
        for (i, &p) in raw.iter().enumerate() {
            // SAFETY: each element is NULL or a NUL-terminated string (FMI contract).
            match unsafe { c_str(p) } {
                None => return inst.refuse(&format!("fmi3SetString: values[{i}] is NULL")),
                Some(text) => texts.push(text),
            }
        }
        inst.set_string(vrs, &texts)
    };
    let call = &state::SET_STRING;
    // SAFETY: `c` and the arrays per the module contract.
    unsafe { shim::set(c, call, (vr, nvr), (values, n_values), body) }
}

/// A getter or setter of a type this FMU has no variable of (Float32, Int8 … UInt64 except
/// Int32, Binary, Clock): every value reference is unknown; none, with `nValues` = 0 (the
/// sum of no dimensions), is a call that does nothing. (Clocks have no `nValues`: the
/// export passes `nValueReferences`.)
///
/// # Safety
/// See the module documentation; `vr` points to `nvr` value references.
pub unsafe fn no_variables_of_type<M: Indexed3>(
    c: fmi3Instance,
    call: Call,
    type_name: &'static str,
    vr: *const fmi3ValueReference,
    nvr: usize,
    n_values: usize,
) -> fmi3Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = check_array(inst, call.name, "valueReferences", vr.is_null(), nvr) {
            return s;
        }
        // SAFETY: non-NULL for nvr > 0 (checked).
        let vrs = unsafe { slice(vr, nvr) };
        match vrs.first() {
            None if n_values != 0 => inst.refuse(&format!(
                "{}: nValues is {n_values}, but no value reference was given (0 elements)",
                call.name
            )),
            None => fmi3OK,
            Some(vr) => inst.refuse(&format!(
                "{}: unknown value reference {vr}: this FMU has no {type_name} variables (its \
                 types are Float64, Int32, Boolean and String)",
                call.name
            )),
        }
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, call, body) }
}

// --- Co-Simulation (FMI 3.0 §4.3) ----------------------------------------------------------

/// fmi3DoStep: never early, never asks for event handling; an unrecoverable refusal of the
/// model sets `terminateSimulation`.
///
/// # Safety
/// See the module documentation; the four out-pointers are writable.
#[allow(clippy::too_many_arguments)]
pub unsafe fn do_step<M: Indexed3>(
    c: fmi3Instance,
    t: fmi3Float64,
    h: fmi3Float64,
    no_set_prior: fmi3BooleanByte,
    event_handling_needed: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    early_return: *mut fmi3Boolean,
    last_successful_time: *mut fmi3Float64,
) -> fmi3Status {
    let f = "fmi3DoStep";
    let body = |inst: &mut Instance<M>| {
        for (what, null) in [
            ("eventHandlingNeeded", event_handling_needed.is_null()),
            ("terminateSimulation", terminate_simulation.is_null()),
            ("earlyReturn", early_return.is_null()),
            ("lastSuccessfulTime", last_successful_time.is_null()),
        ] {
            if let Err(s) = check_out(inst, f, what, null) {
                return s;
            }
        }
        let mut out = inst.unstepped();
        let status = match boolean(f, "noSetFMUStatePriorToCurrentPoint", no_set_prior) {
            Ok(no_set_prior) => inst.do_step(t, h, no_set_prior, &mut out),
            Err(why) => inst.refuse(&why),
        };
        // SAFETY: the four out-pointers are non-NULL (checked) and writable (contract).
        unsafe {
            event_handling_needed.write(out.event_handling_needed);
            terminate_simulation.write(out.terminate_simulation);
            early_return.write(out.early_return);
            last_successful_time.write(out.last_successful_time);
        }
        status
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::DO_STEP, body) }
}

// --- FMU states (FMI 3.0 §2.3.8) -----------------------------------------------------------

/// fmi3SerializeFMUState.
///
/// # Safety
/// See the module documentation; `out` points to `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Indexed3>(
    c: fmi3Instance,
    state: fmi3FMUState,
    out: *mut fmi3Byte,
    size: usize,
) -> fmi3Status {
    let f = "fmi3SerializeFMUState";
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = check_array(inst, f, "serializedState", out.is_null(), size) {
            return s;
        }
        // SAFETY: non-NULL for size > 0 (checked); `size` writable bytes by the contract.
        inst.serialize_fmu_state(state, unsafe { slice_mut(out, size) })
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::SERIALIZE_FMU_STATE, body) }
}

/// fmi3DeserializeFMUState.
///
/// # Safety
/// See the module documentation; `bytes` points to `size` bytes, `state` is NULL or
/// writable.
pub unsafe fn deserialize_fmu_state<M: Indexed3>(
    c: fmi3Instance,
    bytes: *const fmi3Byte,
    size: usize,
    state: *mut fmi3FMUState,
) -> fmi3Status {
    let f = "fmi3DeserializeFMUState";
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = check_array(inst, f, "serializedState", bytes.is_null(), size)
            .and_then(|()| check_out(inst, f, "FMUState", state.is_null()))
        {
            return s;
        }
        // SAFETY: non-NULL (checked); `size` readable bytes and a writable slot (contract).
        let (bytes, slot) = unsafe { (slice(bytes, size), &mut *state) };
        inst.deserialize_fmu_state(bytes, slot)
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::DESERIALIZE_FMU_STATE, body) }
}

// --- Model Exchange (FMI 3.0 §3.2) ----------------------------------------------------------
//
// What both versions share is `crate::me` (the instance's side) and `crate::shim` (the
// functions of the same C signature); here are the ones whose arguments are FMI 3.0's own.

/// fmi3UpdateDiscreteStates: the model's event update; no further event iteration, no
/// change of the continuous states' values or nominals.
///
/// # Safety
/// See the module documentation; the six out-pointers are writable.
#[allow(clippy::too_many_arguments)]
pub unsafe fn update_discrete_states<M: Indexed3>(
    c: fmi3Instance,
    discrete_states_need_update: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
    nominals_changed: *mut fmi3Boolean,
    values_changed: *mut fmi3Boolean,
    next_event_time_defined: *mut fmi3Boolean,
    next_event_time: *mut fmi3Float64,
) -> fmi3Status {
    let f = "fmi3UpdateDiscreteStates";
    let body = |inst: &mut Instance<M>| {
        for (what, null) in [
            ("discreteStatesNeedUpdate", discrete_states_need_update.is_null()),
            ("terminateSimulation", terminate_simulation.is_null()),
            ("nominalsOfContinuousStatesChanged", nominals_changed.is_null()),
            ("valuesOfContinuousStatesChanged", values_changed.is_null()),
            ("nextEventTimeDefined", next_event_time_defined.is_null()),
            ("nextEventTime", next_event_time.is_null()),
        ] {
            if let Err(s) = check_out(inst, f, what, null) {
                return s;
            }
        }
        let mut info = EventInfo::default();
        let status = inst.update_discrete_states(&mut info);
        // SAFETY: the six out-pointers are non-NULL (checked) and writable (contract).
        unsafe {
            discrete_states_need_update.write(false);
            terminate_simulation.write(info.terminate_simulation);
            nominals_changed.write(false);
            values_changed.write(false);
            next_event_time_defined.write(info.next_event_time.is_some());
            next_event_time.write(info.next_event_time.unwrap_or(0.0));
        }
        status
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::UPDATE_DISCRETE_STATES, body) }
}

/// fmi3CompletedIntegratorStep: never asks for an event; `terminateSimulation` where the
/// model must stop.
///
/// # Safety
/// See the module documentation; the two out-pointers are writable.
pub unsafe fn completed_integrator_step<M: Indexed3>(
    c: fmi3Instance,
    no_set_prior: fmi3BooleanByte,
    enter_event_mode: *mut fmi3Boolean,
    terminate_simulation: *mut fmi3Boolean,
) -> fmi3Status {
    let f = "fmi3CompletedIntegratorStep";
    let body = |inst: &mut Instance<M>| {
        for (what, null) in [
            ("enterEventMode", enter_event_mode.is_null()),
            ("terminateSimulation", terminate_simulation.is_null()),
        ] {
            if let Err(s) = check_out(inst, f, what, null) {
                return s;
            }
        }
        if let Err(why) = boolean(f, "noSetFMUStatePriorToCurrentPoint", no_set_prior) {
            return inst.refuse(&why);
        }
        let mut terminate = false;
        let status = inst.completed_integrator_step(&mut terminate);
        // SAFETY: both out-pointers are non-NULL (checked) and writable (contract).
        unsafe {
            enter_event_mode.write(false);
            terminate_simulation.write(terminate);
        }
        status
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::COMPLETED_INTEGRATOR_STEP, body) }
}

/// fmi3GetNumberOfContinuousStates and fmi3GetNumberOfEventIndicators.
///
/// # Safety
/// See the module documentation; `n` is writable.
unsafe fn get_number<M: Indexed3>(
    c: fmi3Instance,
    call: Call,
    n: *mut usize,
    which: fn(&crate::me::MeRun) -> usize,
) -> fmi3Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = check_out(inst, call.name, "the count", n.is_null()) {
            return s;
        }
        match inst.sizes(call.name) {
            Ok(me) => {
                // SAFETY: non-NULL (checked) and writable (contract).
                unsafe { n.write(which(&me)) };
                fmi3OK
            }
            Err(s) => s,
        }
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, call, body) }
}

/// fmi3GetNumberOfContinuousStates.
///
/// # Safety
/// See the module documentation; `n` is writable.
pub unsafe fn get_number_of_continuous_states<M: Indexed3>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    // SAFETY: per the module contract.
    unsafe { get_number::<M>(c, state::GET_NUMBER_OF_CONTINUOUS_STATES, n, |me| me.nx) }
}

/// fmi3GetNumberOfEventIndicators.
///
/// # Safety
/// See the module documentation; `n` is writable.
pub unsafe fn get_number_of_event_indicators<M: Indexed3>(
    c: fmi3Instance,
    n: *mut usize,
) -> fmi3Status {
    // SAFETY: per the module contract.
    unsafe { get_number::<M>(c, state::GET_NUMBER_OF_EVENT_INDICATORS, n, |me| me.nz) }
}

/// The per-element Real value references of FMI 3.0 value references (an array stands for
/// all of its elements), or the refusal naming the first that is not a Real variable.
fn elements<M: Indexed3>(function: &str, what: &str, vrs: &[u32]) -> Result<Vec<u32>, String> {
    let mut out = Vec::with_capacity(vrs.len());
    for &vr in vrs {
        match M::VR3_INDEX.target(vr) {
            Some(Target::Variable { var, first, .. }) if var.ty == BaseType::Real => {
                out.extend(first..first + var.count());
            }
            Some(Target::Time) => {
                return Err(format!(
                    "{function}: {what} {vr} is the independent variable time, which has no \
                     partial derivative here"
                ));
            }
            _ => {
                return Err(format!(
                    "{function}: {what} {vr} is not the value reference of a Float64"
                ));
            }
        }
    }
    Ok(out)
}

/// fmi3GetDirectionalDerivative and fmi3GetAdjointDerivative over the shared
/// [`Instance::derivative`]: `nSeed` must be the number of elements of the knowns (the
/// unknowns for the adjoint), `nSensitivity` that of the unknowns (the knowns).
///
/// # Safety
/// See the module documentation.
#[allow(clippy::too_many_arguments)]
unsafe fn derivative<M: Indexed3>(
    c: fmi3Instance,
    call: Call,
    adjoint: bool,
    (unknowns, n_unknowns): (*const fmi3ValueReference, usize),
    (knowns, n_knowns): (*const fmi3ValueReference, usize),
    (seed, n_seed): (*const fmi3Float64, usize),
    (sensitivity, n_sensitivity): (*mut fmi3Float64, usize),
) -> fmi3Status {
    let f = call.name;
    let body = |inst: &mut Instance<M>| {
        for (what, null, n) in [
            ("unknowns", unknowns.is_null(), n_unknowns),
            ("knowns", knowns.is_null(), n_knowns),
            ("seed", seed.is_null(), n_seed),
            ("sensitivity", sensitivity.is_null(), n_sensitivity),
        ] {
            if let Err(s) = check_array(inst, f, what, null, n) {
                return s;
            }
        }
        if let Err(s) = inst.provides_derivatives(f) {
            return s;
        }
        // SAFETY: non-NULL where the count is not zero (checked), with that many elements
        // (contract).
        let (unknowns, knowns, seed, sensitivity) = unsafe {
            (
                slice(unknowns, n_unknowns),
                slice(knowns, n_knowns),
                slice(seed, n_seed),
                slice_mut(sensitivity, n_sensitivity),
            )
        };
        let (u, k) =
            match (elements::<M>(f, "unknown", unknowns), elements::<M>(f, "known", knowns)) {
                (Ok(u), Ok(k)) => (u, k),
                (Err(why), _) | (_, Err(why)) => return inst.refuse(&why),
            };
        let (n_in, n_out) = if adjoint { (u.len(), k.len()) } else { (k.len(), u.len()) };
        if seed.len() != n_in || sensitivity.len() != n_out {
            return inst.refuse(&format!(
                "{f}: nSeed is {} and nSensitivity {}, but the {} have {n_in} elements and the \
                 {} {n_out}",
                seed.len(),
                sensitivity.len(),
                if adjoint { "unknowns" } else { "knowns" },
                if adjoint { "knowns" } else { "unknowns" },
            ));
        }
        inst.derivative(f, adjoint, &u, &k, seed, sensitivity)
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, call, body) }
}

/// fmi3GetDirectionalDerivative.
///
/// # Safety
/// See the module documentation.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_directional_derivative<M: Indexed3>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    // SAFETY: per the module contract.
    unsafe {
        derivative::<M>(
            c,
            state::GET_DIRECTIONAL_DERIVATIVE,
            false,
            (unknowns, n_unknowns),
            (knowns, n_knowns),
            (seed, n_seed),
            (sensitivity, n_sensitivity),
        )
    }
}

/// fmi3GetAdjointDerivative.
///
/// # Safety
/// See the module documentation.
#[allow(clippy::too_many_arguments)]
pub unsafe fn get_adjoint_derivative<M: Indexed3>(
    c: fmi3Instance,
    unknowns: *const fmi3ValueReference,
    n_unknowns: usize,
    knowns: *const fmi3ValueReference,
    n_knowns: usize,
    seed: *const fmi3Float64,
    n_seed: usize,
    sensitivity: *mut fmi3Float64,
    n_sensitivity: usize,
) -> fmi3Status {
    // SAFETY: per the module contract.
    unsafe {
        derivative::<M>(
            c,
            state::GET_ADJOINT_DERIVATIVE,
            true,
            (unknowns, n_unknowns),
            (knowns, n_knowns),
            (seed, n_seed),
            (sensitivity, n_sensitivity),
        )
    }
}
