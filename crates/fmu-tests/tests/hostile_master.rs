//! The FMUs under a hostile master: the cases a well-meaning runtime lets slip through, each
//! pinned by a test that states the rule (every case ends in a clean refusal that leaves
//! the instance usable, or in correct behaviour):
//!
//! - steps that cannot advance time (t + h == t, or h below two ulps of t), at start times
//!   from 0 to 1e300, and a step to 1e308 after which time can no longer advance;
//! - communication points that skip or repeat an interval, at large times too (the
//!   tolerance on a communication point must not grow with |t|);
//! - resealed FMU states (valid checksum) with out-of-domain content: runtime fields
//!   (stopTime before now, tolerance ≤ 0, time before startTime) and model parameters
//!   outside their declared range or not finite;
//! - every settable variable at its declared `min`/`max`, one ulp inside (accepted, and the
//!   model then runs) and one ulp (or one) outside (refused, naming the variable);
//! - fmi2Boolean arguments other than 0 and 1 (fmi2SetBoolean, toleranceDefined,
//!   stopTimeDefined, loggingOn, noSetFMUStatePriorToCurrentPoint);
//! - the status functions answering a status kind they do not provide alike;
//! - non-ASCII and percent-encoded resource locations, and no text on the host's stderr
//!   from any FMU call (a child process runs the fuzz master).
//!
//! The randomized counterpart is the fuzzer (`fmu_tests::fuzz`), whose oracle knows the
//! same rules.

// The fmi2 enumerators keep their C names, also in patterns.
#![allow(non_upper_case_globals)]

use std::ptr::null;

use fmi_runtime::fmi2::ffi::*;
use fmu_tests::blob;
use fmu_tests::cases::{CASES, Case};
use fmu_tests::fuzz::{Phase, ulp};
use fmu_tests::instance::{Instance, LogBook, callbacks};
use fmu_tests::md::{BaseType, Variable};

/// An instance set up at `start`, configured in initialization mode by `configure`, and
/// initialized.
#[track_caller]
fn started(case: &Case, start: f64, configure: impl FnOnce(&Instance)) -> Instance {
    let inst = Instance::create(case.fmu(), case.id);
    inst.initialize_with(start, configure);
    inst
}

/// The controller with the observer velocity estimator (`velocity_estimator = 3`), which
/// divides by the step size; the plant as it is.
fn dividing_by_h(i: &Instance) {
    if i.fmu.md.of_type(BaseType::Integer).any(|v| v.name == "velocity_estimator") {
        i.set_integer("velocity_estimator", 3);
    }
}

/// fmi2LastSuccessfulTime.
#[track_caller]
fn time_of(inst: &Instance) -> f64 {
    let (s, t) = inst.real_status(fmi2LastSuccessfulTime);
    assert_eq!(s, fmi2OK, "fmi2GetRealStatus(fmi2LastSuccessfulTime): {:?}", inst.log().all());
    t
}

/// Asserts that `status` is a refusal (fmi2Error) with a logged reason, and that the
/// instance is as it was (`before` is its snapshot).
#[track_caller]
fn assert_refused(
    inst: &Instance,
    status: fmi2Status,
    log_from: usize,
    before: &[u64],
    what: &str,
) {
    let new = inst.log().since(log_from);
    assert_eq!(status, fmi2Error, "{}: {what} was not refused: {new:?}", inst.fmu.id());
    assert!(new.iter().any(|r| r.status == fmi2Error), "{what}: refused without a reason");
    assert_eq!(inst.snapshot(), before, "{}: {what} was refused but changed values", inst.fmu.id());
}

