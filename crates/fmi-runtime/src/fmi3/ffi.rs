//! The FMI 3.0 C types, declared by hand after `fmi3PlatformTypes.h` and
//! `fmi3FunctionTypes.h` (FMI 3.0 §2.2.1–2.2.4), so that an FMU binary needs no bindgen.
//!
//! C enums (`fmi3Status`, `fmi3DependencyKind`, `fmi3IntervalQualifier`) are `c_uint` with
//! one constant per enumerator, as in the FMI 2.0 runtime: a value from C that is not an
//! enumerator is an ordinary number the runtime can reject. `fmi3Boolean` is C's `bool`
//! (Rust `bool`, as bindgen declares it). What the FMU writes (out-arguments, getters) is
//! `fmi3Boolean`; what the master passes in is read as bytes and checked to be 0 or 1
//! before it becomes `bool`: a scalar argument is an [`fmi3BooleanByte`], an array of
//! fmi3SetBoolean is read through a `*const u8` (see [`crate::fmi3::abi`]). A Rust `bool` that is
//! neither 0 nor 1 is undefined behaviour, and a master can pass any byte: a C master
//! through a cast or another prototype, a ctypes master with `c_uint8`, ...

#![allow(non_camel_case_types, non_upper_case_globals, non_snake_case)]

use core::ffi::{c_char, c_uint, c_void};

pub type fmi3Instance = *mut c_void;
pub type fmi3InstanceEnvironment = *mut c_void;
pub type fmi3FMUState = *mut c_void;
pub type fmi3ValueReference = u32;
pub type fmi3Float32 = f32;
pub type fmi3Float64 = f64;
pub type fmi3Int8 = i8;
pub type fmi3UInt8 = u8;
pub type fmi3Int16 = i16;
pub type fmi3UInt16 = u16;
pub type fmi3Int32 = i32;
pub type fmi3UInt32 = u32;
pub type fmi3Int64 = i64;
pub type fmi3UInt64 = u64;
pub type fmi3Boolean = bool;
/// A scalar `fmi3Boolean` argument as the FMU receives it: the byte the master passed,
/// checked by the runtime to be 0 (false) or 1 (true).
///
/// ABI: C `bool` (`_Bool`) and `unsigned char` (`u8`) have the same size (1), alignment (1)
/// and argument-passing class on every target this project builds for (x86-64 System V:
/// Linux and macOS; x86-64 Windows; AArch64 macOS): an integer argument of one byte, in a
/// register or stack slot, bits 0-7 carrying the value and the same rule for the bits above
/// (undefined, or zero-extended by the caller on AArch64 macOS, for both types). So a
/// function taking `u8` where the header says `fmi3Boolean` is called correctly by every
/// master compiled against the header, and receives every byte a master may pass.
pub type fmi3BooleanByte = u8;
pub type fmi3Char = c_char;
pub type fmi3String = *const fmi3Char;
pub type fmi3Byte = u8;
pub type fmi3Binary = *const fmi3Byte;
pub type fmi3Clock = bool;

/// `typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;`
pub type fmi3Status = c_uint;
pub const fmi3OK: fmi3Status = 0;
pub const fmi3Warning: fmi3Status = 1;
pub const fmi3Discard: fmi3Status = 2;
pub const fmi3Error: fmi3Status = 3;
pub const fmi3Fatal: fmi3Status = 4;

/// `typedef enum { fmi3Independent, …, fmi3Dependent } fmi3DependencyKind;`
pub type fmi3DependencyKind = c_uint;
/// `typedef enum { fmi3IntervalNotYetKnown, … } fmi3IntervalQualifier;`
pub type fmi3IntervalQualifier = c_uint;

/// The master's logger (`fmi3LogMessageCallback`): not variadic in FMI 3.0, the message is
/// passed as it is.
pub type fmi3LogMessageCallback = Option<
    unsafe extern "C" fn(
        instanceEnvironment: fmi3InstanceEnvironment,
        status: fmi3Status,
        category: fmi3String,
        message: fmi3String,
    ),
>;

/// `fmi3IntermediateUpdateCallback` (never called: providesIntermediateUpdate = false).
pub type fmi3IntermediateUpdateCallback = Option<
    unsafe extern "C" fn(
        instanceEnvironment: fmi3InstanceEnvironment,
        intermediateUpdateTime: fmi3Float64,
        intermediateVariableSetRequested: fmi3Boolean,
        intermediateVariableGetAllowed: fmi3Boolean,
        intermediateStepFinished: fmi3Boolean,
        canReturnEarly: fmi3Boolean,
        earlyReturnRequested: *mut fmi3Boolean,
        earlyReturnTime: *mut fmi3Float64,
    ),
>;

/// `fmi3ClockUpdateCallback` (Scheduled Execution, not provided).
pub type fmi3ClockUpdateCallback =
    Option<unsafe extern "C" fn(instanceEnvironment: fmi3InstanceEnvironment)>;
/// `fmi3LockPreemptionCallback` (Scheduled Execution, not provided).
pub type fmi3LockPreemptionCallback = Option<unsafe extern "C" fn()>;
/// `fmi3UnlockPreemptionCallback` (Scheduled Execution, not provided).
pub type fmi3UnlockPreemptionCallback = Option<unsafe extern "C" fn()>;
