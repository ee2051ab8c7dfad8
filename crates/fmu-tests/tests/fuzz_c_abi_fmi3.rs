//! The FMI 3.0 C ABI of the packaged binaries (`fmi3/<id>.fmu`) against hostile masters:
//! seeded random call sequences checked by the FMI 3.0 oracle of `fmu_tests::fuzz` (see
//! `fuzz::fmi3` for the list of checks), plus exhaustive checks of corrupted FMU-state
//! blobs and of hostile fmi3InstantiateCoSimulation arguments.
//!
//! Environment: `CFT_FUZZ_SEQUENCES` (sequences per FMU, default `Case::fuzz_sequences`),
//! `CFT_FUZZ_SEED` (first seed, default 1). A failure names its seed; replay it with
//! `CFT_FUZZ_ECHO=1 target/release/fmu-hostile-master --fmi3 fuzz <model-id> <seed> 1`
//! (every call printed).

mod common;

use std::ffi::CString;
use std::ptr::null;

use fmu_tests::cases::Case;
use fmu_tests::cases::fmi3::{CASES, CONTROLLER, PLANT};
use fmu_tests::fmi3::types::*;
use fmu_tests::fmi3::{Fmi3, logger};
use fmu_tests::fuzz;
use fmu_tests::instance::{LogBook, Record};

use common::short_inputs_are_valid_call_sequences;
use common::{MAX_CALLS, assert_refused, every_corruption_of_a_state_is_refused, fuzz_case};
use common::{a_state_of_the_other_model_is_refused, error_message, instantiated, wrong_token};

/// The CI seeds of `case`, with proof that the sequences went deep, not only into
/// refusals: every kind of outcome occurred (fmi3Discard where the model can refuse a step:
/// the plant; in FMI 3.0 only fmi3DoStep may return it).
fn random_call_sequences_obey_the_oracle(case: &'static Case<Fmi3>, discards: bool) {
    let stats = fuzz_case(case);
    println!("{} (FMI 3.0): {stats:?}", case.id);
    let ok = stats.statuses[fmi3OK as usize];
    assert!(stats.sequences > 0 && stats.recoveries > 0, "{}: {stats:?}", case.id);
    assert!(stats.refused > 0 && ok > stats.refused / 4, "{}: {stats:?}", case.id);
    assert!(stats.steps_ok > stats.sequences, "{}: few accepted steps: {stats:?}", case.id);
    if discards {
        assert!(stats.steps_discarded > 0, "{}: no recoverable fmi3Discard: {stats:?}", case.id);
        assert!(stats.steps_terminal > 0, "{}: no terminateSimulation: {stats:?}", case.id);
    }
    assert!(stats.deserialized > 0, "{}: no state was deserialized: {stats:?}", case.id);
    assert!(stats.instantiations > stats.sequences, "{}: {stats:?}", case.id);
}

#[test]
fn random_fmi3_call_sequences_against_the_plant_never_crash_and_every_answer_obeys_the_oracle() {
    random_call_sequences_obey_the_oracle(&PLANT, true);
}

#[test]
fn random_fmi3_call_sequences_against_the_controller_never_crash_and_every_answer_obeys_the_oracle()
{
    random_call_sequences_obey_the_oracle(&CONTROLLER, false);
}

#[test]
fn the_same_seeds_give_the_same_fmi3_statistics() {
    for case in CASES {
        let run = || fuzz::run_seeds(case.fmu(), case, 7, 40, MAX_CALLS).expect("no violation");
        let (a, b) = (run(), run());
        assert_eq!(a, b, "{}", case.id);
        assert!(a.calls > 40 * 5, "{}: {a:?}", case.id);
    }
}

#[test]
fn a_short_libfuzzer_input_is_a_valid_fmi3_call_sequence_too() {
    short_inputs_are_valid_call_sequences(CASES);
}

#[test]
fn every_single_bit_flip_and_every_truncation_of_an_fmi3_state_is_refused_with_a_message() {
    every_corruption_of_a_state_is_refused(CASES, Some("logStatusError"));
}

#[test]
fn an_fmi3_state_of_one_model_is_refused_by_the_other_and_an_fmi2_state_by_both() {
    let plant = a_state_of_the_other_model_is_refused(&PLANT, &CONTROLLER, Some("logStatusError"));
    // The FMI 2.0 binary of the same model writes the same envelope with its own magic.
    let fmi2 = fmu_tests::cases::fmi2::PLANT.start(0);
    let fmi2_blob = fmi2.serialize(fmi2.get_state());
    assert_eq!(&fmi2_blob[..8], fmu_tests::blob::MAGIC);
    assert_refused(&plant, &fmi2_blob, "a state of the FMI 2.0 plant", Some("logStatusError"));
    assert!(plant.messages(fmi3Error).pop().unwrap().contains("magic"));
}

/// fmi3InstantiateCoSimulation of the plant with these arguments: whether an instance was
/// created (it is freed at once) and what was logged.
struct Args<'a> {
    token: Option<&'a str>,
    resource: Option<&'a str>,
    logger: bool,
    required: (*const u32, usize),
    booleans: [Bool; 4],
    name: Option<&'a std::ffi::CStr>,
}

