//! `fmu-pack`: builds the FMU crates' shared libraries for every platform and packages each
//! FMU as an FMI 2.0 Co-Simulation archive (FMI 2.0 §2.4), as an FMI 2.0 archive for aarch64
//! Linux hosts (in `<out>/aarch64-linux/`) and as an FMI 3.0 one (FMI 3.0 §2.5, in
//! `<out>/fmi3/`) with `model_description::write_fmu_documented` (the aarch64 hosts' archives
//! with a page `documentation/aarch64-linux-hosts.txt` saying what they are for).
//!
//! ```text
//! cargo run -p fmu-pack --release -- [--out DIR] [--platforms linux64,win64,darwin64,aarch64-linux]
//! ```
//!
//! (default DIR: `<workspace>/build/fmus`; default platforms: all of [`platform::PLATFORMS`]).
//!
//! - [`platform`]: the table of platforms — FMI 2.0 folder and archives, FMI 3.0 tuples, the
//!   Rust target and link route of each slice;
//! - [`build`]: finds the tools ([`build::Tools::discover`]: cargo-zigbuild and zig in the
//!   Python environment `$CFT_CROSS_VENV`, default `<workspace>/.venv`, where
//!   `scripts/setup.sh` installs them) and builds one set of packages for one platform
//!   ([`build::build_platform`]), returning the binary paths;
//! - [`fat`]: merges the darwin slices into one universal Mach-O;
//! - [`exports`]: the 34 FMI 2.0 functions and the 75 FMI 3.0 functions every library
//!   exports, and the Windows `.def`.
//!
//! Each model is compiled once per Rust target: its library exports the FMI 2.0 and the FMI
//! 3.0 functions (the names do not clash), and the FMI 2.0 and FMI 3.0 archives carry the
//! same file for each platform they share (`linux64` = `x86_64-linux`, `win64` =
//! `x86_64-windows`, the aarch64 hosts' `linux64` = `aarch64-linux`); FMI 2.0's universal
//! `darwin64` binary is made of exactly the two thin binaries FMI 3.0 ships as
//! `x86_64-darwin` and `aarch64-darwin`.
//!
//! The binaries are built with the cargo profile `fmu` (root `Cargo.toml`: the release
//! profile without debug info, stripped), in their own target directory
//! `<target>/fmu-pack`: the feature `export` of each FMU crate (which makes the library
//! export the fmi2* and fmi3* C API) is on only there, so the FMU crates' rlibs elsewhere
//! define no C symbols and the two builds do not replace each other's files.

pub mod build;
pub mod exports;
pub mod fat;
pub mod platform;

/// The cargo profile of the shipped binaries.
pub const PROFILE: &str = "fmu";

/// The cargo feature of every FMU crate that exports the fmi2* and the fmi3* C API.
pub const EXPORT_FEATURE: &str = "export";

/// The folder of the FMI 3.0 archives under the output folder.
pub const FMI3_ARCHIVES: &str = "fmi3";
