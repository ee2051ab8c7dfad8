//! Building one set of packages for one platform: [`build_platform`] runs one `cargo rustc`
//! per (slice, package) and returns the shared libraries it produced, merging the darwin
//! slices into one universal binary for FMI 2.0. Each library exports the FMI 2.0 and the
//! FMI 3.0 functions, so one build per slice serves both versions' archives.
//!
//! The tools are found by [`Tools::discover`], explicitly:
//!
//! - `cargo-zigbuild` and zig (PyPI packages `cargo-zigbuild` and `ziglang`, pinned in
//!   `scripts/cross-requirements.txt`) in the Python environment `$CFT_CROSS_VENV`, default
//!   `<workspace>/.venv`, where `scripts/setup.sh` installs them: `<venv>/bin/cargo-zigbuild`,
//!   and the `zig` of `<venv>`'s `ziglang` package (passed to cargo-zigbuild as
//!   `CARGO_ZIGBUILD_ZIG_PATH`, so that no other zig on `PATH` is picked up);
//! - `rust-lld` of the active Rust toolchain (`<sysroot>/lib/rustlib/<host>/bin/rust-lld`);
//! - the Rust targets, from `rustup target add` (setup.sh again).
//!
//! Each invocation passes its link arguments after `--`, so they reach only the package's
//! own link step; the dependencies are compiled once per target and shared by both packages.

use crate::exports;
use crate::fat::{self, FatError};
use crate::platform::{Os, Platform, Route, Slice};
use std::path::{Path, PathBuf};
use std::process::Command;

/// The environment variable naming the Python environment that holds cargo-zigbuild and zig.
pub const CROSS_VENV_VAR: &str = "CFT_CROSS_VENV";

const SETUP_HINT: &str = "run `bash scripts/setup.sh` (it installs cargo-zigbuild, ziglang and \
                          the Rust targets), or point CFT_CROSS_VENV at a Python environment \
                          that has the PyPI packages cargo-zigbuild and ziglang";

