//! The parts of a packaged `modelDescription.xml` (FMI 2.0 §2.2, FMI 3.0 §2.4) a master
//! needs to drive an FMU, for either version ([`Fmi`]): its identity (GUID or
//! instantiationToken, model identifier), log categories, the DefaultExperiment, and its
//! variables with value reference, type, causality, variability, `initial`, the start
//! values per element, `<Dimension start=…>` and `min`/`max`.
//!
//! One reader for both schemas: an FMI 2.0 variable is a `<ScalarVariable>` whose type
//! element holds start, min and max; an FMI 3.0 variable is its type element itself. The
//! version says which element is which ([`Fmi::element`]) and supplies its defaults.
//!
//! The tests read the XML that ships in the `.fmu`, not the Rust tables it was written
//! from, so they check what an importing tool sees.

use quick_xml::XmlVersion;
use quick_xml::events::{BytesStart, Event};

use crate::fmi2::{BaseType, Fmi2};
use crate::fmi3::Fmi3;
use crate::fmu::Fmi;

/// What an element of `<ModelVariables>` is, as a version reads it.
pub enum Element<T> {
    /// A variable whose type element follows as a child (FMI 2.0 `<ScalarVariable>`).
    Variable,
    /// A type element: the variable itself (FMI 3.0), or the typed child of the open
    /// variable (FMI 2.0).
    Type(T),
    /// Anything else.
    Other,
}

/// Where an instance is, as far as setting values goes (the Co-Simulation states of both
/// versions in which setters may be called).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetPhase {
    Instantiated,
    InitializationMode,
    /// FMI 2.0 stepComplete, FMI 3.0 Step Mode.
    StepMode,
}

/// One variable.
#[derive(Clone, Debug, PartialEq)]
pub struct Variable<V: Fmi> {
    pub name: String,
    pub vr: u32,
    pub ty: V::Type,
    /// The attribute as written, or its default `"local"`.
    pub causality: String,
    /// The attribute as written, or the version's default ([`Fmi::default_variability`]).
    pub variability: String,
    /// The attribute as written (no default applied: see [`Variable::effective_initial`]).
    pub initial: Option<String>,
    /// The start values, one per element ([`Fmi::start_values`]), empty if none.
    pub start: Vec<String>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// The `start` of each `<Dimension>` (empty for a scalar).
    pub dims: Vec<u64>,
}

impl<V: Fmi> Variable<V> {
    /// The number of elements: the product of the dimensions (1 for a scalar).
    pub fn count(&self) -> usize {
        self.dims.iter().product::<u64>() as usize
    }

    /// `initial` with the defaults of the table of causality × variability (FMI 2.0
    /// §2.2.7, FMI 3.0 §2.4.7.5) where it is not written: `exact` for parameters,
    /// `calculated` for calculated parameters, outputs and locals, none for inputs and the
    /// independent variable.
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

