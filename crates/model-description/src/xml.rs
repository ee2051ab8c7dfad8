//! The modelDescription.xml writer (FMI 2.0 Co-Simulation, §2.2 and §4.3.1).
//!
//! Every array element of the table becomes one ScalarVariable (`q[1]`, `q[2]`, …, structured
//! naming convention §2.2.9), in table order, so the 1-based ScalarVariable index used by
//! ModelStructure (§2.2.8) is the element's position in [`Interface::scalars`]. All text goes
//! through quick-xml's attribute escaping; nothing is concatenated into markup by hand.

use crate::interface::{BaseType, Capabilities, Causality, Initial, Interface, Start, Var};
use crate::model_exchange::{
    MeCapabilities, ModelExchange, find, guid_with_me, validate_model_exchange,
};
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

pub(crate) fn fmt_bool(b: bool) -> &'static str {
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

/// Writes the modelDescription.xml of one FMI version for `iface`, with Model Exchange
/// beside Co-Simulation when `model_exchange` is given (see [`crate::model_exchange`]),
/// after validating both (the table by [`validate`]; under FMI 3.0 no table variable may be
/// called [`TIME_NAME`](crate::xml3::TIME_NAME), the independent variable's name).
/// `generation_date`, if given, must be `YYYY-MM-DDThh:mm:ssZ`; leave it `None` for
/// reproducible output.
pub fn model_description_xml_for(
    version: FmiVersion,
    iface: &Interface,
    model_exchange: Option<&ModelExchange>,
    generation_date: Option<&str>,
) -> Result<String, DescriptionError> {
    let sections = match version {
        FmiVersion::Fmi2 => &FMI2,
        FmiVersion::Fmi3 => &crate::xml3::FMI3,
    };
    write(iface, model_exchange, generation_date, sections)
}

/// The FMI 2.0 Co-Simulation modelDescription.xml ([`model_description_xml_for`]).
pub fn model_description_xml(
    iface: &Interface,
    generation_date: Option<&str>,
) -> Result<String, DescriptionError> {
    model_description_xml_for(FmiVersion::Fmi2, iface, None, generation_date)
}

/// The FMI 2.0 modelDescription.xml, with Model Exchange when `model_exchange` is given
/// ([`model_description_xml_for`]).
pub fn model_description_xml_with_me(
    iface: &Interface,
    model_exchange: Option<&ModelExchange>,
    generation_date: Option<&str>,
) -> Result<String, DescriptionError> {
    model_description_xml_for(FmiVersion::Fmi2, iface, model_exchange, generation_date)
}

/// The FMI 3.0 Co-Simulation modelDescription.xml ([`model_description_xml_for`]).
pub fn model_description_xml3(
    iface: &Interface,
    generation_date: Option<&str>,
) -> Result<String, DescriptionError> {
    model_description_xml_for(FmiVersion::Fmi3, iface, None, generation_date)
}

/// The FMI 3.0 modelDescription.xml, with Model Exchange when `model_exchange` is given
/// ([`model_description_xml_for`]).
pub fn model_description_xml3_with_me(
    iface: &Interface,
    model_exchange: Option<&ModelExchange>,
    generation_date: Option<&str>,
) -> Result<String, DescriptionError> {
    model_description_xml_for(FmiVersion::Fmi3, iface, model_exchange, generation_date)
}

pub(crate) type W = Writer<Vec<u8>>;

