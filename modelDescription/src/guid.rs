//! Deterministic GUIDs: a 128-bit FNV-1a hash (with a final mix) of length-prefixed byte parts.

use crate::info::ModelInfo;
use crate::render::render;
use crate::validate::ValidationErrors;
use crate::variable::ScalarVariable;

const FNV_OFFSET: u128 = 0x6c62272e07bb014262b821756295c58d;
const FNV_PRIME: u128 = 0x0000000001000000000000000000013B;

/// 128-bit FNV-1a over `parts`, each prefixed by its length so that part boundaries matter.
pub fn hash128(parts: &[&[u8]]) -> u128 {
    let mut h = FNV_OFFSET;
    let mut feed = |bytes: &[u8]| {
        for &b in bytes {
            h ^= b as u128;
            h = h.wrapping_mul(FNV_PRIME);
        }
    };
    for p in parts {
        feed(&(p.len() as u64).to_le_bytes());
        feed(p);
    }
    // FNV's multiply only carries upwards: fold the high half back so every input bit reaches
    // every output bit.
    for _ in 0..2 {
        h ^= h >> 64;
        h = h.wrapping_mul(FNV_PRIME);
        h ^= h >> 71;
    }
    h
}

/// A GUID "{xxxxxxxx-xxxx-8xxx-yxxx-xxxxxxxxxxxx}" (RFC 9562 version 8, "custom") of `parts`.
pub fn guid(parts: &[&[u8]]) -> String {
    let mut b = hash128(parts).to_be_bytes();
    b[6] = (b[6] & 0x0f) | 0x80;
    b[8] = (b[8] & 0x3f) | 0x80;
    let hex: String = b.iter().map(|x| format!("{x:02x}")).collect();
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &hex[0..8],
        &hex[8..12],
        &hex[12..16],
        &hex[16..20],
        &hex[20..32]
    )
}

/// The placeholder rendered in place of the GUID while hashing.
pub const GUID_PLACEHOLDER: &str = "{00000000-0000-0000-0000-000000000000}";

/// The GUID of a model: hash of its modelDescription.xml rendered with a placeholder GUID plus the
/// model data (e.g. the design file bytes). The CLI and the FMU at fmi2Instantiate compute it from
/// the same inputs, so a changed table or model file gives a different GUID.
pub fn model_guid(
    info: &ModelInfo,
    vars: &[ScalarVariable],
    model_data: &[&[u8]],
) -> Result<String, ValidationErrors> {
    let mut placeholder = info.clone();
    placeholder.guid = GUID_PLACEHOLDER.to_string();
    let xml = render(&placeholder, vars)?;
    let mut parts: Vec<&[u8]> = vec![xml.as_bytes()];
    parts.extend_from_slice(model_data);
    Ok(guid(&parts))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn guid_shape_and_determinism() {
        let g = guid(&[b"abc"]);
        assert_eq!(g, guid(&[b"abc"]));
        assert_eq!(g.len(), 38);
        let groups: Vec<usize> = g
            .trim_matches(|c| c == '{' || c == '}')
            .split('-')
            .map(str::len)
            .collect();
        assert_eq!(groups, [8, 4, 4, 4, 12]);
        assert_eq!(&g[15..16], "8", "{g}");
        assert!(matches!(&g[20..21], "8" | "9" | "a" | "b"), "{g}");
    }

    #[test]
    fn part_boundaries_and_single_bits_change_the_hash() {
        assert_ne!(hash128(&[b"ab", b"c"]), hash128(&[b"a", b"bc"]));
        let base = hash128(&[b"model data 0"]);
        let flipped = hash128(&[b"model data 1"]);
        // A one-bit change in the last byte flips about half of the 128 bits, high ones included.
        let diff = (base ^ flipped).count_ones();
        assert!((40..=88).contains(&diff), "{diff} bits differ");
        assert_ne!((base ^ flipped) >> 96, 0);
    }
}
