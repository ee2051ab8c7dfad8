//! The plant through the `Model` trait (no FMI): initialization, holding still under the
//! gravity torque, validity of M along the start (Appendix A with armature), refusal of steps
//! that leave the valid model, FMU-state round trips, and the encoder model (§2.1).

use cft_model::Vec4;
use fmi_runtime::{Experiment, InstanceContext, Log, Model, ModelError};
use fmu_plant::PlantModel;
use fmu_plant::interface::*;

#[derive(Default)]
struct Recorder {
    model: Vec<String>,
    warnings: Vec<String>,
}

impl Log for Recorder {
    fn model(&mut self, message: &str) {
        self.model.push(message.to_string());
    }
    fn warning(&mut self, message: &str) {
        self.warnings.push(message.to_string());
    }
}

const H: f64 = 0.5e-3;

fn context() -> InstanceContext {
    InstanceContext { instance_name: "test".into(), resource_dir: None }
}

fn experiment(tolerance: Option<f64>) -> Experiment {
    Experiment { start_time: 0.0, stop_time: None, tolerance }
}

/// An initialized plant: `configure` sets parameters between instantiation and
/// initialization, as a master does.
fn plant_with(
    robot: i32,
    tolerance: Option<f64>,
    configure: impl FnOnce(&mut PlantModel),
) -> (PlantModel, Recorder) {
    let mut p = PlantModel::instantiate(&context()).unwrap();
    p.set_integer(VR_ROBOT, robot).unwrap();
    configure(&mut p);
    let mut log = Recorder::default();
    p.enter_initialization(&experiment(tolerance), &mut log).unwrap();
    p.exit_initialization(&mut log).unwrap();
    (p, log)
}

fn plant(robot: i32) -> PlantModel {
    plant_with(robot, None, |_| {}).0
}

fn reals(p: &PlantModel, first: u32) -> Vec4 {
    Vec4::from_fn(|i, _| p.get_real(first + i as u32))
}

fn set_reals(p: &mut PlantModel, first: u32, values: &[f64]) {
    for (i, v) in values.iter().enumerate() {
        p.set_real(first + i as u32, *v).unwrap();
    }
}

/// PD with gravity compensation (eqs. 4.3, 4.4) on the true state, as the accuracy test uses.
fn pd_torque(p: &PlantModel, q_ref: &Vec4) -> Vec4 {
    let kp = Vec4::new(1000.0, 1000.0, 12000.0, 12000.0);
    let kd = Vec4::new(60.0, 30.0, 300.0, 300.0);
    let q = reals(p, VR_Q);
    let qd = reals(p, VR_QD);
    let g = cft_model::gravity(p.parameters(), &cft_model::Trig::new(&q));
    g + kp.component_mul(&(q_ref - q)) - kd.component_mul(&qd)
}

fn step_with(p: &mut PlantModel, t: f64, tau: &Vec4) -> Result<(), ModelError> {
    set_reals(p, VR_TAU, tau.as_slice());
    p.do_step(t, H, &mut Recorder::default())
}

/// Every Real and Integer value the interface has, as bits.
fn snapshot(p: &PlantModel) -> Vec<u64> {
    let reals = (0..INTERFACE.count(model_description::BaseType::Real) as u32)
        .map(|vr| p.get_real(vr).to_bits());
    let ints = (0..INTERFACE.count(model_description::BaseType::Integer) as u32)
        .map(|vr| p.get_integer(vr) as u64);
    reals.chain(ints).collect()
}

fn q_ref() -> Vec4 {
    Vec4::from(DEFAULT_Q0) + Vec4::new(0.01, 0.02, 0.02, -0.02)
}

#[test]
fn default_q0_is_the_table_4_1_start_of_the_inverse_kinematics() {
    let x0 = Vec4::from(cft_model::trajectory::TABLE_4_1_X0);
    let q = cft_model::joint_coordinates(&x0, cft_model::Branch::Q5Negative).unwrap();
    for i in 0..4 {
        assert!((q[i] - DEFAULT_Q0[i]).abs() <= 1e-15, "joint {i}: {} vs {}", q[i], DEFAULT_Q0[i]);
    }
    assert_eq!(cft_model::Branch::of(&Vec4::from(DEFAULT_Q0)), cft_model::Branch::Q5Negative);
    let x = cft_model::tool_coordinates(&Vec4::from(DEFAULT_Q0));
    assert!((x - x0).amax() < 1e-14);
}

