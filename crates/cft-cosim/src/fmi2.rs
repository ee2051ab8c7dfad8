//! The FMI 2.0 participant: an instance of a packaged FMU, loaded by the master's own loader
//! ([`crate::loaded`]) and called through the fmi2 C functions of its shared library, with a
//! name → value-reference map read from the FMU's own modelDescription.xml.

use std::collections::HashMap;
use std::ffi::{CString, c_char, c_int, c_void};
use std::path::Path;

use crate::fmi::{Calls, Instance, Library, Logging, RawInstance, Status, load_error};
use crate::loaded::{file_uri, symbol};
use crate::model_description::{Causality, Type};
use crate::participant::{Component, Participant, StartValue};
pub use crate::participant::{Kind, SlaveError};

/// `fmi2CallbackLogger` (variadic).
type Logger =
    unsafe extern "C" fn(*mut c_void, *const c_char, Status, *const c_char, *const c_char, ...);

unsafe extern "C" {
    /// The master's logger (src/fmi2_logger.c).
    fn cft_cosim_fmi2_logger(
        environment: *mut c_void,
        instance: *const c_char,
        status: Status,
        category: *const c_char,
        format: *const c_char,
        ...
    );
    fn calloc(n: usize, size: usize) -> *mut c_void;
    fn free(p: *mut c_void);
}

/// `fmi2CallbackFunctions` (fmi2FunctionTypes.h).
#[repr(C)]
struct Callbacks {
    logger: Logger,
    allocate_memory: unsafe extern "C" fn(usize, usize) -> *mut c_void,
    free_memory: unsafe extern "C" fn(*mut c_void),
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    component_environment: *mut c_void,
}

/// The fmi2 functions the master calls, looked up once (fmi2FunctionTypes.h).
#[derive(Clone, Copy)]
struct Api {
    instantiate: unsafe extern "C" fn(
        *const c_char,
        c_int,
        *const c_char,
        *const c_char,
        *const Callbacks,
        c_int,
        c_int,
    ) -> RawInstance,
    /// FreeInstance, ExitInitializationMode, Terminate.
    calls: Calls,
    set_debug_logging:
        unsafe extern "C" fn(RawInstance, c_int, usize, *const *const c_char) -> Status,
    setup_experiment: unsafe extern "C" fn(RawInstance, c_int, f64, f64, c_int, f64) -> Status,
    enter_initialization_mode: unsafe extern "C" fn(RawInstance) -> Status,
    get_real: unsafe extern "C" fn(RawInstance, *const u32, usize, *mut f64) -> Status,
    set_real: unsafe extern "C" fn(RawInstance, *const u32, usize, *const f64) -> Status,
    get_integer: unsafe extern "C" fn(RawInstance, *const u32, usize, *mut c_int) -> Status,
    set_integer: unsafe extern "C" fn(RawInstance, *const u32, usize, *const c_int) -> Status,
    set_boolean: unsafe extern "C" fn(RawInstance, *const u32, usize, *const c_int) -> Status,
    set_string:
        unsafe extern "C" fn(RawInstance, *const u32, usize, *const *const c_char) -> Status,
    do_step: unsafe extern "C" fn(RawInstance, f64, f64, c_int) -> Status,
}

impl crate::fmi::Version for Api {
    const NAME: &'static str = "FMI 2.0";
    const ARCHIVE: crate::fmu_archive::Version = crate::fmu_archive::Version::Fmi2;
    const PENDING: bool = true;
    const SET_DEBUG_LOGGING: &'static str = "fmi2SetDebugLogging";
    const GET_FLOAT64: &'static str = "fmi2GetReal";
    const SET_FLOAT64: &'static str = "fmi2SetReal";
    /// The callbacks struct: the FMU may keep its pointer until fmi2FreeInstance (FMI 2.0
    /// §2.1.5).
    type Keep = Box<Callbacks>;

    fn load(library: &libloading::Library) -> Result<Api, String> {
        // SAFETY: each type is the one fmi2FunctionTypes.h declares for the name.
        unsafe {
            Ok(Api {
                instantiate: symbol(library, "fmi2Instantiate")?,
                calls: Calls::load(
                    library,
                    ["fmi2FreeInstance", "fmi2ExitInitializationMode", "fmi2Terminate"],
                )?,
                set_debug_logging: symbol(library, "fmi2SetDebugLogging")?,
                setup_experiment: symbol(library, "fmi2SetupExperiment")?,
                enter_initialization_mode: symbol(library, "fmi2EnterInitializationMode")?,
                get_real: symbol(library, "fmi2GetReal")?,
                set_real: symbol(library, "fmi2SetReal")?,
                get_integer: symbol(library, "fmi2GetInteger")?,
                set_integer: symbol(library, "fmi2SetInteger")?,
                set_boolean: symbol(library, "fmi2SetBoolean")?,
                set_string: symbol(library, "fmi2SetString")?,
                do_step: symbol(library, "fmi2DoStep")?,
            })
        }
    }

