//! What the FMI participants ([`crate::fmi2`], [`crate::fmi3`]) do alike, written once and
//! generic over a small [`Version`] trait: loading the binary and its function table, the
//! instance life cycle (instantiate, the status log categories, free), the status rules and
//! the messages of failed calls, and the calls both versions make the same way.
//!
//! A version module keeps only what differs: its C types and signatures, its function table
//! (the [`Version`] implementation), its names and its own rules (FMI 3.0's arrays, FMI 2.0's
//! callbacks struct). Every call is monomorphized: the step path has no dynamic dispatch.

use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::Path;

use crate::fmu_archive;
use crate::fmu_log::LogContext;
use crate::loaded::{Loaded, symbol};
use crate::participant::SlaveError;

/// An instance handle (`fmi2Component`, `fmi3Instance`).
pub(crate) type RawInstance = *mut c_void;
/// The status type (`fmi2Status`, `fmi3Status`), as the int it is (a C enum): any value an
/// FMU returns is representable.
pub(crate) type Status = c_int;
/// A call that takes only the instance (`fmi2Terminate`, `fmi3ExitInitializationMode`, …).
pub(crate) type Plain = unsafe extern "C" fn(RawInstance) -> Status;

/// One FMI version's function table and names, as the shared code calls them.
pub(crate) trait Version: Sized {
    /// The version's name in messages ("FMI 2.0").
    const NAME: &'static str;
    /// Which archive layout and binaries the version's FMUs have.
    const ARCHIVE: fmu_archive::Version;
    /// Whether status 5 is the version's `Pending`.
    const PENDING: bool;
    const SET_DEBUG_LOGGING: &'static str;
    const GET_FLOAT64: &'static str;
    const SET_FLOAT64: &'static str;
    /// What an instance keeps alive until it is freed besides its log context (FMI 2.0's
    /// callbacks struct).
    type Keep;

    /// Looks the functions up in `library`.
    fn load(library: &libloading::Library) -> Result<Self, String>;
    /// The calls both versions declare alike.
    fn calls(&self) -> &Calls;

    /// `SetDebugLogging(instance, on, categories)`.
    ///
    /// # Safety
    /// `instance` is live and every category pointer a C string alive for the call.
    unsafe fn set_debug_logging(
        &self,
        instance: RawInstance,
        on: bool,
        categories: &[*const c_char],
    ) -> Status;
    /// `GetReal`/`GetFloat64` of the value references `vrs` into `values`.
    ///
    /// # Safety
    /// `instance` is live; `values` has room for what `vrs` stand for.
    unsafe fn get_float64(&self, instance: RawInstance, vrs: &[u32], values: &mut [f64]) -> Status;
    /// `SetReal`/`SetFloat64` of the value references `vrs` from `values`.
    ///
    /// # Safety
    /// `instance` is live; `values` holds what `vrs` stand for.
    unsafe fn set_float64(&self, instance: RawInstance, vrs: &[u32], values: &[f64]) -> Status;
}

