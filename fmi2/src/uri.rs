//! fmuResourceLocation: a file URI ("file:///abs/path", "file:/abs/path", "file://localhost/...")
//! with percent-encoding, to a path.

use std::path::PathBuf;

/// The resources folder; `Ok(None)` for a NULL or empty location.
pub fn resource_path(uri: Option<&str>) -> Result<Option<PathBuf>, String> {
    let Some(uri) = uri.filter(|u| !u.is_empty()) else {
        return Ok(None);
    };
    let rest = uri
        .strip_prefix("file:")
        .or_else(|| uri.strip_prefix("FILE:"))
        .ok_or_else(|| format!("fmuResourceLocation \"{uri}\" is not a file: URI"))?;
    let path = if let Some(authority_and_path) = rest.strip_prefix("//") {
        let (host, path) = authority_and_path.split_at(
            authority_and_path
                .find('/')
                .unwrap_or(authority_and_path.len()),
        );
        if !(host.is_empty() || host.eq_ignore_ascii_case("localhost")) {
            return Err(format!("fmuResourceLocation \"{uri}\" names the host \"{host}\"; only local files are supported"));
        }
        path
    } else {
        rest
    };
    if !path.starts_with('/') {
        return Err(format!(
            "fmuResourceLocation \"{uri}\" has no absolute path"
        ));
    }
    let decoded =
        percent_decode(path).map_err(|e| format!("fmuResourceLocation \"{uri}\": {e}"))?;
    // "/C:/x" is a Windows drive path.
    #[cfg(windows)]
    let decoded = match decoded.as_bytes() {
        [b'/', d, b':', ..] if d.is_ascii_alphabetic() => decoded[1..].to_string(),
        _ => decoded,
    };
    Ok(Some(PathBuf::from(decoded)))
}

fn percent_decode(s: &str) -> Result<String, String> {
    let b = s.as_bytes();
    let mut out = Vec::with_capacity(b.len());
    let mut i = 0;
    while i < b.len() {
        if b[i] == b'%' {
            let hex = b
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok());
            out.push(hex.ok_or_else(|| format!("bad percent escape at byte {i}"))?);
            i += 3;
        } else {
            out.push(b[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| "percent escapes do not decode to UTF-8".to_string())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uri_forms() {
        let p = |u: &str| resource_path(Some(u)).unwrap().unwrap();
        assert_eq!(
            p("file:///tmp/fmu/resources"),
            PathBuf::from("/tmp/fmu/resources")
        );
        assert_eq!(
            p("file:/tmp/fmu/resources/"),
            PathBuf::from("/tmp/fmu/resources/")
        );
        assert_eq!(
            p("file://localhost/tmp/a%20b/r%C3%A9s"),
            PathBuf::from("/tmp/a b/rés")
        );
        assert_eq!(resource_path(None).unwrap(), None);
        assert_eq!(resource_path(Some("")).unwrap(), None);
    }

    #[test]
    fn bad_uris_are_named() {
        for bad in [
            "http://x/y",
            "/plain/path",
            "file://server/share",
            "file:relative",
            "file:///a%zz",
            "file:///a%ff",
        ] {
            let e = resource_path(Some(bad)).unwrap_err();
            assert!(e.contains(bad), "{e}");
        }
    }
}
