//! FMU states and several instances through the runtime's C ABI: the exported `fmi2*`
//! functions of this test binary are called directly, as an FMI master would (the other
//! functions are in `fmi2_abi.rs`).
#![cfg(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")))]

#[path = "support_fmi2/mod.rs"]
mod support;

use std::ffi::CString;
use std::ptr::null_mut;

use fmi_runtime::fmi2::ffi::*;
use support::oscillator::*;
use support::{Args, Fmu};

fmi_runtime::export_fmi2!(support::oscillator::Oscillator);

// --- FMU states ------------------------------------------------------------------------

fn run(fmu: &Fmu, from: f64, steps: u32, h: f64) -> Vec<Vec<u64>> {
    (0..steps)
        .map(|i| {
            assert_eq!(fmu.step(from + f64::from(i) * h, h), fmi2OK, "{:?}", fmu.records());
            fmu.snapshot()
        })
        .collect()
}

#[test]
fn get_step_set_step_repeats_the_trajectory_bit_for_bit() {
    let fmu = Fmu::initialized();
    run(&fmu, 0.0, 7, 0.01);
    let saved = fmu.get_state();
    let first = run(&fmu, 0.07, 50, 0.01);
    assert_eq!(fmu.set_state(saved), fmi2OK);
    assert_eq!(fmu.real_status(fmi2LastSuccessfulTime).1, 6.0 * 0.01 + 0.01);
    let again = run(&fmu, 0.07, 50, 0.01);
    assert_eq!(first, again);
    assert_ne!(first[0], first[49], "the oscillator moved");
}

#[test]
fn get_fmu_state_overwrites_a_state_passed_back_in_place() {
    let fmu = Fmu::initialized();
    let mut state = fmu.get_state();
    let original = state;
    run(&fmu, 0.0, 3, 0.1);
    let at_03 = fmu.snapshot();
    // SAFETY: `state` is our FMU state; the FMU may reuse it.
    assert_eq!(unsafe { fmi2GetFMUstate(fmu.c, &mut state) }, fmi2OK);
    assert_eq!(state, original);
    run(&fmu, 0.3, 3, 0.1);
    assert_eq!(fmu.set_state(state), fmi2OK);
    assert_eq!(fmu.snapshot(), at_03);
}

#[test]
fn freeing_an_fmu_state_nulls_the_handle_and_stale_or_foreign_handles_are_refused() {
    let fmu = Fmu::initialized();
    let other = Fmu::initialized();
    let mut state = fmu.get_state();
    let stale = state;
    let s = other.set_state(state);
    other.assert_refused(
        s,
        &["fmi2SetFMUstate: the FMUstate was not created by this instance or was already freed"],
    );
    assert_eq!(fmu.free_state(&mut state), fmi2OK);
    assert!(state.is_null());
    assert_eq!(fmu.free_state(&mut state), fmi2OK, "freeing NULL is a no-op");
    // `stale` is only compared against the instance's own states, never dereferenced.
    let s = fmu.set_state(stale);
    fmu.assert_refused(
        s,
        &["fmi2SetFMUstate: the FMUstate was not created by this instance or was already freed"],
    );
    let mut stale_slot = stale;
    let s = fmu.free_state(&mut stale_slot);
    fmu.assert_refused(
        s,
        &["fmi2FreeFMUstate: the FMUstate was not created by this instance or was already freed"],
    );
    let s = fmu.set_state(null_mut());
    fmu.assert_refused(s, &["fmi2SetFMUstate: the FMUstate was not created"]);
    let mut garbage = 0x1234usize as fmi2FMUstate;
    // SAFETY: the FMU must reject, without dereferencing, a handle that is not its own.
    let s = unsafe { fmi2GetFMUstate(fmu.c, &mut garbage) };
    fmu.assert_refused(
        s,
        &["fmi2GetFMUstate: *FMUstate is neither NULL nor an FMU state of this instance"],
    );
}

#[test]
fn serialize_then_deserialize_restores_bit_for_bit_in_another_instance() {
    let a = Fmu::initialized();
    assert_eq!(a.set_reals(&[D, F], &[0.7, -0.3]), fmi2OK);
    run(&a, 0.0, 11, 0.02);
    let state = a.get_state();
    let blob = a.serialize(state);
    assert_eq!(&blob[..8], b"FMI2SLV\0");
    let expected = run(&a, 0.22, 40, 0.02);

    let b = Fmu::instantiate(Args { name: Some(CString::new("osc2").unwrap()), ..Args::default() });
    let (s, restored) = b.deserialize(&blob);
    assert_eq!(s, fmi2OK, "{:?}", b.records());
    assert_eq!(b.set_state(restored), fmi2OK);
    assert_eq!(b.real_status(fmi2LastSuccessfulTime), (fmi2OK, 0.22));
    assert_eq!(run(&b, 0.22, 40, 0.02), expected);
    // The blob of the restored state is the same bytes.
    assert_eq!(b.serialize(restored), blob);
}

