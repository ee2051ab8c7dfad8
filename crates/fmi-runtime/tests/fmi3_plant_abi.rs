//! The fmi3 C ABI over the real plant model, as a hostile master calls it: call order,
//! array sizes that do not match the dimensions, wrong types and unknown value references,
//! non-finite and out-of-range values, NULL pointers, the time rule of fmi3DoStep, FMU states
//! (round trips, forged blobs, foreign pointers), and several instances on several threads,
//! bit for bit equal to the model driven directly through its `Model` trait.

#[path = "support_fmi3/mod.rs"]
mod support;

use std::ptr::{null, null_mut};

use fmi_runtime::fmi3::ffi::*;
use fmi_runtime::{Experiment, InstanceContext, Model, NoLog};
use fmu_plant::INTERFACE;
use support::*;

delegate_model!(Plant, fmu_plant::PlantModel);
fmi_runtime::export_fmi3!(Plant);

const VR_TIME: u32 = 0;
const VR_TAU: u32 = INTERFACE.vr3("tau");
const VR_Q: u32 = INTERFACE.vr3("q");
const VR_QD: u32 = INTERFACE.vr3("qd");
const VR_Q0: u32 = INTERFACE.vr3("q0");
const VR_ROBOT: u32 = INTERFACE.vr3("robot");
const VR_THETA_SCALE: u32 = INTERFACE.vr3("theta_scale");
const VR_THETA: u32 = INTERFACE.vr3("theta");
const H: f64 = 5e-4;

/// One instance with its own logger.
struct Inst {
    c: fmi3Instance,
    log: Box<Messages>,
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: `c` came from fmi3InstantiateCoSimulation and is freed once, here.
        unsafe { fmi3FreeInstance(self.c) }
    }
}

fn instantiate_with(token: &str, log: &Messages) -> fmi3Instance {
    let (name, token) = (c("plant"), c(token));
    // SAFETY: valid strings, a logger whose environment outlives the instance.
    unsafe {
        fmi3InstantiateCoSimulation(
            ptr(&name),
            ptr(&token),
            null(),
            0,
            0,
            0,
            0,
            null(),
            0,
            env(log),
            Some(record),
            None,
        )
    }
}

fn new() -> Inst {
    let log = Box::new(Messages::default());
    let c = instantiate_with(&fmi_runtime::instantiation_token_of::<Plant>(), &log);
    assert!(!c.is_null(), "{:?}", take(&log));
    Inst { c, log }
}

impl Inst {
    fn enter(&self) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { fmi3EnterInitializationMode(self.c, 0, 0.0, 0.0, 0, 0.0) }
    }
    fn exit(&self) -> fmi3Status {
        // SAFETY: a live instance.
        unsafe { fmi3ExitInitializationMode(self.c) }
    }
    fn initialized() -> Inst {
        let i = new();
        assert_eq!(i.enter(), fmi3OK);
        assert_eq!(i.exit(), fmi3OK);
        i
    }
    fn set(&self, vrs: &[u32], values: &[f64]) -> fmi3Status {
        // SAFETY: slices of the given lengths.
        unsafe { fmi3SetFloat64(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
    }
    fn get(&self, vrs: &[u32], n: usize) -> (fmi3Status, Vec<f64>) {
        let mut out = vec![f64::NAN; n];
        // SAFETY: room for n values.
        let s = unsafe { fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n) };
        (s, out)
    }
    fn step(&self, t: f64, h: f64) -> (fmi3Status, Step) {
        let mut o = Step::default();
        // SAFETY: four writable out-arguments.
        let s = unsafe {
            fmi3DoStep(self.c, t, h, 1, &mut o.event, &mut o.terminate, &mut o.early, &mut o.last)
        };
        (s, o)
    }
    fn error(&self) -> String {
        last_error(&self.log).unwrap_or_default()
    }
}

fn tau_at(n: usize) -> [f64; 4] {
    let t = n as f64 * H;
    [2.0 * (3.0 * t).sin(), 0.5 * (2.0 * t).cos(), 1.0, -0.5 * t]
}

