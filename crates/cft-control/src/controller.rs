//! The sampled controller: a pure [`Controller::compute`] and a state-advancing
//! [`Controller::commit`] per sample.
//!
//! Timing: at sample t_n the controller receives the positions measured at t_n
//! ([`Inputs`]) and computes τ_n (and every diagnostic) from them and from its memories;
//! τ_n is applied over [t_n, t_n + h). `commit(t_n, h, ..)` then advances the memories to
//! t_{n+1} = t_n + h: the estimator channels (difference memories, filter or observer
//! states, see [`crate::velocity`]), θ̂_{n+1} = θ̂_n + h θ̂̇_n ([`crate::adaptation`]),
//! the error-index accumulators ([`crate::error_index`]) and the time. `compute` assumes
//! it is called at t_{n+1} = t_n + h of the last commit; the differences use that h.
//!
//! Neighbours (any number, no redesign): the input is the sum S = Σ_j q_j of the n
//! neighbours' measured positions and n itself. Every coupling term is linear in the
//! neighbours (Σ_j (q_i − q_j) = n q_i − S, and the estimators are linear), so the sum is
//! all the controller needs, and it stays fixed-size. A leader–follower pair uses n = 1
//! (the leader's position) on the follower and n = 0 (or anything, it is ignored) on the
//! leader. If n changes between samples, the neighbour channel restarts as at a first
//! sample (its history belongs to a different sum).
//!
//! Allocation-free: every type is fixed-size; `compute` and `commit` do not allocate.

use cft_model::Vec4;

use crate::adaptation::{Theta, adaptation_error, euler_step, theta_dot};
use crate::config::{Config, ConfigError, FirstSample};
use crate::error_index::{ErrorAccumulator, ErrorIndices};
use crate::law::{Gains, torque};
use crate::reference::{Desired, Measured, reference};
use crate::schedule::KSchedule;
use crate::velocity::{Channel, Estimate};

/// The measurements at one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Inputs {
    /// The own measured position q_i = (q1, q2, q4, q5).
    pub q: Vec4,
    /// Σ_j q_j over the neighbours.
    pub neighbours_sum: Vec4,
    /// The number of neighbours n.
    pub n_neighbours: u32,
}

impl Inputs {
    /// A robot without neighbours.
    pub fn alone(q: Vec4) -> Self {
        Self { q, neighbours_sum: Vec4::zeros(), n_neighbours: 0 }
    }

    /// A robot with neighbours at `others`.
    pub fn with_neighbours(q: Vec4, others: &[Vec4]) -> Self {
        Self {
            q,
            neighbours_sum: others.iter().sum(),
            n_neighbours: u32::try_from(others.len()).unwrap_or(u32::MAX),
        }
    }
}

/// τ and every diagnostic signal of one sample.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Outputs {
    /// The torque / force to apply over [t_n, t_n + h).
    pub tau: Vec4,
    /// The weight k(t_n) in use (0 for a leader; the schedule's value otherwise).
    pub k: f64,
    /// q_d, q̇_d, q̈_d (Table 4.1).
    pub desired: Desired,
    /// q_r, its derivatives, s, ṡ, e_ii, e_sync.
    pub reference: crate::reference::Reference,
    /// ż = ṡ + Λ s (5.5).
    pub z_dot: Vec4,
    /// The own estimate: position, q̇_i, q̈_i.
    pub own: Estimate,
    /// The neighbours'-sum estimate: S, Ṡ, S̈.
    pub neighbours: Estimate,
    /// M a + C v' as applied (rows of PD joints zero).
    pub feedforward: Vec4,
    /// g(q) as applied.
    pub gravity: Vec4,
    /// F̂ = W θ̂ as applied (rows of PD joints zero).
    pub friction_hat: Vec4,
    /// θ̂_n used in τ_n.
    pub theta_hat: Theta,
    /// θ̂̇_n (zero for non-adaptive joints).
    pub theta_hat_dot: Theta,
    /// The error indices over the samples committed so far.
    pub indices: ErrorIndices,
}

