//! The bytes of a glTF asset: the GLB container's chunks, and each buffer's data from the BIN
//! chunk, a file beside the `.gltf` or a base64 data URI (docs/gltf.md, "Import").
//!
//! The GLB header and chunk lengths are checked here, before the JSON is parsed, so a
//! truncated file or a chunk that claims more bytes than the file holds is an error naming
//! the file, the offset and both lengths, never a slice out of range.

use std::path::{Path, PathBuf};

use crate::formats::error::FormatError;

const GLB_MAGIC: &[u8; 4] = b"glTF";
const CHUNK_JSON: u32 = 0x4E4F_534A;
const CHUNK_BIN: u32 = 0x004E_4942;
const HEADER_BYTES: usize = 12;
const CHUNK_HEADER_BYTES: usize = 8;

/// A GLB file split into its JSON text and its optional BIN chunk.
pub struct GlbChunks<'a> {
    pub json: &'a [u8],
    pub bin: Option<&'a [u8]>,
}

/// Whether `bytes` start like a GLB container (rather than glTF JSON text).
pub fn is_glb(bytes: &[u8]) -> bool {
    bytes.starts_with(GLB_MAGIC)
}

fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    let word = bytes.get(at..at + 4)?;
    Some(u32::from_le_bytes([word[0], word[1], word[2], word[3]]))
}

/// Splits a GLB file (glTF 2.0 spec, "Binary glTF Layout") into its chunks.
pub fn split_glb<'a>(bytes: &'a [u8], path: &Path) -> Result<GlbChunks<'a>, FormatError> {
    let error = |message: String| FormatError::whole_file(path, message);
    if bytes.len() < HEADER_BYTES {
        return Err(error(format!(
            "truncated GLB: expected a 12-byte header, found {} bytes",
            bytes.len()
        )));
    }
    let version = read_u32(bytes, 4).unwrap_or(0);
    if version != 2 {
        return Err(error(format!(
            "expected GLB version 2 (glTF 2.0), found version {version}"
        )));
    }
    let declared = read_u32(bytes, 8).unwrap_or(0) as usize;
    if declared > bytes.len() {
        return Err(error(format!(
            "truncated GLB: the header declares {declared} bytes, the file holds {}",
            bytes.len()
        )));
    }
    if declared < HEADER_BYTES + CHUNK_HEADER_BYTES {
        return Err(error(format!(
            "expected a GLB length of at least 20 bytes (header and one chunk), found {declared} in the header"
        )));
    }
    let body = &bytes[..declared];
    let mut at = HEADER_BYTES;
    let mut chunks: Vec<(u32, &[u8])> = Vec::new();
    while at < body.len() {
        let (Some(length), Some(kind)) = (read_u32(body, at), read_u32(body, at + 4)) else {
            return Err(error(format!(
                "truncated GLB: a chunk header at byte {at} needs 8 bytes, {} remain",
                body.len() - at
            )));
        };
        let start = at + CHUNK_HEADER_BYTES;
        let end = start
            .checked_add(length as usize)
            .filter(|&e| e <= body.len());
        let Some(end) = end else {
            return Err(error(format!(
                "bad chunk length: chunk {} at byte {at} declares {length} bytes, only {} remain in the file",
                chunks.len(),
                body.len() - start
            )));
        };
        chunks.push((kind, &body[start..end]));
        // Chunks are padded to 4 bytes; a writer that did not pad still ends at `end`.
        at = end.div_ceil(4) * 4;
    }
    let Some(&(CHUNK_JSON, json)) = chunks.first() else {
        return Err(error(
            "expected the first GLB chunk to be JSON (type 0x4E4F534A)".to_string(),
        ));
    };
    let bin = chunks
        .get(1)
        .filter(|(kind, _)| *kind == CHUNK_BIN)
        .map(|&(_, data)| data);
    Ok(GlbChunks { json, bin })
}

/// Where a buffer's bytes come from.
pub enum BufferSource<'a> {
    /// The GLB's BIN chunk (a buffer without a `uri`).
    Bin,
    /// A `uri`: a data URI or a path relative to the asset.
    Uri(&'a str),
}

