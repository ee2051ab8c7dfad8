//! The plant model behind the FMI `Model` trait: one CFT robot, eq. 2.2
//! `M(q) q̈ + C(q, q̇) q̇ + g(q) + f(q̇) = τ` with Appendix A and Table B.1 (from `cft-model`),
//! integrated over each communication step by [`crate::integrator`], with the encoder of
//! [`crate::encoder`] and the tool coordinates of eq. 4.1.
//!
//! State `x = [q; q̇]` (8 components, joint order q1, q2, q4, q5). The right-hand side is
//! written once, [`PlantModel::ode`]. A trial stage of the integrator that leaves the valid
//! model only makes it retry a shorter internal step. A step whose accepted trajectory
//! leaves the valid model (M not positive definite or a non-finite derivative at its start,
//! or at every trial down to the resolution of the time axis; an internal step that shrinks
//! to that resolution without meeting the tolerance) returns `ModelError::Terminal` (no
//! smaller step can repair it: fmi2Terminated becomes true), one whose tolerance cannot be
//! met within `max_substeps` returns `ModelError::Discard` (a smaller step may succeed);
//! both with a message naming the time, the joint and the cause, and the instance keeps the
//! state it had at the start of the step ([`refusal_is_terminal`]).

use cft_model::{Dynamics, MassFactor, Mat4, Parameters, Robot, Vec4};
use fmi_runtime::{EventUpdate, Experiment, InstanceContext, Log, Model, ModelError};
use model_description::binding::Num;
use model_description::{BaseType, Interface, ModelExchange};

use crate::ode::PlantOde;
use nalgebra::SVector;

use crate::encoder::{self, Encoder, Rng};
use crate::integrator::{Integrator, Method, Settings, StepError};
use crate::interface::*;

/// The plant state `[q; q̇]`.
pub type State = SVector<f64, 8>;

/// Joint names in state order, for messages.
pub use cft_model::JOINT_NAMES;

/// Why the right-hand side cannot be evaluated at a state.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum OdeError {
    /// M(q) is not positive definite: the model is not valid at `q`.
    #[error(
        "the mass matrix M(q) is not positive definite at q = {q:?} (smallest eigenvalue \
         {min_eig:.3e}, its eigenvector mostly along joint {joint}): the model is not valid there"
    )]
    NotPositiveDefinite { q: [f64; 4], min_eig: f64, joint: &'static str },
    /// The dynamics produced (or were given) a NaN or infinite value.
    #[error("non-finite {quantity} in the robot dynamics at q = {q:?}, qd = {qd:?}")]
    NonFinite { quantity: &'static str, q: [f64; 4], qd: [f64; 4] },
}

/// The user-settable parameters (everything the variable table calls a parameter).
#[derive(Clone, Debug, PartialEq)]
pub struct Settable {
    pub robot: i32,
    pub armature: [f64; 4],
    pub theta_scale: [f64; 32],
    pub q0: [f64; 4],
    pub qd0: [f64; 4],
    pub encoder: Encoder,
    pub noise_seed: i32,
    pub rel_tol: f64,
    pub abs_tol: f64,
    pub max_substeps: i32,
    pub integrator: Method,
}

impl Default for Settable {
    fn default() -> Self {
        Settable {
            robot: 1,
            armature: [-1.0; 4],
            theta_scale: [1.0; 32],
            q0: DEFAULT_Q0,
            qd0: [0.0; 4],
            encoder: Encoder { resolution: encoder::DEFAULT_RESOLUTION, noise_std: [0.0; 4] },
            noise_seed: 1,
            rel_tol: DEFAULT_REL_TOL,
            abs_tol: DEFAULT_ABS_TOL,
            max_substeps: DEFAULT_MAX_SUBSTEPS,
            integrator: DEFAULT_INTEGRATOR,
        }
    }
}

/// The outputs at the current communication point that are not functions of the state:
/// the encoder reading (it draws from the noise stream) and the step statistics. The
/// diagnostics (x_c, min_eig_M, energies) are computed from the state when they are read.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Outputs {
    pub q_meas: Vec4,
    pub rhs_evaluations: i32,
}

/// The last stage of the previous communication step, f(x_n, τ_{n−1}), and the LDLᵀ
/// factor of M(q_n): the next step's first stage f(x_n, τ_n) is this stage plus
/// [0; M(q_n)⁻¹(τ_n − τ_{n−1})], one triangular solve instead of an evaluation.
#[derive(Clone, Copy, Debug)]
pub struct LastStage {
    pub derivative: State,
    pub tau: Vec4,
    pub factor: MassFactor,
}

