//! FMI 3.0: what this version contributes to the generic master — its C types (declared
//! here, by hand, for a master that wants to pass hostile bytes), the table of its functions
//! ([`Api`]), where its archives and binaries are, and how its modelDescription spells
//! identity and variables.
//!
//! Every `fmi3Boolean` argument and array is a [`types::Bool`] (`u8`), so that 2..255 can be
//! sent (C's `bool` is one byte with the same calling convention on x86-64, so the ABI is
//! the header's); `fmi3Status` is a plain `u32`.

use std::ffi::{CStr, CString, c_char, c_void};
use std::ptr::null;

use crate::fmu::{CEnum, Fmi, Fmu};
use crate::instance::{Instance, LogBook, Record, text};
use crate::md::{Element, ModelDescription};

#[allow(non_camel_case_types, non_upper_case_globals)]
pub mod types {
    //! The fmi3 C types as this master passes them.
    use std::ffi::{c_char, c_void};

    // `Bool`: `fmi3Boolean` (C `bool`) as the byte it is.
    crate::fmu::c_types! {
        fmi3Instance, fmi3InstanceEnvironment, fmi3FMUState = *mut c_void;
        Bool = u8;
        fmi3String = *const c_char;
    }

    crate::fmu::c_enum!(fmi3Status {
        fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal
    } names status_name in STATUS);

    /// `fmi3LogMessageCallback`: not variadic in FMI 3.0.
    pub type LogMessage =
        Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;
}

use types::*;

type Vr = u32;
type Inst = fmi3Instance;
type Env = fmi3InstanceEnvironment;
type Str = fmi3String;

