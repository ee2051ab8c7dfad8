//! The FMI 3.0 participant: an instance of a packaged FMI 3.0 FMU (`<fmus>/fmi3/`), loaded
//! by the master's own loader ([`crate::loaded`]) and called through the fmi3 C functions of
//! its shared library.
//!
//! The loop ([`crate::run`]) speaks in the FMI 2.0 terms of [`Participant`]: scalar elements
//! named `q_meas[1]` … and one handle per element of each base type. FMI 3.0 has array
//! variables instead (`q_meas`, one value reference, dimension 4). This module maps one onto
//! the other: an element handle is the element's position among the elements of its base type
//! in modelDescription order, which is exactly the FMI 2.0 value reference of the same element
//! (both modelDescriptions come from one variable table), and a call with the handles of whole
//! arrays, in order, is one fmi3 call with the arrays' value references (the loop's calls
//! always are: `q_meas`, `tau`, `q` + `q_other`, every output). A call with a part of an
//! array reads or writes the whole array: a write takes the other elements from the values
//! last set or the start values (a copy the slave keeps, since FMI 3.0 sets whole arrays).

use std::collections::HashMap;
use std::ffi::{CString, c_char, c_void};
use std::path::Path;

use crate::fmi::{Calls, Instance, Library, Logging, RawInstance, Status, load_error};
use crate::loaded::{resource_path, symbol};
use crate::model_description::{Causality, Type, parse_bool, parse_f64, parse_i32};
use crate::participant::{Component, Participant, StartValue};
pub use crate::participant::{Kind, SlaveError};

/// `fmi3Boolean` (C `bool`, one byte): read as a byte, so any value an FMU writes is sound.
type Boolean = u8;

/// `fmi3LogMessageCallback`.
type LogMessage = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);

/// The fmi3 functions the master calls, looked up once (fmi3FunctionTypes.h).
#[derive(Clone, Copy)]
struct Api {
    instantiate_co_simulation: unsafe extern "C" fn(
        *const c_char,
        *const c_char,
        *const c_char,
        Boolean,
        Boolean,
        Boolean,
        Boolean,
        *const u32,
        usize,
        *mut c_void,
        Option<LogMessage>,
        *const c_void,
    ) -> RawInstance,
    /// FreeInstance, ExitInitializationMode, Terminate.
    calls: Calls,
    set_debug_logging:
        unsafe extern "C" fn(RawInstance, Boolean, usize, *const *const c_char) -> Status,
    enter_initialization_mode:
        unsafe extern "C" fn(RawInstance, Boolean, f64, f64, Boolean, f64) -> Status,
    get_float64: unsafe extern "C" fn(RawInstance, *const u32, usize, *mut f64, usize) -> Status,
    set_float64: unsafe extern "C" fn(RawInstance, *const u32, usize, *const f64, usize) -> Status,
    get_int32: unsafe extern "C" fn(RawInstance, *const u32, usize, *mut i32, usize) -> Status,
    set_int32: unsafe extern "C" fn(RawInstance, *const u32, usize, *const i32, usize) -> Status,
    set_boolean:
        unsafe extern "C" fn(RawInstance, *const u32, usize, *const Boolean, usize) -> Status,
    do_step: unsafe extern "C" fn(
        RawInstance,
        f64,
        f64,
        Boolean,
        *mut Boolean,
        *mut Boolean,
        *mut Boolean,
        *mut f64,
    ) -> Status,
}

impl crate::fmi::Version for Api {
    const NAME: &'static str = "FMI 3.0";
    const ARCHIVE: crate::fmu_archive::Version = crate::fmu_archive::Version::Fmi3;
    const PENDING: bool = false;
    const SET_DEBUG_LOGGING: &'static str = "fmi3SetDebugLogging";
    const GET_FLOAT64: &'static str = "fmi3GetFloat64";
    const SET_FLOAT64: &'static str = "fmi3SetFloat64";
    /// Nothing: the log callback is a function, its environment the log context.
    type Keep = ();

    fn load(library: &libloading::Library) -> Result<Api, String> {
        // SAFETY: each type is the one fmi3FunctionTypes.h declares for the name (fmi3Boolean
        // as a byte, fmi3Status as an int).
        unsafe {
            Ok(Api {
                instantiate_co_simulation: symbol(library, "fmi3InstantiateCoSimulation")?,
                calls: Calls::load(
                    library,
                    ["fmi3FreeInstance", "fmi3ExitInitializationMode", "fmi3Terminate"],
                )?,
                set_debug_logging: symbol(library, "fmi3SetDebugLogging")?,
                enter_initialization_mode: symbol(library, "fmi3EnterInitializationMode")?,
                get_float64: symbol(library, "fmi3GetFloat64")?,
                set_float64: symbol(library, "fmi3SetFloat64")?,
                get_int32: symbol(library, "fmi3GetInt32")?,
                set_int32: symbol(library, "fmi3SetInt32")?,
                set_boolean: symbol(library, "fmi3SetBoolean")?,
                do_step: symbol(library, "fmi3DoStep")?,
            })
        }
    }

