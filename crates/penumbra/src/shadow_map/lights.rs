//! Each light's map from the parameters: its projection (spot, cube or paraboloid around a
//! point, a warped directional map) and the light size PCSS assumes.

use super::light_space::{self, LightProjection};
use super::warp::{self, Warp};
use crate::frame::View;
use crate::params::Params;
use penumbra_scene::{AreaShape, Light, LightKind, Scene};

/// `omni`: the map of point lights (and of area lights, from their centre).
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
pub enum Omni {
    /// Six 90° perspective faces.
    Cube,
    /// Two hemispheres around ±Y (Brabec, Annen & Seidel 02).
    Paraboloid,
}

/// Whether a parameter changes this scene's maps: the warp and cascades only for a sun, `omni`
/// only for point and area lights, each filter's own parameters with it, the manual bias terms
/// with `bias=manual`.
pub fn applies(key: &str, params: &Params, scene: &Scene) -> bool {
    use super::bias::BiasMode;
    use super::filter::FilterKind;
    let sun = scene.lights.iter().any(|l| matches!(l.kind, LightKind::Directional { .. }));
    let omni = scene.lights.iter().any(|l| matches!(l.kind, LightKind::Point { .. } | LightKind::Area(_)));
    let filter: FilterKind = params.choice("filter");
    match key {
        "omni" => omni,
        "warp" => sun,
        "cascades" | "lambda" => sun && params.choice::<warp::WarpKind>("warp") == warp::WarpKind::Cascades,
        "taps" => matches!(filter, FilterKind::Pcf | FilterKind::Poisson | FilterKind::Pcss),
        "radius" => matches!(filter, FilterKind::Poisson | FilterKind::Vsm | FilterKind::Esm),
        "light_size" => filter == FilterKind::Pcss,
        "constant_bias" | "slope_bias" | "normal_offset" | "receiver_plane" => params.choice::<BiasMode>("bias") == BiasMode::Manual,
        _ => true,
    }
}

/// The map settings every light's projection shares.
pub struct MapSettings {
    pub size: u32,
    /// Texels each face keeps around what it covers, for filter kernels and the normal offset.
    pub margin: f32,
    /// Directional maps clamp casters nearer the light onto the near plane.
    pub pancake: bool,
    pub omni: Omni,
    /// Directional lights' warp.
    pub warp: Warp,
}

/// The light's map: spot lights a perspective face fitted to the cone, point lights (and, as
/// a hard approximation from their centre, area lights) a cube or dual paraboloid, directional
/// lights a map over the receivers the camera sees, uniform or warped.
pub fn projection(scene: &Scene, light: &Light, view: &View, settings: &MapSettings) -> LightProjection {
    let bounds = scene.bounds();
    let &MapSettings { size, margin, pancake, omni, warp } = settings;
    match light.kind {
        LightKind::Directional { ws_direction, .. } => {
            let eye = warp::Eye {
                world_from_clip: view.frustum_clip_from_world.inverse(),
                ws_eye: view.ws_eye,
                ws_forward: view.ws_forward,
                perspective: view.perspective,
            };
            warp::directional(warp, ws_direction, &eye, &bounds, size, margin, pancake)
        }
        LightKind::Spot { ws_position, ws_direction, outer_cone, .. } => light_space::spot(ws_position, ws_direction, outer_cone, &bounds, size, margin),
        LightKind::Point { .. } | LightKind::Area(_) => {
            let centre = light.ws_hard_shadow_point(scene).truncate();
            match omni {
                Omni::Cube => light_space::cube(centre, &bounds, size, margin),
                Omni::Paraboloid => light_space::paraboloid(centre, &bounds, size, margin),
            }
        }
    }
}

/// The PCSS light size: `light_size` when set, else the area light's extent (a rectangle's
/// mean side, a disk's or sphere's diameter, a mesh's bounding-box diagonal), else 10 cm for
/// point and spot lights and the sun's angular diameter (0.53°) for directional ones.
pub fn light_size(params: &Params, scene: &Scene, kind: &LightKind) -> f32 {
    let set = params.float("light_size") as f32;
    if set > 0.0 {
        return set;
    }
    match kind {
        LightKind::Directional { .. } => 0.0093,
        LightKind::Point { .. } | LightKind::Spot { .. } => 0.1,
        LightKind::Area(area) => match area.shape {
            AreaShape::Rect { u_half, v_half, .. } => u_half.length() + v_half.length(),
            AreaShape::Disk { radius, .. } | AreaShape::Sphere { radius, .. } => 2.0 * radius,
            AreaShape::Mesh => scene.meshes[area.mesh].bounds().extent().length(),
        },
    }
}