#[test]
fn outputs_at_initialization_equal_the_parameters() {
    let q0 = [0.05, -0.3, -0.4, -0.9];
    let qd0 = [0.01, -0.02, 0.03, -0.04];
    let (p, _) = plant_with(2, None, |p| {
        set_reals(p, VR_Q0, &q0);
        set_reals(p, VR_QD0, &qd0);
        p.set_real(VR_THETA_SCALE + 11, 1.5).unwrap(); // θ12 × 1.5
        p.set_real(VR_ARMATURE + 2, 0.3).unwrap();
    });
    assert_eq!(reals(&p, VR_Q), Vec4::from(q0));
    assert_eq!(reals(&p, VR_QD), Vec4::from(qd0));
    assert_eq!(reals(&p, VR_X_C), cft_model::tool_coordinates(&Vec4::from(q0)));
    let table = cft_model::Parameters::table_b1(cft_model::Robot::Two);
    for i in 0..32 {
        let scale = if i == 11 { 1.5 } else { 1.0 };
        assert_eq!(p.get_real(VR_THETA + i as u32), table.theta[i] * scale);
    }
    for (j, &q0j) in q0.iter().enumerate() {
        let expected = if j == 2 { 0.3 } else { table.armature[j] };
        assert_eq!(p.get_real(VR_ARMATURE_USED + j as u32), expected);
        let step = p.get_real(VR_ENCODER_RESOLUTION + j as u32);
        assert!((p.get_real(VR_Q_MEAS + j as u32) - q0j).abs() <= 0.5 * step);
    }
    assert_eq!(p.get_integer(VR_RHS_EVALUATIONS), 0);
    let k = cft_model::kinetic_energy(p.parameters(), &Vec4::from(q0), &Vec4::from(qd0));
    assert!((p.get_real(VR_KINETIC_ENERGY) - k).abs() <= 1e-15 * k.abs().max(1.0));
}

#[test]
fn mass_matrix_is_positive_definite_at_the_default_start_of_both_robots() {
    for robot in [1, 2] {
        let p = plant(robot);
        assert!(p.get_real(VR_MIN_EIG_M) > 0.0, "robot {robot}: {}", p.get_real(VR_MIN_EIG_M));
    }
}

#[test]
fn gravity_torque_holds_the_arm_still() {
    for robot in [1, 2] {
        let mut p = plant(robot);
        let q0 = reals(&p, VR_Q);
        // The plant's own g(q0) (its evaluation path rounds differently from the free
        // function's; the negative friction slope at rest amplifies a 1e-15 residual).
        let g = p.dynamics().gravity(&cft_model::Trig::new(&q0));
        for n in 0..200 {
            step_with(&mut p, n as f64 * H, &g).unwrap();
        }
        let drift = (reals(&p, VR_Q) - q0).amax();
        let speed = reals(&p, VR_QD).amax();
        assert!(
            drift <= 1e-12 && speed <= 1e-12,
            "robot {robot}: drift {drift:e}, speed {speed:e}"
        );
    }
}

#[test]
fn energy_is_conserved_without_friction_under_a_constant_torque() {
    // With f = 0 and τ constant, K + P − τᵀq is a first integral of eq. 2.2.
    let (mut p, _) = plant_with(1, None, |p| {
        for i in 12..24 {
            p.set_real(VR_THETA_SCALE + i, 0.0).unwrap(); // θ13..θ24: linear friction off
        }
        set_reals(p, VR_QD0, &[0.02, 0.1, 0.2, -0.2]);
    });
    let q0 = reals(&p, VR_Q);
    let tau = cft_model::gravity(p.parameters(), &cft_model::Trig::new(&q0));
    let integral = |p: &PlantModel| p.get_real(VR_ENERGY) - tau.dot(&reals(p, VR_Q));
    let start = integral(&p);
    for n in 0..400 {
        step_with(&mut p, n as f64 * H, &tau).unwrap();
    }
    assert!((reals(&p, VR_Q) - q0).amax() > 1e-3, "the arm moved");
    let drift = (integral(&p) - start).abs() / p.get_real(VR_KINETIC_ENERGY).max(1e-3);
    assert!(drift < 1e-7, "relative drift {drift:e}");
}

