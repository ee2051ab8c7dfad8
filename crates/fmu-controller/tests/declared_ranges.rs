//! The declared `[min, max]` of every Real and Integer parameter and input is the model's
//! domain: each bound, and the next double (or integer) inside it, is accepted by the
//! setter, and fmi2ExitInitializationMode and one communication step succeed with every
//! output finite; the next value outside each bound is one the runtime refuses
//! (`fmi_runtime::access::within_bounds`, its check before any setter).
//!
//! What involves several parameters at once cannot be stated by FMI 2.0 min/max ([`JOINT`]):
//! for those variables a value inside the range may be refused, but only at
//! fmi2ExitInitializationMode by `Config::validate`, with a message naming the variable.

use fmi2_slave::{InstanceContext, Model, NoLog};
use fmu_controller::{ControllerModel, INTERFACE};
use model_description::{BaseType, Causality, Var};

#[allow(dead_code)] // the helpers this file does not use serve the other test files
mod support;
use support::experiment;

/// The variables (and elements, 0-based) whose domain is a joint condition, and why.
const JOINT: &[(&str, std::ops::Range<u32>, &str)] = &[
    ("x0", 0..2, "the desired tool path must stay in reach of the arm (eq. 4.1)"),
    ("amplitude", 0..2, "the desired tool path must stay in reach of the arm (eq. 4.1)"),
    ("k_schedule_n", 0..1, "the breakpoint times in use must increase strictly"),
];

/// Each bound with its inner neighbour, and the outer neighbours.
fn walk(var: &Var) -> (Vec<f64>, Vec<f64>) {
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

/// Why the model refuses `value` for `var` (value reference `vr`) somewhere between the
/// setter and the first step's outputs; `None` if it does not. `joint`: a refusal at
/// fmi2ExitInitializationMode that names the variable counts as correct.
fn refusal(var: &Var, vr: u32, value: f64, joint: bool) -> Option<String> {
    let context = InstanceContext { instance_name: "ranges".into(), resource_dir: None };
    let mut m = ControllerModel::instantiate(&context).unwrap();
    let set = match var.ty {
        BaseType::Real => m.set_real(vr, value),
        _ => m.set_integer(vr, value as i32),
    };
    if let Err(e) = set.and_then(|()| m.values_set()) {
        return Some(format!("setter: {e}"));
    }
    m.enter_initialization(&experiment(), &mut NoLog).unwrap();
    match m.exit_initialization(&mut NoLog) {
        Ok(()) => {}
        Err(e) if joint && e.to_string().contains(var.name) => return None,
        Err(e) => return Some(format!("fmi2ExitInitializationMode: {e}")),
    }
    if let Err(e) = m.do_step(0.0, 5e-4, &mut NoLog) {
        return Some(format!("fmi2DoStep: {e}"));
    }
    let n = INTERFACE.count(BaseType::Real) as u32;
    (0..n)
        .map(|r| (r, m.get_real(r)))
        .find(|(_, x)| !x.is_finite())
        .map(|(r, x)| format!("Real {r} is {x} after the first step"))
}

#[test]
fn every_value_within_the_declared_range_is_accepted_and_steps_and_every_other_is_refused_by_the_runtime()
 {
    let mut failures = vec![];
    let mut walked = 0;
    for (var, element, vr) in INTERFACE.scalars() {
        if !matches!(var.causality, Causality::Parameter | Causality::Input)
            || !matches!(var.ty, BaseType::Real | BaseType::Integer)
        {
            continue;
        }
        let name = var.element_name(element);
        let joint = JOINT.iter().any(|(n, e, _)| *n == var.name && e.contains(&element));
        let (inside, outside) = walk(var);
        for value in inside {
            walked += 1;
            if let Some(why) = refusal(var, vr, value, joint) {
                failures.push(format!("{name} = {value:e} (declared): {why}"));
            }
        }
        for value in outside {
            walked += 1;
            assert!(!fmi_runtime::access::within_bounds(var, value), "{name} = {value:e}");
        }
    }
    assert!(walked > 100, "only {walked} values walked");
    assert!(failures.is_empty(), "{} refused:\n{}", failures.len(), failures.join("\n"));
}
