//! The version-neutral core of one FMU instance: the model, the time keeping, the FMU states
//! the instance owns, and the one restore path. Its methods return `Result<_, Refusal>`;
//! the one instance type over both versions, [`crate::fmi::Instance`], maps a [`Refusal`]
//! onto the version's status (fmi2Status, fmi3Status, through [`crate::version::Version`]),
//! logs the message with the calling function's name in front, and moves the version's state
//! machine.
//!
//! Time keeping follows the rule of [`crate::time`]: the model is stepped from the master's
//! `currentCommunicationPoint`, and after success the instance time becomes
//! `currentCommunicationPoint + communicationStepSize`.
//!
//! # The restore path
//!
//! Every state that is about to become the instance's state from outside the model's own
//! stepping passes [`Core::check_state`], whichever function brings it (fmi2SetFMUstate and
//! fmi2DeSerializeFMUstate in FMI 2.0; their fmi3 counterparts): the runtime's own fields by
//! the rules of the experiment set-up (finite times, stopTime not before startTime nor before
//! the instance time, a positive tolerance), every variable of the table by the rules of the
//! setters (every Real finite; every variable a master may set within its `min`/`max`), then
//! [`Model::validate_state`] (the model's domains and derived quantities). A refused state
//! leaves the instance as it was. A deserialized state is checked when it is made, so a
//! refused blob never becomes an FMU state, and again when it is set.
//!
//! The checksum of a blob is not a defence against forged content (see [`crate::blob`]):
//! these checks are. A keyed checksum would add nothing they do not: its key would sit in
//! the binary every user has, and a key per process would make blobs unreadable in another
//! process, which is what serialization is for.
//!
//! # Setters
//!
//! [`Core::store`] stores a call's values one by one and lets the model update what depends
//! on them; when the model refuses one, every value stored by that call is put back first,
//! so a refused call changes nothing and the instance stays usable. Both versions set every
//! Real, Integer and Boolean through it. The previous values are read only when the model
//! may refuse the call ([`Model::may_refuse`]): the plant's inputs, which it cannot refuse,
//! are stored without reading anything back.

use std::ffi::c_void;
use std::mem::MaybeUninit;

use model_description::{BaseType, DefaultExperiment};

use crate::access::{check_bounds, within_bounds};
use crate::blob::{self, BlobError, Header, Machine};
use crate::index::Indexed;
use crate::text::num;
use crate::time::{self, point_tolerance};
use crate::{Experiment, InterfaceType, Log, Model, ModelError};

/// Why a call was refused, in terms both FMI versions map onto their status (fmi2Status,
/// fmi3Status; the version's instance does the mapping).
///
/// Not the model's [`ModelError`]: this adds what only the runtime can say, that a call
/// was refused and nothing changed (`Error`), beside the model's failures (`Broken`); see
/// [`ModelError`] for why the two are kept apart.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum Refusal {
    /// The call was refused and nothing changed: the instance is usable as it was
    /// (fmi2Error / fmi3Error, state unchanged).
    #[error("{0}")]
    Error(String),
    /// The step was refused, the state is the last good one, and a smaller step may succeed
    /// (fmi2Discard / fmi3Discard).
    #[error("{0}")]
    Discard(String),
    /// The step was refused, the state is the last good one, and no smaller step can repair
    /// it (fmi2Discard with fmi2Terminated = true / fmi3Discard with
    /// terminateSimulation = true).
    #[error("{0}")]
    Terminal(String),
    /// The model failed: the instance is unusable until a reset or a restored FMU state
    /// (FMI 2.0: fmi2Error and state Error; FMI 3.0: fmi3Error). Nothing is shared between
    /// instances, so no failure ever reaches the others (the standards' Fatal).
    #[error("{0}")]
    Broken(String),
}

impl From<ModelError> for Refusal {
    /// What a model said: `Error` leaves the instance unusable.
    fn from(e: ModelError) -> Refusal {
        match e {
            ModelError::Discard(m) => Refusal::Discard(m),
            ModelError::Terminal(m) => Refusal::Terminal(m),
            ModelError::Error(m) => Refusal::Broken(m),
        }
    }
}

/// The runtime's own time keeping, saved with every FMU state.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Clock {
    /// The instance time: the start time, then the end of the last successful step.
    pub time: f64,
    pub experiment: Experiment,
    /// The last step was refused with [`ModelError::Terminal`]: no smaller step can repair
    /// it.
    pub terminal: bool,
}

