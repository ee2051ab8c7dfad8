//! The runtime through its C ABI: the exported `fmi2*` functions of this test binary are
//! called directly, as an FMI master would, with a logger that records every message.
//! Each test checks the returned status and the logged message.
#![cfg(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")))]

#[path = "support_fmi2/mod.rs"]
mod support;

use std::ffi::{CStr, CString};
use std::ptr::{null, null_mut};

use fmi_runtime::fmi2::ffi::*;
use support::oscillator::*;
use support::{Args, Fmu};

fmi_runtime::export_fmi2!(support::oscillator::Oscillator);

// --- identity --------------------------------------------------------------------------

#[test]
fn types_platform_is_default_and_version_is_2_0() {
    // SAFETY: no arguments; the result is a static C string.
    let (platform, version) =
        unsafe { (CStr::from_ptr(fmi2GetTypesPlatform()), CStr::from_ptr(fmi2GetVersion())) };
    assert_eq!(platform, c"default");
    assert_eq!(version, c"2.0");
}

// --- fmi2Instantiate -------------------------------------------------------------------

#[test]
fn instantiation_with_a_foreign_guid_is_refused_naming_both_guids() {
    let fmu = Fmu::instantiate(Args {
        guid: Some(CString::new("{not-our-guid}").unwrap()),
        ..Args::default()
    });
    assert!(fmu.c.is_null());
    let expected = support::interface().guid();
    fmu.assert_refused(fmi2Error, &["fmi2Instantiate", "{not-our-guid}", &expected]);
    let fmu = Fmu::instantiate(Args { guid: None, ..Args::default() });
    assert!(fmu.c.is_null());
    fmu.assert_refused(fmi2Error, &["fmuGUID is NULL"]);
}

#[test]
fn model_exchange_instantiation_is_refused() {
    let fmu = Fmu::instantiate(Args { fmu_type: fmi2ModelExchange, ..Args::default() });
    assert!(fmu.c.is_null());
    fmu.assert_refused(fmi2Error, &["fmi2Instantiate", "Co-Simulation only", "<ModelExchange>"]);
    let fmu = Fmu::instantiate(Args { fmu_type: 7, ..Args::default() });
    assert!(fmu.c.is_null());
    fmu.assert_refused(fmi2Error, &["fmuType 7 is not an fmi2Type"]);
}

#[test]
fn missing_callbacks_or_logger_give_null_without_crashing() {
    let guid = support::guid();
    // SAFETY: valid strings; the callbacks pointer is NULL, which the FMU must survive.
    let c = unsafe {
        fmi2Instantiate(c"a".as_ptr(), fmi2CoSimulation, guid.as_ptr(), null(), null(), 0, 0)
    };
    assert!(c.is_null());
    let env = support::Env::default();
    let cb = fmi2CallbackFunctions { logger: None, ..support::callbacks(&env) };
    // SAFETY: as above, with a callbacks struct that has no logger.
    let c = unsafe {
        fmi2Instantiate(c"a".as_ptr(), fmi2CoSimulation, guid.as_ptr(), null(), &cb, 0, 0)
    };
    assert!(c.is_null());
    assert!(env.records.borrow().is_empty());
}

#[test]
fn a_null_empty_or_blank_instance_name_is_refused_with_an_error() {
    // FMI 2.0 §2.1.5: "It is not allowed to provide a null pointer and this string must be
    // non-empty (in other words, must have at least one character that is no white space)."
    for (name, why) in [
        (None, "instanceName is NULL"),
        (Some(""), "instanceName is empty"),
        (Some(" \t"), "instanceName has only white space"),
    ] {
        let fmu = Fmu::instantiate(Args {
            name: name.map(|n| CString::new(n).unwrap()),
            ..Args::default()
        });
        assert!(fmu.c.is_null(), "{name:?} was accepted");
        fmu.assert_refused(fmi2Error, &[&format!("fmi2Instantiate: {why}")]);
    }
    let fmu = Fmu::instantiate(Args { name: Some(CString::new(" a").unwrap()), ..Args::default() });
    assert!(!fmu.c.is_null(), "{:?}", fmu.records());
}

// --- calls from inside the logger -----------------------------------------------------------

/// The re-entrant logger's environment: the messages it received, its plan and record.
type Reentry = support::common::Reentry<std::cell::RefCell<Vec<(fmi2Status, String)>>, fmi2Status>;
use support::common::Back;

/// A logger that records every message and, once armed, calls back into the instance from
/// inside the FMU's call. Received like `support::record_logger` (see its ABI note).
unsafe extern "C" fn reentrant_logger(
    env: fmi2ComponentEnvironment,
    _instance: fmi2String,
    status: fmi2Status,
    _category: fmi2String,
    _format: fmi2String,
    message: fmi2String,
) {
    // SAFETY: `env` is the test's `Reentry`, which outlives the instance; the runtime passes
    // the format "%s" and a NUL-terminated message.
    let (r, message) = unsafe {
        (&*env.cast::<Reentry>(), CStr::from_ptr(message).to_string_lossy().into_owned())
    };
    r.messages.borrow_mut().push((status, message));
    let c = r.instance.get() as fmi2Component;
    let Some(back) = r.armed.take() else { return };
    let mut x = [0.0];
    // SAFETY: `c` is the live instance whose call is running (the point of the test); the
    // array has the length passed.
    let s = unsafe {
        match back {
            Back::Free => {
                fmi2FreeInstance(c);
                fmi2OK
            }
            Back::Step => fmi2DoStep(c, 0.0, 0.1, fmi2False),
            Back::Get => fmi2GetReal(c, [S].as_ptr(), 1, x.as_mut_ptr()),
        }
    };
    r.statuses.borrow_mut().push(s);
}

