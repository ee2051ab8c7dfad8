//! ModelStructure (FMI 2.0 §2.2.8, FMI 3.0 §2.4.8): the one part of the document whose
//! entries the two versions key differently, written from one set of entries.
//!
//! FMI 2.0 lists every array element by its 1-based ScalarVariable index, as `<Unknown
//! index=…>` inside the containers `<Outputs>`, `<Derivatives>` and `<InitialUnknowns>`, and
//! an element of an output may depend on single elements of the inputs and states. FMI 3.0
//! lists whole variables by value reference, as `<Output>`, `<ContinuousStateDerivative>`,
//! `<InitialUnknown>` and `<EventIndicator>` elements (`providesPerElementDependencies` is
//! false, so an array depends on whole arrays). The rules of what is listed and what it
//! depends on are the same: which outputs ([`Unknown::output`]), the initial unknowns
//! ([`initial_unknowns`]), the derivatives' declared dependencies. [`Structure::by_element`]
//! and [`Structure::by_variable`] collect the entries in each version's keys,
//! [`Structure::write`] lays them out in the version's elements.

use crate::interface::{Causality, Initial, Interface, Var, fmi3_vr_of_index};
use crate::model_exchange::{Dependency, Elements, ModelExchange, find};
use crate::package::FmiVersion;
use crate::xml::{W, first_indices, output_dependencies};
use crate::xml3::output_dependencies3;
use std::io;

/// Writes `<ModelStructure>` of `version` for `iface` and its Model Exchange declaration.
pub(crate) fn write_model_structure(
    w: &mut W,
    iface: &Interface,
    me: Option<&ModelExchange>,
    version: FmiVersion,
) -> io::Result<()> {
    let structure = match version {
        FmiVersion::Fmi2 => Structure::by_element(iface, me),
        FmiVersion::Fmi3 => Structure::by_variable(iface, me),
    };
    structure.write(w, version)
}

/// The entries of ModelStructure in the order the schemas give, keyed as the version keys
/// them (FMI 2.0: element index, FMI 3.0: value reference).
struct Structure {
    outputs: Vec<Unknown>,
    derivatives: Vec<Unknown>,
    initial_unknowns: Vec<Unknown>,
    /// FMI 3.0 only: FMI 2.0 declares just their number (`numberOfEventIndicators`).
    event_indicators: Vec<Unknown>,
}

/// For each list of [`Structure`], in its order: the FMI 2.0 container of its `<Unknown>`s
/// (none: FMI 2.0 does not list it) and the FMI 3.0 element of one entry.
const ELEMENTS: [(Option<&str>, &str); 4] = [
    (Some("Outputs"), "Output"),
    (Some("Derivatives"), "ContinuousStateDerivative"),
    (Some("InitialUnknowns"), "InitialUnknown"),
    (None, "EventIndicator"),
];

impl Structure {
    /// FMI 2.0. Outputs: every output element, with the elements of the inputs named in
    /// `depends_on` (empty: no direct feedthrough). InitialUnknowns: see
    /// [`initial_unknowns`] (by §2.2.8 no `dependencies` means "may depend on all knowns").
    ///
    /// With a Model Exchange declaration the knowns of Continuous-Time Mode include the
    /// states: an output declared in [`ModelExchange::outputs`] lists its inputs and states
    /// with their kinds, any other output has no `dependencies` ("depends on every known");
    /// `Derivatives` lists each derivative element with its declared dependencies, in state
    /// order; and InitialUnknowns adds the states and derivatives with initial
    /// approx/calculated.
    fn by_element(iface: &Interface, me: Option<&ModelExchange>) -> Structure {
        let first = first_indices(iface);
        let elements = |j: usize, v: &Var| -> Vec<usize> {
            (first[j]..first[j] + v.count() as usize).collect()
        };
        let mut outputs: Vec<Unknown> = Vec::new();
        for (j, v) in iface.variables.iter().enumerate() {
            if v.causality == Causality::Output {
                for (e, index) in (first[j]..first[j] + v.count() as usize).enumerate() {
                    outputs.push(Unknown::output(
                        index,
                        v,
                        me,
                        || output_dependencies(iface, v),
                        |states| {
                            element_dependencies(iface, &first, e as u32, v.depends_on, states)
                        },
                    ));
                }
            }
        }
        let mut derivatives: Vec<Unknown> = Vec::new();
        for s in me.map_or(&[][..], |me| me.states) {
            if let Some((j, v)) = find(iface, s.derivative) {
                for e in 0..v.count() {
                    let deps = element_dependencies(iface, &first, e, &[], s.dependencies);
                    derivatives.push(Unknown::with(first[j] + e as usize, &deps));
                }
            }
        }
        let initial = initial_unknowns(iface, me, elements);
        Structure {
            outputs,
            derivatives,
            initial_unknowns: initial.iter().map(Unknown::bare).collect(),
            event_indicators: Vec::new(),
        }
    }

