//! The generic implementations behind the exported fmi2 functions (FMI 2.0 §2.1 and §4.2)
//! whose signatures or rules are FMI 2.0's own; those of the functions both versions share
//! are in [`crate::shim`].
//!
//! [`crate::export_fmi2!`] emits, for a model type `M`, one `#[unsafe(no_mangle)] extern "C"`
//! function per standard name that calls the function of the same name here (or in
//! [`crate::shim`]) with `M`. Every function:
//! 1. returns fmi2Error (without logging: there is no logger) for a NULL `fmi2Component`;
//! 2. checks the state machine ([`crate::fmi2::state`]): a call in a state where it is not allowed
//!    is refused with fmi2Error and the log line `"fmi2Xxx called in state Yyy"`;
//! 3. checks pointer arguments (NULL with a non-zero count is refused with fmi2Error) and
//!    fmi2Boolean arguments (anything but 0 and 1 is refused with fmi2Error, fmi2Instantiate
//!    returns NULL, and the message names the argument);
//! 4. runs inside the panic firewall (`crate::firewall::catch`): a panic is logged as
//!    `"panic in fmi2Xxx: <message>"`, returns fmi2Error and puts the instance into state
//!    Error (fmi2Reset or fmi2SetFMUstate recover it). No panic crosses the C boundary.
//!
//! A call that returns fmi2OK after the model logged a warning returns fmi2Warning.
//!
//! # Safety contract (the FMI standard's, which the master upholds)
//!
//! * `c` is NULL or a pointer returned by this FMU's fmi2Instantiate and not yet passed to
//!   fmi2FreeInstance; calls on one instance are not concurrent (FMI 2.0 §2.1.1: instances
//!   are not required to be thread-safe; distinct instances may run on distinct threads).
//! * An array argument with a count `n > 0` points to `n` valid elements (we check it is
//!   non-NULL); a string argument is NULL or NUL-terminated; an out-pointer is NULL or
//!   writable.
//!
//! The runtime itself keeps no global state: everything lives in the `Instance` behind `c`.

use std::ffi::{CStr, c_char};
use std::ptr::null_mut;

use crate::ffi::{slice, slice_mut};
use crate::firewall;
use crate::machine::{check_array, check_out};
use crate::me::EventInfo;
use crate::shim::{self, c_str, into_component, with_instance};
use crate::version::flag;

use crate::fmi2::ffi::*;
use crate::fmi2::instance::Instance;
use crate::fmi2::state::{self, Fmi2};
use crate::index::Indexed;

// --- common functions (FMI 2.0 §2.1) -------------------------------------------------------

pub fn get_types_platform() -> *const c_char {
    c"default".as_ptr()
}

pub fn get_version() -> *const c_char {
    c"2.0".as_ptr()
}

