//! What the fuzz tests of both FMI versions share (a module of each test binary): the CI
//! seeds of a case, the libFuzzer sample inputs, a serialized state and the checks of its
//! corruptions, written once over the version.
//!
//! Each version's fuzz test is its own binary (`fuzz_c_abi_fmi2.rs`, `fuzz_c_abi_fmi3.rs`):
//! the statistics of a seed follow the heap layout (a stale FMU-state pointer may be reused
//! for a new state), so a version's runs are reproducible only in a process of their own.

// Each test binary uses what its version needs of this module.
#![allow(dead_code)]

use fmu_tests::cases::Case;
use fmu_tests::fmu::{Fmi, Fmu, Handle};
use fmu_tests::fuzz::{self, Hostile, Stats};
use fmu_tests::instance::{Instance, LogBook, Record};
use fmu_tests::source::{env_number, sample_inputs};

/// The calls per sequence: 1 to this many, drawn per seed.
pub const MAX_CALLS: usize = 60;

/// The CI seeds of `case` (or those of the environment), panicking with how to replay the
/// seed that broke the oracle.
pub fn fuzz_case<V: Hostile>(case: &'static Case<V>) -> Stats {
    let count = env_number("CFT_FUZZ_SEQUENCES").unwrap_or(case.fuzz_sequences);
    let first = env_number("CFT_FUZZ_SEED").unwrap_or(1);
    match fuzz::run_seeds(case.fmu(), case, first, count, MAX_CALLS) {
        Ok(stats) => stats,
        Err((seed, v)) => panic!(
            "{} ({}): seed {seed} broke the oracle (replay: CFT_FUZZ_ECHO=1 \
             target/release/fmu-hostile-master {}fuzz {} {seed} 1)\n{v}",
            case.id,
            V::NAME,
            V::FLAG,
            case.id
        ),
    }
}

/// The sample inputs of a libFuzzer run, each a valid call sequence for every case.
pub fn short_inputs_are_valid_call_sequences<V: Hostile>(cases: &[&'static Case<V>]) {
    let inputs = sample_inputs();
    for case in cases {
        for input in &inputs {
            if let Err(v) = fuzz::run_bytes(case.fmu(), case, input) {
                panic!("{} ({}): input of {} bytes: {v}", case.id, V::NAME, input.len());
            }
        }
    }
}

/// An initialized instance after a few steps, and its state serialized.
pub fn serialized_state<V: Fmi>(case: &Case<V>) -> (Instance<V>, Vec<u8>) {
    let inst = case.start(0);
    let h = case.step_size();
    for n in 0..5 {
        (case.inputs)(&inst, 0, n);
        inst.step_ok(n as f64 * h, h);
    }
    let state = inst.get_state();
    let blob = inst.serialize(state);
    (inst, blob)
}

/// `bytes` are refused by the deserialization with Error, no state, and a logged reason
/// that names the function (under `category`, where given).
#[track_caller]
pub fn assert_refused<V: Fmi>(
    inst: &Instance<V>,
    bytes: &[u8],
    what: &str,
    category: Option<&str>,
) {
    let before = inst.log().len();
    let (s, state) = inst.deserialize(bytes);
    assert_eq!(s, V::ERROR, "{}: {what} was accepted", inst.fmu.id());
    assert!(state.is_null(), "{what}: a refused blob produced a state");
    let new = inst.log().since(before);
    let function = V::symbol(V::DESERIALIZE);
    assert!(
        new.iter().any(|r| r.status == V::ERROR
            && category.is_none_or(|c| r.category == c)
            && r.message.starts_with(&format!("{function}: "))),
        "{what}: refused without saying why: {new:?}"
    );
}

/// A serialized state of the plant is refused by the controller and the other way round,
/// with an error that names both models; the plant's instance is returned.
pub fn a_state_of_the_other_model_is_refused<V: Fmi>(
    plant: &Case<V>,
    controller: &Case<V>,
    category: Option<&str>,
) -> Instance<V> {
    let (plant, plant_blob) = serialized_state(plant);
    let (controller, controller_blob) = serialized_state(controller);
    for (inst, foreign) in [(&plant, &controller_blob), (&controller, &plant_blob)] {
        assert_refused(inst, foreign, "a state of the other FMU", category);
        let message = inst.messages(V::ERROR).pop().expect("refused with a message");
        assert!(message.contains("cft_plant") && message.contains("cft_controller"), "{message}");
    }
    plant
}

/// For every case: each corruption of a serialized state is refused
/// ([`every_corruption_is_refused`]) and changes no value, and the intact state is still
/// accepted (the refusals were about the changes).
pub fn every_corruption_of_a_state_is_refused<V: Fmi>(cases: &[&Case<V>], category: Option<&str>) {
    for case in cases {
        let (inst, blob) = serialized_state(case);
        let values = inst.bits();
        every_corruption_is_refused(&inst, &blob, category);
        assert_eq!(inst.bits(), values, "{}: refusals changed values", case.id);
        assert_eq!(inst.deserialize(&blob).0, V::OK, "{}", case.id);
    }
}

/// Every single bit flip, every truncation and one appended byte of `blob` are refused.
pub fn every_corruption_is_refused<V: Fmi>(
    inst: &Instance<V>,
    blob: &[u8],
    category: Option<&str>,
) {
    for i in 0..blob.len() {
        for bit in 0..8 {
            let mut bad = blob.to_vec();
            bad[i] ^= 1 << bit;
            assert_refused(inst, &bad, &format!("bit {bit} of byte {i} flipped"), category);
        }
        inst.log().clear();
    }
    for n in 0..blob.len() {
        let what = format!("the first {n} of {} bytes", blob.len());
        assert_refused(inst, &blob[..n], &what, category);
    }
    let mut longer = blob.to_vec();
    longer.push(0);
    assert_refused(inst, &longer, "one byte appended", category);
}

/// Whether `instantiate` (the version's instantiation, logging into `book`) created an
/// instance, which is freed at once, and what was logged.
pub fn instantiated<V: Fmi>(
    fmu: &Fmu<V>,
    book: &LogBook,
    instantiate: impl FnOnce() -> Handle,
) -> (bool, Vec<Record>) {
    let c = instantiate();
    // SAFETY: NULL (which the FMU ignores) or a live instance that nobody else holds.
    unsafe { (V::common(&fmu.api).free_instance)(c) };
    (!c.is_null(), book.all())
}

/// The message of the first line of status Error in `log` (empty if there is none).
pub fn error_message<V: Fmi>(log: &[Record]) -> String {
    log.iter().find(|r| r.status == V::ERROR).map(|r| r.message.clone()).unwrap_or_default()
}

/// `token` with every hex digit made 0: the right length and form, the wrong token.
pub fn wrong_token(token: &str) -> String {
    token.replace(|c: char| c.is_ascii_hexdigit(), "0")
}