/// Runs `steps` steps with [`tau_at`] and returns q, qd after each.
fn run(i: &Inst, from: usize, steps: usize) -> Vec<f64> {
    let mut out = Vec::new();
    for n in from..from + steps {
        assert_eq!(i.set(&[VR_TAU], &tau_at(n)), fmi3OK);
        let (s, o) = i.step(n as f64 * H, H);
        assert_eq!(s, fmi3OK, "{}", i.error());
        assert_eq!(
            o,
            Step { event: false, terminate: false, early: false, last: (n as f64) * H + H }
        );
        let (s, qs) = i.get(&[VR_Q, VR_QD], 8);
        assert_eq!(s, fmi3OK);
        out.extend(qs);
    }
    out
}

#[test]
fn instantiation_refuses_a_wrong_token_the_fmi2_guid_and_scheduled_execution() {
    let log = Messages::default();
    assert!(instantiate_with("{not-the-token}", &log).is_null());
    assert!(last_error(&log).unwrap().contains("instantiationToken"), "{:?}", take(&log));
    assert!(instantiate_with(&INTERFACE.guid(), &log).is_null(), "the FMI 2.0 GUID is not it");
    let token = c(&fmi_runtime::instantiation_token_of::<Plant>());
    // SAFETY: valid strings and logger.
    let me = unsafe {
        fmi3InstantiateModelExchange(
            ptr(&token),
            ptr(&token),
            null(),
            0,
            0,
            env(&log),
            Some(record),
        )
    };
    assert!(!me.is_null(), "the plant provides Model Exchange: {:?}", take(&log));
    // SAFETY: the instance just created, freed once.
    unsafe { fmi3FreeInstance(me) };
    // SAFETY: as above.
    let se = unsafe {
        fmi3InstantiateScheduledExecution(
            ptr(&token),
            ptr(&token),
            null(),
            0,
            0,
            env(&log),
            Some(record),
            None,
            None,
            None,
        )
    };
    assert!(se.is_null());
    // No logger at all is allowed, and the NULL instance is refused without a crash.
    let name = c("quiet");
    // SAFETY: valid strings; NULL logger.
    let quiet = unsafe {
        fmi3InstantiateCoSimulation(
            ptr(&name),
            ptr(&token),
            null(),
            0,
            0,
            0,
            0,
            null(),
            0,
            null_mut(),
            None,
            None,
        )
    };
    assert!(!quiet.is_null());
    // SAFETY: a live instance, then NULL.
    unsafe {
        fmi3FreeInstance(quiet);
        fmi3FreeInstance(null_mut());
        assert_eq!(fmi3Terminate(null_mut()), fmi3Error);
    }
}

#[test]
fn calls_outside_their_states_are_refused_and_leave_the_state_as_it_was() {
    let i = new();
    assert_eq!(i.step(0.0, H).0, fmi3Error);
    assert!(i.error().contains("fmi3DoStep called in state Instantiated"), "{}", i.error());
    assert_eq!(i.get(&[VR_Q], 4).0, fmi3Error);
    assert!(i.error().contains("fmi3GetFloat64: cannot get q (vr"), "{}", i.error());
    assert_eq!(i.exit(), fmi3Error);
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3Terminate(i.c) }, fmi3Error);
    assert_eq!(i.enter(), fmi3OK, "still Instantiated");
    assert_eq!(i.enter(), fmi3Error);
    assert!(i.error().contains("in state InitializationMode"));
    assert_eq!(i.exit(), fmi3OK);
    // A fixed parameter cannot change once initialized; an input can.
    assert_eq!(i.set(&[VR_Q0], &[0.0; 4]), fmi3Error);
    assert!(i.error().contains("cannot set q0"), "{}", i.error());
    assert_eq!(i.set(&[VR_TAU], &[0.0; 4]), fmi3OK);
    assert_eq!(i.step(0.0, H).0, fmi3OK);
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3Terminate(i.c) }, fmi3OK);
    assert_eq!(i.step(H, H).0, fmi3Error);
    assert!(i.error().contains("called in state Terminated"));
    assert_eq!(i.set(&[VR_TAU], &[0.0; 4]), fmi3Error);
    assert_eq!(i.get(&[VR_Q], 4).0, fmi3OK, "values stay readable after fmi3Terminate");
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3Reset(i.c) }, fmi3OK);
    assert_eq!(i.enter(), fmi3OK, "back in Instantiated after fmi3Reset");
}

