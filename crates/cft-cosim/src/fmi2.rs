//! The FMI 2.0 participant: an instance of a packaged FMU, loaded with the `fmi` crate's
//! importer and called through the fmi2 C functions of its shared library, with a
//! name → value-reference map read from the FMU's own modelDescription.xml.

use std::collections::HashMap;
use std::ffi::CString;
use std::path::Path;

use fmi::fmi2::import::Fmi2Import;
use fmi::fmi2::instance::{CoSimulation, Common, InstanceCS};
use fmi::schema::fmi2::{Causality, ScalarVariableElement};
use fmi::traits::FmiImport;

use crate::participant::{Component, Participant, StartValue};
pub use crate::participant::{Kind, SlaveError};

/// A loaded FMU archive. The `fmi` crate unpacks it into a temporary folder, removed when
/// the `Fmu` is dropped; instances borrow it, so it outlives them.
pub struct Fmu {
    import: Fmi2Import,
    variables: HashMap<String, (Kind, u32)>,
    logging_on: bool,
}

impl Fmu {
    /// Loads (unpacks) `path`. Instances are made with fmi2Instantiate's `loggingOn` false
    /// (the FMUs still deliver discards and errors, see [`crate::fmu_log`]).
    pub fn load(path: &Path) -> Result<Fmu, SlaveError> {
        let import: Fmi2Import = fmi::import::from_path(path).map_err(|source| {
            SlaveError::Load { path: path.display().to_string(), message: source.to_string() }
        })?;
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
        Ok(Fmu { import, variables, logging_on: false })
    }

    /// The same FMU, with fmi2Instantiate's `loggingOn` = `on` for new instances.
    pub fn with_logging(mut self, on: bool) -> Fmu {
        self.logging_on = on;
        self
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
        self.instantiate_with_logging(name, self.logging_on)
    }

    /// A new instance with fmi2Instantiate's `loggingOn` = `logging_on`.
    pub fn instantiate_with_logging(
        &self,
        name: &str,
        logging_on: bool,
    ) -> Result<Slave<'_>, SlaveError> {
        let instance = self.import.instantiate_cs(name, false, logging_on).map_err(|source| {
            SlaveError::Instantiate { instance: name.to_string(), message: source.to_string() }
        })?;
        Ok(Slave { fmu: self, name: name.to_string(), instance })
    }
}

impl Component for Fmu {
    type Instance<'a> = Slave<'a>;

    fn instantiate(&self, name: &str) -> Result<Slave<'_>, SlaveError> {
        Fmu::instantiate(self, name)
    }

    fn real_outputs(&self) -> Vec<String> {
        Fmu::real_outputs(self)
    }

    fn kind_of(&self, name: &str) -> Option<Kind> {
        self.variables.get(name).map(|(k, _)| *k)
    }
}

/// One instance of an FMU.
pub struct Slave<'f> {
    fmu: &'f Fmu,
    pub name: String,
    instance: InstanceCS,
}

impl Slave<'_> {
    #[inline]
    fn check(
        &self,
        call: &'static str,
        r: Result<fmi::fmi2::Fmi2Res, fmi::fmi2::Fmi2Error>,
    ) -> Result<(), SlaveError> {
        r.map(|_| ()).map_err(|source| SlaveError::Call {
            instance: self.name.clone(),
            call,
            status: source.to_string(),
            said: crate::fmu_log::take_last(&self.name),
        })
    }
}

impl Participant for Slave<'_> {
    fn name(&self) -> &str {
        &self.name
    }

    fn variable(&self, name: &str) -> Option<(Kind, u32)> {
        self.fmu.variables.get(name).copied()
    }

    fn set_value(&mut self, vr: u32, value: &StartValue) -> Result<(), SlaveError> {
        match value {
            StartValue::Real(x) => {
                let r = self.instance.set_real(&[vr], &[*x]);
                self.check("fmi2SetReal", r)
            }
            StartValue::Integer(x) => {
                let r = self.instance.set_integer(&[vr], &[*x]);
                self.check("fmi2SetInteger", r)
            }
            StartValue::Boolean(b) => {
                let r = self.instance.set_boolean(&[vr], &[i32::from(*b)]);
                self.check("fmi2SetBoolean", r)
            }
            StartValue::String(s) => {
                // StartValue::convert refuses strings with NUL.
                let c = CString::new(s.as_str()).unwrap_or_default();
                let r = self.instance.set_string(&[vr], &[c]).map(|()| fmi::fmi2::Fmi2Res::OK);
                self.check("fmi2SetString", r)
            }
        }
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

    fn terminate(&mut self) -> Result<(), SlaveError> {
        let r = self.instance.terminate();
        self.check("fmi2Terminate", r)
    }
}
