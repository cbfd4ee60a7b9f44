//! Indirect light for the reference (`reference --set bounces=N`): Lambertian paths with
//! next-event estimation at every bounce, so that a technique carrying interreflected light
//! (radiosity) has a truth with the same light transport.
//!
//! From a surface point x with albedo ρ, a path picks a cosine-weighted direction (pdf cos θ/π,
//! so a Lambertian bounce's throughput is its albedo), finds the surface it sees (camera-ray
//! rules: single-sided back faces let it through), adds there the direct light that point
//! reflects (ρ'/π Σ_l E_l by the same light estimator, which is where emitters enter: their
//! emission is never added on a bounce, or it would count twice) and continues, N bounces in
//! all. L_indirect(x) = the mean over `samples` paths. Every path draws from its own stream
//! (seed, pixel, BOUNCE_SLOT, sample), so the result is independent of threads.
//!
//! Bounce rays pass a cut-out's holes (as camera rays do, [`primary_hit`]). At a translucent
//! (BLEND) surface of alpha α a path reflects with probability α, taking the surface's ρ as
//! at any other, and passes through it unchanged with probability 1 − α, drawing one number
//! from its stream per such surface: the expected radiance is α L(surface) + (1 − α)
//! L(beyond), traced mode's compositing, without weights (the choice's probability is the
//! weight). A path passes at most [`MAX_LAYERS`] surfaces on one bounce and ends there. Next-
//! event rays are the light estimator's, through the transmittance of what lies between.
//!
//! The ambient sky: with ambient occlusion (`IndirectSettings::sky`) each bounce point adds
//! ρ' · A · AO(x'), AO estimated by one cosine-weighted ray (an unbiased estimate, its own
//! stream sample), the sky's next-event estimate; without, ρ' · A as the frame shades.

use crate::ambient_occlusion::{AoSettings, ambient_occlusion_from, cosine_direction};
use crate::lights::ShadingPoint;
use crate::reference::{Progress, ReferenceScene, ReferenceSettings, TraceError, run_chunked};
use crate::rng::Pcg32;
use crate::traced::{MAX_LAYERS, SurfacePoint, blend_alpha, primary_hit, ray_beyond};
use crate::Ray;
use glam::{Vec2, Vec3};
use penumbra_scene::terminator::Terminator;
use std::sync::atomic::AtomicBool;

/// The stream slot of bounce directions (light l uses l + 1, the camera 0).
const BOUNCE_SLOT: u64 = u64::MAX;
/// Pixel samples of the lights' estimates on a bounce: far above any `spp`, so they never
/// reuse a camera sample's stream.
const BOUNCE_SAMPLE_BASE: u64 = 1 << 40;

/// How many bounces and paths.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IndirectSettings {
    pub bounces: u32,
    /// Paths per point.
    pub samples: u32,
    /// The ambient as a sky with ambient occlusion (the frame has a method): a bounce point
    /// reflects ρ' · A · AO(x'), AO by one cosine-weighted ray of these settings' radius from
    /// the point's own stream samples, instead of the unshadowed ρ' · A. `None`: AO = 1, as
    /// the frame without a method.
    pub sky: Option<AoSettings>,
}

impl IndirectSettings {
    /// `bounces` bounces of `samples` paths with the ambient unshadowed.
    pub fn new(bounces: u32, samples: u32) -> IndirectSettings {
        IndirectSettings { bounces, samples, sky: None }
    }
}

/// L_indirect at `point` (albedo `albedo`) for pixel `pixel`.
pub fn indirect_radiance(
    reference: &ReferenceScene,
    point: &ShadingPoint,
    albedo: Vec3,
    pixel: u64,
    indirect: &IndirectSettings,
    settings: &ReferenceSettings,
    terminator: Terminator,
) -> Vec3 {
    if indirect.bounces == 0 || albedo == Vec3::ZERO {
        return Vec3::ZERO;
    }
    let scene = reference.scene;
    let mut total = Vec3::ZERO;
    for sample in 0..indirect.samples.max(1) as u64 {
        let mut rng = Pcg32::for_key(settings.seed, pixel, BOUNCE_SLOT, sample);
        let (mut x, mut throughput) = (*point, albedo);
        for bounce in 0..indirect.bounces as u64 {
            let direction = cosine_direction(x.ws_normal, Vec2::new(rng.next_f32(), rng.next_f32()));
            let ray = Ray { ws_origin: reference.offset().origin(x.ws_shadow_point, x.ws_normal), ws_direction: direction, t_max: f32::INFINITY };
            let Some(hit) = reflecting_surface(reference, ray, &mut rng) else { break };
            let b = hit.hit.barycentrics;
            let rho = scene.base_color_at(hit.hit.mesh as usize, hit.hit.triangle as usize, b.x, b.y);
            let next = ShadingPoint {
                ws_position: hit.ws_position,
                ws_normal: hit.ws_normal.normalize_or_zero(),
                ws_shadow_point: match terminator {
                    Terminator::Offset => hit.ws_smooth_point,
                    Terminator::Raw => hit.ws_position,
                },
            };
            let key = BOUNCE_SAMPLE_BASE + sample * indirect.bounces as u64 + bounce;
            let direct: Vec3 = (0..reference.light_count()).map(|l| reference.estimate_light(l, &next, pixel, key, settings).irradiance).sum();
            let ambient = match &indirect.sky {
                None => scene.ambient,
                Some(sky) if scene.ambient != Vec3::ZERO => {
                    let one = AoSettings { samples: 1, seed: settings.seed, ..*sky };
                    scene.ambient * ambient_occlusion_from(reference, &next, pixel, key, &one)
                }
                Some(_) => Vec3::ZERO,
            };
            total += throughput * (rho * (direct / std::f32::consts::PI + ambient));
            throughput *= rho;
            if throughput == Vec3::ZERO {
                break;
            }
            x = next;
        }
    }
    total / indirect.samples.max(1) as f32
}

/// The surface a bounce ray reflects from: the first it sees ([`primary_hit`]), except that a
/// translucent one of alpha α lets the path through with probability 1 − α (a number from its
/// stream `rng`), for at most [`MAX_LAYERS`] surfaces; `None` where the path leaves the scene.
fn reflecting_surface(reference: &ReferenceScene, mut ray: Ray, rng: &mut Pcg32) -> Option<SurfacePoint> {
    for _ in 0..MAX_LAYERS {
        let surface = primary_hit(reference, &ray)?;
        match blend_alpha(reference, &surface) {
            Some(alpha) if rng.next_f32() >= alpha => ray = ray_beyond(reference, &surface, &ray),
            _ => return Some(surface),
        }
    }
    None
}

/// [`indirect_radiance`] at every G-buffer point (`None`: background, 0), in parallel with
/// progress and cancellation; `albedo[i]` is pixel i's.
pub fn gbuffer_indirect(
    reference: &ReferenceScene,
    points: &[Option<ShadingPoint>],
    albedo: &[Vec3],
    indirect: &IndirectSettings,
    settings: &ReferenceSettings,
    terminator: Terminator,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<Vec3>, TraceError> {
    run_chunked(points.len(), 64, progress, cancel, |i| match points[i] {
        None => Vec3::ZERO,
        Some(point) => {
            let point = ShadingPoint { ws_normal: point.ws_normal.normalize_or_zero(), ..point };
            indirect_radiance(reference, &point, albedo[i], i as u64, indirect, settings, terminator)
        }
    })
}
