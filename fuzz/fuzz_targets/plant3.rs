//! libFuzzer target: the plant FMU linked into the fuzzer with its FMI 3.0 exports (feature
//! `export3`) and called through its fmi3 C ABI, so that the runtime (fmi3-slave,
//! fmi-runtime) and the model are compiled with the fuzzer's coverage instrumentation (and
//! AddressSanitizer). The input bytes are the decisions of one call sequence of the FMI 3.0
//! hostile master of `fmu_tests::fuzz`, checked call by call by the same oracle as the CI
//! fuzz test; a violation panics. The modelDescription is read from the packaged
//! `fmi3/cft_plant.fmu` in `$CFT_FMU_DIR`.
//!
//! ```text
//! cd fuzz && RUSTC_BOOTSTRAP=1 CFT_FMU_DIR=$PWD/../build/fmus cargo fuzz run plant3 --features plant3 -- -max_total_time=600
//! ```

#![no_main]

use std::sync::OnceLock;

use fmu_tests::cases::fmi3::PLANT;
use fmu_tests::fmi3::Fmi3;
use fmu_tests::fmu::{Fmi, Fmu};
use libfuzzer_sys::fuzz_target;

fn fmu() -> &'static Fmu<Fmi3> {
    static FMU: OnceLock<Fmu<Fmi3>> = OnceLock::new();
    FMU.get_or_init(|| {
        let archive = Fmi3::path(PLANT.id);
        Fmu::linked(&archive, fmu_tests::linked_api!(fmi3, fmu_plant3))
            .unwrap_or_else(|e| panic!("{}: {e}", PLANT.id))
    })
}

fuzz_target!(|data: &[u8]| {
    if let Err(violation) = fmu_tests::fuzz::run_bytes(fmu(), &PLANT, data) {
        panic!("{} (FMI 3.0): {violation}", PLANT.id);
    }
});