#[test]
fn steps_that_cannot_advance_time_are_refused_and_the_instance_steps_on_normally() {
    for case in CASES {
        let h = case.step_size();
        for start in [0.0, 1.0, 1e6, 1e15, 1e300] {
            let inst = started(case, start, dividing_by_h);
            let mut t = start;
            let normal = h >= 2.0 * ulp(start);
            if normal {
                for n in 0..10 {
                    (case.inputs)(&inst, 0, n);
                    inst.step_ok(t, h);
                    t += h;
                }
            }
            let tiny = [1e-300, 5e-324, 1e-170, 0.5 * ulp(t), ulp(t), 1.5 * ulp(t)];
            let steps = if normal { tiny.to_vec() } else { [&tiny[..], &[h]].concat() };
            for tiny_h in steps {
                let (from, before) = (inst.log().len(), inst.snapshot());
                let s = inst.step(t, tiny_h);
                let what =
                    format!("fmi2DoStep({t:e}, {tiny_h:e}) (t + h - t = {:e})", t + tiny_h - t);
                assert_refused(&inst, s, from, &before, &what);
                assert_eq!(time_of(&inst).to_bits(), t.to_bits(), "{}: {what} moved time", case.id);
            }
            if normal {
                // The refused steps left no trace: the next steps are ordinary.
                for n in 10..13 {
                    (case.inputs)(&inst, 0, n);
                    inst.step_ok(t, h);
                    t += h;
                }
            }
        }
    }
}

#[test]
fn after_a_step_to_1e308_time_cannot_advance_and_the_next_step_is_refused_not_repeated() {
    for case in CASES {
        let h = case.step_size();
        let inst = started(case, 0.0, |_| {});
        (case.inputs)(&inst, 0, 0);
        inst.step_ok(0.0, h);
        let s = inst.step(h, 1e308);
        assert!(s <= fmi2Error, "{}: {}", case.id, status_name(s));
        if s > fmi2Warning {
            continue; // refused or discarded: the instance stays at h
        }
        let end = h + 1e308;
        assert_eq!(time_of(&inst).to_bits(), end.to_bits(), "{}", case.id);
        let (status, values) = inst.get_reals(&inst.fmu.md.all(BaseType::Real));
        assert!(status == fmi2OK && values.iter().all(|x| x.is_finite()), "{}", case.id);
        // 1e308 + 5e-4 == 1e308: a step there would take no time.
        let (from, before) = (inst.log().len(), inst.snapshot());
        let s = inst.step(end, h);
        assert_refused(&inst, s, from, &before, &format!("fmi2DoStep({end:e}, {h:e})"));
    }
}

#[test]
fn a_communication_point_one_step_ahead_or_behind_is_refused_at_every_start_time() {
    for case in CASES {
        let h = case.step_size();
        for start in [0.0, 1e3, 5e5, 1e6, 1e9] {
            let inst = started(case, start, |_| {});
            (case.inputs)(&inst, 0, 0);
            inst.step_ok(start, h);
            let now = start + h;
            for (t, what) in [
                (now + h, "skips a step"),
                (now - h, "repeats a step"),
                (now + 0.5 * h, "skips half"),
            ] {
                let (from, before) = (inst.log().len(), inst.snapshot());
                let s = inst.step(t, h);
                let what = format!("fmi2DoStep({t:e}, {h:e}) at time {now:e} ({what})");
                assert_refused(&inst, s, from, &before, &what);
            }
            // The point itself, as the master computed it, is taken.
            inst.step_ok(now, h);
            assert_eq!(time_of(&inst).to_bits(), (now + h).to_bits(), "{} at {start:e}", case.id);
        }
    }
}

/// An instance after a few steps and its state serialized.
fn stepped_blob(case: &Case, configure: impl FnOnce(&Instance)) -> (Instance, Vec<u8>) {
    let inst = started(case, 0.0, configure);
    let h = case.step_size();
    for n in 0..5 {
        (case.inputs)(&inst, 0, n);
        inst.step_ok(n as f64 * h, h);
    }
    let state = inst.get_state();
    let b = inst.serialize(state);
    (inst, b)
}

/// Deserializing `forged` is refused with a message, changes nothing, and the instance
/// steps on.
#[track_caller]
fn assert_forgery_refused(case: &Case, inst: &Instance, forged: &[u8], what: &str) {
    let (from, before) = (inst.log().len(), inst.snapshot());
    let (s, state) = inst.deserialize(forged);
    assert!(state.is_null(), "{}: {what}: a refused blob produced a state", case.id);
    assert_refused(inst, s, from, &before, &format!("fmi2DeSerializeFMUstate({what})"));
}

