//! The FMI 3.0 part of [`crate::fuzz::Master`]: the checked call that every fmi3 call goes
//! through (status, log lines, unchanged values after a refusal), the reads the oracle
//! makes, and the sequence loop: one random call, the next step of a well-behaved master,
//! and the recovery check at the end.

use super::oracle::{Expect, Function, State, Stats, Violation, allowed, severity};
use crate::fmi3::Fmi3;
use crate::fmi3::Ty;
use crate::fmi3::types::*;
use crate::fuzz::Master;
use crate::instance::Instance;
use crate::instance::Record;
use crate::md::Variable;
use crate::source::Source;

impl Master<Fmi3> {
    pub(super) fn state(&self, slot: usize) -> State {
        self.tracked(slot).run.state
    }

    /// Checks the lines one call logged: a declared category, a message, none more severe
    /// than the status returned, none below fmi3Error in a category that is off (`on`: the
    /// categories switched on, in the order of the modelDescription; an instance's own for a
    /// call on it), and a line of that status where one is required.
    pub(super) fn check_lines(
        &self,
        slot: Option<usize>,
        on: &[bool],
        status: fmi3Status,
        lines: &[Record],
    ) -> Result<(), String> {
        let cats = &self.fmu.md.log_categories;
        for r in lines {
            let Some(k) = cats.iter().position(|c| *c == r.category) else {
                return Err(format!("logged under the undeclared category {:?}", r.category));
            };
            // FMI 3.0 §2.3.1: logMessage "must only be called for log categories that were
            // enabled by calls to fmi3SetDebugLogging or via loggingOn = fmi3True", except for
            // errors.
            if severity(r.status) < severity(fmi3Error) && !on.get(k).copied().unwrap_or(false) {
                return Err(format!(
                    "logged a line of status {} under {:?}, a category that is off",
                    status_name(r.status),
                    r.category
                ));
            }
            if r.message.is_empty() {
                return Err("logged an empty message".into());
            }
            if severity(r.status) > severity(status) {
                return Err(format!(
                    "logged a line of status {} but returned {}",
                    status_name(r.status),
                    status_name(status)
                ));
            }
        }
        let required = slot.is_some_and(|s| self.line_required(s, status));
        if required && !lines.iter().any(|r| r.status == status) {
            return Err(format!(
                "returned {} without logging a line of that status",
                status_name(status)
            ));
        }
        Ok(())
    }

    /// Runs one call on the instance in `slot` and checks status and log against `expect`;
    /// a refused call (and a setter's fmi3Error) must leave every value as it was.
    pub(super) fn call(
        &mut self,
        slot: usize,
        what: String,
        expect: Expect,
        f: impl FnOnce(&Instance<Fmi3>) -> fmi3Status,
    ) -> Result<fmi3Status, Violation> {
        self.note(format!("[{slot}] {what}"));
        let may_refuse = matches!(expect, Expect::Refused | Expect::SetOrRefused);
        let unchanged = if may_refuse && allowed(Function::Get, self.state(slot)) {
            self.snapshot(slot)?
        } else {
            None
        };
        let (status, new) = {
            let t = self.tracked(slot);
            let before = t.inst.log().len();
            let status = f(&t.inst);
            (status, t.inst.log().since(before))
        };
        self.stats.calls += 1;
        self.count_status(status);
        let fail = |m: &Master<Fmi3>, why: String| {
            Err(m.violation(format!("[{slot}] {what}: {why}"), new.clone()))
        };
        if let Err(why) = self.meets(expect, status) {
            return fail(self, why);
        }
        let on = self.tracked(slot).logging.clone();
        if let Err(why) = self.check_lines(Some(slot), &on, status, &new) {
            return fail(self, why);
        }
        // A call the table allows must not be refused for the state it is in (the
        // runtime's message for that is "<function> called in state <State>").
        if !matches!(expect, Expect::Refused)
            && status == fmi3Error
            && let Some(r) = new.iter().find(|r| r.message.contains(" called in state "))
        {
            return fail(
                self,
                format!(
                    "allowed in {:?} by the state table, refused: {}",
                    self.state(slot),
                    r.message
                ),
            );
        }
        if let Some(before) = unchanged
            && (status == fmi3Error || matches!(expect, Expect::Refused))
            && let Some(after) = self.snapshot(slot)?
            && after != before
        {
            let changed = self.changed(&before, &after);
            return fail(self, format!("was refused but changed values: {changed:?}"));
        }
        Ok(status)
    }

