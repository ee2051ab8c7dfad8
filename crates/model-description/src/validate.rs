//! Consistency checks of an [`Interface`] table before anything is written from it.
//!
//! The rules are those of FMI 2.0 §2.2.7 (causality/variability/initial combinations, which
//! variables need or must not have a start value, continuous variables are Real) and §2.2.8
//! (ModelStructure dependencies refer to inputs), plus the table's own conventions: a list of
//! units, start values or element notes has 0, 1 or one entry per element; unit names refer
//! to the interface's [`Unit`](crate::Unit) list; `min ≤ start ≤ max`.

use crate::interface::{BaseType, Causality, Initial, Interface, Start, Var, Variability};
use crate::wording::unknown_placeholder;
use std::collections::HashSet;

/// Why an interface table cannot be written as a modelDescription.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum DescriptionError {
    #[error(
        "modelIdentifier {identifier:?} is not a C identifier (it names the .so and prefixes nothing else)"
    )]
    BadModelIdentifier { identifier: String },
    #[error(
        "variable name {name:?} is not a structured FMI name (letters, digits, '_', '.'; not starting with a digit)"
    )]
    BadVariableName { name: String },
    #[error("variable name {name:?} is used twice")]
    DuplicateVariable { name: String },
    #[error("unit {name:?} is defined twice")]
    DuplicateUnit { name: String },
    #[error("log category {name:?} is defined twice")]
    DuplicateLogCategory { name: String },
    #[error("variable {variable:?}: {what} has {given} entries, expected 0, 1 or {elements}")]
    BadCount { variable: String, what: &'static str, given: usize, elements: u32 },
    #[error(
        "variable {variable:?}: {what} has {given} entries, expected 0 or {elements} (one per element)"
    )]
    BadNoteCount { variable: String, what: &'static str, given: usize, elements: u32 },
    #[error("variable {variable:?}: unit {unit:?} is not in the interface's unit list")]
    UnknownUnit { variable: String, unit: String },
    #[error("variable {variable:?}: only Real variables have units in FMI 2.0")]
    UnitOnNonReal { variable: String },
    #[error("variable {variable:?}: start values of type {found:?} for a {expected:?} variable")]
    StartTypeMismatch { variable: String, expected: BaseType, found: BaseType },
    #[error(
        "variable {variable:?}: causality {causality:?} and variability {variability:?} cannot be combined (FMI 2.0 §2.2.7)"
    )]
    BadCombination { variable: String, causality: Causality, variability: Variability },
    #[error("variable {variable:?}: a {ty:?} variable cannot be continuous (FMI 2.0 §2.2.7)")]
    ContinuousNonReal { variable: String, ty: BaseType },
    #[error(
        "variable {variable:?}: initial={initial:?} is not allowed with causality {causality:?} and variability {variability:?} (FMI 2.0 §2.2.7)"
    )]
    BadInitial {
        variable: String,
        initial: Initial,
        causality: Causality,
        variability: Variability,
    },
    #[error("variable {variable:?}: a start value is required (input, or initial exact/approx)")]
    MissingStart { variable: String },
    #[error(
        "variable {variable:?}: a start value is forbidden (initial calculated, or independent)"
    )]
    ForbiddenStart { variable: String },
    #[error(
        "{text_of}: {{{placeholder}}} is not a placeholder of model_description::wording::TERMS"
    )]
    UnknownPlaceholder { text_of: String, placeholder: String },
    #[error("variable {variable:?}: depends_on is only meaningful for outputs")]
    DependsOnNotOutput { variable: String },
    #[error("variable {variable:?}: depends on {name:?}, which is not a variable")]
    UnknownDependency { variable: String, name: String },
    #[error("variable {variable:?}: depends on {name:?}, which is not an input")]
    DependencyNotInput { variable: String, name: String },
    #[error("variable {variable:?}: {what} is not a finite number")]
    NotFinite { variable: String, what: &'static str },
    #[error("variable {variable:?}: min {min} > max {max}")]
    MinAboveMax { variable: String, min: f64, max: f64 },
    #[error("variable {variable:?}: start {start} is outside [{min}, {max}]")]
    StartOutOfRange { variable: String, start: f64, min: f64, max: f64 },
    #[error("variable {variable:?}: min/max of an Integer must be whole numbers within i32")]
    NonIntegerBound { variable: String },
    #[error("variable {variable:?}: {ty:?} variables have no min/max in FMI 2.0")]
    BoundsOnNonNumeric { variable: String, ty: BaseType },
    #[error("variable {variable:?}: choices are only for Integer variables")]
    ChoicesOnNonInteger { variable: String },
    #[error("variable {variable:?}: choice value {value} is listed twice")]
    DuplicateChoice { variable: String, value: i32 },
    #[error("variable {variable:?}: start {start} is not one of the listed choices")]
    StartNotAChoice { variable: String, start: i32 },
    #[error("default experiment: {what}")]
    BadDefaultExperiment { what: &'static str },
    #[error("generationDateAndTime {given:?} is not of the form YYYY-MM-DDThh:mm:ssZ")]
    BadDate { given: String },
    #[error("Model Exchange: the {role} {variable:?} is not a variable of the table")]
    MeUnknownVariable { role: &'static str, variable: String },
    #[error(
        "Model Exchange: the {role} {variable:?} must be a continuous Real local or output, not a {variability:?} {causality:?} {ty:?} (FMI 2.0 §2.2.7, FMI 3.0 §2.4.7)"
    )]
    MeNotContinuousUnknown {
        role: &'static str,
        variable: String,
        ty: BaseType,
        causality: Causality,
        variability: Variability,
    },
    #[error("Model Exchange: {variable:?} is declared as a state twice")]
    MeStateTwice { variable: String },
    #[error("Model Exchange: {variable:?} is declared as the derivative of two states")]
    MeDerivativeTwice { variable: String },
    #[error("Model Exchange: {variable:?} is declared as its own derivative")]
    MeOwnDerivative { variable: String },
    #[error(
        "Model Exchange: {variable:?} has {elements} elements, but {of:?} has {expected} (element i must correspond to element i)"
    )]
    MeLengthMismatch { variable: String, of: String, elements: u32, expected: u32 },
    #[error(
        "Model Exchange: {variable:?} depends on {on:?}, which is not a declared state{}",
        if *inputs_allowed { " or an input" } else { " (an output's inputs are its depends_on)" }
    )]
    MeBadDependency { variable: String, on: String, inputs_allowed: bool },
    #[error(
        "Model Exchange: {variable:?} depends on element {element} of {on:?}, which has elements 1 to {elements} (or lists it twice)"
    )]
    MeBadElement { variable: String, on: String, element: u32, elements: u32 },
    #[error(
        "Model Exchange: {variable:?} lists {rows} rows of dependencies on {on:?}, one per element expected ({elements})"
    )]
    MeRowCount { variable: String, on: String, rows: usize, elements: u32 },
    #[error("Model Exchange: {variable:?} lists its dependency on {on:?} twice")]
    MeDependencyTwice { variable: String, on: String },
    #[error("Model Exchange: {variable:?} is declared as an event indicator twice")]
    MeEventIndicatorTwice { variable: String },
    #[error(
        "Model Exchange: the dependencies of {variable:?} are declared, but it is not an output"
    )]
    MeNotAnOutput { variable: String },
    #[error("Model Exchange: the dependencies of the output {variable:?} are declared twice")]
    MeOutputTwice { variable: String },
    #[error("writing the XML failed: {message}")]
    Write { message: String },
}

