//! The controller behind the FMI `Model` trait: `cft_control::Controller` sampled at the
//! communication points, with the timing of the crate documentation ("What a Jacobi master
//! sees").
//!
//! - `values_set` (after every fmi2Set* call) recomputes the direct-feedthrough outputs with
//!   the pure `Controller::compute(t_n, inputs)` (eqs. 3.2–3.6, 5.5–5.10) once the instance
//!   is initialized, so τ_n follows the positions at t_n before any step;
//! - `do_step(t_n, h)` commits sample n (`Controller::commit`: difference memories,
//!   θ̂_{n+1} = θ̂_n + h θ̂̇_n of eqs. 3.15/5.7/5.11, the eq. 4.7 accumulators) with the inputs
//!   and outputs of t_n, then refreshes the outputs that do not depend on the inputs (θ̂,
//!   q_d, q̇_d, k, indices) to t_{n+1} with `Controller::state_outputs` — no control law; the
//!   direct-feedthrough outputs keep their t_n values until the master sets the inputs of
//!   t_{n+1}.
//!
//! So the control law runs once per fmi2Set* call of the inputs (once per sample for a
//! master that sets q and q_other in one call), and once more in do_step only if no input
//! was set since the last step. The desired-trajectory sample of t_{n+1} that do_step
//! computes for q_d, q̇_d is kept and reused by the computes at t_{n+1}
//! (`Controller::compute_with`), so the trajectory is evaluated once per sample. The
//! outputs are bit for bit those of `Controller::compute(t_n, ..)` / `commit` (test
//! `tests/bit_identity.rs`).
//!
//! A sample whose τ (or another output) would not be finite is refused with a message
//! naming the time, the joint and the cause; the instance keeps its last good state.

use cft_control::reference::Desired;
use cft_control::{Controller, ErrorIndices, Inputs, Outputs, StateOutputs, Theta};
use cft_model::Vec4;
use fmi_runtime::{Experiment, InstanceContext, Log, Model, ModelError};
use model_description::Interface;
use model_description::binding::Num;

use crate::interface::*;
use crate::settings::{Settings, SettingsError};

/// Joint names in the order of the vectors, for messages.
pub use cft_model::JOINT_NAMES;
/// Names of the θ̂ entries (eq. 3.10), for messages.
pub const THETA_NAMES: [&str; 12] = [
    "B_v1", "B_v2", "B_v4", "B_v5", "B_f1,1", "B_f1,2", "B_f1,4", "B_f1,5", "B_f2,1", "B_f2,2",
    "B_f2,4", "B_f2,5",
];

/// Where the instance is in the FMI life cycle, and what it holds for the current
/// communication point: the one value the control flow branches on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Phase {
    /// Instantiated: parameters and inputs are only stored; the controller is built at
    /// fmi2EnterInitializationMode.
    Instantiated,
    /// Initialization mode, at the start time: the controller follows the parameters and the
    /// outputs follow the inputs, where they are valid (errors wait for
    /// fmi2ExitInitializationMode).
    Initializing {
        /// The settings changed since the controller was built from them: it is rebuilt
        /// before its next use (and stays as it was while they are invalid).
        stale: bool,
    },
    /// After fmi2ExitInitializationMode, at the communication point t.
    Running {
        /// What the last full sample (`ControllerModel::sample`) is.
        sample: Sample,
        /// q_d, q̇_d, q̈_d at t, kept from the step that reached t (or from the state
        /// refresh at t) for the computes at t; `None` after initialization and after a
        /// restore, when they are computed again (bit for bit the same).
        desired: Option<Desired>,
    },
}

/// What the last full sample of a running controller is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Sample {
    /// `compute(t, inputs)` with the inputs now set: the inputs were set at t (or
    /// initialization just ended). fmi2DoStep commits it.
    Fresh,
    /// Of the previous point: a step reached t and no input has been set since.
    /// fmi2DoStep first computes sample t with the inputs held.
    Held,
    /// An input was set in the current fmi2Set* call: `values_set` computes the sample.
    /// If it is refused, the inputs go back to their last good values and the sample is
    /// `Refused`.
    InputsSet { held: bool },
    /// The inputs of the last fmi2Set* call were refused and went back to their last good
    /// values: the sample is what it was before (`Held` if `held`, else `Fresh`). The
    /// runtime then sets the old values again and calls `values_set`, which changes nothing
    /// while the inputs are the good ones (a refused call leaves every value as it was).
    Refused { held: bool },
}

