//! The functions of what the FMU does not provide (Model Exchange, Scheduled Execution,
//! event mode, clocks, configuration mode, directional and adjoint derivatives,
//! dependencies, output derivatives, fmi3EnterStepMode): refused with fmi3Error in every
//! state, changing nothing (no value, no out-argument); and every function with a NULL
//! instance: fmi3Error, nothing logged anywhere, nothing written.

use std::ptr::{null, null_mut};

use super::oracle::Expect;
use crate::fmi3::Fmi3;
use crate::fmi3::logger;
use crate::fmi3::types::*;
use crate::fmu::Fmi;
use crate::fuzz::{Checked, Master};
use crate::instance::LogBook;
use crate::source::Source;

/// The functions `Master<Fmi3>::not_provided` calls, by index: fields of the function
/// table ([`crate::fmi3::Api`]), whose C names come from the one list (`not_provided`).
const NOT_PROVIDED: [&str; 30] = [
    "enter_event_mode",
    "get_number_of_variable_dependencies",
    "get_variable_dependencies",
    "get_directional_derivative",
    "get_adjoint_derivative",
    "enter_configuration_mode",
    "exit_configuration_mode",
    "get_interval_decimal",
    "get_interval_fraction",
    "get_shift_decimal",
    "get_shift_fraction",
    "set_interval_decimal",
    "set_interval_fraction",
    "set_shift_decimal",
    "set_shift_fraction",
    "evaluate_discrete_states",
    "update_discrete_states",
    "enter_continuous_time_mode",
    "completed_integrator_step",
    "set_time",
    "set_continuous_states",
    "get_continuous_state_derivatives",
    "get_event_indicators",
    "get_continuous_states",
    "get_nominals_of_continuous_states",
    "get_number_of_event_indicators",
    "get_number_of_continuous_states",
    "enter_step_mode",
    "get_output_derivatives",
    "activate_model_partition",
];

/// The C name of function `which` of `NOT_PROVIDED`.
pub fn not_provided(which: usize) -> &'static str {
    Fmi3::symbol(NOT_PROVIDED[which])
}

/// Out-arguments of the calls below, filled with a pattern the FMU must leave alone.
struct Outs {
    sizes: [usize; 4],
    vrs: [u32; 4],
    kinds: [u32; 4],
    floats: [f64; 4],
    words: [u64; 4],
    bools: [Bool; 6],
}

impl Outs {
    fn new() -> Outs {
        Outs {
            sizes: [0x5a5a; 4],
            vrs: [0x5a5a; 4],
            kinds: [0x5a5a; 4],
            floats: [f64::from_bits(0x7ff8_0000_0000_5a5a); 4],
            words: [0x5a5a; 4],
            bools: [0xa5; 6],
        }
    }

    fn untouched(&self) -> bool {
        let fresh = Outs::new();
        self.sizes == fresh.sizes
            && self.vrs == fresh.vrs
            && self.kinds == fresh.kinds
            && self.floats.map(f64::to_bits) == fresh.floats.map(f64::to_bits)
            && self.words == fresh.words
            && self.bools == fresh.bools
    }
}

