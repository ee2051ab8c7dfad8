//! FMI 2.0: what this version contributes to the generic master — its C types (declared
//! here, after `fmi2TypesPlatform.h` and `fmi2FunctionTypes.h`, for a master that wants to
//! pass hostile values), the table of its functions ([`Api`]), where its archives and
//! binaries are, and how its modelDescription spells identity and variables.
//!
//! C enums (`fmi2Status`, `fmi2Type`, `fmi2StatusKind`) are plain `u32` with one constant
//! per enumerator, so that a value that is no enumerator stays an ordinary number.

#![allow(non_camel_case_types, non_upper_case_globals)]

use std::ffi::{CStr, c_char, c_int, c_uint, c_void};
use std::ptr::null;

use crate::fmu::{CEnum, Fmi, Fmu};
use crate::instance::{Instance, LogBook, Record, text};
use crate::md::{Element, ModelDescription};

#[allow(non_snake_case)]
pub mod types {
    //! The fmi2 C types as this master passes them.
    use super::*;

    // `fmi2Byte` is C `char`; bytes of a serialized state are read as `u8` (the same ABI).
    crate::fmu::c_types! {
        fmi2Component, fmi2ComponentEnvironment, fmi2FMUstate = *mut c_void;
        fmi2Integer, fmi2Boolean = c_int;
        fmi2String = *const c_char;
        fmi2Byte = u8;
    }

    pub const fmi2True: fmi2Boolean = 1;
    pub const fmi2False: fmi2Boolean = 0;

    crate::fmu::c_enum!(fmi2Status {
        fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending
    } names status_name in STATUS);
    crate::fmu::c_enum!(fmi2Type { fmi2ModelExchange, fmi2CoSimulation });
    crate::fmu::c_enum!(fmi2StatusKind {
        fmi2DoStepStatus,
        fmi2PendingStatus,
        fmi2LastSuccessfulTime,
        fmi2Terminated
    });

    /// The master's logger (C-variadic; the runtime calls it with the format `"%s"`).
    pub type fmi2CallbackLogger = Option<
        unsafe extern "C" fn(
            fmi2ComponentEnvironment,
            fmi2String,
            fmi2Status,
            fmi2String,
            fmi2String,
            ...
        ),
    >;

    /// `fmi2EventInfo` (FMI 2.0 §3.2.2).
    #[repr(C)]
    #[derive(Clone, Copy, Debug, Default, PartialEq)]
    pub struct fmi2EventInfo {
        pub newDiscreteStatesNeeded: fmi2Boolean,
        pub terminateSimulation: fmi2Boolean,
        pub nominalsOfContinuousStatesChanged: fmi2Boolean,
        pub valuesOfContinuousStatesChanged: fmi2Boolean,
        pub nextEventTimeDefined: fmi2Boolean,
        pub nextEventTime: f64,
    }

    /// `fmi2CallbackFunctions` (FMI 2.0 §2.1.5).
    #[repr(C)]
    #[derive(Clone, Copy, Debug)]
    pub struct fmi2CallbackFunctions {
        pub logger: fmi2CallbackLogger,
        pub allocateMemory: Option<unsafe extern "C" fn(nobj: usize, size: usize) -> *mut c_void>,
        pub freeMemory: Option<unsafe extern "C" fn(obj: *mut c_void)>,
        pub stepFinished: Option<unsafe extern "C" fn(fmi2ComponentEnvironment, fmi2Status)>,
        pub componentEnvironment: fmi2ComponentEnvironment,
    }
}

use types::*;

type C = fmi2Component;
/// `fmi2ValueReference`.
type Vr = c_uint;
type Kind = fmi2StatusKind;
type Status = fmi2Status;

