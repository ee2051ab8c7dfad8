//! FMI 2.0 Co-Simulation: what differs from FMI 3.0, over the shared runtime of this crate.
//!
//! An FMU crate implements [`Model`](crate::Model) and invokes [`export_fmi2!`](crate::export_fmi2)
//! once; the macro emits every fmi2 common and Co-Simulation function (FMI 2.0 §2.1, §4.2)
//! under its standard name, each delegating to the generic, panic-catching implementation in
//! [`abi`].
//!
//! ```text
//! // at the root of the FMU crate (crate-type = ["cdylib", "rlib"]):
//! fmi_runtime::export_fmi2!(MyModel);
//! ```
//!
//! This module is the FMI 2.0 side only: the C types ([`ffi`]), the FMI 2.0 state machine
//! and its [`Version`](crate::version::Version) ([`state`], [`Fmi2`]), the generic functions
//! behind the exported symbols whose signatures or rules are FMI 2.0's own ([`abi`]; the
//! others are [`shim`](crate::shim)'s), delivery of log messages through
//! `fmi2CallbackLogger` (`log`) and what an FMI 2.0 instance does beyond the shared
//! [`fmi::Instance`](crate::fmi::Instance) (`instance`: fmi2Instantiate, the per-type value
//! references, fmi2DoStep's state StepFailed, the status functions). What both FMI
//! versions share (the [`Model`](crate::Model) trait, the instance and its lifecycle, the
//! value-reference index, value validation, the time rule, FMU states and their serialized
//! form, the logging core, the resource-folder decoders, the panic firewall) is the rest of
//! the crate. There is no global mutable state: an `fmi2Component` is a leaked `Box` of one
//! instance, which owns everything of that instance.

// The C types: a test master needs them too.
pub mod ffi;

// What the export macro needs, at paths it can name; not an API.
#[doc(hidden)]
pub mod abi;

// The FMI 2.0 state machine and blob format: public only for the crate's C-ABI tests,
// which build and take apart serialized states.
#[doc(hidden)]
pub mod blob;
#[doc(hidden)]
pub mod state;

mod instance;
mod log;

pub use state::Fmi2;

/// Exports the FMI 2.0 Co-Simulation C API for a model type: invoke it once, at the crate
/// root of the FMU's `cdylib`, as `fmi_runtime::export_fmi2!(MyModel);`.
///
/// It implements [`Indexed`](crate::index::Indexed) for the model (the compile-time
/// value-reference index of `Model::INTERFACE`) and defines the 44 functions of
/// [`names::FMI2_FUNCTIONS`](crate::names::FMI2_FUNCTIONS) (`fmi2GetTypesPlatform` …
/// `fmi2GetStringStatus`) as `#[unsafe(no_mangle)] pub unsafe extern "C" fn` with the exact
/// signatures of `fmi2FunctionTypes.h`; each forwards to
/// `fmi_runtime::fmi2::abi::<function>::<MyModel>`. The table is expanded by the shared
/// machinery of [`export`](crate::export), which also emits the hidden constant
/// `FMI2_EXPORTED_FUNCTIONS`: the names it defined.
/// The Model Exchange functions are exported too; a model without a Model Exchange
/// declaration refuses to be instantiated as `fmi2ModelExchange`.
///
/// ```
/// use fmi_runtime::model_description::{
///     Capabilities, DefaultExperiment, Interface, STANDARD_LOG_CATEGORIES, Start, Var,
/// };
/// use fmi_runtime::{Experiment, InstanceContext, Log, Model, ModelError};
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
///     default_experiment: DefaultExperiment {
///         start_time: 0.0,
///         stop_time: None,
///         tolerance: None,
///         step_size: 0.1,
///     },
///     capabilities: Capabilities::RUNTIME,
///     step_refusals: &[],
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
///     fn enter_initialization(
///         &mut self,
///         _: &Experiment,
///         _: &mut dyn Log,
///     ) -> Result<(), ModelError> {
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
///         let b: &[u8; 16] =
///             bytes.try_into().map_err(|_| ModelError::Error("need 16 bytes".into()))?;
///         let f = |i: usize| f64::from_le_bytes(b[i..i + 8].try_into().unwrap());
///         Ok(Ramp { rate: f(0), y: f(8) })
///     }
/// }
///
/// fmi_runtime::export_fmi2!(Ramp);
/// # fn main() {
/// #     // SAFETY: this is how a master sees the FMU; no instance is needed for these two.
/// #     assert_eq!(unsafe { std::ffi::CStr::from_ptr(fmi2GetVersion()) }, c"2.0");
/// # }
/// ```
#[macro_export]
macro_rules! export_fmi2 {
    ($model:ty) => {
        $crate::__export_index!($model);
        $crate::__export_fmi2_functions!($model);
    };
}

