//! The controller FMU's control flow (the law once per set of the inputs, only the state
//! part in do_step, the desired-trajectory sample kept from do_step for the next compute)
//! gives bit for bit the outputs of the former flow, which ran a full
//! `cft_control::Controller::compute` in every values_set and a second one at t_{n+1} in
//! every do_step. The former flow is emulated here directly on cft-control
//! ([`Former`]: `compute(t_n)`, `commit`, `compute(t_{n+1})`), side by side with the
//! `ControllerModel`, in a closed loop of two robots with a simple plant
//! (`cft_model::forward_dynamics`, semi-implicit Euler in 20 sub-steps), over every law,
//! several joint-mode sets, every velocity estimator and the three couplings, with the legal
//! call sequences a master may use mixed in: inputs set in one call or in two, no inputs set
//! before a step (τ read after the step without new inputs, then a step with the inputs
//! held), the tunable k changed between a step and the next inputs, an FMU state saved and
//! restored (serialized) in the middle, outputs read during initialization.

use cft_control::controller::ControllerState;
use cft_control::{Controller, Inputs, Outputs};
use cft_model::trajectory::SineTrajectory;
use cft_model::{Parameters, Robot, Vec4};
use fmi_runtime::{InstanceContext, Model, NoLog};
use fmu_controller::interface::*;
use fmu_controller::{ControllerModel, Settings, Shown};

mod support;
use support::{experiment, set_reals};

const H: f64 = 0.5e-3;

/// Every shown output as bit patterns (so that −0.0 ≠ 0.0).
fn bits(s: &Shown) -> Vec<u64> {
    let mut v: Vec<f64> = Vec::new();
    for x in [&s.tau, &s.s, &s.sd, &s.e, &s.e_sync, &s.qd_est, &s.friction_hat] {
        v.extend(x.iter());
    }
    v.extend(s.theta_hat.iter());
    v.extend(s.q_d.iter());
    v.extend(s.qd_d.iter());
    v.push(s.k);
    v.extend(s.indices.s.iter());
    v.extend(s.indices.e.iter());
    v.extend(s.indices.e_sync.iter());
    v.push(s.indices.covered);
    v.into_iter().map(f64::to_bits).collect()
}

/// Every Real output variable the model reports, as bit patterns (tau … index_covered).
fn output_bits(m: &ControllerModel) -> Vec<u64> {
    let mut vrs: Vec<u32> = Vec::new();
    for first in [VR_TAU, VR_S, VR_SD, VR_E, VR_E_SYNC, VR_QD_EST, VR_FRICTION_HAT] {
        vrs.extend(first..first + 4);
    }
    vrs.extend(VR_THETA_HAT..VR_THETA_HAT + 12);
    vrs.extend(VR_Q_D..VR_Q_D + 4);
    vrs.extend(VR_QD_D..VR_QD_D + 4);
    vrs.push(VR_K_NOW);
    for first in [VR_INDEX_S, VR_INDEX_E, VR_INDEX_E_SYNC] {
        vrs.extend(first..first + 4);
    }
    vrs.push(VR_INDEX_COVERED);
    vrs.into_iter().map(|vr| m.get_real(vr).to_bits()).collect()
}

/// The former control flow of `ControllerModel` (running phase), on cft-control directly.
struct Former {
    set: Settings,
    ctrl: Controller,
    q: Vec4,
    q_other: Vec4,
    t: f64,
    fresh: bool,
    sample: Outputs,
    shown: Shown,
}

impl Former {
    /// The former model right after fmi2ExitInitializationMode of `m`.
    fn like(m: &ControllerModel) -> Self {
        let set = m.settings().clone();
        let ctrl = Controller::new(set.to_config().unwrap()).unwrap();
        let q = Vec4::from(std::array::from_fn(|i| m.get_real(VR_Q + i as u32)));
        let q_other = Vec4::from(std::array::from_fn(|i| m.get_real(VR_Q_OTHER + i as u32)));
        let t = m.time();
        let sample = ctrl.compute(t, &set.inputs(&q, &q_other));
        Former { shown: Shown::of(&sample), set, ctrl, q, q_other, t, fresh: true, sample }
    }

