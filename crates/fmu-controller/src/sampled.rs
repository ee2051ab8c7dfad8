//! The controller as a sampled system: the model side of its Model Exchange
//! ([`crate::model_exchange`]), what the Model Exchange runtime will call. There are no
//! continuous states; the controller samples at the time events
//! t_k = t_0 + k·`sample_period` (k from 0, computed from k, so that no error accumulates)
//! and τ, like every output, is constant between them.
//!
//! # The contract
//!
//! 1. Before and during initialization, [`Sampled::set_real`] / [`Sampled::set_integer`] /
//!    [`Sampled::set_boolean`] then [`Sampled::values_set`] behave as in Co-Simulation (the
//!    outputs follow the inputs), and [`Sampled::set_real`] also takes `sample_period`
//!    ([`VR_SAMPLE_PERIOD`]).
//! 2. [`Sampled::exit_initialization`] computes the sample of t_0 (event k = 0) and returns
//!    the first event time t_1 (FMI 2.0 `eventInfo.nextEventTime`, FMI 3.0
//!    `nextEventTime`; `nextEventTimeDefined` is always true).
//! 3. In Continuous-Time Mode the inputs the master sets are checked (as the Co-Simulation
//!    setters check them) and **held pending**: they change no output.
//! 4. At the time event t_k ([`Sampled::time_event`] with t = [`Sampled::next_event_time`],
//!    fmi2NewDiscreteStates / fmi3UpdateDiscreteStates), the controller commits the sample
//!    of t_{k−1} (its inputs and outputs) with h = `sample_period`, exactly as
//!    `fmi2DoStep(t_{k−1}, sample_period)` does, then computes the sample of t_k from the
//!    pending inputs, exactly as the Co-Simulation setters do. It returns t_{k+1}. It is
//!    called once per event; the event iteration right after initialization (at t_0) is
//!    event 0, already done by [`Sampled::exit_initialization`]: it only reports
//!    [`Sampled::next_event_time`]. Inputs set in Event Mode before the update are the
//!    inputs of t_k; after it, of t_{k+1}.
//! 5. The outputs are read with [`Sampled::get_real`] (or the model's getters); the tunable
//!    `k` may be set in Event Mode ([`Sampled::set_real`], [`Sampled::values_set`]): it
//!    recomputes the sample of t_k with the inputs of t_k, as in Co-Simulation.
//!
//! The commit's h is the period itself, not t_k − t_{k−1}: the difference of two rounded
//! times is rarely the period (for 0.5 ms it differs in all but 8 of the first 1.2 million
//! events), and Co-Simulation commits with the master's h.
//!
//! So at each event the outputs are bit for bit those of a Co-Simulation instance stepped
//! by `fmi2DoStep(t_0 + n·sample_period, sample_period)` with the same inputs set at each
//! communication point (the master of `cft-cosim`, t_n = n·h): the time of the sample the
//! controller computes at event k is the one that step sequence gives, t_{k−1} +
//! `sample_period`, which is t_k or differs from it by one rounding (never more: both are
//! computed from k).
//!
//! # Refusals
//!
//! A refused commit (θ̂ or an error index no longer finite, the trajectory not finite at
//! t_k) is [`ModelError::Terminal`] with the Co-Simulation step's message. Pending inputs
//! that make the new sample's τ non-finite are refused with the Co-Simulation setters'
//! message, also as [`ModelError::Terminal`]: the sample is computed at the event, which
//! cannot be repeated with other inputs (FMI: `terminateSimulation`). The instance then
//! holds the last good sample, as in Co-Simulation.
//!
//! # FMU state
//!
//! [`Sampled::serialize`] writes its own fields (tag `CFTCTRS1`: the period, t_0, k, the
//! pending inputs) followed by the Co-Simulation state bytes of the controller, unchanged;
//! the Co-Simulation FMU's state format is not touched.

use cft_model::Vec4;
use fmi_runtime::codec::{CodecError, StateReader, StateWriter};
use fmi_runtime::{Experiment, Log, Model, ModelError};
use model_description::binding::Num;

use crate::ControllerModel;
use crate::interface::{INTERFACE, REAL, VR_Q, VR_Q_OTHER};
use crate::model::Phase;
use crate::model_exchange::{DEFAULT_SAMPLE_PERIOD, MIN_SAMPLE_PERIOD, VR_SAMPLE_PERIOD};

