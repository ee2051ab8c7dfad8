//! Every binary in every packaged .fmu is what it claims to be, read with the `object` crate
//! (no tool of the host involved):
//!
//! - each FMU holds `binaries/linux64/<id>.so`, `binaries/win64/<id>.dll` and
//!   `binaries/darwin64/<id>.dylib`, the last a universal Mach-O with an x86_64 and an arm64
//!   slice;
//! - each exports exactly the 34 FMI 2.0 Co-Simulation functions (ELF dynamic symbols, the PE
//!   export table, the external symbols of each Mach-O slice);
//! - the ELF needs no glibc symbol version above GLIBC_2.17;
//! - the DLL imports only Windows system DLLs (`common::WINDOWS_SYSTEM_DLLS`);
//! - each slice is at most 3 MB and stripped: no debug sections, no local symbols;
//! - the arm64 slice carries a code signature (macOS loads no unsigned arm64 code).
//!
//! The .fmu files are read from `$CFT_FMU_DIR` (relative to the workspace root; default
//! `<workspace>/build/fmus`, where `cargo run -p fmu-pack --release` writes them). A missing
//! FMU is a failure: no FMU means nothing was checked.

mod common;

use fmu_pack::exports::FMI2_FUNCTIONS;
use fmu_pack::platform::PLATFORMS;
use object::read::elf::ElfFile64;
use object::read::macho::{MachOFatFile32, MachOFile64};
use object::read::pe::PeFile64;
use object::{Endianness, Object, ObjectSymbol};
use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};

fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
}

fn fmu_dir() -> PathBuf {
    match std::env::var_os("CFT_FMU_DIR") {
        Some(d) => workspace_root().join(d),
        None => workspace_root().join("build/fmus"),
    }
}

/// The FMUs fmu-pack writes, by model identifier.
const MODEL_IDENTIFIERS: &[&str] = &["cft_plant", "cft_controller"];

/// (model identifier, archive entry, bytes) of every binary of every FMU (a missing entry is
/// left out here and caught by the tests that look for it).
fn binaries() -> Vec<(String, String, Vec<u8>)> {
    let dir = fmu_dir();
    let mut out = Vec::new();
    for id in MODEL_IDENTIFIERS {
        let path = dir.join(format!("{id}.fmu"));
        let file = std::fs::File::open(&path).unwrap_or_else(|e| {
            panic!("{}: {e} (run `cargo run -p fmu-pack --release` first)", path.display())
        });
        let mut zip = zip::ZipArchive::new(file).expect("a zip archive");
        for p in PLATFORMS {
            let entry = format!("binaries/{}/{id}.{}", p.fmi2_folder, p.extension());
            let mut bytes = Vec::new();
            if let Ok(mut file) = zip.by_name(&entry) {
                file.read_to_end(&mut bytes).unwrap();
                out.push((id.to_string(), entry, bytes));
            }
        }
    }
    out
}

fn binary(suffix: &str) -> Vec<(String, Vec<u8>)> {
    let found: Vec<(String, Vec<u8>)> = binaries()
        .into_iter()
        .filter(|(_, e, _)| e.ends_with(suffix))
        .map(|(_, e, b)| (e, b))
        .collect();
    assert_eq!(found.len(), MODEL_IDENTIFIERS.len(), "one {suffix} per FMU");
    found
}

fn fmi2_set() -> BTreeSet<String> {
    FMI2_FUNCTIONS.iter().map(|s| s.to_string()).collect()
}

// ---------------------------------------------------------------- every FMU has all three

#[test]
fn every_fmu_holds_a_linux64_a_win64_and_a_darwin64_binary() {
    let entries: Vec<String> = binaries().into_iter().map(|(_, e, _)| e).collect();
    let mut want = Vec::new();
    for id in MODEL_IDENTIFIERS {
        for (folder, ext) in [("linux64", "so"), ("win64", "dll"), ("darwin64", "dylib")] {
            want.push(format!("binaries/{folder}/{id}.{ext}"));
        }
    }
    assert_eq!(entries, want);
}

// ---------------------------------------------------------------- linux64 (ELF)

#[test]
fn the_elf_exports_exactly_the_fmi2_functions() {
    for (entry, bytes) in binary(".so") {
        let elf = ElfFile64::<Endianness>::parse(&*bytes).expect("a 64-bit ELF file");
        assert_eq!(elf.architecture(), object::Architecture::X86_64, "{entry}");
        let exported: BTreeSet<String> = elf
            .dynamic_symbols()
            .filter(|s| s.is_definition() && s.is_global())
            .map(|s| s.name().unwrap().to_string())
            .collect();
        assert_eq!(exported, fmi2_set(), "{entry}");
    }
}

#[test]
fn the_elf_needs_no_glibc_symbol_version_above_2_17() {
    for (entry, bytes) in binary(".so") {
        common::assert_glibc_floor(&entry, &bytes);
    }
}

