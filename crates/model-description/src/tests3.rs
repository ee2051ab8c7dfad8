//! Tests of the FMI 3.0 writer, the FMI 3.0 documentation page and the FMI 3.0 archive,
//! against the same test table as the FMI 2.0 tests (`tests::T`).

use crate::tests::{CO_SIMULATION_CHILDREN, Node, T, Written, parse};
use crate::*;

fn document3() -> Node {
    let xml = model_description_xml3(&T, Some("2024-01-02T03:04:05Z")).expect("valid table");
    assert!(xml.starts_with("<?xml version=\"1.0\" encoding=\"UTF-8\"?>"));
    parse(&xml)
}

const TYPES: [&str; 4] = ["Float64", "Int32", "Boolean", "String"];

/// The variables of ModelVariables in document order (time first).
fn variables(doc: &Node) -> Vec<&Node> {
    let mv = doc.child("ModelVariables").expect("ModelVariables");
    assert!(mv.children.iter().all(|c| TYPES.contains(&c.name.as_str())), "only the four types");
    mv.children.iter().collect()
}

fn variable<'a>(doc: &'a Node, name: &str) -> &'a Node {
    variables(doc).into_iter().find(|v| v.attr("name") == Some(name)).expect(name)
}

#[test]
fn every_table_variable_is_one_fmi3_variable_with_its_dimension_and_value_reference() {
    let doc = document3();
    let vars = variables(&doc);
    assert_eq!(vars.len(), T.variables.len() + 1, "time plus one per table row");
    let time = vars[0];
    assert_eq!(time.attr("name"), Some("time"));
    assert_eq!(time.attr("valueReference"), Some("0"));
    assert_eq!(time.attr("causality"), Some("independent"));
    assert_eq!(time.attr("variability"), Some("continuous"));
    assert_eq!(time.attr("start"), None);
    for (i, (v, node)) in T.variables.iter().zip(&vars[1..]).enumerate() {
        assert_eq!(node.name, xml3::fmi3_type_name(v.ty), "{}", v.name);
        assert_eq!(node.attr("name"), Some(v.name));
        assert_eq!(node.attr("valueReference"), Some((i + 1).to_string().as_str()));
        assert_eq!(T.vr3(v.name), i as u32 + 1);
        let dims = node.all("Dimension");
        if v.len == 0 {
            assert!(dims.is_empty(), "{} is a scalar", v.name);
        } else {
            assert_eq!(dims.len(), 1, "{}: one dimension", v.name);
            assert_eq!(dims[0].attr("start"), Some(v.len.to_string().as_str()), "{}", v.name);
        }
        assert_eq!(node.attr("causality"), Some(xml::causality_name(v.causality)));
        assert_eq!(node.attr("variability"), Some(xml::variability_name(v.variability)));
    }
}

#[test]
fn value_references_are_unique_across_the_fmu() {
    let doc = document3();
    let mut seen = std::collections::HashSet::new();
    for v in variables(&doc) {
        assert!(seen.insert(v.attr("valueReference").unwrap().to_string()), "{v:?}");
    }
}

#[test]
fn start_values_are_given_for_every_element_in_element_order() {
    let doc = document3();
    // One start for all elements is repeated; per-element starts are kept in order.
    assert_eq!(variable(&doc, "tau").attr("start"), Some("0.0 0.0 0.0 0.0"));
    assert_eq!(variable(&doc, "x").attr("start"), Some("1.0 2.0"));
    assert_eq!(variable(&doc, "robot").attr("start"), Some("1"));
    assert_eq!(variable(&doc, "enable").attr("start"), Some("true"));
    // Strings carry their start as child elements, after the (absent) Dimension.
    let label = variable(&doc, "label");
    assert_eq!(label.attr("start"), None);
    let starts = label.all("Start");
    assert_eq!(starts.len(), 1);
    assert_eq!(starts[0].attr("value"), Some("a<b & \"c\""));
    // Calculated variables have none; inputs have no `initial`.
    assert_eq!(variable(&doc, "q").attr("start"), None);
    assert_eq!(variable(&doc, "q").attr("initial"), Some("calculated"));
    assert_eq!(variable(&doc, "tau").attr("initial"), None);
    assert_eq!(variable(&doc, "e").attr("initial"), Some("exact"));
    assert_eq!(variable(&doc, "x").attr("initial"), Some("approx"));
    for v in T.variables {
        let node = variable(&doc, v.name);
        let given =
            node.attr("start").map(|s| s.split(' ').count()).unwrap_or(0) + node.all("Start").len();
        let expected = if v.start == Start::None { 0 } else { v.count() as usize };
        assert_eq!(given, expected, "{}", v.name);
    }
}

