//! `points=traced`: primary rays from a camera, then S_l, irradiance and radiance at the hits.
//!
//! A camera ray passes a cut-out's holes and the back faces of single-sided materials, and is
//! composited through translucent surfaces: at a BLEND surface of alpha α (factor × texture,
//! level 0) the radiance is α · L(surface) + (1 − α) · L(what the ray sees beyond it), the
//! surface shaded like any Lambertian one (textured ρ, lit by every light through the
//! transmittance of what lies between, emission and ambient), for at most [`MAX_LAYERS`]
//! layers. The comparison's outputs (S_l, visible area, position, normal, depth) stay those of
//! the first opaque surface, the one the G-buffer holds.

use crate::ambient_occlusion::{AoSettings, ambient_occlusion_from};
use crate::bvh::{Hit, PrimRef, Ray};
use crate::lights::{LightEstimate, ShadingPoint};
use crate::reference::{Progress, ReferenceScene, ReferenceSettings, TraceError, run_chunked};
use crate::rng::{CAMERA_SLOT, Pcg32};
use crate::sampling::stratified_2d;
use glam::{Mat4, Vec2, Vec3, Vec4};
use penumbra_scene::radiometry::lambertian_radiance;
use penumbra_scene::{AlphaMode, Camera};
use penumbra_scene::terminator::{self, Terminator};
use std::sync::atomic::AtomicBool;

/// An image's camera as the GPU sees it: wgpu clip space (x, y in [-1, 1], +y up, row 0 at the
/// top) with reversed-Z depth (NDC z = 1 at the near plane, 0 at the far plane or infinity).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PixelCamera {
    pub world_from_clip: Mat4,
    pub width: u32,
    pub height: u32,
}

impl PixelCamera {
    /// The matrices penumbra's frame uses for `camera` at this image size
    /// ([`Camera::clip_from_camera`]: aspect from the image, reversed-Z).
    pub fn from_camera(camera: &Camera, width: u32, height: u32) -> Self {
        let clip_from_camera = camera.clip_from_camera(width as f32 / height.max(1) as f32);
        let world_from_clip = camera.world_from_camera * clip_from_camera.inverse();
        PixelCamera { world_from_clip, width, height }
    }

    /// The primary ray through image point (x, y) in pixels (row 0 at the top): from the near
    /// plane toward NDC depth 0.5, unit direction, ending at the far plane when there is one.
    /// Works for perspective and orthographic cameras alike.
    pub fn ray(&self, image_xy: Vec2) -> Ray {
        let ndc_x = 2.0 * image_xy.x / self.width as f32 - 1.0;
        let ndc_y = 1.0 - 2.0 * image_xy.y / self.height as f32;
        let unproject = |z: f32| self.world_from_clip * Vec4::new(ndc_x, ndc_y, z, 1.0);
        let near = unproject(1.0);
        let ws_origin = near.truncate() / near.w;
        let mid = unproject(0.5);
        let ws_direction = (mid.truncate() / mid.w - ws_origin).normalize();
        let far = unproject(0.0);
        // At an infinite far plane w is 0 (up to rounding): no end.
        let t_max = if far.w.abs() > 1e-6 * far.truncate().length() {
            (far.truncate() / far.w - ws_origin).dot(ws_direction)
        } else {
            f32::INFINITY
        };
        Ray { ws_origin, ws_direction, t_max }
    }

    /// The eye of a perspective camera: the world point clip space sends to infinity.
    /// `None` for an orthographic camera.
    pub fn ws_eye(&self) -> Option<Vec3> {
        let h = self.world_from_clip * Vec4::new(0.0, 0.0, 1.0, 0.0);
        (h.w.abs() > 1e-6 * h.truncate().length()).then(|| h.truncate() / h.w)
    }
}

/// Translucent surfaces a camera ray is composited through, at most: the surface after the
/// last still counts if it is opaque, and a ray that would need more ends as if it left the
/// scene. A bounce ray passes at most as many ([`crate::indirect`]).
pub const MAX_LAYERS: u32 = 16;
/// Pixel samples of a translucent layer's light estimates: far above any `spp` and below
/// indirect light's bounce keys, so they share no other estimate's stream.
const LAYER_SAMPLE_BASE: u64 = 1 << 39;

/// Traced-mode settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TracedSettings {
    /// Camera samples per pixel: 1 samples the pixel centre (as the rasterizer does), more
    /// are stratified over the pixel (box filter).
    pub spp: u32,
    pub reference: ReferenceSettings,
    /// Where shadow rays start: the hit, or the point its triangle's vertex normals describe.
    pub terminator: Terminator,
    /// The ambient as a sky with ambient occlusion: each surface reflects ρ · A · AO, AO from
    /// ⌈samples / spp⌉ directions per camera sample (the pixel's `samples` spread over its
    /// camera samples); `None`: AO = 1 (ρ · A).
    pub ambient_occlusion: Option<AoSettings>,
}