/// The input-independent part of [`Outputs`] at one sample ([`Controller::state_outputs`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StateOutputs {
    /// q_d, q̇_d, q̈_d (Table 4.1), as in [`Outputs::desired`].
    pub desired: Desired,
    /// k(t), as in [`Outputs::k`].
    pub k: f64,
    /// θ̂ for the sample, as in [`Outputs::theta_hat`].
    pub theta_hat: Theta,
    /// The error indices over the samples committed so far, as in [`Outputs::indices`].
    pub indices: ErrorIndices,
}

/// The controller of one robot. `Clone` + `PartialEq`: a clone is a complete snapshot of
/// the state (for FMU-state get/set).
#[derive(Debug, Clone, PartialEq)]
pub struct Controller {
    config: Config,
    /// `config.params` prepared for evaluation (cft-model's precomputed series).
    dynamics: cft_model::Dynamics,
    own: Channel,
    neighbours: Channel,
    n_last: u32,
    theta_hat: Theta,
    errors: ErrorAccumulator,
    h_last: f64,
    t_last: Option<f64>,
    samples: u64,
}

impl Controller {
    /// A controller at its initial state (θ̂ = θ̂(0), no history).
    pub fn new(config: Config) -> Result<Self, ConfigError> {
        config.validate()?;
        let theta_hat = config.initial_theta_hat();
        let errors = ErrorAccumulator::new(config.window);
        Ok(Self {
            dynamics: cft_model::Dynamics::new(&config.params),
            config,
            own: Channel::default(),
            neighbours: Channel::default(),
            n_last: 0,
            theta_hat,
            errors,
            h_last: 0.0,
            t_last: None,
            samples: 0,
        })
    }

    /// Back to the initial state.
    pub fn reset(&mut self) {
        self.own.reset();
        self.neighbours.reset();
        self.n_last = 0;
        self.theta_hat = self.config.initial_theta_hat();
        self.errors = ErrorAccumulator::new(self.config.window);
        self.h_last = 0.0;
        self.t_last = None;
        self.samples = 0;
    }

    /// τ and the diagnostics for the sample at `t` (pure).
    pub fn compute(&self, t: f64, inputs: &Inputs) -> Outputs {
        self.compute_with(t, &self.desired_at(t), inputs)
    }

    /// The desired trajectory sample q_d(t), q̇_d(t), q̈_d(t) of the configuration (pure; the
    /// one [`Controller::compute`] uses).
    pub fn desired_at(&self, t: f64) -> Desired {
        crate::reference::desired_at(&self.config.trajectory, t)
    }

    /// The weight k(t) in use (0 for a leader, the schedule's value otherwise).
    pub fn k_at(&self, t: f64) -> f64 {
        match self.config.coupling {
            crate::reference::Coupling::Leader => 0.0,
            _ => self.config.k.at(t),
        }
    }

    /// [`Controller::compute`] with the desired-trajectory sample given: `desired` must be
    /// [`Controller::desired_at`]`(t)` (e.g. kept from [`Controller::state_outputs`] at the
    /// same `t`), and then the result is bit for bit `compute(t, inputs)`.
    pub fn compute_with(&self, t: f64, desired: &Desired, inputs: &Inputs) -> Outputs {
        let cfg = &self.config;
        let desired = *desired;
        let n = inputs.n_neighbours;
        let nf = f64::from(n);
        let (v0, a0) = match cfg.first_sample {
            FirstSample::Trajectory => (desired.qd, desired.qdd),
            FirstSample::Zero => (Vec4::zeros(), Vec4::zeros()),
        };
        let h = self.h_last;
        let own = self.own.estimate(&cfg.estimator, &inputs.q, h, (&v0, &a0));
        let fresh = Channel::default();
        let nb_channel = if n == self.n_last { &self.neighbours } else { &fresh };
        let neighbours = nb_channel.estimate(
            &cfg.estimator,
            &inputs.neighbours_sum,
            h,
            (&(v0 * nf), &(a0 * nf)),
        );
        let k = self.k_at(t);
        let measured = Measured { q: inputs.q, own, n, sum: inputs.neighbours_sum, neighbours };
        let r = reference(cfg.coupling, k, &desired, &measured);
        let signals = cfg.law.signals(&own.vel, &r, &desired);
        let gains = Gains { kp: cfg.kp, kd: cfg.kd };
        let tq =
            torque(&self.dynamics, &cfg.modes, &gains, &inputs.q, &signals, &r, &self.theta_hat);
        let z_dot = adaptation_error(true, &r.s, &r.sd, &cfg.lambda);
        let eps = adaptation_error(signals.adapt_with_z, &r.s, &r.sd, &cfg.lambda);
        let theta_hat_dot = theta_dot(&tq.regressor, &cfg.gamma, &eps, &cfg.modes);
        Outputs {
            tau: tq.tau,
            k,
            desired,
            reference: r,
            z_dot,
            own,
            neighbours,
            feedforward: tq.feedforward,
            gravity: tq.gravity,
            friction_hat: tq.friction_hat,
            theta_hat: self.theta_hat,
            theta_hat_dot,
            indices: self.errors.indices(),
        }
    }