#[test]
fn a_common_unit_is_the_unit_attribute_and_per_element_units_are_in_the_description() {
    let doc = document3();
    assert_eq!(variable(&doc, "tau").attr("unit"), Some("N.m"));
    assert_eq!(variable(&doc, "e").attr("unit"), Some("deg"));
    let q = variable(&doc, "q");
    assert_eq!(q.attr("unit"), None, "m and rad cannot share one unit attribute");
    assert_eq!(q.attr("description"), Some("position Elements: [1] m; [2] rad."));
    let tau = variable(&doc, "tau").attr("description").unwrap();
    assert_eq!(tau, "joint torque (eq. 3.1) <&\"> Elements: [1] q1; [2] q2; [3] q4; [4] q5.");
    let robot = variable(&doc, "robot").attr("description").unwrap();
    assert_eq!(robot, "which robot (values: 1 = robot one; 2 = robot two)");
    assert_eq!(variable(&doc, "robot").attr("min"), Some("1"));
    assert_eq!(variable(&doc, "gain").attr("max"), Some("10.0"));
    // The units used, and only those, are defined, with the same exponents as in FMI 2.0.
    let units = doc.listed("UnitDefinitions", "Unit", "name");
    assert_eq!(units, ["m", "rad", "N.m", "deg"]);
    let fmi2 = parse(&model_description_xml(&T, None).unwrap());
    let base = |doc: &Node, name: &str| {
        let u = doc.child("UnitDefinitions").unwrap().all("Unit");
        let u = u.into_iter().find(|u| u.attr("name") == Some(name)).unwrap();
        u.child("BaseUnit").unwrap().attrs.clone()
    };
    for u in units {
        assert_eq!(base(&doc, u), base(&fmi2, u), "{u}");
    }
}

#[test]
fn model_structure_lists_outputs_by_value_reference_with_whole_input_dependencies() {
    let doc = document3();
    let ms = doc.child("ModelStructure").unwrap();
    let outputs: Vec<(&str, &str)> = ms
        .all("Output")
        .iter()
        .map(|o| (o.attr("valueReference").unwrap(), o.attr("dependencies").unwrap()))
        .collect();
    let (q, y, e) = (T.vr3("q"), T.vr3("y"), T.vr3("e"));
    let deps_y = format!("{} {}", T.vr3("tau"), T.vr3("enable"));
    assert_eq!(
        outputs,
        [
            (q.to_string().as_str(), ""),
            (y.to_string().as_str(), deps_y.as_str()),
            (e.to_string().as_str(), "")
        ]
    );
    let initial: Vec<&str> =
        ms.all("InitialUnknown").iter().map(|u| u.attr("valueReference").unwrap()).collect();
    let k = T.vr3("k");
    assert_eq!(initial, [q.to_string(), y.to_string(), k.to_string()]);
    assert!(ms.all("InitialUnknown").iter().all(|u| u.attr("dependencies").is_none()));
    // The schema's element order: all Outputs before all InitialUnknowns.
    let names = ms.names();
    let first_initial = names.iter().position(|n| *n == "InitialUnknown").unwrap();
    assert!(names[first_initial..].iter().all(|n| *n == "InitialUnknown"));
}

