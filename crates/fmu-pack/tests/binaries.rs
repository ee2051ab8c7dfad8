//! Every binary in every packaged .fmu is what it claims to be, read with the `object` crate
//! (no tool of the host involved):
//!
//! - each FMU holds `binaries/linux64/<id>.so`, `binaries/win64/<id>.dll` and
//!   `binaries/darwin64/<id>.dylib`, the last a universal Mach-O with an x86_64 and an arm64
//!   slice;
//! - each exports exactly the 34 FMI 2.0 Co-Simulation functions (ELF dynamic symbols, the PE
//!   export table, the external symbols of each Mach-O slice);
//! - the ELF needs no glibc symbol version above GLIBC_2.17;
//! - the DLL imports only Windows system DLLs ([`WINDOWS_SYSTEM_DLLS`]);
//! - each slice is at most 3 MB and stripped: no debug sections, no local symbols;
//! - the arm64 slice carries a code signature (macOS loads no unsigned arm64 code).
//!
//! The .fmu files are read from `$CFT_FMU_DIR` (relative to the workspace root; default
//! `<workspace>/build/fmus`, where `cargo run -p fmu-pack --release` writes them). A missing
//! FMU is a failure: no FMU means nothing was checked.

use fmu_pack::exports::FMI2_FUNCTIONS;
use fmu_pack::platform::PLATFORMS;
use object::read::elf::ElfFile64;
use object::read::macho::{MachOFatFile32, MachOFile64};
use object::read::pe::PeFile64;
use object::{Endianness, Object, ObjectSection, ObjectSymbol};
use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};

/// At most this many bytes per binary slice.
const MAX_SLICE_BYTES: usize = 3 * 1024 * 1024;

/// The newest glibc symbol version the linux64 binary may need (glibc 2.17: CentOS/RHEL 7).
const GLIBC_FLOOR: (u32, u32) = (2, 17);

/// The DLLs a win64 binary may import, compared case-insensitively. Each ships with every
/// Windows since 10 (the api-ms-win-* names are API sets that Windows resolves itself):
///
/// - `kernel32.dll`, `ntdll.dll`: the Win32 and native base APIs (Rust's std: files, threads,
///   TLS, `NtCreateFile`, `RtlNtStatusToDosError`);
/// - `advapi32.dll`: `SystemFunction036` (RtlGenRandom) fallbacks and security calls of std;
/// - `userenv.dll`: `GetUserProfileDirectoryW` (std's `home_dir`);
/// - `ws2_32.dll`: Winsock, linked by std's networking (unused by the FMUs, but imported);
/// - `bcryptprimitives.dll`: `ProcessPrng`, std's random source on Windows 10+ (HashMap seeds);
/// - `api-ms-win-core-synch-l1-2-0.dll`: `WaitOnAddress`/`WakeByAddress*` (std's locks);
/// - `api-ms-win-crt-*-l1-1-0.dll`: the Universal C Runtime (ucrtbase), part of Windows 10
///   and later, which the mingw-w64 ucrt runtime of zig links against;
/// - `msvcrt.dll`: the older system C runtime, should a toolchain link that one instead.
///
/// Not allowed: anything of a compiler's runtime that would have to ship beside the DLL
/// (`libgcc_s_seh-1.dll`, `libwinpthread-1.dll`, `libstdc++-6.dll`, `vcruntime140.dll`, …).
const WINDOWS_SYSTEM_DLLS: &[&str] = &[
    "kernel32.dll",
    "ntdll.dll",
    "advapi32.dll",
    "userenv.dll",
    "ws2_32.dll",
    "bcryptprimitives.dll",
    "api-ms-win-core-synch-l1-2-0.dll",
    "msvcrt.dll",
];

fn is_windows_system_dll(name: &str) -> bool {
    let lower = name.to_ascii_lowercase();
    WINDOWS_SYSTEM_DLLS.contains(&lower.as_str())
        || (lower.starts_with("api-ms-win-crt-") && lower.ends_with("-l1-1-0.dll"))
}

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

fn assert_small(entry: &str, what: &str, len: usize) {
    assert!(len <= MAX_SLICE_BYTES, "{entry} {what}: {len} bytes > {MAX_SLICE_BYTES}");
}

