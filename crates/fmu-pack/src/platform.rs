//! The platforms every FMU is built for: one row per platform fmu-pack builds, each with the
//! slices it is made of, their FMI 3.0 platform tuples (FMI 3.0 §2.5.1.4: `x86_64-linux`,
//! `aarch64-linux`, `x86_64-windows`, `x86_64-darwin`, `aarch64-darwin`) and the folder it
//! takes in FMI 2.0 archives (FMI 2.0 §2.4: `linux64`, `win64`, `darwin64`).
//!
//! A slice is one compiled shared library for one Rust target; the same file goes into the
//! FMI 2.0 and the FMI 3.0 archives (it exports both APIs). `linux64`, `win64` and
//! `aarch64-linux` have one slice each; `darwin64` has two (x86_64 and arm64), which FMI 2.0
//! ships merged into one universal Mach-O (`binaries/darwin64/<id>.dylib`) and FMI 3.0 ships
//! as the two thin binaries it is made of (`binaries/x86_64-darwin/`,
//! `binaries/aarch64-darwin/`).
//!
//! FMI 2.0 names no platform for aarch64 Linux, and importers on an aarch64 host (fmpy,
//! fmusim, the `fmi` crate) read `binaries/linux64/`, the folder of the x86_64 binary. So the
//! aarch64 Linux binary goes into FMI 2.0 archives of their own, the archives for aarch64
//! hosts (`<out>/aarch64-linux/<id>.fmu`, whose `binaries/linux64/` holds the aarch64
//! binary and nothing else), and into the one FMI 3.0 archive under its own tuple.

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

/// One platform: a row of the table, a name of `--platforms`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Platform {
    /// The name `--platforms` takes: the FMI 2.0 folder of a platform that FMI 2.0 names
    /// (`linux64`, `win64`, `darwin64`), else its FMI 3.0 tuple (`aarch64-linux`).
    pub name: &'static str,
    /// Its folder under `binaries/` in the FMI 2.0 archives that carry it.
    pub fmi2_folder: &'static str,
    /// Which FMI 2.0 archives carry it, as their folder under the output folder: `""` for
    /// the standard ones (`<out>/<id>.fmu`), `aarch64-linux` for those of aarch64 hosts.
    pub fmi2_archives: &'static str,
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
    name: "linux64",
    fmi2_folder: "linux64",
    fmi2_archives: "",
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
    name: "win64",
    fmi2_folder: "win64",
    fmi2_archives: "",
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
    name: "darwin64",
    fmi2_folder: "darwin64",
    fmi2_archives: "",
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

/// aarch64 Linux with glibc 2.17 as the floor (the first glibc with aarch64 support): FMI
/// 3.0's `aarch64-linux`, and `linux64` in the FMI 2.0 archives for aarch64 hosts.
pub const AARCH64_LINUX: Platform = Platform {
    name: "aarch64-linux",
    fmi2_folder: "linux64",
    fmi2_archives: "aarch64-linux",
    os: Os::Linux,
    slices: &[Slice {
        rust_target: "aarch64-unknown-linux-gnu",
        cargo_target: "aarch64-unknown-linux-gnu.2.17",
        fmi3_tuple: "aarch64-linux",
        route: Route::Zig,
    }],
};

/// The page `documentation/<name>` of the FMI 2.0 archives of a set other than the standard
/// one (`<out>/<set>/<id>.fmu`), saying which hosts it is for, so that an archive copied out
/// of its folder is not mistaken for the x86_64 one of the same name.
pub fn fmi2_archives_note(set: &str, model_identifier: &str) -> Option<(&'static str, String)> {
    match set {
        "" => None,
        "aarch64-linux" => Some((
            "aarch64-linux-hosts.txt",
            format!(
                "This FMI 2.0 archive of {model_identifier} is for aarch64 (ARM64) Linux hosts \
                 only.\n\n\
                 Its binaries/linux64/{model_identifier}.so is an aarch64 ELF shared library \
                 (glibc 2.17 or newer), not an x86_64 one: FMI 2.0 names no platform for \
                 aarch64 Linux, and importers on such a host (fmpy, fmusim, the Rust fmi \
                 crate) load binaries/linux64/.\n\n\
                 On x86_64 Linux, Windows or macOS use the archive of the same name one \
                 folder up ({model_identifier}.fmu). The FMI 3.0 archive \
                 (fmi3/{model_identifier}.fmu) carries every platform under its own \
                 folder, this binary as binaries/aarch64-linux/.\n"
            ),
        )),
        other => Some((
            "hosts.txt",
            format!("This FMI 2.0 archive of {model_identifier} is for {other} hosts only.\n"),
        )),
    }
}