/// fmi2Instantiate: a new instance, or NULL (after logging why, if there is a logger).
/// `visible` and `loggingOn` must be fmi2Booleans (0 or 1), like every fmi2Boolean argument.
///
/// # Safety
/// Every string argument is NULL or NUL-terminated; `functions` is NULL or points to a
/// valid `fmi2CallbackFunctions` (it is copied).
pub unsafe fn instantiate<M: Indexed>(
    instance_name: fmi2String,
    fmu_type: fmi2Type,
    fmu_guid: fmi2String,
    fmu_resource_location: fmi2String,
    functions: *const fmi2CallbackFunctions,
    visible: fmi2Boolean,
    logging_on: fmi2Boolean,
) -> fmi2Component {
    if functions.is_null() {
        return null_mut();
    }
    // SAFETY: non-NULL, and points to a valid struct by the contract; it is `Copy` and we
    // keep our own copy, so the master may free or reuse its struct after this call.
    let callbacks = unsafe { functions.read() };
    if callbacks.logger.is_none() {
        return null_mut();
    }
    // SAFETY: each string is NULL or NUL-terminated by the contract, valid during this call.
    let (name, guid, resource) =
        unsafe { (c_str(instance_name), c_str(fmu_guid), c_str(fmu_resource_location)) };
    let lossy = |s: Result<&str, &CStr>| {
        s.map_or_else(|raw| raw.to_string_lossy().into_owned(), str::to_string)
    };
    let name_text = name.map(lossy).unwrap_or_default();
    let outcome = firewall::catch(|| {
        let log = crate::fmi2::log::sink(callbacks, &name_text, logging_on == fmi2True);
        for (what, value) in [("visible", visible), ("loggingOn", logging_on)] {
            if let Err(why) = crate::fmi2::instance::boolean(value) {
                log.error(&format!("fmi2Instantiate: {what} {value} {why}"));
                return None;
            }
        }
        // FMI 2.0 §2.1.5: "It is not allowed to provide a null pointer and this string must
        // be non-empty (in other words, must have at least one character that is no white
        // space)."
        if let Some(why) = crate::instance::unusable_name(name.is_some(), &name_text) {
            log.error(&format!("fmi2Instantiate: instanceName {why}"));
            return None;
        }
        log.call(|| format!("fmi2Instantiate: visible={visible}, loggingOn={logging_on}"));
        let guid = guid.map(lossy);
        let resource = resource.map(lossy);
        Instance::<M>::create(
            log,
            name_text.clone(),
            fmu_type,
            guid.as_deref(),
            resource.as_deref(),
        )
    });
    match outcome {
        Ok(Some(instance)) => into_component(instance),
        Ok(None) => null_mut(),
        Err(text) => {
            let _ = firewall::catch(|| {
                crate::fmi2::log::sink(callbacks, &name_text, false)
                    .error(&format!("panic in fmi2Instantiate: {text}"))
            });
            null_mut()
        }
    }
}

/// fmi2SetupExperiment.
///
/// # Safety
/// See the module documentation.
pub unsafe fn setup_experiment<M: Indexed>(
    c: fmi2Component,
    tolerance_defined: fmi2Boolean,
    tolerance: fmi2Real,
    start_time: fmi2Real,
    stop_time_defined: fmi2Boolean,
    stop_time: fmi2Real,
) -> fmi2Status {
    let (tolerance, stop_time) = ((tolerance_defined, tolerance), (stop_time_defined, stop_time));
    let body = |inst: &mut Instance<M>| match shim::experiment::<Fmi2>(
        "fmi2SetupExperiment",
        tolerance,
        start_time,
        stop_time,
    ) {
        Ok((tolerance, start_time, stop_time)) => {
            inst.setup_experiment(tolerance, start_time, stop_time)
        }
        Err(why) => inst.refuse(&why),
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::SETUP_EXPERIMENT, body) }
}

/// fmi2EnterInitializationMode.
///
/// # Safety
/// See the module documentation.
pub unsafe fn enter_initialization_mode<M: Indexed>(c: fmi2Component) -> fmi2Status {
    // SAFETY: `c` per the module contract.
    unsafe {
        with_instance(c, state::ENTER_INITIALIZATION_MODE, Instance::<M>::enter_initialization_mode)
    }
}

// --- getting and setting values (FMI 2.0 §2.1.7) --------------------------------------------
//
// The getters and the numeric setters are `shim::get` and `shim::set` over the instance's
// methods (the export table's `values` entries); fmi2SetString reads its C strings first.

/// fmi2SetString (a NULL string is refused).
///
/// # Safety
/// See the module documentation.
pub unsafe fn set_string<M: Indexed>(
    c: fmi2Component,
    vr: *const fmi2ValueReference,
    nvr: usize,
    value: *const fmi2String,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>, vrs: &[u32], raw: &[fmi2String]| {
        let mut texts = Vec::with_capacity(raw.len());
        for (i, &p) in raw.iter().enumerate() {
            // SAFETY: each string is NULL or NUL-terminated, valid during the call.
            match unsafe { c_str(p) } {
                None => {
                    return inst
                        .refuse(&format!("fmi2SetString: value[{i}] (vr {}) is NULL", vrs[i]));
                }
                Some(text) => texts.push(text),
            }
        }
        inst.set_string(vrs, &texts)
    };
    // SAFETY: `c` and the arrays per the module contract.
    unsafe { shim::set(c, &state::SET_STRING, (vr, nvr), (value, nvr), body) }
}

