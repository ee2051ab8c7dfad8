//! The interface of an FMU, declared once as Rust data.
//!
//! An FMU crate declares a `const` [`Interface`] whose [`Var`] table is the single source of
//! truth: value references are computed from it at compile time ([`Interface::vr`]), the
//! runtime checks causality and variability against it, and the packager writes
//! modelDescription.xml and documentation/index.html from it.
//!
//! Value references are numbered per base type, as FMI 2.0 allows (§2.2.7: a value reference
//! is unique per type): the elements of the Real variables are numbered 0, 1, 2, … in table
//! order, and likewise the Integer, Boolean and String ones. A variable with `len = n > 0`
//! is an array whose elements are named `name[1]` … `name[n]` (structured naming convention,
//! FMI 2.0 §2.2.9) and take consecutive value references.

/// FMI 2.0 base type of a variable.
use crate::package::FmiVersion;
use crate::wording;

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BaseType {
    Real,
    Integer,
    Boolean,
    String,
}

/// FMI 2.0 causality (§2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Causality {
    Parameter,
    CalculatedParameter,
    Input,
    Output,
    Local,
    Independent,
}

/// FMI 2.0 variability (§2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Variability {
    Constant,
    Fixed,
    Tunable,
    Discrete,
    Continuous,
}

/// FMI 2.0 `initial` attribute (§2.2.7).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Initial {
    Exact,
    Approx,
    Calculated,
}

/// Start values of a variable: either one value for every element, or one per element.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Start {
    None,
    Real(&'static [f64]),
    Integer(&'static [i32]),
    Boolean(&'static [bool]),
    String(&'static [&'static str]),
}

/// One row of the variable table: a scalar (`len == 0`) or an array of `len` elements.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Var {
    pub name: &'static str,
    /// 0 for a scalar, else the number of elements `name[1]..name[len]`.
    pub len: u32,
    pub ty: BaseType,
    pub causality: Causality,
    pub variability: Variability,
    /// `None` means the FMI default for the causality/variability combination.
    pub initial: Option<Initial>,
    pub start: Start,
    /// Names of [`Unit`]s: empty (dimensionless), one for all elements, or one per element.
    pub units: &'static [&'static str],
    pub min: Option<f64>,
    pub max: Option<f64>,
    /// What the variable is, with the report's equation number.
    pub description: &'static str,
    /// Optional per-element addition to the description (e.g. which joint), one per element.
    pub element_notes: &'static [&'static str],
    /// Names of the input variables this output depends on directly (ModelStructure).
    /// Only meaningful for outputs; empty means "depends on no input" (dependencies="").
    pub depends_on: &'static [&'static str],
    /// For Integer variables used as enumerations: the meaning of each value, `(value, text)`.
    pub choices: &'static [(i32, &'static str)],
}

