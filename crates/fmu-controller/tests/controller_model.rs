//! The controller FMU through the `Model` trait (no FMI): the variable table, the
//! presets, τ = `Controller::compute` for the same inputs (eqs. 3.2–3.6), direct
//! feedthrough, adaptation only on adaptive joints (eq. 3.15), the timing after a step,
//! FMU-state round trips, refusal of bad parameters and of non-finite samples.

use cft_control::{Config, Controller, Inputs, JointMode, KSchedule, Law, Outputs};
use cft_model::trajectory::SineTrajectory;
use cft_model::{Robot, Vec4};
use fmi_runtime::{InstanceContext, Model, ModelError, NoLog};
use fmu_controller::interface::*;
use fmu_controller::{ControllerModel, INTERFACE};
use model_description::BaseType;

mod support;
use support::{experiment, set_reals};

const H: f64 = 0.5e-3;

fn context() -> InstanceContext {
    InstanceContext { instance_name: "test".into(), resource_dir: None }
}

fn reals<const N: usize>(m: &ControllerModel, first: u32) -> [f64; N] {
    std::array::from_fn(|i| m.get_real(first + i as u32))
}

fn vec4(m: &ControllerModel, first: u32) -> Vec4 {
    Vec4::from(reals::<4>(m, first))
}

/// An initialized controller: `configure` sets parameters before initialization.
fn controller_with(
    configure: impl FnOnce(&mut ControllerModel),
) -> Result<ControllerModel, ModelError> {
    let mut m = ControllerModel::instantiate(&context())?;
    configure(&mut m);
    m.enter_initialization(&experiment(), &mut NoLog)?;
    m.exit_initialization(&mut NoLog)?;
    Ok(m)
}

/// Positions near the default trajectory: own and neighbour at sample `n`, with offsets
/// that change from sample to sample (so that every estimate is non-trivial).
fn positions(n: usize) -> (Vec4, Vec4) {
    let t = n as f64 * H;
    let d = SineTrajectory::table_4_1().joint(t).unwrap().q;
    let x = n as f64;
    let own = Vec4::new(1e-3 * (0.3 * x).sin(), -2e-3 + 1e-5 * x, 3e-3 * (0.1 * x).cos(), -1e-3);
    let other = Vec4::new(-1e-3, 1e-3 * (0.2 * x).cos(), -2e-3, 2e-3 * (0.05 * x).sin());
    (d + own, d + other)
}

/// Every Real the table has, as bit patterns.
fn all_real_bits(m: &ControllerModel) -> Vec<u64> {
    (0..INTERFACE.count(BaseType::Real) as u32).map(|vr| m.get_real(vr).to_bits()).collect()
}

#[test]
fn interface_table_validates_and_names_the_contract_variables() {
    model_description::validate(&INTERFACE).unwrap();
    for name in [
        "q",
        "q_other",
        "tau",
        "theta_hat",
        "s",
        "sd",
        "e",
        "e_sync",
        "q_d",
        "k_now",
        "index_s",
        "index_e",
        "index_e_sync",
        "index_from",
        "index_to",
        "robot",
        "k",
        "Kp",
        "Kd",
        "Gamma",
        "Lambda",
        "theta_hat0",
        "theta_rel_error",
        "law",
        "k_schedule_n",
        "k_schedule_t",
        "k_schedule_k",
        "joint_mode",
        "coupling",
        "velocity_estimator",
        "lowpass_cutoff",
        "observer_bandwidth",
        "x0",
        "amplitude",
        "omega",
        "phase",
        "branch",
        "n_neighbours",
    ] {
        assert!(INTERFACE.variables.iter().any(|v| v.name == name), "{name} missing");
    }
    let tau = INTERFACE.variables.iter().find(|v| v.name == "tau").unwrap();
    assert_eq!(tau.depends_on, ["q", "q_other"]);
    let theta = INTERFACE.variables.iter().find(|v| v.name == "theta_hat").unwrap();
    assert!(theta.depends_on.is_empty(), "θ̂ is a memory, not a feedthrough");
}

