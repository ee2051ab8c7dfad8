//! One FMU instance seen from the master's side: the component pointer, the log book its
//! logger callback writes into (through `componentEnvironment`, no global state), and thin
//! wrappers over the C functions of [`crate::fmu::Api`].
//!
//! The wrappers pass well-formed arguments; the fuzzer ([`crate::fuzz`]) calls the raw
//! functions itself when it wants to pass hostile ones.

use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char, c_void};
use std::ptr::{null, null_mut};

use fmi_runtime::fmi2::ffi::*;

use crate::fmu::{Api, Fmu};
use crate::md::BaseType;

/// One call of the logger.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    pub message: String,
}

/// What `componentEnvironment` points to: the log of one instance. It lives in a `Box`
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

    /// Records one line (the FMI 3.0 logger of [`crate::instance3`] writes here too).
    pub fn push(&self, record: Record) {
        if let Ok(mut records) = self.records.try_borrow_mut() {
            records.push(record);
        }
    }
}

fn text(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        // SAFETY: the FMU passes NUL-terminated strings valid for the duration of the
        // logger call.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// The logger as a non-variadic function that takes the one variadic argument of the
/// runtime's calls as a sixth fixed parameter.
///
/// SAFETY (ABI): the runtime always calls `logger(env, name, status, category, "%s", msg)`,
/// a C-variadic call whose only variadic argument is a pointer. On x86-64 System V (the
/// only target these tests are built for, see the `cfg` in lib.rs) the first variadic
/// integer/pointer argument travels in the same register as a sixth fixed one (r9); the
/// caller also sets %al (the number of vector registers used), which a non-variadic
/// callee ignores. So `message` is received correctly. A format other than "%s" is
/// recorded without reading the argument.
unsafe extern "C" fn record_logger(
    env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    message: fmi2String,
) {
    if env.is_null() {
        return;
    }
    // SAFETY: `env` is the `LogBook` the master put into componentEnvironment; it outlives
    // the instance, and the logger runs on the thread that is calling into the instance,
    // which is the only thread touching this `LogBook` meanwhile.
    let book = unsafe { &*env.cast::<LogBook>() };
    let format = text(format);
    let message =
        if format == "%s" { text(message) } else { format!("<not read: format {format:?}>") };
    let record = Record { instance: text(instance), status, category: text(category), message };
    if let Ok(mut records) = book.records.try_borrow_mut() {
        records.push(record);
    }
}

/// A logger written with the fixed arguments `(env, instance, status, category, message)`
/// (it reads only the "%s" argument), as the variadic fmi2CallbackLogger.
pub type FixedLogger = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    fmi2String,
);

/// `f` as the variadic fmi2CallbackLogger.
pub fn as_logger(f: FixedLogger) -> fmi2CallbackLogger {
    type Variadic = unsafe extern "C" fn(
        fmi2ComponentEnvironment,
        fmi2String,
        fmi2Status,
        fmi2String,
        fmi2String,
        ...
    );
    // SAFETY: both are plain function pointers of the same size; calling through
    // `Variadic` is sound for the calls the runtime makes (see `record_logger`: the FMUs
    // log with a "%s" format).
    Some(unsafe { std::mem::transmute::<FixedLogger, Variadic>(f) })
}

/// The variadic logger type, pointing at [`record_logger`].
pub fn logger() -> fmi2CallbackLogger {
    as_logger(record_logger)
}

/// Callbacks whose logger records into `book`.
pub fn callbacks(book: &LogBook) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: logger(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: std::ptr::from_ref(book).cast_mut().cast::<c_void>(),
    }
}

/// A live instance. Dropping it calls fmi2FreeInstance exactly once.
pub struct Instance {
    pub fmu: &'static Fmu,
    c: fmi2Component,
    book: Box<LogBook>,
    name: String,
}

// SAFETY: FMI 2.0 §2.1.1 lets distinct instances run on distinct threads; an `Instance`
// is used through `&self`/`&mut self` from one thread at a time (it is not `Sync`), and it
// owns its `LogBook`, which the FMU's logger touches only on the calling thread.
unsafe impl Send for Instance {}

impl Drop for Instance {
    fn drop(&mut self) {
        // SAFETY: `c` is our live component; nothing uses it after this.
        unsafe { (self.fmu.api.free_instance)(self.c) };
    }
}