#[test]
fn a_call_from_inside_the_logger_is_refused_and_a_free_from_there_frees_nothing() {
    for back in [Back::Free, Back::Step, Back::Get] {
        let r = Box::new(Reentry::default());
        let cb = fmi2CallbackFunctions {
            logger: support::as_logger(reentrant_logger),
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::from_ref(&*r).cast_mut().cast(),
        };
        let guid = support::guid();
        // SAFETY: valid strings and callbacks; `r` outlives the instance. loggingOn = true:
        // every call logs its call line (logCalls), so the logger runs inside each call.
        let c = unsafe {
            fmi2Instantiate(c"osc".as_ptr(), fmi2CoSimulation, guid.as_ptr(), null(), &cb, 0, 1)
        };
        assert!(!c.is_null());
        r.instance.set(c as usize);
        // SAFETY: a live instance throughout; arrays of the lengths passed.
        unsafe {
            assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(c), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(c), fmi2OK);
            let mut before = [0.0];
            assert_eq!(fmi2GetReal(c, [S].as_ptr(), 1, before.as_mut_ptr()), fmi2OK);
            r.armed.set(Some(back));
            assert_eq!(fmi2DoStep(c, 0.0, 0.1, fmi2False), fmi2OK, "{back:?}: the step goes on");
            if back != Back::Free {
                assert_eq!(*r.statuses.borrow(), [fmi2Error], "{back:?}");
            }
            let refusal = r
                .messages
                .borrow()
                .iter()
                .find(|m| m.0 == fmi2Error)
                .map(|m| m.1.clone())
                .unwrap_or_default();
            assert!(
                refusal.contains("refused: called from inside fmi2DoStep on the same instance"),
                "{back:?}: {refusal:?}"
            );
            // The instance is alive and took the one step: it steps on from 0.1.
            let mut after = [0.0];
            assert_eq!(fmi2GetReal(c, [S].as_ptr(), 1, after.as_mut_ptr()), fmi2OK);
            assert_ne!(after, before, "{back:?}");
            assert_eq!(fmi2DoStep(c, 0.1, 0.1, fmi2False), fmi2OK, "{back:?}");
            fmi2FreeInstance(c);
        }
    }
}

fn resource_dir_seen_by_model(location: Option<&str>) -> (String, Vec<support::Record>) {
    let fmu = Fmu::instantiate(Args {
        resource_location: location.map(|l| CString::new(l).unwrap()),
        ..Args::default()
    });
    assert!(!fmu.c.is_null());
    fmu.init(0.0, None);
    let (s, v) = fmu.get_strings(&[RESOURCES]);
    assert_eq!(s, fmi2OK);
    (v[0].clone(), fmu.records())
}

#[test]
fn resource_location_forms_reach_the_model_as_a_decoded_path() {
    for (location, path) in [
        ("file:/opt/fmu/resources", "/opt/fmu/resources"),
        ("file:///opt/fmu/resources", "/opt/fmu/resources"),
        ("file://localhost/opt/fmu/resources", "/opt/fmu/resources"),
        ("file:////server/share/resources", "//server/share/resources"),
        ("file:///opt/my%20fmu/resources", "/opt/my fmu/resources"),
    ] {
        let (seen, log) = resource_dir_seen_by_model(Some(location));
        assert_eq!(seen, path, "{location}");
        assert!(log.is_empty(), "{log:?}");
    }
    assert_eq!(resource_dir_seen_by_model(None).0, "");
}

#[test]
fn an_undecodable_resource_location_is_a_warning_and_no_resource_folder() {
    let (seen, log) = resource_dir_seen_by_model(Some("http://example.com/resources"));
    assert_eq!(seen, "");
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!(log[0].status, fmi2Warning);
    assert!(
        log[0].message.contains("\"http://example.com/resources\" is neither a file: URI"),
        "{:?}",
        log[0]
    );
    let (seen, log) = resource_dir_seen_by_model(Some("file:///opt/a%zzb"));
    assert_eq!(seen, "");
    assert!(log[0].message.contains("invalid percent escape \"%zz\""), "{:?}", log[0]);
}

// --- the state machine -----------------------------------------------------------------

#[test]
fn null_component_is_an_error_without_a_log() {
    let fmu = Fmu::new();
    // SAFETY: a NULL component is allowed input; nothing else is dereferenced.
    let statuses = unsafe {
        [
            fmi2DoStep(null_mut(), 0.0, 0.1, 0),
            fmi2EnterInitializationMode(null_mut()),
            fmi2Reset(null_mut()),
            fmi2GetReal(null_mut(), null(), 0, null_mut()),
            fmi2SetDebugLogging(null_mut(), 1, 0, null()),
        ]
    };
    assert_eq!(statuses, [fmi2Error; 5]);
    // SAFETY: freeing NULL is a no-op.
    unsafe { fmi2FreeInstance(null_mut()) };
    assert!(fmu.records().is_empty());
}

#[test]
fn do_step_before_initialization_is_refused_naming_the_state() {
    let fmu = Fmu::new();
    let s = fmu.step(0.0, 0.1);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2DoStep called in state Instantiated");
    assert_eq!(fmu.setup(None, 0.0, None), fmi2OK);
    assert_eq!(fmu.enter(), fmi2OK);
    let s = fmu.step(0.0, 0.1);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2DoStep called in state InitializationMode");
}