/// The `initial` values FMI 2.0 §2.2.7 allows for a causality/variability combination, the
/// default first. `None`: the combination itself is invalid. `Some(&[])`: valid, but no
/// `initial` attribute may be given (inputs, the independent variable).
pub const fn allowed_initials(
    causality: Causality,
    variability: Variability,
) -> Option<&'static [Initial]> {
    use Causality as C;
    use Initial::{Approx, Calculated, Exact};
    use Variability as V;
    match (causality, variability) {
        (C::Parameter, V::Fixed | V::Tunable) => Some(&[Exact]),
        (C::CalculatedParameter, V::Fixed | V::Tunable) => Some(&[Calculated, Approx]),
        (C::Input, V::Discrete | V::Continuous) => Some(&[]),
        (C::Output | C::Local, V::Constant) => Some(&[Exact]),
        (C::Output | C::Local, V::Discrete | V::Continuous) => Some(&[Calculated, Exact, Approx]),
        (C::Local, V::Fixed | V::Tunable) => Some(&[Calculated, Approx]),
        (C::Independent, V::Continuous) => Some(&[]),
        _ => None,
    }
}

/// Number of start values given (0 for [`Start::None`]) and their base type.
pub(crate) fn start_shape(start: &Start) -> (usize, Option<BaseType>) {
    match start {
        Start::None => (0, None),
        Start::Real(v) => (v.len(), Some(BaseType::Real)),
        Start::Integer(v) => (v.len(), Some(BaseType::Integer)),
        Start::Boolean(v) => (v.len(), Some(BaseType::Boolean)),
        Start::String(v) => (v.len(), Some(BaseType::String)),
    }
}

