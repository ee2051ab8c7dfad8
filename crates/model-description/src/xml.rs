//! The modelDescription.xml writer (FMI 2.0 Co-Simulation, §2.2 and §4.3.1).
//!
//! Every array element of the table becomes one ScalarVariable (`q[1]`, `q[2]`, …, structured
//! naming convention §2.2.9), in table order, so the 1-based ScalarVariable index used by
//! ModelStructure (§2.2.8) is the element's position in [`Interface::scalars`]. All text goes
//! through quick-xml's attribute escaping; nothing is concatenated into markup by hand.

use crate::interface::{BaseType, Capabilities, Causality, Initial, Interface, Start, Var};
use crate::package::FmiVersion;
use crate::validate::{DescriptionError, allowed_initials, validate, validate_date};
use crate::wording;
use quick_xml::Writer;
use quick_xml::events::{BytesDecl, Event};
use std::io;

/// The generationTool attribute: this project and its version.
pub const GENERATION_TOOL: &str = concat!("cft-sync ", env!("CARGO_PKG_VERSION"));

/// A Real as an xs:double literal: shortest round-trip form (`0.0005`, `1e-10`, `2.0`).
pub fn fmt_real(x: f64) -> String {
    format!("{x:?}")
}

fn fmt_bool(b: bool) -> &'static str {
    if b { "true" } else { "false" }
}

pub(crate) fn causality_name(c: Causality) -> &'static str {
    match c {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    }
}

pub(crate) fn variability_name(v: crate::interface::Variability) -> &'static str {
    use crate::interface::Variability as V;
    match v {
        V::Constant => "constant",
        V::Fixed => "fixed",
        V::Tunable => "tunable",
        V::Discrete => "discrete",
        V::Continuous => "continuous",
    }
}

pub(crate) fn initial_name(i: Initial) -> &'static str {
    match i {
        Initial::Exact => "exact",
        Initial::Approx => "approx",
        Initial::Calculated => "calculated",
    }
}

pub(crate) fn type_name(t: BaseType) -> &'static str {
    match t {
        BaseType::Real => "Real",
        BaseType::Integer => "Integer",
        BaseType::Boolean => "Boolean",
        BaseType::String => "String",
    }
}

/// The start value of element `i` as an attribute text, if the variable has one.
pub(crate) fn element_start(v: &Var, i: u32) -> Option<String> {
    fn pick<T: Copy>(s: &[T], i: u32) -> Option<T> {
        if s.len() == 1 { Some(s[0]) } else { s.get(i as usize).copied() }
    }
    match v.start {
        Start::None => None,
        Start::Real(s) => pick(s, i).map(fmt_real),
        Start::Integer(s) => pick(s, i).map(|x| x.to_string()),
        Start::Boolean(s) => pick(s, i).map(|b| fmt_bool(b).to_string()),
        Start::String(s) => pick(s, i).map(str::to_string),
    }
}

/// A bound as attribute text: an Integer's bounds are written as integers (xs:int).
pub(crate) fn fmt_bound(v: &Var, x: f64) -> String {
    if v.ty == BaseType::Integer { format!("{}", x as i64) } else { fmt_real(x) }
}

/// The ScalarVariable description of element `i`: [`Var::element_description`], plus the
/// meaning of each value for an Integer used as an enumeration.
pub fn scalar_description(v: &Var, i: u32) -> String {
    let mut d = v.element_description(i);
    if !v.choices.is_empty() {
        let list: Vec<String> =
            v.choices.iter().map(|(value, text)| format!("{value} = {text}")).collect();
        if !d.is_empty() {
            d.push(' ');
        }
        d.push_str(&format!("(values: {})", list.join("; ")));
    }
    wording::render(&d, FmiVersion::Fmi2).into_owned()
}

/// 1-based ScalarVariable index of the first element of each variable, in table order.
pub fn first_indices(iface: &Interface) -> Vec<usize> {
    let mut next = 1usize;
    iface
        .variables
        .iter()
        .map(|v| {
            let first = next;
            next += v.count() as usize;
            first
        })
        .collect()
}