    fn calls(&self) -> &Calls {
        &self.calls
    }

    unsafe fn set_debug_logging(
        &self,
        instance: RawInstance,
        on: bool,
        categories: &[*const c_char],
    ) -> Status {
        // SAFETY: the caller's contract.
        unsafe {
            (self.set_debug_logging)(
                instance,
                Boolean::from(on),
                categories.len(),
                categories.as_ptr(),
            )
        }
    }

    unsafe fn get_float64(&self, instance: RawInstance, vrs: &[u32], values: &mut [f64]) -> Status {
        // SAFETY: the caller's contract: `vrs.len()` value references and room for
        // `values.len()` values (the FMU checks that the arrays have that many elements).
        unsafe {
            (self.get_float64)(instance, vrs.as_ptr(), vrs.len(), values.as_mut_ptr(), values.len())
        }
    }

    unsafe fn set_float64(&self, instance: RawInstance, vrs: &[u32], values: &[f64]) -> Status {
        // SAFETY: the caller's contract: `vrs.len()` value references and `values.len()`
        // values.
        unsafe {
            (self.set_float64)(instance, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len())
        }
    }
}

/// One array (or scalar) variable of the FMU.
#[derive(Clone, Debug)]
struct Array {
    name: String,
    vr: u32,
    kind: Kind,
    /// Its first element's handle among the elements of its kind.
    first: usize,
    len: usize,
    /// An array (`<Dimension>`): its elements are named `name[1]` …; else the scalar `name`.
    is_array: bool,
    output: bool,
}

/// The start values of the elements of one kind, in handle order (0 / false where the
/// modelDescription gives none).
#[derive(Clone, Debug, Default)]
struct Starts {
    real: Vec<f64>,
    integer: Vec<i32>,
    boolean: Vec<bool>,
}

/// A loaded FMI 3.0 FMU archive (its binary and resources unpacked into a folder of the
/// master's, removed when the `Fmu` is dropped; instances borrow it). One `Fmu` is shared by
/// all runs of a process.
pub struct Fmu {
    library: Library<Api>,
    token: CString,
    resource_path: CString,
    arrays: Vec<Array>,
    /// FMI 2.0-style element names (`q[2]`, `robot`) → kind and handle.
    elements: HashMap<String, (Kind, u32)>,
    /// Per kind, handle → (array index, element).
    by_handle: [Vec<(usize, usize)>; 4],
    starts: Starts,
}

// SAFETY: the function pointers and the library handle may be used from any thread (the
// functions are called per instance; instances are not shared between threads), and the
// rest is plain data.
unsafe impl Send for Fmu {}
// SAFETY: as above; `&Fmu` only reads.
unsafe impl Sync for Fmu {}

fn kind_index(kind: Kind) -> usize {
    match kind {
        Kind::Real => 0,
        Kind::Integer => 1,
        Kind::Boolean => 2,
        Kind::String => 3,
    }
}

impl Fmu {
    /// Loads `path`, an FMI 3.0 FMU (opens the archive, unpacks what a run needs, loads the
    /// binary). Instances are made with `loggingOn = true` and only the status log categories
    /// on (see [`crate::fmu_log`]).
    pub fn load(path: &Path) -> Result<Fmu, SlaveError> {
        Fmu::load_cached(path, None)
    }

