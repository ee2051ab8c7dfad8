//! Tests of the validator, the XML writer, the documentation page and the packager against a
//! small table that uses every feature (arrays, per-element units and notes, all four base
//! types, an enumeration-like Integer, feedthrough and non-feedthrough outputs, a calculated
//! parameter, an output with initial exact, text needing escapes).

use crate::*;
use quick_xml::events::{BytesStart, Event};
use std::collections::BTreeMap;

const DEG: Unit = Unit { factor: std::f64::consts::PI / 180.0, ..Unit::si("deg").rad(1) };

pub(crate) const T: Interface = Interface {
    model_name: "Test <model> & \"friends\"",
    model_identifier: "test_fmu",
    description: "A table for the writer's tests: <&\">",
    author: "tests",
    version: "0.0.1",
    units: &[
        Unit::si("m").m(1),
        Unit::si("rad").rad(1),
        Unit::si("N.m").kg(1).m(2).s(-2),
        DEG,
        Unit::si("unused").s(1),
    ],
    log_categories: STANDARD_LOG_CATEGORIES,
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: Some(2.0),
        tolerance: Some(1e-8),
        step_size: 5e-4,
    },
    capabilities: Capabilities::RUNTIME,
    step_refusals: &[
        StepRefusal { cause: "the state left the valid region", terminal: true },
        StepRefusal { cause: "the tolerance was not met <in time>", terminal: false },
    ],
    variables: &[
        Var::real("tau")
            .array(4)
            .input()
            .units(&["N.m"])
            .start(Start::Real(&[0.0]))
            .describe("joint torque (eq. 3.1) <&\">")
            .element_notes(&["q1", "q2", "q4", "q5"]),
        Var::integer("robot")
            .fixed_parameter()
            .start(Start::Integer(&[1]))
            .min(1.0)
            .max(2.0)
            .describe("which robot")
            .choices(&[(1, "robot one"), (2, "robot two")]),
        Var::boolean("enable").input().start(Start::Boolean(&[true])),
        Var::real("gain").tunable_parameter().start(Start::Real(&[2.5])).min(0.0).max(10.0),
        Var::real("q").array(2).output().units(&["m", "rad"]).describe("position"),
        Var::real("y").output().units(&["N.m"]).depends_on(&["tau", "enable"]),
        Var::real("k").causality(Causality::CalculatedParameter).variability(Variability::Fixed),
        Var::string("label").fixed_parameter().start(Start::String(&["a<b & \"c\""])),
        Var::real("e").output().initial(Initial::Exact).start(Start::Real(&[0.25])).units(&["deg"]),
        Var::real("x").initial(Initial::Approx).start(Start::Real(&[1.0, 2.0])).array(2),
    ],
};

// ---------------------------------------------------------------- a tiny DOM for reading

#[derive(Debug)]
pub(crate) struct Node {
    pub(crate) name: String,
    pub(crate) attrs: BTreeMap<String, String>,
    pub(crate) children: Vec<Node>,
}

impl Node {
    pub(crate) fn child(&self, name: &str) -> Option<&Node> {
        self.children.iter().find(|c| c.name == name)
    }
    pub(crate) fn all(&self, name: &str) -> Vec<&Node> {
        self.children.iter().filter(|c| c.name == name).collect()
    }
    pub(crate) fn attr(&self, key: &str) -> Option<&str> {
        self.attrs.get(key).map(String::as_str)
    }
    /// The names of the children, in document order.
    pub(crate) fn names(&self) -> Vec<&str> {
        self.children.iter().map(|c| c.name.as_str()).collect()
    }
    /// The attribute `key` of every `element` of the child `child` (which must exist).
    pub(crate) fn listed(&self, child: &str, element: &str, key: &str) -> Vec<&str> {
        let parent = self.child(child).unwrap_or_else(|| panic!("no {child}"));
        parent.all(element).iter().map(|e| e.attr(key).expect(key)).collect()
    }
}