/// What the output variables show.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Shown {
    /// τ (direct feedthrough, like every field down to `friction_hat`).
    pub tau: Vec4,
    pub s: Vec4,
    pub sd: Vec4,
    pub e: Vec4,
    pub e_sync: Vec4,
    pub qd_est: Vec4,
    pub friction_hat: Vec4,
    /// θ̂ in use at the current communication point (no feedthrough, like the rest).
    pub theta_hat: Theta,
    pub q_d: Vec4,
    pub qd_d: Vec4,
    pub k: f64,
    pub indices: ErrorIndices,
}

impl Shown {
    /// Everything from one sample.
    pub fn of(o: &Outputs) -> Self {
        let mut shown = Shown {
            tau: Vec4::zeros(),
            s: Vec4::zeros(),
            sd: Vec4::zeros(),
            e: Vec4::zeros(),
            e_sync: Vec4::zeros(),
            qd_est: Vec4::zeros(),
            friction_hat: Vec4::zeros(),
            theta_hat: o.theta_hat,
            q_d: o.desired.q,
            qd_d: o.desired.qd,
            k: o.k,
            indices: o.indices,
        };
        shown.feedthrough_from(o);
        shown
    }

    /// The outputs that depend directly on the inputs.
    fn feedthrough_from(&mut self, o: &Outputs) {
        self.tau = o.tau;
        self.s = o.reference.s;
        self.sd = o.reference.sd;
        self.e = o.reference.e;
        self.e_sync = o.reference.e_sync;
        self.qd_est = o.own.vel;
        self.friction_hat = o.friction_hat;
    }

    /// The outputs that do not depend on the inputs.
    fn state_from(&mut self, o: &StateOutputs) {
        self.theta_hat = o.theta_hat;
        self.q_d = o.desired.q;
        self.qd_d = o.desired.qd;
        self.k = o.k;
        self.indices = o.indices;
    }
}

/// One controller instance.
#[derive(Clone, Debug)]
pub struct ControllerModel {
    pub(crate) set: Settings,
    /// The inputs as set: own position and the neighbours' mean position.
    pub(crate) q: Vec4,
    pub(crate) q_other: Vec4,
    /// The inputs of the last sample that computed to finite outputs.
    pub(crate) good_q: Vec4,
    pub(crate) good_q_other: Vec4,
    pub(crate) phase: Phase,
    /// The current communication point.
    pub(crate) t: f64,
    pub(crate) ctrl: Controller,
    /// The last full `compute` result (what it is: [`Phase::Running`]'s `sample`).
    pub(crate) sample: Outputs,
    pub(crate) shown: Shown,
}

fn invalid(e: SettingsError) -> ModelError {
    ModelError::Error(format!("invalid controller parameters: {e}"))
}

fn invalid_value(why: String) -> ModelError {
    ModelError::Error(format!("invalid controller parameters: {why}"))
}

/// Is every component of a vector finite? The index of the first that is not otherwise.
fn first_non_finite(v: &[f64]) -> Option<usize> {
    v.iter().position(|x| !x.is_finite())
}

/// x − x is +0 for a finite x and NaN for ±∞ or NaN, so `acc` stays zero exactly while
/// every value added is finite: a branch-free pass (two lanes at a time) for the common
/// case, before the detailed checks that name the culprit.
// `v - v` is the deliberate branch-free finiteness test described above, not a typo.
#[allow(clippy::eq_op)]
fn finite_into(acc: &mut Vec4, v: &Vec4) {
    *acc += v - v;
}

// `v - v` is the deliberate branch-free finiteness test described above, not a typo.
#[allow(clippy::eq_op)]
fn theta_finite_into(acc: &mut Vec4, v: &Theta) {
    for i in [0, 4, 8] {
        let part = v.fixed_rows::<4>(i);
        *acc += part - part;
    }
}

