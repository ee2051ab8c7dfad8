//! `fmu-pack`: builds the FMU crates' shared libraries for every platform and packages each
//! FMU as an FMI 2.0 Co-Simulation archive (FMI 2.0 §2.4) and as an FMI 3.0 one (FMI 3.0
//! §2.5, in `<out>/fmi3/`) with `model_description::write_fmu_for`.
//!
//! ```text
//! cargo run -p fmu-pack --release -- [--out DIR] [--platforms linux64,win64,darwin64]
//! ```
//!
//! (default DIR: `<workspace>/build/fmus`; default platforms: all of [`platform::PLATFORMS`]).
//!
//! - [`platform`]: the table of platforms — FMI 2.0 folder, FMI 3.0 tuples, the Rust target
//!   and link route of each slice;
//! - [`build`]: finds the tools ([`build::Tools::discover`]: cargo-zigbuild and zig in the
//!   Python environment `$CFT_CROSS_VENV`, default `<workspace>/.venv`, where
//!   `scripts/setup.sh` installs them) and builds one set of packages for one platform
//!   ([`build::build_platform`]), returning the binary paths;
//! - [`fat`]: merges the darwin slices into one universal Mach-O;
//! - [`exports`]: the 34 FMI 2.0 functions and the 75 FMI 3.0 functions the libraries
//!   export, and the Windows `.def`.
//!
//! The binaries are built with the cargo profile `fmu` (root `Cargo.toml`: the release
//! profile without debug info, stripped), in their own target directory
//! `<target>/fmu-pack`: the feature `export` of each FMU crate (which makes the library
//! export the fmi2* C API) is on only there, so the FMU crates' rlibs elsewhere define no C
//! symbols and the two builds do not replace each other's files.

pub mod build;
pub mod exports;
pub mod fat;
pub mod platform;

/// The cargo profile of the shipped binaries.
pub const PROFILE: &str = "fmu";

/// The cargo feature of every FMU crate that exports the fmi2* C API.
pub const EXPORT_FEATURE: &str = "export";

/// The cargo feature of every FMU crate that exports the fmi3* C API instead (the FMI 3.0
/// FMUs, built after the FMI 2.0 ones have been packaged, in the same target directory).
pub const EXPORT3_FEATURE: &str = "export3";