fn put_f64(b: &mut [u8], at: usize, x: f64) {
    b[at..at + 8].copy_from_slice(&x.to_le_bytes());
}

#[test]
fn a_resealed_state_whose_runtime_fields_are_out_of_domain_is_refused() {
    for case in CASES {
        let (inst, good) = stepped_blob(case, |_| {});
        let l = blob::layout(&good).expect("a valid blob");
        let saved = blob::decode(&good).expect("a valid blob");
        let forgeries: [(&str, u8, usize, f64); 6] = [
            ("stopTime before the instance time", 1, 20, saved.time - 1e-3),
            ("stopTime before startTime", 1, 20, saved.start - 1.0),
            ("tolerance 0", 2, 28, 0.0),
            ("tolerance -1", 2, 28, -1.0),
            ("instance time before startTime", 0, 4, saved.start - 1.0),
            ("instance time after stopTime", 1, 20, saved.time - 0.5 * case.step_size()),
        ];
        for (what, flag, field, x) in forgeries {
            let mut b = good.clone();
            b[l.field(2)] |= flag;
            put_f64(&mut b, l.field(field), x);
            blob::reseal(&mut b);
            assert_forgery_refused(case, &inst, &b, what);
        }
        // The intact blob is still accepted: the refusals were about the content.
        assert_eq!(inst.deserialize(&good).0, fmi2OK, "{}", case.id);
        inst.step_ok(5.0 * case.step_size(), case.step_size());
    }
}

/// A value of `var` that marks it in a serialized state: a bit pattern the model's bytes
/// are unlikely to hold elsewhere, inside its declared range.
fn marker(var: &Variable) -> f64 {
    let start = var.start_number().unwrap_or(0.0);
    let (lo, hi) = (var.min.unwrap_or(f64::MIN), var.max.unwrap_or(f64::MAX));
    let x = if start != 0.0 { start * (1.0 + 3.7e-9) } else { 0.37 * hi.min(1.0).max(lo) };
    if x > lo && x < hi { x } else { 0.5 * (start + if start < hi { hi } else { lo }) }
}

/// The offset of `x`'s bytes in `b`, if they occur there exactly once.
fn unique_offset(b: &[u8], x: f64) -> Option<usize> {
    let pat = x.to_le_bytes();
    let mut hits = b.windows(8).enumerate().filter(|(_, w)| *w == pat).map(|(i, _)| i);
    let first = hits.next()?;
    hits.next().is_none().then_some(first)
}

#[test]
fn a_resealed_state_with_a_parameter_outside_its_declared_range_or_not_finite_is_refused() {
    for case in CASES {
        let md = &case.fmu().md;
        let params: Vec<&Variable> = md
            .of_type(BaseType::Real)
            .filter(|v| v.causality == "parameter" && v.settable_in(Phase::InitializationMode))
            .collect();
        let mut located = Vec::new();
        for var in &params {
            let m = marker(var);
            let configured = |i: &Instance| {
                assert_eq!(i.set_reals(&[var.vr], &[m]), fmi2OK, "{} = {m:e}", var.name);
            };
            let inst = Instance::create(case.fmu(), case.id);
            inst.setup(None, 0.0, None);
            inst.enter();
            configured(&inst);
            if inst.exit() != fmi2OK {
                continue; // the marker itself is refused together with the defaults
            }
            let state = inst.get_state();
            let good = inst.serialize(state);
            let l = blob::layout(&good).expect("a valid blob");
            let model = &good[l.model_at..l.model_at + l.model_len];
            let Some(at) = unique_offset(model, m) else { continue };
            located.push(var.name.clone());
            let mut hostile = vec![f64::NAN, f64::INFINITY, f64::NEG_INFINITY];
            hostile.extend(var.min.map(f64::next_down));
            hostile.extend(var.max.map(f64::next_up));
            for x in hostile {
                let mut b = good.clone();
                put_f64(&mut b, l.model_at + at, x);
                blob::reseal(&mut b);
                let what =
                    format!("{} = {x:e} (declared [{:?}, {:?}])", var.name, var.min, var.max);
                assert_forgery_refused(case, &inst, &b, &what);
            }
        }
        println!(
            "{}: forged {} of {} parameters: {located:?}",
            case.id,
            located.len(),
            params.len()
        );
        assert!(located.len() * 2 >= params.len(), "{}: few parameters located", case.id);
    }
}

