//! One FMU instance, written once for both FMI versions: [`Instance<M, V>`] is what an
//! `fmi2Component` or an `fmi3Instance` points to (behind its [`crate::entry::Entry`]).
//!
//! It holds the model's [`Core`] (model, clock, state machine, owned FMU states), the
//! logger, the instance context and the buffer of returned strings, and implements what is
//! the same in both standards: the mapping of a [`Refusal`] onto the version's status and
//! state, the panic rule, debug logging, the lifecycle functions, the buffers behind the
//! string getters and the string setter's put-back, and (in [`crate::fmu_state`]) the
//! FMU-state functions. The version modules add, in `impl Instance<M, Fmi2>` and
//! `impl Instance<M, Fmi3>` blocks, only what differs: instantiation, value references and
//! their getters and setters, the step, FMI 2.0's status functions.

use std::ffi::{CString, c_char};
use std::path::PathBuf;

use crate::index::Indexed;
use crate::instance::{Core, Refusal};
use crate::log::{LogSink, to_c_string};
use crate::machine::Guarded;
use crate::version::Version;
use crate::{InstanceContext, InterfaceType, Model};

/// What identifies the build of an FMU (FMI 2.0: `fmuGUID`, FMI 3.0: `instantiationToken`):
/// the master's argument, and how a mismatch is explained.
pub(crate) struct Token<'a> {
    /// The argument's name in the version's header.
    pub argument: &'static str,
    /// What the FMU calls its own: "GUID", "token".
    pub noun: &'static str,
    /// More causes of a mismatch, after "(modelDescription.xml and binary come from
    /// different builds".
    pub hint: &'static str,
    pub given: Option<&'a str>,
    pub expected: String,
}

/// One instance of model `M` as FMI version `V` sees it.
pub struct Instance<M: Model, V: Version> {
    pub(crate) log: LogSink<V::Deliver>,
    pub(crate) context: InstanceContext,
    /// The model, its clock, the version's state machine and the owned FMU states.
    pub(crate) core: Core<M, V::Machine>,
    /// Strings returned by the last get-string call; valid until the next one (or a reset,
    /// a restored FMU state, the end of the instance).
    pub(crate) strings: Vec<CString>,
    /// A Model Exchange instance's own bookkeeping; `None` for Co-Simulation.
    pub(crate) me: Option<crate::me::MeRun>,
}

impl<M: Indexed, V: Version> Instance<M, V> {
    /// A new instance of an instantiated model.
    pub(crate) fn new(
        log: LogSink<V::Deliver>,
        context: InstanceContext,
        core: Core<M, V::Machine>,
    ) -> Instance<M, V> {
        Instance { log, context, core, strings: Vec::new(), me: None }
    }

    /// The end of an instantiate function, after its own checks: the token must be the
    /// FMU's; then the resource folder (`resource_dir`, which may log a warning), the model,
    /// the instance. Logs why not, as `function`.
    pub(crate) fn instantiate(
        function: &str,
        interface: InterfaceType,
        mut log: LogSink<V::Deliver>,
        token: Token,
        instance_name: String,
        resource_dir: impl FnOnce(&mut LogSink<V::Deliver>) -> Option<PathBuf>,
    ) -> Option<Instance<M, V>> {
        let Token { argument, noun, hint, given, expected } = token;
        match given {
            None => {
                log.error(&format!("{function}: {argument} is NULL"));
                return None;
            }
            Some(g) if g != expected => {
                log.error(&format!(
                    "{function}: {argument} {g:?} does not match this FMU's {noun} {expected:?} \
                     (modelDescription.xml and binary come from different builds{hint})"
                ));
                return None;
            }
            Some(_) => {}
        }
        let me = match (interface, M::MODEL_EXCHANGE) {
            (InterfaceType::CoSimulation, _) => None,
            (InterfaceType::ModelExchange, Some(me)) => {
                Some(crate::me::MeRun::of(me, M::INTERFACE))
            }
            (InterfaceType::ModelExchange, None) => {
                log.error(&format!(
                    "{function}: this FMU provides Co-Simulation only (no <ModelExchange> in \
                     its modelDescription.xml)"
                ));
                return None;
            }
        };
        let resource_dir = resource_dir(&mut log);
        let context = InstanceContext { instance_name, resource_dir };
        match M::instantiate(&context) {
            Ok(model) => {
                let mut core = Core::new(model, V::INSTANTIATED);
                core.guid = expected;
                core.interface = interface;
                let mut instance = Instance::new(log, context, core);
                instance.me = me;
                Some(instance)
            }
            Err(e) => {
                log.error(&format!("{function}: the model failed to instantiate: {e}"));
                None
            }
        }
    }