impl Clock {
    /// A freshly instantiated (or reset) instance; the experiment is the model's default one
    /// until the master sets one up.
    pub fn new(default_experiment: &DefaultExperiment) -> Clock {
        let experiment = Experiment {
            start_time: default_experiment.start_time,
            stop_time: None,
            tolerance: None,
        };
        Clock { time: experiment.start_time, experiment, terminal: false }
    }
}

/// An FMU state as the master holds it: an opaque pointer, which the core only compares
/// with the states it owns before it uses it.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Handle(*mut c_void);

impl Handle {
    /// The handle of the master's pointer (NULL included).
    pub const fn from_raw(p: *mut c_void) -> Handle {
        Handle(p)
    }
    pub const fn as_raw(self) -> *mut c_void {
        self.0
    }
    pub fn is_null(self) -> bool {
        self.0.is_null()
    }
}

/// An FMU state: a clone of the model plus the runtime's own state. The master holds it as
/// an opaque pointer; the [`Core`] keeps a list of the ones it owns.
pub struct Saved<M, S> {
    pub model: M,
    pub clock: Clock,
    pub machine: S,
}

/// The version-neutral part of an instance. `S` is the version's state machine (what an FMU
/// state saves of it, [`Machine`]).
pub struct Core<M: Model, S> {
    pub model: M,
    pub clock: Clock,
    pub machine: S,
    /// The model's GUID (FMI 2.0) / instantiation token (FMI 3.0), as written into blobs.
    pub guid: String,
    /// What the instance was instantiated as: an FMU state whose state-machine state
    /// belongs to the other interface type only is refused ([`Machine::interface`]).
    pub interface: InterfaceType,
    /// FMU states this instance has handed out and not yet freed (freed with the instance).
    states: Vec<*mut Saved<M, S>>,
}

impl<M: Model, S> Drop for Core<M, S> {
    fn drop(&mut self) {
        for state in self.states.drain(..) {
            // SAFETY: every pointer in `states` came from `Box::into_raw` in `adopt` and is
            // removed from the list when freed, so it is live and owned here.
            drop(unsafe { Box::from_raw(state) });
        }
    }
}

impl<M: Indexed, S: Machine> Core<M, S> {
    pub fn new(model: M, machine: S) -> Core<M, S> {
        Core {
            model,
            clock: Clock::new(&M::INTERFACE.default_experiment),
            machine,
            guid: crate::guid_of::<M>(),
            interface: InterfaceType::CoSimulation,
            states: Vec::new(),
        }
    }

    /// A reset: the new model, the default experiment, the given state machine. Owned FMU
    /// states are kept.
    pub fn reset(&mut self, model: M, machine: S) {
        self.model = model;
        self.clock = Clock::new(&M::INTERFACE.default_experiment);
        self.machine = machine;
    }

    /// The experiment (fmi2SetupExperiment; the arguments of fmi3EnterInitializationMode).
    pub fn setup_experiment(
        &mut self,
        tolerance: Option<f64>,
        start_time: f64,
        stop_time: Option<f64>,
    ) -> Result<(), Refusal> {
        let experiment = Experiment { start_time, stop_time, tolerance };
        check_experiment(&experiment).map_err(Refusal::Error)?;
        M::check_experiment(&experiment).map_err(Refusal::Error)?;
        self.clock.experiment = experiment;
        self.clock.time = start_time;
        Ok(())
    }

    /// Entering initialization: the model sees the experiment; the time is the start time.
    pub fn enter_initialization(&mut self, log: &mut dyn Log) -> Result<(), Refusal> {
        let experiment = self.clock.experiment;
        self.model.enter_initialization(&experiment, log)?;
        self.clock.time = experiment.start_time;
        Ok(())
    }

    /// Leaving initialization: the model computes its initial outputs.
    pub fn exit_initialization(&mut self, log: &mut dyn Log) -> Result<(), Refusal> {
        Ok(self.model.exit_initialization(log)?)
    }

    /// Whether a step from `t` by `h` may be taken now (the rule of [`crate::time`]); the
    /// end of the step if so.
    #[inline]
    pub fn check_step(&self, t: f64, h: f64) -> Result<f64, Refusal> {
        time::check_step(self.clock.time, self.clock.experiment.stop_time, t, h)
            .map_err(|e| Refusal::Error(e.to_string()))
    }

