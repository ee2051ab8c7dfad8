//! The part of an FMU's modelDescription.xml the master needs, read by the master itself
//! (with `quick-xml`) for both FMI versions: the version, the token, the Co-Simulation
//! `modelIdentifier`, the log categories and the variables (name, value reference, type,
//! causality, variability, `initial`, dimensions, start values and `[min, max]` bounds: the
//! variable's own, else those of its `declaredType` in `<TypeDefinitions>`, FMI 2.0 §2.2.3
//! and FMI 3.0 §2.4.4). The loader ([`crate::loaded`]) reads it once per FMU; the scenario's
//! rule check sees it through [`crate::declared::Declared`].
//!
//! Everything the file declares is checked before it is used, and a file that breaks a rule
//! the master relies on is refused with a [`DescriptionError`] (never a panic):
//! - `modelIdentifier` must be a C identifier (FMI 2.0 §2.2.1 and FMI 3.0 §2.4.1: it is the
//!   name of the binary and the prefix of its functions; the schemas restrict it to
//!   `[A-Za-z_][A-Za-z0-9_]*`), so it can name no path outside the FMU;
//! - the token (`guid` / `instantiationToken`) must hold no NUL (it is passed as a C string);
//! - value references, dimensions, bounds and start values must be numbers of their type,
//!   an FMI 3.0 array has at most [`MAX_ELEMENTS`] elements, and its start list must have one
//!   value or one per element (FMI 3.0 §2.4.7.5);
//! - a variable name is declared once.
//!
//! Only what the master uses is read; other elements and attributes are skipped, whatever
//! they hold (the master couples by name and value reference).

use std::collections::HashMap;

use quick_xml::events::{BytesStart, Event};

use crate::participant::Kind;

/// The most elements an FMI 3.0 array variable may have.
pub const MAX_ELEMENTS: usize = 1 << 24;

/// Base type of a variable, in FMI 3.0 terms (FMI 2.0 Real = Float64, Integer and
/// Enumeration = Int32).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Type {
    Float64,
    Int32,
    Boolean,
    String,
    /// Any other FMI 3.0 type (Float32, Int8, …, Binary, Clock): named, never used.
    Other,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    StructuralParameter,
    Input,
    Output,
    Local,
    Independent,
}

impl Causality {
    /// As the standard spells it.
    pub fn as_str(self) -> &'static str {
        match self {
            Causality::Parameter => "parameter",
            Causality::CalculatedParameter => "calculatedParameter",
            Causality::StructuralParameter => "structuralParameter",
            Causality::Input => "input",
            Causality::Output => "output",
            Causality::Local => "local",
            Causality::Independent => "independent",
        }
    }
}

/// One variable (an FMI 2.0 ScalarVariable or an FMI 3.0 variable, an array or a scalar).
#[derive(Clone, Debug, PartialEq)]
pub struct Variable {
    pub name: String,
    pub value_reference: u32,
    pub ty: Type,
    /// The element name in the file (`Float64`, `Real`, `Int8` …), for messages.
    pub element: String,
    pub causality: Causality,
    /// As spelled in the file, or the standard's default (`continuous` for Real/Float, else
    /// `discrete`).
    pub variability: String,
    /// As spelled in the file, if given.
    pub initial: Option<String>,
    /// The declared bounds: the variable's own, else those of its `declaredType`.
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// FMI 3.0 `<Dimension start=…>` sizes (empty: a scalar).
    pub dimensions: Vec<usize>,
    /// The start attribute as written (FMI 3.0: space-separated, one per element).
    pub start: Option<String>,
    /// The `derivative` attribute: the variable is the derivative of a continuous state
    /// (FMI 2.0: the state's 1-based ScalarVariable index; FMI 3.0: its value reference).
    pub derivative: Option<u32>,
}

