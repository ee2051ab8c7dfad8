//! The plant's Model Exchange declaration (`fmu_plant::model_exchange`): its documents pass
//! the official FMI 2.0 and FMI 3.0 schemas and fmpy's rules, it is the one the model runs
//! (`Model::MODEL_EXCHANGE`), and the dependencies its FMI 2.0 document declares are exactly
//! the structural nonzeros of the exact Jacobians of `fmu_plant::ode` (∂F/∂x, ∂F/∂τ, ∂y/∂x)
//! at random states of both robots, with and without armature.

use cft_model::{Parameters, Robot, Vec4};
use fmi_runtime::Model;
use fmu_plant::INTERFACE;
use fmu_plant::PlantModel;
use fmu_plant::State;
use fmu_plant::model_exchange::MODEL_EXCHANGE;
use fmu_plant::ode::{OUTPUT_NAMES, PlantOde};
use model_description::schema::validate_documents;
use model_description::{
    FmiVersion, model_description_xml_with_me, model_description_xml3_with_me,
};
use std::collections::{BTreeMap, BTreeSet};

fn fmi2() -> String {
    model_description_xml_with_me(&INTERFACE, Some(&MODEL_EXCHANGE), None).expect("valid")
}

#[test]
fn the_model_exchange_documents_pass_the_official_schemas_and_fmpy() {
    let me3 =
        model_description_xml3_with_me(&INTERFACE, Some(&MODEL_EXCHANGE), None).expect("valid");
    if let Err(e) = validate_documents(&[(FmiVersion::Fmi2, &fmi2()), (FmiVersion::Fmi3, &me3)]) {
        panic!("{e}");
    }
}

#[test]
fn the_model_runs_the_declaration_the_archives_carry() {
    let declared = PlantModel::MODEL_EXCHANGE.expect("the plant provides Model Exchange");
    assert!(std::ptr::eq(declared, &MODEL_EXCHANGE));
    assert!(fmi2().contains("<ModelExchange"));
    // The two Model Exchange variables come last, so that every value reference the
    // Co-Simulation table had before them keeps its number.
    let names: Vec<&str> = INTERFACE.variables.iter().rev().take(2).map(|v| v.name).collect();
    assert_eq!(names, ["pivot_M", "qdd"]);
}

fn attr<'a>(line: &'a str, key: &str) -> Option<&'a str> {
    let start = line.find(&format!(" {key}=\""))? + key.len() + 3;
    Some(&line[start..start + line[start..].find('"')?])
}

/// The `<Unknown>`s of a ModelStructure list: unknown's name → (known's name → kind), or
/// `None` without `dependencies`.
fn unknowns(xml: &str, list: &str) -> BTreeMap<String, Option<BTreeMap<String, String>>> {
    let names: Vec<&str> = xml
        .lines()
        .filter(|l| l.trim_start().starts_with("<ScalarVariable "))
        .map(|l| attr(l, "name").unwrap())
        .collect();
    let name = |index: &str| names[index.parse::<usize>().unwrap() - 1].to_string();
    let body =
        &xml[xml.find(&format!("<{list}>")).unwrap()..xml.find(&format!("</{list}>")).unwrap()];
    body.lines()
        .filter(|l| l.trim_start().starts_with("<Unknown "))
        .map(|l| {
            let deps = attr(l, "dependencies").map(|d| {
                let kinds = attr(l, "dependenciesKind").unwrap().split(' ');
                d.split(' ').map(name).zip(kinds.map(str::to_string)).collect()
            });
            (name(attr(l, "index").unwrap()), deps)
        })
        .collect()
}

/// Row of F (ẋ = (qd, qdd)) of a derivative's element name, column of x or τ of a known's.
fn state_row(name: &str) -> usize {
    let (base, k) = name.trim_end_matches(']').split_once('[').unwrap();
    let k: usize = k.parse().unwrap();
    match base {
        "qd" => k - 1,
        "qdd" => 3 + k,
        _ => panic!("not a derivative: {name}"),
    }
}

