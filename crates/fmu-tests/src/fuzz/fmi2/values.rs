//! fmi2Get/fmi2Set of every base type with valid and hostile value references, counts,
//! NULL arrays and values (NaN, ±Inf, the declared bounds and beyond), and the reads the
//! oracle uses: every value as bits (unchanged after a refusal or a discarded step) and
//! every Real finite.

use crate::md::Variable;
use std::ptr::{null, null_mut};

use crate::fmi2::types::*;

use super::oracle::{Expect, Function, Phase, Violation, is_boolean};
use crate::fmi2::BaseType;
use crate::fmi2::Fmi2;
use crate::fuzz::values::{SetArgs, Setter, get_expect};
use crate::fuzz::{Checked, Master, Values};
use crate::instance::{Instance, Record};
use crate::source::Source;

impl Values for Fmi2 {
    const FLOAT: BaseType = BaseType::Real;
    const INTEGER: BaseType = BaseType::Integer;
    const BOOLEAN: BaseType = BaseType::Boolean;
    const KEEP_START: usize = 30;
    const INTEGERS: &'static [i32] = &[0, 1, 2, 3, 4, 5, -1, i32::MIN, i32::MAX, 1 << 20];
    type Bool = fmi2Boolean;
    const TEXTS: &'static [Option<&'static [u8]>] =
        &[Some(b""), Some(b"text"), Some(b"\xff\xfe not UTF-8"), None];
    const TEXTS_ACCEPTED: usize = 2;
    const SET: &'static str = "fmi2Set";

    fn get_values(m: &mut Master<Fmi2>, slot: usize, src: &mut impl Source) -> Checked {
        let ty = src.pick(&BaseType::ALL);
        // Often every variable of the type (nothing escapes the finiteness check), else a
        // hostile selection.
        let vrs = if src.chance(40) { m.fmu.md.all(ty) } else { m.vrs(slot, src, ty, false) };
        let null_vr = src.chance(5);
        let null_values = src.chance(5);
        let md = &m.fmu.md;
        let n = vrs.len();
        let invalid = (n > 0 && (null_vr || null_values))
            || vrs.iter().any(|&vr| md.lookup(ty, vr).is_none());
        let legal = m.allows(slot, Function::Get);
        let expect = get_expect::<Fmi2>(!legal || invalid, ty);
        let vr_ptr = if null_vr { null() } else { vrs.as_ptr() };
        let log_before = m.tracked(slot).inst.log().len();
        let mut reals = vec![f64::NAN; n];
        let mut ints = vec![i32::MIN; n];
        let mut strings: Vec<fmi2String> = vec![null(); n];
        let what =
            format!("fmi2Get{ty:?}(vr={vrs:?}, null_vr={null_vr}, null_values={null_values})");
        let api = m.fmu.api;
        let s = m.call(slot, what.clone(), expect, |i| {
            let c = i.component();
            // SAFETY: `c` is live; the arrays have `n` elements unless passed as NULL, which
            // the FMU must refuse for n > 0.
            unsafe {
                match ty {
                    BaseType::Real => (api.get_real)(
                        c,
                        vr_ptr,
                        n,
                        if null_values { null_mut() } else { reals.as_mut_ptr() },
                    ),
                    BaseType::Integer => (api.get_integer)(
                        c,
                        vr_ptr,
                        n,
                        if null_values { null_mut() } else { ints.as_mut_ptr() },
                    ),
                    BaseType::Boolean => (api.get_boolean)(
                        c,
                        vr_ptr,
                        n,
                        if null_values { null_mut() } else { ints.as_mut_ptr() },
                    ),
                    BaseType::String => (api.get_string)(
                        c,
                        vr_ptr,
                        n,
                        if null_values { null_mut() } else { strings.as_mut_ptr() },
                    ),
                }
            }
        })?;
        if s == fmi2Error && matches!(expect, Expect::Done(_)) {
            let new = m.tracked(slot).inst.log().since(log_before);
            return m.non_finite_refused(slot, &new);
        }
        if s != fmi2OK {
            return Ok(());
        }
        let bad = match ty {
            BaseType::Real => reals
                .iter()
                .zip(&vrs)
                .find(|(x, _)| !x.is_finite())
                .map(|(x, vr)| format!("vr {vr} = {x}")),
            BaseType::Boolean => ints
                .iter()
                .zip(&vrs)
                .find(|(b, _)| !matches!(**b, 0 | 1))
                .map(|(b, vr)| format!("Boolean vr {vr} = {b}")),
            BaseType::String => strings
                .iter()
                .zip(&vrs)
                .find(|(p, _)| p.is_null())
                .map(|(_, vr)| format!("String vr {vr} is NULL")),
            BaseType::Integer => None,
        };
        if let Some(b) = bad.filter(|_| !m.tolerate_non_finite) {
            let name = |vr: u32| md.lookup(ty, vr).map_or("?".into(), |v| v.name.clone());
            let vr: u32 = b.split_whitespace().nth(1).and_then(|x| x.parse().ok()).unwrap_or(0);
            return Err(m.violation(
                format!("{what}: returned fmi2OK with {b} ({})", name(vr)),
                Vec::new(),
            ));
        }
        Ok(())
    }

    fn set_values(m: &mut Master<Fmi2>, slot: usize, src: &mut impl Source, sane: bool) -> Checked {
        let ty = if sane { BaseType::Real } else { src.pick(&BaseType::ALL) };
        let md = &m.fmu.md;
        let phase = m.phase(slot);
        let vrs = if sane {
            let vars: Vec<u32> =
                m.settable.iter().filter(|v| phase.may_set(v)).map(|v| v.vr).collect();
            if vars.is_empty() {
                return Ok(());
            }
            (0..1 + src.below(4)).map(|_| src.pick(&vars)).collect()
        } else if src.chance(40) {
            // One settable variable: a hostile value then meets the model, not a refusal
            // caused by a neighbour in the same call.
            m.pick_settable(slot, src, ty).into_iter().collect()
        } else {
            m.vrs(slot, src, ty, true)
        };
        let n = vrs.len();
        let null_vr = !sane && src.chance(4);
        let null_values = !sane && src.chance(4);
        let vars: Vec<Option<&Variable<Fmi2>>> = vrs.iter().map(|&vr| md.lookup(ty, vr)).collect();
        let mut invalid = (n > 0 && (null_vr || null_values)) || vars.iter().any(Option::is_none);
        invalid |= vars.iter().flatten().any(|v| !phase.may_set(v));
        let per_value = vars.into_iter().map(|v| (v, 0)).collect();
        let call = Setter {
            ty,
            vrs: &vrs,
            per_value,
            counts: String::new(),
            null_vr,
            null_values,
            invalid,
        };
        m.set_drawn(slot, src, sane, call)
    }

    /// Mostly fmi2False and fmi2True; else anything from 2 to 255 and beyond.
    fn draw_bool(src: &mut impl Source) -> fmi2Boolean {
        match src.below(10) {
            0..=6 => src.pick(&[fmi2False, fmi2True]),
            7 | 8 => 2 + src.below(254) as fmi2Boolean,
            _ => src.pick(&[256, -1, i32::MIN, i32::MAX]),
        }
    }

    fn bool_refused(b: fmi2Boolean) -> bool {
        !is_boolean(b)
    }

    unsafe fn set_raw(inst: &Instance<Fmi2>, ty: BaseType, a: SetArgs<Fmi2>) -> u32 {
        let (api, c) = (inst.api(), inst.component());
        // SAFETY: `c` is live; the pointers are NULL or valid for `nvr` elements (the
        // caller's duty).
        unsafe {
            match ty {
                BaseType::Real => (api.set_real)(c, a.vrs, a.nvr, a.floats),
                BaseType::Integer => (api.set_integer)(c, a.vrs, a.nvr, a.ints),
                BaseType::Boolean => (api.set_boolean)(c, a.vrs, a.nvr, a.bools),
                BaseType::String => (api.set_string)(c, a.vrs, a.nvr, a.strings),
            }
        }
    }

    /// Every Real, Integer and Boolean value as bits, where getters are allowed (every read
    /// must succeed).
    fn snapshot(m: &mut Master<Fmi2>, slot: usize) -> Result<Option<Vec<u64>>, Violation> {
        if !m.allows(slot, Function::Get) {
            return Ok(None);
        }
        let Some(reals) = m.read_reals(slot)? else {
            return Ok(None);
        };
        let t = m.tracked(slot);
        let md = &m.fmu.md;
        let (s2, n) = t.inst.get_integers(&md.all(BaseType::Integer));
        let (s3, b) = t.inst.get_booleans(&md.all(BaseType::Boolean));
        if [s2, s3] != [fmi2OK; 2] {
            return Err(m.violation(
                format!(
                    "reading every Integer and Boolean returned {:?}",
                    [s2, s3].map(status_name)
                ),
                Vec::new(),
            ));
        }
        let mut out: Vec<u64> = reals.iter().map(|x| x.to_bits()).collect();
        out.extend(n.iter().chain(&b).map(|&x| u64::from(x as u32)));
        Ok(Some(out))
    }

    /// Every Real, checked (the invariant "no silent NaN", checked on all Reals, not only
    /// those the sequence happens to read).
    fn check_now(m: &mut Master<Fmi2>, slot: usize) -> Checked {
        m.check_reals(slot)
    }

    fn numbers(inst: &Instance<Fmi2>, ty: BaseType, vrs: &[u32]) -> Option<Vec<f64>> {
        let (s, x) = if ty == BaseType::Real {
            inst.get_reals(vrs)
        } else {
            let (s, n) = inst.get_integers(vrs);
            (s, n.into_iter().map(f64::from).collect())
        };
        (s == fmi2OK).then_some(x)
    }
}

