//! Shadow-ray benchmarks: BVH build time and any-hit throughput on the rays a frame traces
//! (one shadow ray per camera-visible surface point toward one light), and the ray dump that
//! `bench/embree` reads to time Embree on the very same rays.
//!
//! Dump format (`PNRAYS01`, little-endian, no padding):
//! ```text
//! [u8; 8]  magic "PNRAYS01"
//! u32      triangle count T
//! u32      ray count R
//! T × 9 f32  triangle vertices v0.xyz v1.xyz v2.xyz
//! R × 7 f32  ray origin.xyz, direction.xyz (not unit), t_max (may be +inf); hits in (0, t_max]
//! R × u8     1 where penumbra-trace found the ray occluded, else 0
//! ```

use crate::bvh::{Bvh, Ray};
use crate::reference::{ReferenceScene, TraceError};
use crate::traced::{PixelCamera, primary_hit};
use glam::Vec2;
use penumbra_scene::{Scene, builtin};
use rayon::prelude::*;
use std::io::{self, Write};
use std::time::Instant;

pub const DUMP_MAGIC: &[u8; 8] = b"PNRAYS01";

/// What to trace.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RayBenchOptions {
    /// Image size of the camera whose visible points shoot the shadow rays.
    pub width: u32,
    pub height: u32,
    /// Index into `Scene::lights`.
    pub light: usize,
    pub seed: u64,
    /// Each timing repeats the whole ray set until at least this long has passed.
    pub min_seconds: f64,
}

impl Default for RayBenchOptions {
    fn default() -> Self {
        RayBenchOptions { width: 1024, height: 1024, light: 0, seed: 0, min_seconds: 0.5 }
    }
}

/// The numbers `penumbra bench rays` prints.
#[derive(Clone, Debug, PartialEq)]
pub struct RayBenchReport {
    pub scene: String,
    pub triangles: usize,
    /// Best of three BVH builds, all threads.
    pub build_ms: f64,
    /// The BVH's bytes ([`crate::bvh::Bvh::bytes`]) per triangle.
    pub bvh_bytes_per_triangle: f64,
    pub rays: usize,
    /// Rays found occluded.
    pub occluded: usize,
    pub single_thread_rays_per_s: f64,
    pub multi_thread_rays_per_s: f64,
    /// Threads of the rayon pool used for the multi-threaded timing.
    pub threads: usize,
}

/// Best-of-`repeats` wall time of [`Bvh::build`] in milliseconds.
pub fn time_build(scene: &Scene, repeats: u32) -> Result<f64, TraceError> {
    let mut best = f64::INFINITY;
    for _ in 0..repeats.max(1) {
        let start = Instant::now();
        std::hint::black_box(Bvh::build(scene)?);
        best = best.min(start.elapsed().as_secs_f64() * 1e3);
    }
    Ok(best)
}

/// One shadow ray toward light `light` from every pixel centre of `camera` that sees a surface
/// which the light can reach (N·L > 0 or, for an area light, a counted sample).
pub fn camera_shadow_rays(reference: &ReferenceScene, camera: &PixelCamera, light: usize, seed: u64) -> Vec<Ray> {
    let width = camera.width as usize;
    (0..width * camera.height as usize)
        .into_par_iter()
        .filter_map(|i| {
            let pixel = Vec2::new((i % width) as f32 + 0.5, (i / width) as f32 + 0.5);
            let surface = primary_hit(reference, &camera.ray(pixel))?;
            reference.shadow_ray(light, surface.ws_position, surface.ws_normal, i as u64, seed)
        })
        .collect()
}

/// Any-hit rays per second over `rays`, on the calling thread or on the whole rayon pool: the
/// best of repeated passes over the whole set, for at least `min_seconds` (the best pass is
/// the one least disturbed by other work on the machine).
pub fn shadow_rays_per_second(bvh: &Bvh, rays: &[Ray], parallel: bool, min_seconds: f64) -> f64 {
    best_pass_rate(rays.len(), min_seconds, || {
        if parallel {
            rays.par_iter().with_min_len(1024).filter(|r| bvh.occluded(r.ws_origin, r.ws_direction, r.t_max)).count()
        } else {
            rays.iter().filter(|r| bvh.occluded(r.ws_origin, r.ws_direction, r.t_max)).count()
        }
    })
}

