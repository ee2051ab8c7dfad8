//! The parts of a packaged FMI 3.0 `modelDescription.xml` (FMI 3.0 §2.4) a master needs:
//! identity (instantiationToken, modelIdentifier), log categories, the DefaultExperiment,
//! and the variables with value reference, type, causality, variability, `initial`, the
//! start values per element, `<Dimension start=…>` and `min`/`max`.
//!
//! The tests read the XML that ships in the `.fmu`, not the Rust tables it was written from.

use quick_xml::events::Event;

use crate::md::{MdError, attributes, get};

/// The variable types of FMI 3.0 these FMUs use; every other type element is `Other`.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Ty3 {
    Float64,
    Int32,
    Boolean,
    String,
    Other,
}

impl Ty3 {
    /// The four types with getters and setters the fuzzer drives with values.
    pub const DRIVEN: [Ty3; 4] = [Ty3::Float64, Ty3::Int32, Ty3::Boolean, Ty3::String];

    fn from_element(name: &str) -> Option<Ty3> {
        Some(match name {
            "Float64" => Ty3::Float64,
            "Int32" => Ty3::Int32,
            "Boolean" => Ty3::Boolean,
            "String" => Ty3::String,
            "Float32" | "Int8" | "UInt8" | "Int16" | "UInt16" | "UInt32" | "Int64" | "UInt64"
            | "Binary" | "Clock" | "Enumeration" => Ty3::Other,
            _ => return None,
        })
    }
}

/// Where an instance is, as far as setting values goes (the FMI 3.0 Co-Simulation states in
/// which setters may be called).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetPhase {
    Instantiated,
    InitializationMode,
    StepMode,
}

/// One variable of `<ModelVariables>`.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable3 {
    pub name: String,
    pub vr: u32,
    pub ty: Ty3,
    /// The attribute as written, or its default `"local"`.
    pub causality: String,
    /// The attribute as written, or its default (`"continuous"` for Float64, else
    /// `"discrete"`).
    pub variability: String,
    pub initial: Option<String>,
    /// The start values, one per element (split at whitespace), empty if none.
    pub start: Vec<String>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The `start` of each `<Dimension>` (empty for a scalar).
    pub dims: Vec<u64>,
}

impl Variable3 {
    /// The number of elements: the product of the dimensions (1 for a scalar).
    pub fn count(&self) -> usize {
        self.dims.iter().product::<u64>() as usize
    }

    /// `initial` with the defaults of FMI 3.0 (table of causality × variability, §2.4.7.5)
    /// where it is not written: exact for parameters, calculated for calculated parameters,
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

    /// May an fmi3Set{Type} set this variable in `phase`? FMI 3.0 §2.3.2 and the
    /// Co-Simulation state machine: in Instantiated a non-constant variable with `initial`
    /// exact or approx, or an input with a start value; in Initialization Mode a non-constant
    /// variable with `initial` exact, or an input; in Step Mode an input or a tunable
    /// parameter.
    pub fn settable_in(&self, phase: SetPhase) -> bool {
        if self.variability == "constant" || self.causality == "independent" {
            return false;
        }
        let input = self.causality == "input";
        let initial = self.effective_initial();
        match phase {
            SetPhase::Instantiated => {
                matches!(initial, Some("exact" | "approx")) || (input && !self.start.is_empty())
            }
            SetPhase::InitializationMode => initial == Some("exact") || input,
            SetPhase::StepMode => {
                input || (self.causality == "parameter" && self.variability == "tunable")
            }
        }
    }

    /// Is `x` inside `[min, max]` (each bound only where it is written)?
    pub fn within_bounds(&self, x: f64) -> bool {
        self.min.is_none_or(|m| x >= m) && self.max.is_none_or(|m| x <= m)
    }

    /// The start value of element `k` as a number (Booleans as 0/1); for a variable with
    /// one start value for all elements, that one.
    pub fn start_number(&self, k: usize) -> Option<f64> {
        let s = self.start.get(k).or(self.start.first())?;
        match s.as_str() {
            "true" => Some(1.0),
            "false" => Some(0.0),
            other => other.parse().ok(),
        }
    }
}

