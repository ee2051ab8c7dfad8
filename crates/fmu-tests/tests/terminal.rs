//! A refused step tells a generic master whether to stop, through the C ABI: after
//! fmi2DoStep returns fmi2Discard, fmi2GetBooleanStatus(fmi2Terminated) answers
//!
//! - fmi2True when no smaller step can repair the refusal (the plant leaves its valid model:
//!   M(q) not positive definite; its integrator's step collapses to the resolution of the
//!   time axis; the controller's state or trajectory is no longer finite),
//!   so that fmusim, fmpy's `simulate_fmu` or the FMI Compliance Checker end the run there
//!   with fmi2Terminate instead of calling fmi2DoStep again;
//! - fmi2False when a smaller step may succeed (the plant's integrator could not meet its
//!   tolerance within `max_substeps` internal steps), and the message says so.
//!
//! The same holds for the inputs of the controller: τ not finite for the inputs just set is
//! a refusal of those inputs (fmi2SetReal → fmi2Discard), not of a step.

use fmi_runtime::fmi2::ffi::*;
use fmu_tests::cases::{CONTROLLER, PLANT};
use fmu_tests::instance::Instance;

fn terminated(inst: &Instance) -> (fmi2Status, fmi2Boolean) {
    let mut v: fmi2Boolean = 99;
    // SAFETY: the component is live; `v` is writable.
    let s = unsafe { (inst.api().get_boolean_status)(inst.component(), fmi2Terminated, &mut v) };
    (s, v)
}

/// Steps `inst` by `h` from 0 until a step is not fmi2OK (at most `limit` s); returns the
/// start time of that step and its status.
fn step_until_refused(inst: &Instance, h: f64, limit: f64) -> (f64, fmi2Status) {
    let mut t = 0.0;
    loop {
        assert!(t < limit, "{}: no refused step within {limit} s", inst.name());
        let s = inst.step(t, h);
        if s != fmi2OK {
            return (t, s);
        }
        assert_eq!(terminated(inst), (fmi2OK, fmi2False), "{} at t = {t}", inst.name());
        t += h;
    }
}

#[test]
fn robot_2_unactuated_ends_at_its_first_refused_step_with_fmi2_terminated_true() {
    let plant = Instance::new(PLANT.fmu(), "robot2-tau0", true).expect("instantiates");
    plant.initialize_with(0.0, |i| i.set_integer("robot", 2));
    let h = PLANT.step_size();
    assert_eq!(h, 5e-4);
    let (t, status) = step_until_refused(&plant, h, 2.0);
    assert_eq!(status, fmi2Discard, "{:?}", plant.log().all());
    // The arm falls for about 0.4 s before M(q) loses positive definiteness.
    assert!((0.40..0.41).contains(&t), "first refused step at t = {t}");
    assert_eq!(terminated(&plant), (fmi2OK, fmi2True));
    let messages = plant.messages(fmi2Discard);
    assert!(
        messages.iter().any(|m| m.contains("positive definite") && m.contains("fmi2Terminated")),
        "{messages:?}"
    );
    assert_eq!(plant.real_status(fmi2LastSuccessfulTime), (fmi2OK, t));
    // The clean end a generic master takes.
    assert_eq!(plant.terminate(), fmi2OK, "{:?}", plant.log().all());
}

/// The instant named in a refusal message: the number after its first "at t = ".
fn instant_in(message: &str) -> f64 {
    let rest = &message[message.find("at t = ").expect("the message names an instant") + 7..];
    let end = rest.find(' ').unwrap_or(rest.len());
    rest[..end].parse().unwrap_or_else(|_| panic!("no instant in {message:?}"))
}

