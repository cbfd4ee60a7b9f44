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
fn indices_in_front(scene: &Scene, gpu_scene: &GpuScene, excluded: Option<usize>, ws_emitter_plane: Vec4, light_facing: &[bool]) -> (Vec<u32>, Vec<Cluster>) {
    let mut out = Vec::new();
    let mut clusters = Vec::new();
    for (i, mesh) in scene.meshes.iter().enumerate().filter(|(i, _)| Some(*i) != excluded) {
        let base = gpu_scene.mesh_first_vertex[i];
        let casting: Vec<[u32; 3]> = mesh.triangles.iter().filter(|t| can_cast(ws_emitter_plane, &mesh.ws_positions, t)).copied().collect();
        clusters.extend(Cluster::split(&mesh.ws_positions, &casting, out.len() as u32, light_facing[i]));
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
    /// Only its triangles that face the light need be drawn (`light_facing_meshes`).
    light_facing: bool,
}

impl Cluster {
    /// The clusters of `triangles` (vertices of `ws_positions`), whose indices start at
    /// `first_index` in their index buffer.
    fn split(ws_positions: &[Vec3], triangles: &[[u32; 3]], first_index: u32, light_facing: bool) -> Vec<Cluster> {
        let mut start = first_index;
        triangles
            .chunks(CLUSTER_TRIANGLES)
            .map(|chunk| {
                let points = chunk.iter().flatten().map(|&v| ws_positions[v as usize]);
                let (ws_min, ws_max) = points.fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), p| (lo.min(p), hi.max(p)));
                let end = start + 3 * chunk.len() as u32;
                let cluster = Cluster { indices: start..end, ws_min, ws_max, light_facing };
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

/// What one face draws: index ranges with both sides of their triangles, and ranges of closed
/// meshes' triangles of which only those facing the light are drawn.
#[derive(Clone, Debug, Default, PartialEq)]
struct Draws {
    both_sides: Vec<Range<u32>>,
    light_facing: Vec<Range<u32>>,
}

/// The index ranges of `clusters` a face with `clip_from_world` draws, adjacent ones merged.
fn face_draws(clusters: &[Cluster], clip_from_world: &glam::Mat4) -> Draws {
    let mut draws = Draws::default();
    for cluster in clusters.iter().filter(|c| !c.outside(clip_from_world)) {
        let ranges = if cluster.light_facing { &mut draws.light_facing } else { &mut draws.both_sides };
        match ranges.last_mut() {
            Some(last) if last.end == cluster.indices.start => last.end = cluster.indices.end,
            _ => ranges.push(cluster.indices.clone()),
        }
    }
    draws
}

/// Per mesh of `scene`, the box of a watertight mesh wound counter-clockwise from outside
/// (`watertight_winding` 1), whose caster passes may draw only the triangles facing a light
/// outside that box ([`light_facing_meshes`]); None for every other mesh.
pub fn closed_mesh_boxes(scene: &Scene) -> Vec<Option<(Vec3, Vec3)>> {
    use rayon::prelude::*;
    scene
        .meshes
        .par_iter()
        .map(|mesh| {
            let closed = watertight_winding(&mesh.ws_positions, &mesh.triangles) == 1;
            closed.then(|| mesh.ws_positions.iter().fold((Vec3::INFINITY, Vec3::NEG_INFINITY), |(lo, hi), &p| (lo.min(p), hi.max(p))))
        })
        .collect()
}

/// The winding of a watertight mesh: 1 when its triangles wind counter-clockwise seen from
/// outside (a positive volume), −1 when clockwise, 0 when it is not watertight: every edge,
/// between vertices at bit-identical positions, walked exactly once each way. Exact positions
/// rather than shadow_volume's welding tolerance: a crack lets light through in the reference
/// too. One sort of the edges, not an adjacency map: 0.1 s rather than 4 s at a million
/// triangles.
fn watertight_winding(ws_positions: &[Vec3], triangles: &[[u32; 3]]) -> i8 {
    let mut first = std::collections::HashMap::with_capacity(ws_positions.len());
    let welded: Vec<u32> = ws_positions.iter().enumerate().map(|(i, p)| *first.entry(p.to_array().map(f32::to_bits)).or_insert(i as u32)).collect();
    if welded.len() >= 1 << 31 {
        return 0;
    }
    // Each directed edge a → b as (min, max, whether a < b), so that an edge's two walks sort
    // next to each other, the backward one first.
    let mut edges = Vec::with_capacity(3 * triangles.len());
    for t in triangles {
        let v = t.map(|i| welded[i as usize]);
        for (a, b) in [(v[0], v[1]), (v[1], v[2]), (v[2], v[0])] {
            if a == b {
                return 0;
            }
            edges.push(((a.min(b) as u64) << 33) | ((a.max(b) as u64) << 1) | (a < b) as u64);
        }
    }
    edges.sort_unstable();
    let paired = edges.len() % 2 == 0
        && edges.chunks_exact(2).enumerate().all(|(i, pair)| {
            let next = edges.get(2 * i + 2).map(|e| e >> 1);
            pair[0] >> 1 == pair[1] >> 1 && pair[0] & 1 == 0 && pair[1] & 1 == 1 && next != Some(pair[0] >> 1)
        });
    if !paired {
        return 0;
    }
    let volume: f64 = triangles
        .iter()
        .map(|t| {
            let [a, b, c] = t.map(|i| ws_positions[i as usize].as_dvec3());
            a.dot(b.cross(c))
        })
        .sum();
    if volume > 0.0 { 1 } else if volume < 0.0 { -1 } else { 0 }
}

/// Per mesh, whether a caster pass may draw only its triangles that face the light at
/// `ws_light` (None: a directional light, which lies outside everything): a closed mesh
/// ([`closed_mesh_boxes`]) with the light outside its box. A ray from the light meets such a
/// mesh first where it enters it, through a triangle facing the light, so the map is the same
/// without the other half, which the rasterizer no longer has to fill (sphere-box-1m's sun at
/// 1080p: casters 160 → 85 ms).
pub fn light_facing_meshes(closed_boxes: &[Option<(Vec3, Vec3)>], ws_light: Option<Vec3>) -> Vec<bool> {
    let outside = |(lo, hi): (Vec3, Vec3)| ws_light.is_none_or(|l| l.cmplt(lo).any() || l.cmpgt(hi).any());
    closed_boxes.iter().map(|b| b.is_some_and(outside)).collect()
}

/// The winding of the triangles that face the light in a face's framebuffer: unproject a
/// triangle that winds counter-clockwise in normalized device coordinates and see which side of it looks at the
/// light (a mirrored warp flips it).
fn light_facing_winding(clip_from_world: &glam::Mat4, projection: &LightProjection, ws_direction: Vec3) -> wgpu::FrontFace {
    let world_from_clip = clip_from_world.inverse();
    let [a, b, c] = [glam::vec3(0.0, 0.0, 0.5), glam::vec3(0.25, 0.0, 0.5), glam::vec3(0.0, 0.25, 0.5)].map(|p| world_from_clip.project_point3(p));
    let normal = (b - a).cross(c - a);
    let to_light = if projection.perspective { projection.ws_position - a } else { -ws_direction };
    if normal.dot(to_light) > 0.0 { wgpu::FrontFace::Ccw } else { wgpu::FrontFace::Cw }
}

/// The clusters of the scene's index buffer (`mesh_indices`, GpuScene's) over every mesh but
/// `excluded`; `light_facing` per mesh ([`light_facing_meshes`]).
fn scene_clusters(scene: &Scene, mesh_indices: &[MeshDraw], excluded: Option<usize>, light_facing: &[bool]) -> Vec<Cluster> {
    let mut clusters: Vec<Cluster> = Vec::new();
    for (i, mesh) in scene.meshes.iter().enumerate().filter(|(i, _)| Some(*i) != excluded) {
        clusters.extend(Cluster::split(&mesh.ws_positions, &mesh.triangles, mesh_indices[i].indices.start, light_facing[i]));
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

/// One face of a light's caster pass: where it lies in the atlas, its caster bind group, the
/// index ranges it draws and the winding of its triangles that face the light.
struct FaceDraws {
    origin: [u32; 2],
    group: wgpu::BindGroup,
    draws: Draws,
    light_facing: wgpu::FrontFace,
}

/// One light's caster pass: its faces and geometry.
pub struct LightCasters {
    faces: Vec<FaceDraws>,
    geometry: Geometry,
}

impl LightCasters {
    /// `paraboloid`: the light's faces are paraboloids (`projection.layout`), whose casters are
    /// tessellated for a map of `size` texels. `light_facing`: per mesh, whether only its
    /// triangles facing the light need be drawn ([`light_facing_meshes`]; paraboloids draw
    /// every triangle).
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
        light_facing: &[bool],
    ) -> LightCasters {
        let ws_emitter_plane = emitter_plane(&light.kind);
        let ws_direction = match light.kind {
            LightKind::Directional { ws_direction, .. } => ws_direction,
            _ => Vec3::ZERO,
        };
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
            let (indices, clusters) = indices_in_front(scene, gpu_scene, excluded, ws_emitter_plane, light_facing);
            let buffer = penumbra_gpu::buffer_init(device, "shadow_map casters in front of the emitter", &indices, wgpu::BufferUsages::INDEX);
            (Geometry::InFront { indices: buffer }, Some(clusters), indices.len() as u32)
        } else {
            (Geometry::Scene, Some(scene_clusters(scene, &gpu_scene.mesh_indices, excluded, light_facing)), 0)
        };
        let faces = projection
            .faces
            .iter()
            .enumerate()
            .map(|(i, face)| {
                let buffer = penumbra_gpu::uniform_buffer(device, "shadow_map face", &GpuCaster::to_gpu(face, projection, ws_emitter_plane));
                let (draws, light_facing) = match &clusters {
                    Some(clusters) => (face_draws(clusters, &face.clip_from_world), light_facing_winding(&face.clip_from_world, projection, ws_direction)),
                    None => (Draws { both_sides: vec![0..count], light_facing: Vec::new() }, wgpu::FrontFace::Ccw),
                };
                let group = layout::bind_group(device, "shadow_map caster", caster_layout, &[buffer.as_entire_binding()]);
                FaceDraws { origin: atlas.origin(i), group, draws, light_facing }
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
        let both_sides = pipelines.get(matches!(self.geometry, Geometry::Tessellated { .. }));
        pass.set_vertex_buffer(0, vertices.slice(..));
        pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
        let s = face_texels;
        for face in &self.faces {
            let [x, y] = face.origin;
            pass.set_viewport(x as f32, y as f32, s as f32, s as f32, 0.0, 1.0);
            pass.set_scissor_rect(x, y, s, s);
            pass.set_bind_group(2, &face.group, &[]);
            for (pipeline, ranges) in [(both_sides, &face.draws.both_sides), (pipelines.light_facing(face.light_facing), &face.draws.light_facing)] {
                if ranges.is_empty() {
                    continue;
                }
                pass.set_pipeline(pipeline);
                for range in ranges {
                    pass.draw_indexed(range.clone(), 0, 0..1);
                }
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
                let draw = MeshDraw { indices: start..end, double_sided: false, flat: false, coverage: penumbra_scene::Coverage::Opaque, textured: false, material: 0 };
                start = end;
                draw
            })
            .collect()
    }

    #[test]
    fn clusters_cover_every_triangle_once_inside_their_boxes() {
        let scene = builtin::by_name("sphere-box-10k").unwrap();
        let draws = mesh_indices(&scene);
        let clusters = scene_clusters(&scene, &draws, None, &vec![false; scene.meshes.len()]);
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
        let clusters = scene_clusters(&scene, &draws, None, &vec![false; scene.meshes.len()]);
        let sphere = scene.meshes.iter().position(|m| m.name == "sphere").unwrap();
        let mut skipped_sphere = 0;
        for face in &projection.faces {
            let ranges = face_draws(&clusters, &face.clip_from_world).both_sides;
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

    /// The sphere is watertight and lit from outside; the ground is open, and the box's faces
    /// have their own vertices (flat normals) at the same positions, so it is watertight too.
    /// The light inside a closed mesh's box keeps its every triangle.
    #[test]
    fn closed_meshes_lit_from_outside_draw_only_their_lit_side() {
        let scene = builtin::by_name("sphere-box-point-10k").unwrap();
        let boxes = closed_mesh_boxes(&scene);
        let names: Vec<&str> = scene.meshes.iter().map(|m| m.name.as_str()).collect();
        let facing = |light| -> Vec<(&str, bool)> { names.iter().copied().zip(light_facing_meshes(&boxes, light)).collect() };
        assert_eq!(facing(None), [("ground", false), ("sphere", true), ("box", true)]);
        let LightKind::Point { ws_position, .. } = scene.lights[0].kind else { panic!("a point light") };
        assert_eq!(facing(Some(ws_position)), [("ground", false), ("sphere", true), ("box", true)]);
        assert_eq!(facing(Some(Vec3::new(0.0, 1.0, 0.0))), [("ground", false), ("sphere", false), ("box", true)], "the light at the sphere's centre");
    }

    /// A triangle that faces the light winds counter-clockwise in every face penumbra builds
    /// (right-handed views), and clockwise in a mirrored one.
    #[test]
    fn light_facing_triangles_wind_counter_clockwise_unless_the_face_mirrors() {
        let scene = builtin::by_name("sphere-box-point-10k").unwrap();
        let LightKind::Point { ws_position, .. } = scene.lights[0].kind else { panic!("a point light") };
        let cube = light_space::cube(ws_position, &scene.bounds(), 1024, 2.0);
        for face in &cube.faces {
            assert_eq!(light_facing_winding(&face.clip_from_world, &cube, Vec3::ZERO), wgpu::FrontFace::Ccw);
            let mirrored = glam::Mat4::from_scale(Vec3::new(-1.0, 1.0, 1.0)) * face.clip_from_world;
            assert_eq!(light_facing_winding(&mirrored, &cube, Vec3::ZERO), wgpu::FrontFace::Cw);
        }
        // The winding agrees with the triangle's own normal: a triangle facing the light,
        // projected into the face that holds it, is counter-clockwise there.
        let sphere = &scene.meshes[1];
        for t in sphere.triangles.iter().step_by(97) {
            let [a, b, c] = t.map(|v| sphere.ws_positions[v as usize]);
            if (b - a).cross(c - a).dot(ws_position - a) <= 0.0 {
                continue;
            }
            let face = &cube.faces[3]; // −Y holds the sphere
            let [pa, pb, pc] = [a, b, c].map(|p| face.clip_from_world.project_point3(p).truncate());
            assert!((pb - pa).perp_dot(pc - pa) > 0.0, "a lit triangle winds clockwise in −Y");
        }
    }

    #[test]
    fn watertight_means_every_edge_walked_once_each_way() {
        let quad = [Vec3::ZERO, Vec3::X, Vec3::new(1.0, 1.0, 0.0), Vec3::Y];
        assert_eq!(watertight_winding(&quad, &[[0, 1, 2], [0, 2, 3]]), 0, "an open quad");
        // A tetrahedron, counter-clockwise from outside, then inside out, then with a face
        // flipped (inconsistent) and with a face missing.
        let p = [Vec3::ZERO, Vec3::X, Vec3::Y, Vec3::Z];
        let outward = [[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]];
        assert_eq!(watertight_winding(&p, &outward), 1);
        assert_eq!(watertight_winding(&p, &outward.map(|[a, b, c]| [a, c, b])), -1);
        assert_eq!(watertight_winding(&p, &[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 3, 2]]), 0);
        assert_eq!(watertight_winding(&p, &outward[..3]), 0);
        // The same with a vertex repeated at the same position: welded, still watertight; a
        // hair apart: a crack.
        let split = [p[0], p[1], p[2], p[3], p[3]];
        assert_eq!(watertight_winding(&split, &[[0, 2, 1], [0, 1, 3], [0, 4, 2], [1, 2, 4]]), 1);
        let cracked = [p[0], p[1], p[2], p[3], p[3] + Vec3::splat(1e-6)];
        assert_eq!(watertight_winding(&cracked, &[[0, 2, 1], [0, 1, 3], [0, 4, 2], [1, 2, 4]]), 0);
        // A fin: three triangles on one edge.
        assert_eq!(watertight_winding(&[p[0], p[1], p[2], p[3], Vec3::NEG_Z], &[[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3], [0, 1, 4]]), 0);
    }
}
