//! The GLB container (glTF 2.0 §4.4): a 12-byte header, then a JSON chunk and a binary chunk,
//! each an 8-byte chunk header followed by its data padded to a multiple of 4 bytes (JSON with
//! spaces, the binary chunk with zeros). `gltf-json` serialises the document; the container
//! is left to the caller.

/// `glTF` read as a little-endian u32.
pub const MAGIC: u32 = 0x4654_6C67;
/// The container version glTF 2.0 defines.
pub const VERSION: u32 = 2;
/// `JSON` read as a little-endian u32.
pub const CHUNK_JSON: u32 = 0x4E4F_534A;
/// `BIN\0` read as a little-endian u32.
pub const CHUNK_BIN: u32 = 0x004E_4942;

/// `len` rounded up to the chunks' 4-byte alignment.
pub fn padded_len(len: usize) -> usize {
    len.div_ceil(4) * 4
}

/// The GLB file of a serialised document and its binary buffer; `None` when the file would
/// not fit the container's 32-bit length field.
pub fn glb_bytes(json: &[u8], bin: &[u8]) -> Option<Vec<u8>> {
    let json_len = padded_len(json.len());
    let bin_len = padded_len(bin.len());
    let bin_chunk = if bin.is_empty() { 0 } else { 8 + bin_len };
    let total = 12 + 8 + json_len + bin_chunk;
    let total32 = u32::try_from(total).ok()?;
    let mut out = Vec::with_capacity(total);
    for word in [MAGIC, VERSION, total32, json_len as u32, CHUNK_JSON] {
        out.extend_from_slice(&word.to_le_bytes());
    }
    out.extend_from_slice(json);
    out.resize(12 + 8 + json_len, b' ');
    if !bin.is_empty() {
        for word in [bin_len as u32, CHUNK_BIN] {
            out.extend_from_slice(&word.to_le_bytes());
        }
        out.extend_from_slice(bin);
        out.resize(total, 0);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::glb_bytes;

    fn word(bytes: &[u8], at: usize) -> u32 {
        u32::from_le_bytes(bytes[at..at + 4].try_into().unwrap())
    }

    #[test]
    fn chunks_are_padded_to_four_bytes_with_spaces_and_zeros() {
        // 5 bytes of JSON pad to 8, 3 bytes of binary to 4: 12 + (8 + 8) + (8 + 4) = 40.
        let glb = glb_bytes(b"{\"a\"}", &[1, 2, 3]).unwrap();
        assert_eq!(glb.len(), 40);
        assert_eq!(&glb[0..4], b"glTF");
        assert_eq!(word(&glb, 4), 2);
        assert_eq!(word(&glb, 8), 40);
        assert_eq!(word(&glb, 12), 8);
        assert_eq!(&glb[16..20], b"JSON");
        assert_eq!(&glb[20..28], b"{\"a\"}   ");
        assert_eq!(word(&glb, 28), 4);
        assert_eq!(&glb[32..36], b"BIN\0");
        assert_eq!(&glb[36..40], &[1, 2, 3, 0]);
    }

    #[test]
    fn an_empty_buffer_writes_no_binary_chunk() {
        let glb = glb_bytes(b"{}", &[]).unwrap();
        assert_eq!(glb.len(), 12 + 8 + 4);
        assert_eq!(&glb[20..24], b"{}  ");
    }
}