    /// A call refused for one reason only, a boolean byte other than 0 or 1: one of its
    /// error lines (`lines`, what the call logged) must name the argument.
    pub(super) fn check_named(
        &self,
        lines: &[Record],
        argument: &str,
        what: &str,
    ) -> Result<(), Violation> {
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

    /// The name and type of every element of a snapshot, in its order.
    pub(super) fn element_names(&self) -> Vec<(String, Ty)> {
        let md = &self.fmu.md;
        let mut out = Vec::new();
        for ty in [Ty::Float64, Ty::Int32, Ty::Boolean] {
            for v in md.of_type(ty) {
                for k in 0..v.count() {
                    let name =
                        if v.dims.is_empty() { v.name.clone() } else { format!("{}[{k}]", v.name) };
                    out.push((name, ty));
                }
            }
        }
        out
    }

    /// The elements whose values differ between two snapshots, with before and after.
    pub(super) fn changed(&self, before: &[u64], after: &[u64]) -> Vec<String> {
        self.element_names()
            .iter()
            .zip(before.iter().zip(after))
            .filter(|(_, (a, b))| a != b)
            .map(|((name, ty), (&a, &b))| match ty {
                Ty::Float64 => {
                    format!("{name}: {:e} -> {:e}", f64::from_bits(a), f64::from_bits(b))
                }
                _ => format!("{name}: {} -> {}", a as u32 as i32, b as u32 as i32),
            })
            .collect()
    }

    /// A model failure (fmi3Error from a call with valid arguments) puts the instance into
    /// Error.
    pub(super) fn after_model_call(&mut self, slot: usize, status: fmi3Status) {
        if status == fmi3Error {
            self.stats.model_errors += 1;
            self.tracked_mut(slot).run.state = State::Error;
        }
    }

    // --- reads of every value -------------------------------------------------------------

    /// Every Float64, Int32 and Boolean value as bits, when values are readable (`None` if
    /// not). Every read must succeed; Float64s must be finite and Booleans 0 or 1.
    pub(super) fn snapshot(&mut self, slot: usize) -> Result<Option<Vec<u64>>, Violation> {
        if !allowed(Function::Get, self.state(slot)) {
            return Ok(None);
        }
        let t = self.tracked(slot);
        let before = t.inst.log().len();
        match t.inst.snapshot() {
            Ok(bits) => {
                self.check_values(&bits)?;
                Ok(Some(bits))
            }
            Err(statuses) => {
                let new = t.inst.log().since(before);
                Err(self.violation(
                    format!(
                        "reading every value (valid arguments) returned {:?}",
                        statuses.map(status_name)
                    ),
                    new,
                ))
            }
        }
    }

    /// Float64s finite, Booleans 0 or 1, in a snapshot.
    fn check_values(&self, bits: &[u64]) -> Result<(), Violation> {
        for ((name, ty), &b) in self.element_names().iter().zip(bits) {
            let bad = match ty {
                Ty::Float64 => !f64::from_bits(b).is_finite(),
                Ty::Boolean => b > 1,
                _ => false,
            };
            if bad {
                let shown = if *ty == Ty::Float64 {
                    format!("{:e}", f64::from_bits(b))
                } else {
                    b.to_string()
                };
                return Err(self.violation(
                    format!("a read with fmi3OK gave {name} = {shown} (not finite / not 0 or 1)"),
                    Vec::new(),
                ));
            }
        }
        Ok(())
    }

    /// After a call that may change values: if values can be read, every one is checked.
    pub(super) fn check_values_now(&mut self, slot: usize) -> Result<(), Violation> {
        self.snapshot(slot).map(|_| ())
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
            2 | 3 => self.enter_initialization_mode(slot, src, false),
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
            19 | 20 => self.not_provided(slot, src),
            _ => self.null_instance(src),
        }
    }

    /// What a well-behaved master would do next in this state.
    pub(super) fn progress(&mut self, slot: usize, src: &mut impl Source) -> Result<(), Violation> {
        let t = self.tracked(slot);
        let has_states = !t.states.is_empty();
        let terminal = t.run.terminal;
        match t.run.state {
            State::Instantiated => match src.below(3) {
                0 => self.set_values(slot, src, true),
                _ => self.enter_initialization_mode(slot, src, true),
            },
            State::InitializationMode => {
                if src.chance(30) {
                    self.set_values(slot, src, true)
                } else {
                    self.lifecycle(slot, Function::ExitInitializationMode)
                }
            }
            State::StepMode if terminal => {
                if has_states && src.chance(50) {
                    self.set_fmu_state(slot, src, true)
                } else {
                    self.lifecycle(slot, Function::Terminate)
                }
            }
            State::StepMode => match src.below(10) {
                0..=2 => self.set_values(slot, src, true),
                3 if self.tracked(slot).states.len() < 6 => self.get_fmu_state(slot, src),
                4 => self.serialize(slot, src),
                5 if !self.blobs.is_empty() => self.deserialize(slot, src, true),
                _ => self.do_step(slot, src, true),
            },
            State::Terminated | State::Error if has_states && src.chance(70) => {
                self.set_fmu_state(slot, src, true)
            }
            _ => self.lifecycle(slot, Function::Reset),
        }
    }

    /// The end of a sequence: every live instance must recover through fmi3Reset and run
    /// again (initialization, three steps, every value readable and finite); then it is
    /// freed.
    pub fn finish(mut self) -> Result<Stats, Violation> {
        for slot in 0..2 {
            if self.slots[slot].is_none() {
                continue;
            }
            self.lifecycle(slot, Function::Reset)?;
            let t = self.tracked(slot);
            let h = self.fmu.md.default_step.unwrap_or(1e-3);
            let start = self.fmu.md.default_start;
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
                let n: usize = self.fmu.md.of_type(Ty::Float64).map(Variable::count).sum();
                bits[..n].iter().all(|&b| f64::from_bits(b).is_finite())
            });
            if statuses.iter().any(|&s| s > fmi3Warning) || !finite {
                let log = t.inst.log().since(before);
                return Err(self.violation(
                    format!(
                        "[{slot}] the instance did not recover after fmi3Reset: statuses {:?}, \
                         lastSuccessfulTime {last:?}, read {:?}",
                        statuses.iter().map(|&s| status_name(s)).collect::<Vec<_>>(),
                        snapshot.err().map(|e| e.map(status_name))
                    ),
                    log[log.len().saturating_sub(10)..].to_vec(),
                ));
            }
            self.stats.recoveries += 1;
            self.free(slot);
        }
        self.stats.sequences += 1;
        Ok(self.stats)
    }
}
