//! What each light's caster pass draws: every mesh but the light's own emitter and the
//! invisible ones, minus what lies behind a one-sided flat emitter, from the scene's buffers,
//! an index buffer of its own, or (paraboloids) a tessellation of its own; and the passes
//! themselves, one viewport per face, each drawing only the clusters of triangles its frustum
//! can see (clusters.rs): opaque meshes depth only, cut-outs alpha-tested, translucent meshes
//! into the transmittance map (transmittance.rs).

use super::atlas::Atlas;
use super::clusters::{self, Cluster, Draws};
use super::gpu::GpuCaster;
use super::light_space::LightProjection;
use super::pipelines::Casters;
use super::tessellate::{self, CasterMesh};
use crate::depth_pass::{self, Draw, Surface};
use crate::gpu_scene::{GpuScene, MeshDraw};
use glam::{Vec2, Vec3, Vec4};
use penumbra_gpu::layout;
use penumbra_gpu::wgpu;
use penumbra_scene::{AreaShape, LightKind, Mesh, Scene};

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

/// The meshes a light's casters draw, in the scene's index-buffer order (alike meshes are
/// adjacent there): every mesh but `excluded` and the invisible ones, with their surfaces.
fn caster_meshes<'a>(scene: &'a Scene, gpu_scene: &'a GpuScene, excluded: Option<usize>) -> Vec<(usize, &'a Mesh, Surface)> {
    let mut meshes: Vec<(usize, &Mesh, &MeshDraw)> =
        scene.meshes.iter().enumerate().filter(|(i, _)| Some(*i) != excluded).map(|(i, m)| (i, m, &gpu_scene.mesh_indices[i])).collect();
    meshes.sort_by_key(|(_, _, d)| d.indices.start);
    meshes.into_iter().filter_map(|(i, mesh, draw)| Surface::of(draw).map(|s| (i, mesh, s))).collect()
}

/// Indices into the scene's vertex buffer of every caster triangle that is not wholly behind
/// `ws_emitter_plane`, and their clusters.
fn indices_in_front(scene: &Scene, gpu_scene: &GpuScene, excluded: Option<usize>, ws_emitter_plane: Vec4, light_facing: &[bool]) -> (Vec<u32>, Vec<Cluster>) {
    let mut out = Vec::new();
    let mut clusters = Vec::new();
    for (i, mesh, surface) in caster_meshes(scene, gpu_scene, excluded) {
        let base = gpu_scene.mesh_first_vertex[i];
        let casting: Vec<[u32; 3]> = mesh.triangles.iter().filter(|t| can_cast(ws_emitter_plane, &mesh.ws_positions, t)).copied().collect();
        clusters.extend(Cluster::split(&mesh.ws_positions, &casting, out.len() as u32, surface, light_facing[i]));
        out.extend(casting.iter().flat_map(|t| t.map(|v| base + v)));
    }
    (out, clusters)
}

/// The material texture's coordinates at `mesh`'s vertices, as GpuScene uploads them
/// (`GpuVertex::uv`: the texture's set, transformed), zero without a texture.
fn texture_uvs(scene: &Scene, mesh: &Mesh) -> Vec<Vec2> {
    let texture = scene.materials[mesh.material].base_color_texture.as_ref();
    let set = texture.and_then(|t| if t.tex_coord == 0 { mesh.uvs.as_ref() } else { mesh.lightmap_uvs.as_ref() });
    match (texture, set) {
        (Some(t), Some(uvs)) => uvs.iter().map(|&uv| t.transform.transform_point2(uv)).collect(),
        _ => vec![Vec2::ZERO; mesh.ws_positions.len()],
    }
}

