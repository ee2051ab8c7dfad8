//! What the FMI participants ([`crate::fmi2`], [`crate::fmi3`]) do alike, written once and
//! generic over a small [`Version`] trait: loading the binary and its function table, the
//! loaded FMU ([`Fmu`]: its token, resource location, variable names and Real outputs), the
//! instance life cycle (instantiate, the status log categories, free), the participant
//! ([`Slave`]), the status rules and the messages of failed calls, and the calls both
//! versions make the same way.
//!
//! A version module keeps only what differs: its C types and signatures, its function table
//! (the [`Version`] implementation), its names and its own rules (FMI 3.0's arrays, FMI 2.0's
//! callbacks struct). Every call is monomorphized: the step path has no dynamic dispatch.

use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::Path;

use crate::fmu_archive;
use crate::fmu_log::LogContext;
use crate::loaded::{Loaded, symbol};
use crate::model_description::ModelDescription;
use crate::participant::{Component, Kind, Participant, SlaveError, StartValue};

/// An instance handle (`fmi2Component`, `fmi3Instance`).
pub type RawInstance = *mut c_void;
/// The status type (`fmi2Status`, `fmi3Status`), as the int it is (a C enum): any value an
/// FMU returns is representable.
pub type Status = c_int;
/// A call that takes only the instance (`fmi2Terminate`, `fmi3ExitInitializationMode`, …).
pub(crate) type Plain = unsafe extern "C" fn(RawInstance) -> Status;