#[derive(Debug, thiserror::Error)]
pub enum BuildError {
    #[error("{what} not found at {path}: {hint}")]
    ToolMissing { what: &'static str, path: PathBuf, hint: String },
    #[error("could not run {program}: {source}")]
    Spawn { program: String, source: std::io::Error },
    #[error("`{command}` failed ({status}){hint}")]
    Command { command: String, status: std::process::ExitStatus, hint: String },
    #[error("{package}: the shared library {path} is missing after the build")]
    MissingLibrary { package: String, path: PathBuf },
    #[error("{action} {path}: {source}")]
    Io { action: &'static str, path: PathBuf, source: std::io::Error },
    #[error(transparent)]
    Fat(#[from] FatError),
}

/// The external programs the builds use. Fields a platform does not need stay `None`.
#[derive(Clone, Debug)]
pub struct Tools {
    /// The cargo that runs plain builds (`$CARGO`, or `cargo`).
    pub cargo: String,
    /// `<venv>/bin/cargo-zigbuild` (the zig route).
    pub cargo_zigbuild: Option<PathBuf>,
    /// The `ziglang` package's folder: its `zig` executable and `lib/` (zig and ld64 routes).
    pub ziglang: Option<PathBuf>,
    /// The toolchain's `rust-lld` (the ld64 route).
    pub rust_lld: Option<PathBuf>,
}

fn output_of(program: &str, args: &[&str]) -> Result<String, BuildError> {
    let out = Command::new(program)
        .args(args)
        .output()
        .map_err(|source| BuildError::Spawn { program: program.to_string(), source })?;
    if !out.status.success() {
        return Err(BuildError::Command {
            command: format!("{program} {}", args.join(" ")),
            status: out.status,
            hint: format!(": {}", String::from_utf8_lossy(&out.stderr).trim()),
        });
    }
    Ok(String::from_utf8_lossy(&out.stdout).trim().to_string())
}

fn require(what: &'static str, path: PathBuf, hint: &str) -> Result<PathBuf, BuildError> {
    if path.exists() {
        Ok(path)
    } else {
        Err(BuildError::ToolMissing { what, path, hint: hint.to_string() })
    }
}

/// The Python environment with cargo-zigbuild and zig: `$CFT_CROSS_VENV` (relative to the
/// workspace root `root`), default `<root>/.venv`.
pub fn cross_venv(root: &Path) -> PathBuf {
    std::env::var_os(CROSS_VENV_VAR).map(|v| root.join(v)).unwrap_or_else(|| root.join(".venv"))
}

impl Tools {
    /// Finds what `platforms` need (see the module documentation) in the cross-build Python
    /// environment `venv` ([`cross_venv`]) and the Rust toolchain.
    pub fn discover(venv: &Path, platforms: &[&Platform]) -> Result<Tools, BuildError> {
        let routes: Vec<Route> =
            platforms.iter().flat_map(|p| p.slices.iter().map(|s| s.route)).collect();
        let needs_zig = routes.contains(&Route::Zig);
        let needs_ld64 = routes.contains(&Route::Ld64);
        let venv = venv.to_path_buf();
        let mut tools = Tools {
            cargo: std::env::var("CARGO").unwrap_or_else(|_| "cargo".to_string()),
            cargo_zigbuild: None,
            ziglang: None,
            rust_lld: None,
        };
        if needs_zig {
            let bin = venv.join("bin/cargo-zigbuild");
            tools.cargo_zigbuild = Some(require("cargo-zigbuild", bin, SETUP_HINT)?);
        }
        if needs_zig || needs_ld64 {
            let python = require(
                "the Python of the cross-build environment",
                venv.join("bin/python"),
                SETUP_HINT,
            )?;
            let python = python.display().to_string();
            let dir = output_of(
                &python,
                &["-c", "import os, ziglang; print(os.path.dirname(ziglang.__file__))"],
            )
            .map_err(|e| BuildError::ToolMissing {
                what: "the ziglang package",
                path: venv.clone(),
                hint: format!("{e}; {SETUP_HINT}"),
            })?;
            let dir = PathBuf::from(dir);
            require("zig", dir.join("zig"), SETUP_HINT)?;
            tools.ziglang = Some(dir);
        }
        if needs_ld64 {
            let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".to_string());
            let sysroot = output_of(&rustc, &["--print", "sysroot"])?;
            let verbose = output_of(&rustc, &["-vV"])?;
            let host = verbose
                .lines()
                .find_map(|l| l.strip_prefix("host: "))
                .unwrap_or("x86_64-unknown-linux-gnu")
                .to_string();
            let lld = Path::new(&sysroot).join("lib/rustlib").join(host).join("bin/rust-lld");
            tools.rust_lld = Some(require(
                "rust-lld",
                lld,
                "the Rust toolchain ships it (component rust-std of the host); reinstall the toolchain",
            )?);
        }
        Ok(tools)
    }
}

/// One package to build as a cdylib.
#[derive(Clone, Debug)]
pub struct Package {
    /// The cargo package (`-p`).
    pub name: String,
    /// The crate's library name: the cdylib is `lib<stem>.so`, `<stem>.dll`, `lib<stem>.dylib`.
    pub lib_stem: String,
    /// The binary's name in the archives without extension (the model identifier): a darwin
    /// library's install name (`LC_ID_DYLIB`) is `@rpath/<file_stem>.dylib`, the name it is
    /// shipped under.
    pub file_stem: String,
    /// Its cargo features (`fmu-plant/export`).
    pub features: Vec<String>,
}

/// What to build: the packages, the cargo profile and the C symbols their libraries export.
#[derive(Clone, Copy, Debug)]
pub struct Request<'a> {
    pub packages: &'a [Package],
    /// The cargo profile (`fmu`: release without debug info, stripped).
    pub profile: &'a str,
    /// The exported C functions, both versions' (the PE export table is made from this list).
    pub exports: &'a [&'a str],
    /// cargo's target directory for these builds.
    pub target_dir: &'a Path,
    /// The workspace root (cargo runs there).
    pub root: &'a Path,
}

/// The shared libraries of one package for one platform.
#[derive(Clone, Debug, PartialEq)]
pub struct Built {
    pub package: String,
    /// One thin library per slice, in the platform's slice order (FMI 3.0 ships these).
    pub slices: Vec<(&'static Slice, PathBuf)>,
    /// The library FMI 2.0 ships: the only slice itself (the same file as FMI 3.0's), or
    /// the universal binary made of exactly the slices above.
    pub fmi2_binary: PathBuf,
}

/// One program invocation, kept as data so that the tests can read it.
#[derive(Clone, Debug, PartialEq)]
pub struct Invocation {
    pub program: String,
    pub args: Vec<String>,
    pub envs: Vec<(String, String)>,
}

impl Invocation {
    fn display(&self) -> String {
        let envs: Vec<String> = self.envs.iter().map(|(k, v)| format!("{k}={v}")).collect();
        let mut parts = envs;
        parts.push(self.program.clone());
        parts.extend(self.args.iter().cloned());
        parts.join(" ")
    }

