//! Test support: the real plant and controller models behind local newtypes (an FMU crate's
//! model can only be exported from its own crate, so a test binary exports a wrapper that
//! delegates every `Model` method), a recording logger, and small helpers over the exported
//! fmi3 functions.
#![allow(dead_code)]

#[path = "../common/mod.rs"]
pub mod common;

use std::ffi::{CStr, c_char, c_void};
use std::sync::Mutex;

use fmi_runtime::fmi3::ffi::*;

/// Wraps a model type in a newtype that implements `Model` by delegation.
#[macro_export]
macro_rules! delegate_model {
    ($wrapper:ident, $inner:ty) => {
        #[derive(Clone)]
        pub struct $wrapper(pub $inner);

        impl fmi_runtime::Model for $wrapper {
            const INTERFACE: &'static fmi_runtime::model_description::Interface =
                <$inner as fmi_runtime::Model>::INTERFACE;
            fn instantiate(
                context: &fmi_runtime::InstanceContext,
            ) -> Result<Self, fmi_runtime::ModelError> {
                <$inner as fmi_runtime::Model>::instantiate(context).map($wrapper)
            }
            fn get_real(&self, vr: u32) -> f64 {
                self.0.get_real(vr)
            }
            fn get_integer(&self, vr: u32) -> i32 {
                self.0.get_integer(vr)
            }
            fn get_boolean(&self, vr: u32) -> bool {
                self.0.get_boolean(vr)
            }
            fn get_string(&self, vr: u32) -> &str {
                self.0.get_string(vr)
            }
            fn set_real(&mut self, vr: u32, value: f64) -> Result<(), fmi_runtime::ModelError> {
                self.0.set_real(vr, value)
            }
            fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), fmi_runtime::ModelError> {
                self.0.set_integer(vr, value)
            }
            fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), fmi_runtime::ModelError> {
                self.0.set_boolean(vr, value)
            }
            fn set_string(&mut self, vr: u32, value: &str) -> Result<(), fmi_runtime::ModelError> {
                self.0.set_string(vr, value)
            }
            fn values_set(&mut self) -> Result<(), fmi_runtime::ModelError> {
                self.0.values_set()
            }
            fn enter_initialization(
                &mut self,
                experiment: &fmi_runtime::Experiment,
                log: &mut dyn fmi_runtime::Log,
            ) -> Result<(), fmi_runtime::ModelError> {
                self.0.enter_initialization(experiment, log)
            }
            fn exit_initialization(
                &mut self,
                log: &mut dyn fmi_runtime::Log,
            ) -> Result<(), fmi_runtime::ModelError> {
                self.0.exit_initialization(log)
            }
            fn do_step(
                &mut self,
                t: f64,
                h: f64,
                log: &mut dyn fmi_runtime::Log,
            ) -> Result<(), fmi_runtime::ModelError> {
                self.0.do_step(t, h, log)
            }
            fn serialize(&self, out: &mut Vec<u8>) {
                self.0.serialize(out)
            }
            fn deserialize(bytes: &[u8]) -> Result<Self, fmi_runtime::ModelError> {
                <$inner as fmi_runtime::Model>::deserialize(bytes).map($wrapper)
            }
            fn validate_state(&self) -> Result<(), fmi_runtime::ModelError> {
                self.0.validate_state()
            }
            const MODEL_EXCHANGE: Option<&'static fmi_runtime::model_description::ModelExchange> =
                <$inner as fmi_runtime::Model>::MODEL_EXCHANGE;
            fn continuous_states(&self, x: &mut [f64]) {
                self.0.continuous_states(x)
            }
            fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), fmi_runtime::ModelError> {
                self.0.set_continuous_states(x)
            }
            fn set_time(&mut self, t: f64) {
                self.0.set_time(t)
            }
            fn derivatives(&self, dx: &mut [f64]) -> Result<(), fmi_runtime::ModelError> {
                self.0.derivatives(dx)
            }
            fn event_indicators(&self, z: &mut [f64]) -> Result<(), fmi_runtime::ModelError> {
                self.0.event_indicators(z)
            }
            fn nominals(&self, nominals: &mut [f64]) {
                self.0.nominals(nominals)
            }
            fn update_discrete_states(
                &mut self,
                t: f64,
                log: &mut dyn fmi_runtime::Log,
            ) -> fmi_runtime::EventUpdate {
                self.0.update_discrete_states(t, log)
            }
            fn completed_integrator_step(&mut self) -> Option<String> {
                self.0.completed_integrator_step()
            }
            fn directional_derivative(
                &self,
                unknowns: &[u32],
                knowns: &[u32],
                seed: &[f64],
                sensitivity: &mut [f64],
            ) -> Result<(), fmi_runtime::ModelError> {
                self.0.directional_derivative(unknowns, knowns, seed, sensitivity)
            }
            fn adjoint_derivative(
                &self,
                unknowns: &[u32],
                knowns: &[u32],
                seed: &[f64],
                sensitivity: &mut [f64],
            ) -> Result<(), fmi_runtime::ModelError> {
                self.0.adjoint_derivative(unknowns, knowns, seed, sensitivity)
            }
        }
    };
}

/// What the master's logger received: (status, category, message).
pub type Messages = Mutex<Vec<(fmi3Status, String, String)>>;

/// The logger: `instanceEnvironment` points to the instance's own [`Messages`].
pub unsafe extern "C" fn record(
    environment: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: the tests pass a `Messages` that outlives the instance as the environment, and
    // the FMU passes two NUL-terminated strings.
    let (log, category, message) = unsafe {
        (
            &*environment.cast::<Messages>(),
            CStr::from_ptr(category).to_string_lossy().into_owned(),
            CStr::from_ptr(message).to_string_lossy().into_owned(),
        )
    };
    log.lock().unwrap().push((status, category, message));
}

/// The messages logged so far, emptied.
pub fn take(log: &Messages) -> Vec<(fmi3Status, String, String)> {
    std::mem::take(&mut *log.lock().unwrap())
}

/// The last message with status fmi3Error, if any.
pub fn last_error(log: &Messages) -> Option<String> {
    log.lock().unwrap().iter().rev().find(|m| m.0 == fmi3Error).map(|m| m.2.clone())
}

pub fn env(log: &Messages) -> *mut c_void {
    std::ptr::from_ref(log).cast_mut().cast()
}

pub fn c(s: &str) -> std::ffi::CString {
    std::ffi::CString::new(s).unwrap()
}

pub fn ptr(s: &std::ffi::CString) -> *const c_char {
    s.as_ptr()
}

/// The out-arguments of fmi3DoStep.
#[derive(Debug, Default, Clone, Copy, PartialEq)]
pub struct Step {
    pub event: bool,
    pub terminate: bool,
    pub early: bool,
    pub last: f64,
}
