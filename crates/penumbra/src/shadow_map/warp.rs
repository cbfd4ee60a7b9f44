//! Directional-light warps (`--set warp=...`): pure functions from the light direction, the
//! camera and the scene bounds to the faces of the light's map.
//!
//! A uniform orthographic map spends its texels evenly over the receivers the camera sees, so
//! near the camera one texel covers many pixels (perspective aliasing). The warps redistribute:
//!
//! - `psm` (Stamminger & Drettakis 02): the map is rendered in the camera's post-perspective
//!   space, where the sun becomes a point light (or, shining from behind the viewer, an
//!   "inverted" one whose depth order flips) and near receivers are large;
//! - `lispsm` (Wimmer et al. 04): a perspective warp along the view direction projected onto
//!   the shadow plane, with the light direction perpendicular to its axis so that depth order
//!   along light rays is untouched; its near plane n trades near against far resolution, and
//!   n = (z_n + √(z_f z_n)) / sin γ spreads the error evenly. n → ∞ is the uniform map;
//! - `cascades`: the view depth range split into up to four slices (the practical split
//!   scheme, λ between logarithmic and uniform), each with its own uniform map fitted to the
//!   slice's bounding sphere and snapped to whole texels so the maps do not shimmer as the
//!   camera moves.
//!
//! Every map covers the receivers the camera can see: the view frustum ∩ the scene bounds
//! (`receiver_body`). Casters between them and the light are kept by pancaking (depth clamp,
//! `pancake`) or, without it, by extending the depth range to the scene's end toward the light.

use super::light_space::{Face, Layout, LightProjection, corners, up_for};
use glam::{Mat4, Vec3, Vec4, Vec4Swizzles};
use penumbra_scene::Bounds;

/// Which warp a directional light's map uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Warp {
    Uniform,
    Psm,
    Lispsm,
    Cascades { count: usize, lambda: f32 },
}

/// The camera as the warps see it.
#[derive(Clone, Copy, Debug)]
pub struct Eye {
    /// The camera's reversed-Z `world_from_clip`.
    pub world_from_clip: Mat4,
    pub ws_eye: Vec3,
    /// Unit view direction.
    pub ws_forward: Vec3,
    pub perspective: bool,
}

impl Eye {
    /// View depth of a world point: its distance along the forward axis.
    pub fn depth(&self, ws_point: Vec3) -> f32 {
        (ws_point - self.ws_eye).dot(self.ws_forward)
    }

    /// The depth of the camera's near plane.
    pub fn near(&self) -> f32 {
        self.depth(self.world_from_clip.project_point3(Vec3::new(0.0, 0.0, 1.0))).max(1e-4)
    }

    /// The frustum's corners between view depths `near` and `far`: 0..4 at `near`, 4..8 at
    /// `far`, bit 0 the x side and bit 1 the y side.
    pub fn slice_corners(&self, near: f32, far: f32) -> [Vec3; 8] {
        std::array::from_fn(|i| {
            let (x, y) = ([-1.0, 1.0][i & 1], [-1.0, 1.0][(i >> 1) & 1]);
            let depth = if i < 4 { near } else { far };
            let on_near_plane = self.world_from_clip.project_point3(Vec3::new(x, y, 1.0));
            if self.perspective {
                let ray = on_near_plane - self.ws_eye;
                self.ws_eye + ray * (depth / ray.dot(self.ws_forward))
            } else {
                on_near_plane + self.ws_forward * (depth - self.depth(on_near_plane))
            }
        })
    }

    /// The visible part of `bounds`: the frustum from the near plane to the depth of the
    /// farthest corner, clipped to the box (`receiver_body`); empty when nothing is visible.
    pub fn visible_body(&self, bounds: &Bounds) -> Vec<Vec3> {
        let near = self.near();
        let far = corners(bounds).iter().map(|&c| self.depth(c)).fold(f32::MIN, f32::max);
        if far <= near {
            return Vec::new();
        }
        receiver_body(&self.slice_corners(near, far), bounds)
    }

    /// The view depth range of the visible part of `bounds`: from the near plane (or the
    /// nearest visible point) to the farthest visible point. None when nothing is visible.
    pub fn visible_depths(&self, bounds: &Bounds) -> Option<(f32, f32)> {
        let body = self.visible_body(bounds);
        let (first, last) = body.iter().map(|&p| self.depth(p)).fold((f32::MAX, f32::MIN), |(a, b), d| (a.min(d), b.max(d)));
        let first = first.max(self.near());
        (!body.is_empty()).then_some((first, last.max(first * 1.001)))
    }
}

