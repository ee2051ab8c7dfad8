//! The runtime's rules that need a model which misbehaves on request: what fmi3DoStep makes
//! of a recoverable refusal (fmi3Discard, terminateSimulation false, the state kept), an
//! unrecoverable one (fmi3Discard with terminateSimulation true, no further step), a model
//! error and a panic (fmi3Error, state Error, recovered by fmi3Reset or fmi3SetFMUState);
//! and the exported functions' signatures, checked at compile time against the typedefs
//! bindgen generates from `fmi3FunctionTypes.h` (crate `fmi-sys`).

#[path = "support_fmi3/mod.rs"]
mod support;

use std::ptr::{null, null_mut};

use fmi_runtime::fmi3::ffi::*;
use fmi_runtime::model_description::{
    Capabilities, Interface, STANDARD_LOG_CATEGORIES, Start, Var,
};
use fmi_runtime::{Experiment, InstanceContext, Log, Model, ModelError};
use fmi_sys::fmi3 as sys;
use support::*;

/// `y' = 1`; the tunable `mode` decides what the next step does: 0 steps, 1 refuses
/// (a smaller step may succeed), 2 refuses for good, 3 fails, 4 panics. Two tunable
/// strings, `note` (anything) and `label` (not empty); they are not part of the serialized
/// state (no test here serializes them).
#[derive(Clone)]
struct Faulty {
    mode: i32,
    y: f64,
    strings: [String; 2],
}

const INTERFACE: Interface = Interface {
    model_name: "faulty",
    model_identifier: "faulty",
    description: "misbehaves on request",
    author: "tests",
    version: "0",
    units: &[],
    log_categories: STANDARD_LOG_CATEGORIES,
    default_experiment: support::common::experiment(0.1),
    capabilities: Capabilities::RUNTIME,
    step_refusals: &[],
    variables: &[
        Var::integer("mode").tunable_parameter().start(Start::Integer(&[0])).min(0.0).max(4.0),
        Var::real("y").output(),
        Var::string("note").tunable_parameter().start(Start::String(&[""])),
        Var::string("label").tunable_parameter().start(Start::String(&["faulty"])),
    ],
};
const VR_MODE: u32 = INTERFACE.vr3("mode");
const VR_Y: u32 = INTERFACE.vr3("y");
const VR_NOTE: u32 = INTERFACE.vr3("note");
const VR_LABEL: u32 = INTERFACE.vr3("label");

impl Model for Faulty {
    const INTERFACE: &'static Interface = &INTERFACE;
    fn instantiate(_: &InstanceContext) -> Result<Self, ModelError> {
        Ok(Faulty { mode: 0, y: 0.0, strings: [String::new(), "faulty".into()] })
    }
    fn get_real(&self, _: u32) -> f64 {
        self.y
    }
    fn get_integer(&self, _: u32) -> i32 {
        self.mode
    }
    fn get_boolean(&self, _: u32) -> bool {
        unreachable!("no Boolean variables")
    }
    fn get_string(&self, vr: u32) -> &str {
        &self.strings[vr as usize]
    }
    fn set_real(&mut self, _: u32, _: f64) -> Result<(), ModelError> {
        unreachable!("no settable Real")
    }
    fn set_integer(&mut self, _: u32, value: i32) -> Result<(), ModelError> {
        self.mode = value;
        Ok(())
    }
    fn set_boolean(&mut self, _: u32, _: bool) -> Result<(), ModelError> {
        unreachable!()
    }
    fn set_string(&mut self, vr: u32, value: &str) -> Result<(), ModelError> {
        if vr == 1 && value.is_empty() {
            return Err(ModelError::Error("label must not be empty".into()));
        }
        self.strings[vr as usize] = value.to_string();
        Ok(())
    }
    fn enter_initialization(&mut self, _: &Experiment, _: &mut dyn Log) -> Result<(), ModelError> {
        Ok(())
    }
    fn exit_initialization(&mut self, _: &mut dyn Log) -> Result<(), ModelError> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, _: &mut dyn Log) -> Result<(), ModelError> {
        match self.mode {
            1 => Err(ModelError::Discard("asked to refuse".into())),
            2 => Err(ModelError::Terminal("asked to stop".into())),
            3 => Err(ModelError::Error("asked to fail".into())),
            4 => panic!("asked to panic"),
            _ => {
                self.y += h;
                Ok(())
            }
        }
    }
    fn serialize(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.mode.to_le_bytes());
        out.extend_from_slice(&self.y.to_le_bytes());
    }
    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        let b: &[u8; 12] = bytes.try_into().map_err(|_| ModelError::Error("12 bytes".into()))?;
        let mode = i32::from_le_bytes(b[..4].try_into().unwrap());
        let y = f64::from_le_bytes(b[4..].try_into().unwrap());
        Ok(Faulty { mode, y, strings: [String::new(), "faulty".into()] })
    }
}

fmi_runtime::export_fmi3!(Faulty);

struct Inst {
    c: fmi3Instance,
    log: Box<Messages>,
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: freed once, here.
        unsafe { fmi3FreeInstance(self.c) }
    }
}