    /// The state of the version's state machine.
    #[inline]
    pub(crate) fn state(&self) -> V::State {
        V::state(&self.core.machine)
    }

    pub(crate) fn set_state(&mut self, state: V::State) {
        V::set_state(&mut self.core.machine, state);
    }

    /// Logs `message` as an error and returns the Error status; the state is unchanged
    /// (nothing was done: the call was refused before the model saw it).
    pub(crate) fn refuse(&self, message: &str) -> V::Status {
        self.log.error(message);
        V::ERROR
    }

    /// A refusal of the core or the model outside a step, logged as
    /// `"<function>: <message>"`: `Error` → the Error status, the state unchanged; any
    /// other (the model failed, or refused what it cannot be asked again) → the Error status
    /// and the state Error.
    pub(crate) fn failed(&mut self, function: &str, refusal: Refusal) -> V::Status {
        match refusal {
            Refusal::Error(m) => self.refuse(&format!("{function}: {m}")),
            Refusal::Discard(m) | Refusal::Terminal(m) | Refusal::Broken(m) => {
                self.set_state(V::ERROR_STATE);
                self.log.error(&format!("{function}: {m}"));
                V::ERROR
            }
        }
    }

    /// After a panic in a call: the instance is in state Error.
    pub(crate) fn panicked(&mut self, function: &str, payload: &str) {
        self.set_state(V::ERROR_STATE);
        self.log.error(&format!("panic in {function}: {payload}"));
    }

    /// The set-debug-logging function after its arguments were read.
    pub fn set_debug_logging(&mut self, logging_on: bool, categories: &[&str]) -> V::Status {
        let f = V::CALLS.set_debug_logging.name;
        self.log.call(|| format!("{f}(loggingOn={logging_on}, categories={categories:?})"));
        match self.log.set_debug_logging(logging_on, categories) {
            Ok(()) => V::OK,
            Err(why) => self.refuse(&format!("{f}: {why}")),
        }
    }

    /// Enters initialization (the experiment set up already) as the function `function`.
    pub(crate) fn enter_initialization(&mut self, function: &str) -> V::Status {
        let outcome = self.core.enter_initialization(&mut self.log);
        self.moved(function, outcome, V::INITIALIZATION_MODE)
    }

    /// After a call of the core that leads into `state`: there, and OK; or refused
    /// ([`Self::failed`]).
    fn moved(
        &mut self,
        function: &str,
        outcome: Result<(), Refusal>,
        state: V::State,
    ) -> V::Status {
        match outcome {
            Ok(()) => {
                self.set_state(state);
                V::OK
            }
            Err(r) => self.failed(function, r),
        }
    }

    pub fn exit_initialization_mode(&mut self) -> V::Status {
        let f = V::CALLS.exit_initialization_mode.name;
        self.log.call(|| format!("{f}()"));
        let outcome = self.core.exit_initialization(&mut self.log);
        let next = match &mut self.me {
            None => V::STEPPING,
            Some(me) => {
                me.committed = self.core.clock.time;
                V::EVENT_MODE
            }
        };
        self.moved(f, outcome, next)
    }

