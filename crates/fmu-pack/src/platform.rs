//! The platforms every FMU is built for: one row per FMI 2.0 platform folder (FMI 2.0 §2.4:
//! `linux64`, `win64`, `darwin64`), each with the slices it is made of and their FMI 3.0
//! platform tuples (FMI 3.0 §2.5.1.4: `x86_64-linux`, `x86_64-windows`, `x86_64-darwin`,
//! `aarch64-darwin`).
//!
//! A slice is one compiled shared library for one Rust target. `linux64` and `win64` have one
//! slice each; `darwin64` has two (x86_64 and arm64), which FMI 2.0 ships merged into one
//! universal Mach-O (`binaries/darwin64/<id>.dylib`) and FMI 3.0 ships as two thin
//! binaries (`binaries/x86_64-darwin/`, `binaries/aarch64-darwin/`).

/// The operating system of a platform: decides the file names and the link route.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Os {
    Linux,
    Windows,
    Darwin,
}

/// How a slice is compiled and linked.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Route {
    /// `cargo-zigbuild rustc`: zig as the C toolchain and linker. For glibc targets the
    /// `--target` carries cargo-zigbuild's glibc suffix (`x86_64-unknown-linux-gnu.2.17`),
    /// which links against zig's glibc 2.17 stubs: the library then needs nothing newer.
    Zig,
    /// Plain `cargo rustc` with the toolchain's own `rust-lld` in its ld64 flavour, against
    /// the macOS `libSystem.tbd` stub that ships with zig (no macOS SDK needed). Unlike zig's
    /// Mach-O linker, ld64.lld honours rustc's `-exported_symbols_list`, so the dylib exports
    /// only the FMI functions, and it signs arm64 output ad hoc, as macOS requires.
    Ld64,
}

/// One shared library for one Rust target.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Slice {
    /// The rustc target triple, also cargo's output folder `<target-dir>/<rust_target>/`.
    pub rust_target: &'static str,
    /// What `--target` receives (cargo-zigbuild's glibc suffix included).
    pub cargo_target: &'static str,
    /// The FMI 3.0 platform tuple of this slice.
    pub fmi3_tuple: &'static str,
    pub route: Route,
}

/// One FMI 2.0 platform.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Platform {
    /// The FMI 2.0 folder under `binaries/`, also the name `--platforms` takes.
    pub fmi2_folder: &'static str,
    pub os: Os,
    /// At least one; several only for a universal binary (darwin64).
    pub slices: &'static [Slice],
}

impl Platform {
    /// The shared library's extension in the archive: `so`, `dll`, `dylib`.
    pub fn extension(&self) -> &'static str {
        match self.os {
            Os::Linux => "so",
            Os::Windows => "dll",
            Os::Darwin => "dylib",
        }
    }

    /// The file name cargo gives a cdylib whose crate name is `lib_stem`.
    pub fn cdylib_file_name(&self, lib_stem: &str) -> String {
        match self.os {
            Os::Windows => format!("{lib_stem}.dll"),
            Os::Linux | Os::Darwin => format!("lib{lib_stem}.{}", self.extension()),
        }
    }

    /// The FMI 3.0 platform tuples of its slices, in slice order.
    pub fn fmi3_tuples(&self) -> impl Iterator<Item = &'static str> + '_ {
        self.slices.iter().map(|s| s.fmi3_tuple)
    }
}

/// x86_64 Linux with glibc 2.17 (CentOS/RHEL 7) as the floor.
pub const LINUX64: Platform = Platform {
    fmi2_folder: "linux64",
    os: Os::Linux,
    slices: &[Slice {
        rust_target: "x86_64-unknown-linux-gnu",
        cargo_target: "x86_64-unknown-linux-gnu.2.17",
        fmi3_tuple: "x86_64-linux",
        route: Route::Zig,
    }],
};