#[test]
fn header_and_co_simulation_state_the_fmi3_capabilities() {
    let doc = document3();
    assert_eq!(doc.name, "fmiModelDescription");
    assert_eq!(doc.attr("fmiVersion"), Some("3.0"));
    assert_eq!(doc.attr("instantiationToken"), Some(T.instantiation_token().as_str()));
    assert_eq!(doc.attr("guid"), None);
    assert_eq!(doc.attr("numberOfEventIndicators"), None, "not an FMI 3.0 attribute");
    assert_eq!(doc.attr("generationDateAndTime"), Some("2024-01-02T03:04:05Z"));
    assert_eq!(doc.attr("modelName"), Some(T.model_name));
    let children = doc.names();
    assert_eq!(children, CO_SIMULATION_CHILDREN);
    let cs = doc.child("CoSimulation").unwrap();
    for (k, v) in [
        ("modelIdentifier", "test_fmu"),
        ("canGetAndSetFMUState", "true"),
        ("canSerializeFMUState", "true"),
        ("providesIntermediateUpdate", "false"),
        ("hasEventMode", "false"),
        ("mightReturnEarlyFromDoStep", "false"),
        ("canHandleVariableCommunicationStepSize", "true"),
        ("providesDirectionalDerivatives", "false"),
        ("providesPerElementDependencies", "false"),
    ] {
        assert_eq!(cs.attr(k), Some(v), "{k}");
    }
    let cats = doc.listed("LogCategories", "Category", "name");
    let expected: Vec<&str> = STANDARD_LOG_CATEGORIES.iter().map(|c| c.name).collect();
    assert_eq!(cats, expected);
    let de = doc.child("DefaultExperiment").unwrap();
    assert_eq!(de.attr("stopTime"), Some("2.0"));
    assert_eq!(de.attr("tolerance"), Some("1e-8"));
    assert_eq!(de.attr("stepSize"), Some("0.0005"));
}

#[test]
fn a_table_variable_called_time_is_refused_because_fmi3_needs_that_name() {
    const VARS: &[Var] = &[Var::real("time").output()];
    let mut t = T;
    t.variables = VARS;
    assert!(matches!(
        model_description_xml3(&t, None),
        Err(DescriptionError::DuplicateVariable { name }) if name == "time"
    ));
    assert!(model_description_xml(&t, None).is_ok(), "FMI 2.0 has no such rule");
}

#[test]
fn the_fmi3_documentation_lists_each_variable_once_with_its_fmi3_value_reference() {
    let entries = ["binaries/x86_64-linux/test_fmu.so".to_string()];
    let html = documentation_html_for(&T, FmiVersion::Fmi3, &entries);
    assert!(html.contains("3.0 (Co-Simulation)"));
    assert!(html.contains(&T.instantiation_token()));
    assert!(html.contains("binaries/x86_64-linux/test_fmu.so"));
    assert!(html.contains("<tr><td><code>time</code></td><td>0</td><td>Float64</td>"));
    let tau =
        format!("<tr><td><code>tau</code></td><td>{}</td><td>Float64</td><td>4</td>", T.vr3("tau"));
    assert!(html.contains(&tau), "{html}");
    assert!(!html.contains("tau[1]"), "arrays are not split into elements");
    assert!(html.contains("joint torque (eq. 3.1) &lt;&amp;&quot;&gt;"), "text is escaped");
    assert_eq!(
        documentation_html_for(&T, FmiVersion::Fmi2, &entries),
        documentation_html(&T, &entries)
    );
}

