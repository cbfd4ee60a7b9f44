//! Textures as penumbra reads them: decoded 8-bit RGBA images, glTF samplers, and the lookup
//! every CPU consumer shares (the reference's shadow rays, its traced radiance, the bakers).
//!
//! Conventions (glTF 2.0 §3.8, stated once):
//! - Texture coordinate (0, 0) is the image's top-left corner, (1, 1) its bottom-right; the
//!   first row of [`Image::rgba8`] is the image's top row. OBJ's flipped v is undone by its
//!   loader.
//! - Colour channels are sRGB-encoded, alpha is linear. A lookup decodes each texel to linear
//!   before it filters, as a GPU's `*UnormSrgb` formats do.
//! - A ray has no footprint, so the CPU lookup reads level 0 with the sampler's magnification
//!   filter (pbrt's alpha test does the same). The G-buffer's albedo is mip-filtered by the GPU;
//!   its cut-out test, like every shadow, uses this level-0 lookup's rule.

use glam::{Affine2, Vec2, Vec4};
use std::sync::{Arc, OnceLock};

/// A decoded image: `width · height` RGBA texels of 8 bits each, row-major, top row first.
#[derive(Clone, PartialEq)]
pub struct Image {
    /// The glTF image's name or URI, or the OBJ map's file name, for messages.
    pub name: String,
    pub width: u32,
    pub height: u32,
    /// Shared: scenes are cloned (light sets, exports), images are not.
    pub rgba8: Arc<[u8]>,
    /// The alpha every texel has, when they all have the same (every JPEG: 255).
    pub uniform_alpha: Option<u8>,
}

impl std::fmt::Debug for Image {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "Image({:?}, {}x{})", self.name, self.width, self.height)
    }
}

impl Image {
    /// An image from its texels; `rgba8` must hold exactly `4 · width · height` bytes and
    /// both sides must be at least 1.
    pub fn new(name: &str, width: u32, height: u32, rgba8: Vec<u8>) -> Image {
        assert!(width > 0 && height > 0, "image '{name}' has no texels");
        assert_eq!(rgba8.len() as u64, 4 * width as u64 * height as u64, "image '{name}': texel bytes do not match its size");
        let first = rgba8[3];
        let uniform_alpha = rgba8.chunks_exact(4).all(|t| t[3] == first).then_some(first);
        Image { name: name.to_string(), width, height, rgba8: rgba8.into(), uniform_alpha }
    }

    /// Texel (x, y) as linear RGB and alpha.
    pub fn texel(&self, x: u32, y: u32) -> Vec4 {
        let i = 4 * (y as usize * self.width as usize + x as usize);
        let t = &self.rgba8[i..i + 4];
        let lut = srgb_to_linear_table();
        Vec4::new(lut[t[0] as usize], lut[t[1] as usize], lut[t[2] as usize], t[3] as f32 / 255.0)
    }

    /// Texel (x, y)'s alpha alone.
    pub fn texel_alpha(&self, x: u32, y: u32) -> f32 {
        self.rgba8[4 * (y as usize * self.width as usize + x as usize) + 3] as f32 / 255.0
    }
}

/// The sRGB transfer function's inverse for every 8-bit level (IEC 61966-2-1).
pub fn srgb_to_linear_table() -> &'static [f32; 256] {
    static TABLE: OnceLock<[f32; 256]> = OnceLock::new();
    TABLE.get_or_init(|| {
        std::array::from_fn(|i| {
            let c = i as f64 / 255.0;
            (if c <= 0.04045 { c / 12.92 } else { ((c + 0.055) / 1.055).powf(2.4) }) as f32
        })
    })
}

/// A glTF sampler filter.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Filter {
    Nearest,
    #[default]
    Linear,
}

/// A glTF wrap mode, per axis.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Wrap {
    #[default]
    Repeat,
    ClampToEdge,
    MirroredRepeat,
}

/// A glTF sampler. Absent filters default to linear, with trilinear mipmaps (as three.js and
/// Filament do); absent wraps to repeat (glTF 2.0 §5.26).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Sampler {
    pub mag_filter: Filter,
    pub min_filter: Filter,
    /// How mip levels are blended under minification; `None`: level 0 only.
    pub mipmap_filter: Option<Filter>,
    pub wrap_s: Wrap,
    pub wrap_t: Wrap,
}

impl Default for Sampler {
    fn default() -> Self {
        Sampler { mag_filter: Filter::Linear, min_filter: Filter::Linear, mipmap_filter: Some(Filter::Linear), wrap_s: Wrap::Repeat, wrap_t: Wrap::Repeat }
    }
}

/// `i` wrapped into `0..n` by `wrap`: which texel a lookup reads at texel column or row `i`.
pub fn wrap_index(i: i64, n: u32, wrap: Wrap) -> u32 {
    let n = n as i64;
    (match wrap {
        Wrap::Repeat => i.rem_euclid(n),
        Wrap::ClampToEdge => i.clamp(0, n - 1),
        Wrap::MirroredRepeat => {
            let t = i.rem_euclid(2 * n);
            if t >= n { 2 * n - 1 - t } else { t }
        }
    }) as u32
}