#[test]
fn initialization_calls_out_of_order_are_refused_and_leave_the_state_alone() {
    let fmu = Fmu::new();
    let s = fmu.exit();
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2ExitInitializationMode called in state Instantiated");
    let s = fmu.terminate();
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2Terminate called in state Instantiated");
    fmu.init(0.0, None);
    let s = fmu.setup(None, 0.0, None);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2SetupExperiment called in state StepComplete");
    // Refused calls changed nothing: stepping still works.
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
}

#[test]
fn values_cannot_be_read_before_initialization_mode() {
    let fmu = Fmu::new();
    let (s, _) = fmu.get_reals(&[S]);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2GetReal called in state Instantiated");
    assert_eq!(fmu.enter(), fmi2OK);
    let (s, v) = fmu.get_reals(&[K]);
    assert_eq!((s, v), (fmi2OK, vec![4.0]));
}

#[test]
fn terminated_instance_allows_reading_but_not_stepping() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
    assert_eq!(fmu.terminate(), fmi2OK);
    assert!(fmu.get_real(S).is_finite());
    let s = fmu.step(0.1, 0.1);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2DoStep called in state Terminated");
    assert_eq!(fmu.boolean_status(fmi2Terminated), (fmi2OK, fmi2True));
}

#[test]
fn cancel_step_is_refused_because_no_step_is_ever_pending() {
    let fmu = Fmu::initialized();
    // SAFETY: our live instance.
    let s = unsafe { fmi2CancelStep(fmu.c) };
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2CancelStep called in state StepComplete");
}

#[test]
fn derivatives_are_refused_as_not_provided() {
    let fmu = Fmu::initialized();
    let vr = [S];
    let (order, mut out) = ([1], [0.0]);
    // SAFETY: our live instance; arrays of length 1.
    let s = unsafe {
        fmi2GetDirectionalDerivative(
            fmu.c,
            vr.as_ptr(),
            1,
            vr.as_ptr(),
            1,
            out.as_ptr(),
            out.as_mut_ptr(),
        )
    };
    fmu.assert_refused(
        s,
        &["fmi2GetDirectionalDerivative: not provided by this FMU", "no Model Exchange"],
    );
    // SAFETY: as above.
    let s =
        unsafe { fmi2SetRealInputDerivatives(fmu.c, vr.as_ptr(), 1, order.as_ptr(), out.as_ptr()) };
    fmu.assert_refused(
        s,
        &["fmi2SetRealInputDerivatives: not supported", "canInterpolateInputs=\"false\""],
    );
    // SAFETY: as above.
    let s = unsafe {
        fmi2GetRealOutputDerivatives(fmu.c, vr.as_ptr(), 1, order.as_ptr(), out.as_mut_ptr())
    };
    fmu.assert_refused(
        s,
        &["fmi2GetRealOutputDerivatives: not supported", "maxOutputDerivativeOrder=\"0\""],
    );
    // None of these put the instance into an error state.
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
}

// --- setting and getting ---------------------------------------------------------------

#[test]
fn fixed_parameter_can_be_set_before_but_not_after_initialization() {
    let fmu = Fmu::new();
    assert_eq!(fmu.set_reals(&[K], &[9.0]), fmi2OK);
    assert_eq!(fmu.enter(), fmi2OK);
    assert_eq!(fmu.set_reals(&[K], &[16.0]), fmi2OK);
    assert_eq!(fmu.exit(), fmi2OK);
    let s = fmu.set_reals(&[K], &[25.0]);
    fmu.assert_refused(
        s,
        &[
            "fmi2SetReal: cannot set k (vr 2)",
            "causality=parameter, variability=fixed",
            "StepComplete",
        ],
    );
    assert_eq!(fmu.get_real(K), 16.0);
    let s = fmu.set_integers(&[N_SUB], &[8]);
    fmu.assert_refused(s, &["fmi2SetInteger: cannot set n_sub", "variability=fixed"]);
    let s = fmu.set_strings(&[LABEL], &["renamed"]);
    fmu.assert_refused(s, &["fmi2SetString: cannot set label", "variability=fixed"]);
}

#[test]
fn outputs_locals_and_constants_cannot_be_set_in_any_state() {
    let fmu = Fmu::new();
    for phase in 0..3 {
        for (vr, name) in
            [(S, "s[1]"), (S + 1, "s[2]"), (ENERGY, "energy"), (TOLERANCE_SEEN, "tolerance_seen")]
        {
            let s = fmu.set_reals(&[vr], &[0.5]);
            fmu.assert_refused(s, &[&format!("fmi2SetReal: cannot set {name} (vr {vr})")]);
        }
        let s = fmu.set_reals(&[M], &[2.0]);
        fmu.assert_refused(s, &["fmi2SetReal: cannot set m (vr 8): it is a constant"]);
        let s = fmu.set_integers(&[STEPS], &[3]);
        fmu.assert_refused(s, &["fmi2SetInteger: cannot set steps", "causality=output"]);
        let s = fmu.set_booleans(&[AT_REST], &[true]);
        fmu.assert_refused(s, &["fmi2SetBoolean: cannot set at_rest", "causality=output"]);
        let s = fmu.set_strings(&[RESOURCES], &["/x"]);
        fmu.assert_refused(s, &["fmi2SetString: cannot set resources", "causality=output"]);
        match phase {
            0 => assert_eq!(fmu.enter(), fmi2OK),
            1 => assert_eq!(fmu.exit(), fmi2OK),
            _ => {}
        }
    }
}

