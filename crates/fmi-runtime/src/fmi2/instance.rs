//! What an FMI 2.0 instance does beyond the shared [`crate::fmi::Instance`]: fmi2Instantiate,
//! fmi2SetupExperiment, the getters and setters over FMI 2.0's per-type value references,
//! fmi2DoStep and its status (the state StepFailed, the last step's status), and the
//! fmi2Get*Status functions.
//!
//! [`crate::fmi2::abi`] turns raw C arguments into slices and references, checks the state
//! machine and catches panics; the methods here do the rest: argument checks, the
//! variable access rules (`crate::access`, through the index's settable masks), and
//! the FMI 2.0 side of what the version-neutral core (`crate::instance::Core`: time
//! rule, FMU states, restore path) decides: the fmi2Status, the log message, the state.

// The fmi2 enumerators keep their C names, also in patterns.
#![allow(non_upper_case_globals)]

use std::ffi::CStr;

use crate::access::{check_bounds, may_set, within_bounds};
use crate::fmi::Token;
use crate::index::Indexed;
use crate::instance::Refusal;
use crate::version::Version;
use model_description::{BaseType, Var};

use crate::fmi2::ffi::*;
use crate::fmi2::log::LogSink;
use crate::fmi2::state::{Fmi2, Fmi2Machine, State};
use crate::{InterfaceType, ModelError};

use crate::text::num;

/// Whether an fmi2Boolean is one: `Err` completes "value <v> for <name> …".
pub fn boolean(value: fmi2Boolean) -> Result<bool, &'static str> {
    match value {
        fmi2False => Ok(false),
        fmi2True => Ok(true),
        _ => Err(Fmi2::NOT_A_BOOLEAN),
    }
}

/// What `fmi2Component` points to (behind its in-call flag).
pub type Instance<M> = crate::fmi::Instance<M, Fmi2>;

/// Values of one base type as the getters and setters see them.
pub trait Scalar: Copy + Default + std::fmt::Debug {
    const TYPE: BaseType;
}
impl Scalar for f64 {
    const TYPE: BaseType = BaseType::Real;
}
impl Scalar for fmi2Integer {
    const TYPE: BaseType = BaseType::Integer;
}

impl<M: Indexed> Instance<M> {
    /// fmi2Instantiate after the C arguments were read. Logs its failure through `log`.
    pub fn create(
        log: LogSink,
        name: String,
        fmu_type: fmi2Type,
        guid: Option<&str>,
        resource_location: Option<&str>,
    ) -> Option<Instance<M>> {
        log.call(|| {
            format!(
                "fmi2Instantiate(instanceName={name:?}, fmuType={fmu_type}, fmuGUID={guid:?}, \
                 fmuResourceLocation={resource_location:?})"
            )
        });
        let interface = match fmu_type {
            fmi2CoSimulation => InterfaceType::CoSimulation,
            fmi2ModelExchange => InterfaceType::ModelExchange,
            _ => {
                log.error(&format!(
                    "fmi2Instantiate: fmuType {fmu_type} is not an fmi2Type (fmi2ModelExchange = \
                     0, fmi2CoSimulation = 1)"
                ));
                return None;
            }
        };
        let token = Token {
            argument: "fmuGUID",
            noun: "GUID",
            hint: "",
            given: guid,
            expected: crate::guid_of::<M>(),
        };
        Instance::instantiate("fmi2Instantiate", interface, log, token, name, |log| {
            match resource_location {
                None | Some("") => None,
                Some(location) => match crate::resource::parse_resource_location(location) {
                    Ok(path) => Some(path),
                    Err(e) => {
                        let why =
                            format!("fmi2Instantiate: {e}; the model gets no resource folder");
                        crate::Log::warning(log, &why);
                        None
                    }
                },
            }
        })
    }

