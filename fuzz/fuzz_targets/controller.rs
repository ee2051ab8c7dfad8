//! libFuzzer target: the controller FMU linked into the fuzzer and called through its C ABI, so
//! that the runtime (fmi-runtime) and the model are compiled with the fuzzer's
//! coverage instrumentation (and AddressSanitizer) and libFuzzer steers toward new paths in
//! them, not only in the master. The input bytes are the decisions of one call sequence of
//! the hostile master of `fmu_tests::fuzz`, checked call by call by the same oracle as the
//! CI fuzz test; a violation panics, which libFuzzer reports as a crash and saves the input.
//! The modelDescription is read from the packaged `cft_controller.fmu` in `$CFT_FMU_DIR`.
//!
//! Run (outside CI; see fuzz/README.md):
//! ```text
//! cd fuzz && RUSTC_BOOTSTRAP=1 CFT_FMU_DIR=$PWD/../build/fmus cargo fuzz run controller --features controller -- -max_total_time=600
//! ```

#![no_main]

#[macro_use]
#[path = "target.rs"]
mod target;

linked_target!(fmi2::Fmi2, fmu_controller, CONTROLLER);
