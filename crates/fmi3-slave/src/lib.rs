//! `fmi3-slave`: a small FMI 3.0 Co-Simulation slave runtime, beside `fmi2-slave`, over the
//! same version-neutral core (`fmi-runtime`: the [`Model`](fmi_runtime::Model) trait,
//! value-reference index, value rules, FMU-state codec and envelope, time rule, logging
//! core, panic firewall).
//!
//! An FMU crate that implements `fmi_runtime::Model` invokes [`export_fmi3!`] once (behind
//! a feature, so that its rlib defines no C symbols; beside `fmi2_slave::export_fmi2!`, so
//! that one library exports both versions); the macro emits every function of
//! `fmi3Functions.h` under its standard name, each delegating to the generic,
//! panic-catching implementation in [`abi`].
//!
//! What is FMI 3.0-specific lives here: the C types ([`ffi`]), the state machine and its
//! allowed-state masks ([`state`]), the FMI 3.0 value references and array access
//! ([`vr3`], [`instance`]), delivery of log messages ([`log`]). The model's methods take
//! the FMI 2.0 per-type value references of the elements, so one model serves both
//! versions bit for bit. There is no global mutable state: an `fmi3Instance` is a leaked
//! `Box` of one [`instance::Instance`], which owns everything of that instance.

pub mod abi;
pub mod ffi;
pub mod instance;
pub mod log;
pub mod state;
pub mod vr3;

pub use fmi_runtime;
pub use model_description;