fn is_c_identifier(s: &str) -> bool {
    let mut chars = s.chars();
    matches!(chars.next(), Some(c) if c.is_ascii_alphabetic() || c == '_')
        && chars.all(|c| c.is_ascii_alphanumeric() || c == '_')
}

/// A structured name without array indices (those are added per element): dot-separated
/// identifiers, FMI 2.0 §2.2.9 `bname` without the quoted form.
fn is_structured_base_name(s: &str) -> bool {
    !s.is_empty() && s.split('.').all(is_c_identifier)
}

/// Checks the whole table; the first problem found is returned.
pub fn validate(iface: &Interface) -> Result<(), DescriptionError> {
    if !is_c_identifier(iface.model_identifier) {
        return Err(DescriptionError::BadModelIdentifier {
            identifier: iface.model_identifier.to_string(),
        });
    }
    let mut unit_names = HashSet::new();
    for u in iface.units {
        if !unit_names.insert(u.name) {
            return Err(DescriptionError::DuplicateUnit { name: u.name.to_string() });
        }
    }
    let mut categories = HashSet::new();
    for c in iface.log_categories {
        if !categories.insert(c.name) {
            return Err(DescriptionError::DuplicateLogCategory { name: c.name.to_string() });
        }
    }
    validate_default_experiment(iface)?;
    validate_wording(iface)?;

    let mut names = HashSet::new();
    for v in iface.variables {
        if !is_structured_base_name(v.name) {
            return Err(DescriptionError::BadVariableName { name: v.name.to_string() });
        }
        if !names.insert(v.name) {
            return Err(DescriptionError::DuplicateVariable { name: v.name.to_string() });
        }
        validate_var(iface, v, &unit_names)?;
    }
    Ok(())
}

/// Every table text that a writer renders per FMI version ([`crate::wording`]) uses only
/// known placeholders.
fn validate_wording(iface: &Interface) -> Result<(), DescriptionError> {
    let check = |text_of: &dyn Fn() -> String, text: &str| match unknown_placeholder(text) {
        Some(placeholder) => {
            Err(DescriptionError::UnknownPlaceholder { text_of: text_of(), placeholder })
        }
        None => Ok(()),
    };
    check(&|| "the model's description".to_string(), iface.description)?;
    for r in iface.step_refusals {
        check(&|| "a step refusal's cause".to_string(), r.cause)?;
    }
    for v in iface.variables {
        let of = || format!("variable {:?}", v.name);
        check(&of, v.description)?;
        for text in v.element_notes.iter().chain(v.choices.iter().map(|(_, t)| t)) {
            check(&of, text)?;
        }
    }
    Ok(())
}

