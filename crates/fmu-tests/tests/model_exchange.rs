//! A hostile Model Exchange importer against the packaged plant binary of both versions (the
//! `.so` of the archive, loaded as a master loads it): seeded random sequences of the Model
//! Exchange calls with random arguments (wrong lengths, NULL vectors, non-finite and absurd
//! states, times before the last accepted point, calls of the wrong mode, NaN seeds of a
//! directional derivative), against a small oracle of the Model Exchange state machine.
//! Every answer is a status the call may give in that mode; an OK vector is finite; nothing
//! panics (a panic would be logged as "panic in …"); a refused call changes neither the
//! states nor the mode. A sequence ends where the FMU says the simulation must end.

use std::ffi::CString;
use std::ptr::{null, null_mut};

use fmu_tests::fmi2::types::fmi2EventInfo;
use fmu_tests::fmi2::{Fmi2, callbacks};
use fmu_tests::fmi3::{Fmi3, logger};
use fmu_tests::fmu::{Fmu, load};
use fmu_tests::instance::LogBook;

const NX: usize = 8;
const OK: u32 = 0;
const WARNING: u32 = 1;
const DISCARD: u32 = 2;
const ERROR: u32 = 3;

/// The Model Exchange calls of one version on one instance, as status codes (0 OK …
/// 3 Error in both versions).
trait Me {
    fn set_states(&self, x: *const f64, n: usize) -> u32;
    fn derivatives(&self, out: *mut f64, n: usize) -> u32;
    fn indicators(&self, out: *mut f64, n: usize) -> u32;
    fn states(&self, out: *mut f64, n: usize) -> u32;
    fn nominals(&self, out: *mut f64, n: usize) -> u32;
    fn set_time(&self, t: f64) -> u32;
    fn enter_event_mode(&self) -> u32;
    fn enter_continuous_time_mode(&self) -> u32;
    /// (status, terminateSimulation).
    fn event_update(&self) -> (u32, bool);
    fn completed(&self) -> (u32, bool);
    /// ∂(qd, qdd)/∂(q, qd, tau)·seed.
    fn directional(&self, seed: &[f64; 12], out: &mut [f64; NX]) -> u32;
    fn log(&self) -> String;
}

struct V2 {
    fmu: &'static Fmu<Fmi2>,
    c: *mut std::ffi::c_void,
    book: Box<LogBook>,
}

