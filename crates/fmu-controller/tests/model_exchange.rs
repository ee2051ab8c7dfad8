//! The controller's Model Exchange draft (`fmu_controller::model_exchange`): its documents
//! pass the official FMI 2.0 and FMI 3.0 schemas and fmpy's rules, it keeps every value
//! reference of the Co-Simulation table and adds `sample_period` after them, declares a
//! sampled system (no states, no event indicators), and the Co-Simulation document is the
//! one the table alone gives.

use fmu_controller::INTERFACE;
use fmu_controller::model_exchange::{
    DEFAULT_SAMPLE_PERIOD, ME_DRAFT, ME_DRAFT_INTERFACE, VR_SAMPLE_PERIOD, VR3_SAMPLE_PERIOD,
};
use model_description::schema::validate_documents;
use model_description::{
    FmiVersion, model_description_xml, model_description_xml_with_me,
    model_description_xml3_with_me,
};

fn fmi2() -> String {
    model_description_xml_with_me(&ME_DRAFT_INTERFACE, Some(&ME_DRAFT), None).expect("valid draft")
}

fn fmi3() -> String {
    model_description_xml3_with_me(&ME_DRAFT_INTERFACE, Some(&ME_DRAFT), None).expect("valid draft")
}

#[test]
fn the_model_exchange_draft_documents_pass_the_official_schemas_and_fmpy() {
    if let Err(e) = validate_documents(&[(FmiVersion::Fmi2, &fmi2()), (FmiVersion::Fmi3, &fmi3())])
    {
        panic!("{e}");
    }
}

#[test]
fn the_draft_keeps_every_value_reference_and_appends_sample_period() {
    for v in INTERFACE.variables {
        assert_eq!(ME_DRAFT_INTERFACE.vr(v.name), INTERFACE.vr(v.name), "{}", v.name);
        assert_eq!(ME_DRAFT_INTERFACE.vr3(v.name), INTERFACE.vr3(v.name), "{}", v.name);
    }
    assert_eq!(ME_DRAFT_INTERFACE.variables.len(), INTERFACE.variables.len() + 1);
    let last = ME_DRAFT_INTERFACE.variables.last().unwrap();
    assert_eq!(last.name, "sample_period");
    let reals = INTERFACE.variables.iter().filter(|v| v.ty == model_description::BaseType::Real);
    assert_eq!(VR_SAMPLE_PERIOD as usize, reals.map(|v| v.count() as usize).sum::<usize>());
    assert!(INTERFACE.variables.iter().all(|v| INTERFACE.vr3(v.name) < VR3_SAMPLE_PERIOD));
    let cs = model_description_xml(&INTERFACE, None).unwrap();
    assert!(!cs.contains("<ModelExchange") && !cs.contains("sample_period"));
}

#[test]
fn the_draft_declares_a_sampled_system_with_a_fixed_positive_period() {
    let xml = fmi2();
    assert!(xml.contains("numberOfEventIndicators=\"0\""), "no event indicators");
    assert!(!xml.contains("<Derivatives") && !xml.contains(" derivative=\""), "no states");
    let at = xml.find("name=\"sample_period\"").unwrap();
    let variable = &xml[at..at + xml[at..].find("</ScalarVariable>").unwrap()];
    assert!(variable.contains("causality=\"parameter\" variability=\"fixed\""), "{variable}");
    assert!(variable.contains("<Real unit=\"s\" min=\"1e-9\" start=\"0.0005\"/>"), "{variable}");
    assert_eq!(DEFAULT_SAMPLE_PERIOD, 0.0005);
    let xml3 = fmi3();
    assert!(!xml3.contains("<ContinuousStateDerivative") && !xml3.contains("<EventIndicator"));
    // Every output keeps the Co-Simulation dependencies: tau on q and q_other, θ̂ on none.
    let output = |name: &str| {
        let vr = format!("<Output valueReference=\"{}\" ", INTERFACE.vr3(name));
        xml3.lines().find(|l| l.contains(&vr)).unwrap_or_else(|| panic!("{name}")).to_string()
    };
    let (q, q_other) = (INTERFACE.vr3("q"), INTERFACE.vr3("q_other"));
    assert!(output("tau").contains(&format!("dependencies=\"{q} {q_other}\"")));
    assert!(output("qd_est").contains(&format!("dependencies=\"{q}\"")));
    assert!(output("theta_hat").contains("dependencies=\"\""));
}