/// The children of `<fmiModelDescription>` of a Co-Simulation document, in the order both
/// schemas give.
pub(crate) const CO_SIMULATION_CHILDREN: [&str; 6] = [
    "CoSimulation",
    "UnitDefinitions",
    "LogCategories",
    "DefaultExperiment",
    "ModelVariables",
    "ModelStructure",
];

fn node_of(start: &BytesStart) -> Node {
    let mut attrs = BTreeMap::new();
    for a in start.attributes() {
        let a = a.expect("well-formed attribute");
        let key = a.key.as_ref().to_string();
        let value =
            a.normalized_value(quick_xml::XmlVersion::Explicit1_0).expect("unescapable value");
        assert!(attrs.insert(key, value.into_owned()).is_none(), "duplicate attribute");
    }
    Node { name: start.name().as_ref().to_string(), attrs, children: Vec::new() }
}

/// Parses the document with quick-xml's reader; panics on any well-formedness error.
pub(crate) fn parse(xml: &str) -> Node {
    let mut reader = quick_xml::Reader::from_str(xml);
    reader.config_mut().trim_text(true);
    let mut stack: Vec<Node> =
        vec![Node { name: String::new(), attrs: BTreeMap::new(), children: Vec::new() }];
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(s) => stack.push(node_of(&s)),
            Event::Empty(s) => stack.last_mut().unwrap().children.push(node_of(&s)),
            Event::End(_) => {
                let done = stack.pop().unwrap();
                stack.last_mut().expect("balanced tags").children.push(done);
            }
            Event::Eof => break,
            Event::Decl(_) => {}
            Event::Text(t) => panic!("unexpected text {t:?}"),
            other => panic!("unexpected event {other:?}"),
        }
    }
    assert_eq!(stack.len(), 1, "unclosed elements");
    let mut root = stack.pop().unwrap();
    assert_eq!(root.children.len(), 1, "exactly one root element");
    root.children.pop().unwrap()
}

fn document() -> Node {
    let xml = model_description_xml(&T, Some("2024-01-02T03:04:05Z")).expect("valid table");
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"));
    parse(&xml)
}

fn scalar_variables(doc: &Node) -> Vec<&Node> {
    doc.child("ModelVariables").expect("ModelVariables").all("ScalarVariable")
}

/// 1-based ScalarVariable index of the variable called `name`.
fn index_of(doc: &Node, name: &str) -> usize {
    1 + scalar_variables(doc)
        .iter()
        .position(|s| s.attr("name") == Some(name))
        .unwrap_or_else(|| panic!("{name}"))
}

fn type_element(sv: &Node) -> &Node {
    assert_eq!(sv.children.len(), 1, "one type element per ScalarVariable");
    &sv.children[0]
}

// ---------------------------------------------------------------- the XML

#[test]
fn every_array_element_is_one_scalar_variable_with_its_table_value_reference() {
    let doc = document();
    let svs = scalar_variables(&doc);
    assert_eq!(svs.len(), T.scalars().count());
    for ((v, i, vr), sv) in T.scalars().zip(&svs) {
        assert_eq!(sv.attr("name"), Some(v.element_name(i).as_str()));
        assert_eq!(sv.attr("valueReference"), Some(vr.to_string().as_str()));
        let index = T.variables.iter().position(|w| w.name == v.name).unwrap();
        assert_eq!(vr, T.vr_of_index(index) + i);
        let ty = type_element(sv);
        let expected_type = match v.ty {
            BaseType::Real => "Real",
            BaseType::Integer => "Integer",
            BaseType::Boolean => "Boolean",
            BaseType::String => "String",
        };
        assert_eq!(ty.name, expected_type);
        assert_eq!(ty.attr("unit"), v.element_unit(i));
    }
    assert_eq!(index_of(&doc, "tau[4]") + 1, index_of(&doc, "robot"));
    assert_eq!(
        svs[index_of(&doc, "tau[2]") - 1].attr("description"),
        Some("joint torque (eq. 3.1) <&\"> — q2")
    );
}

