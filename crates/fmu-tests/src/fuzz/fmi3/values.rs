//! fmi3Get/fmi3Set of every type: value-reference arrays that mix variables (arrays and
//! scalars, `time`), nValues that does not match the sum of the dimensions, unknown value
//! references and those of another type, NULL arrays with non-zero counts, NaN, ±Inf, huge
//! and out-of-[min, max] values, booleans 2..255, Strings NULL and not UTF-8; and the types
//! the FMU has no variable of (Float32, Int8 … UInt64, Binary, Clock).

use crate::md::Variable;
use std::ptr::{null, null_mut};

use super::oracle::{Expect, Function, OK_ONLY, Violation, readable};
use crate::fmi3::Fmi3;
use crate::fmi3::Ty;
use crate::fmi3::types::*;
use crate::fuzz::values::{SetArgs, Setter, get_expect};
use crate::fuzz::{Checked, Master, Values};
use crate::instance::Instance;
use crate::source::Source;

/// Elements around a buffer that the FMU must never write.
const GUARD: usize = 2;

impl Values for Fmi3 {
    const FLOAT: Ty = Ty::Float64;
    const INTEGER: Ty = Ty::Int32;
    const BOOLEAN: Ty = Ty::Boolean;
    const KEEP_START: usize = 40;
    const INTEGERS: &'static [i32] = &[0, 1, 2, 3, 4, -1, i32::MIN, i32::MAX, 1 << 20];
    type Bool = Bool;
    const TEXTS: &'static [Option<&'static [u8]>] =
        &[Some(b""), Some(b"text"), Some(&[b'x'; 5000]), Some(b"\xff\xfe not UTF-8"), None];
    const TEXTS_ACCEPTED: usize = 3;
    const SET: &'static str = "fmi3Set";

    fn get_values(m: &mut Master<Fmi3>, slot: usize, src: &mut impl Source) -> Checked {
        if src.chance(15) {
            return m.absent_type(slot, src, false);
        }
        let ty = src.pick(&Ty::DRIVEN);
        let md = &m.fmu.md;
        let vrs = if src.chance(40) { md.all(ty) } else { m.pick_vrs(slot, src, ty, false) };
        let targets: Vec<_> = vrs.iter().map(|&vr| m.target(ty, vr)).collect();
        let right: usize =
            targets.iter().map(|t| t.map_or(1, |v| v.map_or(1, Variable::count))).sum();
        let n_values = Master::<Fmi3>::pick_n_values(src, right);
        let null_vr = src.chance(4);
        let null_values = src.chance(4);
        let invalid = (null_vr && !vrs.is_empty())
            || (null_values && n_values > 0)
            || targets.iter().any(Result::is_err)
            || n_values != right;
        let have_start = targets.iter().all(|t| matches!(t, Ok(Some(v)) if !v.start.is_empty()));
        let legal = readable(&m.tracked(slot).run, have_start);
        // An fmi3Error of a Float64 getter with valid arguments is a violation (below).
        let expect = get_expect::<Fmi3>(!legal || invalid, ty);
        let len = n_values + GUARD;
        let mut floats = vec![f64::from_bits(0x7ff8_dead_beef_0001); len];
        let mut ints = vec![0x5a5a_5a5a_i32; len];
        let mut bools = vec![0xa5u8; len];
        let mut strings: Vec<fmi3String> = vec![1 as fmi3String; len];
        let vr_ptr = if null_vr { null() } else { vrs.as_ptr() };
        let what = format!(
            "fmi3Get{ty:?}(vr={vrs:?}, nValues={n_values} (sum {right}), null_vr={null_vr}, null_values={null_values})"
        );
        let api = m.fmu.api;
        let s = m.call(slot, what.clone(), expect, |i| {
            let c = i.instance();
            let nvr = vrs.len();
            // SAFETY: `c` is live; `vr_ptr` has `nvr` elements and each values buffer
            // `n_values` + GUARD, unless passed as NULL (refused for counts > 0).
            unsafe {
                match ty {
                    Ty::Float64 => (api.get_float64)(
                        c,
                        vr_ptr,
                        nvr,
                        if null_values { null_mut() } else { floats.as_mut_ptr() },
                        n_values,
                    ),
                    Ty::Int32 => (api.get_int32)(
                        c,
                        vr_ptr,
                        nvr,
                        if null_values { null_mut() } else { ints.as_mut_ptr() },
                        n_values,
                    ),
                    Ty::Boolean => (api.get_boolean)(
                        c,
                        vr_ptr,
                        nvr,
                        if null_values { null_mut() } else { bools.as_mut_ptr() },
                        n_values,
                    ),
                    _ => (api.get_string)(
                        c,
                        vr_ptr,
                        nvr,
                        if null_values { null_mut() } else { strings.as_mut_ptr() },
                        n_values,
                    ),
                }
            }
        })?;
        let guards_intact = floats[n_values..].iter().all(|x| x.to_bits() == 0x7ff8_dead_beef_0001)
            && ints[n_values..].iter().all(|&x| x == 0x5a5a_5a5a)
            && bools[n_values..].iter().all(|&x| x == 0xa5)
            && strings[n_values..].iter().all(|&p| p == 1 as fmi3String);
        if !guards_intact {
            return Err(m.violation(format!("{what}: wrote beyond nValues"), Vec::new()));
        }
        if s == fmi3Error && matches!(expect, Expect::Done(_)) {
            return Err(m.violation(
                format!(
                    "{what}: valid arguments, yet fmi3Error: the model computed a non-finite value"
                ),
                m.tracked(slot).inst.log().all().into_iter().rev().take(3).collect(),
            ));
        }
        if s != fmi3OK {
            return Ok(());
        }
        let bad = match ty {
            Ty::Float64 => floats[..n_values].iter().position(|x| !x.is_finite()),
            Ty::Boolean => bools[..n_values].iter().position(|&b| b > 1),
            Ty::String => strings[..n_values].iter().position(|p| p.is_null()),
            _ => None,
        };
        if let Some(k) = bad {
            return Err(m.violation(
                format!(
                    "{what}: returned fmi3OK with a bad element {k} (non-finite, not 0/1, or NULL)"
                ),
                Vec::new(),
            ));
        }
        Ok(())
    }

    fn set_values(m: &mut Master<Fmi3>, slot: usize, src: &mut impl Source, sane: bool) -> Checked {
        if !sane && src.chance(15) {
            return m.absent_type(slot, src, true);
        }
        let ty = if sane { Ty::Float64 } else { src.pick(&Ty::DRIVEN) };
        let state = m.state(slot);
        let phase = state.set_phase();
        let vrs: Vec<u32> = if sane {
            let vars: Vec<u32> = m
                .settable
                .iter()
                .filter(|v| phase.is_some_and(|p| v.settable_in(p)))
                .map(|v| v.vr)
                .collect();
            if vars.is_empty() {
                return Ok(());
            }
            (0..1 + src.below(3)).map(|_| src.pick(&vars)).collect()
        } else {
            m.pick_vrs(slot, src, ty, true)
        };
        let targets: Vec<_> = vrs.iter().map(|&vr| m.target(ty, vr)).collect();
        let right: usize =
            targets.iter().map(|t| t.map_or(1, |v| v.map_or(1, Variable::count))).sum();
        let n_values = if sane { right } else { Master::<Fmi3>::pick_n_values(src, right) };
        let null_vr = !sane && src.chance(4);
        let null_values = !sane && src.chance(4);
        let mut invalid = (null_vr && !vrs.is_empty())
            || (null_values && n_values > 0)
            || n_values != right
            || targets.iter().any(|t| !matches!(t, Ok(Some(_))));
        invalid |=
            targets.iter().flatten().flatten().any(|v| phase.is_none_or(|p| !v.settable_in(p)));
        // The variable of every value position (where the counts agree).
        let per_value: Vec<(Option<&Variable<Fmi3>>, usize)> = targets
            .iter()
            .flat_map(|t| {
                let v = t.ok().flatten();
                (0..v.map_or(1, Variable::count)).map(move |k| (v, k))
            })
            .chain(std::iter::repeat((None, 0)))
            .take(n_values)
            .collect();
        let counts = format!(", nValues={n_values} (sum {right})");
        let call = Setter { ty, vrs: &vrs, per_value, counts, null_vr, null_values, invalid };
        m.set_drawn(slot, src, sane, call)
    }

    /// Mostly 0 and 1; else anything from 2 to 255.
    fn draw_bool(src: &mut impl Source) -> Bool {
        if src.chance(75) { src.below(2) as Bool } else { 2 + src.below(254) as Bool }
    }

    fn bool_refused(b: Bool) -> bool {
        b > 1
    }

    unsafe fn set_raw(inst: &Instance<Fmi3>, ty: Ty, a: SetArgs<Fmi3>) -> u32 {
        let (api, c) = (inst.api(), inst.instance());
        // SAFETY: `c` is live; the pointers are NULL or valid for `nvr` and `n_values`
        // elements (the caller's duty).
        unsafe {
            match ty {
                Ty::Float64 => (api.set_float64)(c, a.vrs, a.nvr, a.floats, a.n_values),
                Ty::Int32 => (api.set_int32)(c, a.vrs, a.nvr, a.ints, a.n_values),
                Ty::Boolean => (api.set_boolean)(c, a.vrs, a.nvr, a.bools, a.n_values),
                _ => (api.set_string)(c, a.vrs, a.nvr, a.strings, a.n_values),
            }
        }
    }

    /// Every Float64, Int32 and Boolean value as bits, when values are readable (`None` if
    /// not). Every read must succeed; Float64s must be finite and Booleans 0 or 1.
    fn snapshot(m: &mut Master<Fmi3>, slot: usize) -> Result<Option<Vec<u64>>, Violation> {
        if !m.allows(slot, Function::Get) {
            return Ok(None);
        }
        let t = m.tracked(slot);
        let before = t.inst.log().len();
        match t.inst.snapshot() {
            Ok(bits) => {
                m.check_values(&bits)?;
                Ok(Some(bits))
            }
            Err(statuses) => {
                let new = t.inst.log().since(before);
                Err(m.violation(
                    format!(
                        "reading every value (valid arguments) returned {:?}",
                        statuses.map(status_name)
                    ),
                    new,
                ))
            }
        }
    }

    fn check_now(m: &mut Master<Fmi3>, slot: usize) -> Checked {
        Fmi3::snapshot(m, slot).map(|_| ())
    }

    fn numbers(inst: &Instance<Fmi3>, ty: Ty, vrs: &[u32]) -> Option<Vec<f64>> {
        // A refused read leaves NaN or i32::MIN, which the bounds then judge.
        Some(if ty == Ty::Float64 {
            inst.get_float64(vrs).1
        } else {
            inst.get_int32(vrs).1.into_iter().map(f64::from).collect()
        })
    }
}

