//! The bytes behind a glTF document: the GLB container's chunks, each buffer read from the
//! binary chunk, a base64 `data:` URI or a file beside the scene, every declared length checked
//! against the bytes actually there before anything is allocated for it, and each image's
//! encoded bytes (from a buffer view, a `data:` URI or a file, within the image cap).

use super::Source;
use crate::image_file::{ImageKind, MAX_IMAGE_BYTES};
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

/// Checks every image object before the gltf crate's accessors see it (they panic on an image
/// with neither `uri` nor `bufferView`, or a `bufferView` without `mimeType`), and refuses one
/// whose URI names a file outside the scene's folder, used or not, as a buffer would be.
pub(super) fn check_images(document: &gltf::Document, source: &Source) -> Result<(), String> {
    for (i, image) in document.as_json().images.iter().enumerate() {
        let what = format!("image {i}");
        match (&image.uri, &image.buffer_view) {
            (None, None) => return Err(format!("{what} has neither a uri nor a bufferView; glTF requires one of them.")),
            (Some(_), Some(_)) => return Err(format!("{what} has both a uri and a bufferView; glTF allows only one of them.")),
            (None, Some(_)) if image.mime_type.is_none() => {
                return Err(format!("{what} is stored in a bufferView but has no mimeType, which glTF requires there."));
            }
            (Some(uri), None) if !uri.starts_with("data:") => {
                uri_path(uri, source, &what)?;
            }
            _ => {}
        }
    }
    Ok(())
}

/// An image's encoded bytes and the type its file declares (its `mimeType`, a `data:` URI's
/// media type, or its file name's extension).
pub(super) struct ImageBytes {
    pub bytes: Vec<u8>,
    pub declared: Option<String>,
}

/// Reads image `index`'s encoded bytes from its buffer view, `data:` URI or file; `what` names
/// it in errors. Expects [`check_images`] to have passed.
pub(super) fn image_bytes(document: &gltf::Document, index: usize, buffers: &[Vec<u8>], source: &Source, what: &str) -> Result<ImageBytes, String> {
    let root = document.as_json();
    let image = &root.images[index];
    let mime = image.mime_type.as_ref().map(|m| m.0.clone());
    if let Some(view_index) = &image.buffer_view {
        let view = &root.buffer_views[view_index.value()];
        let (buffer_index, offset, length) = (view.buffer.value(), view.byte_offset.map_or(0, |o| o.0 as usize), view.byte_length.0 as usize);
        let buffer = &buffers[buffer_index];
        let bytes = offset.checked_add(length).and_then(|end| buffer.get(offset..end)).ok_or_else(|| {
            format!(
                "{what}: buffer view {} (offset {offset}, {length} bytes) reaches past the end of buffer {buffer_index} ({} bytes).",
                view_index.value(),
                buffer.len()
            )
        })?;
        return Ok(ImageBytes { bytes: bytes.to_vec(), declared: mime });
    }
    let uri = image.uri.as_deref().ok_or_else(|| format!("{what} has neither a uri nor a bufferView."))?;
    if let Some(rest) = uri.strip_prefix("data:") {
        let media_type = rest.split([';', ',']).next().filter(|t| !t.is_empty()).map(str::to_string);
        let payload = base64_payload(uri, what)?;
        // Checked before decoding, as buffers are: every 4 base64 characters are 3 bytes.
        let decoded_length = payload.len() as u64 / 4 * 3;
        if decoded_length > MAX_IMAGE_BYTES {
            return Err(format!(
                "{what}: its data URI holds about {} MiB, more than penumbra's cap of {} MiB per image.",
                decoded_length >> 20,
                MAX_IMAGE_BYTES >> 20
            ));
        }
        let bytes = base64::decode(payload).map_err(|e| format!("{what}: bad base64 data URI: {e}."))?;
        return Ok(ImageBytes { bytes, declared: mime.or(media_type) });
    }
    let file = uri_path(uri, source, what)?;
    let size = std::fs::metadata(&file).map_err(|e| format!("{what} refers to '{uri}' ({}), which cannot be read: {e}.", file.display()))?.len();
    crate::image_file::check_file_size(size, what)?;
    let bytes = std::fs::read(&file).map_err(|e| format!("{what} refers to '{uri}' ({}), which cannot be read: {e}.", file.display()))?;
    let declared = mime.or_else(|| ImageKind::from_file_name(uri).map(|kind| kind.mime().to_string()));
    Ok(ImageBytes { bytes, declared })
}

/// The base64 data of a `data:` URI.
fn base64_payload<'u>(uri: &'u str, what: &str) -> Result<&'u str, String> {
    let (header, payload) = uri.split_once(',').ok_or_else(|| format!("{what}: a data URI without a ',' before its data."))?;
    if !header.ends_with(";base64") {
        return Err(format!("{what}: only base64 data URIs are supported."));
    }
    Ok(payload)
}

/// The first `length` bytes of a base64 `data:` URI, decoding no more of it than that.
fn data_uri_bytes(uri: &str, length: usize, what: &str) -> Result<Vec<u8>, String> {
    let payload = base64_payload(uri, what)?;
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
