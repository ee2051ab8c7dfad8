//! What the binary tests of both FMI versions check alike (tests/binaries.rs for FMI 2.0,
//! tests/binaries_fmi3.rs for FMI 3.0): size, stripping, the glibc floor, the DLLs a win64
//! binary may import, the arm64 code signature, a dylib's own name and the libraries it loads.

use object::read::elf::ElfFile64;
use object::read::macho::MachOFile64;
use object::read::pe::PeFile64;
use object::{Endianness, Object, ObjectSection, ObjectSymbol};
use std::collections::BTreeSet;

/// At most this many bytes per binary slice.
pub const MAX_SLICE_BYTES: usize = 3 * 1024 * 1024;

/// The newest glibc symbol version a Linux binary (x86_64 or aarch64) may need (glibc 2.17:
/// CentOS/RHEL 7, and the first glibc for aarch64).
pub const GLIBC_FLOOR: (u32, u32) = (2, 17);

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
pub const WINDOWS_SYSTEM_DLLS: &[&str] = &[
    "kernel32.dll",
    "ntdll.dll",
    "advapi32.dll",
    "userenv.dll",
    "ws2_32.dll",
    "bcryptprimitives.dll",
    "api-ms-win-core-synch-l1-2-0.dll",
    "msvcrt.dll",
];

pub fn is_windows_system_dll(name: &str) -> bool {
    let lower = name.to_ascii_lowercase();
    WINDOWS_SYSTEM_DLLS.contains(&lower.as_str())
        || (lower.starts_with("api-ms-win-crt-") && lower.ends_with("-l1-1-0.dll"))
}

/// The `GLIBC_x.y` version names the ELF's `.gnu.version_r` requires.
pub fn glibc_versions_needed(bytes: &[u8]) -> Vec<String> {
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

pub fn glibc_version(name: &str) -> Option<(u32, u32)> {
    let v = name.strip_prefix("GLIBC_")?;
    let mut parts = v.split('.').map(|p| p.parse::<u32>().ok());
    Some((parts.next()??, parts.next().flatten().unwrap_or(0)))
}

pub fn assert_small(entry: &str, what: &str, len: usize) {
    assert!(len <= MAX_SLICE_BYTES, "{entry} {what}: {len} bytes > {MAX_SLICE_BYTES}");
}

pub fn assert_no_debug_sections<'a>(entry: &str, file: &impl Object<'a>) {
    let debug: Vec<String> = file
        .sections()
        .filter_map(|s| s.name().ok().map(str::to_string))
        .filter(|n| n.contains("debug") || n.contains("DWARF") || n.starts_with(".stab"))
        .collect();
    assert!(debug.is_empty(), "{entry}: debug sections {debug:?}");
}

/// The names of the DLLs `bytes` (a PE32+ file) imports (the functions are not needed).
pub fn dll_imports(bytes: &[u8]) -> BTreeSet<String> {
    let pe = PeFile64::parse(bytes).expect("a PE32+ file");
    let table = pe.import_table().unwrap().expect("an import table");
    let mut descriptors = table.descriptors().unwrap();
    let mut dlls = BTreeSet::new();
    while let Some(d) = descriptors.next().unwrap() {
        let name = table.name(d.name.get(object::LittleEndian)).unwrap();
        dlls.insert(String::from_utf8_lossy(name).into_owned());
    }
    dlls
}

/// The win64 rule: only Windows system DLLs, kernel32 among them.
pub fn assert_imports_only_windows_system_dlls(entry: &str, bytes: &[u8]) {
    let dlls = dll_imports(bytes);
    println!("{entry} imports {dlls:?}");
    let foreign: Vec<&String> = dlls.iter().filter(|d| !is_windows_system_dll(d)).collect();
    assert!(foreign.is_empty(), "{entry}: imports non-system DLLs {foreign:?}");
    assert!(dlls.iter().any(|d| d.eq_ignore_ascii_case("kernel32.dll")), "{dlls:?}");
}

