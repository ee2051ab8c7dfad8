//! The packaged FMI 3.0 FMUs' modelDescription.xml, made readable for the `fmi` crate
//! (`cft_cosim::fmi3_schema::readable`) and parsed by it, gives back what the XML says: the
//! same variables in the same order, each with every attribute of its element (and its
//! `<Dimension>`s) and nothing else, except the attributes removed; those are only the
//! unreadable ones of `<Float64>`, and each removed `unit` is one of the parsed
//! `<UnitDefinitions>`.
//!
//! Needs the packaged FMUs (`cargo run -p fmu-pack --release`, or `$CFT_FMU_DIR`).

use std::collections::BTreeMap;
use std::io::Read;
use std::path::{Path, PathBuf};

use cft_cosim::fmi3_schema::{UNREADABLE_FLOAT64_ATTRIBUTES, readable};
use fmi::fmi3::schema::{Fmi3ModelDescription, Variable};
use fmi::schema::fmi3::Dimension;
use fmi::schema::traits::FmiModelDescription;
use quick_xml::events::{BytesStart, Event};

fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fmu_dir() -> PathBuf {
    std::env::var_os("CFT_FMU_DIR")
        .map(|d| repo_root().join(d))
        .unwrap_or_else(|| repo_root().join("build/fmus"))
}

fn model_description(model: &str) -> String {
    let path = fmu_dir().join("fmi3").join(format!("{model}.fmu"));
    assert!(path.is_file(), "{} is missing: run `cargo run -p fmu-pack --release`", path.display());
    let mut zip = zip::ZipArchive::new(std::fs::File::open(&path).unwrap()).unwrap();
    let mut xml = String::new();
    zip.by_name("modelDescription.xml").unwrap().read_to_string(&mut xml).unwrap();
    xml
}

/// An attribute's value, typed as the schema types it: numbers compare by value (`0.0` and
/// `0` are the same Float64), a list element by element.
#[derive(Debug, PartialEq)]
enum Value {
    Text(String),
    Float(Vec<u64>),
    Int(Vec<i64>),
    Bool(Vec<bool>),
}

type Attributes = BTreeMap<String, Value>;

/// One variable as the XML says it: element name, attributes, the `<Dimension start>`s.
#[derive(Debug, PartialEq)]
struct Var {
    element: String,
    attributes: Attributes,
    dimensions: Vec<u64>,
}

fn floats(text: &str) -> Value {
    Value::Float(text.split_whitespace().map(|x| x.parse::<f64>().unwrap().to_bits()).collect())
}

fn ints(text: &str) -> Value {
    Value::Int(text.split_whitespace().map(|x| x.parse::<i64>().unwrap()).collect())
}

fn bools(text: &str) -> Value {
    Value::Bool(
        text.split_whitespace()
            .map(|x| match x {
                "true" | "1" => true,
                "false" | "0" => false,
                other => panic!("not a boolean: {other}"),
            })
            .collect(),
    )
}

/// The XML's value of `key` on `element`, typed by the FMI 3.0 schema.
fn typed(element: &str, key: &str, text: &str) -> Value {
    match (element, key) {
        (_, "valueReference" | "previous" | "derivative" | "clocks") => ints(text),
        (_, "canHandleMultipleSetPerTimeInstant" | "intermediateUpdate" | "reinit") => bools(text),
        ("Float64", "start" | "min" | "max") => floats(text),
        ("Int32", "start" | "min" | "max") => ints(text),
        ("Boolean", "start") => bools(text),
        _ => Value::Text(text.to_string()),
    }
}

fn attributes_of(e: &BytesStart) -> Vec<(String, String)> {
    e.attributes()
        .map(|a| {
            let a = a.unwrap();
            let key = a.key.into_inner().to_string();
            (key, a.normalized_value(quick_xml::XmlVersion::Implicit1_0).unwrap().into_owned())
        })
        .collect()
}

/// The variables of the XML, read by quick-xml (not by the schema crate), and the removed
/// attributes, as (variable, attribute, value).
fn xml_variables(xml: &str) -> (Vec<Var>, Vec<(String, String, String)>) {
    let mut reader = quick_xml::Reader::from_str(xml);
    let (mut vars, mut removed) = (Vec::new(), Vec::new());
    let mut inside = false;
    loop {
        let (e, empty) = match reader.read_event().unwrap() {
            Event::Eof => break,
            Event::Start(e) => (e, false),
            Event::Empty(e) => (e, true),
            Event::End(e) => {
                if e.name().into_inner() == "ModelVariables" {
                    inside = false;
                }
                continue;
            }
            _ => continue,
        };
        let element = e.name().into_inner().to_string();
        if element == "ModelVariables" {
            inside = !empty;
            continue;
        }
        if !inside {
            continue;
        }
        if element == "Dimension" {
            let v: &mut Var = vars.last_mut().expect("a Dimension inside a variable");
            let start = attributes_of(&e).into_iter().find(|(k, _)| k == "start");
            v.dimensions.push(start.expect("a fixed Dimension").1.parse().unwrap());
            continue;
        }
        assert!(
            matches!(element.as_str(), "Float64" | "Int32" | "Boolean"),
            "<{element}>: a variable type this test does not compare"
        );
        let mut attributes = Attributes::new();
        let mut name = String::new();
        for (key, text) in attributes_of(&e) {
            if key == "name" {
                name = text.clone();
            }
            if element == "Float64" && UNREADABLE_FLOAT64_ATTRIBUTES.contains(&key.as_str()) {
                removed.push((name.clone(), key, text));
            } else {
                attributes.insert(key.clone(), typed(&element, &key, &text));
            }
        }
        vars.push(Var { element, attributes, dimensions: Vec::new() });
    }
    (vars, removed)
}

