//! Where the FMU's resources folder is: FMI 2.0 passes a URI, FMI 3.0 a plain path.
//!
//! * [`parse_resource_location`] decodes fmi2Instantiate's `fmuResourceLocation` (FMI 2.0
//!   §2.1.6: "an URI according to the IETF RFC3986 syntax to indicate the location to the
//!   resources directory").
//! * [`parse_resource_path`] checks fmi3Instantiate*'s `resourcePath` (FMI 3.0 §2.3.1: "the
//!   absolute file path (with a trailing file separator) of the resources directory").
//!
//! Accepted forms, as masters write them in practice:
//!
//! | location                          | path                   |
//! |-----------------------------------|------------------------|
//! | `file:/tmp/fmu/resources`         | `/tmp/fmu/resources`   |
//! | `file:///tmp/fmu/resources`       | `/tmp/fmu/resources`   |
//! | `file://localhost/tmp/resources`  | `/tmp/resources`       |
//! | `file:////server/share/resources` | `//server/share/resources` (UNC) |
//! | `file://server/share/resources`   | `//server/share/resources` (UNC) |
//! | `/tmp/fmu/resources` (no scheme)  | `/tmp/fmu/resources`   |
//! | `file:///tmp/%C3%A9t%C3%A9`       | `/tmp/été`             |
//! | `file:///tmp/été` (unescaped)     | `/tmp/été`             |
//!
//! The scheme is case-insensitive, `%XX` escapes are decoded (to bytes: a path need not be
//! UTF-8 on Unix), a `?query` or `#fragment` is dropped.

use std::path::PathBuf;

/// Why a resource location could not be decoded.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[non_exhaustive]
pub enum ResourceError {
    #[error("resource location {location:?} is neither a file: URI nor an absolute path")]
    NotAFileUri { location: String },
    #[error("resource location {location:?} has an invalid percent escape {escape:?}")]
    BadEscape { location: String, escape: String },
    #[error("resource location {location:?} does not name an absolute path")]
    NotAbsolute { location: String },
    #[cfg(not(unix))]
    #[error("resource location {location:?} decodes to bytes that are not UTF-8")]
    NotUtf8 { location: String },
}

/// Decodes a resource location into the path of the resources folder.
pub fn parse_resource_location(location: &str) -> Result<PathBuf, ResourceError> {
    let location_owned = || location.to_string();
    // Drop a query or a fragment (a literal '?' or '#' in a path must be escaped).
    let uri = location.split(['?', '#']).next().unwrap_or("");
    // `get` rather than slicing: the location may start with a multi-byte character.
    let path_part = if let Some(rest) =
        uri.get(..5).filter(|s| s.eq_ignore_ascii_case("file:")).map(|_| &uri[5..])
    {
        if let Some(after) = rest.strip_prefix("//") {
            // An authority follows: empty (file:///p), "localhost", or a host (UNC), or
            // a fourth slash (file:////server/share, the UNC form some tools write).
            if after.starts_with('/') {
                after.to_string()
            } else {
                let (host, path) = after.split_at(after.find('/').unwrap_or(after.len()));
                if host.eq_ignore_ascii_case("localhost") {
                    path.to_string()
                } else {
                    format!("//{host}{path}")
                }
            }
        } else {
            rest.to_string()
        }
    } else if uri.starts_with('/') || std::path::Path::new(uri).is_absolute() {
        // A plain absolute path (some masters pass one; `C:\dir` on Windows).
        return Ok(PathBuf::from(uri));
    } else {
        return Err(ResourceError::NotAFileUri { location: location_owned() });
    };

    let bytes = percent_decode(&path_part).map_err(|at| {
        let b = &path_part.as_bytes()[at..];
        let escape = String::from_utf8_lossy(&b[..b.len().min(3)]).into_owned();
        ResourceError::BadEscape { location: location_owned(), escape }
    })?;
    let path = bytes_to_path(bytes, location)?;
    let path = windows_drive(path);
    if path.is_absolute() || path.to_string_lossy().starts_with('/') {
        Ok(path)
    } else {
        Err(ResourceError::NotAbsolute { location: location_owned() })
    }
}

/// Checks an FMI 3.0 `resourcePath` (the C string's bytes): a plain absolute path, taken as
/// it is (no escapes; on Unix the bytes need not be UTF-8).
pub fn parse_resource_path(bytes: &[u8]) -> Result<PathBuf, ResourceError> {
    let location = || String::from_utf8_lossy(bytes).into_owned();
    let path = bytes_to_path(bytes.to_vec(), &location())?;
    if path.is_absolute() || path.to_string_lossy().starts_with('/') {
        Ok(path)
    } else {
        Err(ResourceError::NotAbsolute { location: location() })
    }
}

/// Decodes `%XX` escapes; on a malformed escape, the byte offset of its `%`.
fn percent_decode(s: &str) -> Result<Vec<u8>, usize> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = |c: u8| (c as char).to_digit(16);
            match (b.get(i + 1).copied().and_then(hex), b.get(i + 2).copied().and_then(hex)) {
                (Some(hi), Some(lo)) => out.push((hi * 16 + lo) as u8),
                _ => return Err(i),
            }
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    Ok(out)
}

#[cfg(unix)]
fn bytes_to_path(bytes: Vec<u8>, _location: &str) -> Result<PathBuf, ResourceError> {
    use std::os::unix::ffi::OsStringExt;
    Ok(PathBuf::from(std::ffi::OsString::from_vec(bytes)))
}

