//! The C symbols an FMU's shared library exports, and the module-definition (.def) file that
//! makes a Windows DLL export exactly those: the FMI 2.0 and the FMI 3.0 functions
//! ([`exported_functions`]), since one library serves both versions' archives.
//!
//! rustc hands the linker an export list on every platform (a version script for ELF,
//! `-exported_symbols_list` for Mach-O, a `.def` file for PE). zig's Windows linker drops the
//! `.def` that rustc passes as `-Wl,<file>.def`, and lld in MinGW mode then exports every
//! global symbol of the DLL (thousands of Rust std symbols). A `.def` given as a plain input
//! file is honoured, so fmu-pack writes one from [`exported_functions`] and passes it to the
//! final link with `-C link-arg=<file>`.

use std::path::{Path, PathBuf};

pub use fmi_runtime::names::{FMI2_FUNCTIONS, FMI3_FUNCTIONS};

/// Every function an FMU library exports: [`FMI2_FUNCTIONS`], then [`FMI3_FUNCTIONS`] (the
/// names do not clash: each starts with its version's prefix).
pub fn exported_functions() -> Vec<&'static str> {
    FMI2_FUNCTIONS.iter().chain(FMI3_FUNCTIONS.iter()).copied().collect()
}

/// The text of a module-definition file exporting `names`.
pub fn def_text(names: &[&str]) -> String {
    let mut s = String::from("EXPORTS\n");
    for n in names {
        s.push_str("    ");
        s.push_str(n);
        s.push('\n');
    }
    s
}

/// A 64-bit FNV-1a hash: names the .def file after its contents, so that a changed export
/// list is a changed linker argument, which cargo sees and relinks for.
fn fnv1a(text: &str) -> u64 {
    text.bytes().fold(0xcbf2_9ce4_8422_2325, |h, b| (h ^ u64::from(b)).wrapping_mul(0x1_0000_01b3))
}

/// Writes `<dir>/exports-<hash>.def` for `names` (if not there yet) and returns its path.
pub fn write_def(dir: &Path, names: &[&str]) -> std::io::Result<PathBuf> {
    let text = def_text(names);
    let path = dir.join(format!("exports-{:016x}.def", fnv1a(&text)));
    if std::fs::read_to_string(&path).ok().as_deref() != Some(text.as_str()) {
        std::fs::create_dir_all(dir)?;
        std::fs::write(&path, text)?;
    }
    Ok(path)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_library_exports_both_versions_functions_each_once() {
        let all = exported_functions();
        assert_eq!(all.len(), FMI2_FUNCTIONS.len() + FMI3_FUNCTIONS.len());
        let unique: std::collections::BTreeSet<&str> = all.iter().copied().collect();
        assert_eq!(unique.len(), all.len(), "a name in both lists");
        assert!(FMI2_FUNCTIONS.iter().all(|n| n.starts_with("fmi2")));
        assert!(FMI3_FUNCTIONS.iter().all(|n| n.starts_with("fmi3")));
    }

    #[test]
    fn the_def_file_is_named_after_its_contents() {
        let dir = std::env::temp_dir().join(format!("fmu-pack-def-{}", std::process::id()));
        let a = write_def(&dir, &["fmi2A", "fmi2B"]).unwrap();
        let again = write_def(&dir, &["fmi2A", "fmi2B"]).unwrap();
        let b = write_def(&dir, &["fmi2A"]).unwrap();
        assert_eq!(a, again);
        assert_ne!(a, b);
        assert_eq!(std::fs::read_to_string(&a).unwrap(), "EXPORTS\n    fmi2A\n    fmi2B\n");
        let _ = std::fs::remove_dir_all(&dir);
    }
}
