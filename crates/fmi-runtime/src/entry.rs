//! The in-call flag of an instance: calls into an instance that is already inside a call are
//! refused.
//!
//! A master's callback runs inside the FMU's function that called it (the logger, in both
//! versions, is called in the middle of a function). FMI 3.0 §2.2.1 forbids a callback to call
//! back into the FMU ("The following FMI callback functions must not call back into the FMU:
//! fmi3LogMessageCallback, …"); FMI 2.0 says nothing, but the same call would run a second
//! function on an instance whose first function is half done, and an `fmi2FreeInstance` from
//! the logger would free the instance under the function still running on it. So both
//! runtimes refuse such a call: its function returns Error (FreeInstance returns without
//! freeing) and the refusal is logged, at level Error, through a copy of the instance's
//! deliverer; a call made from inside *that* message is refused without a message, so a
//! logger that always calls back cannot recurse without bound.
//!
//! The pointer the master holds points at an [`Entry`]: the flag, the deliverer copy, and
//! the instance in an [`UnsafeCell`]. A call reaches the instance only through
//! [`Entry::enter`], which hands out the one `&mut` while the flag is set; a re-entrant call
//! only ever forms a shared reference to the `Entry` and reads its `Cell`s, so no two
//! mutable references to the instance exist at any time. `Entry` is not `Sync` (the standard
//! does not allow concurrent calls on one instance, and the type system then does not either).
//!
//! Cost on the hot path: one load and two stores of a `Cell` per call.

use std::cell::{Cell, UnsafeCell};

use crate::log::{Category, Deliver, Level, to_c_string};

/// Where the instance is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Phase {
    Idle,
    /// Inside the named function.
    InCall(&'static str),
    /// Inside the named function, delivering the message that refuses a re-entrant call.
    Refusing(&'static str),
}

/// An instance behind its in-call flag (see the module documentation).
pub struct Entry<I, D> {
    phase: Cell<Phase>,
    deliver: D,
    inner: UnsafeCell<I>,
}

/// Resets the flag when the call ends, also when it unwinds.
struct Leave<'a>(&'a Cell<Phase>);

impl Drop for Leave<'_> {
    fn drop(&mut self) {
        self.0.set(Phase::Idle);
    }
}

impl<I, D: Deliver> Entry<I, D> {
    /// `instance`, with `deliver` (a copy of the instance's own deliverer) for the messages
    /// that refuse re-entrant calls.
    pub fn new(instance: I, deliver: D) -> Entry<I, D> {
        Entry { phase: Cell::new(Phase::Idle), deliver, inner: UnsafeCell::new(instance) }
    }

    /// Runs `body` on the instance as the function `function`, or, if the instance is
    /// already inside a call, refuses: logs why (unless that call is itself such a refusal
    /// message) and returns `None` without touching the instance.
    #[inline]
    pub fn enter<R>(&self, function: &'static str, body: impl FnOnce(&mut I) -> R) -> Option<R> {
        match self.phase.get() {
            Phase::Idle => {}
            Phase::InCall(outer) => {
                self.phase.set(Phase::Refusing(outer));
                self.deliver.deliver(
                    Level::Error,
                    Category::StatusError,
                    &to_c_string(&format!(
                        "{function}: refused: called from inside {outer} on the same instance \
                         (from a callback of the master); a callback must not call back into \
                         the FMU"
                    )),
                );
                self.phase.set(Phase::InCall(outer));
                return None;
            }
            Phase::Refusing(_) => return None,
        }
        self.phase.set(Phase::InCall(function));
        let _leave = Leave(&self.phase);
        // SAFETY: the phase was Idle, so no `&mut I` handed out by this function is alive (it
        // is only alive while the phase is `InCall`/`Refusing`, and every re-entrant call
        // returns above without forming one); `Entry` is not `Sync`, so no other thread runs
        // this concurrently. The reference does not outlive `body`.
        let inner = unsafe { &mut *self.inner.get() };
        Some(body(inner))
    }

    /// Whether a call is running on the instance (then it must not be freed).
    pub fn in_call(&self) -> bool {
        self.phase.get() != Phase::Idle
    }
}

#[cfg(test)]
mod tests {
    use std::cell::RefCell;
    use std::ffi::CStr;
    use std::rc::Rc;

    use super::*;

    #[derive(Clone, Default)]
    struct Recorder(Rc<RefCell<Vec<String>>>);

    impl Deliver for Recorder {
        fn deliver(&self, _: Level, _: Category, message: &CStr) {
            self.0.borrow_mut().push(message.to_string_lossy().into_owned());
        }
    }

    #[test]
    fn a_call_from_inside_a_call_is_refused_with_one_message_and_the_outer_call_goes_on() {
        let log = Recorder::default();
        let entry = Entry::new(0u32, log.clone());
        let outer = entry.enter("fmi2DoStep", |n| {
            *n += 1;
            // As a logger would: a call back into the same instance.
            let inner = entry.enter("fmi2GetReal", |n| *n += 100);
            assert!(entry.in_call());
            (inner, *n)
        });
        assert_eq!(outer, Some((None, 1)));
        assert!(!entry.in_call());
        let said = log.0.borrow();
        assert_eq!(said.len(), 1, "{said:?}");
        assert!(said[0].starts_with("fmi2GetReal: refused: called from inside fmi2DoStep"));
        // Afterwards the instance takes calls again.
        drop(said);
        assert_eq!(entry.enter("fmi2GetReal", |n| *n), Some(1));
    }

    /// A logger that answers every message with another call: the refusal's own message
    /// would call back again; that call is refused silently, so the recursion ends.
    struct Echo<'a>(&'a RefCell<Option<&'a Entry<u32, Echo<'a>>>>, &'a Cell<u32>);

    impl Deliver for Echo<'_> {
        fn deliver(&self, _: Level, _: Category, _: &CStr) {
            self.1.set(self.1.get() + 1);
            if let Some(entry) = *self.0.borrow() {
                assert_eq!(entry.enter("fmi2FreeInstance", |_| ()), None);
            }
        }
    }

    #[test]
    fn a_logger_that_always_calls_back_gets_one_refusal_message_not_a_recursion() {
        let slot = RefCell::new(None);
        let messages = Cell::new(0);
        let entry = Entry::new(7u32, Echo(&slot, &messages));
        *slot.borrow_mut() = Some(&entry);
        let got = entry.enter("fmi2DoStep", |_| entry.enter("fmi2DoStep", |_| ()));
        assert_eq!(got, Some(None));
        assert_eq!(messages.get(), 1);
    }

    #[test]
    fn the_flag_is_cleared_when_the_body_unwinds() {
        let entry = Entry::new(0u32, Recorder::default());
        let r = std::panic::catch_unwind(std::panic::AssertUnwindSafe(|| {
            entry.enter("fmi3DoStep", |_| panic!("model bug"))
        }));
        assert!(r.is_err());
        assert!(!entry.in_call());
        assert_eq!(entry.enter("fmi3DoStep", |n| *n), Some(0));
    }
}
