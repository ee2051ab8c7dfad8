//! Bugs the fuzzer found, each pinned by a test that states the correct behaviour and
//! FAILS while the bug is there. They are `#[ignore]`d so that the suite stays green until
//! the owning crate is fixed; see them fail with
//! `cargo test -p fmu-tests --release --test known_bugs -- --ignored`.
//! When a bug is fixed: remove the `#[ignore]` here and its `fuzz::KnownBug` entry, which
//! excuses exactly this class of non-finite reads in the fuzz test.

use fmi2_slave::ffi::*;
use fmu_tests::blob;
use fmu_tests::cases::{CASES, CONTROLLER, PLANT};
use fmu_tests::instance::Instance;
use fmu_tests::md::BaseType;

/// What is wrong with the Reals: the non-finite ones (if fmi2GetReal returns them with
/// fmi2OK, as before fmi2-slave a815038), or fmi2GetReal's refusal (since a815038 the
/// runtime returns fmi2Error naming the non-finite variable: no longer silent, but the
/// value that caused it was accepted earlier without complaint).
fn non_finite(inst: &Instance) -> Vec<String> {
    let md = &inst.fmu.md;
    let vrs = md.all(BaseType::Real);
    let before = inst.log().len();
    let (s, values) = inst.get_reals(&vrs);
    if s != fmi2OK {
        let why = inst.log().since(before).into_iter().map(|r| r.message);
        return why
            .map(|m| format!("fmi2GetReal returned {}: {m}", status_name(s)))
            .collect();
    }
    vrs.iter()
        .zip(&values)
        .filter(|(_, x)| !x.is_finite())
        .map(|(vr, x)| {
            format!(
                "{} = {x}",
                md.lookup(BaseType::Real, *vr).expect("listed").name
            )
        })
        .collect()
}

/// A parameter set to an extreme but finite value must be refused (by fmi2SetReal or at
/// fmi2ExitInitializationMode) or give finite values; these are accepted and their derived
/// values overflow to ±Inf/NaN (shown with fmi2OK, or, since fmi2-slave a815038, turned
/// into an fmi2Error of a later fmi2GetReal, far from the cause).
#[test]
#[ignore = "known bug (fmu-plant, fmu-controller), reported to the lead: extreme parameters overflow derived values"]
fn bug_extreme_parameter_values_give_non_finite_reals_with_fmi2ok() {
    let mut broken = Vec::new();
    let plant_cases = [
        ("theta_scale[1]", f64::MAX),
        ("q0[1]", f64::MAX),
        ("qd0[1]", 1e300),
        ("encoder_resolution[1]", 5e-324),
        ("noise_std[1]", f64::MAX),
    ];
    for (name, x) in plant_cases {
        let inst = Instance::create(PLANT.fmu(), "extreme");
        if inst.set_reals(&[inst.vr(name)], &[x]) != fmi2OK {
            continue; // refused: correct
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
    // The controller checks its parameters at fmi2ExitInitializationMode, but shows the
    // overflow while initializing.
    let inst = Instance::create(CONTROLLER.fmu(), "extreme");
    assert_eq!(inst.setup(None, 0.0, None), fmi2OK);
    assert_eq!(inst.enter(), fmi2OK);
    if inst.set_reals(&[inst.vr("theta_rel_error[1]")], &[-f64::MAX]) == fmi2OK {
        let bad = non_finite(&inst);
        if !bad.is_empty() {
            broken.push(format!(
                "cft_controller theta_rel_error[1] = -MAX in initialization mode: {bad:?}"
            ));
        }
    }
    assert!(
        broken.is_empty(),
        "non-finite values read with fmi2OK:\n{}",
        broken.join("\n")
    );
}

/// A serialized state whose checksum is right but whose model bytes hold a NaN must be
/// refused by fmi2DeSerializeFMUstate (or restore finite values); it is accepted, and the
/// restored instance shows NaN (or, since fmi2-slave a815038, fails its next fmi2GetReal).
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
