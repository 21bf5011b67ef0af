//! Before the fmi crate binds an FMU's binary (its bindings panic on the first call of a missing
//! function), check that the shared library exports every FMI 2.0 function, by reading its ELF
//! dynamic symbol table: no code of the FMU runs before the check passes.

use anyhow::{bail, Result};
use std::path::Path;

/// Largest FMU binary read for the check (ours are about 1 MB).
const MAX_BINARY_BYTES: u64 = 512 << 20;

fn u16_at(b: &[u8], at: usize) -> Option<u16> {
    Some(u16::from_le_bytes(
        b.get(at..at.checked_add(2)?)?.try_into().ok()?,
    ))
}
fn u32_at(b: &[u8], at: usize) -> Option<u32> {
    Some(u32::from_le_bytes(
        b.get(at..at.checked_add(4)?)?.try_into().ok()?,
    ))
}
fn u64_at(b: &[u8], at: usize) -> Option<usize> {
    usize::try_from(u64::from_le_bytes(
        b.get(at..at.checked_add(8)?)?.try_into().ok()?,
    ))
    .ok()
}

/// The names of the functions an ELF64 little-endian shared object defines in its dynamic
/// symbol table (global or weak, FUNC or IFUNC, not undefined).
pub fn exported_functions(b: &[u8]) -> Result<Vec<String>, String> {
    if b.get(..4) != Some(b"\x7fELF") {
        return Err("is not an ELF file".into());
    }
    if b.get(4) != Some(&2) || b.get(5) != Some(&1) {
        return Err("is not a 64-bit little-endian ELF file (linux64 needs one)".into());
    }
    let damaged = || "is a damaged ELF file (section table out of bounds)".to_string();
    let shoff = u64_at(b, 0x28).ok_or_else(damaged)?;
    let shentsize = u16_at(b, 0x3A).ok_or_else(damaged)? as usize;
    let shnum = u16_at(b, 0x3C).ok_or_else(damaged)? as usize;
    if shnum == 0 || shentsize < 64 {
        return Err("has no section table, so its exported functions cannot be checked".into());
    }
    let section = |k: usize| -> Option<(u32, usize, usize, usize, usize)> {
        let at = shoff.checked_add(k.checked_mul(shentsize)?)?;
        Some((
            u32_at(b, at.checked_add(4)?)?,           // sh_type
            u64_at(b, at.checked_add(24)?)?,          // sh_offset
            u64_at(b, at.checked_add(32)?)?,          // sh_size
            u32_at(b, at.checked_add(40)?)? as usize, // sh_link
            u64_at(b, at.checked_add(56)?)?,          // sh_entsize
        ))
    };
    const SHT_DYNSYM: u32 = 11;
    let mut out = Vec::new();
    let mut found = false;
    for k in 0..shnum {
        let (ty, off, size, link, entsize) = section(k).ok_or_else(damaged)?;
        if ty != SHT_DYNSYM {
            continue;
        }
        found = true;
        let (_, str_off, str_size, _, _) = section(link).ok_or_else(damaged)?;
        let strtab = b
            .get(str_off..str_off.checked_add(str_size).ok_or_else(damaged)?)
            .ok_or_else(damaged)?;
        let syms = b
            .get(off..off.checked_add(size).ok_or_else(damaged)?)
            .ok_or_else(damaged)?;
        let entsize = if entsize == 0 { 24 } else { entsize };
        if entsize < 24 {
            return Err(damaged());
        }
        for sym in syms.chunks_exact(entsize) {
            let name = u32_at(sym, 0).unwrap() as usize;
            let (info, shndx) = (sym[4], u16_at(sym, 6).unwrap());
            let (bind, kind) = (info >> 4, info & 0xf);
            if shndx == 0 || !matches!(bind, 1 | 2) || !matches!(kind, 2 | 10) {
                continue;
            }
            let Some(rest) = strtab.get(name..) else {
                continue;
            };
            let end = rest.iter().position(|&c| c == 0).unwrap_or(rest.len());
            out.push(String::from_utf8_lossy(&rest[..end]).into_owned());
        }
    }
    if !found {
        return Err("has no dynamic symbol table (not a shared library)".into());
    }
    Ok(out)
}

/// Errors (one line, naming the binary and the missing functions) unless the shared library at
/// `path` exports all 34 FMI 2.0 functions. `label` names the FMU.
pub fn check_fmi2_functions(label: &str, shown: &str, path: &Path) -> Result<()> {
    let bytes = match ts_model::regular_file::read_regular(path, MAX_BINARY_BYTES) {
        Ok(b) => b,
        Err(e) => bail!("{label}: cannot load its binary {shown}: {e}"),
    };
    let have = match exported_functions(&bytes) {
        Ok(h) => h,
        Err(e) => bail!("{label}: cannot load its binary {shown}: it {e}"),
    };
    let missing: Vec<&str> = controller_model::FUNCTION_NAMES
        .iter()
        .copied()
        .filter(|f| !have.iter().any(|h| h == f))
        .collect();
    if !missing.is_empty() {
        bail!(
            "{label}: cannot load its binary {shown}: it does not export {} of the {} FMI 2.0 \
             functions: {}",
            missing.len(),
            controller_model::FUNCTION_NAMES.len(),
            missing.join(", ")
        );
    }
    Ok(())
}