    /// A step from `t` by `h` (accepted by [`Core::check_step`]). A refusal of the model is
    /// returned with the model's message: `Discard` and `Terminal` leave the time at `t`
    /// (`Terminal` also sets [`Clock::terminal`]), `Broken` leaves the instance unusable.
    pub fn step(&mut self, t: f64, h: f64, log: &mut dyn Log) -> Result<(), Refusal> {
        match self.model.do_step(t, h, log) {
            Ok(()) => {
                self.clock.time = t + h;
                Ok(())
            }
            Err(ModelError::Terminal(m)) => {
                self.clock.terminal = true;
                Err(Refusal::Terminal(m))
            }
            Err(e) => Err(e.into()),
        }
    }

    // --- FMU states ---------------------------------------------------------------------

    /// The owned FMU state behind `handle`, if it is one.
    fn find(&self, handle: Handle) -> Option<*mut Saved<M, S>> {
        let p = handle.0.cast::<Saved<M, S>>();
        self.states.contains(&p).then_some(p)
    }

    /// Whether `handle` is an FMU state of this instance that has not been freed.
    pub fn owns(&self, handle: Handle) -> bool {
        self.find(handle).is_some()
    }

    /// Hands a new FMU state to the master; this instance keeps track of it.
    pub fn adopt(&mut self, state: Saved<M, S>) -> Handle {
        let ptr = Box::into_raw(Box::new(state));
        self.states.push(ptr);
        Handle(ptr.cast())
    }

    /// The current state as a new [`Saved`].
    pub fn snapshot(&self) -> Saved<M, S> {
        Saved { model: self.model.clone(), clock: self.clock, machine: self.machine }
    }

    /// An owned FMU state, or `None` if `handle` is not one.
    pub fn saved(&self, handle: Handle) -> Option<&Saved<M, S>> {
        // SAFETY: an owned pointer is a live Box of this instance (see `adopt`), a separate
        // allocation from `self`; the master does not use it while it is passed to us.
        self.find(handle).map(|p| unsafe { &*p })
    }

    /// An owned FMU state, mutably, or `None` if `handle` is not one.
    pub fn saved_mut(&mut self, handle: Handle) -> Option<&mut Saved<M, S>> {
        // SAFETY: as in `saved`; `&mut self` makes the access exclusive.
        self.find(handle).map(|p| unsafe { &mut *p })
    }

    /// Stores the current state into an owned FMU state (which the standards let the FMU
    /// overwrite); `false` if `handle` is not owned.
    pub fn save_into(&mut self, handle: Handle) -> bool {
        let Some(p) = self.find(handle) else { return false };
        // SAFETY: owned, hence a live Box separate from `self` (see `adopt`), not in use by
        // the master during the call.
        let target = unsafe { &mut *p };
        target.model.clone_from(&self.model);
        target.clock = self.clock;
        target.machine = self.machine;
        true
    }

    /// Frees an owned FMU state; `false` if `handle` is not owned.
    pub fn free(&mut self, handle: Handle) -> bool {
        let p = handle.0.cast::<Saved<M, S>>();
        let Some(i) = self.states.iter().position(|&q| q == p) else {
            return false;
        };
        self.states.swap_remove(i);
        // SAFETY: it was in `states` (a live Box from `Box::into_raw`), and it has just been
        // removed from the list, so it is freed exactly once.
        drop(unsafe { Box::from_raw(p) });
        true
    }

    /// Restores an owned FMU state after [`Core::check_state`]; `Ok(false)` if `handle` is
    /// not owned. A refused state leaves the instance as it was.
    pub fn restore(&mut self, handle: Handle) -> Result<bool, Refusal> {
        let Some(p) = self.find(handle) else { return Ok(false) };
        // SAFETY: owned (see `saved`); only read here.
        let saved = unsafe { &*p };
        self.check_interface(&saved.machine)
            .and_then(|()| Self::check_state(&saved.model, &saved.clock))
            .map_err(|why| Refusal::Error(format!("the FMU state cannot be restored: {why}")))?;
        self.model.clone_from(&saved.model);
        self.clock = saved.clock;
        self.machine = saved.machine;
        Ok(true)
    }

