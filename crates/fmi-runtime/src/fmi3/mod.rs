//! FMI 3.0 Co-Simulation: what differs from FMI 2.0, over the shared runtime of this crate.
//!
//! An FMU crate that implements [`Model`](crate::Model) invokes
//! [`export_fmi3!`](crate::export_fmi3) once; the macro emits every function of
//! `fmi3Functions.h` under its standard name, each delegating to the generic, panic-catching
//! implementation in [`abi`].
//!
//! What is FMI 3.0-specific lives here: the C types ([`ffi`]), the state machine, its
//! allowed-state masks and its [`Version`](crate::version::Version) ([`state`], [`Fmi3`]),
//! the FMI 3.0 value references and array access ([`vr3`], [`instance`]), the shims whose
//! signatures or rules are FMI 3.0's own ([`abi`]; the others are
//! [`shim`](crate::shim)'s), delivery of log messages ([`log`]). The model's methods take
//! the FMI 2.0 per-type value references of the elements, so one model serves both
//! versions bit for bit. There is no global mutable state: an `fmi3Instance` is a leaked
//! `Box` of one [`instance::Instance`] (the shared [`fmi::Instance`](crate::fmi::Instance)),
//! which owns everything of that instance.

pub mod abi;
pub mod ffi;
pub mod instance;
pub mod log;
pub mod state;
pub mod vr3;

pub use state::Fmi3;

/// Exports the FMI 3.0 Co-Simulation C API for a model type: invoke it once, at the crate
/// root of the FMU's `cdylib`, as `fmi_runtime::export_fmi3!(MyModel);`.
///
/// It implements [`Indexed`](crate::index::Indexed) (the per-type value-reference index)
/// and [`vr3::Indexed3`] (the FMI 3.0 value references) for the model, and defines every
/// function of `fmi3FunctionTypes.h`, the 75 of
/// [`names::FMI3_FUNCTIONS`](crate::names::FMI3_FUNCTIONS) (`fmi3GetVersion` …
/// `fmi3ActivateModelPartition`), as `#[unsafe(no_mangle)] pub unsafe extern "C" fn` with the
/// signatures of the header (checked against `fmi-sys` by the test suite), except that a
/// scalar `fmi3Boolean` argument is received as [`ffi::fmi3BooleanByte`] (the same ABI; see
/// there) and refused unless it is 0 or 1. Those this FMU does not provide refuse with
/// fmi3Error and a message ([`abi`]). The table is expanded by the shared machinery of
/// [`export`](crate::export) (one entry per function, by family), which also emits the
/// hidden constant `FMI3_EXPORTED_FUNCTIONS`: the names it defined. Both `export_fmi2!` and
/// `export_fmi3!` implement `Indexed`, so one crate invokes only one of them, or
/// [`export_fmi!`](crate::export_fmi) for both versions from one library.
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        $crate::__export_index!($model);
        $crate::__export_fmi3_functions!($model);
    };
}