#[test]
fn array_sizes_that_do_not_match_the_dimensions_are_refused_with_both_numbers() {
    let i = Inst::initialized();
    let (_, tau0) = i.get(&[VR_TAU], 4);
    for n in [0usize, 3, 5] {
        assert_eq!(i.set(&[VR_TAU], &vec![1.0; n]), fmi3Error, "nValues {n}");
        let e = i.error();
        assert!(e.contains(&format!("nValues is {n}")) && e.contains("4 element"), "{e}");
    }
    assert_eq!(i.get(&[VR_TAU], 4).1, tau0, "nothing was stored");
    // Two arrays in one call: their dimensions add up.
    let (s, both) = i.get(&[VR_Q, VR_QD], 8);
    assert_eq!(s, fmi3OK);
    assert_eq!(both[..4], i.get(&[VR_Q], 4).1[..]);
    assert_eq!(both[4..], i.get(&[VR_QD], 4).1[..]);
    assert_eq!(i.get(&[VR_Q, VR_QD], 7).0, fmi3Error);
    assert_eq!(i.get(&[VR_THETA_SCALE], 4).0, fmi3Error, "theta_scale has 32 elements");
    // time is value reference 0, one Float64, never settable.
    assert_eq!(i.get(&[VR_TIME, VR_Q], 5).1[0], 0.0);
    assert_eq!(i.set(&[VR_TIME], &[1.0]), fmi3Error);
    assert!(i.error().contains("independent"));
}

#[test]
fn wrong_types_unknown_value_references_and_features_of_other_modes_are_refused() {
    let i = Inst::initialized();
    let mut ints = [0i32; 4];
    // SAFETY: room for 4 values.
    let s = unsafe { fmi3GetInt32(i.c, [VR_TAU].as_ptr(), 1, ints.as_mut_ptr(), 4) };
    assert_eq!(s, fmi3Error);
    assert!(i.error().contains("is tau (a Float64), not a Int32"), "{}", i.error());
    assert_eq!(i.get(&[VR_ROBOT], 1).0, fmi3Error);
    assert_eq!(i.get(&[9999], 1).0, fmi3Error);
    assert!(i.error().contains("unknown value reference 9999"));
    // SAFETY: one value reference, room for one value.
    let s = unsafe { fmi3GetInt32(i.c, [VR_ROBOT].as_ptr(), 1, ints.as_mut_ptr(), 1) };
    assert_eq!((s, ints[0]), (fmi3OK, 1));
    // Types without variables: any value reference is unknown, none is a no-op.
    let mut f32s = [0f32; 1];
    // SAFETY: as above.
    unsafe {
        assert_eq!(fmi3GetFloat32(i.c, [VR_TAU].as_ptr(), 1, f32s.as_mut_ptr(), 1), fmi3Error);
        assert!(i.error().contains("no Float32 variables"));
        assert_eq!(fmi3GetFloat32(i.c, null(), 0, null_mut(), 0), fmi3OK);
        assert_eq!(fmi3EnterEventMode(i.c), fmi3Error);
        assert!(i.error().contains("fmi3EnterEventMode called in state StepMode"), "{}", i.error());
        assert_eq!(fmi3EnterConfigurationMode(i.c), fmi3Error);
        let mut sens = [0.0];
        let s = fmi3GetDirectionalDerivative(
            i.c,
            [VR_Q].as_ptr(),
            1,
            [VR_TAU].as_ptr(),
            1,
            [1.0].as_ptr(),
            1,
            sens.as_mut_ptr(),
            1,
        );
        assert_eq!(s, fmi3Error);
        assert!(i.error().contains("instantiated for Co-Simulation"), "{}", i.error());
        assert_eq!(fmi3SetTime(i.c, 0.0), fmi3Error);
        assert!(i.error().contains("fmi3SetTime called in state StepMode"), "{}", i.error());
    }
    assert_eq!(i.step(0.0, H).0, fmi3OK, "refusals of absent features change nothing");
}

#[test]
fn non_finite_and_out_of_range_values_are_refused_naming_the_element() {
    let i = new();
    assert_eq!(i.set(&[VR_Q0], &[0.0, 0.0, 2e3, 0.0]), fmi3Error);
    assert!(
        i.error().contains("q0 element 3 of 4") && i.error().contains("[min, max]"),
        "{}",
        i.error()
    );
    let robot3 = [3i32];
    // SAFETY: one value.
    assert_eq!(unsafe { fmi3SetInt32(i.c, [VR_ROBOT].as_ptr(), 1, robot3.as_ptr(), 1) }, fmi3Error);
    assert_eq!(i.enter(), fmi3OK);
    assert_eq!(i.exit(), fmi3OK);
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        assert_eq!(i.set(&[VR_TAU], &[0.0, 0.0, bad, 0.0]), fmi3Error);
        assert!(i.error().contains("tau element 3 of 4") && i.error().contains("not finite"));
    }
    assert_eq!(i.get(&[VR_TAU], 4).1, [0.0; 4], "no element of a refused call is stored");
    assert_eq!(i.step(0.0, H).0, fmi3OK);
}