impl Inst {
    fn new() -> Inst {
        let log = Box::new(Messages::default());
        let (name, token) = (c("faulty"), c(&INTERFACE.instantiation_token()));
        // SAFETY: valid strings and logger.
        let c = unsafe {
            fmi3InstantiateCoSimulation(
                ptr(&name),
                ptr(&token),
                null(),
                0,
                0,
                0,
                0,
                null(),
                0,
                env(&log),
                Some(record),
                None,
            )
        };
        assert!(!c.is_null());
        // SAFETY: a live instance.
        unsafe {
            // With loggingOn = false only errors arrive (FMI 3.0 §2.3.1); these tests read
            // the reasons of refused steps too, as a master does that switches them on.
            let categories = [c"logStatusWarning".as_ptr(), c"logStatusDiscard".as_ptr()];
            assert_eq!(fmi3SetDebugLogging(c, 1, 2, categories.as_ptr()), fmi3OK);
            assert_eq!(fmi3EnterInitializationMode(c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
            assert_eq!(fmi3ExitInitializationMode(c), fmi3OK);
        }
        Inst { c, log }
    }
    fn mode(&self, mode: i32) -> fmi3Status {
        // SAFETY: one value.
        unsafe { fmi3SetInt32(self.c, [VR_MODE].as_ptr(), 1, [mode].as_ptr(), 1) }
    }
    fn step(&self, t: f64) -> (fmi3Status, Step) {
        let mut o = Step::default();
        // SAFETY: writable out-arguments.
        let s = unsafe {
            fmi3DoStep(self.c, t, 0.1, 0, &mut o.event, &mut o.terminate, &mut o.early, &mut o.last)
        };
        (s, o)
    }
    fn y(&self) -> f64 {
        let mut y = [f64::NAN];
        // SAFETY: one value.
        unsafe { fmi3GetFloat64(self.c, [VR_Y].as_ptr(), 1, y.as_mut_ptr(), 1) };
        y[0]
    }
    fn messages(&self) -> Vec<(fmi3Status, String, String)> {
        take(&self.log)
    }
}

#[test]
fn a_recoverable_refusal_is_fmi3_discard_with_the_state_kept_and_a_retry_allowed() {
    let i = Inst::new();
    assert_eq!(i.step(0.0).0, fmi3OK);
    assert_eq!(i.mode(1), fmi3OK);
    let (s, o) = i.step(0.1);
    assert_eq!((s, o.terminate, o.event, o.early, o.last), (fmi3Discard, false, false, false, 0.1));
    assert_eq!(i.y(), 0.1, "the state is the last good one");
    let discard = i.messages().into_iter().find(|m| m.0 == fmi3Discard).expect("a message");
    assert_eq!(discard.1, "logStatusDiscard");
    assert!(
        discard.2.contains("asked to refuse") && discard.2.contains("a smaller step may succeed")
    );
    assert_eq!(i.mode(0), fmi3OK, "still in step mode");
    assert_eq!(i.step(0.1).0, fmi3OK, "a retry from lastSuccessfulTime");
}

#[test]
fn an_unrecoverable_refusal_sets_terminate_simulation_and_ends_the_stepping() {
    let i = Inst::new();
    assert_eq!(i.step(0.0).0, fmi3OK);
    assert_eq!(i.mode(2), fmi3OK);
    let (s, o) = i.step(0.1);
    assert_eq!((s, o.terminate, o.last), (fmi3Discard, true, 0.1));
    assert!(i.messages().iter().any(|m| m.2.contains("terminateSimulation = true")));
    assert_eq!(i.y(), 0.1);
    assert_eq!(i.mode(0), fmi3OK);
    let (s, o) = i.step(0.1);
    assert_eq!((s, o.terminate), (fmi3Error, true), "no step after terminateSimulation");
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3Terminate(i.c) }, fmi3OK);
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3Reset(i.c) }, fmi3OK);
}

