//! The [`Master`]: two instance slots, the checked call that every FMI call goes through
//! (status, log lines, unchanged values after a refusal), and the sequence loop: one random
//! call, the next step of a well-behaved master, and the recovery check at the end.

use fmi_runtime::fmi2::ffi::*;

use super::oracle::{Expect, Function, Phase, Run, Stats, Violation, allowed, names, severity};
use crate::cases::Case;
use crate::fmu::Fmu;
use crate::instance::{Instance, Record};
use crate::md::{BaseType, Variable};
use crate::source::Source;

/// One instance and what the master knows about it.
pub(super) struct Tracked {
    pub(super) inst: Instance,
    pub(super) run: Run,
    /// Which log categories (in the order of the modelDescription) are switched on.
    pub(super) logging: Vec<bool>,
    /// The FMU states this instance owns, with the state each one holds.
    pub(super) states: Vec<(usize, Run)>,
}

/// A hostile master working on one FMU.
pub struct Master {
    pub(super) fmu: &'static Fmu,
    pub(super) case: &'static Case,
    pub(super) slots: [Option<Tracked>; 2],
    /// FMU-state pointers that were freed (directly or with their instance).
    pub(super) stale: Vec<usize>,
    /// Serialized states, with what they hold.
    pub(super) blobs: Vec<(Vec<u8>, Run)>,
    pub(super) trace: Vec<String>,
    pub stats: Stats,
    /// Real inputs and parameters, for the well-behaved part of the sequence.
    pub(super) settable_reals: Vec<&'static Variable>,
    /// Print every call to stderr (`CFT_FUZZ_ECHO=1`), to follow a sequence.
    pub(super) echo: bool,
    /// Count non-finite Reals instead of failing (`CFT_FUZZ_TOLERATE_NON_FINITE=1`), to
    /// look for other kinds of violations behind a known one (the `survey` command).
    pub(super) tolerate_non_finite: bool,
}

const TRACE_LEN: usize = 40;

impl Master {
    pub fn new(fmu: &'static Fmu, case: &'static Case) -> Master {
        let settable_reals = fmu
            .md
            .of_type(BaseType::Real)
            .filter(|v| v.causality == "input" || v.causality == "parameter")
            .collect();
        Master {
            fmu,
            case,
            slots: [None, None],
            stale: Vec::new(),
            blobs: Vec::new(),
            trace: Vec::new(),
            stats: Stats::default(),
            settable_reals,
            echo: std::env::var_os("CFT_FUZZ_ECHO").is_some(),
            tolerate_non_finite: std::env::var_os("CFT_FUZZ_TOLERATE_NON_FINITE").is_some(),
        }
    }

    pub(super) fn note(&mut self, what: String) {
        if self.echo {
            eprintln!("{what}");
        }
        if self.trace.len() == TRACE_LEN {
            self.trace.remove(0);
        }
        self.trace.push(what);
    }

    pub(super) fn violation(&self, what: String, log: Vec<Record>) -> Violation {
        Violation { what, trace: self.trace.clone(), log }
    }

    pub(super) fn tracked(&self, slot: usize) -> &Tracked {
        self.slots[slot].as_ref().expect("the slot is occupied")
    }

    pub(super) fn tracked_mut(&mut self, slot: usize) -> &mut Tracked {
        self.slots[slot].as_mut().expect("the slot is occupied")
    }

    pub(super) fn category_on(&self, slot: usize, name: &str) -> bool {
        let t = self.tracked(slot);
        self.fmu.md.log_categories.iter().zip(&t.logging).any(|(c, &on)| c == name && on)
    }

    /// Is a line of `status` required in the log?
    pub(super) fn line_required(&self, slot: usize, status: fmi2Status) -> bool {
        match status {
            fmi2Error | fmi2Fatal => true,
            fmi2Warning => self.category_on(slot, "logStatusWarning"),
            fmi2Discard => self.category_on(slot, "logStatusDiscard"),
            _ => false,
        }
    }