// `v - v` is the deliberate branch-free finiteness test described above, not a typo.
#[allow(clippy::eq_op)]
fn state_finite_into(
    acc: &mut Vec4,
    theta_hat: &Theta,
    q_d: &Vec4,
    qd_d: &Vec4,
    indices: &ErrorIndices,
) {
    theta_finite_into(acc, theta_hat);
    for v in [q_d, qd_d, &indices.s, &indices.e, &indices.e_sync] {
        finite_into(acc, v);
    }
    acc[0] += indices.covered - indices.covered;
}

/// Is every output of the sample `o` finite (fast path of [`check_sample`])?
fn sample_finite(o: &Outputs) -> bool {
    let mut acc = Vec4::zeros();
    let r = &o.reference;
    for v in [&o.tau, &r.s, &r.sd, &r.e, &r.e_sync, &o.own.vel, &o.friction_hat] {
        finite_into(&mut acc, v);
    }
    state_finite_into(&mut acc, &o.theta_hat, &o.desired.q, &o.desired.qd, &o.indices);
    acc == Vec4::zeros()
}

/// Why the sample `o` at `t` cannot be shown: the first non-finite τ with its cause, or
/// the first other non-finite output.
pub fn check_sample(o: &Outputs, t: f64) -> Result<(), String> {
    if sample_finite(o) {
        return Ok(());
    }
    if let Some(j) = first_non_finite(o.tau.as_slice()) {
        let joint = JOINT_NAMES[j];
        let bad = |v: &Vec4| !v[j].is_finite();
        let theta_bad = [j, 4 + j, 8 + j].into_iter().find(|&p| !o.theta_hat[p].is_finite());
        let cause = if bad(&o.desired.q) || bad(&o.desired.qd) || bad(&o.desired.qdd) {
            "the desired trajectory q_d is not finite there (inverse kinematics of eq. 4.1 failed)"
                .to_string()
        } else if bad(&o.own.vel) || bad(&o.own.acc) {
            "the estimate of the own velocity or acceleration is not finite".to_string()
        } else if bad(&o.neighbours.vel) || bad(&o.neighbours.acc) {
            "the estimate of the neighbours' velocity or acceleration is not finite".to_string()
        } else if let Some(p) = theta_bad {
            format!(
                "the friction estimate θ̂ {} = {} is not finite (the adaptation diverged)",
                THETA_NAMES[p],
                Num(o.theta_hat[p])
            )
        } else if bad(&o.friction_hat) {
            "the friction compensation W θ̂ overflowed (θ̂ grew without bound)".to_string()
        } else if bad(&o.feedforward) || bad(&o.gravity) {
            "the model terms M a + C v or g overflowed".to_string()
        } else {
            format!(
                "the feedback −K_d ṡ − K_p s overflowed (s = {:e}, ṡ = {:e}: the loop is unstable)",
                o.reference.s[j], o.reference.sd[j]
            )
        };
        return Err(format!("at t = {} s, joint {joint}: τ is not finite: {cause}", Num(t)));
    }
    let named: [(&str, &[f64]); 6] = [
        ("s", o.reference.s.as_slice()),
        ("sd", o.reference.sd.as_slice()),
        ("e", o.reference.e.as_slice()),
        ("e_sync", o.reference.e_sync.as_slice()),
        ("qd_est", o.own.vel.as_slice()),
        ("friction_hat", o.friction_hat.as_slice()),
    ];
    for (name, values) in named {
        if let Some(j) = first_non_finite(values) {
            return Err(format!(
                "at t = {} s, joint {}: output {name}[{}] is not finite",
                Num(t),
                JOINT_NAMES[j],
                j + 1
            ));
        }
    }
    check_state(&o.theta_hat, &o.desired.q, &o.desired.qd, &o.indices, t)
}