/// Calls function `which` of [`NOT_PROVIDED`] on `c` (which may be NULL).
///
/// # Safety
/// `c` is NULL or a live instance of the FMU of `api`.
unsafe fn call_not_provided(
    api: &crate::fmi3::Api,
    c: fmi3Instance,
    which: usize,
    n: usize,
    null_arrays: bool,
    o: &mut Outs,
) -> fmi3Status {
    let vr = [1u32, 2, 3, 4];
    let ins = [1.0f64; 4];
    let orders = [1i32; 4];
    let words = [1u64; 4];
    let v = if null_arrays { null() } else { vr.as_ptr() };
    let f = if null_arrays { null_mut() } else { o.floats.as_mut_ptr() };
    let b = o.bools.as_mut_ptr();
    // SAFETY: every array has 4 ≥ n elements or is NULL; out-pointers are ours. An FMU
    // that does not provide a function must not read them anyway, which is what is checked.
    unsafe {
        match which {
            0 => (api.enter_event_mode)(c),
            1 => (api.get_number_of_variable_dependencies)(c, 1, o.sizes.as_mut_ptr()),
            2 => (api.get_variable_dependencies)(
                c,
                1,
                o.sizes.as_mut_ptr(),
                o.vrs.as_mut_ptr(),
                o.sizes.as_mut_ptr().add(2),
                o.kinds.as_mut_ptr(),
                n.min(2),
            ),
            3 => (api.get_directional_derivative)(c, v, n, v, n, ins.as_ptr(), n, f, n),
            4 => (api.get_adjoint_derivative)(c, v, n, v, n, ins.as_ptr(), n, f, n),
            5 => (api.enter_configuration_mode)(c),
            6 => (api.exit_configuration_mode)(c),
            7 => (api.get_interval_decimal)(c, v, n, f, o.kinds.as_mut_ptr()),
            8 => (api.get_interval_fraction)(
                c,
                v,
                n.min(2),
                o.words.as_mut_ptr(),
                o.words.as_mut_ptr().add(2),
                o.kinds.as_mut_ptr(),
            ),
            9 => (api.get_shift_decimal)(c, v, n, f),
            10 => (api.get_shift_fraction)(
                c,
                v,
                n.min(2),
                o.words.as_mut_ptr(),
                o.words.as_mut_ptr().add(2),
            ),
            11 => (api.set_interval_decimal)(c, v, n, ins.as_ptr()),
            12 => (api.set_interval_fraction)(c, v, n, words.as_ptr(), words.as_ptr()),
            13 => (api.set_shift_decimal)(c, v, n, ins.as_ptr()),
            14 => (api.set_shift_fraction)(c, v, n, words.as_ptr(), words.as_ptr()),
            15 => (api.evaluate_discrete_states)(c),
            16 => (api.update_discrete_states)(c, b, b.add(1), b.add(2), b.add(3), b.add(4), f),
            17 => (api.enter_continuous_time_mode)(c),
            18 => (api.completed_integrator_step)(c, 0, b, b.add(1)),
            19 => (api.set_time)(c, 0.5),
            20 => (api.set_continuous_states)(c, ins.as_ptr(), n),
            21 => (api.get_continuous_state_derivatives)(c, f, n),
            22 => (api.get_event_indicators)(c, f, n),
            23 => (api.get_continuous_states)(c, f, n),
            24 => (api.get_nominals_of_continuous_states)(c, f, n),
            25 => (api.get_number_of_event_indicators)(c, o.sizes.as_mut_ptr()),
            26 => (api.get_number_of_continuous_states)(c, o.sizes.as_mut_ptr()),
            27 => (api.enter_step_mode)(c),
            28 => (api.get_output_derivatives)(c, v, n, orders.as_ptr(), f, n),
            _ => (api.activate_model_partition)(c, 1, 0.0),
        }
    }
}

impl Master<Fmi3> {
    /// A function the FMU does not provide (or another interface type's instantiation):
    /// always refused, nothing changed.
    pub(super) fn not_provided(&mut self, slot: usize, src: &mut impl Source) -> Checked {
        if src.chance(10) {
            return self.other_interface_type(src);
        }
        let which = src.below(NOT_PROVIDED.len());
        let n = src.below(4);
        let null_arrays = src.chance(30);
        let mut o = Outs::new();
        let api = self.fmu.api;
        let what = format!("{}(n={n}, null={null_arrays})", not_provided(which));
        let before = self.tracked(slot).inst.log().len();
        self.call(slot, what.clone(), Expect::Refused, |i| {
            // SAFETY: `i.instance()` is live.
            unsafe { call_not_provided(&api, i.instance(), which, n, null_arrays, &mut o) }
        })?;
        if !o.untouched() {
            return Err(
                self.violation(format!("{what}: refused but wrote an out-argument"), Vec::new())
            );
        }
        let log = self.tracked(slot).inst.log().since(before);
        if self.tracked(slot).has_logger
            && !log.iter().any(|r| r.status == fmi3Error && r.message.contains(not_provided(which)))
        {
            return Err(self.violation(
                format!("{what}: the refusal's message does not name the function"),
                log.into_iter().rev().take(2).collect(),
            ));
        }
        Ok(())
    }

