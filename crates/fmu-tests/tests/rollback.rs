//! A master that rolls back with fmi2GetFMUstate/fmi2SetFMUstate (FMI 2.0 §2.1.8) gets
//! exactly what a master that never went wrong gets: redoing a step in two halves, halving
//! the step after a discard, and moving a serialized state into a new instance all continue
//! bit for bit like a fresh run of the accepted steps.

// The fmi2 enumerators keep their C names, also in patterns.
#![allow(non_upper_case_globals)]

use fmi_runtime::fmi2::ffi::*;
use fmu_tests::cases::{CASES, Case, PLANT};
use fmu_tests::instance::Instance;

/// Instance `k` of `case` after `steps` steps of the default size.
fn warmed_up(case: &Case, k: usize, steps: usize) -> Instance {
    let inst = case.start(k);
    let h = case.step_size();
    for n in 0..steps {
        (case.inputs)(&inst, k, n);
        inst.step_ok(n as f64 * h, h);
    }
    inst
}

#[track_caller]
fn last_successful_time(inst: &Instance) -> f64 {
    let (s, t) = inst.real_status(fmi2LastSuccessfulTime);
    assert_eq!(s, fmi2OK, "{:?}", inst.log().all());
    t
}

#[test]
fn rolling_back_a_step_and_redoing_it_in_two_halves_matches_a_fresh_run() {
    const N0: usize = 20;
    for case in CASES {
        let h = case.step_size();
        let t0 = N0 as f64 * h;
        let a = warmed_up(case, 1, N0);
        let saved = a.get_state();
        let at_save = a.snapshot();

        (case.inputs)(&a, 1, N0);
        a.step_ok(t0, h);
        assert_ne!(
            a.snapshot(),
            at_save,
            "{}: the step changed nothing, the rollback would prove nothing",
            case.id
        );
        assert_eq!(a.set_state(saved), fmi2OK, "{:?}", a.log().all());
        assert_eq!(
            a.snapshot(),
            at_save,
            "{}: fmi2SetFMUstate did not restore every value",
            case.id
        );
        assert_eq!(last_successful_time(&a).to_bits(), t0.to_bits(), "{}", case.id);

        let b = warmed_up(case, 1, N0);
        for inst in [&a, &b] {
            (case.inputs)(inst, 1, N0);
            inst.step_ok(t0, h / 2.0);
            (case.inputs)(inst, 1, N0);
            inst.step_ok(t0 + h / 2.0, h / 2.0);
        }
        assert_eq!(
            a.snapshot(),
            b.snapshot(),
            "{}: the redone halves differ from a fresh run's",
            case.id
        );
        assert_eq!(last_successful_time(&a).to_bits(), last_successful_time(&b).to_bits());
    }
}

/// The plant with an internal step budget so small that a long communication step is
/// discarded; the master halves the step until it is accepted.
#[test]
fn halving_the_step_after_a_discard_matches_a_run_of_the_accepted_steps() {
    let configure = |i: &Instance| {
        (PLANT.configure)(i, 0);
        i.set_integer("max_substeps", 3);
    };
    let start = |name: &str| {
        let inst = Instance::create(PLANT.fmu(), name);
        inst.initialize_with(0.0, configure);
        inst
    };
    let a = start("halving");
    let mut accepted = Vec::new();
    let mut discards = 0;
    let mut t = 0.0;
    let mut state = a.get_state();
    while accepted.len() < 12 {
        a.update_state(&mut state);
        let mut h = 0.05;
        loop {
            // The inputs are part of the state: set them again after every roll back.
            (PLANT.inputs)(&a, 0, accepted.len());
            match a.step(t, h) {
                fmi2OK => break,
                fmi2Discard => {
                    discards += 1;
                    assert_eq!(
                        last_successful_time(&a).to_bits(),
                        t.to_bits(),
                        "a discarded step moved the time"
                    );
                    assert_eq!(a.status(fmi2DoStepStatus), (fmi2OK, fmi2Discard));
                    assert_eq!(a.set_state(state), fmi2OK, "{:?}", a.log().all());
                    h /= 2.0;
                    assert!(
                        h > 1e-6,
                        "no step size is accepted: {:?}",
                        a.messages(fmi2Discard).last()
                    );
                }
                s => panic!("fmi2DoStep returned {}: {:?}", status_name(s), a.log().all()),
            }
        }
        accepted.push((t, h));
        t += h;
    }
    assert!(discards > 0, "the step budget never forced a discard: the test proves nothing");

    let b = start("straight");
    for (n, &(t, h)) in accepted.iter().enumerate() {
        (PLANT.inputs)(&b, 0, n);
        b.step_ok(t, h);
    }
    assert_eq!(
        a.snapshot(),
        b.snapshot(),
        "rolling back after {discards} discards changed the result"
    );
}

#[test]
fn a_state_serialized_into_a_new_instance_continues_identically() {
    const N0: usize = 30;
    for case in CASES {
        let h = case.step_size();
        let a = warmed_up(case, 3, N0);
        let blob = a.serialize(a.get_state());

        // A fresh instance, still in state Instantiated, takes over the whole state.
        let b = Instance::create(case.fmu(), "receiver");
        let (s, state) = b.deserialize(&blob);
        assert_eq!(s, fmi2OK, "{:?}", b.log().all());
        assert_eq!(b.set_state(state), fmi2OK, "{:?}", b.log().all());
        assert_eq!(
            b.snapshot(),
            a.snapshot(),
            "{}: the deserialized state shows other values",
            case.id
        );
        assert_eq!(last_successful_time(&b).to_bits(), last_successful_time(&a).to_bits());

        for n in N0..2 * N0 {
            for inst in [&a, &b] {
                (case.inputs)(inst, 3, n);
                inst.step_ok(n as f64 * h, h);
            }
            assert_eq!(
                b.snapshot(),
                a.snapshot(),
                "{}: the continuations differ at step {n}",
                case.id
            );
        }
        // Nothing hidden differs either: the states serialize to the same bytes.
        assert_eq!(b.serialize(b.get_state()), a.serialize(a.get_state()), "{}", case.id);
    }
}