#[test]
fn tunable_parameter_and_input_can_be_set_between_steps_and_change_the_motion() {
    let free = Fmu::initialized();
    let driven = Fmu::initialized();
    assert_eq!(free.step(0.0, 0.1), fmi2OK);
    assert_eq!(driven.step(0.0, 0.1), fmi2OK);
    assert_eq!(driven.set_reals(&[D, F], &[2.0, 3.0]), fmi2OK);
    assert_eq!(driven.set_strings(&[NOTE], &[""]), fmi2OK);
    assert_eq!(free.step(0.1, 0.1), fmi2OK);
    assert_eq!(driven.step(0.1, 0.1), fmi2OK);
    // A push of +3 N against the restoring spring leaves the mass further out.
    assert!(
        driven.get_real(S) > free.get_real(S),
        "{} vs {}",
        driven.get_real(S),
        free.get_real(S)
    );
}

#[test]
fn an_input_with_a_start_value_can_be_set_when_instantiated() {
    let fmu = Fmu::new();
    assert_eq!(fmu.set_reals(&[F], &[1.5]), fmi2OK);
    assert_eq!(fmu.set_booleans(&[DISCARD], &[false]), fmi2OK);
    fmu.init(0.0, None);
    assert_eq!(fmu.get_real(F), 1.5);
}

#[test]
fn unknown_value_references_are_refused_naming_them() {
    let fmu = Fmu::initialized();
    let n_real = support::interface().count(fmi_runtime::model_description::BaseType::Real) as u32;
    let (s, _) = fmu.get_reals(&[S, n_real]);
    fmu.assert_refused(
        s,
        &[&format!("fmi2GetReal: unknown value reference {n_real} (no Real variable has it)")],
    );
    let (s, _) = fmu.get_integers(&[77]);
    fmu.assert_refused(s, &["fmi2GetInteger: unknown value reference 77"]);
    let (s, _) = fmu.get_booleans(&[4]);
    fmu.assert_refused(s, &["fmi2GetBoolean: unknown value reference 4"]);
    let (s, _) = fmu.get_strings(&[3]);
    fmu.assert_refused(s, &["fmi2GetString: unknown value reference 3"]);
    let s = fmu.set_reals(&[D, u32::MAX], &[1.0, 1.0]);
    fmu.assert_refused(s, &[&format!("fmi2SetReal: unknown value reference {}", u32::MAX)]);
    // Nothing of the refused call was applied (d keeps its start value).
    assert_eq!(fmu.get_real(D), 0.1);
}

#[test]
fn the_exported_value_reference_index_agrees_with_the_variable_table() {
    use fmi_runtime::index::Indexed;
    use fmi_runtime::model_description::BaseType;
    let index = <Oscillator as Indexed>::VR_INDEX;
    let table = support::interface();
    // The index was built from this table: the same variables, entry by entry, and every
    // value reference of the table resolves in the index to its own variable and element.
    // (Not pointer identity: each use of a `const` may be its own copy.)
    assert_eq!(index.interface.guid(), table.guid());
    assert_eq!(index.interface.variables.len(), table.variables.len());
    for (a, b) in index.interface.variables.iter().zip(table.variables) {
        assert_eq!((a.name, a.ty, a.count()), (b.name, b.ty, b.count()));
    }
    for (var, element, vr) in table.scalars() {
        let (found, e) = index.lookup(var.ty, vr).expect("every scalar has a slot");
        assert_eq!((found.name, e), (var.name, element), "{:?} vr {vr}", var.ty);
    }
    assert_eq!(index.agrees_with_interface(), Ok(()));
    // Every value reference of every type reads through the C ABI; the first one past the
    // end of each type is refused.
    let fmu = Fmu::initialized();
    let all = |ty| (0..support::interface().count(ty) as u32).collect::<Vec<_>>();
    assert_eq!(fmu.get_reals(&all(BaseType::Real)).0, fmi2OK);
    assert_eq!(fmu.get_integers(&all(BaseType::Integer)).0, fmi2OK);
    assert_eq!(fmu.get_booleans(&all(BaseType::Boolean)).0, fmi2OK);
    assert_eq!(fmu.get_strings(&all(BaseType::String)).0, fmi2OK);
    // A valid Real value reference is not an Integer one.
    let n_int = support::interface().count(BaseType::Integer) as u32;
    assert!(n_int <= S);
    let s = fmu.set_integers(&[S], &[1]);
    fmu.assert_refused(
        s,
        &[&format!("fmi2SetInteger: unknown value reference {S} (no Integer variable has it)")],
    );
}

#[test]
fn nan_and_infinite_reals_are_refused_naming_the_variable() {
    let fmu = Fmu::initialized();
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let s = fmu.set_reals(&[F], &[bad]);
        fmu.assert_refused(s, &[&format!("fmi2SetReal: value {bad} for F (vr 4) is not finite")]);
    }
    assert_eq!(fmu.get_real(F), 0.0);
}

#[test]
fn values_outside_min_max_are_refused_naming_the_bounds() {
    let fmu = Fmu::new();
    let s = fmu.set_reals(&[D], &[10.5]);
    fmu.assert_refused(
        s,
        &["fmi2SetReal: value 10.5 for d (vr 3) is outside [min, max] = [0, 10]"],
    );
    let s = fmu.set_reals(&[K], &[-1.0]);
    fmu.assert_refused(s, &["value -1 for k (vr 2) is outside [min, max] = [0, inf]"]);
    let s = fmu.set_integers(&[N_SUB], &[0]);
    fmu.assert_refused(
        s,
        &["fmi2SetInteger: value 0 for n_sub (vr 0) is outside [min, max] = [1, 1000]"],
    );
    assert_eq!(fmu.set_reals(&[D, K], &[10.0, 0.0]), fmi2OK);
    assert_eq!(fmu.set_integers(&[N_SUB], &[1000]), fmi2OK);
}