/// `(true for τ, column)` of a known's element name.
fn known_column(name: &str) -> (bool, usize) {
    let (base, k) = name.trim_end_matches(']').split_once('[').unwrap();
    let k: usize = k.parse().unwrap();
    match base {
        "q" => (false, k - 1),
        "qd" => (false, 3 + k),
        "tau" => (true, k - 1),
        _ => panic!("not a known: {name}"),
    }
}

/// A small deterministic generator (splitmix64).
struct Uniform(u64);

impl Uniform {
    fn next(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^= z >> 31;
        lo + (hi - lo) * ((z >> 11) as f64 / (1u64 << 53) as f64)
    }
}

#[test]
fn the_declared_dependencies_are_exactly_the_nonzeros_of_the_exact_jacobians() {
    let xml = fmi2();
    let derivatives = unknowns(&xml, "Derivatives");
    let outputs = unknowns(&xml, "Outputs");
    // Every (row, column) the document declares, and the entries found nonzero.
    let mut declared_f: BTreeSet<(usize, bool, usize)> = BTreeSet::new();
    for (unknown, deps) in &derivatives {
        for known in deps.as_ref().expect("derivatives list their dependencies").keys() {
            let (is_tau, col) = known_column(known);
            declared_f.insert((state_row(unknown), is_tau, col));
        }
    }
    let mut declared_y: BTreeSet<(usize, usize)> = BTreeSet::new();
    for (unknown, deps) in &outputs {
        match OUTPUT_NAMES.iter().position(|n| n == unknown) {
            Some(row) => {
                for known in deps.as_ref().expect("state outputs list their dependencies").keys() {
                    let (is_tau, col) = known_column(known);
                    assert!(!is_tau, "no output depends on tau directly: {unknown}");
                    declared_y.insert((row, col));
                }
            }
            None => assert!(deps.is_none(), "{unknown} is undeclared: depends on every known"),
        }
    }
    assert_eq!(derivatives.len(), 8);
    let mut nonzero_f = BTreeSet::new();
    let mut nonzero_y = BTreeSet::new();
    let mut rng = Uniform(24);
    for robot in [Robot::One, Robot::Two] {
        for params in [Parameters::table_b1(robot), Parameters::published(robot)] {
            let ode = PlantOde::new(&params);
            let mut n = 0;
            while n < 100 {
                let mut x = State::zeros();
                x[0] = rng.next(-0.5, 0.5);
                x[1] = rng.next(-3.1, 3.1);
                x[2] = rng.next(-1.2, 0.2);
                x[3] = rng.next(-1.5, 1.5);
                for i in 4..8 {
                    x[i] = rng.next(-1.0, 1.0);
                }
                let tau = Vec4::from_fn(|_, _| rng.next(-20.0, 20.0));
                if ode.event_indicators(&x).unwrap()[0] <= 1e-2 {
                    continue;
                }
                n += 1;
                let l = ode.jacobian(&x, &tau).unwrap();
                let c = ode.output_jacobian(&x);
                for i in 0..8 {
                    for j in 0..8 {
                        if l.a[(i, j)] != 0.0 {
                            nonzero_f.insert((i, false, j));
                        }
                    }
                    for j in 0..4 {
                        if l.b[(i, j)] != 0.0 {
                            nonzero_f.insert((i, true, j));
                        }
                    }
                }
                for i in 0..OUTPUT_NAMES.len() {
                    for j in 0..8 {
                        if c[(i, j)] != 0.0 {
                            nonzero_y.insert((i, j));
                        }
                    }
                }
            }
        }
    }
    assert_eq!(declared_f, nonzero_f, "∂F/∂(x, τ): declared vs. nonzero");
    assert_eq!(declared_y, nonzero_y, "∂y/∂x: declared vs. nonzero");
    // der(q) = qd: the identity, the one dependency declared constant.
    for (unknown, deps) in &derivatives {
        let constant = deps.as_ref().unwrap().values().all(|k| k == "constant");
        assert_eq!(constant, unknown.starts_with("qd["), "{unknown}");
    }
}