fn validate_default_experiment(iface: &Interface) -> Result<(), DescriptionError> {
    let e = &iface.default_experiment;
    let bad = |what| Err(DescriptionError::BadDefaultExperiment { what });
    if !e.start_time.is_finite() {
        return bad("startTime is not finite");
    }
    if !(e.step_size.is_finite() && e.step_size > 0.0) {
        return bad("stepSize must be finite and positive");
    }
    if let Some(stop) = e.stop_time
        && !(stop.is_finite() && stop > e.start_time)
    {
        return bad("stopTime must be finite and after startTime");
    }
    if let Some(tol) = e.tolerance
        && !(tol.is_finite() && tol > 0.0)
    {
        return bad("tolerance must be finite and positive");
    }
    Ok(())
}

fn validate_var(
    iface: &Interface,
    v: &Var,
    unit_names: &HashSet<&str>,
) -> Result<(), DescriptionError> {
    let variable = || v.name.to_string();
    let n = v.count();
    let count_ok = |given: usize| given == 0 || given == 1 || given == n as usize;

    // Combination and initial (FMI 2.0 §2.2.7).
    let Some(allowed) = allowed_initials(v.causality, v.variability) else {
        return Err(DescriptionError::BadCombination {
            variable: variable(),
            causality: v.causality,
            variability: v.variability,
        });
    };
    if v.variability == Variability::Continuous && v.ty != BaseType::Real {
        return Err(DescriptionError::ContinuousNonReal { variable: variable(), ty: v.ty });
    }
    if let Some(initial) = v.initial
        && !allowed.contains(&initial)
    {
        return Err(DescriptionError::BadInitial {
            variable: variable(),
            initial,
            causality: v.causality,
            variability: v.variability,
        });
    }

    // Units.
    if !count_ok(v.units.len()) {
        return Err(DescriptionError::BadCount {
            variable: variable(),
            what: "units",
            given: v.units.len(),
            elements: n,
        });
    }
    if !v.units.is_empty() && v.ty != BaseType::Real {
        return Err(DescriptionError::UnitOnNonReal { variable: variable() });
    }
    if let Some(unit) = v.units.iter().find(|u| !unit_names.contains(*u)) {
        return Err(DescriptionError::UnknownUnit { variable: variable(), unit: unit.to_string() });
    }

    // Element notes: one per element, or none (a note shared by all belongs in the description).
    if !(v.element_notes.is_empty() || v.element_notes.len() == n as usize) {
        return Err(DescriptionError::BadNoteCount {
            variable: variable(),
            what: "element_notes",
            given: v.element_notes.len(),
            elements: n,
        });
    }

    // Start values: shape, type, required/forbidden.
    let (given, start_ty) = start_shape(&v.start);
    if !count_ok(given) {
        return Err(DescriptionError::BadCount {
            variable: variable(),
            what: "start",
            given,
            elements: n,
        });
    }
    if let Some(found) = start_ty
        && found != v.ty
    {
        return Err(DescriptionError::StartTypeMismatch {
            variable: variable(),
            expected: v.ty,
            found,
        });
    }
    let initial = v.effective_initial();
    let forbidden = initial == Some(Initial::Calculated) || v.causality == Causality::Independent;
    let required = v.causality == Causality::Input
        || matches!(initial, Some(Initial::Exact | Initial::Approx));
    if forbidden && given > 0 {
        return Err(DescriptionError::ForbiddenStart { variable: variable() });
    }
    if required && given == 0 {
        return Err(DescriptionError::MissingStart { variable: variable() });
    }

    // Dependencies (ModelStructure/Outputs).
    if !v.depends_on.is_empty() && v.causality != Causality::Output {
        return Err(DescriptionError::DependsOnNotOutput { variable: variable() });
    }
    for &name in v.depends_on {
        match iface.variables.iter().find(|w| w.name == name) {
            None => {
                return Err(DescriptionError::UnknownDependency {
                    variable: variable(),
                    name: name.to_string(),
                });
            }
            Some(w) if w.causality != Causality::Input => {
                return Err(DescriptionError::DependencyNotInput {
                    variable: variable(),
                    name: name.to_string(),
                });
            }
            Some(_) => {}
        }
    }

    validate_bounds(v)?;
    validate_choices(v)
}

