//! The controller as a sampled system (`fmu_controller::sampled`, the model side of its
//! Model Exchange): at every time event its outputs and memories are bit for bit those of
//! the Co-Simulation controller stepped by `do_step(n·h, h)` with h = `sample_period` and
//! the same inputs (over every law and velocity estimator, in a loop whose positions follow
//! the torques); inputs set between events change no output; the event times are
//! t_0 + k·period from k; the refusals are terminal with the Co-Simulation messages; a
//! saved state continues bit for bit and carries the Co-Simulation state bytes unchanged.

use cft_model::Vec4;
use cft_model::trajectory::SineTrajectory;
use fmi_runtime::{Experiment, InstanceContext, Model, ModelError, NoLog};
use fmu_controller::interface::*;
use fmu_controller::model_exchange::VR_SAMPLE_PERIOD;
use fmu_controller::{ControllerModel, Sampled};

mod support;
use support::{experiment, set_reals};

/// Every Real variable of the Co-Simulation table, as bit patterns (inputs, outputs,
/// parameters, calculated parameters).
fn real_bits(m: &ControllerModel) -> Vec<u64> {
    (0..REAL.len() as u32).map(|vr| m.get_real(vr).to_bits()).collect()
}

/// Every Real variable except the inputs (the outputs and the parameters), as bit patterns.
fn output_bits(m: &ControllerModel) -> Vec<u64> {
    let inputs = VR_Q..VR_Q_OTHER + 4;
    (0..REAL.len() as u32)
        .filter(|vr| !inputs.contains(vr))
        .map(|vr| m.get_real(vr).to_bits())
        .collect()
}

/// The controller's memories, exactly (Debug prints every double so that it reads back
/// bit for bit, −0.0 included).
fn memories(m: &ControllerModel) -> String {
    format!("{:?}", m.controller().state())
}

fn tau(m: &ControllerModel) -> Vec4 {
    Vec4::from(std::array::from_fn(|j| m.get_real(VR_TAU + j as u32)))
}

fn starting_at(start_time: f64) -> Experiment {
    Experiment { start_time, stop_time: None, tolerance: None }
}

/// Parameters set the same way on both interfaces.
#[derive(Clone, Copy, Debug)]
struct Case {
    robot: i32,
    law: i32,
    estimator: i32,
    modes: [i32; 4],
}

/// The Integer and Real parameters of a case, as (vr, value).
struct Parameters {
    integers: Vec<(u32, i32)>,
    reals: Vec<(u32, f64)>,
}

fn parameters(case: Case) -> Parameters {
    let mut integers = vec![(VR_ROBOT, case.robot), (VR_LAW, case.law)];
    integers.push((VR_VELOCITY_ESTIMATOR, case.estimator));
    integers.extend((0..4).map(|j| (VR_JOINT_MODE + j as u32, case.modes[j])));
    let mut reals = vec![(VR_K, 0.1), (VR_INDEX_FROM, 0.1)];
    reals.extend([0, 4, 8].map(|p| (VR_THETA_REL_ERROR + p, 0.5)));
    reals.extend([(VR_LOWPASS_CUTOFF, 150.0), (VR_OBSERVER_BANDWIDTH, 150.0)]);
    Parameters { integers, reals }
}

fn co_simulation(case: Case, t0: f64, q: &Vec4, q_other: &Vec4) -> ControllerModel {
    let context = InstanceContext { instance_name: "cs".into(), resource_dir: None };
    let mut m = ControllerModel::instantiate(&context).unwrap();
    let Parameters { integers, reals } = parameters(case);
    integers.iter().for_each(|&(vr, v)| m.set_integer(vr, v).unwrap());
    reals.iter().for_each(|&(vr, v)| m.set_real(vr, v).unwrap());
    m.values_set().unwrap();
    m.enter_initialization(&starting_at(t0), &mut NoLog).unwrap();
    set_reals(&mut m, VR_Q, q.as_slice()).unwrap();
    set_reals(&mut m, VR_Q_OTHER, q_other.as_slice()).unwrap();
    m.exit_initialization(&mut NoLog).unwrap();
    m
}

fn set_inputs(s: &mut Sampled, q: &Vec4, q_other: &Vec4) -> Result<(), ModelError> {
    for j in 0..4 {
        s.set_real(VR_Q + j as u32, q[j])?;
        s.set_real(VR_Q_OTHER + j as u32, q_other[j])?;
    }
    s.values_set()
}