#[test]
fn indefinite_mass_matrix_at_the_start_is_a_terminal_refusal_and_the_state_kept() {
    // Robot 2 with the literal published model (armature 0): M is indefinite at the
    // Table 4.1 start (smallest eigenvalue about -0.049).
    let (mut p, log) = plant_with(2, None, |p| set_reals(p, VR_ARMATURE, &[0.0; 4]));
    assert!(p.get_real(VR_MIN_EIG_M) < 0.0);
    assert!(log.warnings.iter().any(|w| w.contains("not positive definite")), "{:?}", log.warnings);
    let tau = cft_model::gravity(p.parameters(), &cft_model::Trig::new(&reals(&p, VR_Q)));
    for h in [H, H / 10.0] {
        set_reals(&mut p, VR_TAU, tau.as_slice());
        let before_inputs = snapshot(&p);
        // No smaller step can repair it (both step sizes are refused alike).
        match p.do_step(0.0, h, &mut Recorder::default()) {
            Err(ModelError::Terminal(m)) => {
                assert!(m.contains("not positive definite"), "{m}");
                assert!(m.contains("t = 0 s"), "{m}");
                assert!(m.contains("joint q"), "{m}");
            }
            other => panic!("expected a terminal refusal, got {other:?}"),
        }
        assert_eq!(snapshot(&p), before_inputs, "the last good state is kept");
    }
}

#[test]
fn falling_into_an_indefinite_mass_matrix_is_refused_at_the_last_good_point() {
    // Robot 1 without armature is (barely) valid at the start and falls with τ = 0.
    let (mut p, _) = plant_with(1, None, |p| set_reals(p, VR_ARMATURE, &[0.0; 4]));
    assert!(p.get_real(VR_MIN_EIG_M) > 0.0);
    let mut t = 0.0;
    let message = loop {
        let before = snapshot(&p);
        match step_with(&mut p, t, &Vec4::zeros()) {
            Ok(()) => t += H,
            Err(e @ (ModelError::Terminal(_) | ModelError::Discard(_))) => {
                assert_eq!(snapshot(&p), before, "the last good state is kept");
                break e;
            }
            Err(e) => panic!("{e}"),
        }
        assert!(t < 2.0, "expected the fall to reach an indefinite M within 2 s");
    };
    assert!(p.get_real(VR_MIN_EIG_M) > 0.0, "the kept state is valid");
    // Leaving the valid model is terminal; a tolerance that was not met is a plain discard.
    match &message {
        ModelError::Terminal(m) => assert!(m.contains("not positive definite"), "{m}"),
        ModelError::Discard(m) => assert!(m.contains("tolerance"), "{m}"),
        ModelError::Error(m) => panic!("{m}"),
    }
    let text = message.to_string();
    assert!(text.contains(&format!("stays at t = {t} s")), "{text}");
}

/// q and q̇ of robot 1 with τ = 0 after the communication steps `steps` from t = 0.
fn falling_robot_1_after(steps: &[f64]) -> Result<[f64; 8], ModelError> {
    let mut p = plant(1);
    let mut t = 0.0;
    for &h in steps {
        p.do_step(t, h, &mut Recorder::default())?;
        t += h;
    }
    let mut x = [0.0; 8];
    x.copy_from_slice(p.state().as_slice());
    Ok(x)
}

#[test]
fn regression_a_long_step_was_refused_as_terminal_when_a_trial_stage_left_the_model() {
    // Robot 1 with τ = 0: the first trial step of a 0.4 s communication step reaches a q
    // where M(q) is not positive definite, far beyond where the arm is at 0.4 s. That trial
    // is a rejected internal step (retried shorter), not the end of the run.
    let one = falling_robot_1_after(&[0.4]).expect("one step of 0.4 s");
    let two = falling_robot_1_after(&[0.2, 0.2]).expect("two steps of 0.2 s");
    for (j, (a, b)) in one.iter().zip(&two).enumerate() {
        assert!((a - b).abs() <= 1e-6 * (1.0 + a.abs()), "x[{j}]: {a} vs {b}");
    }
    let start = falling_robot_1_after(&[]).unwrap();
    let fallen = (0..4).map(|j| (one[j] - start[j]).abs()).fold(0.0, f64::max);
    assert!(fallen > 1e-2, "the arm fell: q {:?} -> {:?}", &start[..4], &one[..4]);
}

