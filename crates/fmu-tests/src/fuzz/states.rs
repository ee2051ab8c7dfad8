//! The FMU-state calls both versions make alike: get, set and free an FMU state, with own,
//! foreign (the other slot's), stale (freed) and made-up state pointers. (Serializing and
//! deserializing check each version's format: `fmi2::states`, `fmi3::states`.)

use std::ptr::null_mut;

use super::master::Pointer;
use super::{Expect, Hostile, Master, OK_ONLY, Violation};
use crate::fmu::State;
use crate::source::Source;

impl<V: Hostile> Master<V> {
    pub(crate) fn get_fmu_state(
        &mut self,
        slot: usize,
        src: &mut impl Source,
    ) -> Result<(), Violation> {
        let null_out = src.chance(5);
        let mut var = self.pick_pointer(slot, src, 60) as State;
        let start = var as usize;
        let legal = V::states_allowed(self, slot);
        let valid = !null_out && (start == 0 || self.owned(slot, start).is_some());
        let expect = if legal && valid { Expect::Done(OK_ONLY) } else { Expect::Refused };
        let s = V::call(
            self,
            slot,
            format!("{}(*state={start:#x}, null_out={null_out})", V::symbol("get_fmu_state")),
            expect,
            |i| {
                let out: *mut State = if null_out { null_mut() } else { &mut var };
                // SAFETY: `c` is live; `out` is NULL or our variable.
                unsafe { (V::common(i.api()).get_fmu_state)(i.component(), out) }
            },
        )?;
        let got = var as usize;
        if s != V::OK {
            if got != start {
                return Err(self.violation(
                    format!(
                        "a refused {} changed *FMUState to {got:#x}",
                        V::symbol("get_fmu_state")
                    ),
                    Vec::new(),
                ));
            }
            return Ok(());
        }
        let run = self.tracked(slot).run;
        let t = self.tracked_mut(slot);
        if start == 0 {
            if got == 0 || t.states.iter().any(|(p, _)| *p == got) {
                return Err(self.violation(
                    format!("{} gave {got:#x}, not a new state", V::symbol("get_fmu_state")),
                    Vec::new(),
                ));
            }
            t.states.push((got, run));
        } else if got != start {
            return Err(self.violation(
                format!("{} into {start:#x} replaced it by {got:#x}", V::symbol("get_fmu_state")),
                Vec::new(),
            ));
        } else if let Some(entry) = t.states.iter_mut().find(|(p, _)| *p == got) {
            entry.1 = run;
        }
        Ok(())
    }

    pub(crate) fn set_fmu_state(
        &mut self,
        slot: usize,
        src: &mut impl Source,
        good: bool,
    ) -> Result<(), Violation> {
        let p = if good {
            self.pointer(slot, src, Pointer::Own)
        } else {
            self.pick_pointer(slot, src, 10)
        };
        let saved = self.owned(slot, p);
        let legal = V::states_allowed(self, slot);
        let expect = if legal && saved.is_some() { Expect::Done(OK_ONLY) } else { Expect::Refused };
        let s =
            V::call(self, slot, format!("{}({p:#x})", V::symbol("set_fmu_state")), expect, |i| {
                i.set_state(p as State)
            })?;
        if let Some(run) = saved.filter(|_| s == V::OK) {
            self.tracked_mut(slot).run = run;
            V::check_restored(self, slot)?;
        }
        Ok(())
    }

    /// Free an FMU state: a NULL *FMUState is ignored (FMI 3.0 §2.3.8: "If a null pointer
    /// is provided, the call is ignored"; FMI 2.0 alike), a NULL pointer to it refused.
    pub(crate) fn free_fmu_state(
        &mut self,
        slot: usize,
        src: &mut impl Source,
    ) -> Result<(), Violation> {
        let null_out = src.chance(5);
        let p = self.pick_pointer(slot, src, 10);
        let mut var = p as State;
        let owned = self.owned(slot, p).is_some();
        let legal = V::states_allowed(self, slot);
        let expect = if legal && !null_out && (p == 0 || owned) {
            Expect::Done(OK_ONLY)
        } else {
            Expect::Refused
        };
        let s = V::call(
            self,
            slot,
            format!("{}(*state={p:#x}, null_out={null_out})", V::symbol("free_fmu_state")),
            expect,
            |i| {
                let out: *mut State = if null_out { null_mut() } else { &mut var };
                // SAFETY: `c` is live; `out` is NULL or our variable.
                unsafe { (V::common(i.api()).free_fmu_state)(i.component(), out) }
            },
        )?;
        if s == V::OK && !null_out {
            if !var.is_null() {
                return Err(self.violation(
                    format!("{} left *FMUState = {var:?}, not NULL", V::symbol("free_fmu_state")),
                    Vec::new(),
                ));
            }
            if owned {
                self.tracked_mut(slot).states.retain(|(q, _)| *q != p);
                self.stale.push(p);
            }
        }
        Ok(())
    }
}