/// One FMI version: its function table (the implementing type, looked up once per loaded
/// FMU), its names, and what it does its own way. Implemented by [`crate::fmi2::Api`] and
/// [`crate::fmi3::Api`]; everything else is written once over it.
pub trait Version: FunctionTable + Send + Sync + 'static {
    /// The version's name in messages ("FMI 2.0").
    const NAME: &'static str;
    /// Which archive layout and binaries the version's FMUs have.
    const ARCHIVE: fmu_archive::Version;
    /// Whether status 5 is the version's `Pending`.
    const PENDING: bool;
    /// The Co-Simulation instantiate call's name (in messages).
    const INSTANTIATE: &'static str;
    const GET_FLOAT64: &'static str;
    const SET_FLOAT64: &'static str;
    /// What an instance keeps alive until it is freed besides its log context (FMI 2.0's
    /// callbacks struct).
    type Keep;
    /// What the version reads of the modelDescription besides the names ([`Described`]).
    type Table: Send + Sync;
    /// What one instance keeps between calls (FMI 3.0: the values of partly set arrays).
    type State;

    /// The resource location of the unpacked `resources` folder, as instantiate takes it.
    fn resource_location(resources: &Path) -> Result<CString, String>;
    /// The variables of `md` as the master's loop names them, and the version's own table.
    fn describe(md: &ModelDescription) -> Result<Described<Self::Table>, String>;
    /// A new instance of `fmu` named `name` with `loggingOn` = `on`, its log environment
    /// `environment`: the raw instance (NULL if refused) and what it keeps.
    ///
    /// # Safety
    /// `environment` points to the instance's [`LogContext`], which stays alive (at the
    /// same address) until the instance is freed: the FMU's logger receives it.
    unsafe fn instantiate(
        fmu: &Fmu<Self>,
        name: &CStr,
        on: bool,
        environment: *mut c_void,
    ) -> (RawInstance, Self::Keep);
    /// The state of a new instance.
    fn new_state(table: &Self::Table) -> Self::State;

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

    // The participant calls the versions make their own way ([`Participant`]'s methods of
    // the same names).
    fn set_value(
        s: &mut Slave<'_, Self>,
        handle: u32,
        value: &StartValue,
    ) -> Result<(), SlaveError>;
    fn setup(s: &mut Slave<'_, Self>, stop_time: f64) -> Result<(), SlaveError>;
    fn enter_initialization(s: &mut Slave<'_, Self>) -> Result<(), SlaveError>;
    fn get_real(
        s: &mut Slave<'_, Self>,
        handles: &[u32],
        values: &mut [f64],
    ) -> Result<(), SlaveError>;
    fn set_real(s: &mut Slave<'_, Self>, handles: &[u32], values: &[f64])
    -> Result<(), SlaveError>;
    fn get_integer(
        s: &mut Slave<'_, Self>,
        handles: &[u32],
        values: &mut [i32],
    ) -> Result<(), SlaveError>;
    fn do_step(s: &mut Slave<'_, Self>, t: f64, h: f64) -> Result<(), SlaveError>;
}

/// A version's functions, looked up once per loaded FMU (`function_table!` makes it).
pub trait FunctionTable: Sized {
    /// The C boolean (`fmi2Boolean` an int, `fmi3Boolean` a byte).
    type Boolean: From<bool> + Copy;

    /// Looks the functions up in `library`.
    fn load(library: &libloading::Library) -> Result<Self, String>;
    /// The calls both versions declare alike.
    fn calls(&self) -> &Calls<Self::Boolean>;
}

/// A version's function table, the one place that pairs each C symbol with the type the
/// version's header declares for it: the struct `$api` of the functions the master calls
/// (the [`Calls`] both versions declare alike, named `<prefix>FreeInstance` …, then the
/// version's own, each field named after its symbol's meaning), and its [`FunctionTable`]
/// implementation, whose `load` looks every one up once (a missing one is an error naming
/// it).
macro_rules! function_table {
    (
        $(#[$doc:meta])*
        $api:ident {
            calls: $prefix:ident with $boolean:ty;
            $($field:ident: $symbol:ident => $ty:ty,)*
        }
    ) => {
        $(#[$doc])*
        #[derive(Clone, Copy)]
        pub struct $api {
            calls: $crate::fmi::Calls<$boolean>,
            $($field: $ty,)*
        }

        impl $crate::fmi::FunctionTable for $api {
            type Boolean = $boolean;

            fn load(library: &libloading::Library) -> Result<$api, String> {
                // SAFETY: each type is the one the version's header declares for the symbol
                // it is paired with in the table.
                unsafe {
                    Ok($api {
                        calls: $crate::fmi::Calls::load(library, [
                            concat!(stringify!($prefix), "FreeInstance"),
                            concat!(stringify!($prefix), "ExitInitializationMode"),
                            concat!(stringify!($prefix), "Terminate"),
                            concat!(stringify!($prefix), "SetDebugLogging"),
                        ])?,
                        $($field: $crate::loaded::symbol(library, stringify!($symbol))?,)*
                    })
                }
            }

            fn calls(&self) -> &$crate::fmi::Calls<$boolean> {
                &self.calls
            }
        }
    };
}
pub(crate) use function_table;

/// What the master's loop needs of a modelDescription, and the version's own table.
pub struct Described<T> {
    /// Element names (`q[2]`, `robot`) → kind and handle.
    pub variables: HashMap<String, (Kind, u32)>,
    /// Element names of the Real (Float64) outputs, in modelDescription order.
    pub real_outputs: Vec<String>,
    pub table: T,
}

/// `SetDebugLogging(instance, loggingOn, nCategories, categories)`.
type SetDebugLogging<B> =
    unsafe extern "C" fn(RawInstance, B, usize, *const *const c_char) -> Status;

/// The calls that both versions declare with the same signature (but for the version's
/// boolean `B`): the version's names for them (in messages) and the functions.
#[derive(Clone, Copy)]
pub struct Calls<B> {
    free_instance: unsafe extern "C" fn(RawInstance),
    exit_initialization_mode: (&'static str, Plain),
    terminate: (&'static str, Plain),
    set_debug_logging: (&'static str, SetDebugLogging<B>),
}

impl<B> Calls<B> {
    /// Looks up `[free_instance, exit_initialization_mode, terminate, set_debug_logging]`, as
    /// the version names them, in `library`.
    pub(crate) fn load(
        library: &libloading::Library,
        [free, exit, terminate, set_debug_logging]: [&'static str; 4],
    ) -> Result<Calls<B>, String> {
        // SAFETY: both versions' function types headers declare `void (instance)` for the
        // first, `status (instance)` for the next two and `status (instance, boolean,
        // size_t, const string[])` for the last, `B` being the version's boolean.
        unsafe {
            Ok(Calls {
                free_instance: symbol(library, free)?,
                exit_initialization_mode: (exit, symbol(library, exit)?),
                terminate: (terminate, symbol(library, terminate)?),
                set_debug_logging: (set_debug_logging, symbol(library, set_debug_logging)?),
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

/// A loaded FMU archive of version `V`: its binary and resources unpacked into a folder of
/// the master's, removed when the `Fmu` is dropped; instances borrow it, so it outlives them.
/// One `Fmu` is shared by all runs of a process (instances of it may run on different
/// threads: the functions are called per instance, instances are not shared between
/// threads, and the rest is plain data).
pub struct Fmu<V: Version> {
    pub(crate) api: V,
    loaded: Loaded,
    /// The declared categories of [`crate::fmu_log::WANTED_CATEGORIES`].
    wanted: Vec<CString>,
    logging: Logging,
    /// FMI 2.0 `guid`, FMI 3.0 `instantiationToken`.
    pub(crate) token: CString,
    pub(crate) resource_location: CString,
    described: Described<V::Table>,
}

impl<V: Version> Fmu<V> {
    /// Loads `path` (opens the archive, unpacks what a run needs, loads the binary and looks
    /// its functions up). Instances are made with `loggingOn = true` and only the status log
    /// categories on (see [`crate::fmu_log`]).
    pub fn load(path: &Path) -> Result<Fmu<V>, SlaveError> {
        Fmu::load_cached(path, None)
    }

    /// [`Fmu::load`], with the binary taken from (or stored in) `cache` if given
    /// ([`crate::binary_cache`]).
    pub fn load_cached(
        path: &Path,
        cache: Option<&crate::binary_cache::BinaryCache>,
    ) -> Result<Fmu<V>, SlaveError> {
        let fail = |message: String| load_error(path, message);
        let loaded = crate::loaded::load(path, V::ARCHIVE, cache)?;
        let api = V::load(&loaded.library).map_err(fail)?;
        let wanted = crate::fmu_log::wanted_of(&loaded.md.log_categories);
        let token = CString::new(loaded.md.token.as_str()).map_err(|e| fail(e.to_string()))?;
        let resource_location = V::resource_location(&loaded.unpacked.resources).map_err(fail)?;
        let described = V::describe(&loaded.md).map_err(fail)?;
        Ok(Fmu {
            api,
            loaded,
            wanted,
            logging: Logging::Status,
            token,
            resource_location,
            described,
        })
    }

    /// The same FMU, with `loggingOn` = `on` for new instances: `true` switches every
    /// category on (call trace included), `false` instantiates with logging off.
    pub fn with_logging(mut self, on: bool) -> Fmu<V> {
        self.logging = Logging::all_or_off(on);
        self
    }

    /// Where its binary came from (the binary cache or the unpack folder).
    pub fn cached(&self) -> &crate::fmu_archive::Cached {
        &self.loaded.unpacked.cached
    }

    /// What the master read of the FMU's modelDescription.xml.
    pub fn model_description(&self) -> &ModelDescription {
        &self.loaded.md
    }

    /// The version's own table of the modelDescription.
    pub(crate) fn table(&self) -> &V::Table {
        &self.described.table
    }

    /// Element names of the Real (Float64) outputs, in modelDescription order (the same
    /// names and order in both versions).
    pub fn real_outputs(&self) -> Vec<String> {
        self.described.real_outputs.clone()
    }

    /// A new instance named `name`, logging as the FMU says ([`Fmu::with_logging`]).
    pub fn instantiate(&self, name: &str) -> Result<Slave<'_, V>, SlaveError> {
        self.instantiate_as(name, self.logging)
    }

    /// A new instance with `loggingOn` = `logging_on` (every category on, or logging off).
    pub fn instantiate_with_logging(
        &self,
        name: &str,
        logging_on: bool,
    ) -> Result<Slave<'_, V>, SlaveError> {
        self.instantiate_as(name, Logging::all_or_off(logging_on))
    }

    /// A new instance named `name` logging as `logging`, made by the version's instantiate
    /// call from the C name, `loggingOn` and the log context's pointer (the environment the
    /// version's logger gets).
    fn instantiate_as(&self, name: &str, logging: Logging) -> Result<Slave<'_, V>, SlaveError> {
        let fail =
            |message: String| SlaveError::Instantiate { instance: name.to_string(), message };
        let c_name = CString::new(name).map_err(|e| fail(e.to_string()))?;
        let log = LogContext::new(name);
        let environment = &*log as *const LogContext as *mut c_void;
        // SAFETY: the log context is boxed (a stable address) and kept in the instance, which
        // frees the FMU's instance before dropping it.
        let (raw, keep) =
            unsafe { V::instantiate(self, &c_name, logging != Logging::Off, environment) };
        if raw.is_null() {
            let said = log.take_last().map(|m| format!(": {m}")).unwrap_or_default();
            return Err(fail(format!("{} returned NULL{said}", V::INSTANTIATE)));
        }
        let instance = Instance { api: &self.api, name: name.to_string(), raw, log, _keep: keep };
        if logging == Logging::Status {
            // Every category off, then the wanted ones on (FMI 2.0 §2.1.5, FMI 3.0 §2.3.5:
            // with nCategories = 0 the switch applies to all categories).
            instance.set_debug_logging(false, &[])?;
            if !self.wanted.is_empty() {
                let list: Vec<*const c_char> = self.wanted.iter().map(|c| c.as_ptr()).collect();
                instance.set_debug_logging(true, &list)?;
            }
        }
        Ok(Slave { fmu: self, instance, state: V::new_state(self.table()) })
    }
}

impl<V: Version> Component for Fmu<V> {
    type Instance<'a> = Slave<'a, V>;

    fn instantiate(&self, name: &str) -> Result<Slave<'_, V>, SlaveError> {
        Fmu::instantiate(self, name)
    }

    fn real_outputs(&self) -> Vec<String> {
        Fmu::real_outputs(self)
    }

    fn kind_of(&self, name: &str) -> Option<Kind> {
        self.described.variables.get(name).map(|(k, _)| *k)
    }
}

/// The load error of `path`.
pub(crate) fn load_error(path: &Path, message: String) -> SlaveError {
    SlaveError::Load { path: path.display().to_string(), message }
}

/// One instance of an FMU of version `V`, as the master's loop calls it.
pub struct Slave<'f, V: Version> {
    pub(crate) fmu: &'f Fmu<V>,
    pub(crate) instance: Instance<'f, V>,
    pub(crate) state: V::State,
}

impl<V: Version> Slave<'_, V> {
    /// Ok for OK and Warning, else the failure of `call`.
    #[inline]
    pub(crate) fn check(&self, call: &'static str, status: Status) -> Result<(), SlaveError> {
        self.instance.check(call, status)
    }
}

impl<V: Version> Participant for Slave<'_, V> {
    fn name(&self) -> &str {
        &self.instance.name
    }

    fn variable(&self, name: &str) -> Option<(Kind, u32)> {
        self.fmu.described.variables.get(name).copied()
    }

    fn set_value(&mut self, handle: u32, value: &StartValue) -> Result<(), SlaveError> {
        V::set_value(self, handle, value)
    }

    fn setup(&mut self, stop_time: f64) -> Result<(), SlaveError> {
        V::setup(self, stop_time)
    }

    fn enter_initialization(&mut self) -> Result<(), SlaveError> {
        V::enter_initialization(self)
    }

    fn exit_initialization(&mut self) -> Result<(), SlaveError> {
        self.instance.exit_initialization()
    }

    #[inline]
    fn get_real(&mut self, handles: &[u32], values: &mut [f64]) -> Result<(), SlaveError> {
        V::get_real(self, handles, values)
    }

    #[inline]
    fn set_real(&mut self, handles: &[u32], values: &[f64]) -> Result<(), SlaveError> {
        V::set_real(self, handles, values)
    }

    fn get_integer(&mut self, handles: &[u32], values: &mut [i32]) -> Result<(), SlaveError> {
        V::get_integer(self, handles, values)
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), SlaveError> {
        V::do_step(self, t, h)
    }

    fn terminate(&mut self) -> Result<(), SlaveError> {
        self.instance.terminate()
    }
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

    /// `SetDebugLogging` with `loggingOn` = `on` for `categories` (none: all), checked.
    fn set_debug_logging(&self, on: bool, categories: &[*const c_char]) -> Result<(), SlaveError> {
        let (call, f) = self.api.calls().set_debug_logging;
        // SAFETY: a live instance and `categories.len()` C strings alive for the call.
        let r = unsafe { f(self.raw, V::Boolean::from(on), categories.len(), categories.as_ptr()) };
        self.check(call, r)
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
