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
use fmi2_slave::{Experiment, InstanceContext, Log, Model, ModelError};
use model_description::Interface;

use crate::interface::*;
use crate::settings::{Settings, SettingsError, element};

/// Joint names in the order of the vectors, for messages.
pub const JOINT_NAMES: [&str; 4] = ["q1", "q2", "q4", "q5"];
/// Names of the θ̂ entries (eq. 3.10), for messages.
pub const THETA_NAMES: [&str; 12] = [
    "B_v1", "B_v2", "B_v4", "B_v5", "B_f1,1", "B_f1,2", "B_f1,4", "B_f1,5", "B_f2,1", "B_f2,2",
    "B_f2,4", "B_f2,5",
];

/// Where the instance is in the FMI life cycle.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// Instantiated: parameters and inputs are only stored.
    Instantiated,
    /// Initialization mode: outputs follow the inputs when the parameters are valid.
    Initializing,
    /// After fmi2ExitInitializationMode.
    Running,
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
    /// The settings changed since `ctrl` was built from them.
    pub(crate) dirty: bool,
    /// The inputs as set: own position and the neighbours' mean position.
    pub(crate) q: Vec4,
    pub(crate) q_other: Vec4,
    /// The inputs of the last sample that computed to finite outputs.
    pub(crate) good_q: Vec4,
    pub(crate) good_q_other: Vec4,
    /// An input was set in the current fmi2Set* call.
    pub(crate) inputs_set: bool,
    pub(crate) phase: Phase,
    /// The current communication point.
    pub(crate) t: f64,
    /// The inputs were set at `t` (after the last step): `sample` is `compute(t, inputs)`.
    pub(crate) fresh: bool,
    pub(crate) ctrl: Controller,
    /// The last full `compute` result (meaningful for do_step only while `fresh`).
    pub(crate) sample: Outputs,
    /// The desired-trajectory sample kept by the last step (or state refresh) and the time
    /// it is for; `compute_now` reuses it while that time is `t` and the configuration has
    /// not been rebuilt. Derived (not serialized).
    pub(crate) desired: Option<(f64, Desired)>,
    pub(crate) shown: Shown,
}

