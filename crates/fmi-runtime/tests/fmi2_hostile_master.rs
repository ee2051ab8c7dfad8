//! A hostile master through the C ABI: steps that cannot be represented, skipped
//! communication points, forged FMU states with a valid checksum, values the model refuses,
//! booleans other than 0 and 1, misleading messages, status queries, non-ASCII resource
//! locations and panics. Each test is named after the bug it pins; each failed before the
//! fix.
#![cfg(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")))]

#[path = "support_fmi2/mod.rs"]
mod support;

use std::ffi::CString;
use std::ptr::null;

use fmi_runtime::Model;
use fmi_runtime::fmi2::ffi::*;
use support::oscillator::*;
use support::{Args, Fmu};

fmi_runtime::export_fmi2!(support::oscillator::Oscillator);

const H: f64 = 5e-4;

/// An initialized instance from `start` after `n` steps of `H`; the time it is at.
fn stepped(start: f64, n: u32) -> (Fmu, f64) {
    let fmu = Fmu::new();
    fmu.init(start, None);
    let mut t = start;
    for _ in 0..n {
        assert_eq!(fmu.step(t, H), fmi2OK, "{:?}", fmu.records());
        t += H;
    }
    (fmu, t)
}

/// The instance's time (fmi2LastSuccessfulTime).
fn time(fmu: &Fmu) -> f64 {
    let (s, t) = fmu.real_status(fmi2LastSuccessfulTime);
    assert_eq!(s, fmi2OK);
    t
}

// --- the time rule ---------------------------------------------------------------------

#[test]
fn a_step_with_t_plus_h_equal_to_t_is_refused_and_the_instance_steps_on() {
    let (fmu, t) = stepped(0.0, 10);
    for h in [1e-300, 1e-164, 1e-20] {
        let s = fmu.step(t, h);
        fmu.assert_refused(s, &["fmi2DoStep: communicationStepSize", "too small to represent"]);
        assert_eq!(time(&fmu).to_bits(), t.to_bits(), "time must not move");
    }
    let steps = fmu.get_integers(&[STEPS]).1[0];
    assert_eq!(fmu.step(t, H), fmi2OK, "{:?}", fmu.records());
    assert_eq!(fmu.get_integers(&[STEPS]).1[0], steps + 1);
}

#[test]
fn steps_that_cannot_advance_a_large_start_time_are_refused() {
    for start in [1e15, 1e300] {
        let fmu = Fmu::new();
        fmu.init(start, None);
        let s = fmu.step(start, H);
        fmu.assert_refused(s, &["too small to represent", "so t + h equals t"]);
        assert_eq!(fmu.get_integers(&[STEPS]).1[0], 0);
    }
    // A step that overflows the time is refused too.
    let fmu = Fmu::new();
    fmu.init(1e308, None);
    let s = fmu.step(1e308, 1e308);
    fmu.assert_refused(s, &["ends beyond the largest double"]);
}

#[test]
fn a_skipped_or_repeated_step_is_refused_at_large_times() {
    for start in [5e5, 1e6, 1e9] {
        let (fmu, t) = stepped(start, 1);
        let s = fmu.step(t + H, H);
        fmu.assert_refused(s, &["does not match the instance time"]);
        let s = fmu.step(t - H, H);
        fmu.assert_refused(s, &["does not match the instance time"]);
        assert_eq!(fmu.step(t, H), fmi2OK, "{start}: {:?}", fmu.records());
    }
}

// --- the restore path ------------------------------------------------------------------

/// A change to a state's model and runtime record.
type Forge = Box<dyn Fn(&mut Oscillator, &mut fmi_runtime::fmi2::state::Run)>;

/// The serialized state of `fmu` with the model's state and the runtime record changed by
/// `forge`, resealed with a valid checksum (what anyone can do to a blob).
fn forged(
    fmu: &Fmu,
    forge: impl FnOnce(&mut Oscillator, &mut fmi_runtime::fmi2::state::Run),
) -> Vec<u8> {
    let blob = fmu.serialize(fmu.get_state());
    let guid = support::interface().guid();
    let (mut run, bytes) = fmi_runtime::fmi2::blob::decode("oscillator", &guid, &blob).unwrap();
    let mut model = Oscillator::deserialize(bytes).unwrap();
    forge(&mut model, &mut run);
    let mut bytes = Vec::new();
    model.serialize(&mut bytes);
    fmi_runtime::fmi2::blob::encode("oscillator", &guid, &run, &bytes)
}