/// The ScalarVariable indices of every element of every input an output depends on
/// (ModelStructure/Outputs `dependencies`), ascending.
pub fn output_dependencies(iface: &Interface, v: &Var) -> Vec<usize> {
    let first = first_indices(iface);
    let mut deps: Vec<usize> = iface
        .variables
        .iter()
        .enumerate()
        .filter(|(_, w)| v.depends_on.contains(&w.name))
        .flat_map(|(j, w)| first[j]..first[j] + w.count() as usize)
        .collect();
    deps.sort_unstable();
    deps
}

fn join(indices: &[usize]) -> String {
    indices.iter().map(usize::to_string).collect::<Vec<_>>().join(" ")
}

/// Writes modelDescription.xml for `iface` after [`validate`]-ing it. `generation_date`, if
/// given, must be `YYYY-MM-DDThh:mm:ssZ`; leave it `None` for reproducible output.
pub fn model_description_xml(
    iface: &Interface,
    generation_date: Option<&str>,
) -> Result<String, DescriptionError> {
    validate(iface)?;
    if let Some(date) = generation_date {
        validate_date(date)?;
    }
    render(|w| write_document(w, iface, generation_date, &FMI2))
}

pub(crate) type W = Writer<Vec<u8>>;

/// The text `write` produces, indented by two spaces, with a final newline (both versions).
pub(crate) fn render(
    write: impl FnOnce(&mut W) -> io::Result<()>,
) -> Result<String, DescriptionError> {
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    write(&mut w).map_err(|e| DescriptionError::Write { message: e.to_string() })?;
    let mut bytes = w.into_inner();
    bytes.push(b'\n');
    String::from_utf8(bytes).map_err(|e| DescriptionError::Write { message: e.to_string() })
}

/// The attributes of `<fmiModelDescription>` that both versions write, in order: the
/// version, the model name, its identity (`guid` in FMI 2.0, `instantiationToken` in FMI
/// 3.0), description, author, version, generation tool and date, naming convention.
pub(crate) fn root_attributes<'a>(
    iface: &'a Interface,
    fmi_version: &'a str,
    identity: (&'a str, &'a str),
    description: &'a str,
    generation_date: Option<&'a str>,
) -> Vec<(&'a str, &'a str)> {
    let mut attrs = vec![
        ("fmiVersion", fmi_version),
        ("modelName", iface.model_name),
        identity,
        ("description", description),
        ("author", iface.author),
        ("version", iface.version),
        ("generationTool", GENERATION_TOOL),
    ];
    if let Some(date) = generation_date {
        attrs.push(("generationDateAndTime", date));
    }
    attrs.push(("variableNamingConvention", "structured"));
    attrs
}

/// What one FMI version writes its own way into the document both versions lay out alike
/// ([`write_document`]): its capability element and its variables and structure.
pub(crate) struct Sections {
    pub version: FmiVersion,
    pub co_simulation: fn(&mut W, &str, &Capabilities) -> io::Result<()>,
    pub model_variables: fn(&mut W, &Interface) -> io::Result<()>,
    pub model_structure: fn(&mut W, &Interface) -> io::Result<()>,
}

/// The FMI 2.0 sections.
const FMI2: Sections = Sections {
    version: FmiVersion::Fmi2,
    co_simulation: write_co_simulation,
    model_variables: write_model_variables,
    model_structure: write_model_structure,
};

/// The document of either version: the declaration, `<fmiModelDescription>` with the
/// version's identity (`guid` and `numberOfEventIndicators` in FMI 2.0, `instantiationToken`
/// in FMI 3.0) and its children in the order both schemas give: the interface type, units,
/// log categories, default experiment, variables, structure.
pub(crate) fn write_document(
    w: &mut W,
    iface: &Interface,
    generation_date: Option<&str>,
    sections: &Sections,
) -> io::Result<()> {
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let description = wording::render(iface.description, sections.version);
    let (fmi_version, identity_name, identity) = match sections.version {
        FmiVersion::Fmi2 => ("2.0", "guid", iface.guid()),
        FmiVersion::Fmi3 => ("3.0", "instantiationToken", iface.instantiation_token()),
    };
    let mut attrs = root_attributes(
        iface,
        fmi_version,
        (identity_name, &identity),
        &description,
        generation_date,
    );
    if sections.version == FmiVersion::Fmi2 {
        attrs.push(("numberOfEventIndicators", "0"));
    }
    w.create_element("fmiModelDescription").with_attributes(attrs).write_inner_content(|w| {
        (sections.co_simulation)(w, iface.model_identifier, &iface.capabilities)?;
        write_unit_definitions(w, iface)?;
        write_log_categories(w, iface)?;
        write_default_experiment(w, iface)?;
        (sections.model_variables)(w, iface)?;
        (sections.model_structure)(w, iface)
    })?;
    Ok(())
}

