//! The parts of a packaged `modelDescription.xml` (FMI 2.0 §2.2) a master needs to drive an
//! FMU: its identity (GUID, model identifier) and its variables with value reference, base
//! type, causality, variability, `initial` and the `start`/`min`/`max` attributes.
//!
//! The tests read the XML that ships in the `.fmu`, not the Rust tables it was written
//! from, so they check what an importing tool sees.

use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};

/// The four base types of FMI 2.0 variables.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
}

impl BaseType {
    pub const ALL: [BaseType; 4] =
        [BaseType::Real, BaseType::Integer, BaseType::Boolean, BaseType::String];

    fn from_element(name: &str) -> Option<BaseType> {
        match name {
            "Real" => Some(BaseType::Real),
            "Integer" => Some(BaseType::Integer),
            "Boolean" => Some(BaseType::Boolean),
            "String" => Some(BaseType::String),
            _ => None,
        }
    }
}

/// One `<ScalarVariable>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub vr: u32,
    pub ty: BaseType,
    /// The attribute as written, or its FMI 2.0 default `"local"`.
    pub causality: String,
    /// The attribute as written, or its FMI 2.0 default `"continuous"`.
    pub variability: String,
    /// The attribute as written (no default applied: see [`Variable::effective_initial`]).
    pub initial: Option<String>,
    pub start: Option<String>,
    pub min: Option<f64>,
    pub max: Option<f64>,
}

impl Variable {
    /// `initial` with the FMI 2.0 defaults of §2.2.7 (table of causality × variability) where
    /// it is not written: `exact` for parameters, `calculated` for calculated parameters,
    /// outputs and locals, none for inputs and the independent variable.
    pub fn effective_initial(&self) -> Option<&str> {
        if let Some(i) = &self.initial {
            return Some(i.as_str());
        }
        match self.causality.as_str() {
            "parameter" => Some("exact"),
            "calculatedParameter" | "output" | "local" => Some("calculated"),
            _ => None,
        }
    }

    /// May an `fmi2SetXXX` set this variable in `state`? FMI 2.0 §4.2.4, the footnotes of
    /// the Co-Simulation state table: when instantiated, a non-constant variable with
    /// `initial` exact or approx, or an input with a start value; in initialization mode, a
    /// non-constant variable with `initial` exact, or an input; between steps, an input or a
    /// tunable parameter; never in any other state.
    pub fn settable_in(&self, state: crate::fuzz::Phase) -> bool {
        use crate::fuzz::Phase;
        if self.variability == "constant" || self.causality == "independent" {
            return false;
        }
        let input = self.causality == "input";
        let initial = self.effective_initial();
        match state {
            Phase::Instantiated => {
                matches!(initial, Some("exact" | "approx")) || (input && self.start.is_some())
            }
            Phase::InitializationMode => initial == Some("exact") || input,
            Phase::StepComplete => {
                input || (self.causality == "parameter" && self.variability == "tunable")
            }
            _ => false,
        }
    }

    /// Is `x` inside `[min, max]` (each bound only where it is written)?
    pub fn within_bounds(&self, x: f64) -> bool {
        self.min.is_none_or(|m| x >= m) && self.max.is_none_or(|m| x <= m)
    }

    /// The start value as a number (Reals, Integers; Booleans as 0/1).
    pub fn start_number(&self) -> Option<f64> {
        let s = self.start.as_deref()?;
        match s {
            "true" => Some(1.0),
            "false" => Some(0.0),
            _ => s.parse().ok(),
        }
    }
}

