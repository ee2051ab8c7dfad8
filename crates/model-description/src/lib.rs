//! The `modelDescription` crate: an FMU's interface as Rust data ([`Interface`], [`Var`]),
//! the modelDescription.xml writer and the .fmu packager.
//!
//! The runtime (`fmi2-slave`) uses only [`interface`]; the writer and packager are used by
//! `fmu-pack` at build time.

pub mod interface;

pub use interface::*;
