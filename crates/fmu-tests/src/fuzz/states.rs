//! The FMU-state calls, alike in both versions: get, set, free, size, serialize and
//! deserialize an FMU state, with own, foreign (the other slot's), stale (freed) and made-up
//! state pointers, and serialized states as taken, forged (the mutations of
//! [`super::Mutation`], on the version's magic: the envelope is shared) or random. What a
//! serialized state holds is read by the version's oracle ([`Hostile::saved_run`]).

use std::ptr::{null, null_mut};

use super::forge::{Outcome, forge_in, random_bytes_in};
use super::master::Pointer;
use super::{ACCEPT_OR_REFUSE, Belief, Checked, Expect, Function, Hostile, Master, OK_ONLY};
use crate::fmu::State;
use crate::source::Source;

impl<V: Hostile> Master<V> {
    pub(crate) fn get_fmu_state(&mut self, slot: usize, src: &mut impl Source) -> Checked {
        let null_out = src.chance(5);
        let mut var = self.pick_pointer(slot, src, 60) as State;
        let start = var as usize;
        let legal = self.allows(slot, Function::FmuState);
        let valid = !null_out && (start == 0 || self.owned(slot, start).is_some());
        let expect = if legal && valid { Expect::Done(OK_ONLY) } else { Expect::Refused };
        let s = self.call(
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
        self.keep_state(slot, V::symbol("get_fmu_state"), start, got, run)
    }

    /// After `function` accepted: into *FMUState = `start` (NULL: a new state) it wrote
    /// `got`, which now holds `run`. A new state is a pointer the instance does not own yet;
    /// an existing one keeps its address.
    fn keep_state(
        &mut self,
        slot: usize,
        function: &str,
        start: usize,
        got: usize,
        run: V::Run,
    ) -> Checked {
        let t = self.tracked_mut(slot);
        if start == 0 {
            if got == 0 || t.states.iter().any(|(p, _)| *p == got) {
                return Err(self
                    .violation(format!("{function} gave {got:#x}, not a new state"), Vec::new()));
            }
            t.states.push((got, run));
        } else if got != start {
            return Err(self.violation(
                format!("{function} into {start:#x} replaced it by {got:#x}"),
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
    ) -> Checked {
        let p = if good {
            self.pointer(slot, src, Pointer::Own)
        } else {
            self.pick_pointer(slot, src, 10)
        };
        let saved = self.owned(slot, p);
        let legal = self.allows(slot, Function::FmuState);
        let expect = if legal && saved.is_some() { Expect::Done(OK_ONLY) } else { Expect::Refused };
        let s =
            self.call(slot, format!("{}({p:#x})", V::symbol("set_fmu_state")), expect, |i| {
                i.set_state(p as State)
            })?;
        if let Some(run) = saved.filter(|_| s == V::OK) {
            self.tracked_mut(slot).run = run;
            self.check_restored(slot)?;
        }
        Ok(())
    }

    /// Free an FMU state: a NULL *FMUState is ignored (FMI 3.0 §2.3.8: "If a null pointer
    /// is provided, the call is ignored"; FMI 2.0 alike), a NULL pointer to it refused.
    pub(crate) fn free_fmu_state(&mut self, slot: usize, src: &mut impl Source) -> Checked {
        let null_out = src.chance(5);
        let p = self.pick_pointer(slot, src, 10);
        let mut var = p as State;
        let owned = self.owned(slot, p).is_some();
        let legal = self.allows(slot, Function::FmuState);
        let expect = if legal && !null_out && (p == 0 || owned) {
            Expect::Done(OK_ONLY)
        } else {
            Expect::Refused
        };
        let s = self.call(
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

    /// The size and the serialization of a state, with various buffers (too small, NULL,
    /// larger): what is written is the state it was taken from, and nothing beyond the
    /// buffer.
    pub(crate) fn serialize(&mut self, slot: usize, src: &mut impl Source) -> Checked {
        let p = self.pick_pointer(slot, src, 5);
        let saved = self.owned(slot, p);
        let legal = self.allows(slot, Function::FmuState);
        let null_size = src.chance(5);
        let mut size = usize::MAX;
        let expect = if legal && saved.is_some() && !null_size {
            Expect::Done(OK_ONLY)
        } else {
            Expect::Refused
        };
        let size_function = V::symbol("serialized_fmu_state_size");
        let what = format!("{size_function}({p:#x}, null_out={null_size})");
        let s = self.call(slot, what, expect, |i| {
            let out: *mut usize = if null_size { null_mut() } else { &mut size };
            // SAFETY: the instance is live; `out` is NULL or our variable.
            unsafe {
                (V::common(i.api()).serialized_fmu_state_size)(i.component(), p as State, out)
            }
        })?;
        let Some(saved) = saved.filter(|_| s == V::OK) else {
            return Ok(());
        };
        if size == 0 || size > 1 << 24 {
            return Err(self.violation(format!("{size_function} gave {size}"), Vec::new()));
        }
        let (len, null_buf) = match src.below(10) {
            0 => (size - 1, false),
            1 => (0, false),
            2 => (size, true),
            3 => (size + 16, false),
            _ => (size, false),
        };
        let mut buf = vec![0xa5u8; len + 8];
        let expect = if len >= size && !null_buf { Expect::Done(OK_ONLY) } else { Expect::Refused };
        let function = V::symbol("serialize_fmu_state");
        let what = format!("{function}({p:#x}, size={len}, null={null_buf})");
        let s = self.call(slot, what, expect, |i| {
            let out: *mut u8 = if null_buf { null_mut() } else { buf.as_mut_ptr() };
            // SAFETY: the instance is live; `out` is NULL or has `len` (+ 8) writable bytes.
            unsafe { (V::common(i.api()).serialize_fmu_state)(i.component(), p as State, out, len) }
        })?;
        if buf[len..].iter().any(|&b| b != 0xa5) {
            return Err(self.violation(
                format!("{function} wrote beyond the {len} bytes it was given"),
                Vec::new(),
            ));
        }
        if s != V::OK {
            return Ok(());
        }
        buf.truncate(size);
        match V::saved_run(&buf) {
            Some(Ok(d)) if d.matches(&saved) => {}
            other => {
                return Err(self.violation(
                    format!(
                        "the serialized state does not hold what it was taken from: decoded \
                         {other:?}, saved {saved:?}"
                    ),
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

    /// The deserialization of a serialized state as taken (if `good`), forged or random,
    /// into a new state or one of the instance's own (or a foreign, stale or made-up
    /// pointer), with NULL arguments now and then. An accepted blob must be one the oracle
    /// reads as a valid state, which the instance then holds.
    pub(crate) fn deserialize(
        &mut self,
        slot: usize,
        src: &mut impl Source,
        good: bool,
    ) -> Checked {
        if self.blobs.is_empty() && !src.chance(10) {
            return Ok(());
        }
        let base = if self.blobs.is_empty() {
            Vec::new()
        } else {
            self.blobs[src.below(self.blobs.len())].0.clone()
        };
        let (bytes, kind, outcome) = if base.is_empty() {
            (random_bytes_in(V::FORMAT, src), "random bytes", Outcome::Refuse)
        } else if good {
            (base, "as serialized", Outcome::Accept)
        } else {
            forge_in(V::FORMAT, &base, src)
        };
        let (bytes, kind) = if V::REPLACE_EMPTY_FORGERIES && bytes.is_empty() && src.chance(50) {
            (random_bytes_in(V::FORMAT, src), "random bytes")
        } else {
            (bytes, kind)
        };
        let null_bytes = !good && src.chance(4);
        let null_out = !good && src.chance(4);
        let mut var = if good { 0 } else { self.pick_pointer(slot, src, 70) } as State;
        let start = var as usize;
        let slot_ok = start == 0 || self.owned(slot, start).is_some();
        let outcome = if bytes.is_empty() || null_bytes || null_out || !slot_ok {
            Outcome::Refuse
        } else {
            outcome
        };
        let legal = self.allows(slot, Function::FmuState);
        let expect = match outcome {
            _ if !legal => Expect::Refused,
            Outcome::Refuse => Expect::Refused,
            Outcome::Accept => Expect::Done(OK_ONLY),
            Outcome::Either => Expect::Done(ACCEPT_OR_REFUSE),
        };
        let function = V::symbol(V::DESERIALIZE);
        let what = format!(
            "{function}({kind}, {} bytes, null={null_bytes}, *state={start:#x}, null_out={null_out})",
            bytes.len()
        );
        let s = self.call(slot, what, expect, |i| {
            let data: *const u8 = if null_bytes { null() } else { bytes.as_ptr() };
            let out: *mut State = if null_out { null_mut() } else { &mut var };
            // SAFETY: the instance is live; `data` is NULL or has `bytes.len()` readable
            // bytes; `out` is NULL or our variable.
            unsafe {
                (V::common(i.api()).deserialize_fmu_state)(i.component(), data, bytes.len(), out)
            }
        })?;
        let got = var as usize;
        if s != V::OK {
            if got != start {
                return Err(self.violation(
                    format!("a refused deserialization changed *FMUState to {got:#x}"),
                    Vec::new(),
                ));
            }
            return Ok(());
        }
        let run = match V::saved_run(&bytes) {
            Some(Ok(run)) => run,
            None => {
                return Err(self.violation(
                    format!("{function} accepted a blob whose envelope is invalid ({kind})"),
                    Vec::new(),
                ));
            }
            Some(Err(fields)) => {
                return Err(self.violation(
                    format!(
                        "{function} accepted runtime fields that make no valid state ({kind}): \
                         {fields}"
                    ),
                    Vec::new(),
                ));
            }
        };
        self.stats.deserialized += 1;
        if matches!(outcome, Outcome::Either) {
            self.stats.forged_accepted += 1;
        }
        self.keep_state(slot, function, start, got, run)
    }

    /// After a state was restored: every value reads as valid and every settable one lies
    /// within its bounds.
    fn check_restored(&mut self, slot: usize) -> Checked {
        V::check_now(self, slot)?;
        self.check_settable_bounds(slot)
    }
}