    /// [`Fmu::load`], with the binary taken from (or stored in) `cache` if given
    /// ([`crate::binary_cache`]).
    pub fn load_cached(
        path: &Path,
        cache: Option<&crate::binary_cache::BinaryCache>,
    ) -> Result<Fmu, SlaveError> {
        let fail = |message: String| load_error(path, message);
        let library = Library::<Api>::load(path, cache)?;
        let loaded = &library.loaded;
        let token = CString::new(loaded.md.token.as_str()).map_err(|e| fail(e.to_string()))?;
        let resource_path = resource_path(&loaded.unpacked.resources);
        let mut arrays = Vec::new();
        let mut elements = HashMap::new();
        let mut by_handle: [Vec<(usize, usize)>; 4] = Default::default();
        let mut starts = Starts::default();
        for v in &loaded.md.variables {
            let kind = match v.ty {
                Type::Float64 => Kind::Real,
                Type::Int32 => Kind::Integer,
                Type::Boolean => Kind::Boolean,
                Type::String => Kind::String,
                Type::Other => {
                    return Err(fail(format!(
                        "variable {:?}: its type {} is not one of this master's (Float64, \
                         Int32, Boolean, String)",
                        v.name, v.element
                    )));
                }
            };
            if v.causality == Causality::Independent {
                continue; // time: the master never reads or sets it, and it has no handle
            }
            let len = v.len();
            // The start values in handle order: only for variables that get handles.
            let bad = |e: crate::model_description::DescriptionError| fail(e.to_string());
            match kind {
                Kind::Real => starts.real.extend(v.starts(parse_f64).map_err(bad)?),
                Kind::Integer => starts.integer.extend(v.starts(parse_i32).map_err(bad)?),
                Kind::Boolean => starts.boolean.extend(v.starts(parse_bool).map_err(bad)?),
                Kind::String => {}
            }
            let k = kind_index(kind);
            let index = arrays.len();
            let first = by_handle[k].len();
            let is_array = !v.dimensions.is_empty();
            for e in 0..len {
                let element =
                    if is_array { format!("{}[{}]", v.name, e + 1) } else { v.name.clone() };
                let handle = u32::try_from(by_handle[k].len())
                    .map_err(|_| fail("more elements than 32-bit handles".into()))?;
                elements.insert(element, (kind, handle));
                by_handle[k].push((index, e));
            }
            arrays.push(Array {
                name: v.name.clone(),
                vr: v.value_reference,
                kind,
                first,
                len,
                is_array,
                output: v.causality == Causality::Output,
            });
        }
        Ok(Fmu { library, token, resource_path, arrays, elements, by_handle, starts })
    }

    /// The same FMU, with `loggingOn` = `on` for new instances: `true` switches every
    /// category on (call trace included), `false` instantiates with logging off.
    pub fn with_logging(mut self, on: bool) -> Fmu {
        self.library.logging = Logging::all_or_off(on);
        self
    }

    /// Where its binary came from (the binary cache or the unpack folder).
    pub fn cached(&self) -> &crate::fmu_archive::Cached {
        &self.library.loaded.unpacked.cached
    }

    /// What the master read of the FMU's modelDescription.xml.
    pub fn model_description(&self) -> &crate::model_description::ModelDescription {
        &self.library.loaded.md
    }

    /// FMI 2.0-style names of the Float64 output elements, in modelDescription order (the
    /// FMI 2.0 FMU's Real outputs, in the same order).
    pub fn real_outputs(&self) -> Vec<String> {
        self.arrays
            .iter()
            .filter(|a| a.output && a.kind == Kind::Real)
            .flat_map(|a| {
                (0..a.len).map(move |e| {
                    if a.is_array { format!("{}[{}]", a.name, e + 1) } else { a.name.clone() }
                })
            })
            .collect()
    }

    pub fn instantiate(&self, name: &str) -> Result<Slave<'_>, SlaveError> {
        let library = &self.library;
        let instance = library.instantiate(
            name,
            library.logging,
            "fmi3InstantiateCoSimulation",
            |c_name, on, environment| {
                // SAFETY: C strings alive for the call, no intermediate variables, the log
                // context stays alive (kept in the instance) until fmi3FreeInstance.
                let raw = unsafe {
                    (library.api.instantiate_co_simulation)(
                        c_name.as_ptr(),
                        self.token.as_ptr(),
                        self.resource_path.as_ptr(),
                        0, // visible
                        Boolean::from(on),
                        0, // eventModeUsed
                        0, // earlyReturnAllowed
                        std::ptr::null(),
                        0,
                        environment,
                        Some(crate::fmu_log::fmi3_log_message),
                        std::ptr::null(),
                    )
                };
                (raw, ())
            },
        )?;
        Ok(Slave {
            fmu: self,
            instance,
            shadow: self.starts.clone(),
            stop_time: None,
            vrs: Vec::new(),
        })
    }
}

impl Component for Fmu {
    type Instance<'a> = Slave<'a>;

    fn instantiate(&self, name: &str) -> Result<Slave<'_>, SlaveError> {
        Fmu::instantiate(self, name)
    }

    fn real_outputs(&self) -> Vec<String> {
        Fmu::real_outputs(self)
    }

    fn kind_of(&self, name: &str) -> Option<Kind> {
        self.elements.get(name).map(|(k, _)| *k)
    }
}