    /// A model call failed outside fmi2DoStep (see [`crate::fmi::Instance::failed`]).
    fn model_failed(&mut self, function: &str, e: ModelError) -> fmi2Status {
        self.failed(function, e.into())
    }

    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> fmi2Status {
        self.log.call(|| {
            format!(
                "fmi2SetupExperiment(tolerance={tolerance:?}, startTime={start_time}, \
                 stopTime={stop_time:?})"
            )
        });
        match self.core.setup_experiment(tolerance, start_time, stop_time) {
            Ok(()) => fmi2OK,
            Err(r) => self.failed("fmi2SetupExperiment", r),
        }
    }

    pub fn enter_initialization_mode(&mut self) -> fmi2Status {
        self.log.call(|| "fmi2EnterInitializationMode()".into());
        self.enter_initialization("fmi2EnterInitializationMode")
    }

    /// Finds the variable of a value reference or explains why there is none (constant time,
    /// [`crate::index`]).
    fn lookup(
        &self,
        function: &str,
        ty: BaseType,
        vr: u32,
    ) -> Result<(&'static Var, u32), fmi2Status> {
        M::VR_INDEX.lookup(ty, vr).ok_or_else(|| self.unknown(function, ty, vr))
    }

    #[cold]
    fn unknown(&self, function: &str, ty: BaseType, vr: u32) -> fmi2Status {
        self.refuse(&format!(
            "{function}: unknown value reference {vr} (no {ty:?} variable has it)"
        ))
    }

    /// The FMI name of a Real value reference (for messages).
    fn real_name(vr: u32) -> String {
        crate::instance::real_name::<M>(vr)
    }

    /// Checks that every value reference exists (for getters): every value reference below
    /// the type's count is one, so this is one comparison per element.
    #[inline]
    fn check_all(&self, function: &str, ty: BaseType, vrs: &[u32]) -> Result<(), fmi2Status> {
        let n = M::VR_INDEX.of(ty).len();
        match vrs.iter().find(|&&vr| vr as usize >= n) {
            None => Ok(()),
            Some(&vr) => Err(self.unknown(function, ty, vr)),
        }
    }

    /// Checks that `vr` exists and may be set now; returns the variable and element index.
    #[inline]
    fn check_settable(
        &self,
        function: &str,
        ty: BaseType,
        vr: u32,
    ) -> Result<(&'static Var, u32), fmi2Status> {
        match M::VR_INDEX.slot(ty, vr) {
            Some(slot) if slot.settable & self.state().phase_bit() != 0 => {
                Ok((&M::INTERFACE.variables[slot.var as usize], u32::from(slot.element)))
            }
            _ => Err(self.not_settable(function, ty, vr)),
        }
    }

    /// Why `vr` cannot be set now, logged (the slow path of [`Self::check_settable`]).
    #[cold]
    fn not_settable(&self, function: &str, ty: BaseType, vr: u32) -> fmi2Status {
        let (var, element) = match self.lookup(function, ty, vr) {
            Ok(found) => found,
            Err(s) => return s,
        };
        let state = self.state();
        let why = may_set(var, state.phase(), state.name())
            .err()
            .unwrap_or_else(|| "the value-reference index disagrees with the table".into());
        self.refuse(&format!(
            "{function}: cannot set {} (vr {vr}): {why}",
            var.element_name(element)
        ))
    }

    /// Why a number is refused for a settable variable, logged: not finite, or outside
    /// [min, max].
    #[cold]
    fn bad_number(&self, function: &str, var: &Var, element: u32, vr: u32, x: f64) -> fmi2Status {
        let name = var.element_name(element);
        if !x.is_finite() {
            return self
                .refuse(&format!("{function}: value {x} for {name} (vr {vr}) is not finite"));
        }
        let why = check_bounds(var, x).err().unwrap_or_default();
        self.refuse(&format!("{function}: value {} for {name} (vr {vr}) {why}", num(x)))
    }