fn validate_bounds(v: &Var) -> Result<(), DescriptionError> {
    let variable = || v.name.to_string();
    if (v.min.is_some() || v.max.is_some()) && matches!(v.ty, BaseType::Boolean | BaseType::String)
    {
        return Err(DescriptionError::BoundsOnNonNumeric { variable: variable(), ty: v.ty });
    }
    for (what, bound) in [("min", v.min), ("max", v.max)] {
        if let Some(b) = bound {
            if !b.is_finite() {
                return Err(DescriptionError::NotFinite { variable: variable(), what });
            }
            if v.ty == BaseType::Integer
                && (b.fract() != 0.0 || b < i32::MIN as f64 || b > i32::MAX as f64)
            {
                return Err(DescriptionError::NonIntegerBound { variable: variable() });
            }
        }
    }
    let (min, max) = (v.min.unwrap_or(f64::NEG_INFINITY), v.max.unwrap_or(f64::INFINITY));
    if min > max {
        return Err(DescriptionError::MinAboveMax { variable: variable(), min, max });
    }
    let starts: Vec<f64> = match v.start {
        Start::Real(s) => s.to_vec(),
        Start::Integer(s) => s.iter().map(|&i| i as f64).collect(),
        _ => Vec::new(),
    };
    for start in starts {
        if !start.is_finite() {
            return Err(DescriptionError::NotFinite { variable: variable(), what: "start" });
        }
        if start < min || start > max {
            return Err(DescriptionError::StartOutOfRange {
                variable: variable(),
                start,
                min,
                max,
            });
        }
    }
    Ok(())
}

fn validate_choices(v: &Var) -> Result<(), DescriptionError> {
    if v.choices.is_empty() {
        return Ok(());
    }
    let variable = || v.name.to_string();
    if v.ty != BaseType::Integer {
        return Err(DescriptionError::ChoicesOnNonInteger { variable: variable() });
    }
    let mut seen = HashSet::new();
    for &(value, _) in v.choices {
        if !seen.insert(value) {
            return Err(DescriptionError::DuplicateChoice { variable: variable(), value });
        }
    }
    if let Start::Integer(starts) = v.start
        && let Some(&start) = starts.iter().find(|s| !seen.contains(*s))
    {
        return Err(DescriptionError::StartNotAChoice { variable: variable(), start });
    }
    Ok(())
}

/// Checks that a generationDateAndTime looks like `YYYY-MM-DDThh:mm:ssZ` (an xs:dateTime).
pub(crate) fn validate_date(date: &str) -> Result<(), DescriptionError> {
    let b = date.as_bytes();
    let digits =
        |r: std::ops::Range<usize>| r.clone().all(|i| b.get(i).is_some_and(u8::is_ascii_digit));
    let ok = b.len() == 20
        && digits(0..4)
        && b[4] == b'-'
        && digits(5..7)
        && b[7] == b'-'
        && digits(8..10)
        && b[10] == b'T'
        && digits(11..13)
        && b[13] == b':'
        && digits(14..16)
        && b[16] == b':'
        && digits(17..19)
        && b[19] == b'Z';
    if ok { Ok(()) } else { Err(DescriptionError::BadDate { given: date.to_string() }) }
}
