//! Model Exchange through the C ABI of both versions, over the real plant: what an
//! importer's solver sees is the model's own ODE (derivatives bit for bit those of
//! `fmu_plant::ode`, the event indicator its LDLᵀ pivot), its exact Jacobians (directional
//! derivatives equal to `PlantOde::jacobian`, the FMI 3.0 adjoint their transpose, both
//! against central differences of the derivatives through the same API), and a hostile
//! importer is refused without harm: vectors of the wrong length, NULL vectors, non-finite
//! states and times, time going back, functions of the other interface type, FMU states of
//! the other interface type. Leaving the valid model ends the run cleanly. (Random hostile
//! call sequences run against the packaged binary: crates/fmu-tests/tests/model_exchange.rs.)
//!
//! Each property is written once over [`Me`], the two versions' Model Exchange calls.
#![cfg(all(target_os = "linux", any(target_arch = "x86_64", target_arch = "aarch64")))]

#[path = "support_fmi3/mod.rs"]
mod support;

use std::ffi::{CString, c_void};
use std::ptr::{null, null_mut};

use fmi_runtime::Model;
use fmi_runtime::fmi2::ffi::*;
use fmi_runtime::fmi3::ffi::*;
use fmu_plant::ode::PlantOde;
use fmu_plant::{INTERFACE, PlantModel, State};
use support::*;

delegate_model!(Plant, fmu_plant::PlantModel);
fmi_runtime::export_fmi!(Plant);

const NX: usize = 8;
const OK: u32 = 0;
const WARNING: u32 = 1;
const DISCARD: u32 = 2;
const ERROR: u32 = 3;

/// The Model Exchange calls of one version on one instance, as status codes (0 OK,
/// 1 Warning, 2 Discard, 3 Error in both versions).
trait Me: Sized {
    /// A Model Exchange instance of robot `robot`, initialized (start time 0), in
    /// continuous-time mode after the first event update.
    fn running(robot: i32) -> Self;
    /// A Co-Simulation instance, initialized.
    fn co_simulation() -> Self;
    fn set_tau(&self, tau: [f64; 4]) -> u32;
    fn set_states(&self, x: *const f64, n: usize) -> u32;
    fn derivatives(&self, out: *mut f64, n: usize) -> u32;
    fn indicators(&self, out: *mut f64, n: usize) -> u32;
    fn states(&self, out: *mut f64, n: usize) -> u32;
    fn nominals(&self, out: *mut f64, n: usize) -> u32;
    fn set_time(&self, t: f64) -> u32;
    fn enter_event_mode(&self) -> u32;
    fn enter_continuous_time_mode(&self) -> u32;
    /// The event update: (status, terminateSimulation).
    fn event_update(&self) -> (u32, bool);
    /// fmi*CompletedIntegratorStep: (status, terminateSimulation).
    fn completed(&self) -> (u32, bool);
    /// ∂(qdd, qd)/∂(x, τ)·seed through the directional derivative: knowns q, qd, tau
    /// (seed of 12), unknowns qd, qdd (8 values, in that order: the derivative vector).
    fn directional(&self, seed: &[f64; 12], out: &mut [f64; NX]) -> u32;
    /// Serialized FMU state of the instance.
    fn serialize(&self) -> Vec<u8>;
    /// Deserialize-and-set into the instance: the status of the two calls.
    fn restore(&self, bytes: &[u8]) -> u32;
    /// The messages logged with an Error or Discard status so far.
    fn refusals(&self) -> String;
}

// --- FMI 2.0 ----------------------------------------------------------------------------

#[derive(Default)]
struct Log2(std::sync::Mutex<Vec<(u32, String)>>);

unsafe extern "C" fn log2(
    env: fmi2ComponentEnvironment,
    _instance: fmi2String,
    status: fmi2Status,
    _category: fmi2String,
    _format: fmi2String,
    message: fmi2String,
) {
    // SAFETY: `env` is the test's `Log2`, which outlives the instance; the FMU passes "%s"
    // and one NUL-terminated string.
    let (log, text) = unsafe {
        (&*env.cast::<Log2>(), std::ffi::CStr::from_ptr(message).to_string_lossy().into_owned())
    };
    log.0.lock().unwrap().push((status, text));
}

