//! fmi2DoStep with good and hostile communication points and step sizes; an accepted step
//! moves the tracked time, a discarded one must leave every value as it was.

use fmi_runtime::fmi2::ffi::*;

use super::master::Master;
use super::oracle::{
    ANY_OUTCOME, Expect, Function, Phase, Violation, allowed, is_boolean, point_tolerance,
    step_is_valid, ulp,
};
use super::values::NASTY;
use crate::md::BaseType;
use crate::source::Source;

/// Step sizes a hostile master likes: the default, small and large ones, 1e308 (an end that
/// is still finite), and invalid ones.
pub(crate) const STEP_SIZES: [f64; 24] = [
    5e-4,
    5e-4,
    1e-3,
    2.5e-4,
    1e-6,
    1e-9,
    1e-2,
    0.1,
    1.0,
    10.0,
    1e3,
    1e300,
    1e308,
    1e-12,
    1e-20,
    1e-300,
    0.0,
    -0.0,
    -5e-4,
    5e-324,
    f64::NAN,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::MAX,
];

/// The communication point and step size of an fmi2DoStep / fmi3DoStep for an instance at
/// time `now` (started at `start`): the default step at `now` when `good`, else now and then
/// hostile. Step sizes at the edge of what `now` can represent (t + h == t, or t plus one
/// ulp, or just enough), or from [`STEP_SIZES`]; points well inside (a tenth) or well
/// outside (ten times, a whole step) the tolerance of `step_is_valid`, skipped or repeated
/// intervals, the start time, or [`NASTY`] values.
pub(crate) fn communication_step(
    src: &mut impl Source,
    now: f64,
    start: f64,
    default_h: f64,
    good: bool,
) -> (f64, f64) {
    let h = if good || src.chance(50) {
        default_h
    } else if src.chance(20) {
        src.pick(&[0.5, 1.0, 1.9, 2.0, 4.0]) * ulp(now)
    } else {
        src.pick(&STEP_SIZES)
    };
    let tol = point_tolerance(now).min(0.5 * h.abs());
    let t = if good {
        now
    } else {
        match src.below(100) {
            0..=64 => now,
            65..=69 => now + tol * 0.1 * (src.unit() - 0.5),
            70..=72 => now + src.pick(&[10.0, -10.0]) * tol,
            // A skipped or a repeated interval.
            73..=77 => now + src.pick(&[1.0, -1.0, 2.0]) * h,
            78..=84 => now + src.pick(&[1e-6, -1e-6, 1e-3, 1.0]) * now.abs().max(1.0),
            85..=89 => start,
            _ => src.pick(&NASTY),
        }
    };
    (t, h)
}

impl Master {
    pub(super) fn do_step(
        &mut self,
        slot: usize,
        src: &mut impl Source,
        good: bool,
    ) -> Result<(), Violation> {
        let run = self.tracked(slot).run;
        let now = run.time;
        let default_h = self.fmu.md.default_step.unwrap_or(1e-3);
        let (t, h) = communication_step(src, now, run.start, default_h, good);
        let no_prior = src.pick(&[fmi2False, fmi2True, fmi2True, 3, 255, -1]);
        let end = t + h;
        let invalid = !step_is_valid(now, run.stop, t, h) || !is_boolean(no_prior);
        let legal = allowed(Function::DoStep, run.phase);
        let expect = if !legal || invalid { Expect::Refused } else { Expect::Done(ANY_OUTCOME) };
        let before =
            if matches!(expect, Expect::Done(_)) { Some(self.snapshot(slot)?) } else { None };
        let s = self.call(
            slot,
            format!("fmi2DoStep(t={t:e}, h={h:e}, noSetPrior={no_prior}) at time {now:e}"),
            expect,
            |i| {
                // SAFETY: `c` is live.
                unsafe { (i.api().do_step)(i.component(), t, h, no_prior) }
            },
        )?;
        let Some(before) = before else { return Ok(()) };
        match s {
            fmi2OK | fmi2Warning => {
                self.stats.steps_ok += 1;
                let run = &mut self.tracked_mut(slot).run;
                run.time = end;
                run.last_step = fmi2OK;
                run.terminal = Some(false);
            }
            fmi2Discard => {
                self.stats.steps_discarded += 1;
                let run = &mut self.tracked_mut(slot).run;
                run.phase = Phase::StepFailed;
                run.last_step = fmi2Discard;
                run.terminal = None;
                let after = self.snapshot(slot)?;
                if let (Some(before), Some(after)) = (&before, &after)
                    && after != before
                {
                    let md = &self.fmu.md;
                    let names: Vec<String> = md
                        .all(BaseType::Real)
                        .iter()
                        .chain(&md.all(BaseType::Integer))
                        .zip(before.iter().zip(after))
                        .filter(|(_, (a, b))| a != b)
                        .map(|(vr, _)| format!("vr {vr}"))
                        .collect();
                    return Err(self.violation(
                        format!(
                            "a discarded step changed values it must leave as they were: {names:?}"
                        ),
                        Vec::new(),
                    ));
                }
            }
            _ => self.after_model_call(slot, s),
        }
        self.check_reals(slot)
    }
}