    /// Runs one call on the instance in `slot` and checks status and log against `expect`.
    pub(super) fn call(
        &mut self,
        slot: usize,
        what: String,
        expect: Expect,
        f: impl FnOnce(&Instance) -> fmi2Status,
    ) -> Result<fmi2Status, Violation> {
        self.note(format!("[{slot}] {what}"));
        // A refused call must leave every value as it was.
        let may_refuse = matches!(expect, Expect::Refused | Expect::SetOrRefused);
        let unchanged = if may_refuse && allowed(Function::Get, self.phase(slot)) {
            Some(self.snapshot(slot)?)
        } else {
            None
        };
        let (status, new, name) = {
            let t = self.tracked(slot);
            let before = t.inst.log().len();
            let status = f(&t.inst);
            (status, t.inst.log().since(before), t.inst.name().to_string())
        };
        self.stats.calls += 1;
        if let Some(n) = self.stats.statuses.get_mut(status as usize) {
            *n += 1;
        }
        let fail =
            |m: &Master, why: String| Err(m.violation(format!("{what}: {why}"), new.clone()));
        match expect {
            Expect::Refused => {
                self.stats.refused += 1;
                if status != fmi2Error {
                    return fail(
                        self,
                        format!("must be refused with fmi2Error, returned {}", status_name(status)),
                    );
                }
            }
            Expect::SetOrRefused => {
                if !matches!(status, fmi2OK | fmi2Warning | fmi2Error) {
                    return fail(
                        self,
                        format!(
                            "a setter returned {}: expected fmi2OK, fmi2Warning, or fmi2Error \
                             that changes nothing",
                            status_name(status)
                        ),
                    );
                }
            }
            Expect::Done(ok) => {
                if !ok.contains(&status) {
                    return fail(
                        self,
                        format!(
                            "returned {}, expected one of {:?}",
                            status_name(status),
                            names(ok)
                        ),
                    );
                }
            }
        }
        for r in &new {
            if r.instance != name {
                return fail(
                    self,
                    format!("logged under the instance name {:?}, not {name:?}", r.instance),
                );
            }
            if !self.fmu.md.log_categories.contains(&r.category) {
                return fail(
                    self,
                    format!("logged under the undeclared category {:?}", r.category),
                );
            }
            // FMI 2.0 §2.1.5: "logger should only be called for log categories that were
            // enabled"; errors are always sent.
            if severity(r.status) < severity(fmi2Error) && !self.category_on(slot, &r.category) {
                return fail(
                    self,
                    format!(
                        "logged a line of status {} under {:?}, a category that is off",
                        status_name(r.status),
                        r.category
                    ),
                );
            }
            if r.message.is_empty() {
                return fail(self, "logged an empty message".into());
            }
            if severity(r.status) > severity(status) {
                return fail(
                    self,
                    format!(
                        "logged a line of status {} but returned {}",
                        status_name(r.status),
                        status_name(status)
                    ),
                );
            }
        }
        if self.line_required(slot, status) && !new.iter().any(|r| r.status == status) {
            return fail(
                self,
                format!("returned {} without logging a line of that status", status_name(status)),
            );
        }
        if let Some(Some(before)) = unchanged
            && (status == fmi2Error || matches!(expect, Expect::Refused))
            && let Some(after) = self.snapshot(slot)?
            && after != before
        {
            let changed = self.changed(&before, &after);
            return fail(self, format!("was refused but changed values: {changed:?}"));
        }
        Ok(status)
    }

    /// The variables whose values differ between two snapshots (see `snapshot`), with the
    /// value before and after.
    pub(super) fn changed(&self, before: &[u64], after: &[u64]) -> Vec<String> {
        let md = &self.fmu.md;
        let vars: Vec<(&str, BaseType)> = [BaseType::Real, BaseType::Integer, BaseType::Boolean]
            .into_iter()
            .flat_map(|ty| md.of_type(ty).map(move |v| (v.name.as_str(), ty)))
            .collect();
        vars.iter()
            .zip(before.iter().zip(after))
            .filter(|(_, (a, b))| a != b)
            .map(|((name, ty), (&a, &b))| match ty {
                BaseType::Real => {
                    format!("{name}: {:e} -> {:e}", f64::from_bits(a), f64::from_bits(b))
                }
                _ => format!("{name}: {} -> {}", a as u32 as i32, b as u32 as i32),
            })
            .collect()
    }

    /// A model failure (fmi2Error or fmi2Fatal from a call with valid arguments) changes the
    /// state; everything else is handled by the caller.
    pub(super) fn after_model_call(&mut self, slot: usize, status: fmi2Status) {
        match status {
            fmi2Error => {
                self.stats.model_errors += 1;
                self.tracked_mut(slot).run.phase = Phase::Error;
            }
            fmi2Fatal => self.tracked_mut(slot).run.phase = Phase::Fatal,
            _ => {}
        }
    }

    pub(super) fn phase(&self, slot: usize) -> Phase {
        self.tracked(slot).run.phase
    }

