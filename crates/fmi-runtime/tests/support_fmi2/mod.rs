//! The test master: a recording logger behind `componentEnvironment`, and a thin wrapper
//! that calls the exported `fmi2*` functions of the test binary through their C ABI.
//!
//! The test binary must invoke `fmi_runtime::export_fmi2!(support::oscillator::Oscillator)`
//! at its root; this module calls those functions as `crate::fmi2Xxx`.

#![allow(dead_code)] // each test binary uses a different part of the harness

pub mod oscillator;

#[path = "../common/mod.rs"]
pub mod common;

use std::cell::RefCell;
use std::ffi::{CStr, CString, c_char, c_void};
use std::ptr::{null, null_mut};

use fmi_runtime::fmi2::ffi::*;
use fmi_runtime::model_description::Interface;

/// One call of the logger.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    pub instance: String,
    pub status: fmi2Status,
    pub category: String,
    pub format: String,
    pub message: String,
}

/// What `componentEnvironment` points to: the records of one instance.
#[derive(Default)]
pub struct Env {
    pub records: RefCell<Vec<Record>>,
}

fn text(p: *const c_char) -> String {
    if p.is_null() {
        "<NULL>".into()
    } else {
        // SAFETY: the runtime passes NUL-terminated strings valid during the logger call.
        unsafe { CStr::from_ptr(p) }.to_string_lossy().into_owned()
    }
}

/// The logger as a non-variadic function taking the one variadic argument as a sixth
/// fixed parameter.
///
/// SAFETY (ABI): the runtime always calls `logger(env, name, status, category, "%s", msg)`,
/// a C-variadic call whose only variadic argument is a pointer. On x86-64 System V and on
/// AArch64 Linux (AAPCS64), the first variadic integer/pointer argument travels in the same
/// register as a sixth fixed one (r9 / x5); the x86-64 caller also sets %al, which a
/// non-variadic callee ignores. So this definition receives `msg` correctly on the targets
/// this test file is compiled for (see the `cfg` at the top of the test files).
unsafe extern "C" fn record_logger(
    env: fmi2ComponentEnvironment,
    instance: fmi2String,
    status: fmi2Status,
    category: fmi2String,
    format: fmi2String,
    message: fmi2String,
) {
    // SAFETY: `env` is the `Env` the test put into componentEnvironment; it outlives the
    // instance, and the logger runs on the thread that called into the instance.
    let env = unsafe { &*env.cast::<Env>() };
    let format = text(format);
    // Only "%s" is a format whose one argument is a string we may read.
    let message =
        if format == "%s" { text(message) } else { "<unreadable: not a %s format>".into() };
    env.records.borrow_mut().push(Record {
        instance: text(instance),
        status,
        category: text(category),
        format,
        message,
    });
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
    // SAFETY: both are function pointers (same size); calling through `Variadic` is sound
    // for the calls the runtime makes, as explained at `record_logger` (the FMUs
    // log with a "%s" format).
    Some(unsafe { std::mem::transmute::<FixedLogger, Variadic>(f) })
}

/// The variadic logger type, pointing at [`record_logger`].
pub fn logger() -> fmi2CallbackLogger {
    as_logger(record_logger)
}

pub fn callbacks(env: &Env) -> fmi2CallbackFunctions {
    fmi2CallbackFunctions {
        logger: logger(),
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: (env as *const Env).cast_mut().cast::<c_void>(),
    }
}

pub fn guid() -> CString {
    CString::new(oscillator::INTERFACE.guid()).unwrap()
}

pub fn interface() -> &'static Interface {
    &oscillator::INTERFACE
}

/// Arguments of fmi2Instantiate, with the defaults of a well-behaved master.
pub struct Args {
    pub name: Option<CString>,
    pub fmu_type: fmi2Type,
    pub guid: Option<CString>,
    pub resource_location: Option<CString>,
    pub logging_on: bool,
}

impl Default for Args {
    fn default() -> Self {
        Args {
            name: Some(CString::new("osc1").unwrap()),
            fmu_type: fmi2CoSimulation,
            guid: Some(guid()),
            resource_location: Some(CString::new("file:///tmp/oscillator/resources").unwrap()),
            logging_on: false,
        }
    }
}

fn opt_ptr(s: &Option<CString>) -> *const c_char {
    s.as_ref().map_or(null(), |s| s.as_ptr())
}

/// One instance (the component may be NULL if fmi2Instantiate failed) and its log.
pub struct Fmu {
    pub c: fmi2Component,
    pub env: Box<Env>,
}

impl Drop for Fmu {
    fn drop(&mut self) {
        // SAFETY: `c` is NULL or our live instance; it is not used after this.
        unsafe { crate::fmi2FreeInstance(self.c) };
    }
}