/// Asserts that a well-formed call succeeded (fmi2OK or fmi2Warning), showing the log if not.
#[track_caller]
fn expect_ok(status: fmi2Status, what: &str, book: &LogBook) {
    assert!(
        status == fmi2OK || status == fmi2Warning,
        "{what} returned {}: {:#?}",
        status_name(status),
        book.all()
    );
}

impl Instance {
    /// fmi2Instantiate as a well-behaved master: Co-Simulation, the GUID of the packaged
    /// modelDescription.xml, no resource folder. `Err` holds what was logged.
    pub fn new(fmu: &'static Fmu, name: &str, logging_on: bool) -> Result<Instance, Vec<Record>> {
        let book = Box::<LogBook>::default();
        let cb = callbacks(&book);
        let c_name = CString::new(name).expect("instance names have no NUL");
        let guid = CString::new(fmu.md.guid.as_str()).expect("GUIDs have no NUL");
        // SAFETY: every pointer is valid for the call; the FMU copies `cb`, and `book`
        // (behind componentEnvironment) lives as long as the instance.
        let c = unsafe {
            (fmu.api.instantiate)(
                c_name.as_ptr(),
                fmi2CoSimulation,
                guid.as_ptr(),
                null(),
                &cb,
                fmi2False,
                if logging_on { fmi2True } else { fmi2False },
            )
        };
        if c.is_null() {
            Err(book.all())
        } else {
            Ok(Instance { fmu, c, book, name: name.to_string() })
        }
    }

    /// Wraps a component the caller instantiated with `book` behind its componentEnvironment.
    ///
    /// # Safety
    /// `c` is a live, non-NULL component of `fmu` whose callbacks point at `book`, and
    /// nothing else will free it.
    pub unsafe fn adopt(
        fmu: &'static Fmu,
        c: fmi2Component,
        book: Box<LogBook>,
        name: String,
    ) -> Instance {
        assert!(!c.is_null());
        Instance { fmu, c, book, name }
    }

    /// [`Instance::new`], panicking with the log if the FMU refuses.
    #[track_caller]
    pub fn create(fmu: &'static Fmu, name: &str) -> Instance {
        Instance::new(fmu, name, false)
            .unwrap_or_else(|log| panic!("fmi2Instantiate({name}) failed: {log:#?}"))
    }

    pub fn component(&self) -> fmi2Component {
        self.c
    }