#[test]
fn the_fmi3_archive_holds_one_binary_per_platform_tuple() {
    let binaries =
        [("x86_64-linux", "so", &b"\x7fELF linux"[..]), ("x86_64-windows", "dll", b"MZ windows")];
    let mut zip = Written::new("archive3", FmiVersion::Fmi3, &binaries, &[]);
    assert_eq!(
        zip.names,
        [
            "binaries/x86_64-linux/test_fmu.so",
            "binaries/x86_64-windows/test_fmu.dll",
            "documentation/index.html",
            "modelDescription.xml",
        ]
    );
    let md = String::from_utf8(zip.read("modelDescription.xml")).unwrap();
    assert_eq!(md, model_description_xml3(&T, None).unwrap());
    assert_eq!(zip.read("binaries/x86_64-windows/test_fmu.dll"), b"MZ windows");
    assert_eq!(zip.read("binaries/x86_64-linux/test_fmu.so"), b"\x7fELF linux");
}

const WORDED_VARIABLES: &[Var] = &[Var::integer("n")
    .fixed_parameter()
    .start(Start::Integer(&[1]))
    .describe("more makes {DoStep} return {Discard}")];
const WORDED_REFUSALS: &[StepRefusal] =
    &[StepRefusal { cause: "refused by {SetReal} with {Discard}", terminal: true }];
/// The test table with texts that name FMI calls by placeholder.
const WORDED: Interface = Interface {
    description: "the memories advance in {DoStep}; the tolerance of {SetupExperiment}",
    step_refusals: WORDED_REFUSALS,
    variables: WORDED_VARIABLES,
    ..T
};

fn has_placeholder(text: &str) -> bool {
    wording::TERMS.iter().any(|t| text.contains(&format!("{{{}}}", t.name)))
}

#[test]
fn each_version_renders_the_tables_placeholders_in_its_own_words() {
    let xml2 = model_description_xml(&WORDED, None).unwrap();
    let html2 = documentation_html_for(&WORDED, FmiVersion::Fmi2, &[]);
    let xml3 = model_description_xml3(&WORDED, None).unwrap();
    let html3 = documentation_html_for(&WORDED, FmiVersion::Fmi3, &[]);
    for text in [&xml2, &html2] {
        assert!(!text.contains("fmi3") && !has_placeholder(text), "{text}");
        assert!(text.contains("fmi2DoStep") && text.contains("fmi2SetupExperiment"), "{text}");
    }
    assert!(xml2.contains("more makes fmi2DoStep return fmi2Discard"));
    assert!(html2.contains("refused by fmi2SetReal with fmi2Discard"));
    assert!(html2.contains("fmi2GetBooleanStatus(fmi2Terminated)"));
    for text in [&xml3, &html3] {
        assert!(!text.contains("fmi2") && !has_placeholder(text), "{text}");
        assert!(text.contains("fmi3DoStep") && text.contains("fmi3EnterInitializationMode"));
    }
    assert!(xml3.contains("more makes fmi3DoStep return fmi3Discard"));
    assert!(html3.contains("refused by fmi3SetFloat64 with fmi3Discard"));
    assert!(html3.contains("<code>terminateSimulation</code>"));
}

#[test]
fn the_guid_is_that_of_the_table_in_fmi2_words_and_the_token_that_in_fmi3_words() {
    const FMI2_VARIABLES: &[Var] =
        &[WORDED_VARIABLES[0].describe("more makes fmi2DoStep return fmi2Discard")];
    let fmi2_words = Interface {
        description: "the memories advance in fmi2DoStep; the tolerance of fmi2SetupExperiment",
        step_refusals: &[StepRefusal {
            cause: "refused by fmi2SetReal with fmi2Discard",
            terminal: true,
        }],
        variables: FMI2_VARIABLES,
        ..T
    };
    assert_eq!(WORDED.guid(), fmi2_words.guid());
    assert_ne!(WORDED.instantiation_token(), fmi2_words.instantiation_token());
}

#[test]
fn an_unknown_placeholder_is_refused() {
    let bad = Interface { description: "advances in {DoStpe}", ..T };
    assert!(matches!(
        validate(&bad),
        Err(DescriptionError::UnknownPlaceholder { placeholder, .. }) if placeholder == "DoStpe"
    ));
}