#[test]
fn truncated_altered_or_foreign_blobs_are_refused_with_a_reason() {
    let fmu = Fmu::initialized();
    run(&fmu, 0.0, 2, 0.1);
    let state = fmu.get_state();
    let blob = fmu.serialize(state);

    let (s, out) = fmu.deserialize(&blob[..blob.len() - 1]);
    fmu.assert_refused(s, &["fmi2DeSerializeFMUstate: serialized FMU state is truncated"]);
    assert!(out.is_null());
    let (s, _) = fmu.deserialize(&[]);
    fmu.assert_refused(s, &["bad magic bytes"]);

    let mut altered = blob.clone();
    let middle = altered.len() / 2;
    altered[middle] ^= 0x10;
    let (s, _) = fmu.deserialize(&altered);
    fmu.assert_refused(s, &["serialized FMU state is corrupted: checksum"]);

    let mut foreign = blob.clone();
    foreign[..8].copy_from_slice(b"NOTOURS!");
    let (s, _) = fmu.deserialize(&foreign);
    fmu.assert_refused(s, &["not a serialized FMU state of this runtime (bad magic bytes)"]);

    let guid = support::interface().guid();
    let run_state = fmi_runtime::fmi2::state::Run::new(&support::interface().default_experiment);
    let other_model = fmi_runtime::fmi2::blob::encode("pendulum", "{0000}", &run_state, b"");
    let (s, _) = fmu.deserialize(&other_model);
    fmu.assert_refused(s, &["belongs to model \"pendulum\" with GUID {0000}", &guid]);

    let bad_model_bytes =
        fmi_runtime::fmi2::blob::encode("oscillator", &guid, &run_state, b"\x01\x02");
    let (s, _) = fmu.deserialize(&bad_model_bytes);
    fmu.assert_refused(s, &["the model refused its bytes: 2 bytes are not an oscillator state"]);

    let mut small = vec![0u8; blob.len() - 1];
    // SAFETY: `small` has the given length; `state` is ours.
    let s = unsafe { fmi2SerializeFMUstate(fmu.c, state, small.as_mut_ptr().cast(), small.len()) };
    fmu.assert_refused(
        s,
        &[&format!(
            "the buffer of {} bytes is too small for the {}-byte FMU state",
            small.len(),
            blob.len()
        )],
    );
    // The instance is still fine after all of that.
    assert_eq!(fmu.step(0.2, 0.1), fmi2OK);
}

/// Parent: serializes a state, starts this test binary again as a child with the blob, and
/// compares the child's continuation with its own. Child (FMI2_SLAVE_CHILD_BLOB set):
/// deserializes, continues, writes the snapshots.
#[test]
fn a_serialized_state_restores_bit_for_bit_in_another_process() {
    const BLOB: &str = "FMI2_SLAVE_CHILD_BLOB";
    const OUT: &str = "FMI2_SLAVE_CHILD_OUT";
    let encode = |runs: &[Vec<u64>]| {
        runs.iter()
            .map(|r| r.iter().map(|x| format!("{x:x}")).collect::<Vec<_>>().join(","))
            .collect::<Vec<_>>()
            .join("\n")
    };
    if let Ok(blob_path) = std::env::var(BLOB) {
        let blob = std::fs::read(blob_path).unwrap();
        let fmu = Fmu::new();
        let (s, state) = fmu.deserialize(&blob);
        assert_eq!(s, fmi2OK, "{:?}", fmu.records());
        assert_eq!(fmu.set_state(state), fmi2OK);
        std::fs::write(std::env::var(OUT).unwrap(), encode(&run(&fmu, 0.5, 30, 0.05))).unwrap();
        return;
    }
    let fmu = Fmu::initialized();
    assert_eq!(fmu.set_reals(&[D], &[0.3]), fmi2OK);
    run(&fmu, 0.0, 10, 0.05);
    let blob = fmu.serialize(fmu.get_state());
    let expected = encode(&run(&fmu, 0.5, 30, 0.05));
    let dir = std::env::temp_dir().join(format!("fmi-runtime-fmi2-child-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let (blob_path, out_path) = (dir.join("state.bin"), dir.join("out.txt"));
    std::fs::write(&blob_path, &blob).unwrap();
    let status = std::process::Command::new(std::env::current_exe().unwrap())
        .args([
            "--exact",
            "a_serialized_state_restores_bit_for_bit_in_another_process",
            "--test-threads=1",
        ])
        .env(BLOB, &blob_path)
        .env(OUT, &out_path)
        .status()
        .unwrap();
    assert!(status.success());
    let got = std::fs::read_to_string(&out_path).unwrap();
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(got, expected);
}

// --- several instances -----------------------------------------------------------------

#[test]
fn two_interleaved_instances_keep_separate_state() {
    let reference = Fmu::initialized();
    let ref_run = run(&reference, 0.0, 20, 0.05);
    let a = Fmu::initialized();
    let b = Fmu::new();
    assert_eq!(b.set_reals(&[X0, K], &[-3.0, 1.0]), fmi2OK);
    b.init(0.0, None);
    let mut a_run = Vec::new();
    for i in 0..20 {
        let t = f64::from(i) * 0.05;
        assert_eq!(a.step(t, 0.05), fmi2OK);
        assert_eq!(b.step(t, 0.05), fmi2OK);
        assert_eq!(b.set_reals(&[F], &[f64::from(i)]), fmi2OK);
        a_run.push(a.snapshot());
    }
    assert_eq!(a_run, ref_run, "b's calls did not disturb a");
    assert_ne!(a.snapshot(), b.snapshot());
    assert_eq!(a.records(), vec![]);
}

fn trajectory(seed: u32) -> Vec<Vec<u64>> {
    let fmu = Fmu::new();
    assert_eq!(fmu.set_reals(&[X0, D], &[f64::from(seed), 0.05 * f64::from(seed)]), fmi2OK);
    fmu.init(0.0, None);
    run(&fmu, 0.0, 200, 0.01)
}

#[test]
fn instances_on_several_threads_give_the_same_results_as_sequential_runs() {
    let sequential: Vec<_> = (0..6).map(trajectory).collect();
    let parallel: Vec<_> = std::thread::scope(|scope| {
        let handles: Vec<_> = (0..6).map(|seed| scope.spawn(move || trajectory(seed))).collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    assert_eq!(parallel, sequential);
    assert_ne!(sequential[1], sequential[2]);
}
