//! libFuzzer target: the input bytes are the decisions of one call sequence of the hostile
//! master of `fmu_tests::fuzz` (which FMU function, which arguments: NULL pointers, value
//! references in and out of range, NaN/Inf/huge values, step sizes, communication points,
//! foreign and stale FMU-state pointers, corrupted and forged serialized states, …),
//! against the packaged FMU `$CFT_FUZZ_FMU` (default `cft_plant`) read from `$CFT_FMU_DIR`.
//! Every call is checked by the same oracle as the CI fuzz test; a violation panics, which
//! libFuzzer reports as a crash and saves the input (replay:
//! `cargo fuzz run c_abi <artifact>`).
//!
//! An input drives at most `fuzz::MAX_CALLS_PER_INPUT` calls, so every run is bounded.
//! Coverage feedback comes from the instrumented master only; the FMU is the shipped `.so`,
//! loaded with dlopen and not instrumented, exactly as a real importer sees it. The targets
//! `plant` and `controller` link the FMU in-process instead, so that the runtime and the
//! model are instrumented too (see fuzz/README.md).
//!
//! Run (outside CI; `RUSTC_BOOTSTRAP=1` lets the stable toolchain take cargo-fuzz's flags):
//! ```text
//! cd fuzz && RUSTC_BOOTSTRAP=1 CFT_FMU_DIR=$PWD/../build/fmus cargo fuzz run c_abi -- -max_total_time=600
//! ```

#![no_main]

#[macro_use]
#[path = "target.rs"]
mod target;

packaged_target!(fmi2);
