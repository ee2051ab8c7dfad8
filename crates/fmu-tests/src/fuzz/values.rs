//! The values both versions draw alike for their setters: a Real (Float64) or Integer
//! (Int32) near the start value, at and beyond the declared bounds, or hostile, capped
//! where a setting bounds a step's work; which of them a setter must refuse; the C strings
//! of a string array; a hostile setter call once the version has drawn its value
//! references (its values, whether it must be refused, the call, the check after it); and
//! the check of a restored state's values.

use std::ffi::{CString, c_char};
use std::ptr::null;

use super::{ACCEPT_OR_REFUSE, Checked, Expect, Function, Hostile, Master, NASTY, OK_ONLY, Values};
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

/// What a getter of type `ty` must do: be refused where the state table or its arguments
/// say so (`refused`); else succeed, where a Real (Float64) getter may also return Error:
/// the runtime refuses to show a non-finite model value (which the version then judges).
pub(crate) fn get_expect<V: Values>(refused: bool, ty: V::Type) -> Expect {
    if refused {
        Expect::Refused
    } else if ty == V::FLOAT {
        Expect::Done(ACCEPT_OR_REFUSE)
    } else {
        Expect::Done(OK_ONLY)
    }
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

/// The arguments of a setter call: the value references, and the values of each type (the
/// version's call passes those of its type; FMI 2.0 has no `n_values`: one per value
/// reference). Each pointer is NULL where the call passes NULL.
pub struct SetArgs<V: Values> {
    pub vrs: *const u32,
    pub nvr: usize,
    pub floats: *const f64,
    pub ints: *const i32,
    pub bools: *const V::Bool,
    pub strings: *const *const c_char,
    pub n_values: usize,
}

/// A hostile setter call as the version has drawn its arguments, before its values.
pub(crate) struct Setter<'a, V: Fmi> {
    pub ty: V::Type,
    pub vrs: &'a [u32],
    /// The variable of every value position and its element there (`None`: no variable).
    pub per_value: Vec<(Option<&'a Variable<V>>, usize)>,
    /// What the trace shows of the counts after the value references (FMI 3.0: nValues).
    pub counts: String,
    pub null_vr: bool,
    pub null_values: bool,
    /// Must the call be refused for these arguments, whatever its values?
    pub invalid: bool,
}

impl<V: Hostile> Master<V> {
    /// The setter `call` with values drawn for every value position (well-behaved ones if
    /// `sane`), checked: refused where an argument or a value is not acceptable or the state
    /// table refuses it; else set (or refused by the model, which changes nothing), after
    /// which the values that can be read are checked.
    pub(crate) fn set_drawn(
        &mut self,
        slot: usize,
        src: &mut impl Source,
        sane: bool,
        call: Setter<'_, V>,
    ) -> Checked {
        let Setter { ty, vrs, per_value, counts, null_vr, null_values, mut invalid } = call;
        let n_values = per_value.len();
        let floats: Vec<f64> =
            per_value.iter().map(|&(v, k)| self.pick_float(src, v, k, sane)).collect();
        let ints: Vec<i32> = per_value.iter().map(|&(v, _)| self.pick_int(src, v, sane)).collect();
        let bools: Vec<V::Bool> = (0..n_values).map(|_| V::draw_bool(src)).collect();
        let string_choice: Vec<usize> = (0..n_values).map(|_| src.below(V::TEXTS.len())).collect();
        let vars: Vec<Option<&Variable<V>>> = per_value.iter().map(|&(v, _)| v).collect();
        let shown = if ty == V::FLOAT {
            invalid |= floats_refused(&vars, &floats);
            format!("{floats:?}")
        } else if ty == V::INTEGER {
            invalid |= ints_refused(&vars, &ints);
            format!("{ints:?}")
        } else if ty == V::BOOLEAN {
            invalid |= bools.iter().any(|&b| V::bool_refused(b));
            format!("{bools:?}")
        } else {
            invalid |= string_choice.iter().any(|&c| c >= V::TEXTS_ACCEPTED);
            format!("{string_choice:?}")
        };
        let legal = self.allows(slot, Function::Set);
        let expect = if !legal || invalid { Expect::Refused } else { Expect::SetOrRefused };
        let strings = CStrings::new(string_choice.iter().map(|&c| V::TEXTS[c]));
        fn or_null<T>(null: bool, p: *const T) -> *const T {
            if null { std::ptr::null() } else { p }
        }
        let args = SetArgs::<V> {
            vrs: or_null(null_vr, vrs.as_ptr()),
            nvr: vrs.len(),
            floats: or_null(null_values, floats.as_ptr()),
            ints: or_null(null_values, ints.as_ptr()),
            bools: or_null(null_values, bools.as_ptr()),
            strings: or_null(null_values, strings.ptrs.as_ptr()),
            n_values,
        };
        let what = format!(
            "{}{ty:?}(vr={vrs:?}{counts}, value={shown}, null_vr={null_vr}, null_values={null_values})",
            V::SET
        );
        let s = self.call(slot, what, expect, |i| {
            // SAFETY: the instance is live; the arrays have `nvr` and `n_values` elements
            // unless passed as NULL, which the FMU must refuse for counts > 0.
            unsafe { V::set_raw(i, ty, args) }
        })?;
        // A model's refusal (Error) changed nothing, which `call` has checked.
        if matches!(expect, Expect::SetOrRefused) && s != V::ERROR {
            V::check_now(self, slot)?;
        }
        Ok(())
    }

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