// --- FMU state (FMI 2.0 §2.1.8) -------------------------------------------------------------

/// fmi2SerializeFMUstate.
///
/// # Safety
/// See the module documentation; `serialized_state` points to `size` writable bytes.
pub unsafe fn serialize_fmu_state<M: Indexed>(
    c: fmi2Component,
    fmu_state: fmi2FMUstate,
    serialized_state: *mut fmi2Byte,
    size: usize,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(s) =
            check_out(inst, "fmi2SerializeFMUstate", "serializedState", serialized_state.is_null())
        {
            return s;
        }
        // SAFETY: non-NULL (checked), `size` writable bytes by the contract; u8 and c_char
        // have the same size and alignment.
        let out = unsafe { slice_mut(serialized_state.cast::<u8>(), size) };
        inst.serialize_fmu_state(fmu_state, out)
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::SERIALIZE_FMU_STATE, body) }
}

/// fmi2DeSerializeFMUstate: checks the bytes completely before making a state of them.
///
/// # Safety
/// See the module documentation; `serialized_state` points to `size` readable bytes,
/// `fmu_state` is NULL or points to the master's variable.
pub unsafe fn deserialize_fmu_state<M: Indexed>(
    c: fmi2Component,
    serialized_state: *const fmi2Byte,
    size: usize,
    fmu_state: *mut fmi2FMUstate,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        let f = "fmi2DeSerializeFMUstate";
        if let Err(s) = check_out(inst, f, "FMUstate", fmu_state.is_null()) {
            return s;
        }
        if serialized_state.is_null() && size > 0 {
            return inst.refuse(&format!("{f}: serializedState is NULL but size is {size}"));
        }
        // SAFETY: non-NULL for size > 0 (checked), `size` readable bytes by the contract;
        // `fmu_state` non-NULL (checked) and writable.
        let (bytes, slot) =
            unsafe { (slice(serialized_state.cast::<u8>(), size), &mut *fmu_state) };
        inst.deserialize_fmu_state(bytes, slot)
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::DESERIALIZE_FMU_STATE, body) }
}

/// fmi2GetDirectionalDerivative: `Σ_j ∂unknown/∂known_j · dvKnown_j` (FMI 2.0 §2.1.9), from
/// the model's exact derivatives, for a Model Exchange instance (providesDirectionalDerivative
/// is declared in `<ModelExchange>` only); a Co-Simulation instance refuses it.
///
/// # Safety
/// See the module documentation; the four arrays have `nUnknown`, `nKnown`, `nKnown` and
/// `nUnknown` elements.
pub unsafe fn get_directional_derivative<M: Indexed>(
    c: fmi2Component,
    v_unknown_ref: *const fmi2ValueReference,
    n_unknown: usize,
    v_known_ref: *const fmi2ValueReference,
    n_known: usize,
    dv_known: *const fmi2Real,
    dv_unknown: *mut fmi2Real,
) -> fmi2Status {
    let f = state::GET_DIRECTIONAL_DERIVATIVE.name;
    let body = |inst: &mut Instance<M>| {
        for (what, null, n) in [
            ("vUnknown_ref", v_unknown_ref.is_null(), n_unknown),
            ("vKnown_ref", v_known_ref.is_null(), n_known),
            ("dvKnown", dv_known.is_null(), n_known),
            ("dvUnknown", dv_unknown.is_null(), n_unknown),
        ] {
            if let Err(s) = check_array(inst, f, what, null, n) {
                return s;
            }
        }
        // SAFETY: non-NULL where the count is not zero (checked), with that many elements
        // (contract).
        let (unknowns, knowns, seed, sensitivity) = unsafe {
            (
                slice(v_unknown_ref, n_unknown),
                slice(v_known_ref, n_known),
                slice(dv_known, n_known),
                slice_mut(dv_unknown, n_unknown),
            )
        };
        inst.derivative(f, false, unknowns, knowns, seed, sensitivity)
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::GET_DIRECTIONAL_DERIVATIVE, body) }
}

