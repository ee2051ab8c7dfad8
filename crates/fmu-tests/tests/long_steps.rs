//! A long communication step of the plant is integrated, not refused: inside one step the
//! integrator's trial stages may reach states where the model is not valid (M(q) not
//! positive definite far along the falling arm), and such a trial is a rejected internal
//! step that shrinks, never a refusal of the communication step. Only a trajectory that
//! itself reaches the edge of the valid model ends the run (`terminal.rs`).
//!
//! Robot 1 with τ = 0, through the C ABI of both FMI versions: one step of 0.4 s reaches
//! the state that two steps of 0.2 s reach, to the integrator's tolerance.

use fmi_runtime::fmi2::ffi::*;
use fmu_tests::cases::PLANT;
use fmu_tests::cases3::PLANT3;
use fmu_tests::fmu3::types::fmi3OK;
use fmu_tests::instance::Instance;
use fmu_tests::instance3::Instance3;

/// How far the two ways may differ: the integrator bounds each internal step's local error
/// by abs_tol + rel_tol·|x| (1e-8 each by default); the two ways take different internal
/// steps, so their global errors over 0.4 s of free fall differ by a few hundred of them.
const AGREEMENT: f64 = 1e-6;

fn assert_close(one: &[f64], two: &[f64], what: &str) {
    assert_eq!(one.len(), two.len());
    for (j, (a, b)) in one.iter().zip(two).enumerate() {
        assert!(a.is_finite() && b.is_finite(), "{what}[{j}]: {a} vs {b}");
        let scale = 1.0 + a.abs().max(b.abs());
        assert!((a - b).abs() <= AGREEMENT * scale, "{what}[{j}]: one step {a}, two steps {b}");
    }
}

/// q and q̇ of robot 1 with τ = 0 at 0.4 s, after the communication steps `steps`.
fn fmi2_state_after(steps: &[f64]) -> Vec<f64> {
    let plant = Instance::new(PLANT.fmu(), "robot1-long-step", true).expect("instantiates");
    plant.initialize(0.0);
    let mut t = 0.0;
    for &h in steps {
        let status = plant.step(t, h);
        assert_eq!(status, fmi2OK, "fmi2DoStep({t}, {h}): {:?}", plant.log().all());
        t += h;
    }
    let md = &PLANT.fmu().md;
    let mut vrs = md.array("q", 4);
    vrs.extend(md.array("qd", 4));
    plant.reals(&vrs)
}

#[test]
fn fmi2_a_long_step_whose_trial_stages_leave_the_model_is_integrated_not_refused() {
    let one = fmi2_state_after(&[0.4]);
    let two = fmi2_state_after(&[0.2, 0.2]);
    assert_close(&one, &two, "fmi2 [q; qd]");
    // The arm has moved: the step did integrate 0.4 s of the fall.
    let start = fmi2_state_after(&[]);
    let fallen = (0..4).map(|j| (one[j] - start[j]).abs()).fold(0.0, f64::max);
    assert!(fallen > 1e-2, "q {:?} -> {:?}", &start[..4], &one[..4]);
}

fn fmi3_state_after(steps: &[f64]) -> Vec<f64> {
    let plant = Instance3::new(PLANT3.fmu(), "robot1-long-step", true).expect("instantiates");
    plant.initialize_with(0.0, |_| {});
    let mut t = 0.0;
    for &h in steps {
        let (status, out) = plant.step(t, h);
        assert_eq!(status, fmi3OK, "fmi3DoStep({t}, {h}): {:?}", plant.log().all());
        assert_eq!(out.terminate_simulation, 0, "terminateSimulation");
        t += h;
    }
    let (status, values) = plant.get_float64(&[plant.vr("q"), plant.vr("qd")]);
    assert_eq!(status, fmi3OK, "{:?}", plant.log().all());
    values
}

#[test]
fn fmi3_a_long_step_whose_trial_stages_leave_the_model_is_integrated_not_refused() {
    let one = fmi3_state_after(&[0.4]);
    let two = fmi3_state_after(&[0.2, 0.2]);
    assert_close(&one, &two, "fmi3 [q; qd]");
    assert_eq!(one, fmi2_state_after(&[0.4]), "FMI 3.0 steps bit for bit as FMI 2.0");
}
