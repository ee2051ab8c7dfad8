//! The FMU-state calls: fmi3GetFMUState, fmi3SetFMUState, fmi3FreeFMUState,
//! fmi3SerializedFMUStateSize, fmi3SerializeFMUState and fmi3DeserializeFMUState, with own,
//! foreign (the other slot's), stale (freed) and made-up state pointers, and serialized
//! states as taken, forged (the mutations of [`crate::fuzz::Mutation`], on the FMI 3.0
//! magic: the envelope is shared) or random.

use std::ptr::{null, null_mut};

use super::oracle::{
    ACCEPT_OR_REFUSE, Expect, Function, OK_ONLY, Run, Violation, allowed, runs_match,
};
use crate::blob::{self, Format};
use crate::fmi3::Fmi3;
use crate::fmi3::types::*;
use crate::fuzz::Master;
use crate::fuzz::forge::{Outcome, forge_in, random_bytes_in};
use crate::fuzz::times_are_valid;
use crate::source::Source;

impl Master<Fmi3> {
    /// fmi3SerializedFMUStateSize and fmi3SerializeFMUState with various buffers.
    pub(super) fn serialize(
        &mut self,
        slot: usize,
        src: &mut impl Source,
    ) -> Result<(), Violation> {
        let p = self.pick_pointer(slot, src, 5);
        let saved = self.owned(slot, p);
        let legal = allowed(Function::FmuState, self.state(slot));
        let null_size = src.chance(5);
        let mut size = usize::MAX;
        let expect = if legal && saved.is_some() && !null_size {
            Expect::Done(OK_ONLY)
        } else {
            Expect::Refused
        };
        let s = self.call(
            slot,
            format!("fmi3SerializedFMUStateSize({p:#x}, null_out={null_size})"),
            expect,
            |i| {
                let out: *mut usize = if null_size { null_mut() } else { &mut size };
                // SAFETY: `c` is live; `out` is NULL or our variable.
                unsafe { (i.api().serialized_fmu_state_size)(i.instance(), p as fmi3FMUState, out) }
            },
        )?;
        let Some(saved) = saved.filter(|_| s == fmi3OK) else {
            return Ok(());
        };
        if size == 0 || size > 1 << 24 {
            return Err(
                self.violation(format!("fmi3SerializedFMUStateSize gave {size}"), Vec::new())
            );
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
        let s = self.call(
            slot,
            format!("fmi3SerializeFMUState({p:#x}, size={len}, null={null_buf})"),
            expect,
            |i| {
                let out: *mut u8 = if null_buf { null_mut() } else { buf.as_mut_ptr() };
                // SAFETY: `c` is live; `out` is NULL or has `len` (+ 8) writable bytes.
                unsafe { (i.api().serialize_fmu_state)(i.instance(), p as fmi3FMUState, out, len) }
            },
        )?;
        if buf[len..].iter().any(|&b| b != 0xa5) {
            return Err(self.violation(
                format!("fmi3SerializeFMUState wrote beyond the {len} bytes it was given"),
                Vec::new(),
            ));
        }
        if s != fmi3OK {
            return Ok(());
        }
        buf.truncate(size);
        match blob::decode_header(Format::Fmi3, &buf).and_then(|h| Run::from_header(&h)) {
            Some(d) if runs_match(&d, &saved) => {}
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
            (random_bytes_in(Format::Fmi3, src), "random bytes", Outcome::Refuse)
        } else if good {
            (base, "as serialized", Outcome::Accept)
        } else {
            forge_in(Format::Fmi3, &base, src)
        };
        let null_bytes = !good && src.chance(4);
        let null_out = !good && src.chance(4);
        let mut var = if good { 0 } else { self.pick_pointer(slot, src, 70) } as fmi3FMUState;
        let start = var as usize;
        let slot_ok = start == 0 || self.owned(slot, start).is_some();
        let outcome = if bytes.is_empty() || null_bytes || null_out || !slot_ok {
            Outcome::Refuse
        } else {
            outcome
        };
        let legal = allowed(Function::FmuState, self.state(slot));
        let expect = match outcome {
            _ if !legal => Expect::Refused,
            Outcome::Refuse => Expect::Refused,
            Outcome::Accept => Expect::Done(OK_ONLY),
            Outcome::Either => Expect::Done(ACCEPT_OR_REFUSE),
        };
        let what = format!(
            "fmi3DeserializeFMUState({kind}, {} bytes, null={null_bytes}, *state={start:#x}, null_out={null_out})",
            bytes.len()
        );
        let s = self.call(slot, what, expect, |i| {
            let data: *const u8 = if null_bytes { null() } else { bytes.as_ptr() };
            let out: *mut fmi3FMUState = if null_out { null_mut() } else { &mut var };
            // SAFETY: `c` is live; `data` is NULL or has `bytes.len()` readable bytes; `out`
            // is NULL or our variable.
            unsafe { (i.api().deserialize_fmu_state)(i.instance(), data, bytes.len(), out) }
        })?;
        let got = var as usize;
        if s != fmi3OK {
            if got != start {
                return Err(self.violation(
                    format!("a refused deserialization changed *FMUState to {got:#x}"),
                    Vec::new(),
                ));
            }
            return Ok(());
        }
        let Some(header) = blob::decode_header(Format::Fmi3, &bytes) else {
            return Err(self.violation(
                format!(
                    "fmi3DeserializeFMUState accepted a blob whose envelope is invalid ({kind})"
                ),
                Vec::new(),
            ));
        };
        let Some(run) = Run::from_header(&header)
            .filter(|_| times_are_valid(header.time, header.start, header.stop, header.tolerance))
        else {
            return Err(self.violation(
                format!(
                    "fmi3DeserializeFMUState accepted runtime fields that make no valid state \
                     ({kind}): {header:?}"
                ),
                Vec::new(),
            ));
        };
        self.stats.deserialized += 1;
        if matches!(outcome, Outcome::Either) {
            self.stats.forged_accepted += 1;
        }
        let t = self.tracked_mut(slot);
        if start == 0 {
            if got == 0 || t.states.iter().any(|(p, _)| *p == got) {
                return Err(self.violation(
                    format!("fmi3DeserializeFMUState gave {got:#x}, not a new state"),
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
