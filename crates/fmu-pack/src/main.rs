//! The `fmu-pack` command (see the library documentation for what it does and how):
//!
//! ```text
//! cargo run -p fmu-pack --release -- [--out DIR] [--platforms linux64,win64,darwin64,aarch64-linux]
//! ```
//!
//! 1. for each platform (default: all), `build::build_platform` of every entry of [`FMUS`]
//!    with the feature `export` (the library exports the FMI 2.0 and the FMI 3.0 functions),
//!    in `<target>/fmu-pack` (under `$CARGO_TARGET_DIR`, relative to the workspace root, or
//!    `<root>/target`), profile `fmu`: each model is compiled once per Rust target;
//! 2. for each entry, its binaries + the crate's `INTERFACE` table → the FMI 2.0 archive
//!    `DIR/<modelIdentifier>.fmu` (`binaries/linux64`, `win64`, `darwin64` with the universal
//!    Mach-O), the FMI 2.0 archive for aarch64 hosts `DIR/aarch64-linux/<modelIdentifier>.fmu`
//!    (`binaries/linux64` holding the aarch64 binary, see [`platform`]) and the FMI 3.0
//!    archive `DIR/fmi3/<modelIdentifier>.fmu` (`binaries/x86_64-linux`, `x86_64-windows`,
//!    `x86_64-darwin`, `aarch64-darwin`, `aarch64-linux`, one thin binary each: the same
//!    files as FMI 2.0's, the darwin ones the slices of its universal binary), whose paths are
//!    printed. An archive is written only with the platforms asked for, and the FMI 2.0
//!    archives of a set only if one of its platforms was asked for.
//!
//! Any failure stops the run with a message on stderr and exit status 1 (2 for bad usage).

use fmu_pack::build::{self, BuildError, Built, Package, Request, Tools};
use fmu_pack::platform::{self, PLATFORMS, Platform, fmi2_archives_note};
use fmu_pack::{EXPORT_FEATURE, FMI3_ARCHIVES, PROFILE, exports};
use model_description::{
    Binary, FmiVersion, Interface, ModelExchange, PackageError, write_fmu_documented,
};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// One FMU to build and package.
struct Fmu {
    /// The crate's variable table (`<crate>::INTERFACE`).
    interface: &'static Interface,
    /// Its Model Exchange declaration, if the model provides Model Exchange (the runtime
    /// takes it from `Model::MODEL_EXCHANGE`, the same constant).
    model_exchange: Option<&'static ModelExchange>,
    /// The cargo package to build (`-p <package>`).
    package: &'static str,
    /// The crate's library name: `lib<stem>.so`, `<stem>.dll`, `lib<stem>.dylib`.
    lib_stem: &'static str,
    /// Files shipped under `resources/` in the archive: (path inside resources/, bytes).
    resources: &'static [(&'static str, &'static [u8])],
}

/// The FMUs this workspace produces.
// FMU list: one entry per FMU crate (and its dependency in Cargo.toml).
const FMUS: &[Fmu] = &[
    Fmu {
        interface: &fmu_plant::INTERFACE,
        model_exchange: Some(&fmu_plant::model_exchange::MODEL_EXCHANGE),
        package: "fmu-plant",
        lib_stem: "fmu_plant",
        resources: &[],
    },
    Fmu {
        interface: &fmu_controller::INTERFACE,
        model_exchange: None,
        package: "fmu-controller",
        lib_stem: "fmu_controller",
        resources: &[],
    },
];

const USAGE: &str =
    "usage: fmu-pack [--out DIR] [--platforms linux64,win64,darwin64,aarch64-linux]";

#[derive(Debug, thiserror::Error)]
enum PackError {
    #[error("{USAGE}   ({0})")]
    Usage(String),
    #[error("the FMU list (FMUS in crates/fmu-pack/src/main.rs) is empty: nothing to package")]
    NoFmus,
    #[error(transparent)]
    Build(#[from] BuildError),
    #[error("{package}: no binary was built for {platform}")]
    MissingBinary { package: &'static str, platform: &'static str },
    #[error("{model}: {source}")]
    Package { model: &'static str, source: PackageError },
}

/// The parsed command line.
#[derive(Debug, PartialEq)]
struct Args {
    out: Option<PathBuf>,
    platforms: Vec<&'static Platform>,
}

/// The workspace root (this crate lives in `<root>/crates/fmu-pack`).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap_or_else(|_| {
        // canonicalize only fails if the source tree moved after the build; use it as is.
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    })
}