/// One instance of an FMI 3.0 FMU.
pub struct Slave<'f> {
    fmu: &'f Fmu,
    instance: Instance<'f, Api>,
    /// The values last set (or the start values), per kind in handle order: the other
    /// elements of an array a call sets only in part.
    shadow: Starts,
    stop_time: Option<f64>,
    /// Scratch for the value references of one call (kept, so the hot loop allocates nothing).
    vrs: Vec<u32>,
}

impl Slave<'_> {
    #[inline]
    fn check(&self, call: &'static str, status: Status) -> Result<(), SlaveError> {
        self.instance.check(call, status)
    }

    /// Fills `self.vrs` with the arrays that `handles` (of `kind`) cover whole and in order;
    /// `false` if they do not.
    fn whole_arrays(&mut self, kind: Kind, handles: &[u32]) -> bool {
        self.vrs.clear();
        let table = &self.fmu.by_handle[kind_index(kind)];
        let mut k = 0;
        while k < handles.len() {
            let Some(&(a, 0)) = table.get(handles[k] as usize) else { return false };
            let array = &self.fmu.arrays[a];
            let run = &handles[k..(k + array.len).min(handles.len())];
            let consecutive = run.len() == array.len
                && run.iter().enumerate().all(|(e, &h)| h as usize == array.first + e);
            if !consecutive {
                return false;
            }
            self.vrs.push(array.vr);
            k += array.len;
        }
        true
    }

    /// The arrays (in first-use order) that `handles` touch, and checks every handle exists.
    fn touched(&self, kind: Kind, handles: &[u32]) -> Result<Vec<usize>, SlaveError> {
        let table = &self.fmu.by_handle[kind_index(kind)];
        let mut arrays: Vec<usize> = Vec::new();
        for &h in handles {
            let Some(&(a, _)) = table.get(h as usize) else {
                return Err(self.unknown(h));
            };
            if !arrays.contains(&a) {
                arrays.push(a);
            }
        }
        Ok(arrays)
    }

    fn set_reals_from_shadow(&mut self, arrays: &[usize]) -> Result<(), SlaveError> {
        for &a in arrays {
            let array = &self.fmu.arrays[a];
            let values = &self.shadow.real[array.first..array.first + array.len];
            self.instance.set_float64(&[array.vr], values)?;
        }
        Ok(())
    }

    fn unknown(&self, handle: u32) -> SlaveError {
        SlaveError::UnknownVariable {
            instance: self.instance.name.clone(),
            name: format!("element {handle}"),
        }
    }
}