/// Why the outputs without feedthrough (θ̂, q_d, q̇_d, indices) at `t` cannot be shown.
pub fn check_state(
    theta_hat: &Theta,
    q_d: &Vec4,
    qd_d: &Vec4,
    indices: &ErrorIndices,
    t: f64,
) -> Result<(), String> {
    let mut acc = Vec4::zeros();
    state_finite_into(&mut acc, theta_hat, q_d, qd_d, indices);
    if acc == Vec4::zeros() {
        return Ok(());
    }
    if let Some(p) = first_non_finite(theta_hat.as_slice()) {
        return Err(format!(
            "at t = {} s, joint {}: the friction estimate θ̂ {} = {} is not finite (the adaptation diverged)",
            Num(t),
            JOINT_NAMES[p % 4],
            THETA_NAMES[p],
            Num(theta_hat[p])
        ));
    }
    for (name, v) in [("q_d", q_d), ("qd_d", qd_d)] {
        if let Some(j) = first_non_finite(v.as_slice()) {
            return Err(format!(
                "at t = {} s, joint {}: the desired trajectory ({name}) is not finite (inverse kinematics of \
                 eq. 4.1 failed)",
                Num(t),
                JOINT_NAMES[j]
            ));
        }
    }
    for (name, v) in
        [("index_s", &indices.s), ("index_e", &indices.e), ("index_e_sync", &indices.e_sync)]
    {
        if let Some(j) = first_non_finite(v.as_slice()) {
            return Err(format!(
                "at t = {} s, joint {}: the error index {name} overflowed (the errors are too large)",
                Num(t),
                JOINT_NAMES[j]
            ));
        }
    }
    Ok(())
}

impl ControllerModel {
    /// A new instance with every variable at its start value.
    pub fn new() -> Result<Self, ModelError> {
        let set = Settings::default();
        let ctrl = set
            .controller()
            .map_err(|e| ModelError::Error(format!("the default configuration is invalid: {e}")))?;
        let q = Vec4::from(DEFAULT_Q0);
        let sample = ctrl.compute(0.0, &set.inputs(&q, &q));
        Ok(ControllerModel {
            set,
            q,
            q_other: q,
            good_q: q,
            good_q_other: q,
            phase: Phase::Instantiated,
            t: 0.0,
            shown: Shown::of(&sample),
            sample,
            ctrl,
        })
    }

    /// Store an input (the direct-feedthrough outputs follow in `values_set`).
    pub(crate) fn set_input(&mut self, store: impl FnOnce(&mut Self)) {
        store(self);
        if let Phase::Running { sample: sample @ (Sample::Fresh | Sample::Held), .. } =
            &mut self.phase
        {
            *sample = Sample::InputsSet { held: *sample == Sample::Held };
        }
        // After a refusal (`Sample::Refused`) `values_set` compares the inputs with the good
        // ones.
    }

    /// Store a parameter. Before initialization ends the controller is rebuilt from the
    /// settings before its next use; while running, the runtime lets the master set only the
    /// tunable `k`, so only the weight is replaced and every memory is kept
    /// (`Controller::set_k`, no revalidation: k may change at every sample).
    pub(crate) fn set_parameter(&mut self, store: impl FnOnce(&mut Settings)) {
        store(&mut self.set);
        match &mut self.phase {
            Phase::Instantiated => {}
            Phase::Initializing { stale } => *stale = true,
            Phase::Running { .. } => {
                // The schedule was checked when initialization ended (Config::validate) and
                // its breakpoints are fixed parameters, so it cannot fail now.
                if let Ok(k) = self.set.k_schedule() {
                    self.ctrl.set_k(k);
                }
            }
        }
    }

    /// The one check of an instance's content, by the rules of the setters and of
    /// fmi2ExitInitializationMode: used by both, and by every restored FMU state
    /// ([`Model::validate_state`]), so that the three cannot drift apart.
    ///
    /// - every parameter and input: finite, within its declared `[min, max]`, within the
    ///   model's own rule (the bindings of `interface.rs`); the last good inputs finite;
    /// - once the configuration is in use (running, or initializing with the controller
    ///   built): the settings make a valid `Config` (`Config::validate`: k schedule,
    ///   error-index window, reachability of the desired trajectory), as at
    ///   fmi2ExitInitializationMode;
    /// - the time, the controller's memories (θ̂, estimator channels, eq. 4.7 sums, last step)
    ///   and every output shown: finite.
    fn validate(&self) -> Result<(), ModelError> {
        self.check_values().map_err(invalid_value)?;
        let bad = |what: &str| Err(ModelError::Error(format!("{what} is not finite")));
        if !self.good_q.iter().chain(self.good_q_other.iter()).all(|x| x.is_finite()) {
            return bad("the last good inputs");
        }
        if !self.t.is_finite() {
            return bad("the time");
        }
        if matches!(self.phase, Phase::Running { .. } | Phase::Initializing { stale: false }) {
            self.check_configuration()?;
        }
        let c = self.ctrl.state();
        let finite = |v: &[f64]| v.iter().all(|x| x.is_finite());
        let channel = |m: &cft_control::velocity::ChannelMemory| {
            [&m.last_y, &m.last.pos, &m.last.vel, &m.last.acc].iter().all(|v| finite(v.as_slice()))
        };
        if !(channel(&c.own) && channel(&c.neighbours)) {
            return bad("a velocity estimator's memory");
        }
        let e = &c.errors;
        let sums = [e.s.as_slice(), e.e.as_slice(), e.e_sync.as_slice(), &[e.covered, c.h_last]];
        if !sums.iter().all(|v| finite(v)) {
            return bad("an error-index sum or the last step size");
        }
        check_state(&c.theta_hat, &self.shown.q_d, &self.shown.qd_d, &self.shown.indices, self.t)
            .map_err(ModelError::Error)?;
        let sh = &self.shown;
        let shown = [&sh.tau, &sh.s, &sh.sd, &sh.e, &sh.e_sync, &sh.qd_est, &sh.friction_hat];
        if !(shown.iter().all(|v| finite(v.as_slice()))
            && finite(sh.theta_hat.as_slice())
            && sh.k.is_finite())
        {
            return bad("an output shown");
        }
        Ok(())
    }

