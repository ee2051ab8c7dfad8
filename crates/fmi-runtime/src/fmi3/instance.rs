//! What an FMI 3.0 instance does beyond the shared [`crate::fmi::Instance`]:
//! fmi3InstantiateCoSimulation, fmi3EnterInitializationMode (with the experiment), the
//! getters and setters over FMI 3.0's value references (one per variable, arrays included),
//! fmi3DoStep and its out-arguments.
//!
//! [`crate::fmi3::abi`] turns raw C arguments into slices and references, checks the state
//! machine ([`crate::fmi3::state`]) and catches panics; the methods here do the rest on top of the
//! version-neutral core (`crate::instance`: time rule, steps, FMU states and their one
//! restore path, blobs): array-aware value access by FMI 3.0 value reference
//! ([`crate::fmi3::vr3`]), the variable access rules (`crate::access`), logging.
//!
//! Arrays: a getter or setter takes `nValueReferences` value references and `nValues`
//! values, the elements of every variable in turn (FMI 3.0 §2.2.6.2); `nValues` must be the
//! sum of the variables' element counts, else the call is refused with fmi3Error and a
//! message giving both numbers.

// The fmi3 enumerators keep their C names, also in patterns.
#![allow(non_upper_case_globals)]

use std::ffi::CStr;

use crate::InterfaceType;
use crate::access::{check_bounds, may_set, within_bounds};
use crate::fmi::Token;
use crate::instance::{Refusal, Saved};
use crate::text::num;
use model_description::{BaseType, Start, Var};

use crate::fmi3::ffi::*;
use crate::fmi3::log::Sink;
use crate::fmi3::state::{Fmi3, State};
use crate::fmi3::vr3::{Indexed3, Target};

/// An FMU state handed out by fmi3GetFMUState / fmi3DeserializeFMUState.
pub type FmuState<M> = Saved<M, State>;

/// What `fmi3Instance` points to (behind its in-call flag).
pub type Instance<M> = crate::fmi::Instance<M, Fmi3>;

/// The out-arguments of fmi3DoStep.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepOutcome {
    pub event_handling_needed: bool,
    pub terminate_simulation: bool,
    pub early_return: bool,
    pub last_successful_time: f64,
}

/// The FMI 3.0 name of a base type.
fn type_name(ty: BaseType) -> &'static str {
    model_description::xml3::fmi3_type_name(ty)
}

impl<M: Indexed3> Instance<M> {
    /// fmi3InstantiateCoSimulation or fmi3InstantiateModelExchange (`interface`) after the C
    /// arguments were read; logs its failure.
    pub fn create(
        interface: InterfaceType,
        log: Sink,
        name: String,
        token: Option<&str>,
        resource_path: Option<std::path::PathBuf>,
    ) -> Option<Instance<M>> {
        let f = match interface {
            InterfaceType::CoSimulation => "fmi3InstantiateCoSimulation",
            InterfaceType::ModelExchange => "fmi3InstantiateModelExchange",
        };
        log.call(|| {
            format!(
                "{f}(instanceName={name:?}, instantiationToken={token:?}, \
                 resourcePath={resource_path:?})"
            )
        });
        let token = Token {
            argument: "instantiationToken",
            noun: "token",
            hint: ", or an FMI 2.0 GUID was passed",
            given: token,
            expected: crate::instantiation_token_of::<M>(),
        };
        Instance::instantiate(f, interface, log, token, name, |_| resource_path)
    }