/// The table of the FMI 3.0 functions: field of [`Api`], C symbol, signature, in the
/// order of [`fmi_runtime::names::FMI3_FUNCTIONS`] (which a unit test checks). The one place that
/// pairs each name with its signature: [`Api`] and [`crate::linked_api!`] are made from it.
#[doc(hidden)]
#[macro_export]
macro_rules! fmi3_functions {
    ($then:ident $($args:tt)*) => {
        $crate::$then! { $($args)*;
        get_version: fmi3GetVersion => unsafe extern "C" fn() -> *const c_char;
        set_debug_logging: fmi3SetDebugLogging => unsafe extern "C" fn(Inst, Bool, usize, *const Str) -> fmi3Status;
        instantiate_model_exchange: fmi3InstantiateModelExchange => unsafe extern "C" fn(Str, Str, Str, Bool, Bool, Env, LogMessage) -> Inst;
        instantiate_co_simulation: fmi3InstantiateCoSimulation => unsafe extern "C" fn(Str, Str, Str, Bool, Bool, Bool, Bool, *const Vr, usize, Env, LogMessage, *const c_void) -> Inst;
        instantiate_scheduled_execution: fmi3InstantiateScheduledExecution => unsafe extern "C" fn(Str, Str, Str, Bool, Bool, Env, LogMessage, *const c_void, *const c_void, *const c_void) -> Inst;
        free_instance: fmi3FreeInstance => unsafe extern "C" fn(Inst);
        enter_initialization_mode: fmi3EnterInitializationMode => unsafe extern "C" fn(Inst, Bool, f64, f64, Bool, f64) -> fmi3Status;
        exit_initialization_mode: fmi3ExitInitializationMode => unsafe extern "C" fn(Inst) -> fmi3Status;
        enter_event_mode: fmi3EnterEventMode => unsafe extern "C" fn(Inst) -> fmi3Status;
        terminate: fmi3Terminate => unsafe extern "C" fn(Inst) -> fmi3Status;
        reset: fmi3Reset => unsafe extern "C" fn(Inst) -> fmi3Status;
        get_float32: fmi3GetFloat32 => unsafe extern "C" fn(Inst, *const Vr, usize, *mut f32, usize) -> fmi3Status;
        get_float64: fmi3GetFloat64 => unsafe extern "C" fn(Inst, *const Vr, usize, *mut f64, usize) -> fmi3Status;
        get_int8: fmi3GetInt8 => unsafe extern "C" fn(Inst, *const Vr, usize, *mut i8, usize) -> fmi3Status;
        get_uint8: fmi3GetUInt8 => unsafe extern "C" fn(Inst, *const Vr, usize, *mut u8, usize) -> fmi3Status;
        get_int16: fmi3GetInt16 => unsafe extern "C" fn(Inst, *const Vr, usize, *mut i16, usize) -> fmi3Status;
        get_uint16: fmi3GetUInt16 => unsafe extern "C" fn(Inst, *const Vr, usize, *mut u16, usize) -> fmi3Status;
        get_int32: fmi3GetInt32 => unsafe extern "C" fn(Inst, *const Vr, usize, *mut i32, usize) -> fmi3Status;
        get_uint32: fmi3GetUInt32 => unsafe extern "C" fn(Inst, *const Vr, usize, *mut u32, usize) -> fmi3Status;
        get_int64: fmi3GetInt64 => unsafe extern "C" fn(Inst, *const Vr, usize, *mut i64, usize) -> fmi3Status;
        get_uint64: fmi3GetUInt64 => unsafe extern "C" fn(Inst, *const Vr, usize, *mut u64, usize) -> fmi3Status;
        get_boolean: fmi3GetBoolean => unsafe extern "C" fn(Inst, *const Vr, usize, *mut Bool, usize) -> fmi3Status;
        get_string: fmi3GetString => unsafe extern "C" fn(Inst, *const Vr, usize, *mut Str, usize) -> fmi3Status;
        get_binary: fmi3GetBinary => unsafe extern "C" fn(Inst, *const Vr, usize, *mut usize, *mut *const u8, usize) -> fmi3Status;
        get_clock: fmi3GetClock => unsafe extern "C" fn(Inst, *const Vr, usize, *mut Bool) -> fmi3Status;
        set_float32: fmi3SetFloat32 => unsafe extern "C" fn(Inst, *const Vr, usize, *const f32, usize) -> fmi3Status;
        set_float64: fmi3SetFloat64 => unsafe extern "C" fn(Inst, *const Vr, usize, *const f64, usize) -> fmi3Status;
        set_int8: fmi3SetInt8 => unsafe extern "C" fn(Inst, *const Vr, usize, *const i8, usize) -> fmi3Status;
        set_uint8: fmi3SetUInt8 => unsafe extern "C" fn(Inst, *const Vr, usize, *const u8, usize) -> fmi3Status;
        set_int16: fmi3SetInt16 => unsafe extern "C" fn(Inst, *const Vr, usize, *const i16, usize) -> fmi3Status;
        set_uint16: fmi3SetUInt16 => unsafe extern "C" fn(Inst, *const Vr, usize, *const u16, usize) -> fmi3Status;
        set_int32: fmi3SetInt32 => unsafe extern "C" fn(Inst, *const Vr, usize, *const i32, usize) -> fmi3Status;
        set_uint32: fmi3SetUInt32 => unsafe extern "C" fn(Inst, *const Vr, usize, *const u32, usize) -> fmi3Status;
        set_int64: fmi3SetInt64 => unsafe extern "C" fn(Inst, *const Vr, usize, *const i64, usize) -> fmi3Status;
        set_uint64: fmi3SetUInt64 => unsafe extern "C" fn(Inst, *const Vr, usize, *const u64, usize) -> fmi3Status;
        set_boolean: fmi3SetBoolean => unsafe extern "C" fn(Inst, *const Vr, usize, *const Bool, usize) -> fmi3Status;
        set_string: fmi3SetString => unsafe extern "C" fn(Inst, *const Vr, usize, *const Str, usize) -> fmi3Status;
        set_binary: fmi3SetBinary => unsafe extern "C" fn(Inst, *const Vr, usize, *const usize, *const *const u8, usize) -> fmi3Status;
        set_clock: fmi3SetClock => unsafe extern "C" fn(Inst, *const Vr, usize, *const Bool) -> fmi3Status;
        get_number_of_variable_dependencies: fmi3GetNumberOfVariableDependencies => unsafe extern "C" fn(Inst, Vr, *mut usize) -> fmi3Status;
        get_variable_dependencies: fmi3GetVariableDependencies => unsafe extern "C" fn(Inst, Vr, *mut usize, *mut Vr, *mut usize, *mut u32, usize) -> fmi3Status;
        get_fmu_state: fmi3GetFMUState => unsafe extern "C" fn(Inst, *mut fmi3FMUState) -> fmi3Status;
        set_fmu_state: fmi3SetFMUState => unsafe extern "C" fn(Inst, fmi3FMUState) -> fmi3Status;
        free_fmu_state: fmi3FreeFMUState => unsafe extern "C" fn(Inst, *mut fmi3FMUState) -> fmi3Status;
        serialized_fmu_state_size: fmi3SerializedFMUStateSize => unsafe extern "C" fn(Inst, fmi3FMUState, *mut usize) -> fmi3Status;
        serialize_fmu_state: fmi3SerializeFMUState => unsafe extern "C" fn(Inst, fmi3FMUState, *mut u8, usize) -> fmi3Status;
        deserialize_fmu_state: fmi3DeserializeFMUState => unsafe extern "C" fn(Inst, *const u8, usize, *mut fmi3FMUState) -> fmi3Status;
        get_directional_derivative: fmi3GetDirectionalDerivative => unsafe extern "C" fn(Inst, *const Vr, usize, *const Vr, usize, *const f64, usize, *mut f64, usize) -> fmi3Status;
        get_adjoint_derivative: fmi3GetAdjointDerivative => unsafe extern "C" fn(Inst, *const Vr, usize, *const Vr, usize, *const f64, usize, *mut f64, usize) -> fmi3Status;
        enter_configuration_mode: fmi3EnterConfigurationMode => unsafe extern "C" fn(Inst) -> fmi3Status;
        exit_configuration_mode: fmi3ExitConfigurationMode => unsafe extern "C" fn(Inst) -> fmi3Status;
        get_interval_decimal: fmi3GetIntervalDecimal => unsafe extern "C" fn(Inst, *const Vr, usize, *mut f64, *mut u32) -> fmi3Status;
        get_interval_fraction: fmi3GetIntervalFraction => unsafe extern "C" fn(Inst, *const Vr, usize, *mut u64, *mut u64, *mut u32) -> fmi3Status;
        get_shift_decimal: fmi3GetShiftDecimal => unsafe extern "C" fn(Inst, *const Vr, usize, *mut f64) -> fmi3Status;
        get_shift_fraction: fmi3GetShiftFraction => unsafe extern "C" fn(Inst, *const Vr, usize, *mut u64, *mut u64) -> fmi3Status;
        set_interval_decimal: fmi3SetIntervalDecimal => unsafe extern "C" fn(Inst, *const Vr, usize, *const f64) -> fmi3Status;
        set_interval_fraction: fmi3SetIntervalFraction => unsafe extern "C" fn(Inst, *const Vr, usize, *const u64, *const u64) -> fmi3Status;
        set_shift_decimal: fmi3SetShiftDecimal => unsafe extern "C" fn(Inst, *const Vr, usize, *const f64) -> fmi3Status;
        set_shift_fraction: fmi3SetShiftFraction => unsafe extern "C" fn(Inst, *const Vr, usize, *const u64, *const u64) -> fmi3Status;
        evaluate_discrete_states: fmi3EvaluateDiscreteStates => unsafe extern "C" fn(Inst) -> fmi3Status;
        update_discrete_states: fmi3UpdateDiscreteStates => unsafe extern "C" fn(Inst, *mut Bool, *mut Bool, *mut Bool, *mut Bool, *mut Bool, *mut f64) -> fmi3Status;
        enter_continuous_time_mode: fmi3EnterContinuousTimeMode => unsafe extern "C" fn(Inst) -> fmi3Status;
        completed_integrator_step: fmi3CompletedIntegratorStep => unsafe extern "C" fn(Inst, Bool, *mut Bool, *mut Bool) -> fmi3Status;
        set_time: fmi3SetTime => unsafe extern "C" fn(Inst, f64) -> fmi3Status;
        set_continuous_states: fmi3SetContinuousStates => unsafe extern "C" fn(Inst, *const f64, usize) -> fmi3Status;
        get_continuous_state_derivatives: fmi3GetContinuousStateDerivatives => unsafe extern "C" fn(Inst, *mut f64, usize) -> fmi3Status;
        get_event_indicators: fmi3GetEventIndicators => unsafe extern "C" fn(Inst, *mut f64, usize) -> fmi3Status;
        get_continuous_states: fmi3GetContinuousStates => unsafe extern "C" fn(Inst, *mut f64, usize) -> fmi3Status;
        get_nominals_of_continuous_states: fmi3GetNominalsOfContinuousStates => unsafe extern "C" fn(Inst, *mut f64, usize) -> fmi3Status;
        get_number_of_event_indicators: fmi3GetNumberOfEventIndicators => unsafe extern "C" fn(Inst, *mut usize) -> fmi3Status;
        get_number_of_continuous_states: fmi3GetNumberOfContinuousStates => unsafe extern "C" fn(Inst, *mut usize) -> fmi3Status;
        enter_step_mode: fmi3EnterStepMode => unsafe extern "C" fn(Inst) -> fmi3Status;
        get_output_derivatives: fmi3GetOutputDerivatives => unsafe extern "C" fn(Inst, *const Vr, usize, *const i32, *mut f64, usize) -> fmi3Status;
        do_step: fmi3DoStep => unsafe extern "C" fn(Inst, f64, f64, Bool, *mut Bool, *mut Bool, *mut Bool, *mut f64) -> fmi3Status;
        activate_model_partition: fmi3ActivateModelPartition => unsafe extern "C" fn(Inst, Vr, f64) -> fmi3Status;
        }
    };
}