/// The table of the FMI 2.0 functions: field of [`Api`], C symbol, signature, in the
/// order of [`fmi_runtime::names::FMI2_FUNCTIONS`] (which a unit test checks). The one place that
/// pairs each name with its signature: [`Api`] and [`crate::linked_api!`] are made from it.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi2_functions {
    ($then:ident $($args:tt)*) => {
        $crate::$then! { $($args)*;
        get_types_platform: fmi2GetTypesPlatform => unsafe extern "C" fn() -> *const c_char;
        get_version: fmi2GetVersion => unsafe extern "C" fn() -> *const c_char;
        set_debug_logging: fmi2SetDebugLogging => unsafe extern "C" fn(C, fmi2Boolean, usize, *const fmi2String) -> Status;
        instantiate: fmi2Instantiate => unsafe extern "C" fn(fmi2String, fmi2Type, fmi2String, fmi2String, *const fmi2CallbackFunctions, fmi2Boolean, fmi2Boolean) -> C;
        free_instance: fmi2FreeInstance => unsafe extern "C" fn(C);
        setup_experiment: fmi2SetupExperiment => unsafe extern "C" fn(C, fmi2Boolean, f64, f64, fmi2Boolean, f64) -> Status;
        enter_initialization_mode: fmi2EnterInitializationMode => unsafe extern "C" fn(C) -> Status;
        exit_initialization_mode: fmi2ExitInitializationMode => unsafe extern "C" fn(C) -> Status;
        terminate: fmi2Terminate => unsafe extern "C" fn(C) -> Status;
        reset: fmi2Reset => unsafe extern "C" fn(C) -> Status;
        get_real: fmi2GetReal => unsafe extern "C" fn(C, *const Vr, usize, *mut f64) -> Status;
        get_integer: fmi2GetInteger => unsafe extern "C" fn(C, *const Vr, usize, *mut fmi2Integer) -> Status;
        get_boolean: fmi2GetBoolean => unsafe extern "C" fn(C, *const Vr, usize, *mut fmi2Boolean) -> Status;
        get_string: fmi2GetString => unsafe extern "C" fn(C, *const Vr, usize, *mut fmi2String) -> Status;
        set_real: fmi2SetReal => unsafe extern "C" fn(C, *const Vr, usize, *const f64) -> Status;
        set_integer: fmi2SetInteger => unsafe extern "C" fn(C, *const Vr, usize, *const fmi2Integer) -> Status;
        set_boolean: fmi2SetBoolean => unsafe extern "C" fn(C, *const Vr, usize, *const fmi2Boolean) -> Status;
        set_string: fmi2SetString => unsafe extern "C" fn(C, *const Vr, usize, *const fmi2String) -> Status;
        get_fmu_state: fmi2GetFMUstate => unsafe extern "C" fn(C, *mut fmi2FMUstate) -> Status;
        set_fmu_state: fmi2SetFMUstate => unsafe extern "C" fn(C, fmi2FMUstate) -> Status;
        free_fmu_state: fmi2FreeFMUstate => unsafe extern "C" fn(C, *mut fmi2FMUstate) -> Status;
        serialized_fmu_state_size: fmi2SerializedFMUstateSize => unsafe extern "C" fn(C, fmi2FMUstate, *mut usize) -> Status;
        serialize_fmu_state: fmi2SerializeFMUstate => unsafe extern "C" fn(C, fmi2FMUstate, *mut fmi2Byte, usize) -> Status;
        de_serialize_fmu_state: fmi2DeSerializeFMUstate => unsafe extern "C" fn(C, *const fmi2Byte, usize, *mut fmi2FMUstate) -> Status;
        get_directional_derivative: fmi2GetDirectionalDerivative => unsafe extern "C" fn(C, *const Vr, usize, *const Vr, usize, *const f64, *mut f64) -> Status;
        enter_event_mode: fmi2EnterEventMode => unsafe extern "C" fn(C) -> Status;
        new_discrete_states: fmi2NewDiscreteStates => unsafe extern "C" fn(C, *mut fmi2EventInfo) -> Status;
        enter_continuous_time_mode: fmi2EnterContinuousTimeMode => unsafe extern "C" fn(C) -> Status;
        completed_integrator_step: fmi2CompletedIntegratorStep => unsafe extern "C" fn(C, fmi2Boolean, *mut fmi2Boolean, *mut fmi2Boolean) -> Status;
        set_time: fmi2SetTime => unsafe extern "C" fn(C, f64) -> Status;
        set_continuous_states: fmi2SetContinuousStates => unsafe extern "C" fn(C, *const f64, usize) -> Status;
        get_derivatives: fmi2GetDerivatives => unsafe extern "C" fn(C, *mut f64, usize) -> Status;
        get_event_indicators: fmi2GetEventIndicators => unsafe extern "C" fn(C, *mut f64, usize) -> Status;
        get_continuous_states: fmi2GetContinuousStates => unsafe extern "C" fn(C, *mut f64, usize) -> Status;
        get_nominals_of_continuous_states: fmi2GetNominalsOfContinuousStates => unsafe extern "C" fn(C, *mut f64, usize) -> Status;
        set_real_input_derivatives: fmi2SetRealInputDerivatives => unsafe extern "C" fn(C, *const Vr, usize, *const fmi2Integer, *const f64) -> Status;
        get_real_output_derivatives: fmi2GetRealOutputDerivatives => unsafe extern "C" fn(C, *const Vr, usize, *const fmi2Integer, *mut f64) -> Status;
        do_step: fmi2DoStep => unsafe extern "C" fn(C, f64, f64, fmi2Boolean) -> Status;
        cancel_step: fmi2CancelStep => unsafe extern "C" fn(C) -> Status;
        get_status: fmi2GetStatus => unsafe extern "C" fn(C, Kind, *mut fmi2Status) -> Status;
        get_real_status: fmi2GetRealStatus => unsafe extern "C" fn(C, Kind, *mut f64) -> Status;
        get_integer_status: fmi2GetIntegerStatus => unsafe extern "C" fn(C, Kind, *mut fmi2Integer) -> Status;
        get_boolean_status: fmi2GetBooleanStatus => unsafe extern "C" fn(C, Kind, *mut fmi2Boolean) -> Status;
        get_string_status: fmi2GetStringStatus => unsafe extern "C" fn(C, Kind, *mut fmi2String) -> Status;
        }
    };
}