    fn calls(&self) -> &Calls {
        &self.calls
    }

    unsafe fn set_debug_logging(
        &self,
        instance: RawInstance,
        on: bool,
        categories: &[*const c_char],
    ) -> Status {
        // SAFETY: the caller's contract.
        unsafe {
            (self.set_debug_logging)(
                instance,
                c_int::from(on),
                categories.len(),
                categories.as_ptr(),
            )
        }
    }

    unsafe fn get_float64(&self, instance: RawInstance, vrs: &[u32], values: &mut [f64]) -> Status {
        // SAFETY: the caller's contract: room for one value per value reference.
        unsafe { (self.get_real)(instance, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }
    }

    unsafe fn set_float64(&self, instance: RawInstance, vrs: &[u32], values: &[f64]) -> Status {
        // SAFETY: the caller's contract: one value per value reference.
        unsafe { (self.set_real)(instance, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
}

/// A loaded FMU archive: its binary and resources unpacked into a folder of the master's,
/// removed when the `Fmu` is dropped; instances borrow it, so it outlives them. One `Fmu` is
/// shared by all runs of a process (instances of it may run on different threads).
pub struct Fmu {
    library: Library<Api>,
    guid: CString,
    resource_uri: CString,
    variables: HashMap<String, (Kind, u32)>,
}

// SAFETY: the function pointers and the library handle may be used from any thread (an FMI
// 2.0 binary's functions are called per instance; instances are not shared between threads),
// and the rest is plain data.
unsafe impl Send for Fmu {}
// SAFETY: as above; `&Fmu` only reads.
unsafe impl Sync for Fmu {}

fn kind_of_type(ty: Type) -> Kind {
    match ty {
        Type::Float64 => Kind::Real,
        Type::Int32 | Type::Other => Kind::Integer,
        Type::Boolean => Kind::Boolean,
        Type::String => Kind::String,
    }
}

impl Fmu {
    /// Loads `path` (opens the archive, unpacks what a run needs, loads the binary).
    /// Instances are made with `loggingOn = true` and only the status log categories on
    /// (see [`crate::fmu_log`]).
    pub fn load(path: &Path) -> Result<Fmu, SlaveError> {
        Fmu::load_cached(path, None)
    }

    /// [`Fmu::load`], with the binary taken from (or stored in) `cache` if given
    /// ([`crate::binary_cache`]).
    pub fn load_cached(
        path: &Path,
        cache: Option<&crate::binary_cache::BinaryCache>,
    ) -> Result<Fmu, SlaveError> {
        let fail = |message: String| load_error(path, message);
        let library = Library::<Api>::load(path, cache)?;
        let loaded = &library.loaded;
        let guid = CString::new(loaded.md.token.as_str()).map_err(|e| fail(e.to_string()))?;
        let resource_uri =
            CString::new(file_uri(&loaded.unpacked.resources)).map_err(|e| fail(e.to_string()))?;
        let variables = loaded
            .md
            .variables
            .iter()
            .map(|v| (v.name.clone(), (kind_of_type(v.ty), v.value_reference)))
            .collect();
        Ok(Fmu { library, guid, resource_uri, variables })
    }

    /// The same FMU, with `loggingOn` = `on` for new instances: `true` switches every
    /// category on (call trace included), `false` instantiates with logging off.
    pub fn with_logging(mut self, on: bool) -> Fmu {
        self.library.logging = Logging::all_or_off(on);
        self
    }

    /// Where its binary came from (the binary cache or the unpack folder).
    pub fn cached(&self) -> &crate::fmu_archive::Cached {
        &self.library.loaded.unpacked.cached
    }

    /// What the master read of the FMU's modelDescription.xml.
    pub fn model_description(&self) -> &crate::model_description::ModelDescription {
        &self.library.loaded.md
    }

    /// Names of the Real outputs, in modelDescription order.
    pub fn real_outputs(&self) -> Vec<String> {
        self.library
            .loaded
            .md
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output && v.ty == Type::Float64)
            .map(|v| v.name.clone())
            .collect()
    }

    pub fn instantiate(&self, name: &str) -> Result<Slave<'_>, SlaveError> {
        self.instantiate_as(name, self.library.logging)
    }

    /// A new instance with fmi2Instantiate's `loggingOn` = `logging_on` (every category on,
    /// or logging off).
    pub fn instantiate_with_logging(
        &self,
        name: &str,
        logging_on: bool,
    ) -> Result<Slave<'_>, SlaveError> {
        self.instantiate_as(name, Logging::all_or_off(logging_on))
    }

    fn instantiate_as(&self, name: &str, logging: Logging) -> Result<Slave<'_>, SlaveError> {
        let library = &self.library;
        let instance =
            library.instantiate(name, logging, "fmi2Instantiate", |c_name, on, environment| {
                let callbacks = Box::new(Callbacks {
                    logger: cft_cosim_fmi2_logger,
                    allocate_memory: calloc,
                    free_memory: free,
                    step_finished: None,
                    component_environment: environment,
                });
                // SAFETY: every pointer is a C string or the callbacks struct, alive for the
                // call; the callbacks and the log context stay alive (kept in the instance)
                // until fmi2FreeInstance (FMI 2.0 §2.1.5: the FMU may keep the pointer).
                let raw = unsafe {
                    (library.api.instantiate)(
                        c_name.as_ptr(),
                        1, // fmi2CoSimulation
                        self.guid.as_ptr(),
                        self.resource_uri.as_ptr(),
                        &*callbacks,
                        0,
                        c_int::from(on),
                    )
                };
                (raw, callbacks)
            })?;
        Ok(Slave { fmu: self, instance })
    }
}

