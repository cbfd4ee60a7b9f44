//! PNG and JPEG files decoded to 8-bit RGBA texels for [`crate::texture::Image`], the one
//! decoder the glTF and OBJ loaders share.
//!
//! An image's declared size is checked against [`MAX_IMAGE_SIDE`] and [`MAX_IMAGE_BYTES`] from
//! its header, before anything is allocated for its texels, and the decoder runs under the same
//! caps (`image::Limits`), so a 100 000² header or a deflate bomb is an error, never an
//! allocation; a JPEG must reach its end-of-image marker (the decoder would fill a truncated
//! scan with grey). Colour values are kept as the file stores them (sRGB-encoded, as glTF says);
//! 16-bit channels are rounded to 8 bits, grey is copied to red, green and blue, and a file
//! without alpha gets alpha 255.

use std::io::Cursor;

use image::{DynamicImage, ImageDecoder, ImageFormat, ImageReader, Limits};

use crate::obj_load::sentence;

/// The widest and tallest image penumbra decodes: the largest 2D texture most GPUs take.
pub const MAX_IMAGE_SIDE: u32 = 16_384;
/// The most bytes one decoded image may take, at 4 bytes a texel (RGBA8) or in the decoder's
/// own format where that is larger (16-bit channels): 256 MiB, an 8192² RGBA8 image.
pub const MAX_IMAGE_BYTES: u64 = 256 << 20;

/// The image file formats penumbra decodes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ImageKind {
    Png,
    Jpeg,
}

impl ImageKind {
    /// The format a file's first bytes announce (its signature), if penumbra decodes it.
    pub fn sniff(bytes: &[u8]) -> Option<ImageKind> {
        if bytes.starts_with(b"\x89PNG\r\n\x1a\n") {
            Some(ImageKind::Png)
        } else if bytes.starts_with(&[0xFF, 0xD8, 0xFF]) {
            Some(ImageKind::Jpeg)
        } else {
            None
        }
    }

    /// The format a MIME type names (glTF `mimeType`, a `data:` URI's header).
    pub fn from_mime(mime: &str) -> Option<ImageKind> {
        match mime.trim().to_ascii_lowercase().as_str() {
            "image/png" => Some(ImageKind::Png),
            "image/jpeg" | "image/jpg" => Some(ImageKind::Jpeg),
            _ => None,
        }
    }

    /// The format a file name's extension names.
    pub fn from_file_name(name: &str) -> Option<ImageKind> {
        let extension = name.rsplit_once('.')?.1.to_ascii_lowercase();
        match extension.as_str() {
            "png" => Some(ImageKind::Png),
            "jpg" | "jpeg" => Some(ImageKind::Jpeg),
            _ => None,
        }
    }

    /// The MIME type glTF names the format by.
    pub fn mime(self) -> &'static str {
        match self {
            ImageKind::Png => "image/png",
            ImageKind::Jpeg => "image/jpeg",
        }
    }

    /// The format's usual name, for messages.
    pub fn name(self) -> &'static str {
        match self {
            ImageKind::Png => "PNG",
            ImageKind::Jpeg => "JPEG",
        }
    }

    fn format(self) -> ImageFormat {
        match self {
            ImageKind::Png => ImageFormat::Png,
            ImageKind::Jpeg => ImageFormat::Jpeg,
        }
    }
}

/// A decoded image file.
pub struct Decoded {
    pub width: u32,
    pub height: u32,
    /// `4 · width · height` bytes, top row first.
    pub rgba8: Vec<u8>,
    /// Whether the file has an alpha channel (or PNG transparency), not just alpha 255.
    pub has_alpha: bool,
}

/// Refuses an image file of `size` bytes above [`MAX_IMAGE_BYTES`] before it is read (a PNG or
/// JPEG is smaller than its texels, whose cap this is).
pub(crate) fn check_file_size(size: u64, what: &str) -> Result<(), String> {
    if size > MAX_IMAGE_BYTES {
        return Err(format!("{what}: its file has {} MiB, more than penumbra's cap of {} MiB per image.", size >> 20, MAX_IMAGE_BYTES >> 20));
    }
    Ok(())
}

/// Decodes `bytes` as `kind`; `what` names the image in errors ("image 2 ('bark.png')"). The
/// loaders' one way from a file's bytes to texels (public for the `image` fuzz target). A panic
/// inside the decoders is an error too ([`contained`]).
pub fn decode(bytes: &[u8], kind: ImageKind, what: &str) -> Result<Decoded, String> {
    let format = kind.name();
    contained(|| decode_unguarded(bytes, kind, what))
        .unwrap_or_else(|panic| Err(format!("{what}: its {format} data broke the decoder ({panic}); the file is damaged or uses a form penumbra's decoder mishandles.")))
}

thread_local! {
    /// Set while this thread runs a decoder under [`contained`]: its panic is reported as an
    /// error, not printed.
    static CONTAINING: std::cell::Cell<bool> = const { std::cell::Cell::new(false) };
}