#[cfg(not(unix))]
fn bytes_to_path(bytes: Vec<u8>, location: &str) -> Result<PathBuf, ResourceError> {
    String::from_utf8(bytes)
        .map(PathBuf::from)
        .map_err(|_| ResourceError::NotUtf8 { location: location.to_string() })
}

/// On Windows `file:///C:/dir` names `C:/dir`: drop the slash before the drive letter.
#[cfg(windows)]
fn windows_drive(path: PathBuf) -> PathBuf {
    let s = path.to_string_lossy();
    let b = s.as_bytes();
    if b.len() >= 3 && b[0] == b'/' && b[1].is_ascii_alphabetic() && b[2] == b':' {
        PathBuf::from(&s[1..])
    } else {
        path
    }
}

#[cfg(not(windows))]
fn windows_drive(path: PathBuf) -> PathBuf {
    path
}

#[cfg(test)]
mod tests {
    use super::*;

    fn ok(location: &str) -> PathBuf {
        parse_resource_location(location).unwrap_or_else(|e| panic!("{location}: {e}"))
    }

    #[test]
    fn file_uri_forms_with_one_two_three_and_four_slashes_decode_to_the_same_kind_of_path() {
        assert_eq!(ok("file:/tmp/fmu/resources"), PathBuf::from("/tmp/fmu/resources"));
        assert_eq!(ok("file:///tmp/fmu/resources"), PathBuf::from("/tmp/fmu/resources"));
        assert_eq!(ok("file:///tmp/fmu/resources/"), PathBuf::from("/tmp/fmu/resources/"));
        assert_eq!(ok("file://localhost/tmp/fmu/resources"), PathBuf::from("/tmp/fmu/resources"));
        assert_eq!(ok("FILE://LocalHost/tmp/r"), PathBuf::from("/tmp/r"));
        assert_eq!(
            ok("file:////server/share/resources"),
            PathBuf::from("//server/share/resources")
        );
        assert_eq!(ok("file://server/share/resources"), PathBuf::from("//server/share/resources"));
    }

    #[test]
    fn percent_escapes_are_decoded_including_non_ascii_bytes() {
        assert_eq!(ok("file:///tmp/my%20fmu/resources"), PathBuf::from("/tmp/my fmu/resources"));
        assert_eq!(ok("file:///tmp/%C3%A9t%c3%a9"), PathBuf::from("/tmp/été"));
        assert_eq!(ok("file:///tmp/100%25"), PathBuf::from("/tmp/100%"));
    }

    #[test]
    fn query_and_fragment_are_dropped_and_a_bare_absolute_path_is_accepted() {
        assert_eq!(ok("file:///tmp/r?x=1"), PathBuf::from("/tmp/r"));
        assert_eq!(ok("file:///tmp/r#top"), PathBuf::from("/tmp/r"));
        assert_eq!(ok("/tmp/plain path"), PathBuf::from("/tmp/plain path"));
    }

    #[test]
    fn malformed_locations_are_rejected_with_a_reason() {
        assert!(matches!(
            parse_resource_location("http://example.com/r"),
            Err(ResourceError::NotAFileUri { .. })
        ));
        assert!(matches!(
            parse_resource_location("resources"),
            Err(ResourceError::NotAFileUri { .. })
        ));
        assert_eq!(
            parse_resource_location("file:///tmp/a%2"),
            Err(ResourceError::BadEscape {
                location: "file:///tmp/a%2".into(),
                escape: "%2".into()
            })
        );
        assert!(matches!(
            parse_resource_location("file:///tmp/%zz"),
            Err(ResourceError::BadEscape { .. })
        ));
        assert!(matches!(
            parse_resource_location("file:relative/dir"),
            Err(ResourceError::NotAbsolute { .. })
        ));
        assert!(matches!(parse_resource_location(""), Err(ResourceError::NotAFileUri { .. })));
    }

    /// `uri[..5]` sliced through the middle of a multi-byte character and panicked.
    #[test]
    fn non_ascii_locations_decode_or_are_refused_without_a_panic() {
        assert_eq!(ok("/été/fmu/resources"), PathBuf::from("/été/fmu/resources"));
        assert_eq!(ok("file:///été/fmu/resources"), PathBuf::from("/été/fmu/resources"));
        assert_eq!(ok("file:///Users/Jos%C3%A9/fmu%20r"), PathBuf::from("/Users/José/fmu r"));
        assert_eq!(ok("file:///tmp/%E2%82%AC%E2%82%AC"), PathBuf::from("/tmp/€€"));
        for location in ["abcdé", "€€", "é", "filé:///x", "fil€"] {
            assert!(
                matches!(parse_resource_location(location), Err(ResourceError::NotAFileUri { .. })),
                "{location}"
            );
        }
    }

    #[test]
    fn an_fmi3_resource_path_is_taken_as_it_is_and_must_be_absolute() {
        let path = |s: &str| parse_resource_path(s.as_bytes());
        assert_eq!(path("/tmp/fmu/resources/"), Ok(PathBuf::from("/tmp/fmu/resources/")));
        assert_eq!(path("/tmp/été/100%25/"), Ok(PathBuf::from("/tmp/été/100%25/")));
        assert!(matches!(path("resources/"), Err(ResourceError::NotAbsolute { .. })));
        assert!(matches!(path(""), Err(ResourceError::NotAbsolute { .. })));
    }
}