/// The vertices of the convex frustum slice `f` (see [`Eye::slice_corners`]) ∩ `b`: the
/// region whose receivers the camera sees. Extremes of any projective map with positive w
/// over the region are at these points, so fitting a map to them fits the region.
pub fn receiver_body(f: &[Vec3; 8], b: &Bounds) -> Vec<Vec3> {
    let scale = (b.max - b.min).length().max((f[7] - f[0]).length()).max(1e-6);
    let eps = 1e-4 * scale;
    let centroid = f.iter().copied().sum::<Vec3>() / 8.0;
    // The six faces by their corner indices, and their planes with inward normals.
    const FACES: [[usize; 3]; 6] = [[0, 1, 2], [4, 5, 6], [0, 2, 4], [1, 3, 5], [0, 1, 4], [2, 3, 6]];
    let planes: Vec<Vec4> = FACES
        .iter()
        .map(|&[a, b, c]| {
            let n = (f[b] - f[a]).cross(f[c] - f[a]).normalize_or_zero();
            let n = if n.dot(centroid - f[a]) < 0.0 { -n } else { n };
            n.extend(-n.dot(f[a]))
        })
        .collect();
    let in_frustum = |p: Vec3| planes.iter().all(|pl| pl.dot(p.extend(1.0)) >= -eps);
    let in_box = |p: Vec3| p.cmpge(b.min - eps).all() && p.cmple(b.max + eps).all();
    let box_corners = corners(b);
    let edges = |c: &[Vec3; 8]| -> Vec<(Vec3, Vec3)> {
        (0..8).flat_map(|i| [1, 2, 4].into_iter().filter(move |bit| i & bit == 0).map(move |bit| (c[i], c[i | bit]))).collect()
    };
    let mut points: Vec<Vec3> = f.iter().copied().filter(|&p| in_box(p)).collect();
    points.extend(box_corners.iter().copied().filter(|&p| in_frustum(p)));
    // Frustum edges through the box's faces.
    for (p, q) in edges(f) {
        for axis in 0..3 {
            for value in [b.min[axis], b.max[axis]] {
                let d = q[axis] - p[axis];
                if d.abs() > 1e-12 {
                    let t = (value - p[axis]) / d;
                    let x = p + (q - p) * t;
                    if (0.0..=1.0).contains(&t) && in_box(x) {
                        points.push(x);
                    }
                }
            }
        }
    }
    // Box edges through the frustum's faces.
    for (p, q) in edges(&box_corners) {
        for pl in &planes {
            let (dp, dq) = (pl.dot(p.extend(1.0)), pl.dot(q.extend(1.0)));
            if (dp < 0.0) != (dq < 0.0) {
                let x = p + (q - p) * (dp / (dp - dq));
                if in_frustum(x) {
                    points.push(x);
                }
            }
        }
    }
    points
}

/// Light space with −z along the light and +y along `up`.
fn light_from_world(ws_direction: Vec3, up: Vec3) -> Mat4 {
    Mat4::look_at_rh(Vec3::ZERO, ws_direction, up)
}

/// The view direction projected onto the shadow plane (perpendicular to the light), or None
/// when light and view are (nearly) parallel: sin γ below `MIN_SIN_GAMMA`.
fn projected_view(ws_direction: Vec3, ws_forward: Vec3) -> Option<Vec3> {
    let d = ws_direction.normalize();
    let up = ws_forward - d * ws_forward.dot(d);
    (up.length() > MIN_SIN_GAMMA).then(|| up.normalize())
}

/// Below this sin γ (light within ~3° of the view axis) LiSPSM's warp has nothing to gain
/// and its n formula diverges; the map falls back to uniform. PSM does the same (the
/// post-perspective light then sits on the view axis, where it adds nothing either).
pub const MIN_SIN_GAMMA: f32 = 0.05;

