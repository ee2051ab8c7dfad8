//! The fmi3 C ABI over the real controller model: Boolean and Int32 arrays, bytes that are
//! not a C bool, and the direct feedthrough the modelDescription declares (setting `q` in
//! step mode changes `tau` without a step).

#[path = "support_fmi3/mod.rs"]
mod support;

use std::ptr::null;

use fmi_runtime::fmi3::ffi::*;
use fmu_controller::INTERFACE;
use support::*;

delegate_model!(Controller, fmu_controller::ControllerModel);
fmi_runtime::export_fmi3!(Controller);

const VR_Q: u32 = INTERFACE.vr3("q");
const VR_Q_OTHER: u32 = INTERFACE.vr3("q_other");
const VR_TAU: u32 = INTERFACE.vr3("tau");
const VR_JOINT_MODE: u32 = INTERFACE.vr3("joint_mode");
const VR_ABSOLUTE: u32 = INTERFACE.vr3("theta_hat0_absolute");

struct Inst {
    c: fmi3Instance,
    log: Box<Messages>,
}

impl Drop for Inst {
    fn drop(&mut self) {
        // SAFETY: freed once, here.
        unsafe { fmi3FreeInstance(self.c) }
    }
}

fn new() -> Inst {
    let log = Box::new(Messages::default());
    let (name, token) = (c("controller"), c(&INTERFACE.instantiation_token()));
    // SAFETY: valid strings and logger.
    let c = unsafe {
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
            env(&log),
            Some(record),
            None,
        )
    };
    assert!(!c.is_null());
    Inst { c, log }
}

impl Inst {
    fn set_bool_bytes(&self, vr: u32, bytes: &[u8]) -> fmi3Status {
        // SAFETY: the FMU reads the values as bytes (a C bool is one byte); the point is to
        // pass bytes a C master could pass, including ones that are no bool.
        unsafe {
            fmi3SetBoolean(self.c, [vr].as_ptr(), 1, bytes.as_ptr().cast::<bool>(), bytes.len())
        }
    }
    fn get_bool(&self, vr: u32) -> (fmi3Status, bool) {
        let mut b = [false];
        // SAFETY: one value.
        let s = unsafe { fmi3GetBoolean(self.c, [vr].as_ptr(), 1, b.as_mut_ptr(), 1) };
        (s, b[0])
    }
    fn get(&self, vrs: &[u32], n: usize) -> Vec<f64> {
        let mut out = vec![f64::NAN; n];
        // SAFETY: room for n values.
        let s = unsafe { fmi3GetFloat64(self.c, vrs.as_ptr(), vrs.len(), out.as_mut_ptr(), n) };
        assert_eq!(s, fmi3OK, "{:?}", last_error(&self.log));
        out
    }
    fn set(&self, vrs: &[u32], values: &[f64]) -> fmi3Status {
        // SAFETY: slices of the given lengths.
        unsafe { fmi3SetFloat64(self.c, vrs.as_ptr(), vrs.len(), values.as_ptr(), values.len()) }
    }
}

#[test]
fn booleans_are_0_or_1_and_any_other_byte_is_refused() {
    let i = new();
    assert_eq!(i.set_bool_bytes(VR_ABSOLUTE, &[2]), fmi3Error);
    let e = last_error(&i.log).unwrap();
    assert!(e.contains("byte 2") && e.contains("not a C bool"), "{e}");
    assert_eq!(i.set_bool_bytes(VR_ABSOLUTE, &[0xff]), fmi3Error);
    assert_eq!(i.set_bool_bytes(VR_ABSOLUTE, &[1, 0]), fmi3Error, "one element, two values");
    assert_eq!(i.set_bool_bytes(VR_ABSOLUTE, &[1]), fmi3OK);
    // SAFETY: a live instance.
    unsafe { assert_eq!(fmi3EnterInitializationMode(i.c, 0, 0.0, 0.0, 0, 0.0), fmi3OK) };
    assert_eq!(i.get_bool(VR_ABSOLUTE), (fmi3OK, true));
    assert_eq!(i.set_bool_bytes(VR_ABSOLUTE, &[0]), fmi3OK);
    assert_eq!(i.get_bool(VR_ABSOLUTE), (fmi3OK, false));
}