/// Runs `decode`, a third-party decoder, returning its panic's message as an error instead of
/// unwinding. The `image` fuzz target found zune-jpeg 0.5.15 (image's JPEG decoder) asserting
/// on some progressive JPEGs with 2 × 2 chroma subsampling (its AVX2 upsampler,
/// `upsample_hv_avx2`); a file from the internet must not end penumbra with a panic. The panic
/// hook is wrapped once so that a contained panic prints nothing (stderr holds penumbra's own
/// lines); every other panic goes to the previous hook as before. (A build with `panic =
/// "abort"` cannot contain it.)
fn contained<T>(decode: impl FnOnce() -> T) -> Result<T, String> {
    static QUIET_HOOK: std::sync::Once = std::sync::Once::new();
    QUIET_HOOK.call_once(|| {
        let previous = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            if !CONTAINING.with(std::cell::Cell::get) {
                previous(info);
            }
        }));
    });
    CONTAINING.with(|c| c.set(true));
    let out = std::panic::catch_unwind(std::panic::AssertUnwindSafe(decode));
    CONTAINING.with(|c| c.set(false));
    out.map_err(|payload| {
        let text = payload.downcast_ref::<&str>().map(|s| s.to_string()).or_else(|| payload.downcast_ref::<String>().cloned());
        text.map_or_else(|| "a panic".to_string(), |t| sentence(&t).trim_end_matches('.').to_string())
    })
}

fn decode_unguarded(bytes: &[u8], kind: ImageKind, what: &str) -> Result<Decoded, String> {
    let format = kind.name();
    let mut reader = ImageReader::with_format(Cursor::new(bytes), kind.format());
    // The header is read under the allocation cap alone, so that a too-large size is reported
    // with penumbra's cap rather than as the decoder's generic limit error.
    let mut header_limits = Limits::default();
    header_limits.max_alloc = Some(MAX_IMAGE_BYTES);
    reader.limits(header_limits);
    // The decoders' messages may span lines; an error is one line.
    let mut decoder = reader.into_decoder().map_err(|e| format!("{what}: cannot read its {format} header: {}", sentence(&e.to_string())))?;
    let (width, height) = decoder.dimensions();
    if width == 0 || height == 0 {
        return Err(format!("{what}: its {format} header declares {width} × {height} texels; an image needs at least one."));
    }
    if width > MAX_IMAGE_SIDE || height > MAX_IMAGE_SIDE {
        return Err(format!(
            "{what}: its {format} header declares {width} × {height} texels, more than penumbra's cap of {MAX_IMAGE_SIDE} on a side."
        ));
    }
    let bytes_needed = (4 * u64::from(width) * u64::from(height)).max(decoder.total_bytes());
    if bytes_needed > MAX_IMAGE_BYTES {
        return Err(format!(
            "{what}: its {format} header declares {width} × {height} texels, {} MiB decoded, more than penumbra's cap of {} MiB per image.",
            bytes_needed.div_ceil(1 << 20),
            MAX_IMAGE_BYTES >> 20
        ));
    }
    if kind == ImageKind::Jpeg && !jpeg_reaches_its_end(bytes) {
        return Err(format!("{what}: its JPEG data stops before the end-of-image marker; the file is truncated or damaged."));
    }
    let mut limits = Limits::default();
    limits.max_image_width = Some(MAX_IMAGE_SIDE);
    limits.max_image_height = Some(MAX_IMAGE_SIDE);
    limits.max_alloc = Some(MAX_IMAGE_BYTES);
    let cannot_decode = |e: image::ImageError| format!("{what}: cannot decode its {format} data: {}", sentence(&e.to_string()));
    decoder.set_limits(limits).map_err(cannot_decode)?;
    let has_alpha = decoder.color_type().has_alpha();
    let image = DynamicImage::from_decoder(decoder).map_err(cannot_decode)?;
    Ok(Decoded { width, height, rgba8: image.into_rgba8().into_raw(), has_alpha })
}

/// Whether a JPEG's marker segments and entropy-coded scans run on to its end-of-image marker
/// (ITU T.81 §B.2): the decoder fills a scan cut short with grey rather than fail.
fn jpeg_reaches_its_end(bytes: &[u8]) -> bool {
    // After the start-of-image marker.
    let mut i = 2;
    while i + 1 < bytes.len() {
        if bytes[i] != 0xFF {
            return false;
        }
        let marker = bytes[i + 1];
        match marker {
            0xD9 => return true,
            // A fill byte before a marker.
            0xFF => i += 1,
            // Markers without a length: TEM and the restart markers.
            0x01 | 0xD0..=0xD7 => i += 2,
            _ => {
                let Some(length) = bytes.get(i + 2..i + 4).map(|b| usize::from(u16::from_be_bytes([b[0], b[1]]))) else { return false };
                i += 2 + length;
                if marker == 0xDA {
                    // A scan's data runs to the next marker that is neither a stuffed 0xFF00 nor a restart.
                    while i + 1 < bytes.len() && !(bytes[i] == 0xFF && bytes[i + 1] != 0x00 && !(0xD0..=0xD7).contains(&bytes[i + 1])) {
                        i += 1;
                    }
                }
            }
        }
    }
    false
}

