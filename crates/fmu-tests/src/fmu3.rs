//! Loading a packaged FMI 3.0 FMU as a master does: open `fmi3/<id>.fmu` of
//! [`crate::fmu_dir`] (a zip archive, FMI 3.0 §2.5), read its `modelDescription.xml`
//! ([`crate::md3`]), extract `binaries/x86_64-linux/<id>.so`, `dlopen` it with `libloading`
//! and resolve every function of `fmi3FunctionTypes.h` by its standard name.
//!
//! The C types are declared here, by hand, for a master that wants to pass hostile bytes:
//! every `fmi3Boolean` argument and array is a [`Bool`] (`u8`), so that 2..255 can be sent
//! (C's `bool` is one byte with the same calling convention on x86-64, so the ABI is the
//! header's); `fmi3Status` is a plain `u32`.

use std::collections::HashMap;
use std::ffi::{c_char, c_void};
use std::path::{Path, PathBuf};
use std::sync::{Mutex, OnceLock};

use crate::fmu::{Archive, LoadError, symbol};
use crate::md3::ModelDescription3;

#[allow(non_camel_case_types, non_upper_case_globals)]
pub mod types {
    //! The fmi3 C types as this master passes them.
    use std::ffi::{c_char, c_void};

    pub type fmi3Instance = *mut c_void;
    pub type fmi3InstanceEnvironment = *mut c_void;
    pub type fmi3FMUState = *mut c_void;
    pub type fmi3ValueReference = u32;
    pub type fmi3Status = u32;
    /// `fmi3Boolean` (C `bool`) as the byte it is.
    pub type Bool = u8;
    pub type fmi3String = *const c_char;

    pub const fmi3OK: fmi3Status = 0;
    pub const fmi3Warning: fmi3Status = 1;
    pub const fmi3Discard: fmi3Status = 2;
    pub const fmi3Error: fmi3Status = 3;
    pub const fmi3Fatal: fmi3Status = 4;

    /// `fmi3LogMessageCallback`: not variadic in FMI 3.0.
    pub type LogMessage =
        Option<unsafe extern "C" fn(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String)>;

    /// The name of a status (`"fmi3OK"` …), or `"fmi3Status(n)"` for anything else.
    pub fn status_name(s: fmi3Status) -> String {
        match s {
            0 => "fmi3OK".into(),
            1 => "fmi3Warning".into(),
            2 => "fmi3Discard".into(),
            3 => "fmi3Error".into(),
            4 => "fmi3Fatal".into(),
            n => format!("fmi3Status({n})"),
        }
    }
}

use types::*;

type Vr = fmi3ValueReference;
type Inst = fmi3Instance;
type Env = fmi3InstanceEnvironment;
type Str = fmi3String;

macro_rules! api3 {
    ($($field:ident: $symbol:literal => $ty:ty;)*) => {
        /// The fmi3 functions of one loaded library (FMI 3.0 `fmi3FunctionTypes.h`, all of
        /// them: also those the FMU does not provide, which a master may still look up).
        #[allow(clippy::type_complexity)]
        #[derive(Clone, Copy)]
        pub struct Api3 {
            $(pub $field: $ty,)*
        }

        /// The number of functions in [`Api3`].
        pub const FUNCTIONS: usize = [$($symbol),*].len();

        fn resolve(library: &libloading::Library, file: &str) -> Result<Api3, LoadError> {
            Ok(Api3 { $($field: symbol(library, $symbol, file)?,)* })
        }
    };
}