    /// fmi3EnterInitializationMode: the experiment (FMI 2.0's fmi2SetupExperiment) and the
    /// entry into initialization in one call.
    pub fn enter_initialization_mode(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> fmi3Status {
        let f = "fmi3EnterInitializationMode";
        self.log.call(|| {
            format!("{f}(tolerance={tolerance:?}, startTime={start_time}, stopTime={stop_time:?})")
        });
        if let Err(r) = self.core.setup_experiment(tolerance, start_time, stop_time) {
            return self.failed(f, r);
        }
        self.enter_initialization(f)
    }

    // --- values ---------------------------------------------------------------------------

    /// The variables of `vrs`, checked to exist and to be of type `ty` (`time` is a Float64),
    /// and the total number of values they take; `n_values` must equal it.
    #[inline]
    fn resolve(
        &self,
        function: &str,
        ty: BaseType,
        vrs: &[u32],
        n_values: usize,
    ) -> Result<(), fmi3Status> {
        let mut total = 0usize;
        for &vr in vrs {
            match M::VR3_INDEX.target(vr) {
                Some(Target::Time) if ty == BaseType::Real => total += 1,
                Some(Target::Variable { var, .. }) if var.ty == ty => total += var.count() as usize,
                Some(Target::Time) => {
                    return Err(self.refuse(&format!(
                        "{function}: value reference {vr} is time, a Float64, not {}",
                        type_name(ty)
                    )));
                }
                Some(Target::Variable { var, .. }) => {
                    return Err(self.refuse(&format!(
                        "{function}: value reference {vr} is {} (a {}), not a {} variable",
                        var.name,
                        type_name(var.ty),
                        type_name(ty)
                    )));
                }
                None => return Err(self.unknown(function, vr)),
            }
        }
        if total != n_values {
            return Err(self.refuse(&format!(
                "{function}: nValues is {n_values}, but the {} value reference(s) {vrs:?} have \
                 {total} element(s) in all (the sum of their dimensions)",
                vrs.len()
            )));
        }
        Ok(())
    }

    /// In Instantiated a getter reads only variables with a start value (FMI 3.0 lists
    /// getting start values there): the value set since instantiation, else the declared
    /// start. The others (outputs, calculated parameters, `time`) have no value before
    /// initialization, and a getter naming one is refused with fmi3Error and a message
    /// naming it. In the other readable states every variable can be read.
    #[inline]
    fn check_readable(&self, function: &str, vrs: &[u32]) -> Result<(), fmi3Status> {
        if self.state() != State::Instantiated {
            return Ok(());
        }
        for &vr in vrs {
            match M::VR3_INDEX.target(vr) {
                Some(Target::Variable { var, .. }) if !matches!(var.start, Start::None) => {}
                Some(Target::Variable { var, .. }) => {
                    return Err(self.refuse(&format!(
                        "{function}: cannot get {} (vr {vr}) in state Instantiated: it has no \
                         start value, and its value is calculated from \
                         fmi3EnterInitializationMode on",
                        var.name
                    )));
                }
                Some(Target::Time) => {
                    return Err(self.refuse(&format!(
                        "{function}: cannot get time (vr {vr}) in state Instantiated: it has no \
                         value before fmi3EnterInitializationMode sets the start time"
                    )));
                }
                // Refused by `resolve` already.
                None => {}
            }
        }
        Ok(())
    }

    #[cold]
    fn unknown(&self, function: &str, vr: u32) -> fmi3Status {
        let n = M::INTERFACE.variables.len();
        self.refuse(&format!(
            "{function}: unknown value reference {vr} (this FMU's are 0 = time and 1..={n})"
        ))
    }

    /// Calls `each(element, position in values)` for every element of every variable of
    /// `vrs` (resolved already): `Some(per-type value reference)`, or `None` for `time`.
    #[inline]
    fn for_elements(vrs: &[u32], mut each: impl FnMut(Option<u32>, usize)) {
        let mut k = 0;
        for &vr in vrs {
            match M::VR3_INDEX.target(vr) {
                Some(Target::Time) => {
                    each(None, k);
                    k += 1;
                }
                Some(Target::Variable { var, first, .. }) => {
                    for e in 0..var.count() {
                        each(Some(first + e), k);
                        k += 1;
                    }
                }
                None => {}
            }
        }
    }

    #[inline]
    pub fn get_float64(&mut self, vrs: &[u32], values: &mut [f64]) -> fmi3Status {
        let f = "fmi3GetFloat64";
        if let Err(s) = self
            .resolve(f, BaseType::Real, vrs, values.len())
            .and_then(|()| self.check_readable(f, vrs))
        {
            return s;
        }
        let (model, time) = (&self.core.model, self.core.clock.time);
        let mut bad = None;
        Self::for_elements(vrs, |element, k| {
            values[k] = match element {
                None => time,
                Some(vr) => {
                    let x = model.get_real(vr);
                    if !x.is_finite() && bad.is_none() {
                        bad = Some((vr, x));
                    }
                    x
                }
            };
        });
        self.log.call(|| format!("{f}(vr={vrs:?}) -> {values:?}"));
        // Never a silent NaN: a model that computed a non-finite value is broken.
        if let Some((vr, x)) = bad {
            let name = crate::instance::real_name::<M>(vr);
            let why =
                format!("the model computed the non-finite value {x} for {name} at t = {time}");
            return self.failed(f, Refusal::Broken(why));
        }
        fmi3OK
    }

    #[inline]
    pub fn get_int32(&mut self, vrs: &[u32], values: &mut [i32]) -> fmi3Status {
        let f = "fmi3GetInt32";
        if let Err(s) = self
            .resolve(f, BaseType::Integer, vrs, values.len())
            .and_then(|()| self.check_readable(f, vrs))
        {
            return s;
        }
        let model = &self.core.model;
        Self::for_elements(vrs, |element, k| {
            if let Some(vr) = element {
                values[k] = model.get_integer(vr);
            }
        });
        self.log.call(|| format!("{f}(vr={vrs:?}) -> {values:?}"));
        fmi3OK
    }

    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [bool]) -> fmi3Status {
        let f = "fmi3GetBoolean";
        if let Err(s) = self
            .resolve(f, BaseType::Boolean, vrs, values.len())
            .and_then(|()| self.check_readable(f, vrs))
        {
            return s;
        }
        let model = &self.core.model;
        Self::for_elements(vrs, |element, k| {
            if let Some(vr) = element {
                values[k] = model.get_boolean(vr);
            }
        });
        self.log.call(|| format!("{f}(vr={vrs:?}) -> {values:?}"));
        fmi3OK
    }

