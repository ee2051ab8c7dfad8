//! The FMU-state functions both versions share (FMI 2.0 §2.1.8, FMI 3.0 §2.3.5), over the
//! core's owned states ([`crate::instance::Core`]): get (into a new state or into one the
//! master passes back), free, the serialized size, serialize. A version's instance
//! implements [`HoldsStates`] (its core, its logger, how its standard spells "FMU state");
//! restore and deserialize stay with the version, which maps their refusals onto its state
//! machine.

use std::ffi::c_void;

use crate::blob::Machine;
use crate::index::Indexed;
use crate::instance::{Core, Handle};
use crate::machine::Guarded;

/// An instance whose FMU states the shared functions handle.
pub trait HoldsStates: Guarded {
    type Model: Indexed;
    type Machine: Machine;
    /// How the standard spells the FMU state in its names and messages: `FMUstate` (FMI
    /// 2.0), `FMUState` (FMI 3.0).
    const FMU_STATE: &'static str;

    fn core(&self) -> &Core<Self::Model, Self::Machine>;
    fn core_mut(&mut self) -> &mut Core<Self::Model, Self::Machine>;
    /// Logs the call (category `logCall`), formatting only when that is on.
    fn log_call(&self, message: impl FnOnce() -> String);
}

/// The refusal of a state pointer this instance does not own.
pub fn not_owned<I: HoldsStates>(inst: &I, function: &str) -> I::Status {
    inst.refuse(&format!(
        "{function}: the {} was not created by this instance or was already freed",
        I::FMU_STATE
    ))
}

/// Get-FMU-state: stores the current state into `*slot`, into the FMU state already there
/// (which the standards let the FMU overwrite), or into a new one.
pub fn get<I: HoldsStates>(inst: &mut I, function: &str, slot: &mut *mut c_void) -> I::Status {
    inst.log_call(|| format!("{function}(*{}={:?})", I::FMU_STATE, *slot));
    let existing = Handle::from_raw(*slot);
    if existing.is_null() {
        let snapshot = inst.core().snapshot();
        *slot = inst.core_mut().adopt(snapshot).as_raw();
        I::OK
    } else if inst.core_mut().save_into(existing) {
        I::OK
    } else {
        inst.refuse(&format!(
            "{function}: *{} is neither NULL nor an FMU state of this instance",
            I::FMU_STATE
        ))
    }
}

/// Free-FMU-state: frees `*slot` and sets it to NULL; NULL is a no-op.
pub fn free<I: HoldsStates>(inst: &mut I, function: &str, slot: &mut *mut c_void) -> I::Status {
    inst.log_call(|| format!("{function}(*{}={:?})", I::FMU_STATE, *slot));
    if slot.is_null() {
        return I::OK;
    }
    if !inst.core_mut().free(Handle::from_raw(*slot)) {
        return not_owned(inst, function);
    }
    *slot = std::ptr::null_mut();
    I::OK
}

/// Serialized-FMU-state-size: the number of bytes of `state` serialized.
pub fn serialized_size<I: HoldsStates>(
    inst: &I,
    function: &str,
    state: *mut c_void,
    size: &mut usize,
) -> I::Status {
    inst.log_call(|| format!("{function}({}={state:?})", I::FMU_STATE));
    match inst.core().serialize(Handle::from_raw(state)) {
        Some(bytes) => {
            *size = bytes.len();
            I::OK
        }
        None => not_owned(inst, function),
    }
}

/// Serialize-FMU-state: `state` serialized into `out`, which must be large enough (the
/// refusal names `size_function`, which tells the size).
pub fn serialize<I: HoldsStates>(
    inst: &I,
    function: &str,
    size_function: &str,
    state: *mut c_void,
    out: &mut [u8],
) -> I::Status {
    inst.log_call(|| format!("{function}({}={state:?}, size={})", I::FMU_STATE, out.len()));
    match inst.core().serialize(Handle::from_raw(state)) {
        Some(bytes) if bytes.len() <= out.len() => {
            out[..bytes.len()].copy_from_slice(&bytes);
            I::OK
        }
        Some(bytes) => inst.refuse(&format!(
            "{function}: the buffer of {} bytes is too small for the {}-byte FMU state (ask \
             {size_function})",
            out.len(),
            bytes.len()
        )),
        None => not_owned(inst, function),
    }
}