impl Variable {
    /// The base type as a scenario sets it: `Some` for Real/Float64,
    /// Integer/Int32/Enumeration, Boolean and String, `None` for others (e.g. Int8, Binary).
    pub fn kind(&self) -> Option<Kind> {
        match self.ty {
            Type::Float64 => Some(Kind::Real),
            Type::Int32 => Some(Kind::Integer),
            Type::Boolean => Some(Kind::Boolean),
            Type::String => Some(Kind::String),
            Type::Other => None,
        }
    }

    /// Number of elements (1 for a scalar).
    pub fn len(&self) -> usize {
        self.dimensions.iter().product()
    }

    /// Whether the variable has no element (a dimension of size 0).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The start values, one per element: the list of the file, one value repeated, or
    /// `T::default()` for every element when there is no start attribute.
    pub fn starts<T: std::str::FromStr + Copy + Default>(
        &self,
        parse: fn(&str) -> Option<T>,
    ) -> Result<Vec<T>, DescriptionError> {
        let len = self.len();
        let Some(text) = &self.start else { return Ok(vec![T::default(); len]) };
        let values: Option<Vec<T>> = text.split_ascii_whitespace().map(parse).collect();
        let bad = |what: String| DescriptionError::Variable { name: self.name.clone(), what };
        let values =
            values.ok_or_else(|| bad(format!("start {text:?} is not a list of numbers")))?;
        match values.len() {
            n if n == len => Ok(values),
            1 => Ok(vec![values[0]; len]),
            n => Err(bad(format!(
                "start has {n} values, the variable has {len} elements (FMI 3.0 §2.4.7.5: one \
                 value per element)"
            ))),
        }
    }
}

/// What the master reads of a modelDescription.xml.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelDescription {
    pub fmi_version: String,
    pub model_name: String,
    /// FMI 2.0 `guid`, FMI 3.0 `instantiationToken`.
    pub token: String,
    /// The `modelIdentifier` of `<CoSimulation>`: a C identifier.
    pub model_identifier: String,
    /// The names of `<LogCategories>`, in order.
    pub log_categories: Vec<String>,
    pub variables: Vec<Variable>,
    /// `<ModelExchange>`, if the FMU declares it.
    pub model_exchange: Option<ModelExchangeDescription>,
    /// The state derivatives in the order of the state vector: FMI 2.0 the 1-based
    /// ScalarVariable indices of `<ModelStructure><Derivatives><Unknown>`, FMI 3.0 the value
    /// references of `<ContinuousStateDerivative>`.
    pub derivatives: Vec<u32>,
}

/// What the master reads of `<ModelExchange>`.
#[derive(Clone, Debug, PartialEq)]
pub struct ModelExchangeDescription {
    pub model_identifier: String,
    /// FMI 2.0 `providesDirectionalDerivative`, FMI 3.0 `providesDirectionalDerivatives`.
    pub provides_directional_derivatives: bool,
}

/// Why a modelDescription.xml is refused.
#[derive(Debug, thiserror::Error, PartialEq)]
pub enum DescriptionError {
    #[error("modelDescription.xml is not well-formed XML: {0}")]
    Xml(String),
    #[error("modelDescription.xml: {0}")]
    Invalid(String),
    #[error("modelDescription.xml, variable {name:?}: {what}")]
    Variable { name: String, what: String },
}

/// Whether `s` is a C identifier (`[A-Za-z_][A-Za-z0-9_]*`).
pub fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    chars.next().is_some_and(|c| c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

fn attributes(e: &BytesStart<'_>) -> Result<Vec<(String, String)>, DescriptionError> {
    let mut out = Vec::new();
    for a in e.attributes() {
        let a = a.map_err(|e| DescriptionError::Xml(e.to_string()))?;
        let key = a.key.into_inner().to_string();
        let value = a
            .normalized_value(quick_xml::XmlVersion::Implicit1_0)
            .map_err(|e| DescriptionError::Xml(e.to_string()))?;
        out.push((key, value.into_owned()));
    }
    Ok(out)
}

fn get<'a>(attrs: &'a [(String, String)], key: &str) -> Option<&'a str> {
    attrs.iter().find(|(k, _)| k == key).map(|(_, v)| v.as_str())
}

