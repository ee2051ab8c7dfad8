//! The panic firewall: no panic crosses the C boundary. Every exported function runs its
//! body through [`catch`]; a panic becomes an error value with the panic's message, which
//! the slave logs through the master's logger and maps onto its error status.

use std::any::Any;
use std::panic::{AssertUnwindSafe, catch_unwind};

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
/// The body is treated as unwind-safe: after a panic the slave puts the instance into its
/// error state, from which only a reset or a restored FMU state (both of which replace the
/// model wholesale) lead on, so no half-updated value is used again.
pub fn catch<R>(body: impl FnOnce() -> R) -> Result<R, String> {
    catch_unwind(AssertUnwindSafe(body)).map_err(|payload| {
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
