//! The .fmu packager: a zip archive laid out as FMI 2.0 §2.4 (and FMI 3.0 §2.5, with the
//! platform tuples as binary folders and the FMI 3.0 modelDescription, [`write_fmu_for`])
//! prescribes.
//!
//! ```text
//! modelDescription.xml
//! binaries/<platform>/<modelIdentifier>.<extension>   (one entry per given binary, e.g.
//!                                                       linux64/….so, win64/….dll, darwin64/….dylib)
//! documentation/index.html
//! resources/<path>                                     (one entry per given resource)
//! ```
//!
//! Entries are deflated and carry a fixed timestamp, so the archive depends only on its
//! contents. The archive is written next to `out` under a temporary name and renamed into
//! place, so a failed run never leaves a truncated .fmu behind.

use crate::html::documentation_html_with_me;
use crate::interface::Interface;
use crate::model_exchange::ModelExchange;
use crate::validate::DescriptionError;
use crate::xml::model_description_xml_for;
use std::io::Write;
use std::path::{Path, PathBuf};
use zip::write::SimpleFileOptions;
use zip::{CompressionMethod, DateTime, ZipWriter};

/// Why an .fmu could not be written.
#[derive(Debug, thiserror::Error)]
pub enum PackageError {
    #[error("the interface is not a valid modelDescription: {0}")]
    Description(#[from] DescriptionError),
    #[error("{action} {path}: {source}")]
    Io { action: &'static str, path: PathBuf, source: std::io::Error },
    #[error("writing the zip archive {path}: {source}")]
    Zip { path: PathBuf, source: zip::result::ZipError },
    #[error(
        "resource path {path:?} must be relative, '/'-separated, without '.', '..' or empty components"
    )]
    BadResourcePath { path: String },
    #[error("resource path {path:?} is given twice")]
    DuplicateResource { path: String },
    #[error("no shared library given: an FMU needs at least one binary")]
    NoBinary,
    #[error("binary platform {platform:?} or extension {extension:?} is not a plain name")]
    BadBinaryName { platform: String, extension: String },
    #[error("the binary for platform {platform:?} is given twice")]
    DuplicateBinary { platform: String },
    #[error(
        "documentation page {name:?}: a name and an extension of letters, digits, '_' or '-', \
         other than index.html"
    )]
    BadDocumentationName { name: String },
}

/// Which FMI version an archive is written for: it decides the modelDescription.xml writer
/// and the documentation page; the binaries' folders are given with them ([`Binary`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum FmiVersion {
    /// FMI 2.0 (§2.4: `binaries/linux64`, `win64`, `darwin64`).
    Fmi2,
    /// FMI 3.0 (§2.5.1.4: `binaries/<arch>-<os>`, e.g. `x86_64-linux`, `aarch64-darwin`).
    Fmi3,
}

/// One shared library to ship: the file at `path` becomes
/// `binaries/<platform>/<modelIdentifier>.<extension>` (FMI 2.0 §2.4, e.g. platform `win64`,
/// extension `dll`).
#[derive(Clone, Copy, Debug)]
pub struct Binary<'a> {
    pub platform: &'a str,
    pub extension: &'a str,
    pub path: &'a Path,
}

/// The archive path of a shared library: `binaries/<platform>/<modelIdentifier>.<extension>`.
pub fn binary_entry(iface: &Interface, platform: &str, extension: &str) -> String {
    format!("binaries/{platform}/{}.{extension}", iface.model_identifier)
}

fn is_plain_name(s: &str) -> bool {
    !s.is_empty() && s.chars().all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
}

/// A page beside `documentation/index.html`: `<stem>.<extension>`, both plain names, and
/// not `index.html` itself.
fn is_page_name(name: &str) -> bool {
    name != "index.html"
        && name.split_once('.').is_some_and(|(stem, ext)| is_plain_name(stem) && is_plain_name(ext))
}

fn check_resource_path(path: &str) -> Result<(), PackageError> {
    let ok = !path.is_empty()
        && !path.contains('\\')
        && path.split('/').all(|c| !c.is_empty() && c != "." && c != "..");
    if ok { Ok(()) } else { Err(PackageError::BadResourcePath { path: path.to_string() }) }
}

