//! `tsfmu export --binaries DIR`: prebuilt FMU binaries of other platforms, laid out as
//! `DIR/<FMI platform>/<modelIdentifier>.<ext>` (`win64/tsfmu_controller.dll`,
//! `darwin64/tsfmu_plant.dylib`, ...), packed next to the embedded linux64 binary.
//!
//! What is checked before a binary is packed:
//! - ELF (linux32, linux64): class and machine match the platform, and the dynamic symbol table
//!   defines exactly the 34 FMI 2.0 functions as global symbols, nothing else.
//! - PE (win32, win64): the "MZ"/"PE" headers, a DLL, the machine matches the platform, and the
//!   export directory names exactly the 34 FMI 2.0 functions.
//! - Mach-O (darwin64): a 64-bit Mach-O dylib (MH_DYLIB) or a universal binary whose slices are;
//!   the exported symbols are NOT checked (that needs the export trie; `nm -gU` on a Mac does it).

use anyhow::{bail, Context, Result};
use std::collections::BTreeMap;
use std::path::Path;

/// FMI 2.0 platform folders a DIR may hold, with their binary extension. linux64 is not among
/// them: tsfmu builds and embeds it itself.
const PLATFORMS: [(&str, &str); 4] = [
    ("win64", "dll"),
    ("win32", "dll"),
    ("darwin64", "dylib"),
    ("linux32", "so"),
];

/// Prebuilt binaries by model identifier: [(archive entry name, bytes)].
pub type Binaries = BTreeMap<String, Vec<(String, Vec<u8>)>>;

/// The binaries found in `dir` for `identifiers`. Every file in `dir` must be one of them;
/// anything else is an error naming it.
pub fn load(dir: &Path, identifiers: &[&str]) -> Result<Binaries> {
    let mut found = Binaries::new();
    let entries = std::fs::read_dir(dir)
        .with_context(|| format!("--binaries {}: cannot read the folder", dir.display()))?;
    let mut subdirs: Vec<_> = entries.collect::<std::io::Result<Vec<_>>>()?;
    subdirs.sort_by_key(|e| e.file_name());
    for sub in subdirs {
        let name = sub.file_name().to_string_lossy().into_owned();
        let Some(&(platform, ext)) = PLATFORMS.iter().find(|(p, _)| *p == name) else {
            if name == "linux64" {
                bail!(
                    "--binaries {}: linux64 is built into tsfmu (build.rs); remove {}",
                    dir.display(),
                    sub.path().display()
                );
            }
            let known: Vec<&str> = PLATFORMS.iter().map(|p| p.0).collect();
            bail!(
                "--binaries {}: {name} is not an FMI 2.0 platform folder (expected one of {})",
                dir.display(),
                known.join(", ")
            );
        };
        let mut files: Vec<_> = std::fs::read_dir(sub.path())
            .with_context(|| format!("cannot read {}", sub.path().display()))?
            .collect::<std::io::Result<Vec<_>>>()?;
        files.sort_by_key(|e| e.file_name());
        for f in files {
            let file = f.file_name().to_string_lossy().into_owned();
            let Some(id) = identifiers.iter().find(|id| file == format!("{id}.{ext}")) else {
                let want: Vec<String> = identifiers.iter().map(|i| format!("{i}.{ext}")).collect();
                bail!(
                    "--binaries: {} is not a binary of this export (in {platform}/ expected {})",
                    f.path().display(),
                    want.join(" or ")
                );
            };
            let bytes = std::fs::read(f.path())
                .with_context(|| format!("cannot read {}", f.path().display()))?;
            check(platform, &bytes)
                .with_context(|| format!("--binaries: {}", f.path().display()))?;
            found
                .entry(id.to_string())
                .or_default()
                .push((format!("binaries/{platform}/{file}"), bytes));
        }
    }
    Ok(found)
}

/// Checks one binary for `platform` (see the module docs for what is checked per format).
pub fn check(platform: &str, b: &[u8]) -> Result<()> {
    match platform {
        "linux32" | "linux64" => {
            let exports = elf_exports(b, platform == "linux64")?;
            same_as_fmi(exports)
        }
        "win32" | "win64" => {
            let exports = pe_exports(b, platform == "win64")?;
            same_as_fmi(exports)
        }
        "darwin64" => mach_o(b),
        _ => bail!("unknown platform {platform}"),
    }
}

