//! Instances are independent (FMI 2.0 §2.1.1, FMI 3.0 §2.3.1: distinct instances may run on
//! distinct threads; the runtime keeps no global state): eight instances of each FMI 2.0 FMU
//! (six of each FMI 3.0 FMU), each with its own parameters and inputs, stepped concurrently
//! on as many threads, give bit for bit the results of the same runs done one after the
//! other.

use std::sync::Barrier;

use fmu_tests::cases::{Case, fmi2, fmi3};
use fmu_tests::fmu::Fmi;

const STEPS: usize = 300;

/// Instance `k` of `case` for `STEPS` steps: the bits of every value after every step.
/// `sync` (when concurrent) makes the threads start stepping together and meet after every
/// 50 steps, so that their calls interleave.
fn run<V: Fmi>(case: &Case<V>, k: usize, sync: Option<&Barrier>) -> Vec<Vec<u64>> {
    let inst = case.start(k);
    let h = case.step_size();
    let mut trace = Vec::with_capacity(STEPS);
    for n in 0..STEPS {
        if n % 50 == 0
            && let Some(b) = sync
        {
            b.wait();
        }
        (case.inputs)(&inst, k, n);
        inst.step_ok(n as f64 * h, h);
        trace.push(inst.bits());
    }
    trace
}

/// `instances` instances of each of `cases`, concurrently and one after the other.
fn concurrent_runs_match_sequential_ones<V: Fmi>(cases: &[&'static Case<V>], instances: usize) {
    for case in cases {
        let sequential: Vec<_> = (0..instances).map(|k| run(case, k, None)).collect();
        let barrier = Barrier::new(instances);
        let concurrent: Vec<_> = std::thread::scope(|s| {
            let handles: Vec<_> = (0..instances)
                .map(|k| {
                    s.spawn({
                        let barrier = &barrier;
                        move || run(case, k, Some(barrier))
                    })
                })
                .collect();
            handles.into_iter().map(|h| h.join().expect("a stepping thread panicked")).collect()
        });
        for k in 0..instances {
            let first = sequential[k].iter().zip(&concurrent[k]).position(|(a, b)| a != b);
            assert_eq!(
                first, None,
                "{}: instance {k} differs from its sequential run at step {first:?}",
                case.id
            );
        }
        // The instances really differ from each other (different parameters and inputs),
        // so equality above is not the equality of copies of one run.
        for k in 1..instances {
            assert_ne!(
                sequential[k].last(),
                sequential[0].last(),
                "{}: instance {k} ran like instance 0",
                case.id
            );
        }
    }
}

#[test]
fn eight_instances_on_eight_threads_match_a_sequential_run_bit_for_bit() {
    concurrent_runs_match_sequential_ones(fmi2::CASES, 8);
}

#[test]
fn fmi3_instances_on_several_threads_match_a_sequential_run_bit_for_bit() {
    concurrent_runs_match_sequential_ones(fmi3::CASES, 6);
}
