//! Tests of the Model Exchange declaration: what both writers make of it, the validator's
//! refusals, and the official schemas (with fmpy's rules) on ME+CS documents.

use crate::model_exchange::{guid_with_me, instantiation_token_with_me};
use crate::schema::validate_documents;
use crate::tests::{Node, T, parse};
use crate::*;

/// A second-order mechanical model `q̈ = f(q, q̇, τ)` with both kinds of outputs.
const M: Interface = Interface {
    model_name: "me test",
    model_identifier: "me_test",
    variables: &[
        Var::real("tau").array(2).input().start(Start::Real(&[0.0])),
        Var::real("m").fixed_parameter().start(Start::Real(&[1.0])),
        Var::real("q").array(2).output().initial(Initial::Exact).start(Start::Real(&[0.1, 0.2])),
        Var::real("qd").array(2).output().initial(Initial::Exact).start(Start::Real(&[0.0])),
        Var::real("qdd").array(2).describe("accelerations"),
        Var::real("pivot").describe("event indicator"),
        Var::real("energy").output(),
        Var::real("q_meas").array(2).output(),
        Var::real("y").output().depends_on(&["tau"]),
        Var::integer("n").output(),
    ],
    ..T
};

const ME: ModelExchange = ModelExchange {
    capabilities: MeCapabilities {
        provides_directional_derivatives: true,
        provides_adjoint_derivatives: true,
        can_get_and_set_fmu_state: true,
        ..MeCapabilities::NONE
    },
    states: &[
        StateDerivative {
            state: "q",
            derivative: "qd",
            dependencies: &[Dependency::same("qd", DependencyKind::Constant)],
        },
        StateDerivative {
            state: "qd",
            derivative: "qdd",
            dependencies: &[
                Dependency {
                    on: "q",
                    elements: Elements::Listed(&[2]),
                    kind: DependencyKind::Dependent,
                },
                Dependency::all("qd"),
                Dependency::all("tau"),
            ],
        },
    ],
    event_indicators: &["pivot"],
    outputs: &[
        OutputDependencies {
            output: "q",
            states: &[Dependency::same("q", DependencyKind::Constant)],
        },
        OutputDependencies {
            output: "qd",
            states: &[Dependency::same("qd", DependencyKind::Constant)],
        },
        OutputDependencies {
            output: "energy",
            states: &[Dependency::all("q"), Dependency::all("qd")],
        },
        OutputDependencies {
            output: "q_meas",
            states: &[Dependency {
                on: "q",
                elements: Elements::PerElement(&[&[2], &[1, 2]]),
                kind: DependencyKind::Dependent,
            }],
        },
        OutputDependencies { output: "y", states: &[] },
    ],
};

fn fmi2() -> String {
    model_description_xml_with_me(&M, Some(&ME), None).expect("valid declaration")
}

fn fmi3() -> String {
    model_description_xml3_with_me(&M, Some(&ME), None).expect("valid declaration")
}

/// `(index or valueReference, dependencies, dependenciesKind)` of each entry.
fn entries<'a>(nodes: &[&'a Node], key: &str) -> Vec<(&'a str, Option<&'a str>, Option<&'a str>)> {
    nodes
        .iter()
        .map(|n| (n.attr(key).unwrap(), n.attr("dependencies"), n.attr("dependenciesKind")))
        .collect()
}

#[test]
fn without_a_declaration_both_writers_give_the_co_simulation_documents() {
    assert_eq!(model_description_xml_with_me(&M, None, None), model_description_xml(&M, None));
    assert_eq!(model_description_xml3_with_me(&M, None, None), model_description_xml3(&M, None));
}