impl Master<Fmi3> {
    /// A value reference for a call of type `ty`: mostly one of that type, sometimes `time`
    /// (0, a Float64), one of another type, unknown, or huge.
    fn pick_vr(&self, src: &mut impl Source, ty: Ty) -> u32 {
        let md = &self.fmu.md;
        match src.below(10) {
            0..=6 => {
                let valid = md.all(ty);
                if valid.is_empty() { src.below(4) as u32 } else { src.pick(&valid) }
            }
            7 => md.vr_end() + src.below(3) as u32,
            8 => src.pick(&[u32::MAX, u32::MAX - 1, 1 << 31, 0]),
            _ => src.below(md.vr_end() as usize) as u32,
        }
    }

    /// Value references for a call of type `ty` (for a setter: often settable ones).
    fn pick_vrs(&self, slot: usize, src: &mut impl Source, ty: Ty, for_set: bool) -> Vec<u32> {
        let n = match src.below(20) {
            0 => 0,
            1 => 10 + src.below(40),
            _ => 1 + src.below(5),
        };
        let phase = self.state(slot).set_phase();
        let settable: Vec<u32> = self
            .fmu
            .md
            .of_type(ty)
            .filter(|v| phase.is_some_and(|p| v.settable_in(p)))
            .map(|v| v.vr)
            .collect();
        (0..n)
            .map(|_| {
                if for_set && !settable.is_empty() && src.chance(60) {
                    src.pick(&settable)
                } else {
                    self.pick_vr(src, ty)
                }
            })
            .collect()
    }

