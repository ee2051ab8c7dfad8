//! Bugs the fuzzer found, each pinned by a test that states the correct behaviour and
//! failed while the bug was there. Both are fixed; the tests stay as regression tests.
//! A new bug gets a test here, `#[ignore]`d until the owning crate is fixed (see it fail
//! with `cargo test -p fmu-tests --release --test known_bugs -- --ignored`).
//!
//! B1 (extreme parameters) is fixed by physical ranges declared as min/max in the variable
//! tables (refused at fmi2SetReal), the plant's domain check (encoder_resolution 0 or at
//! least 1e-12) and its check of every derived quantity at fmi2ExitInitializationMode; B2
//! (forged states) by fmi2DeSerializeFMUstate refusing a state that would show a non-finite
//! Real.

use fmi_runtime::fmi2::ffi::*;
use fmu_tests::blob;
use fmu_tests::cases::{CASES, CONTROLLER, PLANT};
use fmu_tests::instance::Instance;
use fmu_tests::md::BaseType;

/// What is wrong with the Reals: the non-finite ones (if fmi2GetReal returns them with
/// fmi2OK, as it did before the runtime checked its outputs), or fmi2GetReal's refusal
/// (the runtime now returns fmi2Error naming the non-finite variable and the instance goes
/// to Error: no longer silent, but the value that caused it was accepted earlier without
/// complaint).
fn non_finite(inst: &Instance) -> Vec<String> {
    let md = &inst.fmu.md;
    let vrs = md.all(BaseType::Real);
    let before = inst.log().len();
    let (s, values) = inst.get_reals(&vrs);
    if s != fmi2OK {
        let why = inst.log().since(before).into_iter().map(|r| r.message);
        return why.map(|m| format!("fmi2GetReal returned {}: {m}", status_name(s))).collect();
    }
    vrs.iter()
        .zip(&values)
        .filter(|(_, x)| !x.is_finite())
        .map(|(vr, x)| format!("{} = {x}", md.lookup(BaseType::Real, *vr).expect("listed").name))
        .collect()
}

