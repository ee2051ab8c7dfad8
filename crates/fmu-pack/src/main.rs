//! `fmu-pack`: builds the FMU crates' release shared libraries and packages each as an FMI 2.0
//! Co-Simulation archive (FMI 2.0 §2.4) and as an FMI 3.0 one (FMI 3.0 §2.5) with
//! `model_description::write_fmu_for`.
//!
//! ```text
//! cargo run -p fmu-pack --release -- [--out DIR]      (default DIR: <workspace>/build/fmus)
//! ```
//!
//! For each FMI version of [`VERSIONS`] (FMI 2.0 into `DIR`, FMI 3.0 into `DIR/fmi3`):
//!
//! 1. `cargo build --release --target-dir <target>/<dir> --features <package>/<feature>
//!    -p <package> …` for every entry of [`FMUS`] (with `$CARGO`, the cargo that runs us, or
//!    `cargo`), in the workspace root. The feature (`export` for FMI 2.0, `export3` for FMI
//!    3.0) makes the library export that version's C API; both are off everywhere else, so
//!    that the FMU crates' rlibs define no C symbols (a binary may link both models), and
//!    the FMI 2.0 library exports the fmi2 functions only. Each version has its own target
//!    directory (`fmu-pack`, `fmu-pack3`), which keeps the builds of each FMU crate (without
//!    a feature, with `export`, with `export3`) from replacing each other's
//!    `lib<stem>.so`/`.rlib`, whose file names carry no hash for a cdylib crate, and from
//!    rebuilding each other at every switch;
//! 2. for each entry, `<target>/<dir>/release/lib<stem>.so` + the crate's `INTERFACE`
//!    table → `DIR[/fmi3]/<modelIdentifier>.fmu`, whose path is printed.
//!
//! Any failure stops the run with a message on stderr and exit status 1 (2 for bad usage).

use model_description::{Binary, FmiVersion, Interface, PackageError, write_fmu_for};
use std::path::{Path, PathBuf};
use std::process::{Command, ExitCode};

/// One FMU to build and package.
struct Fmu {
    /// The crate's variable table (`<crate>::INTERFACE`).
    interface: &'static Interface,
    /// The cargo package to build (`cargo build --release -p <package>`).
    package: &'static str,
    /// The shared library's file stem: `<target>/release/lib<stem>.so`.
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

#[derive(Debug, thiserror::Error)]
enum PackError {
    #[error("usage: fmu-pack [--out DIR]   ({0})")]
    Usage(String),
    #[error("the FMU list (FMUS in crates/fmu-pack/src/main.rs) is empty: nothing to package")]
    NoFmus,
    #[error("could not run {cargo:?}: {source}")]
    Spawn { cargo: String, source: std::io::Error },
    #[error("`{command}` failed ({status})")]
    Build { command: String, status: std::process::ExitStatus },
    #[error("{package}: the shared library {path} is missing after the build")]
    MissingLibrary { package: &'static str, path: PathBuf },
    #[error("{model}: {source}")]
    Package { model: &'static str, source: PackageError },
}

/// The workspace root (this crate lives in `<root>/crates/fmu-pack`).
fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../..").canonicalize().unwrap_or_else(|_| {
        // canonicalize only fails if the source tree moved after the build; use it as is.
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../..")
    })
}

/// How the FMUs of one FMI version are built and where they go.
struct Version {
    version: FmiVersion,
    /// The cargo feature of every FMU crate that exports this version's C API.
    feature: &'static str,
    /// The exporting build's target directory, under `<target>`.
    target_subdir: &'static str,
    /// Where the archives go, under the output folder ("" for the folder itself).
    out_subdir: &'static str,
    /// The binaries' folder in the archive (FMI 2.0 platform name, FMI 3.0 platform tuple).
    platform: &'static str,
}

/// The FMI versions every FMU is packaged for.
const VERSIONS: &[Version] = &[
    Version {
        version: FmiVersion::Fmi2,
        feature: "export",
        target_subdir: "fmu-pack",
        out_subdir: "",
        platform: "linux64",
    },
    Version {
        version: FmiVersion::Fmi3,
        feature: "export3",
        target_subdir: "fmu-pack3",
        out_subdir: "fmi3",
        platform: "x86_64-linux",
    },
];

