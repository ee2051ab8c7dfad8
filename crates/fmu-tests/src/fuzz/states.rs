//! The FMU-state calls: fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate,
//! fmi2SerializedFMUstateSize, fmi2SerializeFMUstate and fmi2DeSerializeFMUstate, with own,
//! foreign (the other slot's), stale (freed) and made-up state pointers, and serialized
//! states as taken, forged ([`super::forge`]) or random.

use std::ptr::{null, null_mut};

use fmi_runtime::fmi2::ffi::*;

use super::forge::{Outcome, forge, random_bytes};
use super::master::Master;
use super::oracle::{
    ACCEPT_OR_REFUSE, Expect, Function, OK_ONLY, Run, Violation, allowed, runs_match,
    saved_is_valid,
};
use crate::blob;
use crate::source::Source;

pub(super) const GARBAGE_POINTERS: [usize; 4] = [1, 8, 0xd_eadb_eef0, usize::MAX - 7];

/// How a pointer argument for an FMU state is chosen.
#[derive(Clone, Copy, Debug)]
pub(super) enum Pointer {
    Null,
    Own,
    Other,
    Stale,
    Garbage,
}

impl Master {
    // --- FMU states ---------------------------------------------------------------------

    pub(super) fn pointer(&self, slot: usize, src: &mut impl Source, choice: Pointer) -> usize {
        let own = &self.tracked(slot).states;
        let other = self.slots[1 - slot].as_ref().map(|t| &t.states);
        match choice {
            Pointer::Null => 0,
            Pointer::Own if !own.is_empty() => own[src.below(own.len())].0,
            Pointer::Other if other.is_some_and(|o| !o.is_empty()) => {
                let o = other.expect("checked");
                o[src.below(o.len())].0
            }
            Pointer::Stale if !self.stale.is_empty() => self.stale[src.below(self.stale.len())],
            Pointer::Garbage => src.pick(&GARBAGE_POINTERS),
            _ => 0,
        }
    }

