//! The values both versions draw alike for their setters: a Real (Float64) or Integer
//! (Int32) near the start value, at and beyond the declared bounds, or hostile, capped
//! where a setting bounds a step's work.

use super::{Hostile, Master, NASTY};
use crate::md::Variable;
use crate::source::Source;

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
}
