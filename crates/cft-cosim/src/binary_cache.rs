//! The binary cache: each FMU binary inflated once per user, not once per run.
//!
//! Inflating this platform's binary out of an archive is most of what loading an FMU costs
//! (two 0.7 MB binaries per run of the CFT system). The master keeps what it inflated in a
//! folder of the user's, [`BinaryCache::open`]:
//! `$XDG_CACHE_HOME/cft-cosim/binaries` (or `$HOME/.cache/cft-cosim/binaries`), and loads
//! a binary from there when an archive holds the same entry again.
//!
//! **What is trusted.** The folder `cft-cosim` and its `binaries` are created with mode 0700,
//! and used only while both are real folders (not links), owned by the effective user and
//! writable by nobody else ([`CacheError`] says why not; the master then unpacks as without
//! a cache, and says so once unless `--quiet`). Each file in it is used only if it is a
//! regular file with the same owner and permissions.
//!
//! **The names.** An archive entry is known by the SHA-256 of its compressed bytes, with its
//! compression method, declared size and CRC-32 ([`entry_key`]: what fully decides what
//! the entry inflates to). `<key>.entry` names the SHA-256 of the inflated binary, which is
//! stored as `<digest>.<ext>` (`.so`, `.dylib`, `.dll`). Neither can be forged by an archive:
//! two different entries with the same key would be a SHA-256 collision. A binary is loaded
//! only after its bytes have been hashed again and found to be `<digest>`, as long as
//! `<key>.entry` says (a file that does not match is not loaded, and replaced).
//!
//! **Writing.** A new binary (or entry file) is written to a new file `.new-<pid>-<n>` in the
//! folder and renamed to its name: another master sees the whole file or none. A master
//! killed while writing leaves its `.new-*` file behind; nothing in the folder is ever
//! deleted but such a file of its own that it could not finish (the user may delete the
//! folder at any time: it is only a cache).
//!
//! The unpack limits of [`crate::fmu_archive`] apply as without a cache: the entry's
//! declared size, and what it actually inflates to, when it is stored.

use std::fs::File;
use std::io::{Read, Write};
use std::path::{Path, PathBuf};

use sha2::{Digest, Sha256};

/// Why the cache folder is not used.
#[derive(Debug, thiserror::Error)]
pub enum CacheError {
    #[error("no cache folder: neither XDG_CACHE_HOME nor HOME is an absolute path")]
    NoHome,
    #[error("cannot create the cache folder {}: {source}", path.display())]
    Create { path: PathBuf, source: std::io::Error },
    #[error("the cache folder {} is a symbolic link or not a folder", path.display())]
    NotAFolder { path: PathBuf },
    #[error("the cache folder {} is owned by uid {owner}, not by this user (uid {me})", path.display())]
    NotOwned { path: PathBuf, owner: u32, me: u32 },
    #[error("the cache folder {} is writable by its group or others (mode {mode:o})", path.display())]
    Writable { path: PathBuf, mode: u32 },
    #[error("there is no binary cache on this platform (no owner check)")]
    Unsupported,
    #[error("switched off (CFT_COSIM_CACHE=off)")]
    Off,
}

/// Why one binary was not taken from or put into the cache (the master then unpacks it as
/// without a cache).
#[derive(Debug, thiserror::Error)]
pub enum EntryError {
    #[error("cannot {op} {}: {source}", path.display())]
    Io { op: &'static str, path: PathBuf, source: std::io::Error },
    #[error("cannot read the archive entry: {0}")]
    Zip(String),
}

/// The cache folder, checked ([`BinaryCache::open`]).
#[derive(Debug)]
pub struct BinaryCache {
    dir: PathBuf,
}

/// How a binary was found.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Found {
    /// In the cache, its content checked.
    Cached,
    /// Inflated now and stored in the cache.
    Stored,
}

/// The folder under the cache home, and its folder of binaries (both the master's).
const APP: &str = "cft-cosim";
const BINARIES: &str = "binaries";