api3! {
    get_version: "fmi3GetVersion" => unsafe extern "C" fn() -> *const c_char;
    set_debug_logging: "fmi3SetDebugLogging" => unsafe extern "C" fn(Inst, Bool, usize, *const Str) -> fmi3Status;
    instantiate_model_exchange: "fmi3InstantiateModelExchange" => unsafe extern "C" fn(Str, Str, Str, Bool, Bool, Env, LogMessage) -> Inst;
    instantiate_co_simulation: "fmi3InstantiateCoSimulation" => unsafe extern "C" fn(Str, Str, Str, Bool, Bool, Bool, Bool, *const Vr, usize, Env, LogMessage, *const c_void) -> Inst;
    instantiate_scheduled_execution: "fmi3InstantiateScheduledExecution" => unsafe extern "C" fn(Str, Str, Str, Bool, Bool, Env, LogMessage, *const c_void, *const c_void, *const c_void) -> Inst;
    free_instance: "fmi3FreeInstance" => unsafe extern "C" fn(Inst);
    enter_initialization_mode: "fmi3EnterInitializationMode" => unsafe extern "C" fn(Inst, Bool, f64, f64, Bool, f64) -> fmi3Status;
    exit_initialization_mode: "fmi3ExitInitializationMode" => unsafe extern "C" fn(Inst) -> fmi3Status;
    enter_event_mode: "fmi3EnterEventMode" => unsafe extern "C" fn(Inst) -> fmi3Status;
    terminate: "fmi3Terminate" => unsafe extern "C" fn(Inst) -> fmi3Status;
    reset: "fmi3Reset" => unsafe extern "C" fn(Inst) -> fmi3Status;
    get_float32: "fmi3GetFloat32" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut f32, usize) -> fmi3Status;
    get_float64: "fmi3GetFloat64" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut f64, usize) -> fmi3Status;
    get_int8: "fmi3GetInt8" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut i8, usize) -> fmi3Status;
    get_uint8: "fmi3GetUInt8" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut u8, usize) -> fmi3Status;
    get_int16: "fmi3GetInt16" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut i16, usize) -> fmi3Status;
    get_uint16: "fmi3GetUInt16" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut u16, usize) -> fmi3Status;
    get_int32: "fmi3GetInt32" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut i32, usize) -> fmi3Status;
    get_uint32: "fmi3GetUInt32" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut u32, usize) -> fmi3Status;
    get_int64: "fmi3GetInt64" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut i64, usize) -> fmi3Status;
    get_uint64: "fmi3GetUInt64" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut u64, usize) -> fmi3Status;
    get_boolean: "fmi3GetBoolean" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut Bool, usize) -> fmi3Status;
    get_string: "fmi3GetString" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut Str, usize) -> fmi3Status;
    get_binary: "fmi3GetBinary" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut usize, *mut *const u8, usize) -> fmi3Status;
    get_clock: "fmi3GetClock" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut Bool) -> fmi3Status;
    set_float32: "fmi3SetFloat32" => unsafe extern "C" fn(Inst, *const Vr, usize, *const f32, usize) -> fmi3Status;
    set_float64: "fmi3SetFloat64" => unsafe extern "C" fn(Inst, *const Vr, usize, *const f64, usize) -> fmi3Status;
    set_int8: "fmi3SetInt8" => unsafe extern "C" fn(Inst, *const Vr, usize, *const i8, usize) -> fmi3Status;
    set_uint8: "fmi3SetUInt8" => unsafe extern "C" fn(Inst, *const Vr, usize, *const u8, usize) -> fmi3Status;
    set_int16: "fmi3SetInt16" => unsafe extern "C" fn(Inst, *const Vr, usize, *const i16, usize) -> fmi3Status;
    set_uint16: "fmi3SetUInt16" => unsafe extern "C" fn(Inst, *const Vr, usize, *const u16, usize) -> fmi3Status;
    set_int32: "fmi3SetInt32" => unsafe extern "C" fn(Inst, *const Vr, usize, *const i32, usize) -> fmi3Status;
    set_uint32: "fmi3SetUInt32" => unsafe extern "C" fn(Inst, *const Vr, usize, *const u32, usize) -> fmi3Status;
    set_int64: "fmi3SetInt64" => unsafe extern "C" fn(Inst, *const Vr, usize, *const i64, usize) -> fmi3Status;
    set_uint64: "fmi3SetUInt64" => unsafe extern "C" fn(Inst, *const Vr, usize, *const u64, usize) -> fmi3Status;
    set_boolean: "fmi3SetBoolean" => unsafe extern "C" fn(Inst, *const Vr, usize, *const Bool, usize) -> fmi3Status;
    set_string: "fmi3SetString" => unsafe extern "C" fn(Inst, *const Vr, usize, *const Str, usize) -> fmi3Status;
    set_binary: "fmi3SetBinary" => unsafe extern "C" fn(Inst, *const Vr, usize, *const usize, *const *const u8, usize) -> fmi3Status;
    set_clock: "fmi3SetClock" => unsafe extern "C" fn(Inst, *const Vr, usize, *const Bool) -> fmi3Status;
    get_number_of_variable_dependencies: "fmi3GetNumberOfVariableDependencies" => unsafe extern "C" fn(Inst, Vr, *mut usize) -> fmi3Status;
    get_variable_dependencies: "fmi3GetVariableDependencies" => unsafe extern "C" fn(Inst, Vr, *mut usize, *mut Vr, *mut usize, *mut u32, usize) -> fmi3Status;
    get_fmu_state: "fmi3GetFMUState" => unsafe extern "C" fn(Inst, *mut fmi3FMUState) -> fmi3Status;
    set_fmu_state: "fmi3SetFMUState" => unsafe extern "C" fn(Inst, fmi3FMUState) -> fmi3Status;
    free_fmu_state: "fmi3FreeFMUState" => unsafe extern "C" fn(Inst, *mut fmi3FMUState) -> fmi3Status;
    serialized_fmu_state_size: "fmi3SerializedFMUStateSize" => unsafe extern "C" fn(Inst, fmi3FMUState, *mut usize) -> fmi3Status;
    serialize_fmu_state: "fmi3SerializeFMUState" => unsafe extern "C" fn(Inst, fmi3FMUState, *mut u8, usize) -> fmi3Status;
    deserialize_fmu_state: "fmi3DeserializeFMUState" => unsafe extern "C" fn(Inst, *const u8, usize, *mut fmi3FMUState) -> fmi3Status;
    get_directional_derivative: "fmi3GetDirectionalDerivative" => unsafe extern "C" fn(Inst, *const Vr, usize, *const Vr, usize, *const f64, usize, *mut f64, usize) -> fmi3Status;
    get_adjoint_derivative: "fmi3GetAdjointDerivative" => unsafe extern "C" fn(Inst, *const Vr, usize, *const Vr, usize, *const f64, usize, *mut f64, usize) -> fmi3Status;
    enter_configuration_mode: "fmi3EnterConfigurationMode" => unsafe extern "C" fn(Inst) -> fmi3Status;
    exit_configuration_mode: "fmi3ExitConfigurationMode" => unsafe extern "C" fn(Inst) -> fmi3Status;
    get_interval_decimal: "fmi3GetIntervalDecimal" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut f64, *mut u32) -> fmi3Status;
    get_interval_fraction: "fmi3GetIntervalFraction" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut u64, *mut u64, *mut u32) -> fmi3Status;
    get_shift_decimal: "fmi3GetShiftDecimal" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut f64) -> fmi3Status;
    get_shift_fraction: "fmi3GetShiftFraction" => unsafe extern "C" fn(Inst, *const Vr, usize, *mut u64, *mut u64) -> fmi3Status;
    set_interval_decimal: "fmi3SetIntervalDecimal" => unsafe extern "C" fn(Inst, *const Vr, usize, *const f64) -> fmi3Status;
    set_interval_fraction: "fmi3SetIntervalFraction" => unsafe extern "C" fn(Inst, *const Vr, usize, *const u64, *const u64) -> fmi3Status;
    set_shift_decimal: "fmi3SetShiftDecimal" => unsafe extern "C" fn(Inst, *const Vr, usize, *const f64) -> fmi3Status;
    set_shift_fraction: "fmi3SetShiftFraction" => unsafe extern "C" fn(Inst, *const Vr, usize, *const u64, *const u64) -> fmi3Status;
    evaluate_discrete_states: "fmi3EvaluateDiscreteStates" => unsafe extern "C" fn(Inst) -> fmi3Status;
    update_discrete_states: "fmi3UpdateDiscreteStates" => unsafe extern "C" fn(Inst, *mut Bool, *mut Bool, *mut Bool, *mut Bool, *mut Bool, *mut f64) -> fmi3Status;
    enter_continuous_time_mode: "fmi3EnterContinuousTimeMode" => unsafe extern "C" fn(Inst) -> fmi3Status;
    completed_integrator_step: "fmi3CompletedIntegratorStep" => unsafe extern "C" fn(Inst, Bool, *mut Bool, *mut Bool) -> fmi3Status;
    set_time: "fmi3SetTime" => unsafe extern "C" fn(Inst, f64) -> fmi3Status;
    set_continuous_states: "fmi3SetContinuousStates" => unsafe extern "C" fn(Inst, *const f64, usize) -> fmi3Status;
    get_continuous_state_derivatives: "fmi3GetContinuousStateDerivatives" => unsafe extern "C" fn(Inst, *mut f64, usize) -> fmi3Status;
    get_event_indicators: "fmi3GetEventIndicators" => unsafe extern "C" fn(Inst, *mut f64, usize) -> fmi3Status;
    get_continuous_states: "fmi3GetContinuousStates" => unsafe extern "C" fn(Inst, *mut f64, usize) -> fmi3Status;
    get_nominals_of_continuous_states: "fmi3GetNominalsOfContinuousStates" => unsafe extern "C" fn(Inst, *mut f64, usize) -> fmi3Status;
    get_number_of_event_indicators: "fmi3GetNumberOfEventIndicators" => unsafe extern "C" fn(Inst, *mut usize) -> fmi3Status;
    get_number_of_continuous_states: "fmi3GetNumberOfContinuousStates" => unsafe extern "C" fn(Inst, *mut usize) -> fmi3Status;
    enter_step_mode: "fmi3EnterStepMode" => unsafe extern "C" fn(Inst) -> fmi3Status;
    get_output_derivatives: "fmi3GetOutputDerivatives" => unsafe extern "C" fn(Inst, *const Vr, usize, *const i32, *mut f64, usize) -> fmi3Status;
    do_step: "fmi3DoStep" => unsafe extern "C" fn(Inst, f64, f64, Bool, *mut Bool, *mut Bool, *mut Bool, *mut f64) -> fmi3Status;
    activate_model_partition: "fmi3ActivateModelPartition" => unsafe extern "C" fn(Inst, Vr, f64) -> fmi3Status;
}