impl Fmu {
    pub fn instantiate(args: Args) -> Fmu {
        let env = Box::<Env>::default();
        let cb = callbacks(&env);
        // SAFETY: every pointer is NULL or valid for the call; `cb` is copied by the FMU and
        // `env` (behind componentEnvironment) lives as long as the instance.
        let c = unsafe {
            crate::fmi2Instantiate(
                opt_ptr(&args.name),
                args.fmu_type,
                opt_ptr(&args.guid),
                opt_ptr(&args.resource_location),
                &cb,
                fmi2False,
                if args.logging_on { fmi2True } else { fmi2False },
            )
        };
        Fmu { c, env }
    }

    /// A correctly instantiated instance (logging off).
    pub fn new() -> Fmu {
        let fmu = Fmu::instantiate(Args::default());
        assert!(!fmu.c.is_null(), "instantiation failed: {:?}", fmu.records());
        fmu
    }

    /// Instantiated, set up from t = 0 without stop time, initialized.
    pub fn initialized() -> Fmu {
        let fmu = Fmu::new();
        fmu.init(0.0, None);
        fmu
    }

    pub fn init(&self, start: f64, stop: Option<f64>) {
        assert_eq!(self.setup(None, start, stop), fmi2OK, "{:?}", self.records());
        assert_eq!(self.enter(), fmi2OK, "{:?}", self.records());
        assert_eq!(self.exit(), fmi2OK, "{:?}", self.records());
    }

    pub fn records(&self) -> Vec<Record> {
        self.env.records.borrow().clone()
    }

    pub fn clear_log(&self) {
        self.env.records.borrow_mut().clear();
    }

    pub fn last(&self) -> Record {
        self.env.records.borrow().last().cloned().expect("nothing was logged")
    }

    /// Asserts that `status` is fmi2Error and that the last message is an error whose text
    /// contains every one of `parts`.
    #[track_caller]
    pub fn assert_refused(&self, status: fmi2Status, parts: &[&str]) {
        assert_eq!(status, fmi2Error, "log: {:?}", self.records());
        let last = self.last();
        assert_eq!(
            (last.status, last.category.as_str()),
            (fmi2Error, "logStatusError"),
            "{last:?}"
        );
        for p in parts {
            assert!(last.message.contains(p), "{:?} does not contain {p:?}", last.message);
        }
    }

    // --- thin wrappers over the C ABI ---

    pub fn setup(&self, tolerance: Option<f64>, start: f64, stop: Option<f64>) -> fmi2Status {
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe {
            crate::fmi2SetupExperiment(
                self.c,
                tolerance.is_some() as fmi2Boolean,
                tolerance.unwrap_or(0.0),
                start,
                stop.is_some() as fmi2Boolean,
                stop.unwrap_or(0.0),
            )
        }
    }
    pub fn enter(&self) -> fmi2Status {
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe { crate::fmi2EnterInitializationMode(self.c) }
    }
    pub fn exit(&self) -> fmi2Status {
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe { crate::fmi2ExitInitializationMode(self.c) }
    }
    pub fn terminate(&self) -> fmi2Status {
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe { crate::fmi2Terminate(self.c) }
    }
    pub fn reset(&self) -> fmi2Status {
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe { crate::fmi2Reset(self.c) }
    }
    pub fn step(&self, t: f64, h: f64) -> fmi2Status {
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe { crate::fmi2DoStep(self.c, t, h, fmi2False) }
    }
    pub fn debug_logging(&self, on: bool, categories: &[&str]) -> fmi2Status {
        let owned: Vec<CString> = categories.iter().map(|c| CString::new(*c).unwrap()).collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe { crate::fmi2SetDebugLogging(self.c, on as fmi2Boolean, ptrs.len(), ptrs.as_ptr()) }
    }

