//! Repeatable workloads for the memory checks, shared by the tests and the
//! `fmu-hostile-master` binary that runs them under valgrind.

use fmi_runtime::fmi2::ffi::*;

use crate::cases::Case;
use crate::instance::Instance;
use crate::md::BaseType;

/// The instance name of [`cycle`]: long, so that an instance (which keeps its name) that
/// leaks is visible in the resident set (see the memory test).
pub const CYCLE_NAME_LEN: usize = 4096;

/// One full life of an instance as a master lives it: instantiate (logging on), set up,
/// configure, initialize, five steps with inputs, two FMU states taken (and left to
/// fmi2FreeInstance), one serialized, then fmi2FreeInstance. Returns the size of the
/// serialized state.
#[track_caller]
pub fn cycle(case: &Case, name: &str) -> usize {
    let fmu = case.fmu();
    let inst = Instance::new(fmu, name, true)
        .unwrap_or_else(|log| panic!("fmi2Instantiate failed: {log:?}"));
    inst.initialize_with(0.0, |i| (case.configure)(i, 0));
    let h = case.step_size();
    for n in 0..5 {
        (case.inputs)(&inst, 0, n);
        inst.step_ok(n as f64 * h, h);
    }
    let first = inst.get_state();
    let _second = inst.get_state();
    let size = inst.serialize(first).len();
    drop(inst);
    size
}

/// The name for [`cycle`].
pub fn cycle_name() -> String {
    "c".repeat(CYCLE_NAME_LEN)
}

/// Buffers for [`StepLoop`], allocated once.
pub struct StepLoop {
    inst: Instance,
    inputs: Vec<u32>,
    start: Vec<f64>,
    values: Vec<f64>,
    outputs: Vec<u32>,
    read: Vec<f64>,
    h: f64,
    n: usize,
    hold: Option<HoldLoop>,
}

/// The PD law of `Case::hold`, with its value references and references resolved.
struct HoldLoop {
    inputs: [u32; 4],
    measured: [u32; 8],
    reference: [f64; 4],
    kp: [f64; 4],
    kd: [f64; 4],
}

impl StepLoop {
    /// An initialized instance of `case` (logging off) and the buffers of the loop.
    #[track_caller]
    pub fn new(case: &Case) -> StepLoop {
        let inst = case.start(0);
        let md = &inst.fmu.md;
        let hold = case.hold.as_ref().map(|h| {
            let four =
                |base: &str| -> [u32; 4] { md.array(base, 4).try_into().expect("four elements") };
            let (inputs, position, velocity) = (four(h.input), four(h.position), four(h.velocity));
            let reference = inst.reals(&position).try_into().expect("four values");
            let mut measured = [0; 8];
            measured[..4].copy_from_slice(&position);
            measured[4..].copy_from_slice(&velocity);
            HoldLoop { inputs, measured, reference, kp: h.kp, kd: h.kd }
        });
        let held = |vr: u32| hold.as_ref().is_some_and(|h| h.inputs.contains(&vr));
        let wobbled = md.of_type(BaseType::Real).filter(|v| v.causality == "input" && !held(v.vr));
        let (inputs, start): (Vec<u32>, Vec<f64>) =
            wobbled.map(|v| (v.vr, v.start_number().unwrap_or(0.0))).unzip();
        let outputs = md.real_outputs();
        StepLoop {
            values: vec![0.0; inputs.len()],
            read: vec![0.0; outputs.len()],
            inputs,
            start,
            outputs,
            h: case.step_size(),
            n: 0,
            hold,
            inst,
        }
    }

    /// One communication step: set every Real input (the hold law's, or the start value
    /// plus a small wobble), step, read every Real output. Allocates nothing on the
    /// master's side: every buffer exists already and the calls go straight to the C
    /// functions.
    pub fn step(&mut self) -> fmi2Status {
        let api = self.inst.api();
        let c = self.inst.component();
        let t = self.n as f64 * self.h;
        let mut held = fmi2OK;
        if let Some(h) = &self.hold {
            let mut x = [0.0; 8];
            let mut tau = [0.0; 4];
            // SAFETY: `c` is live; every array has the length passed.
            held = unsafe { (api.get_real)(c, h.measured.as_ptr(), 8, x.as_mut_ptr()) };
            for j in 0..4 {
                tau[j] = h.kp[j] * (h.reference[j] - x[j]) - h.kd[j] * x[4 + j];
            }
            // SAFETY: as above.
            held = held.max(unsafe { (api.set_real)(c, h.inputs.as_ptr(), 4, tau.as_ptr()) });
        }
        for (j, (v, s)) in self.values.iter_mut().zip(&self.start).enumerate() {
            *v = s + 1e-3 * (0.01 * self.n as f64 + j as f64).sin();
        }
        // SAFETY: `c` is live; every array has the length passed.
        let statuses = unsafe {
            [
                (api.set_real)(c, self.inputs.as_ptr(), self.inputs.len(), self.values.as_ptr()),
                (api.do_step)(c, t, self.h, fmi2False),
                (api.get_real)(
                    c,
                    self.outputs.as_ptr(),
                    self.outputs.len(),
                    self.read.as_mut_ptr(),
                ),
            ]
        };
        self.n += 1;
        statuses.into_iter().max().unwrap_or(fmi2OK).max(held)
    }

    /// `steps` steps; panics at the first that does not succeed.
    #[track_caller]
    pub fn run(&mut self, steps: usize) {
        for _ in 0..steps {
            let s = self.step();
            assert!(
                s <= fmi2Warning,
                "step {} returned {}: {:?}",
                self.n,
                status_name(s),
                self.inst.log().all()
            );
        }
        assert!(self.read.iter().all(|x| x.is_finite()), "{:?}", self.read);
    }
}