    fn run(&self, root: &Path, hint: &str) -> Result<(), BuildError> {
        let command = self.display();
        eprintln!("fmu-pack: {command}");
        let status = Command::new(&self.program)
            .current_dir(root)
            .args(&self.args)
            .envs(self.envs.iter().map(|(k, v)| (k, v)))
            .status()
            .map_err(|source| BuildError::Spawn { program: self.program.clone(), source })?;
        if status.success() {
            Ok(())
        } else {
            Err(BuildError::Command { command, status, hint: hint.to_string() })
        }
    }
}

/// `<target-dir>/macos-sdk`: a minimal SDK root for ld64.lld, `usr/lib/libSystem.tbd` (and
/// `libc.tbd`, `libm.tbd`, which rustc also links, as in Apple's SDK where they alias
/// libSystem) plus `SDKSettings.json`, copied from zig's `lib/libc/darwin/`, and
/// `usr/lib/libiconv.tbd` ([`LIBICONV_TBD`]).
pub fn macos_sdk_dir(target_dir: &Path) -> PathBuf {
    target_dir.join("macos-sdk")
}

/// The text-based stub of macOS's `/usr/lib/libiconv.2.dylib` (present on every macOS). The
/// `libc` crate links `-liconv` on Apple targets, so the link needs the library to exist;
/// the FMUs call none of its functions, so the stub only has to name the library and its
/// entry points, and `-dead_strip_dylibs` ([`slice_invocation`]) leaves it out of the
/// binary's load commands.
pub const LIBICONV_TBD: &str = "--- !tapi-tbd
tbd-version:     4
targets:         [ x86_64-macos, arm64-macos ]
install-name:    '/usr/lib/libiconv.2.dylib'
current-version: 7
compatibility-version: 7
exports:
  - targets:         [ x86_64-macos, arm64-macos ]
    symbols:         [ _iconv, _iconv_close, _iconv_open, _libiconv, _libiconv_close, _libiconv_open ]
...
";

fn prepare_macos_sdk(ziglang: &Path, target_dir: &Path) -> Result<PathBuf, BuildError> {
    let src = ziglang.join("lib/libc/darwin");
    let sdk = macos_sdk_dir(target_dir);
    let lib = sdk.join("usr/lib");
    let io = |action, path: &Path| {
        let path = path.to_path_buf();
        move |source| BuildError::Io { action, path, source }
    };
    std::fs::create_dir_all(&lib).map_err(io("creating", &lib))?;
    let stub = src.join("libSystem.tbd");
    let bytes = std::fs::read(&stub).map_err(io("reading zig's macOS stub", &stub))?;
    for name in ["libSystem.tbd", "libc.tbd", "libm.tbd"] {
        let to = lib.join(name);
        if std::fs::read(&to).ok().as_deref() != Some(bytes.as_slice()) {
            std::fs::write(&to, &bytes).map_err(io("writing", &to))?;
        }
    }
    let iconv = lib.join("libiconv.tbd");
    if std::fs::read_to_string(&iconv).ok().as_deref() != Some(LIBICONV_TBD) {
        std::fs::write(&iconv, LIBICONV_TBD).map_err(io("writing", &iconv))?;
    }
    let settings = src.join("SDKSettings.json");
    let to = sdk.join("SDKSettings.json");
    std::fs::copy(&settings, &to).map_err(io("copying", &settings))?;
    Ok(sdk)
}

/// The `cargo rustc` of one package for one slice. `def` is the export file of a Windows link.
pub fn slice_invocation(
    tools: &Tools,
    req: &Request<'_>,
    package: &Package,
    slice: &Slice,
    def: Option<&Path>,
    macos_sdk: Option<&Path>,
) -> Invocation {
    let mut args: Vec<String> = [
        "rustc",
        "--profile",
        req.profile,
        "--target-dir",
        &req.target_dir.display().to_string(),
        "--target",
        slice.cargo_target,
        "-p",
        &package.name,
        "--lib",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    if !package.features.is_empty() {
        args.extend(["--features".to_string(), package.features.join(",")]);
    }
    args.push("--".to_string());
    let mut envs = Vec::new();
    let program = match slice.route {
        Route::Zig => {
            if let Some(def) = def {
                args.extend(["-C".to_string(), format!("link-arg={}", def.display())]);
            }
            if let Some(z) = &tools.ziglang {
                envs.push((
                    "CARGO_ZIGBUILD_ZIG_PATH".to_string(),
                    z.join("zig").display().to_string(),
                ));
            }
            tools.cargo_zigbuild.as_ref().map(|p| p.display().to_string()).unwrap_or_default()
        }
        Route::Ld64 => {
            let lld = tools.rust_lld.as_ref().map(|p| p.display().to_string()).unwrap_or_default();
            // The install name (`LC_ID_DYLIB`) would otherwise be the absolute path of the
            // build folder; it is the name the binary has in the archives.
            let install_name = format!("@rpath/{}.dylib", package.file_stem);
            for a in [
                format!("linker={lld}"),
                "linker-flavor=ld64.lld".to_string(),
                "link-arg=-install_name".to_string(),
                format!("link-arg={install_name}"),
                // No load command for a library none of whose symbols is used (libiconv,
                // which the `libc` crate links on Apple targets).
                "link-arg=-dead_strip_dylibs".to_string(),
            ] {
                args.extend(["-C".to_string(), a]);
            }
            if let Some(sdk) = macos_sdk {
                envs.push(("SDKROOT".to_string(), sdk.display().to_string()));
            }
            tools.cargo.clone()
        }
    };
    Invocation { program, args, envs }
}

/// Where cargo puts the cdylib of `lib_stem` for `slice`.
pub fn slice_output(
    target_dir: &Path,
    profile: &str,
    platform: &Platform,
    slice: &Slice,
    lib_stem: &str,
) -> PathBuf {
    target_dir.join(slice.rust_target).join(profile).join(platform.cdylib_file_name(lib_stem))
}

/// Where the universal binary of `lib_stem` goes (darwin64).
pub fn universal_output(
    target_dir: &Path,
    profile: &str,
    platform: &Platform,
    lib_stem: &str,
) -> PathBuf {
    target_dir
        .join("universal-apple-darwin")
        .join(profile)
        .join(platform.cdylib_file_name(lib_stem))
}

fn hint_for(slice: &Slice) -> String {
    format!(
        " (if the target is missing: `rustup target add {}`; the cross tools: {SETUP_HINT})",
        slice.rust_target
    )
}

/// Builds every package of `req` for `platform` and returns, per package, its thin libraries
/// and the one FMI 2.0 ships.
pub fn build_platform(
    tools: &Tools,
    req: &Request<'_>,
    platform: &'static Platform,
) -> Result<Vec<Built>, BuildError> {
    let def = match platform.os {
        Os::Windows => {
            Some(exports::write_def(&req.target_dir.join("exports"), req.exports).map_err(
                |source| BuildError::Io {
                    action: "writing the export file in",
                    path: req.target_dir.join("exports"),
                    source,
                },
            )?)
        }
        Os::Linux | Os::Darwin => None,
    };
    let sdk = match (platform.os, &tools.ziglang) {
        (Os::Darwin, Some(z)) => Some(prepare_macos_sdk(z, req.target_dir)?),
        _ => None,
    };
    let mut built: Vec<Built> = Vec::new();
    for package in req.packages {
        let mut slices = Vec::new();
        for slice in platform.slices {
            slice_invocation(tools, req, package, slice, def.as_deref(), sdk.as_deref())
                .run(req.root, &hint_for(slice))?;
            let path =
                slice_output(req.target_dir, req.profile, platform, slice, &package.lib_stem);
            if !path.is_file() {
                return Err(BuildError::MissingLibrary { package: package.name.clone(), path });
            }
            slices.push((slice, path));
        }
        let fmi2_binary = if slices.len() == 1 {
            slices[0].1.clone()
        } else {
            let out = universal_output(req.target_dir, req.profile, platform, &package.lib_stem);
            let thin: Vec<PathBuf> = slices.iter().map(|(_, p)| p.clone()).collect();
            fat::write_universal(&thin, &out)?;
            out
        };
        built.push(Built { package: package.name.clone(), slices, fmi2_binary });
    }
    Ok(built)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::platform::{AARCH64_LINUX, DARWIN64, LINUX64, WIN64};

    fn tools() -> Tools {
        Tools {
            cargo: "cargo".to_string(),
            cargo_zigbuild: Some("/v/bin/cargo-zigbuild".into()),
            ziglang: Some("/v/ziglang".into()),
            rust_lld: Some("/tc/rust-lld".into()),
        }
    }

    fn package() -> Package {
        Package {
            name: "demo-pkg".into(),
            lib_stem: "demo_lib".into(),
            file_stem: "demo".into(),
            features: vec!["demo-pkg/export".into()],
        }
    }

    fn request<'a>(packages: &'a [Package]) -> Request<'a> {
        Request {
            packages,
            profile: "fmu",
            exports: &["fmi2A"],
            target_dir: Path::new("/t"),
            root: Path::new("/ws"),
        }
    }

