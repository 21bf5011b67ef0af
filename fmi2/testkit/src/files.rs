//! Resource folders for instantiate tests.

use std::path::{Path, PathBuf};

/// A fresh temporary folder for this test process and `tag`.
pub fn temp_dir(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tsfmu-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// file:// URI of an absolute path (no characters that need escaping in the test paths).
pub fn file_uri(p: &Path) -> String {
    format!("file://{}", p.display())
}