#[test]
fn null_arrays_with_a_nonzero_count_are_refused_and_empty_calls_succeed() {
    let fmu = Fmu::initialized();
    let vr = [S];
    let mut out = [0.0];
    // SAFETY: our live instance; every non-NULL array has the given length.
    let statuses = unsafe {
        [
            (
                fmi2GetReal(fmu.c, null(), 1, out.as_mut_ptr()),
                "fmi2GetReal: vr is NULL but its length is 1",
            ),
            (
                fmi2GetReal(fmu.c, vr.as_ptr(), 1, null_mut()),
                "fmi2GetReal: value is NULL but its length is 1",
            ),
            (
                fmi2SetReal(fmu.c, vr.as_ptr(), 1, null()),
                "fmi2SetReal: value is NULL but its length is 1",
            ),
            (
                fmi2GetInteger(fmu.c, null(), 2, null_mut()),
                "fmi2GetInteger: vr is NULL but its length is 2",
            ),
            (fmi2SetBoolean(fmu.c, null(), 1, null()), "fmi2SetBoolean: vr is NULL"),
            (fmi2GetString(fmu.c, vr.as_ptr(), 1, null_mut()), "fmi2GetString: value is NULL"),
            (
                fmi2SetDebugLogging(fmu.c, 1, 3, null()),
                "fmi2SetDebugLogging: categories is NULL but its length is 3",
            ),
            (fmi2GetFMUstate(fmu.c, null_mut()), "fmi2GetFMUstate: FMUstate is NULL"),
            (fmi2GetStatus(fmu.c, fmi2DoStepStatus, null_mut()), "fmi2GetStatus: value is NULL"),
            (
                fmi2GetRealStatus(fmu.c, fmi2LastSuccessfulTime, null_mut()),
                "fmi2GetRealStatus: value is NULL",
            ),
        ]
    };
    for (s, message) in statuses {
        assert_eq!(s, fmi2Error, "{message}");
        assert!(
            fmu.records().iter().any(|r| r.status == fmi2Error && r.message.starts_with(message)),
            "{message}"
        );
    }
    let strings = [null()];
    // SAFETY: a one-element array holding a NULL string, which must be refused.
    let s = unsafe { fmi2SetString(fmu.c, [NOTE].as_ptr(), 1, strings.as_ptr()) };
    fmu.assert_refused(s, &["fmi2SetString: value[0] (vr 1) is NULL"]);
    fmu.clear_log();
    // SAFETY: zero-length calls may pass NULL arrays.
    let empty = unsafe {
        [
            fmi2GetReal(fmu.c, null(), 0, null_mut()),
            fmi2SetReal(fmu.c, null(), 0, null()),
            fmi2GetString(fmu.c, null(), 0, null_mut()),
            fmi2SetString(fmu.c, null(), 0, null()),
        ]
    };
    assert_eq!(empty, [fmi2OK; 4]);
    assert!(fmu.records().is_empty());
}

#[test]
fn strings_from_get_string_stay_valid_until_the_next_get_string() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.set_strings(&[NOTE], &["first note"]), fmi2OK);
    let vrs = [LABEL, NOTE];
    let mut ptrs = [null(); 2];
    // SAFETY: our live instance; arrays of length 2.
    assert_eq!(unsafe { fmi2GetString(fmu.c, vrs.as_ptr(), 2, ptrs.as_mut_ptr()) }, fmi2OK);
    // Other calls in between do not invalidate them.
    assert_eq!(fmu.step(0.0, 0.1), fmi2Warning);
    assert!(fmu.get_real(S).is_finite());
    // SAFETY: the FMU keeps these strings until the next fmi2GetString.
    let texts = unsafe { [CStr::from_ptr(ptrs[0]), CStr::from_ptr(ptrs[1])] };
    assert_eq!(texts, [c"osc", c"first note"]);
}

#[test]
fn a_value_the_model_rejects_is_refused_and_leaves_the_instance_usable() {
    let fmu = Fmu::new();
    let s = fmu.set_strings(&[LABEL], &[""]);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2SetString: label must not be empty");
    // Nothing was changed, so the instance is not in state Error.
    fmu.init(0.0, None);
    assert_eq!(fmu.get_strings(&[LABEL]).1, ["osc"]);
}

// --- logging ---------------------------------------------------------------------------

#[test]
fn messages_use_a_percent_s_format_and_carry_user_text_verbatim() {
    let fmu = Fmu::initialized();
    let hostile = "100% %s %n %d %%";
    assert_eq!(fmu.set_strings(&[NOTE], &[hostile]), fmi2OK);
    // The model logs the note as a warning, so the step returns fmi2Warning.
    assert_eq!(fmu.step(0.0, 0.1), fmi2Warning);
    let last = fmu.last();
    assert_eq!(last.format, "%s");
    assert_eq!(
        (last.status, last.category.as_str(), last.message.as_str()),
        (fmi2Warning, "logStatusWarning", hostile)
    );
    assert_eq!(last.instance, "osc1");
    for r in fmu.records() {
        assert_eq!(r.format, "%s", "{r:?}");
    }
}