impl Var {
    const fn new(name: &'static str, ty: BaseType) -> Var {
        Var {
            name,
            len: 0,
            ty,
            causality: Causality::Local,
            variability: Variability::Continuous,
            initial: None,
            start: Start::None,
            units: &[],
            min: None,
            max: None,
            description: "",
            element_notes: &[],
            depends_on: &[],
            choices: &[],
        }
    }
    pub const fn real(name: &'static str) -> Var {
        Var::new(name, BaseType::Real)
    }
    pub const fn integer(name: &'static str) -> Var {
        Var { variability: Variability::Discrete, ..Var::new(name, BaseType::Integer) }
    }
    pub const fn boolean(name: &'static str) -> Var {
        Var { variability: Variability::Discrete, ..Var::new(name, BaseType::Boolean) }
    }
    pub const fn string(name: &'static str) -> Var {
        Var { variability: Variability::Discrete, ..Var::new(name, BaseType::String) }
    }
    /// Make this an array of `n` elements, `name[1]..name[n]`.
    pub const fn array(self, n: u32) -> Var {
        Var { len: n, ..self }
    }
    /// An input (continuous for Real, discrete otherwise).
    pub const fn input(self) -> Var {
        Var { causality: Causality::Input, ..self }
    }
    /// An output computed by the model; `initial` is left to the FMI default (calculated).
    pub const fn output(self) -> Var {
        Var { causality: Causality::Output, ..self }
    }
    /// A parameter fixed after initialization.
    pub const fn fixed_parameter(self) -> Var {
        Var { causality: Causality::Parameter, variability: Variability::Fixed, ..self }
    }
    /// A parameter that may be changed between steps.
    pub const fn tunable_parameter(self) -> Var {
        Var { causality: Causality::Parameter, variability: Variability::Tunable, ..self }
    }
    pub const fn causality(self, causality: Causality) -> Var {
        Var { causality, ..self }
    }
    pub const fn variability(self, variability: Variability) -> Var {
        Var { variability, ..self }
    }
    pub const fn initial(self, initial: Initial) -> Var {
        Var { initial: Some(initial), ..self }
    }
    pub const fn start(self, start: Start) -> Var {
        Var { start, ..self }
    }
    pub const fn units(self, units: &'static [&'static str]) -> Var {
        Var { units, ..self }
    }
    pub const fn min(self, min: f64) -> Var {
        Var { min: Some(min), ..self }
    }
    pub const fn max(self, max: f64) -> Var {
        Var { max: Some(max), ..self }
    }
    pub const fn describe(self, description: &'static str) -> Var {
        Var { description, ..self }
    }
    pub const fn element_notes(self, element_notes: &'static [&'static str]) -> Var {
        Var { element_notes, ..self }
    }
    pub const fn depends_on(self, depends_on: &'static [&'static str]) -> Var {
        Var { depends_on, ..self }
    }
    pub const fn choices(self, choices: &'static [(i32, &'static str)]) -> Var {
        Var { choices, ..self }
    }

    /// Number of scalar elements (1 for a scalar).
    pub const fn count(&self) -> u32 {
        if self.len == 0 { 1 } else { self.len }
    }

    /// The FMI name of element `i` (0-based): `name` for a scalar, `name[i+1]` for an array.
    pub fn element_name(&self, i: u32) -> String {
        if self.len == 0 { self.name.to_string() } else { format!("{}[{}]", self.name, i + 1) }
    }

    /// Unit name of element `i`, if any.
    pub fn element_unit(&self, i: u32) -> Option<&'static str> {
        match self.units.len() {
            0 => None,
            1 => Some(self.units[0]),
            _ => self.units.get(i as usize).copied(),
        }
    }

    /// Description of element `i`: the description, plus the element note if there is one.
    pub fn element_description(&self, i: u32) -> String {
        match self.element_notes.get(i as usize) {
            Some(note) if !note.is_empty() => format!("{} — {}", self.description, note),
            _ => self.description.to_string(),
        }
    }

    /// The FMI `initial` in force: the explicit one, or the default of FMI 2.0 Table 2.2.7.
    pub const fn effective_initial(&self) -> Option<Initial> {
        if let Some(i) = self.initial {
            return Some(i);
        }
        match (self.causality, self.variability) {
            (Causality::Parameter, _) => Some(Initial::Exact),
            (Causality::CalculatedParameter, _) => Some(Initial::Calculated),
            (Causality::Output, Variability::Constant) => Some(Initial::Exact),
            (Causality::Output, _) => Some(Initial::Calculated),
            (Causality::Local, Variability::Constant) => Some(Initial::Exact),
            (Causality::Local, _) => Some(Initial::Calculated),
            (Causality::Input, _) | (Causality::Independent, _) => None,
        }
    }
}

/// A unit definition (FMI 2.0 §2.2.2): SI base-unit exponents, factor and offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Unit {
    pub name: &'static str,
    /// Exponents of kg, m, s, A, K, mol, cd, rad.
    pub kg: i32,
    pub m: i32,
    pub s: i32,
    pub a: i32,
    pub k: i32,
    pub mol: i32,
    pub cd: i32,
    pub rad: i32,
    pub factor: f64,
    pub offset: f64,
}