/// The values of `var` just inside its declared bounds and just outside (one ulp for a
/// Real, one for an Integer).
fn bound_values(var: &Variable, real: bool) -> (Vec<f64>, Vec<f64>) {
    let (mut inside, mut outside) = (Vec::new(), Vec::new());
    if let Some(m) = var.min {
        inside.push(m);
        if real {
            inside.push(m.next_up());
            outside.push(m.next_down());
        } else {
            outside.push(m - 1.0);
        }
    }
    if let Some(m) = var.max {
        inside.push(m);
        if real {
            inside.push(m.next_down());
            outside.push(m.next_up());
        } else {
            outside.push(m + 1.0);
        }
    }
    (inside, outside)
}

/// Variables whose domain is a joint condition that FMI 2.0 min/max cannot state (the desired
/// tool path in reach of the arm, the k schedule breakpoints in use): inside the declared
/// range fmi2ExitInitializationMode may refuse them, with a message naming them (the models'
/// own tests/declared_ranges.rs list the same).
const JOINT: &[&str] = &["x0[1]", "x0[2]", "amplitude[1]", "amplitude[2]", "k_schedule_n"];

fn set(inst: &Instance, var: &Variable, real: bool, x: f64) -> fmi2Status {
    if real { inst.set_reals(&[var.vr], &[x]) } else { inst.set_integers(&[var.vr], &[x as i32]) }
}

/// A value inside the declared bounds, set alone in initialization mode (every other
/// variable at its start): accepted, and the model then initializes and steps (a step may
/// be discarded, e.g. a torque at its bound); or refused by the setter with fmi2Error and a
/// message naming the variable, after which the defaults initialize (nothing changed); or,
/// for a [`JOINT`] domain only, refused at fmi2ExitInitializationMode naming the variable,
/// and recovered by fmi2Reset.
fn inside_value(case: &Case, var: &Variable, real: bool, x: f64) -> Result<(), String> {
    let inst = Instance::create(case.fmu(), case.id);
    inst.setup(None, 0.0, None);
    inst.enter();
    let base = var.name.split('[').next().unwrap_or(&var.name);
    let named = |from: usize| {
        inst.log().since(from).iter().any(|r| r.status == fmi2Error && r.message.contains(base))
    };
    let from = inst.log().len();
    let s = set(&inst, var, real, x);
    let exit = match s {
        fmi2OK | fmi2Warning => inst.exit(),
        fmi2Error if named(from) => {
            // Refused at the setter: nothing changed, the defaults initialize.
            let exit = inst.exit();
            return if exit <= fmi2Warning {
                Ok(())
            } else {
                Err(format!("refused by the setter, then exit gave {}", status_name(exit)))
            };
        }
        _ => {
            return Err(format!(
                "the setter gave {}: {:?}",
                status_name(s),
                inst.log().since(from)
            ));
        }
    };
    if exit <= fmi2Warning {
        let step = inst.step(0.0, case.step_size());
        return if step <= fmi2Discard {
            Ok(())
        } else {
            Err(format!("initialized, then fmi2DoStep gave {}", status_name(step)))
        };
    }
    // Refused at fmi2ExitInitializationMode: only for a domain that min/max cannot state (a
    // condition between variables, [`JOINT`]), naming the variable; the instance is then in
    // the Error state of FMI 2.0, from which fmi2Reset recovers it.
    let message = inst.messages(fmi2Error).into_iter().next().unwrap_or_default();
    if !JOINT.contains(&var.name.as_str()) {
        return Err(format!(
            "fmi2ExitInitializationMode gave {} ({message:?}): the declared range is not the \
             domain",
            status_name(exit)
        ));
    }
    let h = case.step_size();
    let again =
        [inst.reset(), inst.setup(None, 0.0, None), inst.enter(), inst.exit(), inst.step(0.0, h)];
    if exit == fmi2Error && named(from) && again.iter().all(|&s| s <= fmi2Warning) {
        Ok(())
    } else {
        Err(format!(
            "fmi2ExitInitializationMode gave {} ({message:?}); then reset, setup, enter, exit, \
             step gave {:?}: not a refusal naming the variable that fmi2Reset recovers from",
            status_name(exit),
            again.map(status_name)
        ))
    }
}

