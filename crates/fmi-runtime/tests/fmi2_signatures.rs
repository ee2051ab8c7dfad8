//! The exported functions have exactly the C signatures of the FMI 2.0 headers: each one
//! coerces, at compile time, to the function-pointer typedef that bindgen generated from
//! `fmi2FunctionTypes.h` (crate `fmi-sys`). fmi2Instantiate takes our own
//! `fmi2CallbackFunctions`, whose layout and field types are checked against fmi-sys's.
#![cfg(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")))]

#[path = "support_fmi2/mod.rs"]
mod support;

use std::mem::{align_of, offset_of, size_of};
use std::ptr::null_mut;

use fmi_runtime::fmi2::ffi;
use fmi_sys::fmi2 as sys;

fmi_runtime::export_fmi2!(support::oscillator::Oscillator);

const _: sys::fmi2GetTypesPlatformTYPE = Some(fmi2GetTypesPlatform);
const _: sys::fmi2GetVersionTYPE = Some(fmi2GetVersion);
const _: sys::fmi2SetDebugLoggingTYPE = Some(fmi2SetDebugLogging);
const _: sys::fmi2FreeInstanceTYPE = Some(fmi2FreeInstance);
const _: sys::fmi2SetupExperimentTYPE = Some(fmi2SetupExperiment);
const _: sys::fmi2EnterInitializationModeTYPE = Some(fmi2EnterInitializationMode);
const _: sys::fmi2ExitInitializationModeTYPE = Some(fmi2ExitInitializationMode);
const _: sys::fmi2TerminateTYPE = Some(fmi2Terminate);
const _: sys::fmi2ResetTYPE = Some(fmi2Reset);
const _: sys::fmi2GetRealTYPE = Some(fmi2GetReal);
const _: sys::fmi2GetIntegerTYPE = Some(fmi2GetInteger);
const _: sys::fmi2GetBooleanTYPE = Some(fmi2GetBoolean);
const _: sys::fmi2GetStringTYPE = Some(fmi2GetString);
const _: sys::fmi2SetRealTYPE = Some(fmi2SetReal);
const _: sys::fmi2SetIntegerTYPE = Some(fmi2SetInteger);
const _: sys::fmi2SetBooleanTYPE = Some(fmi2SetBoolean);
const _: sys::fmi2SetStringTYPE = Some(fmi2SetString);
const _: sys::fmi2GetFMUstateTYPE = Some(fmi2GetFMUstate);
const _: sys::fmi2SetFMUstateTYPE = Some(fmi2SetFMUstate);
const _: sys::fmi2FreeFMUstateTYPE = Some(fmi2FreeFMUstate);
const _: sys::fmi2SerializedFMUstateSizeTYPE = Some(fmi2SerializedFMUstateSize);
const _: sys::fmi2SerializeFMUstateTYPE = Some(fmi2SerializeFMUstate);
const _: sys::fmi2DeSerializeFMUstateTYPE = Some(fmi2DeSerializeFMUstate);
const _: sys::fmi2GetDirectionalDerivativeTYPE = Some(fmi2GetDirectionalDerivative);
const _: sys::fmi2EnterEventModeTYPE = Some(fmi2EnterEventMode);
const _: sys::fmi2EnterContinuousTimeModeTYPE = Some(fmi2EnterContinuousTimeMode);
const _: sys::fmi2CompletedIntegratorStepTYPE = Some(fmi2CompletedIntegratorStep);
const _: sys::fmi2SetTimeTYPE = Some(fmi2SetTime);
const _: sys::fmi2SetContinuousStatesTYPE = Some(fmi2SetContinuousStates);
const _: sys::fmi2GetDerivativesTYPE = Some(fmi2GetDerivatives);
const _: sys::fmi2GetEventIndicatorsTYPE = Some(fmi2GetEventIndicators);
const _: sys::fmi2GetContinuousStatesTYPE = Some(fmi2GetContinuousStates);
const _: sys::fmi2GetNominalsOfContinuousStatesTYPE = Some(fmi2GetNominalsOfContinuousStates);
// fmi2NewDiscreteStatesTYPE with our fmi2EventInfo in place of fmi-sys's (checked below).
const _: Option<
    unsafe extern "C" fn(sys::fmi2Component, *mut ffi::fmi2EventInfo) -> sys::fmi2Status,
