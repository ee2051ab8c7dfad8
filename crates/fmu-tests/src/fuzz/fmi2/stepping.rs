//! fmi2DoStep with good and hostile communication points and step sizes; an accepted step
//! moves the tracked time, a discarded one must leave every value as it was.

use crate::fmi2::types::*;
use crate::fuzz::communication_step;

use super::oracle::{
    ANY_OUTCOME, Expect, Function, Phase, Violation, allowed, is_boolean, step_is_valid,
};
use crate::fmi2::BaseType;
use crate::fmi2::Fmi2;
use crate::fuzz::Master;
use crate::source::Source;

impl Master<Fmi2> {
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
