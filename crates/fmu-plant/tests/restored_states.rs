//! A restored FMU state passes the same checks as the setters and
//! fmi2ExitInitializationMode (`Model::validate_state`): each out-of-domain field, forged into
//! the bytes of a valid state (so that only the content is wrong), is refused, naming it; the
//! untouched state is accepted.

use fmi_runtime::{Experiment, InstanceContext, Model, NoLog};
use fmu_plant::PlantModel;
use fmu_plant::interface::*;

/// A marker value, distinct from every other double of a default state and valid for each
/// parameter forged below.
const MARKER: f64 = 0.987_654_321_098_765_4;

/// An initialized plant whose parameter `vr` holds `MARKER` (and, with `tolerance`, whose
/// experiment tolerance is `MARKER` too), as bytes.
fn state_with_marker(vr: Option<u32>, tolerance: bool) -> Vec<u8> {
    let context = InstanceContext { instance_name: "restore".into(), resource_dir: None };
    let mut m = PlantModel::instantiate(&context).unwrap();
    if let Some(vr) = vr {
        m.set_real(vr, MARKER).unwrap();
    }
    let tolerance = tolerance.then_some(MARKER);
    let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance };
    m.enter_initialization(&experiment, &mut NoLog).unwrap();
    m.exit_initialization(&mut NoLog).unwrap();
    let mut bytes = vec![];
    m.serialize(&mut bytes);
    bytes
}

/// The bytes with the `nth` occurrence of `MARKER` replaced by `value`.
fn forge(mut bytes: Vec<u8>, nth: usize, value: f64) -> Vec<u8> {
    let pattern = MARKER.to_le_bytes();
    let at = (0..bytes.len() - 7)
        .filter(|&i| bytes[i..i + 8] == pattern)
        .nth(nth)
        .unwrap_or_else(|| panic!("occurrence {nth} of the marker"));
    bytes[at..at + 8].copy_from_slice(&value.to_le_bytes());
    bytes
}

fn refusal(bytes: &[u8]) -> String {
    let m = PlantModel::deserialize(bytes).expect("the bytes decode");
    match m.validate_state() {
        Err(e) => e.to_string(),
        Ok(()) => panic!("a forged state was accepted"),
    }
}

#[test]
fn an_untouched_state_is_valid() {
    let bytes = state_with_marker(Some(VR_ENCODER_RESOLUTION), true);
    PlantModel::deserialize(&bytes).unwrap().validate_state().unwrap();
}

#[test]
fn a_state_with_a_parameter_outside_its_domain_is_refused_naming_it() {
    let cases: [(u32, f64, &str); 10] = [
        (VR_ENCODER_RESOLUTION, -5e-324, "encoder_resolution[1]"),
        (VR_ENCODER_RESOLUTION + 1, 1e300, "encoder_resolution[2]"),
        (VR_THETA_SCALE, 1e6, "theta_scale[1]"),
        (VR_ARMATURE, 1e300, "armature[1]"),
        (VR_REL_TOL, 1e300, "rel_tol"),
        (VR_ABS_TOL, 1e300, "abs_tol"),
        (VR_Q0 + 2, 1e300, "q0[3]"),
        (VR_QD0, f64::NAN, "qd0[1]"),
        (VR_NOISE_STD + 3, -1.0, "noise_std[4]"),
        (VR_TAU + 1, f64::INFINITY, "tau[2]"),
    ];
    for (vr, value, name) in cases {
        let bytes = forge(state_with_marker(Some(vr), false), 0, value);
        let why = refusal(&bytes);
        assert!(why.contains(name), "{name} = {value:e}: {why}");
    }
}

#[test]
fn a_state_with_a_bad_tolerance_or_a_non_finite_state_is_refused() {
    let why = refusal(&forge(state_with_marker(None, true), 0, -1.0));
    assert!(why.contains("tolerance"), "{why}");
    // q0[1] = MARKER: the first occurrence is the parameter, the second the state x.
    let why = refusal(&forge(state_with_marker(Some(VR_Q0), false), 1, f64::NAN));
    assert!(why.contains("position of joint q1"), "{why}");
}
