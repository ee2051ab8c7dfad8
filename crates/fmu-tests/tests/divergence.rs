//! A set-up that leaves the model's valid region ends with fmi2Discard (or fmi2Error) and a
//! message naming the cause — never with NaN outputs — and fmi2LastSuccessfulTime is the
//! end of the last accepted step.
//!
//! * The plant with the literal published model of robot 2 (armature 0: `armature[i]` = 0,
//!   while the start −1 means the robot's default) at the Table 4.1 start: M(q) is not
//!   positive definite there.
//! * Two robots in closed loop with the mutual synchronization controller and a negative
//!   weight k (eq. 3.2: q_r = q_d − k Σ (q_i − q_j) then amplifies the robots' difference)
//!   diverge, where the same loop with k = 0 runs.

use fmi_runtime::fmi2::ffi::*;
use fmu_tests::cases::{CONTROLLER, PLANT};
use fmu_tests::instance::Instance;
use fmu_tests::md::BaseType;

#[track_caller]
fn assert_all_reals_finite(inst: &Instance, when: &str) {
    let md = &inst.fmu.md;
    let vrs = md.all(BaseType::Real);
    let values = inst.reals(&vrs);
    for (vr, x) in vrs.iter().zip(&values) {
        let name = &md.lookup(BaseType::Real, *vr).expect("listed").name;
        assert!(x.is_finite(), "{} {when}: {name} = {x}", inst.name());
    }
}

/// The failure of a step: its status and the messages logged with that status.
struct Failure {
    status: fmi2Status,
    messages: Vec<String>,
}

#[track_caller]
fn failure(inst: &Instance, status: fmi2Status) -> Failure {
    assert!(
        status == fmi2Discard || status == fmi2Error,
        "{} returned {}",
        inst.name(),
        status_name(status)
    );
    let messages = inst.messages(status);
    assert!(
        !messages.is_empty(),
        "{} returned {} without a message",
        inst.name(),
        status_name(status)
    );
    Failure { status, messages }
}

#[test]
fn literal_robot_2_model_at_the_table_4_1_start_is_refused_naming_positive_definiteness() {
    let plant = Instance::new(PLANT.fmu(), "robot2-literal", true).expect("instantiates");
    plant.initialize_with(0.0, |i| {
        i.set_integer("robot", 2);
        for j in 1..=4 {
            i.set_real(&format!("armature[{j}]"), 0.0);
        }
    });
    assert!(
        plant.real("min_eig_M") <= 0.0,
        "the literal model is not indefinite at the start: nothing to test"
    );
    let h = PLANT.step_size();
    let mut t = 0.0;
    let status = loop {
        assert!(t < 10.0, "10 s without a refused step");
        let s = plant.step(t, h);
        if s != fmi2OK {
            break s;
        }
        assert_all_reals_finite(&plant, &format!("after the step to {}", t + h));
        t += h;
    };
    let f = failure(&plant, status);
    assert!(
        f.messages.iter().any(|m| m.contains("positive definite") && m.contains("q4")),
        "the message does not name the cause: {:?}",
        f.messages
    );
    assert_all_reals_finite(&plant, "after the refused step");
    assert_eq!(plant.real_status(fmi2LastSuccessfulTime), (fmi2OK, t));
}

/// Two plants (robots 1 and 2) and their controllers, coupled as in chapter 4 (Gauss–Seidel:
/// positions → controllers → τ → plants), for at most `steps` steps. Returns the time of the
/// first failure, with which instance failed and how.
fn closed_loop(k: f64, steps: usize) -> Option<(f64, String, Failure, f64)> {
    let h = PLANT.step_size();
    let plants: Vec<Instance> = (1..=2)
        .map(|r| {
            let i = Instance::new(PLANT.fmu(), &format!("plant{r}"), true).expect("instantiates");
            i.initialize_with(0.0, |i| i.set_integer("robot", r));
            i
        })
        .collect();
    let controllers: Vec<Instance> = (1..=2)
        .map(|r| {
            let i = Instance::new(CONTROLLER.fmu(), &format!("controller{r}"), true)
                .expect("instantiates");
            i.initialize_with(0.0, |i| {
                i.set_integer("robot", r);
                i.set_real("k", k);
            });
            i
        })
        .collect();
    let (p, c) = (&PLANT.fmu().md, &CONTROLLER.fmu().md);
    let (q_meas, tau_in) = (p.array("q_meas", 4), p.array("tau", 4));
    let (q_in, q_other_in, tau_out) = (c.array("q", 4), c.array("q_other", 4), c.array("tau", 4));
    let mut t = 0.0;
    for _ in 0..steps {
        let q: Vec<Vec<f64>> = plants.iter().map(|pl| pl.reals(&q_meas)).collect();
        for r in 0..2 {
            let ctl = &controllers[r];
            for s in [ctl.set_reals(&q_in, &q[r]), ctl.set_reals(&q_other_in, &q[1 - r])] {
                if s > fmi2Warning {
                    return Some((t, ctl.name().into(), failure(ctl, s), t));
                }
            }
            let s = plants[r].set_reals(&tau_in, &ctl.reals(&tau_out));
            assert!(s <= fmi2Warning, "{:?}", plants[r].log().all());
        }
        for inst in controllers.iter().chain(&plants) {
            let s = inst.step(t, h);
            if s > fmi2Warning {
                let (st, last) = inst.real_status(fmi2LastSuccessfulTime);
                assert_eq!(st, fmi2OK);
                assert_all_reals_finite(inst, "after the refused step");
                return Some((t, inst.name().into(), failure(inst, s), last));
            }
        }
        t += h;
        for inst in controllers.iter().chain(&plants) {
            assert_all_reals_finite(inst, &format!("at t = {t}"));
        }
    }
    None
}

#[test]
fn a_negative_synchronization_weight_ends_the_closed_loop_with_a_named_cause_and_no_nan() {
    const STEPS: usize = 200;
    assert!(
        closed_loop(0.0, STEPS).is_none(),
        "the loop fails even with k = 0: it cannot show what k does"
    );
    let (t, who, f, last) =
        closed_loop(-20.0, STEPS).expect("k = -20 did not destabilize the loop");
    assert_eq!(
        last.to_bits(),
        t.to_bits(),
        "{who}: fmi2LastSuccessfulTime is not the last accepted time"
    );
    let causes = ["cannot be met", "step size fell", "not finite", "positive definite", "unstable"];
    assert!(
        f.messages.iter().any(|m| causes.iter().any(|c| m.contains(c)) && m.contains("t = ")),
        "{who} returned {} at t = {t} without naming time and cause: {:?}",
        status_name(f.status),
        f.messages
    );
}