/// The identity, log categories, experiment and variables of one FMI 3.0 FMU.
#[derive(Clone, Debug)]
pub struct ModelDescription3 {
    pub model_name: String,
    pub instantiation_token: String,
    /// `<CoSimulation modelIdentifier=…>`: the shared library's file stem.
    pub model_identifier: String,
    pub default_start: f64,
    pub default_stop: Option<f64>,
    pub default_tolerance: Option<f64>,
    pub default_step: Option<f64>,
    /// The names of `<LogCategories>`.
    pub log_categories: Vec<String>,
    pub variables: Vec<Variable3>,
}

impl ModelDescription3 {
    pub fn parse(xml: &str) -> Result<ModelDescription3, MdError> {
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut model_name = None;
        let mut token = None;
        let mut model_identifier = None;
        let (mut default_start, mut default_stop, mut default_tolerance, mut default_step) =
            (0.0, None, None, None);
        let mut log_categories = Vec::new();
        let mut variables: Vec<Variable3> = Vec::new();
        let mut in_variables = false;
        // The variable whose children (<Dimension>) are being read.
        let mut open = false;
        loop {
            let (e, empty) = match reader.read_event()? {
                Event::Eof => break,
                Event::Start(e) => (e, false),
                Event::Empty(e) => (e, true),
                Event::End(e) => {
                    match e.name().as_ref() {
                        "ModelVariables" => in_variables = false,
                        name if Ty3::from_element(name).is_some() => open = false,
                        _ => {}
                    }
                    continue;
                }
                _ => continue,
            };
            let attrs = attributes(&e)?;
            let name = e.name().as_ref().to_string();
            let number = |key: &str| get(&attrs, key).and_then(|s| s.parse::<f64>().ok());
            match name.as_str() {
                "fmiModelDescription" => {
                    model_name = get(&attrs, "modelName");
                    token = get(&attrs, "instantiationToken");
                }
                "CoSimulation" => model_identifier = get(&attrs, "modelIdentifier"),
                "DefaultExperiment" => {
                    default_start = number("startTime").unwrap_or(0.0);
                    default_stop = number("stopTime");
                    default_tolerance = number("tolerance");
                    default_step = number("stepSize");
                }
                "Category" => log_categories.extend(get(&attrs, "name")),
                "ModelVariables" => in_variables = !empty,
                "Dimension" if open => {
                    let var = variables.last_mut().expect("open variable");
                    let n = get(&attrs, "start").ok_or_else(|| MdError::BadVariable {
                        name: var.name.clone(),
                        what: "a <Dimension> without start".into(),
                    })?;
                    var.dims.push(n.parse().map_err(|e| MdError::BadVariable {
                        name: var.name.clone(),
                        what: format!("<Dimension start={n:?}>: {e}"),
                    })?);
                }
                other if in_variables => {
                    if let Some(ty) = Ty3::from_element(other) {
                        variables.push(Self::variable(&attrs, ty)?);
                        open = !empty;
                    }
                }
                _ => {}
            }
        }
        Ok(ModelDescription3 {
            model_name: model_name.ok_or(MdError::Missing("the modelName attribute"))?,
            instantiation_token: token.ok_or(MdError::Missing("the instantiationToken"))?,
            model_identifier: model_identifier
                .ok_or(MdError::Missing("<CoSimulation modelIdentifier=…>"))?,
            default_start,
            default_stop,
            default_tolerance,
            default_step,
            log_categories,
            variables,
        })
    }

    fn variable(attrs: &[(String, String)], ty: Ty3) -> Result<Variable3, MdError> {
        let name = get(attrs, "name").ok_or(MdError::Missing("a variable name"))?;
        let bad = |what: String| MdError::BadVariable { name: name.clone(), what };
        let vr = get(attrs, "valueReference")
            .ok_or_else(|| bad("no valueReference".into()))?
            .parse()
            .map_err(|e| bad(format!("a valueReference that is not a u32: {e}")))?;
        let number = |key: &str| -> Result<Option<f64>, MdError> {
            get(attrs, key)
                .map(|s| s.parse().map_err(|e| bad(format!("{key}={s:?}: {e}"))))
                .transpose()
        };
        let default_variability = if ty == Ty3::Float64 { "continuous" } else { "discrete" };
        Ok(Variable3 {
            vr,
            ty,
            causality: get(attrs, "causality").unwrap_or_else(|| "local".into()),
            variability: get(attrs, "variability").unwrap_or_else(|| default_variability.into()),
            initial: get(attrs, "initial"),
            start: get(attrs, "start")
                .map(|s| s.split_whitespace().map(str::to_string).collect())
                .unwrap_or_default(),
            min: number("min")?,
            max: number("max")?,
            dims: Vec::new(),
            name,
        })
    }