/// Why a modelDescription.xml could not be read.
#[derive(Debug, thiserror::Error)]
pub enum MdError {
    #[error("modelDescription.xml is not well-formed XML: {0}")]
    Xml(#[from] quick_xml::Error),
    #[error("modelDescription.xml has a bad attribute: {0}")]
    Attribute(String),
    #[error("modelDescription.xml lacks {0}")]
    Missing(&'static str),
    #[error("modelDescription.xml: ScalarVariable {name:?} has {what}")]
    BadVariable { name: String, what: String },
}

/// The identity and variables of one FMU.
#[derive(Clone, Debug)]
pub struct ModelDescription {
    pub model_name: String,
    pub guid: String,
    /// `<CoSimulation modelIdentifier=…>`: the shared library's file stem.
    pub model_identifier: String,
    /// `<DefaultExperiment startTime=…>` (0 if not given).
    pub default_start: f64,
    /// `<DefaultExperiment stepSize=…>`, if given.
    pub default_step: Option<f64>,
    /// The names of `<LogCategories>`.
    pub log_categories: Vec<String>,
    pub variables: Vec<Variable>,
}

/// The attributes of an element, as (name, value) pairs (both FMI versions).
pub(crate) fn attributes(e: &BytesStart<'_>) -> Result<Vec<(String, String)>, MdError> {
    let mut out = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|err| MdError::Attribute(err.to_string()))?;
        let key = a.key.as_ref().to_string();
        let value = a.normalized_value(XmlVersion::Implicit1_0)?.into_owned();
        out.push((key, value));
    }
    Ok(out)
}

/// The value of the attribute `key`, if present.
pub(crate) fn get(attrs: &[(String, String)], key: &str) -> Option<String> {
    attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone())
}

impl ModelDescription {
    pub fn parse(xml: &str) -> Result<ModelDescription, MdError> {
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut model_name = None;
        let mut guid = None;
        let mut model_identifier = None;
        let mut default_start = 0.0;
        let mut default_step = None;
        let mut log_categories = Vec::new();
        let mut variables = Vec::new();
        // The ScalarVariable being read: its attributes until its type element arrives.
        let mut open: Option<Vec<(String, String)>> = None;
        loop {
            let (e, empty) = match reader.read_event()? {
                Event::Eof => break,
                Event::Start(e) => (e, false),
                Event::Empty(e) => (e, true),
                Event::End(e) => {
                    if e.name().as_ref() == "ScalarVariable" {
                        open = None;
                    }
                    continue;
                }
                _ => continue,
            };
            let attrs = attributes(&e)?;
            match e.name().as_ref() {
                "fmiModelDescription" => {
                    model_name = get(&attrs, "modelName");
                    guid = get(&attrs, "guid");
                }
                "CoSimulation" => model_identifier = get(&attrs, "modelIdentifier"),
                "DefaultExperiment" => {
                    default_start =
                        get(&attrs, "startTime").and_then(|s| s.parse().ok()).unwrap_or(0.0);
                    default_step = get(&attrs, "stepSize").and_then(|s| s.parse().ok());
                }
                "Category" => log_categories.extend(get(&attrs, "name")),
                "ScalarVariable" if !empty => open = Some(attrs),
                name => {
                    if let (Some(ty), Some(var)) = (BaseType::from_element(name), open.as_ref()) {
                        variables.push(Self::variable(var, ty, &attrs)?);
                    }
                }
            }
        }
        Ok(ModelDescription {
            model_name: model_name.ok_or(MdError::Missing("the modelName attribute"))?,
            guid: guid.ok_or(MdError::Missing("the guid attribute"))?,
            model_identifier: model_identifier
                .ok_or(MdError::Missing("<CoSimulation modelIdentifier=…>"))?,
            default_start,
            default_step,
            log_categories,
            variables,
        })
    }

    fn variable(
        var: &[(String, String)],
        ty: BaseType,
        typed: &[(String, String)],
    ) -> Result<Variable, MdError> {
        let name = get(var, "name").ok_or(MdError::Missing("a ScalarVariable name"))?;
        let bad = |what: String| MdError::BadVariable { name: name.clone(), what };
        let vr = get(var, "valueReference")
            .ok_or_else(|| bad("no valueReference".into()))?
            .parse()
            .map_err(|e| bad(format!("a valueReference that is not a u32: {e}")))?;
        let number = |key: &str| -> Result<Option<f64>, MdError> {
            get(typed, key)
                .map(|s| s.parse().map_err(|e| bad(format!("{key}={s:?}: {e}"))))
                .transpose()
        };
        Ok(Variable {
            vr,
            ty,
            causality: get(var, "causality").unwrap_or_else(|| "local".into()),
            variability: get(var, "variability").unwrap_or_else(|| "continuous".into()),
            initial: get(var, "initial"),
            start: get(typed, "start"),
            min: number("min")?,
            max: number("max")?,
            name,
        })
    }