fn write_co_simulation(w: &mut W, model_identifier: &str, c: &Capabilities) -> io::Result<()> {
    let order = c.max_output_derivative_order.to_string();
    w.create_element("CoSimulation")
        .with_attributes([
            ("modelIdentifier", model_identifier),
            ("needsExecutionTool", fmt_bool(c.needs_execution_tool)),
            (
                "canHandleVariableCommunicationStepSize",
                fmt_bool(c.can_handle_variable_communication_step_size),
            ),
            ("canInterpolateInputs", fmt_bool(c.can_interpolate_inputs)),
            ("maxOutputDerivativeOrder", order.as_str()),
            ("canRunAsynchronuously", fmt_bool(c.can_run_asynchronuously)),
            (
                "canBeInstantiatedOnlyOncePerProcess",
                fmt_bool(c.can_be_instantiated_only_once_per_process),
            ),
            (
                "canNotUseMemoryManagementFunctions",
                fmt_bool(c.can_not_use_memory_management_functions),
            ),
            ("canGetAndSetFMUstate", fmt_bool(c.can_get_and_set_fmu_state)),
            ("canSerializeFMUstate", fmt_bool(c.can_serialize_fmu_state)),
            ("providesDirectionalDerivative", fmt_bool(c.provides_directional_derivative)),
        ])
        .write_empty()?;
    Ok(())
}

/// Only the units some variable uses are written, in the order of `iface.units`.
pub(crate) fn write_unit_definitions(w: &mut W, iface: &Interface) -> io::Result<()> {
    let used: Vec<_> = iface
        .units
        .iter()
        .filter(|u| iface.variables.iter().any(|v| v.units.contains(&u.name)))
        .collect();
    if used.is_empty() {
        return Ok(());
    }
    w.create_element("UnitDefinitions").write_inner_content(|w| {
        for u in used {
            let mut base: Vec<(&str, String)> = Vec::new();
            for (key, e) in [
                ("kg", u.kg),
                ("m", u.m),
                ("s", u.s),
                ("A", u.a),
                ("K", u.k),
                ("mol", u.mol),
                ("cd", u.cd),
                ("rad", u.rad),
            ] {
                if e != 0 {
                    base.push((key, e.to_string()));
                }
            }
            if u.factor != 1.0 {
                base.push(("factor", fmt_real(u.factor)));
            }
            if u.offset != 0.0 {
                base.push(("offset", fmt_real(u.offset)));
            }
            w.create_element("Unit").with_attribute(("name", u.name)).write_inner_content(|w| {
                w.create_element("BaseUnit")
                    .with_attributes(base.iter().map(|(k, v)| (*k, v.as_str())))
                    .write_empty()?;
                Ok(())
            })?;
        }
        Ok(())
    })?;
    Ok(())
}

pub(crate) fn write_log_categories(w: &mut W, iface: &Interface) -> io::Result<()> {
    if iface.log_categories.is_empty() {
        return Ok(());
    }
    w.create_element("LogCategories").write_inner_content(|w| {
        for c in iface.log_categories {
            w.create_element("Category")
                .with_attributes([("name", c.name), ("description", c.description)])
                .write_empty()?;
        }
        Ok(())
    })?;
    Ok(())
}

pub(crate) fn write_default_experiment(w: &mut W, iface: &Interface) -> io::Result<()> {
    let e = &iface.default_experiment;
    let mut attrs = vec![("startTime", fmt_real(e.start_time))];
    if let Some(stop) = e.stop_time {
        attrs.push(("stopTime", fmt_real(stop)));
    }
    if let Some(tol) = e.tolerance {
        attrs.push(("tolerance", fmt_real(tol)));
    }
    attrs.push(("stepSize", fmt_real(e.step_size)));
    w.create_element("DefaultExperiment")
        .with_attributes(attrs.iter().map(|(k, v)| (*k, v.as_str())))
        .write_empty()?;
    Ok(())
}

