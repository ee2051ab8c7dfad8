//! The runtime's rules that need a model which misbehaves on request: what fmi3DoStep makes
//! of a recoverable refusal (fmi3Discard, terminateSimulation false, the state kept), an
//! unrecoverable one (fmi3Discard with terminateSimulation true, no further step), a model
//! error and a panic (fmi3Error, state Error, recovered by fmi3Reset or fmi3SetFMUState);
//! and the exported functions' signatures, checked at compile time against the typedefs
//! bindgen generates from `fmi3FunctionTypes.h` (crate `fmi-sys`).

mod support;

use std::ptr::{null, null_mut};

use fmi_sys::fmi3 as sys;
use fmi3_slave::ffi::*;
use fmi3_slave::fmi_runtime::{Experiment, InstanceContext, Log, Model, ModelError};
use fmi3_slave::model_description::{
    Capabilities, DefaultExperiment, Interface, STANDARD_LOG_CATEGORIES, Start, Var,
};
use support::*;

/// `y' = 1`; the tunable `mode` decides what the next step does: 0 steps, 1 refuses
/// (a smaller step may succeed), 2 refuses for good, 3 fails, 4 panics.
#[derive(Clone)]
struct Faulty {
    mode: i32,
    y: f64,
}

const INTERFACE: Interface = Interface {
    model_name: "faulty",
    model_identifier: "faulty",
    description: "misbehaves on request",
    author: "tests",
    version: "0",
    units: &[],
    log_categories: STANDARD_LOG_CATEGORIES,
    default_experiment: DefaultExperiment {
        start_time: 0.0,
        stop_time: None,
        tolerance: None,
        step_size: 0.1,
    },
    capabilities: Capabilities::RUNTIME,
    step_refusals: &[],
    variables: &[
        Var::integer("mode").tunable_parameter().start(Start::Integer(&[0])).min(0.0).max(4.0),
        Var::real("y").output(),
    ],
};
const VR_MODE: u32 = INTERFACE.vr3("mode");
const VR_Y: u32 = INTERFACE.vr3("y");

impl Model for Faulty {
    const INTERFACE: &'static Interface = &INTERFACE;
    fn instantiate(_: &InstanceContext) -> Result<Self, ModelError> {
        Ok(Faulty { mode: 0, y: 0.0 })
    }
    fn get_real(&self, _: u32) -> f64 {
        self.y
    }
    fn get_integer(&self, _: u32) -> i32 {
        self.mode
    }
    fn get_boolean(&self, _: u32) -> bool {
        unreachable!("no Boolean variables")
    }
    fn get_string(&self, _: u32) -> &str {
        unreachable!("no String variables")
    }
    fn set_real(&mut self, _: u32, _: f64) -> Result<(), ModelError> {
        unreachable!("no settable Real")
    }
    fn set_integer(&mut self, _: u32, value: i32) -> Result<(), ModelError> {
        self.mode = value;
        Ok(())
    }
    fn set_boolean(&mut self, _: u32, _: bool) -> Result<(), ModelError> {
        unreachable!()
    }
    fn set_string(&mut self, _: u32, _: &str) -> Result<(), ModelError> {
        unreachable!()
    }
    fn enter_initialization(&mut self, _: &Experiment, _: &mut dyn Log) -> Result<(), ModelError> {
        Ok(())
    }
    fn exit_initialization(&mut self, _: &mut dyn Log) -> Result<(), ModelError> {
        Ok(())
    }
    fn do_step(&mut self, _t: f64, h: f64, _: &mut dyn Log) -> Result<(), ModelError> {
        match self.mode {
            1 => Err(ModelError::Discard("asked to refuse".into())),
            2 => Err(ModelError::Terminal("asked to stop".into())),
            3 => Err(ModelError::Error("asked to fail".into())),
            4 => panic!("asked to panic"),
            _ => {
                self.y += h;
                Ok(())
            }
        }
    }
    fn serialize(&self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.mode.to_le_bytes());
        out.extend_from_slice(&self.y.to_le_bytes());
    }
    fn deserialize(bytes: &[u8]) -> Result<Self, ModelError> {
        let b: &[u8; 12] = bytes.try_into().map_err(|_| ModelError::Error("12 bytes".into()))?;
        let mode = i32::from_le_bytes(b[..4].try_into().unwrap());
        let y = f64::from_le_bytes(b[4..].try_into().unwrap());
        Ok(Faulty { mode, y })
    }
}

