//! The FMU's resources folder from `fmuResourceLocation`.
//!
//! Masters pass a URI: `file:///abs/path/resources` (fmpy, the Reference FMUs' importers),
//! sometimes with a trailing slash, `file:/abs/path`, `file://localhost/abs/path`, with
//! percent-encoded bytes (`%20`), or NULL. A plain absolute path is accepted too.

use std::ffi::OsString;
use std::os::unix::ffi::OsStringExt;
use std::path::PathBuf;

/// The local directory a resource location names.
pub fn directory(location: &str) -> Result<PathBuf, String> {
    let rest = if let Some(rest) = strip_prefix_ignore_case(location, "file:") {
        if let Some(after) = rest.strip_prefix("//") {
            // file://host/path: only an empty host or localhost is this machine.
            let slash = after.find('/').unwrap_or(after.len());
            let host = &after[..slash];
            if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
                return Err(format!(
                    "resource location {location:?} names host {host:?}; only local files are supported"
                ));
            }
            &after[slash..]
        } else {
            rest
        }
    } else if location.contains("://") {
        return Err(format!("resource location {location:?} is not a file: URI"));
    } else {
        location
    };
    if !rest.starts_with('/') {
        return Err(format!(
            "resource location {location:?} is not an absolute path"
        ));
    }
    let bytes = percent_decode(rest).map_err(|e| format!("resource location {location:?}: {e}"))?;
    let mut path = PathBuf::from(OsString::from_vec(bytes));
    // A trailing slash names the same folder; PathBuf keeps components only.
    if path.as_os_str().len() > 1 && rest.ends_with('/') {
        path = path.components().collect();
    }
    Ok(path)
}

fn strip_prefix_ignore_case<'a>(s: &'a str, prefix: &str) -> Option<&'a str> {
    if s.len() >= prefix.len() && s[..prefix.len()].eq_ignore_ascii_case(prefix) {
        Some(&s[prefix.len()..])
    } else {
        None
    }
}

fn percent_decode(s: &str) -> Result<Vec<u8>, String> {
    let bytes = s.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| format!("bad percent escape at byte {i}"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn forms_masters_send() {
        let want = PathBuf::from("/tmp/fmu dir/resources");
        for location in [
            "file:///tmp/fmu%20dir/resources",
            "file:///tmp/fmu%20dir/resources/",
            "file:/tmp/fmu%20dir/resources",
            "file://localhost/tmp/fmu%20dir/resources",
            "FILE:///tmp/fmu%20dir/resources",
            "/tmp/fmu dir/resources",
        ] {
            assert_eq!(directory(location).unwrap(), want, "{location}");
        }
        assert!(directory("http://example.org/x").is_err());
        assert!(directory("file://otherhost/x").is_err());
        assert!(directory("file:///bad%zzescape").is_err());
        assert!(directory("relative/path").is_err());
    }
}