/// The texels and weights of a level-0 lookup at `uv` with `filter`: one texel for nearest,
/// the 2 × 2 around the sample point for linear. The GPU's `ray_traced` repeats these
/// operations in this order, so the two agree texel for texel and weight for weight.
fn footprint(image: &Image, sampler: &Sampler, uv: Vec2, filter: Filter) -> ([(u32, u32); 4], [f32; 4], usize) {
    let (w, h) = (image.width, image.height);
    let x = uv.x * w as f32;
    let y = uv.y * h as f32;
    match filter {
        Filter::Nearest => {
            let texel = (wrap_index(x.floor() as i64, w, sampler.wrap_s), wrap_index(y.floor() as i64, h, sampler.wrap_t));
            ([texel; 4], [1.0, 0.0, 0.0, 0.0], 1)
        }
        Filter::Linear => {
            let (x, y) = (x - 0.5, y - 0.5);
            let (x0, y0) = (x.floor(), y.floor());
            let (fx, fy) = (x - x0, y - y0);
            let (x0, y0) = (x0 as i64, y0 as i64);
            let xs = [wrap_index(x0, w, sampler.wrap_s), wrap_index(x0 + 1, w, sampler.wrap_s)];
            let ys = [wrap_index(y0, h, sampler.wrap_t), wrap_index(y0 + 1, h, sampler.wrap_t)];
            let texels = [(xs[0], ys[0]), (xs[1], ys[0]), (xs[0], ys[1]), (xs[1], ys[1])];
            let weights = [(1.0 - fx) * (1.0 - fy), fx * (1.0 - fy), (1.0 - fx) * fy, fx * fy];
            (texels, weights, 4)
        }
    }
}

/// A material's use of a texture: which image, how it is sampled, from which coordinate set,
/// after which transform.
#[derive(Clone, Debug, PartialEq)]
pub struct TextureRef {
    /// Index into [`crate::Scene::images`].
    pub image: usize,
    pub sampler: Sampler,
    /// 0: the mesh's [`crate::Mesh::uvs`] (`TEXCOORD_0`), 1: its `lightmap_uvs` (`TEXCOORD_1`).
    pub tex_coord: u32,
    /// `KHR_texture_transform`: uv' = transform · uv (translation · rotation · scale); the
    /// identity when the file has none.
    pub transform: Affine2,
}

impl TextureRef {
    /// A texture of `image` read through `sampler` from `TEXCOORD_0`, untransformed.
    pub fn new(image: usize, sampler: Sampler) -> TextureRef {
        TextureRef { image, sampler, tex_coord: 0, transform: Affine2::IDENTITY }
    }

    /// Linear RGB and alpha at the (untransformed) coordinates `uv`, level 0 with the
    /// magnification filter.
    pub fn sample(&self, images: &[Image], uv: Vec2) -> Vec4 {
        let image = &images[self.image];
        let (texels, weights, n) = footprint(image, &self.sampler, self.transform.transform_point2(uv), self.sampler.mag_filter);
        (0..n).fold(Vec4::ZERO, |sum, i| sum + weights[i] * image.texel(texels[i].0, texels[i].1))
    }

    /// The alpha alone of [`TextureRef::sample`].
    pub fn sample_alpha(&self, images: &[Image], uv: Vec2) -> f32 {
        let image = &images[self.image];
        if let Some(a) = image.uniform_alpha {
            return a as f32 / 255.0;
        }
        let (texels, weights, n) = footprint(image, &self.sampler, self.transform.transform_point2(uv), self.sampler.mag_filter);
        (0..n).fold(0.0, |sum, i| sum + weights[i] * image.texel_alpha(texels[i].0, texels[i].1))
    }
}

/// How a material's alpha is read (glTF `alphaMode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum AlphaMode {
    /// Alpha is ignored: the surface is opaque.
    #[default]
    Opaque,
    /// A cut-out: opaque where alpha ≥ `alpha_cutoff`, absent elsewhere.
    Mask,
    /// Translucent: it lets 1 − alpha of the light through.
    Blend,
}

/// The transmittance of a surface of `mode` with alpha `alpha` (scalar, colourless): the
/// factor a shadow ray crossing it multiplies S_l by.
pub fn transmittance(mode: AlphaMode, alpha: f32, alpha_cutoff: f32) -> f32 {
    match mode {
        AlphaMode::Opaque => 0.0,
        AlphaMode::Mask => {
            if alpha >= alpha_cutoff {
                0.0
            } else {
                1.0
            }
        }
        AlphaMode::Blend => (1.0 - alpha).clamp(0.0, 1.0),
    }
}

