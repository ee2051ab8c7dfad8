//! Model Exchange, written once for both FMI versions (FMI 2.0 §3, FMI 3.0 §3): what an
//! instance does in the Model Exchange functions, over [`Model`](crate::Model)'s Model Exchange methods.
//! The version modules only read the C arguments (and write FMI 2.0's `fmi2EventInfo` or
//! FMI 3.0's out-flags); the states each function is allowed in are the versions' tables
//! ([`MeCalls`](crate::version::MeCalls)).
//!
//! The rules, the same in both versions:
//! - Only an instance instantiated as Model Exchange runs these functions; a Co-Simulation
//!   instance refuses them with the Error status and a message, in every state.
//! - Vector lengths must be the declaration's (`nx` continuous states, `nz` event
//!   indicators); a NULL vector is refused; a non-finite state or time is refused naming
//!   the element; the state is unchanged by any refusal.
//! - Time (set-time) may not go back before the last accepted point: the end of
//!   initialization, the last event, the last completed integrator step (the importer's
//!   solver may try points after it and come back, never before it).
//! - A derivative the model cannot evaluate (it left its valid region) is the Discard
//!   status with the model's message: the importer may retry a smaller step; the event
//!   indicators tell it where the region ends. Never a non-finite value.
//! - The end of the valid region is an event that ends the run: the event update (and the
//!   completed integrator step, should the importer's event detection have missed it)
//!   returns terminateSimulation = true and logs the model's reason as a warning.
//! - Directional (and in FMI 3.0 adjoint) derivatives come from the model, exact; the
//!   runtime checks the value references (Reals of the table) and the lengths.

use model_description::{BaseType, Interface, ModelExchange, find};

use crate::fmi::Instance;
use crate::index::Indexed;
use crate::instance::Refusal;
use crate::text::num;
use crate::time::point_tolerance;
use crate::version::Version;
use crate::{EventUpdate, ModelError};

/// What a Model Exchange instance keeps besides the core: the sizes of its vectors and the
/// last accepted point of time.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MeRun {
    /// Number of continuous states.
    pub nx: usize,
    /// Number of event indicators.
    pub nz: usize,
    /// The last accepted time: the end of initialization, the last event or completed
    /// integrator step, a restored FMU state's time. Set-time may not go before it.
    pub committed: f64,
}

impl MeRun {
    /// The sizes of a declaration over its table.
    pub fn of(me: &ModelExchange, iface: &Interface) -> MeRun {
        MeRun {
            nx: me.number_of_states(iface) as usize,
            nz: me.number_of_event_indicators(iface) as usize,
            committed: iface.default_experiment.start_time,
        }
    }
}

/// The name of continuous state `k` (e.g. `qd[2]`), for messages.
pub fn state_name(me: &ModelExchange, iface: &Interface, k: usize) -> String {
    let mut first = 0usize;
    for s in me.states {
        if let Some((_, v)) = find(iface, s.state) {
            let n = v.count() as usize;
            if k < first + n {
                return v.element_name((k - first) as u32);
            }
            first += n;
        }
    }
    format!("state {k}")
}

/// What the event update of an instance says, for the version to write into its C
/// arguments.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct EventInfo {
    pub terminate_simulation: bool,
    pub next_event_time: Option<f64>,
}

impl<M: Indexed, V: Version> Instance<M, V> {
    /// The Model Exchange bookkeeping, or the refusal of a Co-Simulation instance.
    fn me(&self, function: &str) -> Result<MeRun, V::Status> {
        match self.me {
            Some(me) => Ok(me),
            None => Err(self.refuse(&format!(
                "{function}: a Model Exchange function, and this instance was instantiated \
                 for Co-Simulation"
            ))),
        }
    }

    /// A vector argument's length must be `expected`.
    fn check_len(
        &self,
        function: &str,
        what: &str,
        n: usize,
        expected: usize,
    ) -> Result<(), V::Status> {
        if n == expected {
            Ok(())
        } else {
            Err(self.refuse(&format!(
                "{function}: {what} is {n}, but this FMU has {expected} (its modelDescription.xml)"
            )))
        }
    }

