//! `fmu-hostile-master`: the fmu-tests workloads as a program, so that they can run under
//! valgrind (the memory tests spawn it) or by hand.
//!
//! ```text
//! fmu-hostile-master [--fmi3] fuzz   <model-id> <first-seed> <sequences> [max-calls]
//! fmu-hostile-master [--fmi3] survey <model-id> <first-seed> <sequences>   every violation kind
//! fmu-hostile-master cycles <model-id> <n>     n instantiate … fmi2FreeInstance cycles
//! fmu-hostile-master steps  <model-id> <n>     one instance, n communication steps
//! ```
//!
//! `--fmi3` drives the FMI 3.0 binaries with the FMI 3.0 master (default: FMI 2.0). The
//! FMUs are read from `$CFT_FMU_DIR` (default `<workspace>/build/fmus`; the FMI 3.0 ones
//! from its `fmi3/` folder). Exit status 0
//! on success, 1 on a failed check (the violation is printed), 2 on bad usage.
//!
//! Under valgrind (see crates/fmu-tests/tests/memory.rs and crates/fmu-tests/tests/fuzz_c_abi_fmi2.rs):
//! ```text
//! valgrind --error-exitcode=1 target/release/fmu-hostile-master fuzz cft_plant 1 200
//! valgrind --leak-check=full --errors-for-leak-kinds=definite,indirect --error-exitcode=1 \
//!     target/release/fmu-hostile-master cycles cft_plant 1000
//! valgrind target/release/fmu-hostile-master steps cft_plant 10000   # "total heap usage"
//! ```

use std::process::ExitCode;

use fmu_tests::cases::{Case, case, fmi2, fmi3};
use fmu_tests::fmi2::Fmi2;
use fmu_tests::fmi3::Fmi3;
use fmu_tests::fuzz::{self, Hostile};
use fmu_tests::workload;

fn usage() -> ExitCode {
    eprintln!(
        "usage: fmu-hostile-master [--fmi3] fuzz <model-id> <first-seed> <sequences> [max-calls]\n       \
         fmu-hostile-master [--fmi3] survey <model-id> <first-seed> <sequences>\n       \
         fmu-hostile-master cycles <model-id> <n>\n       fmu-hostile-master steps <model-id> <n>"
    );
    ExitCode::from(2)
}

fn number(s: &str) -> Option<u64> {
    s.parse().ok()
}

/// Counts a violation under its kind (digits blanked), keeping the first seed that shows it.
fn tally(kinds: &mut Vec<(String, u64, usize)>, what: &str, seed: u64) {
    let kind: String =
        what.chars().map(|c| if c.is_ascii_digit() { '#' } else { c }).take(110).collect();
    match kinds.iter_mut().find(|k| k.0 == kind) {
        Some(k) => k.2 += 1,
        None => kinds.push((kind, seed, 1)),
    }
}

/// One line per violation kind; success if there is none.
fn report(kinds: &[(String, u64, usize)]) -> ExitCode {
    for (kind, first, n) in kinds {
        println!("{n:6} × seed {first:6}: {kind}");
    }
    if kinds.is_empty() { ExitCode::SUCCESS } else { ExitCode::FAILURE }
}

/// `fuzz` and `survey` of version `V` on the case `id` of `cases`.
fn hostile<V: Hostile>(cases: &[&'static Case<V>], args: &[&str]) -> ExitCode {
    match args {
        ["fuzz", id, seed, count, rest @ ..] => {
            let (Some(seed), Some(count)) = (number(seed), number(count)) else {
                return usage();
            };
            let max_calls = rest.first().and_then(|m| number(m)).unwrap_or(60) as usize;
            let case = case(cases, id);
            match fuzz::run_seeds(case.fmu(), case, seed, count, max_calls) {
                Ok(stats) => {
                    println!("{id} ({}): {stats:?}", V::NAME);
                    ExitCode::SUCCESS
                }
                Err((seed, v)) => {
                    eprintln!("{id} ({}): seed {seed}: {v}", V::NAME);
                    ExitCode::FAILURE
                }
            }
        }
        ["survey", id, seed, count] => {
            // Every violation, not only the first: one line per kind (digits blanked), with
            // the first seed that shows it.
            let (Some(seed), Some(count)) = (number(seed), number(count)) else {
                return usage();
            };
            let case = case(cases, id);
            let mut kinds: Vec<(String, u64, usize)> = Vec::new();
            for s in seed..seed + count {
                if let Err((_, v)) = fuzz::run_seeds(case.fmu(), case, s, 1, 60) {
                    tally(&mut kinds, &v.what, s);
                }
            }
            report(&kinds)
        }
        _ => usage(),
    }
}

fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    match args.as_slice() {
        ["--fmi3", rest @ ..] => hostile::<Fmi3>(fmi3::CASES, rest),
        ["cycles", id, n] => {
            let Some(n) = number(n) else { return usage() };
            let case = case(fmi2::CASES, id);
            let name = workload::cycle_name();
            for _ in 0..n {
                workload::cycle(case, &name);
            }
            println!("{id}: {n} cycles");
            ExitCode::SUCCESS
        }
        ["steps", id, n] => {
            let Some(n) = number(n) else { return usage() };
            let mut run = workload::StepLoop::new(case(fmi2::CASES, id));
            run.run(n as usize);
            println!("{id}: {n} steps");
            ExitCode::SUCCESS
        }
        rest => hostile::<Fmi2>(fmi2::CASES, rest),
    }
}