    /// The serialized bytes of an owned FMU state; `None` if `handle` is not owned.
    pub fn serialize(&self, handle: Handle) -> Option<Vec<u8>> {
        let saved = self.saved(handle)?;
        let mut model_bytes = Vec::new();
        saved.model.serialize(&mut model_bytes);
        let header = Header {
            machine: saved.machine,
            time: saved.clock.time,
            experiment: saved.clock.experiment,
            terminal: saved.clock.terminal,
        };
        Some(blob::encode(M::INTERFACE.model_identifier, &self.guid, &header, &model_bytes))
    }

    /// Makes an FMU state of serialized bytes (not yet owned: see [`Core::adopt`]).
    pub fn deserialize(&self, bytes: &[u8]) -> Result<Saved<M, S>, BlobError> {
        let (header, model_bytes) =
            blob::decode::<S>(M::INTERFACE.model_identifier, &self.guid, bytes)?;
        let model = M::deserialize(model_bytes)
            .map_err(|e| BlobError::BadPayload(format!("the model refused its bytes: {e}")))?;
        let clock =
            Clock { time: header.time, experiment: header.experiment, terminal: header.terminal };
        self.check_interface(&header.machine).map_err(BlobError::BadPayload)?;
        Self::check_state(&model, &clock).map_err(BlobError::BadPayload)?;
        Ok(Saved { model, clock, machine: header.machine })
    }

    /// Whether a state machine may become this instance's: not one whose state belongs to
    /// the other interface type only.
    fn check_interface(&self, machine: &S) -> Result<(), String> {
        match machine.interface() {
            Some(other) if other != self.interface => Err(format!(
                "it was saved by a {other:?} instance, in a state this {:?} instance has not",
                self.interface
            )),
            _ => Ok(()),
        }
    }

    /// The restore path's checks (see the module documentation): whether a model and clock
    /// may become the instance's state. The text says what is wrong, naming the variable.
    pub fn check_state(model: &M, clock: &Clock) -> Result<(), String> {
        let e = &clock.experiment;
        check_experiment(e)?;
        let t = clock.time;
        if !t.is_finite() {
            return Err(format!("the instance time {t} is not finite"));
        }
        if t < e.start_time - point_tolerance(e.start_time) {
            return Err(format!(
                "the instance time {} is before startTime {}",
                num(t),
                num(e.start_time)
            ));
        }
        if let Some(stop) = e.stop_time
            && t > stop + point_tolerance(stop)
        {
            return Err(format!("stopTime {} is before the instance time {}", num(stop), num(t)));
        }
        let index = M::VR_INDEX;
        let variables = M::INTERFACE.variables;
        for (vr, slot) in (0u32..).zip(index.real) {
            let x = model.get_real(vr);
            let var = &variables[slot.var as usize];
            if !x.is_finite() || (slot.settable != 0 && !within_bounds(var, x)) {
                let why = if x.is_finite() {
                    check_bounds(var, x).err().unwrap_or_default()
                } else {
                    "is not finite".to_string()
                };
                let name = var.element_name(u32::from(slot.element));
                return Err(format!(
                    "the state holds the value {} for {name} (vr {vr}), which {why}",
                    num(x)
                ));
            }
        }
        for (vr, slot) in (0u32..).zip(index.integer) {
            let n = f64::from(model.get_integer(vr));
            let var = &variables[slot.var as usize];
            if slot.settable != 0 && !within_bounds(var, n) {
                let why = check_bounds(var, n).err().unwrap_or_default();
                let name = var.element_name(u32::from(slot.element));
                return Err(format!(
                    "the state holds the value {n} for {name} (vr {vr}), which {why}"
                ));
            }
        }
        model.validate_state().map_err(|e| format!("the model refuses the state: {e}"))
    }

