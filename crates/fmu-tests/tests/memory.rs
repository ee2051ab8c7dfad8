//! Memory: no leak over 1000 instantiate … fmi2FreeInstance cycles, and fmi2DoStep
//! allocates nothing.
//!
//! The FMU is a cdylib with its own Rust allocator (the system allocator, i.e. libc
//! malloc), so a counting `#[global_allocator]` in this test binary would not see its
//! allocations. Hence:
//!
//! * in CI, a cheap bound on the resident set (this test binary runs nothing else in
//!   parallel: the valgrind tests are ignored by default);
//! * precisely, under valgrind's memcheck, which replaces malloc for the whole process
//!   (these tests are `#[ignore]`d; run them with
//!   `cargo test -p fmu-tests --release --test memory -- --ignored`: the leak test takes
//!   minutes, most of them for the controller, whose every fmi2Instantiate validates its
//!   configuration). They
//!   drive the `fmu-hostile-master` binary of this crate:
//!   ```text
//!   valgrind --leak-check=full --errors-for-leak-kinds=definite,indirect --error-exitcode=99 \
//!       target/release/fmu-hostile-master cycles cft_plant 1000
//!   valgrind target/release/fmu-hostile-master steps cft_plant 1000    # "total heap usage: N allocs"
//!   valgrind target/release/fmu-hostile-master steps cft_plant 10000   # the same N
//!   ```
//!
//! The model crates have their own allocation tests (a counting allocator around the Rust
//! model: crates/fmu-plant/tests/no_allocation.rs, crates/fmu-controller/tests/
//! no_allocation.rs); the valgrind test here covers the whole FMI path: runtime, model, the
//! C calls of a master.

use std::process::Command;

use fmu_tests::cases::fmi2::CASES;
use fmu_tests::workload::{CYCLE_NAME_LEN, cycle, cycle_name};

/// The resident set of this process in bytes (`VmRSS` of /proc/self/status).
fn resident_bytes() -> usize {
    let status =
        std::fs::read_to_string("/proc/self/status").expect("/proc/self/status is readable");
    let line = status.lines().find(|l| l.starts_with("VmRSS:")).expect("VmRSS is listed");
    let kib: usize =
        line.split_whitespace().nth(1).and_then(|n| n.parse().ok()).expect("VmRSS: <n> kB");
    kib * 1024
}

/// Why the bound is meaningful: every instance keeps its name (it logs under it), and the
/// cycle's name is 4 KiB, so an instance that is not freed leaks at least 4 KiB; 1000
/// cycles would then grow the resident set by at least 4 MB (the name is written, so its
/// pages are resident). Freed memory is reused by malloc, so after a warm-up a correct
/// FMU's resident set stays flat up to allocator noise of a few pages. The bound, 1 KiB per
/// cycle, is a quarter of the smallest instance leak.
#[test]
fn resident_set_does_not_grow_over_1000_instantiate_free_cycles() {
    const CYCLES: usize = 1000;
    let bound = CYCLES * CYCLE_NAME_LEN / 4;
    let name = cycle_name();
    for case in CASES {
        for _ in 0..200 {
            cycle(case, &name);
        }
        let before = resident_bytes();
        for _ in 0..CYCLES {
            cycle(case, &name);
        }
        let growth = resident_bytes().saturating_sub(before);
        println!(
            "{}: resident set {before} bytes after the warm-up, +{growth} after {CYCLES} cycles",
            case.id
        );
        assert!(
            growth < bound,
            "{}: the resident set grew by {growth} bytes over {CYCLES} cycles (bound {bound})",
            case.id
        );
    }
}

/// `valgrind <options> fmu-hostile-master <args>`: its stderr, after asserting success.
fn valgrind(options: &[&str], args: &[&str]) -> String {
    let out = Command::new("valgrind")
        .args(options)
        .arg(env!("CARGO_BIN_EXE_fmu-hostile-master"))
        .args(args)
        .output()
        .expect("valgrind runs (apt-get install valgrind)");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(
        out.status.success(),
        "valgrind {options:?} {args:?} failed ({}):\n{stderr}",
        out.status
    );
    stderr
}

#[test]
#[ignore = "needs valgrind, ~8 min: cargo test -p fmu-tests --release --test memory -- --ignored"]
fn no_leak_under_valgrind_memcheck_over_1000_instantiate_free_cycles() {
    for case in CASES {
        let report = valgrind(
            &[
                "--leak-check=full",
                "--errors-for-leak-kinds=definite,indirect",
                "--error-exitcode=99",
            ],
            &["cycles", case.id, "1000"],
        );
        assert!(report.contains("ERROR SUMMARY: 0 errors"), "{}:\n{report}", case.id);
        assert!(
            report.contains("definitely lost: 0 bytes")
                || report.contains("All heap blocks were freed"),
            "{}:\n{report}",
            case.id
        );
    }
}

/// "total heap usage: N allocs, …" of a valgrind report.
fn total_allocations(report: &str) -> u64 {
    let line = report
        .lines()
        .find(|l| l.contains("total heap usage:"))
        .unwrap_or_else(|| panic!("no heap summary:\n{report}"));
    let after = line.split("total heap usage:").nth(1).expect("split");
    after.split_whitespace().next().and_then(|n| n.replace(',', "").parse().ok()).expect("N allocs")
}

/// fmi2SetReal + fmi2DoStep + fmi2GetReal of a master with preallocated buffers
/// (`workload::StepLoop`): if any of them allocated per step, 10 000 steps would count at
/// least 9 000 more allocations than 1 000 steps.
#[test]
#[ignore = "needs valgrind, ~30 s: cargo test -p fmu-tests --release --test memory -- --ignored"]
fn do_step_allocates_nothing_heap_usage_is_the_same_for_1000_and_10000_steps() {
    for case in CASES {
        let short =
            total_allocations(&valgrind(&["--error-exitcode=99"], &["steps", case.id, "1000"]));
        let long =
            total_allocations(&valgrind(&["--error-exitcode=99"], &["steps", case.id, "10000"]));
        assert_eq!(
            short, long,
            "{}: {short} allocations for 1000 steps, {long} for 10000",
            case.id
        );
    }
}