    fn inputs(&self) -> Inputs {
        self.set.inputs(&self.q, &self.q_other)
    }

    /// The former values_set after an input was set: a full compute at t_n.
    fn set_inputs(&mut self, q: Option<Vec4>, q_other: Option<Vec4>) {
        if let Some(q) = q {
            self.q = q;
        }
        if let Some(q) = q_other {
            self.q_other = q;
        }
        self.sample = self.ctrl.compute(self.t, &self.inputs());
        self.shown = Shown::of(&self.sample);
        self.fresh = true;
    }

    /// The former values_set after the tunable k was set: rebuild with the memories; a full
    /// compute, of which only the input-independent part is shown if no input is fresh.
    fn set_k(&mut self, k: f64) {
        self.set.k = k;
        self.ctrl =
            Controller::from_state(self.set.to_config().unwrap(), &self.ctrl.state()).unwrap();
        let next = self.ctrl.compute(self.t, &self.inputs());
        if self.fresh {
            self.sample = next;
            self.shown = Shown::of(&next);
        } else {
            state_from(&mut self.shown, &next);
        }
    }

    /// The former do_step: commit sample n (computed now with the held inputs if none was
    /// set), then a full compute at t_{n+1} with the old inputs for the state outputs.
    fn do_step(&mut self, t: f64, h: f64) {
        let inputs = self.inputs();
        let sample = if self.fresh { self.sample } else { self.ctrl.compute(self.t, &inputs) };
        self.ctrl.commit(self.t, h, &inputs, &sample);
        let next = self.ctrl.compute(t + h, &inputs);
        let sh = &mut self.shown;
        sh.tau = sample.tau;
        sh.s = sample.reference.s;
        sh.sd = sample.reference.sd;
        sh.e = sample.reference.e;
        sh.e_sync = sample.reference.e_sync;
        sh.qd_est = sample.own.vel;
        sh.friction_hat = sample.friction_hat;
        state_from(sh, &next);
        self.sample = next;
        self.t = t + h;
        self.fresh = false;
    }
}

fn state_from(sh: &mut Shown, o: &Outputs) {
    sh.theta_hat = o.theta_hat;
    sh.q_d = o.desired.q;
    sh.qd_d = o.desired.qd;
    sh.k = o.k;
    sh.indices = o.indices;
}

/// One robot of the test plant: eq. 2.2 with its Table B.1 parameters.
struct Plant {
    p: Parameters,
    q: Vec4,
    qd: Vec4,
}

impl Plant {
    fn step(&mut self, tau: &Vec4, h: f64) -> Result<(), cft_model::DynamicsError> {
        const SUB: usize = 20;
        let hs = h / SUB as f64;
        for _ in 0..SUB {
            let qdd = cft_model::forward_dynamics(&self.p, &self.q, &self.qd, tau)?;
            self.qd += qdd * hs;
            self.q += self.qd * hs;
        }
        Ok(())
    }
}

/// A configuration by its FMI parameters.
#[derive(Clone, Copy, Debug)]
struct Case {
    law: i32,
    modes: [i32; 4],
    estimator: i32,
    coupling: [i32; 2],
}

fn assert_same(m: &ControllerModel, f: &Former, what: impl Fn() -> String) {
    let (a, b) = (bits(m.shown()), bits(&f.shown));
    assert!(a == b, "{}: shown outputs differ", what());
    assert!(output_bits(m) == b, "{}: Real outputs differ", what());
    let (x, y) = (m.controller().state(), f.ctrl.state());
    assert!(
        state_bits(&x) == state_bits(&y),
        "{}: controller memories differ: {x:?} vs {y:?}",
        what()
    );
}

/// The controller's memories as bit patterns.
fn state_bits(c: &ControllerState) -> Vec<u64> {
    let mut v: Vec<f64> = Vec::new();
    for ch in [&c.own, &c.neighbours] {
        for x in [&ch.last_y, &ch.last.pos, &ch.last.vel, &ch.last.acc] {
            v.extend(x.iter());
        }
        v.push(f64::from(u8::from(ch.started)));
    }
    v.push(f64::from(c.n_last));
    v.extend(c.theta_hat.iter());
    let e = &c.errors;
    v.extend([e.window.t1, e.window.t2, e.covered, c.h_last, c.t_last, c.samples as f64]);
    for x in [&e.s, &e.e, &e.e_sync] {
        v.extend(x.iter());
    }
    v.into_iter().map(f64::to_bits).collect()
}

