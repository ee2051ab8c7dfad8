//! fmi2SetDebugLogging, the status functions (fmi2GetStatus, fmi2Get{Real,Integer,Boolean,
//! String}Status), the functions the FMU does not provide (fmi2CancelStep, derivatives),
//! and every function called with a NULL component.

use std::ptr::{null, null_mut};

use crate::fmi2::types::*;

use super::oracle::{Expect, Function, NOT_PROVIDED, OK_ONLY, Phase};
use crate::fmi2::Fmi2;
use crate::fuzz::{Checked, Master};
use crate::source::Source;

impl Master<Fmi2> {
    // --- logging, status, the rest --------------------------------------------------------

    /// fmi2SetDebugLogging ([`Master::debug_logging`]) with valid, unknown and NULL
    /// category names.
    pub(super) fn set_debug_logging(&mut self, slot: usize, src: &mut impl Source) -> Checked {
        let on = src.pick(&[fmi2False, fmi2True, fmi2True, 9, 255]);
        let mode = src.below(10);
        let n = if mode == 0 { 0 } else { 1 + src.below(4) };
        let names = self.draw_categories(src, n, &[b"logNonsense"]);
        let null_array = n > 0 && src.chance(5);
        self.debug_logging(slot, on, &names, null_array).map(drop)
    }

    pub(super) fn get_status(&mut self, slot: usize, src: &mut impl Source) -> Checked {
        let which = src.below(5);
        let kind = src.pick(&[
            fmi2DoStepStatus,
            fmi2PendingStatus,
            fmi2LastSuccessfulTime,
            fmi2Terminated,
            4,
            99,
            u32::MAX,
        ]);
        let null_out = src.chance(8);
        let run = self.tracked(slot).run;
        let legal = self.allows(slot, Function::GetStatus);
        let provided = matches!(
            (which, kind),
            (0, fmi2DoStepStatus) | (1, fmi2LastSuccessfulTime) | (3, fmi2Terminated)
        );
        let expect = if !legal || null_out || kind > fmi2Terminated {
            Expect::Refused
        } else if provided {
            Expect::Done(OK_ONLY)
        } else {
            Expect::Done(NOT_PROVIDED)
        };
        let names = [
            "fmi2GetStatus",
            "fmi2GetRealStatus",
            "fmi2GetIntegerStatus",
            "fmi2GetBooleanStatus",
            "fmi2GetStringStatus",
        ];
        let mut status_value: fmi2Status = 99;
        let mut real_value = f64::NAN;
        let mut int_value: i32 = -7;
        let mut string_value: fmi2String = null();
        let s = self.call(
            slot,
            format!("{}(kind={kind}, null_out={null_out})", names[which]),
            expect,
            |i| {
                let c = i.component();
                let api = i.api();
                // SAFETY: `c` is live; every out-pointer is NULL or our variable.
                unsafe {
                    match which {
                        0 => (api.get_status)(
                            c,
                            kind,
                            if null_out { null_mut() } else { &mut status_value },
                        ),
                        1 => (api.get_real_status)(
                            c,
                            kind,
                            if null_out { null_mut() } else { &mut real_value },
                        ),
                        2 => (api.get_integer_status)(
                            c,
                            kind,
                            if null_out { null_mut() } else { &mut int_value },
                        ),
                        3 => (api.get_boolean_status)(
                            c,
                            kind,
                            if null_out { null_mut() } else { &mut int_value },
                        ),
                        _ => (api.get_string_status)(
                            c,
                            kind,
                            if null_out { null_mut() } else { &mut string_value },
                        ),
                    }
                }
            },
        )?;
        if s != fmi2OK || !provided {
            return Ok(());
        }
        let wrong = match which {
            0 if status_value != run.last_step => Some(format!(
                "fmi2DoStepStatus = {status_value}, the last step gave {}",
                run.last_step
            )),
            1 if real_value.to_bits() != run.time.to_bits() => Some(format!(
                "fmi2LastSuccessfulTime = {real_value:e}, the last accepted step ended at {:e}",
                run.time
            )),
            3 if run.phase != Phase::Terminated && run.terminal.is_none() => None,
            3 if int_value
                != fmi2Boolean::from(
                    run.phase == Phase::Terminated || run.terminal == Some(true),
                ) =>
            {
                Some(format!(
                    "fmi2Terminated = {int_value} in phase {:?} (terminal step: {:?})",
                    run.phase, run.terminal
                ))
            }
            _ => None,
        };
        match wrong {
            Some(w) => Err(self.violation(w, Vec::new())),
            None => Ok(()),
        }
    }