#[test]
fn unknown_log_category_is_refused_and_changes_nothing() {
    let fmu = Fmu::initialized();
    let s = fmu.debug_logging(true, &["logCalls", "logEverything"]);
    fmu.assert_refused(
        s,
        &["fmi2SetDebugLogging: unknown log category \"logEverything\"", "logStatusWarning"],
    );
    fmu.clear_log();
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
    assert!(fmu.records().is_empty(), "logCalls was switched on: {:?}", fmu.records());
}

#[test]
fn debug_logging_switches_call_and_model_messages_per_category() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.debug_logging(true, &["logCalls"]), fmi2OK);
    fmu.clear_log();
    assert_eq!(fmu.step(0.0, 0.25), fmi2OK);
    let log = fmu.records();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!((log[0].status, log[0].category.as_str()), (fmi2OK, "logCalls"));
    assert_eq!(
        log[0].message,
        "fmi2DoStep(currentCommunicationPoint=0, communicationStepSize=0.25, \
         noSetFMUStatePriorToCurrentPoint=false)"
    );
    assert_eq!(fmu.debug_logging(false, &["logCalls"]), fmi2OK);
    assert_eq!(fmu.debug_logging(true, &["logModel"]), fmi2OK);
    fmu.clear_log();
    assert_eq!(fmu.step(0.25, 0.25), fmi2OK);
    let log = fmu.records();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!(
        (log[0].category.as_str(), log[0].message.as_str()),
        ("logModel", "step from 0.25 by 0.25")
    );
    // An empty list switches every category.
    assert_eq!(fmu.debug_logging(false, &[]), fmi2OK);
    fmu.clear_log();
    assert_eq!(fmu.step(0.5, 0.25), fmi2OK);
    assert!(fmu.records().is_empty(), "{:?}", fmu.records());
}

#[test]
fn logging_on_at_instantiation_enables_every_category() {
    let fmu = Fmu::instantiate(Args { logging_on: true, ..Args::default() });
    assert!(
        fmu.records()
            .iter()
            .any(|r| r.category == "logCalls" && r.message.starts_with("fmi2Instantiate("))
    );
    fmu.init(0.0, None);
    assert!(
        fmu.records()
            .iter()
            .any(|r| r.category == "logModel" && r.message == "initializing from t = 0")
    );
}

#[test]
fn errors_are_logged_even_with_debug_logging_off() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.debug_logging(false, &[]), fmi2OK);
    fmu.clear_log();
    let s = fmu.step(1.0, 0.1);
    fmu.assert_refused(
        s,
        &["fmi2DoStep: currentCommunicationPoint 1 does not match the instance time 0"],
    );
    assert_eq!(fmu.records().len(), 1);
}

// --- time keeping ----------------------------------------------------------------------

#[test]
fn communication_point_mismatch_is_refused_with_both_times() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
    let s = fmu.step(0.2, 0.1);
    fmu.assert_refused(
        s,
        &["fmi2DoStep: currentCommunicationPoint 0.2 does not match the instance time 0.1"],
    );
    let s = fmu.step(0.1 - 1e-6, 0.1);
    fmu.assert_refused(
        s,
        &["currentCommunicationPoint 0.099999", "instance time 0.1", "tolerance 1e-9"],
    );
    // Within the tolerance (a rounding-error difference) the step is accepted.
    assert_eq!(fmu.step(0.1 + 1e-12, 0.1), fmi2OK);
}

#[test]
fn nonpositive_or_nonfinite_step_sizes_are_refused() {
    let fmu = Fmu::initialized();
    for h in [0.0, -0.1, f64::NAN, f64::INFINITY] {
        let s = fmu.step(0.0, h);
        fmu.assert_refused(
            s,
            &[&format!("fmi2DoStep: communicationStepSize {h} is not positive and finite")],
        );
    }
    let s = fmu.step(f64::NAN, 0.1);
    fmu.assert_refused(s, &["fmi2DoStep: currentCommunicationPoint NaN is not finite"]);
    assert_eq!(fmu.real_status(fmi2LastSuccessfulTime), (fmi2OK, 0.0));
}

#[test]
fn a_step_past_stop_time_is_refused_but_one_ending_at_it_is_accepted() {
    let fmu = Fmu::new();
    fmu.init(0.0, Some(0.3));
    let mut t = 0.0;
    for _ in 0..3 {
        assert_eq!(fmu.step(t, 0.1), fmi2OK);
        t += 0.1; // 0.30000000000000004 after three steps: within the tolerance of 0.3
    }
    let s = fmu.step(t, 0.1);
    fmu.assert_refused(s, &["fmi2DoStep: the step ends at 0.4", "past stopTime 0.3"]);
    let s = fmu.step(t, 1e-6);
    fmu.assert_refused(s, &["past stopTime 0.3"]);
}

#[test]
fn setup_experiment_rejects_stop_before_start_and_a_bad_tolerance() {
    let fmu = Fmu::new();
    let s = fmu.setup(None, 1.0, Some(0.5));
    fmu.assert_refused(
        s,
        &["fmi2SetupExperiment: stopTime 0.5 is not a finite time at or after startTime 1"],
    );
    let s = fmu.setup(Some(0.0), 0.0, None);
    fmu.assert_refused(s, &["fmi2SetupExperiment: tolerance 0 is not a positive finite number"]);
    let s = fmu.setup(None, f64::INFINITY, None);
    fmu.assert_refused(s, &["fmi2SetupExperiment: startTime inf is not finite"]);
}