#[test]
fn default_input_start_is_the_start_of_the_default_trajectory() {
    let q0 = SineTrajectory::table_4_1().joint(0.0).unwrap().q;
    assert!((Vec4::from(DEFAULT_Q0) - q0).amax() < 1e-15, "{q0} vs {DEFAULT_Q0:?}");
    let m = controller_with(|_| {}).unwrap();
    assert_eq!(vec4(&m, VR_Q_D), q0);
}

/// The fields of two configurations that define the controller's behaviour.
fn assert_same_config(a: &Config, b: &Config) {
    assert_eq!(a.robot, b.robot);
    assert_eq!(a.params, b.params);
    assert_eq!(a.kp, b.kp);
    assert_eq!(a.kd, b.kd);
    assert_eq!(a.gamma, b.gamma);
    assert_eq!(a.lambda, b.lambda);
    assert_eq!(a.law, b.law);
    assert_eq!(a.modes, b.modes);
    assert_eq!(a.coupling, b.coupling);
    assert_eq!(a.k, b.k);
    assert_eq!(a.initial_theta_hat(), b.initial_theta_hat());
    assert_eq!(a.estimator, b.estimator);
    assert_eq!(a.first_sample, b.first_sample);
    assert_eq!(a.trajectory, b.trajectory);
}

fn section_4_1_error(m: &mut ControllerModel) {
    for p in [0, 4, 8] {
        m.set_real(VR_THETA_REL_ERROR + p, 0.5).unwrap();
    }
}

#[test]
fn defaults_and_documented_preset_values_reproduce_the_cft_control_presets() {
    for (robot, code) in [(Robot::One, 1), (Robot::Two, 2)] {
        // Defaults: chapter 4 with an exact θ̂(0).
        let m = controller_with(|m| m.set_integer(VR_ROBOT, code).unwrap()).unwrap();
        let exact =
            Config { theta0: cft_control::InitialEstimate::exact(), ..Config::chapter4(robot) };
        assert_same_config(m.controller().config(), &exact);
        // §4.1: + the 50 % error.
        let m = controller_with(|m| {
            m.set_integer(VR_ROBOT, code).unwrap();
            section_4_1_error(m);
        })
        .unwrap();
        assert_same_config(m.controller().config(), &Config::chapter4(robot));
        // Recommendation 6.2.
        let m = controller_with(|m| {
            m.set_integer(VR_ROBOT, code).unwrap();
            section_4_1_error(m);
            for j in 0..4 {
                m.set_integer(VR_JOINT_MODE + j, 1).unwrap();
            }
        })
        .unwrap();
        assert_same_config(m.controller().config(), &Config::recommendation_6_2(robot));
        // §5.3.
        let m = controller_with(|m| {
            m.set_integer(VR_ROBOT, code).unwrap();
            for (j, (kp, kd)) in
                [(2000.0, 10.0), (1000.0, 30.0), (12000.0, 300.0), (12000.0, 300.0)]
                    .iter()
                    .enumerate()
            {
                m.set_real(VR_KP + j as u32, *kp).unwrap();
                m.set_real(VR_KD + j as u32, *kd).unwrap();
            }
            m.set_integer(VR_LAW, 4).unwrap();
            m.set_integer(VR_K_SCHEDULE_N, 2).unwrap();
            m.set_real(VR_K_SCHEDULE_T + 1, 600.0).unwrap();
            m.set_real(VR_K_SCHEDULE_K + 1, 0.1).unwrap();
        })
        .unwrap();
        assert_same_config(m.controller().config(), &Config::chapter5(robot));
        // The robot-dependent values in effect are shown.
        let c = Config::chapter5(robot);
        assert_eq!(reals::<12>(&m, VR_GAMMA_USED), <[f64; 12]>::from(c.gamma));
        assert_eq!(vec4(&m, VR_LAMBDA_USED), c.lambda);
        assert_eq!(reals::<12>(&m, VR_THETA_HAT0_USED), <[f64; 12]>::from(c.initial_theta_hat()));
    }
}