/// Traced-mode output, row-major from the top row.
#[derive(Clone, Debug, PartialEq)]
pub struct TracedImage {
    pub width: u32,
    pub height: u32,
    /// Linear RGB radiance averaged over the pixel's samples, translucent surfaces composited
    /// (background black).
    pub radiance: Vec<Vec3>,
    /// `visibility[l][pixel]`: S_l at the first opaque surface averaged over the samples, a
    /// sample that reaches none (the background) counting 1.
    pub visibility: Vec<Vec<f32>>,
    /// `visible_area[l][pixel]`: the unweighted visible area fraction (LightBuffers'), averaged
    /// like `visibility`.
    pub visible_area: Vec<Vec<f32>>,
    /// Distance of the first opaque surface a sample reaches (the pixel's first such sample)
    /// from the eye (perspective) or from the near plane (orthographic); +inf when none does.
    pub depth: Vec<f32>,
    /// Shading normal (facing the camera for double-sided back faces) of that surface; 0 if none.
    pub ws_normal: Vec<Vec3>,
    /// That surface's point; 0 if none.
    pub ws_position: Vec<Vec3>,
    /// AO at the first opaque surface averaged like `visibility` (1 without ambient occlusion
    /// and where a sample reaches no surface).
    pub ambient_occlusion: Vec<f32>,
}

/// The surface a camera ray sees.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SurfacePoint {
    pub ws_position: Vec3,
    /// Unit interpolated vertex normal, flipped on the back of a double-sided material.
    pub ws_normal: Vec3,
    /// The point the triangle's vertex normals describe (penumbra_scene::terminator), where
    /// shadow rays start with `Terminator::Offset`.
    pub ws_smooth_point: Vec3,
    pub hit: Hit,
}

/// The first surface along `ray` that a rasterizer would show: back faces of single-sided
/// materials are culled (glTF), and so are a cut-out's holes (a MASK surface where its
/// transmittance is 1, the shadow rays' lookup), so the ray passes through both. Translucent
/// (BLEND) surfaces are hit like opaque ones.
pub fn primary_hit(reference: &ReferenceScene, ray: &Ray) -> Option<SurfacePoint> {
    let scene = reference.scene;
    let hit = first_hit(reference, ray)?;
    let mesh = &scene.meshes[hit.mesh as usize];
    let [i0, i1, i2] = mesh.triangles[hit.triangle as usize].map(|i| i as usize);
    let (b1, b2) = (hit.barycentrics.x, hit.barycentrics.y);
    let b0 = 1.0 - b1 - b2;
    let p = &mesh.ws_positions;
    // Interpolated like the G-buffer's position, rather than origin + t·d, which carries the
    // error of t times the ray length.
    let ws_position = b0 * p[i0] + b1 * p[i1] + b2 * p[i2];
    let n = &mesh.ws_normals;
    let interpolated = (b0 * n[i0] + b1 * n[i1] + b2 * n[i2]).normalize_or(hit.ws_geometric_normal);
    let front = hit.ws_geometric_normal.dot(ray.ws_direction) < 0.0;
    let side = if front { 1.0 } else { -1.0 };
    let ws_normal = side * interpolated;
    let vertices = [p[i0], p[i1], p[i2]];
    let normals = [n[i0], n[i1], n[i2]].map(|v| side * v.normalize_or_zero());
    let ws_smooth_point = ws_position + terminator::shadow_offset(ws_position, vertices, normals, [b0, b1, b2]);
    Some(SurfacePoint { ws_position, ws_normal, ws_smooth_point, hit })
}

/// [`primary_hit`]'s hit. A scene without cut-outs or translucent surfaces skips the alpha
/// test altogether.
fn first_hit(reference: &ReferenceScene, ray: &Ray) -> Option<Hit> {
    let scene = reference.scene;
    let material = |mesh: u32| &scene.materials[scene.meshes[mesh as usize].material];
    if reference.occluders().casters.all_opaque() {
        return reference.bvh.intersect_where(ray, |prim, front| front || material(prim.mesh).double_sided);
    }
    let hole = |prim: PrimRef, b: Vec2| {
        material(prim.mesh).alpha_mode == AlphaMode::Mask && scene.transmittance_at(prim.mesh as usize, prim.triangle as usize, b.x, b.y) == 1.0
    };
    reference.bvh.intersect_where_at(ray, |prim, front, b| (front || material(prim.mesh).double_sided) && !hole(prim, b))
}

