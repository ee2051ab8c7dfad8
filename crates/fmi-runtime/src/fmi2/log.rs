//! Logging through the master's `fmi2CallbackLogger` (FMI 2.0 §2.1.5): the FMI 2.0
//! [`Deliver`] of the shared logging core (`crate::log`, which decides what is
//! delivered: errors always, everything else by category). With `loggingOn = false` the
//! categories [`KEPT_WHEN_OFF`] stay on: warnings and the reasons of refused steps, which
//! FMI 2.0 §2.1.3 says the logger was called with ("Function logger was called in the
//! model"; of fmi2Discard: "it is expected that this function has shown the prepared
//! information message to the user if the FMU was called in debug mode (loggingOn =
//! fmi2True). Otherwise, logger should not show a message", the choice being the logger's),
//! while §2.1.5 leaves open which categories `loggingOn` switches. A master switches them
//! off with `fmi2SetDebugLogging(c, fmi2False, 0, NULL)`.
//!
//! Every message is sent with the format string `"%s"` and the message as its one argument,
//! so that a `%` in user text (a variable name, a model message) is never interpreted by the
//! master's `printf`.

use std::ffi::{CStr, CString};

use crate::log::Deliver;
pub use crate::log::{Category, Level, to_c_string};

use crate::fmi2::ffi::{
    fmi2CallbackFunctions, fmi2Discard, fmi2Error, fmi2Fatal, fmi2OK, fmi2Status, fmi2Warning,
};

/// The logger of one instance (see `crate::log::LogSink`).
pub type LogSink = crate::log::LogSink<Fmi2Logger>;

/// The categories that stay on with `loggingOn = false` (see the module documentation).
pub const KEPT_WHEN_OFF: &[Category] = &[Category::StatusWarning, Category::StatusDiscard];

/// The master's callbacks and the instance name.
#[derive(Clone)]
pub struct Fmi2Logger {
    callbacks: fmi2CallbackFunctions,
    instance_name: CString,
}

/// The fmi2Status of a level.
pub const fn status_of(level: Level) -> fmi2Status {
    match level {
        Level::Ok => fmi2OK,
        Level::Warning => fmi2Warning,
        Level::Discard => fmi2Discard,
        Level::Error => fmi2Error,
        Level::Fatal => fmi2Fatal,
    }
}

/// A logger for an instance; `callbacks.logger` may be `None` (then nothing is delivered).
pub fn sink(callbacks: fmi2CallbackFunctions, instance_name: &str, logging_on: bool) -> LogSink {
    let instance_name = to_c_string(instance_name);
    LogSink::new(Fmi2Logger { callbacks, instance_name }, logging_on, KEPT_WHEN_OFF)
}

impl Deliver for Fmi2Logger {
    fn deliver(&self, level: Level, category: Category, message: &CStr) {
        let Some(logger) = self.callbacks.logger else { return };
        // SAFETY: `logger` is the function the master gave us for exactly this call
        // (fmi2CallbackFunctions.logger). Every pointer argument is a valid NUL-terminated
        // string that outlives the call (`instance_name` is owned by `self`, the category and
        // format are 'static, `message` is borrowed for the call), and the format "%s"
        // consumes exactly the one `char*` variadic argument we pass.
        unsafe {
            logger(
                self.callbacks.componentEnvironment,
                self.instance_name.as_ptr(),
                status_of(level),
                category.c_name().as_ptr(),
                c"%s".as_ptr(),
                message.as_ptr(),
            )
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_map_onto_the_fmi2_statuses_of_the_same_name() {
        let all = [Level::Ok, Level::Warning, Level::Discard, Level::Error, Level::Fatal];
        assert_eq!(all.map(status_of), [fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal]);
    }
}
