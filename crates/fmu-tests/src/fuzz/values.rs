//! The values both versions draw alike for their setters: a Real (Float64) or Integer
//! (Int32) near the start value, at and beyond the declared bounds, or hostile, capped
//! where a setting bounds a step's work; which of them a setter must refuse; the C strings
//! of a string array; and the check of a restored state's values.

use std::ffi::{CString, c_char};
use std::ptr::null;

use super::{Checked, Function, Hostile, Master, NASTY};
use crate::fmu::Fmi;
use crate::md::{SetPhase, Variable};
use crate::source::Source;

/// Must a setter refuse one of the Real (Float64) `values`: not finite, or outside the
/// bounds of its variable in `vars` (element by element; `None`: no variable)?
pub(crate) fn floats_refused<V: Fmi>(vars: &[Option<&Variable<V>>], values: &[f64]) -> bool {
    vars.iter().zip(values).any(|(v, x)| !x.is_finite() || v.is_some_and(|v| !v.within_bounds(*x)))
}

/// Must a setter refuse one of the Integer (Int32) `values`: outside the bounds of its
/// variable in `vars`?
pub(crate) fn ints_refused<V: Fmi>(vars: &[Option<&Variable<V>>], values: &[i32]) -> bool {
    vars.iter().zip(values).any(|(v, x)| v.is_some_and(|v| !v.within_bounds(f64::from(*x))))
}

/// The C strings of a string-array argument (fmi2SetString, fmi3SetString, the categories
/// of SetDebugLogging): each NULL or a copy of its bytes, and the pointers to them.
pub struct CStrings {
    /// What `ptrs` points into.
    _owned: Vec<Option<CString>>,
    pub(crate) ptrs: Vec<*const c_char>,
}

impl CStrings {
    pub(crate) fn new<'a>(texts: impl IntoIterator<Item = Option<&'a [u8]>>) -> CStrings {
        let owned: Vec<Option<CString>> =
            texts.into_iter().map(|t| t.map(|t| CString::new(t).expect("no NUL"))).collect();
        let ptrs = owned.iter().map(|s| s.as_ref().map_or(null(), |s| s.as_ptr())).collect();
        CStrings { _owned: owned, ptrs }
    }

    /// The array argument: its length, and its pointer (NULL if `null`, with that length
    /// all the same).
    pub(crate) fn array(&self, null: bool) -> (usize, *const *const c_char) {
        (self.ptrs.len(), if null { std::ptr::null() } else { self.ptrs.as_ptr() })
    }
}

impl<V: Hostile> Master<V> {
    /// Caps a value that would make a step's work unbounded (see `Case::work_caps`).
    pub(crate) fn capped(&self, var: Option<&Variable<V>>, x: f64) -> f64 {
        let Some(var) = var else { return x };
        match self.case.work_caps.iter().find(|(name, _)| *name == var.name) {
            Some(&(_, cap)) if x > cap => cap,
            _ => x,
        }
    }

    pub(crate) fn pick_float(
        &self,
        src: &mut impl Source,
        var: Option<&Variable<V>>,
        k: usize,
        sane: bool,
    ) -> f64 {
        let start = var.and_then(|v| v.start_number(k)).unwrap_or(0.0);
        let x = if sane || src.chance(V::KEEP_START) {
            start * (1.0 + 0.02 * (src.unit() - 0.5)) + 1e-3 * (src.unit() - 0.5)
        } else {
            match src.below(6) {
                0 => var
                    .and_then(|v| v.min)
                    .map_or(start, |m| src.pick(&[m, m, m.next_up(), m.next_down(), m - 1.0])),
                1 => var
                    .and_then(|v| v.max)
                    .map_or(start, |m| src.pick(&[m, m, m.next_down(), m.next_up(), m + 1.0])),
                2 => 20.0 * (src.unit() - 0.5),
                _ => src.pick(&NASTY),
            }
        };
        self.capped(var, x)
    }

    pub(crate) fn pick_int(
        &self,
        src: &mut impl Source,
        var: Option<&Variable<V>>,
        sane: bool,
    ) -> i32 {
        let start = var.and_then(|v| v.start_number(0)).unwrap_or(0.0) as i32;
        let x = if sane || src.chance(V::KEEP_START) {
            start
        } else {
            match src.below(5) {
                0 => var.and_then(|v| v.min).map_or(start, |m| m as i32 - src.below(2) as i32),
                1 => var.and_then(|v| v.max).map_or(start, |m| m as i32 + src.below(2) as i32),
                2 => src.below(20) as i32 - 2,
                _ => src.pick(V::INTEGERS),
            }
        };
        self.capped(var, f64::from(x)) as i32
    }

    /// After a restored state: every variable a master may set before the end of
    /// initialization holds a value the setters would accept (within its declared
    /// `min`/`max`). A state that fails the setters' checks must not be restorable.
    pub(crate) fn check_settable_bounds(&mut self, slot: usize) -> Checked {
        if !self.allows(slot, Function::Get) {
            return Ok(());
        }
        let md = &self.fmu.md;
        let t = self.tracked(slot);
        let mut outside = Vec::new();
        for ty in [V::FLOAT, V::INTEGER] {
            let vars: Vec<&Variable<V>> = md
                .of_type(ty)
                .filter(|v| {
                    v.settable_in(SetPhase::Instantiated)
                        || v.settable_in(SetPhase::InitializationMode)
                })
                .collect();
            let vrs: Vec<u32> = vars.iter().map(|v| v.vr).collect();
            let Some(values) = V::numbers(&t.inst, ty, &vrs) else {
                return Ok(()); // the version's reads have judged this already
            };
            let mut k = 0;
            for v in vars {
                for e in 0..v.count() {
                    let x = values[k];
                    k += 1;
                    if !v.within_bounds(x) {
                        let name = if v.dims.is_empty() {
                            v.name.clone()
                        } else {
                            format!("{}[{e}]", v.name)
                        };
                        outside.push(format!("{name} = {x:e} (min {:?}, max {:?})", v.min, v.max));
                    }
                }
            }
        }
        if outside.is_empty() {
            Ok(())
        } else {
            Err(self.violation(
                format!("a restored state holds values no setter would accept: {outside:?}"),
                Vec::new(),
            ))
        }
    }
}
