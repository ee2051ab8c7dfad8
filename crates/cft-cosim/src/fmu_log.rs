//! What the FMUs say through fmi2CallbackLogger, made visible to the master's user.
//!
//! The `fmi` crate forwards every FMU message to the `log` facade (FMI 2.0: target = the
//! instance name, module path "logger"; FMI 3.0: target = the category, module path "fmu",
//! fmi3Discard as `Warn`, kept under [`FMI3_SOURCE`]; fmi2Discard arrives as `Trace`, fmi2Warning as `Warn`,
//! fmi2Error/fmi2Fatal as `Error`). [`install`] sets a logger that prints warnings and errors
//! to standard error and keeps, per thread and instance, the last refused-call message, which
//! [`take_last`] hands to the error of the failed call: "plant2: fmi2DoStep failed: Discard"
//! then says why (time, joint, cause), even with `loggingOn = false` (the FMUs always deliver
//! discards and errors). A thread-local store, because the variants run on parallel threads
//! with the same instance names.

use std::cell::RefCell;
use std::collections::HashMap;

struct FmuLogger;

thread_local! {
    static LAST: RefCell<HashMap<String, String>> = RefCell::new(HashMap::new());
}

impl log::Log for FmuLogger {
    fn enabled(&self, _metadata: &log::Metadata) -> bool {
        true // FMU records carry no distinguishing metadata here; `log` filters by module path
    }

    fn log(&self, record: &log::Record) {
        let instance = match record.module_path() {
            Some("logger") => record.target(),
            // The fmi crate's FMI 3.0 callback: target = the log category, no instance name
            // (it passes no instanceEnvironment).
            Some("fmu") => FMI3_SOURCE,
            _ => return, // the fmi crate's own tracing
        };
        let message = record.args().to_string();
        match record.level() {
            log::Level::Error | log::Level::Warn => {
                eprintln!("{instance}: {}: {message}", record.level());
            }
            log::Level::Trace => {}
            _ => return, // model and call-trace messages (logging on)
        }
        // FMI 3.0 discards arrive as warnings: keep those too.
        if record.level() != log::Level::Warn || instance == FMI3_SOURCE {
            LAST.with(|last| last.borrow_mut().insert(instance.to_string(), message));
        }
    }

    fn flush(&self) {}
}

/// The key under which FMI 3.0 messages are kept: the `fmi` crate's FMI 3.0 logger does not
/// say which instance spoke, so the last FMI 3.0 message of this thread is the one of the call
/// that just failed (each run is one thread, its instances are called one at a time).
pub const FMI3_SOURCE: &str = "fmi3";

/// Installs the logger (once per process; if another logger is already installed, the FMU
/// messages go to that one instead).
pub fn install() {
    static LOGGER: FmuLogger = FmuLogger;
    if log::set_logger(&LOGGER).is_ok() {
        log::set_max_level(log::LevelFilter::Trace);
    }
}

/// The last discard or error message of `instance` on this thread, removed.
pub fn take_last(instance: &str) -> Option<String> {
    LAST.with(|last| last.borrow_mut().remove(instance))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn fmu_record(level: log::Level, instance: &str, message: &str) {
        log::logger().log(
            &log::Record::builder()
                .args(format_args!("{message}"))
                .level(level)
                .module_path(Some("logger"))
                .target(instance)
                .build(),
        );
    }

    #[test]
    fn a_discard_message_is_kept_per_thread_and_instance_until_taken() {
        install();
        fmu_record(log::Level::Trace, "plant2", "at t = 43 s: cannot meet the tolerance");
        fmu_record(log::Level::Info, "plant2", "a model message");
        let other = std::thread::spawn(|| take_last("plant2")).join().unwrap();
        assert_eq!(other, None, "another thread's failure is not this one's");
        assert_eq!(take_last("plant1"), None);
        assert_eq!(take_last("plant2").as_deref(), Some("at t = 43 s: cannot meet the tolerance"));
        assert_eq!(take_last("plant2"), None, "taken once");
    }
}