    /// fmi3InstantiateScheduledExecution: NULL, with an error logged (the FMU has no
    /// Scheduled Execution); fmi3InstantiateModelExchange the same where the
    /// modelDescription declares no `<ModelExchange>`, else an instance (freed at once).
    fn other_interface_type(&mut self, src: &mut impl Source) -> Checked {
        let scheduled = src.chance(50);
        let book = LogBook::default();
        let token = std::ffi::CString::new(self.fmu.md.token.as_str()).expect("no NUL");
        let name = c"other";
        let what = if scheduled {
            "fmi3InstantiateScheduledExecution"
        } else {
            "fmi3InstantiateModelExchange"
        };
        self.note(what.to_string());
        self.stats.calls += 1;
        let api = self.fmu.api;
        // SAFETY: valid strings, a logger whose environment outlives the call; the result is
        // freed if it is not NULL.
        let c = unsafe {
            if scheduled {
                (api.instantiate_scheduled_execution)(
                    name.as_ptr(),
                    token.as_ptr(),
                    null(),
                    0,
                    0,
                    book.environment(),
                    logger(),
                    null(),
                    null(),
                    null(),
                )
            } else {
                (api.instantiate_model_exchange)(
                    name.as_ptr(),
                    token.as_ptr(),
                    null(),
                    0,
                    0,
                    book.environment(),
                    logger(),
                )
            }
        };
        let log = book.all();
        let provided = !scheduled && self.fmu.md.model_exchange;
        if !c.is_null() {
            // SAFETY: a live instance nobody else holds.
            unsafe { (api.free_instance)(c) };
            if provided {
                return Ok(());
            }
            return Err(self.violation(format!("{what} created an instance"), log));
        }
        if provided {
            return Err(self.violation(
                format!("{what}: NULL, but the modelDescription declares <ModelExchange>"),
                log,
            ));
        }
        if !log.iter().any(|r| r.status == fmi3Error) {
            return Err(self.violation(format!("{what}: refused without logging an error"), log));
        }
        self.stats.refused += 1;
        Ok(())
    }

    /// A function called with a NULL instance: fmi3Error (fmi3FreeInstance: nothing), no
    /// log line anywhere, no out-argument written.
    pub(super) fn null_instance(&mut self, src: &mut impl Source) -> Checked {
        let which = src.below(22 + NOT_PROVIDED.len());
        let api = self.fmu.api;
        let c = null_mut();
        let vr = [1u32];
        let mut o = Outs::new();
        let mut state: fmi3FMUState = null_mut();
        let bytes = [0u8; 4];
        let books = self.log_lengths();
        self.note(format!("NULL instance, function #{which}"));
        self.stats.calls += 1;
        let f = o.floats.as_mut_ptr();
        let b = o.bools.as_mut_ptr();
        let names = [c"logCalls".as_ptr()];
        // SAFETY: a NULL instance must be refused before anything is read; every other
        // pointer is valid anyway.
        let s = unsafe {
            match which {
                0 => (api.set_debug_logging)(c, 1, 1, names.as_ptr()),
                1 => (api.enter_initialization_mode)(c, 0, 0.0, 0.0, 0, 0.0),
                2 => (api.exit_initialization_mode)(c),
                3 => (api.terminate)(c),
                4 => (api.reset)(c),
                5 => (api.get_float64)(c, vr.as_ptr(), 1, f, 1),
                6 => (api.get_int32)(c, vr.as_ptr(), 1, o.kinds.as_mut_ptr().cast(), 1),
                7 => (api.get_boolean)(c, vr.as_ptr(), 1, b, 1),
                8 => (api.set_float64)(c, vr.as_ptr(), 1, [0.0].as_ptr(), 1),
                9 => (api.set_int32)(c, vr.as_ptr(), 1, [1].as_ptr(), 1),
                10 => (api.set_boolean)(c, vr.as_ptr(), 1, [0].as_ptr(), 1),
                11 => (api.set_string)(c, vr.as_ptr(), 1, [c"x".as_ptr()].as_ptr(), 1),
                12 => (api.get_fmu_state)(c, &mut state),
                13 => (api.set_fmu_state)(c, state),
                14 => (api.free_fmu_state)(c, &mut state),
                15 => (api.serialized_fmu_state_size)(c, state, o.sizes.as_mut_ptr()),
                16 => (api.serialize_fmu_state)(c, state, o.bools.as_mut_ptr(), 4),
                17 => (api.deserialize_fmu_state)(c, bytes.as_ptr(), bytes.len(), &mut state),
                18 => (api.do_step)(c, 0.0, 1e-3, 0, b, b.add(1), b.add(2), f),
                19 => (api.get_float32)(c, vr.as_ptr(), 1, o.kinds.as_mut_ptr().cast(), 1),
                20 => (api.set_uint64)(c, vr.as_ptr(), 1, o.words.as_ptr(), 1),
                21 => {
                    (api.free_instance)(c);
                    fmi3Error
                }
                k => call_not_provided(&api, c, k - 22, 1, false, &mut o),
            }
        };
        self.check_null_call("instance", which, s, !state.is_null() || !o.untouched(), &books)
    }
}