/// What is left of `ray` beyond `surface`, which it hit: from ε(p) behind the surface (along
/// its geometric normal, away from the ray's side, so the surface is not met again), in the
/// same direction, for the rest of t_max.
pub fn ray_beyond(reference: &ReferenceScene, surface: &SurfacePoint, ray: &Ray) -> Ray {
    let g = surface.hit.ws_geometric_normal;
    let away = if g.dot(ray.ws_direction) > 0.0 { g } else { -g };
    let ws_origin = surface.ws_position + away * reference.offset().epsilon(surface.ws_position);
    Ray { ws_origin, ws_direction: ray.ws_direction, t_max: ray.t_max - surface.hit.t }
}

/// Whether `surface` is translucent, and its alpha there (`baseColorFactor` alpha × the
/// texture's, level 0, clamped to [0, 1]).
pub fn blend_alpha(reference: &ReferenceScene, surface: &SurfacePoint) -> Option<f32> {
    let scene = reference.scene;
    let (mesh, triangle) = (surface.hit.mesh as usize, surface.hit.triangle as usize);
    (scene.materials[scene.meshes[mesh].material].alpha_mode == AlphaMode::Blend)
        .then(|| scene.alpha_at(mesh, triangle, surface.hit.barycentrics.x, surface.hit.barycentrics.y).clamp(0.0, 1.0))
}

/// Renders `camera` by path-tracing primary rays and computing every light's S_l and
/// irradiance at the hits, in parallel over rows (rayon), checking `cancel` per pixel.
/// radiance = emission + Σ_l ρ/π E_l + ρ · ambient, translucent surfaces composited over the
/// first opaque one (module documentation). The spp · N emitter samples of one pixel
/// and area light are stratified as one set, each camera sample taking N of the shuffled
/// strata ([`ReferenceScene::estimate_light_in_pixel`]), so that few light samples per camera
/// sample still stratify the light; pixel sample s draws its jitter from the stream
/// (seed, i, l + 1, s), and at one sample per pixel the result is [`crate::gbuffer_lighting`]'s.
/// Cost: spp · (1 closest-hit ray + Σ_l shadow rays) per pixel, and as much again per
/// translucent layer.
pub fn render_traced(
    reference: &ReferenceScene,
    camera: &PixelCamera,
    settings: &TracedSettings,
    progress: &(dyn Fn(Progress) + Sync),
    cancel: &AtomicBool,
) -> Result<TracedImage, TraceError> {
    if camera.width == 0 || camera.height == 0 || settings.spp == 0 {
        return Err(TraceError::Invalid(format!(
            "image {}×{} with {} spp: all must be positive",
            camera.width, camera.height, settings.spp
        )));
    }
    let (width, height) = (camera.width as usize, camera.height as usize);
    let ws_eye = camera.ws_eye();
    let pixels =
        run_chunked(width * height, width, progress, cancel, |i| render_pixel(reference, camera, settings, ws_eye, i))?;
    let lights = reference.light_count();
    let mut image = TracedImage {
        width: camera.width,
        height: camera.height,
        radiance: Vec::with_capacity(pixels.len()),
        visibility: vec![Vec::with_capacity(pixels.len()); lights],
        visible_area: vec![Vec::with_capacity(pixels.len()); lights],
        depth: Vec::with_capacity(pixels.len()),
        ws_normal: Vec::with_capacity(pixels.len()),
        ws_position: Vec::with_capacity(pixels.len()),
        ambient_occlusion: Vec::with_capacity(pixels.len()),
    };
    for p in pixels {
        image.ambient_occlusion.push(p.ambient_occlusion);
        image.radiance.push(p.radiance);
        image.depth.push(p.depth);
        image.ws_normal.push(p.ws_normal);
        image.ws_position.push(p.ws_position);
        p.visibility.into_iter().enumerate().for_each(|(l, s)| image.visibility[l].push(s));
        p.visible_area.into_iter().enumerate().for_each(|(l, a)| image.visible_area[l].push(a));
    }
    Ok(image)
}

struct PixelResult {
    radiance: Vec3,
    visibility: Vec<f32>,
    visible_area: Vec<f32>,
    depth: f32,
    ws_normal: Vec3,
    ws_position: Vec3,
    ambient_occlusion: f32,
}