> = Some(fmi2NewDiscreteStates);
// The event info struct: same size, alignment and field offsets.
const _: () = {
    assert!(size_of::<ffi::fmi2EventInfo>() == size_of::<sys::fmi2EventInfo>());
    assert!(align_of::<ffi::fmi2EventInfo>() == align_of::<sys::fmi2EventInfo>());
    assert!(
        offset_of!(ffi::fmi2EventInfo, terminateSimulation)
            == offset_of!(sys::fmi2EventInfo, terminateSimulation)
    );
    assert!(
        offset_of!(ffi::fmi2EventInfo, nextEventTimeDefined)
            == offset_of!(sys::fmi2EventInfo, nextEventTimeDefined)
    );
    assert!(
        offset_of!(ffi::fmi2EventInfo, nextEventTime)
            == offset_of!(sys::fmi2EventInfo, nextEventTime)
    );
};
const _: sys::fmi2SetRealInputDerivativesTYPE = Some(fmi2SetRealInputDerivatives);
const _: sys::fmi2GetRealOutputDerivativesTYPE = Some(fmi2GetRealOutputDerivatives);
const _: sys::fmi2DoStepTYPE = Some(fmi2DoStep);
const _: sys::fmi2CancelStepTYPE = Some(fmi2CancelStep);
const _: sys::fmi2GetStatusTYPE = Some(fmi2GetStatus);
const _: sys::fmi2GetRealStatusTYPE = Some(fmi2GetRealStatus);
const _: sys::fmi2GetIntegerStatusTYPE = Some(fmi2GetIntegerStatus);
const _: sys::fmi2GetBooleanStatusTYPE = Some(fmi2GetBooleanStatus);
const _: sys::fmi2GetStringStatusTYPE = Some(fmi2GetStringStatus);

// fmi2InstantiateTYPE with our callbacks struct in place of fmi-sys's (checked below).
const _: Option<OurInstantiateFn> = Some(fmi2Instantiate);

// The scalar types are the same Rust types.
const _: fn(ffi::fmi2Status) -> sys::fmi2Status = |x| x;
const _: fn(ffi::fmi2Type) -> sys::fmi2Type = |x| x;
const _: fn(ffi::fmi2StatusKind) -> sys::fmi2StatusKind = |x| x;
// The callbacks struct: same size, alignment, field offsets and field types.
const _: () =
    assert!(size_of::<ffi::fmi2CallbackFunctions>() == size_of::<sys::fmi2CallbackFunctions>());
const _: () =
    assert!(align_of::<ffi::fmi2CallbackFunctions>() == align_of::<sys::fmi2CallbackFunctions>());
const _: () = assert!(
    offset_of!(ffi::fmi2CallbackFunctions, logger)
        == offset_of!(sys::fmi2CallbackFunctions, logger)
);
const _: () = assert!(
    offset_of!(ffi::fmi2CallbackFunctions, allocateMemory)
        == offset_of!(sys::fmi2CallbackFunctions, allocateMemory)
);
const _: () = assert!(
    offset_of!(ffi::fmi2CallbackFunctions, freeMemory)
        == offset_of!(sys::fmi2CallbackFunctions, freeMemory)
);
const _: () = assert!(
    offset_of!(ffi::fmi2CallbackFunctions, stepFinished)
        == offset_of!(sys::fmi2CallbackFunctions, stepFinished)
);
const _: () = assert!(
    offset_of!(ffi::fmi2CallbackFunctions, componentEnvironment)
        == offset_of!(sys::fmi2CallbackFunctions, componentEnvironment)
);
const _: fn(ffi::fmi2CallbackLogger) -> sys::fmi2CallbackLogger = |x| x;
const _: fn(ffi::fmi2CallbackAllocateMemory) -> sys::fmi2CallbackAllocateMemory = |x| x;
const _: fn(ffi::fmi2CallbackFreeMemory) -> sys::fmi2CallbackFreeMemory = |x| x;
const _: fn(ffi::fmi2StepFinished) -> sys::fmi2StepFinished = |x| x;
const _: fn(ffi::fmi2ComponentEnvironment) -> sys::fmi2ComponentEnvironment = |x| x;