/// Writes the .fmu for `iface` to `out` (its parent folder is created if needed):
/// modelDescription.xml and documentation/index.html from the table, each of `binaries` as
/// `binaries/<platform>/<modelIdentifier>.<extension>`, and each `(path, bytes)` of
/// `resources` as `resources/<path>`.
pub fn write_fmu(
    iface: &Interface,
    binaries: &[Binary<'_>],
    resources: &[(String, Vec<u8>)],
    out: &Path,
) -> Result<(), PackageError> {
    write_fmu_for(iface, FmiVersion::Fmi2, binaries, resources, out)
}

/// [`write_fmu`] for either FMI version: that version's modelDescription.xml
/// ([`model_description_xml_for`]) and documentation page; the binaries'
/// platforms are the version's folder names (`linux64` or `x86_64-linux`, …).
pub fn write_fmu_for(
    iface: &Interface,
    version: FmiVersion,
    binaries: &[Binary<'_>],
    resources: &[(String, Vec<u8>)],
    out: &Path,
) -> Result<(), PackageError> {
    write_fmu_documented(iface, None, version, binaries, resources, &[], out)
}

/// [`write_fmu_for`] with the Model Exchange declaration beside Co-Simulation if there is
/// one (see [`crate::model_exchange`]), and more pages under `documentation/` beside
/// `index.html`, each a plain file name and its text (e.g. a note saying which hosts an
/// archive is for).
pub fn write_fmu_documented(
    iface: &Interface,
    model_exchange: Option<&ModelExchange>,
    version: FmiVersion,
    binaries: &[Binary<'_>],
    resources: &[(String, Vec<u8>)],
    documentation: &[(&str, &str)],
    out: &Path,
) -> Result<(), PackageError> {
    let xml = model_description_xml_for(version, iface, model_exchange, None)?;
    if binaries.is_empty() {
        return Err(PackageError::NoBinary);
    }
    let mut platforms = std::collections::HashSet::new();
    for b in binaries {
        if !is_plain_name(b.platform) || !is_plain_name(b.extension) {
            return Err(PackageError::BadBinaryName {
                platform: b.platform.to_string(),
                extension: b.extension.to_string(),
            });
        }
        if !platforms.insert(b.platform) {
            return Err(PackageError::DuplicateBinary { platform: b.platform.to_string() });
        }
    }
    let entries: Vec<String> =
        binaries.iter().map(|b| binary_entry(iface, b.platform, b.extension)).collect();
    let html = documentation_html_with_me(iface, model_exchange, version, &entries);
    for (name, _) in documentation {
        if !is_page_name(name) {
            return Err(PackageError::BadDocumentationName { name: name.to_string() });
        }
    }
    let mut seen = std::collections::HashSet::new();
    for (path, _) in resources {
        check_resource_path(path)?;
        if !seen.insert(path.as_str()) {
            return Err(PackageError::DuplicateResource { path: path.clone() });
        }
    }
    let mut libraries = Vec::with_capacity(binaries.len());
    for (b, entry) in binaries.iter().zip(entries) {
        let bytes = std::fs::read(b.path).map_err(|source| PackageError::Io {
            action: "reading the shared library",
            path: b.path.to_path_buf(),
            source,
        })?;
        libraries.push((entry, bytes));
    }

    if let Some(dir) = out.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|source| PackageError::Io {
            action: "creating the output folder",
            path: dir.to_path_buf(),
            source,
        })?;
    }
    let mut tmp_name = out.as_os_str().to_owned();
    tmp_name.push(".partial");
    let tmp = PathBuf::from(tmp_name);

    let result =
        write_archive(&tmp, &xml, &html, documentation, &libraries, resources).and_then(|()| {
            std::fs::rename(&tmp, out).map_err(|source| PackageError::Io {
                action: "renaming the archive into place at",
                path: out.to_path_buf(),
                source,
            })
        });
    if result.is_err() {
        // Best effort: the temporary file may not even exist; the original error matters.
        let _ = std::fs::remove_file(&tmp);
    }
    result
}

fn write_archive(
    path: &Path,
    xml: &str,
    html: &str,
    documentation: &[(&str, &str)],
    libraries: &[(String, Vec<u8>)],
    resources: &[(String, Vec<u8>)],
) -> Result<(), PackageError> {
    let io_err = |source| PackageError::Io { action: "writing", path: path.to_path_buf(), source };
    let zip_err = |source| PackageError::Zip { path: path.to_path_buf(), source };

    let file = std::fs::File::create(path).map_err(io_err)?;
    let mut zip = ZipWriter::new(std::io::BufWriter::new(file));
    let data = SimpleFileOptions::default()
        .compression_method(CompressionMethod::Deflated)
        .last_modified_time(DateTime::default())
        .unix_permissions(0o644);
    let executable = data.unix_permissions(0o755);

    let mut entries: Vec<(String, &[u8], SimpleFileOptions)> =
        vec![("modelDescription.xml".to_string(), xml.as_bytes(), data)];
    for (entry, bytes) in libraries {
        entries.push((entry.clone(), bytes, executable));
    }
    entries.push(("documentation/index.html".to_string(), html.as_bytes(), data));
    for (name, text) in documentation {
        entries.push((format!("documentation/{name}"), text.as_bytes(), data));
    }
    for (p, bytes) in resources {
        entries.push((format!("resources/{p}"), bytes, data));
    }
    for (name, bytes, options) in entries {
        zip.start_file(name, options).map_err(zip_err)?;
        zip.write_all(bytes).map_err(io_err)?;
    }
    let mut inner = zip.finish().map_err(zip_err)?;
    inner.flush().map_err(io_err)?;
    Ok(())
}

#[cfg(test)]
mod page_names {
    use super::is_page_name;

    #[test]
    fn a_documentation_page_is_a_plain_file_name_other_than_index_html() {
        for good in ["aarch64-linux-hosts.txt", "notes.md", "a_b.html"] {
            assert!(is_page_name(good), "{good}");
        }
        for bad in
            ["index.html", "", "notes", ".txt", "a.", "../x.txt", "a/b.txt", "a.b.c", "é.txt"]
        {
            assert!(!is_page_name(bad), "{bad}");
        }
    }
}
