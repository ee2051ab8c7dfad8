//! Opening an `.fmu` archive and unpacking exactly what a run needs, with limits.
//!
//! An FMU is a zip archive (FMI 2.0 §2.3, FMI 3.0 §2.5). The master reads its
//! `modelDescription.xml` into memory and writes to disk only the one binary of this
//! platform, `binaries/<platform>/<modelIdentifier>.<ext>` (FMI 2.0 §2.3: `linux64`, `win64`,
//! `darwin64`; FMI 3.0 §2.5.1.4: `x86_64-linux`, …), and `resources/` (whose location the
//! FMU is given); the other platforms' binaries, sources and documentation stay in the
//! archive. Each entry is streamed from the archive to its file, never held in memory.
//!
//! Refused, before anything is written or loaded ([`ArchiveError`]):
//! - an archive with an entry name that could point outside the unpack folder (absolute,
//!   with a drive letter, a `..` component, a backslash or a NUL: "zip slip");
//! - a needed entry that is a symbolic link (the binary and resources are written by the
//!   master as regular files, so nothing outside the folder can be reached through them);
//! - a `modelDescription.xml` larger than [`MAX_DESCRIPTION_BYTES`], a needed entry larger
//!   than [`MAX_ENTRY_BYTES`], or needed entries larger than [`MAX_TOTAL_BYTES`] together;
//!   the limits are checked against what is actually decompressed, not only the sizes the
//!   archive declares;
//! - an archive without the binary of this platform.
//!
//! The unpack folder ([`UnpackDir`]) is `$TMPDIR/cft-cosim-<pid>-<n>`, created new (never
//! reused) and marked with a file naming its owner's pid; it is removed when the loaded FMU
//! is dropped. A master killed before that (SIGKILL) leaves it behind: every later master
//! removes such folders whose name, marker and owner say they are this program's and whose
//! owner process is gone — nothing else.

use std::fs::File;
use std::io::{Read, Write};
use std::path::{Component, Path, PathBuf};

use crate::binary_cache::{BinaryCache, EntryError, Found};

/// Largest `modelDescription.xml` read (bytes).
pub const MAX_DESCRIPTION_BYTES: u64 = 16 << 20;
/// Largest single entry unpacked (the binary, or one resource file), in bytes.
pub const MAX_ENTRY_BYTES: u64 = 256 << 20;
/// Largest total of the entries unpacked from one archive, in bytes.
pub const MAX_TOTAL_BYTES: u64 = 512 << 20;

/// The FMI version of an archive, which decides its binaries' folder names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Version {
    Fmi2,
    Fmi3,
}

/// This platform's binary folder and file extension under FMI `version`, if the standard
/// names one ([`platform_of`] for this program's operating system and architecture).
pub fn platform(version: Version) -> Option<(&'static str, &'static str)> {
    platform_of(version, std::env::consts::OS, std::env::consts::ARCH)
}

/// The binary folder and file extension of the platform `os`, `arch` (the names of
/// `std::env::consts`) under FMI `version`, if there is one.
///
/// FMI 2.0 names no folder for aarch64 Linux; like the other importers there (fmpy, fmusim,
/// the `fmi` crate) the master reads `linux64`, so on an aarch64 host it needs FMI 2.0
/// archives whose `linux64` holds aarch64 binaries (fmu-pack writes them to
/// `<fmus>/aarch64-linux/`). FMI 3.0 has a tuple for it: `aarch64-linux`.
pub fn platform_of(version: Version, os: &str, arch: &str) -> Option<(&'static str, &'static str)> {
    let ext = match os {
        "windows" => "dll",
        "macos" => "dylib",
        _ => "so",
    };
    let folder = match version {
        Version::Fmi2 => match (os, arch) {
            ("linux", "x86_64" | "aarch64") => "linux64",
            ("linux", "x86") => "linux32",
            ("windows", "x86_64") => "win64",
            ("windows", "x86") => "win32",
            ("macos", "x86_64" | "aarch64") => "darwin64",
            _ => return None,
        },
        Version::Fmi3 => match (os, arch) {
            ("linux", "x86_64") => "x86_64-linux",
            ("linux", "aarch64") => "aarch64-linux",
            ("windows", "x86_64") => "x86_64-windows",
            ("macos", "x86_64") => "x86_64-darwin",
            ("macos", "aarch64") => "aarch64-darwin",
            _ => return None,
        },
    };
    Some((folder, ext))
}