    pub fn get_reals(&self, vrs: &[u32]) -> (fmi2Status, Vec<f64>) {
        let mut v = vec![f64::NAN; vrs.len()];
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        let s = unsafe { crate::fmi2GetReal(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    pub fn get_real(&self, vr: u32) -> f64 {
        let (s, v) = self.get_reals(&[vr]);
        assert_eq!(s, fmi2OK, "{:?}", self.records());
        v[0]
    }
    pub fn set_reals(&self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        assert_eq!(vrs.len(), values.len());
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe { crate::fmi2SetReal(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn get_integers(&self, vrs: &[u32]) -> (fmi2Status, Vec<i32>) {
        let mut v = vec![i32::MIN; vrs.len()];
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        let s = unsafe { crate::fmi2GetInteger(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    pub fn set_integers(&self, vrs: &[u32], values: &[i32]) -> fmi2Status {
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe { crate::fmi2SetInteger(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr()) }
    }
    pub fn get_booleans(&self, vrs: &[u32]) -> (fmi2Status, Vec<fmi2Boolean>) {
        let mut v = vec![-1; vrs.len()];
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        let s = unsafe { crate::fmi2GetBoolean(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v)
    }
    pub fn set_booleans(&self, vrs: &[u32], values: &[bool]) -> fmi2Status {
        let raw: Vec<fmi2Boolean> = values.iter().map(|&b| b as fmi2Boolean).collect();
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe { crate::fmi2SetBoolean(self.c, vrs.as_ptr(), vrs.len(), raw.as_ptr()) }
    }
    /// The strings, copied out right after the call.
    pub fn get_strings(&self, vrs: &[u32]) -> (fmi2Status, Vec<String>) {
        let mut v = vec![null(); vrs.len()];
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        let s = unsafe { crate::fmi2GetString(self.c, vrs.as_ptr(), vrs.len(), v.as_mut_ptr()) };
        (s, v.into_iter().map(text).collect())
    }
    pub fn set_strings(&self, vrs: &[u32], values: &[&str]) -> fmi2Status {
        let owned: Vec<CString> = values.iter().map(|c| CString::new(*c).unwrap()).collect();
        let ptrs: Vec<fmi2String> = owned.iter().map(|c| c.as_ptr()).collect();
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe { crate::fmi2SetString(self.c, vrs.as_ptr(), vrs.len(), ptrs.as_ptr()) }
    }

    pub fn get_state(&self) -> fmi2FMUstate {
        let mut s = null_mut();
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        assert_eq!(
            unsafe { crate::fmi2GetFMUstate(self.c, &mut s) },
            fmi2OK,
            "{:?}",
            self.records()
        );
        assert!(!s.is_null());
        s
    }
    pub fn set_state(&self, s: fmi2FMUstate) -> fmi2Status {
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe { crate::fmi2SetFMUstate(self.c, s) }
    }
    pub fn free_state(&self, s: &mut fmi2FMUstate) -> fmi2Status {
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        unsafe { crate::fmi2FreeFMUstate(self.c, s) }
    }
    pub fn serialize(&self, s: fmi2FMUstate) -> Vec<u8> {
        let mut size = 0;
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        assert_eq!(unsafe { crate::fmi2SerializedFMUstateSize(self.c, s, &mut size) }, fmi2OK);
        let mut buf = vec![0u8; size];
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        let status =
            unsafe { crate::fmi2SerializeFMUstate(self.c, s, buf.as_mut_ptr().cast(), size) };
        assert_eq!(status, fmi2OK, "{:?}", self.records());
        buf
    }
    pub fn deserialize(&self, bytes: &[u8]) -> (fmi2Status, fmi2FMUstate) {
        let mut s = null_mut();
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        let status = unsafe {
            crate::fmi2DeSerializeFMUstate(self.c, bytes.as_ptr().cast(), bytes.len(), &mut s)
        };
        (status, s)
    }

    pub fn status(&self, kind: fmi2StatusKind) -> (fmi2Status, fmi2Status) {
        let mut v = 99;
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        let s = unsafe { crate::fmi2GetStatus(self.c, kind, &mut v) };
        (s, v)
    }
    pub fn real_status(&self, kind: fmi2StatusKind) -> (fmi2Status, f64) {
        let mut v = f64::NAN;
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        let s = unsafe { crate::fmi2GetRealStatus(self.c, kind, &mut v) };
        (s, v)
    }
    pub fn boolean_status(&self, kind: fmi2StatusKind) -> (fmi2Status, fmi2Boolean) {
        let mut v = -1;
        // SAFETY: `self.c` is our live instance; every array has the length passed.
        let s = unsafe { crate::fmi2GetBooleanStatus(self.c, kind, &mut v) };
        (s, v)
    }

    /// Every Real, Integer, Boolean and String value as bits, for bit-for-bit comparisons.
    pub fn snapshot(&self) -> Vec<u64> {
        let i = interface();
        use fmi_runtime::model_description::BaseType::*;
        let vrs = |t| (0..i.count(t) as u32).collect::<Vec<_>>();
        let (s1, r) = self.get_reals(&vrs(Real));
        let (s2, n) = self.get_integers(&vrs(Integer));
        let (s3, b) = self.get_booleans(&vrs(Boolean));
        let (s4, st) = self.get_strings(&vrs(String));
        assert_eq!([s1, s2, s3, s4], [fmi2OK; 4], "{:?}", self.records());
        let mut out: Vec<u64> = r.iter().map(|x| x.to_bits()).collect();
        out.extend(n.iter().map(|&x| x as u64));
        out.extend(b.iter().map(|&x| x as u64));
        for s in st {
            out.extend(s.bytes().map(u64::from));
            out.push(u64::MAX);
        }
        out
    }
}
