//! `fmuResourceLocation` as a filesystem path.
//!
//! fmi2Instantiate receives the FMU's unzipped `resources/` directory as a URI (FMI 2.0, section
//! 2.1.5). Importers pass `file:///abs/path` (fmpy, our loader: RFC 8089, percent-encoded),
//! `file:/abs/path`, or `file://localhost/abs/path`; on Windows the path starts with a drive,
//! `file:///C:/dir`. A model reads its tables with `std::fs`, so the glue decodes the URI once
//! and hands the model a path. The importer-side encoder is `fmi2_loader::file_uri`.

use std::path::PathBuf;

/// The local path a `file:` URI names, or `None` if `uri` is not a `file:` URI of this machine
/// (another scheme, a remote host, a malformed percent escape, or a path that is not valid for
/// the platform).
pub fn file_uri_to_path(uri: &str) -> Option<PathBuf> {
    let rest = strip_prefix_ignore_case(uri, "file:")?;
    let path = match rest.strip_prefix("//") {
        // An authority: empty or localhost is this machine; any other host is not a local path.
        Some(after) => {
            let (host, path) = after.split_at(after.find('/').unwrap_or(after.len()));
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return None;
            }
            path
        }
        None => rest,
    };
    if !path.starts_with('/') {
        return None;
    }
    // No query or fragment belongs to a directory name; `?` and `#` in names are encoded.
    let path = &path[..path.find(['?', '#']).unwrap_or(path.len())];
    let bytes = percent_decode(path)?;
    platform_path(bytes)
}

fn strip_prefix_ignore_case<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    let head = s.get(..prefix.len())?;
    head.eq_ignore_ascii_case(prefix)
        .then(|| &s[prefix.len()..])
}

/// `%XX` escapes to bytes; `None` for a `%` not followed by two hex digits.
fn percent_decode(s: &str) -> Option<Vec<u8>> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = s.get(i + 1..i + 3)?;
            out.push(u8::from_str_radix(hex, 16).ok()?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    Some(out)
}

#[cfg(unix)]
fn platform_path(bytes: Vec<u8>) -> Option<PathBuf> {
    use std::os::unix::ffi::OsStringExt;
    Some(PathBuf::from(std::ffi::OsString::from_vec(bytes)))
}

#[cfg(not(unix))]
fn platform_path(bytes: Vec<u8>) -> Option<PathBuf> {
    let text = String::from_utf8(bytes).ok()?;
    // `/C:/dir` is the drive path `C:/dir`.
    let t = text.as_bytes();
    let text = if t.len() >= 3 && t[0] == b'/' && t[1].is_ascii_alphabetic() && t[2] == b':' {
        text[1..].to_string()
    } else {
        text
    };
    Some(PathBuf::from(text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[cfg(unix)]
    #[test]
    fn local_file_uris_decode() {
        for (uri, path) in [
            ("file:///tmp/fmu/resources", "/tmp/fmu/resources"),
            ("file:///tmp/fmu/resources/", "/tmp/fmu/resources/"),
            ("file:/tmp/fmu/resources", "/tmp/fmu/resources"),
            ("file://localhost/tmp/r", "/tmp/r"),
            ("FILE:///tmp/r", "/tmp/r"),
            ("file:///tmp/a%20b/r%25s", "/tmp/a b/r%s"),
            ("file:///tmp/%C3%A9t%C3%A9", "/tmp/été"),
            ("file:///tmp/r?x=1", "/tmp/r"),
        ] {
            assert_eq!(file_uri_to_path(uri), Some(PathBuf::from(path)), "{uri}");
        }
    }

    #[test]
    fn other_uris_are_not_local_paths() {
        for uri in [
            "",
            "/tmp/r",
            "http://example.org/r",
            "file://server/share/r",
            "file:relative/r",
            "file:///tmp/%2",
            "file:///tmp/%zz",
            "fil",
        ] {
            assert_eq!(file_uri_to_path(uri), None, "{uri}");
        }
    }
}