/// Why an archive cannot be opened or unpacked.
#[derive(Debug, thiserror::Error)]
pub enum ArchiveError {
    #[error("{what}: {source}")]
    Io { what: String, source: std::io::Error },
    #[error("not a readable zip archive: {0}")]
    Zip(String),
    #[error("{0} is not a regular file")]
    NotAFile(String),
    #[error(
        "entry {0:?} has a name that could point outside the unpacked FMU (absolute, a drive, \
         `..`, a backslash or a NUL): refused"
    )]
    UnsafeName(String),
    #[error(
        "entry {0:?} is a symbolic link: refused (the FMU's binary and resources must be files)"
    )]
    Symlink(String),
    #[error("entry {entry:?} is larger than the limit of {limit} bytes")]
    TooLarge { entry: String, limit: u64 },
    #[error("the entries to unpack are larger than the limit of {limit} bytes together")]
    TotalTooLarge { limit: u64 },
    #[error("no {0} in the archive")]
    Missing(String),
    #[error("this platform ({os}, {arch}) has no FMI binary folder name")]
    NoPlatform { os: &'static str, arch: &'static str },
    #[error("the unpacked binary {0} is not a regular file inside the unpack folder: refused")]
    Outside(String),
}

fn io(what: impl Into<String>) -> impl FnOnce(std::io::Error) -> ArchiveError {
    let what = what.into();
    move |source| ArchiveError::Io { what, source }
}

fn zip_error(e: zip::result::ZipError) -> ArchiveError {
    ArchiveError::Zip(e.to_string())
}

/// Whether an entry name stays inside the folder it is unpacked into.
pub fn is_safe_name(name: &str) -> bool {
    !name.is_empty()
        && !name.contains('\\')
        && !name.contains('\0')
        && !name.starts_with('/')
        && !name.contains(':')
        && Path::new(name)
            .components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
}

/// An opened `.fmu` archive whose entry names are all safe.
pub struct Archive {
    path: PathBuf,
    zip: zip::ZipArchive<File>,
}

impl Archive {
    /// Opens `path` (a regular file) and checks every entry name ([`is_safe_name`]).
    pub fn open(path: &Path) -> Result<Archive, ArchiveError> {
        let shown = path.display().to_string();
        let meta = std::fs::metadata(path).map_err(io(format!("cannot open {shown}")))?;
        if !meta.is_file() {
            return Err(ArchiveError::NotAFile(shown));
        }
        let file = File::open(path).map_err(io(format!("cannot open {shown}")))?;
        let zip = zip::ZipArchive::new(file).map_err(zip_error)?;
        for raw in zip.file_names_raw() {
            let name = String::from_utf8_lossy(raw);
            if !is_safe_name(&name) {
                return Err(ArchiveError::UnsafeName(name.into_owned()));
            }
        }
        Ok(Archive { path: path.to_path_buf(), zip })
    }