/// The tag of a sampled controller's FMU state.
const TAG: &[u8; 8] = b"CFTCTRS1";
/// The length of the sampled fields: the tag, the period, t_0, k and the 8 pending inputs.
const HEADER_LEN: usize = TAG.len() + 8 * 3 + 8 * 8;

/// The controller sampled at time events (see the module).
#[derive(Clone, Debug)]
pub struct Sampled {
    model: ControllerModel,
    period: f64,
    /// The time of event 0, the end of initialization.
    t0: f64,
    /// The index of the last event (0 at the end of initialization).
    k: u64,
    /// The inputs as set, applied at the next event while running.
    pending_q: Vec4,
    pending_q_other: Vec4,
    /// A parameter (the tunable k) was set since the last `values_set`.
    parameter_set: bool,
}

impl Sampled {
    /// A new instance with the default parameters and `sample_period`.
    pub fn new() -> Result<Self, ModelError> {
        let model = ControllerModel::new()?;
        let (pending_q, pending_q_other) = (model.q, model.q_other);
        Ok(Sampled {
            model,
            period: DEFAULT_SAMPLE_PERIOD,
            t0: 0.0,
            k: 0,
            pending_q,
            pending_q_other,
            parameter_set: false,
        })
    }

    /// The controller (its outputs are [`Model::get_real`] of it).
    pub fn model(&self) -> &ControllerModel {
        &self.model
    }

    /// The sampling period, s.
    pub fn sample_period(&self) -> f64 {
        self.period
    }

    /// The index k of the last event.
    pub fn event_index(&self) -> u64 {
        self.k
    }

    /// The time of event k: t_0 + k·`sample_period`.
    fn event_time(&self, k: u64) -> f64 {
        self.t0 + k as f64 * self.period
    }

    /// t_{k+1}, the next time event (meaningful once running).
    pub fn next_event_time(&self) -> f64 {
        self.event_time(self.k + 1)
    }

    fn running(&self) -> bool {
        matches!(self.model.phase, Phase::Running { .. })
    }

    /// A Real of [`crate::model_exchange::ME_DRAFT_INTERFACE`] by its FMI 2.0 value
    /// reference: `sample_period`, or a variable of the Co-Simulation table (an input reads
    /// as set, pending or not).
    pub fn get_real(&self, vr: u32) -> f64 {
        if vr == VR_SAMPLE_PERIOD {
            return self.period;
        }
        match vr.checked_sub(VR_Q) {
            Some(j @ 0..4) => self.pending_q[j as usize],
            Some(j @ 4..8) => self.pending_q_other[j as usize - 4],
            _ => self.model.get_real(vr),
        }
    }

    /// Set a Real of [`crate::model_exchange::ME_DRAFT_INTERFACE`] by its FMI 2.0 value
    /// reference: `sample_period`, an input (pending while running), or a variable of the
    /// Co-Simulation table.
    pub fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError> {
        if vr == VR_SAMPLE_PERIOD {
            return self.set_sample_period(value);
        }
        let input = (VR_Q..VR_Q_OTHER + 4).contains(&vr);
        if input && self.running() {
            if let Some(why) = REAL.get(vr as usize).and_then(|s| s.invalid(&INTERFACE, value)) {
                return Err(ModelError::Error(format!("invalid controller input: {why}")));
            }
        } else {
            self.model.set_real(vr, value)?;
            self.parameter_set |= !input;
        }
        match vr.checked_sub(VR_Q) {
            Some(j @ 0..4) => self.pending_q[j as usize] = value,
            Some(j @ 4..8) => self.pending_q_other[j as usize - 4] = value,
            _ => {}
        }
        Ok(())
    }