/// The scale-and-offset that maps the box of `points` (already in the map's projective
/// space, dehomogenised) onto NDC x, y ∈ [-1, 1] with `margin` texels to spare and
/// reversed-Z depth (the largest z, nearest the light, to 1). `depth_points` widen only the
/// depth range (casters when not pancaking).
fn fit(points: &[Vec3], depth_points: &[Vec3], size: u32, margin: f32) -> Mat4 {
    let mut b = Bounds::EMPTY;
    points.iter().for_each(|&p| b.grow(p));
    let (mut z_min, mut z_max) = (b.min.z, b.max.z);
    for p in depth_points {
        z_min = z_min.min(p.z);
        z_max = z_max.max(p.z);
    }
    let grow = 1.0 + 2.0 * margin / size as f32;
    let half = (0.5 * (b.max - b.min).truncate()).max(glam::Vec2::splat(1e-6)) * grow;
    let c = 0.5 * (b.min + b.max).truncate();
    let pad = 1e-3 * (z_max - z_min).max(1e-6);
    let (z_min, z_max) = (z_min - pad, z_max + pad);
    // x' = (x − c) / half; z' = (z − z_min) / (z_max − z_min): 1 nearest the light.
    Mat4::from_cols(
        Vec4::new(1.0 / half.x, 0.0, 0.0, 0.0),
        Vec4::new(0.0, 1.0 / half.y, 0.0, 0.0),
        Vec4::new(0.0, 0.0, 1.0 / (z_max - z_min), 0.0),
        Vec4::new(-c.x / half.x, -c.y / half.y, -z_min / (z_max - z_min), 1.0),
    )
}

/// Points dehomogenised through `m`.
fn through(m: Mat4, points: &[Vec3]) -> Vec<Vec3> {
    points.iter().map(|&p| m.project_point3(p)).collect()
}

/// The casters of `receivers`: each moved toward the light (−`ws_direction`) to where that
/// ray leaves the scene bounds. Only their depth matters (they share the receiver's texel).
fn casters_toward_light(receivers: &[Vec3], ws_direction: Vec3, bounds: &Bounds) -> Vec<Vec3> {
    let to_light = -ws_direction.normalize();
    receivers
        .iter()
        .map(|&p| {
            // The ray's exit from the box (p is inside it).
            let t = (0..3)
                .filter(|&k| to_light[k].abs() > 1e-9)
                .map(|k| {
                    let wall = if to_light[k] > 0.0 { bounds.max[k] } else { bounds.min[k] };
                    ((wall - p[k]) / to_light[k]).max(0.0)
                })
                .fold(f32::MAX, f32::min);
            p + to_light * if t == f32::MAX { 0.0 } else { t }
        })
        .collect()
}

/// The receivers the whole view sees, or the scene's corners when it sees none of it.
fn visible_receivers(eye: &Eye, bounds: &Bounds) -> Vec<Vec3> {
    let body = eye.visible_body(bounds);
    if body.is_empty() { corners(bounds).to_vec() } else { body }
}

/// A directional light's map under `warp` (`Uniform`, `Psm` and `Lispsm` give one face,
/// `Cascades` one per slice). PSM and LiSPSM fall back to uniform for orthographic cameras,
/// where there is no perspective aliasing to undo.
pub fn directional(warp: Warp, ws_direction: Vec3, eye: &Eye, bounds: &Bounds, size: u32, margin: f32, pancake: bool) -> LightProjection {
    let d = ws_direction.normalize();
    match warp {
        Warp::Cascades { count, lambda } => cascades(d, eye, bounds, size, margin, pancake, count, lambda),
        Warp::Lispsm if eye.perspective => lispsm(d, eye, bounds, size, margin, pancake, None),
        Warp::Psm if eye.perspective => psm(d, eye, bounds, size, margin, pancake),
        _ => uniform(d, eye, bounds, size, margin, pancake),
    }
}

fn single(clip_from_world: Mat4, ws_direction: Vec3, bounds: &Bounds) -> LightProjection {
    LightProjection::directional(vec![Face { clip_from_world }], Layout::Single, ws_direction, bounds, [0.0; 4])
}

/// The uniform orthographic map over the visible receivers, its y axis along the projected
/// view direction (the frustum's long side) when there is one.
pub fn uniform(ws_direction: Vec3, eye: &Eye, bounds: &Bounds, size: u32, margin: f32, pancake: bool) -> LightProjection {
    let receivers = visible_receivers(eye, bounds);
    let up = projected_view(ws_direction, eye.ws_forward).unwrap_or_else(|| up_for(ws_direction));
    let light = light_from_world(ws_direction, up);
    let casters = if pancake { Vec::new() } else { casters_toward_light(&receivers, ws_direction, bounds) };
    let clip_from_world = fit(&through(light, &receivers), &through(light, &casters), size, margin) * light;
    single(clip_from_world, ws_direction, bounds)
}