    /// The archive's path.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// `modelDescription.xml`, read into memory (at most [`MAX_DESCRIPTION_BYTES`]).
    pub fn model_description(&mut self) -> Result<Vec<u8>, ArchiveError> {
        let name = "modelDescription.xml";
        let mut entry = match self.zip.by_name(name) {
            Ok(e) => e,
            Err(zip::result::ZipError::FileNotFound) => {
                return Err(ArchiveError::Missing(name.into()));
            }
            Err(e) => return Err(zip_error(e)),
        };
        if entry.is_symlink() {
            return Err(ArchiveError::Symlink(name.into()));
        }
        let limit = MAX_DESCRIPTION_BYTES;
        if entry.size() > limit {
            return Err(ArchiveError::TooLarge { entry: name.into(), limit });
        }
        let mut bytes = Vec::with_capacity(entry.size() as usize);
        (&mut entry)
            .take(limit + 1)
            .read_to_end(&mut bytes)
            .map_err(io(format!("cannot read {name}")))?;
        if bytes.len() as u64 > limit {
            return Err(ArchiveError::TooLarge { entry: name.into(), limit });
        }
        Ok(bytes)
    }

    /// Unpacks this platform's binary of `model_identifier` (a C identifier, checked by the
    /// modelDescription reader) and `resources/` into a new [`UnpackDir`]; with a `cache`,
    /// the binary is taken from it, or inflated into it, instead ([`BinaryCache::binary`]).
    pub fn unpack(
        &mut self,
        version: Version,
        model_identifier: &str,
        cache: Option<&BinaryCache>,
    ) -> Result<Unpacked, ArchiveError> {
        let (folder, ext) = platform(version).ok_or(ArchiveError::NoPlatform {
            os: std::env::consts::OS,
            arch: std::env::consts::ARCH,
        })?;
        let binary_name = format!("binaries/{folder}/{model_identifier}.{ext}");
        if !crate::model_description::is_c_identifier(model_identifier)
            || !is_safe_name(&binary_name)
        {
            return Err(ArchiveError::UnsafeName(binary_name));
        }
        let Some(binary_index) = self.zip.index_for_name(&binary_name) else {
            return Err(ArchiveError::Missing(binary_name));
        };
        let resources: Vec<usize> = (0..self.zip.len())
            .filter(|&i| {
                self.zip
                    .name_for_index(i)
                    .and_then(Result::ok)
                    .is_some_and(|n| n.starts_with("resources/"))
            })
            .collect();
        let dir = UnpackDir::create()?;
        let root = dir.path().to_path_buf();
        std::fs::create_dir(root.join("resources")).map_err(io("cannot create resources/"))?;
        let mut total = 0u64;
        let (from_cache, cached) = match cache {
            Some(cache) => match self.cached(binary_index, &binary_name, ext, cache)? {
                Ok(Some((path, found))) => (Some(path), Cached::from(found)),
                Ok(None) => (None, Cached::Off),
                Err(e) => (None, Cached::Failed(e.to_string())),
            },
            None => (None, Cached::Off),
        };
        let binary = match from_cache {
            Some(path) => {
                total += self.zip.by_index_raw(binary_index).map_err(zip_error)?.size();
                path
            }
            None => self.extract(binary_index, &root, &mut total)?,
        };
        for i in resources {
            self.extract(i, &root, &mut total)?;
        }
        if cached.from_cache() {
            // Checked by the cache: a private regular file whose content is what the entry
            // inflates to.
            return Ok(Unpacked { resources: root.join("resources"), binary, dir, cached });
        }
        // The binary was written by `extract` as a new regular file: check it once more where
        // it is loaded from, without following links.
        let shown = binary.display().to_string();
        let meta =
            std::fs::symlink_metadata(&binary).map_err(io(format!("cannot inspect {shown}")))?;
        let canonical = binary.canonicalize().map_err(io(format!("cannot resolve {shown}")))?;
        let canonical_root = root.canonicalize().map_err(io("cannot resolve the unpack folder"))?;
        if !meta.file_type().is_file() || !canonical.starts_with(&canonical_root) {
            return Err(ArchiveError::Outside(shown));
        }
        Ok(Unpacked { resources: root.join("resources"), binary, dir, cached })
    }

