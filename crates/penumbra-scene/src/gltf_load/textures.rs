//! Materials' base color textures: each glTF texture a material's `baseColorTexture` names
//! becomes a [`TextureRef`] (its image, sampler, coordinate set and `KHR_texture_transform`).
//! Images are decoded once, on first use, and shared by every texture that names them; images
//! no material uses are never read. A texture penumbra cannot read (an image format it does not
//! decode, a `KHR_texture_basisu`-only source, a coordinate set above 1) leaves its material
//! with its factors and a warning; a damaged PNG or JPEG is an error naming the image.

use glam::{Affine2, Vec2};
use gltf::texture::{MagFilter, MinFilter, WrappingMode};

use super::Source;
use super::container::{self, ImageBytes};
use crate::image_file::{self, ImageKind};
use crate::texture::{Filter, Image, Sampler, TextureRef, Wrap};

/// `image 3 ('bark')`, or `image 3` for an unnamed element.
fn label(kind: &str, index: usize, name: Option<&str>) -> String {
    match name {
        Some(name) => format!("{kind} {index} ('{name}')"),
        None => format!("{kind} {index}"),
    }
}

/// What a glTF image became, decided on its first use.
#[derive(Clone)]
enum Loaded {
    /// Index into the scene's images.
    Image(usize),
    /// A format penumbra does not decode: why, for the warning.
    Unsupported(String),
}

/// The scene's images as the materials' textures ask for them.
pub(super) struct Textures<'a> {
    document: &'a gltf::Document,
    buffers: &'a [Vec<u8>],
    source: &'a Source<'a>,
    images: Vec<Image>,
    /// Per glTF image, once read.
    decoded: Vec<Option<Loaded>>,
}

impl<'a> Textures<'a> {
    pub(super) fn new(document: &'a gltf::Document, buffers: &'a [Vec<u8>], source: &'a Source<'a>) -> Self {
        Textures { document, buffers, source, images: Vec::new(), decoded: vec![None; document.images().len()] }
    }

    /// The decoded images, indexed by the [`TextureRef`]s handed out.
    pub(super) fn into_images(self) -> Vec<Image> {
        self.images
    }

    /// The base color texture of `material` (named `what` in messages), or `None` when it has
    /// none or one penumbra cannot read (with a warning naming the texture and the factor used).
    pub(super) fn base_color(&mut self, material: &gltf::Material, what: &str) -> Result<Option<TextureRef>, String> {
        let pbr = material.pbr_metallic_roughness();
        let Some(info) = pbr.base_color_texture() else { return Ok(None) };
        let texture = info.texture();
        let texture_label = label("texture", texture.index(), texture.name());
        let fallback = |why: String| {
            let [r, g, b, a] = pbr.base_color_factor();
            log::warn!("{what}: its base color {texture_label} {why}; it uses its baseColorFactor ({r}, {g}, {b}, {a}) alone.");
            Ok(None)
        };
        let Some(image) = texture.source() else {
            let extensions: Vec<&str> = texture.extensions().into_iter().flat_map(|e| e.keys()).map(String::as_str).collect();
            let only = if extensions.is_empty() { "no image".to_string() } else { format!("only {}", extensions.join(", ")) };
            return fallback(format!("has no PNG or JPEG source ({only})"));
        };
        let transform = info.texture_transform();
        let tex_coord = transform.as_ref().and_then(|t| t.tex_coord()).unwrap_or(info.tex_coord());
        if tex_coord > 1 {
            return fallback(format!("reads TEXCOORD_{tex_coord}; penumbra reads sets 0 and 1"));
        }
        let image = match self.image(image.index())? {
            Loaded::Image(i) => i,
            Loaded::Unsupported(why) => return fallback(why),
        };
        Ok(Some(TextureRef {
            image,
            sampler: sampler(&texture.sampler()),
            tex_coord,
            transform: transform.map_or(Affine2::IDENTITY, |t| texture_transform(t.offset(), t.rotation(), t.scale())),
        }))
    }