impl LastStage {
    /// f(x_n, τ) for the state the stage was evaluated at; `None` if it is not finite.
    pub fn with_inputs(&self, tau: &Vec4) -> Option<State> {
        let mut k = self.derivative;
        if *tau != self.tau {
            let dqdd = self.factor.solve(&(tau - self.tau));
            for i in 0..4 {
                k[4 + i] += dqdd[i];
            }
        }
        k.iter().all(|v| v.is_finite()).then_some(k)
    }
}

/// One plant instance: parameters, inputs, state, integrator and generator state.
#[derive(Clone, Debug)]
pub struct PlantModel {
    pub(crate) set: Settable,
    pub(crate) tau: Vec4,
    /// The tolerance of fmi2SetupExperiment, if the master gave one.
    pub(crate) experiment_tolerance: Option<f64>,
    /// Derived from `set`: Table B.1 × theta_scale, with the armature in effect.
    pub(crate) params: Parameters,
    /// `params` prepared for evaluation (cft-model's precomputed series).
    pub(crate) dynamics: Dynamics,
    pub(crate) x: State,
    pub(crate) integrator: Integrator,
    /// The previous step's last stage, `None` after a (re)start.
    pub(crate) last_stage: Option<LastStage>,
    pub(crate) rng: Rng,
    pub(crate) out: Outputs,
    /// Model Exchange: the Jacobians [A B] at the (x, τ) they were last computed at, so that
    /// the n + m directional derivatives an importer asks at one point cost one dual
    /// evaluation (not part of the FMU state: recomputed on demand).
    pub(crate) jacobians: std::cell::Cell<Option<(State, Vec4, crate::ode::Linearisation)>>,
}

/// Table B.1 × `theta_scale`, with the armature in effect (the robot's default where the
/// setting is negative).
pub fn derive_parameters(set: &Settable) -> Parameters {
    let robot = Robot::from_number(set.robot.into()).unwrap_or(Robot::One);
    let mut p = Parameters::table_b1(robot);
    for (theta, scale) in p.theta.iter_mut().zip(&set.theta_scale) {
        *theta *= scale;
    }
    for (a, setting) in p.armature.iter_mut().zip(&set.armature) {
        if *setting >= 0.0 {
            *a = *setting;
        }
    }
    p
}

/// Smallest eigenvalue of a symmetric 4×4 matrix and the index of the largest component of
/// its eigenvector (stack only).
pub fn min_eigen(m: &Mat4) -> (f64, usize) {
    let eig = nalgebra::SymmetricEigen::new(*m);
    let (k, &value) = eig
        .eigenvalues
        .iter()
        .enumerate()
        .min_by(|a, b| a.1.total_cmp(b.1))
        .expect("four eigenvalues");
    let v = eig.eigenvectors.column(k);
    let joint = v.iamax();
    (value, joint)
}

impl PlantModel {
    /// Store a parameter (settable only before initialization ends) and start over from the
    /// parameters.
    pub(crate) fn set_parameter(&mut self, store: impl FnOnce(&mut Settable)) {
        store(&mut self.set);
        self.restart();
    }

    /// A new instance with every variable at its start value.
    pub fn new() -> Self {
        let set = Settable::default();
        let params = derive_parameters(&set);
        let mut plant = PlantModel {
            tau: Vec4::zeros(),
            experiment_tolerance: None,
            dynamics: Dynamics::new(&params),
            params,
            x: State::zeros(),
            integrator: Integrator::new(set.integrator),
            last_stage: None,
            rng: Rng::from_seed(seed_of(set.noise_seed)),
            out: Outputs { q_meas: Vec4::zeros(), rhs_evaluations: 0 },
            jacobians: std::cell::Cell::new(None),
            set,
        };
        plant.restart();
        plant
    }

    /// The right-hand side `ẋ = [q̇; M⁻¹(τ − C q̇ − g − f)]` (eq. 2.2), the one definition
    /// used by the integrator, the tests and the benchmark.
    pub fn ode(&self, x: &State, tau: &Vec4) -> Result<State, OdeError> {
        self.ode_factored(x, tau).map(|(dx, _)| dx)
    }

    /// [`Self::ode`] and the LDLᵀ factor of M(q) it solved with.
    pub fn ode_factored(&self, x: &State, tau: &Vec4) -> Result<(State, MassFactor), OdeError> {
        crate::ode::rhs_factored(&self.dynamics, x, tau)
    }

    /// The parameters in effect.
    pub fn parameters(&self) -> &Parameters {
        &self.params
    }

    pub fn state(&self) -> &State {
        &self.x
    }