#[test]
fn a_model_error_or_a_panic_leaves_state_error_until_reset_or_a_restored_state() {
    for mode in [3, 4] {
        let i = Inst::new();
        let mut saved: fmi3FMUState = null_mut();
        // SAFETY: a writable slot.
        unsafe { assert_eq!(fmi3GetFMUState(i.c, &mut saved), fmi3OK) };
        assert_eq!(i.mode(mode), fmi3OK);
        assert_eq!(i.step(0.0).0, fmi3Error);
        let errors: Vec<String> =
            i.messages().into_iter().filter(|m| m.0 == fmi3Error).map(|m| m.2).collect();
        let expected = if mode == 3 {
            "fmi3DoStep: asked to fail"
        } else {
            "panic in fmi3DoStep: asked to panic"
        };
        assert!(errors.iter().any(|e| e.contains(expected)), "{errors:?}");
        assert_eq!(i.step(0.0).0, fmi3Error);
        assert!(last_error(&i.log).unwrap().contains("fmi3DoStep called in state Error"));
        assert_eq!(i.mode(0), fmi3Error, "no setter in state Error");
        assert!(i.y().is_finite(), "values stay readable for diagnosis");
        // SAFETY: the state is this instance's.
        unsafe { assert_eq!(fmi3SetFMUState(i.c, saved), fmi3OK) };
        assert_eq!(i.step(0.0).0, fmi3OK, "the restored state steps again (mode 0)");
        assert_eq!(i.mode(mode), fmi3OK);
        assert_eq!(i.step(0.1).0, fmi3Error);
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(fmi3Reset(i.c), fmi3OK);
            assert_eq!(fmi3EnterInitializationMode(i.c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
            assert_eq!(fmi3ExitInitializationMode(i.c), fmi3OK);
        }
        assert_eq!((i.step(0.0).0, i.y()), (fmi3OK, 0.1), "reset to the start values");
    }
}

/// fmi3InstantiateCoSimulation of this model with the given name, loggingOn and
/// eventModeUsed, and one required intermediate variable.
fn instantiate_named(
    log: &Messages,
    name: Option<&std::ffi::CStr>,
    logging_on: bool,
    event_mode_used: bool,
) -> fmi3Instance {
    let token = c(&INTERFACE.instantiation_token());
    // SAFETY: valid strings (or NULL) and logger; the environment outlives the instance.
    unsafe {
        fmi3InstantiateCoSimulation(
            name.map_or(null(), |n| n.as_ptr()),
            ptr(&token),
            null(),
            0,
            u8::from(logging_on),
            u8::from(event_mode_used),
            1,
            [VR_Y].as_ptr(),
            1,
            env(log),
            Some(record),
            None,
        )
    }
}

#[test]
fn warnings_of_instantiation_are_logged_with_logging_on_and_the_call_still_succeeds() {
    let log = Box::new(Messages::default());
    let inst = instantiate_named(&log, Some(c"faulty"), true, false);
    assert!(!inst.is_null());
    let warnings: Vec<String> =
        take(&log).into_iter().filter(|m| m.0 == fmi3Warning).map(|m| m.2).collect();
    assert!(warnings.iter().any(|w| w.contains("requiredIntermediateVariables")), "{warnings:?}");
    // SAFETY: freed once.
    unsafe { fmi3FreeInstance(inst) };
}

#[test]
fn event_mode_used_true_is_refused_because_this_fmu_has_no_event_mode() {
    // FMI 3.0 §2.3.1: eventModeUsed "may only be fmi3True, if hasEventMode = true, otherwise
    // the FMU must raise an error". The error arrives with logging off too.
    for logging_on in [false, true] {
        let log = Box::new(Messages::default());
        let inst = instantiate_named(&log, Some(c"faulty"), logging_on, true);
        assert!(inst.is_null(), "instantiated with eventModeUsed = true");
        let error = last_error(&log).unwrap_or_default();
        assert!(
            error.starts_with("fmi3InstantiateCoSimulation: eventModeUsed = true")
                && error.contains("hasEventMode = false"),
            "{:?}",
            take(&log)
        );
    }
}

#[test]
fn a_null_empty_or_blank_instance_name_is_refused_with_an_error() {
    // FMI 3.0 §2.3.1: "The argument instanceName must be a non empty string (in other words,
    // must have at least one character that is not a white space)."
    for (name, why) in [
        (None, "instanceName is NULL"),
        (Some(c""), "instanceName is empty"),
        (Some(c" \t "), "instanceName has only white space"),
    ] {
        let log = Box::new(Messages::default());
        let inst = instantiate_named(&log, name, false, false);
        assert!(inst.is_null(), "{name:?} was accepted");
        let error = last_error(&log).unwrap_or_default();
        assert!(error.starts_with(&format!("fmi3InstantiateCoSimulation: {why}")), "{error:?}");
    }
    let log = Box::new(Messages::default());
    let inst = instantiate_named(&log, Some(c" a "), false, false);
    assert!(!inst.is_null(), "{:?}", take(&log));
    // SAFETY: freed once.
    unsafe { fmi3FreeInstance(inst) };
}

#[test]
fn with_logging_off_only_errors_reach_the_logger_until_categories_are_switched_on() {
    // FMI 3.0 §2.3.1: with loggingOn = fmi3False "the logMessage callback function must not
    // be called by the FMU, except for error conditions".
    let log = Box::new(Messages::default());
    let inst = instantiate_named(&log, Some(c"faulty"), false, false);
    assert!(!inst.is_null());
    let i = Inst { c: inst, log };
    assert_eq!(i.messages(), [], "the warning about requiredIntermediateVariables is not sent");
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(i.c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(i.c), fmi3OK);
    }
    assert_eq!(i.mode(1), fmi3OK);
    assert_eq!(i.step(0.0).0, fmi3Discard);
    assert_eq!(i.messages(), [], "a discard is not sent with logging off");
    // An error is.
    assert_eq!(i.mode(9), fmi3Error);
    let got = i.messages();
    assert_eq!(got.len(), 1, "{got:?}");
    assert_eq!((got[0].0, got[0].1.as_str()), (fmi3Error, "logStatusError"));
    // Switched on, the reason of the refused step arrives; nothing else does.
    let categories = [c"logStatusDiscard".as_ptr()];
    // SAFETY: a live instance, one category name.
    assert_eq!(unsafe { fmi3SetDebugLogging(i.c, 1, 1, categories.as_ptr()) }, fmi3OK);
    assert_eq!(i.step(0.0).0, fmi3Discard);
    let got = i.messages();
    assert_eq!(got.len(), 1, "{got:?}");
    assert_eq!((got[0].0, got[0].1.as_str()), (fmi3Discard, "logStatusDiscard"));
    assert!(got[0].2.starts_with("fmi3DoStep: "), "{got:?}");
}