struct V2 {
    c: fmi2Component,
    log: Box<Log2>,
}

impl Drop for V2 {
    fn drop(&mut self) {
        // SAFETY: our live instance, freed once.
        unsafe { fmi2FreeInstance(self.c) }
    }
}

type Variadic2 = unsafe extern "C" fn(
    fmi2ComponentEnvironment,
    fmi2String,
    fmi2Status,
    fmi2String,
    fmi2String,
    ...
);

impl V2 {
    fn new(fmu_type: fmi2Type) -> V2 {
        let log = Box::<Log2>::default();
        // SAFETY: a function pointer of the same size; the FMU calls the logger with "%s" and
        // one string argument, which `log2` reads as its fixed sixth argument.
        let logger = Some(unsafe {
            std::mem::transmute::<
                unsafe extern "C" fn(
                    fmi2ComponentEnvironment,
                    fmi2String,
                    fmi2Status,
                    fmi2String,
                    fmi2String,
                    fmi2String,
                ),
                Variadic2,
            >(log2)
        });
        let callbacks = fmi2CallbackFunctions {
            logger,
            allocateMemory: None,
            freeMemory: None,
            stepFinished: None,
            componentEnvironment: std::ptr::from_ref::<Log2>(&log).cast_mut().cast::<c_void>(),
        };
        let (name, guid) = (c("plant"), CString::new(fmi_runtime::guid_of::<Plant>()).unwrap());
        // SAFETY: valid strings and callbacks (copied by the FMU).
        let c = unsafe {
            fmi2Instantiate(name.as_ptr(), fmu_type, guid.as_ptr(), null(), &callbacks, 0, 0)
        };
        assert!(!c.is_null(), "{:?}", log.0.lock().unwrap());
        V2 { c, log }
    }

    fn initialize(&self, robot: i32) {
        // SAFETY: our live instance; one value reference and one value.
        unsafe {
            let vr = [INTERFACE.vr("robot")];
            assert_eq!(fmi2SetInteger(self.c, vr.as_ptr(), 1, [robot].as_ptr()), fmi2OK);
            assert_eq!(fmi2SetupExperiment(self.c, 0, 0.0, 0.0, 0, 0.0), fmi2OK);
            assert_eq!(fmi2EnterInitializationMode(self.c), fmi2OK);
            assert_eq!(fmi2ExitInitializationMode(self.c), fmi2OK, "{}", self.refusals());
        }
    }
}

