//! Every binary of every packaged FMI 3.0 .fmu (`$CFT_FMU_DIR/fmi3/`, default
//! `<workspace>/build/fmus/fmi3`) is what it claims, read with the `object` crate:
//!
//! - each FMU holds one thin binary per FMI 3.0 platform tuple of the platform table
//!   (`x86_64-linux`, `x86_64-windows`, `x86_64-darwin`, `aarch64-darwin`, `aarch64-linux`),
//!   of that architecture;
//! - each exports exactly the 75 FMI 3.0 and the 34 FMI 2.0 functions
//!   ([`exported_functions`]: ELF dynamic symbols, the PE export table, the Mach-O external
//!   symbols; both darwin tuples);
//! - each is the very file the FMI 2.0 FMUs ship for that platform: `x86_64-linux` is
//!   `linux64`, `x86_64-windows` is `win64`, `aarch64-linux` is the `linux64` of the FMUs for
//!   aarch64 hosts (`aarch64-linux/<id>.fmu`), and `darwin64` is the universal binary of
//!   exactly `x86_64-darwin` and `aarch64-darwin`, in that order;
//! - the rules of the FMI 2.0 binaries (tests/binaries.rs, the checks in `common`), checked
//!   here on each thin binary: the ELFs need no glibc symbol version above GLIBC_2.17, the
//!   DLL imports only Windows system DLLs, every binary is at most 3 MB and stripped, the
//!   Mach-O ones are named `@rpath/<id>.dylib` and load only libSystem, the aarch64-darwin one
//!   is signed.
//!
//! A missing FMU is a failure.

mod common;

use fmu_pack::exports::exported_functions;
use fmu_pack::fat;
use fmu_pack::platform::PLATFORMS;
use object::read::elf::ElfFile64;
use object::read::macho::MachOFile64;
use object::read::pe::PeFile64;
use object::{Architecture, Endianness, Object, ObjectSymbol};
use std::collections::BTreeSet;
use std::io::Read;
use std::path::{Path, PathBuf};

const MODEL_IDENTIFIERS: &[&str] = &["cft_plant", "cft_controller"];

fn fmu_dir() -> PathBuf {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    match std::env::var_os("CFT_FMU_DIR") {
        Some(d) => root.join(d),
        None => root.join("build/fmus"),
    }
}

fn fmi3_dir() -> PathBuf {
    fmu_dir().join(fmu_pack::FMI3_ARCHIVES)
}

/// The bytes of `entry` in the archive `path`; a missing archive or entry panics.
fn entry_bytes(path: &Path, entry: &str) -> Vec<u8> {
    let file = std::fs::File::open(path).unwrap_or_else(|e| {
        panic!("{}: {e} (run `cargo run -p fmu-pack --release` first)", path.display())
    });
    let mut zip = zip::ZipArchive::new(file).expect("a zip archive");
    let mut bytes = Vec::new();
    zip.by_name(entry)
        .unwrap_or_else(|e| panic!("{}: {entry}: {e}", path.display()))
        .read_to_end(&mut bytes)
        .unwrap();
    bytes
}

/// (archive entry, FMI 3.0 tuple, extension, bytes) of every binary the platform table
/// promises, for every FMU; a missing entry panics.
fn binaries() -> Vec<(String, &'static str, &'static str, Vec<u8>)> {
    let mut out = Vec::new();
    for id in MODEL_IDENTIFIERS {
        let path = fmi3_dir().join(format!("{id}.fmu"));
        let file = std::fs::File::open(&path).unwrap_or_else(|e| {
            panic!("{}: {e} (run `cargo run -p fmu-pack --release` first)", path.display())
        });
        let mut zip = zip::ZipArchive::new(file).expect("a zip archive");
        for p in PLATFORMS {
            for tuple in p.fmi3_tuples() {
                let entry = format!("binaries/{tuple}/{id}.{}", p.extension());
                let mut bytes = Vec::new();
                zip.by_name(&entry)
                    .unwrap_or_else(|e| panic!("{}: {entry}: {e}", path.display()))
                    .read_to_end(&mut bytes)
                    .unwrap();
                out.push((entry, tuple, p.extension(), bytes));
            }
        }
    }
    out
}

fn exported<'a>(file: &impl Object<'a>, dynamic: bool) -> BTreeSet<String> {
    let symbols: Vec<_> =
        if dynamic { file.dynamic_symbols().collect() } else { file.symbols().collect() };
    symbols
        .into_iter()
        .filter(|s| s.is_definition() && s.is_global())
        .map(|s| s.name().unwrap().trim_start_matches('_').to_string())
        .collect()
}