/// Barycentric interpolation at (b1, b2) of a triangle's three values: the one formula every
/// consumer of hit coordinates uses, on the CPU and in `ray_traced`'s WGSL.
pub fn interpolate(values: [Vec2; 3], b1: f32, b2: f32) -> Vec2 {
    values[0] * (1.0 - b1 - b2) + values[1] * b1 + values[2] * b2
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A 2 × 2 image whose texels' red levels are 0, 1, 2, 3 (row-major) and alphas 0, 85,
    /// 170, 255.
    fn ramp() -> Image {
        let texels = (0..4u8).flat_map(|i| [i, 0, 0, 85 * i]).collect();
        Image::new("ramp", 2, 2, texels)
    }

    fn sampler(filter: Filter, wrap: Wrap) -> Sampler {
        Sampler { mag_filter: filter, min_filter: filter, mipmap_filter: None, wrap_s: wrap, wrap_t: wrap }
    }

    #[test]
    fn nearest_reads_the_texel_under_the_point_top_row_first() {
        let images = [ramp()];
        let t = TextureRef::new(0, sampler(Filter::Nearest, Wrap::Repeat));
        assert_eq!(t.sample_alpha(&images, Vec2::new(0.25, 0.25)), 0.0);
        assert_eq!(t.sample_alpha(&images, Vec2::new(0.75, 0.25)), 85.0 / 255.0);
        assert_eq!(t.sample_alpha(&images, Vec2::new(0.25, 0.75)), 170.0 / 255.0);
        assert_eq!(t.sample_alpha(&images, Vec2::new(0.75, 0.75)), 1.0);
    }

    #[test]
    fn wrap_modes_fold_coordinates_as_gltf_says() {
        assert_eq!([-1, 0, 1, 2, 3].map(|i| wrap_index(i, 2, Wrap::Repeat)), [1, 0, 1, 0, 1]);
        assert_eq!([-1, 0, 1, 2, 3].map(|i| wrap_index(i, 2, Wrap::ClampToEdge)), [0, 0, 1, 1, 1]);
        assert_eq!([-2, -1, 0, 1, 2, 3, 4].map(|i| wrap_index(i, 2, Wrap::MirroredRepeat)), [1, 0, 0, 1, 1, 0, 0]);
    }

    #[test]
    fn linear_is_exact_at_texel_centres_and_blends_between() {
        let images = [ramp()];
        let t = TextureRef::new(0, sampler(Filter::Linear, Wrap::ClampToEdge));
        // At a texel centre the weights are 1, 0, 0, 0.
        assert_eq!(t.sample_alpha(&images, Vec2::new(0.25, 0.75)), 170.0 / 255.0);
        // Halfway between all four centres: their mean.
        let centre = t.sample_alpha(&images, Vec2::new(0.5, 0.5));
        assert!((centre - 0.5).abs() < 1e-6, "{centre}");
        // Clamped past the edge: the edge texel.
        assert_eq!(t.sample_alpha(&images, Vec2::new(-3.0, 0.25)), 0.0);
    }

    #[test]
    fn colour_is_decoded_from_srgb_before_it_is_filtered() {
        let image = Image::new("grey", 2, 1, vec![0, 0, 0, 255, 255, 255, 255, 255]);
        let t = TextureRef::new(0, sampler(Filter::Linear, Wrap::ClampToEdge));
        let mid = t.sample(&[image], Vec2::new(0.5, 0.5));
        assert!((mid.x - 0.5).abs() < 1e-6, "{mid}: the mean of linear 0 and 1, not of the codes");
        assert!((srgb_to_linear_table()[188] - 0.5029).abs() < 1e-3);
    }

    #[test]
    fn the_transform_moves_coordinates_before_the_lookup() {
        let images = [ramp()];
        let mut t = TextureRef::new(0, sampler(Filter::Nearest, Wrap::Repeat));
        t.transform = Affine2::from_translation(Vec2::new(0.5, 0.0));
        assert_eq!(t.sample_alpha(&images, Vec2::new(0.25, 0.25)), 85.0 / 255.0);
    }

    #[test]
    fn transmittance_follows_the_alpha_mode() {
        assert_eq!(transmittance(AlphaMode::Opaque, 0.0, 0.5), 0.0);
        assert_eq!(transmittance(AlphaMode::Mask, 0.5, 0.5), 0.0);
        assert_eq!(transmittance(AlphaMode::Mask, 0.49, 0.5), 1.0);
        assert_eq!(transmittance(AlphaMode::Blend, 0.25, 0.5), 0.75);
    }

    #[test]
    fn uniform_alpha_is_found_and_used() {
        assert_eq!(ramp().uniform_alpha, None);
        let jpeg_like = Image::new("opaque", 1, 2, vec![9, 9, 9, 255, 1, 2, 3, 255]);
        assert_eq!(jpeg_like.uniform_alpha, Some(255));
    }
}