    /// The settings make a valid `Config`, as at fmi2ExitInitializationMode. A controller
    /// exists only with a configuration `Config::validate` accepted (`Controller::new`,
    /// `Controller::from_state`; `Controller::set_k` replaces only k, which that check does
    /// not depend on): when the settings give exactly the controller's configuration, that
    /// check has been made for them and is not repeated (its 2000 inverse-kinematics
    /// evaluations of the trajectory cost some hundred steps). Otherwise they are checked
    /// in full. A restored state keeps the parameters of the instance that saved it, so a
    /// restore costs about a step; a deserialized state's controller is built, and its
    /// configuration checked, from its own settings.
    fn check_configuration(&self) -> Result<(), ModelError> {
        let config = self.set.assemble().map_err(invalid)?;
        if config != *self.ctrl.config() {
            config.validate().map_err(|source| invalid(self.set.refusal(source)))?;
        }
        Ok(())
    }

    /// Are the inputs (bit for bit) those of the last good sample?
    fn inputs_are_good(&self) -> bool {
        let same =
            |a: &Vec4, b: &Vec4| a.iter().zip(b.iter()).all(|(x, y)| x.to_bits() == y.to_bits());
        same(&self.q, &self.good_q) && same(&self.q_other, &self.good_q_other)
    }

    /// The inputs that differ from the last good ones, named with their values
    /// ("q_other[2] = 1e308 is refused"), for the message of a refused sample.
    #[cold]
    fn inputs_changed(&self) -> String {
        let mut changed = vec![];
        for (name, now, good) in
            [("q", &self.q, &self.good_q), ("q_other", &self.q_other, &self.good_q_other)]
        {
            for j in 0..4 {
                if now[j].to_bits() != good[j].to_bits() {
                    changed.push(format!("{name}[{}] = {}", j + 1, Num(now[j])));
                }
            }
        }
        match changed.len() {
            0 => "the sample with the inputs held is refused".to_string(),
            1 => format!("{} is refused", changed[0]),
            _ => format!("{} are refused", changed.join(", ")),
        }
    }

    /// Would the setters accept every parameter and input value now held? (The check of a
    /// restored state; the message names the first value refused.)
    pub(crate) fn check_values(&self) -> Result<(), String> {
        match model_description::binding::first_refusal(&INTERFACE, &REAL, &INTEGER, self) {
            None => Ok(()),
            Some(why) => Err(why),
        }
    }

    /// The parameters as set.
    pub fn settings(&self) -> &Settings {
        &self.set
    }

    /// The controller (its configuration and memories).
    pub fn controller(&self) -> &Controller {
        &self.ctrl
    }

    /// What the outputs show.
    pub fn shown(&self) -> &Shown {
        &self.shown
    }

    /// The current communication point.
    pub fn time(&self) -> f64 {
        self.t
    }

    /// cft-control's inputs for the inputs now set.
    pub fn inputs(&self) -> Inputs {
        self.set.inputs(&self.q, &self.q_other)
    }