impl Me for V2 {
    fn running(robot: i32) -> V2 {
        let i = V2::new(fmi2ModelExchange);
        i.initialize(robot);
        assert_eq!(i.event_update(), (OK, false));
        assert_eq!(i.enter_continuous_time_mode(), OK);
        i
    }
    fn co_simulation() -> V2 {
        let i = V2::new(fmi2CoSimulation);
        i.initialize(1);
        i
    }
    fn set_tau(&self, tau: [f64; 4]) -> u32 {
        let vr: Vec<u32> = (0..4).map(|k| INTERFACE.vr("tau") + k).collect();
        // SAFETY: four value references and four values.
        unsafe { fmi2SetReal(self.c, vr.as_ptr(), 4, tau.as_ptr()) }
    }
    fn set_states(&self, x: *const f64, n: usize) -> u32 {
        // SAFETY: the tests pass `n` readable values or NULL.
        unsafe { fmi2SetContinuousStates(self.c, x, n) }
    }
    fn derivatives(&self, out: *mut f64, n: usize) -> u32 {
        // SAFETY: the tests pass room for `n` values or NULL.
        unsafe { fmi2GetDerivatives(self.c, out, n) }
    }
    fn indicators(&self, out: *mut f64, n: usize) -> u32 {
        // SAFETY: as above.
        unsafe { fmi2GetEventIndicators(self.c, out, n) }
    }
    fn states(&self, out: *mut f64, n: usize) -> u32 {
        // SAFETY: as above.
        unsafe { fmi2GetContinuousStates(self.c, out, n) }
    }
    fn nominals(&self, out: *mut f64, n: usize) -> u32 {
        // SAFETY: as above.
        unsafe { fmi2GetNominalsOfContinuousStates(self.c, out, n) }
    }
    fn set_time(&self, t: f64) -> u32 {
        // SAFETY: our live instance.
        unsafe { fmi2SetTime(self.c, t) }
    }
    fn enter_event_mode(&self) -> u32 {
        // SAFETY: our live instance.
        unsafe { fmi2EnterEventMode(self.c) }
    }
    fn enter_continuous_time_mode(&self) -> u32 {
        // SAFETY: our live instance.
        unsafe { fmi2EnterContinuousTimeMode(self.c) }
    }
    fn event_update(&self) -> (u32, bool) {
        let mut info = fmi2EventInfo::default();
        // SAFETY: a writable event info.
        let s = unsafe { fmi2NewDiscreteStates(self.c, &mut info) };
        (s, info.terminateSimulation == fmi2True)
    }
    fn completed(&self) -> (u32, bool) {
        let (mut enter, mut terminate) = (7, 7);
        // SAFETY: two writable flags.
        let s =
            unsafe { fmi2CompletedIntegratorStep(self.c, fmi2True, &mut enter, &mut terminate) };
        if s <= WARNING {
            assert_eq!(enter, fmi2False, "no event is asked for");
        }
        (s, terminate == fmi2True)
    }
    fn directional(&self, seed: &[f64; 12], out: &mut [f64; NX]) -> u32 {
        let element = |name: &str, k: u32| INTERFACE.vr(name) + k;
        let knowns: Vec<u32> =
            ["q", "qd", "tau"].iter().flat_map(|n| (0..4).map(move |k| element(n, k))).collect();
        let unknowns: Vec<u32> =
            ["qd", "qdd"].iter().flat_map(|n| (0..4).map(move |k| element(n, k))).collect();
        // SAFETY: 8 unknowns with room for 8 values, 12 knowns with 12 seeds.
        unsafe {
            fmi2GetDirectionalDerivative(
                self.c,
                unknowns.as_ptr(),
                8,
                knowns.as_ptr(),
                12,
                seed.as_ptr(),
                out.as_mut_ptr(),
            )
        }
    }
    fn serialize(&self) -> Vec<u8> {
        let mut state: fmi2FMUstate = null_mut();
        let mut size = 0;
        // SAFETY: our live instance, writable out-arguments, a buffer of the size asked.
        unsafe {
            assert_eq!(fmi2GetFMUstate(self.c, &mut state), fmi2OK);
            assert_eq!(fmi2SerializedFMUstateSize(self.c, state, &mut size), fmi2OK);
            let mut bytes = vec![0u8; size];
            assert_eq!(
                fmi2SerializeFMUstate(self.c, state, bytes.as_mut_ptr().cast(), size),
                fmi2OK
            );
            assert_eq!(fmi2FreeFMUstate(self.c, &mut state), fmi2OK);
            bytes
        }
    }
    fn restore(&self, bytes: &[u8]) -> u32 {
        let mut state: fmi2FMUstate = null_mut();
        // SAFETY: `bytes.len()` readable bytes, a writable state slot.
        unsafe {
            let s = fmi2DeSerializeFMUstate(self.c, bytes.as_ptr().cast(), bytes.len(), &mut state);
            if s != fmi2OK {
                return s;
            }
            let s = fmi2SetFMUstate(self.c, state);
            fmi2FreeFMUstate(self.c, &mut state);
            s
        }
    }
    fn refusals(&self) -> String {
        let log = self.log.0.lock().unwrap();
        log.iter()
            .filter(|(s, _)| *s >= DISCARD)
            .map(|(_, m)| m.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    }
}

// --- FMI 3.0 ----------------------------------------------------------------------------

struct V3 {
    c: fmi3Instance,
    log: Box<Messages>,
}

impl Drop for V3 {
    fn drop(&mut self) {
        // SAFETY: our live instance, freed once.
        unsafe { fmi3FreeInstance(self.c) }
    }
}

impl V3 {
    /// With loggingOn (FMI 3.0 delivers nothing but errors without it).
    fn new(me: bool) -> V3 {
        let log = Box::new(Messages::default());
        let (name, token) = (c("plant"), c(&fmi_runtime::instantiation_token_of::<Plant>()));
        // SAFETY: valid strings, a logger whose environment outlives the instance.
        let c = unsafe {
            if me {
                fmi3InstantiateModelExchange(
                    ptr(&name),
                    ptr(&token),
                    null(),
                    0,
                    1,
                    env(&log),
                    Some(record),
                )
            } else {
                fmi3InstantiateCoSimulation(
                    ptr(&name),
                    ptr(&token),
                    null(),
                    0,
                    1,
                    0,
                    0,
                    null(),
                    0,
                    env(&log),
                    Some(record),
                    None,
                )
            }
        };
        assert!(!c.is_null(), "{:?}", take(&log));
        V3 { c, log }
    }