/// Runs the FMU and a reference `Controller` side by side over `n` samples; returns the
/// largest |τ_fmu − τ_ref| (must be 0) and the two models.
fn side_by_side(
    config: Config,
    configure: impl FnOnce(&mut ControllerModel),
    n: usize,
) -> (f64, ControllerModel) {
    let mut m = controller_with(configure).unwrap();
    let mut reference = Controller::new(config).unwrap();
    let mut worst: f64 = 0.0;
    for step in 0..n {
        let t = step as f64 * H;
        let (q, qj) = positions(step);
        set_reals(&mut m, VR_Q, q.as_slice()).unwrap();
        set_reals(&mut m, VR_Q_OTHER, qj.as_slice()).unwrap();
        let out: Outputs = reference.compute(t, &Inputs::with_neighbours(q, &[qj]));
        worst = worst.max((vec4(&m, VR_TAU) - out.tau).amax());
        assert_eq!(vec4(&m, VR_S), out.reference.s);
        assert_eq!(vec4(&m, VR_E_SYNC), out.reference.e_sync);
        assert_eq!(reals::<12>(&m, VR_THETA_HAT), <[f64; 12]>::from(out.theta_hat));
        reference.commit(t, H, &Inputs::with_neighbours(q, &[qj]), &out);
        m.do_step(t, H, &mut NoLog).unwrap();
    }
    (worst, m)
}

#[test]
fn tau_equals_controller_compute_for_the_same_inputs() {
    let (worst, _) = side_by_side(
        Config::chapter4(Robot::Two),
        |m| {
            m.set_integer(VR_ROBOT, 2).unwrap();
            section_4_1_error(m);
        },
        400,
    );
    assert_eq!(worst, 0.0);
    let robust = Config {
        law: Law::RobustQddD,
        modes: [JointMode::Adaptive; 4],
        k: KSchedule::constant(0.3),
        estimator: cft_control::VelocityEstimator::Observer { bandwidth_hz: 40.0 },
        ..Config::chapter4(Robot::One)
    };
    let (worst, _) = side_by_side(
        robust,
        |m| {
            section_4_1_error(m);
            m.set_integer(VR_LAW, 4).unwrap();
            m.set_real(VR_K, 0.3).unwrap();
            m.set_integer(VR_VELOCITY_ESTIMATOR, 3).unwrap();
            m.set_real(VR_OBSERVER_BANDWIDTH, 40.0).unwrap();
            for j in 0..4 {
                m.set_integer(VR_JOINT_MODE + j, 1).unwrap();
            }
        },
        400,
    );
    assert_eq!(worst, 0.0);
}

#[test]
fn setting_q_changes_tau_before_any_step() {
    let mut m = controller_with(|_| {}).unwrap();
    let tau0 = vec4(&m, VR_TAU);
    let mut q = vec4(&m, VR_Q);
    q[0] += 1e-3;
    set_reals(&mut m, VR_Q, &[q[0]]).unwrap();
    let tau1 = vec4(&m, VR_TAU);
    // Only the position changed: τ1 − τ0 on q1 is the proportional action −K_p,1 Δs (and
    // the model terms that depend on q1, none: M, C, g do not depend on q1).
    assert!(((tau1[0] - tau0[0]) + 1000.0 * 1e-3).abs() < 1e-9, "{tau0} -> {tau1}");
    let expected = m.controller().compute(0.0, &m.inputs()).tau;
    assert_eq!(tau1, expected);
}