fn causality(name: &str, text: Option<&str>) -> Result<Causality, DescriptionError> {
    Ok(match text.unwrap_or("local") {
        "parameter" => Causality::Parameter,
        "calculatedParameter" => Causality::CalculatedParameter,
        "structuralParameter" => Causality::StructuralParameter,
        "input" => Causality::Input,
        "output" => Causality::Output,
        "local" => Causality::Local,
        "independent" => Causality::Independent,
        other => {
            return Err(DescriptionError::Variable {
                name: name.to_string(),
                what: format!("unknown causality {other:?}"),
            });
        }
    })
}

fn fmi3_type(element: &str) -> Option<Type> {
    Some(match element {
        "Float64" => Type::Float64,
        "Int32" => Type::Int32,
        "Boolean" => Type::Boolean,
        "String" => Type::String,
        "Float32" | "Int8" | "UInt8" | "Int16" | "UInt16" | "UInt32" | "Int64" | "UInt64"
        | "Binary" | "Clock" => Type::Other,
        _ => return None,
    })
}

fn fmi2_type(element: &str) -> Option<Type> {
    Some(match element {
        "Real" => Type::Float64,
        "Integer" | "Enumeration" => Type::Int32,
        "Boolean" => Type::Boolean,
        "String" => Type::String,
        _ => return None,
    })
}

/// The attributes of one start tag, unescaped, in order.
type Attributes = Vec<(String, String)>;

/// A variable being read: from its start tag to its end tag.
struct Open {
    attrs: Attributes,
    element: String,
    /// FMI 2.0: the type element inside the ScalarVariable, with its attributes.
    ty: Option<(Type, String, Attributes)>,
    dimensions: Vec<usize>,
}