/// `<target>/fmu-pack`, the target directory of the exporting builds: under
/// `$CARGO_TARGET_DIR` (relative to the workspace root) or `<root>/target`.
fn pack_target_dir(root: &Path) -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target"));
    root.join(target).join("fmu-pack")
}

/// Parses `[--out DIR] [--platforms LIST]` (each at most once, in any order).
fn parse_args(args: &[String]) -> Result<Args, PackError> {
    let mut out = None;
    let mut platforms = None;
    let mut rest = args.iter();
    while let Some(flag) = rest.next() {
        let mut value = |what: &str| {
            rest.next().cloned().ok_or_else(|| PackError::Usage(format!("{flag} needs {what}")))
        };
        match flag.as_str() {
            "--out" if out.is_none() => out = Some(PathBuf::from(value("a folder")?)),
            "--platforms" if platforms.is_none() => {
                platforms = Some(platform::parse_list(&value("a list")?).map_err(PackError::Usage)?)
            }
            "--out" | "--platforms" => {
                return Err(PackError::Usage(format!("{flag} is given twice")));
            }
            other => return Err(PackError::Usage(format!("unexpected argument {other:?}"))),
        }
    }
    Ok(Args { out, platforms: platforms.unwrap_or_else(|| PLATFORMS.iter().collect()) })
}

fn packages(fmus: &[Fmu]) -> Vec<Package> {
    fmus.iter()
        .map(|f| Package {
            name: f.package.to_string(),
            lib_stem: f.lib_stem.to_string(),
            file_stem: f.interface.model_identifier.to_string(),
            features: vec![format!("{}/{EXPORT_FEATURE}", f.package)],
        })
        .collect()
}

/// The binaries of package `f` built for one platform.
fn built_for<'a>(
    f: &Fmu,
    platform: &'static Platform,
    libs: &'a [Built],
) -> Result<&'a Built, PackError> {
    let missing = || PackError::MissingBinary { package: f.package, platform: platform.name };
    let lib = libs.iter().find(|b| b.package == f.package).ok_or_else(missing)?;
    if lib.slices.is_empty() {
        return Err(missing());
    }
    Ok(lib)
}

