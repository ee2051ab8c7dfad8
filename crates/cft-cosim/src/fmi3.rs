//! The FMI 3.0 participant: an instance of a packaged FMI 3.0 FMU (`<fmus>/fmi3/`), loaded
//! with the `fmi` crate's FMI 3.0 importer and called through the fmi3 C functions of its
//! shared library.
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
use std::path::Path;

use fmi::fmi3::import::Fmi3Import;
use fmi::fmi3::instance::InstanceCS;
use fmi::fmi3::schema::{
    AbstractVariableTrait, ArrayableVariableTrait, Causality, InitializableVariableTrait, Variable,
};
use fmi::fmi3::{CoSimulation, Common, Fmi3Error, Fmi3Model, Fmi3Res, GetSet};
use fmi::traits::FmiImport;

use crate::participant::{Component, Participant, StartValue};
pub use crate::participant::{Kind, SlaveError};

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

/// A loaded FMI 3.0 FMU archive (unpacked into a temporary folder the `fmi` crate removes
/// when the `Fmu` is dropped; instances borrow it).
pub struct Fmu {
    import: Fmi3Import,
    arrays: Vec<Array>,
    /// FMI 2.0-style element names (`q[2]`, `robot`) → kind and handle.
    elements: HashMap<String, (Kind, u32)>,
    /// Per kind, handle → (array index, element).
    by_handle: [Vec<(usize, usize)>; 4],
    starts: Starts,
    logging_on: bool,
}

fn kind_index(kind: Kind) -> usize {
    match kind {
        Kind::Real => 0,
        Kind::Integer => 1,
        Kind::Boolean => 2,
        Kind::String => 3,
    }
}

fn dims<V: ArrayableVariableTrait>(v: &V) -> usize {
    v.dimensions().iter().map(|d| d.as_fixed().unwrap_or(1) as usize).product()
}

fn starts_of<T: Copy + Default>(start: Option<&[T]>, len: usize) -> Vec<T> {
    match start {
        Some(s) if s.len() == len => s.to_vec(),
        Some([one]) => vec![*one; len],
        _ => vec![T::default(); len],
    }
}

impl Fmu {
    /// Loads (unpacks) `path`, an FMI 3.0 FMU.
    pub fn load(path: &Path) -> Result<Fmu, SlaveError> {
        let load = |message: String| SlaveError::Load { path: path.display().to_string(), message };
        let archive = crate::fmi3_schema::readable_archive(path).map_err(load)?;
        let import: Fmi3Import = fmi::import::new(std::io::Cursor::new(archive))
            .map_err(|source| load(source.to_string()))?;
        let mut arrays = Vec::new();
        let mut elements = HashMap::new();
        let mut by_handle: [Vec<(usize, usize)>; 4] = Default::default();
        let mut starts = Starts::default();
        for v in &import.model_description().model_variables.variables {
            let (kind, name, vr, causality, len) = match v {
                Variable::Float64(x) => {
                    let len = dims(x);
                    starts.real.extend(starts_of(x.start(), len));
                    (Kind::Real, x.name(), x.value_reference(), x.causality(), len)
                }
                Variable::Int32(x) => {
                    let len = dims(x);
                    starts.integer.extend(starts_of(x.start(), len));
                    (Kind::Integer, x.name(), x.value_reference(), x.causality(), len)
                }
                Variable::Boolean(x) => {
                    let len = dims(x);
                    starts.boolean.extend(starts_of(x.start(), len));
                    (Kind::Boolean, x.name(), x.value_reference(), x.causality(), len)
                }
                Variable::String(x) => {
                    (Kind::String, x.name(), x.value_reference(), x.causality(), dims(x))
                }
                other => {
                    return Err(load(format!(
                        "variable {:?}: its type is not one of this master's (Float64, Int32, \
                         Boolean, String)",
                        other_name(other)
                    )));
                }
            };
            if causality == Causality::Independent {
                continue; // time: the master never reads or sets it
            }
            let k = kind_index(kind);
            let index = arrays.len();
            let first = by_handle[k].len();
            let is_array = match v {
                Variable::Float64(x) => !x.dimensions().is_empty(),
                Variable::Int32(x) => !x.dimensions().is_empty(),
                Variable::Boolean(x) => !x.dimensions().is_empty(),
                Variable::String(x) => !x.dimensions().is_empty(),
                _ => false,
            };
            for e in 0..len {
                let element =
                    if is_array { format!("{name}[{}]", e + 1) } else { name.to_string() };
                elements.insert(element, (kind, by_handle[k].len() as u32));
                by_handle[k].push((index, e));
            }
            arrays.push(Array {
                name: name.to_string(),
                vr,
                kind,
                first,
                len,
                is_array,
                output: causality == Causality::Output,
            });
        }
        Ok(Fmu { import, arrays, elements, by_handle, starts, logging_on: false })
    }

    /// The same FMU, with `loggingOn` = `on` for new instances.
    pub fn with_logging(mut self, on: bool) -> Fmu {
        self.logging_on = on;
        self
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
        let instance = self
            .import
            .instantiate_cs(name, false, self.logging_on, false, false, &[])
            .map_err(|source| SlaveError::Instantiate {
                instance: name.to_string(),
                message: source.to_string(),
            })?;
        Ok(Slave {
            fmu: self,
            name: name.to_string(),
            instance,
            shadow: self.starts.clone(),
            stop_time: None,
            vrs: Vec::new(),
        })
    }
}

