//! LiSPSM (Wimmer, Scherzer & Purgathofer 04): a perspective warp along the view direction
//! projected onto the shadow plane, with the optimal n.

use super::{Eye, casters_toward_light, fit, light_from_world, projected_view, single, through, uniform, visible_receivers};
use crate::shadow_map::light_space::LightProjection;
use glam::{Mat4, Vec3, Vec4};
use penumbra_scene::Bounds;

/// LiSPSM's warp in light space: a perspective along +y with its centre of projection `n`
/// before the receivers' nearest y, mapping y ∈ [n, n + d] (from that centre) to [−1, 1] and
/// dividing x and z by the distance along y. Light rays (along z) keep one w, so depth
/// order along them is unchanged.
pub(super) fn lispsm_warp(n: f32, d: f32) -> Mat4 {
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