/// The FMI 2.0 entry of [`VERSIONS`].
#[cfg(test)]
const FMI2: &Version = &VERSIONS[0];

/// `<target>/<version's dir>`, the target directory of the exporting build: under
/// `$CARGO_TARGET_DIR` (relative to the workspace root) or `<root>/target`.
fn pack_target_dir(root: &Path, v: &Version) -> PathBuf {
    let target = std::env::var_os("CARGO_TARGET_DIR")
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("target"));
    root.join(target).join(v.target_subdir)
}

/// Where the exporting build puts the shared libraries.
fn release_dir(root: &Path, v: &Version) -> PathBuf {
    pack_target_dir(root, v).join("release")
}

/// Parses `[--out DIR]`; `None` means the default.
fn parse_args(args: &[String]) -> Result<Option<PathBuf>, PackError> {
    match args {
        [] => Ok(None),
        [flag, dir] if flag == "--out" => Ok(Some(PathBuf::from(dir))),
        [flag] if flag == "--out" => Err(PackError::Usage("--out needs a folder".to_string())),
        [other, ..] => Err(PackError::Usage(format!("unexpected argument {other:?}"))),
    }
}

/// The arguments of the exporting build (after `cargo`).
fn build_args(fmus: &[Fmu], root: &Path, v: &Version) -> Vec<String> {
    let features: Vec<String> =
        fmus.iter().map(|f| format!("{}/{}", f.package, v.feature)).collect();
    let mut args = vec![
        "build".to_string(),
        "--release".to_string(),
        "--target-dir".to_string(),
        pack_target_dir(root, v).display().to_string(),
        "--features".to_string(),
        features.join(","),
    ];
    for f in fmus {
        args.extend(["-p".to_string(), f.package.to_string()]);
    }
    args
}

/// Runs the exporting `cargo build` of every package in the workspace root, once for all.
fn build(fmus: &[Fmu], root: &Path, v: &Version) -> Result<(), PackError> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string());
    let args = build_args(fmus, root, v);
    let mut cmd = Command::new(&cargo);
    cmd.current_dir(root).args(&args);
    let command = format!("{cargo} {}", args.join(" "));
    eprintln!("fmu-pack: {command}");
    let status =
        cmd.status().map_err(|source| PackError::Spawn { cargo: cargo.clone(), source })?;
    if status.success() { Ok(()) } else { Err(PackError::Build { command, status }) }
}

/// Packages every FMU from the libraries in `release`, writing
/// `out[/<version's dir>]/<modelIdentifier>.fmu`.
fn package_all(
    fmus: &[Fmu],
    release: &Path,
    out: &Path,
    v: &Version,
) -> Result<Vec<PathBuf>, PackError> {
    let mut written = Vec::new();
    for f in fmus {
        let library = release.join(format!("lib{}.so", f.lib_stem));
        if !library.is_file() {
            return Err(PackError::MissingLibrary { package: f.package, path: library });
        }
        let resources: Vec<(String, Vec<u8>)> =
            f.resources.iter().map(|(p, b)| (p.to_string(), b.to_vec())).collect();
        let path = out.join(v.out_subdir).join(format!("{}.fmu", f.interface.model_identifier));
        let binary = Binary { folder: v.platform, extension: "so", library: &library };
        write_fmu_for(f.interface, v.version, &[binary], &resources, &path)
            .map_err(|source| PackError::Package { model: f.interface.model_identifier, source })?;
        written.push(path);
    }
    Ok(written)
}