fmi3_slave::export_fmi3!(Faulty);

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

impl Inst {
    fn new() -> Inst {
        let log = Box::new(Messages::default());
        let (name, token) = (c("faulty"), c(&INTERFACE.instantiation_token()));
        // SAFETY: valid strings and logger.
        let c = unsafe {
            fmi3InstantiateCoSimulation(
                ptr(&name),
                ptr(&token),
                null(),
                false,
                false,
                false,
                false,
                null(),
                0,
                env(&log),
                Some(record),
                None,
            )
        };
        assert!(!c.is_null());
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(fmi3EnterInitializationMode(c, false, 0.0, 0.0, false, 0.0), fmi3OK);
            assert_eq!(fmi3ExitInitializationMode(c), fmi3OK);
        }
        Inst { c, log }
    }
    fn mode(&self, mode: i32) -> fmi3Status {
        // SAFETY: one value.
        unsafe { fmi3SetInt32(self.c, [VR_MODE].as_ptr(), 1, [mode].as_ptr(), 1) }
    }
    fn step(&self, t: f64) -> (fmi3Status, Step) {
        let mut o = Step::default();
        // SAFETY: writable out-arguments.
        let s = unsafe {
            fmi3DoStep(
                self.c,
                t,
                0.1,
                false,
                &mut o.event,
                &mut o.terminate,
                &mut o.early,
                &mut o.last,
            )
        };
        (s, o)
    }
    fn y(&self) -> f64 {
        let mut y = [f64::NAN];
        // SAFETY: one value.
        unsafe { fmi3GetFloat64(self.c, [VR_Y].as_ptr(), 1, y.as_mut_ptr(), 1) };
        y[0]
    }
    fn messages(&self) -> Vec<(fmi3Status, String, String)> {
        take(&self.log)
    }
}

#[test]
fn a_recoverable_refusal_is_fmi3_discard_with_the_state_kept_and_a_retry_allowed() {
    let i = Inst::new();
    assert_eq!(i.step(0.0).0, fmi3OK);
    assert_eq!(i.mode(1), fmi3OK);
    let (s, o) = i.step(0.1);
    assert_eq!((s, o.terminate, o.event, o.early, o.last), (fmi3Discard, false, false, false, 0.1));
    assert_eq!(i.y(), 0.1, "the state is the last good one");
    let discard = i.messages().into_iter().find(|m| m.0 == fmi3Discard).expect("a message");
    assert_eq!(discard.1, "logStatusDiscard");
    assert!(
        discard.2.contains("asked to refuse") && discard.2.contains("a smaller step may succeed")
    );
    assert_eq!(i.mode(0), fmi3OK, "still in step mode");
    assert_eq!(i.step(0.1).0, fmi3OK, "a retry from lastSuccessfulTime");
}

#[test]
fn an_unrecoverable_refusal_sets_terminate_simulation_and_ends_the_stepping() {
    let i = Inst::new();
    assert_eq!(i.step(0.0).0, fmi3OK);
    assert_eq!(i.mode(2), fmi3OK);
    let (s, o) = i.step(0.1);
    assert_eq!((s, o.terminate, o.last), (fmi3Discard, true, 0.1));
    assert!(i.messages().iter().any(|m| m.2.contains("terminateSimulation = true")));
    assert_eq!(i.y(), 0.1);
    assert_eq!(i.mode(0), fmi3OK);
    let (s, o) = i.step(0.1);
    assert_eq!((s, o.terminate), (fmi3Error, true), "no step after terminateSimulation");
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3Terminate(i.c) }, fmi3OK);
    // SAFETY: a live instance.
    assert_eq!(unsafe { fmi3Reset(i.c) }, fmi3OK);
}