crate::fmi3_functions! {
    api_struct
    /// The fmi3 functions of one library (FMI 3.0 `fmi3FunctionTypes.h`, all of them: also
    /// those the FMU does not provide, which a master may still look up), in the order of
    /// [`fmi_runtime::names::FMI3_FUNCTIONS`].
    Api = fmi_runtime::names::FMI3_FUNCTIONS, common with deserialize_fmu_state
}

/// The variable types of FMI 3.0 these FMUs use; every other type element is `Other`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Ty {
    Float64,
    Int32,
    Boolean,
    String,
    Other,
}

impl Ty {
    /// The four types with getters and setters the fuzzer drives with values.
    pub const DRIVEN: [Ty; 4] = [Ty::Float64, Ty::Int32, Ty::Boolean, Ty::String];
}

/// FMI 3.0 (the type parameter of [`crate::fmu::Fmu`], [`crate::md::ModelDescription`], …).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Fmi3;

impl Fmi for Fmi3 {
    const NAME: &'static str = "FMI 3.0";
    const FOLDER: &'static str = "fmi3";
    const BINARIES: &'static str = "binaries/x86_64-linux";
    const TOKEN: &'static str = "instantiationToken";
    const INSTANTIATE: &'static str = "instantiate_co_simulation";
    type Api = Api;
    const STATUS: CEnum = types::STATUS;
    type Type = Ty;