fn write_model_variables(w: &mut W, iface: &Interface) -> io::Result<()> {
    w.create_element("ModelVariables").write_inner_content(|w| {
        for (v, i, vr) in iface.scalars() {
            write_scalar_variable(w, v, i, vr)?;
        }
        Ok(())
    })?;
    Ok(())
}

fn write_scalar_variable(w: &mut W, v: &Var, i: u32, vr: u32) -> io::Result<()> {
    let mut attrs: Vec<(&str, String)> =
        vec![("name", v.element_name(i)), ("valueReference", vr.to_string())];
    let description = scalar_description(v, i);
    if !description.is_empty() {
        attrs.push(("description", description));
    }
    attrs.push(("causality", causality_name(v.causality).to_string()));
    attrs.push(("variability", variability_name(v.variability).to_string()));
    // `initial` is written wherever the combination admits one (validate() has checked that
    // an explicit one is allowed); inputs and the independent variable must not have it.
    let admits_initial =
        allowed_initials(v.causality, v.variability).is_some_and(|a| !a.is_empty());
    if admits_initial && let Some(initial) = v.effective_initial() {
        attrs.push(("initial", initial_name(initial).to_string()));
    }

    let mut type_attrs: Vec<(&str, String)> = Vec::new();
    if let Some(unit) = v.element_unit(i) {
        type_attrs.push(("unit", unit.to_string()));
    }
    if let Some(min) = v.min {
        type_attrs.push(("min", fmt_bound(v, min)));
    }
    if let Some(max) = v.max {
        type_attrs.push(("max", fmt_bound(v, max)));
    }
    if let Some(start) = element_start(v, i) {
        type_attrs.push(("start", start));
    }

    w.create_element("ScalarVariable")
        .with_attributes(attrs.iter().map(|(k, v)| (*k, v.as_str())))
        .write_inner_content(|w| {
            w.create_element(type_name(v.ty))
                .with_attributes(type_attrs.iter().map(|(k, v)| (*k, v.as_str())))
                .write_empty()?;
            Ok(())
        })?;
    Ok(())
}

/// ModelStructure (§2.2.8). Outputs: every output element, with the elements of the inputs
/// named in `depends_on` (empty: no direct feedthrough). InitialUnknowns: outputs with
/// initial approx/calculated and calculated parameters, without a `dependencies` attribute,
/// which by §2.2.8 means "may depend on all knowns" — the table does not record which
/// parameters an initial value is computed from, so nothing narrower would be a true claim.
fn write_model_structure(w: &mut W, iface: &Interface) -> io::Result<()> {
    let first = first_indices(iface);
    let mut outputs: Vec<(usize, String)> = Vec::new();
    let mut initial_unknowns: Vec<usize> = Vec::new();
    for (j, v) in iface.variables.iter().enumerate() {
        let elements = first[j]..first[j] + v.count() as usize;
        if v.causality == Causality::Output {
            let deps = join(&output_dependencies(iface, v));
            outputs.extend(elements.clone().map(|index| (index, deps.clone())));
            if matches!(v.effective_initial(), Some(Initial::Approx | Initial::Calculated)) {
                initial_unknowns.extend(elements.clone());
            }
        }
        if v.causality == Causality::CalculatedParameter {
            initial_unknowns.extend(elements);
        }
    }
    initial_unknowns.sort_unstable();

    w.create_element("ModelStructure").write_inner_content(|w| {
        if !outputs.is_empty() {
            w.create_element("Outputs").write_inner_content(|w| {
                for (index, deps) in &outputs {
                    let index = index.to_string();
                    w.create_element("Unknown")
                        .with_attributes([
                            ("index", index.as_str()),
                            ("dependencies", deps.as_str()),
                        ])
                        .write_empty()?;
                }
                Ok(())
            })?;
        }
        if !initial_unknowns.is_empty() {
            w.create_element("InitialUnknowns").write_inner_content(|w| {
                for index in &initial_unknowns {
                    let index = index.to_string();
                    w.create_element("Unknown")
                        .with_attribute(("index", index.as_str()))
                        .write_empty()?;
                }
                Ok(())
            })?;
        }
        Ok(())
    })?;
    Ok(())
}
