//! The packaged binaries' logging rules and instance rules through their C ABI, both
//! versions: what reaches the master's logger with `loggingOn = false` (FMI 3.0: only
//! errors, §2.3.1; FMI 2.0: errors, warnings and the reasons of refused steps, §2.1.3 and
//! §2.1.5, see `fmi_runtime::fmi2::log`), instance names, and calls made from inside the logger
//! (refused; a FreeInstance from there frees nothing).

use std::cell::{Cell, RefCell};
use std::ffi::{CStr, c_char};
use std::ptr::null;

use fmu_tests::cases::{fmi2, fmi3};
use fmu_tests::fmi2::callbacks;
use fmu_tests::fmi2::types::*;
use fmu_tests::fmi3::types::*;
use fmu_tests::instance::{Instance, LogBook};

/// Steps robot 2 of `step` (unactuated: it falls) until a step is refused; the status.
fn fall(mut step: impl FnMut(f64) -> u32, refused: u32) -> u32 {
    let h = fmi2::PLANT.step_size();
    for n in 0..4000 {
        let s = step(n as f64 * h);
        if s == refused {
            return s;
        }
        assert_eq!(s, 0, "step {n}");
    }
    panic!("robot 2 did not fall within 2 s");
}

// --- FMI 3.0 -------------------------------------------------------------------------------

#[test]
fn fmi3_with_logging_off_only_errors_reach_the_logger_until_categories_are_switched_on() {
    let plant = Instance::new(fmi3::PLANT.fmu(), "quiet", false).expect("instantiates");
    plant.initialize_with(0.0, |i| i.set_int32_ok("robot", 2));
    let s = fall(|t| plant.step(t, fmi2::PLANT.step_size()).0, fmi3Discard);
    assert_eq!(s, fmi3Discard);
    let log = plant.log().all();
    assert!(log.is_empty(), "logged with loggingOn = false: {log:?}");
    // An error is sent all the same.
    assert_eq!(plant.set_float64(&[9999], &[0.0]), fmi3Error);
    let log = plant.log().all();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!((log[0].status, log[0].category.as_str()), (fmi3Error, "logStatusError"));
    // Switched on, the reason of a refused step arrives (and nothing of another category).
    let plant = Instance::new(fmi3::PLANT.fmu(), "told", false).expect("instantiates");
    let categories = [c"logStatusDiscard".as_ptr()];
    // SAFETY: a live instance and one category name.
    let s = unsafe { (plant.api().set_debug_logging)(plant.instance(), 1, 1, categories.as_ptr()) };
    assert_eq!(s, fmi3OK);
    plant.initialize_with(0.0, |i| i.set_int32_ok("robot", 2));
    fall(|t| plant.step(t, fmi2::PLANT.step_size()).0, fmi3Discard);
    let log = plant.log().all();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!((log[0].status, log[0].category.as_str()), (fmi3Discard, "logStatusDiscard"));
    assert!(log[0].message.starts_with("fmi3DoStep: step from "), "{log:?}");
}

#[test]
fn fmi3_instantiation_refuses_event_mode_and_unusable_names_with_an_error() {
    for case in [&fmi3::PLANT, &fmi3::CONTROLLER] {
        let fmu = case.fmu();
        let token = std::ffi::CString::new(fmu.md.token.as_str()).expect("no NUL");
        for (name, event_mode, says) in [
            (Some(c"a"), 1, "eventModeUsed = true"),
            (None, 0, "instanceName is NULL"),
            (Some(c""), 0, "instanceName is empty"),
            (Some(c" \t"), 0, "instanceName has only white space"),
        ] {
            let book = Box::<LogBook>::default();
            // SAFETY: every pointer is NULL or valid for the call; `book` outlives the
            // instance (none is expected; one would be freed at once).
            let c = unsafe {
                let c = (fmu.api.instantiate_co_simulation)(
                    name.map_or(null(), CStr::as_ptr),
                    token.as_ptr(),
                    null(),
                    0,
                    0,
                    event_mode,
                    0,
                    null(),
                    0,
                    book.environment(),
                    fmu_tests::fmi3::logger(),
                    null(),
                );
                (fmu.api.free_instance)(c);
                c
            };
            let log = book.all();
            assert!(c.is_null(), "{}: {says}: instantiated", case.id);
            assert!(
                log.iter().any(|r| r.status == fmi3Error && r.message.contains(says)),
                "{}: {says}: {log:?}",
                case.id
            );
        }
    }
}

/// What a re-entrant logger does once armed: one call back into the instance.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Back {
    Free,
    Step,
    Get,
}

/// The environment of the re-entrant loggers: the instance, the armed call, the statuses of
/// the calls made from the logger, and the error messages.
#[derive(Default)]
struct Reentry {
    instance: Cell<usize>,
    api2: Cell<Option<&'static fmu_tests::fmi2::Api>>,
    api3: Cell<Option<&'static fmu_tests::fmi3::Api>>,
    armed: Cell<Option<Back>>,
    statuses: RefCell<Vec<u32>>,
    errors: RefCell<Vec<String>>,
}

