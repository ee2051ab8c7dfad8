//! `fmi2-slave`: a small FMI 2.0 Co-Simulation slave runtime.
//!
//! An FMU crate implements [`Model`] and invokes [`export_fmi2!`] once; the macro emits every
//! fmi2 common and Co-Simulation function (FMI 2.0 §2.1, §4.2) under its standard name, each
//! delegating to the generic, panic-catching implementation in [`abi`].
//!
//! ```text
//! // at the root of the FMU crate (crate-type = ["cdylib", "rlib"]):
//! fmi2_slave::export_fmi2!(MyModel);
//! ```
//!
//! (A complete example is in the documentation of [`export_fmi2!`].)
//!
//! This crate is the FMI 2.0 side only: the C types ([`ffi`]), the FMI 2.0 state machine
//! ([`state`]), the generic functions behind the exported symbols ([`abi`]), delivery of log
//! messages through `fmi2CallbackLogger` ([`log`]) and the mapping of the shared core's
//! decisions onto fmi2Status ([`instance`]). What both FMI versions share (the [`Model`]
//! trait, the value-reference index, value validation, the time rule, FMU states and their
//! serialized form, the logging core, the resource-folder decoders, the panic firewall) is
//! the crate `fmi-runtime`, re-exported here as far as an FMU crate needs it. A model only
//! stores values, steps and (de)serializes itself. There is no global mutable state: an
//! `fmi2Component` is a leaked `Box` of one [`instance::Instance`], which owns everything of
//! that instance.

pub mod abi;
pub mod blob;
pub mod ffi;
pub mod instance;
pub mod log;
pub mod state;

