//! The `fmu-pack` command (see the library documentation for what it does and how):
//!
//! ```text
//! cargo run -p fmu-pack --release -- [--out DIR] [--platforms linux64,win64,darwin64]
//! ```
//!
//! For each FMI version of [`VERSIONS`] (FMI 2.0, then FMI 3.0):
//!
//! 1. for each platform (default: all), `build::build_platform` of every entry of [`FMUS`]
//!    with the version's feature (`export` for FMI 2.0, `export3` for FMI 3.0), in
//!    `<target>/fmu-pack` (under `$CARGO_TARGET_DIR`, relative to the workspace root, or
//!    `<root>/target`), profile `fmu`. Both versions share that directory, so the
//!    dependencies are built once per platform; the FMU crates' libraries have the same file
//!    names in both builds, so each version is packaged (step 2) before the next one is
//!    built;
//! 2. for each entry, its binaries for every platform + the crate's `INTERFACE` table →
//!    `DIR/<modelIdentifier>.fmu` (FMI 2.0: `binaries/linux64`, `win64`, `darwin64` with the
//!    universal Mach-O) and `DIR/fmi3/<modelIdentifier>.fmu` (FMI 3.0: `binaries/x86_64-linux`,
//!    `x86_64-windows`, `x86_64-darwin`, `aarch64-darwin`, one thin binary each), whose paths
//!    are printed.
//!
//! Any failure stops the run with a message on stderr and exit status 1 (2 for bad usage).

use fmu_pack::build::{self, BuildError, Built, Package, Request, Tools};
use fmu_pack::platform::{self, PLATFORMS, Platform};
use fmu_pack::{EXPORT_FEATURE, EXPORT3_FEATURE, PROFILE, exports};
use model_description::{Binary, FmiVersion, Interface, PackageError, write_fmu_for};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// One FMU to build and package.
struct Fmu {
    /// The crate's variable table (`<crate>::INTERFACE`).
    interface: &'static Interface,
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
        package: "fmu-plant",
        lib_stem: "fmu_plant",
        resources: &[],
    },
    Fmu {
        interface: &fmu_controller::INTERFACE,
        package: "fmu-controller",
        lib_stem: "fmu_controller",
        resources: &[],
    },
];

const USAGE: &str = "usage: fmu-pack [--out DIR] [--platforms linux64,win64,darwin64]";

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

/// How the FMUs of one FMI version are built and where they go.
struct Version {
    version: FmiVersion,
    /// The cargo feature of every FMU crate that exports this version's C API.
    feature: &'static str,
    /// The exporting builds' target directory, under `<target>`.
    target_subdir: &'static str,
    /// Where the archives go, under the output folder ("" for the folder itself).
    out_subdir: &'static str,
    /// The functions every library of this version exports (the Windows .def).
    exports: &'static [&'static str],
}

/// The FMI versions every FMU is packaged for.
const VERSIONS: &[Version] = &[
    Version {
        version: FmiVersion::Fmi2,
        feature: EXPORT_FEATURE,
        target_subdir: "fmu-pack",
        out_subdir: "",
        exports: &exports::FMI2_FUNCTIONS,
    },
    Version {
        version: FmiVersion::Fmi3,
        feature: EXPORT3_FEATURE,
        target_subdir: "fmu-pack",
        out_subdir: "fmi3",
        exports: &exports::FMI3_FUNCTIONS,
    },
];

/// The workspace root (this crate lives in `<root>/crates/fmu-pack`).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap_or_else(|_| {
        // canonicalize only fails if the source tree moved after the build; use it as is.
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    })
}

/// `<target>/<version's folder>`, the target directory of the exporting builds of one FMI
/// version: under `$CARGO_TARGET_DIR` (relative to the workspace root) or `<root>/target`.
fn pack_target_dir(root: &Path, v: &Version) -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target"));
    root.join(target).join(v.target_subdir)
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

fn packages(fmus: &[Fmu], v: &Version) -> Vec<Package> {
    fmus.iter()
        .map(|f| Package {
            name: f.package.to_string(),
            lib_stem: f.lib_stem.to_string(),
            features: vec![format!("{}/{}", f.package, v.feature)],
        })
        .collect()
}

