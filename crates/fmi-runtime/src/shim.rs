//! The C-ABI shims written once for both versions: the functions whose C signatures are the
//! same in FMI 2.0 and FMI 3.0 but for the names of their types (set-debug-logging,
//! free-instance, exit-initialization, terminate, reset, and four of the FMU-state
//! functions), and the argument checks every getter and setter shares. The export macros
//! call the functions here as `fmi_runtime::shim::<function>::<Model, Fmi2>` (or `Fmi3`);
//! a version's `abi` keeps only the functions whose signatures or rules differ.
//!
//! Each function turns raw C arguments into slices and references, refuses NULL pointers
//! (NULL with a non-zero count, NULL out-pointers) with the Error status and a message
//! naming the argument, and runs its body on the instance through the shared engine
//! ([`crate::machine::guarded`]: NULL instance, in-call flag, state mask, panic firewall,
//! warnings).
//!
//! # Safety contract (the FMI standard's, which the master upholds)
//!
//! * `c` is NULL or a pointer returned by this FMU's instantiate function of version `V` for
//!   model `M`, not yet passed to its free-instance function; calls on one instance are not
//!   concurrent (FMI 2.0 §2.1.1, FMI 3.0 §2.2.1; distinct instances may run on distinct
//!   threads).
//! * An array argument with a count `n > 0` points to `n` valid elements (we check it is
//!   non-NULL); a string argument is NULL or NUL-terminated; an out-pointer is NULL or
//!   writable.

use std::ffi::{CStr, c_char, c_void};

use crate::entry::Entry;
use crate::ffi::{slice, slice_mut};
use crate::firewall;
use crate::fmi::Instance;
use crate::index::Indexed;
use crate::machine::{self, Call, check_array, check_out};
use crate::version::{Version, flag};

/// What the master's instance pointer points to: the instance behind its in-call flag.
pub type Component<M, V> = Entry<Instance<M, V>, <V as Version>::Deliver>;

/// Runs `body` on the instance behind `c` through the shared engine
/// ([`crate::machine::guarded`]: in-call flag, state mask, firewall, warnings).
///
/// # Safety
/// `c` is NULL or a live component of model `M` and version `V` not in use by another
/// thread.
#[inline(always)]
pub unsafe fn with_instance<M: Indexed, V: Version>(
    c: *mut c_void,
    call: Call,
    body: impl FnOnce(&mut Instance<M, V>) -> V::Status,
) -> V::Status {
    // SAFETY: a live component is a `Component<M, V>` from `Box::into_raw` in the version's
    // instantiate function (this function's contract).
    unsafe { machine::guarded::<Instance<M, V>, V::Deliver>(c, call, body) }
}

/// The pointer handed to the master for a new instance.
pub fn into_component<M: Indexed, V: Version>(instance: Instance<M, V>) -> *mut c_void {
    let deliverer = instance.log.deliverer().clone();
    Box::into_raw(Box::new(Component::<M, V>::new(instance, deliverer))).cast()
}

/// A C string as UTF-8, or the raw string if it is not UTF-8; `None` for NULL.
///
/// # Safety
/// `p` is NULL or a NUL-terminated string valid for `'a`.
pub unsafe fn c_str<'a>(p: *const c_char) -> Option<Result<&'a str, &'a CStr>> {
    if p.is_null() {
        return None;
    }
    // SAFETY: non-NULL and NUL-terminated by the caller's contract.
    let s = unsafe { CStr::from_ptr(p) };
    Some(s.to_str().map_err(|_| s))
}

/// The experiment arguments of fmi2SetupExperiment and fmi3EnterInitializationMode as
/// `(tolerance, startTime, stopTime)`, a value that is not defined as `None`; a defined-flag
/// other than 0 or 1 is refused (`toleranceDefined` first), naming it.
pub fn experiment<V: Version>(
    function: &str,
    (tolerance_defined, tolerance): (V::Flag, f64),
    start_time: f64,
    (stop_time_defined, stop_time): (V::Flag, f64),
) -> Result<(Option<f64>, f64, Option<f64>), String> {
    let tolerance_defined = flag::<V>(function, "toleranceDefined", tolerance_defined)?;
    let stop_time_defined = flag::<V>(function, "stopTimeDefined", stop_time_defined)?;
    let tolerance = tolerance_defined.then_some(tolerance);
    Ok((tolerance, start_time, stop_time_defined.then_some(stop_time)))
}