impl Unit {
    /// The exponents of the SI base units (and rad), each with its `<BaseUnit>` attribute
    /// name, in the order FMI lists them.
    pub fn base_exponents(&self) -> [(&'static str, i32); 8] {
        [
            ("kg", self.kg),
            ("m", self.m),
            ("s", self.s),
            ("A", self.a),
            ("K", self.k),
            ("mol", self.mol),
            ("cd", self.cd),
            ("rad", self.rad),
        ]
    }

    pub const fn si(name: &'static str) -> Unit {
        Unit {
            name,
            kg: 0,
            m: 0,
            s: 0,
            a: 0,
            k: 0,
            mol: 0,
            cd: 0,
            rad: 0,
            factor: 1.0,
            offset: 0.0,
        }
    }
    pub const fn kg(self, e: i32) -> Unit {
        Unit { kg: e, ..self }
    }
    pub const fn m(self, e: i32) -> Unit {
        Unit { m: e, ..self }
    }
    pub const fn s(self, e: i32) -> Unit {
        Unit { s: e, ..self }
    }
    pub const fn rad(self, e: i32) -> Unit {
        Unit { rad: e, ..self }
    }
}

/// A log category (FMI 2.0 §2.2.4; the same element in FMI 3.0), described in terms of both.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct LogCategory {
    pub name: &'static str,
    pub description: &'static str,
}

/// The log categories every FMU of this project has; the runtime logs under these names.
pub const STANDARD_LOG_CATEGORIES: &[LogCategory] = &[
    LogCategory { name: "logStatusWarning", description: "messages of calls that return Warning" },
    LogCategory {
        name: "logStatusDiscard",
        description: "messages of calls that return Discard: a step was refused",
    },
    LogCategory {
        name: "logStatusError",
        description: "messages of calls that return Error: a call failed",
    },
    LogCategory { name: "logStatusFatal", description: "messages of calls that return Fatal" },
    LogCategory { name: "logCalls", description: "every FMI function call, with its arguments" },
    LogCategory {
        name: "logModel",
        description: "model events: integrator step control, diagnostics",
    },
];

/// DefaultExperiment of the modelDescription.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DefaultExperiment {
    pub start_time: f64,
    pub stop_time: Option<f64>,
    pub tolerance: Option<f64>,
    pub step_size: f64,
}

/// The Co-Simulation capability flags (FMI 2.0 §4.3.1). They must tell the truth.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Capabilities {
    pub needs_execution_tool: bool,
    pub can_handle_variable_communication_step_size: bool,
    pub can_interpolate_inputs: bool,
    pub max_output_derivative_order: u32,
    pub can_run_asynchronuously: bool,
    pub can_be_instantiated_only_once_per_process: bool,
    pub can_not_use_memory_management_functions: bool,
    pub can_get_and_set_fmu_state: bool,
    pub can_serialize_fmu_state: bool,
    pub provides_directional_derivative: bool,
}

impl Capabilities {
    /// What the runtime (`fmi-runtime`) provides for every model.
    pub const RUNTIME: Capabilities = Capabilities {
        needs_execution_tool: false,
        can_handle_variable_communication_step_size: true,
        can_interpolate_inputs: false,
        max_output_derivative_order: 0,
        can_run_asynchronuously: false,
        can_be_instantiated_only_once_per_process: false,
        can_not_use_memory_management_functions: true,
        can_get_and_set_fmu_state: true,
        can_serialize_fmu_state: true,
        provides_directional_derivative: false,
    };
}

/// One reason why fmi2DoStep may refuse a step, for documentation/index.html.
///
/// The rule a master can rely on: a refused step returns fmi2Discard and keeps the state of
/// the last accepted step; when no smaller step can repair the refusal (`terminal`),
/// fmi2GetBooleanStatus(fmi2Terminated) then answers fmi2True and the master should call
/// fmi2Terminate; otherwise it answers fmi2False and the master may retry with a smaller
/// step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRefusal {
    /// What happened, in the model's own terms.
    pub cause: &'static str,
    /// No smaller step can repair it: fmi2Terminated becomes fmi2True.
    pub terminal: bool,
}