/// The [`Api3`] of an FMU crate linked into this process with its feature `export` (whose
/// `fmi3_slave::export_fmi3!` defines the fmi3 functions at the crate root), e.g.
/// `linked_api3!(fmu_plant)`: for the libFuzzer targets, which instrument the FMU's code.
///
/// The exports declare `fmi3Boolean` arrays and out-arguments as Rust `bool` where [`Api3`]
/// has `u8`: the same ABI (one byte, passed and returned like an unsigned char), so each
/// function pointer is cast to the type of its field.
#[macro_export]
macro_rules! linked_api3 {
    ($krate:ident) => {{
        macro_rules! cast {
            ($name:ident) => {
                // SAFETY: a function pointer cast to the fmi3FunctionTypes.h type of the
                // same symbol with `bool` read as `u8` (identical ABI, see above).
                unsafe { ::std::mem::transmute::<*const (), _>($krate::$name as *const ()) }
            };
        }
        $crate::fmu3::Api3 {
            get_version: cast!(fmi3GetVersion),
            set_debug_logging: cast!(fmi3SetDebugLogging),
            instantiate_model_exchange: cast!(fmi3InstantiateModelExchange),
            instantiate_co_simulation: cast!(fmi3InstantiateCoSimulation),
            instantiate_scheduled_execution: cast!(fmi3InstantiateScheduledExecution),
            free_instance: cast!(fmi3FreeInstance),
            enter_initialization_mode: cast!(fmi3EnterInitializationMode),
            exit_initialization_mode: cast!(fmi3ExitInitializationMode),
            enter_event_mode: cast!(fmi3EnterEventMode),
            terminate: cast!(fmi3Terminate),
            reset: cast!(fmi3Reset),
            get_float32: cast!(fmi3GetFloat32),
            get_float64: cast!(fmi3GetFloat64),
            get_int8: cast!(fmi3GetInt8),
            get_uint8: cast!(fmi3GetUInt8),
            get_int16: cast!(fmi3GetInt16),
            get_uint16: cast!(fmi3GetUInt16),
            get_int32: cast!(fmi3GetInt32),
            get_uint32: cast!(fmi3GetUInt32),
            get_int64: cast!(fmi3GetInt64),
            get_uint64: cast!(fmi3GetUInt64),
            get_boolean: cast!(fmi3GetBoolean),
            get_string: cast!(fmi3GetString),
            get_binary: cast!(fmi3GetBinary),
            get_clock: cast!(fmi3GetClock),
            set_float32: cast!(fmi3SetFloat32),
            set_float64: cast!(fmi3SetFloat64),
            set_int8: cast!(fmi3SetInt8),
            set_uint8: cast!(fmi3SetUInt8),
            set_int16: cast!(fmi3SetInt16),
            set_uint16: cast!(fmi3SetUInt16),
            set_int32: cast!(fmi3SetInt32),
            set_uint32: cast!(fmi3SetUInt32),
            set_int64: cast!(fmi3SetInt64),
            set_uint64: cast!(fmi3SetUInt64),
            set_boolean: cast!(fmi3SetBoolean),
            set_string: cast!(fmi3SetString),
            set_binary: cast!(fmi3SetBinary),
            set_clock: cast!(fmi3SetClock),
            get_number_of_variable_dependencies: cast!(fmi3GetNumberOfVariableDependencies),
            get_variable_dependencies: cast!(fmi3GetVariableDependencies),
            get_fmu_state: cast!(fmi3GetFMUState),
            set_fmu_state: cast!(fmi3SetFMUState),
            free_fmu_state: cast!(fmi3FreeFMUState),
            serialized_fmu_state_size: cast!(fmi3SerializedFMUStateSize),
            serialize_fmu_state: cast!(fmi3SerializeFMUState),
            deserialize_fmu_state: cast!(fmi3DeserializeFMUState),
            get_directional_derivative: cast!(fmi3GetDirectionalDerivative),
            get_adjoint_derivative: cast!(fmi3GetAdjointDerivative),
            enter_configuration_mode: cast!(fmi3EnterConfigurationMode),
            exit_configuration_mode: cast!(fmi3ExitConfigurationMode),
            get_interval_decimal: cast!(fmi3GetIntervalDecimal),
            get_interval_fraction: cast!(fmi3GetIntervalFraction),
            get_shift_decimal: cast!(fmi3GetShiftDecimal),
            get_shift_fraction: cast!(fmi3GetShiftFraction),
            set_interval_decimal: cast!(fmi3SetIntervalDecimal),
            set_interval_fraction: cast!(fmi3SetIntervalFraction),
            set_shift_decimal: cast!(fmi3SetShiftDecimal),
            set_shift_fraction: cast!(fmi3SetShiftFraction),
            evaluate_discrete_states: cast!(fmi3EvaluateDiscreteStates),
            update_discrete_states: cast!(fmi3UpdateDiscreteStates),
            enter_continuous_time_mode: cast!(fmi3EnterContinuousTimeMode),
            completed_integrator_step: cast!(fmi3CompletedIntegratorStep),
            set_time: cast!(fmi3SetTime),
            set_continuous_states: cast!(fmi3SetContinuousStates),
            get_continuous_state_derivatives: cast!(fmi3GetContinuousStateDerivatives),
            get_event_indicators: cast!(fmi3GetEventIndicators),
            get_continuous_states: cast!(fmi3GetContinuousStates),
            get_nominals_of_continuous_states: cast!(fmi3GetNominalsOfContinuousStates),
            get_number_of_event_indicators: cast!(fmi3GetNumberOfEventIndicators),
            get_number_of_continuous_states: cast!(fmi3GetNumberOfContinuousStates),
            enter_step_mode: cast!(fmi3EnterStepMode),
            get_output_derivatives: cast!(fmi3GetOutputDerivatives),
            do_step: cast!(fmi3DoStep),
            activate_model_partition: cast!(fmi3ActivateModelPartition),
        }
    }};
}