    fn instantiate(fmu: &Fmu<Fmi3>, name: &CStr, logging_on: bool, book: &LogBook) -> Inst {
        let token = CString::new(fmu.md.token.as_str()).expect("no NUL");
        // SAFETY: every pointer is valid for the call; `book` (behind instanceEnvironment)
        // lives as long as the instance (the caller's duty).
        unsafe {
            (fmu.api.instantiate_co_simulation)(
                name.as_ptr(),
                token.as_ptr(),
                null(),
                0,
                u8::from(logging_on),
                0,
                0,
                null(),
                0,
                book.environment(),
                logger(),
                null(),
            )
        }
    }

    fn initialize_with(
        inst: &Instance<Fmi3>,
        start: f64,
        configure: &mut dyn FnMut(&Instance<Fmi3>),
    ) {
        inst.expect_ok(inst.enter(None, start, None), "enter_initialization_mode");
        configure(inst);
        inst.expect_ok(inst.exit(), "exit_initialization_mode");
    }

    fn step_ok(inst: &Instance<Fmi3>, t: f64, h: f64) {
        inst.expect_ok_as(inst.step(t, h).0, &format!("fmi3DoStep({t}, {h})"));
    }

    fn bits(inst: &Instance<Fmi3>) -> Vec<u64> {
        inst.snapshot().unwrap_or_else(|s| panic!("the values are not readable: {s:?}"))
    }

    fn element_vrs(md: &ModelDescription<Fmi3>, name: &str, _: usize) -> Vec<u32> {
        vec![md.vr(name)]
    }

    fn element_start(md: &ModelDescription<Fmi3>, name: &str, e: usize) -> Option<f64> {
        md.var(name).start_number(e)
    }

    fn set_reals(inst: &Instance<Fmi3>, vrs: &[u32], values: &[f64]) -> u32 {
        inst.set_float64(vrs, values)
    }

    fn set_integer_ok(inst: &Instance<Fmi3>, name: &str, value: i32) {
        inst.set_int32_ok(name, value)
    }

    fn element(name: &str) -> Element<Ty> {
        Element::Type(match name {
            "Float64" => Ty::Float64,
            "Int32" => Ty::Int32,
            "Boolean" => Ty::Boolean,
            "String" => Ty::String,
            "Float32" | "Int8" | "UInt8" | "Int16" | "UInt16" | "UInt32" | "Int64" | "UInt64"
            | "Binary" | "Clock" | "Enumeration" => Ty::Other,
            _ => return Element::Other,
        })
    }

    fn default_variability(ty: Ty) -> &'static str {
        if ty == Ty::Float64 { "continuous" } else { "discrete" }
    }

    fn start_values(start: &str) -> Vec<String> {
        // One value per element of an array.
        start.split_whitespace().map(str::to_string).collect()
    }
}

/// The recording `fmi3LogMessageCallback`.
unsafe extern "C" fn record_message(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: `env` is the `LogBook` the master passed as instanceEnvironment (or NULL); it
    // outlives the instance and only the thread calling into the instance touches it.
    unsafe {
        LogBook::record_into(env, || Record {
            instance: String::new(),
            status,
            category: text(category),
            message: text(message),
        })
    }
}

/// The logger, for fmi3InstantiateCoSimulation.
pub fn logger() -> LogMessage {
    Some(record_message)
}