    /// Stores the values of one setter call, `(vr, value)` for each of its `n` elements
    /// (per-type value references of base type `ty`, in the call's order), through
    /// `set(model, vr, value)`, then [`Model::values_set`].
    ///
    /// If the model may refuse one of them ([`Model::may_refuse`]), the previous value of
    /// each element is read with `get(model, vr)` just before it is stored; when the model
    /// refuses a value or the update, every value stored by this call is put back (see
    /// `Core::put_back`) and the refusal is `Error` (nothing changed). If it may refuse
    /// none, nothing is read, and a refusal all the same is `Broken` (the model broke its
    /// word; nothing can be put back). Allocates nothing for calls of up to 64 elements.
    #[inline]
    pub fn store<T: Copy + Default>(
        &mut self,
        ty: BaseType,
        n: usize,
        elements: impl Iterator<Item = (u32, T)> + Clone,
        get: impl Fn(&M, u32) -> T,
        set: impl Fn(&mut M, u32, T) -> Result<(), ModelError>,
    ) -> Result<(), Refusal> {
        if !elements.clone().any(|(vr, _)| M::may_refuse(ty, vr)) {
            for (vr, x) in elements {
                set(&mut self.model, vr, x).map_err(unexpected_refusal)?;
            }
            return self.model.values_set().map_err(unexpected_refusal);
        }
        // The old values with their value references, read just before each is
        // overwritten. Up to 64 on the stack and left uninitialized (this is a setter call's
        // path; zeroing the buffer showed), more on the heap.
        let mut stack = [const { MaybeUninit::<(u32, T)>::uninit() }; 64];
        let mut heap = Vec::new();
        let old: &mut [MaybeUninit<(u32, T)>] = if n <= stack.len() {
            &mut stack[..n]
        } else {
            heap.resize(n, MaybeUninit::new((0, T::default())));
            &mut heap
        };
        for (i, (vr, x)) in elements.take(n).enumerate() {
            old[i].write((vr, get(&self.model, vr)));
            if let Err(e) = set(&mut self.model, vr, x) {
                return Err(self.put_back(&old[..i], &set, e));
            }
        }
        match self.model.values_set() {
            Ok(()) => Ok(()),
            Err(e) => Err(self.put_back(old, &set, e)),
        }
    }

    /// Puts back the old values of the elements stored so far (`old[i]`: the value
    /// reference of element `i` and its value before the call) after the model refused a
    /// setter call with `e`.
    ///
    /// [`Model::values_set`] is not called again: it has not run for the refused values
    /// when a setter refused one, and when it refused itself it left what depends on the
    /// inputs as it was (its contract), so putting the inputs back restores the state before
    /// the call exactly. (Running it again would recompute those values from the current
    /// state, which need not be what the master saw before the call.)
    #[cold]
    fn put_back<T: Copy>(
        &mut self,
        old: &[MaybeUninit<(u32, T)>],
        set: &impl Fn(&mut M, u32, T) -> Result<(), ModelError>,
        e: ModelError,
    ) -> Refusal {
        let why = match e {
            ModelError::Discard(m) | ModelError::Terminal(m) | ModelError::Error(m) => m,
        };
        let mut restored = Ok(());
        for x in old.iter().rev() {
            // SAFETY: `store` passes exactly the elements it wrote before storing the new
            // value (`old[..i]` when element `i` was refused, all `n` when `values_set` was),
            // so every one is initialized.
            let (vr, x) = unsafe { x.assume_init_read() };
            restored = restored.and(set(&mut self.model, vr, x));
        }
        match restored {
            Ok(()) => Refusal::Error(why),
            Err(again) => Refusal::Broken(format!(
                "{why}; putting back the earlier values failed too: {again}"
            )),
        }
    }
}

/// A setter call refused by a model that said it could not refuse it
/// ([`Model::may_refuse`]): the values stored before the refusal are not known, so the
/// instance is unusable.
#[cold]
fn unexpected_refusal(e: ModelError) -> Refusal {
    Refusal::Broken(format!(
        "{e} (the model had declared that it accepts this call, so the values it stored \
         before refusing cannot be put back)"
    ))
}

/// Why an `instanceName` argument cannot name an instance, or `None` if it can. Both
/// versions require a non-empty name with a character that is not white space (FMI 2.0
/// §2.1.5: "It is not allowed to provide a null pointer and this string must be non-empty";
/// FMI 3.0 §2.3.1: "must be a non empty string (in other words, must have at least one
/// character that is not a white space)"). `given` is false for a NULL pointer.
pub fn unusable_name(given: bool, name: &str) -> Option<&'static str> {
    if !given {
        Some("is NULL (a non-empty name is required)")
    } else if name.is_empty() {
        Some("is empty (a non-empty name is required)")
    } else if name.chars().all(char::is_whitespace) {
        Some("has only white space (a name with a character that is not white space is required)")
    } else {
        None
    }
}

/// The FMI name of a Real value reference (for messages), e.g. `q[2]`.
pub fn real_name<M: Indexed>(vr: u32) -> String {
    M::VR_INDEX
        .lookup(BaseType::Real, vr)
        .map_or_else(|| vr.to_string(), |(v, e)| v.element_name(e))
}