    // --- the sequence ---------------------------------------------------------------------

    /// One call, chosen by `src`.
    pub fn step(&mut self, src: &mut impl Source) -> Result<(), Violation> {
        let slot = if src.chance(75) { 0 } else { 1 };
        if self.slots[slot].is_none() {
            let good = src.chance(80);
            return self.instantiate(slot, src, good);
        }
        if src.chance(40) {
            return self.progress(slot, src);
        }
        match src.below(22) {
            0 => {
                let good = src.chance(20);
                self.instantiate(slot, src, good)
            }
            1 => {
                self.free(slot);
                Ok(())
            }
            2 => self.setup_experiment(slot, src, false),
            3 => self.lifecycle(slot, Function::EnterInitializationMode),
            4 => self.lifecycle(slot, Function::ExitInitializationMode),
            5 => self.lifecycle(slot, Function::Terminate),
            6 => self.lifecycle(slot, Function::Reset),
            7 | 8 => self.get_values(slot, src),
            9 | 10 => self.set_values(slot, src, false),
            11 | 12 => self.do_step(slot, src, false),
            13 => self.get_fmu_state(slot, src),
            14 => self.set_fmu_state(slot, src, false),
            15 => self.free_fmu_state(slot, src),
            16 => self.serialize(slot, src),
            17 => self.deserialize(slot, src, false),
            18 => self.set_debug_logging(slot, src),
            19 => self.get_status(slot, src),
            20 => self.unprovided(slot, src),
            _ => self.null_component(src),
        }
    }

    /// What a well-behaved master would do next in this phase.
    pub(super) fn progress(&mut self, slot: usize, src: &mut impl Source) -> Result<(), Violation> {
        let has_states = !self.tracked(slot).states.is_empty();
        match self.phase(slot) {
            Phase::Instantiated => match src.below(4) {
                0 => self.set_values(slot, src, true),
                1 => self.setup_experiment(slot, src, true),
                _ => self.lifecycle(slot, Function::EnterInitializationMode),
            },
            Phase::InitializationMode => {
                if src.chance(30) {
                    self.set_values(slot, src, true)
                } else {
                    self.lifecycle(slot, Function::ExitInitializationMode)
                }
            }
            Phase::StepComplete => match src.below(10) {
                0..=2 => self.set_values(slot, src, true),
                3 if self.tracked(slot).states.len() < 6 => self.get_fmu_state(slot, src),
                4 => self.serialize(slot, src),
                5 if !self.blobs.is_empty() => self.deserialize(slot, src, true),
                _ => self.do_step(slot, src, true),
            },
            Phase::StepFailed | Phase::Terminated | Phase::Error
                if has_states && src.chance(70) =>
            {
                self.set_fmu_state(slot, src, true)
            }
            Phase::Fatal => {
                self.free(slot);
                Ok(())
            }
            _ => self.lifecycle(slot, Function::Reset),
        }
    }

    /// The end of a sequence: every live instance must recover through fmi2Reset and run
    /// again; then it is freed.
    pub fn finish(mut self) -> Result<Stats, Violation> {
        for slot in 0..2 {
            if self.slots[slot].as_ref().is_none_or(|t| t.run.phase == Phase::Fatal) {
                self.free(slot);
                continue;
            }
            self.lifecycle(slot, Function::Reset)?;
            let t = self.tracked(slot);
            let h = self.fmu.md.default_step.unwrap_or(1e-3);
            let start = self.fmu.md.default_start;
            let statuses = [
                t.inst.setup(None, start, None),
                t.inst.enter(),
                t.inst.exit(),
                t.inst.step(start, h),
                t.inst.step(start + h, h),
                t.inst.step(start + 2.0 * h, h),
            ];
            let (s, values) = t.inst.get_reals(&self.fmu.md.all(BaseType::Real));
            let log = t.inst.log().all();
            if statuses.iter().any(|&s| s > fmi2Warning)
                || s != fmi2OK
                || values.iter().any(|x| !x.is_finite())
            {
                let n = log.len();
                return Err(self.violation(
                    format!(
                        "the instance did not recover after fmi2Reset: statuses {:?}, read {}, values {values:?}",
                        statuses.map(status_name),
                        status_name(s)
                    ),
                    log[n.saturating_sub(10)..].to_vec(),
                ));
            }
            self.stats.recoveries += 1;
            self.free(slot);
        }
        self.stats.sequences += 1;
        Ok(self.stats)
    }
}