#[test]
fn a_model_error_or_a_panic_leaves_state_error_until_reset_or_a_restored_state() {
    for mode in [3, 4] {
        let i = Inst::new();
        let mut saved: fmi3FMUState = null_mut();
        // SAFETY: a writable slot.
        unsafe { assert_eq!(fmi3GetFMUState(i.c, &mut saved), fmi3OK) };
        assert_eq!(i.mode(mode), fmi3OK);
        assert_eq!(i.step(0.0).0, fmi3Error);
        let errors: Vec<String> =
            i.messages().into_iter().filter(|m| m.0 == fmi3Error).map(|m| m.2).collect();
        let expected = if mode == 3 {
            "fmi3DoStep: asked to fail"
        } else {
            "panic in fmi3DoStep: asked to panic"
        };
        assert!(errors.iter().any(|e| e.contains(expected)), "{errors:?}");
        assert_eq!(i.step(0.0).0, fmi3Error);
        assert!(last_error(&i.log).unwrap().contains("fmi3DoStep called in state Error"));
        assert_eq!(i.mode(0), fmi3Error, "no setter in state Error");
        assert!(i.y().is_finite(), "values stay readable for diagnosis");
        // SAFETY: the state is this instance's.
        unsafe { assert_eq!(fmi3SetFMUState(i.c, saved), fmi3OK) };
        assert_eq!(i.step(0.0).0, fmi3OK, "the restored state steps again (mode 0)");
        assert_eq!(i.mode(mode), fmi3OK);
        assert_eq!(i.step(0.1).0, fmi3Error);
        // SAFETY: a live instance.
        unsafe {
            assert_eq!(fmi3Reset(i.c), fmi3OK);
            assert_eq!(fmi3EnterInitializationMode(i.c, false, 0.0, 0.0, false, 0.0), fmi3OK);
            assert_eq!(fmi3ExitInitializationMode(i.c), fmi3OK);
        }
        assert_eq!((i.step(0.0).0, i.y()), (fmi3OK, 0.1), "reset to the start values");
    }
}

#[test]
fn warnings_of_instantiation_are_logged_and_the_call_still_succeeds() {
    let log = Box::new(Messages::default());
    let (name, token) = (c("faulty"), c(&INTERFACE.instantiation_token()));
    // SAFETY: valid strings and logger.
    let inst = unsafe {
        fmi3InstantiateCoSimulation(
            ptr(&name),
            ptr(&token),
            null(),
            false,
            true,
            true,
            true,
            [VR_Y].as_ptr(),
            1,
            env(&log),
            Some(record),
            None,
        )
    };
    assert!(!inst.is_null());
    let warnings: Vec<String> =
        take(&log).into_iter().filter(|m| m.0 == fmi3Warning).map(|m| m.2).collect();
    assert!(warnings.iter().any(|w| w.contains("eventModeUsed")), "{warnings:?}");
    assert!(warnings.iter().any(|w| w.contains("requiredIntermediateVariables")));
    // SAFETY: freed once.
    unsafe { fmi3FreeInstance(inst) };
}

// --- signatures: each exported function coerces to the fmi-sys typedef --------------------