/// Every platform, in the order fmu-pack builds them by default.
pub const PLATFORMS: &[Platform] = &[LINUX64, WIN64, DARWIN64, AARCH64_LINUX];

/// The platform called `name` ([`Platform::name`]).
pub fn find(name: &str) -> Option<&'static Platform> {
    PLATFORMS.iter().find(|p| p.name == name)
}

/// Parses a comma-separated list of platform names (`linux64,aarch64-linux`), in the order
/// given, without duplicates; the error names the unknown entry and the known ones.
pub fn parse_list(list: &str) -> Result<Vec<&'static Platform>, String> {
    let mut out: Vec<&'static Platform> = Vec::new();
    for name in list.split(',').map(str::trim) {
        let p = find(name).ok_or_else(|| {
            let known: Vec<&str> = PLATFORMS.iter().map(|p| p.name).collect();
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
    fn every_platform_has_its_fmi2_folder_and_archives_and_fmi3_tuples() {
        let rows: Vec<(&str, &str, &str, Vec<&str>)> = PLATFORMS
            .iter()
            .map(|p| (p.name, p.fmi2_folder, p.fmi2_archives, p.fmi3_tuples().collect()))
            .collect();
        assert_eq!(
            rows,
            [
                ("linux64", "linux64", "", vec!["x86_64-linux"]),
                ("win64", "win64", "", vec!["x86_64-windows"]),
                ("darwin64", "darwin64", "", vec!["x86_64-darwin", "aarch64-darwin"]),
                ("aarch64-linux", "linux64", "aarch64-linux", vec!["aarch64-linux"]),
            ]
        );
    }

    #[test]
    fn no_two_platforms_share_a_name_an_fmi3_tuple_or_a_folder_of_one_fmi2_archive() {
        let mut names: Vec<&str> = PLATFORMS.iter().map(|p| p.name).collect();
        let mut tuples: Vec<&str> = PLATFORMS.iter().flat_map(|p| p.fmi3_tuples()).collect();
        let mut folders: Vec<(&str, &str)> =
            PLATFORMS.iter().map(|p| (p.fmi2_archives, p.fmi2_folder)).collect();
        for list in [&mut names, &mut tuples] {
            let n = list.len();
            list.sort_unstable();
            list.dedup();
            assert_eq!(list.len(), n, "{list:?}");
        }
        let n = folders.len();
        folders.sort_unstable();
        folders.dedup();
        assert_eq!(folders.len(), n, "{folders:?}");
    }

    #[test]
    fn file_names_follow_each_operating_system() {
        assert_eq!(LINUX64.cdylib_file_name("fmu_plant"), "libfmu_plant.so");
        assert_eq!(WIN64.cdylib_file_name("fmu_plant"), "fmu_plant.dll");
        assert_eq!(DARWIN64.cdylib_file_name("fmu_plant"), "libfmu_plant.dylib");
    }

    #[test]
    fn the_linux_slices_ask_for_the_glibc_2_17_floor() {
        assert_eq!(LINUX64.slices[0].cargo_target, "x86_64-unknown-linux-gnu.2.17");
        assert_eq!(AARCH64_LINUX.slices[0].cargo_target, "aarch64-unknown-linux-gnu.2.17");
        for p in [&LINUX64, &AARCH64_LINUX] {
            assert!(p.slices[0].cargo_target.starts_with(p.slices[0].rust_target));
        }
    }

    #[test]
    fn platform_lists_parse_in_order_without_duplicates_and_name_unknown_entries() {
        let names =
            |l: &str| -> Vec<&str> { parse_list(l).unwrap().iter().map(|p| p.name).collect() };
        assert_eq!(names("linux64"), ["linux64"]);
        assert_eq!(names("darwin64, linux64,darwin64"), ["darwin64", "linux64"]);
        assert_eq!(names("aarch64-linux,linux64"), ["aarch64-linux", "linux64"]);
        let err = parse_list("linux64,win32").unwrap_err();
        assert!(err.contains("\"win32\"") && err.contains("darwin64"), "{err}");
        assert!(parse_list("").is_err());
    }
}