#[test]
fn start_time_and_tolerance_reach_the_instance_and_the_model() {
    let fmu = Fmu::new();
    assert_eq!(fmu.setup(Some(1e-6), 2.5, None), fmi2OK);
    assert_eq!(fmu.enter(), fmi2OK);
    assert_eq!(fmu.exit(), fmi2OK);
    assert_eq!(fmu.get_real(TOLERANCE_SEEN), 1e-6);
    let s = fmu.step(0.0, 0.1);
    fmu.assert_refused(s, &["instance time 2.5"]);
    assert_eq!(fmu.step(2.5, 0.1), fmi2OK);
    let untold = Fmu::initialized();
    assert_eq!(untold.get_real(TOLERANCE_SEEN), -1.0);
}

#[test]
fn many_steps_of_a_non_representable_size_keep_the_time_of_either_master_summation() {
    // Master A accumulates t += h; master B computes t = i·h. Both are accepted at every
    // step, and the slave's time is the master's point + h exactly.
    let h = 0.1;
    let a = Fmu::initialized();
    let b = Fmu::initialized();
    let mut t = 0.0;
    for i in 0..20_000u32 {
        assert_eq!(a.step(t, h), fmi2OK, "A at step {i}: {:?}", a.last());
        assert_eq!(b.step(f64::from(i) * h, h), fmi2OK, "B at step {i}: {:?}", b.last());
        t += h;
    }
    assert_eq!(a.real_status(fmi2LastSuccessfulTime).1.to_bits(), t.to_bits());
    assert_eq!(b.real_status(fmi2LastSuccessfulTime).1.to_bits(), (19_999.0 * h + h).to_bits());
    // t += h has drifted away from 2000 by far more than one ulp; the slave followed it.
    assert!((t - 2000.0).abs() > 1e-10);
}

#[test]
fn variable_step_sizes_are_accepted() {
    let fmu = Fmu::initialized();
    let mut t = 0.0;
    for h in [0.1, 0.001, 0.5, 1e-7, 0.25] {
        assert_eq!(fmu.step(t, h), fmi2OK);
        t += h;
    }
    let (s, steps) = fmu.get_integers(&[STEPS]);
    assert_eq!((s, steps), (fmi2OK, vec![5]));
}

// --- model failures --------------------------------------------------------------------

#[test]
fn the_reason_of_a_discarded_step_is_delivered_with_logging_off_unless_switched_off() {
    // loggingOn = false (the default of `Fmu::initialized`): a master that rolls back or
    // gives up still learns why the step was refused.
    let fmu = Fmu::initialized();
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
    let before = fmu.get_state();
    assert_eq!(fmu.set_booleans(&[DISCARD], &[true]), fmi2OK);
    assert_eq!(fmu.step(0.1, 0.1), fmi2Discard);
    let last = fmu.last();
    assert_eq!((last.status, last.category.as_str()), (fmi2Discard, "logStatusDiscard"));
    assert!(last.message.contains("refused"), "{last:?}");
    // fmi2SetDebugLogging can still silence the category.
    assert_eq!(fmu.set_state(before), fmi2OK);
    assert_eq!(fmu.debug_logging(false, &["logStatusDiscard"]), fmi2OK);
    let n = fmu.records().len();
    assert_eq!(fmu.set_booleans(&[DISCARD], &[true]), fmi2OK);
    assert_eq!(fmu.step(0.1, 0.1), fmi2Discard);
    assert!(
        fmu.records()[n..].iter().all(|r| r.status != fmi2Discard),
        "{:?}",
        &fmu.records()[n..]
    );
}

#[test]
fn regression_a_refused_step_of_1e_320_s_printed_its_end_with_320_digits() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.debug_logging(true, &["logStatusDiscard"]), fmi2OK);
    assert_eq!(fmu.set_booleans(&[DISCARD], &[true]), fmi2OK);
    assert_eq!(fmu.step(0.0, 1e-320), fmi2Discard);
    let message = fmu.last().message;
    assert!(message.starts_with("fmi2DoStep: step from 0 to 1e-320 refused: "), "{message}");
    assert!(message.len() < 200, "{message}");
}

#[test]
fn a_discarded_step_gives_step_failed_and_the_status_queries_report_it() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
    let before = fmu.get_state();
    let x = fmu.get_real(S);
    assert_eq!(fmu.debug_logging(true, &["logStatusDiscard"]), fmi2OK);
    assert_eq!(fmu.set_booleans(&[DISCARD], &[true]), fmi2OK);
    assert_eq!(fmu.step(0.1, 0.1), fmi2Discard);
    let last = fmu.last();
    assert_eq!((last.status, last.category.as_str()), (fmi2Discard, "logStatusDiscard"));
    assert_eq!(
        last.message,
        "fmi2DoStep: step from 0.1 to 0.2 refused: discard was set at t = 0.1 \
         (a smaller step may succeed)"
    );
    assert_eq!(fmu.status(fmi2DoStepStatus), (fmi2OK, fmi2Discard));
    assert_eq!(fmu.real_status(fmi2LastSuccessfulTime), (fmi2OK, 0.1));
    assert_eq!(fmu.boolean_status(fmi2Terminated), (fmi2OK, fmi2False));
    assert_eq!(fmu.get_real(S), x, "the model kept the state at the start of the step");
    // FMI 2.0: from stepFailed only a roll-back (or terminate) leads on.
    let s = fmu.step(0.1, 0.05);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2DoStep called in state StepFailed");
    assert_eq!(fmu.set_state(before), fmi2OK);
    assert_eq!(fmu.status(fmi2DoStepStatus), (fmi2OK, fmi2OK));
    assert_eq!(fmu.step(0.1, 0.05), fmi2OK);
}