fn invalid(e: SettingsError) -> ModelError {
    ModelError::Error(format!("invalid controller parameters: {e}"))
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
                THETA_NAMES[p], o.theta_hat[p]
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
        return Err(format!("at t = {t} s, joint {joint}: τ is not finite: {cause}"));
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
                "at t = {t} s, joint {}: output {name}[{}] is not finite",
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
            "at t = {t} s, joint {}: the friction estimate θ̂ {} = {} is not finite (the adaptation diverged)",
            JOINT_NAMES[p % 4],
            THETA_NAMES[p],
            theta_hat[p]
        ));
    }
    for (name, v) in [("q_d", q_d), ("qd_d", qd_d)] {
        if let Some(j) = first_non_finite(v.as_slice()) {
            return Err(format!(
                "at t = {t} s, joint {}: the desired trajectory ({name}) is not finite (inverse kinematics of \
                 eq. 4.1 failed)",
                JOINT_NAMES[j]
            ));
        }
    }
    for (name, v) in
        [("index_s", &indices.s), ("index_e", &indices.e), ("index_e_sync", &indices.e_sync)]
    {
        if let Some(j) = first_non_finite(v.as_slice()) {
            return Err(format!(
                "at t = {t} s, joint {}: the error index {name} overflowed (the errors are too large)",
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
        let ctrl = Controller::new(set.to_config().map_err(invalid)?)
            .map_err(|e| ModelError::Error(format!("the default configuration is invalid: {e}")))?;
        let q = Vec4::from(DEFAULT_Q0);
        let sample = ctrl.compute(0.0, &set.inputs(&q, &q));
        Ok(ControllerModel {
            set,
            dirty: false,
            q,
            q_other: q,
            good_q: q,
            good_q_other: q,
            inputs_set: false,
            phase: Phase::Instantiated,
            t: 0.0,
            fresh: true,
            desired: None,
            shown: Shown::of(&sample),
            sample,
            ctrl,
        })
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

    /// Build the controller from the settings; the controller starts at its initial state.
    /// While running, the runtime lets the master set only the tunable parameter `k`, so only
    /// the weight is replaced and every memory is kept (`Controller::set_k`, no revalidation:
    /// k may change at every sample).
    fn rebuild(&mut self) -> Result<(), SettingsError> {
        if self.phase == Phase::Running {
            self.ctrl.set_k(self.set.k_schedule()?);
            self.dirty = false;
            return Ok(());
        }
        let config = self.set.to_config()?;
        self.ctrl = Controller::new(config)
            .map_err(|source| SettingsError::Config { names: "parameters".into(), source })?;
        self.desired = None;
        self.dirty = false;
        Ok(())
    }

    /// q_d(t), q̇_d(t), q̈_d(t) at the current point: the kept sample if it is for `t`.
    fn desired_now(&self) -> Desired {
        match self.desired {
            Some((t, d)) if t.to_bits() == self.t.to_bits() => d,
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
        self.fresh = true;
    }

    /// In initialization mode: follow parameters and inputs where they are valid; errors
    /// wait for fmi2ExitInitializationMode.
    fn refresh_initializing(&mut self) {
        if self.dirty && self.rebuild().is_err() {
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

    fn get_real(&self, vr: u32) -> f64 {
        let sh = &self.shown;
        let s = &self.set;
        let vec = |first: u32, v: &Vec4| element(vr, first, 4).map(|i| v[i]);
        let theta = |first: u32, v: &Theta| element(vr, first, 12).map(|i| v[i]);
        let arr4 = |first: u32, v: &[f64; 4]| element(vr, first, 4).map(|i| v[i]);
        let arr12 = |first: u32, v: &[f64; 12]| element(vr, first, 12).map(|i| v[i]);
        let arr16 = |first: u32, v: &[f64; K_SCHEDULE_LEN]| {
            element(vr, first, K_SCHEDULE_LEN).map(|i| v[i])
        };
        let scalar = |this: u32, v: f64| (vr == this).then_some(v);
        None.or_else(|| vec(VR_Q, &self.q))
            .or_else(|| vec(VR_Q_OTHER, &self.q_other))
            .or_else(|| vec(VR_TAU, &sh.tau))
            .or_else(|| vec(VR_S, &sh.s))
            .or_else(|| vec(VR_SD, &sh.sd))
            .or_else(|| vec(VR_E, &sh.e))
            .or_else(|| vec(VR_E_SYNC, &sh.e_sync))
            .or_else(|| vec(VR_QD_EST, &sh.qd_est))
            .or_else(|| vec(VR_FRICTION_HAT, &sh.friction_hat))
            .or_else(|| theta(VR_THETA_HAT, &sh.theta_hat))
            .or_else(|| vec(VR_Q_D, &sh.q_d))
            .or_else(|| vec(VR_QD_D, &sh.qd_d))
            .or_else(|| scalar(VR_K_NOW, sh.k))
            .or_else(|| vec(VR_INDEX_S, &sh.indices.s))
            .or_else(|| vec(VR_INDEX_E, &sh.indices.e))
            .or_else(|| vec(VR_INDEX_E_SYNC, &sh.indices.e_sync))
            .or_else(|| scalar(VR_INDEX_COVERED, sh.indices.covered))
            .or_else(|| scalar(VR_K, s.k))
            .or_else(|| arr4(VR_KP, &s.kp))
            .or_else(|| arr4(VR_KD, &s.kd))
            .or_else(|| arr12(VR_GAMMA, &s.gamma))
            .or_else(|| arr4(VR_LAMBDA, &s.lambda))
            .or_else(|| arr16(VR_K_SCHEDULE_T, &s.k_schedule_t))
            .or_else(|| arr16(VR_K_SCHEDULE_K, &s.k_schedule_k))
            .or_else(|| arr12(VR_THETA_REL_ERROR, &s.theta_rel_error))
            .or_else(|| arr12(VR_THETA_HAT0, &s.theta_hat0))
            .or_else(|| scalar(VR_LOWPASS_CUTOFF, s.lowpass_cutoff))
            .or_else(|| scalar(VR_OBSERVER_BANDWIDTH, s.observer_bandwidth))
            .or_else(|| arr4(VR_X0, &s.x0))
            .or_else(|| arr4(VR_AMPLITUDE, &s.amplitude))
            .or_else(|| scalar(VR_OMEGA, s.omega))
            .or_else(|| scalar(VR_PHASE, s.phase))
            .or_else(|| scalar(VR_INDEX_FROM, s.index_from))
            .or_else(|| scalar(VR_INDEX_TO, s.index_to))
            .or_else(|| arr4(VR_ARMATURE, &s.armature))
            .or_else(|| theta(VR_GAMMA_USED, &s.gamma_used()))
            .or_else(|| vec(VR_LAMBDA_USED, &s.lambda_used()))
            .or_else(|| theta(VR_THETA_HAT0_USED, &s.theta_hat0_used()))
            .or_else(|| arr4(VR_ARMATURE_USED, &s.parameters().armature))
            .unwrap_or_else(|| unreachable!("the runtime checked Real value reference {vr}"))
    }

    fn get_integer(&self, vr: u32) -> i32 {
        let s = &self.set;
        match vr {
            VR_ROBOT => s.robot,
            VR_N_NEIGHBOURS => s.n_neighbours,
            VR_K_SCHEDULE_N => s.k_schedule_n,
            VR_LAW => s.law,
            VR_COUPLING => s.coupling,
            VR_VELOCITY_ESTIMATOR => s.velocity_estimator,
            VR_FIRST_SAMPLE => s.first_sample,
            VR_BRANCH => s.branch,
            _ => match element(vr, VR_JOINT_MODE, 4) {
                Some(i) => s.joint_mode[i],
                None => unreachable!("the runtime checked Integer value reference {vr}"),
            },
        }
    }

    fn get_boolean(&self, vr: u32) -> bool {
        match vr {
            VR_THETA_HAT0_ABSOLUTE => self.set.theta_hat0_absolute,
            _ => unreachable!("the runtime checked Boolean value reference {vr}"),
        }
    }

    fn get_string(&self, vr: u32) -> &str {
        unreachable!("the controller has no String variable (vr {vr})")
    }

    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError> {
        if let Some(i) = element(vr, VR_Q, 4) {
            self.q[i] = value;
            self.inputs_set = true;
            return Ok(());
        }
        if let Some(i) = element(vr, VR_Q_OTHER, 4) {
            self.q_other[i] = value;
            self.inputs_set = true;
            return Ok(());
        }
        match self.set.set_real(vr, value) {
            Ok(true) => {
                self.dirty = true;
                Ok(())
            }
            Ok(false) => Err(ModelError::Error(format!("Real value reference {vr} cannot be set"))),
            Err(e) => Err(invalid(e)),
        }
    }

    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), ModelError> {
        match self.set.set_integer(vr, value) {
            Ok(true) => {
                self.dirty = true;
                Ok(())
            }
            Ok(false) => {
                Err(ModelError::Error(format!("Integer value reference {vr} cannot be set")))
            }
            Err(e) => Err(invalid(e)),
        }
    }

    fn set_boolean(&mut self, vr: u32, value: bool) -> Result<(), ModelError> {
        match vr {
            VR_THETA_HAT0_ABSOLUTE => {
                self.set.theta_hat0_absolute = value;
                self.dirty = true;
                Ok(())
            }
            _ => Err(ModelError::Error(format!("Boolean value reference {vr} cannot be set"))),
        }
    }

    fn set_string(&mut self, vr: u32, _value: &str) -> Result<(), ModelError> {
        Err(ModelError::Error(format!("the controller has no String variable (vr {vr})")))
    }

    fn values_set(&mut self) -> Result<(), ModelError> {
        let inputs_set = std::mem::take(&mut self.inputs_set);
        match self.phase {
            Phase::Instantiated => Ok(()),
            Phase::Initializing => {
                self.refresh_initializing();
                Ok(())
            }
            Phase::Running => {
                if self.dirty {
                    // Only tunable parameters (k) can be set now.
                    self.rebuild().map_err(invalid)?;
                }
                if !(inputs_set || self.fresh) {
                    // A parameter changed after a step, before the new inputs: hold the
                    // direct-feedthrough outputs of the last sample.
                    let next = self.ctrl.state_outputs(self.t);
                    self.desired = Some((self.t, next.desired));
                    self.shown.state_from(&next);
                    return Ok(());
                }
                // Checked in place (no Result around the large Outputs).
                let out = self.compute_unchecked();
                match check_sample(&out, self.t) {
                    Ok(()) => {
                        self.accept(&out);
                        Ok(())
                    }
                    Err(message) => {
                        self.q = self.good_q;
                        self.q_other = self.good_q_other;
                        Err(ModelError::Discard(format!(
                            "{message}; the inputs stay at their last good values"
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
        self.phase = Phase::Initializing;
        self.t = experiment.start_time;
        self.dirty = true; // the controller restarts at the start time
        self.refresh_initializing();
        Ok(())
    }

    fn exit_initialization(&mut self, log: &mut dyn Log) -> Result<(), ModelError> {
        self.rebuild().map_err(invalid)?;
        let out = self
            .compute_now()
            .map_err(|m| ModelError::Error(format!("the initial sample fails: {m}")))?;
        self.accept(&out);
        self.phase = Phase::Running;
        self.log_configuration(log);
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        let refused =
            |m: String| ModelError::Discard(format!("{m}; the step from t = {t} s is refused"));
        if !self.fresh {
            // No input set since the last step: sample n with the inputs held. (`sample`
            // is only used while `fresh`, so overwriting it before a refusal is harmless.)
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
        self.desired = Some((t_next, next.desired));
        self.t = t_next;
        self.fresh = false;
        Ok(())
    }

    fn serialize(&self, out: &mut Vec<u8>) {
        crate::serial::write(self, out);
    }

    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        crate::serial::read(bytes)
            .map_err(|e| ModelError::Error(format!("not a controller FMU state: {e}")))
    }
}