/// Reads `xml`, a modelDescription.xml of FMI 2.0 or 3.0.
pub fn parse(xml: &[u8]) -> Result<ModelDescription, DescriptionError> {
    let mut reader = quick_xml::Reader::from_reader(xml);
    let mut root: Option<Vec<(String, String)>> = None;
    let mut model_identifier = None;
    let mut log_categories = Vec::new();
    let mut variables: Vec<Variable> = Vec::new();
    let mut model_exchange = None;
    let mut derivatives = Vec::new();
    // The bounds of `<TypeDefinitions>` by type name, an FMI 2.0 `<SimpleType>` whose type
    // element is still to come, and each variable's `declaredType`.
    let mut types: HashMap<String, Bounds> = HashMap::new();
    let mut simple_type: Option<String> = None;
    let mut declared_types: Vec<Option<String>> = Vec::new();
    // The path of open elements (names), and the variable being read.
    let mut path: Vec<String> = Vec::new();
    let mut open: Option<Open> = None;
    let mut buf = Vec::new();
    loop {
        let event =
            reader.read_event_into(&mut buf).map_err(|e| DescriptionError::Xml(e.to_string()))?;
        let (e, empty) = match event {
            Event::Eof => break,
            Event::Start(e) => (e.into_owned(), false),
            Event::Empty(e) => (e.into_owned(), true),
            Event::End(_) => {
                path.pop();
                // The end of a variable (fmiModelDescription/ModelVariables/<variable>).
                if path.len() == 2
                    && let Some(o) = open.take()
                {
                    let (v, declared) = finish(o, root_version(&root))?;
                    variables.push(v);
                    declared_types.push(declared);
                }
                buf.clear();
                continue;
            }
            _ => {
                buf.clear();
                continue;
            }
        };
        let name = e.name().into_inner().to_string();
        let depth = path.len();
        match (depth, path.last().map(String::as_str), name.as_str()) {
            (0, _, "fmiModelDescription") => root = Some(attributes(&e)?),
            (0, _, other) => {
                return Err(DescriptionError::Invalid(format!(
                    "the root element is <{other}>, not <fmiModelDescription>"
                )));
            }
            (1, _, "CoSimulation") => {
                let attrs = attributes(&e)?;
                model_identifier = Some(get(&attrs, "modelIdentifier").unwrap_or("").to_string());
            }
            (1, _, "ModelExchange") => {
                let attrs = attributes(&e)?;
                let flag = |key: &str| get(&attrs, key) == Some("true");
                model_exchange = Some(ModelExchangeDescription {
                    model_identifier: get(&attrs, "modelIdentifier").unwrap_or("").to_string(),
                    provides_directional_derivatives: flag("providesDirectionalDerivative")
                        || flag("providesDirectionalDerivatives"),
                });
            }
            (3, Some("Derivatives"), "Unknown")
            | (2, Some("ModelStructure"), "ContinuousStateDerivative") => {
                let attrs = attributes(&e)?;
                let key = if name == "Unknown" { "index" } else { "valueReference" };
                let text = get(&attrs, key).unwrap_or("");
                let n = text.trim().parse::<u32>().map_err(|_| {
                    DescriptionError::Invalid(format!(
                        "a state derivative's {key} {text:?} is not a number"
                    ))
                })?;
                derivatives.push(n);
            }
            (2, Some("LogCategories"), "Category") => {
                let attrs = attributes(&e)?;
                if let Some(n) = get(&attrs, "name") {
                    log_categories.push(n.to_string());
                }
            }
            // FMI 2.0: `<SimpleType name=…><Real min=… max=…/></SimpleType>` (§2.2.3).
            (2, Some("TypeDefinitions"), "SimpleType") => {
                simple_type = get(&attributes(&e)?, "name").map(str::to_string);
            }
            // FMI 3.0: `<Float64Type name=… min=… max=…>` and the like (§2.4.4).
            (2, Some("TypeDefinitions"), t) if t.ends_with("Type") => {
                let attrs = attributes(&e)?;
                if let Some(n) = get(&attrs, "name") {
                    types.insert(n.to_string(), bounds(&attrs, &format!("type {n:?}"))?);
                }
            }
            (3, Some("SimpleType"), _) => {
                if let Some(t) = simple_type.take() {
                    let what = format!("type {t:?}");
                    types.insert(t, bounds(&attributes(&e)?, &what)?);
                }
            }
            (2, Some("ModelVariables"), _) => {
                open = Some(Open {
                    attrs: attributes(&e)?,
                    element: name.clone(),
                    ty: None,
                    dimensions: vec![],
                });
            }
            (3, _, child) => {
                let Some(o) = open.as_mut() else {
                    if !empty {
                        path.push(name);
                    }
                    buf.clear();
                    continue;
                };
                let attrs = attributes(&e)?;
                let var = get(&o.attrs, "name").unwrap_or("").to_string();
                if child == "Dimension" {
                    let Some(start) = get(&attrs, "start") else {
                        return Err(DescriptionError::Variable {
                            name: var,
                            what: "a <Dimension> without a fixed start (a structural \
                                   parameter's size): this master runs fixed sizes only"
                                .into(),
                        });
                    };
                    let n =
                        start.trim().parse::<usize>().map_err(|_| DescriptionError::Variable {
                            name: var.clone(),
                            what: format!("dimension {start:?} is not a size"),
                        })?;
                    o.dimensions.push(n);
                } else if let Some(t) = fmi2_type(child)
                    && o.element == "ScalarVariable"
                    && o.ty.is_none()
                {
                    o.ty = Some((t, child.to_string(), attrs));
                }
            }
            _ => {}
        }
        if !empty {
            path.push(name);
        } else if depth == 2
            && path.last().map(String::as_str) == Some("ModelVariables")
            && let Some(o) = open.take()
        {
            let (v, declared) = finish(o, root_version(&root))?;
            variables.push(v);
            declared_types.push(declared);
        }
        buf.clear();
    }
    for (v, declared) in variables.iter_mut().zip(&declared_types) {
        if let Some(b) = declared.as_ref().and_then(|t| types.get(t)) {
            v.min = v.min.or(b.min);
            v.max = v.max.or(b.max);
        }
    }
    let root = root.ok_or_else(|| DescriptionError::Invalid("no <fmiModelDescription>".into()))?;
    let fmi_version = get(&root, "fmiVersion").unwrap_or("").to_string();
    let token_key = if fmi_version.starts_with("2.") { "guid" } else { "instantiationToken" };
    let token = get(&root, token_key)
        .ok_or_else(|| DescriptionError::Invalid(format!("no {token_key}")))?
        .to_string();
    if token.contains('\0') {
        return Err(DescriptionError::Invalid(format!("the {token_key} holds a NUL character")));
    }
    let model_identifier = model_identifier.ok_or_else(|| {
        DescriptionError::Invalid("no <CoSimulation>: not a Co-Simulation FMU".into())
    })?;
    if !is_c_identifier(&model_identifier) {
        return Err(DescriptionError::Invalid(format!(
            "modelIdentifier {model_identifier:?} is not a C identifier ([A-Za-z_][A-Za-z0-9_]*, \
             FMI 2.0 §2.2.1, FMI 3.0 §2.4.1)"
        )));
    }
    let mut seen = std::collections::HashSet::new();
    for v in &variables {
        if !seen.insert(v.name.as_str()) {
            return Err(DescriptionError::Variable {
                name: v.name.clone(),
                what: "declared twice".into(),
            });
        }
    }
    Ok(ModelDescription {
        model_name: get(&root, "modelName").unwrap_or("").to_string(),
        fmi_version,
        token,
        model_identifier,
        log_categories,
        variables,
        model_exchange,
        derivatives,
    })
}