#[test]
fn fmi2_declares_model_exchange_before_co_simulation_with_the_same_identifier_and_flags() {
    let doc = parse(&fmi2());
    let names = doc.names();
    assert_eq!(&names[..2], ["ModelExchange", "CoSimulation"]);
    let me = doc.child("ModelExchange").unwrap();
    assert_eq!(me.attr("modelIdentifier"), Some("me_test"));
    assert_eq!(doc.child("CoSimulation").unwrap().attr("modelIdentifier"), Some("me_test"));
    assert_eq!(me.attr("providesDirectionalDerivative"), Some("true"));
    assert_eq!(me.attr("canGetAndSetFMUstate"), Some("true"));
    assert_eq!(me.attr("canSerializeFMUstate"), Some("false"));
    assert_eq!(me.attr("completedIntegratorStepNotNeeded"), Some("true"));
    assert_eq!(me.attr("providesAdjointDerivatives"), None, "no FMI 2.0 attribute");
    assert_eq!(doc.attr("numberOfEventIndicators"), Some("1"));
    assert_eq!(doc.attr("guid"), Some(guid_with_me(&M, &ME).as_str()));
    assert_ne!(guid_with_me(&M, &ME), M.guid());
}

#[test]
fn fmi2_derivative_attributes_are_the_one_based_indices_of_the_state_elements() {
    let doc = parse(&fmi2());
    let vars = doc.child("ModelVariables").unwrap().all("ScalarVariable");
    let derivative = |name: &str| {
        let v = vars.iter().find(|v| v.attr("name") == Some(name)).unwrap();
        v.child("Real").unwrap().attr("derivative")
    };
    // tau 1-2, m 3, q 4-5, qd 6-7, qdd 8-9, pivot 10, energy 11, q_meas 12-13, y 14, n 15
    assert_eq!(derivative("q[1]"), None);
    assert_eq!(derivative("qd[1]"), Some("4"));
    assert_eq!(derivative("qd[2]"), Some("5"));
    assert_eq!(derivative("qdd[1]"), Some("6"));
    assert_eq!(derivative("qdd[2]"), Some("7"));
    assert_eq!(derivative("pivot"), None);
}

#[test]
fn fmi2_model_structure_lists_exact_dependencies_and_the_initial_unknowns_of_the_rule() {
    let doc = parse(&fmi2());
    let ms = doc.child("ModelStructure").unwrap();
    let names = ms.names();
    assert_eq!(names, ["Outputs", "Derivatives", "InitialUnknowns"]);
    let c = Some("constant");
    let d4 = Some("dependent dependent dependent dependent");
    assert_eq!(
        entries(&ms.child("Derivatives").unwrap().all("Unknown"), "index"),
        [
            ("6", Some("6"), c),
            ("7", Some("7"), c),
            ("8", Some("1 2 5 6 7"), Some("dependent dependent dependent dependent dependent")),
            ("9", Some("1 2 5 6 7"), Some("dependent dependent dependent dependent dependent")),
        ]
    );
    assert_eq!(
        entries(&ms.child("Outputs").unwrap().all("Unknown"), "index"),
        [
            ("4", Some("4"), c),
            ("5", Some("5"), c),
            ("6", Some("6"), c),
            ("7", Some("7"), c),
            ("11", Some("4 5 6 7"), d4),
            ("12", Some("5"), Some("dependent")),
            ("13", Some("4 5"), Some("dependent dependent")),
            ("14", Some("1 2"), Some("dependent dependent")),
            ("15", None, None),
        ]
    );
    // Outputs with initial calculated, and the derivatives qdd (calculated); not the states
    // q, qd (initial exact), nor the local event indicator.
    let initial = ms.listed("InitialUnknowns", "Unknown", "index");
    assert_eq!(initial, ["8", "9", "11", "12", "13", "14", "15"]);
}