/// LiSPSM's warp in light space: a perspective along +y with its centre of projection `n`
/// before the receivers' nearest y, mapping y ∈ [n, n + d] (from that centre) to [−1, 1] and
/// dividing x and z by the distance along y. Light rays (along z) keep one w, so depth
/// order along them is unchanged.
fn lispsm_warp(n: f32, d: f32) -> Mat4 {
    let f = n + d;
    let (a, b) = ((f + n) / (f - n), -2.0 * f * n / (f - n));
    Mat4::from_cols(Vec4::new(1.0, 0.0, 0.0, 0.0), Vec4::new(0.0, a, 0.0, 1.0), Vec4::new(0.0, 0.0, 1.0, 0.0), Vec4::new(0.0, b, 0.0, 0.0))
}

/// LiSPSM's optimal n (Wimmer et al. 04, generalised to a focused body): z_n the view
/// depth of the nearest receiver, d the receivers' extent along the projected view direction,
/// z_f = z_n + d sin γ, n = (z_n + √(z_f z_n)) / sin γ.
pub fn lispsm_n(z_near: f32, d: f32, sin_gamma: f32) -> f32 {
    let z_n = z_near / sin_gamma;
    let z_f = z_n + d * sin_gamma;
    (z_n + (z_f * z_n).sqrt()) / sin_gamma
}

/// LiSPSM with the optimal n, or `n` when given (tests: n → ∞ is uniform).
pub fn lispsm(ws_direction: Vec3, eye: &Eye, bounds: &Bounds, size: u32, margin: f32, pancake: bool, n: Option<f32>) -> LightProjection {
    let Some(up) = projected_view(ws_direction, eye.ws_forward) else {
        return uniform(ws_direction, eye, bounds, size, margin, pancake);
    };
    let receivers = visible_receivers(eye, bounds);
    let light = light_from_world(ws_direction, up);
    let ls: Vec<Vec3> = through(light, &receivers);
    let mut b = Bounds::EMPTY;
    ls.iter().for_each(|&p| b.grow(p));
    let d = (b.max.y - b.min.y).max(1e-4);
    let sin_gamma = ws_direction.normalize().cross(eye.ws_forward).length();
    let z_near = receivers.iter().map(|&p| eye.depth(p)).fold(f32::MAX, f32::min).max(eye.near());
    let n = n.unwrap_or_else(|| lispsm_n(z_near, d, sin_gamma));
    // The centre of projection: n before the receivers' nearest y, on the eye's x.
    let eye_ls = light.transform_point3(eye.ws_eye);
    let centre = Vec3::new(eye_ls.x, b.min.y - n, 0.0);
    let warp = lispsm_warp(n, d) * Mat4::from_translation(-centre) * light;
    let casters = if pancake { Vec::new() } else { casters_toward_light(&receivers, ws_direction, bounds) };
    let clip_from_world = fit(&through(warp, &receivers), &through(warp, &casters), size, margin) * warp;
    single(clip_from_world, ws_direction, bounds)
}

