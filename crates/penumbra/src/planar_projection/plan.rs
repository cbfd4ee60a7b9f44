//! What each light draws, decided once per scene on the CPU: per receiver, its shadow matrix
//! and the occluder meshes that can cast onto it.

use super::receivers::Receiver;
use super::shadow_matrix::{plane_facing_light, shadow_matrix};
use crate::alpha_casters::Cast;
use crate::frame::View;
use crate::gpu_scene::GpuScene;
use bytemuck::{Pod, Zeroable};
use glam::{Mat4, Vec3, Vec4};
use penumbra_scene::{Bounds, LightKind, Scene};
use std::ops::Range;

/// Receivers per stencil batch: ids 1..=255 of an 8-bit stencil (0 is "no receiver").
pub const STENCIL_IDS: usize = 255;

/// Occluder points closer to a receiver's plane than this fraction of the scene's largest
/// coordinate cast nothing on it (float noise of points lying on the plane).
const PLANE_EPSILON_RELATIVE: f32 = 1e-5;

/// One (light, receiver) pair as `Projection` in planar_projection.wgsl reads it.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Debug, PartialEq)]
pub struct GpuPlanarProjection {
    /// The camera's clip_from_world × the receiver's shadow matrix for this light.
    pub clip_from_world: [[f32; 4]; 4],
    /// The receiver's plane, oriented so the light is on its positive side.
    pub ws_plane: [f32; 4],
    /// The light as a homogeneous point (w = 0: directional).
    pub ws_light: [f32; 4],
    /// Occluder points at most this far in front of the plane cast nothing on it.
    pub plane_epsilon: f32,
    pub _pad: [f32; 3],
}

impl GpuPlanarProjection {
    /// `ws_plane` oriented toward `light`; `epsilon` the plane distance below which points cast nothing.
    pub fn to_gpu(view: &View, shadow: Mat4, ws_plane: Vec4, light: Vec4, epsilon: f32) -> GpuPlanarProjection {
        GpuPlanarProjection {
            clip_from_world: (view.clip_from_world * shadow).to_cols_array_2d(),
            ws_plane: ws_plane.to_array(),
            ws_light: light.to_array(),
            plane_epsilon: epsilon,
            _pad: [0.0; 3],
        }
    }
}

/// One receiver's work for one light.
#[derive(Clone, Debug, PartialEq)]
pub struct ReceiverDraw {
    /// Stencil id within its batch, 1..=255.
    pub stencil: u32,
    /// The receiver's triangles in the technique's receiver index buffer.
    pub receiver_indices: Range<u32>,
    pub double_sided: bool,
    /// Index of its `GpuPlanarProjection` (passed as first_instance).
    pub projection: u32,
    /// The meshes that can cast onto it.
    pub occluders: Vec<Occluder>,
}

/// One mesh projected onto a receiver.
#[derive(Clone, Debug, PartialEq)]
pub struct Occluder {
    /// Its range in `GpuScene::indices`.
    pub indices: Range<u32>,
    /// Which projection pipeline draws it (never `Cast::Nothing`).
    pub cast: Cast,
    /// Its material, whose texture a cut-out or a textured translucent caster binds.
    pub material: u32,
}

/// Every light's receiver draws in stencil batches, and the projections they index.
pub struct Plan {
    pub projections: Vec<GpuPlanarProjection>,
    pub lights: Vec<Vec<Vec<ReceiverDraw>>>,
}

fn corners(b: &Bounds) -> [Vec4; 8] {
    std::array::from_fn(|i| {
        Vec3::new([b.min.x, b.max.x][i & 1], [b.min.y, b.max.y][(i >> 1) & 1], [b.min.z, b.max.z][(i >> 2) & 1]).extend(1.0)
    })
}

/// Builds the plan. `receiver_ranges[r]` is receiver r's range in the receiver index buffer;
/// `casts[m]` what mesh m casts (meshes that cast nothing are no occluders). Cost: lights ×
/// receivers × meshes bounding-box tests.
pub fn plan(scene: &Scene, gpu_scene: &GpuScene, view: &View, receivers: &[Receiver], receiver_ranges: &[Range<u32>], casts: &[Cast]) -> Plan {
    let mesh_bounds: Vec<Bounds> = scene
        .meshes
        .iter()
        .map(|m| {
            let mut b = Bounds::EMPTY;
            m.ws_positions.iter().for_each(|&p| b.grow(p));
            b
        })
        .collect();
    let scene_bounds = scene.bounds();
    let ws_max_abs = if scene_bounds.is_empty() { 1.0 } else { scene_bounds.min.abs().max(scene_bounds.max.abs()).max_element() };
    let mut projections = Vec::new();
    let mut lights = Vec::new();
    for light in &scene.lights {
        let ws_light = light.ws_hard_shadow_point(scene);
        // An area light stands in as a point at its centre; its own emitter casts nothing.
        let emitter = match &light.kind {
            LightKind::Area(area) => Some(area.mesh),
            _ => None,
        };
        let mut draws = Vec::new();
        for (r, receiver) in receivers.iter().enumerate() {
            let double_sided = scene.materials[scene.meshes[receiver.mesh].material].double_sided;
            // A single-sided receiver lit from behind is S_l = 0 already.
            let Some(plane) = plane_facing_light(receiver.ws_plane, ws_light).filter(|p| double_sided || *p == receiver.ws_plane) else {
                continue;
            };
            let Some(shadow) = shadow_matrix(plane, ws_light) else { continue };
            let epsilon = (PLANE_EPSILON_RELATIVE * ws_max_abs).max(2.0 * receiver.flatness);
            let light_distance = plane.dot(ws_light);
            let occluders: Vec<Occluder> = (0..scene.meshes.len())
                .filter(|&m| Some(m) != emitter && casts[m] != Cast::Nothing && !gpu_scene.mesh_indices[m].indices.is_empty())
                .filter(|&m| {
                    let d = corners(&mesh_bounds[m]).map(|c| plane.dot(c));
                    // Some of the mesh must be in front of the plane and, for a positional
                    // light, nearer the plane than the light.
                    let in_front = d.iter().any(|&d| d > epsilon);
                    let below_light = ws_light.w == 0.0 || d.iter().any(|&d| d * ws_light.w < light_distance);
                    in_front && below_light
                })
                .map(|m| Occluder { indices: gpu_scene.mesh_indices[m].indices.clone(), cast: casts[m], material: scene.meshes[m].material as u32 })
                .collect();
            if occluders.is_empty() {
                continue;
            }
            let projection = projections.len() as u32;
            projections.push(GpuPlanarProjection::to_gpu(view, shadow, plane, ws_light, epsilon));
            draws.push(ReceiverDraw { stencil: 0, receiver_indices: receiver_ranges[r].clone(), double_sided, projection, occluders });
        }
        let batches = draws
            .chunks(STENCIL_IDS)
            .map(|batch| batch.iter().enumerate().map(|(i, d)| ReceiverDraw { stencil: i as u32 + 1, ..d.clone() }).collect())
            .collect();
        lights.push(batches);
    }
    Plan { projections, lights }
}