fn assert_no_debug_sections<'a>(entry: &str, file: &impl Object<'a>) {
    let debug: Vec<String> = file
        .sections()
        .filter_map(|s| s.name().ok().map(str::to_string))
        .filter(|n| n.contains("debug") || n.contains("DWARF") || n.starts_with(".stab"))
        .collect();
    assert!(debug.is_empty(), "{entry}: debug sections {debug:?}");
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

/// The `GLIBC_x.y` version names the ELF's `.gnu.version_r` requires.
fn glibc_versions_needed(bytes: &[u8]) -> Vec<String> {
    let elf = ElfFile64::<Endianness>::parse(bytes).expect("a 64-bit ELF file");
    let endian = elf.endian();
    let sections = elf.elf_section_table();
    let mut names = Vec::new();
    let (mut verneeds, link) =
        sections.gnu_verneed(endian, bytes).expect("readable .gnu.version_r").expect("present");
    let strings = sections.strings(endian, bytes, link).expect("its string table");
    while let Some((_, mut aux)) = verneeds.next().expect("a verneed entry") {
        while let Some(a) = aux.next().expect("a vernaux entry") {
            names.push(String::from_utf8_lossy(a.name(endian, strings).unwrap()).into_owned());
        }
    }
    names
}

fn glibc_version(name: &str) -> Option<(u32, u32)> {
    let v = name.strip_prefix("GLIBC_")?;
    let mut parts = v.split('.').map(|p| p.parse::<u32>().ok());
    Some((parts.next()??, parts.next().flatten().unwrap_or(0)))
}

#[test]
fn the_elf_needs_no_glibc_symbol_version_above_2_17() {
    for (entry, bytes) in binary(".so") {
        let needed = glibc_versions_needed(&bytes);
        let glibc: Vec<(u32, u32)> = needed.iter().filter_map(|n| glibc_version(n)).collect();
        assert!(!glibc.is_empty(), "{entry}: no GLIBC version needed at all? {needed:?}");
        let max = glibc.iter().max().unwrap();
        println!("{entry}: newest glibc version needed: GLIBC_{}.{}", max.0, max.1);
        assert!(*max <= GLIBC_FLOOR, "{entry}: needs GLIBC_{}.{} ({needed:?})", max.0, max.1);
    }
}

#[test]
fn the_glibc_version_reader_orders_versions_numerically() {
    assert_eq!(glibc_version("GLIBC_2.2.5"), Some((2, 2)));
    assert_eq!(glibc_version("GLIBC_2.17"), Some((2, 17)));
    assert!(glibc_version("GLIBC_2.34").unwrap() > GLIBC_FLOOR);
    assert!(glibc_version("GLIBC_2.3").unwrap() < GLIBC_FLOOR);
    assert_eq!(glibc_version("GCC_3.0"), None);
}

#[test]
fn the_elf_is_stripped_and_small() {
    for (entry, bytes) in binary(".so") {
        assert_small(&entry, "", bytes.len());
        let elf = ElfFile64::<Endianness>::parse(&*bytes).unwrap();
        assert_no_debug_sections(&entry, &elf);
        assert!(elf.section_by_name(".symtab").is_none(), "{entry}: has a .symtab");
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
        let pe = PeFile64::parse(&*bytes).unwrap();
        // The DLL names of the import descriptors (the names of the functions are not needed).
        let table = pe.import_table().unwrap().expect("an import table");
        let mut descriptors = table.descriptors().unwrap();
        let mut dlls = BTreeSet::new();
        while let Some(d) = descriptors.next().unwrap() {
            let name = table.name(d.name.get(object::LittleEndian)).unwrap();
            dlls.insert(String::from_utf8_lossy(name).into_owned());
        }
        println!("{entry} imports {dlls:?}");
        let foreign: Vec<&String> = dlls.iter().filter(|d| !is_windows_system_dll(d)).collect();
        assert!(foreign.is_empty(), "{entry}: imports non-system DLLs {foreign:?}");
        assert!(dlls.iter().any(|d| d.eq_ignore_ascii_case("kernel32.dll")), "{dlls:?}");
    }
}

#[test]
fn the_system_dll_allowlist_refuses_compiler_runtimes() {
    for ok in ["KERNEL32.dll", "api-ms-win-crt-math-l1-1-0.dll", "bcryptprimitives.dll"] {
        assert!(is_windows_system_dll(ok), "{ok}");
    }
    for bad in ["libgcc_s_seh-1.dll", "libwinpthread-1.dll", "vcruntime140.dll", "fmu_plant.dll"] {
        assert!(!is_windows_system_dll(bad), "{bad}");
    }
}

#[test]
fn the_dll_is_stripped_and_small() {
    for (entry, bytes) in binary(".dll") {
        assert_small(&entry, "", bytes.len());
        let pe = PeFile64::parse(&*bytes).unwrap();
        assert_no_debug_sections(&entry, &pe);
        assert_eq!(pe.symbols().count(), 0, "{entry}: has a COFF symbol table");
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
            assert_small(&entry, &format!("slice {cpu:#x}"), slice.len());
            let m = MachOFile64::<Endianness>::parse(slice).unwrap();
            assert_no_debug_sections(&entry, &m);
            let locals: Vec<String> = m
                .symbols()
                .filter(|s| s.is_local())
                .map(|s| s.name().unwrap_or("?").to_string())
                .collect();
            assert!(locals.is_empty(), "{entry} cpu {cpu:#x}: local symbols {locals:?}");
            let mut commands = m.macho_load_commands().unwrap();
            let mut signed = false;
            while let Some(c) = commands.next().unwrap() {
                signed |= c.cmd() == object::macho::LC_CODE_SIGNATURE;
            }
            if cpu == object::macho::CPU_TYPE_ARM64 {
                assert!(signed, "{entry}: the arm64 slice has no code signature");
            }
        }
    }
}