/// A sampled instance of `case` with `period`, initialized with the inputs; returns it and
/// the first event time.
fn sampled(case: Case, period: f64, t0: f64, q: &Vec4, q_other: &Vec4) -> (Sampled, f64) {
    let mut s = Sampled::new().unwrap();
    let Parameters { integers, reals } = parameters(case);
    integers.iter().for_each(|&(vr, v)| s.set_integer(vr, v).unwrap());
    reals.iter().for_each(|&(vr, v)| s.set_real(vr, v).unwrap());
    s.set_real(VR_SAMPLE_PERIOD, period).unwrap();
    s.values_set().unwrap();
    s.enter_initialization(&starting_at(t0), &mut NoLog).unwrap();
    set_inputs(&mut s, q, q_other).unwrap();
    let next = s.exit_initialization(&mut NoLog).unwrap();
    (s, next)
}

/// Scenario-like positions of robot `i` at sample n: the desired trajectory, a start
/// offset that decays, a small oscillation, and a response to the torque of the previous
/// sample (so that the inputs follow the controller, as in a closed loop).
fn position(i: usize, n: usize, h: f64, tau: &Vec4) -> Vec4 {
    let t = n as f64 * h;
    let d = SineTrajectory::table_4_1().joint(t).unwrap().q;
    let sign = 1.0 - 2.0 * i as f64;
    let offset = Vec4::new(1e-3, -2e-3, 3e-3, -1e-3) * (sign * (-t).exp());
    let wobble = Vec4::from_fn(|j, _| 1e-4 * (37.0 * t + (i + j) as f64).sin());
    d + offset + wobble + tau.map(|x| 1e-5 * x.tanh())
}

/// Runs both interfaces of both robots side by side over `samples` samples; asserts at
/// every event that the sampled outputs and memories are those of Co-Simulation, and that
/// pending inputs (first a wrong set, then the right one) change no output.
fn run(case: Case, period: f64, samples: usize) {
    let case2 = Case { robot: 2, ..case };
    let zero = Vec4::zeros();
    let q0 = [position(0, 0, period, &zero), position(1, 0, period, &zero)];
    let mut cs =
        [co_simulation(case, 0.0, &q0[0], &q0[1]), co_simulation(case2, 0.0, &q0[1], &q0[0])];
    let (a, mut next) = sampled(case, period, 0.0, &q0[0], &q0[1]);
    let (b, _) = sampled(case2, period, 0.0, &q0[1], &q0[0]);
    let mut me = [a, b];
    for n in 0..samples {
        let t = n as f64 * period;
        if n > 0 {
            let q = [position(0, n, period, &tau(&cs[0])), position(1, n, period, &tau(&cs[1]))];
            for i in 0..2 {
                set_reals(&mut cs[i], VR_Q, q[i].as_slice()).unwrap();
                set_reals(&mut cs[i], VR_Q_OTHER, q[1 - i].as_slice()).unwrap();
                let held = output_bits(me[i].model());
                set_inputs(&mut me[i], &(q[i] * 1.01), &q[1 - i]).unwrap();
                set_inputs(&mut me[i], &q[i], &q[1 - i]).unwrap();
                assert!(output_bits(me[i].model()) == held, "{case:?} {i} n {n}: pending changed");
                assert_eq!(next, t, "{case:?}: event time of sample {n}");
                let after = me[i].time_event(next, &mut NoLog).unwrap();
                assert_eq!(after, (n + 1) as f64 * period, "{case:?}: next event after {n}");
            }
            next = (n + 1) as f64 * period;
        }
        for i in 0..2 {
            let (c, s) = (&cs[i], me[i].model());
            assert!(real_bits(s) == real_bits(c), "{case:?} robot {i} sample {n}: outputs differ");
            assert_eq!(memories(s), memories(c), "{case:?} robot {i} sample {n}: memories");
            assert_eq!(s.time().to_bits(), c.time().to_bits(), "{case:?} sample {n}: time");
        }
        for c in &mut cs {
            c.do_step(t, period, &mut NoLog).unwrap();
        }
    }
    let last = SineTrajectory::table_4_1().joint(samples as f64 * period).unwrap().q;
    assert!((me[0].model().get_real(VR_Q_D) - last[0]).abs() < 1e-3, "the run reached its end");
}

#[test]
fn at_every_event_the_outputs_and_memories_are_those_of_co_simulation_steps_of_one_period() {
    for law in 1..=5 {
        for estimator in 1..=3 {
            for modes in [[1, 2, 3, 3], [1, 1, 1, 1]] {
                run(Case { robot: 1, law, estimator, modes }, 5e-4, 1500);
            }
        }
    }
}