fn run(fmus: &[Fmu], args: &[String]) -> Result<Vec<PathBuf>, PackError> {
    let out = parse_args(args)?;
    if fmus.is_empty() {
        return Err(PackError::NoFmus);
    }
    let root = workspace_root();
    let out = out.unwrap_or_else(|| root.join("build/fmus"));
    let mut written = Vec::new();
    for v in VERSIONS {
        build(fmus, &root, v)?;
        written.extend(package_all(fmus, &release_dir(&root, v), &out, v)?);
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

    #[test]
    fn the_build_turns_on_each_packages_export_feature_in_its_own_target_dir() {
        let root = Path::new("/ws");
        let args = build_args(DEMO_FMUS, root, FMI2).join(" ");
        let dir = pack_target_dir(root, FMI2);
        assert!(dir.ends_with("fmu-pack"), "{dir:?}");
        assert_eq!(
            args,
            format!(
                "build --release --target-dir {} --features demo-pkg/export -p demo-pkg",
                dir.display()
            )
        );
        assert_eq!(release_dir(root, FMI2), dir.join("release"));
    }

    #[test]
    fn the_fmi3_build_uses_export3_in_a_target_dir_of_its_own() {
        let root = Path::new("/ws");
        let fmi3 = VERSIONS.iter().find(|v| v.version == FmiVersion::Fmi3).unwrap();
        let args = build_args(DEMO_FMUS, root, fmi3).join(" ");
        assert!(args.contains("--features demo-pkg/export3 "), "{args}");
        assert_ne!(pack_target_dir(root, fmi3), pack_target_dir(root, FMI2));
        let dirs: std::collections::HashSet<_> = VERSIONS.iter().map(|v| v.target_subdir).collect();
        assert_eq!(dirs.len(), VERSIONS.len(), "one target directory per FMI version");
    }

    #[test]
    fn arguments_are_an_optional_output_folder() {
        assert!(matches!(parse_args(&[]), Ok(None)));
        let out = parse_args(&["--out".to_string(), "x/y".to_string()]).unwrap();
        assert_eq!(out, Some(PathBuf::from("x/y")));
        assert!(matches!(parse_args(&["--out".to_string()]), Err(PackError::Usage(_))));
        assert!(matches!(parse_args(&["--release".to_string()]), Err(PackError::Usage(_))));
    }

    #[test]
    fn an_empty_fmu_list_is_an_error_not_a_silent_success() {
        assert!(matches!(run(&[], &[]), Err(PackError::NoFmus)));
    }

    #[test]
    fn each_library_becomes_an_fmu_named_after_its_model_identifier() {
        let dir = scratch("package");
        let release = dir.join("release");
        std::fs::create_dir_all(&release).unwrap();
        std::fs::write(release.join("libdemo_lib.so"), b"not really ELF").unwrap();
        let out = dir.join("fmus");
        let written = package_all(DEMO_FMUS, &release, &out, FMI2).unwrap();
        assert_eq!(written, vec![out.join("demo.fmu")]);
        let zip = zip::ZipArchive::new(std::fs::File::open(&written[0]).unwrap()).unwrap();
        let mut names: Vec<String> =
            zip.file_names().map(|n| n.expect("utf-8 entry name").into_owned()).collect();
        names.sort();
        assert_eq!(
            names,
            [
                "binaries/linux64/demo.so",
                "documentation/index.html",
                "modelDescription.xml",
                "resources/note.txt"
            ]
        );
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_fmi3_archive_goes_to_the_fmi3_folder_with_the_platform_tuple() {
        let dir = scratch("package3");
        let release = dir.join("release");
        std::fs::create_dir_all(&release).unwrap();
        std::fs::write(release.join("libdemo_lib.so"), b"not really ELF").unwrap();
        let out = dir.join("fmus");
        let fmi3 = VERSIONS.iter().find(|v| v.version == FmiVersion::Fmi3).unwrap();
        let written = package_all(DEMO_FMUS, &release, &out, fmi3).unwrap();
        assert_eq!(written, vec![out.join("fmi3/demo.fmu")]);
        let mut zip = zip::ZipArchive::new(std::fs::File::open(&written[0]).unwrap()).unwrap();
        assert!(zip.by_name("binaries/x86_64-linux/demo.so").is_ok());
        let mut md = String::new();
        std::io::Read::read_to_string(&mut zip.by_name("modelDescription.xml").unwrap(), &mut md)
            .unwrap();
        assert!(md.contains("fmiVersion=\"3.0\""), "{md}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn a_missing_library_is_reported_with_its_path() {
        let dir = scratch("missing");
        match package_all(DEMO_FMUS, &dir, &dir.join("fmus"), FMI2) {
            Err(PackError::MissingLibrary { path, .. }) => {
                assert_eq!(path, dir.join("libdemo_lib.so"))
            }
            other => panic!("{other:?}"),
        }
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn the_workspace_root_holds_the_workspace_manifest() {
        let manifest = std::fs::read_to_string(workspace_root().join("Cargo.toml")).unwrap();
        assert!(manifest.contains("[workspace]"));
    }
}