impl V2 {
    fn running(robot: i32) -> V2 {
        let fmu = load::<Fmi2>("cft_plant");
        let book = Box::<LogBook>::default();
        let cb = callbacks(&book);
        let (name, guid) = (c"me", CString::new(fmu.md.token.as_str()).unwrap());
        let api = &fmu.api;
        // SAFETY: valid strings and callbacks (copied); the book outlives the instance.
        let c = unsafe { (api.instantiate)(name.as_ptr(), 0, guid.as_ptr(), null(), &cb, 0, 0) };
        assert!(!c.is_null(), "{:?}", book.all());
        let i = V2 { fmu, c, book };
        let vr = [fmu.md.vr("robot")];
        // SAFETY: the live instance; one value reference and one value.
        unsafe {
            assert_eq!((api.set_integer)(c, vr.as_ptr(), 1, [robot].as_ptr()), OK);
            assert_eq!((api.setup_experiment)(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!((api.enter_initialization_mode)(c), OK);
            assert_eq!((api.exit_initialization_mode)(c), OK, "{}", i.log());
        }
        assert_eq!(i.event_update(), (OK, false));
        assert_eq!(i.enter_continuous_time_mode(), OK);
        i
    }
}

impl Drop for V2 {
    fn drop(&mut self) {
        // SAFETY: the live instance, freed once.
        unsafe { (self.fmu.api.free_instance)(self.c) }
    }
}

impl Me for V2 {
    fn set_states(&self, x: *const f64, n: usize) -> u32 {
        // SAFETY (this and the calls below): the live instance; the tests pass `n`
        // readable or writable values, or NULL.
        unsafe { (self.fmu.api.set_continuous_states)(self.c, x, n) }
    }
    fn derivatives(&self, out: *mut f64, n: usize) -> u32 {
        unsafe { (self.fmu.api.get_derivatives)(self.c, out, n) }
    }
    fn indicators(&self, out: *mut f64, n: usize) -> u32 {
        unsafe { (self.fmu.api.get_event_indicators)(self.c, out, n) }
    }
    fn states(&self, out: *mut f64, n: usize) -> u32 {
        unsafe { (self.fmu.api.get_continuous_states)(self.c, out, n) }
    }
    fn nominals(&self, out: *mut f64, n: usize) -> u32 {
        unsafe { (self.fmu.api.get_nominals_of_continuous_states)(self.c, out, n) }
    }
    fn set_time(&self, t: f64) -> u32 {
        unsafe { (self.fmu.api.set_time)(self.c, t) }
    }
    fn enter_event_mode(&self) -> u32 {
        unsafe { (self.fmu.api.enter_event_mode)(self.c) }
    }
    fn enter_continuous_time_mode(&self) -> u32 {
        unsafe { (self.fmu.api.enter_continuous_time_mode)(self.c) }
    }
    fn event_update(&self) -> (u32, bool) {
        let mut info = fmi2EventInfo::default();
        let s = unsafe { (self.fmu.api.new_discrete_states)(self.c, &mut info) };
        (s, info.terminateSimulation == 1)
    }
    fn completed(&self) -> (u32, bool) {
        let (mut enter, mut terminate) = (7, 7);
        let s = unsafe {
            (self.fmu.api.completed_integrator_step)(self.c, 1, &mut enter, &mut terminate)
        };
        if s <= WARNING {
            assert_eq!(enter, 0, "no event is asked for");
        }
        (s, terminate == 1)
    }
    fn directional(&self, seed: &[f64; 12], out: &mut [f64; NX]) -> u32 {
        let md = &self.fmu.md;
        let names = |list: &[&str]| -> Vec<u32> {
            list.iter().flat_map(|n| (1..=4).map(move |k| md.vr(&format!("{n}[{k}]")))).collect()
        };
        let (knowns, unknowns) = (names(&["q", "qd", "tau"]), names(&["qd", "qdd"]));
        unsafe {
            (self.fmu.api.get_directional_derivative)(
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
    fn log(&self) -> String {
        self.book.all().iter().map(|r| r.message.as_str()).collect::<Vec<_>>().join("\n")
    }
}

struct V3 {
    fmu: &'static Fmu<Fmi3>,
    c: *mut std::ffi::c_void,
    book: Box<LogBook>,
}

impl V3 {
    fn running(robot: i32) -> V3 {
        let fmu = load::<Fmi3>("cft_plant");
        let book = Box::<LogBook>::default();
        let token = CString::new(fmu.md.token.as_str()).unwrap();
        let api = &fmu.api;
        // SAFETY: valid strings, a logger whose environment (the book) outlives the instance;
        // loggingOn, so that Discard reasons arrive.
        let c = unsafe {
            (api.instantiate_model_exchange)(
                c"me".as_ptr(),
                token.as_ptr(),
                null(),
                0,
                1,
                book.environment(),
                logger(),
            )
        };
        assert!(!c.is_null(), "{:?}", book.all());
        let i = V3 { fmu, c, book };
        let vr = [fmu.md.vr("robot")];
        // SAFETY: the live instance; one value reference and one value.
        unsafe {
            assert_eq!((api.set_int32)(c, vr.as_ptr(), 1, [robot].as_ptr(), 1), OK);
            assert_eq!((api.enter_initialization_mode)(c, 0, 0.0, 0.0, 0, 0.0), OK);
            assert_eq!((api.exit_initialization_mode)(c), OK, "{}", i.log());
        }
        assert_eq!(i.event_update(), (OK, false));
        assert_eq!(i.enter_continuous_time_mode(), OK);
        i
    }
}

impl Drop for V3 {
    fn drop(&mut self) {
        // SAFETY: the live instance, freed once.
        unsafe { (self.fmu.api.free_instance)(self.c) }
    }
}

impl Me for V3 {
    fn set_states(&self, x: *const f64, n: usize) -> u32 {
        // SAFETY (this and the calls below): the live instance; the tests pass `n`
        // readable or writable values, or NULL.
        unsafe { (self.fmu.api.set_continuous_states)(self.c, x, n) }
    }
    fn derivatives(&self, out: *mut f64, n: usize) -> u32 {
        unsafe { (self.fmu.api.get_continuous_state_derivatives)(self.c, out, n) }
    }
    fn indicators(&self, out: *mut f64, n: usize) -> u32 {
        unsafe { (self.fmu.api.get_event_indicators)(self.c, out, n) }
    }
    fn states(&self, out: *mut f64, n: usize) -> u32 {
        unsafe { (self.fmu.api.get_continuous_states)(self.c, out, n) }
    }
    fn nominals(&self, out: *mut f64, n: usize) -> u32 {
        unsafe { (self.fmu.api.get_nominals_of_continuous_states)(self.c, out, n) }
    }
    fn set_time(&self, t: f64) -> u32 {
        unsafe { (self.fmu.api.set_time)(self.c, t) }
    }
    fn enter_event_mode(&self) -> u32 {
        unsafe { (self.fmu.api.enter_event_mode)(self.c) }
    }
    fn enter_continuous_time_mode(&self) -> u32 {
        unsafe { (self.fmu.api.enter_continuous_time_mode)(self.c) }
    }
    fn event_update(&self) -> (u32, bool) {
        let mut flags = [1u8; 5];
        let mut next = f64::NAN;
        let [a, b, c, d, e] = &mut flags;
        let s = unsafe { (self.fmu.api.update_discrete_states)(self.c, a, b, c, d, e, &mut next) };
        if s <= WARNING {
            assert_eq!([flags[0], flags[2], flags[3], flags[4]], [0; 4], "{flags:?}");
        }
        (s, flags[1] == 1)
    }
    fn completed(&self) -> (u32, bool) {
        let (mut enter, mut terminate) = (1u8, 1u8);
        let s = unsafe {
            (self.fmu.api.completed_integrator_step)(self.c, 1, &mut enter, &mut terminate)
        };
        if s <= WARNING {
            assert_eq!(enter, 0, "no event is asked for");
        }
        (s, terminate == 1)
    }
    fn directional(&self, seed: &[f64; 12], out: &mut [f64; NX]) -> u32 {
        let md = &self.fmu.md;
        let knowns = ["q", "qd", "tau"].map(|n| md.vr(n));
        let unknowns = ["qd", "qdd"].map(|n| md.vr(n));
        unsafe {
            (self.fmu.api.get_directional_derivative)(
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
    fn log(&self) -> String {
        self.book.all().iter().map(|r| r.message.as_str()).collect::<Vec<_>>().join("\n")
    }
}

/// A small deterministic generator.
struct Lcg(u64);

impl Lcg {
    fn uniform(&mut self, lo: f64, hi: f64) -> f64 {
        self.0 = self.0.wrapping_mul(6364136223846793005).wrapping_add(1442695040888963407);
        lo + (hi - lo) * ((self.0 >> 11) as f64 / (1u64 << 53) as f64)
    }
}

/// Where the instance is, as the importer believes.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Mode {
    Event,
    Continuous,
}

fn hostile_sequence(i: &impl Me, seed: u64) {
    let mut g = Lcg(seed);
    let mut mode = Mode::Continuous;
    let mut x = [0.0; NX];
    assert_eq!(i.states(x.as_mut_ptr(), NX), OK);
    for k in 0..4 {
        x[k] += g.uniform(-0.2, 0.2);
        x[4 + k] = g.uniform(-0.5, 0.5);
    }
    assert_eq!(i.set_states(x.as_ptr(), NX), OK);
    let (mut accepted, mut now) = (0.0f64, 0.0f64);
    for step in 0..400 {
        let what = g.uniform(0.0, 11.0) as u32;
        let n = if g.uniform(0.0, 1.0) < 0.8 { NX } else { g.uniform(0.0, 12.0) as usize };
        let mut out = [f64::NAN; 12];
        let context = format!("seed {seed}, call {step}: #{what} n={n} in {mode:?}");
        match what {
            0 => {
                let mut y = x;
                let k = g.uniform(0.0, 8.0) as usize;
                y[k] = match g.uniform(0.0, 6.0) as u32 {
                    0 => f64::NAN,
                    1 => f64::NEG_INFINITY,
                    2 => 1e300,
                    _ => y[k] + g.uniform(-0.3, 0.3),
                };
                let s = i.set_states(y.as_ptr(), n);
                if n == NX && y.iter().all(|v| v.is_finite()) {
                    assert_eq!(s, OK, "{context}");
                    x = y;
                } else {
                    assert_eq!(s, ERROR, "{context}");
                }
            }
            1 | 2 => {
                let (s, expected_n) = if what == 1 {
                    (i.derivatives(out.as_mut_ptr(), n), NX)
                } else {
                    (i.indicators(out.as_mut_ptr(), n), 1)
                };
                if n != expected_n {
                    assert_eq!(s, ERROR, "{context}");
                } else {
                    assert!(s <= DISCARD, "{context}: {s}: {}", i.log());
                    if s <= WARNING {
                        assert!(out[..n].iter().all(|v| v.is_finite()), "{context}: {out:?}");
                    }
                }
            }
            3 => {
                let s = i.states(if n == 0 { null_mut() } else { out.as_mut_ptr() }, n);
                if n == NX {
                    assert_eq!((s, &out[..NX]), (OK, &x[..]), "{context}");
                } else {
                    assert_eq!(s, ERROR, "{context}");
                }
            }
            4 => {
                let t = match g.uniform(0.0, 8.0) as u32 {
                    0 => f64::NAN,
                    1 => accepted - 1e-3,
                    _ => now + g.uniform(-1e-3, 2e-3),
                };
                let s = i.set_time(t);
                if t.is_finite() && t >= accepted {
                    assert_eq!(s, OK, "{context}: t = {t}, accepted {accepted}");
                    now = t;
                } else if t.is_finite() && t >= accepted - 1e-12 {
                    if s == OK {
                        now = t;
                    }
                } else {
                    assert_eq!(s, ERROR, "{context}: t = {t}, accepted {accepted}");
                }
            }
            5 => {
                let (s, terminate) = i.completed();
                if mode == Mode::Continuous {
                    assert!(s <= WARNING, "{context}");
                    accepted = now;
                    if terminate {
                        break;
                    }
                } else {
                    assert_eq!(s, ERROR, "{context}");
                }
            }
            6 => {
                let s = i.enter_event_mode();
                if mode == Mode::Continuous {
                    assert_eq!(s, OK, "{context}");
                    mode = Mode::Event;
                    accepted = now;
                } else if s == OK {
                    // FMI 2.0 allows it in Event Mode too: a new event at the current time.
                    accepted = now;
                } else {
                    assert_eq!(s, ERROR, "{context}");
                }
            }
            7 => {
                let (s, terminate) = i.event_update();
                if mode == Mode::Event {
                    assert!(s <= WARNING, "{context}");
                    if terminate {
                        break;
                    }
                } else {
                    assert_eq!(s, ERROR, "{context}");
                }
            }
            8 => {
                let s = i.enter_continuous_time_mode();
                if mode == Mode::Event {
                    assert_eq!(s, OK, "{context}");
                    mode = Mode::Continuous;
                } else {
                    assert_eq!(s, ERROR, "{context}");
                }
            }
            9 => {
                let mut seed12 = [0.0; 12];
                let nan = g.uniform(0.0, 1.0) < 0.1;
                seed12[g.uniform(0.0, 12.0) as usize] = if nan { f64::NAN } else { 1.0 };
                let mut column = [f64::NAN; NX];
                let s = i.directional(&seed12, &mut column);
                if nan {
                    assert_eq!(s, ERROR, "{context}");
                } else {
                    assert!(s <= DISCARD, "{context}: {}", i.log());
                    if s == OK {
                        assert!(column.iter().all(|v| v.is_finite()), "{context}: {column:?}");
                    }
                }
            }
            _ => {
                let s = i.nominals(if n == 0 { null_mut() } else { out.as_mut_ptr() }, n);
                assert_eq!(s, if n == NX { OK } else { ERROR }, "{context}");
            }
        }
        assert!(!i.log().contains("panic in"), "{context}: {}", i.log());
    }
}

#[test]
fn fmi2_hostile_model_exchange_sequences_against_the_packaged_plant_obey_the_state_machine() {
    for seed in 1..=60 {
        hostile_sequence(&V2::running(1 + (seed % 2) as i32), seed);
    }
}

#[test]
fn fmi3_hostile_model_exchange_sequences_against_the_packaged_plant_obey_the_state_machine() {
    for seed in 1..=60 {
        hostile_sequence(&V3::running(1 + (seed % 2) as i32), seed);
    }
}