#[test]
fn value_references_are_unique_per_base_type() {
    let doc = document();
    let mut seen = std::collections::HashSet::new();
    for sv in scalar_variables(&doc) {
        let key = (type_element(sv).name.clone(), sv.attr("valueReference").unwrap().to_string());
        assert!(seen.insert(key.clone()), "{key:?} used twice");
    }
}

#[test]
fn start_and_initial_follow_the_fmi_2_combination_rules() {
    let doc = document();
    for (v, i, _) in T.scalars() {
        let sv = scalar_variables(&doc)[index_of(&doc, &v.element_name(i)) - 1];
        let start = type_element(sv).attr("start");
        let initial = sv.attr("initial");
        match v.causality {
            Causality::Input | Causality::Independent => assert_eq!(initial, None, "{}", v.name),
            _ => assert!(initial.is_some(), "{}", v.name),
        }
        let effective =
            initial.or(if v.causality == Causality::Input { None } else { Some("calculated") });
        match (v.causality, effective) {
            (Causality::Input, _) | (_, Some("exact" | "approx")) => {
                assert!(start.is_some(), "{} needs start", v.name)
            }
            (_, Some("calculated")) => assert_eq!(start, None, "{} must not have start", v.name),
            _ => {}
        }
    }
    let x2 = scalar_variables(&doc)[index_of(&doc, "x[2]") - 1];
    assert_eq!(type_element(x2).attr("start").map(|s| s.parse::<f64>().unwrap()), Some(2.0));
    let label = scalar_variables(&doc)[index_of(&doc, "label") - 1];
    assert_eq!(type_element(label).attr("start"), Some("a<b & \"c\""));
}

#[test]
fn outputs_list_every_output_with_the_elements_of_the_inputs_it_depends_on() {
    let doc = document();
    let outputs = doc.child("ModelStructure").unwrap().child("Outputs").unwrap().all("Unknown");
    let expected: Vec<usize> = T
        .scalars()
        .filter(|(v, _, _)| v.causality == Causality::Output)
        .map(|(v, i, _)| index_of(&doc, &v.element_name(i)))
        .collect();
    let listed: Vec<usize> =
        outputs.iter().map(|u| u.attr("index").unwrap().parse().unwrap()).collect();
    assert_eq!(listed, expected);

    let deps_of = |name: &str| -> Vec<usize> {
        let u = outputs
            .iter()
            .find(|u| u.attr("index") == Some(index_of(&doc, name).to_string().as_str()))
            .unwrap();
        let d = u.attr("dependencies").expect("dependencies always written for outputs");
        d.split_whitespace().map(|s| s.parse().unwrap()).collect()
    };
    let mut feedthrough: Vec<usize> = ["tau[1]", "tau[2]", "tau[3]", "tau[4]", "enable"]
        .iter()
        .map(|n| index_of(&doc, n))
        .collect();
    feedthrough.sort_unstable();
    assert_eq!(deps_of("y"), feedthrough);
    assert!(deps_of("q[1]").is_empty() && deps_of("q[2]").is_empty() && deps_of("e").is_empty());
    for d in deps_of("y") {
        assert_eq!(scalar_variables(&doc)[d - 1].attr("causality"), Some("input"));
    }
}

#[test]
fn initial_unknowns_are_the_calculated_outputs_and_calculated_parameters_in_index_order() {
    let doc = document();
    let unknowns =
        doc.child("ModelStructure").unwrap().child("InitialUnknowns").unwrap().all("Unknown");
    let listed: Vec<usize> =
        unknowns.iter().map(|u| u.attr("index").unwrap().parse().unwrap()).collect();
    let expected: Vec<usize> = scalar_variables(&doc)
        .iter()
        .enumerate()
        .filter(|(_, sv)| {
            let c = sv.attr("causality");
            (c == Some("output") && matches!(sv.attr("initial"), Some("calculated" | "approx")))
                || c == Some("calculatedParameter")
        })
        .map(|(j, _)| j + 1)
        .collect();
    assert_eq!(listed, expected);
    assert!(listed.contains(&index_of(&doc, "k")) && !listed.contains(&index_of(&doc, "e")));
    assert!(listed.windows(2).all(|w| w[0] < w[1]));
}

