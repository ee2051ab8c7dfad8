//! libFuzzer target: the controller FMU linked into the fuzzer with its exports (feature
//! `export`: fmi2 and fmi3) and called through its fmi3 C ABI, so that the runtime (fmi3-slave,
//! fmi-runtime) and the model are compiled with the fuzzer's coverage instrumentation (and
//! AddressSanitizer). The input bytes are the decisions of one call sequence of the FMI 3.0
//! hostile master of `fmu_tests::fuzz3`, checked call by call by the same oracle as the CI
//! fuzz test; a violation panics. The modelDescription is read from the packaged
//! `fmi3/cft_controller.fmu` in `$CFT_FMU_DIR`.
//!
//! ```text
//! cd fuzz && RUSTC_BOOTSTRAP=1 CFT_FMU_DIR=$PWD/../build/fmus cargo fuzz run controller3 --features controller3 -- -max_total_time=600
//! ```

#![no_main]

use std::sync::OnceLock;

use fmu_tests::cases3::CONTROLLER3;
use fmu_tests::fmu3::Fmu3;
use libfuzzer_sys::fuzz_target;

fn fmu() -> &'static Fmu3 {
    static FMU: OnceLock<Fmu3> = OnceLock::new();
    FMU.get_or_init(|| {
        let archive = fmu_tests::fmu3::fmu3_path(CONTROLLER3.id);
        Fmu3::linked(&archive, fmu_tests::linked_api3!(fmu_controller))
            .unwrap_or_else(|e| panic!("{}: {e}", CONTROLLER3.id))
    })
}

fuzz_target!(|data: &[u8]| {
    if let Err(violation) = fmu_tests::fuzz3::run_bytes3(fmu(), &CONTROLLER3, data) {
        panic!("{} (FMI 3.0): {violation}", CONTROLLER3.id);
    }
});