fn root_version(root: &Option<Vec<(String, String)>>) -> u8 {
    match root.as_deref().and_then(|r| get(r, "fmiVersion")) {
        Some(v) if v.starts_with("2.") => 2,
        _ => 3,
    }
}

/// A variable from its tags, and its `declaredType`.
fn finish(o: Open, version: u8) -> Result<(Variable, Option<String>), DescriptionError> {
    let name = get(&o.attrs, "name")
        .ok_or_else(|| DescriptionError::Invalid(format!("a <{}> without a name", o.element)))?
        .to_string();
    let bad = |what: String| DescriptionError::Variable { name: name.clone(), what };
    let vr_text = get(&o.attrs, "valueReference").ok_or_else(|| bad("no valueReference".into()))?;
    let value_reference = vr_text
        .trim()
        .parse::<u32>()
        .map_err(|_| bad(format!("valueReference {vr_text:?} is not a 32-bit unsigned number")))?;
    let causality = causality(&name, get(&o.attrs, "causality"))?;
    // The type, its element name, and the attributes of the element that holds start, min,
    // max and declaredType (FMI 2.0: the type element; FMI 3.0: the variable itself).
    let (ty, element, typed) = if version == 2 || o.element == "ScalarVariable" {
        if o.element != "ScalarVariable" {
            return Err(bad(format!("<{}> in an FMI 2.0 ModelVariables", o.element)));
        }
        o.ty.ok_or_else(|| bad("a ScalarVariable without a type element".into()))?
    } else {
        let ty = fmi3_type(&o.element)
            .ok_or_else(|| bad(format!("unknown variable element <{}>", o.element)))?;
        (ty, o.element.clone(), o.attrs.clone())
    };
    let total = o.dimensions.iter().try_fold(1usize, |n, &d| n.checked_mul(d));
    if total.is_none_or(|n| n > MAX_ELEMENTS) {
        return Err(bad(format!(
            "its dimensions {:?} make more than the {MAX_ELEMENTS} elements this master reads",
            o.dimensions
        )));
    }
    let continuous_default = element == "Real" || (version == 3 && element.starts_with("Float"));
    let variability = get(&o.attrs, "variability")
        .unwrap_or(if continuous_default { "continuous" } else { "discrete" })
        .to_string();
    let b = bounds(&typed, &format!("variable {name:?}"))?;
    let variable = Variable {
        value_reference,
        ty,
        element,
        causality,
        variability,
        initial: get(&o.attrs, "initial").map(String::from),
        min: b.min,
        max: b.max,
        dimensions: o.dimensions,
        start: get(&typed, "start").map(String::from),
        derivative: get(&typed, "derivative").and_then(|d| d.trim().parse().ok()),
        name,
    };
    Ok((variable, get(&typed, "declaredType").map(String::from)))
}