#[test]
fn a_resealed_blob_with_out_of_domain_content_is_refused_naming_the_cause() {
    let (fmu, t) = stepped(0.0, 4);
    let cases: [(&str, Forge); 8] = [
        (
            "value -1 for k (vr 2), which is outside [min, max] = [0, inf]",
            Box::new(|m, _| {
                m.set_real(K, -1.0).unwrap();
            }),
        ),
        (
            "value 11 for d (vr 3), which is outside [min, max] = [0, 10]",
            Box::new(|m, _| {
                m.set_real(D, 11.0).unwrap();
            }),
        ),
        (
            "value 0 for n_sub (vr 0), which is outside [min, max] = [1, 1000]",
            Box::new(|m, _| {
                m.set_integer(N_SUB, 0).unwrap();
            }),
        ),
        (
            "value inf for s[2] (vr 6), which is not finite",
            Box::new(|m, _| {
                let mut bytes = Vec::new();
                m.serialize(&mut bytes);
                let at = 8 * (S as usize + 1);
                bytes[at..at + 8].copy_from_slice(&f64::INFINITY.to_bits().to_le_bytes());
                *m = Oscillator::deserialize(&bytes).unwrap();
            }),
        ),
        (
            "the model refuses the state: label must not be empty",
            Box::new(|m, _| {
                // The setter refuses an empty label, so edit the bytes: after the Reals, the two
                // Integers and the four Booleans comes the label, a u32 length and "osc".
                let mut bytes = Vec::new();
                m.serialize(&mut bytes);
                let at = 8 * N_REAL + 4 * 2 + 4;
                assert_eq!(&bytes[at..at + 7], b"\x03\0\0\0osc");
                bytes.splice(at..at + 7, [0, 0, 0, 0]);
                *m = Oscillator::deserialize(&bytes).unwrap();
            }),
        ),
        (
            "stopTime 0.001 is before the instance time 0.002",
            Box::new(|_, run| {
                run.experiment.stop_time = Some(0.001);
            }),
        ),
        (
            "tolerance -1 is not a positive finite number",
            Box::new(|_, run| {
                run.experiment.tolerance = Some(-1.0);
            }),
        ),
        (
            "the instance time -1 is before startTime 0",
            Box::new(|_, run| {
                run.time = -1.0;
            }),
        ),
    ];
    let before = fmu.snapshot();
    for (why, forge) in cases {
        let blob = forged(&fmu, forge);
        let (s, state) = fmu.deserialize(&blob);
        fmu.assert_refused(s, &["fmi2DeSerializeFMUstate", "invalid payload", why]);
        assert!(state.is_null());
        assert_eq!(fmu.snapshot(), before, "{why}: the instance changed");
    }
    assert_eq!(fmu.step(t, H), fmi2OK, "{:?}", fmu.records());
}

#[test]
fn a_saved_state_with_a_non_finite_value_is_not_restorable_and_changes_nothing() {
    let fmu = Fmu::initialized();
    // F = 1e300 is accepted; the energy of the first step overflows.
    assert_eq!(fmu.set_reals(&[F], &[1e300]), fmi2OK);
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
    let (s, _) = fmu.get_reals(&[ENERGY]);
    assert_eq!(s, fmi2Error, "{:?}", fmu.records());
    // In state Error the state can still be saved; it must not come back.
    let broken = fmu.get_state();
    assert_eq!(fmu.reset(), fmi2OK);
    fmu.init(0.0, None);
    let before = fmu.snapshot();
    let s = fmu.set_state(broken);
    fmu.assert_refused(
        s,
        &["fmi2SetFMUstate: the FMU state cannot be restored", "energy", "is not finite"],
    );
    assert_eq!(fmu.snapshot(), before);
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK, "{:?}", fmu.records());
}

// --- setters ---------------------------------------------------------------------------