    /// The strings stay valid until the next fmi3GetString on this instance.
    pub fn get_string(&mut self, vrs: &[u32], values: &mut [fmi3String]) -> fmi3Status {
        let f = "fmi3GetString";
        if let Err(s) = self
            .resolve(f, BaseType::String, vrs, values.len())
            .and_then(|()| self.check_readable(f, vrs))
        {
            return s;
        }
        self.give_strings(f, vrs, Self::elements(vrs), values)
    }

    /// Checks that every variable of `vrs` (resolved already) may be set now, and that
    /// `number(k)` (the k-th value as a number, for Float64 and Int32) is finite and within
    /// the variable's bounds.
    #[inline]
    fn check_settable(
        &self,
        function: &str,
        ty: BaseType,
        vrs: &[u32],
        number: impl Fn(usize) -> Option<f64>,
    ) -> Result<(), fmi3Status> {
        let state = self.state();
        let phase = state.phase();
        let mut k = 0usize;
        for &vr in vrs {
            let Some(Target::Variable { var, first, .. }) = M::VR3_INDEX.target(vr) else {
                return Err(self.refuse(&format!(
                    "{function}: cannot set time (vr {vr}): it is the independent variable"
                )));
            };
            // Every element of a variable has the settable mask of the variable.
            let settable = M::VR_INDEX.slot(ty, first).map_or(0, |s| s.settable);
            if phase.is_none_or(|p| settable & p.bit() == 0) {
                let why = may_set(var, phase, state.name())
                    .err()
                    .unwrap_or_else(|| "the value-reference index disagrees with the table".into());
                return Err(
                    self.refuse(&format!("{function}: cannot set {} (vr {vr}): {why}", var.name))
                );
            }
            for e in 0..var.count() {
                if let Some(x) = number(k)
                    && !(x.is_finite() && within_bounds(var, x))
                {
                    return Err(self.bad_number(function, var, e, vr, x));
                }
                k += 1;
            }
        }
        Ok(())
    }