crate::fmi2_functions! {
    api_struct
    /// The fmi2 functions of one library (FMI 2.0 `fmi2FunctionTypes.h`), in the order of
    /// [`fmi_runtime::names::FMI2_FUNCTIONS`].
    Api = fmi_runtime::names::FMI2_FUNCTIONS, common with de_serialize_fmu_state
}

/// The four base types of FMI 2.0 variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
}

impl BaseType {
    pub const ALL: [BaseType; 4] =
        [BaseType::Real, BaseType::Integer, BaseType::Boolean, BaseType::String];
}

/// FMI 2.0 (the type parameter of [`crate::fmu::Fmu`], [`crate::md::ModelDescription`], …).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fmi2;

impl Fmi for Fmi2 {
    const NAME: &'static str = "FMI 2.0";
    const FOLDER: &'static str = "";
    const BINARIES: &'static str = "binaries/linux64";
    const TOKEN: &'static str = "guid";
    const INSTANTIATE: &'static str = "instantiate";
    type Api = Api;
    const STATUS: CEnum = types::STATUS;
    type Type = BaseType;

    fn instantiate(fmu: &Fmu<Fmi2>, name: &CStr, logging_on: bool, book: &LogBook) -> C {
        let cb = callbacks(book);
        let guid = std::ffi::CString::new(fmu.md.token.as_str()).expect("GUIDs have no NUL");
        // SAFETY: every pointer is valid for the call; the FMU copies `cb`, and `book`
        // (behind componentEnvironment) lives as long as the instance (the caller's duty).
        unsafe {
            (fmu.api.instantiate)(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                null(),
                &cb,
                fmi2False,
                if logging_on { fmi2True } else { fmi2False },
            )
        }
    }