/// Runs `steps` samples of the closed loop of `case` with the new and the former flow side
/// by side and asserts bit-identity after every call. Returns the number of comparisons.
fn run_case(case: Case, steps: usize) -> usize {
    let trajectory = SineTrajectory::table_4_1();
    let start = trajectory.joint(0.0).unwrap();
    let robots = [Robot::One, Robot::Two];
    let mut plants: Vec<Plant> = robots
        .iter()
        .enumerate()
        .map(|(i, &r)| Plant {
            p: Parameters::table_b1(r),
            q: start.q + Vec4::new(1e-3, -2e-3, 3e-3, -1e-3) * (1.0 - 2.0 * i as f64),
            qd: start.qd,
        })
        .collect();
    let mut models: Vec<ControllerModel> = Vec::new();
    let mut formers: Vec<Former> = Vec::new();
    let mut compared = 0;
    for i in 0..2 {
        let context = InstanceContext { instance_name: format!("c{i}"), resource_dir: None };
        let mut m = ControllerModel::instantiate(&context).unwrap();
        m.set_integer(VR_ROBOT, i as i32 + 1).unwrap();
        m.set_integer(VR_LAW, case.law).unwrap();
        for (j, &mode) in case.modes.iter().enumerate() {
            m.set_integer(VR_JOINT_MODE + j as u32, mode).unwrap();
        }
        m.set_integer(VR_VELOCITY_ESTIMATOR, case.estimator).unwrap();
        m.set_integer(VR_COUPLING, case.coupling[i]).unwrap();
        for p in [0, 4, 8] {
            m.set_real(VR_THETA_REL_ERROR + p, 0.5).unwrap();
        }
        // k = 0.1, changed (tunable) during the run below.
        m.set_real(VR_K, 0.1).unwrap();
        m.set_real(VR_INDEX_FROM, 0.1).unwrap();
        // Estimators fast enough for the chapter-3 law to stay stable with the test plant.
        m.set_real(VR_LOWPASS_CUTOFF, 150.0).unwrap();
        m.set_real(VR_OBSERVER_BANDWIDTH, 150.0).unwrap();
        m.values_set().unwrap();
        m.enter_initialization(&experiment(), &mut NoLog).unwrap();
        // Outputs read during initialization follow the inputs: compute(t_0, inputs).
        let (q, qo) = (plants[i].q, plants[1 - i].q);
        set_reals(&mut m, VR_Q, q.as_slice()).unwrap();
        set_reals(&mut m, VR_Q_OTHER, qo.as_slice()).unwrap();
        let init = Controller::new(m.settings().to_config().unwrap())
            .unwrap()
            .compute(0.0, &m.settings().inputs(&q, &qo));
        assert_eq!(bits(m.shown()), bits(&Shown::of(&init)), "{case:?}: initialization");
        m.exit_initialization(&mut NoLog).unwrap();
        let f = Former::like(&m);
        assert_same(&m, &f, || format!("{case:?} robot {i}: after initialization"));
        models.push(m);
        formers.push(f);
    }
    for n in 0..steps {
        let t = n as f64 * H;
        let positions = [plants[0].q, plants[1].q];
        let mut tau = [Vec4::zeros(); 2];
        for i in 0..2 {
            let (m, f) = (&mut models[i], &mut formers[i]);
            let what = || format!("{case:?} robot {i} sample {n}");
            let (q, qo) = (positions[i], positions[1 - i]);
            if n % 101 == 7 {
                // The tunable k changed after the step, before the inputs.
                let k = 0.05 + 0.01 * (n % 5) as f64;
                set_reals(m, VR_K, &[k]).unwrap();
                f.set_k(k);
                assert_same(m, f, || format!("{}: k set before the inputs", what()));
            }
            if n % 11 == 5 {
                // No inputs this sample: τ read after the step shows τ_{n−1}; the step
                // below holds the inputs.
            } else if n % 7 == 3 {
                // q and q_other in two calls: the law runs twice, the first time with the
                // new q and the old q_other.
                set_reals(m, VR_Q, q.as_slice()).unwrap();
                f.set_inputs(Some(q), None);
                assert_same(m, f, || format!("{}: q set", what()));
                set_reals(m, VR_Q_OTHER, qo.as_slice()).unwrap();
                f.set_inputs(None, Some(qo));
            } else {
                let mut both = [0.0; 8];
                both[..4].copy_from_slice(q.as_slice());
                both[4..].copy_from_slice(qo.as_slice());
                set_reals(m, VR_Q, &both).unwrap(); // q and q_other are adjacent
                f.set_inputs(Some(q), Some(qo));
            }
            if n % 211 == 2 {
                // The tunable k set together with fresh inputs.
                set_reals(m, VR_K, &[0.2]).unwrap();
                f.set_k(0.2);
            }
            assert_same(m, f, || format!("{}: inputs set", what()));
            compared += 1;
            tau[i] = Vec4::from(std::array::from_fn(|j| m.get_real(VR_TAU + j as u32)));
            if n % 97 == 9 {
                // An FMU state saved with fresh inputs and restored.
                let mut bytes = Vec::new();
                m.serialize(&mut bytes);
                *m = ControllerModel::deserialize(&bytes).unwrap();
                assert_same(m, f, || format!("{}: restored with fresh inputs", what()));
            }
        }
        for (p, tau) in plants.iter_mut().zip(&tau) {
            p.step(tau, H)
                .unwrap_or_else(|e| panic!("{case:?}: the plant fails at sample {n}: {e}"));
        }
        for i in 0..2 {
            let (m, f) = (&mut models[i], &mut formers[i]);
            let what = || format!("{case:?} robot {i} sample {n}");
            m.do_step(t, H, &mut NoLog).unwrap();
            f.do_step(t, H);
            assert_same(m, f, || format!("{}: after the step", what()));
            compared += 1;
            if n % 89 == 4 {
                // An FMU state saved after the step (feedthrough outputs held) and restored.
                let mut bytes = Vec::new();
                m.serialize(&mut bytes);
                *m = ControllerModel::deserialize(&bytes).unwrap();
                assert_same(m, f, || format!("{}: restored after the step", what()));
            }
        }
    }
    // A sanity check that the loop was a meaningful one: the robots that track q_d do.
    // (Not the follower: with these gains its q1, q2 end ≈ 0.3 m / 0.06 rad off the
    // leader's, in the former flow just the same.)
    for (i, p) in plants.iter().enumerate() {
        if case.coupling[i] == 3 {
            continue;
        }
        let d = trajectory.joint(steps as f64 * H).unwrap().q;
        assert!(
            (p.q - d).amax() < 0.05,
            "{case:?}: robot {i} did not track its reference: q = {:?}, reference {:?}",
            p.q.as_slice(),
            d.as_slice()
        );
    }
    compared
}

const MUTUAL: [i32; 2] = [1, 1];

#[test]
fn every_law_and_estimator_is_bit_identical_to_the_former_flow_in_a_closed_loop() {
    let mode_sets = [[1, 2, 3, 3], [1, 1, 1, 1]];
    let mut compared = 0;
    for law in 1..=5 {
        for estimator in 1..=3 {
            for modes in mode_sets {
                let case = Case { law, modes, estimator, coupling: MUTUAL };
                compared += run_case(case, 2000);
            }
        }
    }
    assert_eq!(compared, 5 * 3 * 2 * 2 * 2 * 2000);
}

#[test]
fn other_joint_modes_and_couplings_are_bit_identical_to_the_former_flow() {
    let cases = [
        // q1 model-based, q2 pure PD, q4 adaptive, q5 PD.
        Case { law: 4, modes: [2, 4, 1, 3], estimator: 1, coupling: MUTUAL },
        // Leader (robot 1) and follower (robot 2).
        Case { law: 1, modes: [1, 2, 3, 3], estimator: 1, coupling: [2, 3] },
        Case { law: 5, modes: [1, 1, 1, 1], estimator: 3, coupling: [2, 3] },
    ];
    for case in cases {
        run_case(case, 3000);
    }
}