    /// The binary entry `index` (`name`) from `cache`, after the checks [`Archive::extract`]
    /// makes of the entry itself (the outer error: refused); the inner error or `None` (it
    /// inflates beyond the limit) leaves it to be unpacked as without a cache.
    #[allow(clippy::type_complexity)]
    fn cached(
        &mut self,
        index: usize,
        name: &str,
        ext: &str,
        cache: &BinaryCache,
    ) -> Result<Result<Option<(PathBuf, Found)>, EntryError>, ArchiveError> {
        {
            let entry = self.zip.by_index_raw(index).map_err(zip_error)?;
            if entry.is_symlink() {
                return Err(ArchiveError::Symlink(name.into()));
            }
            if entry.is_dir() {
                return Err(ArchiveError::NotAFile(name.into()));
            }
            if entry.size() > MAX_ENTRY_BYTES {
                return Err(ArchiveError::TooLarge { entry: name.into(), limit: MAX_ENTRY_BYTES });
            }
        }
        Ok(cache.binary(&mut self.zip, index, ext, MAX_ENTRY_BYTES))
    }

    /// Streams entry `index` to its file under `root` (its name was checked safe at open);
    /// a directory entry is created. Returns the path.
    fn extract(
        &mut self,
        index: usize,
        root: &Path,
        total: &mut u64,
    ) -> Result<PathBuf, ArchiveError> {
        let mut entry = self.zip.by_index(index).map_err(zip_error)?;
        let name = String::from_utf8_lossy(entry.name_raw()).into_owned();
        if !is_safe_name(&name) {
            return Err(ArchiveError::UnsafeName(name));
        }
        if entry.is_symlink() {
            return Err(ArchiveError::Symlink(name));
        }
        let target = root.join(&name);
        if entry.is_dir() {
            std::fs::create_dir_all(&target).map_err(io(format!("cannot create {name}")))?;
            return Ok(target);
        }
        let declared = entry.size();
        if declared > MAX_ENTRY_BYTES {
            return Err(ArchiveError::TooLarge { entry: name, limit: MAX_ENTRY_BYTES });
        }
        if *total + declared > MAX_TOTAL_BYTES {
            return Err(ArchiveError::TotalTooLarge { limit: MAX_TOTAL_BYTES });
        }
        if let Some(parent) = target.parent() {
            std::fs::create_dir_all(parent)
                .map_err(io(format!("cannot create the folder of {name}")))?;
        }
        let mut out = File::create_new(&target).map_err(io(format!("cannot create {name}")))?;
        let limit = MAX_ENTRY_BYTES.min(MAX_TOTAL_BYTES - *total);
        let written = std::io::copy(&mut (&mut entry).take(limit + 1), &mut out)
            .map_err(io(format!("cannot unpack {name}")))?;
        if written > limit {
            return Err(if written > MAX_ENTRY_BYTES {
                ArchiveError::TooLarge { entry: name, limit: MAX_ENTRY_BYTES }
            } else {
                ArchiveError::TotalTooLarge { limit: MAX_TOTAL_BYTES }
            });
        }
        out.flush().map_err(io(format!("cannot write {name}")))?;
        *total += written;
        Ok(target)
    }
}

/// What [`Archive::unpack`] wrote.
pub struct Unpacked {
    /// The binary: a regular file inside [`Unpacked::dir`], or in the binary cache.
    pub binary: PathBuf,
    /// The `resources/` folder (empty when the archive has none).
    pub resources: PathBuf,
    /// The unpack folder, removed when dropped.
    pub dir: UnpackDir,
    /// Whether the binary came from the binary cache.
    pub cached: Cached,
}

/// Where the loaded binary came from.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Cached {
    /// Unpacked into the unpack folder (no cache, or an entry beyond the unpack limits).
    Off,
    /// From the binary cache, its content checked.
    Hit,
    /// Inflated into the binary cache now.
    Stored,
    /// Unpacked into the unpack folder because the cache failed (why).
    Failed(String),
}

impl Cached {
    /// Whether the binary is the cache's.
    pub fn from_cache(&self) -> bool {
        matches!(self, Cached::Hit | Cached::Stored)
    }
}