    /// glTF image `index`, decoded on its first use.
    fn image(&mut self, index: usize) -> Result<Loaded, String> {
        if let Some(decoded) = &self.decoded[index] {
            return Ok(decoded.clone());
        }
        let json = &self.document.as_json().images[index];
        let name = json.name.clone().or_else(|| json.uri.clone().filter(|uri| !uri.starts_with("data:")));
        let what = label("image", index, name.as_deref());
        let ImageBytes { bytes, declared } = container::image_bytes(self.document, index, self.buffers, self.source, &what)?;
        let declared_kind = declared.as_deref().and_then(ImageKind::from_mime);
        let decoded = match (ImageKind::sniff(&bytes), declared_kind) {
            (Some(kind), _) => {
                if declared_kind.is_some_and(|d| d != kind) {
                    log::warn!("{what} is declared {} but holds a {} file; it is decoded as what it holds.", declared.unwrap_or_default(), kind.name());
                }
                let file = image_file::decode(&bytes, kind, &what)?;
                let name = name.unwrap_or_else(|| format!("image {index}"));
                self.images.push(Image::new(&name, file.width, file.height, file.rgba8));
                Loaded::Image(self.images.len() - 1)
            }
            (None, Some(kind)) => {
                return Err(format!("{what} is declared {} but its bytes are not a {} file.", kind.mime(), kind.name()));
            }
            (None, None) => {
                let format = declared.map_or_else(|| "of an unrecognised format".to_string(), |d| format!("declared '{d}'"));
                Loaded::Unsupported(format!("has {what}, {format}, which penumbra does not decode (it reads PNG and JPEG)"))
            }
        };
        self.decoded[index] = Some(decoded.clone());
        Ok(decoded)
    }
}

/// One warning per file naming the material texture slots penumbra does not read.
pub(super) fn warn_ignored_slots(document: &gltf::Document) {
    let mut kinds = Vec::new();
    for material in document.materials() {
        let slots = [
            ("normal", material.normal_texture().is_some()),
            ("occlusion", material.occlusion_texture().is_some()),
            ("emissive", material.emissive_texture().is_some()),
            ("metallicRoughness", material.pbr_metallic_roughness().metallic_roughness_texture().is_some()),
        ];
        for (kind, present) in slots {
            if present && !kinds.contains(&kind) {
                kinds.push(kind);
            }
        }
    }
    if !kinds.is_empty() {
        log::warn!("the glTF file has {} textures; penumbra reads baseColorTexture only and ignores them.", kinds.join(", "));
    }
}

/// A glTF sampler; absent filters and wraps take [`Sampler::default`]'s.
fn sampler(json: &gltf::texture::Sampler) -> Sampler {
    let default = Sampler::default();
    let mag_filter = match json.mag_filter() {
        Some(MagFilter::Nearest) => Filter::Nearest,
        Some(MagFilter::Linear) => Filter::Linear,
        None => default.mag_filter,
    };
    let (min_filter, mipmap_filter) = match json.min_filter() {
        Some(MinFilter::Nearest) => (Filter::Nearest, None),
        Some(MinFilter::Linear) => (Filter::Linear, None),
        Some(MinFilter::NearestMipmapNearest) => (Filter::Nearest, Some(Filter::Nearest)),
        Some(MinFilter::LinearMipmapNearest) => (Filter::Linear, Some(Filter::Nearest)),
        Some(MinFilter::NearestMipmapLinear) => (Filter::Nearest, Some(Filter::Linear)),
        Some(MinFilter::LinearMipmapLinear) => (Filter::Linear, Some(Filter::Linear)),
        None => (default.min_filter, default.mipmap_filter),
    };
    let wrap = |mode: WrappingMode| match mode {
        WrappingMode::Repeat => Wrap::Repeat,
        WrappingMode::ClampToEdge => Wrap::ClampToEdge,
        WrappingMode::MirroredRepeat => Wrap::MirroredRepeat,
    };
    Sampler { mag_filter, min_filter, mipmap_filter, wrap_s: wrap(json.wrap_s()), wrap_t: wrap(json.wrap_t()) }
}

/// `KHR_texture_transform`'s uv' = T(offset) · R(rotation) · S(scale) · uv. Its rotation
/// matrix has rows (cos r, sin r) and (−sin r, cos r): glam's rotation by −r.
pub(crate) fn texture_transform(offset: [f32; 2], rotation: f32, scale: [f32; 2]) -> Affine2 {
    Affine2::from_scale_angle_translation(Vec2::from(scale), -rotation, Vec2::from(offset))
}
