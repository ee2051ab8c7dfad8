//! fmi2Instantiate (hostile names, types, GUIDs, resource locations, callbacks) and
//! fmi2SetupExperiment. (The life cycle without arguments, enter/exit initialization mode,
//! terminate and reset, is [`crate::fuzz::Master::lifecycle`].)

use std::ptr::null;

use crate::fmi2::types::*;

use super::oracle::is_boolean;
use crate::fmi2::Fmi2;
use crate::fmi2::callbacks;
use crate::fuzz::values::CStrings;
use crate::fuzz::{Checked, Instantiation, Master};
use crate::instance::LogBook;
use crate::source::Source;

impl Instantiation for Fmi2 {
    /// fmi2Instantiate into `slot` (freeing what is there), with hostile arguments unless
    /// `good`.
    fn create(m: &mut Master<Fmi2>, slot: usize, src: &mut impl Source, good: bool) -> Checked {
        m.free(slot);
        let md = &m.fmu.md;
        let long = "n".repeat(300);
        let names: [Option<&str>; 6] =
            [Some("fuzz"), Some(""), None, Some(&long), Some("%s%n%d%%"), Some("ünïcode name")];
        let name = if good { Some("fuzz") } else { src.pick(&names) };
        let fmu_type = if good || src.chance(85) {
            fmi2CoSimulation
        } else {
            src.pick(&[fmi2ModelExchange, 7, u32::MAX])
        };
        let guids = m.hostile_tokens();
        let guid_choice = if good || src.chance(85) { 0 } else { src.below(guids.len()) };
        let guid = guids[guid_choice].clone();
        // The resources are not needed by these FMUs: any location, however odd, must be
        // taken (or ignored) without a panic. Non-ASCII and percent-encoded paths are
        // common (user names with accents).
        let resources: [Option<&[u8]>; 14] = [
            None,
            Some(b"file:///tmp/fmu-tests-no-such-folder/resources"),
            Some(b""),
            Some(b"http://example.com/resources"),
            Some(b"file:%zz%"),
            Some(b"file:///\xff\xfe"),
            Some("/été/fmu/resources".as_bytes()),
            Some("abcdé".as_bytes()),
            Some("€€".as_bytes()),
            Some("é".as_bytes()),
            Some("file:///%C3%A9t%C3%A9/fmu/resources".as_bytes()),
            Some("file:///été/fmu/resources".as_bytes()),
            Some("file://€/x".as_bytes()),
            Some(b"file:///%"),
        ];
        let resource = if good { None } else { src.pick(&resources) };
        let functions = if good || src.chance(94) { 0 } else { 1 + src.below(2) };
        // Anything but 0 and 1 is refused (fmi2Instantiate returns NULL), so rarely.
        let visible = if good || src.chance(90) {
            src.pick(&[fmi2False, fmi2True])
        } else {
            src.pick(&[5, -1])
        };
        let logging_on = if src.chance(50) {
            fmi2False
        } else if good || src.chance(80) {
            fmi2True
        } else {
            src.pick(&[7, 2])
        };

        let strings = CStrings::new([name.map(str::as_bytes), guid.as_deref(), resource]);
        let [c_name, c_guid, c_resource] = strings.ptrs[..] else { unreachable!() };
        let book = Box::<LogBook>::default();
        let mut cb = callbacks(&book);
        if functions == 2 {
            cb.logger = None;
        }
        let cb_ptr: *const fmi2CallbackFunctions = if functions == 1 { null() } else { &cb };
        let what = format!(
            "fmi2Instantiate(name={name:?}, type={fmu_type}, guid#{guid_choice}, resource={:?}, functions#{functions}, visible={visible}, loggingOn={logging_on})",
            resource.map(String::from_utf8_lossy)
        );
        m.note(format!("[{slot}] {what}"));
        // SAFETY: every pointer is NULL or valid for the call; the FMU copies `cb`, and
        // `book` lives as long as the instance (it moves into the `Instance<Fmi2>` below).
        let c = unsafe {
            (m.fmu.api.instantiate)(
                c_name, fmu_type, c_guid, c_resource, cb_ptr, visible, logging_on,
            )
        };
        m.stats.calls += 1;
        // FMI 2.0 §2.1.5: a non-empty instanceName with a character that is no white space.
        let name_ok = name.is_some_and(|n| !n.chars().all(char::is_whitespace));
        let arguments_ok = name_ok
            && guid_choice == 0
            && functions == 0
            && is_boolean(visible)
            && is_boolean(logging_on);
        // A Model Exchange instance of an FMU that declares Model Exchange is not this
        // master's (its state machine is Co-Simulation's): it must be created, and is freed
        // at once.
        if fmu_type == fmi2ModelExchange && md.model_exchange && arguments_ok {
            if c.is_null() {
                return Err(m.violation(
                    format!("{what}: NULL, but the modelDescription declares <ModelExchange>"),
                    book.all(),
                ));
            }
            // SAFETY: the live instance just created, which nobody else holds.
            unsafe { (m.fmu.api.free_instance)(c) };
            return Ok(());
        }
        let valid = fmu_type == fmi2CoSimulation
            && name_ok
            && guid_choice == 0
            && functions == 0
            && is_boolean(visible)
            && is_boolean(logging_on);
        if !valid {
            return m.check_refused_instantiation(&what, c, &book.all(), functions == 0);
        }
        let on = logging_on != fmi2False;
        // The runtime's rule (fmi_runtime::fmi2::log): everything with loggingOn, else the warnings
        // and the reasons of refused steps.
        let logging: Vec<bool> = md
            .log_categories
            .iter()
            .map(|c| on || c == "logStatusWarning" || c == "logStatusDiscard")
            .collect();
        let seen_name = name.unwrap_or("").to_string();
        // SAFETY: `c` is NULL or a live component whose callbacks point at `book`; only the
        // `Instance<Fmi2>` made of it frees it.
        m.slots[slot] = Some(unsafe { m.adopt(&what, c, book, seen_name, true, logging) }?);
        Ok(())
    }
}
