//! One FMU instance as the master sees it: the `fmi` crate's FMI 2.0 importer plus a
//! name → value-reference map read from the FMU's own modelDescription.xml.

use std::collections::HashMap;
use std::path::Path;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::schema::fmi2::{Causality, ScalarVariableElement};
use fmi::traits::FmiImport;

/// Base type of a variable, as the master needs it to pick a setter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

#[derive(Debug, thiserror::Error)]
pub enum SlaveError {
    #[error("cannot load FMU {path}: {source}")]
    Load { path: String, source: fmi::Error },
    #[error("{instance}: {call} failed: {source}{}", said.as_ref().map(|m| format!(": {m}")).unwrap_or_default())]
    Call {
        instance: String,
        call: &'static str,
        source: fmi::fmi2::Fmi2Error,
        /// What the FMU logged for the failed call (see [`crate::fmu_log`]), if anything.
        said: Option<String>,
    },
    #[error("{instance}: no variable named {name:?} in the FMU")]
    UnknownVariable { instance: String, name: String },
    #[error("{instance}: variable {name:?} is {kind:?}, the scenario gives {value}")]
    BadValue { instance: String, name: String, kind: Kind, value: String },
}

/// A loaded FMU archive; instances borrow nothing from it but its unpacked folder, so it
/// must outlive them.
pub struct Fmu {
    import: Fmi2Import,
    variables: HashMap<String, (Kind, u32)>,
}

impl Fmu {
    pub fn load(path: &Path) -> Result<Fmu, SlaveError> {
        let import: Fmi2Import = fmi::import::from_path(path)
            .map_err(|source| SlaveError::Load { path: path.display().to_string(), source })?;
        let variables = import
            .model_description()
            .model_variables
            .variables
            .iter()
            .map(|v| {
                let kind = match v.elem {
                    ScalarVariableElement::Real(_) => Kind::Real,
                    ScalarVariableElement::Integer(_) | ScalarVariableElement::Enumeration => {
                        Kind::Integer
                    }
                    ScalarVariableElement::Boolean(_) => Kind::Boolean,
                    ScalarVariableElement::String => Kind::String,
                };
                (v.name.clone(), (kind, v.value_reference))
            })
            .collect();
        Ok(Fmu { import, variables })
    }

    /// Names of the Real outputs, in modelDescription order.
    pub fn real_outputs(&self) -> Vec<String> {
        self.import
            .model_description()
            .model_variables
            .variables
            .iter()
            .filter(|v| {
                v.causality == Causality::Output && matches!(v.elem, ScalarVariableElement::Real(_))
            })
            .map(|v| v.name.clone())
            .collect()
    }

    pub fn instantiate(&self, name: &str) -> Result<Slave<'_>, SlaveError> {
        let instance = self
            .import
            .instantiate_cs(name, false, false)
            .map_err(|source| SlaveError::Load { path: name.to_string(), source })?;
        Ok(Slave { fmu: self, name: name.to_string(), instance })
    }
}

/// One instance of an FMU.
pub struct Slave<'f> {
    fmu: &'f Fmu,
    pub name: String,
    instance: InstanceCS,
}

impl Slave<'_> {
    fn call(
        &self,
        call: &'static str,
        r: Result<fmi::fmi2::Fmi2Res, fmi::fmi2::Fmi2Error>,
    ) -> Result<(), SlaveError> {
        r.map(|_| ()).map_err(|source| SlaveError::Call {
            instance: self.name.clone(),
            call,
            source,
            said: crate::fmu_log::take_last(&self.name),
        })
    }

    /// Value references of Real variables, by name (for the hot loop).
    pub fn real_vrs(&self, names: &[String]) -> Result<Vec<u32>, SlaveError> {
        names
            .iter()
            .map(|n| match self.fmu.variables.get(n) {
                Some((Kind::Real, vr)) => Ok(*vr),
                _ => Err(SlaveError::UnknownVariable {
                    instance: self.name.clone(),
                    name: n.clone(),
                }),
            })
            .collect()
    }

    /// Set a start value from a scenario file.
    pub fn set_start(&mut self, name: &str, value: &toml::Value) -> Result<(), SlaveError> {
        let (kind, vr) = *self.fmu.variables.get(name).ok_or_else(|| {
            SlaveError::UnknownVariable { instance: self.name.clone(), name: name.to_string() }
        })?;
        let bad = || SlaveError::BadValue {
            instance: self.name.clone(),
            name: name.to_string(),
            kind,
            value: value.to_string(),
        };
        let r = match (kind, value) {
            (Kind::Real, toml::Value::Float(x)) => self.instance.set_real(&[vr], &[*x]),
            (Kind::Real, toml::Value::Integer(x)) => self.instance.set_real(&[vr], &[*x as f64]),
            (Kind::Integer, toml::Value::Integer(x)) => {
                let x = i32::try_from(*x).map_err(|_| bad())?;
                self.instance.set_integer(&[vr], &[x])
            }
            (Kind::Boolean, toml::Value::Boolean(b)) => {
                self.instance.set_boolean(&[vr], &[*b as i32])
            }
            (Kind::String, toml::Value::String(s)) => {
                let c = std::ffi::CString::new(s.as_str()).map_err(|_| bad())?;
                return self.instance.set_string(&[vr], &[c]).map_err(|source| SlaveError::Call {
                    instance: self.name.clone(),
                    call: "fmi2SetString",
                    source,
                    said: crate::fmu_log::take_last(&self.name),
                });
            }
            _ => return Err(bad()),
        };
        self.call("fmi2SetReal/Integer/Boolean", r)
    }

    pub fn setup(&mut self, stop_time: f64) -> Result<(), SlaveError> {
        let r = self.instance.setup_experiment(None, 0.0, Some(stop_time));
        self.call("fmi2SetupExperiment", r)
    }

    pub fn enter_initialization(&mut self) -> Result<(), SlaveError> {
        let r = self.instance.enter_initialization_mode();
        self.call("fmi2EnterInitializationMode", r)
    }

    pub fn exit_initialization(&mut self) -> Result<(), SlaveError> {
        let r = self.instance.exit_initialization_mode();
        self.call("fmi2ExitInitializationMode", r)
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), SlaveError> {
        let r = self.instance.get_real(vrs, values);
        self.call("fmi2GetReal", r)
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), SlaveError> {
        let r = self.instance.set_real(vrs, values);
        self.call("fmi2SetReal", r)
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64) -> Result<(), SlaveError> {
        let r = self.instance.do_step(t, h, true);
        self.call("fmi2DoStep", r)
    }

    pub fn terminate(&mut self) -> Result<(), SlaveError> {
        let r = self.instance.terminate();
        self.call("fmi2Terminate", r)
    }
}