#[test]
fn an_integrator_step_that_collapses_is_terminal_whatever_the_communication_step() {
    // Robot 1 with tau = 0 falls until M(q) is close to singular (about 0.6546 s): there the
    // integrator shrinks its step to the resolution of the time axis without meeting its
    // tolerance. A smaller communication step meets the same wall at the same instant, so
    // the refusal must end the run (fmi2Terminated = true), not invite a smaller step.
    let mut walls = Vec::new();
    for h in [5e-4, 1e-5] {
        let plant = Instance::new(PLANT.fmu(), "robot1-tau0", true).expect("instantiates");
        plant.initialize(0.0);
        let (t, status) = step_until_refused(&plant, h, 2.0);
        assert_eq!(status, fmi2Discard, "h = {h}: {:?}", plant.log().all());
        assert_eq!(terminated(&plant), (fmi2OK, fmi2True), "h = {h}, refused at t = {t}");
        let message = plant.messages(fmi2Discard).pop().expect("the refusal is logged");
        assert!(
            message.contains("step size fell") && message.contains("fmi2Terminated"),
            "{message}"
        );
        let wall = instant_in(&message);
        assert!(t <= wall && wall < t + h, "h = {h}: the wall {wall} is not in [{t}, {t} + h]");
        assert_eq!(plant.real_status(fmi2LastSuccessfulTime), (fmi2OK, t));
        assert_eq!(plant.terminate(), fmi2OK, "{:?}", plant.log().all());
        walls.push(wall);
    }
    assert!((0.65..0.66).contains(&walls[0]), "{walls:?}");
    assert!((walls[0] - walls[1]).abs() < 1e-9, "the wall moved with the step: {walls:?}");
}

#[test]
fn a_tolerance_that_was_not_met_is_a_discard_with_fmi2_terminated_false() {
    let plant = Instance::new(PLANT.fmu(), "one-substep", true).expect("instantiates");
    plant.initialize_with(0.0, |i| {
        i.set_integer("robot", 2);
        i.set_integer("max_substeps", 1);
    });
    let (t, status) = step_until_refused(&plant, PLANT.step_size(), 2.0);
    assert_eq!(status, fmi2Discard, "{:?}", plant.log().all());
    assert_eq!(terminated(&plant), (fmi2OK, fmi2False), "at t = {t}");
    let messages = plant.messages(fmi2Discard);
    assert!(
        messages
            .iter()
            .any(|m| m.contains("tolerance") && m.contains("a smaller step may succeed")),
        "{messages:?}"
    );
}

#[test]
fn a_controller_state_that_overflows_ends_the_controller_with_fmi2_terminated_true() {
    // A base position q1 of 1e155 m: τ stays finite (the base translation enters the
    // dynamics only through its velocity, linearly), but the squared tracking error of the
    // error index (eq. 4.7) and the adaptation's W^T s overflow in the step: the
    // controller's own state is no longer finite, which no smaller step repairs.
    let ctl = Instance::new(CONTROLLER.fmu(), "overflow", true).expect("instantiates");
    ctl.initialize(0.0);
    let q = CONTROLLER.fmu().md.array("q", 4);
    let h = CONTROLLER.step_size();
    ctl.step_ok(0.0, h);
    let mut inputs = ctl.reals(&q);
    inputs[0] = 1e155;
    assert_eq!(ctl.set_reals(&q, &inputs), fmi2OK, "{:?}", ctl.log().all());
    assert_eq!(ctl.step(h, h), fmi2Discard, "{:?}", ctl.log().all());
    assert_eq!(terminated(&ctl), (fmi2OK, fmi2True));
    let messages = ctl.messages(fmi2Discard);
    assert!(
        messages.iter().any(|m| m.contains("not finite") && m.contains("fmi2Terminated")),
        "{messages:?}"
    );
    assert_eq!(ctl.terminate(), fmi2OK);
}

#[test]
fn inputs_that_make_tau_non_finite_are_refused_at_fmi2_set_real_not_as_a_terminal_step() {
    let ctl = Instance::new(CONTROLLER.fmu(), "huge-inputs", true).expect("instantiates");
    ctl.initialize(0.0);
    let q = CONTROLLER.fmu().md.array("q", 4);
    let h = CONTROLLER.step_size();
    ctl.step_ok(0.0, h);
    // A refused setter: fmi2Error, and nothing changed (never fmi2Discard from a setter).
    let status = ctl.set_reals(&q, &[1e307; 4]);
    assert_eq!(status, fmi2Error, "{:?}", ctl.log().all());
    assert_eq!(terminated(&ctl), (fmi2OK, fmi2False));
    // The inputs stay at their last good values: the next step runs.
    ctl.step_ok(h, h);
}
