//! The native participant: an `fmi_runtime::Model` (the plant's `PlantModel`, the
//! controller's `ControllerModel`) called directly, in this process, with no C ABI, no
//! runtime checks and no logging — the same numerics as the FMU, because it is the code the
//! FMU's `fmi2DoStep` ends up in. It implements `cft_cosim`'s participant traits, so the
//! master's own loop drives it.
//!
//! Variable names resolve through the FMU crate's `INTERFACE` table (the table the
//! modelDescription.xml is written from), so both loops make the same calls with the same
//! value references.

use std::collections::HashMap;
use std::marker::PhantomData;

use cft_cosim::participant::{Component, Kind, Participant, SlaveError, StartValue};
use fmi_runtime::{Experiment, InstanceContext, Model, NoLog};
use model_description::{BaseType, Causality, Interface};

fn kind(ty: BaseType) -> Kind {
    match ty {
        BaseType::Real => Kind::Real,
        BaseType::Integer => Kind::Integer,
        BaseType::Boolean => Kind::Boolean,
        BaseType::String => Kind::String,
    }
}

/// Name → (kind, value reference) of every scalar element of an interface.
pub fn variable_map(interface: &Interface) -> HashMap<String, (Kind, u32)> {
    interface
        .scalars()
        .map(|(var, element, vr)| (var.element_name(element), (kind(var.ty), vr)))
        .collect()
}

/// Names of the Real outputs of an interface, element by element in table order (the
/// columns `cft-cosim` records).
pub fn real_outputs(interface: &Interface) -> Vec<String> {
    interface
        .scalars()
        .filter(|(var, _, _)| var.ty == BaseType::Real && var.causality == Causality::Output)
        .map(|(var, element, _)| var.element_name(element))
        .collect()
}

/// Makes native instances of the model `M`.
pub struct Native<M: Model> {
    map: HashMap<String, (Kind, u32)>,
    model: PhantomData<M>,
}

impl<M: Model> Native<M> {
    pub fn new() -> Native<M> {
        Native { map: variable_map(M::INTERFACE), model: PhantomData }
    }
}

impl<M: Model> Default for Native<M> {
    fn default() -> Self {
        Native::new()
    }
}

impl<M: Model> Component for Native<M> {
    type Instance<'a> = NativeSlave<'a, M>;

    fn instantiate(&self, name: &str) -> Result<NativeSlave<'_, M>, SlaveError> {
        let context = InstanceContext { instance_name: name.to_string(), resource_dir: None };
        let model = M::instantiate(&context).map_err(|e| SlaveError::Instantiate {
            instance: name.to_string(),
            message: e.to_string(),
        })?;
        Ok(NativeSlave { name: name.to_string(), model, map: &self.map, stop_time: None })
    }

    fn real_outputs(&self) -> Vec<String> {
        real_outputs(M::INTERFACE)
    }

    fn kind_of(&self, name: &str) -> Option<Kind> {
        self.map.get(name).map(|(k, _)| *k)
    }
}

/// One native instance (see the module documentation).
pub struct NativeSlave<'a, M: Model> {
    name: String,
    model: M,
    map: &'a HashMap<String, (Kind, u32)>,
    stop_time: Option<f64>,
}

impl<M: Model> NativeSlave<'_, M> {
    pub fn model(&self) -> &M {
        &self.model
    }

    fn failed(&self, call: &'static str, e: fmi_runtime::ModelError) -> SlaveError {
        SlaveError::Call {
            instance: self.name.clone(),
            call,
            status: "Error".into(),
            said: Some(e.to_string()),
        }
    }
}

impl<M: Model> Participant for NativeSlave<'_, M> {
    fn name(&self) -> &str {
        &self.name
    }

    fn variable(&self, name: &str) -> Option<(Kind, u32)> {
        self.map.get(name).copied()
    }

    fn set_value(&mut self, vr: u32, value: &StartValue) -> Result<(), SlaveError> {
        let r = match value {
            StartValue::Real(x) => self.model.set_real(vr, *x),
            StartValue::Integer(x) => self.model.set_integer(vr, *x),
            StartValue::Boolean(b) => self.model.set_boolean(vr, *b),
            StartValue::String(s) => self.model.set_string(vr, s),
        };
        r.and_then(|()| self.model.values_set()).map_err(|e| self.failed("set_start", e))
    }

    fn setup(&mut self, stop_time: f64) -> Result<(), SlaveError> {
        self.stop_time = Some(stop_time);
        Ok(())
    }

    fn enter_initialization(&mut self) -> Result<(), SlaveError> {
        let experiment = Experiment { start_time: 0.0, stop_time: self.stop_time, tolerance: None };
        self.model
            .enter_initialization(&experiment, &mut NoLog)
            .map_err(|e| self.failed("enter_initialization", e))
    }

    fn exit_initialization(&mut self) -> Result<(), SlaveError> {
        self.model
            .exit_initialization(&mut NoLog)
            .map_err(|e| self.failed("exit_initialization", e))
    }

    #[inline]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), SlaveError> {
        for (v, &vr) in values.iter_mut().zip(vrs) {
            *v = self.model.get_real(vr);
        }
        Ok(())
    }

    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), SlaveError> {
        for (&vr, &x) in vrs.iter().zip(values) {
            self.model.set_real(vr, x).map_err(|e| self.failed("set_real", e))?;
        }
        self.model.values_set().map_err(|e| self.failed("set_real", e))
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), SlaveError> {
        for (v, &vr) in values.iter_mut().zip(vrs) {
            *v = self.model.get_integer(vr);
        }
        Ok(())
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), SlaveError> {
        self.model.do_step(t, h, &mut NoLog).map_err(|e| self.failed("do_step", e))
    }

    fn terminate(&mut self) -> Result<(), SlaveError> {
        Ok(())
    }
}