impl Participant for Slave<'_> {
    fn name(&self) -> &str {
        &self.instance.name
    }

    fn variable(&self, name: &str) -> Option<(Kind, u32)> {
        self.fmu.elements.get(name).copied()
    }

    fn set_value(&mut self, handle: u32, value: &StartValue) -> Result<(), SlaveError> {
        let h = handle as usize;
        match value {
            StartValue::Real(x) => self.set_real(&[handle], &[*x]),
            StartValue::Integer(x) => {
                let &(a, _) = self.fmu.by_handle[1].get(h).ok_or_else(|| self.unknown(handle))?;
                self.shadow.integer[h] = *x;
                let array = &self.fmu.arrays[a];
                let values = &self.shadow.integer[array.first..array.first + array.len];
                // SAFETY: a live instance, one value reference and its array's values.
                let r = unsafe {
                    (self.fmu.library.api.set_int32)(
                        self.instance.raw,
                        &array.vr,
                        1,
                        values.as_ptr(),
                        values.len(),
                    )
                };
                self.check("fmi3SetInt32", r)
            }
            StartValue::Boolean(b) => {
                let &(a, _) = self.fmu.by_handle[2].get(h).ok_or_else(|| self.unknown(handle))?;
                self.shadow.boolean[h] = *b;
                let array = &self.fmu.arrays[a];
                let values: Vec<Boolean> = self.shadow.boolean
                    [array.first..array.first + array.len]
                    .iter()
                    .map(|&b| Boolean::from(b))
                    .collect();
                // SAFETY: a live instance, one value reference and its array's values.
                let r = unsafe {
                    (self.fmu.library.api.set_boolean)(
                        self.instance.raw,
                        &array.vr,
                        1,
                        values.as_ptr(),
                        values.len(),
                    )
                };
                self.check("fmi3SetBoolean", r)
            }
            StartValue::String(_) => Err(SlaveError::BadValue {
                instance: self.instance.name.clone(),
                name: format!("String element {handle}"),
                kind: Kind::String,
                value: "(this master sets no FMI 3.0 String)".into(),
            }),
        }
    }

    fn setup(&mut self, stop_time: f64) -> Result<(), SlaveError> {
        // FMI 3.0 has no fmi2SetupExperiment: the experiment is given on entering
        // initialization.
        self.stop_time = Some(stop_time);
        Ok(())
    }

    fn enter_initialization(&mut self) -> Result<(), SlaveError> {
        let (defined, stop) = match self.stop_time {
            Some(t) => (1, t),
            None => (0, 0.0),
        };
        // SAFETY: a live instance.
        let r = unsafe {
            (self.fmu.library.api.enter_initialization_mode)(
                self.instance.raw,
                0,
                0.0,
                0.0,
                defined,
                stop,
            )
        };
        self.check("fmi3EnterInitializationMode", r)
    }

    fn exit_initialization(&mut self) -> Result<(), SlaveError> {
        self.instance.exit_initialization()
    }

    #[inline]
    fn get_real(&mut self, handles: &[u32], values: &mut [f64]) -> Result<(), SlaveError> {
        let n = handles.len().min(values.len());
        let (handles, values) = (&handles[..n], &mut values[..n]);
        if self.whole_arrays(Kind::Real, handles) {
            let vrs = std::mem::take(&mut self.vrs);
            let r = self.instance.get_float64(&vrs, values);
            self.vrs = vrs;
            return r;
        }
        let arrays = self.touched(Kind::Real, handles)?;
        let mut whole = HashMap::new();
        for a in arrays {
            let array = &self.fmu.arrays[a];
            let mut buf = vec![0.0; array.len];
            self.instance.get_float64(&[array.vr], &mut buf)?;
            whole.insert(a, buf);
        }
        for (v, &h) in values.iter_mut().zip(handles) {
            let (a, e) = self.fmu.by_handle[0][h as usize];
            *v = whole[&a][e];
        }
        Ok(())
    }

    #[inline]
    fn set_real(&mut self, handles: &[u32], values: &[f64]) -> Result<(), SlaveError> {
        let n = handles.len().min(values.len());
        let (handles, values) = (&handles[..n], &values[..n]);
        for (&h, &x) in handles.iter().zip(values) {
            if let Some(slot) = self.shadow.real.get_mut(h as usize) {
                *slot = x;
            }
        }
        if self.whole_arrays(Kind::Real, handles) {
            let vrs = std::mem::take(&mut self.vrs);
            let r = self.instance.set_float64(&vrs, values);
            self.vrs = vrs;
            return r;
        }
        let arrays = self.touched(Kind::Real, handles)?;
        self.set_reals_from_shadow(&arrays)
    }

    fn get_integer(&mut self, handles: &[u32], values: &mut [i32]) -> Result<(), SlaveError> {
        let arrays = self.touched(Kind::Integer, handles)?;
        let mut whole = HashMap::new();
        for a in arrays {
            let array = &self.fmu.arrays[a];
            let mut buf = vec![0; array.len];
            // SAFETY: a live instance, one value reference and room for its array's values.
            let r = unsafe {
                (self.fmu.library.api.get_int32)(
                    self.instance.raw,
                    &array.vr,
                    1,
                    buf.as_mut_ptr(),
                    buf.len(),
                )
            };
            self.check("fmi3GetInt32", r)?;
            whole.insert(a, buf);
        }
        for (v, &h) in values.iter_mut().zip(handles) {
            let (a, e) = self.fmu.by_handle[1][h as usize];
            *v = whole[&a][e];
        }
        Ok(())
    }

    #[inline]
    fn do_step(&mut self, t: f64, h: f64) -> Result<(), SlaveError> {
        let (mut event, mut terminate, mut early, mut last): (Boolean, Boolean, Boolean, f64) =
            (0, 0, 0, t);
        // SAFETY: a live instance and four out-parameters the FMU writes.
        let r = unsafe {
            (self.fmu.library.api.do_step)(
                self.instance.raw,
                t,
                h,
                1,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        self.check("fmi3DoStep", r)?;
        let (terminate, early) = (terminate != 0, early != 0);
        if terminate || early || last != t + h {
            return Err(self.instance.refused(
                "fmi3DoStep",
                format!(
                    "OK with terminateSimulation = {terminate}, earlyReturn = {early}, \
                     lastSuccessfulTime = {last}"
                ),
            ));
        }
        Ok(())
    }

    fn terminate(&mut self) -> Result<(), SlaveError> {
        self.instance.terminate()
    }
}
