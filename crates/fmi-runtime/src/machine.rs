//! The state-machine engine, written once for both FMI versions: a function's allowed-state
//! mask ([`Call`]) checked against the instance's state, behind the in-call flag
//! ([`crate::entry`]) and the panic firewall ([`crate::firewall`]), with the rule that a
//! call which logged a warning returns the version's Warning status ([`guarded`]); and the
//! argument checks every function shares ([`check_array`], [`check_out`]).
//!
//! A version supplies only what differs (FMI 2.0 in `fmi2::state`, FMI 3.0 in
//! `fmi3::state`, as the Modelica Reference-FMUs keep one mask per function): its states
//! ([`StateBit`]: one bit each, and a name for messages), the table of [`Call`]s, and its
//! status codes through its instance ([`Guarded`]). A new interface type (Model Exchange)
//! adds rows to the versions' tables, not a new engine.

use std::ffi::c_void;

use crate::entry::Entry;
use crate::firewall;
use crate::log::Deliver;

/// A state of a version's state machine: one bit of a [`Call`]'s mask, and its name in the
/// standard (for the refusal `"<function> called in state <name>"`).
pub trait StateBit: Copy {
    fn bit(self) -> u32;
    fn name(self) -> &'static str;
}

/// Defines a version's state enum from its states in the order of their codes: the enum
/// (`Clone, Copy, Debug, PartialEq, Eq`), `ALL`, `bit` (one bit each, for the masks of
/// [`Call`]), `name` (the variant's name, as the standard spells the state), `code` /
/// `from_code` (1, 2, … in serialized FMU states) and [`StateBit`].
#[doc(hidden)]
#[macro_export]
macro_rules! __states {
    (
        $(#[$meta:meta])*
        pub enum $state:ident {
            $($(#[$variant_meta:meta])* $variant:ident,)*
        }
    ) => {
        $(#[$meta])*
        #[derive(Clone, Copy, Debug, PartialEq, Eq)]
        pub enum $state {
            $($(#[$variant_meta])* $variant,)*
        }

        impl $state {
            pub const ALL: [$state; [$(stringify!($variant)),*].len()] = [$($state::$variant),*];

            pub const fn bit(self) -> u32 {
                1 << (self as u32)
            }

            pub const fn name(self) -> &'static str {
                match self {
                    $($state::$variant => stringify!($variant),)*
                }
            }

            /// Code used in serialized FMU states.
            pub const fn code(self) -> u8 {
                self as u8 + 1
            }

            pub fn from_code(code: u8) -> Option<$state> {
                $state::ALL.into_iter().find(|s| s.code() == code)
            }
        }

        impl $crate::machine::StateBit for $state {
            fn bit(self) -> u32 {
                $state::bit(self)
            }
            fn name(self) -> &'static str {
                $state::name(self)
            }
        }
    };
}

/// A function with an instance argument: its name and the mask of the states it is
/// allowed in.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Call {
    pub name: &'static str,
    pub allowed: u32,
}

impl Call {
    pub fn allows(&self, state: impl StateBit) -> bool {
        self.allowed & state.bit() != 0
    }
}

/// An instance as the engine sees it: its state, its version's status codes, and how it
/// refuses, warns and fails.
pub trait Guarded {
    type Status: Copy + PartialEq;
    type State: StateBit;
    const OK: Self::Status;
    const WARNING: Self::Status;
    const ERROR: Self::Status;

    fn state(&self) -> Self::State;
    /// Logs `message` as an error and returns the Error status; the state is unchanged.
    fn refuse(&self, message: &str) -> Self::Status;
    /// Whether the current call logged a warning (reset by [`guarded`] before each call).
    fn warned(&mut self) -> &mut bool;
    /// After a panic in `function`: the instance goes to its version's state Error.
    fn panicked(&mut self, function: &str, payload: &str);
}

/// Runs `body` on the instance behind `c`, after the in-call and state-machine checks,
/// catching panics. NULL is refused with the Error status (there is no logger to tell); a
/// call from inside a call on the same instance (from the master's logger) is refused with
/// the Error status ([`crate::entry`]); a call outside its states is refused with
/// `"<function> called in state <State>"` and the state is left as it was; a body that
/// returned OK after logging a warning returns Warning; a panic puts the instance into its
/// state Error and returns the Error status.
///
/// # Safety
/// `c` is NULL, or it came from `Box::into_raw` of an `Entry<I, D>` that is not freed yet
/// and is not in use by another thread.
pub unsafe fn guarded<I: Guarded, D: Deliver>(
    c: *mut c_void,
    call: Call,
    body: impl FnOnce(&mut I) -> I::Status,
) -> I::Status {
    if c.is_null() {
        return I::ERROR;
    }
    // SAFETY: per this function's contract `c` points to a live `Entry<I, D>` that no other
    // thread uses; a shared reference is all we form (the instance inside is reached
    // through `enter`).
    let component = unsafe { &*c.cast::<Entry<I, D>>() };
    let entered = component.enter(call.name, |inst| {
        let outcome = firewall::catch(|| {
            let state = inst.state();
            if !call.allows(state) {
                return inst.refuse(&format!("{} called in state {}", call.name, state.name()));
            }
            *inst.warned() = false;
            let status = body(inst);
            if status == I::OK && *inst.warned() { I::WARNING } else { status }
        });
        match outcome {
            Ok(status) => status,
            Err(text) => {
                // Logging allocates; should even that panic, swallow it rather than unwind
                // into C.
                let _ = firewall::catch(|| inst.panicked(call.name, &text));
                I::ERROR
            }
        }
    });
    entered.unwrap_or(I::ERROR)
}

/// Refuses a NULL array pointer with a non-zero count.
#[inline(always)]
pub fn check_array<I: Guarded>(
    inst: &I,
    function: &str,
    what: &str,
    is_null: bool,
    n: usize,
) -> Result<(), I::Status> {
    if is_null && n > 0 { Err(null_array(inst, function, what, n)) } else { Ok(()) }
}

/// The refusal of [`check_array`] (kept out of the callers' hot path).
#[cold]
#[inline(never)]
fn null_array<I: Guarded>(inst: &I, function: &str, what: &str, n: usize) -> I::Status {
    inst.refuse(&format!("{function}: {what} is NULL but its length is {n}"))
}

/// Refuses a NULL out-pointer.
#[inline(always)]
pub fn check_out<I: Guarded>(
    inst: &I,
    function: &str,
    what: &str,
    is_null: bool,
) -> Result<(), I::Status> {
    if is_null { Err(null_out(inst, function, what)) } else { Ok(()) }
}

/// The refusal of [`check_out`].
#[cold]
#[inline(never)]
fn null_out<I: Guarded>(inst: &I, function: &str, what: &str) -> I::Status {
    inst.refuse(&format!("{function}: {what} is NULL"))
}