    pub fn q(&self) -> Vec4 {
        self.x.fixed_rows::<4>(0).into_owned()
    }

    pub fn qd(&self) -> Vec4 {
        self.x.fixed_rows::<4>(4).into_owned()
    }

    pub fn outputs(&self) -> &Outputs {
        &self.out
    }

    /// The last stage of the previous communication step, `None` after a (re)start.
    pub fn last_stage(&self) -> Option<&LastStage> {
        self.last_stage.as_ref()
    }

    /// M(q) at the current state (armature included).
    pub fn mass_matrix(&self) -> Mat4 {
        self.dynamics.mass_matrix(&cft_model::Trig::new(&self.q()))
    }

    /// The parameters in effect, prepared for evaluation.
    pub fn dynamics(&self) -> &Dynamics {
        &self.dynamics
    }

    /// The smallest eigenvalue of M(q) at the current state (output `min_eig_M`).
    pub fn min_eig_m(&self) -> f64 {
        cft_model::smallest_eigenvalue(&self.mass_matrix())
    }

    /// ½ q̇ᵀ M(q) q̇ at the current state (output `kinetic_energy`).
    pub fn kinetic_energy(&self) -> f64 {
        let qd = self.qd();
        0.5 * qd.dot(&(self.mass_matrix() * qd))
    }

    /// Kinetic plus potential energy at the current state (output `energy`).
    pub fn energy(&self) -> f64 {
        self.kinetic_energy() + cft_model::potential_energy(&self.params, &self.q())
    }

    /// The joint accelerations at the current state and inputs (eq. 2.2 solved for q̈,
    /// variable `qdd`): the Co-Simulation right-hand side where M(q) is positive definite;
    /// outside the valid model, the least-squares solution of the same equation (M(q)⁺ by
    /// SVD: the solution itself wherever M(q) is invertible), so that the value stays
    /// defined and finite for every state a master reads, saves or integrates past the
    /// event indicator's crossing (not finite only where the dynamics overflow).
    pub fn qdd(&self) -> Vec4 {
        match self.ode(&self.x, &self.tau) {
            Ok(dx) => dx.fixed_rows::<4>(4).into_owned(),
            Err(_) => {
                let (q, qd) = (self.q(), self.qd());
                let t = cft_model::terms(&self.params, &q, &qd);
                let rhs = self.tau - t.c_qd - t.g - t.f;
                let svd = t.m.svd(true, true);
                // Singular values below this are taken as zero (all of them for M = 0).
                let eps = (1e-14 * svd.singular_values.max()).max(f64::MIN_POSITIVE);
                // Not finite only for a state whose dynamics overflow (e.g. |qd| ~ 1e300): the
                // runtime refuses to hand out such a value, naming the variable.
                svd.solve(&rhs, eps).unwrap_or_else(|_| Vec4::repeat(f64::NAN))
            }
        }
    }

    /// The smallest LDLᵀ pivot of M(q) at the current state (variable `pivot_M`, the event
    /// indicator of Model Exchange).
    pub fn pivot_m(&self) -> f64 {
        self.dynamics.smallest_pivot(&self.q())
    }

    /// The tool coordinates of eq. 4.1 at the current state (output `x_c`).
    pub fn x_c(&self) -> Vec4 {
        cft_model::tool_coordinates(&self.q())
    }

    /// The integrator settings in force. Without an experiment tolerance: the parameters
    /// `rel_tol`, `abs_tol`. With one (fmi2SetupExperiment, toleranceDefined): `rel_tol` is
    /// that tolerance and `abs_tol` is scaled by the same factor, `abs_tol · tolerance /
    /// rel_tol` (with the defaults, abs_tol = rel_tol = tolerance).
    pub fn settings(&self) -> Settings {
        let (rel_tol, abs_tol) = match self.experiment_tolerance {
            Some(tol) => (tol, self.set.abs_tol * (tol / self.set.rel_tol)),
            None => (self.set.rel_tol, self.set.abs_tol),
        };
        Settings { rel_tol, abs_tol, max_substeps: self.set.max_substeps.max(1) as u32 }
    }

    /// Back to the start: derived parameters, x = [q0; qd0], a fresh generator and
    /// integrator, outputs without noise draw.
    fn restart(&mut self) {
        self.params = derive_parameters(&self.set);
        self.dynamics = Dynamics::new(&self.params);
        let mut x = State::zeros();
        x.fixed_rows_mut::<4>(0).copy_from(&Vec4::from(self.set.q0));
        x.fixed_rows_mut::<4>(4).copy_from(&Vec4::from(self.set.qd0));
        self.x = x;
        self.integrator = Integrator::new(self.set.integrator);
        self.last_stage = None;
        self.rng = Rng::from_seed(seed_of(self.set.noise_seed));
        self.sample(false);
        self.out.rhs_evaluations = 0;
    }