fn write_one(
    f: &Fmu,
    version: FmiVersion,
    binaries: &[Binary<'_>],
    documentation: &[(&str, &str)],
    path: &Path,
) -> Result<(), PackError> {
    let resources: Vec<(String, Vec<u8>)> =
        f.resources.iter().map(|(p, b)| (p.to_string(), b.to_vec())).collect();
    write_fmu_documented(
        f.interface,
        f.model_exchange,
        version,
        binaries,
        &resources,
        documentation,
        path,
    )
    .map_err(|source| PackError::Package { model: f.interface.model_identifier, source })
}

/// Packages every FMU from its binaries. `built` holds, per platform, what `build_platform`
/// returned for the packages of `fmus`. Written, for each FMU:
///
/// - per set of FMI 2.0 archives ([`Platform::fmi2_archives`], in the order of `built`):
///   `out/<set>/<modelIdentifier>.fmu` with one binary per platform of the set
///   ([`Built::fmi2_binary`], darwin64 universal) in the platform's FMI 2.0 folder;
/// - `out/fmi3/<modelIdentifier>.fmu` with every slice under its FMI 3.0 platform tuple.
fn package_all(
    fmus: &[Fmu],
    built: &[(&'static Platform, Vec<Built>)],
    out: &Path,
) -> Result<Vec<PathBuf>, PackError> {
    let mut sets: Vec<&'static str> = Vec::new();
    for (platform, _) in built {
        if !sets.contains(&platform.fmi2_archives) {
            sets.push(platform.fmi2_archives);
        }
    }
    let mut written = Vec::new();
    for set in sets {
        for f in fmus {
            let mut binaries = Vec::new();
            for (platform, libs) in built.iter().filter(|(p, _)| p.fmi2_archives == set) {
                binaries.push(Binary {
                    platform: platform.fmi2_folder,
                    extension: platform.extension(),
                    path: &built_for(f, platform, libs)?.fmi2_binary,
                });
            }
            let id = f.interface.model_identifier;
            let note = fmi2_archives_note(set, id);
            let pages: Vec<(&str, &str)> =
                note.iter().map(|(name, text)| (*name, text.as_str())).collect();
            let path = out.join(set).join(format!("{id}.fmu"));
            write_one(f, FmiVersion::Fmi2, &binaries, &pages, &path)?;
            written.push(path);
        }
    }
    for f in fmus {
        let mut binaries = Vec::new();
        for (platform, libs) in built {
            for (slice, path) in &built_for(f, platform, libs)?.slices {
                binaries.push(Binary {
                    platform: slice.fmi3_tuple,
                    extension: platform.extension(),
                    path,
                });
            }
        }
        let path = out.join(FMI3_ARCHIVES).join(format!("{}.fmu", f.interface.model_identifier));
        write_one(f, FmiVersion::Fmi3, &binaries, &[], &path)?;
        written.push(path);
    }
    Ok(written)
}

fn run(fmus: &[Fmu], args: &[String]) -> Result<Vec<PathBuf>, PackError> {
    let args = parse_args(args)?;
    if fmus.is_empty() {
        return Err(PackError::NoFmus);
    }
    let root = workspace_root();
    let out = args.out.unwrap_or_else(|| root.join("build/fmus"));
    let tools = Tools::discover(&build::cross_venv(&root), &args.platforms)?;
    let packages = packages(fmus);
    let target_dir = pack_target_dir(&root);
    let exports = exports::exported_functions();
    let req = Request {
        packages: &packages,
        profile: PROFILE,
        exports: &exports,
        target_dir: &target_dir,
        root: &root,
    };
    let mut built = Vec::new();
    for p in &args.platforms {
        built.push((*p, build::build_platform(&tools, &req, p)?));
    }
    package_all(fmus, &built, &out)
}
fn main() -> ExitCode {
    let args: Vec<String> = std::env::args().skip(1).collect();
    match run(FMUS, &args) {
        Ok(paths) => {
            for p in paths {
                println!("{}", p.display());
            }
            ExitCode::SUCCESS
        }
        Err(e @ PackError::Usage(_)) => {
            eprintln!("fmu-pack: {e}");
            ExitCode::from(2)
        }
        Err(e) => {
            eprintln!("fmu-pack: error: {e}");
            ExitCode::FAILURE
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use fmu_pack::platform::{AARCH64_LINUX, DARWIN64, LINUX64, WIN64};
    use model_description::{Capabilities, DefaultExperiment, STANDARD_LOG_CATEGORIES, Start, Var};

    /// A tiny built-in interface standing in for the real FMU crates.
    const DEMO: Interface = Interface {
        model_name: "demo",
        model_identifier: "demo",
        description: "fmu-pack's test interface",
        author: "tests",
        version: "0",
        units: &[],
        log_categories: STANDARD_LOG_CATEGORIES,
        default_experiment: DefaultExperiment {
            start_time: 0.0,
            stop_time: None,
            tolerance: None,
            step_size: 1e-3,
        },
        capabilities: Capabilities::RUNTIME,
        step_refusals: &[],
        variables: &[
            Var::real("u").input().start(Start::Real(&[0.0])),
            Var::real("y").output().depends_on(&["u"]),
        ],
    };
    const DEMO_FMUS: &[Fmu] = &[Fmu {
        interface: &DEMO,
        model_exchange: None,
        package: "demo-pkg",
        lib_stem: "demo_lib",
        resources: &[("note.txt", b"hello")],
    }];

    fn scratch(tag: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("fmu-pack-test-{}-{tag}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn strings(a: &[&str]) -> Vec<String> {
        a.iter().map(|s| s.to_string()).collect()
    }

    #[test]
    fn each_package_is_built_once_with_the_one_export_feature_and_named_after_its_model() {
        let p = packages(DEMO_FMUS);
        assert_eq!(p.len(), 1);
        assert_eq!((p[0].name.as_str(), p[0].lib_stem.as_str()), ("demo-pkg", "demo_lib"));
        assert_eq!(p[0].file_stem, "demo");
        assert_eq!(p[0].features, ["demo-pkg/export"]);
        assert!(pack_target_dir(Path::new("/ws")).ends_with("fmu-pack"));
    }

    #[test]
    fn arguments_are_an_optional_output_folder_and_platform_list() {
        let all: Vec<&Platform> = PLATFORMS.iter().collect();
        assert_eq!(parse_args(&[]).unwrap(), Args { out: None, platforms: all });
        let a = parse_args(&strings(&["--platforms", "win64,linux64", "--out", "x/y"])).unwrap();
        assert_eq!(a, Args { out: Some(PathBuf::from("x/y")), platforms: vec![&WIN64, &LINUX64] });
        for bad in [
            &["--out"][..],
            &["--release"],
            &["--platforms", "linux32"],
            &["--platforms"],
            &["--out", "a", "--out", "b"],
        ] {
            assert!(matches!(parse_args(&strings(bad)), Err(PackError::Usage(_))), "{bad:?}");
        }
    }

    #[test]
    fn an_empty_fmu_list_is_an_error_not_a_silent_success() {
        assert!(matches!(run(&[], &[]), Err(PackError::NoFmus)));
    }

    #[test]
    fn each_fmu_holds_one_binary_per_platform_named_after_its_model_identifier() {
        let dir = scratch("package");
        let lib = |name: &str| {
            let p = dir.join(name);
            std::fs::write(&p, name.as_bytes()).unwrap();
            p
        };
        let built = |platform: &'static Platform, path: PathBuf| {
            let slices = vec![(&platform.slices[0], path.clone())];
            (platform, vec![Built { package: "demo-pkg".to_string(), slices, fmi2_binary: path }])
        };
        let all = [
            built(&LINUX64, lib("libdemo_lib.so")),
            built(&WIN64, lib("demo_lib.dll")),
            built(&DARWIN64, lib("libdemo_lib.dylib")),
        ];
        let out = dir.join("fmus");
        let written = package_all(DEMO_FMUS, &all, &out).unwrap();
        assert_eq!(written, vec![out.join("demo.fmu"), out.join("fmi3/demo.fmu")]);
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&written[0]).unwrap()).unwrap();
        let mut names: Vec<String> =
            zip.file_names().map(|n| n.expect("utf-8 entry name").into_owned()).collect();
        names.sort();
        assert_eq!(
            names,
            [
                "binaries/darwin64/demo.dylib",
                "binaries/linux64/demo.so",
                "binaries/win64/demo.dll",
                "documentation/index.html",
                "modelDescription.xml",
                "resources/note.txt"
            ]
        );
        let mut dll = String::new();
        std::io::Read::read_to_string(
            &mut zip.by_name("binaries/win64/demo.dll").unwrap(),
            &mut dll,
        )
        .unwrap();
        assert_eq!(dll, "demo_lib.dll");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn every_slice_goes_under_its_fmi3_tuple_and_the_aarch64_linux_one_into_fmi2_fmus_of_its_own() {
        let dir = scratch("package3");
        let lib = |name: &str| {
            let p = dir.join(name);
            std::fs::write(&p, name.as_bytes()).unwrap();
            p
        };
        let built = |platform: &'static Platform, names: &[&str]| {
            let slices: Vec<_> =
                platform.slices.iter().zip(names).map(|(s, n)| (s, lib(n))).collect();
            let fmi2_binary = slices[0].1.clone();
            (platform, vec![Built { package: "demo-pkg".to_string(), slices, fmi2_binary }])
        };
        let all = [
            built(&LINUX64, &["libdemo_lib.so"]),
            built(&WIN64, &["demo_lib.dll"]),
            built(&DARWIN64, &["x86_64.dylib", "arm64.dylib"]),
            built(&AARCH64_LINUX, &["aarch64.so"]),
        ];
        let out = dir.join("fmus");
        let written = package_all(DEMO_FMUS, &all, &out).unwrap();
        assert_eq!(
            written,
            vec![
                out.join("demo.fmu"),
                out.join("aarch64-linux/demo.fmu"),
                out.join("fmi3/demo.fmu")
            ]
        );
        let read = |zip: &mut zip::ZipArchive<std::fs::File>, name: &str| {
            let mut text = String::new();
            std::io::Read::read_to_string(&mut zip.by_name(name).unwrap(), &mut text).unwrap();
            text
        };
        let entries = |zip: &zip::ZipArchive<std::fs::File>| {
            let mut names: Vec<String> =
                zip.file_names().map(|n| n.expect("utf-8 entry name").into_owned()).collect();
            names.sort();
            names
        };
        let mut arm2 = zip::ZipArchive::new(std::fs::File::open(&written[1]).unwrap()).unwrap();
        assert_eq!(
            entries(&arm2),
            [
                "binaries/linux64/demo.so",
                "documentation/aarch64-linux-hosts.txt",
                "documentation/index.html",
                "modelDescription.xml",
                "resources/note.txt"
            ]
        );
        assert_eq!(read(&mut arm2, "binaries/linux64/demo.so"), "aarch64.so");
        let note = read(&mut arm2, "documentation/aarch64-linux-hosts.txt");
        assert!(note.contains("aarch64 (ARM64) Linux hosts only"), "{note}");
        assert!(note.contains("binaries/linux64/demo.so is an aarch64 ELF"), "{note}");
        let mut x86 = zip::ZipArchive::new(std::fs::File::open(&written[0]).unwrap()).unwrap();
        assert!(
            !entries(&x86).iter().any(|e| e.ends_with("hosts.txt")),
            "the standard archives need no host note"
        );
        assert_eq!(read(&mut x86, "binaries/linux64/demo.so"), "libdemo_lib.so");
        assert_eq!(read(&mut x86, "modelDescription.xml"), read(&mut arm2, "modelDescription.xml"));
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&written[2]).unwrap()).unwrap();
        let mut names: Vec<String> =
            zip.file_names().map(|n| n.expect("utf-8 entry name").into_owned()).collect();
        names.sort();
        assert_eq!(
            names,
            [
                "binaries/aarch64-darwin/demo.dylib",
                "binaries/aarch64-linux/demo.so",
                "binaries/x86_64-darwin/demo.dylib",
                "binaries/x86_64-linux/demo.so",
                "binaries/x86_64-windows/demo.dll",
                "documentation/index.html",
                "modelDescription.xml",
                "resources/note.txt"
            ]
        );
        let mut arm = String::new();
        std::io::Read::read_to_string(
            &mut zip.by_name("binaries/aarch64-darwin/demo.dylib").unwrap(),
            &mut arm,
        )
        .unwrap();
        assert_eq!(arm, "arm64.dylib", "the thin arm64 slice, not the universal binary");
        assert_eq!(read(&mut zip, "binaries/aarch64-linux/demo.so"), "aarch64.so");
        let mut md = String::new();
        std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut md)
            .unwrap();
        assert!(md.contains("fmiVersion=\"3.0\""));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_platform_without_the_packages_binary_is_an_error() {
        let dir = scratch("missing");
        match package_all(DEMO_FMUS, &[(&LINUX64, vec![])], &dir.join("fmus")) {
            Err(PackError::MissingBinary { package, platform }) => {
                assert_eq!((package, platform), ("demo-pkg", "linux64"))
            }
            other => panic!("{other:?}"),
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_workspace_root_holds_the_workspace_manifest_with_the_fmu_profile() {
        let manifest = std::fs::read_to_string(workspace_root().join("Cargo.toml")).unwrap();
        assert!(manifest.contains("[workspace]"));
        assert!(manifest.contains(&format!("[profile.{PROFILE}]")));
    }
}