fn put<T: ToString>(a: &mut Attributes, key: &str, value: Option<T>) {
    if let Some(v) = value {
        a.insert(key.to_string(), Value::Text(v.to_string()));
    }
}

fn put_value(a: &mut Attributes, key: &str, value: Option<Value>) {
    if let Some(v) = value {
        a.insert(key.to_string(), v);
    }
}

fn fixed(dimensions: &[Dimension]) -> Vec<u64> {
    dimensions.iter().map(|d| d.as_fixed().expect("a fixed Dimension")).collect()
}

/// Every field the schema crate read, written as the attribute it came from; fields it did
/// not find are left out, so an attribute the crate lost or invented shows as a difference.
macro_rules! parsed_common {
    ($x:expr, $element:literal, $a:ident) => {{
        $a.insert("name".into(), Value::Text($x.name.clone()));
        $a.insert("valueReference".into(), Value::Int(vec![i64::from($x.value_reference)]));
        put(&mut $a, "description", $x.description.as_ref());
        put(&mut $a, "causality", $x.causality);
        put(&mut $a, "variability", $x.variability);
        put(&mut $a, "initial", $x.initial);
        put(&mut $a, "declaredType", $x.declared_type.as_ref());
        put_value(
            &mut $a,
            "canHandleMultipleSetPerTimeInstant",
            $x.can_handle_multiple_set_per_time_instant.map(|b| Value::Bool(vec![b])),
        );
        put_value(
            &mut $a,
            "clocks",
            $x.clocks.as_ref().map(|c| Value::Int(c.0.iter().map(|&v| i64::from(v)).collect())),
        );
        put_value(
            &mut $a,
            "intermediateUpdate",
            $x.intermediate_update.map(|b| Value::Bool(vec![b])),
        );
        put_value(&mut $a, "previous", $x.previous.map(|v| Value::Int(vec![i64::from(v)])));
        assert!($x.annotations.is_none() && $x.aliases.is_empty(), "{}: no children", $x.name);
        Var { element: $element.into(), attributes: $a, dimensions: fixed(&$x.dimensions) }
    }};
}

fn parsed_variables(md: &Fmi3ModelDescription) -> Vec<Var> {
    md.model_variables
        .variables
        .iter()
        .map(|v| {
            let mut a = Attributes::new();
            match v {
                Variable::Float64(x) => {
                    let f = |v: &[f64]| Value::Float(v.iter().map(|x| x.to_bits()).collect());
                    put_value(&mut a, "start", x.start.as_ref().map(|s| f(&s.0)));
                    put_value(&mut a, "min", x.min.map(|m| f(&[m])));
                    put_value(&mut a, "max", x.max.map(|m| f(&[m])));
                    put_value(
                        &mut a,
                        "derivative",
                        x.derivative.map(|d| Value::Int(vec![d.into()])),
                    );
                    put_value(&mut a, "reinit", x.reinit.map(|b| Value::Bool(vec![b])));
                    parsed_common!(x, "Float64", a)
                }
                Variable::Int32(x) => {
                    let i = |v: &[i32]| Value::Int(v.iter().map(|&x| i64::from(x)).collect());
                    put_value(&mut a, "start", x.start.as_ref().map(|s| i(&s.0)));
                    put_value(&mut a, "min", x.min.map(|m| i(&[m])));
                    put_value(&mut a, "max", x.max.map(|m| i(&[m])));
                    put(&mut a, "quantity", x.quantity.as_ref());
                    parsed_common!(x, "Int32", a)
                }
                Variable::Boolean(x) => {
                    put_value(&mut a, "start", x.start.as_ref().map(|s| Value::Bool(s.0.clone())));
                    parsed_common!(x, "Boolean", a)
                }
                other => panic!("{other:?}: a variable type this test does not compare"),
            }
        })
        .collect()
}

fn check(model: &str) {
    let xml = model_description(model);
    assert!(
        Fmi3ModelDescription::deserialize(&xml).is_err(),
        "{model}: the schema crate now reads the file as it is: remove cft_cosim::fmi3_schema"
    );
    let readable = String::from_utf8(readable(xml.as_bytes()).unwrap()).unwrap();
    let md = Fmi3ModelDescription::deserialize(&readable).unwrap();
    let (expected, removed) = xml_variables(&xml);
    let parsed = parsed_variables(&md);
    assert_eq!(parsed.len(), expected.len(), "{model}: the number of variables");
    assert!(expected.len() > 10, "{model}: the table's variables are there");
    for (p, e) in parsed.iter().zip(&expected) {
        assert_eq!(p, e, "{model}");
    }
    // What was removed: only units, and each one a unit the file defines.
    assert!(!removed.is_empty(), "{model}: its Float64 variables have units");
    let units: Vec<&str> = md
        .unit_definitions
        .as_ref()
        .map(|u| u.units.iter().map(|u| u.name.as_str()).collect())
        .unwrap_or_default();
    for (var, key, value) in &removed {
        assert_eq!(key, "unit", "{model}: {var} loses only its unit");
        assert!(units.contains(&value.as_str()), "{model}: {var}'s unit {value} is defined");
    }
    // The readable document, read back by quick-xml, has the same variables without them.
    let (again, none) = xml_variables(&readable);
    assert!(none.is_empty());
    assert_eq!(again, expected, "{model}: the readable XML says the same, units aside");
}

#[test]
fn the_plants_parsed_variables_equal_its_xml_units_aside() {
    check("cft_plant");
}

#[test]
fn the_controllers_parsed_variables_equal_its_xml_units_aside() {
    check("cft_controller");
}