    /// The declaration (present whenever [`Self::me`] is).
    fn declaration() -> &'static ModelExchange {
        M::MODEL_EXCHANGE.expect("a Model Exchange instance has a declaration")
    }

    /// fmi2EnterEventMode, fmi3EnterEventMode: an event at the current time.
    pub fn enter_event_mode(&mut self) -> V::Status {
        let f = V::ME_CALLS.enter_event_mode.name;
        self.log.call(|| format!("{f}()"));
        if let Err(s) = self.me(f) {
            return s;
        }
        if let Some(me) = &mut self.me {
            me.committed = self.core.clock.time;
        }
        self.set_state(V::EVENT_MODE);
        V::OK
    }

    /// fmi2NewDiscreteStates, fmi3UpdateDiscreteStates: the model's event update.
    pub fn update_discrete_states(&mut self, info: &mut EventInfo) -> V::Status {
        let f = V::ME_CALLS.update_discrete_states.name;
        self.log.call(|| format!("{f}()"));
        if let Err(s) = self.me(f) {
            return s;
        }
        let t = self.core.clock.time;
        let EventUpdate { terminate, next_event_time } =
            self.core.model.update_discrete_states(t, &mut self.log);
        if let Some(why) = &terminate {
            crate::Log::warning(
                &mut self.log,
                &format!("{f}: at time {}: {why}; terminateSimulation = true", num(t)),
            );
        }
        *info = EventInfo { terminate_simulation: terminate.is_some(), next_event_time };
        V::OK
    }

    /// fmi2EnterContinuousTimeMode, fmi3EnterContinuousTimeMode.
    pub fn enter_continuous_time_mode(&mut self) -> V::Status {
        let f = V::ME_CALLS.enter_continuous_time_mode.name;
        self.log.call(|| format!("{f}()"));
        if let Err(s) = self.me(f) {
            return s;
        }
        self.set_state(V::CONTINUOUS_TIME_MODE);
        V::OK
    }

    /// fmi2CompletedIntegratorStep, fmi3CompletedIntegratorStep: the current point is
    /// accepted; `terminate` says whether the simulation must end here.
    pub fn completed_integrator_step(&mut self, terminate: &mut bool) -> V::Status {
        let f = V::ME_CALLS.completed_integrator_step.name;
        self.log.call(|| format!("{f}()"));
        if let Err(s) = self.me(f) {
            return s;
        }
        if let Some(me) = &mut self.me {
            me.committed = self.core.clock.time;
        }
        *terminate = false;
        if let Some(why) = self.core.model.completed_integrator_step() {
            let t = num(self.core.clock.time);
            crate::Log::warning(
                &mut self.log,
                &format!("{f}: at time {t}: {why}; terminateSimulation = true"),
            );
            *terminate = true;
        }
        V::OK
    }

    /// fmi2SetTime, fmi3SetTime.
    pub fn set_time(&mut self, t: f64) -> V::Status {
        let f = V::ME_CALLS.set_time.name;
        self.log.call(|| format!("{f}(time={t})"));
        let me = match self.me(f) {
            Ok(me) => me,
            Err(s) => return s,
        };
        if !t.is_finite() {
            return self.refuse(&format!("{f}: time {t} is not finite"));
        }
        if t < me.committed - point_tolerance(me.committed) {
            return self.refuse(&format!(
                "{f}: time {} is before the last accepted time {} (the end of initialization, \
                 the last event or completed integrator step): time may not go back",
                num(t),
                num(me.committed)
            ));
        }
        self.core.clock.time = t;
        self.core.model.set_time(t);
        V::OK
    }

    /// fmi2SetContinuousStates, fmi3SetContinuousStates.
    pub fn set_continuous_states(&mut self, x: &[f64]) -> V::Status {
        let f = V::ME_CALLS.set_continuous_states.name;
        self.log.call(|| format!("{f}(x={x:?})"));
        let me = match self.me(f) {
            Ok(me) => me,
            Err(s) => return s,
        };
        if let Err(s) = self.check_len(f, "the number of states", x.len(), me.nx) {
            return s;
        }
        if let Some(k) = x.iter().position(|v| !v.is_finite()) {
            let name = state_name(Self::declaration(), M::INTERFACE, k);
            return self.refuse(&format!("{f}: state {k} ({name}) is {}, not finite", x[k]));
        }
        match self.core.model.set_continuous_states(x) {
            Ok(()) => V::OK,
            Err(e) => self.failed(f, Refusal::Error(e.to_string())),
        }
    }

    /// A model evaluation into `out` (derivatives or event indicators): the Discard status
    /// where the model is not defined, never a non-finite value.
    fn evaluate(
        &mut self,
        f: &str,
        out: &mut [f64],
        eval: impl FnOnce(&M, &mut [f64]) -> Result<(), ModelError>,
    ) -> V::Status {
        match eval(&self.core.model, out) {
            Ok(()) => match out.iter().position(|v| !v.is_finite()) {
                None => {
                    self.log.call(|| format!("{f} -> {out:?}"));
                    V::OK
                }
                Some(k) => {
                    let why = format!("{f}: element {k} evaluates to {}", out[k]);
                    out.fill(0.0);
                    self.discard(&why)
                }
            },
            Err(ModelError::Discard(m) | ModelError::Terminal(m)) => {
                out.fill(0.0);
                self.discard(&format!(
                    "{f}: at time {}: {m} (the importer may retry closer to the last accepted \
                     point)",
                    num(self.core.clock.time)
                ))
            }
            Err(ModelError::Error(m)) => self.failed(f, Refusal::Broken(m)),
        }
    }

    /// Logs `message` as a Discard and returns the Discard status; the state is unchanged.
    fn discard(&mut self, message: &str) -> V::Status {
        self.log.discard(message);
        V::DISCARD
    }

    /// fmi2GetDerivatives, fmi3GetContinuousStateDerivatives.
    pub fn get_derivatives(&mut self, dx: &mut [f64]) -> V::Status {
        let f = V::ME_CALLS.get_derivatives.name;
        let me = match self.me(f) {
            Ok(me) => me,
            Err(s) => return s,
        };
        if let Err(s) = self.check_len(f, "the number of states", dx.len(), me.nx) {
            return s;
        }
        self.evaluate(f, dx, |m, out| m.derivatives(out))
    }

    /// fmi2GetEventIndicators, fmi3GetEventIndicators.
    pub fn get_event_indicators(&mut self, z: &mut [f64]) -> V::Status {
        let f = V::ME_CALLS.get_event_indicators.name;
        let me = match self.me(f) {
            Ok(me) => me,
            Err(s) => return s,
        };
        if let Err(s) = self.check_len(f, "the number of event indicators", z.len(), me.nz) {
            return s;
        }
        self.evaluate(f, z, |m, out| m.event_indicators(out))
    }

    /// fmi2GetContinuousStates, fmi3GetContinuousStates.
    pub fn get_continuous_states(&mut self, x: &mut [f64]) -> V::Status {
        let f = V::ME_CALLS.get_continuous_states.name;
        let me = match self.me(f) {
            Ok(me) => me,
            Err(s) => return s,
        };
        if let Err(s) = self.check_len(f, "the number of states", x.len(), me.nx) {
            return s;
        }
        self.core.model.continuous_states(x);
        self.log.call(|| format!("{f} -> {x:?}"));
        V::OK
    }

    /// fmi2GetNominalsOfContinuousStates, fmi3GetNominalsOfContinuousStates.
    pub fn get_nominals(&mut self, nominals: &mut [f64]) -> V::Status {
        let f = V::ME_CALLS.get_nominals.name;
        let me = match self.me(f) {
            Ok(me) => me,
            Err(s) => return s,
        };
        if let Err(s) = self.check_len(f, "the number of states", nominals.len(), me.nx) {
            return s;
        }
        self.core.model.nominals(nominals);
        self.log.call(|| format!("{f} -> {nominals:?}"));
        V::OK
    }

    /// The number of continuous states and of event indicators (FMI 3.0's
    /// fmi3GetNumberOf… functions).
    pub fn sizes(&self, function: &str) -> Result<MeRun, V::Status> {
        self.me(function)
    }

    /// Whether this instance provides directional (and adjoint) derivatives: a Model
    /// Exchange instance does; the refusal says why not.
    pub fn provides_derivatives(&self, function: &str) -> Result<(), V::Status> {
        match (self.me, M::MODEL_EXCHANGE) {
            (Some(_), _) => Ok(()),
            (None, Some(_)) => Err(self.refuse(&format!(
                "{function}: provided to Model Exchange instances (the capability is declared in \
                 <ModelExchange>); this instance was instantiated for Co-Simulation"
            ))),
            (None, None) => Err(self.refuse(&format!(
                "{function}: not provided by this FMU (it has no Model Exchange interface, and \
                 its <CoSimulation> declares no derivatives)"
            ))),
        }
    }

    /// A directional (`adjoint = false`) or adjoint derivative by per-element Real value
    /// references, after the version mapped its own: each must be a Real of the table (the
    /// model refuses those it has no derivative for); the lengths are checked by the
    /// version (one seed per known, or per unknown for the adjoint).
    pub fn derivative(
        &mut self,
        function: &str,
        adjoint: bool,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> V::Status {
        self.log.call(|| {
            format!("{function}(unknowns={unknowns:?}, knowns={knowns:?}, seed={seed:?})")
        });
        if let Err(s) = self.provides_derivatives(function) {
            return s;
        }
        let n_real = M::VR_INDEX.of(BaseType::Real).len();
        if let Some(&vr) = unknowns.iter().chain(knowns).find(|&&vr| vr as usize >= n_real) {
            return self.refuse(&format!("{function}: {vr} is not the value reference of a Real"));
        }
        if let Some(k) = seed.iter().position(|v| !v.is_finite()) {
            return self.refuse(&format!("{function}: seed[{k}] is {}, not finite", seed[k]));
        }
        let model = &self.core.model;
        let outcome = if adjoint {
            model.adjoint_derivative(unknowns, knowns, seed, sensitivity)
        } else {
            model.directional_derivative(unknowns, knowns, seed, sensitivity)
        };
        match outcome {
            Ok(()) => match sensitivity.iter().position(|v| !v.is_finite()) {
                None => {
                    self.log.call(|| format!("{function} -> {sensitivity:?}"));
                    V::OK
                }
                Some(k) => {
                    let why = format!("{function}: element {k} evaluates to {}", sensitivity[k]);
                    sensitivity.fill(0.0);
                    self.discard(&why)
                }
            },
            Err(ModelError::Error(m)) => self.refuse(&format!("{function}: {m}")),
            Err(ModelError::Discard(m) | ModelError::Terminal(m)) => {
                sensitivity.fill(0.0);
                self.discard(&format!("{function}: {m}"))
            }
        }
    }

    /// After a restored FMU state: its time is the last accepted one.
    pub(crate) fn restored(&mut self) {
        if let Some(me) = &mut self.me {
            me.committed = self.core.clock.time;
        }
    }
}