    /// May a setter set this variable in `phase`? FMI 2.0 §4.2.4 (the footnotes of the
    /// Co-Simulation state table), FMI 3.0 §2.3.2 and its state machine, alike: when
    /// instantiated, a non-constant variable with `initial` exact or approx, or an input
    /// with a start value; in initialization mode, a non-constant variable with `initial`
    /// exact, or an input; between steps, an input or a tunable parameter.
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

/// Why a modelDescription.xml could not be read.
#[derive(Debug, thiserror::Error)]
pub enum MdError {
    #[error("modelDescription.xml is not well-formed XML: {0}")]
    Xml(#[from] quick_xml::Error),
    #[error("modelDescription.xml has a bad attribute: {0}")]
    Attribute(String),
    #[error("modelDescription.xml lacks {0}")]
    Missing(&'static str),
    #[error("modelDescription.xml: variable {name:?} has {what}")]
    BadVariable { name: String, what: String },
}

/// The identity, log categories, experiment and variables of one FMU.
#[derive(Clone, Debug)]
pub struct ModelDescription<V: Fmi> {
    pub model_name: String,
    /// The GUID (FMI 2.0) or instantiationToken (FMI 3.0): the attribute [`Fmi::TOKEN`].
    pub token: String,
    /// `<CoSimulation modelIdentifier=…>`: the shared library's file stem.
    pub model_identifier: String,
    /// Whether the document declares `<ModelExchange>` beside `<CoSimulation>`.
    pub model_exchange: bool,
    /// `<DefaultExperiment startTime=…>` (0 if not given).
    pub default_start: f64,
    pub default_stop: Option<f64>,
    pub default_tolerance: Option<f64>,
    /// `<DefaultExperiment stepSize=…>`, if given.
    pub default_step: Option<f64>,
    /// The names of `<LogCategories>`.
    pub log_categories: Vec<String>,
    pub variables: Vec<Variable<V>>,
}

/// The attributes of an element, as (name, value) pairs.
fn attributes(e: &BytesStart<'_>) -> Result<Vec<(String, String)>, MdError> {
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
fn get(attrs: &[(String, String)], key: &str) -> Option<String> {
    attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.clone())
}

impl<V: Fmi> ModelDescription<V> {
    pub fn parse(xml: &str) -> Result<ModelDescription<V>, MdError> {
        let mut reader = quick_xml::Reader::from_str(xml);
        let mut model_name = None;
        let mut token = None;
        let mut model_identifier = None;
        let mut model_exchange = false;
        let (mut default_start, mut default_stop, mut default_tolerance, mut default_step) =
            (0.0, None, None, None);
        let mut log_categories = Vec::new();
        let mut variables: Vec<Variable<V>> = Vec::new();
        let mut in_variables = false;
        // The attributes of the open FMI 2.0 variable, until its type element arrives.
        let mut wrapper: Option<Vec<(String, String)>> = None;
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
                        name => match V::element(name) {
                            Element::Variable => wrapper = None,
                            Element::Type(_) => open = false,
                            Element::Other => {}
                        },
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
                    token = get(&attrs, V::TOKEN);
                }
                "CoSimulation" => model_identifier = get(&attrs, "modelIdentifier"),
                "ModelExchange" => model_exchange = true,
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
                other if in_variables => match V::element(other) {
                    Element::Variable => wrapper = (!empty).then_some(attrs),
                    Element::Type(ty) => {
                        let var = wrapper.as_deref().unwrap_or(&attrs);
                        variables.push(Self::variable(var, ty, &attrs)?);
                        open = !empty;
                    }
                    Element::Other => {}
                },
                _ => {}
            }
        }
        Ok(ModelDescription {
            model_name: model_name.ok_or(MdError::Missing("the modelName attribute"))?,
            token: token.ok_or(MdError::Missing(V::TOKEN))?,
            model_identifier: model_identifier
                .ok_or(MdError::Missing("<CoSimulation modelIdentifier=…>"))?,
            model_exchange,
            default_start,
            default_stop,
            default_tolerance,
            default_step,
            log_categories,
            variables,
        })
    }

    /// The variable of the attributes `var` (of `<ScalarVariable>` in FMI 2.0, of the type
    /// element in FMI 3.0) and `typed` (of the type element).
    fn variable(
        var: &[(String, String)],
        ty: V::Type,
        typed: &[(String, String)],
    ) -> Result<Variable<V>, MdError> {
        let name = get(var, "name").ok_or(MdError::Missing("a variable name"))?;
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
            variability: get(var, "variability")
                .unwrap_or_else(|| V::default_variability(ty).into()),
            initial: get(var, "initial"),
            start: get(typed, "start").map(|s| V::start_values(&s)).unwrap_or_default(),
            min: number("min")?,
            max: number("max")?,
            dims: Vec::new(),
            name,
        })
    }

    /// The variable called `name` (e.g. `"tau[1]"`, `"robot"`).
    ///
    /// # Panics
    /// If there is none: the tests name variables of the shipped interface.
    #[track_caller]
    pub fn var(&self, name: &str) -> &Variable<V> {
        self.variables.iter().find(|v| v.name == name).unwrap_or_else(|| {
            panic!("{}: no variable {name:?} in modelDescription.xml", self.model_identifier)
        })
    }

    /// The value reference of `name`.
    #[track_caller]
    pub fn vr(&self, name: &str) -> u32 {
        self.var(name).vr
    }

    pub fn of_type(&self, ty: V::Type) -> impl Iterator<Item = &Variable<V>> {
        self.variables.iter().filter(move |v| v.ty == ty)
    }

    /// Every value reference of type `ty`, in table order.
    pub fn all(&self, ty: V::Type) -> Vec<u32> {
        self.of_type(ty).map(|v| v.vr).collect()
    }
}

/// FMI 2.0: value references are unique per base type.
impl ModelDescription<Fmi2> {
    /// The value references of `base[1]`, `base[2]`, … (an array variable).
    #[track_caller]
    pub fn array(&self, base: &str, n: usize) -> Vec<u32> {
        (1..=n).map(|i| self.vr(&format!("{base}[{i}]"))).collect()
    }

    /// The variable of type `ty` with value reference `vr`, if any.
    pub fn lookup(&self, ty: BaseType, vr: u32) -> Option<&Variable<Fmi2>> {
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
}

/// FMI 3.0: value references are unique; variables may be arrays.
impl ModelDescription<Fmi3> {
    /// The variable with value reference `vr`, if any.
    pub fn lookup(&self, vr: u32) -> Option<&Variable<Fmi3>> {
        self.variables.iter().find(|v| v.vr == vr)
    }