#[test]
fn q_other_drives_tau_only_through_k() {
    let mut m = controller_with(|m| m.set_real(VR_K, 0.0).unwrap()).unwrap();
    let tau0 = vec4(&m, VR_TAU);
    let other = vec4(&m, VR_Q_OTHER) + Vec4::repeat(1e-3);
    set_reals(&mut m, VR_Q_OTHER, other.as_slice()).unwrap();
    assert_eq!(vec4(&m, VR_TAU), tau0, "k = 0: the neighbour does not enter τ");
    set_reals(&mut m, VR_K, &[0.5]).unwrap();
    assert_eq!(m.get_real(VR_K_NOW), 0.5);
    let tau1 = vec4(&m, VR_TAU);
    assert!((tau1 - tau0).amax() > 1.0, "k = 0.5: τ must react to q_other ({tau0} vs {tau1})");
}

#[test]
fn theta_hat_evolves_only_on_adaptive_joints() {
    let modes = [1, 2, 3, 1];
    let mut m = controller_with(|m| {
        for p in 0..12 {
            m.set_real(VR_THETA_REL_ERROR + p, 0.3).unwrap();
        }
        for (j, &mode) in modes.iter().enumerate() {
            m.set_integer(VR_JOINT_MODE + j as u32, mode).unwrap();
        }
    })
    .unwrap();
    let theta0 = reals::<12>(&m, VR_THETA_HAT);
    assert_eq!(theta0, reals::<12>(&m, VR_THETA_HAT0_USED));
    for step in 0..200 {
        let (q, qj) = positions(step);
        set_reals(&mut m, VR_Q, q.as_slice()).unwrap();
        set_reals(&mut m, VR_Q_OTHER, qj.as_slice()).unwrap();
        m.do_step(step as f64 * H, H, &mut NoLog).unwrap();
    }
    let theta = reals::<12>(&m, VR_THETA_HAT);
    for p in 0..12 {
        let adaptive = modes[p % 4] == 1;
        assert_eq!(theta[p] != theta0[p], adaptive, "θ̂[{}]: {} -> {}", p + 1, theta0[p], theta[p]);
    }
}

#[test]
fn after_a_step_state_outputs_advance_and_feedthrough_outputs_hold_until_new_inputs() {
    let mut m = controller_with(section_4_1_error).unwrap();
    for step in 0..3 {
        let (q, qj) = positions(step);
        set_reals(&mut m, VR_Q, q.as_slice()).unwrap();
        set_reals(&mut m, VR_Q_OTHER, qj.as_slice()).unwrap();
        let tau_n = vec4(&m, VR_TAU);
        let s_n = vec4(&m, VR_S);
        m.do_step(step as f64 * H, H, &mut NoLog).unwrap();
        let t1 = (step + 1) as f64 * H;
        // Before new inputs: τ_n and s_n are still shown (what a Jacobi master reads) …
        assert_eq!(vec4(&m, VR_TAU), tau_n);
        assert_eq!(vec4(&m, VR_S), s_n);
        // … while θ̂, q_d and the indices are those of t_{n+1}.
        assert_eq!(reals::<12>(&m, VR_THETA_HAT), <[f64; 12]>::from(*m.controller().theta_hat()));
        assert_eq!(vec4(&m, VR_Q_D), SineTrajectory::table_4_1().joint(t1).unwrap().q);
        assert_eq!(m.get_real(VR_INDEX_COVERED), (step + 1) as f64 * H);
    }
    // A step without new inputs holds the positions: the velocity estimate becomes zero.
    m.do_step(3.0 * H, H, &mut NoLog).unwrap();
    let (q, _) = positions(2);
    set_reals(&mut m, VR_Q, q.as_slice()).unwrap();
    assert_eq!(vec4(&m, VR_QD_EST), Vec4::zeros());
}