    /// The encoder reading at the current state; `draw` takes the next noise sample (the
    /// generator advances only when some noise_std is not zero: otherwise the sample would be
    /// multiplied by zero).
    fn sample(&mut self, draw: bool) {
        let q = self.q();
        let noisy = self.set.encoder.noise_std.iter().any(|&s| s != 0.0);
        let noise = if draw && noisy { self.rng.normal4() } else { [0.0; 4] };
        self.out.q_meas = self.set.encoder.read(&q, &noise);
    }

    /// A failed step as a message naming the time, the joint and the cause.
    fn describe_failure(&self, t: f64, h: f64, e: &StepError<OdeError>) -> String {
        let component = |c: usize| {
            let what = if c < 4 { "position" } else { "velocity" };
            format!("the {what} of joint {}", JOINT_NAMES[c % 4])
        };
        let cause = match e {
            StepError::Rhs { t, source } => format!("at t = {} s: {source}", Num(*t)),
            StepError::NonFinite { t, component: c } => {
                format!("at t = {} s: the derivative of {} is not finite", Num(*t), component(*c))
            }
            StepError::TooManySubsteps { t, max_substeps, h, component: c } => format!(
                "at t = {} s: the integrator tolerance cannot be met within max_substeps = \
                 {max_substeps} internal steps (last step size {h:.3e} s; largest error in {})",
                Num(*t),
                component(*c)
            ),
            StepError::StepTooSmall { t, h, component: c, state, .. } => {
                // Where the wall is, M(q) is close to losing positive definiteness (the
                // accelerations grow without bound as its smallest eigenvalue goes to 0).
                let q = Vec4::from_fn(|i, _| state.get(i).copied().unwrap_or(f64::NAN));
                let min_eig = cft_model::smallest_eigenvalue(
                    &self.dynamics.mass_matrix(&cft_model::Trig::new(&q)),
                );
                format!(
                    "at t = {} s: the internal step size fell to {h:.3e} s without meeting the \
                     tolerance (largest error in {}); the smallest eigenvalue of M(q) there is \
                     {min_eig:.3e}: the model is valid only while M(q) is positive definite",
                    Num(*t),
                    component(*c)
                )
            }
        };
        format!("{cause}; the state stays at t = {} s (step of {} s refused)", Num(t), Num(h))
    }
}

impl Default for PlantModel {
    fn default() -> Self {
        Self::new()
    }
}

/// Whether a refused step is one that no smaller step can repair
/// (`ModelError::Terminal`: fmi2Terminated becomes true):
///
/// - the accepted trajectory leaves the valid model: M(q) not positive definite or
///   non-finite dynamics (`Rhs`), or a non-finite derivative (`NonFinite`), at the start of
///   the step or in the trial stages of every internal step down to the resolution of the
///   time axis (a trial stage of a longer internal step only makes the integrator retry a
///   shorter one: robot 1 with tau = 0 is integrated over 0.4 s in one communication step
///   as in two of 0.2 s);
/// - the integrator shrank its own step, after rejecting steps of this call for their
///   error, to the resolution of the time axis without meeting the tolerance
///   (`StepTooSmall`). That wall is where the state is, not where the communication step
///   ends: a smaller communication step from the same point meets it at the same instant
///   (robot 1 with tau = 0 reaches it at t ≈ 0.6546 s, where M(q) is close to singular,
///   with communication steps of 5e-4, 1e-5 and 1e-6 s alike).
///
/// A tolerance that was not met within `max_substeps` internal steps (`TooManySubsteps`) is a
/// `ModelError::Discard`: a smaller communication step needs fewer of them and may succeed.
/// (A communication step no longer than the integrator's resolution is one internal step
/// and succeeds.)
pub fn refusal_is_terminal(e: &StepError<OdeError>) -> bool {
    match e {
        StepError::Rhs { .. } | StepError::NonFinite { .. } | StepError::StepTooSmall { .. } => {
            true
        }
        StepError::TooManySubsteps { .. } => false,
    }
}

/// The declared `[min, max]` of the parameter `rel_tol`, which an experiment tolerance
/// replaces (so it must lie in the same range).
fn rel_tol_range() -> (f64, f64) {
    let var = INTERFACE.lookup(BaseType::Real, VR_REL_TOL).map(|(var, _)| var);
    let (min, max) = var.map_or((None, None), |v| (v.min, v.max));
    (min.unwrap_or(f64::MIN_POSITIVE), max.unwrap_or(f64::MAX))
}

