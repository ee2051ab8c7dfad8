//! libFuzzer target: the controller FMU linked into the fuzzer with its exports (feature
//! `export`: fmi2 and fmi3) and called through its fmi3 C ABI, so that the runtime (fmi-runtime)
//! and the model are compiled with the fuzzer's coverage instrumentation (and
//! AddressSanitizer). The input bytes are the decisions of one call sequence of the FMI 3.0
//! hostile master of `fmu_tests::fuzz`, checked call by call by the same oracle as the CI
//! fuzz test; a violation panics. The modelDescription is read from the packaged
//! `fmi3/cft_controller.fmu` in `$CFT_FMU_DIR`.
//!
//! ```text
//! cd fuzz && RUSTC_BOOTSTRAP=1 CFT_FMU_DIR=$PWD/../build/fmus cargo fuzz run controller3 --features controller3 -- -max_total_time=600
//! ```

#![no_main]

#[macro_use]
#[path = "target.rs"]
mod target;

linked_target!(fmi3::Fmi3, fmu_controller, CONTROLLER);
