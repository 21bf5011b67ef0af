//! Unpacking an .fmu with caps: every entry's declared size, the bytes it actually inflates to
//! and the total are limited before and while it is written, so that a small archive that
//! inflates to gigabytes (a "zip bomb") is refused with one line instead of filling the disk
//! and the memory. The fmi crate's own `import::from_path` extracts without limits.

use anyhow::{anyhow, bail, Context, Result};
use fmi::fmi2::import::Fmi2Import;
use fmi::traits::FmiImport;
use std::io::{Read, Write};
use std::path::Path;

/// Largest single entry (the binary is the largest; ours are about 1 MB).
pub const MAX_ENTRY_BYTES: u64 = 512 << 20;
/// Largest modelDescription.xml (it is read into memory and parsed).
pub const MAX_DESCRIPTION_BYTES: u64 = 64 << 20;
/// Largest total of all entries.
pub const MAX_TOTAL_BYTES: u64 = 1 << 30;
/// Most entries.
pub const MAX_ENTRIES: usize = 10_000;

const MODEL_DESCRIPTION: &str = "modelDescription.xml";

/// Unpacks the FMU at `path` into a new temporary folder (removed when the import is dropped)
/// and reads its modelDescription.xml; `label` names the FMU in errors.
pub fn import(label: &str, path: &Path) -> Result<Fmi2Import> {
    let file = std::fs::File::open(path).with_context(|| format!("{label}: cannot open"))?;
    let mut zip = ::zip::ZipArchive::new(file)
        .map_err(|e| anyhow!("{label}: not a readable FMI 2.0 FMU: {e}"))?;
    if zip.len() > MAX_ENTRIES {
        bail!(
            "{label}: the archive has {} entries, more than the {MAX_ENTRIES} tsfmu unpacks",
            zip.len()
        );
    }
    check_declared(label, &mut zip)?;
    let dir = tempfile::Builder::new()
        .prefix("fmi-rs")
        .tempdir()
        .with_context(|| format!("{label}: cannot create a folder to unpack it"))?;
    let mut total = 0u64;
    for i in 0..zip.len() {
        let mut e = zip
            .by_index(i)
            .map_err(|e| anyhow!("{label}: not a readable FMI 2.0 FMU: {e}"))?;
        let name = entry_name(&e);
        let Some(rel) = e.enclosed_name() else {
            bail!("{label}: entry `{name}` points outside the archive's folder");
        };
        let to = dir.path().join(rel);
        if e.is_dir() {
            std::fs::create_dir_all(&to)?;
            continue;
        }
        if e.is_symlink() {
            bail!("{label}: entry `{name}` is a symbolic link; an FMU holds files only");
        }
        if let Some(parent) = to.parent() {
            std::fs::create_dir_all(parent)?;
        }
        let cap = cap_of(&name).min(MAX_TOTAL_BYTES - total);
        let mut out = std::fs::File::create(&to)
            .with_context(|| format!("{label}: cannot unpack `{name}`"))?;
        // One byte more than allowed tells an entry that inflates past its cap.
        let n = std::io::copy(&mut (&mut e).take(cap + 1), &mut out)
            .map_err(|err| anyhow!("{label}: entry `{name}` is damaged: {err}"))?;
        if n > cap {
            bail!(
                "{label}: entry `{name}` inflates to more than {} bytes (declared {}); \
                 refused (limits: {MAX_ENTRY_BYTES} bytes per entry, {MAX_TOTAL_BYTES} in all)",
                cap,
                e.size()
            );
        }
        total += n;
        out.flush()?;
        if e.unix_mode().is_some_and(|m| m & 0o111 != 0) {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&to, std::fs::Permissions::from_mode(0o755))?;
        }
    }
    let xml_path = dir.path().join(MODEL_DESCRIPTION);
    if !xml_path.is_file() {
        bail!("{label}: not a readable FMI 2.0 FMU: it has no {MODEL_DESCRIPTION}");
    }
    let xml = std::fs::read_to_string(&xml_path)
        .map_err(|e| anyhow!("{label}: {MODEL_DESCRIPTION} is not UTF-8 text: {e}"))?;
    Fmi2Import::new(dir, &xml).map_err(|e| anyhow!("{label}: not a readable FMI 2.0 FMU: {e}"))
}

fn cap_of(name: &str) -> u64 {
    if name == MODEL_DESCRIPTION {
        MAX_DESCRIPTION_BYTES
    } else {
        MAX_ENTRY_BYTES
    }
}

/// Refuses, before anything is written, an archive whose central directory declares an entry
/// or a total above the caps.
fn check_declared<R: Read + std::io::Seek>(
    label: &str,
    zip: &mut ::zip::ZipArchive<R>,
) -> Result<()> {
    let mut total = 0u64;
    for i in 0..zip.len() {
        let e = zip
            .by_index_raw(i)
            .map_err(|e| anyhow!("{label}: not a readable FMI 2.0 FMU: {e}"))?;
        let (name, size) = (entry_name(&e), e.size());
        let cap = cap_of(&name);
        if size > cap {
            bail!(
                "{label}: entry `{name}` declares {size} bytes, more than the {cap} tsfmu unpacks"
            );
        }
        total = total.saturating_add(size);
        if total > MAX_TOTAL_BYTES {
            bail!(
                "{label}: its entries declare more than {MAX_TOTAL_BYTES} bytes in all \
                 (at `{name}`); refused"
            );
        }
    }
    Ok(())
}

fn entry_name<R: Read>(e: &::zip::read::ZipFile<'_, R>) -> String {
    e.name()
        .map(|n| n.into_owned())
        .unwrap_or_else(|_| "<a name that is not UTF-8>".into())
}