#[test]
fn a_value_the_model_refuses_changes_nothing_and_leaves_the_instance_usable() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
    let before = fmu.snapshot();
    // d is stored first, then F is refused by the model: d must be put back.
    let s = fmu.set_reals(&[D, F], &[2.0, 1e302]);
    fmu.assert_refused(s, &["fmi2SetReal: |F| must not exceed 1e301"]);
    assert_eq!(fmu.snapshot(), before);
    assert_eq!(fmu.step(0.1, 0.1), fmi2OK, "not in state Error: {:?}", fmu.records());
    // The same for strings: note is put back when the label is refused.
    let fmu = Fmu::new();
    let s = fmu.set_strings(&[NOTE, LABEL], &["changed", ""]);
    fmu.assert_refused(s, &["fmi2SetString: label must not be empty"]);
    fmu.init(0.0, None);
    assert_eq!(fmu.get_strings(&[NOTE, LABEL]).1, ["", "osc"]);
}

// --- booleans --------------------------------------------------------------------------

#[test]
fn booleans_other_than_0_and_1_are_refused_naming_the_variable() {
    let fmu = Fmu::new();
    for b in [7, -1, 2, 255, 256] {
        // SAFETY: our live instance; one value reference and one value.
        let s = unsafe { fmi2SetBoolean(fmu.c, &DISCARD, 1, &b) };
        fmu.assert_refused(
            s,
            &[&format!(
                "fmi2SetBoolean: value {b} for discard (vr {DISCARD}) is not an fmi2Boolean"
            )],
        );
    }
    fmu.init(0.0, None);
    assert_eq!(fmu.get_booleans(&[DISCARD]).1, [fmi2False]);

    let fmu = Fmu::new();
    // SAFETY: our live instance.
    let s = unsafe { fmi2SetupExperiment(fmu.c, 7, 1e-6, 0.0, fmi2False, 0.0) };
    fmu.assert_refused(s, &["fmi2SetupExperiment: toleranceDefined 7 is not an fmi2Boolean"]);
    // SAFETY: as above.
    let s = unsafe { fmi2SetupExperiment(fmu.c, fmi2False, 0.0, 0.0, -1, 1.0) };
    fmu.assert_refused(s, &["fmi2SetupExperiment: stopTimeDefined -1 is not an fmi2Boolean"]);
    // SAFETY: our live instance; no categories.
    let s = unsafe { fmi2SetDebugLogging(fmu.c, 7, 0, null()) };
    fmu.assert_refused(s, &["fmi2SetDebugLogging: loggingOn 7 is not an fmi2Boolean"]);
    fmu.init(0.0, None);
    // SAFETY: our live instance.
    let s = unsafe { fmi2DoStep(fmu.c, 0.0, 0.1, 3) };
    fmu.assert_refused(
        s,
        &["fmi2DoStep: noSetFMUStatePriorToCurrentPoint 3 is not an fmi2Boolean"],
    );
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
}

#[test]
fn instantiate_refuses_visible_or_logging_on_other_than_0_and_1() {
    let (name, guid) = (CString::new("osc1").unwrap(), support::guid());
    let instantiate = |visible: fmi2Boolean, logging_on: fmi2Boolean| {
        let env = Box::<support::Env>::default();
        let cb = support::callbacks(&env);
        // SAFETY: valid strings and callbacks; `cb` is copied, `env` outlives the instance.
        let c = unsafe {
            fmi2Instantiate(
                name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                null(),
                &cb,
                visible,
                logging_on,
            )
        };
        let records = env.records.borrow().clone();
        // SAFETY: NULL or our live instance, freed once.
        unsafe { fmi2FreeInstance(c) };
        (!c.is_null(), records)
    };
    for (visible, logging_on, what, value) in [
        (5, fmi2False, "visible", 5),
        (-1, fmi2True, "visible", -1),
        (fmi2True, 7, "loggingOn", 7),
        (fmi2False, 2, "loggingOn", 2),
    ] {
        let (created, records) = instantiate(visible, logging_on);
        assert!(!created, "visible={visible}, loggingOn={logging_on}: {records:?}");
        let expected = format!("fmi2Instantiate: {what} {value} is not an fmi2Boolean");
        assert!(
            records.iter().any(|r| r.status == fmi2Error && r.message.contains(&expected)),
            "{expected:?} not in {records:?}"
        );
    }
    for (visible, logging_on) in [(fmi2False, fmi2False), (fmi2True, fmi2True)] {
        let (created, records) = instantiate(visible, logging_on);
        assert!(created, "{records:?}");
    }
}

