//! The `modelDescription` crate: an FMU's interface as Rust data ([`Interface`], [`Var`]),
//! its consistency check ([`validate()`]), the modelDescription.xml writer
//! ([`model_description_xml`], FMI 2.0 §2.2), the documentation page
//! ([`documentation_html`]) and the .fmu packager ([`write_fmu`], FMI 2.0 §2.4).
//!
//! The runtime (`fmi2-slave`) uses only [`interface`]; the writer and packager are used by
//! `fmu-pack` at build time.

pub mod binding;
pub mod html;
pub mod interface;
pub mod package;
pub mod validate;
pub mod xml;

pub use html::documentation_html;
pub use interface::*;
pub use package::{Binary, PackageError, binary_entry, write_fmu};
pub use validate::{DescriptionError, allowed_initials, validate};
pub use xml::model_description_xml;

#[cfg(test)]
mod tests;
