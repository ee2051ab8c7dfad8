//! fmi3InstantiateCoSimulation (hostile names, tokens, resource paths, a NULL logger,
//! eventModeUsed, earlyReturnAllowed, requiredIntermediateVariables, boolean bytes),
//! fmi3EnterInitializationMode with its experiment, and fmi3SetDebugLogging. (The life cycle
//! without arguments, exit, terminate and reset, is [`crate::fuzz::Master::lifecycle`].)

use std::ptr::null;

use super::oracle::{STRICT_SCALAR_BOOLEANS, is_bool};
use crate::fmi3::Fmi3;
use crate::fmi3::logger;
use crate::fmi3::types::*;
use crate::fuzz::values::CStrings;
use crate::fuzz::{Checked, Instantiation, Master};
use crate::instance::LogBook;
use crate::source::Source;

/// A scalar boolean argument: mostly `value`, and under [`STRICT_SCALAR_BOOLEANS`]
/// sometimes a byte from 2 to 255.
pub(super) fn scalar_bool(src: &mut impl Source, value: bool, hostile_percent: usize) -> Bool {
    if STRICT_SCALAR_BOOLEANS && src.chance(hostile_percent) {
        2 + src.below(254) as Bool
    } else {
        u8::from(value)
    }
}

impl Instantiation for Fmi3 {
    /// fmi3InstantiateCoSimulation into `slot` (freeing what is there), with hostile
    /// arguments unless `good`.
    fn create(m: &mut Master<Fmi3>, slot: usize, src: &mut impl Source, good: bool) -> Checked {
        m.free(slot);
        let md = &m.fmu.md;
        let names: [Option<&[u8]>; 4] =
            [Some(b"fuzz3"), None, Some(b""), Some(b"\xff\xfe instance")];
        let name = if good || src.chance(80) { names[0] } else { src.pick(&names) };
        let mut tokens = m.hostile_tokens();
        tokens.push(Some(format!("{} ", md.token).into_bytes()));
        let token_choice = if good || src.chance(85) { 0 } else { src.below(tokens.len()) };
        // FMI 3.0 resourcePath: an absolute native path (not a URI). Nothing these FMUs do
        // needs it: any value, however odd, is taken or ignored (with a warning).
        let resources: [Option<&[u8]>; 9] = [
            None,
            Some(b""),
            Some(b"/tmp/fmu-tests-no-such-folder/resources/"),
            Some(b"file:///tmp/resources"),
            Some(b"relative/path"),
            Some(b"/\xff\xfe/"),
            Some("/été/fmu/resources/".as_bytes()),
            Some(b"%zz%"),
            Some(b"/"),
        ];
        let resource = if good { None } else { src.pick(&resources) };
        let has_logger = good || src.chance(92);
        let flags =
            [src.chance(20), src.chance(40), !good && src.chance(10), !good && src.chance(10)];
        let [visible, logging_on, event_mode_used, early_return_allowed] =
            flags.map(|f| scalar_bool(src, f, 5));
        // requiredIntermediateVariables: none, a list (of valid or unknown value references),
        // or a NULL array with a non-zero count.
        let list: Vec<u32> = vec![1, 2, 9999];
        let required = if good || src.chance(80) { 0 } else { 1 + src.below(3) };
        let (req_ptr, n_req) = match required {
            0 => (null(), 0),
            1 => (list.as_ptr(), 2),
            2 => (list.as_ptr(), 3),
            _ => (null(), 1 + src.below(3)),
        };
        let strings = CStrings::new([name, tokens[token_choice].as_deref(), resource]);
        let [c_name, c_token, c_resource] = strings.ptrs[..] else { unreachable!() };
        let book = Box::<LogBook>::default();
        let what = format!(
            "fmi3InstantiateCoSimulation(name={:?}, token#{token_choice}, resource={:?}, \
             logger={has_logger}, visible={visible}, loggingOn={logging_on}, \
             eventModeUsed={event_mode_used}, earlyReturnAllowed={early_return_allowed}, \
             required#{required} n={n_req})",
            name.map(String::from_utf8_lossy),
            resource.map(String::from_utf8_lossy)
        );
        m.note(format!("[{slot}] {what}"));
        // SAFETY: every pointer is NULL or valid for the call (`req_ptr` is NULL only to be
        // refused, or with n = 0); `book` lives as long as the instance (it moves into the
        // `Instance<Fmi3>` below).
        let c = unsafe {
            (m.fmu.api.instantiate_co_simulation)(
                c_name,
                c_token,
                c_resource,
                visible,
                logging_on,
                event_mode_used,
                early_return_allowed,
                req_ptr,
                n_req,
                book.environment(),
                if has_logger { logger() } else { None },
                null(),
            )
        };
        m.stats.calls += 1;
        let booleans = [visible, logging_on, event_mode_used, early_return_allowed];
        // FMI 3.0 §2.3.1: a non-empty instanceName with a character that is not white space
        // (the non-UTF-8 one has such characters), and eventModeUsed only with hasEventMode
        // (these FMUs have none).
        let name_ok = name.is_some_and(|n| !n.iter().all(u8::is_ascii_whitespace));
        let valid = token_choice == 0
            && name_ok
            && booleans.iter().all(|&b| is_bool(b))
            && event_mode_used == 0
            && !(req_ptr.is_null() && n_req > 0);
        // What the runtime switches on at instantiation: everything with loggingOn, else no
        // category (only errors are sent).
        let on = logging_on == 1;
        let logging: Vec<bool> = md.log_categories.iter().map(|_| on).collect();
        if !valid {
            let log = book.all();
            m.check_refused_instantiation(&what, c, &log, has_logger)?;
            let arguments = ["visible", "loggingOn", "eventModeUsed", "earlyReturnAllowed"];
            if has_logger && let Some(k) = booleans.iter().position(|&b| !is_bool(b)) {
                m.check_named(&log, arguments[k], &what)?;
            }
            if let Err(why) = m.check_lines(&logging, "", fmi3Error, &log) {
                return Err(m.violation(format!("{what}: {why}"), log));
            }
            m.stats.refused += 1;
            return Ok(());
        }
        // SAFETY: `c` is NULL or a live instance whose environment is `book`; only the
        // `Instance<Fmi3>` made of it frees it.
        m.slots[slot] =
            Some(unsafe { m.adopt(&what, c, book, String::new(), has_logger, logging) }?);
        Ok(())
    }
}