#[test]
fn another_sample_period_is_bit_identical_to_co_simulation_steps_of_that_period() {
    run(Case { robot: 1, law: 4, estimator: 2, modes: [2, 4, 1, 3] }, 1e-3, 3000);
    run(Case { robot: 1, law: 1, estimator: 1, modes: [1, 2, 3, 3] }, 0.7e-3, 1000);
}

const CASE: Case = Case { robot: 1, law: 1, estimator: 1, modes: [1, 2, 3, 3] };

#[test]
fn inputs_set_between_events_change_no_output_until_the_next_event() {
    let q = Vec4::from(DEFAULT_Q0);
    let (mut s, next) = sampled(CASE, 5e-4, 0.0, &q, &q);
    s.time_event(next, &mut NoLog).unwrap();
    let held = output_bits(s.model());
    let tau_held = tau(s.model());
    let moved = q + Vec4::new(1e-2, -1e-2, 2e-2, 5e-3);
    set_inputs(&mut s, &moved, &q).unwrap();
    assert!(output_bits(s.model()) == held, "pending inputs changed an output");
    // The inputs read as set; the model's are still those of the last event.
    assert_eq!(s.get_real(VR_Q), moved[0]);
    assert_eq!(s.model().get_real(VR_Q), q[0]);
    s.time_event(s.next_event_time(), &mut NoLog).unwrap();
    assert_ne!(tau(s.model()), tau_held, "the event applies the pending inputs");
    assert_eq!(s.model().get_real(VR_Q), moved[0]);
}

#[test]
fn the_event_times_are_t0_plus_k_periods_computed_from_k() {
    let (t0, period) = (0.3, 1e-3 / 3.0);
    let q = Vec4::from(DEFAULT_Q0);
    let (mut s, mut next) = sampled(CASE, period, t0, &q, &q);
    let mut accumulated = t0;
    let mut drifted = false;
    for k in 1..=20_000u64 {
        assert_eq!(next.to_bits(), (t0 + k as f64 * period).to_bits(), "t_{k}");
        accumulated += period;
        drifted |= accumulated != next;
        next = s.time_event(next, &mut NoLog).unwrap();
        assert_eq!(s.event_index(), k);
    }
    assert!(drifted, "the test must tell k·period from accumulation");
    // An event at another time is refused, naming both times, and changes nothing.
    let before = real_bits(s.model());
    let early = f64::from_bits(next.to_bits() - 1);
    let Err(ModelError::Error(text)) = s.time_event(early, &mut NoLog) else {
        panic!("an event at the wrong time must be an Error");
    };
    assert!(text.contains("next time event is at t = "), "{text}");
    assert!(real_bits(s.model()) == before);
    assert_eq!(s.next_event_time(), next);
}

#[test]
fn sample_period_must_be_positive_and_finite_and_is_fixed_after_initialization() {
    let mut s = Sampled::new().unwrap();
    assert_eq!(s.sample_period(), 5e-4);
    for bad in [0.0, -1e-3, f64::NAN, f64::INFINITY, 1e-12] {
        let Err(ModelError::Error(text)) = s.set_real(VR_SAMPLE_PERIOD, bad) else {
            panic!("sample_period = {bad} must be refused");
        };
        assert!(text.contains("sample_period"), "{text}");
    }
    assert_eq!(s.sample_period(), 5e-4);
    let q = Vec4::from(DEFAULT_Q0);
    let (mut s, _) = sampled(CASE, 2e-3, 0.0, &q, &q);
    assert!(s.set_real(VR_SAMPLE_PERIOD, 1e-3).is_err());
    assert_eq!(s.sample_period(), 2e-3);
    assert_eq!(s.get_real(VR_SAMPLE_PERIOD), 2e-3);
    assert_eq!(s.get_real(VR_KP + 2), 12000.0);
}

fn terminal(r: Result<f64, ModelError>) -> String {
    match r {
        Err(ModelError::Terminal(m)) => m,
        other => panic!("a terminal refusal expected, got {other:?}"),
    }
}

#[test]
fn inputs_that_make_tau_non_finite_end_the_run_with_the_co_simulation_message() {
    let q = Vec4::from(DEFAULT_Q0);
    let mut cs = co_simulation(CASE, 0.0, &q, &q);
    let (mut s, next) = sampled(CASE, 5e-4, 0.0, &q, &q);
    cs.do_step(0.0, 5e-4, &mut NoLog).unwrap();
    let bad = Vec4::new(1e306, q[1], q[2], q[3]);
    let Err(ModelError::Error(expected)) = set_reals(&mut cs, VR_Q, bad.as_slice()) else {
        panic!("Co-Simulation refuses the input");
    };
    set_inputs(&mut s, &bad, &q).unwrap();
    let text = terminal(s.time_event(next, &mut NoLog));
    assert_eq!(text, expected);
    assert!(text.contains("q[1] = 1e306") && text.contains("τ is not finite"), "{text}");
    assert!(real_bits(s.model()).iter().all(|&b| f64::from_bits(b).is_finite()));
}

