//! One co-simulation participant as the benchmark loops see it, two ways:
//!
//! - [`NativeSlave`]: an `fmi2_slave::Model` (the plant's `PlantModel`, the controller's
//!   `ControllerModel`) called directly, in this process, with no C ABI, no runtime checks
//!   and no logging — the same numerics as the FMU, because it is the same code the FMU's
//!   `fmi2DoStep` ends up in;
//! - [`FmiSlave`]: an instance of a packaged `.fmu` loaded with the `fmi` crate (the
//!   importer `cft-cosim` uses), called through the fmi2 C functions of the shared library,
//!   with fmi2Instantiate's `loggingOn` chosen by the caller.
//!
//! Both resolve variable names with the FMU crate's own `INTERFACE` table (the table the
//! modelDescription.xml is written from), so both loops make the same calls with the same
//! value references.

use std::collections::HashMap;
use std::path::Path;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::traits::FmiImport;
use fmi2_slave::{Experiment, InstanceContext, Model, NoLog};
use model_description::{BaseType, Causality, Interface};

/// Why a participant call failed.
#[derive(Debug, thiserror::Error)]
pub enum SlaveError {
    #[error("{instance}: {call}: {message}")]
    Model { instance: String, call: &'static str, message: String },
    #[error("{instance}: {call} returned {status:?}")]
    Fmi { instance: String, call: &'static str, status: fmi::fmi2::Fmi2Error },
    #[error("cannot load FMU {path}: {message}")]
    Load { path: String, message: String },
    #[error("{instance}: no variable named {name:?}")]
    UnknownVariable { instance: String, name: String },
    #[error("{instance}: variable {name:?} is {kind:?}, the setup gives {value}")]
    BadValue { instance: String, name: String, kind: BaseType, value: String },
}

/// Name → (base type, value reference) of every scalar element of an interface.
pub fn variable_map(interface: &Interface) -> HashMap<String, (BaseType, u32)> {
    interface
        .scalars()
        .map(|(var, element, vr)| (var.element_name(element), (var.ty, vr)))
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

/// The calls the co-simulation loop makes on one participant.
pub trait Participant {
    fn name(&self) -> &str;
    fn interface(&self) -> &'static Interface;
    fn set_start(&mut self, name: &str, value: &toml::Value) -> Result<(), SlaveError>;
    fn setup(&mut self, stop_time: f64) -> Result<(), SlaveError>;
    fn enter_initialization(&mut self) -> Result<(), SlaveError>;
    fn exit_initialization(&mut self) -> Result<(), SlaveError>;
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), SlaveError>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), SlaveError>;
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), SlaveError>;
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), SlaveError>;

    /// Value references of Real variables, by name.
    fn real_vrs(&self, names: &[String]) -> Result<Vec<u32>, SlaveError> {
        let map = variable_map(self.interface());
        names
            .iter()
            .map(|n| match map.get(n) {
                Some((BaseType::Real, vr)) => Ok(*vr),
                _ => Err(SlaveError::UnknownVariable {
                    instance: self.name().to_string(),
                    name: n.clone(),
                }),
            })
            .collect()
    }

    /// The value reference of an Integer variable.
    fn integer_vr(&self, name: &str) -> Result<u32, SlaveError> {
        match variable_map(self.interface()).get(name) {
            Some((BaseType::Integer, vr)) => Ok(*vr),
            _ => Err(SlaveError::UnknownVariable {
                instance: self.name().to_string(),
                name: name.to_string(),
            }),
        }
    }
}

/// A start value from a scenario table as (base type, value reference, number).
fn start_value(
    instance: &str,
    map: &HashMap<String, (BaseType, u32)>,
    name: &str,
    value: &toml::Value,
) -> Result<(BaseType, u32, f64), SlaveError> {
    let (kind, vr) = *map.get(name).ok_or_else(|| SlaveError::UnknownVariable {
        instance: instance.to_string(),
        name: name.to_string(),
    })?;
    let bad = || SlaveError::BadValue {
        instance: instance.to_string(),
        name: name.to_string(),
        kind,
        value: value.to_string(),
    };
    let x = match (kind, value) {
        (BaseType::Real, toml::Value::Float(x)) => *x,
        (BaseType::Real | BaseType::Integer, toml::Value::Integer(x)) => *x as f64,
        (BaseType::Boolean, toml::Value::Boolean(b)) => f64::from(u8::from(*b)),
        _ => return Err(bad()),
    };
    if kind == BaseType::Integer && i32::try_from(x as i64).is_err() {
        return Err(bad());
    }
    Ok((kind, vr, x))
}

/// An `fmi2_slave::Model` driven directly (see the module documentation).
pub struct NativeSlave<M: Model> {
    name: String,
    model: M,
    map: HashMap<String, (BaseType, u32)>,
    stop_time: Option<f64>,
}

impl<M: Model> NativeSlave<M> {
    pub fn instantiate(name: &str) -> Result<Self, SlaveError> {
        let context = InstanceContext { instance_name: name.to_string(), resource_dir: None };
        let model = M::instantiate(&context).map_err(|e| SlaveError::Model {
            instance: name.to_string(),
            call: "instantiate",
            message: e.to_string(),
        })?;
        Ok(NativeSlave {
            name: name.to_string(),
            model,
            map: variable_map(M::INTERFACE),
            stop_time: None,
        })
    }

