//! One FMU instance of either FMI version seen from the master's side: the instance
//! pointer, the log book its logger writes into (through componentEnvironment or
//! instanceEnvironment, no global state), and thin wrappers over the C functions of the
//! version's [`Fmi::Api`]: what both versions declare alike once here, the rest in an
//! `impl Instance<Fmi2>` and an `impl Instance<Fmi3>`.
//!
//! The wrappers pass well-formed arguments; the fuzzer ([`crate::fuzz`]) calls the raw
//! functions itself when it wants to pass hostile ones.

use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char};
use std::ptr::null_mut;

use crate::fmi2::types::*;
use crate::fmi2::{BaseType, Fmi2};
use crate::fmi3::types::{Bool, fmi3Instance, fmi3Status};
use crate::fmi3::{Fmi3, Ty};
use crate::fmu::{Common, Fmi, Fmu, State};

/// One call of the logger.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The instance name the logger was given (FMI 2.0); empty in FMI 3.0, whose logger is
    /// not given one.
    pub instance: String,
    pub status: u32,
    pub category: String,
    pub message: String,
}

/// What the instance environment points to: the log of one instance. It lives in a `Box`
/// owned by the [`Instance`], so its address is stable for the instance's life.
#[derive(Debug, Default)]
pub struct LogBook {
    records: RefCell<Vec<Record>>,
}

impl LogBook {
    pub fn len(&self) -> usize {
        self.records.borrow().len()
    }

    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The records from index `from` on.
    pub fn since(&self, from: usize) -> Vec<Record> {
        self.records.borrow().get(from..).map(<[Record]>::to_vec).unwrap_or_default()
    }

    pub fn all(&self) -> Vec<Record> {
        self.records.borrow().clone()
    }

    pub fn clear(&self) {
        self.records.borrow_mut().clear();
    }

    /// Records one line (the loggers of both versions write here).
    pub fn push(&self, record: Record) {
        if let Ok(mut records) = self.records.try_borrow_mut() {
            records.push(record);
        }
    }

    /// The environment pointer that makes a version's recording logger write here.
    pub fn environment(&self) -> *mut std::ffi::c_void {
        std::ptr::from_ref(self).cast_mut().cast()
    }

    /// Records the line `record` makes into the book behind `environment`, the pointer a
    /// version's logger was given (nothing for NULL: an FMU that logs without one).
    ///
    /// # Safety
    /// A non-NULL `environment` is the [`LogBook::environment`] of a book that outlives the
    /// call, touched meanwhile by no other thread (the logger runs on the thread that is
    /// calling into the instance, which owns the book).
    pub(crate) unsafe fn record_into(
        environment: *mut std::ffi::c_void,
        record: impl FnOnce() -> Record,
    ) {
        if environment.is_null() {
            return;
        }
        // SAFETY: by the caller, a live `LogBook` that no other thread touches meanwhile.
        let book = unsafe { &*environment.cast::<LogBook>() };
        book.push(record());
    }
}

