//! Which variable may be set when, and which values it accepts (FMI 2.0 §4.2.4, the
//! footnotes on fmi2SetXXX in the Co-Simulation state table, and §2.2.7 on `min`/`max`;
//! FMI 3.0 §4.2.2 and §5.2.2 state the same rules for fmi3SetXXX).
//!
//! The rules are expressed over a version-neutral [`Phase`]; each version maps its own
//! state machine onto it (a state in which nothing may be set maps to no phase):
//!
//! * [`Phase::Instantiated`]: variables with variability ≠ constant whose `initial` is
//!   exact or approx (this includes every parameter), and inputs that have a start value.
//! * [`Phase::Initialization`]: variables with variability ≠ constant and
//!   `initial = exact`, and inputs.
//! * [`Phase::Stepping`] (FMI 2.0 *stepComplete*, FMI 3.0 *stepMode*; in Model Exchange
//!   *EventMode*): inputs and tunable parameters.
//! * [`Phase::ContinuousTime`] (Model Exchange *ContinuousTimeMode*, FMI 2.0 §3.2.3, FMI 3.0
//!   §3.2.3): continuous inputs only.
//!
//! Hence an output, a calculated parameter or a local (initial calculated) is never
//! settable, a constant and the independent variable never, a fixed parameter only before
//! the end of initialization.

use model_description::{Causality, Initial, Start, Var, Variability};

use crate::text::num;

/// Where an instance is, as far as setting values is concerned.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Phase {
    /// After instantiation (and after a reset), before initialization.
    Instantiated,
    /// Between entering and leaving initialization mode.
    Initialization,
    /// Initialized, between steps (Co-Simulation) or in an event (Model Exchange).
    Stepping,
    /// Model Exchange, between events: the importer's solver integrates.
    ContinuousTime,
}

impl Phase {
    pub const ALL: [Phase; 4] =
        [Phase::Instantiated, Phase::Initialization, Phase::Stepping, Phase::ContinuousTime];

    /// One bit per phase (for the settable masks of [`crate::index::Slot`]).
    pub const fn bit(self) -> u8 {
        1 << (self as u8)
    }

    pub const fn name(self) -> &'static str {
        match self {
            Phase::Instantiated => "Instantiated",
            Phase::Initialization => "Initialization",
            Phase::Stepping => "Stepping",
            Phase::ContinuousTime => "ContinuousTime",
        }
    }
}

/// May the variable be set in the phase? The rule above, as a `const fn` so that
/// [`crate::index`] can evaluate it at compile time.
pub const fn may_set_in(var: &Var, phase: Phase) -> bool {
    if matches!(var.variability, Variability::Constant)
        || matches!(var.causality, Causality::Independent)
    {
        return false;
    }
    let is_input = matches!(var.causality, Causality::Input);
    let initial = var.effective_initial();
    match phase {
        Phase::Instantiated => {
            matches!(initial, Some(Initial::Exact | Initial::Approx))
                || (is_input && !matches!(var.start, Start::None))
        }
        Phase::Initialization => matches!(initial, Some(Initial::Exact)) || is_input,
        Phase::Stepping => {
            is_input
                || (matches!(var.causality, Causality::Parameter)
                    && matches!(var.variability, Variability::Tunable))
        }
        Phase::ContinuousTime => is_input && matches!(var.variability, Variability::Continuous),
    }
}

/// Why a variable cannot be set: the text completes "cannot set `<name>`: …". `phase` is
/// where the instance is (`None`: a state in which nothing may be set), `state` the name of
/// the version's state for the message.
pub fn may_set(var: &Var, phase: Option<Phase>, state: &str) -> Result<(), String> {
    if var.variability == Variability::Constant {
        return Err("it is a constant".into());
    }
    if var.causality == Causality::Independent {
        return Err("it is the independent variable".into());
    }
    if phase.is_some_and(|p| may_set_in(var, p)) {
        Ok(())
    } else {
        Err(format!("{} in state {state}", describe(var)))
    }
}

fn describe(var: &Var) -> String {
    let causality = match var.causality {
        Causality::Parameter => "parameter",
        Causality::CalculatedParameter => "calculatedParameter",
        Causality::Input => "input",
        Causality::Output => "output",
        Causality::Local => "local",
        Causality::Independent => "independent",
    };
    let variability = match var.variability {
        Variability::Constant => "constant",
        Variability::Fixed => "fixed",
        Variability::Tunable => "tunable",
        Variability::Discrete => "discrete",
        Variability::Continuous => "continuous",
    };
    let mut text = format!("causality={causality}, variability={variability}");
    match var.effective_initial() {
        Some(Initial::Exact) => text.push_str(", initial=exact"),
        Some(Initial::Approx) => text.push_str(", initial=approx"),
        Some(Initial::Calculated) => text.push_str(", initial=calculated"),
        None if var.start == Start::None => text.push_str(", no start value"),
        None => {}
    }
    text
}