fn same_as_fmi(mut exports: Vec<String>) -> Result<()> {
    exports.sort();
    exports.dedup();
    let fmi = fmi2_names();
    let missing: Vec<&str> = fmi
        .iter()
        .filter(|n| !exports.iter().any(|e| e == *n))
        .copied()
        .collect();
    let extra: Vec<&str> = exports
        .iter()
        .filter(|e| !fmi.contains(&e.as_str()))
        .map(String::as_str)
        .collect();
    if !missing.is_empty() || !extra.is_empty() {
        bail!(
            "exports {} symbols, not exactly the 34 FMI 2.0 functions (missing: {}; extra: {})",
            exports.len(),
            if missing.is_empty() {
                "none".into()
            } else {
                missing.join(", ")
            },
            if extra.is_empty() {
                "none".into()
            } else {
                let mut e = extra[..extra.len().min(5)].join(", ");
                if extra.len() > 5 {
                    e += &format!(" and {} more", extra.len() - 5);
                }
                e
            }
        );
    }
    Ok(())
}

fn fmi2_names() -> &'static [&'static str] {
    &controller_model::FUNCTION_NAMES
}

struct Reader<'a> {
    b: &'a [u8],
}

impl Reader<'_> {
    fn bytes(&self, off: u64, n: u64) -> Result<&[u8]> {
        let (o, n) = (usize::try_from(off)?, usize::try_from(n)?);
        self.b
            .get(o..o.checked_add(n).context("offset overflow")?)
            .with_context(|| {
                format!(
                    "truncated: {n} bytes at offset {o} past the end ({} bytes)",
                    self.b.len()
                )
            })
    }
    fn u16(&self, off: u64) -> Result<u64> {
        Ok(u16::from_le_bytes(self.bytes(off, 2)?.try_into()?) as u64)
    }
    fn u32(&self, off: u64) -> Result<u64> {
        Ok(u32::from_le_bytes(self.bytes(off, 4)?.try_into()?) as u64)
    }
    fn u64(&self, off: u64) -> Result<u64> {
        Ok(u64::from_le_bytes(self.bytes(off, 8)?.try_into()?))
    }
    fn cstr(&self, off: u64) -> Result<String> {
        let rest = self
            .b
            .get(usize::try_from(off)?..)
            .context("string past the end")?;
        let end = rest
            .iter()
            .position(|&c| c == 0)
            .context("unterminated string")?;
        Ok(String::from_utf8_lossy(&rest[..end]).into_owned())
    }
}