    #[inline]
    pub fn get_real(&mut self, vrs: &[u32], values: &mut [f64]) -> fmi2Status {
        if let Err(s) = self.check_all("fmi2GetReal", BaseType::Real, vrs) {
            return s;
        }
        for (v, &vr) in values.iter_mut().zip(vrs) {
            *v = self.core.model.get_real(vr);
        }
        self.log.call(|| format!("fmi2GetReal(vr={vrs:?}) -> {values:?}"));
        // Never a silent NaN: a model that computed a non-finite value is broken, whatever
        // the cause (e.g. an extreme but finite parameter that overflowed a derived value).
        if let Some((&vr, &x)) = vrs.iter().zip(values.iter()).find(|(_, x)| !x.is_finite()) {
            let name = Self::real_name(vr);
            let why = format!(
                "the model computed the non-finite value {x} for {name} (vr {vr}) at t = {}",
                self.core.clock.time
            );
            return self.model_failed("fmi2GetReal", ModelError::Error(why));
        }
        fmi2OK
    }

    #[inline]
    pub fn get_integer(&mut self, vrs: &[u32], values: &mut [fmi2Integer]) -> fmi2Status {
        if let Err(s) = self.check_all("fmi2GetInteger", BaseType::Integer, vrs) {
            return s;
        }
        for (v, &vr) in values.iter_mut().zip(vrs) {
            *v = self.core.model.get_integer(vr);
        }
        self.log.call(|| format!("fmi2GetInteger(vr={vrs:?}) -> {values:?}"));
        fmi2OK
    }

    #[inline]
    pub fn get_boolean(&mut self, vrs: &[u32], values: &mut [fmi2Boolean]) -> fmi2Status {
        if let Err(s) = self.check_all("fmi2GetBoolean", BaseType::Boolean, vrs) {
            return s;
        }
        for (v, &vr) in values.iter_mut().zip(vrs) {
            *v = if self.core.model.get_boolean(vr) { fmi2True } else { fmi2False };
        }
        self.log.call(|| format!("fmi2GetBoolean(vr={vrs:?}) -> {values:?}"));
        fmi2OK
    }

    /// Fills `values` with pointers into this instance's string buffer, valid until the
    /// next fmi2GetString (or fmi2Reset, or fmi2FreeInstance).
    pub fn get_string(&mut self, vrs: &[u32], values: &mut [fmi2String]) -> fmi2Status {
        if let Err(s) = self.check_all("fmi2GetString", BaseType::String, vrs) {
            return s;
        }
        self.give_strings("fmi2GetString", vrs, vrs.iter().copied(), values)
    }

    /// The shared part of fmi2SetReal and fmi2SetInteger: every check first, then the model.
    #[inline]
    fn set_numbers<T: Scalar>(
        &mut self,
        function: &str,
        vrs: &[u32],
        values: &[T],
        to_f64: impl Fn(T) -> f64,
        get: impl Fn(&M, u32) -> T,
        store: impl Fn(&mut M, u32, T) -> Result<(), ModelError>,
    ) -> fmi2Status {
        self.log.call(|| format!("{function}(vr={vrs:?}, value={values:?})"));
        // Names are only formatted on failure: setting values allocates nothing.
        // Most calls need only the index's plain bits; the full checks decide the others.
        let numbers = values.iter().map(|&v| to_f64(v));
        if !M::VR_INDEX.plain(T::TYPE, self.state().phase_bit(), vrs, numbers) {
            for (&vr, &value) in vrs.iter().zip(values) {
                let (var, element) = match self.check_settable(function, T::TYPE, vr) {
                    Ok(found) => found,
                    Err(s) => return s,
                };
                let x = to_f64(value);
                if !(x.is_finite() && within_bounds(var, x)) {
                    return self.bad_number(function, var, element, vr, x);
                }
            }
        }
        let elements = vrs.iter().copied().zip(values.iter().copied());
        let stored = self.core.store(T::TYPE, vrs.len(), elements, get, store);
        self.stored(function, stored)
    }

