//! The FMI 2.0 participant: an instance of a packaged FMU, loaded by the master's own loader
//! ([`crate::loaded`]) and called through the fmi2 C functions of its shared library, with a
//! name → value-reference map read from the FMU's own modelDescription.xml. What both
//! versions do alike is [`crate::fmi`]; this module is FMI 2.0's function table and calls.

use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_int, c_void};
use std::path::Path;

use crate::fmi::{Described, RawInstance, Status};
use crate::loaded::file_uri;
use crate::model_description::{Causality, ModelDescription, Type};
use crate::participant::StartValue;
pub use crate::participant::{Kind, SlaveError};

/// A loaded FMI 2.0 FMU ([`crate::fmi::Fmu`]).
pub type Fmu = crate::fmi::Fmu<Api>;
/// One instance of an FMI 2.0 FMU.
pub type Slave<'f> = crate::fmi::Slave<'f, Api>;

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
pub struct Callbacks {
    logger: Logger,
    allocate_memory: unsafe extern "C" fn(usize, usize) -> *mut c_void,
    free_memory: unsafe extern "C" fn(*mut c_void),
    step_finished: Option<unsafe extern "C" fn(*mut c_void, Status)>,
    component_environment: *mut c_void,
}

crate::fmi::function_table! {
    /// The fmi2 functions the master calls, looked up once (fmi2FunctionTypes.h).
    Api {
        calls: fmi2 with c_int;
        instantiate: fmi2Instantiate => unsafe extern "C" fn(
            *const c_char,
            c_int,
            *const c_char,
            *const c_char,
            *const Callbacks,
            c_int,
            c_int,
        ) -> RawInstance,
        setup_experiment: fmi2SetupExperiment =>
            unsafe extern "C" fn(RawInstance, c_int, f64, f64, c_int, f64) -> Status,
        enter_initialization_mode: fmi2EnterInitializationMode =>
            unsafe extern "C" fn(RawInstance) -> Status,
        get_real: fmi2GetReal =>
            unsafe extern "C" fn(RawInstance, *const u32, usize, *mut f64) -> Status,
        set_real: fmi2SetReal =>
            unsafe extern "C" fn(RawInstance, *const u32, usize, *const f64) -> Status,
        get_integer: fmi2GetInteger =>
            unsafe extern "C" fn(RawInstance, *const u32, usize, *mut c_int) -> Status,
        set_integer: fmi2SetInteger =>
            unsafe extern "C" fn(RawInstance, *const u32, usize, *const c_int) -> Status,
        set_boolean: fmi2SetBoolean =>
            unsafe extern "C" fn(RawInstance, *const u32, usize, *const c_int) -> Status,
        set_string: fmi2SetString =>
            unsafe extern "C" fn(RawInstance, *const u32, usize, *const *const c_char) -> Status,
        do_step: fmi2DoStep => unsafe extern "C" fn(RawInstance, f64, f64, c_int) -> Status,
    }
}

/// The master's callbacks, with `environment` (a [`crate::fmu_log::LogContext`]) as the
/// component environment: the FMU may keep the pointer until fmi2FreeInstance.
pub(crate) fn callbacks(environment: *mut c_void) -> Box<Callbacks> {
    Box::new(Callbacks {
        logger: cft_cosim_fmi2_logger,
        allocate_memory: calloc,
        free_memory: free,
        step_finished: None,
        component_environment: environment,
    })
}

fn kind_of_type(ty: Type) -> Kind {
    match ty {
        Type::Float64 => Kind::Real,
        Type::Int32 | Type::Other => Kind::Integer,
        Type::Boolean => Kind::Boolean,
        Type::String => Kind::String,
    }
}

impl crate::fmi::Version for Api {
    const NAME: &'static str = "FMI 2.0";
    const ARCHIVE: crate::fmu_archive::Version = crate::fmu_archive::Version::Fmi2;
    const PENDING: bool = true;
    const INSTANTIATE: &'static str = "fmi2Instantiate";
    const GET_FLOAT64: &'static str = "fmi2GetReal";
    const SET_FLOAT64: &'static str = "fmi2SetReal";
    /// The callbacks struct: the FMU may keep its pointer until fmi2FreeInstance (FMI 2.0
    /// §2.1.5).
    type Keep = Box<Callbacks>;
    /// Nothing beyond the names: a value reference is the handle.
    type Table = ();
    type State = ();

    fn resource_location(resources: &Path) -> Result<CString, String> {
        CString::new(file_uri(resources)).map_err(|e| e.to_string())
    }