/// The bytes of one buffer, at least `length` long.
pub fn buffer_bytes(
    source: BufferSource<'_>,
    length: usize,
    index: usize,
    bin: Option<&[u8]>,
    path: &Path,
) -> Result<Vec<u8>, FormatError> {
    let error = |message: String| FormatError::whole_file(path, message);
    let data = match source {
        BufferSource::Bin => bin
            .ok_or_else(|| {
                error(format!(
                    "buffer {index} has no uri and the file has no GLB BIN chunk to hold it"
                ))
            })?
            .to_vec(),
        BufferSource::Uri(uri) if uri.starts_with("data:") => {
            let (_, payload) = uri.split_once(";base64,").ok_or_else(|| {
                error(format!(
                    "buffer {index}: expected a base64 data URI (data:...;base64,...)"
                ))
            })?;
            decode_base64(payload)
                .ok_or_else(|| error(format!("buffer {index}: the data URI is not valid base64")))?
        }
        BufferSource::Uri(uri) => {
            let file = sibling(path, uri);
            std::fs::read(&file).map_err(|e| {
                error(format!(
                    "buffer {index}: cannot read {} ({e}); a .gltf needs the files its buffers name beside it",
                    file.display()
                ))
            })?
        }
    };
    if data.len() < length {
        return Err(error(format!(
            "buffer {index}: expected {length} bytes (its byteLength), found {}",
            data.len()
        )));
    }
    Ok(data)
}

/// A relative URI resolved against the asset's folder, with `%XX` escapes decoded.
pub fn sibling(path: &Path, uri: &str) -> PathBuf {
    let folder = path.parent().unwrap_or(Path::new(""));
    folder.join(percent_decode(uri))
}

fn percent_decode(uri: &str) -> String {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        let hex = bytes
            .get(i + 1..i + 3)
            .and_then(|h| std::str::from_utf8(h).ok())
            .and_then(|h| u8::from_str_radix(h, 16).ok());
        match (bytes[i], hex) {
            (b'%', Some(value)) => {
                out.push(value);
                i += 3;
            }
            (b, _) => {
                out.push(b);
                i += 1;
            }
        }
    }
    String::from_utf8_lossy(&out).into_owned()
}

/// Standard base64 (RFC 4648, `+/`, `=` padding optional); `None` on any other character.
pub fn decode_base64(text: &str) -> Option<Vec<u8>> {
    let value = |c: u8| -> Option<u32> {
        Some(match c {
            b'A'..=b'Z' => c - b'A',
            b'a'..=b'z' => c - b'a' + 26,
            b'0'..=b'9' => c - b'0' + 52,
            b'+' | b'-' => 62,
            b'/' | b'_' => 63,
            _ => return None,
        } as u32)
    };
    let digits: Vec<u8> = text.trim_end_matches('=').bytes().collect();
    let mut out = Vec::with_capacity(digits.len() * 3 / 4);
    for group in digits.chunks(4) {
        if group.len() == 1 {
            return None;
        }
        let mut word = 0u32;
        for (k, &c) in group.iter().enumerate() {
            word |= value(c)? << (18 - 6 * k);
        }
        let bytes = word.to_be_bytes();
        out.extend_from_slice(&bytes[1..group.len()]);
    }
    Some(out)
}

#[cfg(test)]
mod tests {
    use super::{decode_base64, split_glb};
    use std::path::Path;

    #[test]
    fn base64_decodes_the_rfc_4648_examples() {
        // RFC 4648 §10 test vectors.
        for (text, plain) in [
            ("", ""),
            ("Zg==", "f"),
            ("Zm8=", "fo"),
            ("Zm9v", "foo"),
            ("Zm9vYg==", "foob"),
            ("Zm9vYmE=", "fooba"),
            ("Zm9vYmFy", "foobar"),
        ] {
            assert_eq!(decode_base64(text).unwrap(), plain.as_bytes(), "{text}");
        }
        assert!(decode_base64("Zm9v!").is_none());
    }

    #[test]
    fn a_short_glb_header_is_a_truncation_error() {
        let error = split_glb(b"glTF\x02\0\0\0", Path::new("x.glb"))
            .err()
            .unwrap();
        assert!(error.to_string().contains("truncated GLB"), "{error}");
    }
}
