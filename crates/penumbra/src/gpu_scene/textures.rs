//! The scene's images on the GPU and each material's texture binding: group 3 of every pass that
//! draws surfaces with their materials (`common/material.wgsl`: the G-buffer, and the caster
//! passes that alpha-test cut-outs).
//!
//! Each image is an `Rgba8UnormSrgb` texture, so the sampler decodes colour to linear before it
//! filters (as the CPU lookup in `penumbra_scene::texture` does), with its whole mip chain made
//! here: each level's texel is the mean of the 2 × 2 texels under it (the last row or column of
//! an odd level joins its neighbour's), colour averaged in linear light and encoded again,
//! alpha averaged as it is. One chain per image, made once when the scene is uploaded.

use penumbra_gpu::layout;
use penumbra_gpu::wgpu;
use penumbra_gpu::GpuContext;
use penumbra_scene::texture::srgb_to_linear_table;
use penumbra_scene::{Filter, Image, Sampler, Scene, Wrap};
use rayon::prelude::*;

/// The textures of a scene's materials, bound one material at a time.
#[derive(Clone)]
pub struct MaterialTextures {
    /// Group 3: the material's texture (binding 0, filterable float) and its sampler (1).
    pub layout: wgpu::BindGroupLayout,
    /// Per material of the scene: its texture and sampler, or a white texel for a material
    /// without a texture (whose draws never sample it).
    pub groups: Vec<wgpu::BindGroup>,
}

impl MaterialTextures {
    pub fn upload(gpu: &GpuContext, scene: &Scene) -> MaterialTextures {
        let device = &gpu.device;
        let stages = wgpu::ShaderStages::VERTEX_FRAGMENT;
        let layout = layout::bind_group_layout(device, "material textures", &[layout::filterable_texture(0, stages), layout::filtering_sampler(1, stages)]);
        let views: Vec<wgpu::TextureView> = scene.images.iter().map(|image| upload_image(gpu, image)).collect();
        let white = upload_image(gpu, &Image::new("white", 1, 1, vec![255; 4]));
        let mut samplers: Vec<(Sampler, wgpu::Sampler)> = Vec::new();
        let groups = scene
            .materials
            .iter()
            .map(|material| {
                let (view, sampler) = match &material.base_color_texture {
                    Some(texture) => (&views[texture.image], texture.sampler),
                    None => (&white, Sampler::default()),
                };
                let index = match samplers.iter().position(|(s, _)| *s == sampler) {
                    Some(i) => i,
                    None => {
                        samplers.push((sampler, device.create_sampler(&sampler_descriptor(&sampler))));
                        samplers.len() - 1
                    }
                };
                let resources = [wgpu::BindingResource::TextureView(view), wgpu::BindingResource::Sampler(&samplers[index].1)];
                layout::bind_group(device, &format!("material '{}'", material.name), &layout, &resources)
            })
            .collect();
        MaterialTextures { layout, groups }
    }
}

fn filter_mode(filter: Filter) -> wgpu::FilterMode {
    match filter {
        Filter::Nearest => wgpu::FilterMode::Nearest,
        Filter::Linear => wgpu::FilterMode::Linear,
    }
}

fn address_mode(wrap: Wrap) -> wgpu::AddressMode {
    match wrap {
        Wrap::Repeat => wgpu::AddressMode::Repeat,
        Wrap::ClampToEdge => wgpu::AddressMode::ClampToEdge,
        Wrap::MirroredRepeat => wgpu::AddressMode::MirrorRepeat,
    }
}

/// glTF's sampler as wgpu's. Without a mipmap filter only level 0 is read (lod clamped to 0).
fn sampler_descriptor(sampler: &Sampler) -> wgpu::SamplerDescriptor<'static> {
    let (mipmap_filter, lod_max_clamp) = match sampler.mipmap_filter {
        Some(Filter::Nearest) => (wgpu::MipmapFilterMode::Nearest, 32.0),
        Some(Filter::Linear) => (wgpu::MipmapFilterMode::Linear, 32.0),
        None => (wgpu::MipmapFilterMode::Nearest, 0.0),
    };
    wgpu::SamplerDescriptor {
        label: Some("material sampler"),
        address_mode_u: address_mode(sampler.wrap_s),
        address_mode_v: address_mode(sampler.wrap_t),
        mag_filter: filter_mode(sampler.mag_filter),
        min_filter: filter_mode(sampler.min_filter),
        mipmap_filter,
        lod_max_clamp,
        ..Default::default()
    }
}

