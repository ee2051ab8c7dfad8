//! The [`Master`] both versions share: two instance slots with what the master knows about
//! each ([`Tracked`]), the trace of the last calls, the FMU-state pointers it hands out
//! (own, foreign, stale, made-up) and the serialized states it keeps. The checked call, the
//! calls themselves and the sequence loop are the version's (`impl Master<Fmi2>` in
//! [`super::fmi2`], `impl Master<Fmi3>` in [`super::fmi3`]).

use super::{Expect, Hostile, Stats, Violation};
use crate::cases::Case;
use crate::fmu::Fmu;
use crate::instance::{Instance, Record};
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
        if let Some(n) = self.stats.statuses[..V::STATUSES].get_mut(status as usize) {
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
}

#[cfg(test)]
mod tests {
    use super::{Master, Pointer};
    use crate::cases::fmi2::PLANT;
    use crate::fuzz::Hostile;
    use crate::source::Prng;

    /// The same seeds gave other statistics in one process of the test suite (CI): a freed
    /// FMU state's address, reused by the allocator for a new state, was offered as a
    /// stale pointer and accepted, depending on what other threads had allocated.
    #[test]
    fn a_freed_state_address_that_a_live_state_now_has_is_never_offered_as_stale() {
        let mut m = Master::new(PLANT.fmu(), &PLANT);
        let mut src = Prng::new(3);
        crate::fmi2::Fmi2::begin(&mut m, &mut src).expect("instantiated");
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