/// The tolerance of fmi2SetupExperiment (FMI 3.0: of fmi3EnterInitializationMode) replaces
/// `rel_tol`: it must lie in `rel_tol`'s declared range (a tolerance of 10 would run the
/// integrator with an error of the size of the state).
fn check_tolerance(tol: f64) -> Result<(), ModelError> {
    let (min, max) = rel_tol_range();
    if (min..=max).contains(&tol) {
        return Ok(());
    }
    Err(ModelError::Error(format!(
        "the experiment tolerance {} (fmi2SetupExperiment, fmi3EnterInitializationMode) \
         replaces rel_tol and must lie in rel_tol's range [{}, {}]",
        Num(tol),
        Num(min),
        Num(max)
    )))
}

fn seed_of(seed: i32) -> u64 {
    seed as u32 as u64
}

/// The one check of an instance's content, by the rules of the setters and of
/// fmi2ExitInitializationMode: used by both, and by every restored FMU state
/// ([`Model::validate_state`]), so that the three cannot drift apart.
///
/// - every parameter and input: finite, within its declared `[min, max]`, and within the
///   model's own rule (the bindings of `interface.rs`);
/// - the experiment tolerance, if any: within `rel_tol`'s declared range, which it
///   replaces (as fmi2EnterInitializationMode requires, [`check_tolerance`]);
/// - the state x = [q; q̇], the kept last stage and the integrator's carried step: finite
///   (the step > 0); the step statistics: not negative;
/// - every derived quantity finite ([`check_derived`]).
fn validate(p: &PlantModel) -> Result<(), ModelError> {
    let refuse = |why: String| Err(ModelError::Error(why));
    if let Some(why) = model_description::binding::first_refusal(&INTERFACE, &REAL, &INTEGER, p) {
        return refuse(why);
    }
    if let Some(tol) = p.experiment_tolerance {
        check_tolerance(tol)?;
    }
    if let Some(c) = p.x.iter().position(|x| !x.is_finite()) {
        let what = if c < 4 { "position" } else { "velocity" };
        return refuse(format!(
            "the {what} of joint {} is {}: the state must be finite",
            JOINT_NAMES[c % 4],
            Num(p.x[c])
        ));
    }
    if let Some(stage) = &p.last_stage {
        let finite = stage.derivative.iter().chain(stage.tau.iter()).all(|x| x.is_finite());
        if !finite {
            return refuse("the kept last stage of the previous step is not finite".into());
        }
    }
    if let Some(h) = p.integrator.carried_step()
        && !(h.is_finite() && h > 0.0)
    {
        return refuse(format!("the integrator's carried step {} must be finite and > 0", Num(h)));
    }
    if p.out.rhs_evaluations < 0 {
        return refuse(format!("rhs_evaluations = {} must be >= 0", p.out.rhs_evaluations));
    }
    check_derived(p)
}

/// The parameter ranges of the variable table keep everything derived from them finite;
/// this is the safety net: a derived quantity (every Real the model computes, from the
/// table: `model_description::binding::first_non_finite`) that is not finite refuses the
/// initialization (or the restored state), naming it (rather than a later fmi2GetReal).
fn check_derived(p: &PlantModel) -> Result<(), ModelError> {
    match model_description::binding::first_non_finite(&INTERFACE, &REAL, p) {
        None => Ok(()),
        Some(name) => Err(ModelError::Error(format!(
            "the parameters and the state give a non-finite {name}: refused"
        ))),
    }
}

fn domain_error(what: &str) -> ModelError {
    ModelError::Error(what.to_string())
}

impl Model for PlantModel {
    const INTERFACE: &'static Interface = &INTERFACE;

    fn instantiate(_context: &InstanceContext) -> Result<Self, ModelError> {
        Ok(PlantModel::new())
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
        unreachable!("the plant has no Boolean variable (vr {vr})")
    }

    fn get_string(&self, vr: u32) -> &str {
        unreachable!("the plant has no String variable (vr {vr})")
    }

    #[inline]
    fn set_real(&mut self, vr: u32, value: f64) -> Result<(), ModelError> {
        REAL[vr as usize].store(self, value, &INTERFACE, ModelError::Error)
    }

    #[inline]
    fn set_integer(&mut self, vr: u32, value: i32) -> Result<(), ModelError> {
        INTEGER[vr as usize].store(self, value, &INTERFACE, ModelError::Error)
    }

    fn set_boolean(&mut self, vr: u32, _value: bool) -> Result<(), ModelError> {
        Err(domain_error(&format!("the plant has no Boolean variable (vr {vr})")))
    }

