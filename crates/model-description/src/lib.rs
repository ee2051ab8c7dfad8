//! The `modelDescription` crate: an FMU's interface as Rust data ([`Interface`], [`Var`]),
//! its consistency check ([`validate()`]), the modelDescription.xml writer
//! ([`model_description_xml`], FMI 2.0 §2.2), its FMI 3.0 counterpart
//! ([`model_description_xml3`], FMI 3.0 §2.4, arrays as array variables), the documentation page
//! ([`documentation_html`]) and the .fmu packager ([`write_fmu`], FMI 2.0 §2.4).
//!
//! A table is Co-Simulation only; an optional [`ModelExchange`] declaration beside it (the
//! continuous states and their derivatives, event indicators, exact dependencies, the Model
//! Exchange flags; [`model_exchange`] says what it means in each version) makes the writers
//! ([`model_description_xml_with_me`], [`model_description_xml3_with_me`]) declare Model
//! Exchange beside Co-Simulation in one document. Without it the documents are exactly the
//! Co-Simulation ones.
//!
//! The tables are declared once for both standards: a text that names an FMI call writes a
//! placeholder that each writer renders in its standard's words ([`wording`]). [`text`] is
//! the one formatter of numbers in messages (the runtimes re-export it).
//!
//! The runtime (`fmi-runtime`) uses only [`interface`]; the writer and packager are used by
//! `fmu-pack` at build time.

pub mod binding;
pub mod html;
pub mod interface;
pub mod model_exchange;
pub mod package;
#[cfg(any(test, feature = "schema-check"))]
pub mod schema;
mod structure;
pub mod text;
pub mod validate;
pub mod wording;
pub mod xml;
pub mod xml3;

pub use html::{documentation_html, documentation_html_for, documentation_html_with_me};
pub use interface::*;
pub use model_exchange::{
    Dependency, DependencyKind, Elements, MeCapabilities, ModelExchange, OutputDependencies,
    StateDerivative, find, guid_with_me, instantiation_token_with_me, validate_model_exchange,
};
pub use package::{
    Binary, FmiVersion, PackageError, binary_entry, write_fmu, write_fmu_documented, write_fmu_for,
};
pub use validate::{DescriptionError, allowed_initials, validate};
pub use xml::{
    model_description_xml, model_description_xml_for, model_description_xml_with_me,
    model_description_xml3, model_description_xml3_with_me,
};

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests3;
#[cfg(test)]
mod tests_me;