#[test]
fn regression_a_step_shorter_than_the_integrator_resolution_was_refused_as_a_discard() {
    // fmi2DoStep(0, 1e-30) was refused "the internal step size fell to 1e-30 s" with the
    // advice that a smaller step may succeed; it is one internal step, and it does not
    // shrink the step size the integrator carries to the next communication step.
    for h in [1e-30, 1e-320] {
        let mut p = plant(1);
        let mut reference = plant(1);
        p.do_step(0.0, h, &mut Recorder::default()).unwrap_or_else(|e| panic!("h = {h}: {e}"));
        assert!(p.state().iter().all(|x| x.is_finite()));
        let q0 = reference.q();
        assert!((p.q() - q0).amax() < 1e-12, "h = {h}: {:?} vs {q0:?}", p.q());
        // Both continue with a regular step alike: as many internal steps (the carried step
        // was not shrunk), the first stage handed in by the tiny step instead of evaluated.
        p.do_step(h, H, &mut Recorder::default()).unwrap();
        reference.do_step(0.0, H, &mut Recorder::default()).unwrap();
        let evaluations = |p: &PlantModel| p.get_integer(VR_RHS_EVALUATIONS);
        assert_eq!(evaluations(&p) + 1, evaluations(&reference));
        assert!((p.state() - reference.state()).amax() < 1e-12);
    }
}

#[test]
fn a_tolerance_that_cannot_be_met_in_max_substeps_is_discarded_not_terminal() {
    let (mut p, _) = plant_with(1, None, |p| p.set_integer(VR_MAX_SUBSTEPS, 1).unwrap());
    let tau = pd_torque(&p, &q_ref());
    set_reals(&mut p, VR_TAU, tau.as_slice());
    let before_step = snapshot(&p);
    match p.do_step(0.0, H, &mut Recorder::default()) {
        Err(ModelError::Discard(m)) => {
            assert!(m.contains("max_substeps = 1"), "{m}");
            assert!(m.contains("of joint q"), "{m}");
        }
        other => panic!("expected a discard, got {other:?}"),
    }
    assert_eq!(snapshot(&p), before_step, "the last good state is kept");
}

#[test]
fn regression_an_experiment_tolerance_outside_rel_tol_range_was_accepted() {
    // A tolerance of 10 ran the integrator with q1 22 % off; it replaces rel_tol, so it
    // must lie in rel_tol's declared range [1e-15, 1], both bounds included.
    for tol in [10.0, 1.0 + f64::EPSILON, 1e-16, 0.0, -1e-8, f64::NAN, f64::INFINITY] {
        let mut p = PlantModel::instantiate(&context()).unwrap();
        match p.enter_initialization(&experiment(Some(tol)), &mut Recorder::default()) {
            Err(ModelError::Error(m)) => {
                assert!(m.contains("rel_tol's range [1e-15, 1]"), "{tol}: {m}");
            }
            other => panic!("tolerance {tol}: expected an error, got {other:?}"),
        }
    }
    for tol in [1.0, 1e-15, 1e-6] {
        let (p, _) = plant_with(1, Some(tol), |_| {});
        assert_eq!(p.settings().rel_tol, tol);
    }
}

#[test]
fn the_experiment_tolerance_replaces_rel_tol_and_scales_abs_tol() {
    let evaluations = |tolerance: Option<f64>| {
        let (mut p, log) = plant_with(1, tolerance, |_| {});
        assert_eq!(log.model.len(), usize::from(tolerance.is_some()));
        let tau = pd_torque(&p, &q_ref());
        step_with(&mut p, 0.0, &tau).unwrap();
        let tol = tolerance.unwrap_or(DEFAULT_REL_TOL);
        assert_eq!(p.settings().rel_tol, tol);
        assert_eq!(p.settings().abs_tol, DEFAULT_ABS_TOL * (tol / DEFAULT_REL_TOL));
        p.get_integer(VR_RHS_EVALUATIONS)
    };
    let loose = evaluations(Some(1e-4));
    let default = evaluations(None);
    let tight = evaluations(Some(1e-10));
    assert!(loose < default && default < tight, "{loose} {default} {tight}");
}