fn render_pixel(
    reference: &ReferenceScene,
    camera: &PixelCamera,
    settings: &TracedSettings,
    ws_eye: Option<Vec3>,
    index: usize,
) -> PixelResult {
    let lights = reference.light_count();
    let pixel = Vec2::new((index % camera.width as usize) as f32, (index / camera.width as usize) as f32);
    let mut jitter_rng = Pcg32::for_key(settings.reference.seed, index as u64, CAMERA_SLOT, 0);
    let mut out = PixelResult {
        radiance: Vec3::ZERO,
        visibility: vec![0.0; lights],
        visible_area: vec![0.0; lights],
        depth: f32::INFINITY,
        ws_normal: Vec3::ZERO,
        ws_position: Vec3::ZERO,
        ambient_occlusion: 0.0,
    };
    for s in 0..settings.spp {
        let jitter = if settings.spp == 1 { Vec2::splat(0.5) } else { stratified_2d(s, settings.spp, &mut jitter_rng) };
        let radiance = render_sample(reference, settings, ws_eye, index, s, &camera.ray(pixel + jitter), &mut out);
        out.radiance += radiance;
    }
    let inv = 1.0 / settings.spp as f32;
    out.radiance *= inv;
    out.visibility.iter_mut().for_each(|v| *v *= inv);
    out.visible_area.iter_mut().for_each(|v| *v *= inv);
    out.ambient_occlusion *= inv;
    out
}

/// AO at `point` for camera sample `key` of pixel `index` (its own ⌈samples / spp⌉ stream
/// samples), 1 without ambient occlusion.
fn sample_ambient_occlusion(reference: &ReferenceScene, settings: &TracedSettings, point: &ShadingPoint, index: usize, key: u64) -> f32 {
    match &settings.ambient_occlusion {
        Some(ao) => {
            let per_sample = ao.samples.div_ceil(settings.spp.max(1)).max(1);
            let ao = AoSettings { samples: per_sample, seed: settings.reference.seed, ..*ao };
            ambient_occlusion_from(reference, point, index as u64, key * per_sample as u64, &ao)
        }
        None => 1.0,
    }
}

/// The radiance along camera sample `s`'s ray: the translucent (BLEND) surfaces it meets
/// composited front to back over the first opaque one, α₁ L₁ + (1 − α₁) (α₂ L₂ + (1 − α₂) (…
/// L_opaque)), each surface shaded as any is ([`shade`]); black where the ray leaves the
/// scene. A translucent layer's lights are estimated from their own streams (seed, pixel,
/// light + 1, LAYER_SAMPLE_BASE + s · MAX_LAYERS + layer). S_l, the visible area and the AOVs
/// are the first opaque surface's, added to `out` (the AOVs from the pixel's first sample that
/// reaches one); a ray that reaches none adds the background's S = 1.
fn render_sample(
    reference: &ReferenceScene,
    settings: &TracedSettings,
    ws_eye: Option<Vec3>,
    index: usize,
    s: u32,
    camera_ray: &Ray,
    out: &mut PixelResult,
) -> Vec3 {
    let (mut ray, mut radiance, mut behind) = (*camera_ray, Vec3::ZERO, 1.0f32);
    for layer in 0..=MAX_LAYERS {
        let Some(surface) = primary_hit(reference, &ray) else { break };
        let point = shading_point(&surface, settings.terminator);
        if let Some(alpha) = blend_alpha(reference, &surface) {
            if layer == MAX_LAYERS {
                break;
            }
            let key = LAYER_SAMPLE_BASE + s as u64 * MAX_LAYERS as u64 + layer as u64;
            let ao = sample_ambient_occlusion(reference, settings, &point, index, key);
            let lit = shade(reference, &surface, ao, |l| reference.estimate_light(l, &point, index as u64, key, &settings.reference));
            radiance += behind * alpha * lit;
            behind *= 1.0 - alpha;
            ray = ray_beyond(reference, &surface, &ray);
            continue;
        }
        if out.depth == f32::INFINITY {
            out.depth = match ws_eye {
                Some(eye) => (surface.ws_position - eye).length(),
                None if layer == 0 => surface.hit.t,
                // Behind a translucent layer t starts there: measure along the camera ray.
                None => (surface.ws_position - camera_ray.ws_origin).dot(camera_ray.ws_direction),
            };
            out.ws_normal = surface.ws_normal;
            out.ws_position = surface.ws_position;
        }
        let ao = sample_ambient_occlusion(reference, settings, &point, index, s as u64);
        out.ambient_occlusion += ao;
        let lit = shade(reference, &surface, ao, |l| {
            let e = reference.estimate_light_in_pixel(l, &point, index as u64, s, settings.spp, &settings.reference);
            out.visibility[l] += e.visibility;
            out.visible_area[l] += e.visible_area;
            e
        });
        return radiance + behind * lit;
    }
    out.visibility.iter_mut().for_each(|v| *v += 1.0);
    out.visible_area.iter_mut().for_each(|v| *v += 1.0);
    out.ambient_occlusion += 1.0;
    radiance
}

