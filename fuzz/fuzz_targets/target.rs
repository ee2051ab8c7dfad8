//! What the libFuzzer targets share (a module of each, not a target): the body of a target
//! for either FMI version, as a macro, so that each target file only names its version, its
//! FMU and how the FMU is reached.

// Each target uses one of the two macros.
#![allow(unused_macros)]

/// A target whose FMU crate is linked into the fuzzer with its exports of `$version`
/// (`fmi2::Fmi2`, `fmi3::Fmi3`): the modelDescription is read from the packaged archive of
/// the case `$case` of that version, the code is the linked crate `$krate`, compiled with
/// the fuzzer's instrumentation.
macro_rules! linked_target {
    ($version:ident :: $v:ident, $krate:ident, $case:ident) => {
        use std::sync::OnceLock;

        use fmu_tests::cases::$version::$case;
        use fmu_tests::fmu::{Fmi, Fmu};

        type V = fmu_tests::$version::$v;

        fn fmu() -> &'static Fmu<V> {
            static FMU: OnceLock<Fmu<V>> = OnceLock::new();
            FMU.get_or_init(|| {
                let api = fmu_tests::linked_api!($version, $krate);
                Fmu::linked(&V::path($case.id), api).unwrap_or_else(|e| panic!("{}: {e}", $case.id))
            })
        }

        libfuzzer_sys::fuzz_target!(|data: &[u8]| {
            if let Err(violation) = fmu_tests::fuzz::run_bytes(fmu(), &$case, data) {
                panic!("{} ({}): {violation}", $case.id, V::NAME);
            }
        });
    };
}

/// A target against the packaged FMU `$CFT_FUZZ_FMU` (default `cft_plant`) of `$version`
/// (`fmi2`, `fmi3`), dlopened as an importer does.
macro_rules! packaged_target {
    ($version:ident) => {
        use fmu_tests::cases::{Case, case};
        use fmu_tests::fuzz::{self, Hostile};

        fn run<V: Hostile>(case: &'static Case<V>, data: &[u8]) {
            if let Err(violation) = fuzz::run_bytes(case.fmu(), case, data) {
                panic!("{} ({}): {violation}", case.id, V::NAME);
            }
        }

        libfuzzer_sys::fuzz_target!(|data: &[u8]| {
            let id = std::env::var("CFT_FUZZ_FMU").unwrap_or_else(|_| "cft_plant".to_string());
            run(case(fmu_tests::cases::$version::CASES, &id), data);
        });
    };
}