/// The set-debug-logging function.
///
/// # Safety
/// See the module documentation.
pub unsafe fn set_debug_logging<M: Indexed, V: Version>(
    c: *mut c_void,
    logging_on: V::Flag,
    n_categories: usize,
    categories: *const *const c_char,
) -> V::Status {
    let call = V::CALLS.set_debug_logging;
    let body = |inst: &mut Instance<M, V>| {
        let f = call.name;
        if let Err(s) = check_array(inst, f, "categories", categories.is_null(), n_categories) {
            return s;
        }
        // SAFETY: non-NULL for n > 0 (checked); the master passes n category strings.
        let raw = unsafe { slice(categories, n_categories) };
        let mut names = Vec::with_capacity(raw.len());
        for (i, &p) in raw.iter().enumerate() {
            // SAFETY: each element is NULL or a NUL-terminated string (FMI contract).
            match unsafe { c_str(p) } {
                None => return inst.refuse(&format!("{f}: categories[{i}] is NULL")),
                Some(Err(raw)) => {
                    return inst.refuse(&format!("{f}: unknown log category {raw:?}"));
                }
                Some(Ok(name)) => names.push(name),
            }
        }
        match flag::<V>(f, "loggingOn", logging_on) {
            Ok(on) => inst.set_debug_logging(on, &names),
            Err(why) => inst.refuse(&why),
        }
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, call, body) }
}

/// The free-instance function: frees the instance and every FMU state it still owns. Called
/// from inside a call on the same instance (from the master's logger) it frees nothing: the
/// refusal is logged and the instance lives on.
///
/// # Safety
/// `c` is NULL or a live component of `M` and `V`; it is not used afterwards.
pub unsafe fn free_instance<M: Indexed, V: Version>(c: *mut c_void) {
    if c.is_null() {
        return;
    }
    let ptr = c.cast::<Component<M, V>>();
    let name = V::CALLS.free_instance.name;
    let _ = firewall::catch(|| {
        // SAFETY: `c` came from `Box::into_raw` in `into_component` and is live; only a
        // shared reference is formed, and it is not used after the Box is reclaimed below.
        let component = unsafe { &*ptr };
        let entered = component.enter(name, |instance| instance.log.call(|| format!("{name}()")));
        if entered.is_some() {
            // SAFETY: no call is running on the instance (`enter` let this one in, and it has
            // returned), free-instance is the last call on it, and `component` is not used
            // again: the Box is reclaimed exactly once.
            drop(unsafe { Box::from_raw(ptr) });
        }
    });
}

/// The exit-initialization-mode function.
///
/// # Safety
/// See the module documentation.
pub unsafe fn exit_initialization_mode<M: Indexed, V: Version>(c: *mut c_void) -> V::Status {
    let call = V::CALLS.exit_initialization_mode;
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, call, Instance::<M, V>::exit_initialization_mode) }
}

/// The terminate function.
///
/// # Safety
/// See the module documentation.
pub unsafe fn terminate<M: Indexed, V: Version>(c: *mut c_void) -> V::Status {
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, V::CALLS.terminate, Instance::<M, V>::terminate) }
}

/// The reset function: back to Instantiated with every variable at its start value; the
/// logger, debug-logging settings and owned FMU states are kept.
///
/// # Safety
/// See the module documentation.
pub unsafe fn reset<M: Indexed, V: Version>(c: *mut c_void) -> V::Status {
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, V::CALLS.reset, Instance::<M, V>::reset) }
}

/// A function on the master's FMU-state variable (`state` points to it): NULL is refused
/// with the Error status (there is no variable to read or to set), else `body` gets it.
///
/// # Safety
/// See the module documentation; `state` is NULL or points to the master's variable.
#[inline(always)]
unsafe fn with_slot<M: Indexed, V: Version>(
    c: *mut c_void,
    call: Call,
    state: *mut *mut c_void,
    body: impl FnOnce(&mut Instance<M, V>, &mut *mut c_void) -> V::Status,
) -> V::Status {
    let run = |inst: &mut Instance<M, V>| {
        if let Err(s) = check_out(inst, call.name, V::FMU_STATE, state.is_null()) {
            return s;
        }
        // SAFETY: non-NULL (checked), points to the master's writable state variable.
        body(inst, unsafe { &mut *state })
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, call, run) }
}