    pub fn terminate(&mut self) -> V::Status {
        self.log.call(|| format!("{}()", V::CALLS.terminate.name));
        self.set_state(V::TERMINATED);
        V::OK
    }

    /// Back to Instantiated with a new model; the logger, its settings and the owned FMU
    /// states are kept.
    pub fn reset(&mut self) -> V::Status {
        let f = V::CALLS.reset.name;
        self.log.call(|| format!("{f}()"));
        match M::instantiate(&self.context) {
            Ok(model) => {
                self.core.reset(model, V::INSTANTIATED);
                self.strings.clear();
                V::OK
            }
            Err(e) => {
                self.set_state(V::ERROR_STATE);
                self.refuse(&format!("{f}: the model failed to re-instantiate: {e}"))
            }
        }
    }

    /// A string getter after its value references were checked: `values[k]` points at the
    /// string of the `k`-th element of `elements` (per-type value references), held in this
    /// instance's buffer until the next string getter; the call is logged as
    /// `"<function>(vr=<vrs>) -> <strings>"`.
    pub(crate) fn give_strings(
        &mut self,
        function: &str,
        vrs: &[u32],
        elements: impl Iterator<Item = u32>,
        values: &mut [*const c_char],
    ) -> V::Status {
        self.strings.clear();
        for vr in elements {
            self.strings.push(to_c_string(self.core.model.get_string(vr)));
        }
        for (v, s) in values.iter_mut().zip(&self.strings) {
            // The heap buffer of a CString does not move when the Vec holding it grows.
            *v = s.as_ptr();
        }
        self.log.call(|| format!("{function}(vr={vrs:?}) -> {:?}", self.strings));
        V::OK
    }

    /// A string setter after every check: stores `texts(k)` into the `k`-th element of
    /// `elements` (per-type value references), then tells the model. Strings are not on a
    /// hot path: the old values are copied, so that a refused call is put back (as
    /// [`Core::store`] does for numbers) and changes nothing.
    pub(crate) fn store_strings<'t>(
        &mut self,
        function: &str,
        elements: &[u32],
        texts: impl Fn(usize) -> &'t str,
    ) -> V::Status {
        let model = &mut self.core.model;
        let old: Vec<String> =
            elements.iter().map(|&vr| model.get_string(vr).to_string()).collect();
        let mut refusal = None;
        for (k, &vr) in elements.iter().enumerate() {
            if let Err(e) = model.set_string(vr, texts(k)) {
                refusal = Some((k, e));
                break;
            }
        }
        let (stored, e) = match refusal {
            None => match model.values_set() {
                Ok(()) => return V::OK,
                Err(e) => (elements.len(), e),
            },
            Some(r) => r,
        };
        let mut restored = Ok(());
        for k in (0..stored).rev() {
            restored = restored.and(model.set_string(elements[k], &old[k]));
        }
        // As in `Core::store`: `values_set` is not run again (see `Core::put_back`).
        let why = e.to_string();
        let refusal = match restored {
            Ok(()) => Refusal::Error(why),
            Err(again) => Refusal::Broken(format!(
                "{why}; putting back the earlier values failed too: {again}"
            )),
        };
        self.failed(function, refusal)
    }
}

impl<M: Indexed, V: Version> Guarded for Instance<M, V> {
    type Status = V::Status;
    type State = V::State;
    const OK: V::Status = V::OK;
    const WARNING: V::Status = V::WARNING;
    const ERROR: V::Status = V::ERROR;

    #[inline]
    fn state(&self) -> V::State {
        Instance::state(self)
    }
    fn refuse(&self, message: &str) -> V::Status {
        Instance::refuse(self, message)
    }
    #[inline]
    fn warned(&mut self) -> &mut bool {
        &mut self.log.warned
    }
    fn panicked(&mut self, function: &str, payload: &str) {
        Instance::panicked(self, function, payload)
    }
}
