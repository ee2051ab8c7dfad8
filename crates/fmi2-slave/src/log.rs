//! Logging through the master's `fmi2CallbackLogger` (FMI 2.0 §2.1.5).
//!
//! Every message is sent with the format string `"%s"` and the message as its one argument,
//! so that a `%` in user text (a variable name, a model message) is never interpreted by the
//! master's `printf`. Categories are those of
//! [`STANDARD_LOG_CATEGORIES`](model_description::STANDARD_LOG_CATEGORIES).
//!
//! Which messages are delivered:
//! * status fmi2Error and fmi2Fatal: always (the standard expects the master to show them);
//! * every other message: when its category is switched on. `loggingOn = fmi2True` in
//!   fmi2Instantiate switches every category on; `fmi2False` only `logStatusWarning` and
//!   `logStatusDiscard` (warnings and the reason of a refused step are meant to be shown: a
//!   master that rolls back or gives up needs the cause, and discards are rare).
//!   fmi2SetDebugLogging switches the listed categories (all of them when the list is empty)
//!   on or off.

use std::ffi::{CStr, CString};

use crate::Log;
use crate::ffi::{fmi2CallbackFunctions, fmi2Discard, fmi2Error, fmi2OK, fmi2Status, fmi2Warning};

/// The log categories this runtime writes under (the names of `STANDARD_LOG_CATEGORIES`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Category {
    StatusWarning,
    StatusDiscard,
    StatusError,
    StatusFatal,
    Calls,
    Model,
}

impl Category {
    pub const ALL: [Category; 6] = [
        Category::StatusWarning,
        Category::StatusDiscard,
        Category::StatusError,
        Category::StatusFatal,
        Category::Calls,
        Category::Model,
    ];

    pub const fn c_name(self) -> &'static CStr {
        match self {
            Category::StatusWarning => c"logStatusWarning",
            Category::StatusDiscard => c"logStatusDiscard",
            Category::StatusError => c"logStatusError",
            Category::StatusFatal => c"logStatusFatal",
            Category::Calls => c"logCalls",
            Category::Model => c"logModel",
        }
    }

    pub fn name(self) -> &'static str {
        // The literals above are ASCII.
        self.c_name().to_str().unwrap_or("")
    }

    pub fn from_name(name: &str) -> Option<Category> {
        Category::ALL.into_iter().find(|c| c.name() == name)
    }
}

/// The logger of one instance: the master's callbacks, the instance name, and which
/// categories are on. Implements [`Log`] for the model.
pub struct LogSink {
    callbacks: fmi2CallbackFunctions,
    instance_name: CString,
    enabled: [bool; Category::ALL.len()],
    /// Set when a warning was logged during the current call, so that the call returns
    /// fmi2Warning instead of fmi2OK.
    pub warned: bool,
}

impl LogSink {
    /// `callbacks.logger` may be `None` (then nothing is delivered).
    pub fn new(callbacks: fmi2CallbackFunctions, instance_name: &str, logging_on: bool) -> LogSink {
        let instance_name = to_c_string(instance_name);
        let enabled = Category::ALL
            .map(|c| logging_on || matches!(c, Category::StatusWarning | Category::StatusDiscard));
        LogSink { callbacks, instance_name, enabled, warned: false }
    }

    pub fn callbacks(&self) -> fmi2CallbackFunctions {
        self.callbacks
    }

    pub fn is_on(&self, category: Category) -> bool {
        self.enabled[category as usize]
    }

    pub fn set(&mut self, category: Category, on: bool) {
        self.enabled[category as usize] = on;
    }

    pub fn set_all(&mut self, on: bool) {
        self.enabled = [on; Category::ALL.len()];
    }

    /// Sends one message if it is to be delivered (see the module documentation).
    pub fn emit(&self, status: fmi2Status, category: Category, message: &str) {
        if status < fmi2Error && !self.is_on(category) {
            return;
        }
        let Some(logger) = self.callbacks.logger else { return };
        let text = to_c_string(message);
        // SAFETY: `logger` is the function the master gave us for exactly this call
        // (fmi2CallbackFunctions.logger). Every pointer argument is a valid NUL-terminated
        // string that outlives the call (`instance_name` is owned by `self`, the category and
        // format are 'static, `text` lives until the end of this block), and the format "%s"
        // consumes exactly the one `char*` variadic argument we pass.
        unsafe {
            logger(
                self.callbacks.componentEnvironment,
                self.instance_name.as_ptr(),
                status,
                category.c_name().as_ptr(),
                c"%s".as_ptr(),
                text.as_ptr(),
            )
        }
    }

    /// A failed call: status fmi2Error, category logStatusError, always delivered.
    pub fn error(&self, message: &str) {
        self.emit(fmi2Error, Category::StatusError, message);
    }

    /// A refused step or status query: status fmi2Discard, category logStatusDiscard.
    pub fn discard(&self, message: &str) {
        self.emit(fmi2Discard, Category::StatusDiscard, message);
    }

    /// A call trace line (category logCalls); the text is only built when the category is on.
    pub fn call(&self, message: impl FnOnce() -> String) {
        if self.is_on(Category::Calls) {
            self.emit(fmi2OK, Category::Calls, &message());
        }
    }
}

impl Log for LogSink {
    fn model(&mut self, message: &str) {
        self.emit(fmi2OK, Category::Model, message);
    }

    fn warning(&mut self, message: &str) {
        self.warned = true;
        self.emit(fmi2Warning, Category::StatusWarning, message);
    }

    fn model_enabled(&self) -> bool {
        self.is_on(Category::Model)
    }
}

/// A C string of `s`; an interior NUL (which C cannot carry) is shown as `\0`.
pub fn to_c_string(s: &str) -> CString {
    CString::new(s).unwrap_or_else(|_| {
        CString::new(s.replace('\0', "\\0")).expect("no NUL is left after replacing every NUL")
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use model_description::STANDARD_LOG_CATEGORIES;

    #[test]
    fn runtime_categories_are_exactly_the_standard_ones() {
        let ours: Vec<&str> = Category::ALL.iter().map(|c| c.name()).collect();
        let standard: Vec<&str> = STANDARD_LOG_CATEGORIES.iter().map(|c| c.name).collect();
        assert_eq!(ours, standard);
        for c in Category::ALL {
            assert_eq!(Category::from_name(c.name()), Some(c));
        }
        assert_eq!(Category::from_name("logEvents"), None);
    }

    #[test]
    fn interior_nul_is_made_visible_instead_of_truncating() {
        assert_eq!(to_c_string("a\0b").to_str(), Ok("a\\0b"));
        assert_eq!(to_c_string("100% sure").to_str(), Ok("100% sure"));
    }
}