/// The calls that both versions declare with the same signature: the version's names for
/// them (in messages) and the functions.
#[derive(Clone, Copy)]
pub(crate) struct Calls {
    free_instance: unsafe extern "C" fn(RawInstance),
    exit_initialization_mode: (&'static str, Plain),
    terminate: (&'static str, Plain),
}

impl Calls {
    /// Looks up `[free_instance, exit_initialization_mode, terminate]`, as the version names
    /// them, in `library`.
    pub(crate) fn load(
        library: &libloading::Library,
        [free, exit, terminate]: [&'static str; 3],
    ) -> Result<Calls, String> {
        // SAFETY: both versions' function types headers declare `void (instance)` for the
        // first and `status (instance)` for the other two.
        unsafe {
            Ok(Calls {
                free_instance: symbol(library, free)?,
                exit_initialization_mode: (exit, symbol(library, exit)?),
                terminate: (terminate, symbol(library, terminate)?),
            })
        }
    }
}

/// The text of a failed status of version `V`: None for OK and Warning (they go on),
/// otherwise what failed (an undefined status included).
pub(crate) fn status_failure<V: Version>(status: Status) -> Option<String> {
    match status {
        0 | 1 => None,
        2 => Some("Discard".into()),
        3 => Some("Error".into()),
        4 => Some("Fatal".into()),
        5 if V::PENDING => Some("Pending (this master does not run steps asynchronously)".into()),
        other => Some(format!("status {other}, which {} does not define", V::NAME)),
    }
}

/// How new instances log.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum Logging {
    /// `loggingOn = true`, then only the status categories ([`crate::fmu_log`]).
    Status,
    /// `loggingOn = true`: every category.
    All,
    /// `loggingOn = false`.
    Off,
}

impl Logging {
    /// `loggingOn` = `on` with every category, or logging off.
    pub(crate) fn all_or_off(on: bool) -> Logging {
        if on { Logging::All } else { Logging::Off }
    }
}

/// A loaded FMU of version `V`: the function table, the unpacked archive and how new
/// instances log.
pub(crate) struct Library<V> {
    pub(crate) api: V,
    pub(crate) loaded: Loaded,
    /// The declared categories of [`crate::fmu_log::WANTED_CATEGORIES`].
    wanted: Vec<CString>,
    pub(crate) logging: Logging,
}

impl<V: Version> Library<V> {
    /// Loads `path` (the archive opened, what a run needs unpacked, the binary loaded and its
    /// functions looked up), the binary taken from (or stored in) `cache` if given.
    pub(crate) fn load(
        path: &Path,
        cache: Option<&crate::binary_cache::BinaryCache>,
    ) -> Result<Library<V>, SlaveError> {
        let loaded = crate::loaded::load(path, V::ARCHIVE, cache)?;
        let api = V::load(&loaded.library).map_err(|e| load_error(path, e))?;
        let wanted = crate::fmu_log::wanted_of(&loaded.md.log_categories);
        Ok(Library { api, loaded, wanted, logging: Logging::Status })
    }

    /// A new instance named `name` logging as `logging`: `call` makes it (the version's
    /// instantiate function) from the C name, `loggingOn` and the log context's pointer (the
    /// environment the version's logger gets), and names itself `call_name` in messages.
    pub(crate) fn instantiate(
        &self,
        name: &str,
        logging: Logging,
        call_name: &str,
        call: impl FnOnce(&CStr, bool, *mut c_void) -> (RawInstance, V::Keep),
    ) -> Result<Instance<'_, V>, SlaveError> {
        let fail =
            |message: String| SlaveError::Instantiate { instance: name.to_string(), message };
        let c_name = CString::new(name).map_err(|e| fail(e.to_string()))?;
        let log = LogContext::new(name);
        let environment = &*log as *const LogContext as *mut c_void;
        let (raw, keep) = call(&c_name, logging != Logging::Off, environment);
        if raw.is_null() {
            let said = log.take_last().map(|m| format!(": {m}")).unwrap_or_default();
            return Err(fail(format!("{call_name} returned NULL{said}")));
        }
        let instance = Instance { api: &self.api, name: name.to_string(), raw, log, _keep: keep };
        if logging == Logging::Status {
            // Every category off, then the wanted ones on (FMI 2.0 §2.1.5, FMI 3.0 §2.3.5:
            // with nCategories = 0 the switch applies to all categories).
            // SAFETY: a live instance; no categories.
            let r = unsafe { self.api.set_debug_logging(instance.raw, false, &[]) };
            instance.check(V::SET_DEBUG_LOGGING, r)?;
            if !self.wanted.is_empty() {
                let list: Vec<*const c_char> = self.wanted.iter().map(|c| c.as_ptr()).collect();
                // SAFETY: a live instance and `list.len()` C strings alive for the call.
                let r = unsafe { self.api.set_debug_logging(instance.raw, true, &list) };
                instance.check(V::SET_DEBUG_LOGGING, r)?;
            }
        }
        Ok(instance)
    }
}

/// The load error of `path`.
pub(crate) fn load_error(path: &Path, message: String) -> SlaveError {
    SlaveError::Load { path: path.display().to_string(), message }
}

/// One live instance of version `V`, freed when dropped (its log context and what it keeps
/// outlive the call).
pub(crate) struct Instance<'f, V: Version> {
    api: &'f V,
    pub(crate) name: String,
    pub(crate) raw: RawInstance,
    log: Box<LogContext>,
    _keep: V::Keep,
}

impl<V: Version> Drop for Instance<'_, V> {
    fn drop(&mut self) {
        // SAFETY: the instance is live and freed once; the log context and what it keeps are
        // fields, dropped after this call.
        unsafe { (self.api.calls().free_instance)(self.raw) };
    }
}

impl<V: Version> Instance<'_, V> {
    /// Ok for OK and Warning, else the failure of `call`.
    #[inline]
    pub(crate) fn check(&self, call: &'static str, status: Status) -> Result<(), SlaveError> {
        match status {
            0 | 1 => Ok(()),
            other => Err(self.failed(call, other)),
        }
    }

    #[cold]
    fn failed(&self, call: &'static str, status: Status) -> SlaveError {
        self.refused(call, status_failure::<V>(status).unwrap_or_default())
    }

    /// The failure of `call` with status text `status` and what the instance said last.
    #[cold]
    pub(crate) fn refused(&self, call: &'static str, status: String) -> SlaveError {
        SlaveError::Call { instance: self.name.clone(), call, status, said: self.log.take_last() }
    }

    /// A call that takes only the instance, checked.
    fn plain(&self, (call, f): (&'static str, Plain)) -> Result<(), SlaveError> {
        // SAFETY: a live instance.
        let r = unsafe { f(self.raw) };
        self.check(call, r)
    }

    pub(crate) fn exit_initialization(&self) -> Result<(), SlaveError> {
        self.plain(self.api.calls().exit_initialization_mode)
    }

    pub(crate) fn terminate(&self) -> Result<(), SlaveError> {
        self.plain(self.api.calls().terminate)
    }

    /// The Float64 (Real) values of `vrs` into `values`, checked.
    #[inline]
    pub(crate) fn get_float64(&self, vrs: &[u32], values: &mut [f64]) -> Result<(), SlaveError> {
        // SAFETY: a live instance; the version's rules say how many values `vrs` stand for
        // and the caller passes room for them (the FMU checks the count where it is given).
        let r = unsafe { self.api.get_float64(self.raw, vrs, values) };
        self.check(V::GET_FLOAT64, r)
    }

    /// Sets the Float64 (Real) values of `vrs` from `values`, checked.
    #[inline]
    pub(crate) fn set_float64(&self, vrs: &[u32], values: &[f64]) -> Result<(), SlaveError> {
        // SAFETY: as for `get_float64`.
        let r = unsafe { self.api.set_float64(self.raw, vrs, values) };
        self.check(V::SET_FLOAT64, r)
    }
}