impl Master<Fmi3> {
    /// fmi3EnterInitializationMode ([`Master::experiment`]): a refusal for a defined flag
    /// other than 0 or 1 names it.
    pub(super) fn enter_initialization_mode(
        &mut self,
        slot: usize,
        src: &mut impl Source,
        good: bool,
    ) -> Checked {
        let (defined, legal, before) = self.experiment(slot, src, good)?;
        if legal && self.tracked(slot).has_logger {
            let what = format!("fmi3EnterInitializationMode (defined flags {defined:?})");
            let names = ["toleranceDefined", "stopTimeDefined"];
            if let Some(k) = defined.iter().position(|d| !matches!(d, 0 | 1)) {
                self.check_named(&self.lines_since(slot, before), names[k], &what)?;
            }
        }
        Ok(())
    }

    /// fmi3SetDebugLogging with valid, unknown, NULL and non-UTF-8 category names.
    pub(super) fn set_debug_logging(&mut self, slot: usize, src: &mut impl Source) -> Checked {
        let on_value = src.chance(60);
        let on = scalar_bool(src, on_value, 15);
        let n = if src.chance(10) { 0 } else { 1 + src.below(4) };
        let names = self.draw_categories(src, n, &[b"logNonsense", b"logCalls\xff"]);
        let null_array = n > 0 && src.chance(5);
        let refused_for_the_byte = self.debug_logging(slot, i32::from(on), &names, null_array)?;
        if let Some(before) = refused_for_the_byte
            && self.tracked(slot).has_logger
        {
            self.check_named(&self.lines_since(slot, before), "loggingOn", "fmi3SetDebugLogging")?;
        }
        Ok(())
    }
}
