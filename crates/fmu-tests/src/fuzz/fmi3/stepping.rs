//! fmi3DoStep with good and hostile communication points and step sizes (the time rule of
//! the FMI 2.0 oracle, [`step_is_valid`]) and NULL out-pointers. An accepted step moves the
//! tracked time and must report no event, no early return, no termination and
//! lastSuccessfulTime = t + h; a discarded one (fmi3Discard) must leave every value bit for
//! bit as it was and report lastSuccessfulTime = the end of the last accepted step; one
//! with terminateSimulation = true makes every further fmi3DoStep a refusal until
//! fmi3Terminate, fmi3SetFMUState or fmi3Reset.

use super::lifecycle::scalar_bool;
use super::oracle::{ANY_OUTCOME, Expect, Function, is_bool};
use crate::fmi3::Fmi3;
use crate::fmi3::types::*;
use crate::fuzz::step_is_valid;
use crate::fuzz::{Checked, Master, Stepping, Values};
use crate::source::Source;

impl Stepping for Fmi3 {
    fn do_step(m: &mut Master<Fmi3>, slot: usize, src: &mut impl Source, good: bool) -> Checked {
        let run = m.tracked(slot).run;
        let now = run.time;
        let (t, h) = m.draw_step(src, now, run.start, good);
        let no_prior_value = src.chance(50);
        let no_prior = scalar_bool(src, no_prior_value, 5);
        // Each out-pointer NULL now and then.
        let nulls: [bool; 4] = std::array::from_fn(|_| !good && src.chance(3));
        let invalid = !step_is_valid(now, run.stop, t, h)
            || !is_bool(no_prior)
            || nulls.iter().any(|&n| n)
            || run.terminal;
        let legal = m.allows(slot, Function::DoStep);
        let expect = if !legal || invalid { Expect::Refused } else { Expect::Done(ANY_OUTCOME) };
        let before =
            if matches!(expect, Expect::Done(_)) { Fmi3::snapshot(m, slot)? } else { None };
        let before_log = m.tracked(slot).inst.log().len();
        let mut out = [7u8; 3];
        let mut last = f64::from_bits(0x7ff8_0000_0000_0bad);
        let s = m.call(
            slot,
            format!(
                "fmi3DoStep(t={t:e}, h={h:e}, noSetPrior={no_prior}, null={nulls:?}) at time {now:e}{}",
                if run.terminal { " after terminateSimulation" } else { "" }
            ),
            expect,
            |i| {
                let [e, ts, er] = &mut out;
                let p = |null: bool, x: *mut u8| if null { std::ptr::null_mut() } else { x };
                // SAFETY: `c` is live; every out-pointer is NULL or our variable.
                unsafe {
                    (i.api().do_step)(
                        i.instance(),
                        t,
                        h,
                        no_prior,
                        p(nulls[0], e),
                        p(nulls[1], ts),
                        p(nulls[2], er),
                        if nulls[3] { std::ptr::null_mut() } else { &mut last },
                    )
                }
            },
        )?;
        if legal && !is_bool(no_prior) && !nulls.iter().any(|&n| n) && m.tracked(slot).has_logger {
            let lines = m.lines_since(slot, before_log);
            m.check_named(&lines, "noSetFMUStatePriorToCurrentPoint", "fmi3DoStep")?;
        }
        if !matches!(expect, Expect::Done(_)) {
            return Ok(());
        }
        let [event, terminate, early] = out;
        let what = format!("fmi3DoStep(t={t:e}, h={h:e}) at time {now:e}");
        match s {
            fmi3OK | fmi3Warning => {
                m.stats.steps_ok += 1;
                if [event, terminate, early] != [0, 0, 0] || last.to_bits() != (t + h).to_bits() {
                    return Err(m.violation(
                        format!(
                            "{what}: accepted with eventHandlingNeeded={event}, terminateSimulation={terminate}, \
                             earlyReturn={early}, lastSuccessfulTime={last:e}: expected 0, 0, 0 and t + h = {:e}",
                            t + h
                        ),
                        Vec::new(),
                    ));
                }
                m.tracked_mut(slot).run.time = t + h;
            }
            fmi3Discard => {
                if event != 0 || early != 0 || terminate > 1 || last.to_bits() != now.to_bits() {
                    return Err(m.violation(
                        format!(
                            "{what}: discarded with eventHandlingNeeded={event}, terminateSimulation={terminate}, \
                             earlyReturn={early}, lastSuccessfulTime={last:e}: expected 0, a boolean, 0 and \
                             the end of the last accepted step {now:e}"
                        ),
                        Vec::new(),
                    ));
                }
                if terminate == 1 {
                    m.stats.steps_terminal += 1;
                    m.tracked_mut(slot).run.terminal = true;
                } else {
                    m.stats.steps_discarded += 1;
                }
                let after = Fmi3::snapshot(m, slot)?;
                if let (Some(before), Some(after)) = (&before, &after)
                    && after != before
                {
                    let changed = m.changed(before, after);
                    return Err(m.violation(
                        format!("{what}: a discarded step changed values: {changed:?}"),
                        Vec::new(),
                    ));
                }
            }
            _ => m.after_model_call(slot, s),
        }
        Fmi3::check_now(m, slot)
    }
}
