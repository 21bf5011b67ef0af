//! Helpers of the export tests: run the `tsfmu` binary, read .fmu archives.

use std::io::Read;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

pub const ROOT: &str = env!("CARGO_MANIFEST_DIR");

/// A fresh folder under the system temp dir for this process and `tag`.
pub fn temp(tag: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("tsfmu-export-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

pub fn tsfmu(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_tsfmu"))
        .args(args)
        .output()
        .expect("running tsfmu")
}

pub fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// `tsfmu export <args> --out DIR` must succeed; returns DIR and stdout.
pub fn export(tag: &str, args: &[&str]) -> (PathBuf, String) {
    let out = temp(tag);
    let dir = out.join("fmus");
    let mut all: Vec<&str> = vec!["export"];
    all.extend_from_slice(args);
    let d = dir.display().to_string();
    all.extend_from_slice(&["--out", &d]);
    let o = tsfmu(&all);
    assert!(
        o.status.success(),
        "tsfmu {all:?} failed:\n{}\n{}",
        text(&o.stdout),
        text(&o.stderr)
    );
    (dir, text(&o.stdout))
}

pub fn example(name: &str) -> String {
    format!("{ROOT}/examples/{name}")
}

/// (name, unix mode, bytes) of every entry, in archive order.
pub fn entries(fmu: &Path) -> Vec<(String, Option<u32>, Vec<u8>)> {
    let f = std::fs::File::open(fmu).unwrap();
    let mut z = zip::ZipArchive::new(f).unwrap();
    (0..z.len())
        .map(|i| {
            let mut e = z.by_index(i).unwrap();
            let mut bytes = Vec::new();
            e.read_to_end(&mut bytes).unwrap();
            (e.name().unwrap().to_string(), e.unix_mode(), bytes)
        })
        .collect()
}

pub fn entry(fmu: &Path, name: &str) -> Vec<u8> {
    entries(fmu)
        .into_iter()
        .find(|e| e.0 == name)
        .unwrap_or_else(|| panic!("{} has no entry {name}", fmu.display()))
        .2
}