    pub fn api(&self) -> &'static Api {
        &self.fmu.api
    }

    pub fn name(&self) -> &str {
        &self.name
    }

    pub fn log(&self) -> &LogBook {
        &self.book
    }

    /// The messages logged with `status`.
    pub fn messages(&self, status: fmi2Status) -> Vec<String> {
        self.book.all().into_iter().filter(|r| r.status == status).map(|r| r.message).collect()
    }

    #[track_caller]
    pub fn vr(&self, name: &str) -> u32 {
        self.fmu.md.vr(name)
    }

    // --- life cycle ---------------------------------------------------------------------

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
    pub fn exit(&self) -> fmi2Status {
        // SAFETY: `self.c` is our live component.
        unsafe { (self.api().exit_initialization_mode)(self.c) }
    }
    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: `self.c` is our live component.
        unsafe { (self.api().terminate)(self.c) }
    }
    pub fn reset(&self) -> fmi2Status {
        // SAFETY: `self.c` is our live component.
        unsafe { (self.api().reset)(self.c) }
    }
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: `self.c` is our live component.
        unsafe { (self.api().do_step)(self.c, t, h, fmi2False) }
    }

    /// Setup (no tolerance, no stop time), enter and exit initialization mode, with
    /// `configure` run in initialization mode (where parameters and inputs may be set).
    #[track_caller]
    pub fn initialize_with(&self, start: f64, configure: impl FnOnce(&Instance)) {
        expect_ok(self.setup(None, start, None), "fmi2SetupExperiment", &self.book);
        expect_ok(self.enter(), "fmi2EnterInitializationMode", &self.book);
        configure(self);
        expect_ok(self.exit(), "fmi2ExitInitializationMode", &self.book);
    }

    #[track_caller]
    pub fn initialize(&self, start: f64) {
        self.initialize_with(start, |_| {});
    }

    /// fmi2DoStep, asserting fmi2OK (or fmi2Warning).
    #[track_caller]
    pub fn step_ok(&self, t: f64, h: f64) {
        expect_ok(self.step(t, h), &format!("fmi2DoStep({t}, {h})"), &self.book);
    }

    pub fn set_debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let owned: Vec<CString> =
            categories.iter().map(|c| CString::new(*c).expect("no NUL")).collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `self.c` is our live component; `ptrs` has the length passed.
        unsafe { (self.api().set_debug_logging)(self.c, on.into(), ptrs.len(), ptrs.as_ptr()) }
    }

    // --- values -------------------------------------------------------------------------

    pub fn get_reals(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        // SAFETY: `self.c` is our live component; both arrays have the length passed.
        let s = unsafe { (self.api().get_real)(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    #[track_caller]
    pub fn reals(&self, vrs: &[u32]) -> Vec<f64> {
        let (s, v) = self.get_reals(vrs);
        expect_ok(s, "fmi2GetReal", &self.book);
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
        expect_ok(
            self.set_reals(&[self.vr(name)], &[value]),
            &format!("fmi2SetReal({name} = {value})"),
            &self.book,
        );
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
        expect_ok(s, &format!("fmi2SetInteger({name} = {value})"), &self.book);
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
        for (s, what) in [(s1, "fmi2GetReal"), (s2, "fmi2GetInteger"), (s3, "fmi2GetBoolean")] {
            expect_ok(s, what, &self.book);
        }
        let mut out: Vec<u64> = r.iter().map(|x| x.to_bits()).collect();
        out.extend(n.iter().map(|&x| u64::from(x as u32)));
        out.extend(b.iter().map(|&x| u64::from(x as u32)));
        out
    }

    // --- FMU states ---------------------------------------------------------------------

    /// fmi2GetFMUstate into a new state.
    #[track_caller]
    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s = null_mut();
        // SAFETY: `self.c` is our live component; `s` is our writable variable.
        let status = unsafe { (self.api().get_fmu_state)(self.c, &mut s) };
        expect_ok(status, "fmi2GetFMUstate", &self.book);
        assert!(!s.is_null(), "fmi2GetFMUstate returned OK but no state");
        s
    }
    /// fmi2GetFMUstate into an existing state of this instance.
    #[track_caller]
    pub fn update_state(&self, s: &mut fmi2FMUstate) {
        // SAFETY: `self.c` is our live component; `s` is our writable variable.
        let status = unsafe { (self.api().get_fmu_state)(self.c, s) };
        expect_ok(status, "fmi2GetFMUstate (update)", &self.book);
    }
    // The FMU must only compare a state pointer that is not its own (and refuse it), never
    // dereference it: handing it arbitrary pointers is what the tests do on purpose.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    pub fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        // SAFETY: `self.c` is our live component; `s` is only compared by the FMU unless
        // it is one of its own states.
        unsafe { (self.api().set_fmu_state)(self.c, s) }
    }
    pub fn free_state(&self, s: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: `self.c` is our live component; `s` is our writable variable.
        unsafe { (self.api().free_fmu_state)(self.c, s) }
    }
    /// fmi2SerializedFMUstateSize + fmi2SerializeFMUstate.
    // The FMU must only compare a state pointer that is not its own (and refuse it), never
    // dereference it: handing it arbitrary pointers is what the tests do on purpose.
    #[allow(clippy::not_unsafe_ptr_arg_deref)]
    #[track_caller]
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0;
        // SAFETY: `self.c` is our live component; `size` is writable.
        let status = unsafe { (self.api().serialized_fmu_state_size)(self.c, s, &mut size) };
        expect_ok(status, "fmi2SerializedFMUstateSize", &self.book);
        let mut buf = vec![0u8; size];
        // SAFETY: `buf` has `size` writable bytes.
        let status =
            unsafe { (self.api().serialize_fmu_state)(self.c, s, buf.as_mut_ptr().cast(), size) };
        expect_ok(status, "fmi2SerializeFMUstate", &self.book);
        buf
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut s = null_mut();
        // SAFETY: `bytes` has the length passed; `s` is our writable variable.
        let status = unsafe {
            (self.api().de_serialize_fmu_state)(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s)
        };
        (status, s)
    }

    // --- status -------------------------------------------------------------------------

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
