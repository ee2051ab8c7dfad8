//! The FMI 3.0 participant: an instance of a packaged FMI 3.0 FMU (`<fmus>/fmi3/`), loaded
//! by the master's own loader ([`crate::loaded`]) and called through the fmi3 C functions of
//! its shared library. What both versions do alike is [`crate::fmi`]; this module is FMI
//! 3.0's function table and calls, and its arrays.
//!
//! The loop ([`crate::run`]) speaks in the FMI 2.0 terms of
//! [`Participant`](crate::participant::Participant): scalar elements named `q_meas[1]` … and
//! one handle per element of each base type. FMI 3.0 has array variables instead (`q_meas`,
//! one value reference, dimension 4). This module maps one onto the other: an element handle
//! is the element's position among the elements of its base type in modelDescription order,
//! which is exactly the FMI 2.0 value reference of the same element (both modelDescriptions
//! come from one variable table), and a call with the handles of whole arrays, in order, is
//! one fmi3 call with the arrays' value references (the loop's calls always are: `q_meas`,
//! `tau`, `q` + `q_other`, every output). A call with a part of an array reads or writes the
//! whole array: a write takes the other elements from the values last set or the start
//! values (a copy the slave keeps, since FMI 3.0 sets whole arrays).

use std::collections::HashMap;
use std::ffi::{CStr, CString, c_char, c_void};
use std::path::Path;

use crate::fmi::{Described, RawInstance, Status};
use crate::loaded::resource_path;
use crate::model_description::{
    Causality, DescriptionError, ModelDescription, Type, parse_bool, parse_f64, parse_i32,
};
use crate::participant::StartValue;
pub use crate::participant::{Kind, SlaveError};

/// A loaded FMI 3.0 FMU ([`crate::fmi::Fmu`]).
pub type Fmu = crate::fmi::Fmu<Api>;
/// One instance of an FMI 3.0 FMU.
pub type Slave<'f> = crate::fmi::Slave<'f, Api>;

/// `fmi3Boolean` (C `bool`, one byte): read as a byte, so any value an FMU writes is sound.
type Boolean = u8;

/// `fmi3LogMessageCallback`.
type LogMessage = unsafe extern "C" fn(*mut c_void, Status, *const c_char, *const c_char);