/// PSM: the camera's post-perspective space (a virtual camera, slid back so every caster of
/// a visible receiver lies in front of it, with near and far fitted to the receivers), where
/// the sun is the point `l = clip_from_world · (−d, 0)`. With l.w > 0 the light is in front
/// of the viewer and the map is a perspective from l; with l.w < 0 (sun behind the viewer)
/// it lies "beyond infinity" and the order along its rays is reversed, which flipping the map's
/// depth restores; with l.w ≈ 0 it is at infinity and the map orthographic.
pub fn psm(ws_direction: Vec3, eye: &Eye, bounds: &Bounds, size: u32, margin: f32, pancake: bool) -> LightProjection {
    if projected_view(ws_direction, eye.ws_forward).is_none() {
        return uniform(ws_direction, eye, bounds, size, margin, pancake);
    }
    let receivers = visible_receivers(eye, bounds);
    let casters = casters_toward_light(&receivers, ws_direction, bounds);
    let depth = |p: &Vec3| eye.depth(*p);
    let receiver_near = receivers.iter().map(depth).fold(f32::MAX, f32::min).max(eye.near());
    let receiver_far = receivers.iter().map(depth).fold(f32::MIN, f32::max).max(receiver_near * 1.001);
    // Slide back so that the casters are at least `receiver_near` in front (keeping the
    // warp's strength at the receivers where casters allow it).
    let caster_near = casters.iter().map(depth).fold(f32::MAX, f32::min);
    let slide = (receiver_near - caster_near).max(0.0);
    let virtual_eye = eye.ws_eye - eye.ws_forward * slide;
    let (near, far) = (receiver_near.min(caster_near + slide), receiver_far + slide);
    // The virtual camera: the real one's orientation and field of view.
    let camera_from_world = Mat4::look_at_rh(virtual_eye, virtual_eye + eye.ws_forward, camera_up(eye));
    let (tan_x, tan_y) = tan_half_fov(eye);
    let clip_from_camera = Mat4::perspective_rh(2.0 * tan_y.atan(), tan_x / tan_y, near, far);
    let pps_from_world = clip_from_camera * camera_from_world;
    let l = pps_from_world * (-ws_direction.normalize()).extend(0.0);
    let pp_receivers = through(pps_from_world, &receivers);
    let pp_casters = if pancake { Vec::new() } else { through(pps_from_world, &casters) };
    let light_from_pps = if l.w.abs() < 1e-3 * l.xyz().length() {
        // At infinity: parallel light in post-perspective space, along −l.xyz.
        let dir = -l.xyz().normalize();
        let light = Mat4::look_at_rh(Vec3::ZERO, dir, up_for(dir));
        fit(&through(light, &pp_receivers), &through(light, &pp_casters), size, margin) * light
    } else {
        let at = l.xyz() / l.w;
        let mut b = Bounds::EMPTY;
        pp_receivers.iter().for_each(|&p| b.grow(p));
        let look = (b.center() - at).normalize();
        let light = Mat4::look_at_rh(at, at + look, up_for(look));
        // A 90° perspective (x/−z, y/−z) then a fit of its NDC; depth from the distance −z.
        let t = |p: Vec3| {
            let q = light.transform_point3(p);
            Vec3::new(q.x / -q.z, q.y / -q.z, -q.z)
        };
        let (mut lo, mut hi) = (Vec3::splat(f32::MAX), Vec3::splat(f32::MIN));
        for p in pp_receivers.iter().map(|&p| t(p)) {
            lo = lo.min(p);
            hi = hi.max(p);
        }
        for p in pp_casters.iter().map(|&p| t(p)) {
            lo.z = lo.z.min(p.z);
            hi.z = hi.z.max(p.z);
        }
        let (dist_near, dist_far) = ((lo.z * 0.999).max(1e-6), hi.z * 1.001);
        // Reversed-Z perspective: nearest the (post-perspective) light to 1.
        let projection = Mat4::perspective_rh(std::f32::consts::FRAC_PI_2, 1.0, dist_far, dist_near);
        let grow = 1.0 + 2.0 * margin / size as f32;
        let half = (0.5 * (hi - lo).truncate()).max(glam::Vec2::splat(1e-6)) * grow;
        let c = 0.5 * (hi + lo).truncate();
        // NDC x = x/−z here; scale and offset it in clip space (x' = (x − c w) / half).
        let fit_xy = Mat4::from_cols(
            Vec4::new(1.0 / half.x, 0.0, 0.0, 0.0),
            Vec4::new(0.0, 1.0 / half.y, 0.0, 0.0),
            Vec4::new(0.0, 0.0, 1.0, 0.0),
            Vec4::new(-c.x / half.x, -c.y / half.y, 0.0, 1.0),
        );
        let mut m = fit_xy * projection * light;
        if l.w < 0.0 {
            // Inverted light: the true order along each ray is the reverse, z → w − z.
            m = Mat4::from_cols(Vec4::X, Vec4::Y, Vec4::new(0.0, 0.0, -1.0, 0.0), Vec4::new(0.0, 0.0, 1.0, 1.0)) * m;
        }
        m
    };
    let clip_from_world = light_from_pps * pps_from_world;
    single(clip_from_world, ws_direction, bounds)
}

/// The camera's up axis in world space.
fn camera_up(eye: &Eye) -> Vec3 {
    let top = eye.world_from_clip.project_point3(Vec3::new(0.0, 1.0, 1.0)) - eye.world_from_clip.project_point3(Vec3::new(0.0, 0.0, 1.0));
    (top - eye.ws_forward * top.dot(eye.ws_forward)).normalize()
}