#[test]
fn serialize_deserialize_continues_bit_for_bit() {
    let mut m = controller_with(|m| {
        section_4_1_error(m);
        m.set_integer(VR_LAW, 2).unwrap();
        m.set_integer(VR_VELOCITY_ESTIMATOR, 2).unwrap();
        m.set_real(VR_K, 0.2).unwrap();
        m.set_real(VR_INDEX_FROM, 0.01).unwrap();
    })
    .unwrap();
    let run = |m: &mut ControllerModel, from: usize, to: usize| -> Vec<Vec<u64>> {
        let mut seen = Vec::new();
        for step in from..to {
            let (q, qj) = positions(step);
            set_reals(m, VR_Q, q.as_slice()).unwrap();
            set_reals(m, VR_Q_OTHER, qj.as_slice()).unwrap();
            seen.push(all_real_bits(m));
            m.do_step(step as f64 * H, H, &mut NoLog).unwrap();
            seen.push(all_real_bits(m));
        }
        seen
    };
    run(&mut m, 0, 50);
    // Saved after a step, before the new inputs (feedthrough outputs held) …
    let mut bytes = Vec::new();
    m.serialize(&mut bytes);
    let mut restored = ControllerModel::deserialize(&bytes).unwrap();
    assert_eq!(all_real_bits(&restored), all_real_bits(&m));
    assert_eq!(run(&mut restored, 50, 80), run(&mut m, 50, 80));
    // … and with fresh inputs set.
    let (q, _) = positions(80);
    set_reals(&mut m, VR_Q, q.as_slice()).unwrap();
    let mut bytes = Vec::new();
    m.serialize(&mut bytes);
    let mut restored = ControllerModel::deserialize(&bytes).unwrap();
    let mut again = Vec::new();
    restored.serialize(&mut again);
    assert_eq!(again, bytes);
    restored.do_step(80.0 * H, H, &mut NoLog).unwrap();
    m.do_step(80.0 * H, H, &mut NoLog).unwrap();
    assert_eq!(run(&mut restored, 81, 100), run(&mut m, 81, 100));
    // Damaged bytes are refused, never a panic.
    for cut in [0, 7, 8, bytes.len() / 2, bytes.len() - 1] {
        assert!(ControllerModel::deserialize(&bytes[..cut]).is_err(), "truncated at {cut}");
    }
    let mut bad_robot = bytes.clone();
    bad_robot[8..12].copy_from_slice(&7i32.to_le_bytes());
    let e = ControllerModel::deserialize(&bad_robot).unwrap_err();
    assert!(e.to_string().contains("robot"), "{e}");
}

fn error_text(r: Result<(), ModelError>) -> String {
    match r {
        Err(ModelError::Error(m) | ModelError::Discard(m) | ModelError::Terminal(m)) => m,
        Ok(()) => panic!("accepted"),
    }
}

#[test]
fn bad_parameters_are_rejected_with_the_parameter_name() {
    let mut m = ControllerModel::instantiate(&context()).unwrap();
    let cases: [(Result<(), ModelError>, &str); 7] = [
        (m.set_integer(VR_ROBOT, 3), "robot"),
        (m.set_real(VR_LAMBDA + 1, -1.5), "Lambda[2]"),
        (m.set_real(VR_GAMMA + 4, -1e-3), "Gamma[5]"),
        (m.set_real(VR_OMEGA, 0.0), "omega"),
        (m.set_real(VR_LOWPASS_CUTOFF, 0.0), "lowpass_cutoff"),
        (m.set_integer(VR_JOINT_MODE + 2, 9), "joint_mode[3]"),
        (m.set_real(VR_KD + 3, f64::NAN), "Kd[4]"),
    ];
    for (result, name) in cases {
        let text = error_text(result);
        assert!(text.contains(name), "{name}: {text}");
    }
    // Combinations are checked when initialization ends.
    let at_exit = |configure: &dyn Fn(&mut ControllerModel)| -> String {
        let mut m = ControllerModel::instantiate(&context()).unwrap();
        configure(&mut m);
        m.enter_initialization(&experiment(), &mut NoLog).unwrap();
        error_text(m.exit_initialization(&mut NoLog))
    };
    let text = at_exit(&|m| {
        m.set_integer(VR_K_SCHEDULE_N, 3).unwrap();
        m.set_real(VR_K_SCHEDULE_T + 1, 50.0).unwrap();
        m.set_real(VR_K_SCHEDULE_T + 2, 50.0).unwrap();
    });
    assert!(text.contains("k_schedule_t[3]"), "{text}");
    let text = at_exit(&|m| {
        m.set_real(VR_INDEX_FROM, 10.0).unwrap();
        m.set_real(VR_INDEX_TO, 5.0).unwrap();
    });
    assert!(text.contains("index_from, index_to"), "{text}");
    let text = at_exit(&|m| m.set_real(VR_AMPLITUDE, 5.0).unwrap());
    assert!(text.contains("amplitude"), "{text}");
    // θ̂(0) = θ (1 + rel) overflows for B_v4 = 16.65 N.m.s/rad (Table B.1).
    let text = at_exit(&|m| m.set_real(VR_THETA_REL_ERROR + 2, f64::MAX).unwrap());
    assert!(text.contains("theta_rel_error[3]"), "{text}");
}