crate::fmi::function_table! {
    /// The fmi3 functions the master calls, looked up once (fmi3FunctionTypes.h, fmi3Boolean
    /// as a byte, fmi3Status as an int).
    Api {
        calls: fmi3 with Boolean;
        instantiate_co_simulation: fmi3InstantiateCoSimulation => unsafe extern "C" fn(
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
        enter_initialization_mode: fmi3EnterInitializationMode =>
            unsafe extern "C" fn(RawInstance, Boolean, f64, f64, Boolean, f64) -> Status,
        get_float64: fmi3GetFloat64 =>
            unsafe extern "C" fn(RawInstance, *const u32, usize, *mut f64, usize) -> Status,
        set_float64: fmi3SetFloat64 =>
            unsafe extern "C" fn(RawInstance, *const u32, usize, *const f64, usize) -> Status,
        get_int32: fmi3GetInt32 =>
            unsafe extern "C" fn(RawInstance, *const u32, usize, *mut i32, usize) -> Status,
        set_int32: fmi3SetInt32 =>
            unsafe extern "C" fn(RawInstance, *const u32, usize, *const i32, usize) -> Status,
        set_boolean: fmi3SetBoolean =>
            unsafe extern "C" fn(RawInstance, *const u32, usize, *const Boolean, usize) -> Status,
        do_step: fmi3DoStep => unsafe extern "C" fn(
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
}

/// One array (or scalar) variable of the FMU.
#[derive(Clone, Debug)]
struct Array {
    vr: u32,
    /// Its first element's handle among the elements of its kind.
    first: usize,
    len: usize,
}

/// The start values of the elements of one kind, in handle order (0 / false where the
/// modelDescription gives none).
#[derive(Clone, Debug, Default)]
struct Starts {
    real: Vec<f64>,
    integer: Vec<i32>,
    boolean: Vec<bool>,
}

/// The FMU's array variables and their elements' handles.
pub struct Arrays {
    arrays: Vec<Array>,
    /// Per kind, handle → (array index, element).
    by_handle: [Vec<(usize, usize)>; 4],
    starts: Starts,
}

/// What one instance keeps between calls.
pub struct State {
    /// The values last set (or the start values), per kind in handle order: the other
    /// elements of an array a call sets only in part.
    shadow: Starts,
    stop_time: Option<f64>,
    /// Scratch for the value references of one call (kept, so the hot loop allocates nothing).
    vrs: Vec<u32>,
}

fn kind_index(kind: Kind) -> usize {
    match kind {
        Kind::Real => 0,
        Kind::Integer => 1,
        Kind::Boolean => 2,
        Kind::String => 3,
    }
}

impl crate::fmi::Version for Api {
    const NAME: &'static str = "FMI 3.0";
    const ARCHIVE: crate::fmu_archive::Version = crate::fmu_archive::Version::Fmi3;
    const PENDING: bool = false;
    const INSTANTIATE: &'static str = "fmi3InstantiateCoSimulation";
    const GET_FLOAT64: &'static str = "fmi3GetFloat64";
    const SET_FLOAT64: &'static str = "fmi3SetFloat64";
    /// Nothing: the log callback is a function, its environment the log context.
    type Keep = ();
    type Table = Arrays;
    type State = State;

    fn resource_location(resources: &Path) -> Result<CString, String> {
        Ok(resource_path(resources))
    }

    /// The element names and handles (see the module documentation) and the start values
    /// in handle order.
    fn describe(md: &ModelDescription) -> Result<Described<Arrays>, String> {
        let mut arrays = Vec::new();
        let mut variables = HashMap::new();
        let mut real_outputs = Vec::new();
        let mut by_handle: [Vec<(usize, usize)>; 4] = Default::default();
        let mut starts = Starts::default();
        for v in &md.variables {
            let kind = match v.ty {
                Type::Float64 => Kind::Real,
                Type::Int32 => Kind::Integer,
                Type::Boolean => Kind::Boolean,
                Type::String => Kind::String,
                Type::Other => {
                    return Err(format!(
                        "variable {:?}: its type {} is not one of this master's (Float64, \
                         Int32, Boolean, String)",
                        v.name, v.element
                    ));
                }
            };
            if v.causality == Causality::Independent {
                continue; // time: the master never reads or sets it, and it has no handle
            }
            let len = v.len();
            // The start values in handle order: only for variables that get handles.
            let bad = |e: DescriptionError| e.to_string();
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
                    .map_err(|_| "more elements than 32-bit handles".to_string())?;
                if v.causality == Causality::Output && kind == Kind::Real {
                    real_outputs.push(element.clone());
                }
                variables.insert(element, (kind, handle));
                by_handle[k].push((index, e));
            }
            arrays.push(Array { vr: v.value_reference, first, len });
        }
        Ok(Described { variables, real_outputs, table: Arrays { arrays, by_handle, starts } })
    }

    unsafe fn instantiate(
        fmu: &Fmu,
        name: &CStr,
        on: bool,
        environment: *mut c_void,
    ) -> (RawInstance, ()) {
        // SAFETY: C strings alive for the call, no intermediate variables, the log context
        // stays alive (kept in the instance) until fmi3FreeInstance.
        let raw = unsafe {
            (fmu.api.instantiate_co_simulation)(
                name.as_ptr(),
                fmu.token.as_ptr(),
                fmu.resource_location.as_ptr(),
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
    }

    fn new_state(table: &Arrays) -> State {
        State { shadow: table.starts.clone(), stop_time: None, vrs: Vec::new() }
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

    fn set_value(s: &mut Slave<'_>, handle: u32, value: &StartValue) -> Result<(), SlaveError> {
        let h = handle as usize;
        let table = s.fmu.table();
        match value {
            StartValue::Real(x) => Api::set_real(s, &[handle], &[*x]),
            StartValue::Integer(x) => {
                let &(a, _) = table.by_handle[1].get(h).ok_or_else(|| s.unknown(handle))?;
                s.state.shadow.integer[h] = *x;
                let array = &table.arrays[a];
                let values = &s.state.shadow.integer[array.first..array.first + array.len];
                // SAFETY: a live instance, one value reference and its array's values.
                let r = unsafe {
                    (s.fmu.api.set_int32)(
                        s.instance.raw,
                        &array.vr,
                        1,
                        values.as_ptr(),
                        values.len(),
                    )
                };
                s.check("fmi3SetInt32", r)
            }
            StartValue::Boolean(b) => {
                let &(a, _) = table.by_handle[2].get(h).ok_or_else(|| s.unknown(handle))?;
                s.state.shadow.boolean[h] = *b;
                let array = &table.arrays[a];
                let values: Vec<Boolean> = s.state.shadow.boolean
                    [array.first..array.first + array.len]
                    .iter()
                    .map(|&b| Boolean::from(b))
                    .collect();
                // SAFETY: a live instance, one value reference and its array's values.
                let r = unsafe {
                    (s.fmu.api.set_boolean)(
                        s.instance.raw,
                        &array.vr,
                        1,
                        values.as_ptr(),
                        values.len(),
                    )
                };
                s.check("fmi3SetBoolean", r)
            }
            StartValue::String(_) => Err(SlaveError::BadValue {
                instance: s.instance.name.clone(),
                name: format!("String element {handle}"),
                kind: Kind::String,
                value: "(this master sets no FMI 3.0 String)".into(),
            }),
        }
    }

    fn setup(s: &mut Slave<'_>, stop_time: f64) -> Result<(), SlaveError> {
        // FMI 3.0 has no fmi2SetupExperiment: the experiment is given on entering
        // initialization.
        s.state.stop_time = Some(stop_time);
        Ok(())
    }

    fn enter_initialization(s: &mut Slave<'_>) -> Result<(), SlaveError> {
        let (defined, stop) = match s.state.stop_time {
            Some(t) => (1, t),
            None => (0, 0.0),
        };
        // SAFETY: a live instance.
        let r = unsafe {
            (s.fmu.api.enter_initialization_mode)(s.instance.raw, 0, 0.0, 0.0, defined, stop)
        };
        s.check("fmi3EnterInitializationMode", r)
    }

    #[inline]
    fn get_real(s: &mut Slave<'_>, handles: &[u32], values: &mut [f64]) -> Result<(), SlaveError> {
        let n = handles.len().min(values.len());
        let (handles, values) = (&handles[..n], &mut values[..n]);
        if s.whole_arrays(Kind::Real, handles) {
            let vrs = std::mem::take(&mut s.state.vrs);
            let r = s.instance.get_float64(&vrs, values);
            s.state.vrs = vrs;
            return r;
        }
        let table = s.fmu.table();
        let arrays = s.touched(Kind::Real, handles)?;
        let mut whole = HashMap::new();
        for a in arrays {
            let array = &table.arrays[a];
            let mut buf = vec![0.0; array.len];
            s.instance.get_float64(&[array.vr], &mut buf)?;
            whole.insert(a, buf);
        }
        for (v, &h) in values.iter_mut().zip(handles) {
            let (a, e) = table.by_handle[0][h as usize];
            *v = whole[&a][e];
        }
        Ok(())
    }

    #[inline]
    fn set_real(s: &mut Slave<'_>, handles: &[u32], values: &[f64]) -> Result<(), SlaveError> {
        let n = handles.len().min(values.len());
        let (handles, values) = (&handles[..n], &values[..n]);
        for (&h, &x) in handles.iter().zip(values) {
            if let Some(slot) = s.state.shadow.real.get_mut(h as usize) {
                *slot = x;
            }
        }
        if s.whole_arrays(Kind::Real, handles) {
            let vrs = std::mem::take(&mut s.state.vrs);
            let r = s.instance.set_float64(&vrs, values);
            s.state.vrs = vrs;
            return r;
        }
        let arrays = s.touched(Kind::Real, handles)?;
        s.set_reals_from_shadow(&arrays)
    }

    fn get_integer(
        s: &mut Slave<'_>,
        handles: &[u32],
        values: &mut [i32],
    ) -> Result<(), SlaveError> {
        let table = s.fmu.table();
        let arrays = s.touched(Kind::Integer, handles)?;
        let mut whole = HashMap::new();
        for a in arrays {
            let array = &table.arrays[a];
            let mut buf = vec![0; array.len];
            // SAFETY: a live instance, one value reference and room for its array's values.
            let r = unsafe {
                (s.fmu.api.get_int32)(s.instance.raw, &array.vr, 1, buf.as_mut_ptr(), buf.len())
            };
            s.check("fmi3GetInt32", r)?;
            whole.insert(a, buf);
        }
        for (v, &h) in values.iter_mut().zip(handles) {
            let (a, e) = table.by_handle[1][h as usize];
            *v = whole[&a][e];
        }
        Ok(())
    }

    #[inline]
    fn do_step(s: &mut Slave<'_>, t: f64, h: f64) -> Result<(), SlaveError> {
        let (mut event, mut terminate, mut early, mut last): (Boolean, Boolean, Boolean, f64) =
            (0, 0, 0, t);
        // SAFETY: a live instance and four out-parameters the FMU writes.
        let r = unsafe {
            (s.fmu.api.do_step)(
                s.instance.raw,
                t,
                h,
                1,
                &mut event,
                &mut terminate,
                &mut early,
                &mut last,
            )
        };
        s.check("fmi3DoStep", r)?;
        let (terminate, early) = (terminate != 0, early != 0);
        if terminate || early || last != t + h {
            return Err(s.instance.refused(
                "fmi3DoStep",
                format!(
                    "OK with terminateSimulation = {terminate}, earlyReturn = {early}, \
                     lastSuccessfulTime = {last}"
                ),
            ));
        }
        Ok(())
    }
}

/// The array rules of an FMI 3.0 instance.
impl Slave<'_> {
    /// Fills the scratch value references with the arrays that `handles` (of `kind`) cover
    /// whole and in order; `false` if they do not.
    fn whole_arrays(&mut self, kind: Kind, handles: &[u32]) -> bool {
        let table = self.fmu.table();
        let by_handle = &table.by_handle[kind_index(kind)];
        let vrs = &mut self.state.vrs;
        vrs.clear();
        let mut k = 0;
        while k < handles.len() {
            let Some(&(a, 0)) = by_handle.get(handles[k] as usize) else { return false };
            let array = &table.arrays[a];
            let run = &handles[k..(k + array.len).min(handles.len())];
            let consecutive = run.len() == array.len
                && run.iter().enumerate().all(|(e, &h)| h as usize == array.first + e);
            if !consecutive {
                return false;
            }
            vrs.push(array.vr);
            k += array.len;
        }
        true
    }

    /// The arrays (in first-use order) that `handles` touch, and checks every handle exists.
    fn touched(&self, kind: Kind, handles: &[u32]) -> Result<Vec<usize>, SlaveError> {
        let by_handle = &self.fmu.table().by_handle[kind_index(kind)];
        let mut arrays: Vec<usize> = Vec::new();
        for &h in handles {
            let Some(&(a, _)) = by_handle.get(h as usize) else {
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
            let array = &self.fmu.table().arrays[a];
            let values = &self.state.shadow.real[array.first..array.first + array.len];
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
