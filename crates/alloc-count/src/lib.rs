//! A counting global allocator for tests that prove a hot path allocates nothing (the FMU
//! crates' `tests/no_allocation.rs`: doStep, values_set, fmi2GetReal at 2 kHz).
//!
//! A test binary installs it and counts what one closure allocates on its own thread:
//!
//! ```
//! #[global_allocator]
//! static GLOBAL: alloc_count::Counting = alloc_count::Counting;
//!
//! let (sum, allocations) = alloc_count::allocations_in(|| (1..=10u64).sum::<u64>());
//! assert_eq!((sum, allocations), (55, 0));
//! let (_, allocations) = alloc_count::allocations_in(|| vec![1u8; 16]);
//! assert!(allocations >= 1);
//! ```
//!
//! Only allocations on the calling thread while the closure runs are counted (other test
//! threads, the harness, are not); give such a test its own binary anyway, so that nothing
//! else runs under the counting allocator.

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

/// The allocator: `System`, plus a count per thread while armed.
pub struct Counting;

thread_local! {
    static ARMED: Cell<bool> = const { Cell::new(false) };
    static COUNT: Cell<usize> = const { Cell::new(0) };
}

fn note() {
    // `try_with`: the thread-locals may already be gone while a thread shuts down.
    if ARMED.try_with(Cell::get).unwrap_or(false) {
        let _ = COUNT.try_with(|c| c.set(c.get() + 1));
    }
}

// SAFETY: every method forwards to the system allocator with the caller's arguments
// unchanged, so the GlobalAlloc contract holds exactly as it does for `System`; the counting
// touches only const-initialized thread-local Cells (no allocation, no re-entrancy).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        note();
        // SAFETY: forwarded unchanged (see the impl's comment).
        unsafe { System.alloc(layout) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        note();
        // SAFETY: forwarded unchanged; `ptr` came from `System` through this allocator.
        unsafe { System.dealloc(ptr, layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        note();
        // SAFETY: forwarded unchanged; `ptr` came from `System` through this allocator.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
}

/// Runs `f` and returns its result with the number of allocations, deallocations and
/// reallocations it made on this thread (0 unless [`Counting`] is the global allocator).
pub fn allocations_in<R>(f: impl FnOnce() -> R) -> (R, usize) {
    COUNT.with(|c| c.set(0));
    ARMED.with(|a| a.set(true));
    let r = f();
    ARMED.with(|a| a.set(false));
    (r, COUNT.with(Cell::get))
}