#[test]
fn a_non_finite_tau_is_refused_naming_time_joint_and_cause_and_inputs_stay_good() {
    let mut m = controller_with(|_| {}).unwrap();
    let good = vec4(&m, VR_Q);
    let tau = vec4(&m, VR_TAU);
    let text = error_text(set_reals(&mut m, VR_Q, &[1e306]));
    println!("refused: {text}");
    assert!(text.contains("t = 0 s") && text.contains("q1") && text.contains("unstable"), "{text}");
    assert_eq!(vec4(&m, VR_Q), good);
    assert_eq!(vec4(&m, VR_TAU), tau);
    assert!(all_real_bits(&m).iter().all(|&b| f64::from_bits(b).is_finite()));
}

#[test]
fn a_diverging_adaptation_is_refused_and_the_step_leaves_the_state_unchanged() {
    // Γ(B_v1) = the smallest positive double: Γ⁻¹ is infinite and θ̂ leaves the doubles.
    // At the first sample ṡ = 0 (the estimates start on the trajectory), so θ̂̇ = 0; from
    // the second on ṡ ≠ 0.
    let mut m = controller_with(|m| m.set_real(VR_GAMMA, f64::from_bits(1)).unwrap()).unwrap();
    for step in 0..2 {
        let (q, qj) = positions(step);
        set_reals(&mut m, VR_Q, q.as_slice()).unwrap();
        set_reals(&mut m, VR_Q_OTHER, qj.as_slice()).unwrap();
        if step == 0 {
            m.do_step(0.0, H, &mut NoLog).unwrap();
        }
    }
    let mut before = Vec::new();
    m.serialize(&mut before);
    let text = error_text(m.do_step(H, H, &mut NoLog));
    println!("refused: {text}");
    assert!(text.contains("B_v1") && text.contains("q1") && text.contains("t = "), "{text}");
    let mut after = Vec::new();
    m.serialize(&mut after);
    assert_eq!(before, after, "a refused step must keep the state of t_n");
}

