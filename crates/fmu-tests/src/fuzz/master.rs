//! The [`Master`] both versions share: two instance slots with what the master knows about
//! each ([`Tracked`]), the trace of the last calls, the FMU-state pointers it hands out
//! (own, foreign, stale, made-up) and the serialized states it keeps; the checked call that
//! every call on an instance goes through (status, log lines, unchanged values after a
//! refusal), the life cycle without arguments, and the sequence loop: one random call, the
//! next step of a well-behaved master ([`Hostile::progress`]), and the recovery check at
//! the end. The version's own calls are in [`super::fmi2`] and [`super::fmi3`].

use super::rules::{TOLERANCES, communication_step, experiment_is_valid, tolerance_is_taken};
use super::values::CStrings;
use super::{Belief, Checked, Expect, Function, Hostile, OK_ONLY, Stats, Violation, severity};
use crate::cases::Case;
use crate::fmu::{Fmu, Handle};
use crate::instance::{Instance, LogBook, Record};
use crate::md::Variable;
use crate::source::Source;

/// One instance and what the master knows about it.
pub struct Tracked<V: Hostile> {
    pub(crate) inst: Instance<V>,
    pub(crate) run: V::Run,
    /// Whether the instance has a logger (fmi3InstantiateCoSimulation may get NULL; an
    /// FMI 2.0 instance always has one).
    pub(crate) has_logger: bool,
    /// Which log categories (in the order of the modelDescription) are switched on.
    pub(crate) logging: Vec<bool>,
    /// The FMU states this instance owns, with the state each one holds.
    pub(crate) states: Vec<(usize, V::Run)>,
}

/// A hostile master working on one FMU of version `V`.
pub struct Master<V: Hostile> {
    pub(crate) fmu: &'static Fmu<V>,
    pub(crate) case: &'static Case<V>,
    pub(crate) slots: [Option<Tracked<V>>; 2],
    /// FMU-state pointers that were freed (directly or with their instance).
    pub(crate) stale: Vec<usize>,
    /// Serialized states, with what they hold.
    pub(crate) blobs: Vec<(Vec<u8>, V::Run)>,
    pub(crate) trace: Vec<String>,
    pub stats: Stats,
    /// Real (Float64) inputs and parameters, for the well-behaved part of the sequence.
    pub(crate) settable: Vec<&'static Variable<V>>,
    /// Print every call to stderr (`CFT_FUZZ_ECHO=1`), to follow a sequence.
    pub(crate) echo: bool,
    /// Count non-finite Reals instead of failing (`CFT_FUZZ_TOLERATE_NON_FINITE=1`), to
    /// look for other kinds of violations behind a known one (the FMI 2.0 `survey`
    /// command).
    pub(crate) tolerate_non_finite: bool,
}

const TRACE_LEN: usize = 40;

const GARBAGE_POINTERS: [usize; 4] = [1, 8, 0xd_eadb_eef0, usize::MAX - 7];

/// How a pointer argument for an FMU state is chosen.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Pointer {
    Null,
    Own,
    Other,
    Stale,
    Garbage,
}