impl Master<Fmi2> {
    // --- values -------------------------------------------------------------------------

    /// A value reference of type `ty`: mostly a valid one, sometimes out of range, of
    /// another type, or huge.
    pub(super) fn pick_vr(&self, src: &mut impl Source, ty: BaseType) -> u32 {
        let md = &self.fmu.md;
        let of = |t: BaseType| md.all(t);
        match src.below(10) {
            0..=6 => {
                let valid = of(ty);
                if valid.is_empty() { src.below(4) as u32 } else { src.pick(&valid) }
            }
            7 => md.vr_end(ty) + src.below(3) as u32,
            8 => src.pick(&[u32::MAX, u32::MAX - 1, 1 << 31, 1 << 16]),
            _ => {
                let other = of(src.pick(&BaseType::ALL));
                if other.is_empty() { 0 } else { src.pick(&other) }
            }
        }
    }

    /// A settable variable of type `ty` in the current phase, if there is one.
    pub(super) fn pick_settable(
        &self,
        slot: usize,
        src: &mut impl Source,
        ty: BaseType,
    ) -> Option<u32> {
        let phase = self.phase(slot);
        let vars: Vec<u32> =
            self.fmu.md.of_type(ty).filter(|v| phase.may_set(v)).map(|v| v.vr).collect();
        (!vars.is_empty()).then(|| src.pick(&vars))
    }

