//! The scene uploaded once: one vertex and index buffer for all meshes, materials with their
//! textures (textures.rs), lights and the emitter triangles of mesh lights.

mod textures;

use bytemuck::{Pod, Zeroable};
use penumbra_gpu::GpuContext;
use penumbra_gpu::wgpu;
use penumbra_scene::{AreaShape, Coverage, Light, LightKind, Scene};
pub use textures::{MaterialTextures, mip_chain};

/// One vertex of the G-buffer pass (and of every pass that draws the scene's vertex buffer).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuVertex {
    pub ws_position: [f32; 3],
    pub ws_normal: [f32; 3],
    pub material: u32,
    /// The index of the vertex's mesh in `scene.meshes` (the G-buffer stores it per pixel).
    pub mesh: u32,
    /// The coordinates the material's texture reads (its set, after its `KHR_texture_transform`:
    /// the transform is affine, so applying it per vertex is the same map), 0 without one.
    pub uv: [f32; 2],
}

/// `Material` in common/material.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuMaterial {
    pub base_color: [f32; 3],
    /// 1 when both faces are drawn (glTF's doubleSided).
    pub double_sided: u32,
    pub emission: [f32; 3],
    /// baseColorFactor's alpha: the texture's alpha is multiplied by it.
    pub alpha: f32,
    /// A cut-out is there where alpha ≥ this.
    pub alpha_cutoff: f32,
    pub _pad: [u32; 3],
}

impl GpuMaterial {
    fn to_gpu(m: &penumbra_scene::Material) -> GpuMaterial {
        GpuMaterial {
            base_color: m.base_color.to_array(),
            double_sided: m.double_sided as u32,
            emission: m.emission.to_array(),
            alpha: m.alpha,
            alpha_cutoff: m.alpha_cutoff,
            _pad: [0; 3],
        }
    }
}

/// The kind of a light, shared with WGSL as the generated `LIGHT_*` constants
/// ([`crate::shaders::shared_constants`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[repr(u32)]
pub enum LightCode {
    Directional = 0,
    Point = 1,
    Spot = 2,
    Rect = 3,
    Disk = 4,
    Sphere = 5,
    Mesh = 6,
}

impl LightCode {
    pub const ALL: [LightCode; 7] =
        [LightCode::Directional, LightCode::Point, LightCode::Spot, LightCode::Rect, LightCode::Disk, LightCode::Sphere, LightCode::Mesh];

    /// The WGSL constant's name.
    pub fn wgsl_name(self) -> &'static str {
        match self {
            LightCode::Directional => "LIGHT_DIRECTIONAL",
            LightCode::Point => "LIGHT_POINT",
            LightCode::Spot => "LIGHT_SPOT",
            LightCode::Rect => "LIGHT_RECT",
            LightCode::Disk => "LIGHT_DISK",
            LightCode::Sphere => "LIGHT_SPHERE",
            LightCode::Mesh => "LIGHT_MESH",
        }
    }
}

/// The `LIGHT_KINDS` override of common/lights.wgsl for `scene`: bit k set when some light has
/// [`LightCode`] k, so a pass built for the scene compiles only the light code it can run.
pub fn light_kind_mask(scene: &Scene) -> u32 {
    scene.lights.iter().map(|l| 1u32 << GpuLight::to_gpu(l, scene, 0).kind).fold(0, |mask, bit| mask | bit)
}

/// A light as `common/frame.wgsl`'s `Light` reads it (see there); fields a kind does not use
/// are zero.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable, Debug, PartialEq)]
pub struct GpuLight {
    pub ws_position: [f32; 3],
    pub radius: f32,
    pub ws_direction: [f32; 3],
    /// A [`LightCode`].
    pub kind: u32,
    pub color: [f32; 3],
    pub two_sided: u32,
    pub ws_u_half: [f32; 3],
    pub spot_cos_outer: f32,
    pub ws_v_half: [f32; 3],
    pub spot_scale: f32,
    pub first_emitter_vertex: u32,
    pub emitter_triangles: u32,
    pub _pad: [u32; 2],
}