/// A loaded FMI 3.0 FMU: its model description and its functions. The library stays loaded
/// for the life of the process (the value is leaked by [`load3`]).
pub struct Fmu3 {
    pub md: ModelDescription3,
    pub api: Api3,
    /// Where the archive was read from.
    pub archive: PathBuf,
    /// The loaded library; `None` for a model linked into the process ([`Fmu3::linked`]).
    _library: Option<libloading::Library>,
}

impl Fmu3 {
    /// Opens `archive`, extracts its binary into a private temporary folder, loads it and
    /// removes the extracted file again (the mapping stays valid on Linux).
    pub fn open(archive: &Path) -> Result<Fmu3, LoadError> {
        let mut zip = Archive::open(archive)?;
        let md = ModelDescription3::parse(&zip.model_description()?)?;
        let entry = format!("binaries/x86_64-linux/{}.so", md.model_identifier);
        let library = zip.load_library(&entry, &md.model_identifier)?;
        let api = resolve(&library, &entry)?;
        Ok(Fmu3 { md, api, archive: archive.to_path_buf(), _library: Some(library) })
    }

    /// The FMU of `archive` with the functions of a model linked into this process (the FMU
    /// crate with its feature `export`, see [`linked_api3!`]) instead of its shared
    /// library: the modelDescription is the packaged one, the code is compiled with the
    /// caller's flags (libFuzzer's coverage instrumentation, AddressSanitizer).
    pub fn linked(archive: &Path, api: Api3) -> Result<Fmu3, LoadError> {
        let md = ModelDescription3::parse(&Archive::open(archive)?.model_description()?)?;
        Ok(Fmu3 { md, api, archive: archive.to_path_buf(), _library: None })
    }