impl From<Found> for Cached {
    fn from(found: Found) -> Cached {
        match found {
            Found::Cached => Cached::Hit,
            Found::Stored => Cached::Stored,
        }
    }
}

/// The prefix of unpack folder names.
const PREFIX: &str = "cft-cosim-";
/// The marker file inside an unpack folder: its content is the owner's pid.
const MARKER: &str = ".cft-cosim-unpack";

/// A folder this master created for one unpacked FMU; removed (with its content) on drop.
#[derive(Debug)]
pub struct UnpackDir {
    path: PathBuf,
}

impl UnpackDir {
    /// A new folder `$TMPDIR/cft-cosim-<pid>-<n>` (the first `n` not taken), with its marker,
    /// after removing stale ones ([`remove_stale`]).
    pub fn create() -> Result<UnpackDir, ArchiveError> {
        let base = std::env::temp_dir();
        remove_stale(&base);
        let pid = std::process::id();
        for n in 0..u32::MAX {
            let path = base.join(format!("{PREFIX}{pid}-{n}"));
            match std::fs::create_dir(&path) {
                Ok(()) => {
                    let dir = UnpackDir { path };
                    std::fs::write(dir.path.join(MARKER), pid.to_string())
                        .map_err(io("cannot mark the unpack folder"))?;
                    return Ok(dir);
                }
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(e) => {
                    return Err(ArchiveError::Io {
                        what: format!("cannot create an unpack folder in {}", base.display()),
                        source: e,
                    });
                }
            }
        }
        Err(ArchiveError::Io {
            what: format!("cannot create an unpack folder in {}", base.display()),
            source: std::io::Error::other("every name is taken"),
        })
    }

    pub fn path(&self) -> &Path {
        &self.path
    }
}

impl Drop for UnpackDir {
    fn drop(&mut self) {
        let _ = std::fs::remove_dir_all(&self.path);
    }
}

/// The owner pid of `name` if it is an unpack folder name (`cft-cosim-<pid>-<n>`).
fn owner_of(name: &str) -> Option<u32> {
    let rest = name.strip_prefix(PREFIX)?;
    let (pid, n) = rest.split_once('-')?;
    let digits = |s: &str| !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit());
    (digits(pid) && digits(n)).then(|| pid.parse().ok()).flatten()
}

#[cfg(unix)]
fn alive(pid: u32) -> bool {
    unsafe extern "C" {
        fn kill(pid: i32, sig: i32) -> i32;
    }
    let Ok(pid) = i32::try_from(pid) else { return true };
    // SAFETY: kill with signal 0 sends nothing; it only checks that the process exists.
    let r = unsafe { kill(pid, 0) };
    // ESRCH (no such process) is 3 on every Unix this builds for; EPERM means it exists.
    r == 0 || std::io::Error::last_os_error().raw_os_error() != Some(3)
}

#[cfg(not(unix))]
fn alive(_pid: u32) -> bool {
    true // no portable check: never remove
}

/// Removes the unpack folders in `base` left by masters that are gone: a directory (not a
/// link) named `cft-cosim-<pid>-<n>`, owned by this user, holding the marker with that pid,
/// whose process no longer exists. Anything else is left alone; errors are ignored.
pub fn remove_stale(base: &Path) {
    let Ok(entries) = std::fs::read_dir(base) else { return };
    let me = std::process::id();
    for entry in entries.flatten() {
        let name = entry.file_name();
        let Some(pid) = name.to_str().and_then(owner_of) else { continue };
        if pid == me {
            continue;
        }
        let path = entry.path();
        let Ok(meta) = std::fs::symlink_metadata(&path) else { continue };
        if !meta.file_type().is_dir() || !owned_by_me(&meta) {
            continue;
        }
        let marker = std::fs::read_to_string(path.join(MARKER)).unwrap_or_default();
        if marker != pid.to_string() || alive(pid) {
            continue;
        }
        let _ = std::fs::remove_dir_all(&path);
    }
}