/// x86_64 Windows: a DLL that imports only Windows system DLLs (the mingw runtime and
/// libgcc's unwinder are linked in statically).
pub const WIN64: Platform = Platform {
    fmi2_folder: "win64",
    os: Os::Windows,
    slices: &[Slice {
        rust_target: "x86_64-pc-windows-gnu",
        cargo_target: "x86_64-pc-windows-gnu",
        fmi3_tuple: "x86_64-windows",
        route: Route::Zig,
    }],
};

/// macOS on Intel and on Apple silicon: one universal Mach-O in FMI 2.0.
pub const DARWIN64: Platform = Platform {
    fmi2_folder: "darwin64",
    os: Os::Darwin,
    slices: &[
        Slice {
            rust_target: "x86_64-apple-darwin",
            cargo_target: "x86_64-apple-darwin",
            fmi3_tuple: "x86_64-darwin",
            route: Route::Ld64,
        },
        Slice {
            rust_target: "aarch64-apple-darwin",
            cargo_target: "aarch64-apple-darwin",
            fmi3_tuple: "aarch64-darwin",
            route: Route::Ld64,
        },
    ],
};

/// Every platform, in the order fmu-pack builds them by default.
pub const PLATFORMS: &[Platform] = &[LINUX64, WIN64, DARWIN64];

/// The platform whose FMI 2.0 folder is `name`.
pub fn find(name: &str) -> Option<&'static Platform> {
    PLATFORMS.iter().find(|p| p.fmi2_folder == name)
}

/// Parses a comma-separated list of FMI 2.0 folder names (`linux64,win64`), in the order
/// given, without duplicates; the error names the unknown entry and the known ones.
pub fn parse_list(list: &str) -> Result<Vec<&'static Platform>, String> {
    let mut out: Vec<&'static Platform> = Vec::new();
    for name in list.split(',').map(str::trim) {
        let p = find(name).ok_or_else(|| {
            let known: Vec<&str> = PLATFORMS.iter().map(|p| p.fmi2_folder).collect();
            format!("unknown platform {name:?} (known: {})", known.join(", "))
        })?;
        if !out.contains(&p) {
            out.push(p);
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_platform_has_its_fmi2_folder_and_fmi3_tuples() {
        let rows: Vec<(&str, Vec<&str>)> =
            PLATFORMS.iter().map(|p| (p.fmi2_folder, p.fmi3_tuples().collect())).collect();
        assert_eq!(
            rows,
            [
                ("linux64", vec!["x86_64-linux"]),
                ("win64", vec!["x86_64-windows"]),
                ("darwin64", vec!["x86_64-darwin", "aarch64-darwin"]),
            ]
        );
    }

    #[test]
    fn file_names_follow_each_operating_system() {
        assert_eq!(LINUX64.cdylib_file_name("fmu_plant"), "libfmu_plant.so");
        assert_eq!(WIN64.cdylib_file_name("fmu_plant"), "fmu_plant.dll");
        assert_eq!(DARWIN64.cdylib_file_name("fmu_plant"), "libfmu_plant.dylib");
    }

    #[test]
    fn the_linux_slice_asks_for_the_glibc_2_17_floor() {
        assert_eq!(LINUX64.slices[0].cargo_target, "x86_64-unknown-linux-gnu.2.17");
        assert!(LINUX64.slices[0].cargo_target.starts_with(LINUX64.slices[0].rust_target));
    }

    #[test]
    fn platform_lists_parse_in_order_without_duplicates_and_name_unknown_entries() {
        let names = |l: &str| -> Vec<&str> {
            parse_list(l).unwrap().iter().map(|p| p.fmi2_folder).collect()
        };
        assert_eq!(names("linux64"), ["linux64"]);
        assert_eq!(names("darwin64, linux64,darwin64"), ["darwin64", "linux64"]);
        let err = parse_list("linux64,win32").unwrap_err();
        assert!(err.contains("\"win32\"") && err.contains("darwin64"), "{err}");
        assert!(parse_list("").is_err());
    }
}
