//! The FMI 2.0 C ABI of the packaged binaries (`<id>.fmu`) against hostile masters: seeded
//! random call sequences checked by the FMI 2.0 oracle of `fmu_tests::fuzz` (see
//! `fuzz::fmi2` for the list of checks), plus exhaustive checks of corrupted FMU-state
//! blobs and of hostile fmi2Instantiate arguments.
//!
//! Environment: `CFT_FUZZ_SEQUENCES` (sequences per FMU, default `Case::fuzz_sequences`),
//! `CFT_FUZZ_SEED` (first seed, default 1). A failure names its seed; replay it with
//! `CFT_FUZZ_ECHO=1 target/release/fmu-hostile-master fuzz <model-id> <seed> 1` (every call
//! printed), and look for other kinds of violations with
//! `fmu-hostile-master survey <model-id> <first-seed> <count>`.
//!
//! Under valgrind: `valgrind --error-exitcode=1 target/release/fmu-hostile-master fuzz
//! cft_plant 1 200`, or the ignored test below. The longer libFuzzer runs, with the FMU
//! linked in, coverage-instrumented and under AddressSanitizer, are in fuzz/ (cargo-fuzz
//! with `RUSTC_BOOTSTRAP=1` on the stable toolchain; see fuzz/README.md).

mod common;

use std::ffi::CString;
use std::ptr::null;

use fmu_tests::cases::Case;
use fmu_tests::cases::fmi2::{CASES, CONTROLLER, PLANT};
use fmu_tests::fmi2::types::*;
use fmu_tests::fmi2::{Fmi2, callbacks};
use fmu_tests::instance::{LogBook, Record};

use common::short_inputs_are_valid_call_sequences;
use common::{a_state_of_the_other_model_is_refused, error_message, instantiated, wrong_token};
use common::{every_corruption_of_a_state_is_refused, fuzz_case};

/// The CI seeds of `case`, with proof that the sequences went deep, not only into
/// refusals: every kind of outcome occurred.
fn random_call_sequences_obey_the_oracle(case: &'static Case<Fmi2>) {
    let stats = fuzz_case(case);
    println!("{}: {stats:?}", case.id);
    assert!(stats.sequences > 0 && stats.recoveries > 0, "{}: {stats:?}", case.id);
    assert!(stats.refused > 0 && stats.statuses[fmi2OK as usize] > 0, "{}: {stats:?}", case.id);
    assert!(stats.steps_ok > stats.sequences, "{}: few accepted steps: {stats:?}", case.id);
    assert!(stats.statuses[fmi2Discard as usize] > 0, "{}: no fmi2Discard: {stats:?}", case.id);
    assert!(stats.deserialized > 0, "{}: no state was deserialized: {stats:?}", case.id);
}

#[test]
fn random_call_sequences_against_the_plant_never_crash_and_every_answer_obeys_the_oracle() {
    random_call_sequences_obey_the_oracle(&PLANT);
}

#[test]
fn random_call_sequences_against_the_controller_never_crash_and_every_answer_obeys_the_oracle() {
    random_call_sequences_obey_the_oracle(&CONTROLLER);
}

#[test]
fn a_short_libfuzzer_input_is_a_valid_call_sequence_too() {
    short_inputs_are_valid_call_sequences(CASES);
}

#[test]
fn every_single_bit_flip_and_every_truncation_of_a_serialized_state_is_refused_with_a_message() {
    every_corruption_of_a_state_is_refused(CASES, None);
}

#[test]
fn a_state_of_one_model_is_refused_by_the_other_naming_both() {
    a_state_of_the_other_model_is_refused(&PLANT, &CONTROLLER, None);
}

/// fmi2Instantiate with the given arguments: the component (freed at once) and the log.
fn instantiate(
    fmu_type: fmi2Type,
    guid: Option<&str>,
    functions: Option<bool>,
) -> (bool, Vec<Record>) {
    let fmu = PLANT.fmu();
    let book = Box::<LogBook>::default();
    let mut cb = callbacks(&book);
    if functions == Some(false) {
        cb.logger = None;
    }
    let guid = guid.map(|g| CString::new(g).expect("no NUL"));
    instantiated(fmu, &book, || {
        // SAFETY: every pointer is NULL or valid for the call; `book` outlives the instance,
        // which `instantiated` frees right away.
        unsafe {
            (fmu.api.instantiate)(
                c"hostile".as_ptr(),
                fmu_type,
                guid.as_ref().map_or(null(), |g| g.as_ptr()),
                null(),
                if functions.is_none() { null() } else { &cb },
                fmi2False,
                fmi2False,
            )
        }
    })
}

#[test]
fn hostile_instantiation_arguments_are_refused_with_a_logged_reason() {
    let guid = PLANT.fmu().md.token.clone();
    let wrong = wrong_token(&guid);
    let error = error_message::<Fmi2>;

    let (created, log) = instantiate(fmi2CoSimulation, Some(&guid), Some(true));
    assert!(
        created && log.iter().all(|r| r.status == fmi2OK),
        "a correct instantiation failed: {log:?}"
    );

    let (created, log) = instantiate(fmi2CoSimulation, Some(&wrong), Some(true));
    assert!(!created && error(&log).contains(&wrong) && error(&log).contains(&guid), "{log:?}");

    let (created, log) = instantiate(fmi2CoSimulation, None, Some(true));
    assert!(!created && error(&log).contains("fmuGUID"), "{log:?}");

    // The plant provides Model Exchange too (its modelDescription declares it).
    let (created, log) = instantiate(fmi2ModelExchange, Some(&guid), Some(true));
    assert_eq!(created, PLANT.fmu().md.model_exchange, "{log:?}");
    let (created, log) = instantiate(7, Some(&guid), Some(true));
    assert!(!created && error(&log).contains("not an fmi2Type"), "{log:?}");

    // Without callbacks or logger there is nobody to tell; the FMU must still refuse.
    assert!(!instantiate(fmi2CoSimulation, Some(&guid), None).0);
    assert!(!instantiate(fmi2CoSimulation, Some(&guid), Some(false)).0);
}

#[test]
#[ignore = "needs valgrind, ~2 min (1/20 of the CI sequences): cargo test -p fmu-tests --release --test fuzz_c_abi_fmi2 -- --ignored"]
fn random_call_sequences_under_valgrind_memcheck_touch_no_invalid_memory() {
    for case in CASES {
        let out = std::process::Command::new("valgrind")
            .args(["--error-exitcode=99", "--leak-check=full", "--errors-for-leak-kinds=definite"])
            .arg(env!("CARGO_BIN_EXE_fmu-hostile-master"))
            .args(["fuzz", case.id, "1", &(case.fuzz_sequences / 20).to_string()])
            .output()
            .expect("valgrind runs (apt-get install valgrind)");
        let report = String::from_utf8_lossy(&out.stderr);
        assert!(
            out.status.success() && report.contains("ERROR SUMMARY: 0 errors"),
            "{}: {}\n{report}",
            case.id,
            out.status
        );
    }
}
