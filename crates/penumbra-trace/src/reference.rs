//! What both reference modes share: the scene with its BVH and prepared lights, the settings,
//! progress reporting and cancellation.

use crate::bvh::{Bvh, Ray};
use crate::emitter_points::{EmitterPoint, PointPattern, emitter_points};
use crate::lights::{LightEstimate, PreparedLight, ShadingPoint};
use crate::offset::RayOffset;
use crate::rng::Pcg32;
use crate::sampling::Strata;
use crate::transmittance::{Casters, Occluders};
use glam::Vec3;
use penumbra_scene::Scene;
use rayon::prelude::*;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

#[derive(Debug, thiserror::Error, PartialEq, Eq)]
pub enum TraceError {
    #[error("cancelled")]
    Cancelled,
    #[error("invalid reference input: {0}")]
    Invalid(String),
}

/// Sampling settings shared by both modes.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct ReferenceSettings {
    /// Emitter samples per area light and surface point (N); a perfect square stratifies fully.
    pub light_samples: u32,
    /// Seed of every random stream: the same seed gives bit-identical output.
    pub seed: u64,
}

/// The `reference` technique's defaults (its `light_samples` parameter, tested to agree).
impl Default for ReferenceSettings {
    fn default() -> Self {
        ReferenceSettings { light_samples: 256, seed: 0 }
    }
}

/// The stream slot of a pixel's strata shuffle (no camera sample index reaches it).
const STRATA_SAMPLE: u64 = u64::MAX;

/// Work done so far, in the mode's units (pixels for both modes).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Progress {
    pub done: usize,
    pub total: usize,
}

/// A scene ready to be traced: its BVH, casters, prepared lights and ray-offset rule.
pub struct ReferenceScene<'a> {
    pub scene: &'a Scene,
    pub bvh: Bvh,
    casters: Casters,
    lights: Vec<PreparedLight>,
    offset: RayOffset,
    /// Per light, the fixed emitter points it is traced to instead of random samples
    /// ([`ReferenceScene::with_fixed_points`]); empty for punctual lights and by default.
    fixed_points: Vec<Vec<EmitterPoint>>,
}

impl<'a> ReferenceScene<'a> {
    /// Builds the BVH over every mesh (emitters included), finds how each mesh casts
    /// ([`Casters`]) and prepares the lights.
    pub fn new(scene: &'a Scene) -> Result<Self, TraceError> {
        let casters = Casters::new(scene)?;
        let bvh = Bvh::build(scene)?;
        let b = bvh.ws_bounds();
        let ws_max_abs = if bvh.triangle_count() == 0 { 0.0 } else { b.min.abs().max(b.max.abs()).max_element() };
        let lights = scene.lights.iter().map(|l| PreparedLight::new(l, scene)).collect();
        Ok(ReferenceScene { scene, bvh, casters, lights, offset: RayOffset::new(ws_max_abs), fixed_points: Vec::new() })
    }

    /// Traces every area light to `count` fixed points of `pattern` (for a two-sided light,
    /// per side) instead of `light_samples` random ones: the points `multi_point` casts from,
    /// for the same seed, so that the two agree pixel for pixel.
    pub fn with_fixed_points(mut self, count: u32, pattern: PointPattern, seed: u64) -> Self {
        self.fixed_points = (self.scene.lights.iter().enumerate())
            .map(|(l, light)| match &light.kind {
                penumbra_scene::LightKind::Area(area) => emitter_points(self.scene, area, l, count, pattern, seed),
                _ => Vec::new(),
            })
            .collect();
        self
    }

    pub fn offset(&self) -> &RayOffset {
        &self.offset
    }