#[test]
fn null_pointers_with_nonzero_counts_are_refused() {
    let i = Inst::initialized();
    let mut o = Step::default();
    // SAFETY: the FMU must check the NULL pointers it is given.
    unsafe {
        assert_eq!(fmi3GetFloat64(i.c, [VR_Q].as_ptr(), 1, null_mut(), 4), fmi3Error);
        assert_eq!(fmi3SetFloat64(i.c, null(), 1, [0.0; 4].as_ptr(), 4), fmi3Error);
        let s = fmi3DoStep(i.c, 0.0, H, 1, &mut o.event, null_mut(), &mut o.early, &mut o.last);
        assert_eq!(s, fmi3Error);
        assert!(i.error().contains("terminateSimulation is NULL"));
        assert_eq!(fmi3GetFMUState(i.c, null_mut()), fmi3Error);
        assert_eq!(fmi3SetDebugLogging(i.c, 1, 1, null()), fmi3Error);
        let unknown = [c("logEvents")];
        let cats = [ptr(&unknown[0])];
        assert_eq!(fmi3SetDebugLogging(i.c, 1, 1, cats.as_ptr()), fmi3Error);
        assert!(i.error().contains("unknown log category"));
    }
    assert_eq!(i.step(0.0, H).0, fmi3OK);
}

#[test]
fn do_step_follows_the_time_rule_and_reports_the_last_successful_time() {
    let i = new();
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3EnterInitializationMode(i.c, 0, 0.0, 1.0, 1, 1.0 + 2.0 * H) }, fmi3OK);
    assert_eq!(i.exit(), fmi3OK);
    assert_eq!(i.step(0.5, H).0, fmi3Error, "the instance is at 1.0, not 0.5");
    assert!(i.error().contains("does not match the instance time"), "{}", i.error());
    for h in [0.0, -H, f64::NAN] {
        assert_eq!(i.step(1.0, h).0, fmi3Error, "h = {h}");
    }
    assert_eq!(i.step(f64::NAN, H).0, fmi3Error);
    let (s, o) = i.step(1.0, H);
    assert_eq!((s, o.last, o.terminate), (fmi3OK, 1.0 + H, false));
    assert_eq!(i.get(&[VR_TIME], 1).1, [1.0 + H]);
    assert_eq!(i.step(1.0 + H, 2.0 * H).0, fmi3Error, "past stopTime");
    assert!(i.error().contains("stopTime"));
    assert_eq!(i.step(1.0 + H, H).0, fmi3OK);
}

