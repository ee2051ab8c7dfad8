//! The FMI 3.0 modelDescription.xml writer (Co-Simulation, FMI 3.0 §2.4 and §4.2), from the
//! same [`Interface`] table as the FMI 2.0 writer ([`crate::xml`]).
//!
//! What differs from FMI 2.0:
//! - A table array is one array variable (`<Float64 name="tau">` with `<Dimension
//!   start="4"/>`, §2.4.7.4), with one start value per element, space-separated (§2.4.7.5);
//!   a String array has one `<Start value="…"/>` per element.
//! - Types are `Float64`, `Int32`, `Boolean`, `String` (the FMI 2.0 Real, Integer, Boolean,
//!   String). The `unit` of an array applies to all of its elements; an array whose
//!   elements have different units (e.g. `[N, N.m, N.m, N.m]`) carries no `unit` attribute,
//!   and its description lists each element's unit.
//! - Value references are unique across the FMU (see [`crate::fmi3_vr_of_index`]):
//!   `time` (the independent variable FMI 3.0 requires) is 0, `variables[i]` is `i + 1`.
//! - `ModelStructure` lists `<Output>` and `<InitialUnknown>` elements by value reference;
//!   with `providesPerElementDependencies="false"` an array output depends on whole arrays
//!   (§2.4.8), exactly the table's `depends_on`.
//! - The token is [`Interface::instantiation_token`].
//!
//! - Model Exchange (with a [`ModelExchange`] declaration, see [`crate::model_exchange`]):
//!   `<ModelExchange>` (§3.4.1) before `<CoSimulation>`, `derivative` as the state's value
//!   reference, `<ContinuousStateDerivative>` per derivative variable and `<EventIndicator>`
//!   per event-indicator variable in ModelStructure; no `numberOfEventIndicators`.
//!
//! Per-element descriptions (the table's `element_notes`) are joined into the one
//! description of the array, as `[1] q1: base translation; [2] …`.

use crate::interface::{
    BaseType, Capabilities, FMI3_TIME_VR, Interface, Start, Var, fmi3_vr_of_index,
};
use crate::model_exchange::{MeCapabilities, ModelExchange, find};
use crate::package::FmiVersion;
use crate::validate::DescriptionError;
use crate::wording;
// The document's layout and checks, the unit definitions, log categories, default
// experiment, root attributes and a variable's common attributes are the same in FMI 2.0
// and FMI 3.0: written once, in `crate::xml`; the ModelStructure in `crate::structure`.
use crate::xml::{
    Sections, W, element_start, fmt_bool, push_value_attributes, variable_attributes,
};
use std::io;

/// The name of the independent variable of every FMI 3.0 FMU of this project.
pub const TIME_NAME: &str = "time";

/// The FMI 3.0 element name of a base type.
pub fn fmi3_type_name(t: BaseType) -> &'static str {
    match t {
        BaseType::Real => "Float64",
        BaseType::Integer => "Int32",
        BaseType::Boolean => "Boolean",
        BaseType::String => "String",
    }
}

/// The one unit of a variable, if all of its elements have the same one.
pub fn common_unit(v: &Var) -> Option<&'static str> {
    let first = v.element_unit(0)?;
    (0..v.count()).all(|i| v.element_unit(i) == Some(first)).then_some(first)
}

/// The start values of every element, space-separated (not for String variables, whose
/// starts are child elements), if the variable has start values.
pub fn start_list(v: &Var) -> Option<String> {
    if matches!(v.start, Start::None | Start::String(_)) {
        return None;
    }
    let values: Option<Vec<String>> = (0..v.count()).map(|i| element_start(v, i)).collect();
    values.map(|v| v.join(" "))
}

/// The description of the FMI 3.0 variable: the table's description, the meaning of each
/// value of an enumeration-like Integer, and, for an array, each element's note and (where
/// the elements' units differ) unit.
pub fn variable_description(v: &Var) -> String {
    let mut d = v.description.to_string();
    let push = |d: &mut String, text: &str| {
        if !d.is_empty() {
            d.push(' ');
        }
        d.push_str(text);
    };
    if !v.choices.is_empty() {
        let list: Vec<String> =
            v.choices.iter().map(|(value, text)| format!("{value} = {text}")).collect();
        push(&mut d, &format!("(values: {})", list.join("; ")));
    }
    let per_element_units = !v.units.is_empty() && common_unit(v).is_none();
    if v.len > 0 && (!v.element_notes.is_empty() || per_element_units) {
        let elements: Vec<String> = (0..v.count())
            .map(|i| {
                let note = v.element_notes.get(i as usize).copied().unwrap_or("");
                let unit = if per_element_units { v.element_unit(i) } else { None };
                match (note.is_empty(), unit) {
                    (false, Some(u)) => format!("[{}] {note} ({u})", i + 1),
                    (false, None) => format!("[{}] {note}", i + 1),
                    (true, Some(u)) => format!("[{}] {u}", i + 1),
                    (true, None) => format!("[{}]", i + 1),
                }
            })
            .collect();
        push(&mut d, &format!("Elements: {}.", elements.join("; ")));
    }
    wording::render(&d, FmiVersion::Fmi3).into_owned()
}