impl Default for Args<'_> {
    fn default() -> Self {
        Args {
            token: None,
            resource: None,
            logger: true,
            required: (null(), 0),
            booleans: [0; 4],
            name: Some(c"hostile"),
        }
    }
}

fn instantiate(args: Args<'_>) -> (bool, Vec<Record>) {
    let fmu = PLANT.fmu();
    let book = Box::<LogBook>::default();
    let token = args.token.map(|g| CString::new(g).expect("no NUL"));
    let resource = args.resource.map(|r| CString::new(r).expect("no NUL"));
    let [visible, logging_on, event_mode, early_return] = args.booleans;
    instantiated(fmu, &book, || {
        // SAFETY: every pointer is NULL or valid for the call (`required` is NULL only with a
        // count the FMU must refuse); `book` outlives the instance, which `instantiated`
        // frees right away.
        unsafe {
            (fmu.api.instantiate_co_simulation)(
                args.name.map_or(null(), |n| n.as_ptr()),
                token.as_ref().map_or(null(), |g| g.as_ptr()),
                resource.as_ref().map_or(null(), |r| r.as_ptr()),
                visible,
                logging_on,
                event_mode,
                early_return,
                args.required.0,
                args.required.1,
                book.environment(),
                if args.logger { logger() } else { None },
                null(),
            )
        }
    })
}

#[test]
fn hostile_fmi3_instantiation_arguments_are_refused_with_a_logged_reason() {
    let token = PLANT.fmu().md.token.clone();
    let wrong = wrong_token(&token);
    let fmi2_guid = fmu_tests::cases::fmi2::PLANT.fmu().md.token.clone();
    let error = error_message::<Fmi3>;
    let (created, log) = instantiate(Args { token: Some(&token), ..Args::default() });
    assert!(created && log.iter().all(|r| r.status == fmi3OK), "a correct one failed: {log:?}");

    for bad in [wrong.as_str(), fmi2_guid.as_str(), "", "{"] {
        let (created, log) = instantiate(Args { token: Some(bad), ..Args::default() });
        assert!(!created && error(&log).contains("instantiationToken"), "{bad:?}: {log:?}");
        assert!(error(&log).contains(&token), "names the expected token: {log:?}");
    }
    let (created, log) = instantiate(Args::default());
    assert!(!created && error(&log).contains("instantiationToken is NULL"), "{log:?}");
    let (created, log) =
        instantiate(Args { token: Some(&token), required: (null(), 3), ..Args::default() });
    assert!(!created && error(&log).contains("requiredIntermediateVariables"), "{log:?}");
    // Without a logger there is nobody to tell; the FMU must still refuse.
    assert!(!instantiate(Args { logger: false, ..Args::default() }).0);

    // FMI 3.0 §2.3.1: eventModeUsed only with hasEventMode (false here), and a non-empty
    // instanceName with a character that is not white space.
    for logging_on in [0, 1] {
        let args = Args { token: Some(&token), booleans: [0, logging_on, 1, 0], ..Args::default() };
        let (created, log) = instantiate(args);
        assert!(!created && error(&log).contains("eventModeUsed = true"), "{log:?}");
    }
    for (name, says) in
        [(None, "instanceName is NULL"), (Some(c""), "is empty"), (Some(c"  "), "white space")]
    {
        let (created, log) = instantiate(Args { token: Some(&token), name, ..Args::default() });
        assert!(!created && error(&log).contains(says), "{name:?}: {log:?}");
    }

    // Accepted with a warning (logged with loggingOn = true only): what this FMU cannot use
    // (intermediate variables), and a resource path that is not an absolute native path.
    let vrs = [1u32, 2];
    let on = [0, 1, 0, 0];
    for (args, says) in [
        (
            Args {
                token: Some(&token),
                required: (vrs.as_ptr(), 2),
                booleans: on,
                ..Args::default()
            },
            "requiredIntermediateVariables",
        ),
        (
            Args {
                token: Some(&token),
                resource: Some("file:///tmp/r"),
                booleans: on,
                ..Args::default()
            },
            "resource",
        ),
    ] {
        let (created, log) = instantiate(args);
        assert!(created, "{says}: {log:?}");
        assert!(
            log.iter().any(|r| r.status == fmi3Warning && r.message.contains(says)),
            "{says}: {log:?}"
        );
    }
    // earlyReturnAllowed is a permission the FMU need not use: accepted silently.
    let (created, log) =
        instantiate(Args { token: Some(&token), booleans: [1, 1, 0, 1], ..Args::default() });
    assert!(created && log.iter().all(|r| r.status == fmi3OK), "{log:?}");
    if fuzz::fmi3::STRICT_SCALAR_BOOLEANS {
        for (k, name) in
            ["visible", "loggingOn", "eventModeUsed", "earlyReturnAllowed"].iter().enumerate()
        {
            let mut booleans = [0; 4];
            booleans[k] = 2;
            let (created, log) =
                instantiate(Args { token: Some(&token), booleans, ..Args::default() });
            assert!(!created && error(&log).contains(name), "{name} = 2: {log:?}");
        }
    }
}