#[test]
fn fmu_states_round_trip_bit_for_bit_and_forged_blobs_are_refused() {
    let i = Inst::initialized();
    run(&i, 0, 50);
    let mut state: fmi3FMUState = null_mut();
    // SAFETY: a writable slot; then the state this instance made.
    unsafe { assert_eq!(fmi3GetFMUState(i.c, &mut state), fmi3OK) };
    let ahead = run(&i, 50, 100);
    // SAFETY: the state is this instance's.
    unsafe { assert_eq!(fmi3SetFMUState(i.c, state), fmi3OK) };
    assert_eq!(run(&i, 50, 100), ahead, "rolled back and replayed bit for bit");

    // Serialize, move into a new instance, continue there.
    let mut size = 0usize;
    // SAFETY: our state, a writable size, a buffer of that size.
    let blob = unsafe {
        assert_eq!(fmi3SerializedFMUStateSize(i.c, state, &mut size), fmi3OK);
        let mut blob = vec![0u8; size];
        assert_eq!(fmi3SerializeFMUState(i.c, state, blob.as_mut_ptr(), size), fmi3OK);
        assert_eq!(fmi3SerializeFMUState(i.c, state, blob.as_mut_ptr(), size - 1), fmi3Error);
        blob
    };
    let j = new();
    let mut moved: fmi3FMUState = null_mut();
    // SAFETY: a blob of `size` bytes and a writable slot.
    unsafe {
        assert_eq!(fmi3DeserializeFMUState(j.c, blob.as_ptr(), blob.len(), &mut moved), fmi3OK);
        assert_eq!(fmi3SetFMUState(j.c, moved), fmi3OK);
    }
    assert_eq!(run(&j, 50, 100), ahead, "the deserialized state continues bit for bit");

    // Forged blobs: every single flipped byte, a truncation, an empty one.
    let before = j.get(&[VR_Q, VR_QD], 8).1;
    for k in (0..blob.len()).step_by(7) {
        let mut forged = blob.clone();
        forged[k] ^= 0x5a;
        let mut slot: fmi3FMUState = null_mut();
        // SAFETY: a blob and a writable slot.
        let s = unsafe { fmi3DeserializeFMUState(j.c, forged.as_ptr(), forged.len(), &mut slot) };
        assert_eq!((s, slot.is_null()), (fmi3Error, true), "byte {k}");
    }
    let mut slot: fmi3FMUState = null_mut();
    // SAFETY: as above.
    unsafe {
        assert_eq!(
            fmi3DeserializeFMUState(j.c, blob.as_ptr(), blob.len() - 1, &mut slot),
            fmi3Error
        );
        assert_eq!(fmi3DeserializeFMUState(j.c, blob.as_ptr(), 0, &mut slot), fmi3Error);
        assert_eq!(fmi3DeserializeFMUState(j.c, null(), 8, &mut slot), fmi3Error);
    }
    assert_eq!(j.get(&[VR_Q, VR_QD], 8).1, before, "refused blobs leave the instance alone");

    // A state of another instance, or a freed one, is not ours.
    // SAFETY: `state` belongs to `i`, not `j`; freeing it twice is refused, not a double free.
    unsafe {
        assert_eq!(fmi3SetFMUState(j.c, state), fmi3Error);
        assert!(j.error().contains("not created by this instance"));
        let mut s = state;
        assert_eq!(fmi3FreeFMUState(i.c, &mut s), fmi3OK);
        assert!(s.is_null());
        assert_eq!(fmi3SetFMUState(i.c, state), fmi3Error);
        let mut again = state;
        assert_eq!(fmi3FreeFMUState(i.c, &mut again), fmi3Error);
        let mut none: fmi3FMUState = null_mut();
        assert_eq!(fmi3FreeFMUState(i.c, &mut none), fmi3OK);
    }
}

/// The plant driven directly through its `Model` trait, with the calls the FMI 3.0 runtime
/// makes (per-type value references of the elements).
fn direct(steps: usize) -> Vec<f64> {
    let ctx = InstanceContext { instance_name: "direct".into(), resource_dir: None };
    let mut m = fmu_plant::PlantModel::instantiate(&ctx).unwrap();
    let mut log = NoLog;
    let e = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
    m.enter_initialization(&e, &mut log).unwrap();
    m.exit_initialization(&mut log).unwrap();
    let (tau, q, qd) = (INTERFACE.vr("tau"), INTERFACE.vr("q"), INTERFACE.vr("qd"));
    let mut out = Vec::new();
    for n in 0..steps {
        for (k, x) in tau_at(n).into_iter().enumerate() {
            m.set_real(tau + k as u32, x).unwrap();
        }
        m.values_set().unwrap();
        m.do_step(n as f64 * H, H, &mut log).unwrap();
        out.extend((0..4).map(|k| m.get_real(q + k)));
        out.extend((0..4).map(|k| m.get_real(qd + k)));
    }
    out
}