    /// The variable behind `vr` in a call of type `ty`: `Ok(None)` for `time` in a Float64
    /// call, `Err` if the value reference is unknown or of another type.
    fn target(&self, ty: Ty, vr: u32) -> Result<Option<&'static Variable<Fmi3>>, ()> {
        match self.fmu.md.lookup(vr) {
            Some(v) if v.causality == "independent" && ty == Ty::Float64 => Ok(None),
            Some(v) if v.ty == ty && v.causality != "independent" => Ok(Some(v)),
            _ => Err(()),
        }
    }

    /// nValues for these value references: mostly the sum of their element counts, else
    /// too small, too large, or zero.
    fn pick_n_values(src: &mut impl Source, right: usize) -> usize {
        match src.below(10) {
            0 => right.saturating_sub(1 + src.below(4)),
            1 => right + 1 + src.below(4),
            2 if right > 0 => 0,
            _ => right,
        }
    }

    /// A getter or setter of a type the FMU has no variable of: any value reference is
    /// unknown (refused); none, with nValues 0, is a call that does nothing.
    fn absent_type(&mut self, slot: usize, src: &mut impl Source, set: bool) -> Checked {
        let which = src.below(10);
        let names = [
            "Float32", "Int8", "UInt8", "Int16", "UInt16", "UInt32", "Int64", "UInt64", "Binary",
            "Clock",
        ];
        let nvr = if src.chance(25) { 0 } else { 1 + src.below(3) };
        let vrs: Vec<u32> = (0..nvr).map(|_| self.pick_vr(src, Ty::Float64)).collect();
        // Clocks have no nValues argument.
        let n_values = if which == 9 || src.chance(70) { nvr } else { nvr + 1 };
        let legal = if set {
            self.allows(slot, Function::Set)
        } else {
            readable(&self.tracked(slot).run, nvr == 0)
        };
        let expect = if legal && nvr == 0 && n_values == 0 {
            Expect::Done(OK_ONLY)
        } else {
            Expect::Refused
        };
        let mut buf = [0u64; 8];
        let mut sizes = [0usize; 8];
        let mut binaries: [*const u8; 8] = [null(); 8];
        let api = self.fmu.api;
        let what = format!(
            "fmi3{}{}(vr={vrs:?}, nValues={n_values})",
            if set { "Set" } else { "Get" },
            names[which]
        );
        self.call(slot, what, expect, |i| {
            let c = i.instance();
            let v = vrs.as_ptr();
            let out = buf.as_mut_ptr();
            // SAFETY: `c` is live; every buffer has room for 8 ≥ n_values elements of any
            // of the types (u64 is the widest).
            unsafe {
                match (set, which) {
                    (false, 0) => (api.get_float32)(c, v, nvr, out.cast(), n_values),
                    (false, 1) => (api.get_int8)(c, v, nvr, out.cast(), n_values),
                    (false, 2) => (api.get_uint8)(c, v, nvr, out.cast(), n_values),
                    (false, 3) => (api.get_int16)(c, v, nvr, out.cast(), n_values),
                    (false, 4) => (api.get_uint16)(c, v, nvr, out.cast(), n_values),
                    (false, 5) => (api.get_uint32)(c, v, nvr, out.cast(), n_values),
                    (false, 6) => (api.get_int64)(c, v, nvr, out.cast(), n_values),
                    (false, 7) => (api.get_uint64)(c, v, nvr, out, n_values),
                    (false, 8) => (api.get_binary)(
                        c,
                        v,
                        nvr,
                        sizes.as_mut_ptr(),
                        binaries.as_mut_ptr(),
                        n_values,
                    ),
                    (false, _) => (api.get_clock)(c, v, nvr, out.cast()),
                    (true, 0) => (api.set_float32)(c, v, nvr, out.cast(), n_values),
                    (true, 1) => (api.set_int8)(c, v, nvr, out.cast(), n_values),
                    (true, 2) => (api.set_uint8)(c, v, nvr, out.cast(), n_values),
                    (true, 3) => (api.set_int16)(c, v, nvr, out.cast(), n_values),
                    (true, 4) => (api.set_uint16)(c, v, nvr, out.cast(), n_values),
                    (true, 5) => (api.set_uint32)(c, v, nvr, out.cast(), n_values),
                    (true, 6) => (api.set_int64)(c, v, nvr, out.cast(), n_values),
                    (true, 7) => (api.set_uint64)(c, v, nvr, out, n_values),
                    (true, 8) => {
                        (api.set_binary)(c, v, nvr, sizes.as_ptr(), binaries.as_ptr(), n_values)
                    }
                    (true, _) => (api.set_clock)(c, v, nvr, out.cast()),
                }
            }
        })?;
        Ok(())
    }

    /// Float64s finite, Booleans 0 or 1, in a snapshot.
    fn check_values(&self, bits: &[u64]) -> Checked {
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
}