    #[cold]
    fn bad_number(&self, function: &str, var: &Var, element: u32, vr: u32, x: f64) -> fmi3Status {
        let name = if var.len == 0 {
            var.name.to_string()
        } else {
            format!("{} element {} of {}", var.name, element + 1, var.len)
        };
        if !x.is_finite() {
            return self
                .refuse(&format!("{function}: value {x} for {name} (vr {vr}) is not finite"));
        }
        let why = check_bounds(var, x).err().unwrap_or_default();
        self.refuse(&format!("{function}: value {x} for {name} (vr {vr}) {why}"))
    }

    /// The per-type value references of the elements of `vrs` (resolved already), in
    /// order: the elements of every variable in turn.
    #[inline]
    fn elements(vrs: &[u32]) -> impl Iterator<Item = u32> + Clone + '_ {
        vrs.iter().flat_map(|&vr| match M::VR3_INDEX.target(vr) {
            Some(Target::Variable { first, var, .. }) => first..first + var.count(),
            Some(Target::Time) | None => 0..0,
        })
    }

    /// Stores the values (checked already) of the elements of `vrs` through the core's one
    /// setter path (a refused call is put back and changes nothing: `Core::store`).
    #[inline]
    fn store_values<T: Copy + Default>(
        &mut self,
        function: &str,
        ty: BaseType,
        vrs: &[u32],
        values: impl ExactSizeIterator<Item = T> + Clone,
        get: impl Fn(&M, u32) -> T,
        set: impl Fn(&mut M, u32, T) -> Result<(), crate::ModelError>,
    ) -> fmi3Status {
        let n = values.len();
        let elements = Self::elements(vrs).zip(values);
        match self.core.store(ty, n, elements, get, set) {
            Ok(()) => fmi3OK,
            Err(r) => self.failed(function, r),
        }
    }

    #[inline]
    pub fn set_float64(&mut self, vrs: &[u32], values: &[f64]) -> fmi3Status {
        let f = "fmi3SetFloat64";
        self.log.call(|| format!("{f}(vr={vrs:?}, value={values:?})"));
        if let Err(s) = self
            .resolve(f, BaseType::Real, vrs, values.len())
            .and_then(|()| self.check_settable(f, BaseType::Real, vrs, |k| Some(values[k])))
        {
            return s;
        }
        let (get, set) = (|m: &M, vr| m.get_real(vr), |m: &mut M, vr, x| m.set_real(vr, x));
        self.store_values(f, BaseType::Real, vrs, values.iter().copied(), get, set)
    }

    #[inline]
    pub fn set_int32(&mut self, vrs: &[u32], values: &[i32]) -> fmi3Status {
        let f = "fmi3SetInt32";
        self.log.call(|| format!("{f}(vr={vrs:?}, value={values:?})"));
        if let Err(s) = self.resolve(f, BaseType::Integer, vrs, values.len()).and_then(|()| {
            self.check_settable(f, BaseType::Integer, vrs, |k| Some(f64::from(values[k])))
        }) {
            return s;
        }
        let (get, set) = (|m: &M, vr| m.get_integer(vr), |m: &mut M, vr, x| m.set_integer(vr, x));
        self.store_values(f, BaseType::Integer, vrs, values.iter().copied(), get, set)
    }

    /// `values` are the master's bytes; each must be 0 (false) or 1 (true), the only values
    /// of a C `bool`.
    #[inline]
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[u8]) -> fmi3Status {
        let f = "fmi3SetBoolean";
        self.log.call(|| format!("{f}(vr={vrs:?}, value={values:?})"));
        if let Err(s) = self
            .resolve(f, BaseType::Boolean, vrs, values.len())
            .and_then(|()| self.check_settable(f, BaseType::Boolean, vrs, |_| None))
        {
            return s;
        }
        if let Some((k, b)) = values.iter().enumerate().find(|(_, b)| **b > 1) {
            return self.refuse(&format!(
                "{f}: value {k} is the byte {b}, not a C bool (0 = false or 1 = true)"
            ));
        }
        let bools = values.iter().map(|&b| b == 1);
        let (get, set) = (|m: &M, vr| m.get_boolean(vr), |m: &mut M, vr, b| m.set_boolean(vr, b));
        self.store_values(f, BaseType::Boolean, vrs, bools, get, set)
    }

    /// `values` are the master's strings, already checked to be non-null; `Err` marks a
    /// value that is not UTF-8.
    pub fn set_string(&mut self, vrs: &[u32], values: &[Result<&str, &CStr>]) -> fmi3Status {
        let f = "fmi3SetString";
        self.log.call(|| format!("{f}(vr={vrs:?}, value={values:?})"));
        if let Err(s) = self
            .resolve(f, BaseType::String, vrs, values.len())
            .and_then(|()| self.check_settable(f, BaseType::String, vrs, |_| None))
        {
            return s;
        }
        if let Some((k, Err(raw))) = values.iter().enumerate().find(|(_, v)| v.is_err()) {
            return self.refuse(&format!("{f}: value {k} ({raw:?}) is not UTF-8"));
        }
        let elements: Vec<u32> = Self::elements(vrs).collect();
        self.store_strings(f, &elements, |k| match values[k] {
            Ok(text) => text,
            Err(_) => unreachable!("checked above"),
        })
    }

    // --- stepping -------------------------------------------------------------------------

    /// The out-arguments of an fmi3DoStep that did not step (refused before the model was
    /// asked): the instance time, and `terminateSimulation` if an earlier step ended it.
    #[inline]
    pub fn unstepped(&self) -> StepOutcome {
        StepOutcome {
            event_handling_needed: false,
            terminate_simulation: self.core.clock.terminal,
            early_return: false,
            last_successful_time: self.core.clock.time,
        }
    }

    #[inline]
    pub fn do_step(
        &mut self,
        t: f64,
        h: f64,
        no_set_prior: bool,
        out: &mut StepOutcome,
    ) -> fmi3Status {
        let f = "fmi3DoStep";
        self.log.call(|| {
            format!(
                "{f}(currentCommunicationPoint={t}, communicationStepSize={h}, \
                 noSetFMUStatePriorToCurrentPoint={no_set_prior})"
            )
        });
        *out = self.unstepped();
        if self.core.clock.terminal {
            return self.refuse(&format!(
                "{f}: an earlier step ended with terminateSimulation = true (no step can repair \
                 it): call fmi3Terminate, or restore an FMU state, or fmi3Reset"
            ));
        }
        let end = match self.core.check_step(t, h) {
            Ok(end) => end,
            Err(r) => return self.failed(f, r),
        };
        match self.core.step(t, h, &mut self.log) {
            Ok(()) => {
                out.last_successful_time = self.core.clock.time;
                fmi3OK
            }
            Err(Refusal::Discard(m)) => {
                self.log.discard(&format!(
                    "{f}: step from {} to {} refused: {m} (a smaller step may succeed; \
                     lastSuccessfulTime = {})",
                    num(t),
                    num(end),
                    num(t)
                ));
                fmi3Discard
            }
            Err(Refusal::Terminal(m)) => {
                out.terminate_simulation = true;
                self.log.discard(&format!(
                    "{f}: step from {} to {} refused: {m} (no smaller step can repair this: \
                     terminateSimulation = true, call fmi3Terminate)",
                    num(t),
                    num(end)
                ));
                fmi3Discard
            }
            Err(r) => self.failed(f, r),
        }
    }
}