#[test]
fn serialize_and_deserialize_continue_bit_for_bit() {
    let (mut p, _) = plant_with(2, None, |p| {
        set_reals(p, VR_NOISE_STD, &[1e-4, 1e-3, 1e-3, 1e-3]);
        p.set_integer(VR_NOISE_SEED, 77).unwrap();
    });
    let mut t = 0.0;
    for _ in 0..100 {
        let tau = pd_torque(&p, &q_ref());
        step_with(&mut p, t, &tau).unwrap();
        t += H;
    }
    let mut bytes = Vec::new();
    p.serialize(&mut bytes);
    let mut copy = PlantModel::deserialize(&bytes).unwrap();
    assert_eq!(snapshot(&copy), snapshot(&p));
    for _ in 0..100 {
        let tau = pd_torque(&p, &q_ref());
        step_with(&mut p, t, &tau).unwrap();
        step_with(&mut copy, t, &tau).unwrap();
        t += H;
        assert_eq!(snapshot(&copy), snapshot(&p));
    }
    let mut again = Vec::new();
    copy.serialize(&mut again);
    let mut original = Vec::new();
    p.serialize(&mut original);
    assert_eq!(again, original);
}

#[test]
fn deserialize_rejects_bytes_that_are_not_a_plant_state() {
    let mut bytes = Vec::new();
    plant(1).serialize(&mut bytes);
    assert!(PlantModel::deserialize(&bytes).is_ok());
    for cut in [0, 4, 8, 20, bytes.len() - 1] {
        assert!(
            matches!(PlantModel::deserialize(&bytes[..cut]), Err(ModelError::Error(_))),
            "cut at {cut}"
        );
    }
    let mut longer = bytes.clone();
    longer.push(0);
    assert!(PlantModel::deserialize(&longer).is_err());
    let mut bad_robot = bytes.clone();
    bad_robot[8] = 9;
    assert!(PlantModel::deserialize(&bad_robot).is_err());
}

#[test]
fn q_meas_is_an_exact_multiple_of_the_resolution() {
    for noise in [0.0, 2e-3] {
        let (mut p, _) = plant_with(1, None, |p| set_reals(p, VR_NOISE_STD, &[noise; 4]));
        let mut t = 0.0;
        for _ in 0..50 {
            let tau = pd_torque(&p, &q_ref());
            step_with(&mut p, t, &tau).unwrap();
            t += H;
            for j in 0..4u32 {
                let step = p.get_real(VR_ENCODER_RESOLUTION + j);
                let m = p.get_real(VR_Q_MEAS + j);
                assert_eq!(
                    m,
                    (m / step).round() * step,
                    "joint {j}: {m} is not a multiple of {step}"
                );
                if noise == 0.0 {
                    assert!((m - p.get_real(VR_Q + j)).abs() <= 0.5 * step * (1.0 + 1e-12));
                }
            }
        }
    }
}

#[test]
fn noise_with_the_same_seed_reproduces_and_different_seeds_differ() {
    let run = |seed: i32| {
        let (mut p, _) = plant_with(1, None, |p| {
            set_reals(p, VR_ENCODER_RESOLUTION, &[0.0; 4]);
            set_reals(p, VR_NOISE_STD, &[1e-3; 4]);
            p.set_integer(VR_NOISE_SEED, seed).unwrap();
        });
        let g = cft_model::gravity(p.parameters(), &cft_model::Trig::new(&reals(&p, VR_Q)));
        let mut readings = vec![reals(&p, VR_Q_MEAS) - reals(&p, VR_Q)];
        for n in 0..20 {
            step_with(&mut p, n as f64 * H, &g).unwrap();
            readings.push(reals(&p, VR_Q_MEAS) - reals(&p, VR_Q));
        }
        readings
    };
    let a = run(5);
    assert_eq!(a, run(5));
    let b = run(6);
    assert!(a.iter().zip(&b).all(|(x, y)| (x - y).amax() > 0.0));
    // The noise is noise: not constant, of the set size.
    let rms = (a.iter().map(|d| d.norm_squared()).sum::<f64>() / (4.0 * a.len() as f64)).sqrt();
    assert!(rms > 0.5e-3 && rms < 2e-3, "{rms}");
}