/// The `[min, max]` a variable or type declares (`None`: not given).
#[derive(Clone, Copy, Debug, Default)]
struct Bounds {
    min: Option<f64>,
    max: Option<f64>,
}

/// The `min` and `max` of `attrs`, of the variable or type `what`.
fn bounds(attrs: &[(String, String)], what: &str) -> Result<Bounds, DescriptionError> {
    let bound = |key: &str| match get(attrs, key) {
        None => Ok(None),
        Some(s) => s.trim().parse::<f64>().map(Some).map_err(|_| {
            DescriptionError::Invalid(format!("{what}: a {key} attribute is {s:?}, not a number"))
        }),
    };
    Ok(Bounds { min: bound("min")?, max: bound("max")? })
}

/// `f64` from an XML double (`1e3`, `-INF`, `NaN`).
pub fn parse_f64(s: &str) -> Option<f64> {
    s.parse().ok()
}

/// `i32` from an XML int.
pub fn parse_i32(s: &str) -> Option<i32> {
    s.parse().ok()
}

/// `bool` from an XML boolean (`true`, `false`, `1`, `0`).
pub fn parse_bool(s: &str) -> Option<bool> {
    match s {
        "true" | "1" => Some(true),
        "false" | "0" => Some(false),
        _ => None,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FMI3: &str = r#"<?xml version="1.0" encoding="UTF-8"?>
<fmiModelDescription fmiVersion="3.0" modelName="m" instantiationToken="{t}">
  <CoSimulation modelIdentifier="cft_plant" canHandleVariableCommunicationStepSize="true"/>
  <LogCategories><Category name="logStatusDiscard"/><Category name="logCalls"/></LogCategories>
  <ModelVariables>
    <Float64 name="time" valueReference="0" causality="independent" variability="continuous"/>
    <Float64 name="q" valueReference="1" causality="output" unit="m" start="1 2 3 4">
      <Dimension start="4"/>
    </Float64>
    <Int32 name="robot" valueReference="2" causality="parameter" variability="fixed" start="1"/>
  </ModelVariables>
</fmiModelDescription>
"#;

    #[test]
    fn reads_an_fmi3_description() {
        let md = parse(FMI3.as_bytes()).unwrap();
        assert_eq!(md.model_identifier, "cft_plant");
        assert_eq!(md.token, "{t}");
        assert_eq!(md.log_categories, ["logStatusDiscard", "logCalls"]);
        assert_eq!(md.variables.len(), 3);
        let q = &md.variables[1];
        assert_eq!((q.name.as_str(), q.value_reference, q.ty, q.len()), ("q", 1, Type::Float64, 4));
        assert_eq!(q.starts(parse_f64).unwrap(), [1.0, 2.0, 3.0, 4.0]);
        assert_eq!(md.variables[0].causality, Causality::Independent);
    }

    #[test]
    fn reads_an_fmi2_description() {
        let xml = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
  <CoSimulation modelIdentifier="cft_controller"/>
  <ModelVariables>
    <ScalarVariable name="Kp[1]" valueReference="3" causality="parameter"><Real start="2000"/></ScalarVariable>
    <ScalarVariable name="law" valueReference="0" causality="parameter"><Integer start="1"/></ScalarVariable>
  </ModelVariables>
</fmiModelDescription>"#;
        let md = parse(xml.as_bytes()).unwrap();
        assert_eq!(md.token, "{g}");
        assert_eq!(md.variables[0].ty, Type::Float64);
        assert_eq!(md.variables[0].value_reference, 3);
        assert_eq!(md.variables[1].ty, Type::Int32);
    }

    #[test]
    fn a_bound_that_is_no_number_is_refused() {
        let xml = FMI3.replace("variability=\"fixed\" start=\"1\"", "start=\"1\" max=\"two\"");
        let e = parse(xml.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("variable \"robot\"") && e.contains("\"two\""), "{e}");
        let fmi2 = r#"<fmiModelDescription fmiVersion="2.0" modelName="m" guid="{g}">
  <CoSimulation modelIdentifier="m"/>
  <TypeDefinitions><SimpleType name="Gain"><Real min="zero"/></SimpleType></TypeDefinitions>
</fmiModelDescription>"#;
        let e = parse(fmi2.as_bytes()).unwrap_err().to_string();
        assert!(e.contains("type \"Gain\"") && e.contains("\"zero\""), "{e}");
    }

    #[test]
    fn an_array_of_more_elements_than_the_master_reads_is_refused() {
        for dims in [
            "<Dimension start=\"16777217\"/>",
            "<Dimension start=\"4294967296\"/><Dimension start=\"4294967296\"/>",
        ] {
            let xml = FMI3.replace("<Dimension start=\"4\"/>", dims);
            let e = parse(xml.as_bytes()).unwrap_err().to_string();
            assert!(e.contains("elements this master reads"), "{dims}: {e}");
        }
    }

    #[test]
    fn a_model_identifier_that_is_no_c_identifier_is_refused() {
        for id in ["/tmp/libx", "../../x", "a/b", "", "1abc", "a-b", "a.b"] {
            let xml =
                FMI3.replace("modelIdentifier=\"cft_plant\"", &format!("modelIdentifier=\"{id}\""));
            let e = parse(xml.as_bytes()).unwrap_err();
            assert!(e.to_string().contains("not a C identifier"), "{id}: {e}");
        }
    }

    #[test]
    fn a_start_list_of_the_wrong_length_is_refused() {
        let xml = FMI3.replace("start=\"1 2 3 4\"", "start=\"1 2 3\"");
        let md = parse(xml.as_bytes()).unwrap();
        let e = md.variables[1].starts(parse_f64).unwrap_err();
        assert!(e.to_string().contains("start has 3 values"), "{e}");
        let one = FMI3.replace("start=\"1 2 3 4\"", "start=\"7\"");
        assert_eq!(
            parse(one.as_bytes()).unwrap().variables[1].starts(parse_f64).unwrap(),
            [7.0; 4]
        );
    }

    #[test]
    fn a_token_with_a_nul_is_refused() {
        let xml = FMI3.replace("{t}", "a&#0;b");
        assert!(parse(xml.as_bytes()).is_err());
    }

    #[test]
    fn a_malformed_or_foreign_document_is_an_error() {
        assert!(parse(b"<fmiModelDescription fmiVersion=\"3.0\"><x").is_err());
        assert!(parse(b"<html/>").is_err());
        let no_cs = FMI3.replace("CoSimulation", "ModelExchange");
        assert!(parse(no_cs.as_bytes()).unwrap_err().to_string().contains("Co-Simulation"));
        let vr = FMI3.replace("valueReference=\"2\"", "valueReference=\"-2\"");
        assert!(parse(vr.as_bytes()).is_err());
        let twice = FMI3.replace("name=\"robot\"", "name=\"q\"");
        assert!(parse(twice.as_bytes()).unwrap_err().to_string().contains("twice"));
    }
}