#[cfg(unix)]
fn owned_by_me(meta: &std::fs::Metadata) -> bool {
    use std::os::unix::fs::MetadataExt;
    unsafe extern "C" {
        fn geteuid() -> u32;
    }
    // SAFETY: geteuid has no preconditions and cannot fail.
    meta.uid() == unsafe { geteuid() }
}

#[cfg(not(unix))]
fn owned_by_me(_meta: &std::fs::Metadata) -> bool {
    false
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn each_host_reads_its_standard_folder_and_aarch64_linux_reads_linux64_under_fmi2() {
        let rows = [
            ("linux", "x86_64", ("linux64", "so"), ("x86_64-linux", "so")),
            ("linux", "aarch64", ("linux64", "so"), ("aarch64-linux", "so")),
            ("windows", "x86_64", ("win64", "dll"), ("x86_64-windows", "dll")),
            ("macos", "x86_64", ("darwin64", "dylib"), ("x86_64-darwin", "dylib")),
            ("macos", "aarch64", ("darwin64", "dylib"), ("aarch64-darwin", "dylib")),
        ];
        for (os, arch, two, three) in rows {
            assert_eq!(platform_of(Version::Fmi2, os, arch), Some(two), "{os} {arch}");
            assert_eq!(platform_of(Version::Fmi3, os, arch), Some(three), "{os} {arch}");
        }
        assert_eq!(platform_of(Version::Fmi3, "linux", "riscv64"), None);
        assert_eq!(
            platform(Version::Fmi3),
            platform_of(Version::Fmi3, std::env::consts::OS, std::env::consts::ARCH)
        );
    }

    #[test]
    fn unsafe_entry_names_are_recognised() {
        for bad in ["/etc/x", "../x", "a/../../x", "a\\b", "C:/x", "a\0b", ""] {
            assert!(!is_safe_name(bad), "{bad:?}");
        }
        for good in ["modelDescription.xml", "binaries/linux64/a.so", "resources/", "./a"] {
            assert!(is_safe_name(good), "{good:?}");
        }
    }

    #[test]
    fn unpack_folder_names_are_recognised_exactly() {
        assert_eq!(owner_of("cft-cosim-123-0"), Some(123));
        for other in [
            "cft-cosim-123",
            "cft-cosim-12a-0",
            "cft-cosim--0",
            "x-cft-cosim-1-0",
            "cft-cosim-1-0-x",
        ] {
            assert_eq!(owner_of(other), None, "{other}");
        }
    }

    #[test]
    fn stale_unpack_folders_of_dead_owners_are_removed_and_nothing_else() {
        let base =
            std::env::temp_dir().join(format!("cft-cosim-stale-test-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&base);
        std::fs::create_dir_all(&base).unwrap();
        // A pid that cannot be alive (above the Linux maximum of 2^22).
        let dead = 4_194_305 + 17;
        let stale = base.join(format!("cft-cosim-{dead}-0"));
        std::fs::create_dir(&stale).unwrap();
        std::fs::write(stale.join(MARKER), dead.to_string()).unwrap();
        // Same name pattern, no marker: the user's folder.
        let unmarked = base.join(format!("cft-cosim-{dead}-1"));
        std::fs::create_dir(&unmarked).unwrap();
        // A live owner (this process's parent is alive: use our own pid's folder name).
        let live_pid = std::process::id();
        let live = base.join(format!("cft-cosim-{live_pid}-9"));
        std::fs::create_dir(&live).unwrap();
        std::fs::write(live.join(MARKER), live_pid.to_string()).unwrap();
        // A marked folder under another name.
        let other = base.join("cft-cosim-data");
        std::fs::create_dir(&other).unwrap();
        std::fs::write(other.join(MARKER), dead.to_string()).unwrap();
        remove_stale(&base);
        assert!(!stale.exists(), "the dead owner's folder is removed");
        assert!(unmarked.exists() && live.exists() && other.exists());
        std::fs::remove_dir_all(&base).unwrap();
    }
}