#[test]
fn fmi3_declares_model_exchange_with_derivatives_by_value_reference_and_event_indicators() {
    let doc = parse(&fmi3());
    let names = doc.names();
    assert_eq!(&names[..2], ["ModelExchange", "CoSimulation"]);
    let me = doc.child("ModelExchange").unwrap();
    assert_eq!(me.attr("modelIdentifier"), Some("me_test"));
    assert_eq!(me.attr("providesDirectionalDerivatives"), Some("true"));
    assert_eq!(me.attr("providesAdjointDerivatives"), Some("true"));
    assert_eq!(me.attr("needsCompletedIntegratorStep"), Some("false"));
    assert_eq!(doc.attr("numberOfEventIndicators"), None);
    assert_eq!(doc.attr("instantiationToken"), Some(instantiation_token_with_me(&M, &ME).as_str()));
    assert_ne!(instantiation_token_with_me(&M, &ME), M.instantiation_token());

    let vars = &doc.child("ModelVariables").unwrap().children;
    let derivative =
        |name: &str| vars.iter().find(|v| v.attr("name") == Some(name)).unwrap().attr("derivative");
    // time 0, tau 1, m 2, q 3, qd 4, qdd 5, pivot 6, energy 7, q_meas 8, y 9, n 10
    assert_eq!(derivative("q"), None);
    assert_eq!(derivative("qd"), Some("3"));
    assert_eq!(derivative("qdd"), Some("4"));

    let ms = doc.child("ModelStructure").unwrap();
    let order = ms.names();
    let first = |n: &str| order.iter().position(|o| *o == n).unwrap();
    assert!(first("Output") < first("ContinuousStateDerivative"));
    assert!(first("ContinuousStateDerivative") < first("InitialUnknown"));
    assert!(first("InitialUnknown") < first("EventIndicator"));
    assert_eq!(
        entries(&ms.all("ContinuousStateDerivative"), "valueReference"),
        [
            ("4", Some("4"), Some("constant")),
            ("5", Some("1 3 4"), Some("dependent dependent dependent")),
        ]
    );
    assert_eq!(
        entries(&ms.all("Output"), "valueReference"),
        [
            ("3", Some("3"), Some("constant")),
            ("4", Some("4"), Some("constant")),
            ("7", Some("3 4"), Some("dependent dependent")),
            ("8", Some("3"), Some("dependent")),
            ("9", Some("1"), Some("dependent")),
            ("10", None, None),
        ]
    );
    let initial: Vec<&str> =
        ms.all("InitialUnknown").iter().map(|u| u.attr("valueReference").unwrap()).collect();
    assert_eq!(initial, ["5", "7", "8", "9", "10"]);
    let indicators: Vec<&str> =
        ms.all("EventIndicator").iter().map(|u| u.attr("valueReference").unwrap()).collect();
    assert_eq!(indicators, ["6"]);
}

#[test]
fn model_exchange_and_co_simulation_documents_pass_the_official_schemas_and_fmpy() {
    let cs2 = model_description_xml(&T, None).unwrap();
    let cs3 = model_description_xml3(&T, None).unwrap();
    let (me2, me3) = (fmi2(), fmi3());
    let result = validate_documents(&[
        (FmiVersion::Fmi2, &me2),
        (FmiVersion::Fmi3, &me3),
        (FmiVersion::Fmi2, &cs2),
        (FmiVersion::Fmi3, &cs3),
    ]);
    if let Err(e) = result {
        panic!("{e}");
    }
}

#[test]
fn the_schema_check_finds_a_broken_document() {
    let broken = fmi2().replace("numberOfEventIndicators=\"1\"", "numberOfEventIndicators=\"x\"");
    assert!(matches!(
        validate_documents(&[(FmiVersion::Fmi2, &broken)]),
        Err(schema::SchemaError::Invalid { .. })
    ));
}

// ---------------------------------------------------------------- refusals

fn leak<T>(v: Vec<T>) -> &'static [T] {
    Box::leak(v.into_boxed_slice())
}

fn with_states(states: Vec<StateDerivative>) -> ModelExchange {
    ModelExchange { states: leak(states), ..ME }
}

fn state(state: &'static str, derivative: &'static str) -> StateDerivative {
    StateDerivative { state, derivative, dependencies: &[] }
}

/// Both writers refuse `me` with the same error, which `check` accepts.
fn refused(me: ModelExchange, check: impl Fn(&DescriptionError) -> bool) {
    let e2 = model_description_xml_with_me(&M, Some(&me), None).expect_err("refused");
    let e3 = model_description_xml3_with_me(&M, Some(&me), None).expect_err("refused");
    assert_eq!(e2, e3);
    assert!(check(&e2), "unexpected error: {e2}");
    assert_eq!(validate_model_exchange(&M, &me), Err(e2));
}