fn text(p: *const c_char) -> String {
    // SAFETY: the FMU passes NUL-terminated strings valid during the logger call.
    unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
}

unsafe extern "C" fn reentrant3(
    env: *mut std::ffi::c_void,
    status: u32,
    _: *const c_char,
    m: *const c_char,
) {
    // SAFETY: `env` is the test's `Reentry`, which outlives the instance.
    let r = unsafe { &*env.cast::<Reentry>() };
    if status == fmi3Error {
        r.errors.borrow_mut().push(text(m));
    }
    let (Some(back), Some(api)) = (r.armed.take(), r.api3.get()) else { return };
    let c = r.instance.get() as fmi3Instance;
    let (mut b, mut t) = ([0u8; 3], 0.0);
    let mut y = [0.0];
    // SAFETY: `c` is the live instance whose call is running (the point of the test); the
    // out-pointers are writable and the array has the length passed.
    let s = unsafe {
        match back {
            Back::Free => {
                (api.free_instance)(c);
                fmi3OK
            }
            Back::Step => {
                let [e, x, r] = &mut b;
                (api.do_step)(c, 0.0, 5e-4, 0, e, x, r, &mut t)
            }
            Back::Get => (api.get_float64)(c, [0].as_ptr(), 1, y.as_mut_ptr(), 1),
        }
    };
    r.statuses.borrow_mut().push(s);
}

