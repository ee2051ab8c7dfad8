//! Test support (feature `test-support`, for the FMU crates' tests): the walk over a
//! variable table's declared ranges.
//!
//! The declared `[min, max]` of every Real and Integer parameter and input is the model's
//! domain. [`check`] checks it for one [`Model`]: each declared bound, and the next double
//! (or integer) inside it, is accepted by the setter and `values_set`, initialization and
//! one communication step of 0.5 ms succeed, and every Real is finite after that step; the
//! next value outside each bound is one the runtime refuses before any setter
//! ([`access::within_bounds`]).
//!
//! What involves several variables at once (or the step size) cannot be stated by a
//! min/max: the model lists those variables as [`Joint`] conditions. For them a value
//! inside the range may be refused, but only where the condition says ([`RefusedAt`]);
//! everything before that point must still accept it.

use std::ops::Range;

use model_description::{BaseType, Causality, Var};

use crate::access;
use crate::model::{Experiment, InstanceContext, Model, ModelError, NoLog};

/// A domain that min/max cannot state: a value inside the declared range of these elements
/// may be refused, at [`Joint::refused_at`].
#[derive(Debug, Clone)]
pub struct Joint {
    /// The variable's name in the table.
    pub variable: &'static str,
    /// Its elements (0-based) that the condition concerns.
    pub elements: Range<u32>,
    /// Where the model may refuse a value inside the range.
    pub refused_at: RefusedAt,
    /// Why min/max cannot state the condition.
    pub why: &'static str,
}

/// Where a model may refuse a value of a [`Joint`] variable that is inside its range.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RefusedAt {
    /// The first step refuses it (`ModelError::Discard` or `Terminal`, not `Error`); the
    /// setter and the initialization accept the value.
    Step,
    /// `exit_initialization` refuses it with a message that names the variable; the setter
    /// accepts the value.
    ExitInitialization,
}

/// Walk every declared bound of `M`'s Real and Integer parameters and inputs (see the
/// module) and panic with one line per value the model refused inside its declared range
/// or the runtime accepted outside it. Panics too if a [`Joint`] names a variable or element
/// the table does not have, or if fewer than 100 values were walked.
#[track_caller]
pub fn check<M: Model>(joint: &[Joint]) {
    for j in joint {
        let var = M::INTERFACE.variables.iter().find(|v| v.name == j.variable);
        let var =
            var.unwrap_or_else(|| panic!("joint condition on {}: no such variable", j.variable));
        assert!(
            j.elements.end <= var.count(),
            "joint condition on {}: elements {:?}",
            j.variable,
            j.elements
        );
    }
    let (mut walked, mut failures) = (0, vec![]);
    for (var, element, vr) in M::INTERFACE.scalars() {
        if !matches!(var.causality, Causality::Parameter | Causality::Input)
            || !matches!(var.ty, BaseType::Real | BaseType::Integer)
        {
            continue;
        }
        let name = var.element_name(element);
        let refused_at = joint
            .iter()
            .find(|j| j.variable == var.name && j.elements.contains(&element))
            .map(|j| j.refused_at);
        let (inside, outside) = neighbours(var);
        for value in inside {
            walked += 1;
            if let Some(why) = refusal::<M>(var, vr, value, refused_at) {
                failures.push(format!("{name} = {value:e} (declared): {why}"));
            }
        }
        for value in outside {
            walked += 1;
            if access::within_bounds(var, value) {
                failures.push(format!("{name} = {value:e} (outside): accepted by the runtime"));
            }
        }
    }
    assert!(walked > 100, "only {walked} values walked");
    assert!(failures.is_empty(), "{} refused:\n{}", failures.len(), failures.join("\n"));
}

/// Each declared bound with its inner neighbour, and the outer neighbours; for an Integer
/// only what an `i32` can hold.
fn neighbours(var: &Var) -> (Vec<f64>, Vec<f64>) {
    let (mut inside, mut outside) = (vec![], vec![]);
    let integer = var.ty == BaseType::Integer;
    let up = |x: f64| if integer { x + 1.0 } else { x.next_up() };
    let down = |x: f64| if integer { x - 1.0 } else { x.next_down() };
    if let Some(min) = var.min {
        inside.extend([min, up(min)]);
        outside.push(down(min));
    }
    if let Some(max) = var.max {
        inside.extend([max, down(max)]);
        outside.push(up(max));
    }
    if integer {
        let fits = |x: &f64| *x >= f64::from(i32::MIN) && *x <= f64::from(i32::MAX);
        inside.retain(fits);
        outside.retain(fits);
    }
    (inside, outside)
}

/// Why a fresh instance of `M` refuses `value` for `var` (value reference `vr`) somewhere
/// between the setter and the first step's outputs; `None` if it does not, or if it refuses
/// it where `refused_at` allows.
fn refusal<M: Model>(
    var: &Var,
    vr: u32,
    value: f64,
    refused_at: Option<RefusedAt>,
) -> Option<String> {
    let context = InstanceContext { instance_name: "declared_ranges".into(), resource_dir: None };
    let mut m = match M::instantiate(&context) {
        Ok(m) => m,
        Err(e) => return Some(format!("instantiate: {e}")),
    };
    let set = match var.ty {
        BaseType::Real => m.set_real(vr, value),
        _ => m.set_integer(vr, value as i32),
    };
    if let Err(e) = set.and_then(|()| m.values_set()) {
        return Some(format!("setter: {e}"));
    }
    let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
    if let Err(e) = m.enter_initialization(&experiment, &mut NoLog) {
        return Some(format!("enter_initialization: {e}"));
    }
    match m.exit_initialization(&mut NoLog) {
        Ok(()) => {}
        Err(e)
            if refused_at == Some(RefusedAt::ExitInitialization)
                && e.to_string().contains(var.name) =>
        {
            return None;
        }
        Err(e) => return Some(format!("exit_initialization: {e}")),
    }
    match m.do_step(0.0, 5e-4, &mut NoLog) {
        Ok(()) => {}
        Err(ModelError::Discard(_) | ModelError::Terminal(_))
            if refused_at == Some(RefusedAt::Step) =>
        {
            return None;
        }
        Err(e) => return Some(format!("do_step: {e}")),
    }
    let n = M::INTERFACE.count(BaseType::Real) as u32;
    (0..n)
        .map(|r| (r, m.get_real(r)))
        .find(|(_, x)| !x.is_finite())
        .map(|(r, x)| format!("Real {r} is {x} after the first step"))
}