#[test]
fn every_declared_bound_is_the_domain_inside_taken_or_cleanly_refused_one_ulp_outside_refused() {
    for case in CASES {
        let md = &case.fmu().md;
        let mut failures = Vec::new();
        for (ty, real) in [(BaseType::Real, true), (BaseType::Integer, false)] {
            for var in md.of_type(ty).filter(|v| v.settable_in(Phase::InitializationMode)) {
                if case.work_caps.iter().any(|(name, _)| *name == var.name) {
                    continue; // a bound on work, not on the domain (max_substeps)
                }
                let (inside, outside) = bound_values(var, real);
                for x in inside {
                    if let Err(why) = inside_value(case, var, real, x) {
                        failures.push(format!(
                            "{} = {x:e} (declared [{:?}, {:?}]): {why}",
                            var.name, var.min, var.max
                        ));
                    }
                }
                for x in outside {
                    let inst = Instance::create(case.fmu(), case.id);
                    inst.setup(None, 0.0, None);
                    inst.enter();
                    let from = inst.log().len();
                    let s = set(&inst, var, real, x);
                    let named =
                        inst.log().since(from).iter().any(|r| {
                            r.status == fmi2Error && r.message.contains(var.name.as_str())
                        });
                    // Refused with a message naming the variable, and nothing broken.
                    if s != fmi2Error || !named || inst.exit() != fmi2OK {
                        failures.push(format!(
                            "{} = {x:e} (declared [{:?}, {:?}]) was not cleanly refused: {} {:?}",
                            var.name,
                            var.min,
                            var.max,
                            status_name(s),
                            inst.log().since(from)
                        ));
                    }
                }
            }
        }
        assert!(failures.is_empty(), "{}:\n{}", case.id, failures.join("\n"));
    }
}

const NOT_BOOLEANS: [fmi2Boolean; 6] = [2, 7, 255, 256, -1, i32::MIN];

#[test]
fn fmi2boolean_arguments_other_than_0_and_1_are_refused_naming_the_argument() {
    for case in CASES {
        let h = case.step_size();
        for b in (2..=255).chain(NOT_BOOLEANS) {
            // toleranceDefined and stopTimeDefined.
            let inst = Instance::create(case.fmu(), case.id);
            for (tol, stop, name) in
                [(b, fmi2False, "toleranceDefined"), (fmi2False, b, "stopTimeDefined")]
            {
                let from = inst.log().len();
                // SAFETY: a live component of ours.
                let s = unsafe {
                    (inst.api().setup_experiment)(inst.component(), tol, 1e-6, 0.0, stop, 10.0)
                };
                let named = inst.log().since(from).iter().any(|r| r.message.contains(name));
                assert!(s == fmi2Error && named, "{}: {name} = {b}: {}", case.id, status_name(s));
            }
            // loggingOn of fmi2SetDebugLogging.
            let from = inst.log().len();
            // SAFETY: a live component of ours; no categories.
            let s = unsafe { (inst.api().set_debug_logging)(inst.component(), b, 0, null()) };
            let named = inst.log().since(from).iter().any(|r| r.message.contains("loggingOn"));
            assert!(s == fmi2Error && named, "{}: loggingOn = {b}: {}", case.id, status_name(s));
            // The refusals changed nothing: the instance initializes and steps.
            inst.initialize(0.0);
            (case.inputs)(&inst, 0, 0);
            let from = inst.log().len();
            // SAFETY: a live component of ours.
            let s = unsafe { (inst.api().do_step)(inst.component(), 0.0, h, b) };
            let named = inst
                .log()
                .since(from)
                .iter()
                .any(|r| r.message.contains("noSetFMUStatePriorToCurrentPoint"));
            assert!(s == fmi2Error && named, "{}: noSetPrior = {b}: {}", case.id, status_name(s));
            inst.step_ok(0.0, h);
            // fmi2SetBoolean on every Boolean variable settable now (and, refused, unchanged).
            for var in inst.fmu.md.of_type(BaseType::Boolean) {
                let inst = Instance::create(case.fmu(), case.id);
                let from = inst.log().len();
                let all = inst.fmu.md.all(BaseType::Boolean);
                // SAFETY: a live component of ours; one value reference, one value.
                let s = unsafe { (inst.api().set_boolean)(inst.component(), &var.vr, 1, &b) };
                let named =
                    inst.log().since(from).iter().any(|r| r.message.contains(var.name.as_str()));
                assert!(
                    s == fmi2Error && named,
                    "{}: {} = {b}: {}",
                    case.id,
                    var.name,
                    status_name(s)
                );
                inst.initialize(0.0);
                let (_, now) = inst.get_booleans(&all);
                let start = var.start.as_deref() == Some("true");
                let i = all.iter().position(|&vr| vr == var.vr).expect("listed");
                assert_eq!(now[i], fmi2Boolean::from(start), "{}: {} changed", case.id, var.name);
            }
        }
    }
}