/// The document of either version after the checks: the table ([`validate`], then what the
/// version refuses besides), the Model Exchange declaration and the date; its text indented
/// by two spaces, with a final newline.
fn write(
    iface: &Interface,
    model_exchange: Option<&ModelExchange>,
    generation_date: Option<&str>,
    sections: &Sections,
) -> Result<String, DescriptionError> {
    validate(iface)?;
    (sections.check)(iface)?;
    if let Some(me) = model_exchange {
        validate_model_exchange(iface, me)?;
    }
    if let Some(date) = generation_date {
        validate_date(date)?;
    }
    let mut w = Writer::new_with_indent(Vec::new(), b' ', 2);
    write_document(&mut w, iface, model_exchange, generation_date, sections)
        .map_err(|e| DescriptionError::Write { message: e.to_string() })?;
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
/// ([`write_document`]): the attributes of its interface types that the other version does
/// not have (the shared ones: [`write_interface_type`]) and its variables, with the Model
/// Exchange declaration if there is one; and what it refuses of a table beyond [`validate`].
/// The ModelStructure, which differs only in how an entry names its variable, is written by
/// [`crate::structure`] for both.
pub(crate) struct Sections {
    pub version: FmiVersion,
    pub check: fn(&Interface) -> Result<(), DescriptionError>,
    pub model_exchange: fn(&MeCapabilities) -> Vec<(&'static str, String)>,
    pub co_simulation: fn(&Capabilities) -> Vec<(&'static str, String)>,
    pub model_variables: fn(&mut W, &Interface, Option<&ModelExchange>) -> io::Result<()>,
}

/// The FMI 2.0 sections.
const FMI2: Sections = Sections {
    version: FmiVersion::Fmi2,
    check: |_| Ok(()),
    model_exchange: model_exchange_attributes,
    co_simulation: co_simulation_attributes,
    model_variables: write_model_variables,
};

/// The document of either version: the declaration, `<fmiModelDescription>` with the
/// version's identity (`guid` and `numberOfEventIndicators` in FMI 2.0, `instantiationToken`
/// in FMI 3.0) and its children in the order both schemas give: the interface type, units,
/// log categories, default experiment, variables, structure. With a Model Exchange
/// declaration, `<ModelExchange>` comes first (both schemas order it before
/// `<CoSimulation>`) with the same modelIdentifier, and the identity is derived from the
/// declaration too.
pub(crate) fn write_document(
    w: &mut W,
    iface: &Interface,
    me: Option<&ModelExchange>,
    generation_date: Option<&str>,
    sections: &Sections,
) -> io::Result<()> {
    w.write_event(Event::Decl(BytesDecl::new("1.0", Some("UTF-8"), None)))?;
    let description = wording::render(iface.description, sections.version);
    let (fmi_version, identity_name, identity) = match (sections.version, me) {
        (FmiVersion::Fmi2, None) => ("2.0", "guid", iface.guid()),
        (FmiVersion::Fmi2, Some(me)) => ("2.0", "guid", guid_with_me(iface, me)),
        (FmiVersion::Fmi3, None) => ("3.0", "instantiationToken", iface.instantiation_token()),
        (FmiVersion::Fmi3, Some(me)) => (
            "3.0",
            "instantiationToken",
            crate::model_exchange::instantiation_token_with_me(iface, me),
        ),
    };
    let mut attrs = root_attributes(
        iface,
        fmi_version,
        (identity_name, &identity),
        &description,
        generation_date,
    );
    let indicators = me.map_or(0, |me| me.number_of_event_indicators(iface)).to_string();
    if sections.version == FmiVersion::Fmi2 {
        attrs.push(("numberOfEventIndicators", &indicators));
    }
    w.create_element("fmiModelDescription").with_attributes(attrs).write_inner_content(|w| {
        let id = iface.model_identifier;
        if let Some(me) = me {
            let own = (sections.model_exchange)(&me.capabilities);
            let flags = Flags::from(&me.capabilities);
            write_interface_type(w, sections.version, "ModelExchange", id, &flags, &own)?;
        }
        let own = (sections.co_simulation)(&iface.capabilities);
        let flags = Flags::from(&iface.capabilities);
        write_interface_type(w, sections.version, "CoSimulation", id, &flags, &own)?;
        write_unit_definitions(w, iface)?;
        write_log_categories(w, iface)?;
        write_default_experiment(w, iface)?;
        (sections.model_variables)(w, iface, me)?;
        crate::structure::write_model_structure(w, iface, me, sections.version)
    })?;
    Ok(())
}

/// The capability flags that `<ModelExchange>` and `<CoSimulation>` of both versions write
/// (each version in its own spelling and order), as one interface type declares them.
pub(crate) struct Flags {
    pub needs_execution_tool: bool,
    pub once_per_process: bool,
    pub no_memory_management: bool,
    pub get_and_set_state: bool,
    pub serialize_state: bool,
    pub directional: bool,
    /// Adjoint derivatives (FMI 3.0 only): never in Co-Simulation.
    pub adjoint: bool,
}

impl From<&Capabilities> for Flags {
    fn from(c: &Capabilities) -> Flags {
        Flags {
            needs_execution_tool: c.needs_execution_tool,
            once_per_process: c.can_be_instantiated_only_once_per_process,
            no_memory_management: c.can_not_use_memory_management_functions,
            get_and_set_state: c.can_get_and_set_fmu_state,
            serialize_state: c.can_serialize_fmu_state,
            directional: c.provides_directional_derivative,
            adjoint: false,
        }
    }
}

impl From<&MeCapabilities> for Flags {
    fn from(c: &MeCapabilities) -> Flags {
        Flags {
            needs_execution_tool: c.needs_execution_tool,
            once_per_process: c.can_be_instantiated_only_once_per_process,
            no_memory_management: c.can_not_use_memory_management_functions,
            get_and_set_state: c.can_get_and_set_fmu_state,
            serialize_state: c.can_serialize_fmu_state,
            directional: c.provides_directional_derivatives,
            adjoint: c.provides_adjoint_derivatives,
        }
    }
}

/// Writes the interface type `element` (`ModelExchange`, `CoSimulation`) of `version`:
/// `modelIdentifier`, `needsExecutionTool`, then the version's own attributes `own` and the
/// `flags` in the version's order and spelling: FMI 2.0 (§3.3.1, §4.3.1) ends with the flags,
/// including canNotUseMemoryManagementFunctions; FMI 3.0 (§3.4.1, §4.2.1) writes them first,
/// with adjoint derivatives, and provides no per-element dependencies.
pub(crate) fn write_interface_type(
    w: &mut W,
    version: FmiVersion,
    element: &str,
    model_identifier: &str,
    flags: &Flags,
    own: &[(&'static str, String)],
) -> io::Result<()> {
    let own = own.iter().map(|(k, v)| (*k, v.as_str()));
    let head = [
        ("modelIdentifier", model_identifier),
        ("needsExecutionTool", fmt_bool(flags.needs_execution_tool)),
    ];
    let once = ("canBeInstantiatedOnlyOncePerProcess", fmt_bool(flags.once_per_process));
    let element = w.create_element(element);
    match version {
        FmiVersion::Fmi2 => element.with_attributes(head.into_iter().chain(own).chain([
            once,
            ("canNotUseMemoryManagementFunctions", fmt_bool(flags.no_memory_management)),
            ("canGetAndSetFMUstate", fmt_bool(flags.get_and_set_state)),
            ("canSerializeFMUstate", fmt_bool(flags.serialize_state)),
            ("providesDirectionalDerivative", fmt_bool(flags.directional)),
        ])),
        FmiVersion::Fmi3 => element.with_attributes(
            head.into_iter()
                .chain([
                    once,
                    ("canGetAndSetFMUState", fmt_bool(flags.get_and_set_state)),
                    ("canSerializeFMUState", fmt_bool(flags.serialize_state)),
                    ("providesDirectionalDerivatives", fmt_bool(flags.directional)),
                    ("providesAdjointDerivatives", fmt_bool(flags.adjoint)),
                    ("providesPerElementDependencies", "false"),
                ])
                .chain(own),
        ),
    }
    .write_empty()?;
    Ok(())
}

/// What FMI 2.0's `<ModelExchange>` (§3.3.1) says beyond [`write_interface_type`].
fn model_exchange_attributes(c: &MeCapabilities) -> Vec<(&'static str, String)> {
    let not_needed = !c.needs_completed_integrator_step;
    vec![("completedIntegratorStepNotNeeded", fmt_bool(not_needed).to_string())]
}

/// What FMI 2.0's `<CoSimulation>` (§4.3.1) says beyond [`write_interface_type`].
fn co_simulation_attributes(c: &Capabilities) -> Vec<(&'static str, String)> {
    vec![
        (
            "canHandleVariableCommunicationStepSize",
            fmt_bool(c.can_handle_variable_communication_step_size).to_string(),
        ),
        ("canInterpolateInputs", fmt_bool(c.can_interpolate_inputs).to_string()),
        ("maxOutputDerivativeOrder", c.max_output_derivative_order.to_string()),
        ("canRunAsynchronuously", fmt_bool(c.can_run_asynchronuously).to_string()),
    ]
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
            for (key, e) in u.base_exponents() {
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

fn write_model_variables(
    w: &mut W,
    iface: &Interface,
    me: Option<&ModelExchange>,
) -> io::Result<()> {
    let first = first_indices(iface);
    // The 1-based index of the first element of the state a variable is the derivative of.
    let state_first = |v: &Var| {
        let state = me?.state_of(v.name)?;
        find(iface, state).map(|(j, _)| first[j])
    };
    w.create_element("ModelVariables").write_inner_content(|w| {
        for (v, i, vr) in iface.scalars() {
            let derivative = state_first(v).map(|f| f + i as usize);
            write_scalar_variable(w, v, i, vr, derivative)?;
        }
        Ok(())
    })?;
    Ok(())
}

/// The attributes a variable of either version begins with: `name`, `valueReference`,
/// `description` (if any), `causality`, `variability` and `initial` wherever the
/// combination admits one (validate() has checked that an explicit one is allowed; inputs
/// and the independent variable must not have it).
pub(crate) fn variable_attributes(
    v: &Var,
    name: String,
    vr: u32,
    description: String,
) -> Vec<(&'static str, String)> {
    let mut attrs = vec![("name", name), ("valueReference", vr.to_string())];
    if !description.is_empty() {
        attrs.push(("description", description));
    }
    attrs.push(("causality", causality_name(v.causality).to_string()));
    attrs.push(("variability", variability_name(v.variability).to_string()));
    let admits_initial =
        allowed_initials(v.causality, v.variability).is_some_and(|a| !a.is_empty());
    if admits_initial && let Some(initial) = v.effective_initial() {
        attrs.push(("initial", initial_name(initial).to_string()));
    }
    attrs
}

/// Appends the attributes of a variable's values, each where it has one: `unit`, `min`,
/// `max`, `start` and `derivative` (the state's index or value reference).
pub(crate) fn push_value_attributes(
    attrs: &mut Vec<(&'static str, String)>,
    v: &Var,
    unit: Option<&str>,
    start: Option<String>,
    derivative: Option<impl ToString>,
) {
    if let Some(unit) = unit {
        attrs.push(("unit", unit.to_string()));
    }
    if let Some(min) = v.min {
        attrs.push(("min", fmt_bound(v, min)));
    }
    if let Some(max) = v.max {
        attrs.push(("max", fmt_bound(v, max)));
    }
    if let Some(start) = start {
        attrs.push(("start", start));
    }
    if let Some(state) = derivative {
        attrs.push(("derivative", state.to_string()));
    }
}

/// One ScalarVariable; `derivative`: the index of the state this element is the derivative of.
fn write_scalar_variable(
    w: &mut W,
    v: &Var,
    i: u32,
    vr: u32,
    derivative: Option<usize>,
) -> io::Result<()> {
    let attrs = variable_attributes(v, v.element_name(i), vr, scalar_description(v, i));
    let mut type_attrs = Vec::new();
    push_value_attributes(&mut type_attrs, v, v.element_unit(i), element_start(v, i), derivative);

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