impl GpuLight {
    /// `first_emitter_vertex` is where this light's triangles start in the emitter buffer
    /// (mesh lights only).
    pub fn to_gpu(light: &Light, scene: &Scene, first_emitter_vertex: u32) -> GpuLight {
        let mut g = GpuLight::zeroed();
        let code = |g: &mut GpuLight, code: LightCode| g.kind = code as u32;
        match light.kind {
            LightKind::Directional { ws_direction, irradiance } => {
                g.ws_direction = ws_direction.to_array();
                g.color = irradiance.to_array();
                code(&mut g, LightCode::Directional);
            }
            LightKind::Point { ws_position, intensity } => {
                g.ws_position = ws_position.to_array();
                g.color = intensity.to_array();
                code(&mut g, LightCode::Point);
            }
            LightKind::Spot { ws_position, ws_direction, intensity, inner_cone, outer_cone } => {
                g.ws_position = ws_position.to_array();
                g.ws_direction = ws_direction.to_array();
                g.color = intensity.to_array();
                // The same cone constants as radiometry::spot_attenuation.
                let cos_outer = outer_cone.cos();
                g.spot_cos_outer = cos_outer;
                g.spot_scale = 1.0 / (inner_cone.cos() - cos_outer).max(1e-3);
                code(&mut g, LightCode::Spot);
            }
            LightKind::Area(ref area) => {
                g.color = area.radiance.to_array();
                g.two_sided = area.two_sided as u32;
                match area.shape {
                    AreaShape::Rect { center, u_half, v_half } => {
                        g.ws_position = center.to_array();
                        g.ws_u_half = u_half.to_array();
                        g.ws_v_half = v_half.to_array();
                        code(&mut g, LightCode::Rect);
                    }
                    AreaShape::Disk { center, normal, radius } => {
                        g.ws_position = center.to_array();
                        g.ws_direction = normal.to_array();
                        g.radius = radius;
                        code(&mut g, LightCode::Disk);
                    }
                    AreaShape::Sphere { center, radius } => {
                        g.ws_position = center.to_array();
                        g.radius = radius;
                        code(&mut g, LightCode::Sphere);
                    }
                    AreaShape::Mesh => {
                        code(&mut g, LightCode::Mesh);
                        g.first_emitter_vertex = first_emitter_vertex;
                        g.emitter_triangles = scene.meshes[area.mesh].triangles.len() as u32;
                    }
                }
            }
        }
        g
    }
}

/// One mesh's triangles in the shared index buffer (indices are absolute vertex numbers).
#[derive(Clone, Debug, PartialEq)]
pub struct MeshDraw {
    pub indices: std::ops::Range<u32>,
    pub double_sided: bool,
    /// Every triangle's three vertex normals are the same bits (a flat-shaded mesh: a plane,
    /// a box), so its terminator offset is 0 everywhere and the G-buffer need not compute it.
    pub flat: bool,
    /// What its material is to rays ([`penumbra_scene::Material::coverage`]).
    pub coverage: Coverage,
    /// Its material has a base colour texture: the draw binds it (group 3) and samples it.
    pub textured: bool,
    /// Its material's index.
    pub material: u32,
}

pub struct GpuScene {
    pub vertices: wgpu::Buffer,
    pub indices: wgpu::Buffer,
    /// Where each of `scene.meshes` lies in the index buffer, for per-mesh draws. Meshes are
    /// laid out by coverage, then sidedness, then material, so that draws alike are adjacent.
    pub mesh_indices: Vec<MeshDraw>,
    /// Where each of `scene.meshes` starts in the vertex buffer: index buffers of the
    /// techniques' own (receivers, casters) add it to the mesh's vertex numbers.
    pub mesh_first_vertex: Vec<u32>,
    pub materials: wgpu::Buffer,
    /// Each material's texture and sampler (group 3 of the passes that sample them).
    pub textures: MaterialTextures,
    pub lights: wgpu::Buffer,
    pub emitter_vertices: wgpu::Buffer,
    pub gpu_lights: Vec<GpuLight>,
    /// Whether any material emits: without, the G-buffer's emission is 0 everywhere and the
    /// frame neither writes nor reads it.
    pub has_emission: bool,
}

