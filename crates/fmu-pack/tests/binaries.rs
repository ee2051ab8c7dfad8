//! Every binary in every packaged FMI 2.0 .fmu is what it claims to be, read with the `object`
//! crate (no tool of the host involved):
//!
//! - each FMU holds `binaries/linux64/<id>.so`, `binaries/win64/<id>.dll` and
//!   `binaries/darwin64/<id>.dylib`, the last a universal Mach-O with an x86_64 and an arm64
//!   slice;
//! - each FMU for aarch64 Linux hosts (`aarch64-linux/<id>.fmu`) holds only
//!   `binaries/linux64/<id>.so`, an aarch64 ELF, and the standard FMU's modelDescription.xml;
//! - each exports exactly the 34 FMI 2.0 and the 75 FMI 3.0 functions (one library serves
//!   both versions' archives: ELF dynamic symbols, the PE export table, the external symbols
//!   of each Mach-O slice);
//! - the ELFs need no glibc symbol version above GLIBC_2.17;
//! - the DLL imports only Windows system DLLs (`common::WINDOWS_SYSTEM_DLLS`);
//! - each slice is at most 3 MB and stripped: no debug sections, no local symbols;
//! - each Mach-O slice is named `@rpath/<id>.dylib` (`LC_ID_DYLIB`, its name in the archive)
//!   and loads only libSystem; the arm64 slice carries a code signature (macOS loads no
//!   unsigned arm64 code).
//!
//! The .fmu files are read from `$CFT_FMU_DIR` (relative to the workspace root; default
//! `<workspace>/build/fmus`, where `cargo run -p fmu-pack --release` writes them). A missing
//! FMU is a failure: no FMU means nothing was checked.

mod common;

use fmu_pack::exports::exported_functions;
use fmu_pack::platform::{AARCH64_LINUX, PLATFORMS};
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
        for p in PLATFORMS.iter().filter(|p| p.fmi2_archives.is_empty()) {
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

/// The FMI 2.0 and the FMI 3.0 functions: what every library exports.
fn exported_set() -> BTreeSet<String> {
    exported_functions().iter().map(|s| s.to_string()).collect()
}

/// (archive entry, bytes) of the one binary of each FMI 2.0 FMU for aarch64 Linux hosts,
/// after checking that it is the archive's only binary and that the archive's
/// modelDescription.xml is the standard FMU's.
fn aarch64_host_binaries() -> Vec<(String, Vec<u8>)> {
    let read = |path: &Path, name: &str| {
        let file = std::fs::File::open(path).unwrap_or_else(|e| {
            panic!("{}: {e} (run `cargo run -p fmu-pack --release` first)", path.display())
        });
        let mut zip = zip::ZipArchive::new(file).expect("a zip archive");
        let names: Vec<String> =
            zip.file_names().map(|n| n.expect("utf-8 entry name").into_owned()).collect();
        let mut bytes = Vec::new();
        zip.by_name(name)
            .unwrap_or_else(|e| panic!("{}: {name}: {e}", path.display()))
            .read_to_end(&mut bytes)
            .unwrap();
        (names, bytes)
    };
    let mut out = Vec::new();
    for id in MODEL_IDENTIFIERS {
        let path = fmu_dir().join(AARCH64_LINUX.fmi2_archives).join(format!("{id}.fmu"));
        let entry = format!("binaries/{}/{id}.so", AARCH64_LINUX.fmi2_folder);
        let (names, bytes) = read(&path, &entry);
        let binaries: Vec<&String> = names.iter().filter(|n| n.starts_with("binaries/")).collect();
        assert_eq!(binaries, [&entry], "{}: only the aarch64 binary", path.display());
        let (_, md) = read(&path, "modelDescription.xml");
        let (_, standard) = read(&fmu_dir().join(format!("{id}.fmu")), "modelDescription.xml");
        assert!(md == standard, "{}: not the standard FMU's modelDescription.xml", path.display());
        out.push((format!("{}: {entry}", path.display()), bytes));
    }
    out
}

fn elf_exports(bytes: &[u8]) -> (object::Architecture, BTreeSet<String>) {
    let elf = ElfFile64::<Endianness>::parse(bytes).expect("a 64-bit ELF file");
    let exported = elf
        .dynamic_symbols()
        .filter(|s| s.is_definition() && s.is_global())
        .map(|s| s.name().unwrap().to_string())
        .collect();
    (elf.architecture(), exported)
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
fn the_elf_is_x86_64_and_exports_exactly_the_fmi2_and_fmi3_functions() {
    for (entry, bytes) in binary(".so") {
        let (arch, exported) = elf_exports(&bytes);
        assert_eq!(arch, object::Architecture::X86_64, "{entry}");
        assert_eq!(exported, exported_set(), "{entry}");
    }
}

#[test]
fn the_elf_needs_no_glibc_symbol_version_above_2_17() {
    for (entry, bytes) in binary(".so") {
        common::assert_glibc_floor(&entry, &bytes);
    }
}

// ---------------------------------------------------------------- linux64 for aarch64 hosts

#[test]
fn the_aarch64_host_fmus_hold_only_an_aarch64_elf_exporting_the_fmi2_and_fmi3_functions() {
    for (entry, bytes) in aarch64_host_binaries() {
        let (arch, exported) = elf_exports(&bytes);
        assert_eq!(arch, object::Architecture::Aarch64, "{entry}");
        assert_eq!(exported, exported_set(), "{entry}");
        common::assert_glibc_floor(&entry, &bytes);
        common::assert_elf_stripped_and_small(&entry, &bytes);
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
fn the_dll_exports_exactly_the_fmi2_and_fmi3_functions() {
    for (entry, bytes) in binary(".dll") {
        let pe = PeFile64::parse(&*bytes).expect("a PE32+ file");
        assert_eq!(pe.architecture(), object::Architecture::X86_64, "{entry}");
        let exported: BTreeSet<String> = pe
            .exports()
            .unwrap()
            .iter()
            .map(|e| String::from_utf8_lossy(e.name()).into_owned())
            .collect();
        assert_eq!(exported, exported_set(), "{entry}");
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
fn each_mach_o_slice_exports_exactly_the_fmi2_and_fmi3_functions() {
    for (entry, bytes) in binary(".dylib") {
        for (cpu, slice) in slices(&bytes) {
            let m = MachOFile64::<Endianness>::parse(slice).unwrap();
            let exported: BTreeSet<String> = m
                .symbols()
                .filter(|s| s.is_definition() && s.is_global())
                .map(|s| s.name().unwrap().trim_start_matches('_').to_string())
                .collect();
            assert_eq!(exported, exported_set(), "{entry} cpu {cpu:#x}");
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

#[test]
fn each_mach_o_slice_is_named_after_its_archive_entry_and_loads_only_libsystem() {
    for (entry, bytes) in binary(".dylib") {
        for (cpu, slice) in slices(&bytes) {
            common::assert_dylib_names(&format!("{entry} cpu {cpu:#x}"), &entry, slice);
        }
    }
}