    /// Build the controller from the settings (before initialization ends); the controller
    /// starts at its initial state.
    fn rebuild(&mut self) -> Result<(), SettingsError> {
        self.ctrl = self.set.controller()?;
        if let Phase::Initializing { stale } = &mut self.phase {
            *stale = false;
        }
        Ok(())
    }

    /// q_d(t), q̇_d(t), q̈_d(t) at the current point: the kept sample if there is one.
    fn desired_now(&self) -> Desired {
        match self.phase {
            Phase::Running { desired: Some(d), .. } => d,
            _ => self.ctrl.desired_at(self.t),
        }
    }

    /// `compute` at the current point with the inputs now set (unchecked).
    fn compute_unchecked(&self) -> Outputs {
        self.ctrl.compute_with(self.t, &self.desired_now(), &self.inputs())
    }

    /// `compute` at the current point with the inputs now set, checked.
    fn compute_now(&self) -> Result<Outputs, String> {
        let out = self.compute_unchecked();
        check_sample(&out, self.t)?;
        Ok(out)
    }

    /// Accept `out` as the sample of the current point with the inputs now set.
    fn accept(&mut self, out: &Outputs) {
        self.sample = *out;
        self.shown = Shown::of(out);
        self.good_q = self.q;
        self.good_q_other = self.q_other;
        if let Phase::Running { sample, .. } = &mut self.phase {
            *sample = Sample::Fresh;
        }
    }

    /// In initialization mode: follow parameters and inputs where they are valid; errors
    /// wait for fmi2ExitInitializationMode.
    fn refresh_initializing(&mut self) {
        if self.phase == (Phase::Initializing { stale: true }) && self.rebuild().is_err() {
            return;
        }
        if let Ok(out) = self.compute_now() {
            self.accept(&out);
        }
    }

    fn log_configuration(&self, log: &mut dyn Log) {
        if !log.model_enabled() {
            return;
        }
        let c = self.ctrl.config();
        log.model(&format!(
            "controller: robot {:?}, law {:?}, modes {:?}, coupling {:?}, estimator {:?}, Kp {:?}, Kd {:?}, \
             Gamma {:?}, Lambda {:?}, theta_hat(0) {:?}, k schedule t {:?} k {:?}, window [{}, {}]",
            c.robot,
            c.law,
            c.modes,
            c.coupling,
            c.estimator,
            c.kp.as_slice(),
            c.kd.as_slice(),
            c.gamma.as_slice(),
            c.lambda.as_slice(),
            c.initial_theta_hat().as_slice(),
            c.k.times(),
            c.k.values(),
            c.window.t1,
            c.window.t2,
        ));
    }
}

impl Model for ControllerModel {
    const INTERFACE: &'static Interface = &INTERFACE;

    fn instantiate(_context: &InstanceContext) -> Result<Self, ModelError> {
        ControllerModel::new()
    }

    #[inline]
    fn get_real(&self, vr: u32) -> f64 {
        REAL[vr as usize].get(self)
    }

    #[inline]
    fn get_integer(&self, vr: u32) -> i32 {
        INTEGER[vr as usize].get(self)
    }

    fn get_boolean(&self, vr: u32) -> bool {
        BOOLEAN[vr as usize].get(self)
    }

    fn get_string(&self, vr: u32) -> &str {
        unreachable!("the controller has no String variable (vr {vr})")
    }

    #[inline]
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError> {
        REAL[vr as usize].store(self, value, &INTERFACE, invalid_value)
    }

