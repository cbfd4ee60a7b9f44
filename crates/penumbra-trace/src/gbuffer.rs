//! `points=gbuffer`: S_l and shadowed irradiance at surface points the GPU G-buffer gives.

use crate::lights::ShadingPoint;
use crate::reference::{Progress, ReferenceScene, ReferenceSettings, TraceError, run_chunked};
use glam::Vec3;
use std::sync::atomic::AtomicBool;

/// Pixels per parallel work item; a cancellation is seen before the next pixel.
const CHUNK: usize = 256;

/// Per-light buffers over the input pixels, in pixel order.
#[derive(Clone, Debug, PartialEq)]
pub struct LightBuffers {
    /// `visibility[l][pixel]`: S_l in [0, 1]; background pixels hold 1.
    pub visibility: Vec<Vec<f32>>,
    /// `visible_area[l][pixel]`: the unoccluded, unweighted fraction of an area light's area
    /// (S_l itself for punctual lights); background pixels hold 1.
    pub visible_area: Vec<Vec<f32>>,
    /// `irradiance[l][pixel]`: shadowed irradiance [W/m²]; background pixels hold 0.
    pub irradiance: Vec<Vec<Vec3>>,
}

/// S_l and E_l for every light at every pixel's point (`None` for the background), in
/// parallel (rayon). Pixel `i` draws from the streams (seed, i, l + 1, 0), so
/// the output depends only on the inputs and the seed. Cost: per pixel and light, one shadow
/// ray for a punctual light, at most `light_samples` for an area light.
pub fn gbuffer_lighting(
    reference: &ReferenceScene,
    points: &[Option<ShadingPoint>],
    settings: &ReferenceSettings,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
) -> Result<LightBuffers, TraceError> {
    let lights = reference.light_count();
    let per_pixel = run_chunked(points.len(), CHUNK, progress, cancel, |i| match points[i] {
        None => vec![(1.0, 1.0, Vec3::ZERO); lights],
        Some(point) => {
            let point = ShadingPoint { ws_normal: point.ws_normal.normalize_or_zero(), ..point };
            (0..lights)
                .map(|l| {
                    let e = reference.estimate_light(l, &point, i as u64, 0, settings);
                    (e.visibility, e.visible_area, e.irradiance)
                })
                .collect()
        }
    })?;
    let mut buffers = LightBuffers {
        visibility: vec![Vec::with_capacity(points.len()); lights],
        visible_area: vec![Vec::with_capacity(points.len()); lights],
        irradiance: vec![Vec::with_capacity(points.len()); lights],
    };
    for pixel in per_pixel {
        for (l, (s, a, e)) in pixel.into_iter().enumerate() {
            buffers.visibility[l].push(s);
            buffers.visible_area[l].push(a);
            buffers.irradiance[l].push(e);
        }
    }
    Ok(buffers)
}
