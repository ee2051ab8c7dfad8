//! fmi2DoStep with good and hostile communication points and step sizes; an accepted step
//! moves the tracked time, a discarded one must leave every value as it was.

use crate::fmi2::types::*;

use super::oracle::{ANY_OUTCOME, Expect, Function, Phase, is_boolean, step_is_valid};
use crate::fmi2::Fmi2;
use crate::fuzz::{Checked, Master, Stepping, Values};
use crate::source::Source;

impl Stepping for Fmi2 {
    fn do_step(m: &mut Master<Fmi2>, slot: usize, src: &mut impl Source, good: bool) -> Checked {
        let run = m.tracked(slot).run;
        let now = run.time;
        let (t, h) = m.draw_step(src, now, run.start, good);
        let no_prior = src.pick(&[fmi2False, fmi2True, fmi2True, 3, 255, -1]);
        let end = t + h;
        let invalid = !step_is_valid(now, run.stop, t, h) || !is_boolean(no_prior);
        let legal = m.allows(slot, Function::DoStep);
        let expect = if !legal || invalid { Expect::Refused } else { Expect::Done(ANY_OUTCOME) };
        let before =
            if matches!(expect, Expect::Done(_)) { Some(Fmi2::snapshot(m, slot)?) } else { None };
        let s = m.call(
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
                m.stats.steps_ok += 1;
                let run = &mut m.tracked_mut(slot).run;
                run.time = end;
                run.last_step = fmi2OK;
                run.terminal = Some(false);
            }
            fmi2Discard => {
                m.stats.steps_discarded += 1;
                let run = &mut m.tracked_mut(slot).run;
                run.phase = Phase::StepFailed;
                run.last_step = fmi2Discard;
                run.terminal = None;
                let after = Fmi2::snapshot(m, slot)?;
                if let (Some(before), Some(after)) = (&before, &after)
                    && after != before
                {
                    let changed = m.changed(before, after);
                    return Err(m.violation(
                        format!(
                            "a discarded step changed values it must leave as they were: {changed:?}"
                        ),
                        Vec::new(),
                    ));
                }
            }
            _ => m.after_model_call(slot, s),
        }
        m.check_reals(slot)
    }
}