    /// Advance the memories from sample `t` to `t + h`, with the `inputs` and the
    /// `outputs` of `compute(t, inputs)`.
    pub fn commit(&mut self, t: f64, h: f64, inputs: &Inputs, outputs: &Outputs) {
        let est = &self.config.estimator;
        self.own.commit(est, &inputs.q, &outputs.own, h);
        if inputs.n_neighbours != self.n_last {
            self.neighbours.reset();
        }
        self.neighbours.commit(est, &inputs.neighbours_sum, &outputs.neighbours, h);
        self.n_last = inputs.n_neighbours;
        self.theta_hat = euler_step(&self.theta_hat, &outputs.theta_hat_dot, h);
        let r = &outputs.reference;
        self.errors.add(t, h, &r.s, &r.e, &r.e_sync);
        self.h_last = h;
        self.t_last = Some(t);
        self.samples += 1;
    }

    /// The outputs at `t` that do not depend on the inputs — θ̂, the desired-trajectory
    /// sample, k(t), the error indices — without the control law: bit for bit the same
    /// fields of `compute(t, inputs)` for any inputs. Costs one trajectory evaluation.
    pub fn state_outputs(&self, t: f64) -> StateOutputs {
        StateOutputs {
            desired: self.desired_at(t),
            k: self.k_at(t),
            theta_hat: self.theta_hat,
            indices: self.errors.indices(),
        }
    }

    /// `compute` then `commit`; returns the outputs of the sample at `t`.
    pub fn step(&mut self, t: f64, h: f64, inputs: &Inputs) -> Outputs {
        let out = self.compute(t, inputs);
        self.commit(t, h, inputs, &out);
        out
    }

    /// The configuration.
    pub fn config(&self) -> &Config {
        &self.config
    }

    /// Replaces the weight k(t) and keeps everything else, memories included: equal to
    /// `Controller::from_state` with the configuration's `k` replaced. Nothing needs
    /// validating again (a [`KSchedule`] is valid by construction; `Config::validate` does
    /// not depend on k), so a master may change k at every sample; a full rebuild validates
    /// the trajectory at 2000 points.
    pub fn set_k(&mut self, k: KSchedule) {
        self.config.k = k;
    }

    /// The current θ̂ (the one the next `compute` uses).
    pub fn theta_hat(&self) -> &Theta {
        &self.theta_hat
    }

    /// The error indices over the samples committed so far.
    pub fn indices(&self) -> ErrorIndices {
        self.errors.indices()
    }

    /// The time of the last committed sample (`None` before the first).
    pub fn last_time(&self) -> Option<f64> {
        self.t_last
    }

    /// The number of committed samples.
    pub fn samples(&self) -> u64 {
        self.samples
    }
}

