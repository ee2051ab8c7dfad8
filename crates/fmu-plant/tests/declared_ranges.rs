//! The declared `[min, max]` of every Real and Integer parameter and input is the model's
//! domain: each bound, and the next double (or integer) inside it, is accepted by the
//! setter, and fmi2ExitInitializationMode and one communication step succeed with every
//! output finite; the next value outside each bound is one the runtime refuses
//! (`fmi_runtime::access::within_bounds`, its check before any setter).
//!
//! Two conditions are joint and FMI 2.0 min/max cannot state them ([`JOINT`]): for those
//! variables a value inside the range may be refused, but only by the step (fmi2Discard,
//! the instance stays usable), never by the setter or at initialization.

use fmi2_slave::{Experiment, InstanceContext, Model, ModelError, NoLog};
use fmu_plant::{INTERFACE, PlantModel};
use model_description::{BaseType, Causality, Var};

/// The variables (and elements, 0-based) whose domain is a joint condition, and why.
const JOINT: &[(&str, std::ops::Range<u32>, &str)] = &[
    (
        "theta_scale",
        0..12,
        "the inertial factors: M(q) positive definite depends on them together and on q",
    ),
    ("max_substeps", 0..1, "whether a step fits in it depends on the step size and tolerance"),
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

/// Why the model refuses `value` for element `element` of `var` somewhere between the setter
/// and the first step's outputs; `None` if it does not. `joint`: only a refused step counts
/// (as long as the setter and the initialization accept the value).
fn refusal(var: &Var, vr: u32, value: f64, joint: bool) -> Option<String> {
    let context = InstanceContext { instance_name: "ranges".into(), resource_dir: None };
    let mut m = PlantModel::instantiate(&context).unwrap();
    let set = match var.ty {
        BaseType::Real => m.set_real(vr, value),
        _ => m.set_integer(vr, value as i32),
    };
    let experiment = Experiment { start_time: 0.0, stop_time: None, tolerance: None };
    let init = set
        .and_then(|()| m.values_set())
        .and_then(|()| m.enter_initialization(&experiment, &mut NoLog))
        .and_then(|()| m.exit_initialization(&mut NoLog));
    if let Err(e) = init {
        return Some(e.to_string());
    }
    match m.do_step(0.0, 5e-4, &mut NoLog) {
        Ok(()) => {}
        Err(ModelError::Discard(_) | ModelError::Terminal(_)) if joint => return None,
        Err(e) => return Some(e.to_string()),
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