#[test]
fn a_status_kind_a_status_function_does_not_provide_gives_fmi2discard_from_each_alike() {
    for case in CASES {
        let inst = case.start(0);
        inst.step_ok(0.0, case.step_size());
        let c = inst.component();
        let api = inst.api();
        let (mut status, mut real, mut int, mut text) = (0, 0.0, 0, null());
        // SAFETY: a live component of ours; every out-pointer is our variable.
        let answers = unsafe {
            [
                (
                    "fmi2GetStatus(fmi2PendingStatus)",
                    (api.get_status)(c, fmi2PendingStatus, &mut status),
                ),
                (
                    "fmi2GetStatus(fmi2LastSuccessfulTime)",
                    (api.get_status)(c, fmi2LastSuccessfulTime, &mut status),
                ),
                (
                    "fmi2GetRealStatus(fmi2DoStepStatus)",
                    (api.get_real_status)(c, fmi2DoStepStatus, &mut real),
                ),
                (
                    "fmi2GetIntegerStatus(fmi2DoStepStatus)",
                    (api.get_integer_status)(c, fmi2DoStepStatus, &mut int),
                ),
                (
                    "fmi2GetBooleanStatus(fmi2PendingStatus)",
                    (api.get_boolean_status)(c, fmi2PendingStatus, &mut int),
                ),
                (
                    "fmi2GetStringStatus(fmi2PendingStatus)",
                    (api.get_string_status)(c, fmi2PendingStatus, &mut text),
                ),
                (
                    "fmi2GetStringStatus(fmi2DoStepStatus)",
                    (api.get_string_status)(c, fmi2DoStepStatus, &mut text),
                ),
            ]
        };
        for (what, s) in answers {
            assert_eq!(s, fmi2Discard, "{}: {what} gave {}", case.id, status_name(s));
        }
        inst.step_ok(case.step_size(), case.step_size());
    }
}

/// Resource locations a master on Windows or macOS may well pass (user names with
/// accents), percent-encoded or not, and some that are merely odd.
const RESOURCE_LOCATIONS: [&str; 10] = [
    "/été/fmu/resources",
    "abcdé",
    "€€",
    "é",
    "file:///%C3%A9t%C3%A9/fmu/resources",
    "file:///été/fmu/resources",
    "file:///C:/Users/J%C3%BCrgen/fmu/resources",
    "file://€/x",
    "file:///%",
    "file:/",
];

