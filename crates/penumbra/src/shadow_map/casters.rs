//! What each light's caster pass draws: every mesh but the light's own emitter, minus what lies
//! behind a one-sided flat emitter, from the scene's buffers, an index buffer of its own, or
//! (paraboloids) a tessellation of its own; and the pass itself, one viewport per face, each
//! drawing only the clusters of triangles its frustum can see.

use super::atlas::Atlas;
use super::gpu::GpuCaster;
use super::light_space::LightProjection;
use super::pipelines::Casters;
use super::tessellate;
use crate::gpu_scene::{GpuScene, MeshDraw};
use glam::{Vec3, Vec4};
use penumbra_gpu::layout;
use penumbra_gpu::wgpu;
use penumbra_scene::{AreaShape, LightKind, Scene};
use std::ops::Range;

/// A one-sided flat emitter's plane (n, −n · centre), n the side it emits toward; zero for
/// every other light. Nothing behind it can shadow a point it lights (a segment from the front
/// to the plane stays in front), so the caster passes drop it: otherwise a ceiling just above
/// the light's centre fills the paraboloid's margin past the rim and the cube's side faces,
/// where PCSS's wide blocker search finds it (cornell's PCSS: 0.39 % misclassified with the
/// ceiling and none without it for the paraboloid, S_l RMSE 0.098 → 0.04 for the cube).
pub fn emitter_plane(kind: &LightKind) -> Vec4 {
    let LightKind::Area(area) = kind else { return Vec4::ZERO };
    let (centre, normal) = match area.shape {
        AreaShape::Rect { center, u_half, v_half } => (center, u_half.cross(v_half).normalize()),
        AreaShape::Disk { center, normal, .. } => (center, normal),
        AreaShape::Sphere { .. } | AreaShape::Mesh => return Vec4::ZERO,
    };
    if area.two_sided { Vec4::ZERO } else { normal.extend(-normal.dot(centre)) }
}

/// Whether triangle `t` of `ws_positions` can cast for a light with `emitter_plane`: not
/// wholly behind it (always, for a zero plane).
pub fn can_cast(ws_emitter_plane: Vec4, ws_positions: &[Vec3], t: &[u32; 3]) -> bool {
    !t.iter().all(|&v| ws_emitter_plane.dot(ws_positions[v as usize].extend(1.0)) < 0.0)
}

/// The index ranges of the scene's index buffer that cast: every mesh but `excluded`,
/// adjacent ranges merged.
pub(crate) fn caster_ranges(gpu_scene: &GpuScene, excluded: Option<usize>) -> Vec<Range<u32>> {
    let mut ranges: Vec<Range<u32>> = Vec::new();
    let mut draws: Vec<Range<u32>> =
        gpu_scene.mesh_indices.iter().enumerate().filter(|(i, _)| Some(*i) != excluded).map(|(_, d)| d.indices.clone()).collect();
    draws.sort_by_key(|r| r.start);
    for r in draws.into_iter().filter(|r| !r.is_empty()) {
        match ranges.last_mut() {
            Some(last) if last.end == r.start => last.end = r.end,
            _ => ranges.push(r),
        }
    }
    ranges
}

/// Indices into the scene's vertex buffer of every triangle of every mesh but `excluded` that
/// is not wholly behind `ws_emitter_plane`, and their clusters.
fn indices_in_front(scene: &Scene, gpu_scene: &GpuScene, excluded: Option<usize>, ws_emitter_plane: Vec4) -> (Vec<u32>, Vec<Cluster>) {
    let mut out = Vec::new();
    let mut clusters = Vec::new();
    for (i, mesh) in scene.meshes.iter().enumerate().filter(|(i, _)| Some(*i) != excluded) {
        let base = gpu_scene.mesh_first_vertex[i];
        let casting: Vec<[u32; 3]> = mesh.triangles.iter().filter(|t| can_cast(ws_emitter_plane, &mesh.ws_positions, t)).copied().collect();
        clusters.extend(Cluster::split(&mesh.ws_positions, &casting, out.len() as u32));
        out.extend(casting.iter().flat_map(|t| t.map(|v| base + v)));
    }
    (out, clusters)
}