    /// `values_set` is the default one (it never refuses), so a call can be refused only
    /// by a setter (`Slot::store`): a Real's by its binding's domain, an Integer's by its
    /// declared range, which the runtime has checked already, and either for want of a
    /// setter, which only a variable has that the master may never set (the bindings are
    /// checked for that at compile time) and the runtime refuses first. The inputs `tau`
    /// have no domain: setting them needs no roll-back.
    #[inline]
    fn may_refuse(ty: BaseType, vr: u32) -> bool {
        match ty {
            BaseType::Real => REAL.get(vr as usize).is_none_or(|s| s.domain.is_some()),
            BaseType::Integer => INTEGER.get(vr as usize).is_none(),
            BaseType::Boolean | BaseType::String => true,
        }
    }

    fn set_string(&mut self, vr: u32, _value: &str) -> Result<(), ModelError> {
        Err(domain_error(&format!("the plant has no String variable (vr {vr})")))
    }

    fn check_experiment(experiment: &Experiment) -> Result<(), String> {
        match experiment.tolerance {
            Some(tol) => check_tolerance(tol).map_err(|e| e.to_string()),
            None => Ok(()),
        }
    }

    fn enter_initialization(
        &mut self,
        experiment: &Experiment,
        log: &mut dyn Log,
    ) -> Result<(), ModelError> {
        if let Some(tol) = experiment.tolerance {
            check_tolerance(tol)?;
        }
        self.experiment_tolerance = experiment.tolerance;
        if experiment.tolerance.is_some() {
            let s = self.settings();
            log.model(&format!(
                "integrator: tolerance from the experiment (fmi2SetupExperiment, \
                 fmi3EnterInitializationMode): rel_tol = {:e}, abs_tol = {:e} \
                 (parameters rel_tol = {:e}, abs_tol = {:e})",
                s.rel_tol, s.abs_tol, self.set.rel_tol, self.set.abs_tol
            ));
        }
        Ok(())
    }

    fn exit_initialization(&mut self, log: &mut dyn Log) -> Result<(), ModelError> {
        self.restart();
        self.sample(true);
        validate(self)?;
        let min_eig = self.min_eig_m();
        if min_eig <= 0.0 {
            log.warning(&format!(
                "M(q0) is not positive definite (smallest eigenvalue {min_eig:.3e}; armature in \
                 effect {:?}): the model is not valid at the start and the first step will be \
                 refused",
                self.params.armature
            ));
        }
        Ok(())
    }

    fn do_step(&mut self, t: f64, h: f64, _log: &mut dyn Log) -> Result<(), ModelError> {
        let settings = self.settings();
        let tau = self.tau;
        let mut x = self.x;
        let mut integrator = self.integrator;
        let first = self.last_stage.as_ref().and_then(|s| s.with_inputs(&tau));
        let mut factor = None;
        let result = integrator.integrate(
            |_t, y: &State| {
                let (dx, m_factor) = self.ode_factored(y, &tau)?;
                factor = Some(m_factor);
                Ok(dx)
            },
            t,
            t + h,
            &mut x,
            first,
            &settings,
        );
        match result {
            Ok(stats) => {
                self.x = x;
                self.integrator = integrator;
                // The last evaluation of a successful call is its last stage, at x(t + h).
                self.last_stage =
                    factor.map(|factor| LastStage { derivative: stats.last_stage, tau, factor });
                self.sample(true);
                self.out.rhs_evaluations = stats.evaluations as i32;
                Ok(())
            }
            Err(e) => {
                let message = self.describe_failure(t, h, &e);
                Err(if refusal_is_terminal(&e) {
                    ModelError::Terminal(message)
                } else {
                    ModelError::Discard(message)
                })
            }
        }
    }