#[test]
fn free_fmu_state_without_a_state_pointer_is_an_error_and_with_a_null_state_a_no_op() {
    let i = Inst::new();
    // SAFETY: a live instance; NULL for the pointer to the state pointer.
    assert_eq!(unsafe { fmi3FreeFMUState(i.c, null_mut()) }, fmi3Error);
    let error = last_error(&i.log).unwrap_or_default();
    assert_eq!(error, "fmi3FreeFMUState: FMUState is NULL");
    let mut none: fmi3FMUState = null_mut();
    // SAFETY: a live instance; a writable slot holding NULL.
    assert_eq!(unsafe { fmi3FreeFMUState(i.c, &mut none) }, fmi3OK);
}

// --- calls from inside a call --------------------------------------------------------------

/// The re-entrant logger's environment: the messages it received, its plan and record.
type Reentry = support::common::Reentry<Messages, fmi3Status>;
use support::common::Back;

/// A logger that records every message and, once armed, calls back into the instance from
/// inside the FMU's call (which FMI 3.0 §2.2.1 forbids a master to do).
unsafe extern "C" fn reentrant(
    environment: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    // SAFETY: the environment is the test's `Reentry`, which outlives the instance; the
    // strings are NUL-terminated.
    let (r, category, message) = unsafe {
        (
            &*environment.cast::<Reentry>(),
            std::ffi::CStr::from_ptr(category).to_string_lossy().into_owned(),
            std::ffi::CStr::from_ptr(message).to_string_lossy().into_owned(),
        )
    };
    r.messages.lock().unwrap().push((status, category, message));
    let c = r.instance.get() as fmi3Instance;
    let Some(back) = r.armed.take() else { return };
    let mut y = [0.0];
    let mut o = Step::default();
    // SAFETY: `c` is the live instance whose call is running (the point of the test); every
    // out-pointer is writable.
    let s = unsafe {
        match back {
            Back::Free => {
                fmi3FreeInstance(c);
                fmi3OK
            }
            Back::Step => fmi3DoStep(
                c,
                0.0,
                0.1,
                0,
                &mut o.event,
                &mut o.terminate,
                &mut o.early,
                &mut o.last,
            ),
            Back::Get => fmi3GetFloat64(c, [VR_Y].as_ptr(), 1, y.as_mut_ptr(), 1),
        }
    };
    r.statuses.borrow_mut().push(s);
}

#[test]
fn a_call_from_inside_the_logger_is_refused_and_a_free_from_there_frees_nothing() {
    for back in [Back::Free, Back::Step, Back::Get] {
        let r = Box::new(Reentry::default());
        let (name, token) = (c("faulty"), c(&INTERFACE.instantiation_token()));
        // SAFETY: valid strings, the logger above and its environment (outlives the instance).
        let inst = unsafe {
            fmi3InstantiateCoSimulation(
                ptr(&name),
                ptr(&token),
                null(),
                0,
                1, // every call logs its call line (logCalls): the logger runs in each
                0,
                0,
                null(),
                0,
                std::ptr::from_ref(&*r).cast_mut().cast(),
                Some(reentrant),
                None,
            )
        };
        assert!(!inst.is_null());
        r.instance.set(inst as usize);
        let mut o = Step::default();
        // SAFETY: a live instance and writable out-arguments, throughout.
        unsafe {
            assert_eq!(fmi3EnterInitializationMode(inst, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
            assert_eq!(fmi3ExitInitializationMode(inst), fmi3OK);
            r.armed.set(Some(back));
            let s = fmi3DoStep(
                inst,
                0.0,
                0.1,
                0,
                &mut o.event,
                &mut o.terminate,
                &mut o.early,
                &mut o.last,
            );
            assert_eq!(s, fmi3OK, "{back:?}: the outer step goes on");
            if back != Back::Free {
                assert_eq!(*r.statuses.borrow(), [fmi3Error], "{back:?}");
            }
            let refusal = take(&r.messages)
                .into_iter()
                .find(|m| m.0 == fmi3Error)
                .map(|m| m.2)
                .unwrap_or_default();
            assert!(
                refusal.contains("refused: called from inside fmi3DoStep on the same instance"),
                "{back:?}: {refusal:?}"
            );
            // The instance is alive and well: the step was taken once, and it steps on.
            let mut y = [0.0];
            assert_eq!(fmi3GetFloat64(inst, [VR_Y].as_ptr(), 1, y.as_mut_ptr(), 1), fmi3OK);
            assert_eq!(y, [0.1], "{back:?}");
            let s = fmi3DoStep(
                inst,
                0.1,
                0.1,
                0,
                &mut o.event,
                &mut o.terminate,
                &mut o.early,
                &mut o.last,
            );
            assert_eq!(s, fmi3OK);
            fmi3FreeInstance(inst);
        }
    }
}

#[test]
fn a_refused_string_call_puts_back_the_strings_stored_before_and_changes_nothing() {
    let i = Inst::new();
    let strings = |i: &Inst| {
        let mut out = [null(); 2];
        // SAFETY: room for two strings; they stay valid until the next fmi3GetString.
        let s = unsafe { fmi3GetString(i.c, [VR_NOTE, VR_LABEL].as_ptr(), 2, out.as_mut_ptr(), 2) };
        assert_eq!(s, fmi3OK);
        // SAFETY: two NUL-terminated strings of the instance.
        out.map(|p| unsafe { std::ffi::CStr::from_ptr(p) }.to_string_lossy().into_owned())
    };
    let (note, empty) = (c("changed"), c(""));
    let values = [ptr(&note), ptr(&empty)];
    // SAFETY: two value references and two strings.
    let s = unsafe { fmi3SetString(i.c, [VR_NOTE, VR_LABEL].as_ptr(), 2, values.as_ptr(), 2) };
    assert_eq!(s, fmi3Error);
    let error = last_error(&i.log).unwrap_or_default();
    assert_eq!(error, "fmi3SetString: label must not be empty");
    assert_eq!(strings(&i), ["", "faulty"], "note was stored, then put back");
    assert_eq!(i.step(0.0).0, fmi3OK, "not in state Error");
}

// --- scalar fmi3Boolean arguments ----------------------------------------------------------

// The functions with scalar fmi3Boolean arguments as a master sees them that passes bytes
// (a C master through a cast or its own prototype, ctypes with `c_uint8`). Each is checked
// below to be the header's type with `u8` for `bool` (`boolean_bytes!`).
type InstantiateBytes = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    u8,
    u8,
    u8,
    u8,
    *const fmi3ValueReference,
    usize,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
    fmi3IntermediateUpdateCallback,
) -> fmi3Instance;
type InstantiateOtherBytes = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    u8,
    u8,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
) -> fmi3Instance;
type EnterInitializationBytes =
    unsafe extern "C" fn(fmi3Instance, u8, f64, f64, u8, f64) -> fmi3Status;