    fn initialize_with(
        inst: &Instance<Fmi2>,
        start: f64,
        configure: &mut dyn FnMut(&Instance<Fmi2>),
    ) {
        inst.expect_ok(inst.setup(None, start, None), "setup_experiment");
        inst.expect_ok(inst.enter(), "enter_initialization_mode");
        configure(inst);
        inst.expect_ok(inst.exit(), "exit_initialization_mode");
    }

    fn step_ok(inst: &Instance<Fmi2>, t: f64, h: f64) {
        inst.expect_ok_as(inst.step(t, h), &format!("fmi2DoStep({t}, {h})"));
    }

    fn bits(inst: &Instance<Fmi2>) -> Vec<u64> {
        inst.snapshot()
    }

    fn element_vrs(md: &ModelDescription<Fmi2>, name: &str, n: usize) -> Vec<u32> {
        if n == 1 { vec![md.vr(name)] } else { md.array(name, n) }
    }

    fn element_start(md: &ModelDescription<Fmi2>, name: &str, e: usize) -> Option<f64> {
        md.var(&format!("{name}[{}]", e + 1)).start_number(0)
    }

    fn set_reals(inst: &Instance<Fmi2>, vrs: &[u32], values: &[f64]) -> u32 {
        inst.set_reals(vrs, values)
    }

    fn set_integer_ok(inst: &Instance<Fmi2>, name: &str, value: i32) {
        inst.set_integer(name, value)
    }

    fn element(name: &str) -> Element<BaseType> {
        match name {
            "ScalarVariable" => Element::Variable,
            "Real" => Element::Type(BaseType::Real),
            "Integer" => Element::Type(BaseType::Integer),
            "Boolean" => Element::Type(BaseType::Boolean),
            "String" => Element::Type(BaseType::String),
            // FMI 2.0 has enumerations too; these FMUs declare none.
            _ => Element::Other,
        }
    }

    fn default_variability(_: BaseType) -> &'static str {
        "continuous"
    }

    fn start_values(start: &str) -> Vec<String> {
        // A scalar: one start value, also for a String with spaces.
        vec![start.to_string()]
    }
}

/// The logger as a non-variadic function that takes the one variadic argument of the
/// runtime's calls as a sixth fixed parameter.
///
/// SAFETY (ABI): the runtime always calls `logger(env, name, status, category, "%s", msg)`,
/// a C-variadic call whose only variadic argument is a pointer. On x86-64 System V (the
/// only target these tests are built for, see the `cfg` in lib.rs) the first variadic
/// integer/pointer argument travels in the same register as a sixth fixed one (r9); the
/// caller also sets %al (the number of vector registers used), which a non-variadic
/// callee ignores. So `message` is received correctly. A format other than "%s" is
/// recorded without reading the argument.
unsafe extern "C" fn record_logger(
    env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    message: fmi2String,
) {
    // SAFETY: `env` is the `LogBook` the master put into componentEnvironment (or NULL); it
    // outlives the instance and only the thread calling into the instance touches it.
    unsafe {
        LogBook::record_into(env, || {
            let format = text(format);
            let message = if format == "%s" {
                text(message)
            } else {
                format!("<not read: format {format:?}>")
            };
            Record { instance: text(instance), status, category: text(category), message }
        })
    }
}

/// A logger written with the fixed arguments `(env, instance, status, category, message)`
/// (it reads only the "%s" argument), as the variadic fmi2CallbackLogger.
pub type FixedLogger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    fmi2String,
);

/// `f` as the variadic fmi2CallbackLogger.
pub fn as_logger(f: FixedLogger) -> fmi2CallbackLogger {
    type Variadic = unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        ...
    );
    // SAFETY: both are plain function pointers of the same size; calling through
    // `Variadic` is sound for the calls the runtime makes (see `record_logger`: the FMUs
    // log with a "%s" format).
    Some(unsafe { std::mem::transmute::<FixedLogger, Variadic>(f) })
}

/// The variadic logger type, pointing at `record_logger`.
pub fn logger() -> fmi2CallbackLogger {
    as_logger(record_logger)
}

/// Callbacks whose logger records into `book`.
pub fn callbacks(book: &LogBook) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: logger(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: book.environment(),
    }
}
