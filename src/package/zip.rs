//! The .fmu archive: a ZIP with `/`-separated entry names, written deterministically (sorted
//! entries, fixed timestamps and permissions) so that the same inputs give byte-identical files.

use ::zip::write::SimpleFileOptions;
use ::zip::{CompressionMethod, DateTime, ZipWriter};
use anyhow::{bail, Result};
use std::io::{Cursor, Write};

/// One file of the archive.
pub struct Entry {
    pub name: String,
    pub bytes: Vec<u8>,
    pub executable: bool,
}

/// The archive's bytes, entries sorted by name.
pub fn zip_bytes(mut entries: Vec<Entry>) -> Result<Vec<u8>> {
    entries.sort_by(|a, b| a.name.cmp(&b.name));
    for w in entries.windows(2) {
        if w[0].name == w[1].name {
            bail!("duplicate archive entry {}", w[0].name);
        }
    }
    let mut zip = ZipWriter::new(Cursor::new(Vec::new()));
    for e in &entries {
        if e.name.contains('\\') || e.name.starts_with('/') || e.name.split('/').any(|p| p == "..")
        {
            bail!("illegal archive entry name {:?}", e.name);
        }
        let options = SimpleFileOptions::default()
            .compression_method(CompressionMethod::Deflated)
            .last_modified_time(DateTime::default())
            .unix_permissions(if e.executable { 0o755 } else { 0o644 });
        zip.start_file(e.name.as_str(), options)?;
        zip.write_all(&e.bytes)?;
    }
    Ok(zip.finish()?.into_inner())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Vec<Entry> {
        vec![
            Entry {
                name: "resources/model.toml".into(),
                bytes: b"x = 1".to_vec(),
                executable: false,
            },
            Entry {
                name: "modelDescription.xml".into(),
                bytes: b"<a/>".to_vec(),
                executable: false,
            },
        ]
    }

    #[test]
    fn same_inputs_same_bytes_and_sorted_names() {
        let a = zip_bytes(sample()).unwrap();
        let b = zip_bytes(sample().into_iter().rev().collect()).unwrap();
        assert_eq!(a, b);
        let mut z = zip::ZipArchive::new(Cursor::new(a)).unwrap();
        let names: Vec<String> = (0..z.len())
            .map(|i| z.by_index(i).unwrap().name().unwrap().to_string())
            .collect();
        assert_eq!(names, ["modelDescription.xml", "resources/model.toml"]);
    }

    #[test]
    fn rejects_backslash_and_duplicates() {
        let bad = vec![Entry {
            name: "binaries\\linux64\\a.so".into(),
            bytes: vec![],
            executable: true,
        }];
        assert!(zip_bytes(bad).is_err());
        let mut dup = sample();
        dup.push(Entry {
            name: "modelDescription.xml".into(),
            bytes: vec![],
            executable: false,
        });
        assert!(zip_bytes(dup).is_err());
    }
}