#[test]
fn int32_arrays_take_all_their_elements_and_their_bounds_apply_per_element() {
    let i = new();
    let set = |values: &[i32]| {
        // SAFETY: a slice of the given length.
        unsafe { fmi3SetInt32(i.c, [VR_JOINT_MODE].as_ptr(), 1, values.as_ptr(), values.len()) }
    };
    assert_eq!(set(&[1, 1, 1]), fmi3Error);
    assert_eq!(set(&[1, 1, 5, 1]), fmi3Error);
    assert!(last_error(&i.log).unwrap().contains("joint_mode element 3 of 4"));
    assert_eq!(set(&[1, 1, 1, 1]), fmi3OK);
    // SAFETY: a live instance.
    unsafe { assert_eq!(fmi3EnterInitializationMode(i.c, 0, 0.0, 0.0, 0, 0.0), fmi3OK) };
    let mut modes = [0i32; 4];
    // SAFETY: room for four values.
    let s = unsafe { fmi3GetInt32(i.c, [VR_JOINT_MODE].as_ptr(), 1, modes.as_mut_ptr(), 4) };
    assert_eq!((s, modes), (fmi3OK, [1, 1, 1, 1]));
}

#[test]
fn setting_the_positions_in_step_mode_changes_tau_without_a_step() {
    let i = new();
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(i.c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(i.c), fmi3OK);
    }
    let start = i.get(&[VR_Q, VR_Q_OTHER], 8);
    let tau0 = i.get(&[VR_TAU], 4);
    let mut moved = start.clone();
    moved[0] += 0.01;
    assert_eq!(i.set(&[VR_Q, VR_Q_OTHER], &moved), fmi3OK);
    let tau1 = i.get(&[VR_TAU], 4);
    assert_ne!(tau0[0], tau1[0], "tau depends directly on q (ModelStructure dependencies)");
    assert_eq!(i.set(&[VR_Q, VR_Q_OTHER], &start), fmi3OK);
    assert_eq!(i.get(&[VR_TAU], 4), tau0, "and goes back with it");
}

#[test]
fn inputs_the_controller_refuses_change_nothing_and_the_instance_steps_on() {
    let i = new();
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(i.c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(i.c), fmi3OK);
    }
    let step = |t: f64| {
        let mut o = Step::default();
        // SAFETY: a live instance; writable out-arguments.
        unsafe {
            fmi3DoStep(i.c, t, 5e-4, 0, &mut o.event, &mut o.terminate, &mut o.early, &mut o.last)
        }
    };
    assert_eq!(step(0.0), fmi3OK);
    let before = i.get(&[VR_Q, VR_Q_OTHER, VR_TAU], 12);
    // q_other is stored first and accepted; q makes τ non-finite, which the controller's
    // update refuses: both are put back.
    let mut inputs = before[..8].to_vec();
    inputs[4] += 0.01;
    inputs[..4].copy_from_slice(&[1e307; 4]);
    assert_eq!(i.set(&[VR_Q_OTHER, VR_Q], &[&inputs[4..], &inputs[..4]].concat()), fmi3Error);
    let error = last_error(&i.log).unwrap_or_default();
    assert!(error.starts_with("fmi3SetFloat64: ") && error.contains("not finite"), "{error}");
    assert_eq!(i.get(&[VR_Q, VR_Q_OTHER, VR_TAU], 12), before, "nothing changed");
    assert_eq!(step(5e-4), fmi3OK, "not in state Error: {:?}", last_error(&i.log));
}

/// Found by the FMI 3.0 hostile master (crates/fmu-tests/src/fuzz3): a setter call that
/// the model refused (a huge position makes τ non-finite) kept the tunable `k` stored by
/// the same call and left the instance in state Error; FMI 2.0 put everything back.
#[test]
fn regression_a_setter_refused_by_the_model_kept_the_values_stored_before_the_refusal() {
    let i = new();
    // SAFETY: a live instance.
    unsafe {
        assert_eq!(fmi3EnterInitializationMode(i.c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
        assert_eq!(fmi3ExitInitializationMode(i.c), fmi3OK);
    }
    let vr_k = INTERFACE.vr3("k");
    let before = i.get(&[vr_k, VR_Q, VR_Q_OTHER, VR_TAU], 13);
    let mut values = vec![0.5];
    values.extend([f64::MAX, 0.0, 0.0, 0.0]);
    values.extend(&before[5..9]);
    assert_eq!(i.set(&[vr_k, VR_Q, VR_Q_OTHER], &values), fmi3Error);
    assert!(last_error(&i.log).unwrap().contains("not finite"), "{:?}", last_error(&i.log));
    let after = i.get(&[vr_k, VR_Q, VR_Q_OTHER, VR_TAU], 13);
    assert_eq!(after.map_bits(), before.map_bits(), "every value as it was");
    assert_eq!(i.set(&[vr_k], &[0.5]), fmi3OK, "still in step mode, not Error");
}

trait Bits {
    fn map_bits(&self) -> Vec<u64>;
}

impl Bits for Vec<f64> {
    fn map_bits(&self) -> Vec<u64> {
        self.iter().map(|x| x.to_bits()).collect()
    }
}