    /// The number of values of these value references (the sum of their element counts;
    /// unknown ones count 1).
    pub fn values_of(&self, vrs: &[u32]) -> usize {
        vrs.iter().map(|&vr| self.lookup(vr).map_or(1, Variable::count)).sum()
    }

    /// One past the largest value reference.
    pub fn vr_end(&self) -> u32 {
        self.variables.iter().map(|v| v.vr + 1).max().unwrap_or(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::fmi3::Ty;

    const XML2: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="2.0" modelName="M &amp; N" guid="{g}">
  <CoSimulation modelIdentifier="m"/>
  <LogCategories><Category name="logA"/><Category name="logB" description="b"/></LogCategories>
  <DefaultExperiment startTime="0.5" stepSize="0.001"/>
  <ModelVariables>
    <ScalarVariable name="u" valueReference="0" causality="input"><Real start="0.5"/></ScalarVariable>
    <ScalarVariable name="y" valueReference="1" causality="output" initial="calculated"><Real/></ScalarVariable>
    <ScalarVariable name="n" valueReference="0" causality="parameter" variability="fixed"><Integer start="1" min="1" max="2"/></ScalarVariable>
    <ScalarVariable name="x" valueReference="2"><Real/></ScalarVariable>
    <ScalarVariable name="s" valueReference="0" causality="parameter"><String start="a b"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;

    #[test]
    fn parses_identity_variables_and_defaults_of_a_small_fmi2_description() {
        let md = ModelDescription::<Fmi2>::parse(XML2).unwrap();
        assert_eq!(
            (md.model_name.as_str(), md.token.as_str(), md.model_identifier.as_str()),
            ("M & N", "{g}", "m")
        );
        assert_eq!((md.default_start, md.default_step), (0.5, Some(0.001)));
        assert_eq!(md.log_categories, ["logA", "logB"]);
        assert_eq!(md.variables.len(), 5);
        let n = md.var("n");
        assert_eq!(
            (n.ty, n.vr, n.min, n.max, n.start_number(0), n.count()),
            (BaseType::Integer, 0, Some(1.0), Some(2.0), Some(1.0), 1)
        );
        let x = md.var("x");
        assert_eq!(
            (x.causality.as_str(), x.variability.as_str(), x.effective_initial()),
            ("local", "continuous", Some("calculated"))
        );
        assert_eq!(md.var("s").start, ["a b"], "an FMI 2.0 String start is one value");
        assert_eq!(md.vr_end(BaseType::Real), 3);
        assert_eq!(md.vr_end(BaseType::Boolean), 0);
        assert_eq!(md.real_outputs(), [1]);
    }

    #[test]
    fn fmi2_settability_follows_the_co_simulation_state_table() {
        let md = ModelDescription::<Fmi2>::parse(XML2).unwrap();
        let (u, y, n) = (md.var("u"), md.var("y"), md.var("n"));
        let phases = [SetPhase::Instantiated, SetPhase::InitializationMode, SetPhase::StepMode];
        let settable = |v: &Variable<Fmi2>| phases.map(|p| v.settable_in(p));
        assert_eq!(settable(u), [true, true, true]);
        assert_eq!(settable(y), [false; 3]);
        assert_eq!(settable(n), [true, true, false]);
        assert!(n.within_bounds(2.0) && !n.within_bounds(3.0) && !n.within_bounds(0.0));
    }

    const XML3: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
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
    fn parses_identity_arrays_start_values_and_defaults_of_a_small_fmi3_description() {
        let md = ModelDescription::<Fmi3>::parse(XML3).unwrap();
        assert_eq!((md.token.as_str(), md.model_identifier.as_str()), ("{t}", "m"));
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
        assert_eq!((n.ty, n.count(), n.min, n.max), (Ty::Int32, 1, Some(1.0), Some(2.0)));
        assert_eq!(md.var("b").start_number(0), Some(0.0));
        assert_eq!(md.var("f").ty, Ty::Other);
        assert_eq!(md.values_of(&[1, 2, 99]), 4);
        assert_eq!(md.vr_end(), 6);
    }

    #[test]
    fn fmi3_settability_follows_the_co_simulation_state_machine() {
        let md = ModelDescription::<Fmi3>::parse(XML3).unwrap();
        let phases = [SetPhase::Instantiated, SetPhase::InitializationMode, SetPhase::StepMode];
        let settable = |name: &str| phases.map(|p| md.var(name).settable_in(p));
        assert_eq!(settable("u"), [true, true, true]);
        assert_eq!(settable("y"), [false; 3]);
        assert_eq!(settable("n"), [true, true, false]);
        assert_eq!(settable("b"), [true, true, true]);
        assert_eq!(settable("time"), [false; 3]);
    }
}