/// The rules of an experiment: a finite startTime, a stopTime that is finite and not before
/// it, a positive finite tolerance.
pub fn check_experiment(e: &Experiment) -> Result<(), String> {
    let start = e.start_time;
    if !start.is_finite() {
        return Err(format!("startTime {start} is not finite"));
    }
    if let Some(stop) = e.stop_time
        && (!stop.is_finite() || stop < start)
    {
        return Err(format!(
            "stopTime {} is not a finite time at or after startTime {}",
            num(stop),
            num(start)
        ));
    }
    if let Some(tol) = e.tolerance
        && !(tol.is_finite() && tol > 0.0)
    {
        return Err(format!("tolerance {} is not a positive finite number", num(tol)));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use model_description::{Capabilities, Interface, STANDARD_LOG_CATEGORIES, Start, Var};

    use super::*;
    use crate::InstanceContext;

    const INTERFACE: Interface = Interface {
        model_name: "three",
        model_identifier: "three",
        description: "three inputs",
        author: "tests",
        version: "0",
        units: &[],
        log_categories: STANDARD_LOG_CATEGORIES,
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            step_size: 0.1,
        },
        capabilities: Capabilities::RUNTIME,
        step_refusals: &[],
        variables: &[Var::real("u").array(3).input().start(Start::Real(&[1.0, 2.0, 3.0]))],
    };

    /// Three inputs `u`; `set_real` refuses a negative value, `values_set` a sum above 100
    /// (leaving `sum` as it was). `PROMISE`: whether it declares that it never refuses
    /// ([`Model::may_refuse`] false), which it then breaks.
    #[derive(Clone, Debug, PartialEq)]
    struct Three<const PROMISE: bool> {
        u: [f64; 3],
        sum: f64,
        stores: u32,
        reads: std::cell::Cell<u32>,
    }

    impl<const PROMISE: bool> Model for Three<PROMISE> {
        const INTERFACE: &'static Interface = &INTERFACE;
        fn instantiate(_: &InstanceContext) -> Result<Self, ModelError> {
            Ok(Three { u: [1.0, 2.0, 3.0], sum: 6.0, stores: 0, reads: Default::default() })
        }
        fn get_real(&self, vr: u32) -> f64 {
            self.reads.set(self.reads.get() + 1);
            self.u[vr as usize]
        }
        fn get_integer(&self, _: u32) -> i32 {
            unreachable!()
        }
        fn get_boolean(&self, _: u32) -> bool {
            unreachable!()
        }
        fn get_string(&self, _: u32) -> &str {
            unreachable!()
        }
        fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError> {
            if value < 0.0 {
                return Err(ModelError::Error(format!("u[{}] must not be negative", vr + 1)));
            }
            self.u[vr as usize] = value;
            self.stores += 1;
            Ok(())
        }
        fn set_integer(&mut self, _: u32, _: i32) -> Result<(), ModelError> {
            unreachable!()
        }
        fn set_boolean(&mut self, _: u32, _: bool) -> Result<(), ModelError> {
            unreachable!()
        }
        fn set_string(&mut self, _: u32, _: &str) -> Result<(), ModelError> {
            unreachable!()
        }
        fn values_set(&mut self) -> Result<(), ModelError> {
            let sum = self.u.iter().sum();
            if sum > 100.0 {
                return Err(ModelError::Error(format!("the sum {sum} is above 100")));
            }
            self.sum = sum;
            Ok(())
        }
        fn may_refuse(_: BaseType, _: u32) -> bool {
            !PROMISE
        }
        fn enter_initialization(
            &mut self,
            _: &Experiment,
            _: &mut dyn Log,
        ) -> Result<(), ModelError> {
            Ok(())
        }
        fn exit_initialization(&mut self, _: &mut dyn Log) -> Result<(), ModelError> {
            Ok(())
        }
        fn do_step(&mut self, _: f64, _: f64, _: &mut dyn Log) -> Result<(), ModelError> {
            Ok(())
        }
        fn serialize(&self, _: &mut Vec<u8>) {}
        fn deserialize(_: &[u8]) -> Result<Self, ModelError> {
            unreachable!()
        }
    }

    impl<const PROMISE: bool> Indexed for Three<PROMISE> {
        const VR_INDEX: &'static crate::index::VrIndex = &crate::vr_index!(&INTERFACE);
    }

    #[derive(Clone, Copy)]
    struct NoMachine;

    impl Machine for NoMachine {
        const MAGIC: [u8; 8] = *b"TESTSLV\0";
        fn codes(&self) -> [u8; 2] {
            [0; 2]
        }
        fn from_codes(_: [u8; 2]) -> Result<Self, String> {
            Ok(NoMachine)
        }
    }

    fn core<const PROMISE: bool>() -> Core<Three<PROMISE>, NoMachine> {
        let context = InstanceContext { instance_name: "t".into(), resource_dir: None };
        Core::new(Three::instantiate(&context).unwrap(), NoMachine)
    }

    fn set<const PROMISE: bool>(
        core: &mut Core<Three<PROMISE>, NoMachine>,
        vrs: &[u32],
        values: &[f64],
    ) -> Result<(), Refusal> {
        let elements = vrs.iter().copied().zip(values.iter().copied());
        core.store(BaseType::Real, vrs.len(), elements, Three::get_real, Three::set_real)
    }

    #[test]
    fn a_call_whose_third_element_is_refused_puts_back_the_first_two() {
        let mut c = core::<false>();
        let before = c.model.clone();
        let r = set(&mut c, &[2, 0, 1], &[30.0, 10.0, -1.0]);
        assert_eq!(r, Err(Refusal::Error("u[2] must not be negative".into())));
        assert_eq!(c.model.u, before.u, "u[3] and u[1] were stored, then put back");
        assert_eq!(c.model.sum, before.sum);
        assert_eq!(set(&mut c, &[2, 0, 1], &[30.0, 10.0, 1.0]), Ok(()), "still usable");
        assert_eq!((c.model.u, c.model.sum), ([10.0, 1.0, 30.0], 41.0));
    }

    #[test]
    fn a_refused_update_puts_back_every_element_also_a_value_reference_set_twice() {
        let mut c = core::<false>();
        let before = c.model.clone();
        let r = set(&mut c, &[0, 1, 0], &[50.0, 60.0, 70.0]);
        assert_eq!(r, Err(Refusal::Error("the sum 133 is above 100".into())));
        assert_eq!(c.model.u, before.u, "u[1] is back at its value before the call");
        assert_eq!(c.model.sum, before.sum);
    }

    #[test]
    fn a_call_of_more_than_64_elements_is_put_back_too() {
        let mut c = core::<false>();
        let before = c.model.u;
        let vrs: Vec<u32> = (0..100).map(|i| i % 3).collect();
        let mut values = vec![0.5; 100];
        values[99] = -1.0;
        assert!(matches!(set(&mut c, &vrs, &values), Err(Refusal::Error(_))));
        assert_eq!(c.model.u, before);
    }

    #[test]
    fn a_model_that_declared_it_never_refuses_and_refuses_is_broken_not_silently_changed() {
        let mut c = core::<true>();
        assert_eq!(set(&mut c, &[0, 1], &[5.0, 6.0]), Ok(()));
        assert_eq!((c.model.u, c.model.sum, c.model.stores), ([5.0, 6.0, 3.0], 14.0, 2));
        match set(&mut c, &[0, 1], &[7.0, -1.0]) {
            Err(Refusal::Broken(m)) => {
                assert!(m.contains("u[2] must not be negative") && m.contains("cannot be put back"))
            }
            other => panic!("expected Broken, got {other:?}"),
        }
        let r = set(&mut c, &[2], &[200.0]);
        assert!(matches!(r, Err(Refusal::Broken(m)) if m.contains("above 100")));
    }

    #[test]
    fn previous_values_are_read_only_when_the_model_may_refuse() {
        let (mut promised, mut checked) = (core::<true>(), core::<false>());
        for c in [&mut promised.model.reads, &mut checked.model.reads] {
            c.set(0);
        }
        assert_eq!(set(&mut promised, &[0, 2], &[4.0, 8.0]), Ok(()));
        assert_eq!(set(&mut checked, &[0, 2], &[4.0, 8.0]), Ok(()));
        assert_eq!((promised.model.reads.get(), checked.model.reads.get()), (0, 2));
        assert_eq!(
            (promised.model.u, promised.model.sum, promised.model.stores),
            (checked.model.u, checked.model.sum, checked.model.stores)
        );
    }
}
