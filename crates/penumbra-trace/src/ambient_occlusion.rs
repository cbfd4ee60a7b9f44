//! Ambient occlusion, the truth (issue 28): the fraction of a uniform sky a surface point
//! receives, AO(x) = (1/π) ∫ V_r(x, ω) cos θ dω over the hemisphere of the shading normal,
//! where V_r(x, ω) is the transmittance along ω of what lies nearer than the radius r
//! (unbounded by default: the physical truth; a finite r gives the obscurance screen-space
//! methods estimate, which cannot see far). Under a sky of radiance A a Lambertian point of
//! albedo ρ reflects ρ · A · AO(x).
//!
//! The estimator draws `samples` cosine-weighted directions (pdf cos θ / π, so each sample's
//! weight is its transmittance alone), stratified over the unit square before Malley's
//! mapping, from the point's shadow point (the terminator's offset, as light samples start),
//! through cut-outs' holes and translucent casters as shadow rays do. Every direction comes
//! from the stream (seed, pixel, AO_SLOT, sample): bit-identical for any thread count.

use crate::lights::ShadingPoint;
use crate::reference::{Progress, ReferenceScene, TraceError, run_chunked};
use crate::rng::Pcg32;
use crate::sampling::{concentric_disk, permute, stratified_2d};
use glam::{Vec2, Vec3};
use std::sync::atomic::AtomicBool;

/// The stream slot of ambient-occlusion directions (light l uses l + 1, bounces u64::MAX).
pub const AO_SLOT: u64 = u64::MAX - 1;

/// How ambient occlusion is estimated.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AoSettings {
    /// Cosine-weighted directions per point.
    pub samples: u32,
    /// Occluders at this distance or beyond do not count; `f32::INFINITY` counts all.
    pub radius: f32,
    pub seed: u64,
}

impl Default for AoSettings {
    fn default() -> Self {
        AoSettings { samples: 256, radius: f32::INFINITY, seed: 0 }
    }
}

/// A cosine-weighted direction around the unit normal `n` from `u` ∈ [0, 1)² (Malley's
/// method: a uniform point on the disk lifted to the hemisphere).
pub fn cosine_direction(n: Vec3, u: Vec2) -> Vec3 {
    let d = concentric_disk(u);
    let z = (1.0 - d.length_squared()).max(0.0).sqrt();
    let (t, b) = n.any_orthonormal_pair();
    (d.x * t + d.y * b + z * n).normalize_or(n)
}

/// AO at `point` for pixel `pixel` (its stream key), in [0, 1].
pub fn ambient_occlusion(reference: &ReferenceScene, point: &ShadingPoint, pixel: u64, settings: &AoSettings) -> f32 {
    ambient_occlusion_from(reference, point, pixel, 0, settings)
}

/// [`ambient_occlusion`] from the stream's samples `first .. first + samples`: a path's bounce
/// points (indirect.rs) and traced mode's camera samples each take their own.
pub fn ambient_occlusion_from(reference: &ReferenceScene, point: &ShadingPoint, pixel: u64, first: u64, settings: &AoSettings) -> f32 {
    let samples = settings.samples.max(1);
    let n = point.ws_normal;
    let ws_origin = reference.offset().origin(point.ws_shadow_point, n);
    let occluders = reference.occluders();
    // One permutation per pixel decorrelates neighbouring pixels' strata.
    let key = (pixel as u32) ^ ((pixel >> 32) as u32) ^ 0x9e37_79b9;
    let mut seen = 0.0f64;
    for sample in 0..samples {
        let mut rng = Pcg32::for_key(settings.seed, pixel, AO_SLOT, first + sample as u64);
        let u = stratified_2d(permute(sample, samples, key), samples, &mut rng);
        let ws_direction = cosine_direction(n, u);
        seen += occluders.transmittance(ws_origin, ws_direction, settings.radius, None) as f64;
    }
    (seen / samples as f64) as f32
}

/// AO at every G-buffer point (`None`: background, 1), in parallel with progress and
/// cancellation; pixel i is stream key i, its normal normalised as the light estimator's is.
pub fn gbuffer_ambient_occlusion(
    reference: &ReferenceScene,
    points: &[Option<ShadingPoint>],
    settings: &AoSettings,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<f32>, TraceError> {
    run_chunked(points.len(), 64, progress, cancel, |i| match points[i] {
        None => 1.0,
        Some(point) => {
            let point = ShadingPoint { ws_normal: point.ws_normal.normalize_or_zero(), ..point };
            ambient_occlusion(reference, &point, i as u64, settings)
        }
    })
}