    /// The status of a setter call after [`Core::store`]: a refusal of the model changed
    /// nothing (fmi2Error, state unchanged), unless putting the old values back failed too
    /// (fmi2Error, state Error).
    #[inline]
    fn stored(&mut self, function: &str, stored: Result<(), Refusal>) -> fmi2Status {
        match stored {
            Ok(()) => fmi2OK,
            Err(r) => self.failed(function, r),
        }
    }

    #[inline]
    pub fn set_real(&mut self, vrs: &[u32], values: &[f64]) -> fmi2Status {
        self.set_numbers(
            "fmi2SetReal",
            vrs,
            values,
            |x| x,
            |m, vr| m.get_real(vr),
            |m, vr, x| m.set_real(vr, x),
        )
    }

    #[inline]
    pub fn set_integer(&mut self, vrs: &[u32], values: &[fmi2Integer]) -> fmi2Status {
        self.set_numbers(
            "fmi2SetInteger",
            vrs,
            values,
            f64::from,
            |m, vr| m.get_integer(vr),
            |m, vr, x| m.set_integer(vr, x),
        )
    }

    #[inline]
    pub fn set_boolean(&mut self, vrs: &[u32], values: &[fmi2Boolean]) -> fmi2Status {
        self.log.call(|| format!("fmi2SetBoolean(vr={vrs:?}, value={values:?})"));
        for (&vr, &value) in vrs.iter().zip(values) {
            let (var, element) = match self.check_settable("fmi2SetBoolean", BaseType::Boolean, vr)
            {
                Ok(found) => found,
                Err(s) => return s,
            };
            if let Err(why) = boolean(value) {
                return self.refuse(&format!(
                    "fmi2SetBoolean: value {value} for {} (vr {vr}) {why}",
                    var.element_name(element)
                ));
            }
        }
        let elements = vrs.iter().copied().zip(values.iter().map(|&b| b == fmi2True));
        let stored = self.core.store(
            BaseType::Boolean,
            vrs.len(),
            elements,
            |m, vr| m.get_boolean(vr),
            |m, vr, b| m.set_boolean(vr, b),
        );
        self.stored("fmi2SetBoolean", stored)
    }

    /// `values` are the master's strings, already checked to be non-null; `Err` marks a
    /// value that is not UTF-8.
    pub fn set_string(&mut self, vrs: &[u32], values: &[Result<&str, &CStr>]) -> fmi2Status {
        self.log.call(|| format!("fmi2SetString(vr={vrs:?}, value={values:?})"));
        for (&vr, value) in vrs.iter().zip(values) {
            let (var, element) = match self.check_settable("fmi2SetString", BaseType::String, vr) {
                Ok(found) => found,
                Err(s) => return s,
            };
            if let Err(raw) = value {
                return self.refuse(&format!(
                    "fmi2SetString: value {raw:?} for {} (vr {vr}) is not UTF-8",
                    var.element_name(element)
                ));
            }
        }
        self.store_strings("fmi2SetString", vrs, |k| match values[k] {
            Ok(text) => text,
            Err(_) => unreachable!("checked above"),
        })
    }

    #[inline]
    pub fn do_step(&mut self, t: f64, h: f64, no_set_prior: bool) -> fmi2Status {
        self.log.call(|| {
            format!(
                "fmi2DoStep(currentCommunicationPoint={t}, communicationStepSize={h}, \
                 noSetFMUStatePriorToCurrentPoint={no_set_prior})"
            )
        });
        let end = match self.core.check_step(t, h) {
            Ok(end) => end,
            Err(r) => return self.failed("fmi2DoStep", r),
        };
        match self.core.step(t, h, &mut self.log) {
            Ok(()) => {
                self.core.machine.last_step = fmi2OK;
                fmi2OK
            }
            Err(Refusal::Discard(m)) => {
                self.core.machine =
                    Fmi2Machine { state: State::StepFailed, last_step: fmi2Discard };
                self.log.discard(&format!(
                    "fmi2DoStep: step from {} to {} refused: {m} (a smaller step may succeed)",
                    num(t),
                    num(end)
                ));
                fmi2Discard
            }
            Err(Refusal::Terminal(m)) => {
                self.core.machine =
                    Fmi2Machine { state: State::StepFailed, last_step: fmi2Discard };
                self.log.discard(&format!(
                    "fmi2DoStep: step from {} to {} refused: {m} (no smaller step can repair \
                     this: fmi2Terminated is now true, call fmi2Terminate)",
                    num(t),
                    num(end)
                ));
                fmi2Discard
            }
            Err(r) => self.failed("fmi2DoStep", r),
        }
    }