/// Triangles per cluster: few enough that a face skips most of what it cannot see, enough that
/// a million-triangle mesh is a few hundred draws.
const CLUSTER_TRIANGLES: usize = 4096;

/// A run of consecutive triangles of a caster index buffer and the box around them. A face
/// draws only the clusters not wholly outside one of its four side planes: the rasterizer would
/// clip those triangles away anyway, so the map is the same, but llvmpipe shades every vertex of
/// every face first (sphere-box-point-1m's cube at 1080p: casters 245 → 185 ms, the sphere
/// drawn into one face instead of six).
#[derive(Clone, Debug, PartialEq)]
struct Cluster {
    indices: Range<u32>,
    ws_min: Vec3,
    ws_max: Vec3,
}

impl Cluster {
    /// The clusters of `triangles` (vertices of `ws_positions`), whose indices start at
    /// `first_index` in their index buffer.
    fn split(ws_positions: &[Vec3], triangles: &[[u32; 3]], first_index: u32) -> Vec<Cluster> {
        let mut start = first_index;
        triangles
            .chunks(CLUSTER_TRIANGLES)
            .map(|chunk| {
                let points = chunk.iter().flatten().map(|&v| ws_positions[v as usize]);
                let (ws_min, ws_max) = points.fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| (lo.min(p), hi.max(p)));
                let end = start + 3 * chunk.len() as u32;
                let cluster = Cluster { indices: start..end, ws_min, ws_max };
                start = end;
                cluster
            })
            .collect()
    }

    /// Whether the box lies wholly outside one of the side planes of the face's clip space,
    /// −w ≤ x ≤ w and −w ≤ y ≤ w: each is a half-space of world space (a row of
    /// `clip_from_world` plus or minus the w row), so the box is outside it when its corner
    /// farthest along the plane's normal is. Near and far are not tested: pancaking clamps
    /// what lies before the near plane instead of clipping it.
    fn outside(&self, clip_from_world: &glam::Mat4) -> bool {
        let (x, y, w) = (clip_from_world.row(0), clip_from_world.row(1), clip_from_world.row(3));
        [w + x, w - x, w + y, w - y].iter().any(|plane| {
            let farthest = Vec3::select(plane.truncate().cmpge(Vec3::ZERO), self.ws_max, self.ws_min);
            plane.dot(farthest.extend(1.0)) < 0.0
        })
    }
}

/// The index ranges of `clusters` a face with `clip_from_world` draws, adjacent ones merged.
fn face_draws(clusters: &[Cluster], clip_from_world: &glam::Mat4) -> Vec<Range<u32>> {
    let mut ranges: Vec<Range<u32>> = Vec::new();
    for cluster in clusters.iter().filter(|c| !c.outside(clip_from_world)) {
        match ranges.last_mut() {
            Some(last) if last.end == cluster.indices.start => last.end = cluster.indices.end,
            _ => ranges.push(cluster.indices.clone()),
        }
    }
    ranges
}

/// The clusters of the scene's index buffer (`mesh_indices`, GpuScene's) over every mesh but
/// `excluded`.
fn scene_clusters(scene: &Scene, mesh_indices: &[MeshDraw], excluded: Option<usize>) -> Vec<Cluster> {
    let mut clusters: Vec<Cluster> = Vec::new();
    for (i, mesh) in scene.meshes.iter().enumerate().filter(|(i, _)| Some(*i) != excluded) {
        clusters.extend(Cluster::split(&mesh.ws_positions, &mesh.triangles, mesh_indices[i].indices.start));
    }
    clusters.sort_by_key(|c| c.indices.start);
    clusters
}

/// A paraboloid light's casters, tessellated for it (tessellate.rs): position-only vertices.
struct TessellatedCasters {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
}

/// The buffers one light's caster pass draws from.
enum Geometry {
    /// The scene's index buffer.
    Scene,
    /// Cube maps of one-sided flat area lights: the scene's triangles in front of the emitter,
    /// an index buffer into the scene's vertices.
    InFront { indices: wgpu::Buffer },
    /// Paraboloids: their own tessellated casters.
    Tessellated { casters: TessellatedCasters },
}

