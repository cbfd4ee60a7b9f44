//! Cascaded shadow maps: uniform maps over the practical splits of the visible depth range,
//! texel-snapped and blended.

use super::{Eye, light_from_world, through};
use crate::shadow_map::light_space::{Face, Layout, LightProjection, corners, up_for};
use glam::{Mat4, Vec3};
use penumbra_scene::Bounds;

/// The view depths the cascades split: the visible range, widened to eighth-octave steps so
/// that the splits (and the cascades' sizes) stay put as the camera moves, changing only when
/// the visible range grows or shrinks by 9 %.
pub fn cascade_range(eye: &Eye, bounds: &Bounds) -> (f32, f32) {
    let (near, far) = eye.visible_depths(bounds).unwrap_or((eye.near(), eye.near() * 2.0));
    (eighth_octave(near, f32::floor), eighth_octave(far, f32::ceil))
}

/// `x` rounded (by `round`, floor or ceil) to a power of 2^(1/8).
fn eighth_octave(x: f32, round: fn(f32) -> f32) -> f32 {
    (round(8.0 * x.log2()) / 8.0).exp2()
}

/// The practical split scheme (Zhang et al. 06): split i of `count` over [near, far] at
/// λ · near (far/near)^(i/count) + (1 − λ) (near + (far − near) i/count).
pub fn practical_splits(near: f32, far: f32, count: usize, lambda: f32) -> Vec<f32> {
    (0..=count)
        .map(|i| {
            let s = i as f32 / count as f32;
            lambda * near * (far / near).powf(s) + (1.0 - lambda) * (near + (far - near) * s)
        })
        .collect()
}

/// Cascades: `count` uniform maps over the practical splits of the visible depth range. Each
/// is fitted to the bounding sphere of its frustum slice (a size that does not change as the
/// camera turns) in a light basis that does not follow the camera, and its centre snapped to
/// whole texels, so a static shadow's texels stay put while the camera moves. Each slice
/// starts early by the previous one's blend band, where the lookup fades between them.
#[allow(clippy::too_many_arguments)]
pub fn cascades(ws_direction: Vec3, eye: &Eye, bounds: &Bounds, size: u32, margin: f32, pancake: bool, count: usize, lambda: f32) -> LightProjection {
    let (near, far) = cascade_range(eye, bounds);
    let splits = practical_splits(near, far, count, lambda);
    let light = light_from_world(ws_direction, up_for(ws_direction));
    let scene_ls: Vec<Vec3> = through(light, &corners(bounds));
    let (scene_z_min, scene_z_max) = scene_ls.iter().fold((f32::MAX, f32::MIN), |(a, b), p| (a.min(p.z), b.max(p.z)));
    let mut faces = Vec::new();
    let mut ends = [0.0f32; 4];
    for i in 0..count {
        let band = if i > 0 { crate::shadow_map::gpu::CASCADE_BLEND * (splits[i] - splits[i - 1]) } else { 0.0 };
        let slice = eye.slice_corners((splits[i] - band).max(near), splits[i + 1]);
        // The bounding sphere: centred on the centroid, which lies on the view axis.
        let centre = slice.iter().copied().sum::<Vec3>() / 8.0;
        let radius = slice.iter().map(|&c| (c - centre).length()).fold(0.0, f32::max);
        let half = radius * (1.0 + 2.0 * margin / size as f32);
        let texel = 2.0 * half / size as f32;
        let c = light.transform_point3(centre);
        let snapped = (c.truncate() / texel).floor() * texel;
        // Depth: the receivers in the sphere (the scene's extent there), and with pancaking
        // nothing nearer the light; otherwise up to the scene's end toward the light.
        let z_max = if pancake { (c.z + radius).min(scene_z_max) } else { scene_z_max };
        let z_min = (c.z - radius).max(scene_z_min).min(z_max - 1e-3);
        let pad = 1e-3 * (z_max - z_min);
        let clip_from_light = Mat4::orthographic_rh(snapped.x - half, snapped.x + half, snapped.y - half, snapped.y + half, -(z_min - pad), -(z_max + pad));
        faces.push(Face { clip_from_world: clip_from_light * light });
        ends[i] = splits[i + 1];
    }
    LightProjection::directional(faces, Layout::Cascades, ws_direction, bounds, ends)
}