#[test]
fn parameters_outside_their_domain_are_refused() {
    let mut p = PlantModel::instantiate(&context()).unwrap();
    assert!(p.set_integer(VR_ROBOT, 3).is_err());
    assert!(p.set_integer(VR_MAX_SUBSTEPS, 0).is_err());
    assert!(p.set_real(VR_REL_TOL, 0.0).is_err());
    assert!(p.set_real(VR_NOISE_STD, -1.0).is_err());
    assert!(p.set_integer(VR_INTEGRATOR, 0).is_err());
    assert!(p.set_integer(VR_INTEGRATOR, 3).is_err());
    assert_eq!(p.get_integer(VR_ROBOT), 1);
    assert_eq!(p.get_integer(VR_INTEGRATOR), DEFAULT_INTEGRATOR.number());
}

#[test]
fn the_first_stage_derived_from_the_last_one_equals_a_fresh_evaluation() {
    // f(x_n, τ_n) = f(x_n, τ_{n−1}) + [0; M(q_n)⁻¹(τ_n − τ_{n−1})]: eq. 2.2 is affine in τ.
    for robot in [1, 2] {
        let mut p = plant(robot);
        let mut t = 0.0;
        for n in 0..200 {
            let tau = pd_torque(&p, &q_ref());
            step_with(&mut p, t, &tau).unwrap();
            t += H;
            let stage = *p.last_stage().expect("a successful step keeps its last stage");
            let fresh_old = p.ode(p.state(), &tau).unwrap();
            assert_eq!(stage.derivative, fresh_old, "the last stage is f(x(t+h), τ) itself");
            let tau_new = pd_torque(&p, &q_ref());
            let derived = stage.with_inputs(&tau_new).unwrap();
            let fresh = p.ode(p.state(), &tau_new).unwrap();
            let scale = fresh.abs().max().max(1.0);
            assert!(
                (derived - fresh).abs().max() <= 1e-12 * scale,
                "robot {robot}, step {n}: {derived} vs {fresh}"
            );
        }
    }
}

#[test]
fn both_integrators_agree_with_a_tight_dormand_prince_run() {
    // The default pair and Dormand–Prince at their default tolerances against DP at 1e-12,
    // 0.5 s of the PD response from rest (the set-point step crosses the steep friction).
    let run = |robot: i32, method: i32, tolerance: f64| {
        let (mut p, _) = plant_with(robot, None, |p| {
            p.set_integer(VR_INTEGRATOR, method).unwrap();
            p.set_real(VR_REL_TOL, tolerance).unwrap();
            p.set_real(VR_ABS_TOL, tolerance).unwrap();
        });
        let mut t = 0.0;
        let mut path = vec![];
        let mut evaluations = 0;
        for _ in 0..1000 {
            let tau = pd_torque(&p, &q_ref());
            step_with(&mut p, t, &tau).unwrap();
            t += H;
            path.push(reals(&p, VR_Q));
            evaluations += p.get_integer(VR_RHS_EVALUATIONS);
        }
        (path, f64::from(evaluations) / 1000.0)
    };
    for robot in [1, 2] {
        let (reference, _) = run(robot, 1, 1e-12);
        for (method, tolerance) in [(2, DEFAULT_REL_TOL), (1, 1e-9)] {
            let (path, per_step) = run(robot, method, tolerance);
            let worst =
                path.iter().zip(&reference).map(|(a, b)| (a - b).abs().max()).fold(0.0, f64::max);
            assert!(worst < 1e-9, "robot {robot}, integrator {method}: {worst:e}");
            assert!(per_step >= 3.0, "robot {robot}, integrator {method}: {per_step} evaluations");
        }
    }
}