    #[inline]
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), ModelError> {
        INTEGER[vr as usize].store(self, value, &INTERFACE, invalid_value)
    }

    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), ModelError> {
        BOOLEAN[vr as usize].store(self, value, &INTERFACE, invalid_value)
    }

    fn set_string(&mut self, vr: u32, _value: &str) -> Result<(), ModelError> {
        Err(ModelError::Error(format!("the controller has no String variable (vr {vr})")))
    }

    fn values_set(&mut self) -> Result<(), ModelError> {
        match self.phase {
            Phase::Instantiated => Ok(()),
            Phase::Initializing { .. } => {
                self.refresh_initializing();
                Ok(())
            }
            Phase::Running { sample: Sample::Held, .. } => {
                // A parameter (k) changed after a step, before the new inputs: hold the
                // direct-feedthrough outputs of the last sample.
                let next = self.ctrl.state_outputs(self.t);
                self.phase = Phase::Running { sample: Sample::Held, desired: Some(next.desired) };
                self.shown.state_from(&next);
                Ok(())
            }
            Phase::Running { sample: Sample::Refused { held }, desired }
                if self.inputs_are_good() =>
            {
                // The old values put back after a refused call: nothing changes.
                let sample = if held { Sample::Held } else { Sample::Fresh };
                self.phase = Phase::Running { sample, desired };
                Ok(())
            }
            Phase::Running { sample: before, desired } => {
                // Checked in place (no Result around the large Outputs).
                let out = self.compute_unchecked();
                match check_sample(&out, self.t) {
                    Ok(()) => {
                        self.accept(&out);
                        Ok(())
                    }
                    Err(message) => {
                        // A setter refuses (fmi2Error, the instance stays usable): FMI 2.0
                        // keeps fmi2Discard for fmi2DoStep.
                        let refused = self.inputs_changed();
                        self.q = self.good_q;
                        self.q_other = self.good_q_other;
                        let held = matches!(
                            before,
                            Sample::InputsSet { held: true } | Sample::Refused { held: true }
                        );
                        self.phase = Phase::Running { sample: Sample::Refused { held }, desired };
                        Err(ModelError::Error(format!(
                            "{refused}: {message}; the inputs stay at their last good values"
                        )))
                    }
                }
            }
        }
    }

    fn enter_initialization(
        &mut self,
        experiment: &Experiment,
        _log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        // The controller restarts at the start time.
        self.phase = Phase::Initializing { stale: true };
        self.t = experiment.start_time;
        self.refresh_initializing();
        Ok(())
    }

    fn exit_initialization(&mut self, log: &mut dyn Log) -> Result<(), ModelError> {
        self.check_values().map_err(invalid_value)?;
        self.rebuild().map_err(invalid)?;
        let out = self
            .compute_now()
            .map_err(|m| ModelError::Error(format!("the initial sample fails: {m}")))?;
        self.phase = Phase::Running { sample: Sample::Fresh, desired: None };
        self.accept(&out);
        self.log_configuration(log);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        // Every refusal of a step is terminal: θ̂ or an error index that is no longer finite
        // (the adaptation or the loop diverged), a desired trajectory that is not finite at
        // the new time, τ not finite for the held inputs. None of them depends on the step
        // size in a way a smaller step could repair, so fmi2Terminated becomes true. (τ not
        // finite for newly set inputs is refused in `values_set`, naming those inputs: other
        // inputs may be fine, and the step size has no part in it.)
        let refused = |m: String| {
            ModelError::Terminal(format!("{m}; the step from t = {} s is refused", Num(t)))
        };
        if !matches!(self.phase, Phase::Running { sample: Sample::Fresh, .. }) {
            // No input set since the last step: sample n with the inputs held. (`sample`
            // is only used while fresh, so overwriting it before a refusal is harmless.)
            self.sample = self.compute_now().map_err(refused)?;
        }
        let inputs = self.inputs();
        let before = self.ctrl.state();
        self.ctrl.commit(self.t, h, &inputs, &self.sample);
        let t_next = t + h;
        // The outputs without feedthrough at t_{n+1}: no control law needed for them.
        let next = self.ctrl.state_outputs(t_next);
        if let Err(m) =
            check_state(&next.theta_hat, &next.desired.q, &next.desired.qd, &next.indices, t_next)
        {
            self.ctrl.restore_state(&before);
            return Err(refused(m));
        }
        let sample = &self.sample;
        self.shown.feedthrough_from(sample);
        self.shown.state_from(&next);
        self.phase = Phase::Running { sample: Sample::Held, desired: Some(next.desired) };
        self.t = t_next;
        Ok(())
    }

    fn serialize(&self, out: &mut Vec<u8>) {
        crate::serial::write(self, out);
    }

    fn validate_state(&self) -> Result<(), ModelError> {
        self.validate().map_err(|e| ModelError::Error(format!("the FMU state is refused: {e}")))
    }

    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        crate::serial::read(bytes)
            .map_err(|e| ModelError::Error(format!("not a controller FMU state: {e}")))
    }
}