    fn serialize(&self, out: &mut Vec<u8>) {
        crate::serial::write(self, out);
    }

    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        crate::serial::read(bytes).map_err(|e| ModelError::Error(format!("plant state: {e}")))
    }

    fn validate_state(&self) -> Result<(), ModelError> {
        validate(self).map_err(|e| ModelError::Error(format!("the FMU state is refused: {e}")))
    }

    // --- Model Exchange (crate::model_exchange) -------------------------------------------

    const MODEL_EXCHANGE: Option<&'static ModelExchange> =
        Some(&crate::model_exchange::MODEL_EXCHANGE);

    fn continuous_states(&self, x: &mut [f64]) {
        x.copy_from_slice(self.x.as_slice());
    }

    fn set_continuous_states(&mut self, x: &[f64]) -> Result<(), ModelError> {
        self.x.copy_from_slice(x);
        // The state moved from outside the integrator: no stage of it can be reused, and
        // the encoder reads the new q (without a noise draw, see crate::model_exchange).
        self.last_stage = None;
        self.sample(false);
        Ok(())
    }

    /// Where M(q) is positive definite, the Co-Simulation right-hand side bit for bit.
    /// Beyond the valid model (the event indicator has crossed zero), eq. 2.2 solved in the
    /// least-squares sense ([`PlantModel::qdd`]): the importer's solver evaluates a little
    /// past the crossing to locate it, and the event update then ends the run. A
    /// non-finite value is refused with `Discard`, naming the joint.
    fn derivatives(&self, dx: &mut [f64]) -> Result<(), ModelError> {
        let f = match PlantOde::of(self).derivatives(&self.x, &self.tau) {
            Ok(f) => f,
            Err(crate::ode::EvalError::Refused(OdeError::NotPositiveDefinite { .. })) => {
                let mut f = self.x;
                f.fixed_rows_mut::<4>(0).copy_from(&self.qd());
                f.fixed_rows_mut::<4>(4).copy_from(&self.qdd());
                if let Some(k) = f.iter().position(|v| !v.is_finite()) {
                    return Err(ModelError::Discard(format!(
                        "the dynamics overflow at q = {:?}: the acceleration of joint {} is {}",
                        self.q().as_slice(),
                        JOINT_NAMES[k % 4],
                        f[k]
                    )));
                }
                f
            }
            Err(e) => return Err(ModelError::Discard(e.to_string())),
        };
        dx.copy_from_slice(f.as_slice());
        Ok(())
    }

    fn event_indicators(&self, z: &mut [f64]) -> Result<(), ModelError> {
        let indicators = PlantOde::of(self)
            .event_indicators(&self.x)
            .map_err(|e| ModelError::Discard(e.to_string()))?;
        z.copy_from_slice(&indicators);
        Ok(())
    }

    fn update_discrete_states(&mut self, _t: f64, _log: &mut dyn Log) -> EventUpdate {
        EventUpdate {
            terminate: PlantOde::of(self).leaves_valid_model(&self.x).map(|e| e.to_string()),
            next_event_time: None,
        }
    }

    fn completed_integrator_step(&mut self) -> Option<String> {
        PlantOde::of(self).leaves_valid_model(&self.x).map(|e| e.to_string())
    }

    fn directional_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Result<(), ModelError> {
        let (mut dx, mut dtau) = (State::zeros(), Vec4::zeros());
        for (&vr, &s) in knowns.iter().zip(seed) {
            match Known::of(vr)? {
                Known::State(i) => dx[i] += s,
                Known::Input(i) => dtau[i] += s,
            }
        }
        // Only what the unknowns need: the accelerations' derivative (one dual evaluation of
        // the dynamics) and the outputs' (∂y/∂x, with an eigen decomposition of M).
        let (mut accelerations, mut outputs) = (false, false);
        for &vr in unknowns {
            match Unknown::of(vr)? {
                Unknown::State(_) => {}
                Unknown::Acceleration(_) => accelerations = true,
                Unknown::Output(_) => outputs = true,
            }
        }
        let ode = PlantOde::of(self);
        let jv = match accelerations {
            true => {
                let lin = match self.jacobians.get() {
                    Some((x, tau, lin)) if x == self.x && tau == self.tau => lin,
                    _ => {
                        let lin = ode
                            .jacobian(&self.x, &self.tau)
                            .map_err(|e| ModelError::Discard(e.to_string()))?;
                        self.jacobians.set(Some((self.x, self.tau, lin)));
                        lin
                    }
                };
                lin.a * dx + lin.b * dtau
            }
            false => State::zeros(),
        };
        let dy = match outputs {
            true => ode.output_directional(&self.x, &dx),
            false => crate::ode::Outputs::zeros(),
        };
        for (out, &vr) in sensitivity.iter_mut().zip(unknowns) {
            *out = match Unknown::of(vr)? {
                Unknown::State(i) => dx[i],
                Unknown::Acceleration(i) => jv[4 + i],
                Unknown::Output(k) => dy[k],
            };
        }
        Ok(())
    }

    fn adjoint_derivative(
        &self,
        unknowns: &[u32],
        knowns: &[u32],
        seed: &[f64],
        sensitivity: &mut [f64],
    ) -> Result<(), ModelError> {
        let (mut w_x, mut w_f, mut w_y) =
            (State::zeros(), State::zeros(), crate::ode::Outputs::zeros());
        let (mut accelerations, mut outputs) = (false, false);
        for (&vr, &s) in unknowns.iter().zip(seed) {
            match Unknown::of(vr)? {
                Unknown::State(i) => w_x[i] += s,
                Unknown::Acceleration(i) => {
                    w_f[4 + i] += s;
                    accelerations = true;
                }
                Unknown::Output(k) => {
                    w_y[k] += s;
                    outputs = true;
                }
            }
        }
        let ode = PlantOde::of(self);
        let (a_w, b_w) = match accelerations {
            true => ode
                .adjoint(&self.x, &self.tau, &w_f)
                .map_err(|e| ModelError::Discard(e.to_string()))?,
            false => (State::zeros(), Vec4::zeros()),
        };
        let c_w = match outputs {
            true => ode.output_adjoint(&self.x, &w_y),
            false => State::zeros(),
        };
        for (out, &vr) in sensitivity.iter_mut().zip(knowns) {
            *out = match Known::of(vr)? {
                Known::State(i) => w_x[i] + a_w[i] + c_w[i],
                Known::Input(i) => b_w[i],
            };
        }
        Ok(())
    }
}