    /// FMI 3.0: the FMI 2.0 entries by value reference instead of element index, so an
    /// array output depends on whole arrays (no per-element dependencies): the outputs in
    /// value-reference order ([`Unknown::output`]), with Model Exchange a derivative entry
    /// per derivative in state order, the initial unknowns ([`initial_unknowns`]), and with
    /// Model Exchange an event-indicator entry per event-indicator variable.
    fn by_variable(iface: &Interface, me: Option<&ModelExchange>) -> Structure {
        let vr_of = |name: &str| find(iface, name).map(|(j, _)| fmi3_vr_of_index(j));
        let outputs = iface
            .variables
            .iter()
            .enumerate()
            .filter(|(_, v)| v.causality == Causality::Output)
            .map(|(j, v)| {
                Unknown::output(
                    fmi3_vr_of_index(j),
                    v,
                    me,
                    || output_dependencies3(iface, v),
                    |states| variable_dependencies(iface, v.depends_on, states),
                )
            })
            .collect();
        let derivatives = me
            .map_or(&[][..], |me| me.states)
            .iter()
            .filter_map(|s| {
                let vr = vr_of(s.derivative)?;
                Some(Unknown::with(vr, &variable_dependencies(iface, &[], s.dependencies)))
            })
            .collect();
        let initial = initial_unknowns(iface, me, |j, _| vec![fmi3_vr_of_index(j)]);
        let event_indicators = me
            .map_or(&[][..], |me| me.event_indicators)
            .iter()
            .filter_map(|name| vr_of(name))
            .map(Unknown::bare)
            .collect();
        Structure {
            outputs,
            derivatives,
            initial_unknowns: initial.iter().map(Unknown::bare).collect(),
            event_indicators,
        }
    }

    /// Writes `<ModelStructure>` in the elements of `version` ([`ELEMENTS`]): FMI 2.0 puts
    /// each non-empty list in its container, FMI 3.0 writes the entries one after another.
    fn write(&self, w: &mut W, version: FmiVersion) -> io::Result<()> {
        let lists =
            [&self.outputs, &self.derivatives, &self.initial_unknowns, &self.event_indicators];
        w.create_element("ModelStructure").write_inner_content(|w| {
            for (list, (container, element)) in lists.into_iter().zip(ELEMENTS) {
                match (version, container) {
                    (FmiVersion::Fmi2, Some(container)) => {
                        if !list.is_empty() {
                            w.create_element(container).write_inner_content(|w| {
                                list.iter().try_for_each(|u| u.write(w, "Unknown", "index"))
                            })?;
                        }
                    }
                    (FmiVersion::Fmi2, None) => debug_assert!(list.is_empty()),
                    (FmiVersion::Fmi3, _) => {
                        list.iter().try_for_each(|u| u.write(w, element, "valueReference"))?
                    }
                }
            }
            Ok(())
        })?;
        Ok(())
    }
}