    /// Set an Integer parameter (as in Co-Simulation).
    pub fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), ModelError> {
        self.model.set_integer(vr, value)?;
        self.parameter_set = true;
        Ok(())
    }

    /// Set a Boolean parameter (as in Co-Simulation).
    pub fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), ModelError> {
        self.model.set_boolean(vr, value)?;
        self.parameter_set = true;
        Ok(())
    }

    /// `sample_period`: a fixed parameter, set before initialization ends.
    fn set_sample_period(&mut self, value: f64) -> Result<(), ModelError> {
        if self.running() {
            return Err(ModelError::Error(
                "sample_period is a fixed parameter: it cannot change after initialization"
                    .to_string(),
            ));
        }
        check_period(value)?;
        self.period = value;
        Ok(())
    }

    /// After a set of values: before running, as in Co-Simulation; while running, pending
    /// inputs change nothing, and a tunable parameter (k, in Event Mode) recomputes the
    /// current sample with the inputs of the last event, as in Co-Simulation.
    pub fn values_set(&mut self) -> Result<(), ModelError> {
        let parameter_set = std::mem::take(&mut self.parameter_set);
        if self.running() && !parameter_set {
            return Ok(());
        }
        self.model.values_set()
    }

    /// fmi2EnterInitializationMode: the controller restarts at the start time.
    pub fn enter_initialization(
        &mut self,
        experiment: &Experiment,
        log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        self.model.enter_initialization(experiment, log)
    }

    /// fmi2ExitInitializationMode: the sample of t_0 (event 0); returns t_1.
    pub fn exit_initialization(&mut self, log: &mut dyn Log) -> Result<f64, ModelError> {
        self.model.exit_initialization(log)?;
        self.t0 = self.model.time();
        self.k = 0;
        Ok(self.next_event_time())
    }

    /// The time event at `t` = [`Sampled::next_event_time`]: commit the sample of t_{k−1},
    /// compute that of t_k from the pending inputs; returns t_{k+1}. No allocation unless
    /// it fails.
    pub fn time_event(&mut self, t: f64, log: &mut dyn Log) -> Result<f64, ModelError> {
        if !self.running() {
            return Err(ModelError::Error(
                "a time event of the sampled controller before initialization ended".to_string(),
            ));
        }
        let next = self.next_event_time();
        if t.to_bits() != next.to_bits() {
            return Err(ModelError::Error(format!(
                "the sampled controller's next time event is at t = {} s, not at t = {} s",
                Num(next),
                Num(t)
            )));
        }
        self.model.do_step(self.event_time(self.k), self.period, log)?;
        self.k += 1;
        let (q, q_other) = (self.pending_q, self.pending_q_other);
        self.model.set_input(|m| (m.q, m.q_other) = (q, q_other));
        self.model.values_set().map_err(|e| match e {
            ModelError::Error(m) | ModelError::Discard(m) => ModelError::Terminal(m),
            other => other,
        })?;
        Ok(self.next_event_time())
    }

    /// The FMU state: the sampled fields, then the controller's Co-Simulation state bytes.
    pub fn serialize(&self, out: &mut Vec<u8>) {
        let mut w = StateWriter::new(out, TAG);
        w.f64(self.period);
        w.f64(self.t0);
        w.u64(self.k);
        w.f64s(self.pending_q.as_slice());
        w.f64s(self.pending_q_other.as_slice());
        self.model.serialize(out);
    }

    /// An instance from [`Sampled::serialize`]'s bytes, checked as a restored state is.
    pub fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        let (head, rest) = bytes.split_at(HEADER_LEN.min(bytes.len()));
        let fields = read_fields(head)
            .map_err(|e| ModelError::Error(format!("not a sampled controller FMU state: {e}")))?;
        let (period, t0, k, pending_q, pending_q_other) = fields;
        let model = ControllerModel::deserialize(rest)?;
        model.validate_state()?;
        let refused = |why: String| ModelError::Error(format!("the FMU state is refused: {why}"));
        check_period(period)?;
        if !t0.is_finite() {
            return Err(refused("t_0 is not finite".to_string()));
        }
        let pending = pending_q.iter().chain(pending_q_other.iter());
        for (vr, &v) in (VR_Q..).zip(pending) {
            if let Some(why) = REAL[vr as usize].invalid(&INTERFACE, v) {
                return Err(refused(why));
            }
        }
        Ok(Sampled { model, period, t0, k, pending_q, pending_q_other, parameter_set: false })
    }
}

/// The sampled fields of an FMU state: period, t_0, k, pending q and q_other.
fn read_fields(head: &[u8]) -> Result<(f64, f64, u64, Vec4, Vec4), CodecError> {
    let mut r = StateReader::new(head, TAG)?;
    let fields = (r.f64()?, r.f64()?, r.u64()?, Vec4::from(r.f64s()?), Vec4::from(r.f64s()?));
    r.finish()?;
    Ok(fields)
}

/// A valid `sample_period`: finite and at least [`MIN_SAMPLE_PERIOD`].
fn check_period(value: f64) -> Result<(), ModelError> {
    if value.is_finite() && value >= MIN_SAMPLE_PERIOD {
        return Ok(());
    }
    Err(ModelError::Error(format!(
        "invalid controller parameters: sample_period = {} is refused: must be finite and at \
         least {} s",
        Num(value),
        Num(MIN_SAMPLE_PERIOD)
    )))
}
