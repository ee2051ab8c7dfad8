//! An FMU archive loaded by the master itself: opened once, its modelDescription read
//! ([`crate::model_description`]), this platform's binary and resources unpacked
//! ([`crate::fmu_archive`]) and the binary loaded with `libloading`.
//!
//! Why the master's own loader and not the `fmi` crate's importer: the crate (0.8) unpacks
//! every entry of the archive (all platforms' binaries, without limits), builds the binary's
//! path from `modelIdentifier` unchecked, panics on FMU input (`unreachable!` for a status
//! outside the standard's range, returned or logged; `expect`s on tokens and resource paths;
//! a missing fmi function is found only when called), and its FMI 3.0 schema refuses standard
//! attributes. Here every input the FMU gives — archive, XML, symbols, statuses, log calls — is
//! checked and a refusal is an error value; the function types are those of the FMI headers
//! (`fmi2FunctionTypes.h`, `fmi3FunctionTypes.h`), each looked up once at load time.

use std::path::Path;

use crate::binary_cache::BinaryCache;
use crate::fmu_archive::{Archive, Unpacked, Version};
use crate::model_description::{self, ModelDescription};
use crate::participant::SlaveError;

/// A loaded FMU binary with its description. Field order is drop order: the library is
/// unloaded before its folder is removed.
pub struct Loaded {
    pub md: ModelDescription,
    pub library: libloading::Library,
    pub unpacked: Unpacked,
}

/// Opens `path`, reads and checks its modelDescription for FMI `version`, unpacks what a run
/// needs (the binary from `cache` if given, [`crate::binary_cache`]) and loads the binary.
pub fn load(
    path: &Path,
    version: Version,
    cache: Option<&BinaryCache>,
) -> Result<Loaded, SlaveError> {
    let fail = |message: String| SlaveError::Load { path: path.display().to_string(), message };
    let mut archive = Archive::open(path).map_err(|e| fail(e.to_string()))?;
    let xml = archive.model_description().map_err(|e| fail(e.to_string()))?;
    let md = model_description::parse(&xml).map_err(|e| fail(e.to_string()))?;
    let major = match version {
        Version::Fmi2 => "2.",
        Version::Fmi3 => "3.",
    };
    if !md.fmi_version.starts_with(major) {
        return Err(fail(format!(
            "modelDescription.xml says fmiVersion {:?}, expected {major}x",
            md.fmi_version
        )));
    }
    let unpacked =
        archive.unpack(version, &md.model_identifier, cache).map_err(|e| fail(e.to_string()))?;
    // SAFETY: loading a library runs its initialisers: this is the FMU's binary, unpacked by
    // this master as a regular file inside its own folder (checked by `unpack`) or taken from
    // the user's binary cache after its content was checked, which the user asked to run.
    let library = unsafe { libloading::Library::new(&unpacked.binary) }
        .map_err(|e| fail(format!("cannot load its binary: {e}")))?;
    Ok(Loaded { md, library, unpacked })
}

/// The function `name` of `library`, of type `T`, or a message naming the missing symbol.
///
/// # Safety
/// `T` must be the function pointer type the FMI header declares for `name`.
pub unsafe fn symbol<T: Copy>(library: &libloading::Library, name: &str) -> Result<T, String> {
    let mut c = name.as_bytes().to_vec();
    c.push(0);
    // SAFETY: by the caller, `T` is the symbol's type; the pointer is used only while
    // `library` is loaded (the participants keep the library alive).
    unsafe { library.get::<T>(&c) }
        .map(|s| *s)
        .map_err(|_| format!("its binary lacks the function {name}"))
}

/// The FMI 2.0 resource location: a `file:` URI of the folder (FMI 2.0 §2.1.5), with every
/// byte outside the unreserved set percent-encoded, so any path (non-UTF-8 included) fits.
pub fn file_uri(path: &Path) -> String {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let bytes = absolute.as_os_str().as_encoded_bytes();
    let mut uri = String::from("file://");
    if !bytes.starts_with(b"/") {
        uri.push('/');
    }
    for &b in bytes {
        let c = b as char;
        if c.is_ascii_alphanumeric() || "-._~/".contains(c) {
            uri.push(c);
        } else if cfg!(windows) && c == '\\' {
            uri.push('/');
        } else {
            uri.push_str(&format!("%{b:02X}"));
        }
    }
    uri
}

/// The FMI 3.0 resource path: the absolute folder path with a trailing separator (FMI 3.0
/// §2.3.1), as the bytes the platform uses.
pub fn resource_path(path: &Path) -> std::ffi::CString {
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let mut bytes = absolute.into_os_string().into_encoded_bytes();
    bytes.push(std::path::MAIN_SEPARATOR as u8);
    // A path holds no NUL on any platform this builds for; an empty string otherwise.
    std::ffi::CString::new(bytes).unwrap_or_default()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn resource_locations_take_any_path_without_panicking() {
        use std::os::unix::ffi::OsStrExt;
        // A folder name that is not UTF-8, with a space and a percent sign.
        let odd = Path::new(std::ffi::OsStr::from_bytes(b"/tmp/a b%\xff/resources"));
        assert_eq!(file_uri(odd), "file:///tmp/a%20b%25%FF/resources");
        assert_eq!(resource_path(odd).as_bytes(), b"/tmp/a b%\xff/resources/");
    }
}