    /// What shadow rays are traced against: [`Occluders::transmittance`] is a segment's T.
    pub fn occluders(&self) -> Occluders<'_> {
        Occluders { bvh: &self.bvh, scene: self.scene, casters: &self.casters }
    }

    /// The scene's lights as the estimators sample them (for a tracer outside this crate).
    pub fn prepared_lights(&self) -> &[PreparedLight] {
        &self.lights
    }

    pub fn light_count(&self) -> usize {
        self.lights.len()
    }

    /// S_l and E_l for light `light` at one surface point of pixel `pixel`, drawing from the
    /// stream (seed, pixel, light + 1, pixel_sample).
    pub fn estimate_light(&self, light: usize, point: &ShadingPoint, pixel: u64, pixel_sample: u64, settings: &ReferenceSettings) -> LightEstimate {
        let mut rng = Pcg32::for_key(settings.seed, pixel, light as u64 + 1, pixel_sample);
        match self.fixed_points.get(light) {
            Some(points) if !points.is_empty() => self.lights[light].estimate_points(&self.occluders(), &self.offset, point, points, &mut rng),
            _ => self.lights[light].estimate(&self.occluders(), &self.offset, point, settings.light_samples, &mut rng),
        }
    }

    /// [`ReferenceScene::estimate_light`] for camera sample `pixel_sample` of `pixel_samples`
    /// in one pixel (`points=traced`): the pixel's `pixel_samples · light_samples` emitter
    /// samples are one stratified set, shuffled per (seed, pixel, light), and this camera
    /// sample takes its share ([`Strata`]); the jitter in each stratum still comes from the
    /// sample's own stream. One camera sample is exactly [`ReferenceScene::estimate_light`].
    pub fn estimate_light_in_pixel(
        &self,
        light: usize,
        point: &ShadingPoint,
        pixel: u64,
        pixel_sample: u32,
        pixel_samples: u32,
        settings: &ReferenceSettings,
    ) -> LightEstimate {
        let fixed = self.fixed_points.get(light).is_some_and(|p| !p.is_empty());
        if pixel_samples <= 1 || fixed {
            return self.estimate_light(light, point, pixel, pixel_sample as u64, settings);
        }
        let n = settings.light_samples.max(1);
        let Some(total) = n.checked_mul(pixel_samples) else {
            return self.estimate_light(light, point, pixel, pixel_sample as u64, settings);
        };
        let key = Pcg32::for_key(settings.seed, pixel, light as u64 + 1, STRATA_SAMPLE).next_u32() | 1;
        let strata = Strata { total, first: n * pixel_sample, key };
        let mut rng = Pcg32::for_key(settings.seed, pixel, light as u64 + 1, pixel_sample as u64);
        self.lights[light].estimate_in(&self.occluders(), &self.offset, point, n, strata, &mut rng)
    }

    /// [`PreparedLight::shadow_ray`] for light `light` from pixel `pixel`'s stream.
    pub fn shadow_ray(&self, light: usize, ws_p: Vec3, ws_n: Vec3, pixel: u64, seed: u64) -> Option<Ray> {
        let mut rng = Pcg32::for_key(seed, pixel, light as u64 + 1, 0);
        self.lights[light].shadow_ray(&self.offset, ws_p, ws_n, &mut rng)
    }
}

/// Runs `work(index)` for `0..total` in parallel chunks of `chunk`, in order, checking
/// `cancel` before every item and reporting progress after every chunk.
pub(crate) fn run_chunked<T: Send>(
    total: usize,
    chunk: usize,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
    work: impl Fn(usize) -> T + Sync,
) -> Result<Vec<T>, TraceError> {
    let done = AtomicUsize::new(0);
    let chunks: Vec<Vec<T>> = (0..total.div_ceil(chunk))
        .into_par_iter()
        .map(|c| {
            let range = c * chunk..((c + 1) * chunk).min(total);
            let len = range.len();
            let mut out = Vec::with_capacity(len);
            for i in range {
                if cancel.load(Ordering::Relaxed) {
                    return Err(TraceError::Cancelled);
                }
                out.push(work(i));
            }
            let finished = done.fetch_add(len, Ordering::Relaxed) + len;
            progress(Progress { done: finished, total });
            Ok(out)
        })
        .collect::<Result<_, _>>()?;
    Ok(chunks.into_iter().flatten().collect())
}