impl BinaryCache {
    /// The user's cache: `$XDG_CACHE_HOME/cft-cosim/binaries` if `XDG_CACHE_HOME` is an
    /// absolute path, else `$HOME/.cache/cft-cosim/binaries`; none with
    /// `CFT_COSIM_CACHE=off`. Created if missing, checked ([`BinaryCache::at`]).
    pub fn open() -> Result<BinaryCache, CacheError> {
        if std::env::var_os("CFT_COSIM_CACHE").is_some_and(|v| v == "off") {
            return Err(CacheError::Off);
        }
        let absolute = |v: std::ffi::OsString| Some(PathBuf::from(v)).filter(|p| p.is_absolute());
        let home = std::env::var_os("XDG_CACHE_HOME")
            .and_then(absolute)
            .or_else(|| std::env::var_os("HOME").and_then(absolute).map(|h| h.join(".cache")));
        BinaryCache::at(&home.ok_or(CacheError::NoHome)?)
    }

    /// The cache in `home/cft-cosim/binaries`: the two folders created (mode 0700) if
    /// missing, then used only if both are folders (not links) of the effective user that
    /// nobody else may write.
    pub fn at(home: &Path) -> Result<BinaryCache, CacheError> {
        let app = home.join(APP);
        let dir = app.join(BINARIES);
        create_private(&dir)?;
        check_private(&app)?;
        check_private(&dir)?;
        Ok(BinaryCache { dir })
    }

    /// The folder of binaries.
    pub fn dir(&self) -> &Path {
        &self.dir
    }

    /// The binary that the archive entry `entry` inflates to, from the cache or inflated into
    /// it (its declared size already checked against the unpack limits by the caller; what it
    /// inflates to is held to `limit` bytes, else `Ok(None)`: the caller's unpacking reports
    /// the limit). `ext` is the binary's extension.
    pub fn binary<R: Read + std::io::Seek>(
        &self,
        zip: &mut zip::ZipArchive<R>,
        index: usize,
        ext: &str,
        limit: u64,
    ) -> Result<Option<(PathBuf, Found)>, EntryError> {
        let key = {
            let raw = zip.by_index_raw(index).map_err(|e| EntryError::Zip(e.to_string()))?;
            entry_key(raw, limit)?
        };
        let Some(key) = key else { return Ok(None) };
        let entry = self.dir.join(format!("{key}.entry"));
        if let Some(digest) = read_entry(&entry)
            && let Some(path) = self.verified(&digest, ext)
        {
            return Ok(Some((path, Found::Cached)));
        }
        // Not cached (or not as it should be): inflate it into the cache.
        let mut inflated = zip.by_index(index).map_err(|e| EntryError::Zip(e.to_string()))?;
        let (tmp, out) = self.new_file(0o700)?;
        let stored = self.store(&mut inflated, &tmp, out, &entry, ext, limit);
        if !matches!(stored, Ok(Some(_))) {
            // (Its own unfinished file: removed.)
            let _ = std::fs::remove_file(&tmp);
        }
        Ok(stored?.map(|path| (path, Found::Stored)))
    }