/// Everything the modelDescription.xml says about one FMU.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Interface {
    pub model_name: &'static str,
    /// Also the file name of the shared libraries, `binaries/<platform>/<model_identifier>.<ext>`.
    pub model_identifier: &'static str,
    pub description: &'static str,
    pub author: &'static str,
    pub version: &'static str,
    pub units: &'static [Unit],
    pub log_categories: &'static [LogCategory],
    pub default_experiment: DefaultExperiment,
    pub capabilities: Capabilities,
    /// Why fmi2DoStep may refuse a step (documentation only; empty: it never does).
    pub step_refusals: &'static [StepRefusal],
    pub variables: &'static [Var],
}

pub(crate) const fn str_eq(a: &str, b: &str) -> bool {
    let (a, b) = (a.as_bytes(), b.as_bytes());
    if a.len() != b.len() {
        return false;
    }
    let mut i = 0;
    while i < a.len() {
        if a[i] != b[i] {
            return false;
        }
        i += 1;
    }
    true
}

impl Interface {
    /// Value reference of the first element of variable `name`, computed at compile time
    /// from the table (per base type, in table order). Panics (a compile error in a `const`)
    /// if there is no such variable.
    pub const fn vr(&self, name: &str) -> u32 {
        let vars = self.variables;
        let mut i = 0;
        while i < vars.len() {
            if str_eq(vars[i].name, name) {
                return self.vr_of_index(i);
            }
            i += 1;
        }
        panic!("no variable of that name in the table");
    }

    /// Value reference of the first element of `variables[index]`.
    pub const fn vr_of_index(&self, index: usize) -> u32 {
        let vars = self.variables;
        let ty = vars[index].ty as u8;
        let mut vr = 0;
        let mut j = 0;
        while j < index {
            if vars[j].ty as u8 == ty {
                vr += vars[j].count();
            }
            j += 1;
        }
        vr
    }

    /// Number of value references of a base type (the size of the model's store for it).
    pub const fn count(&self, ty: BaseType) -> usize {
        let vars = self.variables;
        let mut n = 0;
        let mut j = 0;
        while j < vars.len() {
            if vars[j].ty as u8 == ty as u8 {
                n += vars[j].count() as usize;
            }
            j += 1;
        }
        n
    }

    /// Finds the variable and element index of a value reference of a base type, by
    /// scanning the table (for tools and tests; the runtime uses the constant-time index of
    /// `fmi_runtime::index`, built from the table at compile time).
    pub fn lookup(&self, ty: BaseType, vr: u32) -> Option<(&'static Var, u32)> {
        let mut first = 0u32;
        for v in self.variables.iter().filter(|v| v.ty == ty) {
            if vr < first + v.count() {
                return Some((v, vr - first));
            }
            first += v.count();
        }
        None
    }