// --- Model Exchange (FMI 2.0 §3.2) ----------------------------------------------------------
//
// What both versions share is `crate::me` (the instance's side) and `crate::shim` (the
// functions of the same C signature); here are the ones whose arguments are FMI 2.0's own.

/// fmi2NewDiscreteStates: the model's event update into `*eventInfo`; no further event
/// iteration, no change of the continuous states' values or nominals.
///
/// # Safety
/// See the module documentation; `event_info` is writable.
pub unsafe fn new_discrete_states<M: Indexed>(
    c: fmi2Component,
    event_info: *mut fmi2EventInfo,
) -> fmi2Status {
    let f = state::NEW_DISCRETE_STATES.name;
    let body = |inst: &mut Instance<M>| {
        if let Err(s) = check_out(inst, f, "fmi2eventInfo", event_info.is_null()) {
            return s;
        }
        let mut info = EventInfo::default();
        let status = inst.update_discrete_states(&mut info);
        let out = fmi2EventInfo {
            newDiscreteStatesNeeded: fmi2False,
            terminateSimulation: fmi2Boolean::from(info.terminate_simulation),
            nominalsOfContinuousStatesChanged: fmi2False,
            valuesOfContinuousStatesChanged: fmi2False,
            nextEventTimeDefined: fmi2Boolean::from(info.next_event_time.is_some()),
            nextEventTime: info.next_event_time.unwrap_or(0.0),
        };
        // SAFETY: non-NULL (checked) and writable (contract).
        unsafe { event_info.write(out) };
        status
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::NEW_DISCRETE_STATES, body) }
}

/// fmi2CompletedIntegratorStep: never asks for an event; `*terminateSimulation` where the
/// model must stop.
///
/// # Safety
/// See the module documentation; the two out-pointers are writable.
pub unsafe fn completed_integrator_step<M: Indexed>(
    c: fmi2Component,
    no_set_prior: fmi2Boolean,
    enter_event_mode: *mut fmi2Boolean,
    terminate_simulation: *mut fmi2Boolean,
) -> fmi2Status {
    let f = state::COMPLETED_INTEGRATOR_STEP.name;
    let body = |inst: &mut Instance<M>| {
        for (what, null) in [
            ("enterEventMode", enter_event_mode.is_null()),
            ("terminateSimulation", terminate_simulation.is_null()),
        ] {
            if let Err(s) = check_out(inst, f, what, null) {
                return s;
            }
        }
        if let Err(why) = flag::<Fmi2>(f, "noSetFMUStatePriorToCurrentPoint", no_set_prior) {
            return inst.refuse(&why);
        }
        let mut terminate = false;
        let status = inst.completed_integrator_step(&mut terminate);
        // SAFETY: both out-pointers are non-NULL (checked) and writable (contract).
        unsafe {
            enter_event_mode.write(fmi2False);
            terminate_simulation.write(fmi2Boolean::from(terminate));
        }
        status
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::COMPLETED_INTEGRATOR_STEP, body) }
}

// --- Co-Simulation (FMI 2.0 §4.2) -----------------------------------------------------------

/// fmi2SetRealInputDerivatives: not supported (canInterpolateInputs="false").
///
/// # Safety
/// See the module documentation (no argument but `c` is read).
pub unsafe fn set_real_input_derivatives<M: Indexed>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *const fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.refuse(
            "fmi2SetRealInputDerivatives: not supported by this FMU \
             (canInterpolateInputs=\"false\")",
        )
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::SET_REAL_INPUT_DERIVATIVES, body) }
}

/// fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder="0").
///
/// # Safety
/// See the module documentation (no argument but `c` is read).
pub unsafe fn get_real_output_derivatives<M: Indexed>(
    c: fmi2Component,
    _vr: *const fmi2ValueReference,
    _nvr: usize,
    _order: *const fmi2Integer,
    _value: *mut fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        inst.refuse(
            "fmi2GetRealOutputDerivatives: not supported by this FMU \
             (maxOutputDerivativeOrder=\"0\")",
        )
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::GET_REAL_OUTPUT_DERIVATIVES, body) }
}