    /// The variable called `name`.
    ///
    /// # Panics
    /// If there is none: the tests name variables of the shipped interface.
    #[track_caller]
    pub fn var(&self, name: &str) -> &Variable3 {
        self.variables.iter().find(|v| v.name == name).unwrap_or_else(|| {
            panic!("{}: no variable {name:?} in modelDescription.xml", self.model_identifier)
        })
    }

    #[track_caller]
    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).vr
    }

    /// The variable with value reference `vr` (unique in FMI 3.0), if any.
    pub fn lookup(&self, vr: u32) -> Option<&Variable3> {
        self.variables.iter().find(|v| v.vr == vr)
    }

    pub fn of_type(&self, ty: Ty3) -> impl Iterator<Item = &Variable3> {
        self.variables.iter().filter(move |v| v.ty == ty)
    }

    /// Every value reference of type `ty`, in table order.
    pub fn all(&self, ty: Ty3) -> Vec<u32> {
        self.of_type(ty).map(|v| v.vr).collect()
    }

    /// The number of values of these value references (the sum of their element counts;
    /// unknown ones count 1).
    pub fn values_of(&self, vrs: &[u32]) -> usize {
        vrs.iter().map(|&vr| self.lookup(vr).map_or(1, Variable3::count)).sum()
    }

    /// One past the largest value reference.
    pub fn vr_end(&self) -> u32 {
        self.variables.iter().map(|v| v.vr + 1).max().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const XML: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="M" instantiationToken="{t}">
  <CoSimulation modelIdentifier="m"/>
  <LogCategories><Category name="logA"/></LogCategories>
  <DefaultExperiment startTime="0.5" stepSize="0.001" tolerance="1e-6"/>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent"/>
    <Float64 name="u" valueReference="1" causality="input" start="0.5 1.5">
      <Dimension start="2"/>
    </Float64>
    <Float64 name="y" valueReference="2" causality="output" initial="calculated"/>
    <Int32 name="n" valueReference="3" causality="parameter" variability="fixed" start="1" min="1" max="2"/>
    <Boolean name="b" valueReference="4" causality="parameter" variability="tunable" start="false"/>
    <Float32 name="f" valueReference="5"/>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn parses_identity_arrays_start_values_and_defaults_of_a_small_description() {
        let md = ModelDescription3::parse(XML).unwrap();
        assert_eq!((md.instantiation_token.as_str(), md.model_identifier.as_str()), ("{t}", "m"));
        assert_eq!(
            (md.default_start, md.default_step, md.default_tolerance),
            (0.5, Some(0.001), Some(1e-6))
        );
        assert_eq!(md.log_categories, ["logA"]);
        assert_eq!(md.variables.len(), 6);
        let u = md.var("u");
        assert_eq!(
            (u.count(), u.start_number(1), u.variability.as_str()),
            (2, Some(1.5), "continuous")
        );
        let n = md.var("n");
        assert_eq!((n.ty, n.count(), n.min, n.max), (Ty3::Int32, 1, Some(1.0), Some(2.0)));
        assert_eq!(md.var("b").start_number(0), Some(0.0));
        assert_eq!(md.var("f").ty, Ty3::Other);
        assert_eq!(md.values_of(&[1, 2, 99]), 4);
        assert_eq!(md.vr_end(), 6);
    }

    #[test]
    fn settability_follows_the_co_simulation_state_machine() {
        let md = ModelDescription3::parse(XML).unwrap();
        let phases = [SetPhase::Instantiated, SetPhase::InitializationMode, SetPhase::StepMode];
        let settable = |name: &str| phases.map(|p| md.var(name).settable_in(p));
        assert_eq!(settable("u"), [true, true, true]);
        assert_eq!(settable("y"), [false; 3]);
        assert_eq!(settable("n"), [true, true, false]);
        assert_eq!(settable("b"), [true, true, true]);
        assert_eq!(settable("time"), [false; 3]);
    }
}