/// Whether a number lies within the variable's `min`/`max` (inclusive; NaN passes,
/// finiteness is checked separately): the test of [`check_bounds`] without its message.
#[inline]
pub fn within_bounds(var: &Var, value: f64) -> bool {
    !(var.min.is_some_and(|min| value < min) || var.max.is_some_and(|max| value > max))
}

/// Checks a number against the variable's `min`/`max`. The text completes
/// "value `<v>` for `<name>` …".
pub fn check_bounds(var: &Var, value: f64) -> Result<(), String> {
    if !within_bounds(var, value) {
        let lo = var.min.map_or("-inf".to_string(), |m| num(m).to_string());
        let hi = var.max.map_or("inf".to_string(), |m| num(m).to_string());
        Err(format!("is outside [min, max] = [{lo}, {hi}]"))
    } else {
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const FIXED: Var = Var::real("k").fixed_parameter().start(Start::Real(&[1.0]));
    const TUNABLE: Var = Var::real("g").tunable_parameter().start(Start::Real(&[1.0]));
    const INPUT_WITH_START: Var = Var::real("u").input().start(Start::Real(&[0.0]));
    const INPUT_WITHOUT_START: Var = Var::real("w").input();
    const OUTPUT: Var = Var::real("y").output();
    const APPROX_LOCAL: Var = Var::real("z").initial(Initial::Approx).start(Start::Real(&[0.0]));
    const CONSTANT: Var =
        Var::real("c").variability(Variability::Constant).start(Start::Real(&[1.0]));
    const CALCULATED: Var =
        Var::real("p").causality(Causality::CalculatedParameter).variability(Variability::Fixed);

    fn settable(var: &Var) -> Vec<Phase> {
        Phase::ALL.into_iter().filter(|&p| may_set(var, Some(p), p.name()).is_ok()).collect()
    }

    #[test]
    fn fixed_parameter_is_settable_only_before_the_end_of_initialization() {
        assert_eq!(settable(&FIXED), [Phase::Instantiated, Phase::Initialization]);
    }

    #[test]
    fn tunable_parameter_is_settable_also_between_steps_but_not_between_events() {
        assert_eq!(
            settable(&TUNABLE),
            [Phase::Instantiated, Phase::Initialization, Phase::Stepping]
        );
    }

    #[test]
    fn input_is_settable_when_instantiated_only_if_it_has_a_start_value() {
        assert_eq!(settable(&INPUT_WITH_START), Phase::ALL);
        assert_eq!(
            settable(&INPUT_WITHOUT_START),
            [Phase::Initialization, Phase::Stepping, Phase::ContinuousTime]
        );
    }

    #[test]
    fn outputs_calculated_parameters_and_constants_are_never_settable() {
        assert!(settable(&OUTPUT).is_empty());
        assert!(settable(&CALCULATED).is_empty());
        assert!(settable(&CONSTANT).is_empty());
        assert_eq!(
            may_set(&CONSTANT, Some(Phase::Instantiated), "Instantiated").unwrap_err(),
            "it is a constant"
        );
        let why = may_set(&OUTPUT, Some(Phase::Stepping), "StepComplete").unwrap_err();
        assert!(why.contains("causality=output") && why.contains("StepComplete"), "{why}");
        let why = may_set(&TUNABLE, None, "Terminated").unwrap_err();
        assert!(why.contains("in state Terminated"), "{why}");
    }

    #[test]
    fn approx_local_is_settable_only_as_a_guess_when_instantiated() {
        assert_eq!(settable(&APPROX_LOCAL), [Phase::Instantiated]);
    }

    #[test]
    fn bounds_are_inclusive_and_named_in_the_message() {
        let v = Var::real("d").min(0.0).max(2.5);
        assert!(check_bounds(&v, 0.0).is_ok());
        assert!(check_bounds(&v, 2.5).is_ok());
        assert_eq!(check_bounds(&v, -1e-300).unwrap_err(), "is outside [min, max] = [0, 2.5]");
        assert!(check_bounds(&Var::real("e").max(1.0), 2.0).unwrap_err().contains("[-inf, 1]"));
        assert!(check_bounds(&Var::real("f"), f64::MAX).is_ok());
        let tiny = Var::real("g").min(-5e-324).max(1e300);
        assert_eq!(
            check_bounds(&tiny, -1.0).unwrap_err(),
            "is outside [min, max] = [-5e-324, 1e300]"
        );
    }
}