/// fmi2DoStep (synchronous; noSetFMUStatePriorToCurrentPoint is accepted and ignored).
///
/// # Safety
/// See the module documentation.
pub unsafe fn do_step<M: Indexed>(
    c: fmi2Component,
    current_communication_point: fmi2Real,
    communication_step_size: fmi2Real,
    no_set_fmu_state_prior_to_current_point: fmi2Boolean,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        let no_set = match flag::<Fmi2>(
            "fmi2DoStep",
            "noSetFMUStatePriorToCurrentPoint",
            no_set_fmu_state_prior_to_current_point,
        ) {
            Ok(b) => b,
            Err(why) => return inst.refuse(&why),
        };
        inst.do_step(current_communication_point, communication_step_size, no_set)
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::DO_STEP, body) }
}

/// fmi2CancelStep: never legal, since no step is ever pending.
///
/// # Safety
/// See the module documentation.
pub unsafe fn cancel_step<M: Indexed>(c: fmi2Component) -> fmi2Status {
    let body = |inst: &mut Instance<M>| inst.refuse("fmi2CancelStep: no fmi2DoStep is pending");
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::CANCEL_STEP, body) }
}

/// fmi2GetStatus: fmi2DoStepStatus gives the status of the last fmi2DoStep.
///
/// # Safety
/// See the module documentation; `value` is NULL or writable.
pub unsafe fn get_status<M: Indexed>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Status,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(st) = check_out(inst, "fmi2GetStatus", "value", value.is_null()) {
            return st;
        }
        // SAFETY: non-NULL (checked) and writable by the contract.
        inst.get_status(s, unsafe { &mut *value })
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::GET_STATUS, body) }
}

/// fmi2GetRealStatus: fmi2LastSuccessfulTime.
///
/// # Safety
/// See the module documentation; `value` is NULL or writable.
pub unsafe fn get_real_status<M: Indexed>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Real,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(st) = check_out(inst, "fmi2GetRealStatus", "value", value.is_null()) {
            return st;
        }
        // SAFETY: non-NULL (checked) and writable by the contract.
        inst.get_real_status(s, unsafe { &mut *value })
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::GET_REAL_STATUS, body) }
}

/// fmi2GetIntegerStatus: no integer status kind is defined (fmi2Discard).
///
/// # Safety
/// See the module documentation; `value` is NULL or writable.
pub unsafe fn get_integer_status<M: Indexed>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Integer,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| match check_out(
        inst,
        "fmi2GetIntegerStatus",
        "value",
        value.is_null(),
    ) {
        Err(st) => st,
        Ok(()) => inst.get_integer_status(s),
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::GET_INTEGER_STATUS, body) }
}

/// fmi2GetBooleanStatus: fmi2Terminated (true after fmi2Terminate).
///
/// # Safety
/// See the module documentation; `value` is NULL or writable.
pub unsafe fn get_boolean_status<M: Indexed>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2Boolean,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| {
        if let Err(st) = check_out(inst, "fmi2GetBooleanStatus", "value", value.is_null()) {
            return st;
        }
        // SAFETY: non-NULL (checked) and writable by the contract.
        inst.get_boolean_status(s, unsafe { &mut *value })
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::GET_BOOLEAN_STATUS, body) }
}

/// fmi2GetStringStatus: fmi2PendingStatus gives fmi2Discard (nothing is ever pending).
///
/// # Safety
/// See the module documentation; `value` is NULL or writable.
pub unsafe fn get_string_status<M: Indexed>(
    c: fmi2Component,
    s: fmi2StatusKind,
    value: *mut fmi2String,
) -> fmi2Status {
    let body = |inst: &mut Instance<M>| match check_out(
        inst,
        "fmi2GetStringStatus",
        "value",
        value.is_null(),
    ) {
        Err(st) => st,
        Ok(()) => inst.get_string_status(s),
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, state::GET_STRING_STATUS, body) }
}