#[test]
fn tunable_k_changes_the_weight_between_steps_and_keeps_the_memories() {
    let mut m = controller_with(section_4_1_error).unwrap();
    for step in 0..50 {
        let (q, qj) = positions(step);
        set_reals(&mut m, VR_Q, q.as_slice()).unwrap();
        set_reals(&mut m, VR_Q_OTHER, qj.as_slice()).unwrap();
        m.do_step(step as f64 * H, H, &mut NoLog).unwrap();
    }
    let state = m.controller().state();
    let tau_held = vec4(&m, VR_TAU);
    set_reals(&mut m, VR_K, &[0.2]).unwrap();
    assert_eq!(m.controller().state(), state, "the memories survive the change of k");
    assert_eq!(m.get_real(VR_K_NOW), 0.2);
    assert_eq!(vec4(&m, VR_TAU), tau_held, "no new inputs yet: τ is held");
    let (q, qj) = positions(50);
    set_reals(&mut m, VR_Q, q.as_slice()).unwrap();
    set_reals(&mut m, VR_Q_OTHER, qj.as_slice()).unwrap();
    let config = Config { k: KSchedule::constant(0.2), ..m.controller().config().clone() };
    let reference = Controller::from_state(config, &state).unwrap();
    let out = reference.compute(50.0 * H, &Inputs::with_neighbours(q, &[qj]));
    assert_eq!(vec4(&m, VR_TAU), out.tau);
    assert_eq!(vec4(&m, VR_S), out.reference.s);
}

/// Regression: `fmi2SetReal(q_other[2] = 1e308)` on a running controller returned
/// fmi2Discard from a setter (FMI 2.0 keeps fmi2Discard for fmi2DoStep), and the message
/// blamed "joint q1" without naming the input. A refused input is now an `Error` (the runtime
/// answers fmi2Error and puts the old values back) that names the input, its value and the
/// cause; the instance keeps its good inputs and steps on.
#[test]
fn bug_an_input_that_makes_tau_non_finite_is_refused_with_error_naming_the_input() {
    // k ≠ 0, so that q_other enters τ (eq. 4.6).
    let mut m = controller_with(|m| m.set_real(VR_K, 0.1).unwrap()).unwrap();
    m.do_step(0.0, H, &mut NoLog).unwrap();
    let good = vec4(&m, VR_Q_OTHER);
    let before = all_real_bits(&m);
    let refused = m.set_real(VR_Q_OTHER + 1, 1e308).and_then(|()| m.values_set());
    let Err(ModelError::Error(text)) = refused else {
        panic!("a refused input must be an Error, got {refused:?}");
    };
    assert!(text.contains("q_other[2] = 1e308") && text.contains("τ is not finite"), "{text}");
    assert_eq!(vec4(&m, VR_Q_OTHER), good);
    assert_eq!(all_real_bits(&m), before, "a refused input changes no value");
    // The runtime puts the old value back and lets the model update: still nothing changes.
    m.set_real(VR_Q_OTHER + 1, good[1]).and_then(|()| m.values_set()).unwrap();
    assert_eq!(all_real_bits(&m), before, "putting the old value back changes no value");
    m.do_step(H, H, &mut NoLog).unwrap();
    assert!(all_real_bits(&m).iter().all(|&b| f64::from_bits(b).is_finite()));
}

#[test]
fn regression_a_step_of_1e_320_s_ended_the_controller_with_index_s_overflowed() {
    // The eq. 4.7 indices divide the sums by the covered time; 1/covered overflowed for a
    // covered time of 1e-320 s, and the step was refused as terminal.
    for h in [1e-320, 1e-30] {
        let mut m = controller_with(|_| {}).unwrap();
        let (q, q_other) = positions(0);
        set_reals(&mut m, VR_Q, q.as_slice()).unwrap();
        set_reals(&mut m, VR_Q_OTHER, q_other.as_slice()).unwrap();
        m.do_step(0.0, h, &mut NoLog).unwrap_or_else(|e| panic!("h = {h}: {e}"));
        assert_eq!(m.time(), h);
        // One sample held for h: the index is that sample's s² (to what the sum s²·h keeps
        // of it: nothing below the smallest subnormal), finite in any case.
        let s = vec4(&m, VR_S);
        let index = vec4(&m, VR_INDEX_S);
        for j in 0..4 {
            assert!(index[j].is_finite() && index[j] >= 0.0, "h = {h}: {index:?}");
            assert!(index[j] <= s[j] * s[j] * (1.0 + 1e-12), "h = {h}: {index:?}, s = {s:?}");
        }
    }
}