/// tan of the half fields of view (x, y).
fn tan_half_fov(eye: &Eye) -> (f32, f32) {
    let centre = eye.world_from_clip.project_point3(Vec3::new(0.0, 0.0, 1.0));
    let near = eye.depth(centre);
    let right = eye.world_from_clip.project_point3(Vec3::new(1.0, 0.0, 1.0));
    let top = eye.world_from_clip.project_point3(Vec3::new(0.0, 1.0, 1.0));
    ((right - centre).length() / near, (top - centre).length() / near)
}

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
        let band = if i > 0 { super::CASCADE_BLEND * (splits[i] - splits[i - 1]) } else { 0.0 };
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shadow_map::light_space::texture_from_clip;

    /// `columns`' 200 m ground with 6 m columns, its camera and its low sun (10° up).
    fn columns() -> (Bounds, Eye, Vec3) {
        let bounds = Bounds { min: Vec3::new(-100.0, 0.0, -100.0), max: Vec3::new(100.0, 6.0, 100.0) };
        let eye = eye_at(Vec3::new(0.0, 1.7, 26.0), Vec3::new(0.0, 1.0, 0.0));
        let (e, a) = (10f32.to_radians(), 30f32.to_radians());
        let sun = -Vec3::new(e.cos() * a.sin(), e.sin(), e.cos() * a.cos());
        (bounds, eye, sun)
    }

    fn eye_at(ws_eye: Vec3, target: Vec3) -> Eye {
        let camera_from_world = Mat4::look_at_rh(ws_eye, target, Vec3::Y);
        let clip_from_world = Mat4::perspective_rh(50f32.to_radians(), 1.0, 400.0, 0.1) * camera_from_world;
        Eye { world_from_clip: clip_from_world.inverse(), ws_eye, ws_forward: (target - ws_eye).normalize(), perspective: true }
    }

    fn to_texture(face: &Face, p: Vec3) -> Vec3 {
        (texture_from_clip() * face.clip_from_world).project_point3(p)
    }

    /// Visible ground and column points of `columns`, inside the camera frustum.
    fn visible_points(eye: &Eye, bounds: &Bounds) -> Vec<Vec3> {
        let clip_from_world = eye.world_from_clip.inverse();
        let mut out = Vec::new();
        for i in 0..400 {
            let t = i as f32 * 0.61803;
            let p = Vec3::new(-90.0 + 180.0 * t.fract(), 5.9 * (t * 7.31).fract(), -95.0 + 190.0 * (t * 3.7).fract());
            let q = clip_from_world * p.extend(1.0);
            let ndc = q.xyz() / q.w;
            if q.w > 0.0 && ndc.x.abs() < 1.0 && ndc.y.abs() < 1.0 && ndc.z > 0.0 && p.cmpge(bounds.min).all() && p.cmple(bounds.max).all() {
                out.push(p);
            }
        }
        assert!(out.len() > 50, "{} visible test points", out.len());
        out
    }

    /// Every visible receiver lands inside its face, and a caster between it and the light
    /// (up to the scene's end, possibly behind the camera) lands on the same texel with a
    /// larger (nearer-the-light) reversed-Z depth: the warp keeps the shadow test valid.
    fn assert_casts(p: &LightProjection, eye: &Eye, bounds: &Bounds, sun: Vec3, size: u32, what: &str) {
        let face_of = |q: Vec3| -> usize {
            if p.layout != Layout::Cascades {
                return 0;
            }
            let d = eye.depth(q);
            p.cascade_ends.iter().take(p.faces.len() - 1).position(|&end| d < end).unwrap_or(p.faces.len() - 1)
        };
        for r in visible_points(eye, bounds) {
            let face = &p.faces[face_of(r)];
            let t = to_texture(face, r);
            assert!(t.x > 0.0 && t.x < 1.0 && t.y > 0.0 && t.y < 1.0 && t.z > 0.0 && t.z < 1.0, "{what}: receiver {r} → {t}");
            for s in [0.5, 3.0, 12.0] {
                let c = r - sun * s;
                if c.y > bounds.max.y {
                    continue;
                }
                let tc = to_texture(face, c);
                let texel_error = (tc.truncate() - t.truncate()).abs().max_element() * size as f32;
                assert!(texel_error < 0.05, "{what}: caster {c} of {r} is {texel_error} texels away");
                // Pancaked casters clamp to depth 1: still nearer.
                assert!(tc.z.min(1.0) > t.z || tc.z >= 1.0, "{what}: caster {c} depth {} not nearer than receiver {}", tc.z, t.z);
            }
        }
    }

    #[test]
    fn every_warp_keeps_receivers_in_the_map_and_casters_on_their_texel() {
        let (bounds, eye, sun) = columns();
        for pancake in [true, false] {
            for warp in [Warp::Uniform, Warp::Lispsm, Warp::Psm, Warp::Cascades { count: 4, lambda: 0.8 }, Warp::Cascades { count: 1, lambda: 0.8 }] {
                let p = directional(warp, sun, &eye, &bounds, 2048, 2.0, pancake);
                assert_casts(&p, &eye, &bounds, sun, 2048, &format!("{warp:?} pancake {pancake}"));
            }
        }
    }

    #[test]
    fn psm_handles_the_sun_behind_the_viewer_and_casters_behind_the_camera() {
        let (bounds, _, _) = columns();
        // Looking north-west with the sun low behind the viewer's back: l.w < 0 (inverted),
        // and casters of the nearest receivers stand behind the camera.
        let eye = eye_at(Vec3::new(10.0, 1.7, 30.0), Vec3::new(0.0, 0.5, 0.0));
        let behind = (eye.ws_forward * Vec3::new(1.0, 0.0, 1.0) + Vec3::new(0.0, -0.25, 0.0)).normalize();
        let p = psm(behind, &eye, &bounds, 2048, 2.0, true);
        assert_casts(&p, &eye, &bounds, behind, 2048, "sun behind");
        // Facing the sun: l.w > 0, the regular case; and a sun across the view: l.w ≈ 0.
        let facing = (-eye.ws_forward * Vec3::new(1.0, 0.0, 1.0) + Vec3::new(0.0, -0.3, 0.0)).normalize();
        assert_casts(&psm(facing, &eye, &bounds, 2048, 2.0, true), &eye, &bounds, facing, 2048, "sun ahead");
        let right = eye.ws_forward.cross(Vec3::Y).normalize();
        let across = (right + Vec3::new(0.0, -0.3, 0.0)).normalize();
        assert_casts(&psm(across, &eye, &bounds, 2048, 2.0, true), &eye, &bounds, across, 2048, "sun across");
    }

    #[test]
    fn lispsm_with_n_to_infinity_is_the_uniform_map() {
        let (bounds, eye, sun) = columns();
        let far = lispsm(sun, &eye, &bounds, 2048, 2.0, true, Some(1e7));
        let flat = uniform(sun, &eye, &bounds, 2048, 2.0, true);
        for r in visible_points(&eye, &bounds) {
            let (a, b) = (to_texture(&far.faces[0], r), to_texture(&flat.faces[0], r));
            assert!((a.truncate() - b.truncate()).abs().max_element() < 2e-3, "{r}: {a} vs {b}");
        }
        // The optimal n is finite here and does warp: near receivers get more texels.
        let opt = lispsm(sun, &eye, &bounds, 2048, 2.0, true, None);
        let near = Vec3::new(0.0, 0.0, 20.0);
        let span = |p: &LightProjection| (to_texture(&p.faces[0], near) - to_texture(&p.faces[0], near + Vec3::X * 0.5)).truncate().length();
        assert!(span(&opt) > 2.0 * span(&flat), "LiSPSM near span {} vs uniform {}", span(&opt), span(&flat));
    }

    #[test]
    fn lispsm_n_follows_the_formula_and_falls_back_when_light_and_view_are_parallel() {
        // sin γ = 1: n = z_n + √(z_n z_f) with z_f = z_n + d.
        assert!((lispsm_n(1.0, 99.0, 1.0) - 11.0).abs() < 1e-5);
        // A smaller sin γ pushes n out (less warp).
        assert!(lispsm_n(1.0, 99.0, 0.2) > lispsm_n(1.0, 99.0, 0.6));
        let (bounds, eye, _) = columns();
        let along_view = (eye.ws_forward + Vec3::new(0.0, -0.01, 0.0)).normalize();
        let l = lispsm(along_view, &eye, &bounds, 1024, 1.0, true, None);
        let u = uniform(along_view, &eye, &bounds, 1024, 1.0, true);
        assert_eq!(l.faces, u.faces);
        assert_eq!(psm(along_view, &eye, &bounds, 1024, 1.0, true).faces, u.faces);
    }

    #[test]
    fn cascades_cover_their_slices_and_split_between_log_and_uniform() {
        let s = practical_splits(1.0, 100.0, 4, 1.0);
        assert!((s[2] - 10.0).abs() < 1e-4 && (s[4] - 100.0).abs() < 1e-3, "logarithmic {s:?}");
        let s = practical_splits(1.0, 100.0, 4, 0.0);
        assert!((s[2] - 50.5).abs() < 1e-4, "uniform {s:?}");
        let (bounds, eye, sun) = columns();
        let p = cascades(sun, &eye, &bounds, 2048, 2.0, true, 4, 0.8);
        assert_eq!(p.faces.len(), 4);
        let (near, far) = cascade_range(&eye, &bounds);
        let splits = practical_splits(near, far, 4, 0.8);
        for i in 0..4 {
            assert!((p.cascade_ends[i] - splits[i + 1]).abs() < 1e-3 * splits[i + 1]);
            // The slice, and the previous slice's blend band, lie inside the face.
            let start = if i > 0 { splits[i] - super::super::CASCADE_BLEND * (splits[i] - splits[i - 1]) } else { near };
            for c in receiver_body(&eye.slice_corners(start, splits[i + 1]), &bounds) {
                let t = to_texture(&p.faces[i], c);
                assert!(t.x >= 0.0 && t.x <= 1.0 && t.y >= 0.0 && t.y <= 1.0 && t.z >= 0.0 && t.z <= 1.0, "cascade {i}: {c} → {t}");
            }
        }
    }

    #[test]
    fn cascades_move_by_whole_texels_and_keep_their_size_as_the_camera_moves() {
        let (bounds, eye, sun) = columns();
        let size = 1024;
        let a = cascades(sun, &eye, &bounds, size, 2.0, true, 3, 0.8);
        // A small step and a small turn.
        let moved = eye_at(eye.ws_eye + Vec3::new(0.37, 0.0, -0.21), Vec3::new(0.37 + 0.4, 1.0, -0.21));
        let b = cascades(sun, &moved, &bounds, size, 2.0, true, 3, 0.8);
        assert_eq!(cascade_range(&eye, &bounds), cascade_range(&moved, &bounds), "the test should move within one step");
        let fixed = Vec3::new(1.3, 0.0, 4.2);
        for i in 0..3 {
            let (ta, tb) = (to_texture(&a.faces[i], fixed), to_texture(&b.faces[i], fixed));
            let shift = (tb - ta).truncate() * size as f32;
            assert!((shift - shift.round()).abs().max_element() < 0.02, "cascade {i}: moved by {shift} texels");
            let width = |p: &LightProjection| (to_texture(&p.faces[i], fixed + Vec3::X) - to_texture(&p.faces[i], fixed)).truncate().length();
            assert!((width(&a) / width(&b) - 1.0).abs() < 1e-3, "cascade {i} changed size");
        }
    }

    #[test]
    fn an_orthographic_camera_gets_uniform_maps_and_cascades_that_still_cover_it() {
        let (bounds, _, sun) = columns();
        let (ws_eye, target) = (Vec3::new(0.0, 30.0, 60.0), Vec3::new(0.0, 0.0, 0.0));
        let clip_from_world = Mat4::orthographic_rh(-40.0, 40.0, -40.0, 40.0, 200.0, 0.1) * Mat4::look_at_rh(ws_eye, target, Vec3::Y);
        let eye = Eye { world_from_clip: clip_from_world.inverse(), ws_eye, ws_forward: (target - ws_eye).normalize(), perspective: false };
        // No perspective aliasing to undo: PSM and LiSPSM are the uniform map.
        let flat = directional(Warp::Uniform, sun, &eye, &bounds, 1024, 1.0, true);
        assert_eq!(directional(Warp::Psm, sun, &eye, &bounds, 1024, 1.0, true).faces, flat.faces);
        assert_eq!(directional(Warp::Lispsm, sun, &eye, &bounds, 1024, 1.0, true).faces, flat.faces);
        assert_casts(&flat, &eye, &bounds, sun, 1024, "orthographic uniform");
        let c = directional(Warp::Cascades { count: 3, lambda: 0.8 }, sun, &eye, &bounds, 1024, 1.0, true);
        assert_casts(&c, &eye, &bounds, sun, 1024, "orthographic cascades");
    }

    #[test]
    fn receiver_body_is_the_frustum_clipped_to_the_box() {
        let (bounds, eye, _) = columns();
        let (near, far) = eye.visible_depths(&bounds).unwrap();
        let body = receiver_body(&eye.slice_corners(near, far), &bounds);
        assert!(body.iter().all(|p| p.cmpge(bounds.min - 0.01).all() && p.cmple(bounds.max + 0.01).all()));
        // The visible ground ends where the frustum leaves the 100 m box (z = −100).
        let deepest = body.iter().map(|p| p.z).fold(f32::MAX, f32::min);
        assert!((deepest + 100.0).abs() < 0.01, "{deepest}");
        assert!(near < 1.0 && far > 100.0, "{near} {far}");
    }
}
