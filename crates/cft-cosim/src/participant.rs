//! A co-simulation participant: one plant or controller instance, as the master's loop
//! ([`crate::run`]) calls it.
//!
//! The loop is generic over two traits: [`Component`] makes instances (a loaded FMU, or a
//! model type linked into the process) and [`Participant`] is one instance. The FMI 2.0 and
//! FMI 3.0 implementations are [`crate::fmi2`] and [`crate::fmi3`] (the packaged FMUs through
//! [`crate::loaded`]), both over what [`crate::fmi`] writes once for every version; `cft-perf`
//! adds a native one (the models called directly). Another FMI version or interface type is
//! one more small module over [`crate::fmi`], not another loop.

/// Base type of a variable, as the master needs it to pick a setter.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    Real,
    Integer,
    Boolean,
    String,
}

/// Why a participant could not be loaded, instantiated or called.
#[derive(Debug, thiserror::Error)]
pub enum SlaveError {
    #[error("cannot load FMU {path}: {message}")]
    Load { path: String, message: String },
    #[error("{instance}: cannot instantiate: {message}")]
    Instantiate { instance: String, message: String },
    #[error("{instance}: {call} failed: {status}{}", said.as_ref().map(|m| format!(": {m}")).unwrap_or_default())]
    Call {
        instance: String,
        call: &'static str,
        /// The status the call returned (e.g. "Discard", "Error").
        status: String,
        /// What the instance said about the failed call (its log message), if anything.
        said: Option<String>,
    },
    #[error("{instance}: no variable named {name:?} in the FMU")]
    UnknownVariable { instance: String, name: String },
    #[error("{instance}: variable {name:?} is {kind:?}, the scenario gives {value}")]
    BadValue { instance: String, name: String, kind: Kind, value: String },
}

/// A scenario start value converted for a variable of kind `kind` by [`StartValue::convert`],
/// which returns `None` if the TOML value does not fit (the caller names the variable).
#[derive(Clone, Debug, PartialEq)]
pub enum StartValue {
    Real(f64),
    Integer(i32),
    Boolean(bool),
    String(String),
}

impl StartValue {
    /// The value `value` of a scenario table for a variable of `kind`, or None if it does
    /// not fit (a string for a Real, an integer outside i32, a NUL in a string, …).
    pub fn convert(kind: Kind, value: &toml::Value) -> Option<StartValue> {
        match (kind, value) {
            (Kind::Real, toml::Value::Float(x)) => Some(StartValue::Real(*x)),
            (Kind::Real, toml::Value::Integer(x)) => Some(StartValue::Real(*x as f64)),
            (Kind::Integer, toml::Value::Integer(x)) => {
                i32::try_from(*x).ok().map(StartValue::Integer)
            }
            (Kind::Boolean, toml::Value::Boolean(b)) => Some(StartValue::Boolean(*b)),
            (Kind::String, toml::Value::String(s)) if !s.contains('\0') => {
                Some(StartValue::String(s.clone()))
            }
            _ => None,
        }
    }
}

/// The calls the co-simulation loop makes on one instance.
pub trait Participant {
    /// The instance name ("plant3", "controller3").
    fn name(&self) -> &str;
    /// Kind and value reference of a variable, by name.
    fn variable(&self, name: &str) -> Option<(Kind, u32)>;
    /// Sets one start value (before initialization).
    fn set_value(&mut self, vr: u32, value: &StartValue) -> Result<(), SlaveError>;
    /// The experiment: start time 0, `stop_time`.
    fn setup(&mut self, stop_time: f64) -> Result<(), SlaveError>;
    fn enter_initialization(&mut self) -> Result<(), SlaveError>;
    fn exit_initialization(&mut self) -> Result<(), SlaveError>;
    fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> Result<(), SlaveError>;
    fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> Result<(), SlaveError>;
    fn get_integer(&mut self, vrs: &[u32], values: &mut [i32]) -> Result<(), SlaveError>;
    /// One communication step from `t` to `t + h`.
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), SlaveError>;
    fn terminate(&mut self) -> Result<(), SlaveError>;

    /// Sets a start value from a scenario table, checked against the variable's kind.
    fn set_start(&mut self, name: &str, value: &toml::Value) -> Result<(), SlaveError> {
        let (kind, vr) = self.variable(name).ok_or_else(|| SlaveError::UnknownVariable {
            instance: self.name().to_string(),
            name: name.to_string(),
        })?;
        let v = StartValue::convert(kind, value).ok_or_else(|| SlaveError::BadValue {
            instance: self.name().to_string(),
            name: name.to_string(),
            kind,
            value: value.to_string(),
        })?;
        self.set_value(vr, &v)
    }

    /// Value references of Real variables, by name (resolved once, for the hot loop).
    fn real_vrs(&self, names: &[String]) -> Result<Vec<u32>, SlaveError> {
        names.iter().map(|n| self.vr_of(Kind::Real, n)).collect()
    }

    /// The value reference of a variable that must be of `kind`.
    fn vr_of(&self, kind: Kind, name: &str) -> Result<u32, SlaveError> {
        match self.variable(name) {
            Some((k, vr)) if k == kind => Ok(vr),
            _ => Err(SlaveError::UnknownVariable {
                instance: self.name().to_string(),
                name: name.to_string(),
            }),
        }
    }
}

/// What makes participants: a loaded FMU, or a model type.
pub trait Component {
    type Instance<'a>: Participant
    where
        Self: 'a;

    /// A new instance named `name`.
    fn instantiate(&self, name: &str) -> Result<Self::Instance<'_>, SlaveError>;
    /// Names of the Real outputs, in the order the master records them.
    fn real_outputs(&self) -> Vec<String>;
    /// Kind of a variable by name (checks a scenario before anything is instantiated).
    fn kind_of(&self, name: &str) -> Option<Kind>;
}