    pub(super) fn vrs(
        &self,
        slot: usize,
        src: &mut impl Source,
        ty: BaseType,
        for_set: bool,
    ) -> Vec<u32> {
        let n = match src.below(20) {
            0 => 0,
            1 => 40 + src.below(200),
            _ => 1 + src.below(6),
        };
        (0..n)
            .map(|_| {
                if for_set && src.chance(50) {
                    self.pick_settable(slot, src, ty).unwrap_or_else(|| self.pick_vr(src, ty))
                } else {
                    self.pick_vr(src, ty)
                }
            })
            .collect()
    }

    /// Every Real of `slot` (which must be readable). `None` if the FMU refused to show a
    /// non-finite value (fmi2Error, see [`Master::non_finite_refused`]).
    pub(super) fn read_reals(&mut self, slot: usize) -> Result<Option<Vec<f64>>, Violation> {
        let md = &self.fmu.md;
        let vrs = md.all(BaseType::Real);
        let t = self.tracked(slot);
        let before = t.inst.log().len();
        let (s, values) = t.inst.get_reals(&vrs);
        let new = t.inst.log().since(before);
        match s {
            fmi2OK => {}
            fmi2Error => {
                self.note(format!("[{slot}] (reading every Real: fmi2Error)"));
                self.non_finite_refused(slot, &new)?;
                return Ok(None);
            }
            _ => {
                return Err(
                    self.violation(format!("reading every Real returned {}", status_name(s)), new)
                );
            }
        }
        let bad: Vec<String> = vrs
            .iter()
            .zip(&values)
            .filter(|(_, x)| !x.is_finite())
            .map(|(&vr, x)| {
                format!("{} = {x}", md.lookup(BaseType::Real, vr).map_or("?", |v| v.name.as_str()))
            })
            .collect();
        if bad.is_empty() || self.tolerate_non_finite {
            Ok(Some(values))
        } else {
            Err(self.violation(
                format!("fmi2GetReal returned fmi2OK with non-finite values: {bad:?}"),
                Vec::new(),
            ))
        }
    }

    /// fmi2GetReal with valid arguments returned fmi2Error: the runtime refuses to show a
    /// non-finite model value (no silent NaN) and puts the instance into Error. That is
    /// right, but the model computed a non-finite value: a violation.
    pub(super) fn non_finite_refused(&mut self, slot: usize, new: &[Record]) -> Checked {
        self.tracked_mut(slot).run.phase = Phase::Error;
        if !new.iter().any(|r| r.status == fmi2Error) {
            return Err(self.violation(
                "fmi2GetReal returned fmi2Error without logging why".into(),
                new.to_vec(),
            ));
        }
        if self.tolerate_non_finite {
            Ok(())
        } else {
            Err(self.violation(
                "fmi2GetReal with valid arguments returned fmi2Error: the model computed a non-finite value".into(),
                new.to_vec(),
            ))
        }
    }

    /// After a call that may change values: if values can be read now, every Real must be
    /// finite (the invariant "no silent NaN", checked on all Reals, not only those the
    /// sequence happens to read).
    pub(super) fn check_reals(&mut self, slot: usize) -> Checked {
        if self.allows(slot, Function::Get) {
            self.read_reals(slot)?;
        }
        Ok(())
    }
}