/// The fmi2 functions of [`export_fmi2!`](crate::export_fmi2), without the value-reference
/// index (which [`export_fmi!`](crate::export_fmi) implements once for both versions).
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi2_functions {
    ($model:ty) => {
        $crate::__export_functions! {
            version: fmi2,
            marker: Fmi2,
            contract: "FMI 2.0",
            model: $model,
            list: FMI2_EXPORTED_FUNCTIONS;

            plain fmi2GetTypesPlatform() -> *const ::core::ffi::c_char { get_types_platform }

            plain fmi2GetVersion() -> *const ::core::ffi::c_char { get_version }

            shared fmi2SetDebugLogging { set_debug_logging }

            forward fmi2Instantiate(
                instanceName: $crate::fmi2::ffi::fmi2String,
                fmuType: $crate::fmi2::ffi::fmi2Type,
                fmuGUID: $crate::fmi2::ffi::fmi2String,
                fmuResourceLocation: $crate::fmi2::ffi::fmi2String,
                functions: *const $crate::fmi2::ffi::fmi2CallbackFunctions,
                visible: $crate::fmi2::ffi::fmi2Boolean,
                loggingOn: $crate::fmi2::ffi::fmi2Boolean,
            ) -> $crate::fmi2::ffi::fmi2Component { instantiate }

            shared fmi2FreeInstance { free_instance }

            forward fmi2SetupExperiment(
                c: $crate::fmi2::ffi::fmi2Component,
                toleranceDefined: $crate::fmi2::ffi::fmi2Boolean,
                tolerance: $crate::fmi2::ffi::fmi2Real,
                startTime: $crate::fmi2::ffi::fmi2Real,
                stopTimeDefined: $crate::fmi2::ffi::fmi2Boolean,
                stopTime: $crate::fmi2::ffi::fmi2Real,
            ) -> $crate::fmi2::ffi::fmi2Status { setup_experiment }

            forward fmi2EnterInitializationMode(
                c: $crate::fmi2::ffi::fmi2Component,
            ) -> $crate::fmi2::ffi::fmi2Status { enter_initialization_mode }

            shared fmi2ExitInitializationMode { exit_initialization_mode }

            shared fmi2Terminate { terminate }

            shared fmi2Reset { reset }

            values fmi2GetReal(
                c: $crate::fmi2::ffi::fmi2Component,
                vr: *const $crate::fmi2::ffi::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::fmi2::ffi::fmi2Real,
            ) -> $crate::fmi2::ffi::fmi2Status {
                get get_real &$crate::fmi2::state::GET_REAL; vr nvr value nvr
            }

            values fmi2GetInteger(
                c: $crate::fmi2::ffi::fmi2Component,
                vr: *const $crate::fmi2::ffi::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::fmi2::ffi::fmi2Integer,
            ) -> $crate::fmi2::ffi::fmi2Status {
                get get_integer &$crate::fmi2::state::GET_INTEGER; vr nvr value nvr
            }

            values fmi2GetBoolean(
                c: $crate::fmi2::ffi::fmi2Component,
                vr: *const $crate::fmi2::ffi::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::fmi2::ffi::fmi2Boolean,
            ) -> $crate::fmi2::ffi::fmi2Status {
                get get_boolean &$crate::fmi2::state::GET_BOOLEAN; vr nvr value nvr
            }

            values fmi2GetString(
                c: $crate::fmi2::ffi::fmi2Component,
                vr: *const $crate::fmi2::ffi::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::fmi2::ffi::fmi2String,
            ) -> $crate::fmi2::ffi::fmi2Status {
                get get_string &$crate::fmi2::state::GET_STRING; vr nvr value nvr
            }

            values fmi2SetReal(
                c: $crate::fmi2::ffi::fmi2Component,
                vr: *const $crate::fmi2::ffi::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::fmi2::ffi::fmi2Real,
            ) -> $crate::fmi2::ffi::fmi2Status {
                set set_real &$crate::fmi2::state::SET_REAL; vr nvr value nvr
            }

            values fmi2SetInteger(
                c: $crate::fmi2::ffi::fmi2Component,
                vr: *const $crate::fmi2::ffi::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::fmi2::ffi::fmi2Integer,
            ) -> $crate::fmi2::ffi::fmi2Status {
                set set_integer &$crate::fmi2::state::SET_INTEGER; vr nvr value nvr
            }

            values fmi2SetBoolean(
                c: $crate::fmi2::ffi::fmi2Component,
                vr: *const $crate::fmi2::ffi::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::fmi2::ffi::fmi2Boolean,
            ) -> $crate::fmi2::ffi::fmi2Status {
                set set_boolean &$crate::fmi2::state::SET_BOOLEAN; vr nvr value nvr
            }

            forward fmi2SetString(
                c: $crate::fmi2::ffi::fmi2Component,
                vr: *const $crate::fmi2::ffi::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::fmi2::ffi::fmi2String,
            ) -> $crate::fmi2::ffi::fmi2Status { set_string }

            shared fmi2GetFMUstate { get_fmu_state }

            shared fmi2SetFMUstate { set_fmu_state }

            shared fmi2FreeFMUstate { free_fmu_state }

            shared fmi2SerializedFMUstateSize { serialized_fmu_state_size }

            forward fmi2SerializeFMUstate(
                c: $crate::fmi2::ffi::fmi2Component,
                FMUstate: $crate::fmi2::ffi::fmi2FMUstate,
                serializedState: *mut $crate::fmi2::ffi::fmi2Byte,
                size: usize,
            ) -> $crate::fmi2::ffi::fmi2Status { serialize_fmu_state }

            forward fmi2DeSerializeFMUstate(
                c: $crate::fmi2::ffi::fmi2Component,
                serializedState: *const $crate::fmi2::ffi::fmi2Byte,
                size: usize,
                FMUstate: *mut $crate::fmi2::ffi::fmi2FMUstate,
            ) -> $crate::fmi2::ffi::fmi2Status { deserialize_fmu_state }

            forward fmi2GetDirectionalDerivative(
                c: $crate::fmi2::ffi::fmi2Component,
                vUnknown_ref: *const $crate::fmi2::ffi::fmi2ValueReference,
                nUnknown: usize,
                vKnown_ref: *const $crate::fmi2::ffi::fmi2ValueReference,
                nKnown: usize,
                dvKnown: *const $crate::fmi2::ffi::fmi2Real,
                dvUnknown: *mut $crate::fmi2::ffi::fmi2Real,
            ) -> $crate::fmi2::ffi::fmi2Status { get_directional_derivative }

            shared fmi2EnterEventMode { enter_event_mode }

            forward fmi2NewDiscreteStates(
                c: $crate::fmi2::ffi::fmi2Component,
                fmi2eventInfo: *mut $crate::fmi2::ffi::fmi2EventInfo,
            ) -> $crate::fmi2::ffi::fmi2Status { new_discrete_states }

            shared fmi2EnterContinuousTimeMode { enter_continuous_time_mode }

            forward fmi2CompletedIntegratorStep(
                c: $crate::fmi2::ffi::fmi2Component,
                noSetFMUStatePriorToCurrentPoint: $crate::fmi2::ffi::fmi2Boolean,
                enterEventMode: *mut $crate::fmi2::ffi::fmi2Boolean,
                terminateSimulation: *mut $crate::fmi2::ffi::fmi2Boolean,
            ) -> $crate::fmi2::ffi::fmi2Status { completed_integrator_step }

            shared fmi2SetTime { set_time }

            shared fmi2SetContinuousStates { set_continuous_states }

            shared fmi2GetDerivatives { get_derivatives }

            shared fmi2GetEventIndicators { get_event_indicators }

            shared fmi2GetContinuousStates { get_continuous_states }

            shared fmi2GetNominalsOfContinuousStates { get_nominals }

            forward fmi2SetRealInputDerivatives(
                c: $crate::fmi2::ffi::fmi2Component,
                vr: *const $crate::fmi2::ffi::fmi2ValueReference,
                nvr: usize,
                order: *const $crate::fmi2::ffi::fmi2Integer,
                value: *const $crate::fmi2::ffi::fmi2Real,
            ) -> $crate::fmi2::ffi::fmi2Status { set_real_input_derivatives }

            forward fmi2GetRealOutputDerivatives(
                c: $crate::fmi2::ffi::fmi2Component,
                vr: *const $crate::fmi2::ffi::fmi2ValueReference,
                nvr: usize,
                order: *const $crate::fmi2::ffi::fmi2Integer,
                value: *mut $crate::fmi2::ffi::fmi2Real,
            ) -> $crate::fmi2::ffi::fmi2Status { get_real_output_derivatives }

            forward fmi2DoStep(
                c: $crate::fmi2::ffi::fmi2Component,
                currentCommunicationPoint: $crate::fmi2::ffi::fmi2Real,
                communicationStepSize: $crate::fmi2::ffi::fmi2Real,
                noSetFMUStatePriorToCurrentPoint: $crate::fmi2::ffi::fmi2Boolean,
            ) -> $crate::fmi2::ffi::fmi2Status { do_step }

            forward fmi2CancelStep(
                c: $crate::fmi2::ffi::fmi2Component,
            ) -> $crate::fmi2::ffi::fmi2Status { cancel_step }

            forward fmi2GetStatus(
                c: $crate::fmi2::ffi::fmi2Component,
                s: $crate::fmi2::ffi::fmi2StatusKind,
                value: *mut $crate::fmi2::ffi::fmi2Status,
            ) -> $crate::fmi2::ffi::fmi2Status { get_status }

            forward fmi2GetRealStatus(
                c: $crate::fmi2::ffi::fmi2Component,
                s: $crate::fmi2::ffi::fmi2StatusKind,
                value: *mut $crate::fmi2::ffi::fmi2Real,
            ) -> $crate::fmi2::ffi::fmi2Status { get_real_status }

            forward fmi2GetIntegerStatus(
                c: $crate::fmi2::ffi::fmi2Component,
                s: $crate::fmi2::ffi::fmi2StatusKind,
                value: *mut $crate::fmi2::ffi::fmi2Integer,
            ) -> $crate::fmi2::ffi::fmi2Status { get_integer_status }

            forward fmi2GetBooleanStatus(
                c: $crate::fmi2::ffi::fmi2Component,
                s: $crate::fmi2::ffi::fmi2StatusKind,
                value: *mut $crate::fmi2::ffi::fmi2Boolean,
            ) -> $crate::fmi2::ffi::fmi2Status { get_boolean_status }

            forward fmi2GetStringStatus(
                c: $crate::fmi2::ffi::fmi2Component,
                s: $crate::fmi2::ffi::fmi2StatusKind,
                value: *mut $crate::fmi2::ffi::fmi2String,
            ) -> $crate::fmi2::ffi::fmi2Status { get_string_status }
        }
    };
}