/// `rgba8` (4 bytes a texel, `width · height` texels) as a PNG file: RGB when every alpha is
/// 255, so that a JPEG's texels do not grow by a quarter, RGBA otherwise. Decoding it gives
/// back the same bytes.
pub(crate) fn encode_png(width: u32, height: u32, rgba8: &[u8], opaque: bool) -> Result<Vec<u8>, String> {
    use image::ImageEncoder;
    let mut out = Vec::new();
    let encoder = image::codecs::png::PngEncoder::new(&mut out);
    let result = if opaque {
        let rgb: Vec<u8> = rgba8.chunks_exact(4).flat_map(|t| [t[0], t[1], t[2]]).collect();
        encoder.write_image(&rgb, width, height, image::ExtendedColorType::Rgb8)
    } else {
        encoder.write_image(rgba8, width, height, image::ExtendedColorType::Rgba8)
    };
    result.map_err(|e| format!("cannot encode a {width} × {height} PNG: {e}"))?;
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn png(width: u32, height: u32, color: image::ExtendedColorType, texels: &[u8]) -> Vec<u8> {
        use image::ImageEncoder;
        let mut out = Vec::new();
        image::codecs::png::PngEncoder::new(&mut out).write_image(texels, width, height, color).unwrap();
        out
    }

    #[test]
    fn grey_and_16_bit_files_become_rgba8() {
        let grey = decode(&png(2, 1, image::ExtendedColorType::L8, &[10, 200]), ImageKind::Png, "g").unwrap();
        assert_eq!((grey.rgba8, grey.has_alpha), (vec![10, 10, 10, 255, 200, 200, 200, 255], false));
        let la = decode(&png(1, 1, image::ExtendedColorType::La8, &[7, 99]), ImageKind::Png, "la").unwrap();
        assert_eq!((la.rgba8, la.has_alpha), (vec![7, 7, 7, 99], true));
        // 16-bit samples (the encoder takes them in native byte order) 0x1234 and 0xFFFF round
        // to 0x12 and 0xFF.
        let wide: Vec<u8> = [0x1234u16, 0xFFFF, 0x0000].iter().flat_map(|v| v.to_ne_bytes()).collect();
        let rgb16 = decode(&png(1, 1, image::ExtendedColorType::Rgb16, &wide), ImageKind::Png, "w").unwrap();
        assert_eq!(rgb16.rgba8, vec![0x12, 0xFF, 0x00, 255]);
    }

    #[test]
    fn encoded_pngs_decode_to_the_same_texels() {
        let texels: Vec<u8> = (0..4 * 6).map(|i| (i * 37 % 256) as u8).collect();
        let back = decode(&encode_png(3, 2, &texels, false).unwrap(), ImageKind::Png, "t").unwrap();
        assert_eq!(back.rgba8, texels);
        let opaque: Vec<u8> = texels.chunks(4).flat_map(|t| [t[0], t[1], t[2], 255]).collect();
        let back = decode(&encode_png(3, 2, &opaque, true).unwrap(), ImageKind::Png, "t").unwrap();
        assert_eq!((back.rgba8, back.has_alpha), (opaque, false));
    }

    #[test]
    fn a_jpeg_must_reach_its_end_of_image_marker() {
        use image::ImageEncoder;
        let mut jpeg = Vec::new();
        let texels: Vec<u8> = (0..16 * 16 * 3).map(|i| (i * 11 % 256) as u8).collect();
        image::codecs::jpeg::JpegEncoder::new(&mut jpeg).write_image(&texels, 16, 16, image::ExtendedColorType::Rgb8).unwrap();
        assert!(jpeg_reaches_its_end(&jpeg));
        // Trailing bytes after the marker are no harm.
        assert!(jpeg_reaches_its_end(&[jpeg.as_slice(), b"trailer"].concat()));
        for cut in [jpeg.len() - 2, jpeg.len() - 10, jpeg.len() / 2, 4] {
            assert!(!jpeg_reaches_its_end(&jpeg[..cut]), "cut at {cut} of {}", jpeg.len());
        }
        assert!(decode(&jpeg, ImageKind::Jpeg, "j").is_ok());
    }

    #[test]
    fn formats_are_named_by_signature_mime_type_and_extension() {
        assert_eq!(ImageKind::sniff(&png(1, 1, image::ExtendedColorType::L8, &[0])), Some(ImageKind::Png));
        assert_eq!(ImageKind::sniff(&[0xFF, 0xD8, 0xFF, 0xE0]), Some(ImageKind::Jpeg));
        assert_eq!(ImageKind::sniff(b"RIFF\0\0\0\0WEBP"), None);
        assert_eq!(ImageKind::from_mime("image/jpeg"), Some(ImageKind::Jpeg));
        assert_eq!(ImageKind::from_mime("image/ktx2"), None);
        assert_eq!(ImageKind::from_file_name("textures/Leaf.PNG"), Some(ImageKind::Png));
        assert_eq!(ImageKind::from_file_name("bark.tga"), None);
    }
}