    pub fn model(&self) -> &M {
        &self.model
    }

    fn failed(&self, call: &'static str, e: fmi2_slave::ModelError) -> SlaveError {
        SlaveError::Model { instance: self.name.clone(), call, message: e.to_string() }
    }
}

impl<M: Model> Participant for NativeSlave<M> {
    fn name(&self) -> &str {
        &self.name
    }

    fn interface(&self) -> &'static Interface {
        M::INTERFACE
    }

    fn set_start(&mut self, name: &str, value: &toml::Value) -> Result<(), SlaveError> {
        let (kind, vr, x) = start_value(&self.name, &self.map, name, value)?;
        let r = match kind {
            BaseType::Real => self.model.set_real(vr, x),
            BaseType::Integer => self.model.set_integer(vr, x as i32),
            BaseType::Boolean => self.model.set_boolean(vr, x != 0.0),
            BaseType::String => unreachable!("start_value refuses String variables"),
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
}

/// A loaded `.fmu` archive (unpacked by the `fmi` crate) and the interface table it was
/// packaged from.
pub struct FmuFile {
    import: Fmi2Import,
    interface: &'static Interface,
}

impl FmuFile {
    /// Loads `path`; `interface` is the FMU crate's `INTERFACE` (checked against the
    /// archive's model identifier).
    pub fn load(path: &Path, interface: &'static Interface) -> Result<FmuFile, SlaveError> {
        let load_error =
            |message: String| SlaveError::Load { path: path.display().to_string(), message };
        let import: Fmi2Import =
            fmi::import::from_path(path).map_err(|e| load_error(e.to_string()))?;
        let identifier = import
            .model_description()
            .co_simulation
            .as_ref()
            .map(|cs| cs.model_identifier.clone())
            .unwrap_or_default();
        if identifier != interface.model_identifier {
            return Err(load_error(format!(
                "model identifier {identifier:?}, expected {:?}",
                interface.model_identifier
            )));
        }
        Ok(FmuFile { import, interface })
    }

    /// A new instance; `logging_on` is fmi2Instantiate's `loggingOn`.
    pub fn instantiate(&self, name: &str, logging_on: bool) -> Result<FmiSlave<'_>, SlaveError> {
        let instance = self
            .import
            .instantiate_cs(name, false, logging_on)
            .map_err(|e| SlaveError::Load { path: name.to_string(), message: e.to_string() })?;
        Ok(FmiSlave {
            file: self,
            name: name.to_string(),
            instance,
            map: variable_map(self.interface),
        })
    }
}

/// One instance of a packaged FMU, called through the fmi2 C ABI.
pub struct FmiSlave<'f> {
    file: &'f FmuFile,
    name: String,
    instance: InstanceCS,
    map: HashMap<String, (BaseType, u32)>,
}

impl FmiSlave<'_> {
    #[inline]
    fn check(
        &self,
        call: &'static str,
        r: Result<fmi::fmi2::Fmi2Res, fmi::fmi2::Fmi2Error>,
    ) -> Result<(), SlaveError> {
        r.map(|_| ()).map_err(|status| SlaveError::Fmi {
            instance: self.name.clone(),
            call,
            status,
        })
    }
}

impl Participant for FmiSlave<'_> {
    fn name(&self) -> &str {
        &self.name
    }

    fn interface(&self) -> &'static Interface {
        self.file.interface
    }

    fn set_start(&mut self, name: &str, value: &toml::Value) -> Result<(), SlaveError> {
        let (kind, vr, x) = start_value(&self.name, &self.map, name, value)?;
        let r = match kind {
            BaseType::Real => self.instance.set_real(&[vr], &[x]),
            BaseType::Integer => self.instance.set_integer(&[vr], &[x as i32]),
            BaseType::Boolean => self.instance.set_boolean(&[vr], &[x as i32]),
            BaseType::String => unreachable!("start_value refuses String variables"),
        };
        self.check("fmi2Set*", r)
    }

    fn setup(&mut self, stop_time: f64) -> Result<(), SlaveError> {
        let r = self.instance.setup_experiment(None, 0.0, Some(stop_time));
        self.check("fmi2SetupExperiment", r)
    }

    fn enter_initialization(&mut self) -> Result<(), SlaveError> {
        let r = self.instance.enter_initialization_mode();
        self.check("fmi2EnterInitializationMode", r)
    }

    fn exit_initialization(&mut self) -> Result<(), SlaveError> {
        let r = self.instance.exit_initialization_mode();
        self.check("fmi2ExitInitializationMode", r)
    }

    #[inline]
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), SlaveError> {
        let r = self.instance.get_real(vrs, values);
        self.check("fmi2GetReal", r)
    }

    #[inline]
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), SlaveError> {
        let r = self.instance.set_real(vrs, values);
        self.check("fmi2SetReal", r)
    }

    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), SlaveError> {
        let r = self.instance.get_integer(vrs, values);
        self.check("fmi2GetInteger", r)
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), SlaveError> {
        let r = self.instance.do_step(t, h, true);
        self.check("fmi2DoStep", r)
    }
}
