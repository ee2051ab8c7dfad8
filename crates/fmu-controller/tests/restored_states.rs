//! A restored FMU state passes the same checks as the setters and
//! fmi2ExitInitializationMode (the FMU-state reader and `Model::validate_state`): each
//! out-of-domain field, forged into the bytes of a valid state (so that only the content is
//! wrong), is refused, naming it; the untouched state is accepted.

use fmi_runtime::{InstanceContext, Model, NoLog};
use fmu_controller::ControllerModel;
use fmu_controller::interface::*;

#[allow(dead_code)] // the helpers this file does not use serve the other test files
mod support;
use support::experiment;

/// A marker value, distinct from every other double of a default state and valid for each
/// parameter forged below.
const MARKER: f64 = 0.987_654_321_098_765_4;

/// A running controller (one step made) whose Real `vr` holds `MARKER`, as bytes.
fn state_with_marker(vr: u32, absolute: bool) -> Vec<u8> {
    let context = InstanceContext { instance_name: "restore".into(), resource_dir: None };
    let mut m = ControllerModel::instantiate(&context).unwrap();
    m.set_real(vr, MARKER).unwrap();
    m.set_boolean(VR_THETA_HAT0_ABSOLUTE, absolute).unwrap();
    m.values_set().unwrap();
    m.enter_initialization(&experiment(), &mut NoLog).unwrap();
    m.exit_initialization(&mut NoLog).unwrap();
    m.do_step(0.0, 5e-4, &mut NoLog).unwrap();
    let mut bytes = vec![];
    m.serialize(&mut bytes);
    bytes
}

/// The bytes with the occurrences `from..` of `MARKER` replaced by `value`.
fn forge(mut bytes: Vec<u8>, from: usize, value: f64) -> Vec<u8> {
    let pattern = MARKER.to_le_bytes();
    let at: Vec<usize> = (0..bytes.len() - 7).filter(|&i| bytes[i..i + 8] == pattern).collect();
    assert!(at.len() > from, "{} occurrences of the marker", at.len());
    for &i in &at[from..] {
        bytes[i..i + 8].copy_from_slice(&value.to_le_bytes());
    }
    bytes
}

/// Why the restore path (the reader, then `validate_state`) refuses the bytes.
fn refusal(bytes: &[u8]) -> String {
    match ControllerModel::deserialize(bytes).and_then(|m| m.validate_state()) {
        Err(e) => e.to_string(),
        Ok(()) => panic!("a forged state was accepted"),
    }
}

#[test]
fn an_untouched_state_is_valid() {
    let bytes = state_with_marker(VR_KP, false);
    ControllerModel::deserialize(&bytes).unwrap().validate_state().unwrap();
}

#[test]
fn a_state_with_a_parameter_outside_its_domain_is_refused_naming_it() {
    let cases: [(u32, f64, &str); 7] = [
        (VR_KP, -1.0, "Kp[1]"),
        (VR_LAMBDA + 1, -2.0, "Lambda[2]"),
        (VR_ARMATURE, 1e300, "armature[1]"),
        (VR_THETA_REL_ERROR + 4, 1e300, "theta_rel_error[5]"),
        (VR_OMEGA, 0.0, "omega"),
        (VR_LOWPASS_CUTOFF, -5e-324, "lowpass_cutoff"),
        (VR_K, f64::NAN, "k"),
    ];
    for (vr, value, name) in cases {
        // The first occurrence is the parameter (or input) as set.
        let bytes = forge(state_with_marker(vr, false), 0, value);
        let why = refusal(&bytes);
        assert!(why.contains(name), "{name} = {value:e}: {why}");
    }
}

#[test]
fn a_state_with_a_non_finite_memory_is_refused() {
    // θ̂(0) = theta_hat0[1] = MARKER: the parameter, then θ̂ in the memories and as shown.
    let bytes = forge(state_with_marker(VR_THETA_HAT0, true), 1, f64::NAN);
    let why = refusal(&bytes);
    assert!(why.contains("B_v1") && why.contains("not finite"), "{why}");
}