type SetDebugLoggingBytes =
    unsafe extern "C" fn(fmi3Instance, u8, usize, *const fmi3String) -> fmi3Status;
type ScheduledExecutionBytes = unsafe extern "C" fn(
    fmi3String,
    fmi3String,
    fmi3String,
    u8,
    u8,
    fmi3InstanceEnvironment,
    fmi3LogMessageCallback,
    fmi3ClockUpdateCallback,
    fmi3LockPreemptionCallback,
    fmi3UnlockPreemptionCallback,
) -> fmi3Instance;
type CompletedIntegratorStepBytes =
    unsafe extern "C" fn(fmi3Instance, u8, *mut bool, *mut bool) -> fmi3Status;
type DoStepBytes = unsafe extern "C" fn(
    fmi3Instance,
    f64,
    f64,
    u8,
    *mut bool,
    *mut bool,
    *mut bool,
    *mut f64,
) -> fmi3Status;

/// The exported function `f` called through the byte-taking pointer type `T`.
///
/// # Safety
/// `T` is an `unsafe extern "C" fn` type with the ABI of `f` (C `bool` and `u8` are passed
/// alike: see `fmi3BooleanByte`).
unsafe fn through_bytes<T: Copy>(f: *const ()) -> T {
    assert_eq!(size_of::<T>(), size_of::<*const ()>());
    // SAFETY: `f` is a function of this ABI (the caller's contract); a function pointer has
    // the size and representation of a data pointer on every target of this project.
    unsafe { std::mem::transmute_copy(&f) }
}

/// A fresh instance (state Instantiated) with the given boolean bytes, or NULL.
fn instantiate_bytes(log: &Messages, flags: [u8; 4]) -> fmi3Instance {
    let (name, token) = (c("faulty"), c(&INTERFACE.instantiation_token()));
    // SAFETY: the exported function, whose scalar booleans are bytes.
    let instantiate: InstantiateBytes =
        unsafe { through_bytes(fmi3InstantiateCoSimulation as *const ()) };
    let [visible, logging_on, event_mode_used, early_return_allowed] = flags;
    // SAFETY: valid strings and logger; the environment outlives the instance.
    unsafe {
        instantiate(
            ptr(&name),
            ptr(&token),
            null(),
            visible,
            logging_on,
            event_mode_used,
            early_return_allowed,
            null(),
            0,
            env(log),
            Some(record),
            None,
        )
    }
}