#[test]
fn every_fmi3_binary_is_its_tuples_architecture_and_exports_exactly_the_fmi2_and_fmi3_functions() {
    let want: BTreeSet<String> = exported_functions().iter().map(|s| s.to_string()).collect();
    let all = binaries();
    let tuples: BTreeSet<&str> = all.iter().map(|(_, t, _, _)| *t).collect();
    assert_eq!(
        tuples,
        BTreeSet::from([
            "x86_64-linux",
            "x86_64-windows",
            "x86_64-darwin",
            "aarch64-darwin",
            "aarch64-linux"
        ])
    );
    assert_eq!(all.len(), MODEL_IDENTIFIERS.len() * tuples.len(), "every tuple in every FMU");
    for (entry, tuple, extension, bytes) in &all {
        let arch =
            if tuple.starts_with("aarch64") { Architecture::Aarch64 } else { Architecture::X86_64 };
        let (found, got) = match *extension {
            "so" => {
                let elf = ElfFile64::<Endianness>::parse(&**bytes).expect("a 64-bit ELF file");
                (elf.architecture(), exported(&elf, true))
            }
            "dll" => {
                let pe = PeFile64::parse(&**bytes).expect("a PE32+ file");
                let names = pe
                    .exports()
                    .unwrap()
                    .iter()
                    .map(|e| String::from_utf8_lossy(e.name()).into_owned())
                    .collect();
                (pe.architecture(), names)
            }
            _ => {
                let m = MachOFile64::<Endianness>::parse(&**bytes).expect("a thin 64-bit Mach-O");
                (m.architecture(), exported(&m, false))
            }
        };
        assert_eq!(found, arch, "{entry}");
        assert_eq!(got, want, "{entry}");
    }
}

/// The binaries of one extension (`so`, `dll`, `dylib`): one per FMU and tuple of it.
fn with_extension(extension: &str) -> Vec<(String, &'static str, Vec<u8>)> {
    let found: Vec<_> = binaries()
        .into_iter()
        .filter(|(_, _, e, _)| *e == extension)
        .map(|(entry, tuple, _, bytes)| (entry, tuple, bytes))
        .collect();
    assert!(!found.is_empty(), "no .{extension} binary");
    found
}

#[test]
fn the_fmi3_elf_needs_no_glibc_symbol_version_above_2_17() {
    for (entry, _, bytes) in with_extension("so") {
        common::assert_glibc_floor(&entry, &bytes);
    }
}

#[test]
fn the_fmi3_dll_imports_only_windows_system_dlls() {
    for (entry, _, bytes) in with_extension("dll") {
        common::assert_imports_only_windows_system_dlls(&entry, &bytes);
    }
}

#[test]
fn every_fmi3_binary_is_stripped_and_small_and_the_aarch64_darwin_one_signed() {
    for (entry, _, bytes) in with_extension("so") {
        common::assert_elf_stripped_and_small(&entry, &bytes);
    }
    for (entry, _, bytes) in with_extension("dll") {
        common::assert_dll_stripped_and_small(&entry, &bytes);
    }
    let darwin = with_extension("dylib");
    assert_eq!(darwin.len(), MODEL_IDENTIFIERS.len() * 2, "x86_64-darwin and aarch64-darwin");
    for (entry, tuple, bytes) in darwin {
        let signed = common::assert_mach_o_stripped_and_small(&entry, tuple, &bytes);
        common::assert_dylib_names(&entry, &entry, &bytes);
        if tuple == "aarch64-darwin" {
            assert!(signed, "{entry}: the aarch64-darwin binary has no code signature");
        }
    }
}

#[test]
fn the_fmi2_fmus_ship_the_very_files_of_the_fmi3_fmu_and_darwin64_is_made_of_its_two_slices() {
    for id in MODEL_IDENTIFIERS {
        let fmi3 = fmi3_dir().join(format!("{id}.fmu"));
        for p in PLATFORMS {
            let thin: Vec<(PathBuf, Vec<u8>)> = p
                .fmi3_tuples()
                .map(|t| {
                    let entry = format!("binaries/{t}/{id}.{}", p.extension());
                    (PathBuf::from(&entry), entry_bytes(&fmi3, &entry))
                })
                .collect();
            let fmi2 = fmu_dir().join(p.fmi2_archives).join(format!("{id}.fmu"));
            let entry = format!("binaries/{}/{id}.{}", p.fmi2_folder, p.extension());
            let shipped = entry_bytes(&fmi2, &entry);
            let expected = match thin.as_slice() {
                [(_, only)] => only.clone(),
                several => fat::universal(several).expect("thin Mach-O slices"),
            };
            assert!(
                shipped == expected,
                "{}: {entry} is not made of exactly {:?} of {}",
                fmi2.display(),
                thin.iter().map(|(e, _)| e.display().to_string()).collect::<Vec<_>>(),
                fmi3.display()
            );
        }
    }
}