/// The fmi3 functions of [`export_fmi3!`](crate::export_fmi3) and the FMI 3.0 value
/// references, without the per-type value-reference index (which
/// [`export_fmi!`](crate::export_fmi) implements once for both versions).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi3_functions {
    ($model:ty) => {
        impl $crate::fmi3::vr3::Indexed3 for $model {
            const VR3_INDEX: &'static $crate::fmi3::vr3::Vr3Index =
                &$crate::vr3_index!(<$model as $crate::Model>::INTERFACE);
        }

        $crate::__export_functions! {
            version: fmi3,
            marker: Fmi3,
            contract: "FMI 3.0",
            model: $model,
            list: FMI3_EXPORTED_FUNCTIONS;

            plain fmi3GetVersion() -> *const ::core::ffi::c_char { get_version }

            shared fmi3SetDebugLogging { set_debug_logging }

            forward fmi3InstantiateModelExchange(
                instanceName: $crate::fmi3::ffi::fmi3String,
                instantiationToken: $crate::fmi3::ffi::fmi3String,
                resourcePath: $crate::fmi3::ffi::fmi3String,
                visible: $crate::fmi3::ffi::fmi3BooleanByte,
                loggingOn: $crate::fmi3::ffi::fmi3BooleanByte,
                instanceEnvironment: $crate::fmi3::ffi::fmi3InstanceEnvironment,
                logMessage: $crate::fmi3::ffi::fmi3LogMessageCallback,
            ) -> $crate::fmi3::ffi::fmi3Instance { instantiate_model_exchange }

            forward fmi3InstantiateCoSimulation(
                instanceName: $crate::fmi3::ffi::fmi3String,
                instantiationToken: $crate::fmi3::ffi::fmi3String,
                resourcePath: $crate::fmi3::ffi::fmi3String,
                visible: $crate::fmi3::ffi::fmi3BooleanByte,
                loggingOn: $crate::fmi3::ffi::fmi3BooleanByte,
                eventModeUsed: $crate::fmi3::ffi::fmi3BooleanByte,
                earlyReturnAllowed: $crate::fmi3::ffi::fmi3BooleanByte,
                requiredIntermediateVariables: *const $crate::fmi3::ffi::fmi3ValueReference,
                nRequiredIntermediateVariables: usize,
                instanceEnvironment: $crate::fmi3::ffi::fmi3InstanceEnvironment,
                logMessage: $crate::fmi3::ffi::fmi3LogMessageCallback,
                intermediateUpdate: $crate::fmi3::ffi::fmi3IntermediateUpdateCallback,
            ) -> $crate::fmi3::ffi::fmi3Instance { instantiate_co_simulation }

            refused_instantiate fmi3InstantiateScheduledExecution(
                instanceName: $crate::fmi3::ffi::fmi3String,
                instantiationToken: $crate::fmi3::ffi::fmi3String,
                resourcePath: $crate::fmi3::ffi::fmi3String,
                visible: $crate::fmi3::ffi::fmi3BooleanByte,
                loggingOn: $crate::fmi3::ffi::fmi3BooleanByte,
                instanceEnvironment: $crate::fmi3::ffi::fmi3InstanceEnvironment,
                logMessage: $crate::fmi3::ffi::fmi3LogMessageCallback,
                clockUpdate: $crate::fmi3::ffi::fmi3ClockUpdateCallback,
                lockPreemption: $crate::fmi3::ffi::fmi3LockPreemptionCallback,
                unlockPreemption: $crate::fmi3::ffi::fmi3UnlockPreemptionCallback,
            ) -> $crate::fmi3::ffi::fmi3Instance {
                visible loggingOn instanceEnvironment logMessage
            }

            shared fmi3FreeInstance { free_instance }

            forward fmi3EnterInitializationMode(
                instance: $crate::fmi3::ffi::fmi3Instance,
                toleranceDefined: $crate::fmi3::ffi::fmi3BooleanByte,
                tolerance: $crate::fmi3::ffi::fmi3Float64,
                startTime: $crate::fmi3::ffi::fmi3Float64,
                stopTimeDefined: $crate::fmi3::ffi::fmi3BooleanByte,
                stopTime: $crate::fmi3::ffi::fmi3Float64,
            ) -> $crate::fmi3::ffi::fmi3Status { enter_initialization_mode }

            shared fmi3ExitInitializationMode { exit_initialization_mode }

            shared fmi3EnterEventMode { enter_event_mode }

            shared fmi3Terminate { terminate }

            shared fmi3Reset { reset }

            absent fmi3GetFloat32(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3Float32,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                getter "Float32" valueReferences nValueReferences nValues
            }

            values fmi3GetFloat64(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3Float64,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                get get_float64 &$crate::fmi3::state::GET_FLOAT64;
                valueReferences nValueReferences values nValues
            }

            absent fmi3GetInt8(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3Int8,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                getter "Int8" valueReferences nValueReferences nValues
            }

            absent fmi3GetUInt8(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3UInt8,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                getter "UInt8" valueReferences nValueReferences nValues
            }

            absent fmi3GetInt16(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3Int16,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                getter "Int16" valueReferences nValueReferences nValues
            }

            absent fmi3GetUInt16(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3UInt16,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                getter "UInt16" valueReferences nValueReferences nValues
            }

            values fmi3GetInt32(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3Int32,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                get get_int32 &$crate::fmi3::state::GET_INT32;
                valueReferences nValueReferences values nValues
            }

            absent fmi3GetUInt32(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3UInt32,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                getter "UInt32" valueReferences nValueReferences nValues
            }

            absent fmi3GetInt64(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3Int64,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                getter "Int64" valueReferences nValueReferences nValues
            }

            absent fmi3GetUInt64(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3UInt64,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                getter "UInt64" valueReferences nValueReferences nValues
            }

            values fmi3GetBoolean(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3Boolean,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                get get_boolean &$crate::fmi3::state::GET_BOOLEAN;
                valueReferences nValueReferences values nValues
            }

            values fmi3GetString(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3String,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                get get_string &$crate::fmi3::state::GET_STRING;
                valueReferences nValueReferences values nValues
            }

            absent fmi3GetBinary(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                valueSizes: *mut usize,
                values: *mut $crate::fmi3::ffi::fmi3Binary,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                getter "Binary" valueReferences nValueReferences nValues
            }

            absent fmi3GetClock(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *mut $crate::fmi3::ffi::fmi3Clock,
            ) -> $crate::fmi3::ffi::fmi3Status {
                getter "Clock" valueReferences nValueReferences nValueReferences
            }

            absent fmi3SetFloat32(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3Float32,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                setter "Float32" valueReferences nValueReferences nValues
            }

            values fmi3SetFloat64(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3Float64,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                set set_float64 &$crate::fmi3::state::SET_FLOAT64;
                valueReferences nValueReferences values nValues
            }

            absent fmi3SetInt8(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3Int8,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                setter "Int8" valueReferences nValueReferences nValues
            }

            absent fmi3SetUInt8(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3UInt8,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                setter "UInt8" valueReferences nValueReferences nValues
            }

            absent fmi3SetInt16(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3Int16,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                setter "Int16" valueReferences nValueReferences nValues
            }

            absent fmi3SetUInt16(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3UInt16,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                setter "UInt16" valueReferences nValueReferences nValues
            }

            values fmi3SetInt32(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3Int32,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                set set_int32 &$crate::fmi3::state::SET_INT32;
                valueReferences nValueReferences values nValues
            }

            absent fmi3SetUInt32(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3UInt32,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                setter "UInt32" valueReferences nValueReferences nValues
            }

            absent fmi3SetInt64(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3Int64,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                setter "Int64" valueReferences nValueReferences nValues
            }

            absent fmi3SetUInt64(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3UInt64,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                setter "UInt64" valueReferences nValueReferences nValues
            }

            forward fmi3SetBoolean(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3Boolean,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status { set_boolean }

            forward fmi3SetString(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3String,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status { set_string }

            absent fmi3SetBinary(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                valueSizes: *const usize,
                values: *const $crate::fmi3::ffi::fmi3Binary,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                setter "Binary" valueReferences nValueReferences nValues
            }

            absent fmi3SetClock(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                values: *const $crate::fmi3::ffi::fmi3Clock,
            ) -> $crate::fmi3::ffi::fmi3Status {
                setter "Clock" valueReferences nValueReferences nValueReferences
            }

            unsupported fmi3GetNumberOfVariableDependencies(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReference: $crate::fmi3::ffi::fmi3ValueReference,
                nDependencies: *mut usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                concat!(
                    "this FMU does not provide per-element dependencies ",
                    "(providesPerElementDependencies = false; ModelStructure lists the ",
                    "dependencies)",
                )
            }

            unsupported fmi3GetVariableDependencies(
                instance: $crate::fmi3::ffi::fmi3Instance,
                dependent: $crate::fmi3::ffi::fmi3ValueReference,
                elementIndicesOfDependent: *mut usize,
                independents: *mut $crate::fmi3::ffi::fmi3ValueReference,
                elementIndicesOfIndependents: *mut usize,
                dependencyKinds: *mut $crate::fmi3::ffi::fmi3DependencyKind,
                nDependencies: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                concat!(
                    "this FMU does not provide per-element dependencies ",
                    "(providesPerElementDependencies = false; ModelStructure lists the ",
                    "dependencies)",
                )
            }

            shared fmi3GetFMUState { get_fmu_state }

            shared fmi3SetFMUState { set_fmu_state }

            shared fmi3FreeFMUState { free_fmu_state }

            shared fmi3SerializedFMUStateSize { serialized_fmu_state_size }

            forward fmi3SerializeFMUState(
                instance: $crate::fmi3::ffi::fmi3Instance,
                FMUState: $crate::fmi3::ffi::fmi3FMUState,
                serializedState: *mut $crate::fmi3::ffi::fmi3Byte,
                size: usize,
            ) -> $crate::fmi3::ffi::fmi3Status { serialize_fmu_state }

            forward fmi3DeserializeFMUState(
                instance: $crate::fmi3::ffi::fmi3Instance,
                serializedState: *const $crate::fmi3::ffi::fmi3Byte,
                size: usize,
                FMUState: *mut $crate::fmi3::ffi::fmi3FMUState,
            ) -> $crate::fmi3::ffi::fmi3Status { deserialize_fmu_state }

            forward fmi3GetDirectionalDerivative(
                instance: $crate::fmi3::ffi::fmi3Instance,
                unknowns: *const $crate::fmi3::ffi::fmi3ValueReference,
                nUnknowns: usize,
                knowns: *const $crate::fmi3::ffi::fmi3ValueReference,
                nKnowns: usize,
                seed: *const $crate::fmi3::ffi::fmi3Float64,
                nSeed: usize,
                sensitivity: *mut $crate::fmi3::ffi::fmi3Float64,
                nSensitivity: usize,
            ) -> $crate::fmi3::ffi::fmi3Status { get_directional_derivative }

            forward fmi3GetAdjointDerivative(
                instance: $crate::fmi3::ffi::fmi3Instance,
                unknowns: *const $crate::fmi3::ffi::fmi3ValueReference,
                nUnknowns: usize,
                knowns: *const $crate::fmi3::ffi::fmi3ValueReference,
                nKnowns: usize,
                seed: *const $crate::fmi3::ffi::fmi3Float64,
                nSeed: usize,
                sensitivity: *mut $crate::fmi3::ffi::fmi3Float64,
                nSensitivity: usize,
            ) -> $crate::fmi3::ffi::fmi3Status { get_adjoint_derivative }

            unsupported fmi3EnterConfigurationMode(
                instance: $crate::fmi3::ffi::fmi3Instance,
            ) -> $crate::fmi3::ffi::fmi3Status {
                "this FMU has no structural parameters, so no configuration mode"
            }

            unsupported fmi3ExitConfigurationMode(
                instance: $crate::fmi3::ffi::fmi3Instance,
            ) -> $crate::fmi3::ffi::fmi3Status {
                "this FMU has no structural parameters, so no configuration mode"
            }

            unsupported fmi3GetIntervalDecimal(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                intervals: *mut $crate::fmi3::ffi::fmi3Float64,
                qualifiers: *mut $crate::fmi3::ffi::fmi3IntervalQualifier,
            ) -> $crate::fmi3::ffi::fmi3Status { "this FMU has no clocks" }

            unsupported fmi3GetIntervalFraction(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                counters: *mut $crate::fmi3::ffi::fmi3UInt64,
                resolutions: *mut $crate::fmi3::ffi::fmi3UInt64,
                qualifiers: *mut $crate::fmi3::ffi::fmi3IntervalQualifier,
            ) -> $crate::fmi3::ffi::fmi3Status { "this FMU has no clocks" }

            unsupported fmi3GetShiftDecimal(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                shifts: *mut $crate::fmi3::ffi::fmi3Float64,
            ) -> $crate::fmi3::ffi::fmi3Status { "this FMU has no clocks" }

            unsupported fmi3GetShiftFraction(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                counters: *mut $crate::fmi3::ffi::fmi3UInt64,
                resolutions: *mut $crate::fmi3::ffi::fmi3UInt64,
            ) -> $crate::fmi3::ffi::fmi3Status { "this FMU has no clocks" }

            unsupported fmi3SetIntervalDecimal(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                intervals: *const $crate::fmi3::ffi::fmi3Float64,
            ) -> $crate::fmi3::ffi::fmi3Status { "this FMU has no clocks" }

            unsupported fmi3SetIntervalFraction(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                counters: *const $crate::fmi3::ffi::fmi3UInt64,
                resolutions: *const $crate::fmi3::ffi::fmi3UInt64,
            ) -> $crate::fmi3::ffi::fmi3Status { "this FMU has no clocks" }

            unsupported fmi3SetShiftDecimal(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                shifts: *const $crate::fmi3::ffi::fmi3Float64,
            ) -> $crate::fmi3::ffi::fmi3Status { "this FMU has no clocks" }

            unsupported fmi3SetShiftFraction(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                counters: *const $crate::fmi3::ffi::fmi3UInt64,
                resolutions: *const $crate::fmi3::ffi::fmi3UInt64,
            ) -> $crate::fmi3::ffi::fmi3Status { "this FMU has no clocks" }

            unsupported fmi3EvaluateDiscreteStates(
                instance: $crate::fmi3::ffi::fmi3Instance,
            ) -> $crate::fmi3::ffi::fmi3Status {
                "this FMU has no event mode (providesEvaluateDiscreteStates = false)"
            }

            forward fmi3UpdateDiscreteStates(
                instance: $crate::fmi3::ffi::fmi3Instance,
                discreteStatesNeedUpdate: *mut $crate::fmi3::ffi::fmi3Boolean,
                terminateSimulation: *mut $crate::fmi3::ffi::fmi3Boolean,
                nominalsOfContinuousStatesChanged: *mut $crate::fmi3::ffi::fmi3Boolean,
                valuesOfContinuousStatesChanged: *mut $crate::fmi3::ffi::fmi3Boolean,
                nextEventTimeDefined: *mut $crate::fmi3::ffi::fmi3Boolean,
                nextEventTime: *mut $crate::fmi3::ffi::fmi3Float64,
            ) -> $crate::fmi3::ffi::fmi3Status { update_discrete_states }

            shared fmi3EnterContinuousTimeMode { enter_continuous_time_mode }

            forward fmi3CompletedIntegratorStep(
                instance: $crate::fmi3::ffi::fmi3Instance,
                noSetFMUStatePriorToCurrentPoint: $crate::fmi3::ffi::fmi3BooleanByte,
                enterEventMode: *mut $crate::fmi3::ffi::fmi3Boolean,
                terminateSimulation: *mut $crate::fmi3::ffi::fmi3Boolean,
            ) -> $crate::fmi3::ffi::fmi3Status { completed_integrator_step }

            shared fmi3SetTime { set_time }

            shared fmi3SetContinuousStates { set_continuous_states }

            shared fmi3GetContinuousStateDerivatives { get_derivatives }

            shared fmi3GetEventIndicators { get_event_indicators }

            shared fmi3GetContinuousStates { get_continuous_states }

            shared fmi3GetNominalsOfContinuousStates { get_nominals }

            forward fmi3GetNumberOfEventIndicators(
                instance: $crate::fmi3::ffi::fmi3Instance,
                nEventIndicators: *mut usize,
            ) -> $crate::fmi3::ffi::fmi3Status { get_number_of_event_indicators }

            forward fmi3GetNumberOfContinuousStates(
                instance: $crate::fmi3::ffi::fmi3Instance,
                nContinuousStates: *mut usize,
            ) -> $crate::fmi3::ffi::fmi3Status { get_number_of_continuous_states }

            unsupported fmi3EnterStepMode(
                instance: $crate::fmi3::ffi::fmi3Instance,
            ) -> $crate::fmi3::ffi::fmi3Status {
                concat!(
                    "this FMU has no event mode (hasEventMode = false): ",
                    "fmi3ExitInitializationMode leads to Step Mode directly",
                )
            }

            unsupported fmi3GetOutputDerivatives(
                instance: $crate::fmi3::ffi::fmi3Instance,
                valueReferences: *const $crate::fmi3::ffi::fmi3ValueReference,
                nValueReferences: usize,
                orders: *const $crate::fmi3::ffi::fmi3Int32,
                values: *mut $crate::fmi3::ffi::fmi3Float64,
                nValues: usize,
            ) -> $crate::fmi3::ffi::fmi3Status {
                "this FMU provides no output derivatives (maxOutputDerivativeOrder = 0)"
            }

            forward fmi3DoStep(
                instance: $crate::fmi3::ffi::fmi3Instance,
                currentCommunicationPoint: $crate::fmi3::ffi::fmi3Float64,
                communicationStepSize: $crate::fmi3::ffi::fmi3Float64,
                noSetFMUStatePriorToCurrentPoint: $crate::fmi3::ffi::fmi3BooleanByte,
                eventHandlingNeeded: *mut $crate::fmi3::ffi::fmi3Boolean,
                terminateSimulation: *mut $crate::fmi3::ffi::fmi3Boolean,
                earlyReturn: *mut $crate::fmi3::ffi::fmi3Boolean,
                lastSuccessfulTime: *mut $crate::fmi3::ffi::fmi3Float64,
            ) -> $crate::fmi3::ffi::fmi3Status { do_step }

            unsupported fmi3ActivateModelPartition(
                instance: $crate::fmi3::ffi::fmi3Instance,
                clockReference: $crate::fmi3::ffi::fmi3ValueReference,
                activationTime: $crate::fmi3::ffi::fmi3Float64,
            ) -> $crate::fmi3::ffi::fmi3Status {
                "a Scheduled Execution function; this FMU provides Co-Simulation only"
            }
        }
    };
}