/// Everything a [`Controller`] remembers between samples, as plain values (its
/// configuration aside), to save and restore it bit for bit (FMU states) or to carry the
/// memories over to a changed configuration (a tunable k). Added for `fmu-controller`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerState {
    /// The own-position estimator channel.
    pub own: crate::velocity::ChannelMemory,
    /// The neighbours'-sum estimator channel.
    pub neighbours: crate::velocity::ChannelMemory,
    /// The number of neighbours of the last committed sample.
    pub n_last: u32,
    /// θ̂ for the next sample.
    pub theta_hat: Theta,
    /// The error-index accumulators.
    pub errors: crate::error_index::AccumulatorSums,
    /// The step of the last commit (used by the next differences).
    pub h_last: f64,
    /// The time of the last committed sample (NaN before the first).
    pub t_last: f64,
    /// The number of committed samples.
    pub samples: u64,
}

impl Controller {
    /// The memories.
    pub fn state(&self) -> ControllerState {
        ControllerState {
            own: self.own.memory(),
            neighbours: self.neighbours.memory(),
            n_last: self.n_last,
            theta_hat: self.theta_hat,
            errors: self.errors.sums(),
            h_last: self.h_last,
            t_last: self.t_last.unwrap_or(f64::NAN),
            samples: self.samples,
        }
    }

    /// Put back memories taken with [`Controller::state`] from this controller (same
    /// configuration), e.g. to undo a `commit` whose result was refused. No validation.
    pub fn restore_state(&mut self, state: &ControllerState) {
        self.own = Channel::from_memory(&state.own);
        self.neighbours = Channel::from_memory(&state.neighbours);
        self.n_last = state.n_last;
        self.theta_hat = state.theta_hat;
        self.errors = ErrorAccumulator::from_sums(&state.errors);
        self.h_last = state.h_last;
        self.t_last = Some(state.t_last).filter(|t| !t.is_nan());
        self.samples = state.samples;
    }