/// Packages every FMU from its binaries, writing `out[/<version's folder>]/<modelIdentifier>.fmu`.
/// `built` holds, per platform, what `build_platform` returned for the packages of `fmus`:
/// FMI 2.0 ships one binary per platform (darwin64 universal), FMI 3.0 one per slice, under
/// the slice's platform tuple.
fn package_all(
    fmus: &[Fmu],
    built: &[(&'static Platform, Vec<Built>)],
    out: &Path,
    v: &Version,
) -> Result<Vec<PathBuf>, PackError> {
    let mut written = Vec::new();
    for f in fmus {
        let mut binaries = Vec::new();
        for (platform, libs) in built {
            let lib =
                libs.iter().find(|b| b.package == f.package).ok_or(PackError::MissingBinary {
                    package: f.package,
                    platform: platform.fmi2_folder,
                })?;
            match v.version {
                FmiVersion::Fmi2 => binaries.push(Binary {
                    platform: platform.fmi2_folder,
                    extension: platform.extension(),
                    path: &lib.fmi2_binary,
                }),
                FmiVersion::Fmi3 => {
                    if lib.slices.is_empty() {
                        return Err(PackError::MissingBinary {
                            package: f.package,
                            platform: platform.fmi2_folder,
                        });
                    }
                    for (slice, path) in &lib.slices {
                        binaries.push(Binary {
                            platform: slice.fmi3_tuple,
                            extension: platform.extension(),
                            path,
                        });
                    }
                }
            }
        }
        let resources: Vec<(String, Vec<u8>)> =
            f.resources.iter().map(|(p, b)| (p.to_string(), b.to_vec())).collect();
        let path = out.join(v.out_subdir).join(format!("{}.fmu", f.interface.model_identifier));
        write_fmu_for(f.interface, v.version, &binaries, &resources, &path)
            .map_err(|source| PackError::Package { model: f.interface.model_identifier, source })?;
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
    let mut written = Vec::new();
    for v in VERSIONS {
        let packages = packages(fmus, v);
        let target_dir = pack_target_dir(&root, v);
        let req = Request {
            packages: &packages,
            profile: PROFILE,
            exports: v.exports,
            target_dir: &target_dir,
            root: &root,
        };
        let mut built = Vec::new();
        for p in &args.platforms {
            built.push((*p, build::build_platform(&tools, &req, p)?));
        }
        written.extend(package_all(fmus, &built, &out, v)?);
    }
    Ok(written)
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
    use fmu_pack::platform::{DARWIN64, LINUX64, WIN64};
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
    fn each_package_is_built_with_its_own_export_feature() {
        let p = packages(DEMO_FMUS, &VERSIONS[0]);
        assert_eq!(p.len(), 1);
        assert_eq!((p[0].name.as_str(), p[0].lib_stem.as_str()), ("demo-pkg", "demo_lib"));
        assert_eq!(p[0].features, ["demo-pkg/export"]);
        assert_eq!(packages(DEMO_FMUS, &VERSIONS[1])[0].features, ["demo-pkg/export3"]);
        let root = Path::new("/ws");
        assert!(pack_target_dir(root, &VERSIONS[0]).ends_with("fmu-pack"));
        assert_eq!(pack_target_dir(root, &VERSIONS[1]), pack_target_dir(root, &VERSIONS[0]));
        let versions: Vec<FmiVersion> = VERSIONS.iter().map(|v| v.version).collect();
        assert_eq!(versions, [FmiVersion::Fmi2, FmiVersion::Fmi3]);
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
        let built = |path: PathBuf| {
            vec![Built { package: "demo-pkg".to_string(), slices: vec![], fmi2_binary: path }]
        };
        let all = [
            (&LINUX64, built(lib("libdemo_lib.so"))),
            (&WIN64, built(lib("demo_lib.dll"))),
            (&DARWIN64, built(lib("libdemo_lib.dylib"))),
        ];
        let out = dir.join("fmus");
        let written = package_all(DEMO_FMUS, &all, &out, &VERSIONS[0]).unwrap();
        assert_eq!(written, vec![out.join("demo.fmu")]);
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
    fn the_fmi3_fmu_holds_one_thin_binary_per_platform_tuple_in_the_fmi3_folder() {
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
        ];
        let out = dir.join("fmus");
        let written = package_all(DEMO_FMUS, &all, &out, &VERSIONS[1]).unwrap();
        assert_eq!(written, vec![out.join("fmi3/demo.fmu")]);
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&written[0]).unwrap()).unwrap();
        let mut names: Vec<String> =
            zip.file_names().map(|n| n.expect("utf-8 entry name").into_owned()).collect();
        names.sort();
        assert_eq!(
            names,
            [
                "binaries/aarch64-darwin/demo.dylib",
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
        let mut md = String::new();
        std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut md)
            .unwrap();
        assert!(md.contains("fmiVersion=\"3.0\""));
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_platform_without_the_packages_binary_is_an_error() {
        let dir = scratch("missing");
        match package_all(DEMO_FMUS, &[(&LINUX64, vec![])], &dir.join("fmus"), &VERSIONS[0]) {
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
