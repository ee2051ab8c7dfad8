//! The FMU-state functions of an instance (FMI 2.0 §2.1.8, FMI 3.0 §2.3.5), written once
//! for both versions over the core's owned states ([`crate::instance::Core`]): get (into a
//! new state or into one the master passes back), set (through the core's one restore
//! path), free, the serialized size, serialize, deserialize. The names come from the
//! version's [`Calls`](crate::version::Calls), the spelling of "FMU state" from
//! [`Version::FMU_STATE`].

use std::ffi::c_void;

use crate::fmi::Instance;
use crate::index::Indexed;
use crate::instance::Handle;
use crate::version::Version;

impl<M: Indexed, V: Version> Instance<M, V> {
    /// The refusal of a state pointer this instance does not own.
    fn not_owned(&self, function: &str) -> V::Status {
        self.refuse(&format!(
            "{function}: the {} was not created by this instance or was already freed",
            V::FMU_STATE
        ))
    }

    /// The refusal of a `*FMUstate` that is neither NULL nor a state of this instance.
    fn not_a_target(&self, function: &str) -> V::Status {
        self.refuse(&format!(
            "{function}: *{} is neither NULL nor an FMU state of this instance",
            V::FMU_STATE
        ))
    }

    /// Get-FMU-state: stores the current state into `*slot`, into the FMU state already
    /// there (which the standards let the FMU overwrite), or into a new one.
    pub fn get_fmu_state(&mut self, slot: &mut *mut c_void) -> V::Status {
        let f = V::CALLS.get_fmu_state.name;
        self.log.call(|| format!("{f}(*{}={:?})", V::FMU_STATE, *slot));
        let existing = Handle::from_raw(*slot);
        if existing.is_null() {
            let snapshot = self.core.snapshot();
            *slot = self.core.adopt(snapshot).as_raw();
            V::OK
        } else if self.core.save_into(existing) {
            V::OK
        } else {
            self.not_a_target(f)
        }
    }

    /// Set-FMU-state: the state passes the core's restore path, or the instance stays as
    /// it was.
    pub fn set_fmu_state(&mut self, state: *mut c_void) -> V::Status {
        let f = V::CALLS.set_fmu_state.name;
        self.log.call(|| format!("{f}({}={state:?})", V::FMU_STATE));
        match self.core.restore(Handle::from_raw(state)) {
            Ok(true) => {
                self.strings.clear();
                self.restored();
                V::OK
            }
            Ok(false) => self.not_owned(f),
            Err(r) => self.failed(f, r),
        }
    }

    /// Free-FMU-state: frees `*slot` and sets it to NULL; NULL is a no-op.
    pub fn free_fmu_state(&mut self, slot: &mut *mut c_void) -> V::Status {
        let f = V::CALLS.free_fmu_state.name;
        self.log.call(|| format!("{f}(*{}={:?})", V::FMU_STATE, *slot));
        if slot.is_null() {
            return V::OK;
        }
        if !self.core.free(Handle::from_raw(*slot)) {
            return self.not_owned(f);
        }
        *slot = std::ptr::null_mut();
        V::OK
    }

    /// Serialized-FMU-state-size: the number of bytes of `state` serialized.
    pub fn serialized_fmu_state_size(&self, state: *mut c_void, size: &mut usize) -> V::Status {
        let f = V::CALLS.serialized_fmu_state_size.name;
        self.log.call(|| format!("{f}({}={state:?})", V::FMU_STATE));
        match self.core.serialize(Handle::from_raw(state)) {
            Some(bytes) => {
                *size = bytes.len();
                V::OK
            }
            None => self.not_owned(f),
        }
    }

    /// Serialize-FMU-state: `state` serialized into `out`, which must be large enough (the
    /// refusal names the function that tells the size).
    pub fn serialize_fmu_state(&self, state: *mut c_void, out: &mut [u8]) -> V::Status {
        let f = V::CALLS.serialize_fmu_state.name;
        self.log.call(|| format!("{f}({}={state:?}, size={})", V::FMU_STATE, out.len()));
        match self.core.serialize(Handle::from_raw(state)) {
            Some(bytes) if bytes.len() <= out.len() => {
                out[..bytes.len()].copy_from_slice(&bytes);
                V::OK
            }
            Some(bytes) => self.refuse(&format!(
                "{f}: the buffer of {} bytes is too small for the {}-byte FMU state (ask {})",
                out.len(),
                bytes.len(),
                V::CALLS.serialized_fmu_state_size.name
            )),
            None => self.not_owned(f),
        }
    }

    /// Deserialize-FMU-state: `*slot` must be NULL (a new state is made) or one of this
    /// instance's states (the standards let the FMU overwrite it); the bytes are checked
    /// completely (envelope, then the restore path's rules) before they become a state.
    pub fn deserialize_fmu_state(&mut self, bytes: &[u8], slot: &mut *mut c_void) -> V::Status {
        let f = V::CALLS.deserialize_fmu_state.name;
        self.log.call(|| format!("{f}(size={}, *{}={:?})", bytes.len(), V::FMU_STATE, *slot));
        let existing = Handle::from_raw(*slot);
        if !existing.is_null() && !self.core.owns(existing) {
            return self.not_a_target(f);
        }
        let state = match self.core.deserialize(bytes) {
            Ok(state) => state,
            Err(e) => return self.refuse(&format!("{f}: {e}")),
        };
        if existing.is_null() {
            *slot = self.core.adopt(state).as_raw();
        } else if let Some(target) = self.core.saved_mut(existing) {
            *target = state;
        }
        V::OK
    }
}
