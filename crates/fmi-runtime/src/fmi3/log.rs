//! Delivery of log messages to the master's `fmi3LogMessageCallback` (FMI 3.0 §2.3.1).
//!
//! With `loggingOn = false` no category is on ([`KEPT_WHEN_OFF`] is empty): FMI 3.0 §2.3.1
//! ("If loggingOn = fmi3False, then logging is disabled and the logMessage callback function
//! must not be called by the FMU, except for error conditions (i.e., when returning
//! fmi3Error or fmi3Fatal)"), so only errors arrive until the master switches categories on
//! with fmi3SetDebugLogging (a master that needs the reason of a refused step switches on
//! `logStatusDiscard`, or instantiates with `loggingOn = true`).
//!
//! Which messages are delivered, the categories and the [`crate::Log`] a model writes
//! to are the shared logging core's ([`crate::log`]); this module only calls the
//! callback: `logMessage(instanceEnvironment, status, category, message)`. FMI 3.0's
//! callback is not variadic, so the message text is passed as it is and never read as a
//! format string. A NULL callback (allowed by FMI 3.0) delivers nothing.

use std::ffi::CStr;

use crate::log::{Category, Deliver, Level, LogSink};

use crate::fmi3::ffi::{
    fmi3Discard, fmi3Error, fmi3Fatal, fmi3InstanceEnvironment, fmi3LogMessageCallback, fmi3OK,
    fmi3Status, fmi3Warning,
};

/// The categories that stay on with `loggingOn = false`: none (see the module documentation).
pub const KEPT_WHEN_OFF: &[Category] = &[];

/// The master's callback and its environment pointer.
#[derive(Clone, Copy)]
pub struct Logger {
    pub environment: fmi3InstanceEnvironment,
    pub callback: fmi3LogMessageCallback,
}

/// The logger of one FMI 3.0 instance.
pub type Sink = LogSink<Logger>;

/// The logger of an instance with `loggingOn = logging_on`.
pub fn sink(logger: Logger, logging_on: bool) -> Sink {
    LogSink::new(logger, logging_on, KEPT_WHEN_OFF)
}

/// The fmi3Status a message is logged with.
pub const fn status_of(level: Level) -> fmi3Status {
    match level {
        Level::Ok => fmi3OK,
        Level::Warning => fmi3Warning,
        Level::Discard => fmi3Discard,
        Level::Error => fmi3Error,
        Level::Fatal => fmi3Fatal,
    }
}

impl Deliver for Logger {
    fn deliver(&self, level: Level, category: Category, message: &CStr) {
        if let Some(log) = self.callback {
            // SAFETY: the callback is the master's fmi3LogMessageCallback, called with the
            // environment it gave us and two NUL-terminated strings that outlive the call.
            unsafe {
                log(
                    self.environment,
                    status_of(level),
                    category.c_name().as_ptr(),
                    message.as_ptr(),
                )
            }
        }
    }
}