    pub fn get_status(&self, kind: fmi2StatusKind, value: &mut fmi2Status) -> fmi2Status {
        self.log.call(|| format!("fmi2GetStatus(s={kind})"));
        match kind {
            fmi2DoStepStatus => {
                *value = self.core.machine.last_step;
                fmi2OK
            }
            fmi2PendingStatus => self.nothing_pending("fmi2GetStatus"),
            _ => self.status_not_available("fmi2GetStatus", kind),
        }
    }

    pub fn get_real_status(&self, kind: fmi2StatusKind, value: &mut f64) -> fmi2Status {
        self.log.call(|| format!("fmi2GetRealStatus(s={kind})"));
        match kind {
            fmi2LastSuccessfulTime => {
                *value = self.core.clock.time;
                fmi2OK
            }
            _ => self.status_not_available("fmi2GetRealStatus", kind),
        }
    }

    pub fn get_integer_status(&self, kind: fmi2StatusKind) -> fmi2Status {
        self.log.call(|| format!("fmi2GetIntegerStatus(s={kind})"));
        self.status_not_available("fmi2GetIntegerStatus", kind)
    }

    pub fn get_boolean_status(&self, kind: fmi2StatusKind, value: &mut fmi2Boolean) -> fmi2Status {
        self.log.call(|| format!("fmi2GetBooleanStatus(s={kind})"));
        match kind {
            fmi2Terminated => {
                let terminated = self.state() == State::Terminated || self.core.clock.terminal;
                *value = if terminated { fmi2True } else { fmi2False };
                fmi2OK
            }
            _ => self.status_not_available("fmi2GetBooleanStatus", kind),
        }
    }

    pub fn get_string_status(&self, kind: fmi2StatusKind) -> fmi2Status {
        self.log.call(|| format!("fmi2GetStringStatus(s={kind})"));
        match kind {
            fmi2PendingStatus => self.nothing_pending("fmi2GetStringStatus"),
            _ => self.status_not_available("fmi2GetStringStatus", kind),
        }
    }

    /// FMI 2.0 §4.2.3: fmi2PendingStatus is only defined while an fmi2DoStep is pending, and
    /// a status that is not available gives fmi2Discard; fmi2GetStatus and
    /// fmi2GetStringStatus answer it alike.
    fn nothing_pending(&self, function: &str) -> fmi2Status {
        self.log.discard(&format!(
            "{function}: fmi2PendingStatus is only defined while an fmi2DoStep is pending, and \
             this slave never returns fmi2Pending"
        ));
        fmi2Discard
    }

    /// FMI 2.0 §4.2.3: a status kind a function does not provide gives fmi2Discard.
    fn status_not_available(&self, function: &str, kind: fmi2StatusKind) -> fmi2Status {
        let name = match kind {
            fmi2DoStepStatus => "fmi2DoStepStatus",
            fmi2PendingStatus => "fmi2PendingStatus",
            fmi2LastSuccessfulTime => "fmi2LastSuccessfulTime",
            fmi2Terminated => "fmi2Terminated",
            _ => return self.refuse(&format!("{function}: {kind} is not an fmi2StatusKind")),
        };
        self.log
            .discard(&format!("{function}: status kind {name} is not provided by this function"));
        fmi2Discard
    }
}