    /// The functions this FMU does not provide, and fmi2CancelStep: always refused.
    pub(super) fn unprovided(&mut self, slot: usize, src: &mut impl Source) -> Checked {
        let which = src.below(4);
        let f = [
            Function::CancelStep,
            Function::GetDirectionalDerivative,
            Function::SetRealInputDerivatives,
            Function::GetRealOutputDerivatives,
        ][which];
        let vr = [0u32, 1];
        let order = [1i32, 1];
        let mut out = [0.0f64; 2];
        let n = src.below(3);
        let null_arrays = src.chance(30);
        let s =
            self.call(slot, format!("{f:?}(n={n}, null={null_arrays})"), Expect::Refused, |i| {
                let c = i.component();
                let api = i.api();
                let vrp = if null_arrays { null() } else { vr.as_ptr() };
                let op = if null_arrays { null() } else { order.as_ptr() };
                let outp = if null_arrays { null_mut() } else { out.as_mut_ptr() };
                // SAFETY: `c` is live; arrays have 2 ≥ n elements or are NULL (never read by an
                // FMU that does not provide the function, which is what is checked).
                unsafe {
                    match which {
                        0 => (api.cancel_step)(c),
                        1 => (api.get_directional_derivative)(c, vrp, n, vrp, n, outp, outp),
                        2 => (api.set_real_input_derivatives)(c, vrp, n, op, outp),
                        _ => (api.get_real_output_derivatives)(c, vrp, n, op, outp),
                    }
                }
            })?;
        debug_assert_eq!(s, fmi2Error);
        Ok(())
    }

    /// A function called with a NULL component: fmi2Error (fmi2FreeInstance: nothing), no
    /// log line anywhere.
    pub(super) fn null_component(&mut self, src: &mut impl Source) -> Checked {
        let which = src.below(30);
        let api = self.fmu.api;
        let c = null_mut();
        let vr = [0u32];
        let mut real = [0.0f64];
        let mut int = [0i32];
        let mut string: [fmi2String; 1] = [null()];
        let mut state: fmi2FMUstate = null_mut();
        let mut size = 0usize;
        let mut status_out: fmi2Status = 0;
        let bytes = [0u8; 4];
        let books = self.log_lengths();
        self.note(format!("NULL component, function #{which}"));
        self.stats.calls += 1;
        // SAFETY: a NULL component must be refused before anything is read; every other
        // pointer is valid anyway.
        let s = unsafe {
            match which {
                0 => (api.set_debug_logging)(c, fmi2True, 0, null()),
                1 => (api.setup_experiment)(c, fmi2False, 0.0, 0.0, fmi2False, 0.0),
                2 => (api.enter_initialization_mode)(c),
                3 => (api.exit_initialization_mode)(c),
                4 => (api.terminate)(c),
                5 => (api.reset)(c),
                6 => (api.get_real)(c, vr.as_ptr(), 1, real.as_mut_ptr()),
                7 => (api.get_integer)(c, vr.as_ptr(), 1, int.as_mut_ptr()),
                8 => (api.get_boolean)(c, vr.as_ptr(), 1, int.as_mut_ptr()),
                9 => (api.get_string)(c, vr.as_ptr(), 1, string.as_mut_ptr()),
                10 => (api.set_real)(c, vr.as_ptr(), 1, real.as_ptr()),
                11 => (api.set_integer)(c, vr.as_ptr(), 1, int.as_ptr()),
                12 => (api.set_boolean)(c, vr.as_ptr(), 1, int.as_ptr()),
                13 => (api.set_string)(c, vr.as_ptr(), 1, string.as_ptr()),
                14 => (api.get_fmu_state)(c, &mut state),
                15 => (api.set_fmu_state)(c, state),
                16 => (api.free_fmu_state)(c, &mut state),
                17 => (api.serialized_fmu_state_size)(c, state, &mut size),
                18 => (api.serialize_fmu_state)(c, state, bytes.as_ptr().cast_mut().cast(), 0),
                19 => {
                    (api.de_serialize_fmu_state)(c, bytes.as_ptr().cast(), bytes.len(), &mut state)
                }
                20 => (api.get_directional_derivative)(
                    c,
                    vr.as_ptr(),
                    1,
                    vr.as_ptr(),
                    1,
                    real.as_ptr(),
                    real.as_mut_ptr(),
                ),
                21 => {
                    (api.set_real_input_derivatives)(c, vr.as_ptr(), 1, int.as_ptr(), real.as_ptr())
                }
                22 => (api.get_real_output_derivatives)(
                    c,
                    vr.as_ptr(),
                    1,
                    int.as_ptr(),
                    real.as_mut_ptr(),
                ),
                23 => (api.do_step)(c, 0.0, 1e-3, fmi2False),
                24 => (api.cancel_step)(c),
                25 => (api.get_status)(c, fmi2DoStepStatus, &mut status_out),
                26 => (api.get_real_status)(c, fmi2LastSuccessfulTime, real.as_mut_ptr()),
                27 => (api.get_integer_status)(c, fmi2DoStepStatus, int.as_mut_ptr()),
                28 => (api.get_boolean_status)(c, fmi2Terminated, int.as_mut_ptr()),
                _ => {
                    (api.free_instance)(c);
                    fmi2Error
                }
            }
        };
        self.check_null_call("component", which, s, !state.is_null() || size != 0, &books)
    }
}