#[test]
fn the_glibc_version_reader_orders_versions_numerically() {
    use common::{GLIBC_FLOOR, glibc_version};
    assert_eq!(glibc_version("GLIBC_2.2.5"), Some((2, 2)));
    assert_eq!(glibc_version("GLIBC_2.17"), Some((2, 17)));
    assert!(glibc_version("GLIBC_2.34").unwrap() > GLIBC_FLOOR);
    assert!(glibc_version("GLIBC_2.3").unwrap() < GLIBC_FLOOR);
    assert_eq!(glibc_version("GCC_3.0"), None);
}

#[test]
fn the_elf_is_stripped_and_small() {
    for (entry, bytes) in binary(".so") {
        common::assert_elf_stripped_and_small(&entry, &bytes);
    }
}

// ---------------------------------------------------------------- win64 (PE)

#[test]
fn the_dll_exports_exactly_the_fmi2_functions() {
    for (entry, bytes) in binary(".dll") {
        let pe = PeFile64::parse(&*bytes).expect("a PE32+ file");
        assert_eq!(pe.architecture(), object::Architecture::X86_64, "{entry}");
        let exported: BTreeSet<String> = pe
            .exports()
            .unwrap()
            .iter()
            .map(|e| String::from_utf8_lossy(e.name()).into_owned())
            .collect();
        assert_eq!(exported, fmi2_set(), "{entry}");
    }
}

#[test]
fn the_dll_imports_only_windows_system_dlls() {
    for (entry, bytes) in binary(".dll") {
        common::assert_imports_only_windows_system_dlls(&entry, &bytes);
    }
}

#[test]
fn the_system_dll_allowlist_refuses_compiler_runtimes() {
    for ok in ["KERNEL32.dll", "api-ms-win-crt-math-l1-1-0.dll", "bcryptprimitives.dll"] {
        assert!(common::is_windows_system_dll(ok), "{ok}");
    }
    for bad in ["libgcc_s_seh-1.dll", "libwinpthread-1.dll", "vcruntime140.dll", "fmu_plant.dll"] {
        assert!(!common::is_windows_system_dll(bad), "{bad}");
    }
}

#[test]
fn the_dll_is_stripped_and_small() {
    for (entry, bytes) in binary(".dll") {
        common::assert_dll_stripped_and_small(&entry, &bytes);
    }
}

// ---------------------------------------------------------------- darwin64 (Mach-O)

/// (cputype, slice bytes) of a universal Mach-O.
fn slices(bytes: &[u8]) -> Vec<(u32, &[u8])> {
    let fat = MachOFatFile32::parse(bytes).expect("a universal (fat) Mach-O file");
    fat.arches()
        .iter()
        .map(|a| {
            use object::read::macho::FatArch;
            (a.cputype(), a.data(bytes).expect("slice inside the file"))
        })
        .collect()
}

#[test]
fn the_dylib_is_universal_with_an_x86_64_and_an_arm64_slice() {
    for (entry, bytes) in binary(".dylib") {
        let mut cpus: Vec<u32> = slices(&bytes).iter().map(|(c, _)| *c).collect();
        cpus.sort_unstable();
        assert_eq!(
            cpus,
            [object::macho::CPU_TYPE_X86_64, object::macho::CPU_TYPE_ARM64],
            "{entry}"
        );
        for (_, slice) in slices(&bytes) {
            let m = MachOFile64::<Endianness>::parse(slice).expect("a thin 64-bit Mach-O slice");
            assert_eq!(
                m.macho_header().filetype.get(m.endian()),
                object::macho::MH_DYLIB,
                "{entry}"
            );
        }
    }
}

#[test]
fn each_mach_o_slice_exports_exactly_the_fmi2_functions() {
    for (entry, bytes) in binary(".dylib") {
        for (cpu, slice) in slices(&bytes) {
            let m = MachOFile64::<Endianness>::parse(slice).unwrap();
            let exported: BTreeSet<String> = m
                .symbols()
                .filter(|s| s.is_definition() && s.is_global())
                .map(|s| s.name().unwrap().trim_start_matches('_').to_string())
                .collect();
            assert_eq!(exported, fmi2_set(), "{entry} cpu {cpu:#x}");
        }
    }
}

#[test]
fn each_mach_o_slice_is_stripped_small_and_the_arm64_one_signed() {
    for (entry, bytes) in binary(".dylib") {
        for (cpu, slice) in slices(&bytes) {
            let signed =
                common::assert_mach_o_stripped_and_small(&entry, &format!("slice {cpu:#x}"), slice);
            if cpu == object::macho::CPU_TYPE_ARM64 {
                assert!(signed, "{entry}: the arm64 slice has no code signature");
            }
        }
    }
}
