//! What FMI 2.0 contributes to [`crate::fuzz::Master`] ([`Hostile`]): its state table and
//! runs (from [`super::oracle`]), its constants, and its part of the sequence: the
//! version's own draws, the next step of a well-behaved master in each phase, and the
//! recovery at the end.

use crate::blob::{self, Format};
use crate::fmi2::types::*;
use crate::fmi2::{BaseType, Fmi2};
use crate::fuzz::values::CStrings;
use crate::fuzz::{Checked, Hostile, Master, Values};
use crate::instance::Instance;
use crate::source::Source;

use super::oracle::{Function, NO_DISCARD, Phase, Run, allowed, saved_is_valid};

impl Hostile for Fmi2 {
    type Run = Run;
    const STATE_TABLE: fn(Function, &Run) -> bool = allowed;
    const FLAG: &'static str = "";
    const START_TIMES: &'static [f64] =
        &[0.0, 1.5, -10.0, 5e5, 1e6, 1e9, 1e15, 1e300, -1e300, f64::NAN, f64::INFINITY, 5e-324];
    const STOP_OFFSETS: &'static [f64] =
        &[1e-3, 1.0, 10.0, 1e6, 0.0, -1.0, f64::NAN, f64::INFINITY];
    const FORMAT: Format = Format::Fmi2;
    const REPLACE_EMPTY_FORGERIES: bool = true;

    fn saved_run(bytes: &[u8]) -> Option<Result<Run, String>> {
        let saved = blob::decode(bytes)?;
        Some(if saved_is_valid(&saved) {
            Ok(Run::from_saved(&saved))
        } else {
            Err(format!("{saved:?}"))
        })
    }

    fn lifecycle_call(inst: &Instance<Fmi2>, which: Function) -> u32 {
        match which {
            Function::EnterInitializationMode => inst.enter(),
            Function::ExitInitializationMode => inst.exit(),
            Function::Terminate => inst.terminate(),
            _ => inst.reset(),
        }
    }

    fn lifecycle_outcomes(_: Function) -> &'static [u32] {
        NO_DISCARD
    }

    fn after_lifecycle(run: &mut Run, which: Function, fresh: Run) {
        match which {
            Function::EnterInitializationMode => {
                run.phase = Phase::InitializationMode;
                run.time = run.start;
            }
            Function::ExitInitializationMode => run.phase = Phase::StepComplete,
            Function::Terminate => run.phase = Phase::Terminated,
            _ => *run = fresh,
        }
    }

    fn after_failure(run: &mut Run, status: u32) {
        match status {
            fmi2Error => run.phase = Phase::Error,
            fmi2Fatal => run.phase = Phase::Fatal,
            _ => {}
        }
    }

    fn take_experiment(run: &mut Run, start: f64, stop: Option<f64>) {
        run.start = start;
        run.time = start;
        run.stop = stop;
    }

    fn lost(run: &Run) -> bool {
        run.phase == Phase::Fatal
    }

    const EXPERIMENT: (Function, &'static str) = (Function::SetupExperiment, "setup_experiment");

    /// Sometimes an fmi2Boolean other than 0 and 1.
    fn defined_flag(src: &mut impl Source, good: bool, is: bool) -> i32 {
        if !is {
            fmi2False
        } else if good || src.chance(85) {
            fmi2True
        } else {
            src.pick(&[2, 7, 255, -1])
        }
    }

    fn experiment_call(inst: &Instance<Fmi2>, d: [i32; 2], tol: f64, start: f64, stop: f64) -> u32 {
        // SAFETY: the instance is live.
        unsafe { (inst.api().setup_experiment)(inst.component(), d[0], tol, start, d[1], stop) }
    }

    fn set_logging(inst: &Instance<Fmi2>, on: i32, names: &CStrings, null_array: bool) -> u32 {
        let (n, arr) = names.array(null_array);
        // SAFETY: the instance is live; `arr` is NULL or has `n` pointers, each NULL or a C string.
        unsafe { (inst.api().set_debug_logging)(inst.component(), on, n, arr) }
    }

    /// What a well-behaved master would do next in this phase.
    fn progress(m: &mut Master<Fmi2>, slot: usize, src: &mut impl Source) -> Checked {
        let has_states = !m.tracked(slot).states.is_empty();
        match m.phase(slot) {
            Phase::Instantiated => match src.below(4) {
                0 => Fmi2::set_values(m, slot, src, true),
                1 => m.experiment(slot, src, true).map(drop),
                _ => m.lifecycle(slot, Function::EnterInitializationMode),
            },
            Phase::InitializationMode => {
                if src.chance(30) {
                    Fmi2::set_values(m, slot, src, true)
                } else {
                    m.lifecycle(slot, Function::ExitInitializationMode)
                }
            }
            Phase::StepComplete => m.progress_in_step_mode(slot, src),
            Phase::StepFailed | Phase::Terminated | Phase::Error
                if has_states && src.chance(70) =>
            {
                m.set_fmu_state(slot, src, true)
            }
            Phase::Fatal => {
                m.free(slot);
                Ok(())
            }
            _ => m.lifecycle(slot, Function::Reset),
        }
    }

    /// fmi2SetupExperiment, fmi2EnterInitializationMode, fmi2SetDebugLogging, the status
    /// functions, the functions not provided, a NULL component.
    fn own_call(m: &mut Master<Fmi2>, slot: usize, which: usize, src: &mut impl Source) -> Checked {
        match which {
            2 => m.experiment(slot, src, false).map(drop),
            3 => m.lifecycle(slot, Function::EnterInitializationMode),
            18 => m.set_debug_logging(slot, src),
            19 => m.get_status(slot, src),
            20 => m.unprovided(slot, src),
            _ => m.null_component(src),
        }
    }

    /// fmi2SetupExperiment at the default start, enter and exit initialization mode, three
    /// steps, and every Real readable and finite.
    fn recover(m: &mut Master<Fmi2>, slot: usize) -> Checked {
        let t = m.tracked(slot);
        let h = m.fmu.md.default_step.unwrap_or(1e-3);
        let start = m.fmu.md.default_start;
        let statuses = [
            t.inst.setup(None, start, None),
            t.inst.enter(),
            t.inst.exit(),
            t.inst.step(start, h),
            t.inst.step(start + h, h),
            t.inst.step(start + 2.0 * h, h),
        ];
        let (s, values) = t.inst.get_reals(&m.fmu.md.all(BaseType::Real));
        let log = t.inst.log().all();
        if statuses.iter().any(|&s| s > fmi2Warning)
            || s != fmi2OK
            || values.iter().any(|x| !x.is_finite())
        {
            let n = log.len();
            return Err(m.violation(
                format!(
                    "the instance did not recover after fmi2Reset: statuses {:?}, read {}, values {values:?}",
                    statuses.map(status_name),
                    status_name(s)
                ),
                log[n.saturating_sub(10)..].to_vec(),
            ));
        }
        Ok(())
    }
}

impl Master<Fmi2> {
    pub(super) fn phase(&self, slot: usize) -> Phase {
        self.tracked(slot).run.phase
    }
}