#[test]
fn fmi3_a_call_from_inside_the_logger_is_refused_and_a_free_from_there_frees_nothing() {
    for case in [&fmi3::PLANT, &fmi3::CONTROLLER] {
        let fmu = case.fmu();
        let token = std::ffi::CString::new(fmu.md.token.as_str()).expect("no NUL");
        for back in [Back::Free, Back::Step, Back::Get] {
            let r = Box::new(Reentry::default());
            r.api3.set(Some(&fmu.api));
            // SAFETY: valid strings, the logger above and its environment (outlives the
            // instance). loggingOn = true: every call logs its call line, so the logger runs
            // inside each call.
            unsafe {
                let c = (fmu.api.instantiate_co_simulation)(
                    c"reentry".as_ptr(),
                    token.as_ptr(),
                    null(),
                    0,
                    1,
                    0,
                    0,
                    null(),
                    0,
                    std::ptr::from_ref(&*r).cast_mut().cast(),
                    Some(reentrant3),
                    null(),
                );
                assert!(!c.is_null());
                r.instance.set(c as usize);
                assert_eq!((fmu.api.enter_initialization_mode)(c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
                assert_eq!((fmu.api.exit_initialization_mode)(c), fmi3OK);
                r.armed.set(Some(back));
                let (mut b, mut t) = ([0u8; 3], 0.0);
                let [e, x, rr] = &mut b;
                let s = (fmu.api.do_step)(c, 0.0, 5e-4, 0, e, x, rr, &mut t);
                assert_eq!(s, fmi3OK, "{}: {back:?}: the outer step goes on", case.id);
                if back != Back::Free {
                    assert_eq!(*r.statuses.borrow(), [fmi3Error], "{}: {back:?}", case.id);
                }
                let errors = r.errors.borrow().clone();
                assert!(
                    errors.iter().any(|e| e.contains("called from inside fmi3DoStep")),
                    "{}: {back:?}: {errors:?}",
                    case.id
                );
                // Alive, and it took the one step: the next one starts at 5e-4.
                let s = (fmu.api.do_step)(c, 5e-4, 5e-4, 0, e, x, rr, &mut t);
                assert_eq!((s, t), (fmi3OK, 1e-3), "{}: {back:?}", case.id);
                (fmu.api.free_instance)(c);
            }
        }
    }
}

// --- FMI 2.0 -------------------------------------------------------------------------------

#[test]
fn fmi2_with_logging_off_warnings_and_discards_reach_the_logger_but_no_call_or_model_line() {
    let plant = Instance::new(fmi2::PLANT.fmu(), "quiet", false).expect("instantiates");
    plant.initialize_with(0.0, |i| i.set_integer("robot", 2));
    assert!(plant.log().is_empty(), "{:?}", plant.log().all());
    let s = fall(|t| plant.step(t, fmi2::PLANT.step_size()), fmi2Discard);
    assert_eq!(s, fmi2Discard);
    let log = plant.log().all();
    assert_eq!(log.len(), 1, "{log:?}");
    assert_eq!((log[0].status, log[0].category.as_str()), (fmi2Discard, "logStatusDiscard"));
    // fmi2SetDebugLogging(fmi2False) with no categories switches them off; errors remain.
    let plant = Instance::new(fmi2::PLANT.fmu(), "silenced", false).expect("instantiates");
    assert_eq!(plant.set_debug_logging(false, &[]), fmi2OK);
    plant.initialize_with(0.0, |i| i.set_integer("robot", 2));
    fall(|t| plant.step(t, fmi2::PLANT.step_size()), fmi2Discard);
    assert!(plant.log().is_empty(), "{:?}", plant.log().all());
    assert_eq!(plant.set_reals(&[9999], &[0.0]), fmi2Error);
    let log = plant.log().all();
    assert_eq!((log.len(), log[0].status), (1, fmi2Error), "{log:?}");
}

#[test]
fn fmi2_instantiation_refuses_unusable_names_with_an_error() {
    for case in [&fmi2::PLANT, &fmi2::CONTROLLER] {
        let fmu = case.fmu();
        let guid = std::ffi::CString::new(fmu.md.token.as_str()).expect("no NUL");
        for (name, says) in [
            (None, "instanceName is NULL"),
            (Some(c""), "instanceName is empty"),
            (Some(c"\t "), "instanceName has only white space"),
        ] {
            let book = Box::<LogBook>::default();
            let cb = callbacks(&book);
            // SAFETY: every pointer is NULL or valid for the call; `book` outlives the
            // instance (none is expected; one would be freed at once).
            let c = unsafe {
                let c = (fmu.api.instantiate)(
                    name.map_or(null(), CStr::as_ptr),
                    fmi2CoSimulation,
                    guid.as_ptr(),
                    null(),
                    &cb,
                    fmi2False,
                    fmi2False,
                );
                (fmu.api.free_instance)(c);
                c
            };
            let log = book.all();
            assert!(c.is_null(), "{}: {says}: instantiated", case.id);
            assert!(
                log.iter().any(|r| r.status == fmi2Error && r.message.contains(says)),
                "{}: {says}: {log:?}",
                case.id
            );
        }
    }
}

unsafe extern "C" fn reentrant2(
    env: fmi2ComponentEnvironment,
    _: fmi2String,
    status: fmi2Status,
    _: fmi2String,
    _: fmi2String,
    m: fmi2String,
) {
    // SAFETY: `env` is the test's `Reentry`, which outlives the instance; the FMU passes the
    // format "%s" with the message as its one argument (read as the sixth parameter, see
    // `fmu_tests::instance::logger`).
    let r = unsafe { &*env.cast::<Reentry>() };
    if status == fmi2Error {
        r.errors.borrow_mut().push(text(m));
    }
    let (Some(back), Some(api)) = (r.armed.take(), r.api2.get()) else { return };
    let c = r.instance.get() as fmi2Component;
    let mut y = [0.0];
    // SAFETY: `c` is the live instance whose call is running (the point of the test); the
    // array has the length passed.
    let s = unsafe {
        match back {
            Back::Free => {
                (api.free_instance)(c);
                fmi2OK
            }
            Back::Step => (api.do_step)(c, 0.0, 5e-4, fmi2False),
            Back::Get => (api.get_real)(c, [0].as_ptr(), 1, y.as_mut_ptr()),
        }
    };
    r.statuses.borrow_mut().push(s);
}

#[test]
fn fmi2_a_call_from_inside_the_logger_is_refused_and_a_free_from_there_frees_nothing() {
    for case in [&fmi2::PLANT, &fmi2::CONTROLLER] {
        let fmu = case.fmu();
        let guid = std::ffi::CString::new(fmu.md.token.as_str()).expect("no NUL");
        for back in [Back::Free, Back::Step, Back::Get] {
            let r = Box::new(Reentry::default());
            r.api2.set(Some(&fmu.api));
            let book = LogBook::default();
            let cb = fmi2CallbackFunctions {
                logger: fmu_tests::fmi2::as_logger(reentrant2),
                componentEnvironment: std::ptr::from_ref(&*r).cast_mut().cast(),
                ..callbacks(&book)
            };
            // SAFETY: valid strings and callbacks; `r` outlives the instance. loggingOn =
            // true: every call logs its call line, so the logger runs inside each call.
            unsafe {
                let c = (fmu.api.instantiate)(
                    c"reentry".as_ptr(),
                    fmi2CoSimulation,
                    guid.as_ptr(),
                    null(),
                    &cb,
                    fmi2False,
                    fmi2True,
                );
                assert!(!c.is_null());
                r.instance.set(c as usize);
                assert_eq!((fmu.api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
                assert_eq!((fmu.api.enter_initialization_mode)(c), fmi2OK);
                assert_eq!((fmu.api.exit_initialization_mode)(c), fmi2OK);
                r.armed.set(Some(back));
                let s = (fmu.api.do_step)(c, 0.0, 5e-4, fmi2False);
                assert_eq!(s, fmi2OK, "{}: {back:?}: the outer step goes on", case.id);
                if back != Back::Free {
                    assert_eq!(*r.statuses.borrow(), [fmi2Error], "{}: {back:?}", case.id);
                }
                let errors = r.errors.borrow().clone();
                assert!(
                    errors.iter().any(|e| e.contains("called from inside fmi2DoStep")),
                    "{}: {back:?}: {errors:?}",
                    case.id
                );
                // Alive, and it took the one step: the next one starts at 5e-4.
                assert_eq!((fmu.api.do_step)(c, 5e-4, 5e-4, fmi2False), fmi2OK, "{}", case.id);
                (fmu.api.free_instance)(c);
            }
        }
    }
}