#[test]
fn unit_definitions_hold_exactly_the_used_units_with_their_exponents() {
    let doc = document();
    let units = doc.child("UnitDefinitions").unwrap().all("Unit");
    let names: Vec<&str> = units.iter().map(|u| u.attr("name").unwrap()).collect();
    for (v, i, _) in T.scalars() {
        if let Some(u) = v.element_unit(i) {
            assert!(names.contains(&u), "{u} used but not defined");
        }
    }
    assert!(!names.contains(&"unused"));
    let torque =
        units.iter().find(|u| u.attr("name") == Some("N.m")).unwrap().child("BaseUnit").unwrap();
    assert_eq!(
        (torque.attr("kg"), torque.attr("m"), torque.attr("s")),
        (Some("1"), Some("2"), Some("-2"))
    );
    let deg =
        units.iter().find(|u| u.attr("name") == Some("deg")).unwrap().child("BaseUnit").unwrap();
    assert_eq!(deg.attr("factor").map(|f| f.parse::<f64>().unwrap()), Some(DEG.factor));
}

#[test]
fn header_co_simulation_and_default_experiment_say_what_the_table_says() {
    let doc = document();
    assert_eq!(doc.name, "fmiModelDescription");
    assert_eq!(doc.attr("fmiVersion"), Some("2.0"));
    assert_eq!(doc.attr("modelName"), Some(T.model_name));
    assert_eq!(doc.attr("description"), Some(T.description));
    assert_eq!(doc.attr("guid"), Some(T.guid().as_str()));
    assert_eq!(doc.attr("variableNamingConvention"), Some("structured"));
    assert_eq!(doc.attr("generationDateAndTime"), Some("2024-01-02T03:04:05Z"));
    let cs = doc.child("CoSimulation").unwrap();
    assert_eq!(cs.attr("modelIdentifier"), Some(T.model_identifier));
    let flag = |k: &str| cs.attr(k).map(|v| v == "true");
    let c = T.capabilities;
    assert_eq!(flag("canGetAndSetFMUstate"), Some(c.can_get_and_set_fmu_state));
    assert_eq!(flag("canSerializeFMUstate"), Some(c.can_serialize_fmu_state));
    assert_eq!(
        flag("canHandleVariableCommunicationStepSize"),
        Some(c.can_handle_variable_communication_step_size)
    );
    assert_eq!(flag("providesDirectionalDerivative"), Some(c.provides_directional_derivative));
    assert_eq!(
        flag("canBeInstantiatedOnlyOncePerProcess"),
        Some(c.can_be_instantiated_only_once_per_process)
    );
    let de = doc.child("DefaultExperiment").unwrap();
    let num = |k: &str| de.attr(k).map(|v| v.parse::<f64>().unwrap());
    assert_eq!(num("stepSize"), Some(T.default_experiment.step_size));
    assert_eq!(num("stopTime"), T.default_experiment.stop_time);
    assert_eq!(num("tolerance"), T.default_experiment.tolerance);
    let cats = doc.listed("LogCategories", "Category", "name");
    assert_eq!(cats, T.log_categories.iter().map(|c| c.name).collect::<Vec<_>>());
    // Element order of the FMI 2.0 schema.
    let order = doc.names();
    assert_eq!(order, CO_SIMULATION_CHILDREN);
}

#[test]
fn enumeration_like_integers_list_their_choices_and_bounds_as_integers() {
    let doc = document();
    let robot = scalar_variables(&doc)[index_of(&doc, "robot") - 1];
    let d = robot.attr("description").unwrap();
    assert!(d.contains("1 = robot one") && d.contains("2 = robot two"), "{d}");
    let ty = type_element(robot);
    assert_eq!(
        (ty.attr("min"), ty.attr("max"), ty.attr("start")),
        (Some("1"), Some("2"), Some("1"))
    );
}