#[test]
fn a_state_or_derivative_that_is_not_in_the_table_is_refused_by_name() {
    refused(
        with_states(vec![state("nope", "qd")]),
        |e| matches!(e, DescriptionError::MeUnknownVariable { role: "state", variable } if variable == "nope"),
    );
    refused(
        with_states(vec![state("q", "der_q")]),
        |e| matches!(e, DescriptionError::MeUnknownVariable { role: "derivative", variable } if variable == "der_q"),
    );
}

#[test]
fn a_state_that_is_a_parameter_is_refused() {
    refused(
        with_states(vec![state("m", "pivot")]),
        |e| matches!(e, DescriptionError::MeNotContinuousUnknown { role: "state", variable, causality: Causality::Parameter, .. } if variable == "m"),
    );
}

#[test]
fn a_state_that_is_an_input_is_refused() {
    refused(
        with_states(vec![state("tau", "qdd")]),
        |e| matches!(e, DescriptionError::MeNotContinuousUnknown { role: "state", variable, causality: Causality::Input, .. } if variable == "tau"),
    );
}

#[test]
fn a_derivative_that_is_not_real_is_refused() {
    refused(
        with_states(vec![state("pivot", "n")]),
        |e| matches!(e, DescriptionError::MeNotContinuousUnknown { role: "derivative", variable, ty: BaseType::Integer, .. } if variable == "n"),
    );
}

#[test]
fn a_state_declared_twice_is_refused() {
    refused(
        with_states(vec![state("q", "qd"), state("q", "qdd")]),
        |e| matches!(e, DescriptionError::MeStateTwice { variable } if variable == "q"),
    );
}

#[test]
fn a_derivative_declared_twice_is_refused() {
    refused(
        with_states(vec![state("q", "qdd"), state("qd", "qdd")]),
        |e| matches!(e, DescriptionError::MeDerivativeTwice { variable } if variable == "qdd"),
    );
}

#[test]
fn a_state_that_is_its_own_derivative_is_refused() {
    refused(
        with_states(vec![state("q", "q")]),
        |e| matches!(e, DescriptionError::MeOwnDerivative { variable } if variable == "q"),
    );
}

#[test]
fn a_derivative_with_another_number_of_elements_is_refused() {
    refused(
        with_states(vec![state("q", "pivot")]),
        |e| matches!(e, DescriptionError::MeLengthMismatch { variable, of, elements: 1, expected: 2 } if variable == "pivot" && of == "q"),
    );
}

#[test]
fn an_element_wise_dependency_on_a_variable_of_another_length_is_refused() {
    let states = vec![
        state("q", "qd"),
        StateDerivative {
            state: "pivot",
            derivative: "energy",
            dependencies: leak(vec![Dependency::same("q", DependencyKind::Dependent)]),
        },
    ];
    refused(
        with_states(states),
        |e| matches!(e, DescriptionError::MeLengthMismatch { variable, of, .. } if variable == "energy" && of == "q"),
    );
}

#[test]
fn a_derivative_depending_on_a_parameter_or_a_non_state_is_refused() {
    for on in ["m", "qdd", "nope"] {
        let states = vec![StateDerivative {
            state: "q",
            derivative: "qd",
            dependencies: leak(vec![Dependency::all(on)]),
        }];
        refused(
            with_states(states),
            |e| matches!(e, DescriptionError::MeBadDependency { variable, on: o, inputs_allowed: true } if variable == "qd" && o == on),
        );
    }
}

#[test]
fn a_dependency_listed_twice_is_refused() {
    let states = vec![StateDerivative {
        state: "q",
        derivative: "qd",
        dependencies: leak(vec![
            Dependency::all("q"),
            Dependency::same("q", DependencyKind::Constant),
        ]),
    }];
    refused(
        with_states(states),
        |e| matches!(e, DescriptionError::MeDependencyTwice { variable, on } if variable == "qd" && on == "q"),
    );
}