    /// Inflates `inflated` into `tmp` (opened as `out`), at most `limit` bytes (else `None`),
    /// renames it to its digest's name and records that in `entry`.
    fn store(
        &self,
        inflated: &mut impl Read,
        tmp: &Path,
        mut out: File,
        entry: &Path,
        ext: &str,
        limit: u64,
    ) -> Result<Option<PathBuf>, EntryError> {
        let io = |op, path: &Path| {
            let path = path.to_owned();
            move |source| EntryError::Io { op, path, source }
        };
        let mut hasher = Sha256::new();
        let mut buf = vec![0u8; 1 << 16];
        let mut written = 0u64;
        loop {
            let n = match inflated.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => n,
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
                Err(e) => return Err(io("inflate into", tmp)(e)),
            };
            written += n as u64;
            if written > limit {
                return Ok(None);
            }
            hasher.update(&buf[..n]);
            out.write_all(&buf[..n]).map_err(io("write", tmp))?;
        }
        out.flush().map_err(io("write", tmp))?;
        drop(out);
        let digest = hex(&hasher.finalize());
        let path = self.dir.join(format!("{digest}.{ext}"));
        std::fs::rename(tmp, &path).map_err(io("store", &path))?;
        let (tmp, mut out) = self.new_file(0o600)?;
        let written = out.write_all(format!("{digest}\n").as_bytes()).map_err(io("write", &tmp));
        drop(out);
        let renamed =
            written.and_then(|()| std::fs::rename(&tmp, entry).map_err(io("store", entry)));
        if renamed.is_err() {
            let _ = std::fs::remove_file(&tmp);
        }
        renamed?;
        Ok(Some(path))
    }

    /// `<digest>.<ext>` if it is a private regular file whose SHA-256 is `digest`.
    fn verified(&self, digest: &str, ext: &str) -> Option<PathBuf> {
        let path = self.dir.join(format!("{digest}.{ext}"));
        let mut file = open_private(&path)?;
        let mut hasher = Sha256::new();
        let mut buf = vec![0u8; 1 << 16];
        loop {
            match file.read(&mut buf) {
                Ok(0) => break,
                Ok(n) => hasher.update(&buf[..n]),
                Err(e) if e.kind() == std::io::ErrorKind::Interrupted => {}
                Err(_) => return None,
            }
        }
        (hex(&hasher.finalize()) == digest).then_some(path)
    }

    /// A new file `.new-<pid>-<n>` in the folder, of the user only (mode `mode`).
    fn new_file(&self, mode: u32) -> Result<(PathBuf, File), EntryError> {
        let pid = std::process::id();
        for n in 0u32.. {
            let path = self.dir.join(format!(".new-{pid}-{n}"));
            let mut options = File::options();
            options.write(true).create_new(true);
            #[cfg(unix)]
            {
                use std::os::unix::fs::OpenOptionsExt;
                options.mode(mode);
            }
            #[cfg(not(unix))]
            let _ = mode;
            match options.open(&path) {
                Ok(f) => return Ok((path, f)),
                Err(e) if e.kind() == std::io::ErrorKind::AlreadyExists => continue,
                Err(source) => return Err(EntryError::Io { op: "create", path, source }),
            }
        }
        unreachable!("u32 names exhausted")
    }
}

/// The key of an archive entry: the SHA-256 (hex) of a format tag, its compression method,
/// declared size and CRC-32 and its compressed bytes; `None` if these are more than `limit`
/// bytes.
pub fn entry_key(mut raw: impl Read + RawEntry, limit: u64) -> Result<Option<String>, EntryError> {
    let mut hasher = Sha256::new();
    hasher.update(b"cft-cosim binary cache 1\n");
    hasher.update(raw.method().to_le_bytes());
    hasher.update(raw.declared_size().to_le_bytes());
    hasher.update(raw.crc().to_le_bytes());
    let mut buf = vec![0u8; 1 << 16];
    let mut read = 0u64;
    loop {
        let n = match raw.read(&mut buf) {
            Ok(0) => break,
            Ok(n) => n,
            Err(e) if e.kind() == std::io::ErrorKind::Interrupted => continue,
            Err(e) => return Err(EntryError::Zip(e.to_string())),
        };
        read += n as u64;
        if read > limit {
            return Ok(None);
        }
        hasher.update(&buf[..n]);
    }
    Ok(Some(hex(&hasher.finalize())))
}

/// What [`entry_key`] needs of an entry besides its compressed bytes.
pub trait RawEntry {
    fn method(&self) -> u16;
    fn declared_size(&self) -> u64;
    fn crc(&self) -> u32;
}