#[test]
fn special_characters_are_escaped_in_the_markup() {
    let xml = model_description_xml(&T, None).unwrap();
    assert!(!xml.contains("<model>") && !xml.contains("a<b"));
    assert!(xml.contains("&lt;&amp;&quot;&gt;"));
    assert!(!xml.contains("generationDateAndTime"));
}

#[test]
fn a_malformed_generation_date_is_rejected() {
    for bad in ["2024-01-02", "2024-01-02 03:04:05Z", "2024-01-02T03:04:05\"><x"] {
        assert!(
            matches!(model_description_xml(&T, Some(bad)), Err(DescriptionError::BadDate { .. })),
            "{bad}"
        );
    }
}

#[test]
fn the_writer_refuses_an_invalid_table() {
    let broken = with_extra(Var::real("nostart").input());
    assert!(matches!(
        model_description_xml(&broken, None),
        Err(DescriptionError::MissingStart { .. })
    ));
}

// ---------------------------------------------------------------- validate()

fn leak(vars: Vec<Var>) -> &'static [Var] {
    Box::leak(vars.into_boxed_slice())
}

fn with_extra(v: Var) -> Interface {
    let mut vars = T.variables.to_vec();
    vars.push(v);
    Interface { variables: leak(vars), ..T }
}

fn with_replaced(name: &str, f: impl Fn(Var) -> Var) -> Interface {
    let vars = T.variables.iter().map(|v| if v.name == name { f(*v) } else { *v }).collect();
    Interface { variables: leak(vars), ..T }
}

#[test]
fn the_test_table_itself_is_valid() {
    assert_eq!(validate(&T), Ok(()));
}

const TWICE_M: &[Unit] = &[Unit::si("m"), Unit::si("m")];