pub use fmi_runtime::model::*;
pub use fmi_runtime::{codec, index, model_description, resource, vr_index};
/// Exports the FMI 2.0 Co-Simulation C API for a model type: invoke it once, at the crate
/// root of the FMU's `cdylib`, as `fmi2_slave::export_fmi2!(MyModel);`.
///
/// It implements [`index::Indexed`] for the model (the compile-time value-reference index of
/// `Model::INTERFACE`) and defines the 34 functions `fmi2GetTypesPlatform` … `fmi2GetStringStatus` as
/// `#[unsafe(no_mangle)] pub unsafe extern "C" fn` with the exact signatures of
/// `fmi2FunctionTypes.h`; each forwards to `fmi2_slave::abi::<function>::<MyModel>`.
/// Model-Exchange-only functions are not exported (the FMU is Co-Simulation only).
///
/// ```
/// use fmi2_slave::model_description::{
///     Capabilities, DefaultExperiment, Interface, STANDARD_LOG_CATEGORIES, Start, Var,
/// };
/// use fmi2_slave::{Experiment, InstanceContext, Log, Model, ModelError};
///
/// /// A ramp: the output `y` grows at the tunable `rate`.
/// #[derive(Clone)]
/// pub struct Ramp {
///     rate: f64,
///     y: f64,
/// }
///
/// pub const INTERFACE: Interface = Interface {
///     model_name: "Ramp",
///     model_identifier: "ramp",
///     description: "y' = rate",
///     author: "",
///     version: "1",
///     units: &[],
///     log_categories: STANDARD_LOG_CATEGORIES,
///     default_experiment: DefaultExperiment { start_time: 0.0, stop_time: None, tolerance: None, step_size: 0.1 },
///     capabilities: Capabilities::RUNTIME,
///     variables: &[
///         Var::real("rate").tunable_parameter().start(Start::Real(&[1.0])),
///         Var::real("y").output(),
///     ],
/// };
/// const RATE: u32 = INTERFACE.vr("rate");
///
/// impl Model for Ramp {
///     const INTERFACE: &'static Interface = &INTERFACE;
///     fn instantiate(_: &InstanceContext) -> Result<Self, ModelError> {
///         Ok(Ramp { rate: 1.0, y: 0.0 })
///     }
///     fn get_real(&self, vr: u32) -> f64 {
///         if vr == RATE { self.rate } else { self.y }
///     }
///     fn get_integer(&self, _: u32) -> i32 { unreachable!("no Integer variables") }
///     fn get_boolean(&self, _: u32) -> bool { unreachable!("no Boolean variables") }
///     fn get_string(&self, _: u32) -> &str { unreachable!("no String variables") }
///     fn set_real(&mut self, _vr: u32, value: f64) -> Result<(), ModelError> {
///         self.rate = value; // the runtime lets only `rate` through
///         Ok(())
///     }
///     fn set_integer(&mut self, _: u32, _: i32) -> Result<(), ModelError> { unreachable!() }
///     fn set_boolean(&mut self, _: u32, _: bool) -> Result<(), ModelError> { unreachable!() }
///     fn set_string(&mut self, _: u32, _: &str) -> Result<(), ModelError> { unreachable!() }
///     fn enter_initialization(&mut self, _: &Experiment, _: &mut dyn Log) -> Result<(), ModelError> {
///         Ok(())
///     }
///     fn exit_initialization(&mut self, _: &mut dyn Log) -> Result<(), ModelError> {
///         Ok(())
///     }
///     fn do_step(&mut self, _t: f64, h: f64, _: &mut dyn Log) -> Result<(), ModelError> {
///         self.y += self.rate * h;
///         Ok(())
///     }
///     fn serialize(&self, out: &mut Vec<u8>) {
///         out.extend_from_slice(&self.rate.to_le_bytes());
///         out.extend_from_slice(&self.y.to_le_bytes());
///     }
///     fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
///         let b: &[u8; 16] = bytes.try_into().map_err(|_| ModelError::Error("need 16 bytes".into()))?;
///         let f = |i: usize| f64::from_le_bytes(b[i..i + 8].try_into().unwrap());
///         Ok(Ramp { rate: f(0), y: f(8) })
///     }
/// }
///
/// fmi2_slave::export_fmi2!(Ramp);
/// # fn main() {
/// #     // SAFETY: this is how a master sees the FMU; no instance is needed for these two.
/// #     assert_eq!(unsafe { std::ffi::CStr::from_ptr(fmi2GetVersion()) }, c"2.0");
/// # }
/// ```
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        // The value-reference index of the model's variable table, computed at compile time
        // (see `fmi2_slave::index`).
        impl $crate::index::Indexed for $model {
            const VR_INDEX: &'static $crate::index::VrIndex =
                &$crate::vr_index!(<$model as $crate::Model>::INTERFACE);
        }

        #[doc = "`fmi2GetTypesPlatform`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const ::core::ffi::c_char {
            $crate::abi::get_types_platform()
        }

        #[doc = "`fmi2GetVersion`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetVersion() -> *const ::core::ffi::c_char {
            $crate::abi::get_version()
        }

        #[doc = "`fmi2SetDebugLogging`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetDebugLogging(c: $crate::ffi::fmi2Component, loggingOn: $crate::ffi::fmi2Boolean, nCategories: usize, categories: *const $crate::ffi::fmi2String) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `set_debug_logging` documents.
            unsafe { $crate::abi::set_debug_logging::<$model>(c, loggingOn, nCategories, categories) }
        }

        #[doc = "`fmi2Instantiate`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2Instantiate(instanceName: $crate::ffi::fmi2String, fmuType: $crate::ffi::fmi2Type, fmuGUID: $crate::ffi::fmi2String, fmuResourceLocation: $crate::ffi::fmi2String, functions: *const $crate::ffi::fmi2CallbackFunctions, visible: $crate::ffi::fmi2Boolean, loggingOn: $crate::ffi::fmi2Boolean) -> $crate::ffi::fmi2Component {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `instantiate` documents.
            unsafe { $crate::abi::instantiate::<$model>(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible, loggingOn) }
        }

        #[doc = "`fmi2FreeInstance`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2FreeInstance(c: $crate::ffi::fmi2Component) {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `free_instance` documents.
            unsafe { $crate::abi::free_instance::<$model>(c) }
        }

        #[doc = "`fmi2SetupExperiment`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetupExperiment(c: $crate::ffi::fmi2Component, toleranceDefined: $crate::ffi::fmi2Boolean, tolerance: $crate::ffi::fmi2Real, startTime: $crate::ffi::fmi2Real, stopTimeDefined: $crate::ffi::fmi2Boolean, stopTime: $crate::ffi::fmi2Real) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `setup_experiment` documents.
            unsafe { $crate::abi::setup_experiment::<$model>(c, toleranceDefined, tolerance, startTime, stopTimeDefined, stopTime) }
        }

        #[doc = "`fmi2EnterInitializationMode`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2EnterInitializationMode(c: $crate::ffi::fmi2Component) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `enter_initialization_mode` documents.
            unsafe { $crate::abi::enter_initialization_mode::<$model>(c) }
        }

        #[doc = "`fmi2ExitInitializationMode`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2ExitInitializationMode(c: $crate::ffi::fmi2Component) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `exit_initialization_mode` documents.
            unsafe { $crate::abi::exit_initialization_mode::<$model>(c) }
        }

        #[doc = "`fmi2Terminate`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2Terminate(c: $crate::ffi::fmi2Component) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `terminate` documents.
            unsafe { $crate::abi::terminate::<$model>(c) }
        }

        #[doc = "`fmi2Reset`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2Reset(c: $crate::ffi::fmi2Component) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `reset` documents.
            unsafe { $crate::abi::reset::<$model>(c) }
        }

        #[doc = "`fmi2GetReal`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetReal(c: $crate::ffi::fmi2Component, vr: *const $crate::ffi::fmi2ValueReference, nvr: usize, value: *mut $crate::ffi::fmi2Real) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `get_real` documents.
            unsafe { $crate::abi::get_real::<$model>(c, vr, nvr, value) }
        }

        #[doc = "`fmi2GetInteger`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetInteger(c: $crate::ffi::fmi2Component, vr: *const $crate::ffi::fmi2ValueReference, nvr: usize, value: *mut $crate::ffi::fmi2Integer) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `get_integer` documents.
            unsafe { $crate::abi::get_integer::<$model>(c, vr, nvr, value) }
        }

        #[doc = "`fmi2GetBoolean`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetBoolean(c: $crate::ffi::fmi2Component, vr: *const $crate::ffi::fmi2ValueReference, nvr: usize, value: *mut $crate::ffi::fmi2Boolean) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `get_boolean` documents.
            unsafe { $crate::abi::get_boolean::<$model>(c, vr, nvr, value) }
        }

        #[doc = "`fmi2GetString`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetString(c: $crate::ffi::fmi2Component, vr: *const $crate::ffi::fmi2ValueReference, nvr: usize, value: *mut $crate::ffi::fmi2String) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `get_string` documents.
            unsafe { $crate::abi::get_string::<$model>(c, vr, nvr, value) }
        }

        #[doc = "`fmi2SetReal`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetReal(c: $crate::ffi::fmi2Component, vr: *const $crate::ffi::fmi2ValueReference, nvr: usize, value: *const $crate::ffi::fmi2Real) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `set_real` documents.
            unsafe { $crate::abi::set_real::<$model>(c, vr, nvr, value) }
        }

        #[doc = "`fmi2SetInteger`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetInteger(c: $crate::ffi::fmi2Component, vr: *const $crate::ffi::fmi2ValueReference, nvr: usize, value: *const $crate::ffi::fmi2Integer) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `set_integer` documents.
            unsafe { $crate::abi::set_integer::<$model>(c, vr, nvr, value) }
        }

        #[doc = "`fmi2SetBoolean`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetBoolean(c: $crate::ffi::fmi2Component, vr: *const $crate::ffi::fmi2ValueReference, nvr: usize, value: *const $crate::ffi::fmi2Boolean) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `set_boolean` documents.
            unsafe { $crate::abi::set_boolean::<$model>(c, vr, nvr, value) }
        }

        #[doc = "`fmi2SetString`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetString(c: $crate::ffi::fmi2Component, vr: *const $crate::ffi::fmi2ValueReference, nvr: usize, value: *const $crate::ffi::fmi2String) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `set_string` documents.
            unsafe { $crate::abi::set_string::<$model>(c, vr, nvr, value) }
        }

        #[doc = "`fmi2GetFMUstate`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetFMUstate(c: $crate::ffi::fmi2Component, FMUstate: *mut $crate::ffi::fmi2FMUstate) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `get_fmu_state` documents.
            unsafe { $crate::abi::get_fmu_state::<$model>(c, FMUstate) }
        }

        #[doc = "`fmi2SetFMUstate`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetFMUstate(c: $crate::ffi::fmi2Component, FMUstate: $crate::ffi::fmi2FMUstate) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `set_fmu_state` documents.
            unsafe { $crate::abi::set_fmu_state::<$model>(c, FMUstate) }
        }

        #[doc = "`fmi2FreeFMUstate`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2FreeFMUstate(c: $crate::ffi::fmi2Component, FMUstate: *mut $crate::ffi::fmi2FMUstate) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `free_fmu_state` documents.
            unsafe { $crate::abi::free_fmu_state::<$model>(c, FMUstate) }
        }

        #[doc = "`fmi2SerializedFMUstateSize`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SerializedFMUstateSize(c: $crate::ffi::fmi2Component, FMUstate: $crate::ffi::fmi2FMUstate, size: *mut usize) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `serialized_fmu_state_size` documents.
            unsafe { $crate::abi::serialized_fmu_state_size::<$model>(c, FMUstate, size) }
        }

        #[doc = "`fmi2SerializeFMUstate`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SerializeFMUstate(c: $crate::ffi::fmi2Component, FMUstate: $crate::ffi::fmi2FMUstate, serializedState: *mut $crate::ffi::fmi2Byte, size: usize) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `serialize_fmu_state` documents.
            unsafe { $crate::abi::serialize_fmu_state::<$model>(c, FMUstate, serializedState, size) }
        }

        #[doc = "`fmi2DeSerializeFMUstate`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2DeSerializeFMUstate(c: $crate::ffi::fmi2Component, serializedState: *const $crate::ffi::fmi2Byte, size: usize, FMUstate: *mut $crate::ffi::fmi2FMUstate) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `deserialize_fmu_state` documents.
            unsafe { $crate::abi::deserialize_fmu_state::<$model>(c, serializedState, size, FMUstate) }
        }

        #[doc = "`fmi2GetDirectionalDerivative`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetDirectionalDerivative(c: $crate::ffi::fmi2Component, vUnknown_ref: *const $crate::ffi::fmi2ValueReference, nUnknown: usize, vKnown_ref: *const $crate::ffi::fmi2ValueReference, nKnown: usize, dvKnown: *const $crate::ffi::fmi2Real, dvUnknown: *mut $crate::ffi::fmi2Real) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `get_directional_derivative` documents.
            unsafe { $crate::abi::get_directional_derivative::<$model>(c, vUnknown_ref, nUnknown, vKnown_ref, nKnown, dvKnown, dvUnknown) }
        }

        #[doc = "`fmi2SetRealInputDerivatives`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2SetRealInputDerivatives(c: $crate::ffi::fmi2Component, vr: *const $crate::ffi::fmi2ValueReference, nvr: usize, order: *const $crate::ffi::fmi2Integer, value: *const $crate::ffi::fmi2Real) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `set_real_input_derivatives` documents.
            unsafe { $crate::abi::set_real_input_derivatives::<$model>(c, vr, nvr, order, value) }
        }

        #[doc = "`fmi2GetRealOutputDerivatives`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetRealOutputDerivatives(c: $crate::ffi::fmi2Component, vr: *const $crate::ffi::fmi2ValueReference, nvr: usize, order: *const $crate::ffi::fmi2Integer, value: *mut $crate::ffi::fmi2Real) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `get_real_output_derivatives` documents.
            unsafe { $crate::abi::get_real_output_derivatives::<$model>(c, vr, nvr, order, value) }
        }

        #[doc = "`fmi2DoStep`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2DoStep(c: $crate::ffi::fmi2Component, currentCommunicationPoint: $crate::ffi::fmi2Real, communicationStepSize: $crate::ffi::fmi2Real, noSetFMUStatePriorToCurrentPoint: $crate::ffi::fmi2Boolean) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `do_step` documents.
            unsafe { $crate::abi::do_step::<$model>(c, currentCommunicationPoint, communicationStepSize, noSetFMUStatePriorToCurrentPoint) }
        }

        #[doc = "`fmi2CancelStep`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2CancelStep(c: $crate::ffi::fmi2Component) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `cancel_step` documents.
            unsafe { $crate::abi::cancel_step::<$model>(c) }
        }

        #[doc = "`fmi2GetStatus`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetStatus(c: $crate::ffi::fmi2Component, s: $crate::ffi::fmi2StatusKind, value: *mut $crate::ffi::fmi2Status) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `get_status` documents.
            unsafe { $crate::abi::get_status::<$model>(c, s, value) }
        }

        #[doc = "`fmi2GetRealStatus`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetRealStatus(c: $crate::ffi::fmi2Component, s: $crate::ffi::fmi2StatusKind, value: *mut $crate::ffi::fmi2Real) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `get_real_status` documents.
            unsafe { $crate::abi::get_real_status::<$model>(c, s, value) }
        }

        #[doc = "`fmi2GetIntegerStatus`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetIntegerStatus(c: $crate::ffi::fmi2Component, s: $crate::ffi::fmi2StatusKind, value: *mut $crate::ffi::fmi2Integer) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `get_integer_status` documents.
            unsafe { $crate::abi::get_integer_status::<$model>(c, s, value) }
        }

        #[doc = "`fmi2GetBooleanStatus`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetBooleanStatus(c: $crate::ffi::fmi2Component, s: $crate::ffi::fmi2StatusKind, value: *mut $crate::ffi::fmi2Boolean) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `get_boolean_status` documents.
            unsafe { $crate::abi::get_boolean_status::<$model>(c, s, value) }
        }

        #[doc = "`fmi2GetStringStatus`: the generic implementation in `fmi2_slave::abi`.\n\n# Safety\nThe FMI 2.0 calling contract."]
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetStringStatus(c: $crate::ffi::fmi2Component, s: $crate::ffi::fmi2StatusKind, value: *mut $crate::ffi::fmi2String) -> $crate::ffi::fmi2Status {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract `get_string_status` documents.
            unsafe { $crate::abi::get_string_status::<$model>(c, s, value) }
        }
    };
}