/// Names of the defined global (or weak) symbols of an ELF shared object's dynamic table.
pub fn elf_exports(b: &[u8], want_64: bool) -> Result<Vec<String>> {
    let r = Reader { b };
    if r.bytes(0, 4)? != b"\x7fELF" {
        bail!("not an ELF file");
    }
    let is_64 = match r.bytes(4, 1)?[0] {
        1 => false,
        2 => true,
        c => bail!("ELF class {c} is unknown"),
    };
    if is_64 != want_64 {
        bail!(
            "a {}-bit ELF file in a {}-bit platform folder",
            if is_64 { 64 } else { 32 },
            if want_64 { 64 } else { 32 }
        );
    }
    if r.bytes(5, 1)?[0] != 1 {
        bail!("big-endian ELF, not an x86 Linux binary");
    }
    let (e_type, machine) = (r.u16(16)?, r.u16(18)?);
    if e_type != 3 {
        bail!("ELF type {e_type}, not a shared object (ET_DYN)");
    }
    let want_machine = if want_64 { 62 } else { 3 };
    if machine != want_machine {
        bail!(
            "ELF machine {machine}, expected {want_machine} ({})",
            if want_64 { "x86-64" } else { "i386" }
        );
    }
    let (shoff, shentsize, shnum) = if is_64 {
        (r.u64(0x28)?, r.u16(0x3a)?, r.u16(0x3c)?)
    } else {
        (r.u32(0x20)?, r.u16(0x2e)?, r.u16(0x30)?)
    };
    // (type, offset, size, link, entsize) of each section.
    let section = |i: u64| -> Result<(u64, u64, u64, u64, u64)> {
        let h = shoff + i * shentsize;
        Ok(if is_64 {
            (
                r.u32(h + 4)?,
                r.u64(h + 0x18)?,
                r.u64(h + 0x20)?,
                r.u32(h + 0x28)?,
                r.u64(h + 0x38)?,
            )
        } else {
            (
                r.u32(h + 4)?,
                r.u32(h + 0x10)?,
                r.u32(h + 0x14)?,
                r.u32(h + 0x18)?,
                r.u32(h + 0x24)?,
            )
        })
    };
    const SHT_DYNSYM: u64 = 11;
    let mut names = Vec::new();
    let mut found = false;
    for i in 0..shnum {
        let (ty, off, size, link, entsize) = section(i)?;
        if ty != SHT_DYNSYM {
            continue;
        }
        found = true;
        let (_, str_off, _, _, _) = section(link)?;
        let entsize = if entsize == 0 {
            if is_64 {
                24
            } else {
                16
            }
        } else {
            entsize
        };
        for k in 1..size / entsize {
            let s = off + k * entsize;
            let (name, info, shndx) = if is_64 {
                (r.u32(s)?, r.bytes(s + 4, 1)?[0], r.u16(s + 6)?)
            } else {
                (r.u32(s)?, r.bytes(s + 12, 1)?[0], r.u16(s + 14)?)
            };
            let binding = info >> 4;
            // Defined (not SHN_UNDEF), GLOBAL or WEAK.
            if shndx != 0 && (binding == 1 || binding == 2) {
                names.push(r.cstr(str_off + name)?);
            }
        }
    }
    if !found {
        bail!("the ELF file has no dynamic symbol table");
    }
    Ok(names)
}

/// Names in a PE DLL's export directory.
pub fn pe_exports(b: &[u8], want_64: bool) -> Result<Vec<String>> {
    let r = Reader { b };
    if r.bytes(0, 2)? != b"MZ" {
        bail!("not a PE file (no MZ header)");
    }
    let pe = r.u32(0x3c)?;
    if r.bytes(pe, 4)? != b"PE\0\0" {
        bail!("not a PE file (no PE signature)");
    }
    let coff = pe + 4;
    let machine = r.u16(coff)?;
    let want = if want_64 { 0x8664 } else { 0x14c };
    if machine != want {
        bail!(
            "PE machine {machine:#x}, expected {want:#x} ({})",
            if want_64 { "x86-64" } else { "i386" }
        );
    }
    let nsections = r.u16(coff + 2)?;
    let opt_size = r.u16(coff + 16)?;
    let characteristics = r.u16(coff + 18)?;
    if characteristics & 0x2000 == 0 {
        bail!("a PE file but not a DLL");
    }
    let opt = coff + 20;
    let magic = r.u16(opt)?;
    let dirs = match magic {
        0x20b => opt + 112,
        0x10b => opt + 96,
        m => bail!("PE optional header magic {m:#x} is unknown"),
    };
    let (export_rva, export_size) = (r.u32(dirs)?, r.u32(dirs + 4)?);
    if export_rva == 0 || export_size == 0 {
        bail!("the DLL has no export directory");
    }
    let sections = opt + opt_size;
    let to_offset = |rva: u64| -> Result<u64> {
        for i in 0..nsections {
            let s = sections + i * 40;
            let (vsize, va, raw_size, raw) = (
                r.u32(s + 8)?,
                r.u32(s + 12)?,
                r.u32(s + 16)?,
                r.u32(s + 20)?,
            );
            if rva >= va && rva < va + vsize.max(raw_size) {
                return Ok(rva - va + raw);
            }
        }
        bail!("RVA {rva:#x} is in no section")
    };
    let dir = to_offset(export_rva)?;
    let (n_names, names_rva) = (r.u32(dir + 24)?, r.u32(dir + 32)?);
    let table = to_offset(names_rva)?;
    (0..n_names)
        .map(|i| r.cstr(to_offset(r.u32(table + 4 * i)?)?))
        .collect()
}