#[test]
fn validate_rejects_each_malformed_table() {
    use DescriptionError as E;
    type Case = (&'static str, Interface, fn(&E) -> bool);
    let cases: Vec<Case> = vec![
        ("duplicate name", with_extra(Var::real("q").output()), |e| {
            matches!(e, E::DuplicateVariable { .. })
        }),
        ("bad name", with_extra(Var::real("q[1]").output()), |e| {
            matches!(e, E::BadVariableName { .. })
        }),
        ("unit count", with_replaced("q", |v| v.units(&["m", "rad", "m"])), |e| {
            matches!(e, E::BadCount { what: "units", .. })
        }),
        ("start count", with_replaced("x", |v| v.start(Start::Real(&[1.0, 2.0, 3.0]))), |e| {
            matches!(e, E::BadCount { what: "start", .. })
        }),
        ("note count", with_replaced("tau", |v| v.element_notes(&["a", "b"])), |e| {
            matches!(e, E::BadNoteCount { .. })
        }),
        ("unknown unit", with_replaced("y", |v| v.units(&["furlong"])), |e| {
            matches!(e, E::UnknownUnit { .. })
        }),
        ("unit on Integer", with_replaced("robot", |v| v.units(&["m"])), |e| {
            matches!(e, E::UnitOnNonReal { .. })
        }),
        ("start of wrong type", with_replaced("gain", |v| v.start(Start::Integer(&[2]))), |e| {
            matches!(e, E::StartTypeMismatch { .. })
        }),
        ("input without start", with_replaced("enable", |v| v.start(Start::None)), |e| {
            matches!(e, E::MissingStart { .. })
        }),
        ("parameter without start", with_replaced("gain", |v| v.start(Start::None)), |e| {
            matches!(e, E::MissingStart { .. })
        }),
        ("approx without start", with_replaced("x", |v| v.start(Start::None)), |e| {
            matches!(e, E::MissingStart { .. })
        }),
        ("calculated with start", with_replaced("q", |v| v.start(Start::Real(&[0.0]))), |e| {
            matches!(e, E::ForbiddenStart { .. })
        }),
        (
            "independent with start",
            with_extra(Var::real("t").causality(Causality::Independent).start(Start::Real(&[0.0]))),
            |e| matches!(e, E::ForbiddenStart { .. }),
        ),
        ("input with initial", with_replaced("enable", |v| v.initial(Initial::Exact)), |e| {
            matches!(e, E::BadInitial { .. })
        }),
        ("parameter approx", with_replaced("gain", |v| v.initial(Initial::Approx)), |e| {
            matches!(e, E::BadInitial { .. })
        }),
        ("constant input", with_replaced("tau", |v| v.variability(Variability::Constant)), |e| {
            matches!(e, E::BadCombination { .. })
        }),
        (
            "continuous Integer",
            with_replaced("robot", |v| {
                v.variability(Variability::Continuous)
                    .causality(Causality::Output)
                    .start(Start::None)
            }),
            |e| matches!(e, E::ContinuousNonReal { .. }),
        ),
        ("unknown dependency", with_replaced("y", |v| v.depends_on(&["nothing"])), |e| {
            matches!(e, E::UnknownDependency { .. })
        }),
        ("dependency on a non-input", with_replaced("y", |v| v.depends_on(&["gain"])), |e| {
            matches!(e, E::DependencyNotInput { .. })
        }),
        ("depends_on on a non-output", with_replaced("k", |v| v.depends_on(&["tau"])), |e| {
            matches!(e, E::DependsOnNotOutput { .. })
        }),
        ("start above max", with_replaced("gain", |v| v.start(Start::Real(&[11.0]))), |e| {
            matches!(e, E::StartOutOfRange { .. })
        }),
        ("start below min", with_replaced("robot", |v| v.start(Start::Integer(&[0]))), |e| {
            matches!(e, E::StartOutOfRange { .. })
        }),
        ("min above max", with_replaced("gain", |v| v.min(20.0)), |e| {
            matches!(e, E::MinAboveMax { .. })
        }),
        ("fractional Integer bound", with_replaced("robot", |v| v.max(2.5)), |e| {
            matches!(e, E::NonIntegerBound { .. })
        }),
        ("bound on Boolean", with_replaced("enable", |v| v.max(1.0)), |e| {
            matches!(e, E::BoundsOnNonNumeric { .. })
        }),
        ("NaN start", with_replaced("gain", |v| v.start(Start::Real(&[f64::NAN]))), |e| {
            matches!(e, E::NotFinite { .. })
        }),
        (
            "start not a choice",
            with_replaced("robot", |v| v.max(3.0).start(Start::Integer(&[3]))),
            |e| matches!(e, E::StartNotAChoice { .. }),
        ),
        ("duplicate choice", with_replaced("robot", |v| v.choices(&[(1, "a"), (1, "b")])), |e| {
            matches!(e, E::DuplicateChoice { .. })
        }),
        ("choices on Real", with_replaced("gain", |v| v.choices(&[(1, "a")])), |e| {
            matches!(e, E::ChoicesOnNonInteger { .. })
        }),
        ("bad identifier", Interface { model_identifier: "test-fmu", ..T }, |e| {
            matches!(e, E::BadModelIdentifier { .. })
        }),
        ("duplicate unit", Interface { units: TWICE_M, variables: &[], ..T }, |e| {
            matches!(e, E::DuplicateUnit { .. })
        }),
        (
            "zero step",
            Interface {
                default_experiment: DefaultExperiment { step_size: 0.0, ..T.default_experiment },
                ..T
            },
            |e| matches!(e, E::BadDefaultExperiment { .. }),
        ),
        (
            "stop before start",
            Interface {
                default_experiment: DefaultExperiment {
                    stop_time: Some(-1.0),
                    ..T.default_experiment
                },
                ..T
            },
            |e| matches!(e, E::BadDefaultExperiment { .. }),
        ),
    ];
    for (what, iface, is_expected) in cases {
        match validate(&iface) {
            Err(e) if is_expected(&e) => {}
            other => panic!("{what}: got {other:?}"),
        }
    }
}

#[test]
fn allowed_initials_put_the_default_first_and_agree_with_effective_initial() {
    use Causality as C;
    use Variability as V;
    for c in [C::Parameter, C::CalculatedParameter, C::Input, C::Output, C::Local, C::Independent] {
        for v in [V::Constant, V::Fixed, V::Tunable, V::Discrete, V::Continuous] {
            let var = Var::real("z").causality(c).variability(v);
            if let Some(allowed) = allowed_initials(c, v) {
                assert_eq!(allowed.first().copied(), var.effective_initial(), "{c:?} {v:?}");
            }
        }
    }
}

// ---------------------------------------------------------------- documentation

#[test]
fn documentation_lists_every_scalar_with_its_value_reference_and_escapes_text() {
    let html = documentation_html(&T, &["binaries/linux64/test_fmu.so".to_string()]);
    assert!(html.starts_with("<!DOCTYPE html>"));
    assert!(html.contains("binaries/linux64/test_fmu.so"));
    // The step-refusal rule and one row per cause, escaped.
    assert!(html.contains("When fmi2DoStep refuses a step"));
    assert!(html.contains(
        "<tr><td>the state left the valid region</td><td><code>fmi2Discard</code></td>\
         <td><code>fmi2True</code></td><td>cannot repair it</td></tr>"
    ));
    assert!(html.contains("the tolerance was not met &lt;in time&gt;</td><td><code>fmi2Discard</code></td><td><code>fmi2False</code>"));
    let none = documentation_html(&Interface { step_refusals: &[], ..T }, &[]);
    assert!(!none.contains("refuses a step"));
    for (v, i, vr) in T.scalars() {
        let name = v.element_name(i);
        let row_start = html
            .find(&format!("<tr><td><code>{name}</code></td><td>{vr}</td>"))
            .unwrap_or_else(|| panic!("{name}"));
        assert!(html[row_start..].contains("</tr>"));
    }
    assert!(html.contains("Test &lt;model&gt; &amp; &quot;friends&quot;"));
    assert!(!html.contains("<model>") && !html.contains("a<b"));
    assert!(html.contains(&T.guid()));
    assert!(html.contains("canGetAndSetFMUstate"));
    assert!(html.contains("stepSize"));
}

// ---------------------------------------------------------------- the archive

pub(crate) fn scratch_dir(tag: &str) -> std::path::PathBuf {
    let d =
        std::env::temp_dir().join(format!("model-description-test-{}-{tag}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// One archive of the test table, written for `version` into a scratch folder: its entries'
/// names, sorted, and their contents.
pub(crate) struct Written {
    pub names: Vec<String>,
    zip: zip::ZipArchive<std::fs::File>,
    /// The scratch folder, removed when the archive is dropped.
    dir: std::path::PathBuf,
}

impl Drop for Written {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.dir);
    }
}

impl Written {
    /// Writes the archive with `binaries` (platform folder, extension, bytes) and
    /// `resources`, and checks that no partial file is left beside it.
    pub(crate) fn new(
        tag: &str,
        version: FmiVersion,
        binaries: &[(&'static str, &'static str, &[u8])],
        resources: &[(String, Vec<u8>)],
    ) -> Written {
        let dir = scratch_dir(tag);
        let paths: Vec<_> = binaries
            .iter()
            .map(|&(platform, extension, bytes)| {
                let path = dir.join(format!("{platform}.{extension}"));
                std::fs::write(&path, bytes).unwrap();
                path
            })
            .collect();
        let list: Vec<Binary> = binaries
            .iter()
            .zip(&paths)
            .map(|(&(platform, extension, _), path)| Binary { platform, extension, path })
            .collect();
        let out = dir.join("out/test_fmu.fmu");
        write_fmu_for(&T, version, &list, resources, &out).expect("archive written");
        assert!(!dir.join("out/test_fmu.fmu.partial").exists());
        let zip = zip::ZipArchive::new(std::fs::File::open(&out).unwrap()).unwrap();
        let mut names: Vec<String> =
            zip.file_names().map(|n| n.expect("utf-8 entry name").into_owned()).collect();
        names.sort();
        Written { names, zip, dir }
    }

    /// The bytes of entry `name`.
    pub(crate) fn read(&mut self, name: &str) -> Vec<u8> {
        let mut buf = Vec::new();
        std::io::Read::read_to_end(&mut self.zip.by_name(name).unwrap(), &mut buf).unwrap();
        buf
    }
}

#[test]
fn the_archive_holds_description_binaries_documentation_and_resources() {
    let so_bytes: Vec<u8> = (0..=255u8).cycle().take(10_000).collect();
    let resources = vec![("params/table.txt".to_string(), b"theta = 1".to_vec())];
    let binaries = [("linux64", "so", &so_bytes[..]), ("win64", "dll", b"MZ not really")];
    let mut zip = Written::new("archive", FmiVersion::Fmi2, &binaries, &resources);
    assert_eq!(
        zip.names,
        [
            "binaries/linux64/test_fmu.so",
            "binaries/win64/test_fmu.dll",
            "documentation/index.html",
            "modelDescription.xml",
            "resources/params/table.txt"
        ]
    );
    assert_eq!(zip.read("binaries/linux64/test_fmu.so"), so_bytes);
    assert_eq!(zip.read("binaries/win64/test_fmu.dll"), b"MZ not really");
    assert_eq!(zip.read("resources/params/table.txt"), b"theta = 1");
    let md = String::from_utf8(zip.read("modelDescription.xml")).unwrap();
    assert_eq!(md, model_description_xml(&T, None).unwrap());
    assert_eq!(parse(&md).attr("guid"), Some(T.guid().as_str()));
    let entries =
        ["binaries/linux64/test_fmu.so".to_string(), "binaries/win64/test_fmu.dll".to_string()];
    assert_eq!(
        String::from_utf8(zip.read("documentation/index.html")).unwrap(),
        documentation_html(&T, &entries)
    );
}

#[test]
fn packaging_fails_cleanly_on_a_missing_library_or_a_bad_resource_path() {
    let dir = scratch_dir("failures");
    let out = dir.join("x.fmu");
    fn linux(path: &std::path::Path) -> [Binary<'_>; 1] {
        [Binary { platform: "linux64", extension: "so", path }]
    }
    let no_such = dir.join("no-such.so");
    let missing = write_fmu(&T, &linux(&no_such), &[], &out);
    assert!(matches!(missing, Err(PackageError::Io { .. })), "{missing:?}");
    assert!(!out.exists());

    let lib = dir.join("lib.so");
    std::fs::write(&lib, b"\x7fELF").unwrap();
    let lib = linux(&lib);
    for bad in ["../escape", "/abs", "a//b", "a\\b", "", "./a"] {
        let r = write_fmu(&T, &lib, &[(bad.to_string(), vec![])], &out);
        assert!(matches!(r, Err(PackageError::BadResourcePath { .. })), "{bad}: {r:?}");
    }
    let dup = vec![("a".to_string(), vec![]), ("a".to_string(), vec![1])];
    assert!(matches!(write_fmu(&T, &lib, &dup, &out), Err(PackageError::DuplicateResource { .. })));
    let invalid = with_extra(Var::real("nostart").input());
    assert!(matches!(write_fmu(&invalid, &lib, &[], &out), Err(PackageError::Description(_))));
    assert!(matches!(write_fmu(&T, &[], &[], &out), Err(PackageError::NoBinary)));
    let twice = [lib[0], lib[0]];
    assert!(matches!(write_fmu(&T, &twice, &[], &out), Err(PackageError::DuplicateBinary { .. })));
    for (platform, extension) in [("../x", "so"), ("linux64", "s/o"), ("", "so")] {
        let bad = [Binary { platform, extension, ..lib[0] }];
        let r = write_fmu(&T, &bad, &[], &out);
        assert!(matches!(r, Err(PackageError::BadBinaryName { .. })), "{platform}: {r:?}");
    }
    assert!(!out.exists());
    let _ = std::fs::remove_dir_all(&dir);
}