impl<R: Read> RawEntry for zip::read::ZipFile<'_, R> {
    fn method(&self) -> u16 {
        #[allow(deprecated)]
        self.compression().to_u16()
    }
    fn declared_size(&self) -> u64 {
        self.size()
    }
    fn crc(&self) -> u32 {
        self.crc32()
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The digest `<key>.entry` names: 64 lowercase hex digits and a newline, in a private
/// regular file.
fn read_entry(path: &Path) -> Option<String> {
    let mut text = String::new();
    open_private(path)?.take(66).read_to_string(&mut text).ok()?;
    let digest = text.strip_suffix('\n')?;
    (digest.len() == 64 && digest.bytes().all(|b| matches!(b, b'0'..=b'9' | b'a'..=b'f')))
        .then(|| digest.to_string())
}

#[cfg(unix)]
fn euid() -> u32 {
    // SAFETY: geteuid has no preconditions and cannot fail.
    unsafe { libc::geteuid() }
}

/// `path` opened for reading if it is a regular file (not a link) of the effective user
/// that nobody else may write.
#[cfg(unix)]
fn open_private(path: &Path) -> Option<File> {
    use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
    let file = File::options().read(true).custom_flags(libc::O_NOFOLLOW).open(path).ok()?;
    let meta = file.metadata().ok()?;
    (meta.is_file() && meta.uid() == euid() && meta.mode() & 0o022 == 0).then_some(file)
}

#[cfg(not(unix))]
fn open_private(_path: &Path) -> Option<File> {
    None
}

/// Creates `dir` and its missing parents with mode 0700.
#[cfg(unix)]
fn create_private(dir: &Path) -> Result<(), CacheError> {
    use std::os::unix::fs::DirBuilderExt;
    std::fs::DirBuilder::new()
        .recursive(true)
        .mode(0o700)
        .create(dir)
        .map_err(|source| CacheError::Create { path: dir.to_owned(), source })
}

#[cfg(not(unix))]
fn create_private(_dir: &Path) -> Result<(), CacheError> {
    Err(CacheError::Unsupported)
}

/// Whether `dir` is a folder (not a link) of the effective user that nobody else may write.
#[cfg(unix)]
fn check_private(dir: &Path) -> Result<(), CacheError> {
    use std::os::unix::fs::MetadataExt;
    let not_a_folder = || CacheError::NotAFolder { path: dir.to_owned() };
    let meta = std::fs::symlink_metadata(dir).map_err(|_| not_a_folder())?;
    if !meta.file_type().is_dir() {
        return Err(not_a_folder());
    }
    let me = euid();
    if meta.uid() != me {
        return Err(CacheError::NotOwned { path: dir.to_owned(), owner: meta.uid(), me });
    }
    let mode = meta.mode() & 0o7777;
    if mode & 0o022 != 0 {
        return Err(CacheError::Writable { path: dir.to_owned(), mode });
    }
    Ok(())
}

#[cfg(not(unix))]
fn check_private(_dir: &Path) -> Result<(), CacheError> {
    Err(CacheError::Unsupported)
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    fn home(name: &str) -> PathBuf {
        let h = std::env::temp_dir().join(format!("cft-cosim-cache-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&h);
        std::fs::create_dir_all(&h).unwrap();
        h
    }

    /// A zip archive in memory with one deflated entry `name` of `content`.
    fn archive(name: &str, content: &[u8]) -> zip::ZipArchive<std::io::Cursor<Vec<u8>>> {
        let mut w = zip::ZipWriter::new(std::io::Cursor::new(vec![]));
        let options = zip::write::SimpleFileOptions::default()
            .compression_method(zip::CompressionMethod::Deflated);
        w.start_file(name, options).unwrap();
        w.write_all(content).unwrap();
        zip::ZipArchive::new(w.finish().unwrap()).unwrap()
    }

    #[test]
    fn the_cache_folders_are_created_private_to_the_user() {
        let h = home("private");
        let cache = BinaryCache::at(&h).unwrap();
        for dir in [h.join(APP), cache.dir().to_owned()] {
            let mode = std::fs::metadata(&dir).unwrap().permissions().mode() & 0o777;
            assert_eq!(mode, 0o700, "{}", dir.display());
        }
        std::fs::remove_dir_all(&h).unwrap();
    }

    #[test]
    fn the_cache_refuses_a_folder_writable_by_others() {
        let h = home("writable");
        let cache = BinaryCache::at(&h).unwrap();
        for (dir, mode) in [(cache.dir().to_owned(), 0o777), (h.join(APP), 0o720)] {
            std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(mode)).unwrap();
            let refused = BinaryCache::at(&h).unwrap_err();
            assert!(matches!(refused, CacheError::Writable { .. }), "{refused}");
            std::fs::set_permissions(&dir, std::fs::Permissions::from_mode(0o700)).unwrap();
        }
        assert!(BinaryCache::at(&h).is_ok());
        std::fs::remove_dir_all(&h).unwrap();
    }

    #[test]
    fn the_cache_refuses_a_folder_that_is_a_link() {
        let h = home("link");
        let elsewhere = h.join("elsewhere");
        std::fs::create_dir_all(&elsewhere).unwrap();
        std::fs::set_permissions(&elsewhere, std::fs::Permissions::from_mode(0o700)).unwrap();
        std::fs::create_dir(h.join(APP)).unwrap();
        std::os::unix::fs::symlink(&elsewhere, h.join(APP).join(BINARIES)).unwrap();
        let refused = BinaryCache::at(&h).unwrap_err();
        assert!(matches!(refused, CacheError::NotAFolder { .. }), "{refused}");
        std::fs::remove_dir_all(&h).unwrap();
    }

    #[test]
    fn the_cache_refuses_a_folder_of_another_owner() {
        // Only root can make a folder of another user.
        if euid() != 0 {
            return;
        }
        let h = home("owner");
        let cache = BinaryCache::at(&h).unwrap();
        std::os::unix::fs::chown(cache.dir(), Some(65534), None).unwrap();
        let refused = BinaryCache::at(&h).unwrap_err();
        assert!(matches!(refused, CacheError::NotOwned { owner: 65534, .. }), "{refused}");
        std::fs::remove_dir_all(&h).unwrap();
    }

    #[test]
    fn a_binary_is_stored_once_and_then_found_with_the_same_content() {
        let h = home("store");
        let cache = BinaryCache::at(&h).unwrap();
        let content: Vec<u8> = (0..100_000u32).map(|i| (i * 7 % 251) as u8).collect();
        let mut zip = archive("binaries/linux64/a.so", &content);
        let (path, found) = cache.binary(&mut zip, 0, "so", 1 << 20).unwrap().unwrap();
        assert_eq!(found, Found::Stored);
        assert_eq!(std::fs::read(&path).unwrap(), content);
        let (again, found) = cache.binary(&mut zip, 0, "so", 1 << 20).unwrap().unwrap();
        assert_eq!((again, found), (path.clone(), Found::Cached));
        let mode = std::fs::metadata(&path).unwrap().permissions().mode() & 0o777;
        assert_eq!(mode, 0o700);
        std::fs::remove_dir_all(&h).unwrap();
    }

    #[test]
    fn a_cache_entry_whose_content_does_not_match_is_not_loaded_but_replaced() {
        let h = home("mismatch");
        let cache = BinaryCache::at(&h).unwrap();
        let content = b"the real binary".repeat(1000);
        let mut zip = archive("binaries/linux64/a.so", &content);
        let (path, _) = cache.binary(&mut zip, 0, "so", 1 << 20).unwrap().unwrap();
        // Another binary planted under the digest of the real one.
        std::fs::write(&path, b"a planted binary").unwrap();
        let (again, found) = cache.binary(&mut zip, 0, "so", 1 << 20).unwrap().unwrap();
        assert_eq!((&again, found), (&path, Found::Stored), "re-inflated, not trusted");
        assert_eq!(std::fs::read(&again).unwrap(), content);
        // A binary that others may write is not trusted either.
        std::fs::set_permissions(&path, std::fs::Permissions::from_mode(0o722)).unwrap();
        let (_, found) = cache.binary(&mut zip, 0, "so", 1 << 20).unwrap().unwrap();
        assert_eq!(found, Found::Stored);
        std::fs::remove_dir_all(&h).unwrap();
    }

    #[test]
    fn entries_with_the_same_crc_and_size_but_other_bytes_have_other_keys() {
        // "plumless" and "buckeroo" have the same CRC-32 (0x4ddb0c25) and length.
        let key = |content: &[u8]| {
            let mut zip = archive("a.so", content);
            let raw = zip.by_index_raw(0).unwrap();
            (raw.crc32(), raw.size(), entry_key(raw, 1 << 20).unwrap().unwrap())
        };
        let (crc_a, size_a, a) = key(b"plumless");
        let (crc_b, size_b, b) = key(b"buckeroo");
        assert_eq!((crc_a, size_a), (crc_b, size_b));
        assert_ne!(a, b);
    }

    #[test]
    fn an_entry_inflating_beyond_the_limit_is_not_stored() {
        let h = home("limit");
        let cache = BinaryCache::at(&h).unwrap();
        let mut zip = archive("a.so", &vec![0u8; 1 << 20]);
        // Compressed, the entry is small; inflated, above the limit.
        assert!(cache.binary(&mut zip, 0, "so", 4096).unwrap().is_none());
        let stored: Vec<_> = std::fs::read_dir(cache.dir())
            .unwrap()
            .flatten()
            .filter(|e| e.file_name().to_string_lossy().ends_with(".so"))
            .collect();
        assert!(stored.is_empty());
        std::fs::remove_dir_all(&h).unwrap();
    }
}