    #[test]
    fn linux_builds_through_cargo_zigbuild_with_the_glibc_suffix_and_the_pinned_zig() {
        let p = [package()];
        let inv = slice_invocation(&tools(), &request(&p), &p[0], &LINUX64.slices[0], None, None);
        assert_eq!(inv.program, "/v/bin/cargo-zigbuild");
        assert_eq!(
            inv.args.join(" "),
            "rustc --profile fmu --target-dir /t --target x86_64-unknown-linux-gnu.2.17 -p demo-pkg \
             --lib --features demo-pkg/export --"
        );
        let arm =
            slice_invocation(&tools(), &request(&p), &p[0], &AARCH64_LINUX.slices[0], None, None);
        assert_eq!(arm.program, "/v/bin/cargo-zigbuild");
        assert!(
            arm.args.join(" ").contains("--target aarch64-unknown-linux-gnu.2.17 -p demo-pkg"),
            "{:?}",
            arm.args
        );
        assert_eq!(arm.envs, inv.envs);
        assert_eq!(
            inv.envs,
            [("CARGO_ZIGBUILD_ZIG_PATH".to_string(), "/v/ziglang/zig".to_string())]
        );
    }

    #[test]
    fn windows_links_the_export_file_into_the_dll_only() {
        let p = [package()];
        let def = Path::new("/t/exports/x.def");
        let inv =
            slice_invocation(&tools(), &request(&p), &p[0], &WIN64.slices[0], Some(def), None);
        assert!(
            inv.args.ends_with(&["--".into(), "-C".into(), "link-arg=/t/exports/x.def".into()]),
            "{:?}",
            inv.args
        );
    }