/// The point the lights see at `surface`: its shading normal normalised again exactly as
/// G-buffer mode does its input normals (so both modes weigh area-light samples by
/// bit-identical cosines), its shadow rays starting where `terminator` says.
fn shading_point(surface: &SurfacePoint, terminator: Terminator) -> ShadingPoint {
    let ws_shadow_point = match terminator {
        Terminator::Offset => surface.ws_smooth_point,
        Terminator::Raw => surface.ws_position,
    };
    ShadingPoint { ws_position: surface.ws_position, ws_normal: surface.ws_normal.normalize_or_zero(), ws_shadow_point }
}

/// The radiance a surface sends back along the ray: emission + ρ · ambient · AO + Σ_l ρ/π E_l,
/// with ρ its textured reflectance ([`penumbra_scene::Scene::base_color_at`]), AO = `ao` and
/// E_l from `estimate(l)`.
fn shade(reference: &ReferenceScene, surface: &SurfacePoint, ao: f32, mut estimate: impl FnMut(usize) -> LightEstimate) -> Vec3 {
    let scene = reference.scene;
    let (mesh, b) = (surface.hit.mesh as usize, surface.hit.barycentrics);
    let material = &scene.materials[scene.meshes[mesh].material];
    let rho = scene.base_color_at(mesh, surface.hit.triangle as usize, b.x, b.y);
    let mut radiance = material.emission + rho * (scene.ambient * ao);
    for l in 0..reference.light_count() {
        radiance += lambertian_radiance(rho, estimate(l).irradiance);
    }
    radiance
}

#[cfg(test)]
mod tests {
    use super::*;
    use penumbra_scene::Projection;

    fn camera(projection: Projection) -> Camera {
        Camera::look_at("c", Vec3::new(1.0, 2.0, 3.0), Vec3::new(1.0, 0.5, -2.0), Vec3::Y, projection)
    }

    #[test]
    fn perspective_rays_leave_the_near_plane_from_the_eye_row_zero_at_the_top() {
        let znear = 0.25;
        let c = camera(Projection::Perspective { yfov: 0.9, aspect: None, znear, zfar: Some(50.0) });
        let pc = PixelCamera::from_camera(&c, 64, 48);
        let eye = pc.ws_eye().expect("perspective");
        assert!((eye - c.ws_position()).length() < 1e-4, "eye {eye}");
        let forward = c.world_from_camera.transform_vector3(-Vec3::Z).normalize();
        let centre = pc.ray(Vec2::new(32.0, 24.0));
        assert!(
            centre.ws_direction.dot(forward) > 0.99999 && ((centre.ws_origin - eye).dot(forward) - znear).abs() < 1e-4
        );
        assert!((centre.t_max - (50.0 - znear)).abs() < 1e-2, "ends at the far plane: {}", centre.t_max);
        let up = c.world_from_camera.transform_vector3(Vec3::Y);
        assert!(pc.ray(Vec2::new(32.0, 0.0)).ws_direction.dot(up) > 0.0, "row 0 looks up");
        let infinite = PixelCamera::from_camera(
            &camera(Projection::Perspective { yfov: 0.9, aspect: None, znear, zfar: None }),
            64,
            48,
        );
        assert_eq!(infinite.ray(Vec2::new(3.0, 4.0)).t_max, f32::INFINITY);
    }

    #[test]
    fn orthographic_rays_are_parallel() {
        let c = camera(Projection::Orthographic { xmag: 2.0, ymag: 1.5, znear: 0.1, zfar: 20.0 });
        let pc = PixelCamera::from_camera(&c, 40, 30);
        assert!(pc.ws_eye().is_none());
        let forward = c.world_from_camera.transform_vector3(-Vec3::Z).normalize();
        let (a, b) = (pc.ray(Vec2::new(0.5, 0.5)), pc.ray(Vec2::new(39.5, 29.5)));
        assert!(a.ws_direction.dot(forward) > 0.99999 && b.ws_direction.dot(forward) > 0.99999);
        // Pixel centres 39 apart on a 40-pixel row of width 2 · 1.5 · 4/3.
        assert!(
            ((a.ws_origin - b.ws_origin).length()
                - (4f32.powi(2) * (39.0f32 / 40.0).powi(2) + 3f32.powi(2) * (29.0f32 / 30.0).powi(2)).sqrt())
            .abs()
                < 1e-3
        );
    }
}