/// The get-FMU-state function.
///
/// # Safety
/// See the module documentation; `state` is NULL or points to the master's variable.
pub unsafe fn get_fmu_state<M: Indexed, V: Version>(
    c: *mut c_void,
    state: *mut *mut c_void,
) -> V::Status {
    let call = V::CALLS.get_fmu_state;
    // SAFETY: the contract of this function.
    unsafe { with_slot(c, call, state, Instance::<M, V>::get_fmu_state) }
}

/// The set-FMU-state function (only states of this instance are accepted).
///
/// # Safety
/// See the module documentation.
pub unsafe fn set_fmu_state<M: Indexed, V: Version>(
    c: *mut c_void,
    state: *mut c_void,
) -> V::Status {
    // SAFETY: `c` per the module contract; `state` is only compared, never dereferenced,
    // unless it is one of the instance's own live states.
    unsafe {
        with_instance(c, V::CALLS.set_fmu_state, |inst: &mut Instance<M, V>| {
            inst.set_fmu_state(state)
        })
    }
}

/// The free-FMU-state function (`state` NULL: the Error status, as there is nothing to set
/// to NULL; `*state == NULL`: a no-op, FMI 3.0 §2.2.7.4 "If a NULL pointer is provided, the
/// call is ignored"; afterwards `*state` is NULL).
///
/// # Safety
/// See the module documentation; `state` is NULL or points to the master's variable.
pub unsafe fn free_fmu_state<M: Indexed, V: Version>(
    c: *mut c_void,
    state: *mut *mut c_void,
) -> V::Status {
    let call = V::CALLS.free_fmu_state;
    // SAFETY: the contract of this function.
    unsafe { with_slot(c, call, state, Instance::<M, V>::free_fmu_state) }
}

/// The serialized-FMU-state-size function.
///
/// # Safety
/// See the module documentation; `size` is NULL or writable.
pub unsafe fn serialized_fmu_state_size<M: Indexed, V: Version>(
    c: *mut c_void,
    state: *mut c_void,
    size: *mut usize,
) -> V::Status {
    let call = V::CALLS.serialized_fmu_state_size;
    let body = |inst: &mut Instance<M, V>| {
        if let Err(s) = check_out(inst, call.name, "size", size.is_null()) {
            return s;
        }
        // SAFETY: non-NULL (checked), writable by the contract.
        inst.serialized_fmu_state_size(state, unsafe { &mut *size })
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, call, body) }
}

/// A getter's arrays as slices: `vr` holds `nvr` value references, `values` room for
/// `n_values` values. NULL with a non-zero count is refused (naming the argument as the
/// version's header does, [`Version::ARRAYS`]); then `body` runs on the instance. (`call`
/// is a reference to a constant, so that the closure handed to the firewall carries one
/// pointer, not the name and the array names.)
///
/// # Safety
/// See the module documentation; the two arrays are distinct.
#[inline(always)]
pub unsafe fn get<M: Indexed, V: Version, T>(
    c: *mut c_void,
    call: &'static Call,
    (vr, nvr): (*const u32, usize),
    (values, n_values): (*mut T, usize),
    body: impl FnOnce(&mut Instance<M, V>, &[u32], &mut [T]) -> V::Status,
) -> V::Status {
    let run = |inst: &mut Instance<M, V>| {
        let (f, [vr_name, values_name]) = (call.name, V::ARRAYS);
        if let Err(s) = check_array(inst, f, vr_name, vr.is_null(), nvr)
            .and_then(|()| check_array(inst, f, values_name, values.is_null(), n_values))
        {
            return s;
        }
        // SAFETY: both non-NULL for counts > 0 (checked); the master passes nvr value
        // references and room for n_values values, in distinct arrays.
        let (vrs, values) = unsafe { (slice(vr, nvr), slice_mut(values, n_values)) };
        body(inst, vrs, values)
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, *call, run) }
}

