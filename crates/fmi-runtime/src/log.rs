//! The logging core both version modules share: the categories, which messages are delivered,
//! and the [`Log`] a model writes to. Delivery itself is the version's: FMI 2.0 calls the
//! master's variadic `fmi2CallbackLogger` with the format `"%s"`, FMI 3.0 calls
//! `fmi3LogMessageCallback` with the message; each implements [`Deliver`].
//!
//! Categories are those of [`STANDARD_LOG_CATEGORIES`](model_description::STANDARD_LOG_CATEGORIES).
//!
//! Which messages are delivered:
//! * level Error and Fatal: always, whatever the settings (unless the master gave no
//!   logger). FMI 3.0 §2.3.1 (`loggingOn`): "For error conditions, the FMU must call
//!   logMessage if loggingOn = fmi3True and should call logMessage regardless of the
//!   loggingOn setting"; FMI 2.0 §2.1.3: for fmi2Error and fmi2Fatal "Function logger was
//!   called in the FMU".
//! * every other message: when its category is switched on. `loggingOn = true` at
//!   instantiation switches every category on; `loggingOn = false` switches on the
//!   categories the version keeps for it ([`LogSink::new`]'s `kept_when_off`): none in FMI
//!   3.0, whose `logMessage` "must not be called by the FMU, except for error conditions"
//!   then (§2.3.1); `logStatusWarning` and `logStatusDiscard` in FMI 2.0, whose §2.1.3 says
//!   of fmi2Warning and fmi2Discard that "Function logger was called" (for a discard the
//!   *logger* then decides: "Otherwise, logger should not show a message"), and whose
//!   §2.1.5 leaves open which categories `loggingOn` switches ("Which LogCategories the FMU
//!   sets is unspecified"). The slave's set-debug-logging function switches the listed
//!   categories (all of them when the list is empty) on or off.

use std::ffi::{CStr, CString};

use crate::Log;

/// The log categories the runtimes write under (the names of `STANDARD_LOG_CATEGORIES`).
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

/// The status a message is logged with, in both versions' order (fmi2Status and
/// fmi3Status list OK, Warning, Discard, Error, Fatal in this order).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Level {
    Ok,
    Warning,
    Discard,
    Error,
    Fatal,
}

/// How a slave hands one message to its master.
pub trait Deliver {
    /// Sends `message`; never fails, never panics on any text.
    fn deliver(&self, level: Level, category: Category, message: &CStr);
}

/// The logger of one instance: the version's [`Deliver`] and which categories are on.
/// Implements [`Log`] for the model.
pub struct LogSink<D> {
    deliver: D,
    enabled: [bool; Category::ALL.len()],
    /// Set when a warning was logged during the current call, so that the call returns
    /// a warning status instead of OK.
    pub warned: bool,
}

impl<D: Deliver> LogSink<D> {
    /// A logger whose categories are all on with `logging_on`, else only those of
    /// `kept_when_off` (the version's rule, see the module documentation).
    pub fn new(deliver: D, logging_on: bool, kept_when_off: &[Category]) -> LogSink<D> {
        let enabled = Category::ALL.map(|c| logging_on || kept_when_off.contains(&c));
        LogSink { deliver, enabled, warned: false }
    }

    pub fn deliverer(&self) -> &D {
        &self.deliver
    }

    #[inline]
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
    pub fn emit(&self, level: Level, category: Category, message: &str) {
        if level < Level::Error && !self.is_on(category) {
            return;
        }
        self.deliver.deliver(level, category, &to_c_string(message));
    }

    /// A failed call: level Error, category logStatusError, always delivered.
    pub fn error(&self, message: &str) {
        self.emit(Level::Error, Category::StatusError, message);
    }

    /// A refused step or status query: level Discard, category logStatusDiscard.
    pub fn discard(&self, message: &str) {
        self.emit(Level::Discard, Category::StatusDiscard, message);
    }

    /// The set-debug-logging function of both versions after its arguments were read:
    /// `logging_on` for the listed categories, or for all when none is listed (FMI 2.0
    /// §2.1.5, FMI 3.0 §2.3.1). An unknown name changes nothing; `Err` is the refusal's
    /// message (the caller puts the function's name in front).
    pub fn set_debug_logging(&mut self, logging_on: bool, names: &[&str]) -> Result<(), String> {
        let mut parsed = Vec::with_capacity(names.len());
        for name in names {
            match Category::from_name(name) {
                Some(c) => parsed.push(c),
                None => {
                    let known: Vec<&str> = Category::ALL.iter().map(|c| c.name()).collect();
                    return Err(format!("unknown log category {name:?} (known: {known:?})"));
                }
            }
        }
        if parsed.is_empty() {
            self.set_all(logging_on);
        } else {
            for c in parsed {
                self.set(c, logging_on);
            }
        }
        Ok(())
    }

    /// A call trace line (category logCalls); the text is only built when the category is on.
    #[inline]
    pub fn call(&self, message: impl FnOnce() -> String) {
        if self.is_on(Category::Calls) {
            self.emit(Level::Ok, Category::Calls, &message());
        }
    }
}

impl<D: Deliver> Log for LogSink<D> {
    fn model(&mut self, message: &str) {
        self.emit(Level::Ok, Category::Model, message);
    }

    fn warning(&mut self, message: &str) {
        self.warned = true;
        self.emit(Level::Warning, Category::StatusWarning, message);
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
    use std::cell::RefCell;

    use super::*;
    use model_description::STANDARD_LOG_CATEGORIES;

    #[derive(Default)]
    struct Recorder(RefCell<Vec<(Level, Category, String)>>);

    impl Deliver for Recorder {
        fn deliver(&self, level: Level, category: Category, message: &CStr) {
            self.0.borrow_mut().push((level, category, message.to_string_lossy().into_owned()));
        }
    }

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

    #[test]
    fn errors_always_arrive_and_other_levels_only_when_their_category_is_on() {
        let kept = [Category::StatusWarning, Category::StatusDiscard];
        let mut log = LogSink::new(Recorder::default(), false, &kept);
        log.call(|| unreachable!("the call text is not built while logCalls is off"));
        log.model("dropped");
        log.discard("kept: discards are on by default");
        log.set(Category::StatusError, false);
        log.error("kept: errors cannot be switched off");
        assert!(!log.warned);
        log.warning("kept");
        assert!(log.warned);
        let got: Vec<Level> = log.deliverer().0.borrow().iter().map(|r| r.0).collect();
        assert_eq!(got, [Level::Discard, Level::Error, Level::Warning]);
    }

    #[test]
    fn with_logging_off_and_nothing_kept_only_errors_arrive() {
        let mut log = LogSink::new(Recorder::default(), false, &[]);
        log.model("dropped");
        log.discard("dropped");
        log.warning("dropped, but the call still returns a warning");
        assert!(log.warned);
        log.error("kept");
        let got: Vec<Level> = log.deliverer().0.borrow().iter().map(|r| r.0).collect();
        assert_eq!(got, [Level::Error]);
        log.set(Category::StatusDiscard, true);
        log.discard("kept: switched on");
        assert_eq!(log.deliverer().0.borrow().len(), 2);
    }
}