/// The FMI 3.0 value references of the inputs an output depends on (ModelStructure/Output
/// `dependencies`), ascending.
pub fn output_dependencies3(iface: &Interface, v: &Var) -> Vec<u32> {
    iface
        .variables
        .iter()
        .enumerate()
        .filter(|(_, w)| v.depends_on.contains(&w.name))
        .map(|(j, _)| fmi3_vr_of_index(j))
        .collect()
}

/// The FMI 3.0 sections of the document both versions lay out alike.
pub(crate) const FMI3: Sections = Sections {
    version: FmiVersion::Fmi3,
    check: |iface| match iface.variables.iter().any(|v| v.name == TIME_NAME) {
        true => Err(DescriptionError::DuplicateVariable { name: TIME_NAME.to_string() }),
        false => Ok(()),
    },
    model_exchange: model_exchange_attributes,
    co_simulation: co_simulation_attributes,
    model_variables: write_model_variables,
};

/// What FMI 3.0's `<ModelExchange>` (§3.4.1) says beyond [`crate::xml::write_interface_type`].
fn model_exchange_attributes(c: &MeCapabilities) -> Vec<(&'static str, String)> {
    vec![
        ("needsCompletedIntegratorStep", fmt_bool(c.needs_completed_integrator_step).to_string()),
        (
            "providesEvaluateDiscreteStates",
            fmt_bool(c.provides_evaluate_discrete_states).to_string(),
        ),
    ]
}

/// What FMI 3.0's `<CoSimulation>` (§4.2.1) says beyond [`crate::xml::write_interface_type`]: the FMI
/// 3.0 features this runtime does not provide (intermediate update, early return, event
/// mode) are written as `false` explicitly.
fn co_simulation_attributes(c: &Capabilities) -> Vec<(&'static str, String)> {
    let no = |name| (name, "false".to_string());
    vec![
        (
            "canHandleVariableCommunicationStepSize",
            fmt_bool(c.can_handle_variable_communication_step_size).to_string(),
        ),
        ("maxOutputDerivativeOrder", c.max_output_derivative_order.to_string()),
        no("providesIntermediateUpdate"),
        no("mightReturnEarlyFromDoStep"),
        no("canReturnEarlyAfterIntermediateUpdate"),
        no("hasEventMode"),
        no("providesEvaluateDiscreteStates"),
    ]
}

fn write_model_variables(
    w: &mut W,
    iface: &Interface,
    me: Option<&ModelExchange>,
) -> io::Result<()> {
    w.create_element("ModelVariables").write_inner_content(|w| {
        let time_vr = FMI3_TIME_VR.to_string();
        w.create_element("Float64")
            .with_attributes([
                ("name", TIME_NAME),
                ("valueReference", time_vr.as_str()),
                ("description", "Simulation time"),
                ("causality", "independent"),
                ("variability", "continuous"),
            ])
            .write_empty()?;
        for (i, v) in iface.variables.iter().enumerate() {
            let state = me.and_then(|me| me.state_of(v.name)).and_then(|s| find(iface, s));
            write_variable(w, v, fmi3_vr_of_index(i), state.map(|(j, _)| fmi3_vr_of_index(j)))?;
        }
        Ok(())
    })?;
    Ok(())
}

/// One variable; `derivative`: the value reference of the state it is the derivative of.
fn write_variable(w: &mut W, v: &Var, vr: u32, derivative: Option<u32>) -> io::Result<()> {
    // As in FMI 2.0, but the type's attributes are the variable's own.
    let mut attrs = variable_attributes(v, v.name.to_string(), vr, variable_description(v));
    push_value_attributes(&mut attrs, v, common_unit(v), start_list(v), derivative);
    let string_starts: Vec<String> = match v.start {
        Start::String(_) => (0..v.count()).filter_map(|i| element_start(v, i)).collect(),
        _ => Vec::new(),
    };
    let element = w
        .create_element(fmi3_type_name(v.ty))
        .with_attributes(attrs.iter().map(|(k, v)| (*k, v.as_str())));
    if v.len == 0 && string_starts.is_empty() {
        element.write_empty()?;
        return Ok(());
    }
    element.write_inner_content(|w| {
        // The schema's order: Dimension (of every arrayable variable), then the String's
        // Start elements.
        if v.len > 0 {
            let n = v.len.to_string();
            w.create_element("Dimension").with_attribute(("start", n.as_str())).write_empty()?;
        }
        for s in &string_starts {
            w.create_element("Start").with_attribute(("value", s.as_str())).write_empty()?;
        }
        Ok(())
    })?;
    Ok(())
}