/// A parameter set to an extreme but finite value must be refused (by fmi2SetReal or at
/// fmi2ExitInitializationMode, with fmi2Error and a logged message naming the variable) or
/// give finite values. Before the fix these were accepted and their derived values
/// overflowed to ±Inf/NaN (shown with fmi2OK, or, now that fmi2GetReal refuses a non-finite
/// value, turned into an fmi2Error of a later fmi2GetReal, far from the cause).
#[test]
fn bug_extreme_parameter_values_give_non_finite_reals_with_fmi2ok() {
    let mut broken = Vec::new();
    // A refusal must be fmi2Error with an error logged that names the variable.
    let check_refusal =
        |fmu: &str, inst: &Instance, before: usize, s: fmi2Status, name: &str, x: f64| {
            let base = name.split('[').next().unwrap_or(name);
            let logged = inst.log().since(before);
            let named = logged.iter().any(|r| r.status == fmi2Error && r.message.contains(base));
            (s != fmi2Error || !named).then(|| {
                format!("{fmu} {name} = {x:e}: refused with {} and log {logged:?}", status_name(s))
            })
        };
    let plant_cases = [
        ("theta_scale[1]", f64::MAX),
        ("theta_scale[2]", -1e300),
        ("q0[1]", f64::MAX),
        ("q0[3]", -1e300),
        ("qd0[1]", 1e300),
        ("armature[1]", 1e300),
        ("encoder_resolution[1]", 5e-324),
        ("encoder_resolution[2]", 1e300),
        ("noise_std[1]", f64::MAX),
        ("abs_tol", 1e300),
    ];
    for (name, x) in plant_cases {
        let inst = Instance::create(PLANT.fmu(), "extreme");
        let before = inst.log().len();
        let s = inst.set_reals(&[inst.vr(name)], &[x]);
        if s != fmi2OK {
            broken.extend(check_refusal("cft_plant", &inst, before, s, name, x));
            continue;
        }
        let init = [inst.setup(None, 0.0, None), inst.enter(), inst.exit()];
        if init.contains(&fmi2Error) {
            continue; // refused at initialization: correct
        }
        let _ = inst.step(0.0, PLANT.step_size());
        let bad = non_finite(&inst);
        if !bad.is_empty() {
            broken.push(format!("cft_plant {name} = {x:e}: {bad:?}"));
        }
    }
    // Set in initialization mode, where the controller shows its derived parameters
    // (theta_hat0_used, Gamma_used, …) before fmi2ExitInitializationMode checks them.
    let controller_cases = [
        ("theta_rel_error[1]", -f64::MAX),
        ("theta_rel_error[5]", 1e300),
        ("theta_hat0[1]", f64::MAX),
        ("Gamma[1]", 5e-324),
        ("Gamma[2]", 1e300),
        ("Kp[1]", 1e300),
        ("Kd[1]", f64::MAX),
        ("Lambda[1]", 1e300),
        ("k", 1e300),
        ("k_schedule_k[1]", -1e300),
        ("x0[1]", 1e300),
        ("amplitude[2]", -f64::MAX),
        ("omega", 1e300),
        ("armature[1]", 1e300),
        ("lowpass_cutoff", f64::MAX),
        ("observer_bandwidth", 5e-324),
    ];
    for (name, x) in controller_cases {
        let inst = Instance::create(CONTROLLER.fmu(), "extreme");
        assert_eq!(inst.setup(None, 0.0, None), fmi2OK);
        assert_eq!(inst.enter(), fmi2OK);
        let before = inst.log().len();
        let s = inst.set_reals(&[inst.vr(name)], &[x]);
        if s != fmi2OK {
            broken.extend(check_refusal("cft_controller", &inst, before, s, name, x));
            continue;
        }
        let bad = non_finite(&inst);
        if !bad.is_empty() {
            broken.push(format!("cft_controller {name} = {x:e} in initialization mode: {bad:?}"));
            continue;
        }
        if inst.exit() == fmi2Error {
            continue; // refused at initialization: correct
        }
        let _ = inst.step(0.0, CONTROLLER.step_size());
        let bad = non_finite(&inst);
        if !bad.is_empty() {
            broken.push(format!("cft_controller {name} = {x:e}: {bad:?}"));
        }
    }
    assert!(
        broken.is_empty(),
        "extreme parameters not refused as they should be:\n{}",
        broken.join("\n")
    );
}

/// A serialized state whose checksum is right but whose model bytes hold a NaN must be
/// refused by fmi2DeSerializeFMUstate (or restore finite values); it is accepted, and the
/// restored instance shows NaN (or, now that fmi2GetReal refuses a non-finite value, fails
/// its next fmi2GetReal).
#[test]
fn bug_forged_fmu_state_with_nan_model_bytes_is_accepted_and_shows_nan() {
    let mut broken = Vec::new();
    for case in CASES {
        let inst = case.start(0);
        inst.step_ok(0.0, case.step_size());
        let state = inst.get_state();
        let original = inst.serialize(state);
        let layout = blob::layout(&original).expect("a valid blob");
        let mut shown = 0;
        for offset in 0..layout.model_len.saturating_sub(7) {
            let mut forged = original.clone();
            let at = layout.model_at + offset;
            forged[at..at + 8].copy_from_slice(&f64::NAN.to_bits().to_le_bytes());
            blob::reseal(&mut forged);
            let (s, mut restored) = inst.deserialize(&forged);
            if s != fmi2OK {
                continue;
            }
            assert_eq!(inst.set_state(restored), fmi2OK);
            if !non_finite(&inst).is_empty() {
                shown += 1;
            }
            // Back to the intact state (the instance may have gone to Error).
            assert_eq!(inst.set_state(state), fmi2OK);
            assert_eq!(inst.free_state(&mut restored), fmi2OK);
            inst.log().clear();
        }
        if shown > 0 {
            broken.push(format!(
                "{}: {shown} forged states with a NaN were accepted and show NaN (or fail the next read)",
                case.id
            ));
        }
    }
    assert!(broken.is_empty(), "{}", broken.join("\n"));
}
