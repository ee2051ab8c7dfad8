//! libFuzzer target: the plant FMU linked into the fuzzer and called through its C ABI, so
//! that the runtime (fmi-runtime) and the model are compiled with the fuzzer's
//! coverage instrumentation (and AddressSanitizer) and libFuzzer steers toward new paths in
//! them, not only in the master. The input bytes are the decisions of one call sequence of
//! the hostile master of `fmu_tests::fuzz`, checked call by call by the same oracle as the
//! CI fuzz test; a violation panics, which libFuzzer reports as a crash and saves the input.
//! The modelDescription is read from the packaged `cft_plant.fmu` in `$CFT_FMU_DIR`.
//!
//! Run (outside CI; see fuzz/README.md):
//! ```text
//! cd fuzz && RUSTC_BOOTSTRAP=1 CFT_FMU_DIR=$PWD/../build/fmus cargo fuzz run plant --features plant -- -max_total_time=600
//! ```

#![no_main]

use std::sync::OnceLock;

use fmu_tests::cases::PLANT;
use fmu_tests::fmu::Fmu;
use libfuzzer_sys::fuzz_target;

fn fmu() -> &'static Fmu {
    static FMU: OnceLock<Fmu> = OnceLock::new();
    FMU.get_or_init(|| {
        let archive = fmu_tests::fmu_path(PLANT.id);
        Fmu::linked(&archive, fmu_tests::linked_api!(fmu_plant))
            .unwrap_or_else(|e| panic!("{}: {e}", PLANT.id))
    })
}

fuzz_target!(|data: &[u8]| {
    if let Err(violation) = fmu_tests::fuzz::run_bytes(fmu(), &PLANT, data) {
        panic!("{}: {violation}", PLANT.id);
    }
});