    pub fn id(&self) -> &str {
        &self.md.model_identifier
    }
}

/// The path of the FMI 3.0 `<model_identifier>.fmu`: `fmi3/` in [`crate::fmu_dir`].
pub fn fmu3_path(model_identifier: &str) -> PathBuf {
    crate::fmu_dir().join("fmi3").join(format!("{model_identifier}.fmu"))
}

/// The FMI 3.0 FMU `<model_identifier>` ([`fmu3_path`]), loaded once per process.
///
/// # Panics
/// If the archive is missing or broken, with a message saying how to build it.
#[track_caller]
pub fn load3(model_identifier: &str) -> &'static Fmu3 {
    static LOADED: OnceLock<Mutex<HashMap<String, &'static Fmu3>>> = OnceLock::new();
    let cache = LOADED.get_or_init(|| Mutex::new(HashMap::new()));
    let mut cache = cache.lock().unwrap_or_else(|poisoned| poisoned.into_inner());
    if let Some(fmu) = cache.get(model_identifier) {
        return fmu;
    }
    let path = fmu3_path(model_identifier);
    let fmu = match Fmu3::open(&path) {
        Ok(fmu) => &*Box::leak(Box::new(fmu)),
        Err(e) => panic!("cannot load the FMI 3.0 FMU {model_identifier:?}: {e}"),
    };
    assert_eq!(fmu.md.model_identifier, model_identifier, "{}: another model", path.display());
    cache.insert(model_identifier.to_string(), fmu);
    fmu
}