    /// A controller for `config` with the memories `state` (the inverse of
    /// [`Controller::state`] for the same configuration). The error accumulators keep the
    /// window stored in `state`.
    pub fn from_state(config: Config, state: &ControllerState) -> Result<Self, ConfigError> {
        config.validate()?;
        Ok(Self {
            dynamics: cft_model::Dynamics::new(&config.params),
            config,
            own: Channel::from_memory(&state.own),
            neighbours: Channel::from_memory(&state.neighbours),
            n_last: state.n_last,
            theta_hat: state.theta_hat,
            errors: ErrorAccumulator::from_sums(&state.errors),
            h_last: state.h_last,
            t_last: Some(state.t_last).filter(|t| !t.is_nan()),
            samples: state.samples,
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::adaptation::Theta;
    use crate::law::{JointMode, Law};
    use crate::reference::Coupling;
    use crate::schedule::KSchedule;
    use cft_model::{Mat4, Robot, Trig};

    const H: f64 = 0.5e-3;

    #[test]
    fn set_k_equals_a_rebuild_from_the_state_with_the_new_k() {
        let mut ctrl = Controller::new(Config::chapter4(Robot::One)).unwrap();
        let d = Config::chapter4(Robot::One).trajectory;
        for n in 0..50 {
            let t = n as f64 * H;
            let q = crate::reference::desired_at(&d, t).q + Vec4::repeat(1e-3 * (n as f64).sin());
            ctrl.step(t, H, &Inputs::with_neighbours(q, &[q * 0.999]));
        }
        for k in [KSchedule::constant(0.37), KSchedule::section_4_2()] {
            let mut config = ctrl.config().clone();
            config.k = k;
            let rebuilt = Controller::from_state(config, &ctrl.state()).unwrap();
            let mut fast = ctrl.clone();
            fast.set_k(k);
            assert_eq!(fast, rebuilt);
        }
    }

    /// Own and neighbour positions at samples 0, 1, 2: the trajectory plus offsets.
    fn positions(ctrl: &Controller) -> [(Vec4, Vec4); 3] {
        let d = |t: f64| ctrl.compute(t, &Inputs::alone(Vec4::zeros())).desired.q;
        let own = [
            Vec4::new(1e-3, -2e-3, 3e-3, -1e-3),
            Vec4::new(1.2e-3, -2.1e-3, 2.7e-3, -0.8e-3),
            Vec4::new(1.3e-3, -2.3e-3, 2.6e-3, -0.4e-3),
        ];
        let nb = [
            Vec4::new(-1e-3, 1e-3, -2e-3, 2e-3),
            Vec4::new(-0.9e-3, 1.2e-3, -2.2e-3, 1.9e-3),
            Vec4::new(-0.7e-3, 1.1e-3, -2.5e-3, 1.7e-3),
        ];
        std::array::from_fn(|n| {
            let t = n as f64 * H;
            (d(t) + own[n], d(t) + nb[n])
        })
    }

    /// Runs samples 0 and 1, returns the outputs of sample 2 and its inputs.
    fn third_sample(ctrl: &mut Controller, pos: &[(Vec4, Vec4); 3]) -> (Outputs, Theta) {
        let mut theta = ctrl.theta_hat().to_owned();
        for (n, (q, qj)) in pos.iter().take(2).enumerate() {
            let out = ctrl.step(n as f64 * H, H, &Inputs::with_neighbours(*q, &[*qj]));
            theta += out.theta_hat_dot * H;
        }
        let (q, qj) = pos[2];
        (ctrl.compute(2.0 * H, &Inputs::with_neighbours(q, &[qj])), theta)
    }

    /// τ and θ̂̇ at sample 2 computed by hand from the positions, eqs. 3.2–3.6, 3.15,
    /// 5.5–5.11, with backward differences.
    fn by_hand(cfg: &Config, pos: &[(Vec4, Vec4); 3], out: &Outputs) -> (Vec4, Theta) {
        let diff = |a: Vec4, b: Vec4| (a - b) / H;
        let (q0, j0) = pos[0];
        let (q1, j1) = pos[1];
        let (q, qj) = pos[2];
        let (v, vj) = (diff(q, q1), diff(qj, j1));
        let (a, aj) = (diff(v, diff(q1, q0)), diff(vj, diff(j1, j0)));
        let d = out.desired;
        let k = cfg.k.at(2.0 * H);
        let (q_r, qd_r, qdd_r) = match cfg.coupling {
            Coupling::Mutual => (d.q - (q - qj) * k, d.qd - (v - vj) * k, d.qdd - (a - aj) * k),
            Coupling::Leader => (d.q, d.qd, d.qdd),
            Coupling::Follower => (qj, vj, aj),
        };
        let s = q - q_r;
        let sd = v - qd_r;
        let z = sd + cfg.lambda.component_mul(&s);
        let (acc, carg, cvec, vf, eps) = match cfg.law {
            Law::Chapter3 => (qdd_r, v, qd_r, v, sd),
            Law::RobustQr => (qdd_r, qd_r, qd_r, qd_r, z),
            Law::RobustQd => (qdd_r, d.qd, d.qd, d.qd, z),
            Law::RobustQddD => (d.qdd, qd_r, qd_r, qd_r, z),
            Law::RobustQdQddD => (d.qdd, d.qd, d.qd, d.qd, z),
        };
        let p = &cfg.params;
        let trig = Trig::new(&q);
        let m: Mat4 = cft_model::mass_matrix(p, &trig);
        let c: Mat4 = cft_model::coriolis_matrix(p, &trig, &carg);
        let g = cft_model::gravity(p, &trig);
        let w = cft_model::friction_regressor(&p.friction_widths(), &vf);
        let model = m * acc + c * cvec + w * out.theta_hat;
        let mut tau = Vec4::zeros();
        let mut rate = Theta::zeros();
        for j in 0..4 {
            let pd = -cfg.kd[j] * sd[j] - cfg.kp[j] * s[j];
            tau[j] = match cfg.modes[j] {
                JointMode::Adaptive | JointMode::ModelBased => model[j] + g[j] + pd,
                JointMode::Pd => g[j] + pd,
                JointMode::PurePd => pd,
            };
            if cfg.modes[j] == JointMode::Adaptive {
                for col in [j, 4 + j, 8 + j] {
                    rate[col] = -w[(j, col)] * eps[j] / cfg.gamma[col];
                }
            }
        }
        (tau, rate)
    }

    fn assert_close(a: &Vec4, b: &Vec4, what: &str) {
        let scale = 1.0 + b.amax();
        assert!((a - b).amax() < 1e-9 * scale, "{what}: {a} vs {b}");
    }

    #[test]
    fn each_law_torque_and_adaptation_rate_equal_a_hand_computation() {
        let laws =
            [Law::Chapter3, Law::RobustQr, Law::RobustQd, Law::RobustQddD, Law::RobustQdQddD];
        let mode_sets = [
            [JointMode::Adaptive; 4],
            [JointMode::Adaptive, JointMode::ModelBased, JointMode::Pd, JointMode::PurePd],
        ];
        for coupling in [Coupling::Mutual, Coupling::Leader, Coupling::Follower] {
            for law in laws {
                for modes in mode_sets {
                    let cfg = Config {
                        law,
                        modes,
                        coupling,
                        k: KSchedule::constant(0.3),
                        lambda: Vec4::new(5.0, 4.0, 3.0, 2.0),
                        ..Config::chapter4(Robot::Two)
                    };
                    let mut ctrl = Controller::new(cfg.clone()).unwrap();
                    let pos = positions(&ctrl);
                    let (out, theta) = third_sample(&mut ctrl, &pos);
                    let (tau, rate) = by_hand(&cfg, &pos, &out);
                    let what = format!("{law:?} {modes:?} {coupling:?}");
                    assert_close(&out.tau, &tau, &what);
                    for p in 0..12 {
                        let scale = 1.0 + rate.amax();
                        assert!(
                            (out.theta_hat_dot[p] - rate[p]).abs() < 1e-9 * scale,
                            "{what}: θ̂̇[{p}] {} vs {}",
                            out.theta_hat_dot[p],
                            rate[p]
                        );
                        // θ̂_2 = θ̂_0 + h(θ̂̇_0 + θ̂̇_1): explicit Euler.
                        assert!(
                            (out.theta_hat[p] - theta[p]).abs() < 1e-12 * (1.0 + theta[p].abs())
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn follower_torque_depends_on_the_leader_position_and_leader_ignores_the_follower() {
        let leader_cfg = Config {
            coupling: Coupling::Leader,
            k: KSchedule::constant(0.5),
            ..Config::chapter4(Robot::One)
        };
        let follower_cfg = Config { coupling: Coupling::Follower, ..Config::chapter4(Robot::Two) };
        let probe = Controller::new(leader_cfg.clone()).unwrap();
        let pos = positions(&probe);
        // Run each controller twice, the second time with the other robot moved.
        let offset = Vec4::new(2e-3, -1e-3, 3e-3, 1e-3);
        let tau_of = |cfg: &Config, moved: bool| {
            let mut ctrl = Controller::new(cfg.clone()).unwrap();
            let mut tau = Vec4::zeros();
            for (n, (q, qj)) in pos.iter().enumerate() {
                let other = if moved { qj + offset * n as f64 } else { *qj };
                tau = ctrl.step(n as f64 * H, H, &Inputs::with_neighbours(*q, &[other])).tau;
            }
            tau
        };
        assert_eq!(tau_of(&leader_cfg, false), tau_of(&leader_cfg, true));
        let (a, b) = (tau_of(&follower_cfg, false), tau_of(&follower_cfg, true));
        assert!((a - b).amax() > 1.0, "follower τ {a} does not react to the leader ({b})");
    }

    #[test]
    fn compute_is_pure_and_commit_is_what_changes_the_next_sample() {
        let mut ctrl = Controller::new(Config::default()).unwrap();
        let pos = positions(&ctrl);
        let inp = |n: usize| Inputs::with_neighbours(pos[n].0, &[pos[n].1]);
        let a = ctrl.compute(0.0, &inp(0));
        let b = ctrl.compute(0.0, &inp(0));
        assert_eq!(a, b);
        ctrl.commit(0.0, H, &inp(0), &a);
        let c = ctrl.compute(H, &inp(1));
        // After the commit the velocity is a difference, no longer the first-sample value.
        assert_eq!(c.own.vel, (pos[1].0 - pos[0].0) / H);
        assert_eq!(ctrl.samples(), 1);
        let snapshot = ctrl.clone();
        ctrl.commit(H, H, &inp(1), &c);
        assert_ne!(ctrl, snapshot);
        ctrl.reset();
        assert_eq!(ctrl, Controller::new(Config::default()).unwrap());
        assert_eq!(ctrl.compute(0.0, &inp(0)), a);
    }

    #[test]
    fn state_outputs_and_compute_with_a_kept_desired_sample_equal_compute_bit_for_bit() {
        for coupling in [Coupling::Mutual, Coupling::Leader, Coupling::Follower] {
            let cfg = Config {
                coupling,
                k: KSchedule::piecewise(&[0.0, H], &[0.2, 0.4]).unwrap(),
                ..Config::recommendation_6_2(Robot::Two)
            };
            let mut ctrl = Controller::new(cfg).unwrap();
            let pos = positions(&ctrl);
            for (n, (q, qj)) in pos.iter().enumerate() {
                let t = n as f64 * H;
                let inputs = Inputs::with_neighbours(*q, &[*qj]);
                let full = ctrl.compute(t, &inputs);
                let st = ctrl.state_outputs(t);
                assert_eq!(ctrl.compute_with(t, &st.desired, &inputs), full);
                assert_eq!(st.desired, full.desired);
                assert_eq!(st.k.to_bits(), full.k.to_bits());
                assert_eq!(st.theta_hat, full.theta_hat);
                assert_eq!(st.indices, full.indices);
                let saved = ctrl.state();
                let snapshot = ctrl.clone();
                ctrl.commit(t, H, &inputs, &full);
                let committed = ctrl.clone();
                ctrl.restore_state(&saved);
                assert_eq!(ctrl, snapshot);
                ctrl = committed;
            }
        }
    }

    #[test]
    fn first_sample_uses_the_trajectory_derivatives_for_own_and_neighbour_sum() {
        let ctrl = Controller::new(Config::default()).unwrap();
        let pos = positions(&ctrl);
        let out = ctrl.compute(0.0, &Inputs::with_neighbours(pos[0].0, &[pos[0].1, pos[0].1]));
        assert_eq!(out.own.vel, out.desired.qd);
        assert_eq!(out.own.acc, out.desired.qdd);
        assert_eq!(out.neighbours.vel, out.desired.qd * 2.0);
        assert_eq!(out.neighbours.acc, out.desired.qdd * 2.0);
    }

    #[test]
    fn a_change_in_the_number_of_neighbours_restarts_the_neighbour_channel() {
        let mut ctrl = Controller::new(Config::default()).unwrap();
        let pos = positions(&ctrl);
        ctrl.step(0.0, H, &Inputs::with_neighbours(pos[0].0, &[pos[0].1]));
        let out = ctrl.compute(H, &Inputs::with_neighbours(pos[1].0, &[pos[1].1, pos[1].1]));
        assert_eq!(out.neighbours.vel, out.desired.qd * 2.0);
    }

    #[test]
    fn error_indices_accumulate_s_e_and_e_sync_of_the_committed_samples() {
        let mut ctrl = Controller::new(Config::default()).unwrap();
        let pos = positions(&ctrl);
        let mut sum_s = Vec4::zeros();
        let mut sum_sync = Vec4::zeros();
        for (n, (q, qj)) in pos.iter().enumerate() {
            let out = ctrl.step(n as f64 * H, H, &Inputs::with_neighbours(*q, &[*qj]));
            sum_s += out.reference.s.component_mul(&out.reference.s);
            let e_sync = q - qj;
            sum_sync += e_sync.component_mul(&e_sync);
        }
        let idx = ctrl.indices();
        assert!((idx.covered - 3.0 * H).abs() < 1e-15);
        assert_close(&idx.s, &(sum_s / 3.0), "s index");
        assert_close(&idx.e_sync, &(sum_sync / 3.0), "e_sync index");
    }
}