    /// Every scalar element in table order: (variable, element index, value reference).
    pub fn scalars(&self) -> impl Iterator<Item = (&'static Var, u32, u32)> + '_ {
        self.variables.iter().enumerate().flat_map(move |(i, v)| {
            let vr0 = self.vr_of_index(i);
            (0..v.count()).map(move |e| (v, e, vr0 + e))
        })
    }

    /// The GUID, derived from everything the modelDescription says (so it changes whenever
    /// the interface does): a 128-bit FNV-1a hash of the interface's debug rendering in the
    /// FMI 2.0 wording of its texts ([`wording::render`]), formatted as a UUID.
    pub fn guid(&self) -> String {
        uuid_of_text(&wording::render(&format!("{self:?}"), FmiVersion::Fmi2))
    }

    /// The FMI 3.0 `instantiationToken` (§2.4.1), derived like [`Interface::guid`] from
    /// the table in its FMI 3.0 wording, but from a text prefixed with "fmi3", so that the FMI 2.0 and FMI 3.0
    /// variants of one FMU never accept each other's token.
    pub fn instantiation_token(&self) -> String {
        uuid_of_text(&wording::render(&format!("fmi3 {self:?}"), FmiVersion::Fmi3))
    }

    /// The FMI 3.0 value reference of variable `name`: see [`fmi3_vr_of_index`].
    /// Panics (a compile error in a `const`) if there is no such variable.
    pub const fn vr3(&self, name: &str) -> u32 {
        let vars = self.variables;
        let mut i = 0;
        while i < vars.len() {
            if str_eq(vars[i].name, name) {
                return fmi3_vr_of_index(i);
            }
            i += 1;
        }
        panic!("no variable of that name in the table");
    }

    /// The table variable of an FMI 3.0 value reference, with its index in
    /// `variables` (`None` for [`FMI3_TIME_VR`] and for unknown value references).
    pub fn variable_of_vr3(&self, vr3: u32) -> Option<(usize, &'static Var)> {
        let index = (vr3 as usize).checked_sub(1)?;
        self.variables.get(index).map(|v| (index, v))
    }
}

/// The FMI 3.0 value reference of the independent variable `time`, which FMI 3.0 requires
/// (§2.4.7: exactly one variable has causality independent) and the table does not list.
pub const FMI3_TIME_VR: u32 = 0;

/// FMI 3.0 value references (§2.4.7: unique across the FMU, one per variable, an array is
/// one variable): `time` is 0, and `variables[i]` is `i + 1`, in table order. The elements
/// of the array `variables[i]` are elements 0, 1, … of that one value reference, and
/// element `e` is the FMI 2.0 value reference `vr_of_index(i) + e` of the variable's base
/// type (FMI 2.0 numbers elements per base type, FMI 3.0 numbers variables).
pub const fn fmi3_vr_of_index(index: usize) -> u32 {
    index as u32 + 1
}

/// [`uuid_of_text`] of `text` in `version`'s wording ([`wording::render`]).
pub(crate) fn uuid_of_rendered(text: &str, version: FmiVersion) -> String {
    uuid_of_text(&wording::render(text, version))
}

/// A 128-bit FNV-1a hash of `text`, formatted as a braced UUID.
fn uuid_of_text(text: &str) -> String {
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    for b in text.bytes() {
        h ^= b as u128;
        h = h.wrapping_mul(0x0000000001000000000000000000013B);
    }
    let x = format!("{h:032x}");
    format!("{{{}-{}-{}-{}-{}}}", &x[0..8], &x[8..12], &x[12..16], &x[16..20], &x[20..32])
}

#[cfg(test)]
mod tests {
    use super::*;

    const T: Interface = Interface {
        model_name: "t",
        model_identifier: "t",
        description: "",
        author: "",
        version: "0",
        units: &[],
        log_categories: STANDARD_LOG_CATEGORIES,
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            step_size: 5e-4,
        },
        capabilities: Capabilities::RUNTIME,
        step_refusals: &[],
        variables: &[
            Var::real("a").array(4).input(),
            Var::integer("n").fixed_parameter(),
            Var::real("b").output(),
            Var::real("c").array(2).output(),
        ],
    };
    const C: u32 = T.vr("c");

    #[test]
    fn value_references_are_numbered_per_type_in_table_order() {
        assert_eq!(T.vr("a"), 0);
        assert_eq!(T.vr("n"), 0);
        assert_eq!(T.vr("b"), 4);
        assert_eq!(C, 5);
        assert_eq!(T.count(BaseType::Real), 7);
        assert_eq!(T.lookup(BaseType::Real, 6).map(|(v, e)| (v.name, e)), Some(("c", 1)));
        assert!(T.lookup(BaseType::Real, 7).is_none());
    }

    #[test]
    fn guid_changes_when_the_table_changes() {
        const OTHER_VARIABLES: &[Var] = &[Var::real("a").array(3).input()];
        let mut other = T;
        other.variables = OTHER_VARIABLES;
        assert_ne!(T.guid(), other.guid());
        assert_eq!(T.guid(), T.guid());
        assert_eq!(T.guid().len(), 38);
    }

    #[test]
    fn fmi3_value_references_number_variables_after_time_and_differ_from_the_fmi2_token() {
        assert_eq!(T.vr3("a"), 1);
        assert_eq!(T.vr3("n"), 2);
        assert_eq!(T.vr3("c"), 4);
        assert_eq!(T.variable_of_vr3(4).map(|(i, v)| (i, v.name)), Some((3, "c")));
        assert!(T.variable_of_vr3(FMI3_TIME_VR).is_none());
        assert!(T.variable_of_vr3(5).is_none());
        assert_ne!(T.instantiation_token(), T.guid());
        assert_eq!(T.instantiation_token().len(), 38);
    }
}