impl GpuScene {
    pub fn upload(gpu: &GpuContext, scene: &Scene) -> GpuScene {
        let coverage: Vec<Coverage> = scene.materials.iter().map(|m| m.coverage(&scene.images)).collect();
        let mut vertices = Vec::new();
        let mut mesh_first_vertex = Vec::with_capacity(scene.meshes.len());
        for (mesh_index, mesh) in scene.meshes.iter().enumerate() {
            mesh_first_vertex.push(vertices.len() as u32);
            let texture = scene.materials[mesh.material].base_color_texture.as_ref();
            let uvs = texture.and_then(|t| if t.tex_coord == 0 { mesh.uvs.as_ref() } else { mesh.lightmap_uvs.as_ref() });
            vertices.extend(mesh.ws_positions.iter().zip(&mesh.ws_normals).enumerate().map(|(v, (p, n))| GpuVertex {
                ws_position: p.to_array(),
                ws_normal: n.to_array(),
                material: mesh.material as u32,
                mesh: mesh_index as u32,
                uv: match (texture, uvs) {
                    (Some(t), Some(uvs)) => t.transform.transform_point2(uvs[v]).to_array(),
                    _ => [0.0; 2],
                },
            }));
        }
        let mut order: Vec<usize> = (0..scene.meshes.len()).collect();
        let key = |m: usize| {
            let material = &scene.materials[scene.meshes[m].material];
            (coverage[scene.meshes[m].material] as u8, material.double_sided, material.base_color_texture.is_some(), scene.meshes[m].material)
        };
        order.sort_by_key(|&m| key(m));
        let mut indices = Vec::new();
        let mut mesh_indices = vec![None; scene.meshes.len()];
        for m in order {
            let mesh = &scene.meshes[m];
            let base = mesh_first_vertex[m];
            let start = indices.len() as u32;
            indices.extend(mesh.triangles.iter().flat_map(|t| t.map(|i| base + i)));
            let bits = |i: u32| mesh.ws_normals[i as usize].to_array().map(f32::to_bits);
            let material = &scene.materials[mesh.material];
            mesh_indices[m] = Some(MeshDraw {
                indices: start..indices.len() as u32,
                double_sided: material.double_sided,
                flat: mesh.triangles.iter().all(|t| bits(t[0]) == bits(t[1]) && bits(t[1]) == bits(t[2])),
                coverage: coverage[mesh.material],
                textured: material.base_color_texture.is_some(),
                material: mesh.material as u32,
            });
        }
        let mesh_indices = mesh_indices.into_iter().map(|d| d.expect("every mesh laid out")).collect();
        let materials: Vec<GpuMaterial> = scene.materials.iter().map(GpuMaterial::to_gpu).collect();

        let (lights, emitter_vertices, gpu_lights) = upload_lights(gpu, scene);
        GpuScene {
            // Also storage: the G-buffer's terminator offset reads each fragment's triangle.
            vertices: buffer(gpu, "vertices", &vertices, wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE),
            indices: buffer(gpu, "indices", &indices, wgpu::BufferUsages::INDEX | wgpu::BufferUsages::STORAGE),
            mesh_indices,
            mesh_first_vertex,
            materials: buffer(gpu, "materials", &materials, wgpu::BufferUsages::STORAGE),
            textures: MaterialTextures::upload(gpu, scene),
            lights,
            emitter_vertices,
            gpu_lights,
            has_emission: scene.materials.iter().any(|m| m.emission != glam::Vec3::ZERO),
        }
    }

    /// The same geometry (its buffers shared, not copied) under `scene`'s lights: `scene` must
    /// hold the meshes and materials this was uploaded from (`multi_point`'s point lights).
    pub fn with_lights(&self, gpu: &GpuContext, scene: &Scene) -> GpuScene {
        let (lights, emitter_vertices, gpu_lights) = upload_lights(gpu, scene);
        GpuScene {
            vertices: self.vertices.clone(),
            indices: self.indices.clone(),
            mesh_indices: self.mesh_indices.clone(),
            mesh_first_vertex: self.mesh_first_vertex.clone(),
            materials: self.materials.clone(),
            textures: self.textures.clone(),
            lights,
            emitter_vertices,
            gpu_lights,
            has_emission: self.has_emission,
        }
    }
}

/// The lights' storage buffer, the mesh lights' emitter triangles and the lights as uniforms.
fn upload_lights(gpu: &GpuContext, scene: &Scene) -> (wgpu::Buffer, wgpu::Buffer, Vec<GpuLight>) {
    let mut emitter = Vec::new();
    let mut gpu_lights = Vec::new();
    for light in &scene.lights {
        gpu_lights.push(GpuLight::to_gpu(light, scene, emitter.len() as u32));
        if let LightKind::Area(ref area) = light.kind
            && area.shape == AreaShape::Mesh
        {
            let mesh = &scene.meshes[area.mesh];
            emitter.extend(mesh.triangles.iter().flat_map(|t| t.map(|i| mesh.ws_positions[i as usize].extend(1.0).to_array())));
        }
    }
    let lights = buffer(gpu, "lights", &gpu_lights, wgpu::BufferUsages::STORAGE);
    (lights, buffer(gpu, "emitter vertices", &emitter, wgpu::BufferUsages::STORAGE), gpu_lights)
}

fn buffer<T: Pod>(gpu: &GpuContext, label: &str, data: &[T], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    penumbra_gpu::buffer_init(&gpu.device, label, data, usage | wgpu::BufferUsages::COPY_DST)
}

impl GpuScene {
    /// The meshes the camera sees as surfaces (opaque and cut-out ones, not translucent or
    /// invisible ones), in index-buffer order, empty ones left out.
    pub fn surface_meshes(&self) -> Vec<&MeshDraw> {
        let mut draws: Vec<&MeshDraw> =
            self.mesh_indices.iter().filter(|d| matches!(d.coverage, Coverage::Opaque | Coverage::Cutout) && !d.indices.is_empty()).collect();
        draws.sort_by_key(|d| d.indices.start);
        draws
    }
}