/// The NUL-terminated text at `p` (`"<NULL>"` for NULL), for the loggers.
pub(crate) fn text(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings valid for the duration of the
        // logger call.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// A live instance of version `V`. Dropping it frees it exactly once.
pub struct Instance<V: Fmi> {
    pub fmu: &'static Fmu<V>,
    c: crate::fmu::Handle,
    book: Box<LogBook>,
    name: String,
}

// SAFETY: both standards let distinct instances run on distinct threads; an `Instance` is
// used through `&self`/`&mut self` from one thread at a time (it is not `Sync`), and it
// owns its `LogBook`, which the FMU's logger touches only on the calling thread.
unsafe impl<V: Fmi> Send for Instance<V> {}

impl<V: Fmi> Drop for Instance<V> {
    fn drop(&mut self) {
        // SAFETY: `c` is our live instance; nothing uses it after this.
        unsafe { (self.common().free_instance)(self.c) };
    }
}

/// Asserts that a well-formed call succeeded (OK or Warning), showing the log if not.
#[track_caller]
fn expect_ok<V: Fmi>(status: u32, what: &str, book: &LogBook) {
    assert!(
        status == V::OK || status == V::WARNING,
        "{what} returned {}: {:#?}",
        V::status_name(status),
        book.all()
    );
}

impl<V: Fmi> Instance<V> {
    /// The version's Co-Simulation instantiation as a well-behaved master
    /// ([`Fmi::instantiate`]). `Err` holds what was logged.
    pub fn new(fmu: &'static Fmu<V>, name: &str, logging_on: bool) -> Result<Self, Vec<Record>> {
        let book = Box::<LogBook>::default();
        let c_name = CString::new(name).expect("instance names have no NUL");
        let c = V::instantiate(fmu, &c_name, logging_on, &book);
        if c.is_null() {
            Err(book.all())
        } else {
            Ok(Instance { fmu, c, book, name: name.to_string() })
        }
    }

    /// Wraps an instance the caller created with `book` behind its environment.
    ///
    /// # Safety
    /// `c` is a live, non-NULL instance of `fmu` whose logger's environment is `book`, and
    /// nothing else will free it.
    pub unsafe fn adopt(
        fmu: &'static Fmu<V>,
        c: crate::fmu::Handle,
        book: Box<LogBook>,
        name: String,
    ) -> Self {
        assert!(!c.is_null());
        Instance { fmu, c, book, name }
    }

    /// [`Instance::new`], panicking with the log if the FMU refuses.
    #[track_caller]
    pub fn create(fmu: &'static Fmu<V>, name: &str) -> Self {
        Instance::new(fmu, name, false)
            .unwrap_or_else(|log| panic!("{}({name}) failed: {log:#?}", V::symbol(V::INSTANTIATE)))
    }

    /// The instance pointer (`fmi2Component`, `fmi3Instance`).
    pub fn component(&self) -> crate::fmu::Handle {
        self.c
    }

    pub fn api(&self) -> &'static V::Api {
        &self.fmu.api
    }

    fn common(&self) -> Common {
        V::common(&self.fmu.api)
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn log(&self) -> &LogBook {
        &self.book
    }

    /// The messages logged with `status`.
    pub fn messages(&self, status: u32) -> Vec<String> {
        self.book.all().into_iter().filter(|r| r.status == status).map(|r| r.message).collect()
    }

    #[track_caller]
    pub fn vr(&self, name: &str) -> u32 {
        self.fmu.md.vr(name)
    }

    /// Sets every element of the Real (Float64) variables `variables` (name, number of
    /// elements) from `values` in one call, asserting that it succeeded.
    #[track_caller]
    pub fn set_reals_ok(&self, variables: &[(&str, usize)], values: &[f64]) {
        let vrs: Vec<u32> =
            variables.iter().flat_map(|&(name, n)| V::element_vrs(&self.fmu.md, name, n)).collect();
        let s = V::set_reals(self, &vrs, values);
        expect_ok::<V>(s, &format!("setting {variables:?} to {values:?}"), &self.book);
    }

    /// Asserts that a well-formed call of the function `field` of [`Fmi::Api`] succeeded.
    #[track_caller]
    pub(crate) fn expect_ok(&self, status: u32, field: &str) {
        expect_ok::<V>(status, V::symbol(field), &self.book);
    }

    /// Asserts that a well-formed call succeeded, `what` naming it.
    #[track_caller]
    pub(crate) fn expect_ok_as(&self, status: u32, what: &str) {
        expect_ok::<V>(status, what, &self.book);
    }

    /// Initialization as a well-behaved master at `start` ([`Fmi::initialize_with`]), with
    /// `configure` run in initialization mode.
    #[track_caller]
    pub fn initialize_with(&self, start: f64, configure: impl FnOnce(&Self)) {
        let mut configure = Some(configure);
        V::initialize_with(self, start, &mut |i| {
            if let Some(f) = configure.take() {
                f(i);
            }
        });
    }

    #[track_caller]
    pub fn initialize(&self, start: f64) {
        self.initialize_with(start, |_| {});
    }

    /// One communication step, asserting OK (or Warning).
    #[track_caller]
    pub fn step_ok(&self, t: f64, h: f64) {
        V::step_ok(self, t, h);
    }

    /// Every value as bits, for bit-for-bit comparisons ([`Fmi::bits`]).
    #[track_caller]
    pub fn bits(&self) -> Vec<u64> {
        V::bits(self)
    }

    // --- life cycle ---------------------------------------------------------------------

    pub fn exit(&self) -> u32 {
        // SAFETY: `self.c` is our live instance.
        unsafe { (self.common().exit_initialization_mode)(self.c) }
    }
    pub fn terminate(&self) -> u32 {
        // SAFETY: `self.c` is our live instance.
        unsafe { (self.common().terminate)(self.c) }
    }
    pub fn reset(&self) -> u32 {
        // SAFETY: `self.c` is our live instance.
        unsafe { (self.common().reset)(self.c) }
    }

    // --- FMU states ---------------------------------------------------------------------

    /// Get the FMU state into a new state.
    #[track_caller]
    pub fn get_state(&self) -> State {
        let mut s = null_mut();
        // SAFETY: `self.c` is our live instance; `s` is our writable variable.
        let status = unsafe { (self.common().get_fmu_state)(self.c, &mut s) };
        self.expect_ok(status, "get_fmu_state");
        assert!(!s.is_null(), "{} returned OK but no state", V::symbol("get_fmu_state"));
        s
    }
    /// Get the FMU state into an existing state of this instance.
    #[track_caller]
    pub fn update_state(&self, s: &mut State) {
        // SAFETY: `self.c` is our live instance; `s` is our writable variable.
        let status = unsafe { (self.common().get_fmu_state)(self.c, s) };
        self.expect_ok(status, "get_fmu_state");
    }
    // The FMU must only compare a state pointer that is not its own (and refuse it), never
    // dereference it: handing it arbitrary pointers is what the tests do on purpose.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn set_state(&self, s: State) -> u32 {
        // SAFETY: `self.c` is our live instance; `s` is only compared by the FMU unless it
        // is one of its own states.
        unsafe { (self.common().set_fmu_state)(self.c, s) }
    }
    pub fn free_state(&self, s: &mut State) -> u32 {
        // SAFETY: `self.c` is our live instance; `s` is our writable variable.
        unsafe { (self.common().free_fmu_state)(self.c, s) }
    }
    /// The serialized size, then the serialization of `s`.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    #[track_caller]
    pub fn serialize(&self, s: State) -> Vec<u8> {
        let mut size = 0;
        // SAFETY: `self.c` is our live instance; `size` is writable.
        let status = unsafe { (self.common().serialized_fmu_state_size)(self.c, s, &mut size) };
        self.expect_ok(status, "serialized_fmu_state_size");
        let mut buf = vec![0u8; size];
        // SAFETY: `buf` has `size` writable bytes.
        let status =
            unsafe { (self.common().serialize_fmu_state)(self.c, s, buf.as_mut_ptr(), size) };
        self.expect_ok(status, "serialize_fmu_state");
        buf
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (u32, State) {
        let mut s = null_mut();
        // SAFETY: `bytes` has the length passed; `s` is our writable variable.
        let status = unsafe {
            (self.common().deserialize_fmu_state)(self.c, bytes.as_ptr(), bytes.len(), &mut s)
        };
        (status, s)
    }
}

/// FMI 2.0: fmi2SetupExperiment before initialization, scalar variables of four base types,
/// the status functions.
impl Instance<Fmi2> {
    pub fn setup(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> fmi2Status {
        // SAFETY: `self.c` is our live component.
        unsafe {
            (self.api().setup_experiment)(
                self.c,
                tolerance.is_some().into(),
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some().into(),
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn enter(&self) -> fmi2Status {
        // SAFETY: `self.c` is our live component.
        unsafe { (self.api().enter_initialization_mode)(self.c) }
    }
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: `self.c` is our live component.
        unsafe { (self.api().do_step)(self.c, t, h, fmi2False) }
    }

    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let owned: Vec<CString> =
            categories.iter().map(|c| CString::new(*c).expect("no NUL")).collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `self.c` is our live component; `ptrs` has the length passed.
        unsafe { (self.api().set_debug_logging)(self.c, on.into(), ptrs.len(), ptrs.as_ptr()) }
    }

    pub fn get_reals(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        // SAFETY: `self.c` is our live component; both arrays have the length passed.
        let s = unsafe { (self.api().get_real)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    #[track_caller]
    pub fn reals(&self, vrs: &[u32]) -> Vec<f64> {
        let (s, v) = self.get_reals(vrs);
        self.expect_ok(s, "get_real");
        v
    }
    #[track_caller]
    pub fn real(&self, name: &str) -> f64 {
        self.reals(&[self.vr(name)])[0]
    }
    pub fn set_reals(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: `self.c` is our live component; both arrays have the length passed.
        unsafe { (self.api().set_real)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    #[track_caller]
    pub fn set_real(&self, name: &str, value: f64) {
        let s = self.set_reals(&[self.vr(name)], &[value]);
        expect_ok::<Fmi2>(s, &format!("fmi2SetReal({name} = {value})"), &self.book);
    }
    pub fn get_integers(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut v = vec![i32::MIN; vrs.len()];
        // SAFETY: `self.c` is our live component; both arrays have the length passed.
        let s =
            unsafe { (self.api().get_integer)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    pub fn set_integers(&self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: `self.c` is our live component; both arrays have the length passed.
        unsafe { (self.api().set_integer)(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    #[track_caller]
    pub fn set_integer(&self, name: &str, value: i32) {
        let s = self.set_integers(&[self.vr(name)], &[value]);
        expect_ok::<Fmi2>(s, &format!("fmi2SetInteger({name} = {value})"), &self.book);
    }
    pub fn get_booleans(&self, vrs: &[u32]) -> (fmi2Status, Vec<fmi2Boolean>) {
        let mut v = vec![-1; vrs.len()];
        // SAFETY: `self.c` is our live component; both arrays have the length passed.
        let s =
            unsafe { (self.api().get_boolean)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }

    /// Every Real, Integer and Boolean value as bits, in table order: the whole visible
    /// state, for bit-for-bit comparisons.
    #[track_caller]
    pub fn snapshot(&self) -> Vec<u64> {
        let md = &self.fmu.md;
        let (s1, r) = self.get_reals(&md.all(BaseType::Real));
        let (s2, n) = self.get_integers(&md.all(BaseType::Integer));
        let (s3, b) = self.get_booleans(&md.all(BaseType::Boolean));
        for (s, what) in [(s1, "get_real"), (s2, "get_integer"), (s3, "get_boolean")] {
            self.expect_ok(s, what);
        }
        let mut out: Vec<u64> = r.iter().map(|x| x.to_bits()).collect();
        out.extend(n.iter().map(|&x| u64::from(x as u32)));
        out.extend(b.iter().map(|&x| u64::from(x as u32)));
        out
    }

    pub fn real_status(&self, kind: fmi2StatusKind) -> (fmi2Status, f64) {
        let mut v = f64::NAN;
        // SAFETY: `self.c` is our live component; `v` is writable.
        let s = unsafe { (self.api().get_real_status)(self.c, kind, &mut v) };
        (s, v)
    }
    pub fn status(&self, kind: fmi2StatusKind) -> (fmi2Status, fmi2Status) {
        let mut v = 99;
        // SAFETY: `self.c` is our live component; `v` is writable.
        let s = unsafe { (self.api().get_status)(self.c, kind, &mut v) };
        (s, v)
    }
}

/// The out-arguments of fmi3DoStep, as bytes (a value other than 0 or 1 is visible).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StepOut {
    pub event_handling_needed: Bool,
    pub terminate_simulation: Bool,
    pub early_return: Bool,
    pub last_successful_time: f64,
}

/// FMI 3.0: the experiment given to fmi3EnterInitializationMode, fmi3DoStep's
/// out-arguments, array variables (nValues).
impl Instance<Fmi3> {
    /// The instance pointer.
    pub fn instance(&self) -> fmi3Instance {
        self.c
    }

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
        expect_ok::<Fmi3>(s, &format!("fmi3SetFloat64({name} = {values:?})"), &self.book);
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
        expect_ok::<Fmi3>(s, &format!("fmi3SetInt32({name} = {value})"), &self.book);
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
        let (s1, r) = self.get_float64(&md.all(Ty::Float64));
        let (s2, n) = self.get_int32(&md.all(Ty::Int32));
        let (s3, b) = self.get_boolean(&md.all(Ty::Boolean));
        if [s1, s2, s3] != [Fmi3::OK; 3] {
            return Err([s1, s2, s3]);
        }
        let mut out: Vec<u64> = r.iter().map(|x| x.to_bits()).collect();
        out.extend(n.iter().map(|&x| u64::from(x as u32)));
        out.extend(b.iter().map(|&x| u64::from(x)));
        Ok(out)
    }
}
