//! The FMI 3.0 modelDescription.xml of the plant and the controller says what their variable
//! tables say: every table row is one variable with the table's value-reference numbering,
//! an array has its dimension, every element its start value, a common unit is the `unit`
//! attribute and differing units are listed per element in the description; the
//! controller's direct feedthrough is in ModelStructure.

use fmi_runtime::model_description::{
    BaseType, Causality, Interface, Start, Var, model_description_xml3,
};
use quick_xml::events::Event;
use std::collections::BTreeMap;

/// (element name, attributes) of every element of the document, in document order.
fn elements(xml: &str) -> Vec<(String, BTreeMap<String, String>)> {
    let mut reader = quick_xml::Reader::from_str(xml);
    let mut out = Vec::new();
    loop {
        match reader.read_event().expect("well-formed XML") {
            Event::Start(e) | Event::Empty(e) => {
                let attrs = e
                    .attributes()
                    .map(|a| {
                        let a = a.unwrap();
                        let value = a
                            .normalized_value(quick_xml::XmlVersion::Explicit1_0)
                            .unwrap()
                            .into_owned();
                        (a.key.into_inner().to_string(), value)
                    })
                    .collect();
                out.push((e.name().into_inner().to_string(), attrs));
            }
            Event::Eof => break,
            _ => {}
        }
    }
    out
}

fn type_name(ty: BaseType) -> &'static str {
    match ty {
        BaseType::Real => "Float64",
        BaseType::Integer => "Int32",
        BaseType::Boolean => "Boolean",
        BaseType::String => "String",
    }
}

fn check(iface: &Interface) {
    let xml = model_description_xml3(iface, None).unwrap();
    let all = elements(&xml);
    let vars: Vec<&(String, BTreeMap<String, String>)> = all
        .iter()
        .filter(|(n, a)| a.contains_key("valueReference") && n != "Output" && n != "InitialUnknown")
        .collect();
    assert_eq!(vars[0].1["name"], "time");
    assert_eq!(vars.len(), iface.variables.len() + 1);
    // The Dimension elements follow their variable in document order.
    let mut dims = Vec::new();
    let mut current: Option<String> = None;
    for (n, a) in &all {
        if a.contains_key("valueReference") && n != "Output" && n != "InitialUnknown" {
            current = Some(a["name"].clone());
        } else if n == "Dimension" {
            dims.push((current.clone().unwrap(), a["start"].clone()));
        }
    }
    for (i, v) in iface.variables.iter().enumerate() {
        let (name, a) = vars[i + 1];
        assert_eq!(name, type_name(v.ty), "{}", v.name);
        assert_eq!(a["name"], v.name);
        assert_eq!(a["valueReference"], (i + 1).to_string(), "{}", v.name);
        let dim: Vec<&String> = dims.iter().filter(|(n, _)| n == v.name).map(|(_, d)| d).collect();
        if v.len == 0 {
            assert!(dim.is_empty(), "{}", v.name);
        } else {
            assert_eq!(dim, [&v.len.to_string()], "{}", v.name);
        }
        check_start(v, a.get("start"));
        check_units(v, a);
    }
}

/// The table's start of element `e` (one value for all elements, or one per element), as
/// an xs:double / xs:int / xs:boolean literal.
fn table_start(v: &Var, e: usize) -> Option<String> {
    fn pick<T: Copy>(s: &[T], e: usize) -> T {
        if s.len() == 1 { s[0] } else { s[e] }
    }
    match v.start {
        Start::None | Start::String(_) => None,
        Start::Real(s) => Some(format!("{:?}", pick(s, e))),
        Start::Integer(s) => Some(pick(s, e).to_string()),
        Start::Boolean(s) => Some(pick(s, e).to_string()),
    }
}

fn check_start(v: &Var, start: Option<&String>) {
    let expected: Vec<String> = (0..v.count() as usize).filter_map(|e| table_start(v, e)).collect();
    match start {
        None => assert!(expected.is_empty(), "{}: starts {expected:?} missing", v.name),
        Some(s) => {
            let given: Vec<String> = s.split(' ').map(str::to_string).collect();
            assert_eq!(given, expected, "{}", v.name);
            assert_eq!(given.len(), v.count() as usize, "{}: one start per element", v.name);
        }
    }
}

fn check_units(v: &Var, a: &BTreeMap<String, String>) {
    let units: Vec<&str> = (0..v.count()).filter_map(|e| v.element_unit(e)).collect();
    let common = !units.is_empty() && units.iter().all(|u| *u == units[0]);
    match a.get("unit") {
        Some(u) => assert!(common && u == units[0], "{}", v.name),
        None if common => panic!("{}: the common unit {} is missing", v.name, units[0]),
        None if !units.is_empty() => {
            let d = &a["description"];
            for (e, u) in units.iter().enumerate() {
                assert!(d.contains(&format!("[{}] ", e + 1)) && d.contains(u), "{}: {d}", v.name);
            }
        }
        None => {}
    }
}

#[test]
fn the_plant_description_matches_its_table() {
    check(&fmu_plant::INTERFACE);
    let xml = model_description_xml3(&fmu_plant::INTERFACE, None).unwrap();
    assert!(xml.contains("name=\"theta_scale\""));
    assert_eq!(xml.matches("<Dimension start=\"32\"/>").count(), 2, "theta_scale and theta");
}

#[test]
fn the_controller_description_matches_its_table_and_declares_its_feedthrough() {
    let iface = &fmu_controller::INTERFACE;
    check(iface);
    let xml = model_description_xml3(iface, None).unwrap();
    let outputs: BTreeMap<String, String> = elements(&xml)
        .into_iter()
        .filter(|(n, _)| n == "Output")
        .map(|(_, a)| (a["valueReference"].clone(), a["dependencies"].clone()))
        .collect();
    let n_outputs = iface.variables.iter().filter(|v| v.causality == Causality::Output).count();
    assert_eq!(outputs.len(), n_outputs, "one Output per output variable");
    let (q, q_other) = (iface.vr3("q"), iface.vr3("q_other"));
    assert_eq!(outputs[&iface.vr3("tau").to_string()], format!("{q} {q_other}"));
    assert_eq!(outputs[&iface.vr3("e").to_string()], q.to_string());
    assert_eq!(outputs[&iface.vr3("theta_hat").to_string()], "", "a memory: no feedthrough");
    assert!(xml.contains("<Dimension start=\"12\"/>"));
}