/// Items per second of the fastest run of `pass` (which handles `items` items), repeating it
/// for at least `min_seconds` after one warm-up run.
pub fn best_pass_rate<T>(items: usize, min_seconds: f64, mut pass: impl FnMut() -> T) -> f64 {
    std::hint::black_box(pass());
    let start = Instant::now();
    let mut best = f64::INFINITY;
    while best == f64::INFINITY || start.elapsed().as_secs_f64() < min_seconds {
        let t = Instant::now();
        std::hint::black_box(pass());
        best = best.min(t.elapsed().as_secs_f64());
    }
    items as f64 / best
}

/// A scene's BVH with the shadow rays a benchmark times on it.
pub struct RaySet<'a> {
    pub reference: ReferenceScene<'a>,
    pub rays: Vec<Ray>,
    /// Best of three BVH builds, all threads.
    pub build_ms: f64,
    pub light: usize,
}

/// Builds the BVH of `scene` (timed) and shoots one shadow ray per visible pixel of the scene's
/// first camera (or [`builtin::auto_camera`]) toward light `options.light`: the rays every
/// tracer of `penumbra bench rays` times.
pub fn shadow_ray_set<'a>(scene: &'a Scene, options: &RayBenchOptions) -> Result<RaySet<'a>, TraceError> {
    if options.light >= scene.lights.len() {
        return Err(TraceError::Invalid(format!(
            "light {} of a scene with {} lights",
            options.light,
            scene.lights.len()
        )));
    }
    if options.width == 0 || options.height == 0 {
        return Err(TraceError::Invalid(format!("image {}×{}", options.width, options.height)));
    }
    let build_ms = time_build(scene, 3)?;
    let reference = ReferenceScene::new(scene)?;
    let camera = scene.cameras.first().cloned().unwrap_or_else(|| builtin::auto_camera(scene));
    let camera = PixelCamera::from_camera(&camera, options.width, options.height);
    let rays = camera_shadow_rays(&reference, &camera, options.light, options.seed);
    Ok(RaySet { reference, rays, build_ms, light: options.light })
}

impl RaySet<'_> {
    /// The rays timed on one thread and on all threads, the best pass of at least
    /// `min_seconds` each.
    pub fn bench(&self, min_seconds: f64) -> RayBenchReport {
        let bvh = &self.reference.bvh;
        RayBenchReport {
            scene: self.reference.scene.name.clone(),
            triangles: bvh.triangle_count(),
            build_ms: self.build_ms,
            bvh_bytes_per_triangle: bvh.bytes() as f64 / bvh.triangle_count().max(1) as f64,
            rays: self.rays.len(),
            occluded: bvh.occluded_batch(&self.rays).iter().filter(|&&o| o).count(),
            single_thread_rays_per_s: shadow_rays_per_second(bvh, &self.rays, false, min_seconds),
            multi_thread_rays_per_s: shadow_rays_per_second(bvh, &self.rays, true, min_seconds),
            threads: rayon::current_num_threads(),
        }
    }
}

/// [`shadow_ray_set`], timed by [`RaySet::bench`].
pub fn bench_shadow_rays(scene: &Scene, options: &RayBenchOptions) -> Result<RayBenchReport, TraceError> {
    Ok(shadow_ray_set(scene, options)?.bench(options.min_seconds))
}

/// Writes the BVH's triangles, `rays` and our any-hit answers in the `PNRAYS01` format above.
pub fn write_ray_dump(out: &mut impl Write, bvh: &Bvh, rays: &[Ray], occluded: &[bool]) -> io::Result<()> {
    if rays.len() != occluded.len() {
        return Err(io::Error::new(io::ErrorKind::InvalidInput, "one occlusion answer per ray"));
    }
    let count =
        |n: usize| u32::try_from(n).map_err(|_| io::Error::new(io::ErrorKind::InvalidInput, "more than 2³² items"));
    let mut bytes = Vec::with_capacity(16 + bvh.triangle_count() * 36 + rays.len() * 29);
    bytes.extend_from_slice(DUMP_MAGIC);
    bytes.extend_from_slice(&count(bvh.triangle_count())?.to_le_bytes());
    bytes.extend_from_slice(&count(rays.len())?.to_le_bytes());
    for v in bvh.triangles().iter().flatten() {
        v.to_array().iter().for_each(|x| bytes.extend_from_slice(&x.to_le_bytes()));
    }
    for r in rays {
        let values = [r.ws_origin.to_array(), r.ws_direction.to_array()].concat();
        values.iter().chain([r.t_max].iter()).for_each(|x| bytes.extend_from_slice(&x.to_le_bytes()));
    }
    bytes.extend(occluded.iter().map(|&o| o as u8));
    out.write_all(&bytes)
}
