//! `fmu-tests`: C-ABI integration tests against the built FMU shared libraries.
//!
//! The tests here load the `.fmu` archives that `fmu-pack` writes (or the release `.so`
//! files inside them) and drive them through the FMI 2.0 and FMI 3.0 C functions, as an importing tool
//! would. This library only holds the helpers the tests share; the tests themselves live in
//! `tests/*.rs` of this crate. The Python side (fmpy, fmutool) is in `tests/python/`.
//!
//! Everything is written once over the FMI version, a type parameter `V: `[`fmu::Fmi`];
//! the version modules [`fmi2`] and [`fmi3`] hold what truly differs (C types, the table of
//! functions, loggers, where the archives and binaries are, how the modelDescription spells
//! identity and variables):
//!
//! * [`fmu`]: open a `.fmu` (`<id>.fmu`, `fmi3/<id>.fmu`), extract and `dlopen` its
//!   binary, resolve the version's functions by the names of `fmi_runtime::names`;
//! * [`md`]: the parts of its modelDescription.xml a master needs (one reader for both
//!   schemas; FMI 3.0 arrays);
//! * [`instance`]: one instance with a recording logger (through the instance environment);
//! * [`cases`]: the FMUs under test and how to drive each (`cases::fmi2::CASES`,
//!   `cases::fmi3::CASES`);
//! * [`fuzz`]: the hostile master with its oracle, one framework over the version, each
//!   version ([`fuzz::fmi2`], [`fuzz::fmi3`]) contributing its own state table and calls;
//!   driven by a [`source::Source`] (a seeded PRNG in CI, the input bytes under libFuzzer);
//!   [`blob`] reads and forges serialized FMU states (one envelope for both);
//! * [`workload`]: the instantiate…free cycle and the allocation-free step loop of the
//!   memory tests (also run by the `fmu-hostile-master` binary under valgrind).
//!
//! The logger receives the runtime's `"%s"` message as a fixed sixth argument, which is
//! sound on x86-64 System V only (see [`fmi2`]); hence the `cfg` below.

#![cfg(all(target_os = "linux", target_arch = "x86_64"))]

pub mod blob;
pub mod cases;
pub mod fmi2;
pub mod fmi3;
pub mod fmu;
pub mod fuzz;
pub mod instance;
pub mod md;
pub mod source;
pub mod workload;

use std::path::PathBuf;

/// The environment variable that names the folder holding the `.fmu` files.
pub const FMU_DIR_ENV: &str = "CFT_FMU_DIR";

/// The workspace root (this crate lives in `<root>/crates/fmu-tests`).
pub fn workspace_root() -> PathBuf {
    let here = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
    here.ancestors().nth(2).map(PathBuf::from).unwrap_or(here)
}

/// The folder holding the built `.fmu` files: `$CFT_FMU_DIR` if set (relative paths are
/// taken from the workspace root), else `<root>/build/fmus`, where `fmu-pack` writes them.
pub fn fmu_dir() -> PathBuf {
    match std::env::var_os(FMU_DIR_ENV) {
        Some(dir) => workspace_root().join(dir),
        None => workspace_root().join("build/fmus"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_fmu_folder_is_build_fmus_under_the_workspace_root() {
        // Only meaningful when the variable is not set by the caller.
        if std::env::var_os(FMU_DIR_ENV).is_none() {
            assert_eq!(fmu_dir(), workspace_root().join("build/fmus"));
        }
        assert!(workspace_root().join("Cargo.toml").is_file());
        use fmu::Fmi;
        assert_eq!(fmi2::Fmi2::path("plant"), fmu_dir().join("plant.fmu"));
        assert_eq!(fmi3::Fmi3::path("plant"), fmu_dir().join("fmi3/plant.fmu"));
    }
}