/// A paraboloid light's casters, tessellated for it (tessellate.rs): positions, and texture
/// coordinates when it has cut-out or translucent casters.
struct TessellatedCasters {
    vertices: wgpu::Buffer,
    uvs: Option<wgpu::Buffer>,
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

/// Paraboloids: the light's casters tessellated for a face of `face` texels, and what every
/// face draws of them (all of it: their clip space is not a matrix to cull clusters by).
fn tessellated(device: &wgpu::Device, scene: &Scene, gpu_scene: &GpuScene, excluded: Option<usize>, projection: &LightProjection, ws_emitter_plane: Vec4, face: u32) -> (Geometry, Draws) {
    let casters = caster_meshes(scene, gpu_scene, excluded);
    let meshes: Vec<CasterMesh> = casters
        .iter()
        .map(|&(_, mesh, surface)| CasterMesh { ws_positions: &mesh.ws_positions, uvs: surface.material().map(|_| texture_uvs(scene, mesh)), triangles: &mesh.triangles })
        .collect();
    let max_angle = tessellate::max_edge_angle(face, projection.paraboloid_scale);
    let t = tessellate::tessellate(&meshes, projection.ws_position, ws_emitter_plane, max_angle);
    let mut draws = Draws::default();
    for (&(_, _, surface), indices) in casters.iter().zip(&t.mesh_indices) {
        draws.push(Draw { indices: indices.clone(), surface }, false);
    }
    let casters = TessellatedCasters {
        vertices: penumbra_gpu::buffer_init(device, "shadow_map paraboloid casters", &t.ws_positions, wgpu::BufferUsages::VERTEX),
        uvs: (!t.uvs.is_empty()).then(|| penumbra_gpu::buffer_init(device, "shadow_map paraboloid caster uvs", &t.uvs, wgpu::BufferUsages::VERTEX)),
        indices: penumbra_gpu::buffer_init(device, "shadow_map paraboloid caster indices", &t.indices, wgpu::BufferUsages::INDEX),
    };
    (Geometry::Tessellated { casters }, draws)
}

/// One face of a light's caster pass: where it lies in the atlas, its caster bind group, what
/// it draws and the winding of its triangles that face the light.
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
    /// tessellated for the atlas's face size. `light_facing`: per mesh, whether only its
    /// triangles facing the light need be drawn (`clusters::light_facing_meshes`; paraboloids
    /// draw every triangle).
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
        let (geometry, clusters, all) = if paraboloid {
            let (geometry, draws) = tessellated(device, scene, gpu_scene, excluded, projection, ws_emitter_plane, atlas.face);
            (geometry, None, draws)
        } else if ws_emitter_plane != Vec4::ZERO {
            let (indices, clusters) = indices_in_front(scene, gpu_scene, excluded, ws_emitter_plane, light_facing);
            let buffer = penumbra_gpu::buffer_init(device, "shadow_map casters in front of the emitter", &indices, wgpu::BufferUsages::INDEX);
            (Geometry::InFront { indices: buffer }, Some(clusters), Draws::default())
        } else {
            (Geometry::Scene, Some(clusters::scene_clusters(scene, &gpu_scene.mesh_indices, excluded, light_facing)), Draws::default())
        };
        let faces = projection
            .faces
            .iter()
            .enumerate()
            .map(|(i, face)| {
                let buffer = penumbra_gpu::uniform_buffer(device, "shadow_map face", &GpuCaster::to_gpu(face, projection, ws_emitter_plane));
                let (draws, light_facing) = match &clusters {
                    Some(clusters) => (clusters::face_draws(clusters, &face.clip_from_world), clusters::light_facing_winding(&face.clip_from_world, projection, ws_direction)),
                    None => (all.clone(), wgpu::FrontFace::Ccw),
                };
                let group = layout::bind_group(device, "shadow_map caster", caster_layout, &[buffer.as_entire_binding(), gpu_scene.materials.as_entire_binding()]);
                FaceDraws { origin: atlas.origin(i), group, draws, light_facing }
            })
            .collect();
        LightCasters { faces, geometry }
    }

    /// Whether the faces draw onto paraboloids, from the light's tessellation.
    pub fn paraboloid(&self) -> bool {
        matches!(self.geometry, Geometry::Tessellated { .. })
    }

    /// Binds the caster geometry, then for each face its viewport, scissor and group before
    /// `record` draws it.
    fn each_face(&self, pass: &mut wgpu::RenderPass<'_>, gpu_scene: &GpuScene, face_texels: u32, mut record: impl FnMut(&mut wgpu::RenderPass<'_>, &FaceDraws)) {
        let (vertices, indices) = match &self.geometry {
            Geometry::Scene => (&gpu_scene.vertices, &gpu_scene.indices),
            Geometry::InFront { indices } => (&gpu_scene.vertices, indices),
            Geometry::Tessellated { casters } => (&casters.vertices, &casters.indices),
        };
        pass.set_vertex_buffer(0, vertices.slice(..));
        if let Geometry::Tessellated { casters: TessellatedCasters { uvs: Some(uvs), .. } } = &self.geometry {
            pass.set_vertex_buffer(1, uvs.slice(..));
        }
        pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
        let s = face_texels;
        for face in &self.faces {
            let [x, y] = face.origin;
            pass.set_viewport(x as f32, y as f32, s as f32, s as f32, 0.0, 1.0);
            pass.set_scissor_rect(x, y, s, s);
            pass.set_bind_group(2, &face.group, &[]);
            record(pass, face);
        }
    }

    /// The caster pass: depth (and, for VSM and ESM, `moments`) of every face's opaque and
    /// cut-out casters into the atlas.
    #[allow(clippy::too_many_arguments)]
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
            depth_stencil_attachment: Some(depth_pass::cleared(atlas_view, wgpu::StoreOp::Store)),
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let paraboloid = self.paraboloid();
        self.each_face(&mut pass, gpu_scene, face_texels, |pass, face| {
            depth_pass::record(pass, &face.draws.both_sides, &gpu_scene.textures, |surface| pipelines.get(surface, paraboloid));
            if !face.draws.light_facing.is_empty() {
                pass.set_pipeline(pipelines.light_facing(face.light_facing));
                for range in &face.draws.light_facing {
                    pass.draw_indexed(range.clone(), 0, 0..1);
                }
            }
        });
    }

    /// Every face's translucent casters, each with `pipeline`, into a pass the caller began
    /// (transmittance.rs).
    pub fn record_translucent(&self, pass: &mut wgpu::RenderPass<'_>, gpu_scene: &GpuScene, face_texels: u32, pipeline: &wgpu::RenderPipeline) {
        self.each_face(pass, gpu_scene, face_texels, |pass, face| depth_pass::record(pass, &face.draws.translucent, &gpu_scene.textures, |_| pipeline));
    }
}