/// Exports the FMI 3.0 Co-Simulation C API for a model type: invoke it once, at the crate
/// root of the FMU's `cdylib`, as `fmi3_slave::export_fmi3!(MyModel);`.
///
/// It implements `fmi_runtime::index::Indexed` (the per-type value-reference index; not in
/// the `shared_index` form below) and [`vr3::Indexed3`] (the FMI 3.0 value references) for
/// the model, and defines every function of `fmi3FunctionTypes.h` (`fmi3GetVersion` …
/// `fmi3ActivateModelPartition`) as
/// `#[unsafe(no_mangle)] pub unsafe extern "C" fn` with the signatures of the header
/// (checked against `fmi-sys` by the test suite), except that a scalar `fmi3Boolean`
/// argument is received as [`ffi::fmi3BooleanByte`] (the same ABI; see there) and refused
/// unless it is 0 or 1. Those this FMU does not provide refuse with fmi3Error and a message
/// ([`abi`]).
///
/// A library that exports both versions (the FMU crates: one binary serves the FMI 2.0 and
/// the FMI 3.0 archive) invokes `fmi2_slave::export_fmi2!(MyModel);` and
/// `fmi3_slave::export_fmi3!(MyModel, shared_index);`: the second form leaves
/// `fmi_runtime::index::Indexed`, which `export_fmi2!` implements, to that macro (a type
/// implements a trait once).
#[macro_export]
macro_rules! export_fmi3 {
    ($model:ty) => {
        impl $crate::fmi_runtime::index::Indexed for $model {
            const VR_INDEX: &'static $crate::fmi_runtime::index::VrIndex =
                &$crate::fmi_runtime::vr_index!(<$model as $crate::fmi_runtime::Model>::INTERFACE);
        }
        $crate::export_fmi3!($model, shared_index);
    };
    ($model:ty, shared_index) => {
        impl $crate::vr3::Indexed3 for $model {
            const VR3_INDEX: &'static $crate::vr3::Vr3Index =
                &$crate::vr3_index!(<$model as $crate::fmi_runtime::Model>::INTERFACE);
        }

        #[doc = "`fmi3GetVersion`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetVersion() -> *const ::core::ffi::c_char {
            $crate::abi::get_version()
        }

        #[doc = "`fmi3SetDebugLogging`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetDebugLogging(instance: $crate::ffi::fmi3Instance, loggingOn: $crate::ffi::fmi3BooleanByte, nCategories: usize, categories: *const $crate::ffi::fmi3String) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::set_debug_logging::<$model>(instance, loggingOn, nCategories, categories) }
        }

        #[doc = "`fmi3InstantiateModelExchange`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3InstantiateModelExchange(instanceName: $crate::ffi::fmi3String, instantiationToken: $crate::ffi::fmi3String, resourcePath: $crate::ffi::fmi3String, visible: $crate::ffi::fmi3BooleanByte, loggingOn: $crate::ffi::fmi3BooleanByte, instanceEnvironment: $crate::ffi::fmi3InstanceEnvironment, logMessage: $crate::ffi::fmi3LogMessageCallback) -> $crate::ffi::fmi3Instance {
            let _ = (instanceName, instantiationToken, resourcePath);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::instantiate_other("fmi3InstantiateModelExchange", visible, loggingOn, instanceEnvironment, logMessage) }
        }

        #[doc = "`fmi3InstantiateCoSimulation`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3InstantiateCoSimulation(instanceName: $crate::ffi::fmi3String, instantiationToken: $crate::ffi::fmi3String, resourcePath: $crate::ffi::fmi3String, visible: $crate::ffi::fmi3BooleanByte, loggingOn: $crate::ffi::fmi3BooleanByte, eventModeUsed: $crate::ffi::fmi3BooleanByte, earlyReturnAllowed: $crate::ffi::fmi3BooleanByte, requiredIntermediateVariables: *const $crate::ffi::fmi3ValueReference, nRequiredIntermediateVariables: usize, instanceEnvironment: $crate::ffi::fmi3InstanceEnvironment, logMessage: $crate::ffi::fmi3LogMessageCallback, intermediateUpdate: $crate::ffi::fmi3IntermediateUpdateCallback) -> $crate::ffi::fmi3Instance {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::instantiate_co_simulation::<$model>(instanceName, instantiationToken, resourcePath, visible, loggingOn, eventModeUsed, earlyReturnAllowed, requiredIntermediateVariables, nRequiredIntermediateVariables, instanceEnvironment, logMessage, intermediateUpdate) }
        }

        #[doc = "`fmi3InstantiateScheduledExecution`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3InstantiateScheduledExecution(instanceName: $crate::ffi::fmi3String, instantiationToken: $crate::ffi::fmi3String, resourcePath: $crate::ffi::fmi3String, visible: $crate::ffi::fmi3BooleanByte, loggingOn: $crate::ffi::fmi3BooleanByte, instanceEnvironment: $crate::ffi::fmi3InstanceEnvironment, logMessage: $crate::ffi::fmi3LogMessageCallback, clockUpdate: $crate::ffi::fmi3ClockUpdateCallback, lockPreemption: $crate::ffi::fmi3LockPreemptionCallback, unlockPreemption: $crate::ffi::fmi3UnlockPreemptionCallback) -> $crate::ffi::fmi3Instance {
            let _ = (instanceName, instantiationToken, resourcePath, clockUpdate, lockPreemption, unlockPreemption);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::instantiate_other("fmi3InstantiateScheduledExecution", visible, loggingOn, instanceEnvironment, logMessage) }
        }

        #[doc = "`fmi3FreeInstance`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3FreeInstance(instance: $crate::ffi::fmi3Instance) {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::free_instance::<$model>(instance) }
        }

        #[doc = "`fmi3EnterInitializationMode`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3EnterInitializationMode(instance: $crate::ffi::fmi3Instance, toleranceDefined: $crate::ffi::fmi3BooleanByte, tolerance: $crate::ffi::fmi3Float64, startTime: $crate::ffi::fmi3Float64, stopTimeDefined: $crate::ffi::fmi3BooleanByte, stopTime: $crate::ffi::fmi3Float64) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::enter_initialization_mode::<$model>(instance, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime) }
        }

        #[doc = "`fmi3ExitInitializationMode`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3ExitInitializationMode(instance: $crate::ffi::fmi3Instance) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::exit_initialization_mode::<$model>(instance) }
        }

        #[doc = "`fmi3EnterEventMode`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3EnterEventMode(instance: $crate::ffi::fmi3Instance) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3EnterEventMode", "this FMU has no event mode (hasEventMode = false)") }
        }

        #[doc = "`fmi3Terminate`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3Terminate(instance: $crate::ffi::fmi3Instance) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::terminate::<$model>(instance) }
        }

        #[doc = "`fmi3Reset`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3Reset(instance: $crate::ffi::fmi3Instance) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::reset::<$model>(instance) }
        }

        #[doc = "`fmi3GetFloat32`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetFloat32(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3Float32, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::getter("fmi3GetFloat32"), "Float32", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3GetFloat64`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetFloat64(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3Float64, nValues: usize) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::get_float64::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }

        #[doc = "`fmi3GetInt8`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetInt8(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3Int8, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::getter("fmi3GetInt8"), "Int8", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3GetUInt8`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetUInt8(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3UInt8, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::getter("fmi3GetUInt8"), "UInt8", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3GetInt16`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetInt16(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3Int16, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::getter("fmi3GetInt16"), "Int16", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3GetUInt16`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetUInt16(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3UInt16, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::getter("fmi3GetUInt16"), "UInt16", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3GetInt32`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetInt32(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3Int32, nValues: usize) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::get_int32::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }

        #[doc = "`fmi3GetUInt32`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetUInt32(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3UInt32, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::getter("fmi3GetUInt32"), "UInt32", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3GetInt64`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetInt64(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3Int64, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::getter("fmi3GetInt64"), "Int64", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3GetUInt64`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetUInt64(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3UInt64, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::getter("fmi3GetUInt64"), "UInt64", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3GetBoolean`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetBoolean(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3Boolean, nValues: usize) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::get_boolean::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }

        #[doc = "`fmi3GetString`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetString(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3String, nValues: usize) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::get_string::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }

        #[doc = "`fmi3GetBinary`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetBinary(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, valueSizes: *mut usize, values: *mut $crate::ffi::fmi3Binary, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = (valueSizes, values);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::getter("fmi3GetBinary"), "Binary", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3GetClock`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetClock(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *mut $crate::ffi::fmi3Clock) -> $crate::ffi::fmi3Status {
            let _ = (values);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::getter("fmi3GetClock"), "Clock", valueReferences, nValueReferences, nValueReferences) }
        }

        #[doc = "`fmi3SetFloat32`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetFloat32(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3Float32, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::setter("fmi3SetFloat32"), "Float32", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3SetFloat64`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetFloat64(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3Float64, nValues: usize) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::set_float64::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }

        #[doc = "`fmi3SetInt8`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetInt8(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3Int8, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::setter("fmi3SetInt8"), "Int8", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3SetUInt8`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetUInt8(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3UInt8, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::setter("fmi3SetUInt8"), "UInt8", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3SetInt16`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetInt16(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3Int16, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::setter("fmi3SetInt16"), "Int16", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3SetUInt16`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetUInt16(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3UInt16, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::setter("fmi3SetUInt16"), "UInt16", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3SetInt32`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetInt32(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3Int32, nValues: usize) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::set_int32::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }

        #[doc = "`fmi3SetUInt32`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetUInt32(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3UInt32, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::setter("fmi3SetUInt32"), "UInt32", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3SetInt64`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetInt64(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3Int64, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::setter("fmi3SetInt64"), "Int64", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3SetUInt64`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetUInt64(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3UInt64, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = values;
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::setter("fmi3SetUInt64"), "UInt64", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3SetBoolean`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetBoolean(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3Boolean, nValues: usize) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::set_boolean::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }

        #[doc = "`fmi3SetString`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetString(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3String, nValues: usize) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::set_string::<$model>(instance, valueReferences, nValueReferences, values, nValues) }
        }

        #[doc = "`fmi3SetBinary`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetBinary(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, valueSizes: *const usize, values: *const $crate::ffi::fmi3Binary, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = (valueSizes, values);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::setter("fmi3SetBinary"), "Binary", valueReferences, nValueReferences, nValues) }
        }

        #[doc = "`fmi3SetClock`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetClock(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, values: *const $crate::ffi::fmi3Clock) -> $crate::ffi::fmi3Status {
            let _ = (values);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::no_variables_of_type::<$model>(instance, $crate::state::setter("fmi3SetClock"), "Clock", valueReferences, nValueReferences, nValueReferences) }
        }

        #[doc = "`fmi3GetNumberOfVariableDependencies`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetNumberOfVariableDependencies(instance: $crate::ffi::fmi3Instance, valueReference: $crate::ffi::fmi3ValueReference, nDependencies: *mut usize) -> $crate::ffi::fmi3Status {
            let _ = (valueReference, nDependencies);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetNumberOfVariableDependencies", "this FMU does not provide per-element dependencies (providesPerElementDependencies = false; ModelStructure lists the dependencies)") }
        }

        #[doc = "`fmi3GetVariableDependencies`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetVariableDependencies(instance: $crate::ffi::fmi3Instance, dependent: $crate::ffi::fmi3ValueReference, elementIndicesOfDependent: *mut usize, independents: *mut $crate::ffi::fmi3ValueReference, elementIndicesOfIndependents: *mut usize, dependencyKinds: *mut $crate::ffi::fmi3DependencyKind, nDependencies: usize) -> $crate::ffi::fmi3Status {
            let _ = (dependent, elementIndicesOfDependent, independents, elementIndicesOfIndependents, dependencyKinds, nDependencies);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetVariableDependencies", "this FMU does not provide per-element dependencies (providesPerElementDependencies = false; ModelStructure lists the dependencies)") }
        }

        #[doc = "`fmi3GetFMUState`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetFMUState(instance: $crate::ffi::fmi3Instance, FMUState: *mut $crate::ffi::fmi3FMUState) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::get_fmu_state::<$model>(instance, FMUState) }
        }

        #[doc = "`fmi3SetFMUState`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetFMUState(instance: $crate::ffi::fmi3Instance, FMUState: $crate::ffi::fmi3FMUState) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::set_fmu_state::<$model>(instance, FMUState) }
        }

        #[doc = "`fmi3FreeFMUState`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3FreeFMUState(instance: $crate::ffi::fmi3Instance, FMUState: *mut $crate::ffi::fmi3FMUState) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::free_fmu_state::<$model>(instance, FMUState) }
        }

        #[doc = "`fmi3SerializedFMUStateSize`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SerializedFMUStateSize(instance: $crate::ffi::fmi3Instance, FMUState: $crate::ffi::fmi3FMUState, size: *mut usize) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::serialized_fmu_state_size::<$model>(instance, FMUState, size) }
        }

        #[doc = "`fmi3SerializeFMUState`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SerializeFMUState(instance: $crate::ffi::fmi3Instance, FMUState: $crate::ffi::fmi3FMUState, serializedState: *mut $crate::ffi::fmi3Byte, size: usize) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::serialize_fmu_state::<$model>(instance, FMUState, serializedState, size) }
        }

        #[doc = "`fmi3DeserializeFMUState`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3DeserializeFMUState(instance: $crate::ffi::fmi3Instance, serializedState: *const $crate::ffi::fmi3Byte, size: usize, FMUState: *mut $crate::ffi::fmi3FMUState) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::deserialize_fmu_state::<$model>(instance, serializedState, size, FMUState) }
        }

        #[doc = "`fmi3GetDirectionalDerivative`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetDirectionalDerivative(instance: $crate::ffi::fmi3Instance, unknowns: *const $crate::ffi::fmi3ValueReference, nUnknowns: usize, knowns: *const $crate::ffi::fmi3ValueReference, nKnowns: usize, seed: *const $crate::ffi::fmi3Float64, nSeed: usize, sensitivity: *mut $crate::ffi::fmi3Float64, nSensitivity: usize) -> $crate::ffi::fmi3Status {
            let _ = (unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetDirectionalDerivative", "this FMU provides no directional derivatives (providesDirectionalDerivatives = false)") }
        }

        #[doc = "`fmi3GetAdjointDerivative`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetAdjointDerivative(instance: $crate::ffi::fmi3Instance, unknowns: *const $crate::ffi::fmi3ValueReference, nUnknowns: usize, knowns: *const $crate::ffi::fmi3ValueReference, nKnowns: usize, seed: *const $crate::ffi::fmi3Float64, nSeed: usize, sensitivity: *mut $crate::ffi::fmi3Float64, nSensitivity: usize) -> $crate::ffi::fmi3Status {
            let _ = (unknowns, nUnknowns, knowns, nKnowns, seed, nSeed, sensitivity, nSensitivity);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetAdjointDerivative", "this FMU provides no adjoint derivatives (providesAdjointDerivatives = false)") }
        }

        #[doc = "`fmi3EnterConfigurationMode`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3EnterConfigurationMode(instance: $crate::ffi::fmi3Instance) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3EnterConfigurationMode", "this FMU has no structural parameters, so no configuration mode") }
        }

        #[doc = "`fmi3ExitConfigurationMode`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3ExitConfigurationMode(instance: $crate::ffi::fmi3Instance) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3ExitConfigurationMode", "this FMU has no structural parameters, so no configuration mode") }
        }

        #[doc = "`fmi3GetIntervalDecimal`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetIntervalDecimal(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, intervals: *mut $crate::ffi::fmi3Float64, qualifiers: *mut $crate::ffi::fmi3IntervalQualifier) -> $crate::ffi::fmi3Status {
            let _ = (valueReferences, nValueReferences, intervals, qualifiers);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetIntervalDecimal", "this FMU has no clocks") }
        }

        #[doc = "`fmi3GetIntervalFraction`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetIntervalFraction(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, counters: *mut $crate::ffi::fmi3UInt64, resolutions: *mut $crate::ffi::fmi3UInt64, qualifiers: *mut $crate::ffi::fmi3IntervalQualifier) -> $crate::ffi::fmi3Status {
            let _ = (valueReferences, nValueReferences, counters, resolutions, qualifiers);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetIntervalFraction", "this FMU has no clocks") }
        }

        #[doc = "`fmi3GetShiftDecimal`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetShiftDecimal(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, shifts: *mut $crate::ffi::fmi3Float64) -> $crate::ffi::fmi3Status {
            let _ = (valueReferences, nValueReferences, shifts);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetShiftDecimal", "this FMU has no clocks") }
        }

        #[doc = "`fmi3GetShiftFraction`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetShiftFraction(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, counters: *mut $crate::ffi::fmi3UInt64, resolutions: *mut $crate::ffi::fmi3UInt64) -> $crate::ffi::fmi3Status {
            let _ = (valueReferences, nValueReferences, counters, resolutions);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetShiftFraction", "this FMU has no clocks") }
        }

        #[doc = "`fmi3SetIntervalDecimal`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetIntervalDecimal(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, intervals: *const $crate::ffi::fmi3Float64) -> $crate::ffi::fmi3Status {
            let _ = (valueReferences, nValueReferences, intervals);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3SetIntervalDecimal", "this FMU has no clocks") }
        }

        #[doc = "`fmi3SetIntervalFraction`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetIntervalFraction(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, counters: *const $crate::ffi::fmi3UInt64, resolutions: *const $crate::ffi::fmi3UInt64) -> $crate::ffi::fmi3Status {
            let _ = (valueReferences, nValueReferences, counters, resolutions);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3SetIntervalFraction", "this FMU has no clocks") }
        }

        #[doc = "`fmi3SetShiftDecimal`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetShiftDecimal(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, shifts: *const $crate::ffi::fmi3Float64) -> $crate::ffi::fmi3Status {
            let _ = (valueReferences, nValueReferences, shifts);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3SetShiftDecimal", "this FMU has no clocks") }
        }

        #[doc = "`fmi3SetShiftFraction`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetShiftFraction(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, counters: *const $crate::ffi::fmi3UInt64, resolutions: *const $crate::ffi::fmi3UInt64) -> $crate::ffi::fmi3Status {
            let _ = (valueReferences, nValueReferences, counters, resolutions);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3SetShiftFraction", "this FMU has no clocks") }
        }

        #[doc = "`fmi3EvaluateDiscreteStates`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3EvaluateDiscreteStates(instance: $crate::ffi::fmi3Instance) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3EvaluateDiscreteStates", "this FMU has no event mode (providesEvaluateDiscreteStates = false)") }
        }

        #[doc = "`fmi3UpdateDiscreteStates`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3UpdateDiscreteStates(instance: $crate::ffi::fmi3Instance, discreteStatesNeedUpdate: *mut $crate::ffi::fmi3Boolean, terminateSimulation: *mut $crate::ffi::fmi3Boolean, nominalsOfContinuousStatesChanged: *mut $crate::ffi::fmi3Boolean, valuesOfContinuousStatesChanged: *mut $crate::ffi::fmi3Boolean, nextEventTimeDefined: *mut $crate::ffi::fmi3Boolean, nextEventTime: *mut $crate::ffi::fmi3Float64) -> $crate::ffi::fmi3Status {
            let _ = (discreteStatesNeedUpdate, terminateSimulation, nominalsOfContinuousStatesChanged, valuesOfContinuousStatesChanged, nextEventTimeDefined, nextEventTime);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3UpdateDiscreteStates", "this FMU has no event mode (hasEventMode = false)") }
        }

        #[doc = "`fmi3EnterContinuousTimeMode`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3EnterContinuousTimeMode(instance: $crate::ffi::fmi3Instance) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3EnterContinuousTimeMode", "a Model Exchange function; this FMU provides Co-Simulation only") }
        }

        #[doc = "`fmi3CompletedIntegratorStep`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3CompletedIntegratorStep(instance: $crate::ffi::fmi3Instance, noSetFMUStatePriorToCurrentPoint: $crate::ffi::fmi3BooleanByte, enterEventMode: *mut $crate::ffi::fmi3Boolean, terminateSimulation: *mut $crate::ffi::fmi3Boolean) -> $crate::ffi::fmi3Status {
            let _ = (noSetFMUStatePriorToCurrentPoint, enterEventMode, terminateSimulation);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3CompletedIntegratorStep", "a Model Exchange function; this FMU provides Co-Simulation only") }
        }

        #[doc = "`fmi3SetTime`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetTime(instance: $crate::ffi::fmi3Instance, time: $crate::ffi::fmi3Float64) -> $crate::ffi::fmi3Status {
            let _ = (time);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3SetTime", "a Model Exchange function; this FMU provides Co-Simulation only") }
        }

        #[doc = "`fmi3SetContinuousStates`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3SetContinuousStates(instance: $crate::ffi::fmi3Instance, continuousStates: *const $crate::ffi::fmi3Float64, nContinuousStates: usize) -> $crate::ffi::fmi3Status {
            let _ = (continuousStates, nContinuousStates);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3SetContinuousStates", "a Model Exchange function; this FMU provides Co-Simulation only") }
        }

        #[doc = "`fmi3GetContinuousStateDerivatives`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetContinuousStateDerivatives(instance: $crate::ffi::fmi3Instance, derivatives: *mut $crate::ffi::fmi3Float64, nContinuousStates: usize) -> $crate::ffi::fmi3Status {
            let _ = (derivatives, nContinuousStates);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetContinuousStateDerivatives", "a Model Exchange function; this FMU provides Co-Simulation only") }
        }

        #[doc = "`fmi3GetEventIndicators`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetEventIndicators(instance: $crate::ffi::fmi3Instance, eventIndicators: *mut $crate::ffi::fmi3Float64, nEventIndicators: usize) -> $crate::ffi::fmi3Status {
            let _ = (eventIndicators, nEventIndicators);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetEventIndicators", "a Model Exchange function; this FMU provides Co-Simulation only") }
        }

        #[doc = "`fmi3GetContinuousStates`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetContinuousStates(instance: $crate::ffi::fmi3Instance, continuousStates: *mut $crate::ffi::fmi3Float64, nContinuousStates: usize) -> $crate::ffi::fmi3Status {
            let _ = (continuousStates, nContinuousStates);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetContinuousStates", "a Model Exchange function; this FMU provides Co-Simulation only") }
        }

        #[doc = "`fmi3GetNominalsOfContinuousStates`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetNominalsOfContinuousStates(instance: $crate::ffi::fmi3Instance, nominals: *mut $crate::ffi::fmi3Float64, nContinuousStates: usize) -> $crate::ffi::fmi3Status {
            let _ = (nominals, nContinuousStates);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetNominalsOfContinuousStates", "a Model Exchange function; this FMU provides Co-Simulation only") }
        }

        #[doc = "`fmi3GetNumberOfEventIndicators`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetNumberOfEventIndicators(instance: $crate::ffi::fmi3Instance, nEventIndicators: *mut usize) -> $crate::ffi::fmi3Status {
            let _ = (nEventIndicators);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetNumberOfEventIndicators", "a Model Exchange function; this FMU provides Co-Simulation only") }
        }

        #[doc = "`fmi3GetNumberOfContinuousStates`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetNumberOfContinuousStates(instance: $crate::ffi::fmi3Instance, nContinuousStates: *mut usize) -> $crate::ffi::fmi3Status {
            let _ = (nContinuousStates);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetNumberOfContinuousStates", "a Model Exchange function; this FMU provides Co-Simulation only") }
        }

        #[doc = "`fmi3EnterStepMode`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3EnterStepMode(instance: $crate::ffi::fmi3Instance) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3EnterStepMode", "this FMU has no event mode (hasEventMode = false): fmi3ExitInitializationMode leads to Step Mode directly") }
        }

        #[doc = "`fmi3GetOutputDerivatives`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3GetOutputDerivatives(instance: $crate::ffi::fmi3Instance, valueReferences: *const $crate::ffi::fmi3ValueReference, nValueReferences: usize, orders: *const $crate::ffi::fmi3Int32, values: *mut $crate::ffi::fmi3Float64, nValues: usize) -> $crate::ffi::fmi3Status {
            let _ = (valueReferences, nValueReferences, orders, values, nValues);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3GetOutputDerivatives", "this FMU provides no output derivatives (maxOutputDerivativeOrder = 0)") }
        }

        #[doc = "`fmi3DoStep`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3DoStep(instance: $crate::ffi::fmi3Instance, currentCommunicationPoint: $crate::ffi::fmi3Float64, communicationStepSize: $crate::ffi::fmi3Float64, noSetFMUStatePriorToCurrentPoint: $crate::ffi::fmi3BooleanByte, eventHandlingNeeded: *mut $crate::ffi::fmi3Boolean, terminateSimulation: *mut $crate::ffi::fmi3Boolean, earlyReturn: *mut $crate::ffi::fmi3Boolean, lastSuccessfulTime: *mut $crate::ffi::fmi3Float64) -> $crate::ffi::fmi3Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::do_step::<$model>(instance, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint, eventHandlingNeeded, terminateSimulation, earlyReturn, lastSuccessfulTime) }
        }

        #[doc = "`fmi3ActivateModelPartition`: see `fmi3_slave::abi`.\n\n# Safety\nThe FMI 3.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case, clippy::too_many_arguments)]
        pub unsafe extern "C" fn fmi3ActivateModelPartition(instance: $crate::ffi::fmi3Instance, clockReference: $crate::ffi::fmi3ValueReference, activationTime: $crate::ffi::fmi3Float64) -> $crate::ffi::fmi3Status {
            let _ = (clockReference, activationTime);
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the FMI 3.0 calling contract that `fmi3_slave::abi` documents.
            unsafe { $crate::abi::unsupported::<$model>(instance, "fmi3ActivateModelPartition", "a Scheduled Execution function; this FMU provides Co-Simulation only") }
        }

    };
}