impl Component for Fmu {
    type Instance<'a> = Slave<'a>;

    fn instantiate(&self, name: &str) -> Result<Slave<'_>, SlaveError> {
        Fmu::instantiate(self, name)
    }

    fn real_outputs(&self) -> Vec<String> {
        Fmu::real_outputs(self)
    }

    fn kind_of(&self, name: &str) -> Option<Kind> {
        self.variables.get(name).map(|(k, _)| *k)
    }
}

/// One instance of an FMU.
pub struct Slave<'f> {
    fmu: &'f Fmu,
    instance: Instance<'f, Api>,
}

impl Slave<'_> {
    #[inline]
    fn check(&self, call: &'static str, status: Status) -> Result<(), SlaveError> {
        self.instance.check(call, status)
    }
}

impl Participant for Slave<'_> {
    fn name(&self) -> &str {
        &self.instance.name
    }

    fn variable(&self, name: &str) -> Option<(Kind, u32)> {
        self.fmu.variables.get(name).copied()
    }

    fn set_value(&mut self, vr: u32, value: &StartValue) -> Result<(), SlaveError> {
        let api = &self.fmu.library.api;
        let i = self.instance.raw;
        // SAFETY (each call): a live instance, one value reference and one value.
        match value {
            StartValue::Real(x) => {
                let r = unsafe { (api.set_real)(i, &vr, 1, x) };
                self.check("fmi2SetReal", r)
            }
            StartValue::Integer(x) => {
                let r = unsafe { (api.set_integer)(i, &vr, 1, x) };
                self.check("fmi2SetInteger", r)
            }
            StartValue::Boolean(b) => {
                let b = c_int::from(*b);
                let r = unsafe { (api.set_boolean)(i, &vr, 1, &b) };
                self.check("fmi2SetBoolean", r)
            }
            StartValue::String(s) => {
                // StartValue::convert refuses strings with NUL.
                let c = CString::new(s.as_str()).unwrap_or_default();
                let p = c.as_ptr();
                let r = unsafe { (api.set_string)(i, &vr, 1, &p) };
                self.check("fmi2SetString", r)
            }
        }
    }

    fn setup(&mut self, stop_time: f64) -> Result<(), SlaveError> {
        // SAFETY: a live instance.
        let r = unsafe {
            (self.fmu.library.api.setup_experiment)(self.instance.raw, 0, 0.0, 0.0, 1, stop_time)
        };
        self.check("fmi2SetupExperiment", r)
    }

    fn enter_initialization(&mut self) -> Result<(), SlaveError> {
        // SAFETY: a live instance.
        let r = unsafe { (self.fmu.library.api.enter_initialization_mode)(self.instance.raw) };
        self.check("fmi2EnterInitializationMode", r)
    }

    fn exit_initialization(&mut self) -> Result<(), SlaveError> {
        self.instance.exit_initialization()
    }

    #[inline]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), SlaveError> {
        let n = vrs.len().min(values.len());
        self.instance.get_float64(&vrs[..n], &mut values[..n])
    }

    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), SlaveError> {
        let n = vrs.len().min(values.len());
        self.instance.set_float64(&vrs[..n], &values[..n])
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), SlaveError> {
        let n = vrs.len().min(values.len());
        // SAFETY: a live instance, n value references and room for n values.
        let r = unsafe {
            (self.fmu.library.api.get_integer)(
                self.instance.raw,
                vrs.as_ptr(),
                n,
                values.as_mut_ptr(),
            )
        };
        self.check("fmi2GetInteger", r)
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), SlaveError> {
        // SAFETY: a live instance.
        let r = unsafe { (self.fmu.library.api.do_step)(self.instance.raw, t, h, 1) };
        self.check("fmi2DoStep", r)
    }

    fn terminate(&mut self) -> Result<(), SlaveError> {
        self.instance.terminate()
    }
}
