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
//! `fmi2Component` is a leaked `Box` of one instance, which owns everything of that
//! instance.

// What a model author uses: the `Model` trait and its types, the state codec, the variable
// table's types, the export macro, and the C types (a test master needs them too).
pub mod ffi;
pub use fmi_runtime::model::*;
pub use fmi_runtime::{codec, model_description};

// What the export macro needs, at paths it can name; not an API.
#[doc(hidden)]
pub mod abi;
#[doc(hidden)]
pub use fmi_runtime::{index, vr_index};

// The FMI 2.0 state machine and blob format: public only for the crate's C-ABI tests,
// which build and take apart serialized states.
#[doc(hidden)]
pub mod blob;
#[doc(hidden)]
pub mod state;

mod instance;
mod log;
/// Exports the FMI 2.0 Co-Simulation C API for a model type: invoke it once, at the crate
/// root of the FMU's `cdylib`, as `fmi2_slave::export_fmi2!(MyModel);`.
///
/// It implements [`index::Indexed`] for the model (the compile-time value-reference index of
/// `Model::INTERFACE`) and defines the 34 functions `fmi2GetTypesPlatform` …
/// `fmi2GetStringStatus` as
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
///     default_experiment: DefaultExperiment {
///         start_time: 0.0,
///         stop_time: None,
///         tolerance: None,
///         step_size: 0.1,
///     },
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

        /// `fmi2GetTypesPlatform`: the generic implementation in `fmi2_slave::abi`.
        ///
        /// # Safety
        /// The FMI 2.0 calling contract.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetTypesPlatform() -> *const ::core::ffi::c_char {
            $crate::abi::get_types_platform()
        }

        /// `fmi2GetVersion`: the generic implementation in `fmi2_slave::abi`.
        ///
        /// # Safety
        /// The FMI 2.0 calling contract.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn fmi2GetVersion() -> *const ::core::ffi::c_char {
            $crate::abi::get_version()
        }

        $crate::__export_fmi2_function! {
            $model, fmi2SetDebugLogging => set_debug_logging(
                c: $crate::ffi::fmi2Component,
                loggingOn: $crate::ffi::fmi2Boolean,
                nCategories: usize,
                categories: *const $crate::ffi::fmi2String,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2Instantiate => instantiate(
                instanceName: $crate::ffi::fmi2String,
                fmuType: $crate::ffi::fmi2Type,
                fmuGUID: $crate::ffi::fmi2String,
                fmuResourceLocation: $crate::ffi::fmi2String,
                functions: *const $crate::ffi::fmi2CallbackFunctions,
                visible: $crate::ffi::fmi2Boolean,
                loggingOn: $crate::ffi::fmi2Boolean,
            ) -> $crate::ffi::fmi2Component
        }

        $crate::__export_fmi2_function! {
            $model, fmi2FreeInstance => free_instance(
                c: $crate::ffi::fmi2Component,
            ) -> ()
        }

        $crate::__export_fmi2_function! {
            $model, fmi2SetupExperiment => setup_experiment(
                c: $crate::ffi::fmi2Component,
                toleranceDefined: $crate::ffi::fmi2Boolean,
                tolerance: $crate::ffi::fmi2Real,
                startTime: $crate::ffi::fmi2Real,
                stopTimeDefined: $crate::ffi::fmi2Boolean,
                stopTime: $crate::ffi::fmi2Real,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2EnterInitializationMode => enter_initialization_mode(
                c: $crate::ffi::fmi2Component,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2ExitInitializationMode => exit_initialization_mode(
                c: $crate::ffi::fmi2Component,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2Terminate => terminate(
                c: $crate::ffi::fmi2Component,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2Reset => reset(
                c: $crate::ffi::fmi2Component,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2GetReal => get_real(
                c: $crate::ffi::fmi2Component,
                vr: *const $crate::ffi::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::ffi::fmi2Real,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2GetInteger => get_integer(
                c: $crate::ffi::fmi2Component,
                vr: *const $crate::ffi::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::ffi::fmi2Integer,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2GetBoolean => get_boolean(
                c: $crate::ffi::fmi2Component,
                vr: *const $crate::ffi::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::ffi::fmi2Boolean,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2GetString => get_string(
                c: $crate::ffi::fmi2Component,
                vr: *const $crate::ffi::fmi2ValueReference,
                nvr: usize,
                value: *mut $crate::ffi::fmi2String,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2SetReal => set_real(
                c: $crate::ffi::fmi2Component,
                vr: *const $crate::ffi::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::ffi::fmi2Real,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2SetInteger => set_integer(
                c: $crate::ffi::fmi2Component,
                vr: *const $crate::ffi::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::ffi::fmi2Integer,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2SetBoolean => set_boolean(
                c: $crate::ffi::fmi2Component,
                vr: *const $crate::ffi::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::ffi::fmi2Boolean,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2SetString => set_string(
                c: $crate::ffi::fmi2Component,
                vr: *const $crate::ffi::fmi2ValueReference,
                nvr: usize,
                value: *const $crate::ffi::fmi2String,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2GetFMUstate => get_fmu_state(
                c: $crate::ffi::fmi2Component,
                FMUstate: *mut $crate::ffi::fmi2FMUstate,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2SetFMUstate => set_fmu_state(
                c: $crate::ffi::fmi2Component,
                FMUstate: $crate::ffi::fmi2FMUstate,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2FreeFMUstate => free_fmu_state(
                c: $crate::ffi::fmi2Component,
                FMUstate: *mut $crate::ffi::fmi2FMUstate,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2SerializedFMUstateSize => serialized_fmu_state_size(
                c: $crate::ffi::fmi2Component,
                FMUstate: $crate::ffi::fmi2FMUstate,
                size: *mut usize,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2SerializeFMUstate => serialize_fmu_state(
                c: $crate::ffi::fmi2Component,
                FMUstate: $crate::ffi::fmi2FMUstate,
                serializedState: *mut $crate::ffi::fmi2Byte,
                size: usize,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2DeSerializeFMUstate => deserialize_fmu_state(
                c: $crate::ffi::fmi2Component,
                serializedState: *const $crate::ffi::fmi2Byte,
                size: usize,
                FMUstate: *mut $crate::ffi::fmi2FMUstate,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2GetDirectionalDerivative => get_directional_derivative(
                c: $crate::ffi::fmi2Component,
                vUnknown_ref: *const $crate::ffi::fmi2ValueReference,
                nUnknown: usize,
                vKnown_ref: *const $crate::ffi::fmi2ValueReference,
                nKnown: usize,
                dvKnown: *const $crate::ffi::fmi2Real,
                dvUnknown: *mut $crate::ffi::fmi2Real,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2SetRealInputDerivatives => set_real_input_derivatives(
                c: $crate::ffi::fmi2Component,
                vr: *const $crate::ffi::fmi2ValueReference,
                nvr: usize,
                order: *const $crate::ffi::fmi2Integer,
                value: *const $crate::ffi::fmi2Real,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2GetRealOutputDerivatives => get_real_output_derivatives(
                c: $crate::ffi::fmi2Component,
                vr: *const $crate::ffi::fmi2ValueReference,
                nvr: usize,
                order: *const $crate::ffi::fmi2Integer,
                value: *mut $crate::ffi::fmi2Real,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2DoStep => do_step(
                c: $crate::ffi::fmi2Component,
                currentCommunicationPoint: $crate::ffi::fmi2Real,
                communicationStepSize: $crate::ffi::fmi2Real,
                noSetFMUStatePriorToCurrentPoint: $crate::ffi::fmi2Boolean,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2CancelStep => cancel_step(
                c: $crate::ffi::fmi2Component,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2GetStatus => get_status(
                c: $crate::ffi::fmi2Component,
                s: $crate::ffi::fmi2StatusKind,
                value: *mut $crate::ffi::fmi2Status,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2GetRealStatus => get_real_status(
                c: $crate::ffi::fmi2Component,
                s: $crate::ffi::fmi2StatusKind,
                value: *mut $crate::ffi::fmi2Real,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2GetIntegerStatus => get_integer_status(
                c: $crate::ffi::fmi2Component,
                s: $crate::ffi::fmi2StatusKind,
                value: *mut $crate::ffi::fmi2Integer,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2GetBooleanStatus => get_boolean_status(
                c: $crate::ffi::fmi2Component,
                s: $crate::ffi::fmi2StatusKind,
                value: *mut $crate::ffi::fmi2Boolean,
            ) -> $crate::ffi::fmi2Status
        }

        $crate::__export_fmi2_function! {
            $model, fmi2GetStringStatus => get_string_status(
                c: $crate::ffi::fmi2Component,
                s: $crate::ffi::fmi2StatusKind,
                value: *mut $crate::ffi::fmi2String,
            ) -> $crate::ffi::fmi2Status
        }
    };
}

/// One exported fmi2 function of [`export_fmi2!`]: `name => generic(arguments) -> return`
/// forwards its arguments unchanged to `fmi2_slave::abi::generic::<Model>`.
#[doc(hidden)]
#[macro_export]
macro_rules! __export_fmi2_function {
    ($model:ty, $name:ident => $generic:ident($($arg:ident: $ty:ty,)*) -> $ret:ty) => {
        #[doc = concat!(
            "`", stringify!($name), "`: the generic implementation in `fmi2_slave::abi`."
        )]
        ///
        /// # Safety
        /// The FMI 2.0 calling contract.
        #[unsafe(no_mangle)]
        #[allow(non_snake_case)]
        pub unsafe extern "C" fn $name($($arg: $ty),*) -> $ret {
            // SAFETY: the arguments are forwarded unchanged; the caller (the FMI master)
            // upholds the contract the generic function documents.
            unsafe { $crate::abi::$generic::<$model>($($arg),*) }
        }
    };
}