    pub(super) fn pick_pointer(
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

    pub(super) fn owned(&self, slot: usize, p: usize) -> Option<Run> {
        self.tracked(slot).states.iter().find(|(q, _)| *q == p).map(|(_, r)| *r)
    }

    pub(super) fn get_fmu_state(
        &mut self,
        slot: usize,
        src: &mut impl Source,
    ) -> Result<(), Violation> {
        let null_out = src.chance(5);
        let mut var = self.pick_pointer(slot, src, 60) as fmi2FMUstate;
        let start = var as usize;
        let legal = allowed(Function::FmuState, self.phase(slot));
        let valid = !null_out && (start == 0 || self.owned(slot, start).is_some());
        let expect = if legal && valid { Expect::Done(OK_ONLY) } else { Expect::Refused };
        let s = self.call(
            slot,
            format!("fmi2GetFMUstate(*state={start:#x}, null_out={null_out})"),
            expect,
            |i| {
                let out: *mut fmi2FMUstate = if null_out { null_mut() } else { &mut var };
                // SAFETY: `c` is live; `out` is NULL or our variable.
                unsafe { (i.api().get_fmu_state)(i.component(), out) }
            },
        )?;
        let got = var as usize;
        if s != fmi2OK {
            if got != start {
                return Err(self.violation(
                    format!("a refused fmi2GetFMUstate changed *FMUstate to {got:#x}"),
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
                    format!("fmi2GetFMUstate gave {got:#x}, not a new state"),
                    Vec::new(),
                ));
            }
            t.states.push((got, run));
        } else if got != start {
            return Err(self.violation(
                format!("fmi2GetFMUstate into {start:#x} replaced it by {got:#x}"),
                Vec::new(),
            ));
        } else if let Some(entry) = t.states.iter_mut().find(|(p, _)| *p == got) {
            entry.1 = run;
        }
        Ok(())
    }

    pub(super) fn set_fmu_state(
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
        let legal = allowed(Function::FmuState, self.phase(slot));
        let expect = if legal && saved.is_some() { Expect::Done(OK_ONLY) } else { Expect::Refused };
        let s = self.call(slot, format!("fmi2SetFMUstate({p:#x})"), expect, |i| {
            i.set_state(p as fmi2FMUstate)
        })?;
        if let (fmi2OK, Some(run)) = (s, saved) {
            self.tracked_mut(slot).run = run;
            self.check_reals(slot)?;
            self.check_settable_bounds(slot)?;
        }
        Ok(())
    }

    pub(super) fn free_fmu_state(
        &mut self,
        slot: usize,
        src: &mut impl Source,
    ) -> Result<(), Violation> {
        let null_out = src.chance(5);
        let p = self.pick_pointer(slot, src, 10);
        let mut var = p as fmi2FMUstate;
        let owned = self.owned(slot, p).is_some();
        let legal = allowed(Function::FmuState, self.phase(slot));
        let expect = if legal && !null_out && (p == 0 || owned) {
            Expect::Done(OK_ONLY)
        } else {
            Expect::Refused
        };
        let s = self.call(
            slot,
            format!("fmi2FreeFMUstate(*state={p:#x}, null_out={null_out})"),
            expect,
            |i| {
                let out: *mut fmi2FMUstate = if null_out { null_mut() } else { &mut var };
                // SAFETY: `c` is live; `out` is NULL or our variable.
                unsafe { (i.api().free_fmu_state)(i.component(), out) }
            },
        )?;
        if s == fmi2OK {
            if !var.is_null() {
                return Err(self.violation(
                    format!("fmi2FreeFMUstate left *FMUstate = {var:?}, not NULL"),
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

    /// fmi2SerializedFMUstateSize and fmi2SerializeFMUstate with various buffers.
    pub(super) fn serialize(
        &mut self,
        slot: usize,
        src: &mut impl Source,
    ) -> Result<(), Violation> {
        let p = self.pick_pointer(slot, src, 5);
        let saved = self.owned(slot, p);
        let legal = allowed(Function::FmuState, self.phase(slot));
        let null_size = src.chance(5);
        let mut size = usize::MAX;
        let expect = if legal && saved.is_some() && !null_size {
            Expect::Done(OK_ONLY)
        } else {
            Expect::Refused
        };
        let s = self.call(
            slot,
            format!("fmi2SerializedFMUstateSize({p:#x}, null_out={null_size})"),
            expect,
            |i| {
                let out: *mut usize = if null_size { null_mut() } else { &mut size };
                // SAFETY: `c` is live; `out` is NULL or our variable.
                unsafe {
                    (i.api().serialized_fmu_state_size)(i.component(), p as fmi2FMUstate, out)
                }
            },
        )?;
        let Some(saved) = saved.filter(|_| s == fmi2OK) else {
            return Ok(());
        };
        if size == 0 || size > 1 << 24 {
            return Err(
                self.violation(format!("fmi2SerializedFMUstateSize gave {size}"), Vec::new())
            );
        }
        let (len, null_buf) = match src.below(10) {
            0 => (size - 1, false),
            1 => (0, false),
            2 => (size, true),
            3 => (size + 16, false),
            _ => (size, false),
        };
        let mut buf = vec![0xa5u8; len.max(1)];
        let expect = if len >= size && !null_buf { Expect::Done(OK_ONLY) } else { Expect::Refused };
        let s = self.call(
            slot,
            format!("fmi2SerializeFMUstate({p:#x}, size={len}, null={null_buf})"),
            expect,
            |i| {
                let out: *mut fmi2Byte =
                    if null_buf { null_mut() } else { buf.as_mut_ptr().cast() };
                // SAFETY: `c` is live; `out` is NULL or has `len` writable bytes.
                unsafe { (i.api().serialize_fmu_state)(i.component(), p as fmi2FMUstate, out, len) }
            },
        )?;
        if s != fmi2OK {
            return Ok(());
        }
        buf.truncate(size);
        match blob::decode(&buf) {
            Some(d) if runs_match(&Run::from_saved(&d), &saved) => {}
            other => {
                return Err(self.violation(
                    format!("the serialized state does not hold what it was taken from: decoded {other:?}, saved {saved:?}"),
                    Vec::new(),
                ));
            }
        }
        if self.blobs.len() >= 8 {
            let i = src.below(self.blobs.len());
            self.blobs.swap_remove(i);
        }
        self.blobs.push((buf, saved));
        Ok(())
    }

    pub(super) fn deserialize(
        &mut self,
        slot: usize,
        src: &mut impl Source,
        good: bool,
    ) -> Result<(), Violation> {
        if self.blobs.is_empty() && !src.chance(10) {
            return Ok(());
        }
        let base = if self.blobs.is_empty() {
            Vec::new()
        } else {
            self.blobs[src.below(self.blobs.len())].0.clone()
        };
        let (bytes, kind, outcome) = if base.is_empty() {
            (random_bytes(src), "random bytes", Outcome::Refuse)
        } else if good {
            (base, "as serialized", Outcome::Accept)
        } else {
            forge(&base, src)
        };
        let (bytes, kind) = if bytes.is_empty() && src.chance(50) {
            (random_bytes(src), "random bytes")
        } else {
            (bytes, kind)
        };
        let null_bytes = !good && src.chance(4);
        let null_out = !good && src.chance(4);
        let mut var = if good { 0 } else { self.pick_pointer(slot, src, 70) } as fmi2FMUstate;
        let start = var as usize;
        let slot_ok = start == 0 || self.owned(slot, start).is_some();
        let outcome = if bytes.is_empty() || null_bytes || null_out || !slot_ok {
            Outcome::Refuse
        } else {
            outcome
        };
        let legal = allowed(Function::FmuState, self.phase(slot));
        let expect = match outcome {
            _ if !legal => Expect::Refused,
            Outcome::Refuse => Expect::Refused,
            Outcome::Accept => Expect::Done(OK_ONLY),
            Outcome::Either => Expect::Done(ACCEPT_OR_REFUSE),
        };
        let what = format!(
            "fmi2DeSerializeFMUstate({kind}, {} bytes, null={null_bytes}, *state={start:#x}, null_out={null_out})",
            bytes.len()
        );
        let s = self.call(slot, what, expect, |i| {
            let data: *const fmi2Byte = if null_bytes { null() } else { bytes.as_ptr().cast() };
            let out: *mut fmi2FMUstate = if null_out { null_mut() } else { &mut var };
            // SAFETY: `c` is live; `data` is NULL or has `bytes.len()` readable bytes; `out`
            // is NULL or our variable.
            unsafe { (i.api().de_serialize_fmu_state)(i.component(), data, bytes.len(), out) }
        })?;
        let got = var as usize;
        if s != fmi2OK {
            if got != start {
                return Err(self.violation(
                    format!("a refused deserialization changed *FMUstate to {got:#x}"),
                    Vec::new(),
                ));
            }
            return Ok(());
        }
        let Some(decoded) = blob::decode(&bytes) else {
            return Err(self.violation(
                format!(
                    "fmi2DeSerializeFMUstate accepted a blob whose envelope is invalid ({kind})"
                ),
                Vec::new(),
            ));
        };
        if !saved_is_valid(&decoded) {
            return Err(self.violation(
                format!(
                    "fmi2DeSerializeFMUstate accepted runtime fields that make no valid state ({kind}): {decoded:?}"
                ),
                Vec::new(),
            ));
        }
        self.stats.deserialized += 1;
        if matches!(outcome, Outcome::Either) {
            self.stats.forged_accepted += 1;
        }
        let run = Run::from_saved(&decoded);
        let t = self.tracked_mut(slot);
        if start == 0 {
            if got == 0 || t.states.iter().any(|(p, _)| *p == got) {
                return Err(self.violation(
                    format!("fmi2DeSerializeFMUstate gave {got:#x}, not a new state"),
                    Vec::new(),
                ));
            }
            t.states.push((got, run));
        } else if let Some(entry) = t.states.iter_mut().find(|(p, _)| *p == got) {
            entry.1 = run;
        } else {
            return Err(self.violation(
                format!("deserializing into {start:#x} replaced it by {got:#x}"),
                Vec::new(),
            ));
        }
        Ok(())
    }
}