#[test]
fn instantiation_refuses_a_boolean_byte_other_than_0_or_1_naming_the_argument() {
    let names = ["visible", "loggingOn", "eventModeUsed", "earlyReturnAllowed"];
    for (k, what) in names.into_iter().enumerate() {
        for byte in [2, 5, 255] {
            let log = Messages::default();
            let mut flags = [0; 4];
            flags[k] = byte;
            let inst = instantiate_bytes(&log, flags);
            if !inst.is_null() {
                // SAFETY: the instance just created, freed once.
                unsafe { fmi3FreeInstance(inst) };
            }
            let expected =
                format!("fmi3InstantiateCoSimulation: {what} {byte} is not an fmi3Boolean");
            let error = last_error(&log).unwrap_or_default();
            assert!(inst.is_null() && error.contains(&expected), "{expected:?}: {:?}", take(&log));
        }
    }
    // Model Exchange is refused anyway; a bad byte is named too.
    let log = Messages::default();
    let (name, token) = (c("faulty"), c(&INTERFACE.instantiation_token()));
    // SAFETY: the exported function, whose scalar booleans are bytes.
    let me: InstantiateOtherBytes =
        unsafe { through_bytes(fmi3InstantiateModelExchange as *const ()) };
    // SAFETY: valid strings and logger.
    let inst = unsafe { me(ptr(&name), ptr(&token), null(), 3, 0, env(&log), Some(record)) };
    assert!(inst.is_null());
    let errors: Vec<String> = take(&log).into_iter().map(|m| m.2).collect();
    assert!(
        errors.iter().any(|e| e.contains("fmi3InstantiateModelExchange: visible 3 is not")),
        "{errors:?}"
    );
    let log = Messages::default();
    let inst = instantiate_bytes(&log, [1, 1, 0, 1]);
    assert!(!inst.is_null(), "0 and 1 are accepted: {:?}", take(&log));
    // SAFETY: the instance just created, freed once.
    unsafe { fmi3FreeInstance(inst) };
}

