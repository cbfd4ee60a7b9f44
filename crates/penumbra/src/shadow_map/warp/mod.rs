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

mod cascades;
mod lispsm;
mod psm;
#[cfg(test)]
mod tests;
mod uniform;

pub use cascades::cascades;
#[cfg(test)]
pub use cascades::{cascade_range, practical_splits};
pub use lispsm::lispsm;
#[cfg(test)]
pub use lispsm::lispsm_n;
pub use psm::psm;
pub use uniform::uniform;

use super::light_space::{Face, Layout, LightProjection, corners};
use crate::params::Params;
use glam::{Mat4, Vec3, Vec4};
use penumbra_scene::Bounds;

/// `warp`: the words.
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
pub enum WarpKind {
    Uniform,
    Psm,
    Lispsm,
    Cascades,
}

/// Which warp a directional light's map uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Warp {
    Uniform,
    Psm,
    Lispsm,
    Cascades { count: usize, lambda: f32 },
}

impl Warp {
    /// `warp`, with `cascades` and `lambda` for cascades.
    pub fn from_params(params: &Params) -> Warp {
        match params.choice("warp") {
            WarpKind::Uniform => Warp::Uniform,
            WarpKind::Psm => Warp::Psm,
            WarpKind::Lispsm => Warp::Lispsm,
            WarpKind::Cascades => Warp::Cascades { count: params.int("cascades") as usize, lambda: params.float("lambda") as f32 },
        }
    }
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
pub(super) fn light_from_world(ws_direction: Vec3, up: Vec3) -> Mat4 {
    Mat4::look_at_rh(Vec3::ZERO, ws_direction, up)
}

/// The view direction projected onto the shadow plane (perpendicular to the light), or None
/// when light and view are (nearly) parallel: sin γ below `MIN_SIN_GAMMA`.
pub(super) fn projected_view(ws_direction: Vec3, ws_forward: Vec3) -> Option<Vec3> {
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
pub(super) fn fit(points: &[Vec3], depth_points: &[Vec3], size: u32, margin: f32) -> Mat4 {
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
pub(super) fn through(m: Mat4, points: &[Vec3]) -> Vec<Vec3> {
    points.iter().map(|&p| m.project_point3(p)).collect()
}

/// The casters of `receivers`: each moved toward the light (−`ws_direction`) to where that
/// ray leaves the scene bounds. Only their depth matters (they share the receiver's texel).
pub(super) fn casters_toward_light(receivers: &[Vec3], ws_direction: Vec3, bounds: &Bounds) -> Vec<Vec3> {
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
pub(super) fn visible_receivers(eye: &Eye, bounds: &Bounds) -> Vec<Vec3> {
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

pub(super) fn single(clip_from_world: Mat4, ws_direction: Vec3, bounds: &Bounds) -> LightProjection {
    LightProjection::directional(vec![Face { clip_from_world }], Layout::Single, ws_direction, bounds, [0.0; 4])
}