impl<V: Hostile> Master<V> {
    pub fn new(fmu: &'static Fmu<V>, case: &'static Case<V>) -> Self {
        let settable = fmu
            .md
            .of_type(V::FLOAT)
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
            settable,
            echo: std::env::var_os("CFT_FUZZ_ECHO").is_some(),
            tolerate_non_finite: std::env::var_os("CFT_FUZZ_TOLERATE_NON_FINITE").is_some(),
        }
    }

    pub(crate) fn note(&mut self, what: String) {
        if self.echo {
            eprintln!("{what}");
        }
        if self.trace.len() == TRACE_LEN {
            self.trace.remove(0);
        }
        self.trace.push(what);
    }

    pub(crate) fn violation(&self, what: String, log: Vec<Record>) -> Violation {
        Violation { what, trace: self.trace.clone(), log, status_name: V::status_name }
    }

    pub(crate) fn tracked(&self, slot: usize) -> &Tracked<V> {
        self.slots[slot].as_ref().expect("the slot is occupied")
    }

    pub(crate) fn tracked_mut(&mut self, slot: usize) -> &mut Tracked<V> {
        self.slots[slot].as_mut().expect("the slot is occupied")
    }

    /// Frees the instance in `slot` (if occupied): exactly once, by dropping its
    /// [`Instance`]; its FMU states become stale pointers.
    pub(crate) fn free(&mut self, slot: usize) {
        if let Some(t) = self.slots[slot].take() {
            self.note(format!("[{slot}] {}", V::symbol("free_instance")));
            self.stats.calls += 1;
            self.stale.extend(t.states.iter().map(|(p, _)| *p));
            drop(t);
        }
    }

    /// Counts a returned status (one the version defines).
    pub(crate) fn count_status(&mut self, status: u32) {
        if let Some(n) = self.stats.statuses[..V::STATUS.names.len()].get_mut(status as usize) {
            *n += 1;
        }
    }

    /// Does `status` meet `expect`? Counts a predicted refusal; `Err` says why not.
    pub(crate) fn meets(&mut self, expect: Expect, status: u32) -> Result<(), String> {
        let name = V::status_name;
        match expect {
            Expect::Refused => {
                self.stats.refused += 1;
                if status != V::ERROR {
                    return Err(format!(
                        "must be refused with {}, returned {}",
                        name(V::ERROR),
                        name(status)
                    ));
                }
            }
            Expect::SetOrRefused => {
                if ![V::OK, V::WARNING, V::ERROR].contains(&status) {
                    return Err(format!(
                        "a setter returned {}: expected {}, {}, or {} that changes nothing",
                        name(status),
                        name(V::OK),
                        name(V::WARNING),
                        name(V::ERROR)
                    ));
                }
            }
            Expect::Done(ok) => {
                if !ok.contains(&status) {
                    return Err(format!(
                        "returned {}, expected one of {:?}",
                        name(status),
                        super::names::<V>(ok)
                    ));
                }
            }
        }
        Ok(())
    }

    /// May `f` be called where the instance in `slot` is (the version's state table)?
    pub(crate) fn allows(&self, slot: usize, f: Function) -> bool {
        (V::STATE_TABLE)(f, &self.tracked(slot).run)
    }

    /// Runs one call on the instance in `slot` (`what` describes it) and checks status and
    /// log against `expect`; a refused call (and a setter's Error) must leave every value as
    /// it was, and a call the state table allows must not be refused for the state it is
    /// in.
    pub(crate) fn call(
        &mut self,
        slot: usize,
        what: String,
        expect: Expect,
        f: impl FnOnce(&Instance<V>) -> u32,
    ) -> Result<u32, Violation> {
        self.note(format!("[{slot}] {what}"));
        let may_refuse = matches!(expect, Expect::Refused | Expect::SetOrRefused);
        let unchanged = if may_refuse { V::snapshot(self, slot)? } else { None };
        let (status, new) = {
            let t = self.tracked(slot);
            let before = t.inst.log().len();
            let status = f(&t.inst);
            (status, t.inst.log().since(before))
        };
        self.stats.calls += 1;
        self.count_status(status);
        let fail = |m: &Master<V>, why: String| {
            Err(m.violation(format!("[{slot}] {what}: {why}"), new.clone()))
        };
        if let Err(why) = self.meets(expect, status) {
            return fail(self, why);
        }
        let t = self.tracked(slot);
        if let Err(why) = self.check_lines(&t.logging, t.inst.name(), status, &new) {
            return fail(self, why);
        }
        if self.line_required(slot, status) && !new.iter().any(|r| r.status == status) {
            return fail(
                self,
                format!(
                    "returned {} without logging a line of that status",
                    V::status_name(status)
                ),
            );
        }
        // The runtime's message for a refusal by its state machine is "<function> called in
        // state <State>".
        if !matches!(expect, Expect::Refused)
            && status == V::ERROR
            && let Some(r) = new.iter().find(|r| r.message.contains(" called in state "))
        {
            let run = self.tracked(slot).run;
            return fail(
                self,
                format!("allowed in {run:?} by the state table, refused: {}", r.message),
            );
        }
        if let Some(before) = unchanged
            && (status == V::ERROR || matches!(expect, Expect::Refused))
            && let Some(after) = V::snapshot(self, slot)?
            && after != before
        {
            let changed = self.changed(&before, &after);
            return fail(self, format!("was refused but changed values: {changed:?}"));
        }
        Ok(status)
    }

    /// Checks the lines one call logged: the instance's name (`name`; an FMI 3.0 logger is
    /// given none), a declared category, a message, none more severe than the status
    /// returned, and none below Error in a category that is off (`on`: the categories
    /// switched on, in the order of the modelDescription). FMI 2.0 §2.1.5: "logger should
    /// only be called for log categories that were enabled"; FMI 3.0 §2.3.1 alike; errors
    /// are always sent.
    pub(crate) fn check_lines(
        &self,
        on: &[bool],
        name: &str,
        status: u32,
        lines: &[Record],
    ) -> Result<(), String> {
        let cats = &self.fmu.md.log_categories;
        let named = V::status_name;
        for r in lines {
            if r.instance != name {
                return Err(format!(
                    "logged under the instance name {:?}, not {name:?}",
                    r.instance
                ));
            }
            let Some(k) = cats.iter().position(|c| *c == r.category) else {
                return Err(format!("logged under the undeclared category {:?}", r.category));
            };
            if severity(r.status) < severity(V::ERROR) && !on.get(k).copied().unwrap_or(false) {
                return Err(format!(
                    "logged a line of status {} under {:?}, a category that is off",
                    named(r.status),
                    r.category
                ));
            }
            if r.message.is_empty() {
                return Err("logged an empty message".into());
            }
            if severity(r.status) > severity(status) {
                return Err(format!(
                    "logged a line of status {} but returned {}",
                    named(r.status),
                    named(status)
                ));
            }
        }
        Ok(())
    }

    /// The name and type of every element of a snapshot ([`Hostile::snapshot`]), in its
    /// order.
    pub(crate) fn element_names(&self) -> Vec<(String, V::Type)> {
        let mut out = Vec::new();
        for ty in [V::FLOAT, V::INTEGER, V::BOOLEAN] {
            for v in self.fmu.md.of_type(ty) {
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
    pub(crate) fn changed(&self, before: &[u64], after: &[u64]) -> Vec<String> {
        self.element_names()
            .iter()
            .zip(before.iter().zip(after))
            .filter(|(_, (a, b))| a != b)
            .map(|((name, ty), (&a, &b))| {
                if *ty == V::FLOAT {
                    format!("{name}: {:e} -> {:e}", f64::from_bits(a), f64::from_bits(b))
                } else {
                    format!("{name}: {} -> {}", a as u32 as i32, b as u32 as i32)
                }
            })
            .collect()
    }

    /// A model failure (Error, or FMI 2.0's Fatal, from a call with valid arguments) moves
    /// the instance into the version's Error (Fatal) state; an Error counts.
    pub(crate) fn after_model_call(&mut self, slot: usize, status: u32) {
        if status == V::ERROR {
            self.stats.model_errors += 1;
        }
        V::after_failure(&mut self.tracked_mut(slot).run, status);
    }

    pub(crate) fn category_on(&self, slot: usize, name: &str) -> bool {
        let t = self.tracked(slot);
        self.fmu.md.log_categories.iter().zip(&t.logging).any(|(c, &on)| c == name && on)
    }

    /// Is a line of `status` required in the log? (Error and Fatal always, Warning and
    /// Discard while their categories are on; nothing without a logger.)
    pub(crate) fn line_required(&self, slot: usize, status: u32) -> bool {
        if !self.tracked(slot).has_logger {
            return false;
        }
        match status {
            3 | 4 => true,
            1 => self.category_on(slot, "logStatusWarning"),
            2 => self.category_on(slot, "logStatusDiscard"),
            _ => false,
        }
    }

    // --- FMU-state pointers -------------------------------------------------------------

    pub(crate) fn pointer(&self, slot: usize, src: &mut impl Source, choice: Pointer) -> usize {
        let own = &self.tracked(slot).states;
        let other = self.slots[1 - slot].as_ref().map(|t| &t.states);
        match choice {
            Pointer::Null => 0,
            Pointer::Own if !own.is_empty() => own[src.below(own.len())].0,
            Pointer::Other if other.is_some_and(|o| !o.is_empty()) => {
                let o = other.expect("checked");
                o[src.below(o.len())].0
            }
            Pointer::Stale if !self.stale.is_empty() => {
                let p = self.stale[src.below(self.stale.len())];
                // The allocator may have given a freed state's address to a new state (of
                // either slot), which makes it no longer stale. Whether it did depends on the
                // heap's history (the other threads of the process), not on the seed, so a
                // made-up pointer, refused alike, stands in: a seed gives one sequence.
                if self.is_live(p) { GARBAGE_POINTERS[0] } else { p }
            }
            Pointer::Garbage => src.pick(&GARBAGE_POINTERS),
            _ => 0,
        }
    }

    pub(crate) fn pick_pointer(
        &self,
        slot: usize,
        src: &mut impl Source,
        null_weight: usize,
    ) -> usize {
        let choice = if src.chance(null_weight) {
            Pointer::Null
        } else {
            src.pick(&[
                Pointer::Own,
                Pointer::Own,
                Pointer::Own,
                Pointer::Other,
                Pointer::Stale,
                Pointer::Garbage,
            ])
        };
        self.pointer(slot, src, choice)
    }

    /// Whether `p` is a state one of the slots owns now.
    fn is_live(&self, p: usize) -> bool {
        self.slots.iter().flatten().any(|t| t.states.iter().any(|(q, _)| *q == p))
    }

    /// What the state `p` holds, if it is one of the instance's own.
    pub(crate) fn owned(&self, slot: usize, p: usize) -> Option<V::Run> {
        self.tracked(slot).states.iter().find(|(q, _)| *q == p).map(|(_, r)| *r)
    }

    // --- instantiation ------------------------------------------------------------------

    /// The instantiation tokens (FMI 2.0: GUIDs) a hostile master sends: the right one first,
    /// then one with a digit changed, NULL, an empty one, and one that is not UTF-8.
    pub(crate) fn hostile_tokens(&self) -> Vec<Option<Vec<u8>>> {
        let token = self.fmu.md.token.as_bytes();
        let mut wrong = token.to_vec();
        if let Some(b) = wrong.get_mut(3) {
            *b = if *b == b'0' { b'1' } else { b'0' };
        }
        vec![Some(token.to_vec()), Some(wrong), None, Some(Vec::new()), Some(b"\xff\xfe{".to_vec())]
    }

    /// An instantiation with invalid arguments (`what`) returned `c`: it must be NULL, with
    /// an error logged (`log`) where there is a `logger` to tell.
    pub(crate) fn check_refused_instantiation(
        &self,
        what: &str,
        c: Handle,
        log: &[Record],
        logger: bool,
    ) -> Checked {
        if !c.is_null() {
            // Freed, so that the violation leaks nothing.
            // SAFETY: a live instance that nobody else holds.
            unsafe { (V::common(&self.fmu.api).free_instance)(c) };
            return Err(self.violation(
                format!("{what}: invalid arguments, yet an instance was created"),
                log.to_vec(),
            ));
        }
        if logger && !log.iter().any(|r| r.status == V::ERROR) {
            return Err(
                self.violation(format!("{what}: refused without logging an error"), log.to_vec())
            );
        }
        Ok(())
    }

    /// An instantiation with valid arguments (`what`) returned `c`, whose logger records
    /// into `book`: an instance (named `name` in its log lines) that logged nothing above
    /// Warning nor in a category that is off (`logging`: those switched on), in a new
    /// [`Tracked`] at the default start.
    ///
    /// # Safety
    /// `c` is NULL or a live instance of this FMU whose logger records into `book`, and
    /// nobody else frees it.
    pub(crate) unsafe fn adopt(
        &mut self,
        what: &str,
        c: Handle,
        book: Box<LogBook>,
        name: String,
        has_logger: bool,
        logging: Vec<bool>,
    ) -> Result<Tracked<V>, Violation> {
        let log = book.all();
        if c.is_null() {
            return Err(self.violation(format!("{what}: valid arguments, yet no instance"), log));
        }
        if let Err(why) = self.check_lines(&logging, &name, V::WARNING, &log) {
            // SAFETY: as the caller promised.
            unsafe { (V::common(&self.fmu.api).free_instance)(c) };
            return Err(self.violation(format!("{what}: succeeded but {why}"), log));
        }
        self.stats.instantiations += 1;
        // SAFETY: as the caller promised; only the `Instance` frees it now.
        let inst = unsafe { Instance::adopt(self.fmu, c, book, name) };
        let run = V::Run::fresh(self.fmu.md.default_start);
        Ok(Tracked { inst, run, has_logger, logging, states: Vec::new() })
    }

    // --- the life cycle without arguments -----------------------------------------------

    /// Exit initialization mode, terminate, reset (and the version's own calls without
    /// arguments, such as fmi2EnterInitializationMode).
    pub(crate) fn lifecycle(&mut self, slot: usize, which: Function) -> Checked {
        let legal = self.allows(slot, which);
        let expect =
            if legal { Expect::Done(V::lifecycle_outcomes(which)) } else { Expect::Refused };
        let s = self.call(slot, format!("{which:?}"), expect, |i| V::lifecycle_call(i, which))?;
        if !legal {
            return Ok(());
        }
        if s <= V::WARNING {
            let fresh = V::Run::fresh(self.fmu.md.default_start);
            V::after_lifecycle(&mut self.tracked_mut(slot).run, which, fresh);
        }
        self.after_model_call(slot, s);
        V::check_now(self, slot)
    }

    /// The experiment of fmi2SetupExperiment or fmi3EnterInitializationMode, hostile unless
    /// `good`: tolerance, start time and stop time (drawn in this order).
    pub(crate) fn draw_experiment(
        &self,
        src: &mut impl Source,
        good: bool,
    ) -> (Option<f64>, f64, Option<f64>) {
        let tolerance = if good || src.chance(50) { None } else { Some(src.pick(&TOLERANCES)) };
        let start = if good || src.chance(60) {
            self.fmu.md.default_start
        } else {
            src.pick(V::START_TIMES)
        };
        let stop =
            if good || src.chance(50) { None } else { Some(start + src.pick(V::STOP_OFFSETS)) };
        (tolerance, start, stop)
    }

    /// The call that takes the experiment ([`Hostile::EXPERIMENT`]) with an experiment drawn
    /// by [`Master::draw_experiment`] and its defined flags ([`Hostile::defined_flag`]; a
    /// flag of 0 hides its value, whatever it is). Refused unless the state table allows
    /// it, the FMU takes the experiment, and the flags are 0 or 1; accepted, the experiment
    /// is the instance's. Returns the flags, whether the state table allowed the call, and
    /// the length of the instance's log before it (for a version's checks of the refusal).
    pub(crate) fn experiment(
        &mut self,
        slot: usize,
        src: &mut impl Source,
        good: bool,
    ) -> Result<([i32; 2], bool, usize), Violation> {
        let (tolerance, start, stop) = self.draw_experiment(src, good);
        let defined =
            [tolerance.is_some(), stop.is_some()].map(|is| V::defined_flag(src, good, is));
        let tolerance_seen = tolerance.filter(|_| defined[0] != 0);
        let stop_seen = stop.filter(|_| defined[1] != 0);
        let invalid = !self.takes_experiment(start, stop_seen, tolerance_seen)
            || defined.iter().any(|d| !matches!(d, 0 | 1));
        let (row, field) = V::EXPERIMENT;
        let legal = self.allows(slot, row);
        let expect = if !legal || invalid {
            Expect::Refused
        } else {
            Expect::Done(V::lifecycle_outcomes(row))
        };
        let before = self.tracked(slot).inst.log().len();
        let [tolerance_defined, stop_defined] = defined;
        let what = format!(
            "{}(tol={tolerance:?} defined={tolerance_defined}, start={start}, stop={stop:?} \
             defined={stop_defined})",
            V::symbol(field)
        );
        let (t, e) = (tolerance.unwrap_or(0.0), stop.unwrap_or(0.0));
        let s = self.call(slot, what, expect, |i| V::experiment_call(i, defined, t, start, e))?;
        if matches!(expect, Expect::Done(_)) {
            if s <= V::WARNING {
                V::take_experiment(&mut self.tracked_mut(slot).run, start, stop_seen);
            }
            self.after_model_call(slot, s);
        }
        V::check_now(self, slot)?;
        Ok((defined, legal, before))
    }

    /// Does the FMU take this experiment? A valid one ([`super::experiment_is_valid`]) whose
    /// tolerance it can take ([`super::tolerance_is_taken`], after its `rel_tol`).
    pub(crate) fn takes_experiment(
        &self,
        start: f64,
        stop: Option<f64>,
        tolerance: Option<f64>,
    ) -> bool {
        let rel_tol = self.fmu.md.variables.iter().find(|v| v.name == "rel_tol");
        experiment_is_valid(start, stop, tolerance)
            && tolerance_is_taken(rel_tol.map(|v| (v.min, v.max)), tolerance)
    }

    /// `n` category names for SetDebugLogging: mostly declared ones, sometimes NULL or one of
    /// `odd`.
    pub(crate) fn draw_categories(
        &self,
        src: &mut impl Source,
        n: usize,
        odd: &[&[u8]],
    ) -> Vec<Option<Vec<u8>>> {
        let cats = &self.fmu.md.log_categories;
        (0..n)
            .map(|_| match src.below(20) {
                0 => None,
                k if k <= odd.len() => Some(odd[k - 1].to_vec()),
                _ => Some(cats[src.below(cats.len())].clone().into_bytes()),
            })
            .collect()
    }

    /// fmi2SetDebugLogging or fmi3SetDebugLogging ([`Hostile::debug_logging_call`]) with
    /// `on` and the category names `names` (passed as a NULL array if `null_array`): refused
    /// for a byte other than 0 or 1, a NULL, unknown or non-UTF-8 name, or a NULL array;
    /// accepted, the categories named (every one if none is) are switched on or off. Returns
    /// the length of the instance's log before the call if it was refused for the byte
    /// alone (for a version's check of the message).
    pub(crate) fn debug_logging(
        &mut self,
        slot: usize,
        on: i32,
        names: &[Option<Vec<u8>>],
        null_array: bool,
    ) -> Result<Option<usize>, Violation> {
        let cats = &self.fmu.md.log_categories;
        let c_names = CStrings::new(names.iter().map(|n| n.as_deref()));
        let listed: Vec<Option<String>> = names
            .iter()
            .map(|n| n.as_ref().map(|n| String::from_utf8_lossy(n).into_owned()))
            .collect();
        let unknown = listed.iter().any(|l| l.as_ref().is_none_or(|l| !cats.contains(l)));
        let byte = !matches!(on, 0 | 1);
        let legal = self.allows(slot, Function::SetDebugLogging);
        let expect = if legal && !(null_array || byte || unknown) {
            Expect::Done(OK_ONLY)
        } else {
            Expect::Refused
        };
        let before = self.tracked(slot).inst.log().len();
        let what = format!(
            "{}(on={on}, {listed:?}, null_array={null_array})",
            V::symbol("set_debug_logging")
        );
        let call = |i: &Instance<V>| V::set_logging(i, on, &c_names, null_array);
        let s = self.call(slot, what, expect, call)?;
        if s == V::OK {
            let cats = &self.fmu.md.log_categories;
            let t = self.slots[slot].as_mut().expect("the slot is occupied");
            for (c, flag) in cats.iter().zip(t.logging.iter_mut()) {
                if listed.is_empty() || listed.iter().any(|l| l.as_deref() == Some(c.as_str())) {
                    *flag = on != 0;
                }
            }
        }
        Ok((byte && !null_array && !unknown).then_some(before))
    }

    /// The communication point and step size of a step from `now` (the instance started at
    /// `start`): the default step if `good`, else now and then hostile
    /// ([`super::communication_step`]).
    pub(crate) fn draw_step(
        &self,
        src: &mut impl Source,
        now: f64,
        start: f64,
        good: bool,
    ) -> (f64, f64) {
        let default_h = self.fmu.md.default_step.unwrap_or(1e-3);
        communication_step(src, now, start, default_h, good)
    }

    // --- NULL instances -------------------------------------------------------------------

    /// How many lines each live instance has logged (to show that a call with a NULL
    /// instance logged nothing).
    pub(crate) fn log_lengths(&self) -> Vec<usize> {
        self.slots.iter().flatten().map(|t| t.inst.log().len()).collect()
    }

    /// Function `which` called with a NULL instance (`handle`: what the version calls it)
    /// returned `status`: Error, no out-argument written (`wrote`), and no line logged into
    /// an instance (`books`: [`Master::log_lengths`] before the call).
    pub(crate) fn check_null_call(
        &self,
        handle: &str,
        which: usize,
        status: u32,
        wrote: bool,
        books: &[usize],
    ) -> Checked {
        let what = format!("function #{which} with a NULL {handle}");
        let why = if status != V::ERROR {
            format!("returned {}", V::status_name(status))
        } else if wrote {
            "wrote an out-argument".to_string()
        } else if self.log_lengths() != books {
            "logged into an instance".to_string()
        } else {
            return Ok(());
        };
        Err(self.violation(format!("{what} {why}"), Vec::new()))
    }

    // --- the sequence ---------------------------------------------------------------------

    /// One call, chosen by `src` (the draws 2, 3 and 18 to 21 are the version's own,
    /// [`Hostile::own_call`]).
    pub fn step(&mut self, src: &mut impl Source) -> Checked {
        let slot = if src.chance(75) { 0 } else { 1 };
        if self.slots[slot].is_none() {
            let good = src.chance(80);
            return V::create(self, slot, src, good);
        }
        if src.chance(40) {
            return V::progress(self, slot, src);
        }
        match src.below(22) {
            0 => {
                let good = src.chance(20);
                V::create(self, slot, src, good)
            }
            1 => {
                self.free(slot);
                Ok(())
            }
            4 => self.lifecycle(slot, Function::ExitInitializationMode),
            5 => self.lifecycle(slot, Function::Terminate),
            6 => self.lifecycle(slot, Function::Reset),
            7 | 8 => V::get_values(self, slot, src),
            9 | 10 => V::set_values(self, slot, src, false),
            11 | 12 => V::do_step(self, slot, src, false),
            13 => self.get_fmu_state(slot, src),
            14 => self.set_fmu_state(slot, src, false),
            15 => self.free_fmu_state(slot, src),
            16 => self.serialize(slot, src),
            17 => self.deserialize(slot, src, false),
            which => V::own_call(self, slot, which, src),
        }
    }

    /// What a well-behaved master does in Step Mode (FMI 2.0: stepComplete): mostly steps,
    /// with inputs set, states taken and serialized, and serialized states restored.
    pub(crate) fn progress_in_step_mode(&mut self, slot: usize, src: &mut impl Source) -> Checked {
        match src.below(10) {
            0..=2 => V::set_values(self, slot, src, true),
            3 if self.tracked(slot).states.len() < 6 => self.get_fmu_state(slot, src),
            4 => self.serialize(slot, src),
            5 if !self.blobs.is_empty() => self.deserialize(slot, src, true),
            _ => V::do_step(self, slot, src, true),
        }
    }

    /// The end of a sequence: every live instance must recover through fmi2Reset/fmi3Reset
    /// and run again ([`Hostile::recover`]); then it is freed (a lost one at once).
    pub fn finish(mut self) -> Result<Stats, Violation> {
        for slot in 0..2 {
            if self.slots[slot].as_ref().is_none_or(|t| V::lost(&t.run)) {
                self.free(slot);
                continue;
            }
            self.lifecycle(slot, Function::Reset)?;
            V::recover(&mut self, slot)?;
            self.stats.recoveries += 1;
            self.free(slot);
        }
        self.stats.sequences += 1;
        Ok(self.stats)
    }
}

#[cfg(test)]
mod tests {
    use super::{Master, Pointer};
    use crate::cases::fmi2::PLANT;
    use crate::fuzz::Instantiation;
    use crate::source::Prng;

    /// The same seeds gave other statistics in one process of the test suite (CI): a freed
    /// FMU state's address, reused by the allocator for a new state, was offered as a
    /// stale pointer and accepted, depending on what other threads had allocated.
    #[test]
    fn a_freed_state_address_that_a_live_state_now_has_is_never_offered_as_stale() {
        let mut m = Master::new(PLANT.fmu(), &PLANT);
        let mut src = Prng::new(3);
        crate::fmi2::Fmi2::create(&mut m, 0, &mut src, true).expect("instantiated");
        for _ in 0..200 {
            if !m.tracked(0).states.is_empty() {
                break;
            }
            m.get_fmu_state(0, &mut src).expect("no violation");
        }
        let own = m.tracked(0).states.first().expect("a state was taken").0;
        // What the allocator does when it reuses the address of a freed state.
        m.stale.push(own);
        for _ in 0..50 {
            let p = m.pointer(0, &mut src, Pointer::Stale);
            assert!(p != own && m.owned(0, p).is_none(), "{p:#x} is live");
        }
    }
}