/// The Linux rule: some glibc version needed, none above [`GLIBC_FLOOR`].
pub fn assert_glibc_floor(entry: &str, bytes: &[u8]) {
    let needed = glibc_versions_needed(bytes);
    let glibc: Vec<(u32, u32)> = needed.iter().filter_map(|n| glibc_version(n)).collect();
    assert!(!glibc.is_empty(), "{entry}: no GLIBC version needed at all? {needed:?}");
    let max = glibc.iter().max().unwrap();
    println!("{entry}: newest glibc version needed: GLIBC_{}.{}", max.0, max.1);
    assert!(*max <= GLIBC_FLOOR, "{entry}: needs GLIBC_{}.{} ({needed:?})", max.0, max.1);
}

/// An ELF's stripping and size: small, no debug sections, no `.symtab`.
pub fn assert_elf_stripped_and_small(entry: &str, bytes: &[u8]) {
    assert_small(entry, "", bytes.len());
    let elf = ElfFile64::<Endianness>::parse(bytes).expect("a 64-bit ELF file");
    assert_no_debug_sections(entry, &elf);
    assert!(elf.section_by_name(".symtab").is_none(), "{entry}: has a .symtab");
}

/// A DLL's stripping and size: small, no debug sections, no COFF symbol table.
pub fn assert_dll_stripped_and_small(entry: &str, bytes: &[u8]) {
    assert_small(entry, "", bytes.len());
    let pe = PeFile64::parse(bytes).expect("a PE32+ file");
    assert_no_debug_sections(entry, &pe);
    assert_eq!(pe.symbols().count(), 0, "{entry}: has a COFF symbol table");
}

/// A thin Mach-O's stripping and size (small, no debug sections, no local symbols); whether
/// it carries a code signature (`LC_CODE_SIGNATURE`).
pub fn assert_mach_o_stripped_and_small(entry: &str, what: &str, slice: &[u8]) -> bool {
    assert_small(entry, what, slice.len());
    let m = MachOFile64::<Endianness>::parse(slice).expect("a thin 64-bit Mach-O");
    assert_no_debug_sections(entry, &m);
    let locals: Vec<String> =
        m.symbols().filter(|s| s.is_local()).map(|s| s.name().unwrap_or("?").to_string()).collect();
    assert!(locals.is_empty(), "{entry} {what}: local symbols {locals:?}");
    let mut commands = m.macho_load_commands().unwrap();
    let mut signed = false;
    while let Some(c) = commands.next().unwrap() {
        signed |= c.cmd() == object::macho::LC_CODE_SIGNATURE;
    }
    signed
}

/// The only library a darwin binary may load: macOS's libSystem (the C library, libm,
/// pthreads, the unwinder). Not libiconv, which the `libc` crate asks the link for and the
/// FMUs never call.
pub const DARWIN_LOADS: &[&str] = &["/usr/lib/libSystem.B.dylib"];

/// (`LC_ID_DYLIB`, every `LC_LOAD_DYLIB`-like command's library) of a thin Mach-O.
pub fn dylib_names(slice: &[u8]) -> (Option<String>, Vec<String>) {
    use object::read::macho::LoadCommandVariant;
    let m = MachOFile64::<Endianness>::parse(slice).expect("a thin 64-bit Mach-O");
    let endian = m.endian();
    let mut commands = m.macho_load_commands().unwrap();
    let (mut id, mut loads) = (None, Vec::new());
    while let Some(c) = commands.next().unwrap() {
        let name = |d: &object::macho::DylibCommand<Endianness>| {
            String::from_utf8_lossy(c.string(endian, d.dylib.name).unwrap()).into_owned()
        };
        match c.variant().unwrap() {
            LoadCommandVariant::IdDylib(d) => id = Some(name(d)),
            LoadCommandVariant::Dylib(d) => loads.push(name(d)),
            _ => {}
        }
    }
    (id, loads)
}

/// The darwin rule: the dylib's install name is `@rpath/<file name of entry>` (the name it
/// is shipped under), and it loads only [`DARWIN_LOADS`].
pub fn assert_dylib_names(what: &str, entry: &str, slice: &[u8]) {
    let file = entry.rsplit('/').next().unwrap_or(entry);
    let (id, loads) = dylib_names(slice);
    assert_eq!(id.as_deref(), Some(format!("@rpath/{file}").as_str()), "{what}: LC_ID_DYLIB");
    assert_eq!(loads, DARWIN_LOADS, "{what}: the libraries it loads");
}