#[test]
fn non_ascii_and_percent_encoded_resource_locations_instantiate_without_a_panic() {
    for case in CASES {
        let fmu = case.fmu();
        for location in RESOURCE_LOCATIONS {
            let book = Box::<LogBook>::default();
            let cb = callbacks(&book);
            let guid = std::ffi::CString::new(fmu.md.guid.as_str()).expect("no NUL");
            let resource = std::ffi::CString::new(location).expect("no NUL");
            // SAFETY: every pointer is valid for the call; the instance is freed at once.
            let created = unsafe {
                let c = (fmu.api.instantiate)(
                    c"hostile".as_ptr(),
                    fmi2CoSimulation,
                    guid.as_ptr(),
                    resource.as_ptr(),
                    &cb,
                    fmi2False,
                    fmi2False,
                );
                (fmu.api.free_instance)(c);
                !c.is_null()
            };
            let errors: Vec<_> = book.all().into_iter().filter(|r| r.status >= fmi2Error).collect();
            assert!(created && errors.is_empty(), "{}: {location:?}: {errors:?}", case.id);
        }
    }
}

#[test]
fn no_fmu_call_of_a_hostile_master_writes_to_the_process_stderr() {
    // The fuzz master in a child process (its own stderr), through every class above; it
    // reports only on stdout. A runtime that catches a panic must not let Rust's panic
    // message reach the host's stderr either.
    for case in CASES {
        let sequences = (case.fuzz_sequences / 10).to_string();
        let out = std::process::Command::new(env!("CARGO_BIN_EXE_fmu-hostile-master"))
            .args(["survey", case.id, "1", &sequences])
            .env_remove("CFT_FUZZ_ECHO")
            .output()
            .expect("the fuzz master runs");
        let stderr = String::from_utf8_lossy(&out.stderr);
        // (Whether the oracle held is the fuzz test's business; here only stderr counts.)
        assert!(
            stderr.is_empty(),
            "{}: text on stderr:\n{}",
            case.id,
            &stderr[..stderr.len().min(2000)]
        );
    }
}

#[test]
fn a_setter_refused_by_the_model_leaves_every_value_as_it_was() {
    // Found by the fuzzer once setters put back what a refused call stored: a neighbour
    // position so large that the law's terms overflow is refused, but the controller's
    // outputs (τ, s, ṡ, …) came back recomputed, not as they were.
    for case in CASES {
        let h = case.step_size();
        let inst = case.start(0);
        for n in 0..3 {
            (case.inputs)(&inst, 0, n);
            inst.step_ok(n as f64 * h, h);
        }
        let md = &inst.fmu.md;
        for var in md.of_type(BaseType::Real).filter(|v| v.causality == "input") {
            // The declared bounds, or the largest doubles where none is declared.
            for x in [var.min.unwrap_or(f64::MIN), var.max.unwrap_or(f64::MAX)] {
                let (from, before) = (inst.log().len(), inst.snapshot());
                let s = inst.set_reals(&[var.vr], &[x]);
                if s == fmi2Error {
                    assert_refused(&inst, s, from, &before, &format!("{} = {x:e}", var.name));
                } else {
                    assert!(
                        s <= fmi2Warning,
                        "{}: {} = {x:e}: {}",
                        case.id,
                        var.name,
                        status_name(s)
                    );
                }
            }
        }
    }
}

#[test]
fn regression_fmi2_setup_experiment_accepted_a_tolerance_outside_rel_tols_range() {
    // The tolerance replaces the plant's rel_tol; a tolerance of 10 used to be taken at
    // fmi2SetupExperiment (and ran with q1 22 % off), then refused only one call later.
    let plant = fmu_tests::cases::case("cft_plant");
    for tol in [10.0, 1.0 + f64::EPSILON, 1e-16] {
        let inst = Instance::create(plant.fmu(), plant.id);
        let from = inst.log().len();
        let status = inst.setup(Some(tol), 0.0, None);
        assert_eq!(status, fmi2Error, "tolerance {tol} was taken");
        let said = inst.log().since(from);
        assert!(
            said.iter().any(|r| r.status == fmi2Error && r.message.contains("rel_tol's range")),
            "tolerance {tol}: {said:?}"
        );
        // Refused, nothing changed: the instance sets up and initializes with a good one.
        assert_eq!(inst.setup(Some(1e-6), 0.0, None), fmi2OK);
        assert_eq!(inst.enter(), fmi2OK);
        assert_eq!(inst.exit(), fmi2OK);
    }
}