/// One face of a light's caster pass: where it lies in the atlas, its caster bind group and the
/// index ranges it draws.
struct FaceDraws {
    origin: [u32; 2],
    group: wgpu::BindGroup,
    draws: Vec<Range<u32>>,
}

/// One light's caster pass: its faces and geometry.
pub struct LightCasters {
    faces: Vec<FaceDraws>,
    geometry: Geometry,
}

impl LightCasters {
    /// `paraboloid`: the light's faces are paraboloids (`projection.layout`), whose casters are
    /// tessellated for a map of `size` texels.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        device: &wgpu::Device,
        scene: &Scene,
        gpu_scene: &GpuScene,
        light: &penumbra_scene::Light,
        projection: &LightProjection,
        paraboloid: bool,
        caster_layout: &wgpu::BindGroupLayout,
        atlas: &Atlas,
    ) -> LightCasters {
        let ws_emitter_plane = emitter_plane(&light.kind);
        let excluded = light.emitter_mesh();
        // Each face's draws: paraboloids' clip space is not a matrix, so they draw everything.
        let (geometry, clusters, count) = if paraboloid {
            let meshes = scene.meshes.iter().enumerate().filter(|(i, _)| Some(*i) != excluded).map(|(_, m)| (m.ws_positions.as_slice(), m.triangles.as_slice()));
            let max_angle = tessellate::max_edge_angle(atlas.face, projection.paraboloid_scale);
            let t = tessellate::tessellate(meshes, projection.ws_position, ws_emitter_plane, max_angle);
            let casters = TessellatedCasters {
                vertices: penumbra_gpu::buffer_init(device, "shadow_map paraboloid casters", &t.ws_positions, wgpu::BufferUsages::VERTEX),
                indices: penumbra_gpu::buffer_init(device, "shadow_map paraboloid caster indices", &t.indices, wgpu::BufferUsages::INDEX),
            };
            (Geometry::Tessellated { casters }, None, t.indices.len() as u32)
        } else if ws_emitter_plane != Vec4::ZERO {
            let (indices, clusters) = indices_in_front(scene, gpu_scene, excluded, ws_emitter_plane);
            let buffer = penumbra_gpu::buffer_init(device, "shadow_map casters in front of the emitter", &indices, wgpu::BufferUsages::INDEX);
            (Geometry::InFront { indices: buffer }, Some(clusters), indices.len() as u32)
        } else {
            (Geometry::Scene, Some(scene_clusters(scene, &gpu_scene.mesh_indices, excluded)), 0)
        };
        let faces = projection
            .faces
            .iter()
            .enumerate()
            .map(|(i, face)| {
                let buffer = penumbra_gpu::uniform_buffer(device, "shadow_map face", &GpuCaster::to_gpu(face, projection, ws_emitter_plane));
                let draws = match &clusters {
                    Some(clusters) => face_draws(clusters, &face.clip_from_world),
                    None => vec![0..count],
                };
                FaceDraws { origin: atlas.origin(i), group: layout::bind_group(device, "shadow_map caster", caster_layout, &[buffer.as_entire_binding()]), draws }
            })
            .collect();
        LightCasters { faces, geometry }
    }

    /// The caster pass: depth (and, for VSM and ESM, `moments`) of every face into the atlas.
    pub fn record(
        &self,
        encoder: &mut wgpu::CommandEncoder,
        gpu_scene: &GpuScene,
        atlas_view: &wgpu::TextureView,
        face_texels: u32,
        pipelines: &Casters,
        moments: Option<wgpu::RenderPassColorAttachment<'_>>,
        stamps: Option<penumbra_gpu::PassTimestamps<'_>>,
    ) {
        let colour: Vec<_> = moments.into_iter().map(Some).collect();
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow_map casters"),
            color_attachments: &colour,
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: atlas_view,
                // reversed-Z: clear to the far plane
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let (vertices, indices) = match &self.geometry {
            Geometry::Scene => (&gpu_scene.vertices, &gpu_scene.indices),
            Geometry::InFront { indices } => (&gpu_scene.vertices, indices),
            Geometry::Tessellated { casters } => (&casters.vertices, &casters.indices),
        };
        pass.set_pipeline(pipelines.get(matches!(self.geometry, Geometry::Tessellated { .. })));
        pass.set_vertex_buffer(0, vertices.slice(..));
        pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
        let s = face_texels;
        for face in &self.faces {
            let [x, y] = face.origin;
            pass.set_viewport(x as f32, y as f32, s as f32, s as f32, 0.0, 1.0);
            pass.set_scissor_rect(x, y, s, s);
            pass.set_bind_group(2, &face.group, &[]);
            for range in &face.draws {
                pass.draw_indexed(range.clone(), 0, 0..1);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::shadow_map::light_space;
    use penumbra_scene::builtin;

    /// The scene's meshes one after the other in one index buffer, as GpuScene lays out
    /// single-sided meshes.
    fn mesh_indices(scene: &Scene) -> Vec<MeshDraw> {
        let mut start = 0;
        scene
            .meshes
            .iter()
            .map(|mesh| {
                let end = start + 3 * mesh.triangles.len() as u32;
                let draw = MeshDraw { indices: start..end, double_sided: false, flat: false };
                start = end;
                draw
            })
            .collect()
    }

    #[test]
    fn clusters_cover_every_triangle_once_inside_their_boxes() {
        let scene = builtin::by_name("sphere-box-10k").unwrap();
        let draws = mesh_indices(&scene);
        let clusters = scene_clusters(&scene, &draws, None);
        let total: u32 = scene.meshes.iter().map(|m| 3 * m.triangles.len() as u32).sum();
        assert_eq!(clusters.first().unwrap().indices.start, 0);
        assert_eq!(clusters.last().unwrap().indices.end, total);
        for pair in clusters.windows(2) {
            assert_eq!(pair[0].indices.end, pair[1].indices.start);
        }
        for (i, mesh) in scene.meshes.iter().enumerate() {
            for (t, triangle) in mesh.triangles.iter().enumerate() {
                let index = draws[i].indices.start + 3 * t as u32;
                let cluster = clusters.iter().find(|c| c.indices.contains(&index)).unwrap();
                for &v in triangle {
                    let p = mesh.ws_positions[v as usize];
                    assert!(p.cmpge(cluster.ws_min).all() && p.cmple(cluster.ws_max).all(), "{p} outside {cluster:?}");
                }
            }
        }
    }

    /// Every triangle with a vertex inside a cube face's frustum is drawn by that face, and a
    /// face that sees no part of the sphere draws none of it.
    #[test]
    fn each_cube_face_draws_what_it_sees_and_skips_the_rest() {
        let scene = builtin::by_name("sphere-box-point-100k").unwrap();
        let LightKind::Point { ws_position, .. } = scene.lights[0].kind else { panic!("a point light") };
        let projection = light_space::cube(ws_position, &scene.bounds(), 1024, 2.0);
        let draws = mesh_indices(&scene);
        let clusters = scene_clusters(&scene, &draws, None);
        let sphere = scene.meshes.iter().position(|m| m.name == "sphere").unwrap();
        let mut skipped_sphere = 0;
        for face in &projection.faces {
            let ranges = face_draws(&clusters, &face.clip_from_world);
            let drawn = |index: u32| ranges.iter().any(|r| r.contains(&index));
            for (i, mesh) in scene.meshes.iter().enumerate() {
                for (t, triangle) in mesh.triangles.iter().enumerate() {
                    let seen = triangle.iter().any(|&v| {
                        let q = face.clip_from_world * mesh.ws_positions[v as usize].extend(1.0);
                        q.w > 0.0 && q.x.abs() < q.w && q.y.abs() < q.w
                    });
                    assert!(!seen || drawn(draws[i].indices.start + 3 * t as u32), "mesh {i} triangle {t} is seen but not drawn");
                }
            }
            if !drawn(draws[sphere].indices.start) && !drawn(draws[sphere].indices.end - 1) {
                skipped_sphere += 1;
            }
        }
        // The light hangs above the sphere: only the −Y face sees it.
        assert_eq!(skipped_sphere, 5);
    }
}