    #[test]
    fn darwin_links_each_slice_with_rust_lld_against_the_stub_sdk_under_its_archive_name() {
        let p = [package()];
        let sdk = Path::new("/t/macos-sdk");
        for slice in DARWIN64.slices {
            let inv = slice_invocation(&tools(), &request(&p), &p[0], slice, None, Some(sdk));
            assert_eq!(inv.program, "cargo");
            let args = inv.args.join(" ");
            assert!(args.contains(&format!("--target {}", slice.rust_target)), "{args}");
            assert!(
                args.ends_with(
                    "-- -C linker=/tc/rust-lld -C linker-flavor=ld64.lld \
                     -C link-arg=-install_name -C link-arg=@rpath/demo.dylib \
                     -C link-arg=-dead_strip_dylibs"
                ),
                "{args}"
            );
            assert_eq!(inv.envs, [("SDKROOT".to_string(), "/t/macos-sdk".to_string())]);
        }
    }

    #[test]
    fn outputs_live_under_each_rust_target_and_the_profile() {
        let t = Path::new("/t");
        assert_eq!(
            slice_output(t, "fmu", &LINUX64, &LINUX64.slices[0], "x"),
            Path::new("/t/x86_64-unknown-linux-gnu/fmu/libx.so")
        );
        assert_eq!(
            slice_output(t, "fmu", &WIN64, &WIN64.slices[0], "x"),
            Path::new("/t/x86_64-pc-windows-gnu/fmu/x.dll")
        );
        assert_eq!(
            slice_output(t, "fmu", &AARCH64_LINUX, &AARCH64_LINUX.slices[0], "x"),
            Path::new("/t/aarch64-unknown-linux-gnu/fmu/libx.so")
        );
        assert_eq!(
            universal_output(t, "fmu", &DARWIN64, "x"),
            Path::new("/t/universal-apple-darwin/fmu/libx.dylib")
        );
    }

    #[test]
    fn a_missing_cross_venv_is_reported_with_the_way_to_install_it() {
        let empty = std::env::temp_dir().join(format!("fmu-pack-novenv-{}", std::process::id()));
        std::fs::create_dir_all(&empty).unwrap();
        let err = Tools::discover(&empty.join(".venv"), &[&LINUX64]).unwrap_err();
        let text = err.to_string();
        assert!(text.contains("cargo-zigbuild") && text.contains("scripts/setup.sh"), "{text}");
        let _ = std::fs::remove_dir_all(&empty);
    }
}
