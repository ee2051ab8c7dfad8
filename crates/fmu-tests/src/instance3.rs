//! One FMI 3.0 instance seen from the master's side: the instance pointer, the log book its
//! `fmi3LogMessageCallback` writes into (through `instanceEnvironment`, no global state),
//! and thin wrappers over the C functions of [`crate::fmu3::Api3`].
//!
//! The FMI 3.0 logger is not variadic: it receives (environment, status, category,
//! message). It is not given the instance name, so every [`Record`] of this module has an
//! empty `instance`. The wrappers pass well-formed arguments; the fuzzer
//! ([`crate::fuzz3`]) calls the raw functions itself when it wants to pass hostile ones.

use std::ffi::{CStr, CString, c_char, c_void};
use std::ptr::{null, null_mut};

use crate::fmu3::types::*;
use crate::fmu3::{Api3, Fmu3};
use crate::instance::{LogBook, Record};
use crate::md3::Ty3;

fn text(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings valid for the duration of the call.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// The recording `fmi3LogMessageCallback`.
unsafe extern "C" fn record_message(
    env: fmi3InstanceEnvironment,
    status: fmi3Status,
    category: fmi3String,
    message: fmi3String,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the `LogBook` the master passed as instanceEnvironment; it outlives
    // the instance, and the logger runs on the thread calling into the instance, the only
    // thread touching this `LogBook` meanwhile.
    let book = unsafe { &*env.cast::<LogBook>() };
    book.push(Record {
        instance: String::new(),
        status,
        category: text(category),
        message: text(message),
    });
}

/// The logger, for fmi3InstantiateCoSimulation.
pub fn logger3() -> LogMessage {
    Some(record_message)
}

/// The instanceEnvironment that makes [`logger3`] record into `book`.
pub fn environment(book: &LogBook) -> fmi3InstanceEnvironment {
    std::ptr::from_ref(book).cast_mut().cast::<c_void>()
}

/// The out-arguments of fmi3DoStep, as bytes (a value other than 0 or 1 is visible).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOut {
    pub event_handling_needed: Bool,
    pub terminate_simulation: Bool,
    pub early_return: Bool,
    pub last_successful_time: f64,
}

/// A live FMI 3.0 instance. Dropping it calls fmi3FreeInstance exactly once.
pub struct Instance3 {
    pub fmu: &'static Fmu3,
    c: fmi3Instance,
    book: Box<LogBook>,
}

// SAFETY: FMI 3.0 lets distinct instances run on distinct threads; an `Instance3` is used
// from one thread at a time (it is not `Sync`) and owns its `LogBook`, which the FMU's
// logger touches only on the calling thread.
unsafe impl Send for Instance3 {}

impl Drop for Instance3 {
    fn drop(&mut self) {
        // SAFETY: `c` is our live instance; nothing uses it after this.
        unsafe { (self.fmu.api.free_instance)(self.c) };
    }
}

/// Asserts that a well-formed call succeeded (fmi3OK or fmi3Warning), showing the log if not.
#[track_caller]
fn expect_ok(status: fmi3Status, what: &str, book: &LogBook) {
    assert!(
        status == fmi3OK || status == fmi3Warning,
        "{what} returned {}: {:#?}",
        status_name(status),
        book.all()
    );
}

impl Instance3 {
    /// fmi3InstantiateCoSimulation as a well-behaved master: the packaged instantiation
    /// token, no resource path, no event mode, no early return. `Err` holds what was logged.
    pub fn new(fmu: &'static Fmu3, name: &str, logging_on: bool) -> Result<Instance3, Vec<Record>> {
        let book = Box::<LogBook>::default();
        let c_name = CString::new(name).expect("instance names have no NUL");
        let token = CString::new(fmu.md.instantiation_token.as_str()).expect("no NUL");
        // SAFETY: every pointer is valid for the call; `book` (behind instanceEnvironment)
        // lives as long as the instance.
        let c = unsafe {
            (fmu.api.instantiate_co_simulation)(
                c_name.as_ptr(),
                token.as_ptr(),
                null(),
                0,
                u8::from(logging_on),
                0,
                0,
                null(),
                0,
                environment(&book),
                logger3(),
                null(),
            )
        };
        if c.is_null() { Err(book.all()) } else { Ok(Instance3 { fmu, c, book }) }
    }