fn other_name(v: &Variable) -> String {
    match v {
        Variable::Int8(x) => x.name().to_string(),
        Variable::UInt8(x) => x.name().to_string(),
        Variable::Int16(x) => x.name().to_string(),
        Variable::UInt16(x) => x.name().to_string(),
        Variable::UInt32(x) => x.name().to_string(),
        Variable::Int64(x) => x.name().to_string(),
        Variable::UInt64(x) => x.name().to_string(),
        Variable::Float32(x) => x.name().to_string(),
        Variable::Binary(x) => x.name().to_string(),
        Variable::Clock(x) => x.name().to_string(),
        Variable::Float64(x) => x.name().to_string(),
        Variable::Int32(x) => x.name().to_string(),
        Variable::Boolean(x) => x.name().to_string(),
        Variable::String(x) => x.name().to_string(),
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
    pub name: String,
    instance: InstanceCS,
    /// The values last set (or the start values), per kind in handle order: the other
    /// elements of an array a call sets only in part.
    shadow: Starts,
    stop_time: Option<f64>,
    /// Scratch for the value references of one call (kept, so the hot loop allocates nothing).
    vrs: Vec<u32>,
}

impl Slave<'_> {
    fn check(&self, call: &'static str, r: Result<Fmi3Res, Fmi3Error>) -> Result<(), SlaveError> {
        r.map(|_| ()).map_err(|source| SlaveError::Call {
            instance: self.name.clone(),
            call,
            status: source.to_string(),
            said: crate::fmu_log::take_last(crate::fmu_log::FMI3_SOURCE),
        })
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
                return Err(SlaveError::UnknownVariable {
                    instance: self.name.clone(),
                    name: format!("{kind:?} element {h}"),
                });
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
            let r = self.instance.set_float64(&[array.vr], values);
            self.check("fmi3SetFloat64", r)?;
        }
        Ok(())
    }
}

impl Participant for Slave<'_> {
    fn name(&self) -> &str {
        &self.name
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
                let r = self.instance.set_int32(&[array.vr], values);
                self.check("fmi3SetInt32", r)
            }
            StartValue::Boolean(b) => {
                let &(a, _) = self.fmu.by_handle[2].get(h).ok_or_else(|| self.unknown(handle))?;
                self.shadow.boolean[h] = *b;
                let array = &self.fmu.arrays[a];
                let values = &self.shadow.boolean[array.first..array.first + array.len];
                let r = self.instance.set_boolean(&[array.vr], values);
                self.check("fmi3SetBoolean", r)
            }
            StartValue::String(_) => Err(SlaveError::BadValue {
                instance: self.name.clone(),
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
        let r = self.instance.enter_initialization_mode(None, 0.0, self.stop_time);
        self.check("fmi3EnterInitializationMode", r)
    }

    fn exit_initialization(&mut self) -> Result<(), SlaveError> {
        let r = self.instance.exit_initialization_mode();
        self.check("fmi3ExitInitializationMode", r)
    }

    #[inline]
    fn get_real(&mut self, handles: &[u32], values: &mut [f64]) -> Result<(), SlaveError> {
        if self.whole_arrays(Kind::Real, handles) {
            let vrs = std::mem::take(&mut self.vrs);
            let r = self.instance.get_float64(&vrs, values);
            self.vrs = vrs;
            return self.check("fmi3GetFloat64", r);
        }
        let arrays = self.touched(Kind::Real, handles)?;
        let mut whole = std::collections::HashMap::new();
        for a in arrays {
            let array = &self.fmu.arrays[a];
            let mut buf = vec![0.0; array.len];
            let r = self.instance.get_float64(&[array.vr], &mut buf);
            self.check("fmi3GetFloat64", r)?;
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
        for (&h, &x) in handles.iter().zip(values) {
            if let Some(slot) = self.shadow.real.get_mut(h as usize) {
                *slot = x;
            }
        }
        if self.whole_arrays(Kind::Real, handles) {
            let vrs = std::mem::take(&mut self.vrs);
            let r = self.instance.set_float64(&vrs, values);
            self.vrs = vrs;
            return self.check("fmi3SetFloat64", r);
        }
        let arrays = self.touched(Kind::Real, handles)?;
        self.set_reals_from_shadow(&arrays)
    }

    fn get_integer(&mut self, handles: &[u32], values: &mut [i32]) -> Result<(), SlaveError> {
        let arrays = self.touched(Kind::Integer, handles)?;
        let mut whole = std::collections::HashMap::new();
        for a in arrays {
            let array = &self.fmu.arrays[a];
            let mut buf = vec![0; array.len];
            let r = self.instance.get_int32(&[array.vr], &mut buf);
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
        let (mut event, mut terminate, mut early, mut last) = (false, false, false, t);
        let r =
            self.instance.do_step(t, h, true, &mut event, &mut terminate, &mut early, &mut last);
        self.check("fmi3DoStep", r)?;
        if terminate || early || last != t + h {
            return Err(SlaveError::Call {
                instance: self.name.clone(),
                call: "fmi3DoStep",
                status: format!(
                    "OK with terminateSimulation = {terminate}, earlyReturn = {early}, \
                     lastSuccessfulTime = {last}"
                ),
                said: crate::fmu_log::take_last(crate::fmu_log::FMI3_SOURCE),
            });
        }
        Ok(())
    }

    fn terminate(&mut self) -> Result<(), SlaveError> {
        let r = self.instance.terminate();
        self.check("fmi3Terminate", r)
    }
}

impl Slave<'_> {
    fn unknown(&self, handle: u32) -> SlaveError {
        SlaveError::UnknownVariable {
            instance: self.name.clone(),
            name: format!("element {handle}"),
        }
    }
}