// --- messages --------------------------------------------------------------------------

#[test]
fn numbers_in_messages_are_short_and_the_cause_is_stated() {
    let fmu = Fmu::new();
    let s = fmu.set_reals(&[D], &[-5e-324]);
    fmu.assert_refused(s, &["value -5e-324 for d (vr 3) is outside [min, max] = [0, 10]"]);
    assert!(fmu.last().message.len() < 100, "{}", fmu.last().message);
    fmu.init(0.0, None);
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
    let s = fmu.step(0.1, 1e-20);
    fmu.assert_refused(
        s,
        &["communicationStepSize 1e-20 is too small to represent at currentCommunicationPoint 0.1"],
    );
    assert!(fmu.last().message.len() < 250, "{}", fmu.last().message);
}

// --- status functions ------------------------------------------------------------------

#[test]
fn pending_status_is_not_available_alike_from_get_status_and_get_string_status() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.step(0.0, 0.1), fmi2OK);
    let (s, _) = fmu.status(fmi2PendingStatus);
    assert_eq!(s, fmi2Discard, "{:?}", fmu.records());
    let mut text = null();
    // SAFETY: our live instance; `text` is writable.
    let s = unsafe { fmi2GetStringStatus(fmu.c, fmi2PendingStatus, &mut text) };
    assert_eq!(s, fmi2Discard, "{:?}", fmu.records());
    assert!(fmu.last().message.contains("never returns fmi2Pending"), "{:?}", fmu.last());
    assert_eq!(fmu.step(0.1, 0.1), fmi2OK);
}

// --- resource locations ----------------------------------------------------------------

#[test]
fn non_ascii_and_percent_encoded_resource_locations_do_not_panic() {
    for (location, seen) in [
        ("/été/fmu/resources", "/été/fmu/resources"),
        ("file:///%C3%A9t%C3%A9/fmu/resources", "/été/fmu/resources"),
        ("file:///Users/Jos%C3%A9/fmu%20x/resources", "/Users/José/fmu x/resources"),
        ("file:///été/resources", "/été/resources"),
        ("abcdé", ""),
        ("€€", ""),
    ] {
        let fmu = Fmu::instantiate(Args {
            resource_location: Some(CString::new(location).unwrap()),
            ..Args::default()
        });
        assert!(!fmu.c.is_null(), "{location}: {:?}", fmu.records());
        assert!(fmu.records().iter().all(|r| !r.message.contains("panic")), "{location}");
        fmu.init(0.0, None);
        assert_eq!(fmu.get_strings(&[RESOURCES]).1, [seen], "{location}");
    }
}

// --- panics ----------------------------------------------------------------------------

/// The child of [`a_caught_panic_prints_nothing_on_the_host_stderr`]: a panic in a model
/// call, caught by the runtime.
fn panic_inside_an_fmu_call() {
    let fmu = Fmu::initialized();
    assert_eq!(fmu.set_booleans(&[EXPLODE], &[true]), fmi2OK);
    let s = fmu.step(0.0, 0.1);
    fmu.assert_refused(s, &["panic in fmi2DoStep: explode was set at t = 0"]);
    // A panic outside any FMU call still reaches the hook that was there before.
    let outside = std::panic::catch_unwind(|| panic!("a panic outside an FMU call"));
    assert!(outside.is_err());
}

#[test]
fn a_caught_panic_prints_nothing_on_the_host_stderr() {
    const CHILD: &str = "FMI2_SLAVE_PANIC_CHILD";
    if std::env::var_os(CHILD).is_some() {
        panic_inside_an_fmu_call();
        return;
    }
    let out = std::process::Command::new(std::env::current_exe().unwrap())
        .args(["--exact", "a_caught_panic_prints_nothing_on_the_host_stderr", "--nocapture"])
        .args(["--test-threads=1"])
        .env(CHILD, "1")
        .output()
        .unwrap();
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "child failed: {stderr}");
    // One panic message: the one outside the FMU call.
    assert_eq!(stderr.matches("panicked").count(), 1, "the host's stderr shows: {stderr}");
    assert!(!stderr.contains("explode was set"), "the host's stderr shows: {stderr}");
    assert!(stderr.contains("a panic outside an FMU call"), "the previous hook was lost");
}