/// A setter's arrays as slices, as [`get`] does for a getter's.
///
/// # Safety
/// See the module documentation.
#[inline(always)]
pub unsafe fn set<M: Indexed, V: Version, T>(
    c: *mut c_void,
    call: &'static Call,
    (vr, nvr): (*const u32, usize),
    (values, n_values): (*const T, usize),
    body: impl FnOnce(&mut Instance<M, V>, &[u32], &[T]) -> V::Status,
) -> V::Status {
    let run = |inst: &mut Instance<M, V>| {
        let (f, [vr_name, values_name]) = (call.name, V::ARRAYS);
        if let Err(s) = check_array(inst, f, vr_name, vr.is_null(), nvr)
            .and_then(|()| check_array(inst, f, values_name, values.is_null(), n_values))
        {
            return s;
        }
        // SAFETY: both non-NULL for counts > 0 (checked); the master passes nvr value
        // references and n_values values.
        let (vrs, values) = unsafe { (slice(vr, nvr), slice(values, n_values)) };
        body(inst, vrs, values)
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, *call, run) }
}

// --- Model Exchange: the functions whose C signatures both versions share -------------------

/// The enter-event-mode function (FMI 2.0 §3.2.2, FMI 3.0 §3.2.2).
///
/// # Safety
/// See the module documentation.
pub unsafe fn enter_event_mode<M: Indexed, V: Version>(c: *mut c_void) -> V::Status {
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, V::ME_CALLS.enter_event_mode, Instance::<M, V>::enter_event_mode) }
}

/// The enter-continuous-time-mode function.
///
/// # Safety
/// See the module documentation.
pub unsafe fn enter_continuous_time_mode<M: Indexed, V: Version>(c: *mut c_void) -> V::Status {
    let call = V::ME_CALLS.enter_continuous_time_mode;
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, call, Instance::<M, V>::enter_continuous_time_mode) }
}

/// The set-time function.
///
/// # Safety
/// See the module documentation.
pub unsafe fn set_time<M: Indexed, V: Version>(c: *mut c_void, time: f64) -> V::Status {
    // SAFETY: `c` per the module contract.
    unsafe {
        with_instance(c, V::ME_CALLS.set_time, |inst: &mut Instance<M, V>| inst.set_time(time))
    }
}

/// The set-continuous-states function: `x` holds `nx` states.
///
/// # Safety
/// See the module documentation.
pub unsafe fn set_continuous_states<M: Indexed, V: Version>(
    c: *mut c_void,
    x: *const f64,
    nx: usize,
) -> V::Status {
    let call = V::ME_CALLS.set_continuous_states;
    let body = |inst: &mut Instance<M, V>| {
        if let Err(s) = check_array(inst, call.name, "the states", x.is_null(), nx) {
            return s;
        }
        // SAFETY: non-NULL (checked) with `nx` elements by the module contract.
        inst.set_continuous_states(unsafe { slice(x, nx) })
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, call, body) }
}

/// A function that fills a vector of `n` Reals: get-derivatives, get-event-indicators,
/// get-continuous-states and get-nominals-of-continuous-states (fmi2GetDerivatives is
/// fmi3GetContinuousStateDerivatives): its `call` of [`Version::ME_CALLS`] and the
/// instance method of the same name that fills the vector.
///
/// # Safety
/// See the module documentation.
pub unsafe fn vector_out<M: Indexed, V: Version>(
    c: *mut c_void,
    call: Call,
    out: *mut f64,
    n: usize,
    fill: fn(&mut Instance<M, V>, &mut [f64]) -> V::Status,
) -> V::Status {
    let body = |inst: &mut Instance<M, V>| {
        if let Err(s) = check_array(inst, call.name, "the output vector", out.is_null(), n) {
            return s;
        }
        // SAFETY: non-NULL (checked) with `n` writable elements by the module contract.
        fill(inst, unsafe { slice_mut(out, n) })
    };
    // SAFETY: `c` per the module contract.
    unsafe { with_instance(c, call, body) }
}
