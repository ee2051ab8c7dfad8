//! libFuzzer target: the input bytes are the decisions of one call sequence of the FMI 3.0
//! hostile master of `fmu_tests::fuzz`, against the packaged FMI 3.0 FMU `$CFT_FUZZ_FMU`
//! (default `cft_plant`) read from `$CFT_FMU_DIR/fmi3`. Every call is checked by the same
//! oracle as the CI fuzz test (`crates/fmu-tests/tests/fuzz_c_abi_fmi3.rs`); a violation
//! panics, which libFuzzer reports as a crash and saves the input. Coverage feedback comes
//! from the instrumented master only (the shipped `.so` is not instrumented); `plant3` and
//! `controller3` link the FMU in-process instead (see fuzz/README.md).
//!
//! ```text
//! cd fuzz && RUSTC_BOOTSTRAP=1 CFT_FMU_DIR=$PWD/../build/fmus cargo fuzz run c_abi3 -- -max_total_time=600
//! ```

#![no_main]

#[macro_use]
#[path = "target.rs"]
mod target;

packaged_target!(fmi3);
