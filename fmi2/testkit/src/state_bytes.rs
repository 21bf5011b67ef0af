//! Edits of serialized FMU states that pass the checksum, so that what is tested is the
//! layer's check of the content. The checksum is the layer's own (`fmi2_export::testing`).

pub use fmi2_export::testing::reseal;

/// The same state bytes with the GUID replaced by another of the same length, checksum fixed.
pub fn with_other_guid(bytes: &[u8]) -> Vec<u8> {
    let mut b = bytes.to_vec();
    // Magic (8 bytes) and format version (4), then the GUID's length (u32) and its bytes.
    let len = u32::from_le_bytes(b[12..16].try_into().unwrap()) as usize;
    for x in &mut b[16..16 + len] {
        if x.is_ascii_hexdigit() {
            *x = if *x == b'0' { b'1' } else { b'0' };
        }
    }
    reseal(&mut b);
    b
}