#[test]
fn a_model_error_in_do_step_puts_the_instance_into_error_until_restored() {
    let fmu = Fmu::initialized();
    let good = fmu.get_state();
    assert_eq!(fmu.set_booleans(&[FAIL], &[true]), fmi2OK);
    let s = fmu.step(0.0, 0.1);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2DoStep: fail was set at t = 0");
    // Diagnostics are allowed in Error, stepping and setting are not.
    assert!(fmu.get_real(S).is_finite());
    let s = fmu.step(0.0, 0.1);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2DoStep called in state Error");
    let s = fmu.set_booleans(&[FAIL], &[false]);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2SetBoolean called in state Error");
    let (s, _) = fmu.status(fmi2DoStepStatus);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2GetStatus called in state Error");
    // Restoring a state taken before the error recovers the instance.
    assert_eq!(fmu.set_state(good), fmi2OK);
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
}

#[test]
fn a_panic_in_do_step_is_caught_logged_and_recovered_by_reset() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.set_booleans(&[EXPLODE], &[true]), fmi2OK);
    let s = fmu.step(0.0, 0.1);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "panic in fmi2DoStep: explode was set at t = 0");
    let s = fmu.step(0.0, 0.1);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2DoStep called in state Error");
    assert_eq!(fmu.reset(), fmi2OK);
    fmu.init(0.0, None);
    assert_eq!(fmu.get_booleans(&[EXPLODE]), (fmi2OK, vec![fmi2False]));
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
}

// --- reset -----------------------------------------------------------------------------

#[test]
fn reset_restores_start_values_and_keeps_debug_settings() {
    let fmu = Fmu::new();
    let start = {
        let f = Fmu::initialized();
        f.snapshot()
    };
    assert_eq!(fmu.set_reals(&[K, X0], &[9.0, -2.0]), fmi2OK);
    assert_eq!(fmu.set_integers(&[N_SUB], &[7]), fmi2OK);
    fmu.init(0.0, Some(5.0));
    assert_eq!(fmu.set_strings(&[NOTE], &["tuned"]), fmi2OK);
    for i in 0..5 {
        assert_eq!(fmu.step(f64::from(i) * 0.1, 0.1), fmi2Warning);
    }
    assert_eq!(fmu.debug_logging(true, &["logCalls"]), fmi2OK);
    assert_eq!(fmu.reset(), fmi2OK);
    assert_eq!(fmu.last().message, "fmi2Reset()");
    // Back in Instantiated: a fixed parameter is settable again, no stopTime is left over.
    let s = fmu.step(0.5, 0.1);
    fmu.assert_refused(s, &["fmi2DoStep called in state Instantiated"]);
    assert_eq!(fmu.setup(None, 0.0, None), fmi2OK);
    assert_eq!(fmu.enter(), fmi2OK);
    assert_eq!(fmu.exit(), fmi2OK);
    assert_eq!(fmu.snapshot(), start);
    assert_eq!(fmu.step(0.0, 10.0), fmi2OK, "the old stopTime 5 would refuse this");
}

// --- status functions ------------------------------------------------------------------

#[test]
fn status_functions_answer_their_kinds_and_discard_the_others() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.status(fmi2DoStepStatus), (fmi2OK, fmi2OK));
    assert_eq!(fmu.step(0.0, 0.125), fmi2OK);
    assert_eq!(fmu.real_status(fmi2LastSuccessfulTime), (fmi2OK, 0.125));
    assert_eq!(fmu.boolean_status(fmi2Terminated), (fmi2OK, fmi2False));
    assert_eq!(fmu.debug_logging(true, &["logStatusDiscard"]), fmi2OK);
    let (s, _) = fmu.status(fmi2LastSuccessfulTime);
    assert_eq!(s, fmi2Discard);
    assert_eq!(
        fmu.last().message,
        "fmi2GetStatus: status kind fmi2LastSuccessfulTime is not provided by this function"
    );
    let (s, _) = fmu.real_status(fmi2Terminated);
    assert_eq!(s, fmi2Discard);
    let (s, _) = fmu.boolean_status(fmi2DoStepStatus);
    assert_eq!(s, fmi2Discard);
    let mut n = 0;
    // SAFETY: our live instance; `n` is writable.
    assert_eq!(unsafe { fmi2GetIntegerStatus(fmu.c, fmi2DoStepStatus, &mut n) }, fmi2Discard);
    assert_eq!(fmu.last().category, "logStatusDiscard");
    let mut text = null();
    // SAFETY: as above.
    let s = unsafe { fmi2GetStringStatus(fmu.c, fmi2PendingStatus, &mut text) };
    assert_eq!(s, fmi2Discard);
    assert!(
        fmu.last().message.starts_with(
            "fmi2GetStringStatus: fmi2PendingStatus is only defined while an fmi2DoStep is pending"
        ),
        "{:?}",
        fmu.last()
    );
    let (s, _) = fmu.status(42);
    fmu.assert_refused(s, &["fmi2GetStatus: 42 is not an fmi2StatusKind"]);
    assert_eq!(fmu.terminate(), fmi2OK);
    assert_eq!(fmu.boolean_status(fmi2Terminated), (fmi2OK, fmi2True));
}

#[test]
fn status_functions_are_refused_before_initialization() {
    let fmu = Fmu::new();
    let (s, _) = fmu.real_status(fmi2LastSuccessfulTime);
    fmu.assert_refused(s, &[]);
    assert_eq!(fmu.last().message, "fmi2GetRealStatus called in state Instantiated");
}
