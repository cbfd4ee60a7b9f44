//! The bytes behind a glTF document: the GLB container's chunks, and each buffer read from the
//! binary chunk, a base64 `data:` URI or a file beside the scene, every declared length checked
//! against the bytes actually there before anything is allocated for it.

use super::Source;
use crate::paths;

fn read_u32(bytes: &[u8], at: usize) -> Option<u32> {
    bytes.get(at..at + 4).map(|b| u32::from_le_bytes([b[0], b[1], b[2], b[3]]))
}

/// One GLB chunk: its 4-byte type and its data.
struct Chunk<'a> {
    kind: &'a [u8],
    data: &'a [u8],
}

/// Takes the next chunk off `rest`, checking its declared length against the bytes left.
fn next_chunk<'a>(rest: &mut &'a [u8]) -> Result<Option<Chunk<'a>>, String> {
    if rest.is_empty() {
        return Ok(None);
    }
    let (Some(length), Some(kind)) = (read_u32(rest, 0), rest.get(4..8)) else {
        return Err("truncated GLB: incomplete chunk header.".to_string());
    };
    let length = length as usize;
    let Some(data) = rest.get(8..8usize.saturating_add(length)) else {
        return Err(format!("truncated GLB: a chunk declares {length} bytes but only {} remain.", rest.len() - 8));
    };
    *rest = &rest[8 + length..];
    Ok(Some(Chunk { kind, data }))
}

/// Splits a GLB file into its JSON chunk and binary chunk (glTF 2.0 §4.4), checking every
/// length against the bytes actually present.
pub(super) fn split_glb(bytes: &[u8]) -> Result<(&[u8], Option<Vec<u8>>), String> {
    let (Some(version), Some(length)) = (read_u32(bytes, 4), read_u32(bytes, 8)) else {
        return Err(format!("truncated GLB: {} bytes, shorter than the 12-byte header.", bytes.len()));
    };
    if version != 2 {
        return Err(format!("GLB container version {version}; only version 2 is supported."));
    }
    let length = length as usize;
    if length > bytes.len() || length < 12 {
        return Err(format!("truncated GLB: the header declares {length} bytes but the file has {}.", bytes.len()));
    }
    let mut rest = &bytes[12..length];
    let json = match next_chunk(&mut rest)? {
        Some(Chunk { kind: b"JSON", data }) => data,
        Some(Chunk { kind, .. }) => {
            return Err(format!("malformed GLB: the first chunk is '{}', not JSON.", String::from_utf8_lossy(kind).escape_debug()));
        }
        None => return Err("malformed GLB: it has no JSON chunk.".to_string()),
    };
    // Chunks of unknown type are skipped (glTF 2.0 §4.4.3.1); the first BIN chunk is the buffer.
    while let Some(chunk) = next_chunk(&mut rest)? {
        if chunk.kind == b"BIN\0" {
            return Ok((json, Some(chunk.data.to_vec())));
        }
    }
    Ok((json, None))
}

/// The file a relative or `file:` URI names, inside the scene's folder unless allowed
/// otherwise; `what` names the reference in errors.
fn uri_path(uri: &str, source: &Source, what: &str) -> Result<std::path::PathBuf, String> {
    let allow = source.options.allow_outside_paths;
    if let Some(absolute) = uri.strip_prefix("file://").or_else(|| uri.strip_prefix("file:")) {
        paths::resolve(source.base_dir, &percent_decode(absolute)?, allow, &format!("{what} URI '{uri}'"))
    } else if uri.contains(':') {
        Err(format!("{what} has URI '{uri}'; only relative paths, file: and data: URIs are supported."))
    } else {
        paths::resolve(source.base_dir, &percent_decode(uri)?, allow, &format!("{what} URI '{uri}'"))
    }
}

/// Images are never read (penumbra ignores textures), but a file that names one outside its
/// folder is refused like a buffer would be.
pub(super) fn check_image_uris(document: &gltf::Document, source: &Source) -> Result<(), String> {
    for image in document.images() {
        if let gltf::image::Source::Uri { uri, .. } = image.source()
            && !uri.starts_with("data:")
        {
            uri_path(uri, source, &format!("image {}", image.index()))?;
        }
    }
    Ok(())
}

/// The first `length` bytes of a base64 `data:` URI, decoding no more of it than that.
fn data_uri_bytes(uri: &str, length: usize, what: &str) -> Result<Vec<u8>, String> {
    let (header, payload) = uri.split_once(',').ok_or_else(|| format!("{what}: a data URI without a ',' before its data."))?;
    if !header.ends_with(";base64") {
        return Err(format!("{what}: only base64 data URIs are supported."));
    }
    // Every 4 base64 characters are 3 bytes: decode just the groups that hold `length` bytes.
    let needed = length.div_ceil(3).saturating_mul(4).min(payload.len());
    let mut bytes = base64::decode(&payload[..needed]).map_err(|e| format!("{what}: bad base64 data URI: {e}."))?;
    if bytes.len() >= length && payload.len() > needed {
        log::warn!("{what}: its data URI holds more than its byteLength of {length} bytes; the rest is ignored.");
    }
    bytes.truncate(length);
    Ok(bytes)
}

/// Reads every buffer: the GLB binary chunk, base64 data URIs and files relative to the glTF,
/// each no longer than its declared `byteLength`.
pub(super) fn read_buffers(document: &gltf::Document, source: &Source, mut blob: Option<Vec<u8>>) -> Result<Vec<Vec<u8>>, String> {
    let mut buffers = Vec::new();
    for buffer in document.buffers() {
        let i = buffer.index();
        let what = format!("buffer {i}");
        let declared = buffer.length();
        let (data, slack) = match buffer.source() {
            // The BIN chunk is padded to 4 bytes (glTF 2.0 §4.4.3.3).
            gltf::buffer::Source::Bin => (blob.take().ok_or_else(|| format!("{what} has no URI and the file has no GLB binary chunk."))?, 3),
            gltf::buffer::Source::Uri(uri) if uri.starts_with("data:") => (data_uri_bytes(uri, declared, &what)?, 0),
            gltf::buffer::Source::Uri(uri) => {
                let file = uri_path(uri, source, &what)?;
                let data = std::fs::read(&file).map_err(|e| format!("{what} refers to '{uri}' ({}), which cannot be read: {e}.", file.display()))?;
                (data, 0)
            }
        };
        if data.len() < declared {
            return Err(format!("{what} has {} bytes but declares a byteLength of {declared}.", data.len()));
        }
        if data.len() > declared + slack {
            log::warn!(
                "{what} has {} bytes but declares a byteLength of {declared} (glTF requires them to agree); reading the first {declared}.",
                data.len()
            );
        }
        let mut data = data;
        data.truncate(declared);
        buffers.push(data);
    }
    Ok(buffers)
}

/// Decodes a URI's `%XX` escapes (RFC 3986 §2.1).
fn percent_decode(uri: &str) -> Result<String, String> {
    let bytes = uri.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let byte = uri.get(i + 1..i + 3).and_then(|hex| u8::from_str_radix(hex, 16).ok());
            out.push(byte.ok_or_else(|| format!("malformed percent escape in URI '{uri}'."))?);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    String::from_utf8(out).map_err(|_| format!("URI '{uri}' does not decode to UTF-8."))
}