const _: sys::fmi3GetVersionTYPE = Some(fmi3GetVersion);
const _: sys::fmi3SetDebugLoggingTYPE = Some(fmi3SetDebugLogging);
const _: sys::fmi3InstantiateModelExchangeTYPE = Some(fmi3InstantiateModelExchange);
const _: sys::fmi3InstantiateCoSimulationTYPE = Some(fmi3InstantiateCoSimulation);
const _: sys::fmi3InstantiateScheduledExecutionTYPE = Some(fmi3InstantiateScheduledExecution);
const _: sys::fmi3FreeInstanceTYPE = Some(fmi3FreeInstance);
const _: sys::fmi3EnterInitializationModeTYPE = Some(fmi3EnterInitializationMode);
const _: sys::fmi3ExitInitializationModeTYPE = Some(fmi3ExitInitializationMode);
const _: sys::fmi3EnterEventModeTYPE = Some(fmi3EnterEventMode);
const _: sys::fmi3TerminateTYPE = Some(fmi3Terminate);
const _: sys::fmi3ResetTYPE = Some(fmi3Reset);
const _: sys::fmi3GetFloat32TYPE = Some(fmi3GetFloat32);
const _: sys::fmi3GetFloat64TYPE = Some(fmi3GetFloat64);
const _: sys::fmi3GetInt8TYPE = Some(fmi3GetInt8);
const _: sys::fmi3GetUInt8TYPE = Some(fmi3GetUInt8);
const _: sys::fmi3GetInt16TYPE = Some(fmi3GetInt16);
const _: sys::fmi3GetUInt16TYPE = Some(fmi3GetUInt16);
const _: sys::fmi3GetInt32TYPE = Some(fmi3GetInt32);
const _: sys::fmi3GetUInt32TYPE = Some(fmi3GetUInt32);
const _: sys::fmi3GetInt64TYPE = Some(fmi3GetInt64);
const _: sys::fmi3GetUInt64TYPE = Some(fmi3GetUInt64);
const _: sys::fmi3GetBooleanTYPE = Some(fmi3GetBoolean);
const _: sys::fmi3GetStringTYPE = Some(fmi3GetString);
const _: sys::fmi3GetBinaryTYPE = Some(fmi3GetBinary);
const _: sys::fmi3GetClockTYPE = Some(fmi3GetClock);
const _: sys::fmi3SetFloat32TYPE = Some(fmi3SetFloat32);
const _: sys::fmi3SetFloat64TYPE = Some(fmi3SetFloat64);
const _: sys::fmi3SetInt8TYPE = Some(fmi3SetInt8);
const _: sys::fmi3SetUInt8TYPE = Some(fmi3SetUInt8);
const _: sys::fmi3SetInt16TYPE = Some(fmi3SetInt16);
const _: sys::fmi3SetUInt16TYPE = Some(fmi3SetUInt16);
const _: sys::fmi3SetInt32TYPE = Some(fmi3SetInt32);
const _: sys::fmi3SetUInt32TYPE = Some(fmi3SetUInt32);
const _: sys::fmi3SetInt64TYPE = Some(fmi3SetInt64);
const _: sys::fmi3SetUInt64TYPE = Some(fmi3SetUInt64);
const _: sys::fmi3SetBooleanTYPE = Some(fmi3SetBoolean);
const _: sys::fmi3SetStringTYPE = Some(fmi3SetString);
const _: sys::fmi3SetBinaryTYPE = Some(fmi3SetBinary);
const _: sys::fmi3SetClockTYPE = Some(fmi3SetClock);
const _: sys::fmi3GetNumberOfVariableDependenciesTYPE = Some(fmi3GetNumberOfVariableDependencies);
const _: sys::fmi3GetVariableDependenciesTYPE = Some(fmi3GetVariableDependencies);
const _: sys::fmi3GetFMUStateTYPE = Some(fmi3GetFMUState);
const _: sys::fmi3SetFMUStateTYPE = Some(fmi3SetFMUState);
const _: sys::fmi3FreeFMUStateTYPE = Some(fmi3FreeFMUState);
const _: sys::fmi3SerializedFMUStateSizeTYPE = Some(fmi3SerializedFMUStateSize);
const _: sys::fmi3SerializeFMUStateTYPE = Some(fmi3SerializeFMUState);
const _: sys::fmi3DeserializeFMUStateTYPE = Some(fmi3DeserializeFMUState);
const _: sys::fmi3GetDirectionalDerivativeTYPE = Some(fmi3GetDirectionalDerivative);
const _: sys::fmi3GetAdjointDerivativeTYPE = Some(fmi3GetAdjointDerivative);
const _: sys::fmi3EnterConfigurationModeTYPE = Some(fmi3EnterConfigurationMode);
const _: sys::fmi3ExitConfigurationModeTYPE = Some(fmi3ExitConfigurationMode);
const _: sys::fmi3GetIntervalDecimalTYPE = Some(fmi3GetIntervalDecimal);
const _: sys::fmi3GetIntervalFractionTYPE = Some(fmi3GetIntervalFraction);
const _: sys::fmi3GetShiftDecimalTYPE = Some(fmi3GetShiftDecimal);
const _: sys::fmi3GetShiftFractionTYPE = Some(fmi3GetShiftFraction);
const _: sys::fmi3SetIntervalDecimalTYPE = Some(fmi3SetIntervalDecimal);
const _: sys::fmi3SetIntervalFractionTYPE = Some(fmi3SetIntervalFraction);
const _: sys::fmi3SetShiftDecimalTYPE = Some(fmi3SetShiftDecimal);
const _: sys::fmi3SetShiftFractionTYPE = Some(fmi3SetShiftFraction);
const _: sys::fmi3EvaluateDiscreteStatesTYPE = Some(fmi3EvaluateDiscreteStates);
const _: sys::fmi3UpdateDiscreteStatesTYPE = Some(fmi3UpdateDiscreteStates);
const _: sys::fmi3EnterContinuousTimeModeTYPE = Some(fmi3EnterContinuousTimeMode);
const _: sys::fmi3CompletedIntegratorStepTYPE = Some(fmi3CompletedIntegratorStep);
const _: sys::fmi3SetTimeTYPE = Some(fmi3SetTime);
const _: sys::fmi3SetContinuousStatesTYPE = Some(fmi3SetContinuousStates);
const _: sys::fmi3GetContinuousStateDerivativesTYPE = Some(fmi3GetContinuousStateDerivatives);
const _: sys::fmi3GetEventIndicatorsTYPE = Some(fmi3GetEventIndicators);
const _: sys::fmi3GetContinuousStatesTYPE = Some(fmi3GetContinuousStates);
const _: sys::fmi3GetNominalsOfContinuousStatesTYPE = Some(fmi3GetNominalsOfContinuousStates);
const _: sys::fmi3GetNumberOfEventIndicatorsTYPE = Some(fmi3GetNumberOfEventIndicators);
const _: sys::fmi3GetNumberOfContinuousStatesTYPE = Some(fmi3GetNumberOfContinuousStates);
const _: sys::fmi3EnterStepModeTYPE = Some(fmi3EnterStepMode);
const _: sys::fmi3GetOutputDerivativesTYPE = Some(fmi3GetOutputDerivatives);
const _: sys::fmi3DoStepTYPE = Some(fmi3DoStep);
const _: sys::fmi3ActivateModelPartitionTYPE = Some(fmi3ActivateModelPartition);

// The enumerations and the status codes are the header's.
const _: fn(fmi3Status) -> sys::fmi3Status = |x| x;
const _: () =
    assert!(fmi3OK == sys::fmi3Status_fmi3OK && fmi3Warning == sys::fmi3Status_fmi3Warning);
const _: () = assert!(fmi3Discard == sys::fmi3Status_fmi3Discard);
const _: () =
    assert!(fmi3Error == sys::fmi3Status_fmi3Error && fmi3Fatal == sys::fmi3Status_fmi3Fatal);

#[test]
fn the_version_is_3_0() {
    // SAFETY: a static string.
    assert_eq!(unsafe { std::ffi::CStr::from_ptr(fmi3GetVersion()) }, c"3.0");
}