#[test]
fn boolean_bytes_other_than_0_or_1_are_refused_and_change_nothing() {
    // SAFETY (all three): the exported functions, whose scalar booleans are bytes.
    let enter: EnterInitializationBytes =
        unsafe { through_bytes(fmi3EnterInitializationMode as *const ()) };
    let debug: SetDebugLoggingBytes = unsafe { through_bytes(fmi3SetDebugLogging as *const ()) };
    let step: DoStepBytes = unsafe { through_bytes(fmi3DoStep as *const ()) };
    let log = Box::new(Messages::default());
    let inst = instantiate_bytes(&log, [0; 4]);
    let i = Inst { c: inst, log };
    assert!(!i.c.is_null());
    let refused = |status: fmi3Status, expected: &str| {
        assert_eq!(status, fmi3Error, "{expected}");
        let error = last_error(&i.log).unwrap_or_default();
        assert!(error.contains(expected), "{expected:?} not in {error:?}");
    };
    // SAFETY: a live instance; no categories.
    refused(
        unsafe { debug(i.c, 2, 0, null()) },
        "fmi3SetDebugLogging: loggingOn 2 is not an fmi3Boolean",
    );
    // SAFETY: a live instance.
    unsafe {
        refused(
            enter(i.c, 2, 1e-6, 0.0, 0, 0.0),
            "fmi3EnterInitializationMode: toleranceDefined 2 is not an fmi3Boolean",
        );
        refused(
            enter(i.c, 0, 0.0, 0.0, 255, 1.0),
            "fmi3EnterInitializationMode: stopTimeDefined 255 is not an fmi3Boolean",
        );
        // Still Instantiated: the refused calls changed nothing.
        assert_eq!(enter(i.c, 0, 0.0, 0.0, 1, 1.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(i.c), fmi3OK);
    }
    let mut o = Step::default();
    // SAFETY: a live instance; writable out-arguments.
    let s = unsafe {
        step(i.c, 0.0, 0.1, 7, &mut o.event, &mut o.terminate, &mut o.early, &mut o.last)
    };
    refused(s, "fmi3DoStep: noSetFMUStatePriorToCurrentPoint 7 is not an fmi3Boolean");
    assert_eq!((o.terminate, o.last), (false, 0.0), "the out-arguments say: not stepped");
    assert_eq!(i.y(), 0.0, "no step was taken");
    assert_eq!(i.step(0.0).0, fmi3OK, "the instance steps on");
    assert_eq!(i.y(), 0.1);
}

// --- signatures: each exported function coerces to the fmi-sys typedef --------------------
//
// Except where a scalar fmi3Boolean argument is received as a byte (`fmi3BooleanByte`):
// those functions are checked to have the header's signature with `u8` in place of `bool`
// and nowhere else (`boolean_bytes!`).

/// An argument of type `Self` is passed as a `T` of the header: the same type, or the byte
/// of a C `bool` (same size, alignment and passing class: see `fmi3BooleanByte`).
trait PassedAs<T> {}
impl<T> PassedAs<T> for T {}
impl PassedAs<bool> for u8 {}
const _: () = assert!(size_of::<bool>() == 1 && align_of::<bool>() == align_of::<u8>());

/// Each argument of the tuple `Self` is [`PassedAs`] the one of `T`.
trait ArgsPassedAs<T> {}

/// The arguments and the result of an optional `unsafe extern "C"` function pointer (the
/// form of fmi-sys's `…TYPE` typedefs).
trait Signature {
    type Args;
    type Ret;
}

macro_rules! arity {
    ($($a:ident $b:ident),*) => {
        impl<R, $($a),*> Signature for Option<unsafe extern "C" fn($($a),*) -> R> {
            type Args = ($($a,)*);
            type Ret = R;
        }
        impl<$($a: PassedAs<$b>, $b),*> ArgsPassedAs<($($b,)*)> for ($($a,)*) {}
    };
}
arity!(A1 B1, A2 B2, A3 B3, A4 B4);
arity!(A1 B1, A2 B2, A3 B3, A4 B4, A5 B5, A6 B6);
arity!(A1 B1, A2 B2, A3 B3, A4 B4, A5 B5, A6 B6, A7 B7);
arity!(A1 B1, A2 B2, A3 B3, A4 B4, A5 B5, A6 B6, A7 B7, A8 B8);
arity!(A1 B1, A2 B2, A3 B3, A4 B4, A5 B5, A6 B6, A7 B7, A8 B8, A9 B9, A10 B10);
arity!(A1 B1, A2 B2, A3 B3, A4 B4, A5 B5, A6 B6, A7 B7, A8 B8, A9 B9, A10 B10, A11 B11, A12 B12);

/// Compiles only if `Export` has the result of `Header` and each argument is passed as the
/// header's.
const fn passed_as<Export: Signature, Header: Signature<Ret = Export::Ret>>()
where
    Export::Args: ArgsPassedAs<Header::Args>,
{
}

/// `(fmi3Xxx, Bytes, sys::fmi3XxxTYPE)`: the export coerces to the function-pointer type
/// `Bytes`, and `Bytes` is fmi-sys's `fmi3XxxTYPE` with `u8` for some of its `bool`
/// arguments.
macro_rules! boolean_bytes {
    ($export:ident, $bytes:ty, $header:ty) => {
        const _: () = {
            const _: Option<$bytes> = Some($export);
            passed_as::<Option<$bytes>, $header>()
        };
    };
}

const _: sys::fmi3GetVersionTYPE = Some(fmi3GetVersion);
boolean_bytes!(fmi3SetDebugLogging, SetDebugLoggingBytes, sys::fmi3SetDebugLoggingTYPE);
boolean_bytes!(
    fmi3InstantiateModelExchange,
    InstantiateOtherBytes,
    sys::fmi3InstantiateModelExchangeTYPE
);
boolean_bytes!(fmi3InstantiateCoSimulation, InstantiateBytes, sys::fmi3InstantiateCoSimulationTYPE);
boolean_bytes!(
    fmi3InstantiateScheduledExecution,
    ScheduledExecutionBytes,
    sys::fmi3InstantiateScheduledExecutionTYPE
);
const _: sys::fmi3FreeInstanceTYPE = Some(fmi3FreeInstance);
boolean_bytes!(
    fmi3EnterInitializationMode,
    EnterInitializationBytes,
    sys::fmi3EnterInitializationModeTYPE
);
const _: sys::fmi3ExitInitializationModeTYPE = Some(fmi3ExitInitializationMode);
const _: sys::fmi3EnterEventModeTYPE = Some(fmi3EnterEventMode);
const _: sys::fmi3TerminateTYPE = Some(fmi3Terminate);
const _: sys::fmi3ResetTYPE = Some(fmi3Reset);
const _: sys::fmi3GetFloat32TYPE = Some(fmi3GetFloat32);
const _: sys::fmi3GetFloat64TYPE = Some(fmi3GetFloat64);
const _: sys::fmi3GetInt8TYPE = Some(fmi3GetInt8);
const _: sys::fmi3GetUInt8TYPE = Some(fmi3GetUInt8);
const _: sys::fmi3GetInt16TYPE = Some(fmi3GetInt16);
const _: sys::fmi3GetUInt16TYPE = Some(fmi3GetUInt16);
const _: sys::fmi3GetInt32TYPE = Some(fmi3GetInt32);
const _: sys::fmi3GetUInt32TYPE = Some(fmi3GetUInt32);
const _: sys::fmi3GetInt64TYPE = Some(fmi3GetInt64);
const _: sys::fmi3GetUInt64TYPE = Some(fmi3GetUInt64);
const _: sys::fmi3GetBooleanTYPE = Some(fmi3GetBoolean);
const _: sys::fmi3GetStringTYPE = Some(fmi3GetString);
const _: sys::fmi3GetBinaryTYPE = Some(fmi3GetBinary);
const _: sys::fmi3GetClockTYPE = Some(fmi3GetClock);
const _: sys::fmi3SetFloat32TYPE = Some(fmi3SetFloat32);
const _: sys::fmi3SetFloat64TYPE = Some(fmi3SetFloat64);
const _: sys::fmi3SetInt8TYPE = Some(fmi3SetInt8);
const _: sys::fmi3SetUInt8TYPE = Some(fmi3SetUInt8);
const _: sys::fmi3SetInt16TYPE = Some(fmi3SetInt16);
const _: sys::fmi3SetUInt16TYPE = Some(fmi3SetUInt16);
const _: sys::fmi3SetInt32TYPE = Some(fmi3SetInt32);
const _: sys::fmi3SetUInt32TYPE = Some(fmi3SetUInt32);
const _: sys::fmi3SetInt64TYPE = Some(fmi3SetInt64);
const _: sys::fmi3SetUInt64TYPE = Some(fmi3SetUInt64);
const _: sys::fmi3SetBooleanTYPE = Some(fmi3SetBoolean);
const _: sys::fmi3SetStringTYPE = Some(fmi3SetString);
const _: sys::fmi3SetBinaryTYPE = Some(fmi3SetBinary);
const _: sys::fmi3SetClockTYPE = Some(fmi3SetClock);
const _: sys::fmi3GetNumberOfVariableDependenciesTYPE = Some(fmi3GetNumberOfVariableDependencies);
const _: sys::fmi3GetVariableDependenciesTYPE = Some(fmi3GetVariableDependencies);
const _: sys::fmi3GetFMUStateTYPE = Some(fmi3GetFMUState);
const _: sys::fmi3SetFMUStateTYPE = Some(fmi3SetFMUState);
const _: sys::fmi3FreeFMUStateTYPE = Some(fmi3FreeFMUState);
const _: sys::fmi3SerializedFMUStateSizeTYPE = Some(fmi3SerializedFMUStateSize);
const _: sys::fmi3SerializeFMUStateTYPE = Some(fmi3SerializeFMUState);
const _: sys::fmi3DeserializeFMUStateTYPE = Some(fmi3DeserializeFMUState);
const _: sys::fmi3GetDirectionalDerivativeTYPE = Some(fmi3GetDirectionalDerivative);
const _: sys::fmi3GetAdjointDerivativeTYPE = Some(fmi3GetAdjointDerivative);
const _: sys::fmi3EnterConfigurationModeTYPE = Some(fmi3EnterConfigurationMode);
const _: sys::fmi3ExitConfigurationModeTYPE = Some(fmi3ExitConfigurationMode);
const _: sys::fmi3GetIntervalDecimalTYPE = Some(fmi3GetIntervalDecimal);
const _: sys::fmi3GetIntervalFractionTYPE = Some(fmi3GetIntervalFraction);
const _: sys::fmi3GetShiftDecimalTYPE = Some(fmi3GetShiftDecimal);
const _: sys::fmi3GetShiftFractionTYPE = Some(fmi3GetShiftFraction);
const _: sys::fmi3SetIntervalDecimalTYPE = Some(fmi3SetIntervalDecimal);
const _: sys::fmi3SetIntervalFractionTYPE = Some(fmi3SetIntervalFraction);
const _: sys::fmi3SetShiftDecimalTYPE = Some(fmi3SetShiftDecimal);
const _: sys::fmi3SetShiftFractionTYPE = Some(fmi3SetShiftFraction);
const _: sys::fmi3EvaluateDiscreteStatesTYPE = Some(fmi3EvaluateDiscreteStates);
const _: sys::fmi3UpdateDiscreteStatesTYPE = Some(fmi3UpdateDiscreteStates);
const _: sys::fmi3EnterContinuousTimeModeTYPE = Some(fmi3EnterContinuousTimeMode);
boolean_bytes!(
    fmi3CompletedIntegratorStep,
    CompletedIntegratorStepBytes,
    sys::fmi3CompletedIntegratorStepTYPE
);
const _: sys::fmi3SetTimeTYPE = Some(fmi3SetTime);
const _: sys::fmi3SetContinuousStatesTYPE = Some(fmi3SetContinuousStates);
const _: sys::fmi3GetContinuousStateDerivativesTYPE = Some(fmi3GetContinuousStateDerivatives);
const _: sys::fmi3GetEventIndicatorsTYPE = Some(fmi3GetEventIndicators);
const _: sys::fmi3GetContinuousStatesTYPE = Some(fmi3GetContinuousStates);
const _: sys::fmi3GetNominalsOfContinuousStatesTYPE = Some(fmi3GetNominalsOfContinuousStates);
const _: sys::fmi3GetNumberOfEventIndicatorsTYPE = Some(fmi3GetNumberOfEventIndicators);
const _: sys::fmi3GetNumberOfContinuousStatesTYPE = Some(fmi3GetNumberOfContinuousStates);
const _: sys::fmi3EnterStepModeTYPE = Some(fmi3EnterStepMode);
const _: sys::fmi3GetOutputDerivativesTYPE = Some(fmi3GetOutputDerivatives);
boolean_bytes!(fmi3DoStep, DoStepBytes, sys::fmi3DoStepTYPE);
const _: sys::fmi3ActivateModelPartitionTYPE = Some(fmi3ActivateModelPartition);

// The enumerations and the status codes are the header's.
const _: fn(fmi3Status) -> sys::fmi3Status = |x| x;
const _: () =
    assert!(fmi3OK == sys::fmi3Status_fmi3OK && fmi3Warning == sys::fmi3Status_fmi3Warning);
const _: () = assert!(fmi3Discard == sys::fmi3Status_fmi3Discard);
const _: () =
    assert!(fmi3Error == sys::fmi3Status_fmi3Error && fmi3Fatal == sys::fmi3Status_fmi3Fatal);

#[test]
fn the_version_is_3_0() {
    // SAFETY: a static string.
    assert_eq!(unsafe { std::ffi::CStr::from_ptr(fmi3GetVersion()) }, c"3.0");
}

#[test]
fn export_fmi3_defines_exactly_the_functions_of_names_in_their_order() {
    // The list is emitted by the expansion that defines the functions (`fmi_runtime::export`).
    assert_eq!(FMI3_EXPORTED_FUNCTIONS, fmi_runtime::names::FMI3_FUNCTIONS);
}