/// A 64-bit Mach-O dylib, or a universal binary of them.
fn mach_o(b: &[u8]) -> Result<()> {
    let be = |o: usize| -> Result<u32> {
        Ok(u32::from_be_bytes(
            b.get(o..o + 4).context("truncated Mach-O")?.try_into()?,
        ))
    };
    let le = |o: usize| -> Result<u32> {
        Ok(u32::from_le_bytes(
            b.get(o..o + 4).context("truncated Mach-O")?.try_into()?,
        ))
    };
    let thin = |o: usize| -> Result<()> {
        match le(o)? {
            0xfeed_facf => {}
            0xfeed_face => bail!("a 32-bit Mach-O file in darwin64"),
            m => bail!("not a Mach-O file (magic {m:#010x})"),
        }
        let filetype = le(o + 12)?;
        if filetype != 6 {
            bail!("Mach-O file type {filetype}, not a dylib (MH_DYLIB)");
        }
        Ok(())
    };
    if be(0)? == 0xcafe_babe {
        let n = be(4)? as usize;
        if n == 0 || n > 8 {
            bail!("universal binary with {n} slices");
        }
        for i in 0..n {
            let offset = be(8 + 20 * i + 8)? as usize;
            thin(offset).with_context(|| format!("slice {i} of the universal binary"))?;
        }
        Ok(())
    } else {
        thin(0)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn own_so() -> Vec<u8> {
        crate::package::registry::plant().to_vec()
    }

    #[test]
    fn the_embedded_binary_exports_exactly_the_fmi_functions() {
        let names = elf_exports(&own_so(), true).unwrap();
        assert_eq!(names.len(), 34, "{names:?}");
        check("linux64", &own_so()).unwrap();
        // The same ELF is refused where its class or machine does not fit.
        let e = format!("{:#}", check("linux32", &own_so()).unwrap_err());
        assert!(e.contains("64-bit ELF file in a 32-bit"), "{e}");
    }

    #[test]
    fn a_foreign_shared_object_is_refused_for_its_exports() {
        // Any other x86-64 shared library: the system's libm exports far more than 34 names.
        let Ok(libm) = std::fs::read("/lib/x86_64-linux-gnu/libm.so.6") else {
            return;
        };
        let e = format!("{:#}", check("linux64", &libm).unwrap_err());
        assert!(
            e.contains("not exactly the 34 FMI 2.0 functions") && e.contains("missing: fmi2"),
            "{e}"
        );
    }

    #[test]
    fn an_extra_or_missing_export_is_named() {
        let mut extra: Vec<String> = fmi2_names().iter().map(|s| s.to_string()).collect();
        extra.push("callback_log".into());
        let e = format!("{:#}", same_as_fmi(extra).unwrap_err());
        assert!(
            e.contains("extra: callback_log") && e.contains("missing: none"),
            "{e}"
        );
        let few: Vec<String> = fmi2_names()[1..].iter().map(|s| s.to_string()).collect();
        let e = format!("{:#}", same_as_fmi(few).unwrap_err());
        assert!(e.contains("missing: fmi2GetTypesPlatform"), "{e}");
    }

    #[test]
    fn other_formats_are_recognised_or_refused() {
        let e = format!("{:#}", check("win64", b"garbage").unwrap_err());
        assert!(e.contains("no MZ header"), "{e}");
        let e = format!("{:#}", check("win64", &own_so()).unwrap_err());
        assert!(e.contains("no MZ header"), "{e}");
        let e = format!("{:#}", check("darwin64", &own_so()).unwrap_err());
        assert!(e.contains("not a Mach-O"), "{e}");
        // A minimal 64-bit Mach-O dylib header (magic, cputype, subtype, filetype 6).
        let mut dylib = vec![0u8; 32];
        dylib[0..4].copy_from_slice(&0xfeed_facfu32.to_le_bytes());
        dylib[12..16].copy_from_slice(&6u32.to_le_bytes());
        check("darwin64", &dylib).unwrap();
        dylib[12..16].copy_from_slice(&2u32.to_le_bytes());
        let e = format!("{:#}", check("darwin64", &dylib).unwrap_err());
        assert!(e.contains("not a dylib"), "{e}");
    }
}
