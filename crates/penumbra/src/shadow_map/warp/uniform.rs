//! The uniform map: one orthographic projection over the receivers the camera sees.

use super::{Eye, casters_toward_light, fit, light_from_world, projected_view, single, through, visible_receivers};
use crate::shadow_map::light_space::{LightProjection, up_for};
use glam::Vec3;
use penumbra_scene::Bounds;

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