/// The ScalarVariable indices element `element` of an unknown depends on, ascending, with
/// their kinds: the inputs of `inputs` (every element, dependent) and `dependencies`.
fn element_dependencies(
    iface: &Interface,
    first: &[usize],
    element: u32,
    inputs: &[&str],
    dependencies: &[Dependency],
) -> Vec<(usize, &'static str)> {
    let mut deps: Vec<(usize, &'static str)> = Vec::new();
    for (j, w) in iface.variables.iter().enumerate() {
        let all = first[j]..first[j] + w.count() as usize;
        if inputs.contains(&w.name) {
            deps.extend(all.clone().map(|index| (index, "dependent")));
        }
        if let Some(d) = dependencies.iter().find(|d| d.on == w.name) {
            match d.elements {
                Elements::All => deps.extend(all.map(|index| (index, d.kind.name()))),
                Elements::Same => deps.push((first[j] + element as usize, d.kind.name())),
                Elements::Listed(list) => {
                    deps.extend(list.iter().map(|&n| (first[j] + n as usize - 1, d.kind.name())))
                }
                Elements::PerElement(rows) => {
                    let row = rows.get(element as usize).copied().unwrap_or(&[]);
                    deps.extend(row.iter().map(|&n| (first[j] + n as usize - 1, d.kind.name())))
                }
            }
        }
    }
    deps.sort_unstable();
    deps.dedup_by_key(|(index, _)| *index);
    deps
}

/// One ModelStructure entry of either version (`<Unknown index=…>` in FMI 2.0, `<Output
/// valueReference=…>` … in FMI 3.0): what it is about, and, if known, its `dependencies`
/// with (in a Model Exchange document) their `dependenciesKind`.
struct Unknown {
    id: String,
    dependencies: Option<String>,
    kinds: Option<String>,
}

impl Unknown {
    /// An entry without `dependencies` ("may depend on all knowns").
    fn bare(id: impl ToString) -> Unknown {
        Unknown { id: id.to_string(), dependencies: None, kinds: None }
    }

    /// An entry with `dependencies` and their kinds.
    fn with<T: ToString>(id: impl ToString, deps: &[(T, &str)]) -> Unknown {
        let ids: Vec<String> = deps.iter().map(|(i, _)| i.to_string()).collect();
        let kinds: Vec<&str> = deps.iter().map(|(_, k)| *k).collect();
        Unknown {
            id: id.to_string(),
            dependencies: Some(ids.join(" ")),
            kinds: Some(kinds.join(" ")),
        }
    }

    /// The entry of the output (element) `id` of `v`: without a Model Exchange declaration,
    /// the inputs it depends on (`inputs`, no kinds); with one, what `declared` makes of the
    /// states of its [`ModelExchange::outputs`] entry, or no `dependencies` ("depends on
    /// every known") if it has none.
    fn output<T: ToString>(
        id: impl ToString,
        v: &Var,
        me: Option<&ModelExchange>,
        inputs: impl FnOnce() -> Vec<T>,
        declared: impl FnOnce(&[Dependency]) -> Vec<(T, &'static str)>,
    ) -> Unknown {
        match me {
            None => {
                let ids: Vec<String> = inputs().iter().map(T::to_string).collect();
                Unknown { id: id.to_string(), dependencies: Some(ids.join(" ")), kinds: None }
            }
            Some(me) => match me.output(v.name) {
                Some(o) => Unknown::with(id, &declared(o.states)),
                None => Unknown::bare(id),
            },
        }
    }

    /// Writes `<element key="id" …/>`.
    fn write(&self, w: &mut W, element: &str, key: &str) -> io::Result<()> {
        let mut attrs = vec![(key, self.id.as_str())];
        if let Some(d) = &self.dependencies {
            attrs.push(("dependencies", d));
        }
        if let Some(k) = &self.kinds {
            attrs.push(("dependenciesKind", k));
        }
        w.create_element(element).with_attributes(attrs).write_empty()?;
        Ok(())
    }
}

/// The InitialUnknowns of either version, ascending: what `ids` gives (FMI 2.0: the
/// variable's element indices, FMI 3.0: its value reference) of the outputs with initial
/// approx/calculated, the calculated parameters and, with a Model Exchange declaration, the
/// states and derivatives of [`ModelExchange::is_initial_unknown`]; each without a
/// `dependencies` attribute, which means "may depend on all knowns" — the table does not
/// record which parameters an initial value is computed from, so nothing narrower would be a
/// true claim.
fn initial_unknowns<T: Ord>(
    iface: &Interface,
    me: Option<&ModelExchange>,
    ids: impl Fn(usize, &Var) -> Vec<T>,
) -> Vec<T> {
    let mut unknowns = Vec::new();
    for (j, v) in iface.variables.iter().enumerate() {
        let calculated_output = v.causality == Causality::Output
            && matches!(v.effective_initial(), Some(Initial::Approx | Initial::Calculated));
        if calculated_output
            || v.causality == Causality::CalculatedParameter
            || me.is_some_and(|me| me.is_initial_unknown(v))
        {
            unknowns.extend(ids(j, v));
        }
    }
    unknowns.sort_unstable();
    unknowns.dedup();
    unknowns
}

/// The value references an unknown depends on, ascending, with their kinds: the inputs of
/// `inputs` (dependent) and `dependencies` (per variable: without per-element dependencies
/// an element-wise dependence is one on the whole variable).
fn variable_dependencies(
    iface: &Interface,
    inputs: &[&str],
    dependencies: &[Dependency],
) -> Vec<(u32, &'static str)> {
    let mut deps = Vec::new();
    for (j, w) in iface.variables.iter().enumerate() {
        if inputs.contains(&w.name) {
            deps.push((fmi3_vr_of_index(j), "dependent"));
        } else if let Some(d) = dependencies.iter().find(|d| d.on == w.name) {
            deps.push((fmi3_vr_of_index(j), d.kind.name()));
        }
    }
    deps
}