    /// The variable called `name` (e.g. `"tau[1]"`, `"robot"`).
    ///
    /// # Panics
    /// If there is none: the tests name variables of the shipped interface.
    #[track_caller]
    pub fn var(&self, name: &str) -> &Variable {
        self.variables.iter().find(|v| v.name == name).unwrap_or_else(|| {
            panic!("{}: no variable {name:?} in modelDescription.xml", self.model_identifier)
        })
    }

    /// The value reference of `name`.
    #[track_caller]
    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).vr
    }

    /// The value references of `base[1]`, `base[2]`, … (an array variable).
    #[track_caller]
    pub fn array(&self, base: &str, n: usize) -> Vec<u32> {
        (1..=n).map(|i| self.vr(&format!("{base}[{i}]"))).collect()
    }

    pub fn of_type(&self, ty: BaseType) -> impl Iterator<Item = &Variable> {
        self.variables.iter().filter(move |v| v.ty == ty)
    }

    /// The variable of type `ty` with value reference `vr`, if any.
    pub fn lookup(&self, ty: BaseType, vr: u32) -> Option<&Variable> {
        self.variables.iter().find(|v| v.ty == ty && v.vr == vr)
    }

    /// One past the largest value reference of type `ty` (0 if there is none).
    pub fn vr_end(&self, ty: BaseType) -> u32 {
        self.of_type(ty).map(|v| v.vr + 1).max().unwrap_or(0)
    }

    /// Every Real output, in table order.
    pub fn real_outputs(&self) -> Vec<u32> {
        self.of_type(BaseType::Real).filter(|v| v.causality == "output").map(|v| v.vr).collect()
    }

    /// Every value reference of type `ty`, in table order.
    pub fn all(&self, ty: BaseType) -> Vec<u32> {
        self.of_type(ty).map(|v| v.vr).collect()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M &amp; N" guid="{g}">
  <CoSimulation modelIdentifier="m"/>
  <LogCategories><Category name="logA"/><Category name="logB" description="b"/></LogCategories>
  <DefaultExperiment startTime="0.5" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="parameter" variability="fixed"><Integer start="1" min="1" max="2"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="2"><Real/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn parses_identity_variables_and_defaults_of_a_small_description() {
        let md = ModelDescription::parse(XML).unwrap();
        assert_eq!(
            (md.model_name.as_str(), md.guid.as_str(), md.model_identifier.as_str()),
            ("M & N", "{g}", "m")
        );
        assert_eq!((md.default_start, md.default_step), (0.5, Some(0.001)));
        assert_eq!(md.log_categories, ["logA", "logB"]);
        assert_eq!(md.variables.len(), 4);
        let n = md.var("n");
        assert_eq!(
            (n.ty, n.vr, n.min, n.max, n.start_number()),
            (BaseType::Integer, 0, Some(1.0), Some(2.0), Some(1.0))
        );
        let x = md.var("x");
        assert_eq!(
            (x.causality.as_str(), x.variability.as_str(), x.effective_initial()),
            ("local", "continuous", Some("calculated"))
        );
        assert_eq!(md.vr_end(BaseType::Real), 3);
        assert_eq!(md.vr_end(BaseType::Boolean), 0);
        assert_eq!(md.real_outputs(), [1]);
    }

    #[test]
    fn settability_follows_the_co_simulation_state_table() {
        use crate::fuzz::Phase;
        let md = ModelDescription::parse(XML).unwrap();
        let (u, y, n) = (md.var("u"), md.var("y"), md.var("n"));
        let phases = [
            Phase::Instantiated,
            Phase::InitializationMode,
            Phase::StepComplete,
            Phase::Terminated,
        ];
        let settable = |v: &Variable| phases.map(|p| v.settable_in(p));
        assert_eq!(settable(u), [true, true, true, false]);
        assert_eq!(settable(y), [false; 4]);
        assert_eq!(settable(n), [true, true, false, false]);
        assert!(n.within_bounds(2.0) && !n.within_bounds(3.0) && !n.within_bounds(0.0));
    }
}