#[test]
fn a_diverging_adaptation_ends_the_run_with_the_co_simulation_step_message() {
    // Γ(B_v1) = the smallest positive double: Γ⁻¹ is infinite and θ̂ leaves the doubles as
    // soon as ṡ ≠ 0 (from the second sample on).
    let q = Vec4::from(DEFAULT_Q0);
    let context = InstanceContext { instance_name: "cs".into(), resource_dir: None };
    let mut cs = ControllerModel::instantiate(&context).unwrap();
    cs.set_real(VR_GAMMA, f64::from_bits(1)).unwrap();
    cs.enter_initialization(&experiment(), &mut NoLog).unwrap();
    cs.exit_initialization(&mut NoLog).unwrap();
    let mut s = Sampled::new().unwrap();
    s.set_real(VR_GAMMA, f64::from_bits(1)).unwrap();
    s.enter_initialization(&experiment(), &mut NoLog).unwrap();
    let mut next = s.exit_initialization(&mut NoLog).unwrap();
    let h = s.sample_period();
    // Co-Simulation's step from t_n commits sample n; the sampled controller commits it
    // at event n + 1.
    for n in 0..5 {
        if n > 0 {
            let p = q + Vec4::repeat(1e-3 * (n * n) as f64);
            set_reals(&mut cs, VR_Q, p.as_slice()).unwrap();
            set_inputs(&mut s, &p, &q).unwrap();
            next = s.time_event(next, &mut NoLog).unwrap();
        }
        match cs.do_step(n as f64 * h, h, &mut NoLog) {
            Ok(()) => {}
            Err(ModelError::Terminal(expected)) => {
                assert!(n > 0, "the first step commits θ̂̇ = 0");
                let before = real_bits(s.model());
                let text = terminal(s.time_event(next, &mut NoLog));
                assert_eq!(text, expected);
                assert!(text.contains("B_v1"), "{text}");
                assert!(real_bits(s.model()) == before, "the refused event keeps sample n");
                return;
            }
            Err(e) => panic!("{e:?}"),
        }
    }
    panic!("the Co-Simulation step must refuse the diverged θ̂");
}

#[test]
fn a_saved_state_continues_bit_for_bit_and_ends_with_the_co_simulation_state_bytes() {
    let zero = Vec4::zeros();
    let q0 = position(0, 0, 5e-4, &zero);
    let (mut s, mut next) = sampled(CASE, 5e-4, 0.0, &q0, &q0);
    for n in 1..100 {
        let p = position(0, n, 5e-4, &tau(s.model()));
        set_inputs(&mut s, &p, &q0).unwrap();
        next = s.time_event(next, &mut NoLog).unwrap();
    }
    // Saved with pending inputs that the next event applies.
    let p = position(0, 100, 5e-4, &tau(s.model()));
    set_inputs(&mut s, &p, &q0).unwrap();
    let mut bytes = Vec::new();
    s.serialize(&mut bytes);
    let mut cs_bytes = Vec::new();
    s.model().serialize(&mut cs_bytes);
    assert!(bytes.starts_with(b"CFTCTRS1") && bytes.ends_with(&cs_bytes));
    let mut restored = Sampled::deserialize(&bytes).unwrap();
    assert_eq!(restored.next_event_time(), next);
    for n in 100..150 {
        let a = s.time_event(next, &mut NoLog).unwrap();
        let b = restored.time_event(next, &mut NoLog).unwrap();
        assert_eq!(a, b);
        assert!(real_bits(s.model()) == real_bits(restored.model()), "event {n}: outputs");
        assert_eq!(memories(s.model()), memories(restored.model()), "event {n}: memories");
        next = a;
        let p = position(0, n + 1, 5e-4, &tau(s.model()));
        set_inputs(&mut s, &p, &q0).unwrap();
        set_inputs(&mut restored, &p, &q0).unwrap();
    }
    // Damaged states are refused with a message, never a panic.
    let mut zero_period = bytes.clone();
    zero_period[8..16].copy_from_slice(&0f64.to_le_bytes());
    for damaged in [&bytes[..20], &bytes[..bytes.len() - 1], &cs_bytes[..], &zero_period[..]] {
        assert!(matches!(Sampled::deserialize(damaged), Err(ModelError::Error(_))));
    }
}
