//! The version-neutral core of one FMU instance: the model, the time keeping, the FMU states
//! the instance owns, and the one restore path. Its methods return `Result<_, Refusal>`;
//! each slave maps a [`Refusal`] onto its own status (fmi2Status, fmi3Status), logs the
//! message with its own function name in front, and moves its own state machine.
//!
//! Time keeping (the step functions): the step is accepted when `currentCommunicationPoint`
//! equals the instance time within [`time_tolerance`]; the model is stepped from the
//! master's `currentCommunicationPoint`, and after success the instance time becomes
//! `currentCommunicationPoint + communicationStepSize`, the value the master itself computes
//! for the next point. So the slave never drifts from the master, whatever summation the
//! master uses, and no error accumulates on the slave side.

use std::ffi::c_void;

use model_description::{BaseType, DefaultExperiment};

use crate::blob::{self, BlobError, Header, Machine};
use crate::index::Indexed;
use crate::{Experiment, Log, Model, ModelError};

/// Why a call was refused, in terms both FMI versions map onto their status.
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

/// Tolerance for comparing communication points: `1e-9·max(1, |t|)`.
pub fn time_tolerance(t: f64) -> f64 {
    1e-9 * t.abs().max(1.0)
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

/// The version-neutral part of an instance. `S` is the slave's state machine (what an FMU
/// state saves of it, [`Machine`]).
pub struct Core<M: Model, S> {
    pub model: M,
    pub clock: Clock,
    pub machine: S,
    /// The model's GUID (FMI 2.0) / instantiation token (FMI 3.0), as written into blobs.
    pub guid: String,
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
            guid: M::INTERFACE.guid(),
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
        if !start_time.is_finite() {
            return Err(Refusal::Error(format!("startTime {start_time} is not finite")));
        }
        if let Some(stop) = stop_time
            && (!stop.is_finite() || stop < start_time)
        {
            return Err(Refusal::Error(format!(
                "stopTime {stop} is not a finite time at or after startTime {start_time}"
            )));
        }
        if let Some(tol) = tolerance
            && !(tol.is_finite() && tol > 0.0)
        {
            return Err(Refusal::Error(format!("tolerance {tol} is not a positive finite number")));
        }
        self.clock.experiment = Experiment { start_time, stop_time, tolerance };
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

    /// Whether a step from `t` by `h` may be taken now (the time rule of the module
    /// documentation); the end of the step if so.
    pub fn check_step(&self, t: f64, h: f64) -> Result<f64, Refusal> {
        if !t.is_finite() {
            return Err(Refusal::Error(format!("currentCommunicationPoint {t} is not finite")));
        }
        if !(h.is_finite() && h > 0.0) {
            return Err(Refusal::Error(format!(
                "communicationStepSize {h} is not positive and finite"
            )));
        }
        let now = self.clock.time;
        let tol = time_tolerance(now);
        if (t - now).abs() > tol {
            return Err(Refusal::Error(format!(
                "currentCommunicationPoint {t} does not match the instance time {now} \
                 (difference {:e}, tolerance {tol:e})",
                t - now
            )));
        }
        let end = t + h;
        if let Some(stop) = self.clock.experiment.stop_time
            && end > stop + time_tolerance(stop)
        {
            return Err(Refusal::Error(format!("the step ends at {end}, past stopTime {stop}")));
        }
        Ok(end)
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

    /// Restores an owned FMU state; `Ok(false)` if `handle` is not owned.
    pub fn restore(&mut self, handle: Handle) -> Result<bool, Refusal> {
        let Some(p) = self.find(handle) else { return Ok(false) };
        // SAFETY: owned (see `saved`); only read here.
        let saved = unsafe { &*p };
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
        // A state that would show a non-finite Real is refused here, where the cause is
        // known, rather than at a later get.
        let reals = M::INTERFACE.count(BaseType::Real) as u32;
        if let Some((vr, x)) =
            (0..reals).map(|vr| (vr, model.get_real(vr))).find(|(_, x)| !x.is_finite())
        {
            let name = real_name::<M>(vr);
            return Err(BlobError::BadPayload(format!(
                "the state holds the non-finite value {x} for {name} (vr {vr})"
            )));
        }
        let clock =
            Clock { time: header.time, experiment: header.experiment, terminal: header.terminal };
        Ok(Saved { model, clock, machine: header.machine })
    }
}

/// The FMI name of a Real value reference (for messages), e.g. `q[2]`.
pub fn real_name<M: Indexed>(vr: u32) -> String {
    M::VR_INDEX
        .lookup(BaseType::Real, vr)
        .map_or_else(|| vr.to_string(), |(v, e)| v.element_name(e))
}