    fn describe(md: &ModelDescription) -> Result<Described<()>, String> {
        let variables = md
            .variables
            .iter()
            .map(|v| (v.name.clone(), (kind_of_type(v.ty), v.value_reference)))
            .collect::<HashMap<_, _>>();
        let real_outputs = md
            .variables
            .iter()
            .filter(|v| v.causality == Causality::Output && v.ty == Type::Float64)
            .map(|v| v.name.clone())
            .collect();
        Ok(Described { variables, real_outputs, table: () })
    }

    unsafe fn instantiate(
        fmu: &Fmu,
        name: &CStr,
        on: bool,
        environment: *mut c_void,
    ) -> (RawInstance, Box<Callbacks>) {
        let callbacks = callbacks(environment);
        // SAFETY: every pointer is a C string or the callbacks struct, alive for the call;
        // the callbacks and the log context stay alive (kept in the instance) until
        // fmi2FreeInstance (FMI 2.0 §2.1.5: the FMU may keep the pointer).
        let raw = unsafe {
            (fmu.api.instantiate)(
                name.as_ptr(),
                1, // fmi2CoSimulation
                fmu.token.as_ptr(),
                fmu.resource_location.as_ptr(),
                &*callbacks,
                0,
                c_int::from(on),
            )
        };
        (raw, callbacks)
    }

    fn new_state(_: &()) {}

    unsafe fn get_float64(&self, instance: RawInstance, vrs: &[u32], values: &mut [f64]) -> Status {
        // SAFETY: the caller's contract: room for one value per value reference.
        unsafe { (self.get_real)(instance, vrs.as_ptr(), vrs.len(), values.as_mut_ptr()) }
    }

    unsafe fn set_float64(&self, instance: RawInstance, vrs: &[u32], values: &[f64]) -> Status {
        // SAFETY: the caller's contract: one value per value reference.
        unsafe { (self.set_real)(instance, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }

    fn set_value(s: &mut Slave<'_>, vr: u32, value: &StartValue) -> Result<(), SlaveError> {
        let api = &s.fmu.api;
        let i = s.instance.raw;
        // SAFETY (each call): a live instance, one value reference and one value.
        match value {
            StartValue::Real(x) => {
                let r = unsafe { (api.set_real)(i, &vr, 1, x) };
                s.check("fmi2SetReal", r)
            }
            StartValue::Integer(x) => {
                let r = unsafe { (api.set_integer)(i, &vr, 1, x) };
                s.check("fmi2SetInteger", r)
            }
            StartValue::Boolean(b) => {
                let b = c_int::from(*b);
                let r = unsafe { (api.set_boolean)(i, &vr, 1, &b) };
                s.check("fmi2SetBoolean", r)
            }
            StartValue::String(text) => {
                // StartValue::convert refuses strings with NUL.
                let c = CString::new(text.as_str()).unwrap_or_default();
                let p = c.as_ptr();
                let r = unsafe { (api.set_string)(i, &vr, 1, &p) };
                s.check("fmi2SetString", r)
            }
        }
    }

    fn setup(s: &mut Slave<'_>, stop_time: f64) -> Result<(), SlaveError> {
        // SAFETY: a live instance.
        let r = unsafe { (s.fmu.api.setup_experiment)(s.instance.raw, 0, 0.0, 0.0, 1, stop_time) };
        s.check("fmi2SetupExperiment", r)
    }

    fn enter_initialization(s: &mut Slave<'_>) -> Result<(), SlaveError> {
        // SAFETY: a live instance.
        let r = unsafe { (s.fmu.api.enter_initialization_mode)(s.instance.raw) };
        s.check("fmi2EnterInitializationMode", r)
    }

    #[inline]
    fn get_real(s: &mut Slave<'_>, vrs: &[u32], values: &mut [f64]) -> Result<(), SlaveError> {
        let n = vrs.len().min(values.len());
        s.instance.get_float64(&vrs[..n], &mut values[..n])
    }

    #[inline]
    fn set_real(s: &mut Slave<'_>, vrs: &[u32], values: &[f64]) -> Result<(), SlaveError> {
        let n = vrs.len().min(values.len());
        s.instance.set_float64(&vrs[..n], &values[..n])
    }

    fn get_integer(s: &mut Slave<'_>, vrs: &[u32], values: &mut [i32]) -> Result<(), SlaveError> {
        let n = vrs.len().min(values.len());
        // SAFETY: a live instance, n value references and room for n values.
        let r = unsafe {
            (s.fmu.api.get_integer)(s.instance.raw, vrs.as_ptr(), n, values.as_mut_ptr())
        };
        s.check("fmi2GetInteger", r)
    }

    #[inline]
    fn do_step(s: &mut Slave<'_>, t: f64, h: f64) -> Result<(), SlaveError> {
        // SAFETY: a live instance.
        let r = unsafe { (s.fmu.api.do_step)(s.instance.raw, t, h, 1) };
        s.check("fmi2DoStep", r)
    }
}
