//! The panic firewall: no panic crosses the C boundary, and none prints on the host's
//! stderr. Every exported function runs its body through [`catch`]; a panic becomes an
//! error value with the panic's message, which the version module logs through the master's logger
//! (the only channel an FMU reports through) and maps onto its error status.
//!
//! # Why a panic hook, and why it is sound
//!
//! Rust prints "thread … panicked at …" from the panic hook, before unwinding starts, so
//! `catch_unwind` alone cannot keep a caught panic quiet. [`catch`] therefore installs, once
//! per process (per copy of the standard library: a packaged FMU links its own, so the hook
//! governs only panics of the FMU's code), a hook that stays silent while the panicking
//! thread is inside [`catch`] and otherwise calls the hook that was installed before it.
//!
//! This is process-wide state, but not the shared mutable state the FMI boundary forbids:
//! * it is written once (`Once`), before the first body runs, and never again by us; no
//!   instance reads or writes anything another instance sees;
//! * which panics are silenced is decided by a per-thread depth counter that only the thread
//!   itself touches (incremented on entering [`catch`], decremented on leaving it), so
//!   instances on different threads cannot affect each other's reporting;
//! * outside FMU calls the previous hook runs unchanged, so a host (or a test harness) that
//!   links this code directly keeps its own panic messages.
//!
//! If the host replaces the hook after the FMU installed its own, the host's hook decides;
//! the firewall still catches every panic.

use std::any::Any;
use std::cell::Cell;
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Once;

thread_local! {
    /// How many [`catch`] calls this thread is inside.
    static DEPTH: Cell<u32> = const { Cell::new(0) };
}

/// Installs the quiet hook (see the module documentation), once.
#[inline]
fn install_quiet_hook() {
    static INSTALL: Once = Once::new();
    INSTALL.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if DEPTH.with(Cell::get) == 0 {
                previous(info);
            }
        }));
    });
}

/// The text of a panic payload.
pub fn panic_text(payload: &(dyn Any + Send)) -> String {
    if let Some(s) = payload.downcast_ref::<&str>() {
        (*s).to_string()
    } else if let Some(s) = payload.downcast_ref::<String>() {
        s.clone()
    } else {
        "(a panic payload that is not a string)".to_string()
    }
}

/// Drops a panic payload; a payload whose destructor itself panics is leaked instead.
fn drop_payload(payload: Box<dyn Any + Send>) {
    if let Err(again) = catch_unwind(AssertUnwindSafe(|| drop(payload))) {
        std::mem::forget(again);
    }
}

/// Runs `body`; a panic in it is caught and returned as its message.
///
/// The body is treated as unwind-safe: after a panic the version module puts the instance into its
/// error state, from which only a reset or a restored FMU state (both of which replace the
/// model wholesale) lead on, so no half-updated value is used again.
///
/// A panic inside `body` prints nothing (see the module documentation).
#[inline]
pub fn catch<R>(body: impl FnOnce() -> R) -> Result<R, String> {
    install_quiet_hook();
    // One access to the thread-local for both the increment and the decrement (in a shared
    // library every access is a call into the dynamic linker's TLS lookup). `catch_unwind`
    // returns normally also when `body` panicked, so the count always comes back down.
    let outcome = DEPTH.with(|depth| {
        depth.set(depth.get() + 1);
        let outcome = catch_unwind(AssertUnwindSafe(body));
        depth.set(depth.get() - 1);
        outcome
    });
    outcome.map_err(|payload| {
        let text = panic_text(&*payload);
        drop_payload(payload);
        text
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_its_message_and_a_normal_return_passes_through() {
        assert_eq!(catch(|| 7), Ok(7));
        assert_eq!(catch(|| -> u8 { panic!("boom {}", 1) }), Err("boom 1".to_string()));
        assert_eq!(catch(|| -> u8 { std::panic::panic_any(5u32) }).unwrap_err(), {
            "(a panic payload that is not a string)".to_string()
        });
    }
}