#[test]
fn an_event_indicator_that_is_an_input_unknown_or_listed_twice_is_refused() {
    refused(
        ModelExchange { event_indicators: &["tau"], ..ME },
        |e| matches!(e, DescriptionError::MeNotContinuousUnknown { role: "event indicator", variable, .. } if variable == "tau"),
    );
    refused(
        ModelExchange { event_indicators: &["zz"], ..ME },
        |e| matches!(e, DescriptionError::MeUnknownVariable { role: "event indicator", variable } if variable == "zz"),
    );
    refused(
        ModelExchange { event_indicators: &["pivot", "pivot"], ..ME },
        |e| matches!(e, DescriptionError::MeEventIndicatorTwice { variable } if variable == "pivot"),
    );
}

#[test]
fn output_dependencies_of_a_non_output_twice_or_on_an_input_are_refused() {
    let outputs = |o: Vec<OutputDependencies>| ModelExchange { outputs: leak(o), ..ME };
    let out = |output, states| OutputDependencies { output, states };
    refused(
        outputs(vec![out("qdd", &[])]),
        |e| matches!(e, DescriptionError::MeNotAnOutput { variable } if variable == "qdd"),
    );
    refused(
        outputs(vec![out("y", &[]), out("y", &[])]),
        |e| matches!(e, DescriptionError::MeOutputTwice { variable } if variable == "y"),
    );
    // An output's inputs are its table's depends_on, not part of the declaration.
    refused(
        outputs(vec![out("y", leak(vec![Dependency::all("tau")]))]),
        |e| matches!(e, DescriptionError::MeBadDependency { variable, on, inputs_allowed: false } if variable == "y" && on == "tau"),
    );
}

#[test]
fn every_refusal_names_the_variable_in_its_message() {
    let e = validate_model_exchange(&M, &with_states(vec![state("m", "qd")])).unwrap_err();
    assert!(e.to_string().contains("\"m\""), "{e}");
}

#[test]
fn a_listed_element_outside_the_known_or_twice_is_refused() {
    for list in [&[0u32][..], &[3], &[1, 1]] {
        let states = vec![StateDerivative {
            state: "q",
            derivative: "qd",
            dependencies: leak(vec![Dependency {
                on: "q",
                elements: Elements::Listed(list),
                kind: DependencyKind::Dependent,
            }]),
        }];
        refused(
            with_states(states),
            |e| matches!(e, DescriptionError::MeBadElement { variable, on, elements: 2, .. } if variable == "qd" && on == "q"),
        );
    }
}

#[test]
fn per_element_dependencies_need_one_row_per_element() {
    let states = vec![StateDerivative {
        state: "q",
        derivative: "qd",
        dependencies: &[Dependency {
            on: "q",
            elements: Elements::PerElement(&[&[1]]),
            kind: DependencyKind::Constant,
        }],
    }];
    refused(
        with_states(states),
        |e| matches!(e, DescriptionError::MeRowCount { variable, rows: 1, elements: 2, .. } if variable == "qd"),
    );
}

#[test]
fn the_documentation_page_lists_the_model_exchange_declaration_and_its_token() {
    let cs = documentation_html_for(&M, FmiVersion::Fmi2, &[]);
    assert_eq!(documentation_html_with_me(&M, None, FmiVersion::Fmi2, &[]), cs);
    assert!(!cs.contains("Model Exchange"));
    let page = documentation_html_with_me(&M, Some(&ME), FmiVersion::Fmi2, &[]);
    assert!(page.contains("2.0 (Model Exchange and Co-Simulation)"));
    assert!(page.contains(&guid_with_me(&M, &ME)));
    assert!(page.contains("<th>providesDirectionalDerivative</th><td>true</td>"));
    assert!(page.contains("<tr><td><code>qd</code></td><td><code>qdd</code></td>"));
    assert!(page.contains("<code>q</code>: elements 2, dependent"));
    assert!(page.contains("Event indicators, in order: <code>pivot</code>."));
    let page3 = documentation_html_with_me(&M, Some(&ME), FmiVersion::Fmi3, &[]);
    assert!(page3.contains(&instantiation_token_with_me(&M, &ME)));
    assert!(page3.contains("<th>providesAdjointDerivatives</th><td>true</td>"));
}