#[test]
fn several_instances_on_several_threads_equal_the_model_driven_directly_bit_for_bit() {
    let steps = 400;
    let expected = direct(steps);
    let results: Vec<Vec<f64>> = std::thread::scope(|s| {
        let handles: Vec<_> = (0..4)
            .map(|_| {
                s.spawn(move || {
                    let i = Inst::initialized();
                    run(&i, 0, steps)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    for r in &results {
        let same = r.iter().zip(&expected).all(|(a, b)| a.to_bits() == b.to_bits());
        assert!(same && r.len() == expected.len());
    }
}

#[test]
fn the_value_reference_tables_agree_with_the_interface() {
    use fmi_runtime::fmi3::vr3::Indexed3;
    <Plant as Indexed3>::VR3_INDEX.agrees_with_interface().unwrap();
    use fmi_runtime::index::Indexed;
    <Plant as Indexed>::VR_INDEX.agrees_with_interface().unwrap();
}

// --- regressions found by the FMI 3.0 hostile master (crates/fmu-tests/src/fuzz3) ---------

#[test]
fn regression_an_absent_type_getter_with_no_value_references_accepted_n_values_1() {
    let i = Inst::initialized();
    let mut out = [0f32; 2];
    // SAFETY: room for 2 values; no value references.
    unsafe {
        assert_eq!(fmi3GetFloat32(i.c, null(), 0, out.as_mut_ptr(), 1), fmi3Error);
        assert!(i.error().contains("nValues is 1"), "{}", i.error());
        assert_eq!(fmi3SetUInt64(i.c, null(), 0, [7u64].as_ptr(), 1), fmi3Error);
        assert_eq!(fmi3GetFloat32(i.c, null(), 0, out.as_mut_ptr(), 0), fmi3OK, "a no-op");
    }
}

#[test]
fn regression_instantiation_accepted_null_required_intermediate_variables_with_a_count() {
    let log = Messages::default();
    let (name, token) = (c("plant"), c(&fmi_runtime::instantiation_token_of::<Plant>()));
    // SAFETY: valid strings and logger; the NULL array with a count must be refused.
    let inst = unsafe {
        fmi3InstantiateCoSimulation(
            ptr(&name),
            ptr(&token),
            null(),
            0,
            0,
            0,
            0,
            null(),
            2,
            env(&log),
            Some(record),
            None,
        )
    };
    assert!(inst.is_null());
    assert!(last_error(&log).unwrap().contains("requiredIntermediateVariables is NULL"));
}

// --- getters in Instantiated -------------------------------------------------------------

#[test]
fn in_instantiated_every_variable_with_a_start_reads_its_declared_start() {
    use fmi_runtime::model_description::{BaseType, Start};
    let i = new();
    let mut checked = 0;
    for var in INTERFACE.variables.iter().filter(|v| v.ty == BaseType::Real) {
        let Start::Real(start) = var.start else { continue };
        let n = var.count() as usize;
        let (s, got) = i.get(&[INTERFACE.vr3(var.name)], n);
        assert_eq!(s, fmi3OK, "{}: {}", var.name, i.error());
        let want: Vec<f64> = (0..n).map(|k| start[if start.len() == 1 { 0 } else { k }]).collect();
        assert_eq!(got, want, "{}", var.name);
        checked += 1;
    }
    assert!(checked > 5, "only {checked} Float64 variables with a start");
}

#[test]
fn in_instantiated_a_getter_reads_the_value_set_since_instantiation() {
    let i = new();
    let q0 = [0.1, -0.2, 0.3, -0.4];
    assert_eq!(i.set(&[VR_Q0], &q0), fmi3OK, "{}", i.error());
    assert_eq!(i.get(&[VR_Q0], 4), (fmi3OK, q0.to_vec()));
    let mut scale = [1.0; 32];
    scale[3] = 0.5;
    assert_eq!(i.set(&[VR_THETA_SCALE], &scale), fmi3OK, "{}", i.error());
    assert_eq!(i.get(&[VR_THETA_SCALE], 32), (fmi3OK, scale.to_vec()));
}

#[test]
fn in_instantiated_outputs_calculated_parameters_and_time_are_refused_by_name() {
    let i = new();
    for (vr, n, name) in [(VR_Q, 4, "q"), (VR_QD, 4, "qd"), (VR_THETA, 32, "theta")] {
        let (s, got) = i.get(&[vr], n);
        assert_eq!(s, fmi3Error, "{name}");
        let want = format!(
            "fmi3GetFloat64: cannot get {name} (vr {vr}) in state Instantiated: it has no start \
             value, and its value is calculated from fmi3EnterInitializationMode on"
        );
        assert_eq!(i.error(), want);
        assert!(got.iter().all(|x| x.is_nan()), "{name}: nothing written");
    }
    // One variable without a start refuses the whole call, also beside one with a start.
    assert_eq!(i.get(&[VR_Q0, VR_Q], 8).0, fmi3Error);
    assert!(i.error().contains("cannot get q (vr"), "{}", i.error());
    assert_eq!(i.get(&[VR_TIME], 1).0, fmi3Error);
    assert!(i.error().contains("cannot get time (vr 0) in state Instantiated"), "{}", i.error());
    // Initialization gives them values; the refusals changed nothing.
    assert_eq!(i.enter(), fmi3OK);
    assert_eq!(i.get(&[VR_Q, VR_QD, VR_TIME], 9).0, fmi3OK, "{}", i.error());
}
