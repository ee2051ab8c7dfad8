//! `fmu-tests`: C-ABI integration tests against the built FMU shared libraries.
//!
//! The tests here load the `.fmu` archives that `fmu-pack` writes (or the release `.so`
//! files inside them) and drive them through the FMI 2.0 C functions, as an importing tool
//! would. This library only holds the helpers the tests share; the tests themselves live in
//! `tests/*.rs` of this crate. The Python side (fmpy, fmutool) is in `tests/python/`.
//!
//! * [`fmu`]: open a `.fmu`, extract and `dlopen` its binary, resolve the fmi2 functions;
//! * [`md`]: the parts of its modelDescription.xml a master needs;
//! * [`instance`]: one instance with a recording logger (through componentEnvironment);
//! * [`cases`]: the FMUs under test and how to drive each ([`cases::CASES`]);
//! * [`fuzz`]: a hostile master with an oracle, driven by a [`source::Source`] (a seeded
//!   PRNG in CI, the input bytes under libFuzzer); [`blob`] reads and forges serialized
//!   FMU states;
//! * [`fmu3`], [`md3`], [`instance3`], [`cases3`], [`fuzz3`]: the same for the FMI 3.0
//!   FMUs (`fmi3/<id>.fmu`): loading, the FMI 3.0 modelDescription (arrays), an instance
//!   with a recording `fmi3LogMessageCallback`, the cases, and the FMI 3.0 hostile master
//!   with its own oracle (the serialized-state envelope of [`blob`] is shared);
//! * [`workload`]: the instantiate…free cycle and the allocation-free step loop of the
//!   memory tests (also run by the `fmu-hostile-master` binary under valgrind).
//!
//! The logger receives the runtime's `"%s"` message as a fixed sixth argument, which is
//! sound on x86-64 System V only (see [`instance`]); hence the `cfg` below.

#![cfg(all(target_os = "linux", target_arch = "x86_64"))]

pub mod blob;
pub mod cases;
pub mod cases3;
pub mod fmu;
pub mod fmu3;
pub mod fuzz;
pub mod fuzz3;
pub mod instance;
pub mod instance3;
pub mod md;
pub mod md3;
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

/// The path of `<modelIdentifier>.fmu` in [`fmu_dir`] (it may not exist yet).
pub fn fmu_path(model_identifier: &str) -> PathBuf {
    fmu_dir().join(format!("{model_identifier}.fmu"))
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
        assert_eq!(fmu_path("plant").file_name().and_then(|n| n.to_str()), Some("plant.fmu"));
    }
}