    fn initialize(&self, robot: i32) {
        // SAFETY: our live instance; one value reference and one value.
        unsafe {
            let vr = [INTERFACE.vr3("robot")];
            assert_eq!(fmi3SetInt32(self.c, vr.as_ptr(), 1, [robot].as_ptr(), 1), fmi3OK);
            assert_eq!(fmi3EnterInitializationMode(self.c, 0, 0.0, 0.0, 0, 0.0), fmi3OK);
            assert_eq!(fmi3ExitInitializationMode(self.c), fmi3OK, "{}", self.refusals());
        }
    }
}

impl Me for V3 {
    fn running(robot: i32) -> V3 {
        let i = V3::new(true);
        i.initialize(robot);
        assert_eq!(i.event_update(), (OK, false));
        assert_eq!(i.enter_continuous_time_mode(), OK);
        i
    }
    fn co_simulation() -> V3 {
        let i = V3::new(false);
        i.initialize(1);
        i
    }
    fn set_tau(&self, tau: [f64; 4]) -> u32 {
        // SAFETY: one value reference, four values.
        unsafe { fmi3SetFloat64(self.c, [INTERFACE.vr3("tau")].as_ptr(), 1, tau.as_ptr(), 4) }
    }
    fn set_states(&self, x: *const f64, n: usize) -> u32 {
        // SAFETY: the tests pass `n` readable values or NULL.
        unsafe { fmi3SetContinuousStates(self.c, x, n) }
    }
    fn derivatives(&self, out: *mut f64, n: usize) -> u32 {
        // SAFETY: the tests pass room for `n` values or NULL.
        unsafe { fmi3GetContinuousStateDerivatives(self.c, out, n) }
    }
    fn indicators(&self, out: *mut f64, n: usize) -> u32 {
        // SAFETY: as above.
        unsafe { fmi3GetEventIndicators(self.c, out, n) }
    }
    fn states(&self, out: *mut f64, n: usize) -> u32 {
        // SAFETY: as above.
        unsafe { fmi3GetContinuousStates(self.c, out, n) }
    }
    fn nominals(&self, out: *mut f64, n: usize) -> u32 {
        // SAFETY: as above.
        unsafe { fmi3GetNominalsOfContinuousStates(self.c, out, n) }
    }
    fn set_time(&self, t: f64) -> u32 {
        // SAFETY: our live instance.
        unsafe { fmi3SetTime(self.c, t) }
    }
    fn enter_event_mode(&self) -> u32 {
        // SAFETY: our live instance.
        unsafe { fmi3EnterEventMode(self.c) }
    }
    fn enter_continuous_time_mode(&self) -> u32 {
        // SAFETY: our live instance.
        unsafe { fmi3EnterContinuousTimeMode(self.c) }
    }
    fn event_update(&self) -> (u32, bool) {
        let mut flags = [true; 5];
        let mut next = f64::NAN;
        let [a, b, c, d, e] = &mut flags;
        // SAFETY: writable out-arguments.
        let s = unsafe { fmi3UpdateDiscreteStates(self.c, a, b, c, d, e, &mut next) };
        if s <= WARNING {
            assert!(!flags[0] && !flags[2] && !flags[3] && !flags[4], "{flags:?}");
        }
        (s, flags[1])
    }
    fn completed(&self) -> (u32, bool) {
        let (mut enter, mut terminate) = (true, true);
        // SAFETY: two writable flags.
        let s = unsafe { fmi3CompletedIntegratorStep(self.c, 1, &mut enter, &mut terminate) };
        if s <= WARNING {
            assert!(!enter, "no event is asked for");
        }
        (s, terminate)
    }
    fn directional(&self, seed: &[f64; 12], out: &mut [f64; NX]) -> u32 {
        let knowns = ["q", "qd", "tau"].map(|n| INTERFACE.vr3(n));
        let unknowns = ["qd", "qdd"].map(|n| INTERFACE.vr3(n));
        // SAFETY: 2 unknowns of 4 elements with room for 8 values, 3 knowns of 4 elements
        // with 12 seeds.
        unsafe {
            fmi3GetDirectionalDerivative(
                self.c,
                unknowns.as_ptr(),
                2,
                knowns.as_ptr(),
                3,
                seed.as_ptr(),
                12,
                out.as_mut_ptr(),
                8,
            )
        }
    }
    fn serialize(&self) -> Vec<u8> {
        let mut state: fmi3FMUState = null_mut();
        let mut size = 0;
        // SAFETY: our live instance, writable out-arguments, a buffer of the size asked.
        unsafe {
            assert_eq!(fmi3GetFMUState(self.c, &mut state), fmi3OK);
            assert_eq!(fmi3SerializedFMUStateSize(self.c, state, &mut size), fmi3OK);
            let mut bytes = vec![0u8; size];
            assert_eq!(fmi3SerializeFMUState(self.c, state, bytes.as_mut_ptr(), size), fmi3OK);
            assert_eq!(fmi3FreeFMUState(self.c, &mut state), fmi3OK);
            bytes
        }
    }
    fn restore(&self, bytes: &[u8]) -> u32 {
        let mut state: fmi3FMUState = null_mut();
        // SAFETY: `bytes.len()` readable bytes, a writable state slot.
        unsafe {
            let s = fmi3DeserializeFMUState(self.c, bytes.as_ptr(), bytes.len(), &mut state);
            if s != fmi3OK {
                return s;
            }
            let s = fmi3SetFMUState(self.c, state);
            fmi3FreeFMUState(self.c, &mut state);
            s
        }
    }
    fn refusals(&self) -> String {
        let log = self.log.lock().unwrap();
        log.iter().filter(|m| m.0 >= DISCARD).map(|m| m.2.as_str()).collect::<Vec<_>>().join("\n")
    }
}

// --- the properties, once for both versions --------------------------------------------

/// A small deterministic generator of test points.
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// A state near the Table 4.1 path and a torque, both random.
fn point(g: &mut Lcg) -> ([f64; NX], [f64; 4]) {
    let q0 = fmu_plant::interface::DEFAULT_Q0;
    let mut x = [0.0; NX];
    for k in 0..4 {
        x[k] = q0[k] + g.uniform(-0.2, 0.2);
        x[4 + k] = g.uniform(-0.5, 0.5);
    }
    (x, [0.0; 4].map(|_| g.uniform(-20.0, 20.0)))
}

/// The model itself, of robot `robot`, for the reference values.
fn ode(robot: i32) -> PlantOde {
    let mut plant = PlantModel::new();
    plant.set_integer(INTERFACE.vr("robot"), robot).expect("robot 1 or 2");
    PlantOde::of(&plant)
}

fn derivatives_are_the_models_bit_for_bit<I: Me>() {
    let mut g = Lcg(7);
    for robot in [1, 2] {
        let i = I::running(robot);
        let model = ode(robot);
        for _ in 0..20 {
            let (x, tau) = point(&mut g);
            assert_eq!(i.set_tau(tau), OK);
            assert_eq!(i.set_states(x.as_ptr(), NX), OK);
            let (mut dx, mut back, mut z) = ([0.0; NX], [0.0; NX], [0.0; 1]);
            assert_eq!(i.states(back.as_mut_ptr(), NX), OK);
            assert_eq!(back, x);
            let expected = model.derivatives(&State::from(x), &tau.into()).expect("valid state");
            assert_eq!(i.derivatives(dx.as_mut_ptr(), NX), OK, "{}", i.refusals());
            assert_eq!(dx, *expected.as_slice(), "robot {robot} at {x:?}");
            assert_eq!(i.indicators(z.as_mut_ptr(), 1), OK);
            assert_eq!(z[0], model.event_indicators(&State::from(x)).unwrap()[0]);
            assert!(z[0] > 0.0);
        }
        let mut nominals = [0.0; NX];
        assert_eq!(i.nominals(nominals.as_mut_ptr(), NX), OK);
        assert!(nominals.iter().all(|&n| n > 0.0));
    }
}

#[test]
fn fmi2_derivatives_are_the_models_bit_for_bit() {
    derivatives_are_the_models_bit_for_bit::<V2>();
}

#[test]
fn fmi3_derivatives_are_the_models_bit_for_bit() {
    derivatives_are_the_models_bit_for_bit::<V3>();
}

fn directional_derivatives_are_exact<I: Me>() {
    let mut g = Lcg(11);
    for robot in [1, 2] {
        let i = I::running(robot);
        let model = ode(robot);
        for _ in 0..5 {
            let (x, tau) = point(&mut g);
            assert_eq!(i.set_tau(tau), OK);
            assert_eq!(i.set_states(x.as_ptr(), NX), OK);
            let lin = model.jacobian(&State::from(x), &tau.into()).unwrap();
            for j in 0..12 {
                let mut seed = [0.0; 12];
                seed[j] = 1.0;
                let mut column = [0.0; NX];
                assert_eq!(i.directional(&seed, &mut column), OK, "{}", i.refusals());
                // The exact column, against the model's Jacobian (the same arithmetic up to
                // the order of the sums) and against central differences of the
                // derivatives through the same API.
                let h = 1e-6;
                let fd = |sign: f64| {
                    let (mut xs, mut taus) = (x, tau);
                    if j < NX {
                        xs[j] += sign * h;
                    } else {
                        taus[j - NX] += sign * h;
                    }
                    assert_eq!(i.set_tau(taus), OK);
                    assert_eq!(i.set_states(xs.as_ptr(), NX), OK);
                    let mut dx = [0.0; NX];
                    assert_eq!(i.derivatives(dx.as_mut_ptr(), NX), OK);
                    dx
                };
                let (plus, minus) = (fd(1.0), fd(-1.0));
                assert_eq!(i.set_tau(tau), OK);
                assert_eq!(i.set_states(x.as_ptr(), NX), OK);
                for r in 0..NX {
                    let exact = if j < NX { lin.a[(r, j)] } else { lin.b[(r, j - NX)] };
                    assert!((column[r] - exact).abs() <= 1e-12 * (1.0 + exact.abs()), "{r},{j}");
                    let central = (plus[r] - minus[r]) / (2.0 * h);
                    let scale = lin.a.row(r).abs().max().max(lin.b.row(r).abs().max()).max(1.0);
                    assert!(
                        (column[r] - central).abs() <= 1e-6 * scale,
                        "robot {robot}, ∂F{r}/∂{j}: {} against {central}",
                        column[r]
                    );
                }
            }
        }
    }
}

#[test]
fn fmi2_directional_derivatives_are_exact() {
    directional_derivatives_are_exact::<V2>();
}

#[test]
fn fmi3_directional_derivatives_are_exact() {
    directional_derivatives_are_exact::<V3>();
}

#[test]
fn fmi3_adjoint_derivatives_are_the_transpose_of_the_directional_ones() {
    let i = V3::running(2);
    let (x, tau) = point(&mut Lcg(5));
    assert_eq!(i.set_tau(tau), OK);
    assert_eq!(i.set_states(x.as_ptr(), NX), OK);
    let mut jacobian = [[0.0; 12]; NX];
    for j in 0..12 {
        let mut seed = [0.0; 12];
        seed[j] = 1.0;
        let mut column = [0.0; NX];
        assert_eq!(i.directional(&seed, &mut column), OK);
        for r in 0..NX {
            jacobian[r][j] = column[r];
        }
    }
    let knowns = ["q", "qd", "tau"].map(|n| INTERFACE.vr3(n));
    let unknowns = ["qd", "qdd"].map(|n| INTERFACE.vr3(n));
    for r in 0..NX {
        let mut seed = [0.0; NX];
        seed[r] = 1.0;
        let mut row = [0.0; 12];
        // SAFETY: 2 unknowns (8 seeds), 3 knowns with room for 12 values.
        let s = unsafe {
            fmi3GetAdjointDerivative(
                i.c,
                unknowns.as_ptr(),
                2,
                knowns.as_ptr(),
                3,
                seed.as_ptr(),
                8,
                row.as_mut_ptr(),
                12,
            )
        };
        assert_eq!(s, fmi3OK, "{}", i.refusals());
        for j in 0..12 {
            let d = jacobian[r][j];
            assert!((row[j] - d).abs() <= 1e-10 * (1.0 + d.abs()), "{r},{j}: {} {d}", row[j]);
        }
    }
}

fn hostile_vectors_and_times_are_refused_and_change_nothing<I: Me>() {
    let i = I::running(1);
    let (x, _) = point(&mut Lcg(3));
    assert_eq!(i.set_states(x.as_ptr(), NX), OK);
    assert_eq!(i.set_time(0.01), OK);
    let mut out = [0.0; 9];
    assert_eq!(i.set_states(x.as_ptr(), 7), ERROR);
    assert!(i.refusals().contains("is 7, but this FMU has 8"), "{}", i.refusals());
    assert_eq!(i.derivatives(out.as_mut_ptr(), 9), ERROR);
    assert_eq!(i.indicators(out.as_mut_ptr(), 0), ERROR);
    assert_eq!(i.states(null_mut(), NX), ERROR);
    assert!(i.refusals().contains("is NULL"), "{}", i.refusals());
    assert_eq!(i.set_states(null(), NX), ERROR);
    for bad in [f64::NAN, f64::INFINITY] {
        let mut y = x;
        y[5] = bad;
        assert_eq!(i.set_states(y.as_ptr(), NX), ERROR);
        assert!(i.refusals().contains("state 5 (qd[2])"), "{}", i.refusals());
        assert_eq!(i.set_time(bad), ERROR);
    }
    // Time may go back within a step the solver retries, never before the last accepted
    // point.
    assert_eq!(i.set_time(0.005), OK);
    assert_eq!(i.completed(), (OK, false));
    assert_eq!(i.set_time(0.004), ERROR);
    assert!(i.refusals().contains("may not go back"), "{}", i.refusals());
    // Nothing of it changed the instance, which goes on.
    let mut back = [0.0; NX];
    assert_eq!(i.states(back.as_mut_ptr(), NX), OK);
    assert_eq!(back, x);
    assert_eq!(i.set_time(0.006), OK);
    assert_eq!(i.derivatives(out.as_mut_ptr(), NX), OK);
    // Functions of the wrong mode are refused by the state machine.
    assert_eq!(i.event_update().0, ERROR);
    assert_eq!(i.enter_continuous_time_mode(), ERROR);
    assert_eq!(i.enter_event_mode(), OK);
    assert_eq!(i.completed().0, ERROR);
    assert_eq!(i.event_update(), (OK, false));
    assert_eq!(i.enter_continuous_time_mode(), OK);
}

#[test]
fn fmi2_hostile_vectors_and_times_are_refused_and_change_nothing() {
    hostile_vectors_and_times_are_refused_and_change_nothing::<V2>();
}

#[test]
fn fmi3_hostile_vectors_and_times_are_refused_and_change_nothing() {
    hostile_vectors_and_times_are_refused_and_change_nothing::<V3>();
}

/// A state of robot `robot` where M(q) is not positive definite (the published model is
/// not valid there), found on a grid of the arm joints.
fn invalid_state(robot: i32) -> [f64; NX] {
    let model = ode(robot);
    for a in 0..64 {
        for b in 0..64 {
            let mut x = [0.0; NX];
            x[2] = -3.2 + 0.1 * f64::from(a);
            x[3] = -3.2 + 0.1 * f64::from(b);
            if model.event_indicators(&State::from(x)).unwrap()[0] < 0.0 {
                return x;
            }
        }
    }
    panic!("robot {robot}: M(q) is positive definite on the whole grid");
}

fn leaving_the_valid_model_ends_the_run_cleanly<I: Me>() {
    let i = I::running(2);
    let bad = invalid_state(2);
    assert_eq!(i.set_states(bad.as_ptr(), NX), OK, "a finite state is taken");
    let (mut dx, mut z) = ([7.0; NX], [0.0; 1]);
    assert_eq!(i.indicators(z.as_mut_ptr(), 1), OK);
    assert!(z[0] < 0.0, "the indicator has crossed zero: {z:?}");
    // The solver may evaluate past the crossing to locate it: the derivatives go on as
    // eq. 2.2 solved where M(q) is invertible, finite.
    assert_eq!(i.derivatives(dx.as_mut_ptr(), NX), OK, "{}", i.refusals());
    assert!(dx.iter().all(|v| v.is_finite()), "no silent NaN: {dx:?}");
    let mut plant = PlantModel::new();
    plant.set_integer(INTERFACE.vr("robot"), 2).unwrap();
    plant.set_continuous_states(&bad).unwrap();
    assert_eq!(dx[4..], plant.qdd().as_slice()[..]);
    // An importer that missed the crossing is told at the completed step, one that saw it
    // at the event; either way the run ends.
    assert_eq!(i.completed(), (WARNING, true));
    assert_eq!(i.enter_event_mode(), OK);
    assert_eq!(i.event_update(), (WARNING, true));
}

#[test]
fn fmi2_leaving_the_valid_model_ends_the_run_cleanly() {
    leaving_the_valid_model_ends_the_run_cleanly::<V2>();
}

#[test]
fn fmi3_leaving_the_valid_model_ends_the_run_cleanly() {
    leaving_the_valid_model_ends_the_run_cleanly::<V3>();
}

fn the_interface_types_keep_to_their_own_functions_and_states<I: Me>() {
    let cs = I::co_simulation();
    let mut out = [0.0; NX];
    assert_eq!(cs.derivatives(out.as_mut_ptr(), NX), ERROR);
    assert_eq!(cs.set_time(0.0), ERROR);
    assert_eq!(cs.directional(&[0.0; 12], &mut out), ERROR);
    assert!(cs.refusals().contains("instantiated for Co-Simulation"), "{}", cs.refusals());
    // An FMU state saved in continuous-time mode is not one a Co-Simulation instance has,
    // and one saved in step mode not one a Model Exchange instance has.
    let me = I::running(1);
    let (from_me, from_cs) = (me.serialize(), cs.serialize());
    assert_eq!(cs.restore(&from_me), ERROR);
    assert!(cs.refusals().contains("ModelExchange instance"), "{}", cs.refusals());
    assert_eq!(me.restore(&from_cs), ERROR);
    assert!(me.refusals().contains("CoSimulation instance"), "{}", me.refusals());
    // Its own come back, and the time rule starts from them.
    assert_eq!(me.set_time(0.5), OK);
    assert_eq!(me.completed(), (OK, false));
    assert_eq!(me.restore(&from_me), OK);
    assert_eq!(me.set_time(0.1), OK, "{}", me.refusals());
}

#[test]
fn fmi2_the_interface_types_keep_to_their_own_functions_and_states() {
    the_interface_types_keep_to_their_own_functions_and_states::<V2>();
}

#[test]
fn fmi3_the_interface_types_keep_to_their_own_functions_and_states() {
    the_interface_types_keep_to_their_own_functions_and_states::<V3>();
}

#[test]
fn fmi3_reports_the_numbers_of_states_and_indicators_and_the_counts_match_the_declaration() {
    let me = V3::running(1);
    let (mut nx, mut nz) = (0usize, 0usize);
    // SAFETY: writable counts.
    unsafe {
        assert_eq!(fmi3GetNumberOfContinuousStates(me.c, &mut nx), fmi3OK);
        assert_eq!(fmi3GetNumberOfEventIndicators(me.c, &mut nz), fmi3OK);
    }
    let declared = PlantModel::MODEL_EXCHANGE.unwrap();
    assert_eq!(nx as u32, declared.number_of_states(&INTERFACE));
    assert_eq!(nz as u32, declared.number_of_event_indicators(&INTERFACE));
    assert_eq!((nx, nz), (NX, 1));
}