/// The name of a Real value reference, e.g. `q[2]` (for messages).
fn real_name(vr: u32) -> String {
    INTERFACE.lookup(BaseType::Real, vr).map_or_else(|| vr.to_string(), |(v, e)| v.element_name(e))
}

/// A known of a directional or adjoint derivative: an element of the state `x = (q, qd)`
/// or of the input `tau`.
enum Known {
    State(usize),
    Input(usize),
}

impl Known {
    fn of(vr: u32) -> Result<Known, ModelError> {
        let element = |first: u32| (first..first + 4).contains(&vr).then(|| (vr - first) as usize);
        if let Some(i) = element(VR_Q) {
            Ok(Known::State(i))
        } else if let Some(i) = element(VR_QD) {
            Ok(Known::State(4 + i))
        } else if let Some(i) = element(VR_TAU) {
            Ok(Known::Input(i))
        } else {
            Err(ModelError::Error(format!(
                "{} is no known of a derivative: the knowns are the continuous states q, qd and \
                 the inputs tau",
                real_name(vr)
            )))
        }
    }
}

/// An unknown of a directional or adjoint derivative: an element of the state `x = (q,
/// qd)` (the outputs q and qd, and qd as the derivative of q: ∂x_i/∂x = e_i, ∂x_i/∂τ = 0),
/// of the state derivative `qdd`, or another output of [`crate::ode::OUTPUT_NAMES`] (x_c,
/// min_eig_M, energy, kinetic_energy, by their index there).
enum Unknown {
    State(usize),
    Acceleration(usize),
    Output(usize),
}

impl Unknown {
    fn of(vr: u32) -> Result<Unknown, ModelError> {
        let within = |first: u32, n: u32| (first..first + n).contains(&vr).then(|| vr - first);
        if let Some(i) = within(VR_Q, 4) {
            return Ok(Unknown::State(i as usize));
        }
        if let Some(i) = within(VR_QD, 4) {
            return Ok(Unknown::State(4 + i as usize));
        }
        // The other outputs of crate::ode::OUTPUT_NAMES, by their value references.
        let outputs =
            [(VR_X_C, 4, 8), (VR_MIN_EIG_M, 1, 12), (VR_ENERGY, 1, 13), (VR_KINETIC_ENERGY, 1, 14)];
        if let Some(i) = within(VR_QDD, 4) {
            return Ok(Unknown::Acceleration(i as usize));
        }
        match outputs.iter().find_map(|&(first, n, at)| within(first, n).map(|i| at + i as usize)) {
            Some(k) => Ok(Unknown::Output(k)),
            None => Err(ModelError::Error(format!(
                "{} has no derivative here: the unknowns are qdd (the derivative of qd), qd \
                 (that of q) and the outputs q, x_c, min_eig_M, energy, kinetic_energy",
                real_name(vr)
            ))),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_unknowns_of_a_derivative_are_the_ode_outputs_by_name_and_the_accelerations() {
        let mut outputs = vec![];
        for vr in 0..INTERFACE.count(BaseType::Real) as u32 {
            match Unknown::of(vr) {
                Ok(Unknown::State(k)) | Ok(Unknown::Output(k)) => {
                    assert_eq!(real_name(vr), crate::ode::OUTPUT_NAMES[k]);
                    outputs.push(k);
                }
                Ok(Unknown::Acceleration(i)) => {
                    assert_eq!(real_name(vr), format!("qdd[{}]", i + 1))
                }
                Err(_) => {}
            }
        }
        assert_eq!(outputs, (0..crate::ode::NY).collect::<Vec<_>>());
    }
}
