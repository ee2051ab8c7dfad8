//! What FMI 3.0 contributes to [`crate::fuzz::Master`] ([`Hostile`]): its state table and
//! runs (from [`super::oracle`]), its constants, its part of the sequence (the version's own
//! draws, the next step of a well-behaved master in each state, the recovery at the end),
//! and the checks of a refusal's message.

use super::lifecycle::scalar_bool;
use super::oracle::{Function, NO_DISCARD, OK_ONLY, Run, State, allowed};
use crate::blob::{self, Format};
use crate::fmi3::Fmi3;
use crate::fmi3::Ty;
use crate::fmi3::types::*;
use crate::fuzz::values::CStrings;
use crate::fuzz::{Checked, Hostile, Master, Values, times_are_valid};
use crate::instance::Instance;
use crate::instance::Record;
use crate::md::Variable;
use crate::source::Source;

impl Hostile for Fmi3 {
    type Run = Run;
    const STATE_TABLE: fn(Function, &Run) -> bool = allowed;
    const FLAG: &'static str = "--fmi3 ";
    const START_TIMES: &'static [f64] = &[
        0.0,
        1.5,
        -10.0,
        5e5,
        1e9,
        1e15,
        1e300,
        -1e300,
        f64::NAN,
        f64::INFINITY,
        f64::NEG_INFINITY,
        5e-324,
    ];
    const STOP_OFFSETS: &'static [f64] =
        &[1e-3, 1.0, 10.0, 1e6, 0.0, -1.0, -1e-3, f64::NAN, f64::INFINITY];
    const FORMAT: Format = Format::Fmi3;
    const REPLACE_EMPTY_FORGERIES: bool = false;

    fn saved_run(bytes: &[u8]) -> Option<Result<Run, String>> {
        let h = blob::decode_header(Format::Fmi3, bytes)?;
        let valid = times_are_valid(h.time, h.start, h.stop, h.tolerance);
        Some(Run::from_header(&h).filter(|_| valid).ok_or_else(|| format!("{h:?}")))
    }

    fn lifecycle_call(inst: &Instance<Fmi3>, which: Function) -> u32 {
        match which {
            Function::ExitInitializationMode => inst.exit(),
            Function::Terminate => inst.terminate(),
            _ => inst.reset(),
        }
    }

    /// fmi3Terminate involves no model code here: nothing can fail.
    fn lifecycle_outcomes(which: Function) -> &'static [u32] {
        if which == Function::Terminate { OK_ONLY } else { NO_DISCARD }
    }

    fn after_lifecycle(run: &mut Run, which: Function, fresh: Run) {
        match which {
            Function::ExitInitializationMode => run.state = State::StepMode,
            Function::Terminate => {
                run.state = State::Terminated;
                run.terminal = false;
            }
            _ => *run = fresh,
        }
    }

    fn after_failure(run: &mut Run, status: u32) {
        if status == fmi3Error {
            run.state = State::Error;
        }
    }

    fn take_experiment(run: &mut Run, start: f64, stop: Option<f64>) {
        run.state = State::InitializationMode;
        run.start = start;
        run.time = start;
        run.stop = stop;
    }

    fn lost(_: &Run) -> bool {
        false
    }

    const EXPERIMENT: (Function, &'static str) =
        (Function::EnterInitializationMode, "enter_initialization_mode");

    /// Under [`super::STRICT_SCALAR_BOOLEANS`] sometimes a byte from 2 to 255.
    fn defined_flag(src: &mut impl Source, _: bool, is: bool) -> i32 {
        i32::from(scalar_bool(src, is, 10))
    }

    fn experiment_call(inst: &Instance<Fmi3>, d: [i32; 2], tol: f64, start: f64, stop: f64) -> u32 {
        let [tolerance_defined, stop_defined] = d.map(|b| b as Bool);
        // SAFETY: the instance is live.
        unsafe {
            (inst.api().enter_initialization_mode)(
                inst.instance(),
                tolerance_defined,
                tol,
                start,
                stop_defined,
                stop,
            )
        }
    }

    fn set_logging(inst: &Instance<Fmi3>, on: i32, names: &CStrings, null_array: bool) -> u32 {
        let (n, arr) = names.array(null_array);
        // SAFETY: the instance is live; `arr` is NULL or has `n` pointers, each NULL or a C string.
        unsafe { (inst.api().set_debug_logging)(inst.instance(), on as Bool, n, arr) }
    }

    /// What a well-behaved master would do next in this state.
    fn progress(m: &mut Master<Fmi3>, slot: usize, src: &mut impl Source) -> Checked {
        let t = m.tracked(slot);
        let has_states = !t.states.is_empty();
        let terminal = t.run.terminal;
        match t.run.state {
            State::Instantiated => match src.below(3) {
                0 => Fmi3::set_values(m, slot, src, true),
                _ => m.enter_initialization_mode(slot, src, true),
            },
            State::InitializationMode => {
                if src.chance(30) {
                    Fmi3::set_values(m, slot, src, true)
                } else {
                    m.lifecycle(slot, Function::ExitInitializationMode)
                }
            }
            State::StepMode if terminal => {
                if has_states && src.chance(50) {
                    m.set_fmu_state(slot, src, true)
                } else {
                    m.lifecycle(slot, Function::Terminate)
                }
            }
            State::StepMode => m.progress_in_step_mode(slot, src),
            State::Terminated | State::Error if has_states && src.chance(70) => {
                m.set_fmu_state(slot, src, true)
            }
            _ => m.lifecycle(slot, Function::Reset),
        }
    }

    /// fmi3EnterInitializationMode, fmi3SetDebugLogging, the functions not provided, a NULL
    /// instance.
    fn own_call(m: &mut Master<Fmi3>, slot: usize, which: usize, src: &mut impl Source) -> Checked {
        match which {
            2 | 3 => m.enter_initialization_mode(slot, src, false),
            18 => m.set_debug_logging(slot, src),
            19 | 20 => m.not_provided(slot, src),
            _ => m.null_instance(src),
        }
    }

    /// A fresh initialization, three steps, and every value readable and finite.
    fn recover(m: &mut Master<Fmi3>, slot: usize) -> Checked {
        let t = m.tracked(slot);
        let h = m.fmu.md.default_step.unwrap_or(1e-3);
        let start = m.fmu.md.default_start;
        let before = t.inst.log().len();
        let mut statuses = vec![t.inst.enter(None, start, None), t.inst.exit()];
        let mut last = Vec::new();
        for n in 0..3 {
            let (s, out) = t.inst.step(start + n as f64 * h, h);
            statuses.push(s);
            last.push(out.last_successful_time);
        }
        let snapshot = t.inst.snapshot();
        let finite = snapshot.as_ref().is_ok_and(|bits| {
            let n: usize = m.fmu.md.of_type(Ty::Float64).map(Variable::count).sum();
            bits[..n].iter().all(|&b| f64::from_bits(b).is_finite())
        });
        if statuses.iter().any(|&s| s > fmi3Warning) || !finite {
            let log = t.inst.log().since(before);
            return Err(m.violation(
                format!(
                    "[{slot}] the instance did not recover after fmi3Reset: statuses {:?}, \
                     lastSuccessfulTime {last:?}, read {:?}",
                    statuses.iter().map(|&s| status_name(s)).collect::<Vec<_>>(),
                    snapshot.err().map(|e| e.map(status_name))
                ),
                log[log.len().saturating_sub(10)..].to_vec(),
            ));
        }
        Ok(())
    }
}

impl Master<Fmi3> {
    pub(super) fn state(&self, slot: usize) -> State {
        self.tracked(slot).run.state
    }

    /// A call refused for one reason only, a boolean byte other than 0 or 1: one of its
    /// error lines (`lines`, what the call logged) must name the argument.
    pub(super) fn check_named(&self, lines: &[Record], argument: &str, what: &str) -> Checked {
        if lines.iter().any(|r| r.status == fmi3Error && r.message.contains(argument)) {
            Ok(())
        } else {
            Err(self.violation(
                format!("{what}: refused a boolean byte without naming {argument}"),
                lines.to_vec(),
            ))
        }
    }

    /// The lines `slot` logged since `before`.
    pub(super) fn lines_since(&self, slot: usize, before: usize) -> Vec<Record> {
        self.tracked(slot).inst.log().since(before)
    }
}