    /// Wraps an instance the caller created with `book` behind its instanceEnvironment.
    ///
    /// # Safety
    /// `c` is a live, non-NULL instance of `fmu` whose environment is `book`, and nothing
    /// else will free it.
    pub unsafe fn adopt(fmu: &'static Fmu3, c: fmi3Instance, book: Box<LogBook>) -> Instance3 {
        assert!(!c.is_null());
        Instance3 { fmu, c, book }
    }

    /// [`Instance3::new`], panicking with the log if the FMU refuses.
    #[track_caller]
    pub fn create(fmu: &'static Fmu3, name: &str) -> Instance3 {
        Instance3::new(fmu, name, false)
            .unwrap_or_else(|log| panic!("fmi3InstantiateCoSimulation({name}) failed: {log:#?}"))
    }

    pub fn instance(&self) -> fmi3Instance {
        self.c
    }

    pub fn api(&self) -> &'static Api3 {
        &self.fmu.api
    }

    pub fn log(&self) -> &LogBook {
        &self.book
    }

    /// The messages logged with `status`.
    pub fn messages(&self, status: fmi3Status) -> Vec<String> {
        self.book.all().into_iter().filter(|r| r.status == status).map(|r| r.message).collect()
    }

    #[track_caller]
    pub fn vr(&self, name: &str) -> u32 {
        self.fmu.md.vr(name)
    }

    // --- life cycle ---------------------------------------------------------------------

    pub fn enter(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> fmi3Status {
        // SAFETY: `self.c` is our live instance.
        unsafe {
            (self.api().enter_initialization_mode)(
                self.c,
                u8::from(tolerance.is_some()),
                tolerance.unwrap_or(0.0),
                start,
                u8::from(stop.is_some()),
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn exit(&self) -> fmi3Status {
        // SAFETY: `self.c` is our live instance.
        unsafe { (self.api().exit_initialization_mode)(self.c) }
    }
    pub fn terminate(&self) -> fmi3Status {
        // SAFETY: `self.c` is our live instance.
        unsafe { (self.api().terminate)(self.c) }
    }
    pub fn reset(&self) -> fmi3Status {
        // SAFETY: `self.c` is our live instance.
        unsafe { (self.api().reset)(self.c) }
    }

    /// fmi3DoStep with writable out-arguments.
    pub fn step(&self, t: f64, h: f64) -> (fmi3Status, StepOut) {
        let mut o = StepOut {
            event_handling_needed: 7,
            terminate_simulation: 7,
            early_return: 7,
            last_successful_time: f64::NAN,
        };
        // SAFETY: `self.c` is our live instance; the four out-pointers are our variables.
        let s = unsafe {
            (self.api().do_step)(
                self.c,
                t,
                h,
                0,
                &mut o.event_handling_needed,
                &mut o.terminate_simulation,
                &mut o.early_return,
                &mut o.last_successful_time,
            )
        };
        (s, o)
    }

    /// fmi3DoStep, asserting fmi3OK (or fmi3Warning).
    #[track_caller]
    pub fn step_ok(&self, t: f64, h: f64) {
        expect_ok(self.step(t, h).0, &format!("fmi3DoStep({t}, {h})"), &self.book);
    }

    /// Enter (no tolerance, no stop time) and exit initialization mode, with `configure`
    /// run in initialization mode.
    #[track_caller]
    pub fn initialize_with(&self, start: f64, configure: impl FnOnce(&Instance3)) {
        expect_ok(self.enter(None, start, None), "fmi3EnterInitializationMode", &self.book);
        configure(self);
        expect_ok(self.exit(), "fmi3ExitInitializationMode", &self.book);
    }

    // --- values -------------------------------------------------------------------------

    pub fn get_float64(&self, vrs: &[u32]) -> (fmi3Status, Vec<f64>) {
        let mut v = vec![f64::NAN; self.fmu.md.values_of(vrs)];
        // SAFETY: `self.c` is our live instance; both arrays have the lengths passed.
        let s = unsafe {
            (self.api().get_float64)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len())
        };
        (s, v)
    }
    pub fn set_float64(&self, vrs: &[u32], values: &[f64]) -> fmi3Status {
        // SAFETY: `self.c` is our live instance; both arrays have the lengths passed.
        unsafe {
            (self.api().set_float64)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len())
        }
    }
    #[track_caller]
    pub fn set_float64_ok(&self, name: &str, values: &[f64]) {
        let s = self.set_float64(&[self.vr(name)], values);
        expect_ok(s, &format!("fmi3SetFloat64({name} = {values:?})"), &self.book);
    }
    pub fn get_int32(&self, vrs: &[u32]) -> (fmi3Status, Vec<i32>) {
        let mut v = vec![i32::MIN; self.fmu.md.values_of(vrs)];
        // SAFETY: `self.c` is our live instance; both arrays have the lengths passed.
        let s = unsafe {
            (self.api().get_int32)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len())
        };
        (s, v)
    }
    pub fn set_int32(&self, vrs: &[u32], values: &[i32]) -> fmi3Status {
        // SAFETY: `self.c` is our live instance; both arrays have the lengths passed.
        unsafe {
            (self.api().set_int32)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len())
        }
    }
    #[track_caller]
    pub fn set_int32_ok(&self, name: &str, value: i32) {
        let s = self.set_int32(&[self.vr(name)], &[value]);
        expect_ok(s, &format!("fmi3SetInt32({name} = {value})"), &self.book);
    }
    pub fn get_boolean(&self, vrs: &[u32]) -> (fmi3Status, Vec<Bool>) {
        let mut v = vec![0xa5; self.fmu.md.values_of(vrs)];
        // SAFETY: `self.c` is our live instance; both arrays have the lengths passed.
        let s = unsafe {
            (self.api().get_boolean)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr(), v.len())
        };
        (s, v)
    }

    /// Every Float64, Int32 and Boolean value as bits, in table order (elements in turn):
    /// the whole visible state, for bit-for-bit comparisons. `Err` holds the statuses.
    pub fn snapshot(&self) -> Result<Vec<u64>, [fmi3Status; 3]> {
        let md = &self.fmu.md;
        let (s1, r) = self.get_float64(&md.all(Ty3::Float64));
        let (s2, n) = self.get_int32(&md.all(Ty3::Int32));
        let (s3, b) = self.get_boolean(&md.all(Ty3::Boolean));
        if [s1, s2, s3] != [fmi3OK; 3] {
            return Err([s1, s2, s3]);
        }
        let mut out: Vec<u64> = r.iter().map(|x| x.to_bits()).collect();
        out.extend(n.iter().map(|&x| u64::from(x as u32)));
        out.extend(b.iter().map(|&x| u64::from(x)));
        Ok(out)
    }

    // --- FMU states ---------------------------------------------------------------------

    /// fmi3GetFMUState into a new state.
    #[track_caller]
    pub fn get_state(&self) -> fmi3FMUState {
        let mut s = null_mut();
        // SAFETY: `self.c` is our live instance; `s` is our writable variable.
        let status = unsafe { (self.api().get_fmu_state)(self.c, &mut s) };
        expect_ok(status, "fmi3GetFMUState", &self.book);
        assert!(!s.is_null(), "fmi3GetFMUState returned OK but no state");
        s
    }
    // The FMU must only compare a state pointer that is not its own, never dereference it.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn set_state(&self, s: fmi3FMUState) -> fmi3Status {
        // SAFETY: `self.c` is our live instance; `s` is only compared unless it is its own.
        unsafe { (self.api().set_fmu_state)(self.c, s) }
    }
    pub fn free_state(&self, s: &mut fmi3FMUState) -> fmi3Status {
        // SAFETY: `self.c` is our live instance; `s` is our writable variable.
        unsafe { (self.api().free_fmu_state)(self.c, s) }
    }
    /// fmi3SerializedFMUStateSize + fmi3SerializeFMUState.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    #[track_caller]
    pub fn serialize(&self, s: fmi3FMUState) -> Vec<u8> {
        let mut size = 0;
        // SAFETY: `self.c` is our live instance; `size` is writable.
        let status = unsafe { (self.api().serialized_fmu_state_size)(self.c, s, &mut size) };
        expect_ok(status, "fmi3SerializedFMUStateSize", &self.book);
        let mut buf = vec![0u8; size];
        // SAFETY: `buf` has `size` writable bytes.
        let status = unsafe { (self.api().serialize_fmu_state)(self.c, s, buf.as_mut_ptr(), size) };
        expect_ok(status, "fmi3SerializeFMUState", &self.book);
        buf
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi3Status, fmi3FMUState) {
        let mut s = null_mut();
        // SAFETY: `bytes` has the length passed; `s` is our writable variable.
        let status = unsafe {
            (self.api().deserialize_fmu_state)(self.c, bytes.as_ptr(), bytes.len(), &mut s)
        };
        (status, s)
    }
}