/// One image with its mip chain, as a sampled texture.
fn upload_image(gpu: &GpuContext, image: &Image) -> wgpu::TextureView {
    let levels = mip_chain(image);
    let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
        label: Some(&image.name),
        size: wgpu::Extent3d { width: image.width, height: image.height, depth_or_array_layers: 1 },
        mip_level_count: levels.len() as u32,
        sample_count: 1,
        dimension: wgpu::TextureDimension::D2,
        format: wgpu::TextureFormat::Rgba8UnormSrgb,
        usage: wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_DST,
        view_formats: &[],
    });
    for (level, (width, height, texels)) in levels.iter().enumerate() {
        gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo { texture: &texture, mip_level: level as u32, origin: wgpu::Origin3d::ZERO, aspect: wgpu::TextureAspect::All },
            texels,
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * width), rows_per_image: Some(*height) },
            wgpu::Extent3d { width: *width, height: *height, depth_or_array_layers: 1 },
        );
    }
    texture.create_view(&Default::default())
}

/// Levels 0, 1, … down to 1 × 1: (width, height, RGBA8 texels). Level 0 is the image's own.
pub fn mip_chain(image: &Image) -> Vec<(u32, u32, Vec<u8>)> {
    let mut levels = vec![(image.width, image.height, image.rgba8.to_vec())];
    while let Some(&(w, h, ref texels)) = levels.last() {
        if w == 1 && h == 1 {
            break;
        }
        let next = half(w, h, texels);
        levels.push(next);
    }
    levels
}

/// The next level of a `w` × `h` level: each texel the mean of the (up to 3 × 3, at an odd
/// level's last row or column) source texels it covers.
fn half(w: u32, h: u32, texels: &[u8]) -> (u32, u32, Vec<u8>) {
    let (nw, nh) = ((w / 2).max(1), (h / 2).max(1));
    let lut = srgb_to_linear_table();
    // Source rows (or columns) texel i of the next level covers: 2i and 2i + 1, and the odd
    // last one with the final texel.
    let span = |i: u32, n: u32, size: u32| -> std::ops::Range<u32> {
        let start = 2 * i;
        let end = if i + 1 == n { size } else { (2 * i + 2).min(size) };
        start..end.max(start + 1)
    };
    let mut out = vec![0u8; 4 * (nw * nh) as usize];
    out.par_chunks_mut(4 * nw as usize).enumerate().for_each(|(y, row)| {
        let ys = span(y as u32, nh, h);
        for x in 0..nw {
            let xs = span(x, nw, w);
            let mut sum = [0f32; 4];
            let mut count = 0.0;
            for sy in ys.clone() {
                for sx in xs.clone() {
                    let t = &texels[4 * (sy * w + sx) as usize..][..4];
                    for c in 0..3 {
                        sum[c] += lut[t[c] as usize];
                    }
                    sum[3] += t[3] as f32;
                    count += 1.0;
                }
            }
            let texel = &mut row[4 * x as usize..][..4];
            for c in 0..3 {
                texel[c] = penumbra_metrics::linear_to_srgb8(sum[c] / count);
            }
            texel[3] = (sum[3] / count).round() as u8;
        }
    });
    (nw, nh, out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_chain_halves_to_one_texel_and_averages_in_linear_light() {
        // Black and white columns: level 1 is linear 0.5, which sRGB encodes as 188.
        let texels: Vec<u8> = (0..4 * 2).flat_map(|i| if i % 2 == 0 { [0, 0, 0, 0] } else { [255, 255, 255, 255] }).collect();
        let chain = mip_chain(&Image::new("stripes", 2, 4, texels));
        let sizes: Vec<(u32, u32)> = chain.iter().map(|(w, h, _)| (*w, *h)).collect();
        assert_eq!(sizes, [(2, 4), (1, 2), (1, 1)]);
        assert_eq!(&chain[1].2[..4], &[188, 188, 188, 128]);
        assert_eq!(chain[2].2, [188, 188, 188, 128]);
    }

    #[test]
    fn an_odd_level_folds_its_last_texels_into_its_neighbours() {
        // 3 × 1 of alphas 0, 0, 255: level 1 is one texel over all three.
        let texels = [0u8, 0, 0, 0, 0, 0, 0, 0, 0, 0, 0, 255].to_vec();
        let chain = mip_chain(&Image::new("odd", 3, 1, texels));
        assert_eq!(chain.len(), 2);
        assert_eq!(chain[1].2[3], 85);
    }
}