#[test]
fn a_master_built_on_fmi_sys_types_can_run_the_fmu() {
    let env = support::Env::default();
    // The master's struct is fmi-sys's; the layouts are equal (checked above).
    let ours = support::callbacks(&env);
    let theirs = sys::fmi2CallbackFunctions {
        logger: ours.logger,
        allocateMemory: None,
        freeMemory: None,
        stepFinished: None,
        componentEnvironment: ours.componentEnvironment,
    };
    // The function table such a master fills (from dlsym, here from the symbols directly).
    let table = Table {
        instantiate: Some(
            // SAFETY: the two callbacks structs have the same layout and field types (checked
            // at compile time above), so the pointer argument means the same to both.
            unsafe { std::mem::transmute::<OurInstantiateFn, SysInstantiateFn>(fmi2Instantiate) },
        ),
        do_step: Some(fmi2DoStep),
        get_real: Some(fmi2GetReal),
    };
    let guid = support::guid();
    // SAFETY: valid arguments as a master passes them; the instance is freed at the end.
    unsafe {
        let c = table.instantiate.unwrap()(
            c"sys".as_ptr(),
            sys::fmi2Type_fmi2CoSimulation,
            guid.as_ptr(),
            null_mut(),
            &theirs,
            0,
            0,
        );
        assert!(!c.is_null(), "{:?}", env.records.borrow());
        assert_eq!(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), sys::fmi2Status_fmi2OK);
        assert_eq!(fmi2EnterInitializationMode(c), sys::fmi2Status_fmi2OK);
        assert_eq!(fmi2ExitInitializationMode(c), sys::fmi2Status_fmi2OK);
        assert_eq!(table.do_step.unwrap()(c, 0.0, 0.1, 0), sys::fmi2Status_fmi2OK);
        let vr = [support::oscillator::S];
        let mut x = [f64::NAN];
        assert_eq!(
            table.get_real.unwrap()(c, vr.as_ptr(), 1, x.as_mut_ptr()),
            sys::fmi2Status_fmi2OK
        );
        // The mass started at x0 = 1 at rest and the spring pulls it back.
        assert!(x[0] < 1.0 && x[0] > 0.0, "{x:?}");
        // An illegal call is reported through the fmi-sys-typed logger pointer, too.
        assert_eq!(fmi2EnterInitializationMode(c), sys::fmi2Status_fmi2Error);
        let last = env.records.borrow().last().cloned().unwrap();
        assert_eq!(last.message, "fmi2EnterInitializationMode called in state StepComplete");
        assert_eq!(last.instance, "sys");
        fmi2FreeInstance(c);
    }
}

struct Table {
    instantiate: sys::fmi2InstantiateTYPE,
    do_step: sys::fmi2DoStepTYPE,
    get_real: sys::fmi2GetRealTYPE,
}

type OurInstantiateFn = unsafe extern "C" fn(
    sys::fmi2String,
    sys::fmi2Type,
    sys::fmi2String,
    sys::fmi2String,
    *const ffi::fmi2CallbackFunctions,
    sys::fmi2Boolean,
    sys::fmi2Boolean,
) -> sys::fmi2Component;

type SysInstantiateFn = unsafe extern "C" fn(
    sys::fmi2String,
    sys::fmi2Type,
    sys::fmi2String,
    sys::fmi2String,
    *const sys::fmi2CallbackFunctions,
    sys::fmi2Boolean,
    sys::fmi2Boolean,
) -> sys::fmi2Component;

#[test]
fn export_fmi2_defines_exactly_the_functions_of_names_in_their_order() {
    // The list is emitted by the expansion that defines the functions (`fmi_runtime::export`).
    assert_eq!(FMI2_EXPORTED_FUNCTIONS, fmi_runtime::names::FMI2_FUNCTIONS);
}
