//! Technique `shadow_map` (Williams 78): each light renders the scene's depth into a map from
//! its own position; a pixel is lit where nothing in the map is nearer the light than it.
//!
//! Spot lights get one perspective face fitted to the cone, point lights (and, as a hard
//! approximation from their centre, area lights) a cube map of six 90° faces or, with
//! `omni=paraboloid`, two paraboloid hemispheres (Brabec, Annen & Seidel 02) (light_space.rs),
//! directional lights a map over the receivers the camera sees, uniform or warped (PSM,
//! LiSPSM) or split into cascades (warp.rs). Every face of a light lives in one depth atlas
//! (3 × 2 faces for a cube, 2 × 2 for cascades, 2 × 1 for a paraboloid), drawn in one pass
//! with a viewport per face. Cost: one depth pass per light over every triangle (one viewport
//! per face; a paraboloid's casters are tessellated on the CPU so their curved images stay
//! within a twentieth of a texel, tessellate.rs) and one full-screen lookup of 1 (hard,
//! hardware) to `taps` (2 · `taps` for PCSS) depth reads per pixel, twice in the band where
//! cascades blend; VSM and ESM add two blur passes over the atlas (moments.rs).
//!
//! Paraboloids store reversed linear distance and map non-linearly (paraboloid.wgsl), so the
//! lookup evaluates the receiver plane exactly along each texel's ray rather than through a
//! texture-space gradient, and unprojects (PCSS blockers, texel sizes, the `shadow_map` AOV)
//! through the inverse mapping. They use a third of the cube's texels, at half its resolution
//! straight down and up, and draw each caster twice instead of six times; behind a one-sided
//! flat area light they draw nothing (`emitter_plane`).

mod bias;
mod filter;
mod light_space;
mod moments;
mod pipelines;
mod tessellate;
mod warp;

use crate::Error;
use crate::frame::{View, draw_fullscreen};
use crate::gpu_scene::GpuScene;
use crate::params::{ParamDesc, ParamKind, Params};
use crate::technique::{DebugImage, FrameContext, Technique, TechniqueDesc, TechniqueSetup};
use bias::Bias;
use bytemuck::{Pod, Zeroable};
use filter::Filter;
use glam::{Vec3, Vec4};
use light_space::{Layout, LightProjection};
use warp::Warp;
use penumbra_gpu::wgpu::{self, util::DeviceExt};
use penumbra_scene::{AreaShape, LightKind, Scene};
use std::ops::Range;

use light_space::texture_from_clip;

const PARAMS: &[ParamDesc] = &[
    ParamDesc { key: "size", kind: ParamKind::Int { min: 16, max: 8192 }, default: "2048", doc: "shadow-map face size in texels (a cube's atlas is 3 × 2 faces, a paraboloid's 2 × 1)" },
    ParamDesc {
        key: "omni",
        kind: ParamKind::Choice(&["cube", "paraboloid"]),
        default: "cube",
        doc: "point and area lights: cube: six 90° perspective faces; paraboloid: two hemispheres around ±Y (Brabec, Annen & Seidel 02), a third of the texels and two caster passes over tessellated casters instead of six",
    },
    ParamDesc {
        key: "filter",
        kind: ParamKind::Choice(&["none", "pcf", "poisson", "hardware", "pcss", "vsm", "esm"]),
        default: "none",
        doc: "none: hard, one texel; pcf: taps on a texel grid (Reeves 87); poisson: rotated Poisson disk; hardware: comparison sampler 2×2 bilinear; pcss: blocker search + variable Poisson kernel (Fernando 05); vsm: variance maps with light-bleeding reduction; esm: exponential maps (both blurred over `radius`)",
    },
    ParamDesc { key: "taps", kind: ParamKind::Int { min: 1, max: 64 }, default: "16", doc: "filter=pcf: a square (4, 9, 16, 25, …); filter=poisson, pcss: 1..=32 taps (pcss: per search and per filter)" },
    ParamDesc {
        key: "light_size",
        kind: ParamKind::Float { min: 0.0, max: 100.0 },
        default: "0",
        doc: "filter=pcss: light size in metres (the sun: tangent of its angular diameter); 0: the area light's size, 0.1 m for punctual lights, 0.0093 for the sun",
    },
    ParamDesc { key: "radius", kind: ParamKind::Float { min: 0.5, max: 16.0 }, default: "1.5", doc: "filter=poisson: disk radius in texels; vsm, esm: separable box-blur radius in texels (rounded)" },
    ParamDesc {
        key: "bias",
        kind: ParamKind::Choice(&["auto", "manual"]),
        default: "auto",
        doc: "auto: receiver plane + normal offset 1 texel + slope-scaled raster bias (no acne, no peter-panning on the built-in scenes); manual: the four parameters below",
    },
    ParamDesc { key: "constant_bias", kind: ParamKind::Float { min: 0.0, max: 0.1 }, default: "0.00002", doc: "bias=manual: relative depth tolerance of the comparison" },
    ParamDesc { key: "slope_bias", kind: ParamKind::Float { min: 0.0, max: 64.0 }, default: "1", doc: "bias=manual: rasterizer slope-scaled depth bias of the caster pass" },
    ParamDesc { key: "normal_offset", kind: ParamKind::Float { min: 0.0, max: 16.0 }, default: "1", doc: "bias=manual: lookup offset along the normal, in texels (× sin θ)" },
    ParamDesc { key: "receiver_plane", kind: ParamKind::Bool, default: "true", doc: "bias=manual: compare each texel with the receiver's tangent plane at that texel" },
    ParamDesc {
        key: "warp",
        kind: ParamKind::Choice(&["uniform", "psm", "lispsm", "cascades"]),
        default: "uniform",
        doc: "directional lights: uniform: one orthographic map over the visible receivers; psm: perspective shadow map in the camera's post-perspective space (Stamminger & Drettakis 02); lispsm: light-space perspective warp with the optimal n (Wimmer 04); cascades: `cascades` maps over the practical splits, texel-snapped and blended. Spot and point maps are perspective already and ignore it",
    },
    ParamDesc { key: "cascades", kind: ParamKind::Int { min: 1, max: 4 }, default: "4", doc: "warp=cascades: the number of cascades" },
    ParamDesc {
        key: "lambda",
        kind: ParamKind::Float { min: 0.0, max: 1.0 },
        default: "0.8",
        doc: "warp=cascades: the practical split scheme's blend, 0 uniform splits, 1 logarithmic",
    },
];

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "shadow_map",
    description: "Shadow maps (Williams 78): spot, cube or dual-paraboloid (point; Brabec 02) and directional maps, uniform, PSM (Stamminger & Drettakis 02), LiSPSM (Wimmer 04) or cascaded; hard, PCF (Reeves 87), Poisson, hardware 2×2, PCSS (Fernando 05), VSM (Donnelly & Lauritzen 06) and ESM (Annen 08) filtering",
    params: PARAMS,
    debug_aovs: AOVS,
    construct: |params, setup| Ok(Box::new(ShadowMap::new(params, setup)?)),
};

const CASTER: &str = concat!(include_str!("caster.wgsl"), "\n", include_str!("paraboloid.wgsl"));

pub fn source() -> String {
    crate::shaders::screen_space_source(concat!(include_str!("lookup.wgsl"), "\n", include_str!("paraboloid.wgsl")))
}

/// The composed modules, for naga validation.
pub fn sources() -> Vec<(&'static str, String)> {
    vec![("shadow_map/lookup", source()), ("shadow_map/caster", CASTER.to_string()), ("shadow_map/moments", moments::source().to_string())]
}

/// `ShadowLight` in lookup.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuShadowLight {
    texture_from_world: [[[f32; 4]; 4]; 6],
    world_from_texture: [[[f32; 4]; 4]; 6],
    ws_position: [f32; 4],
    bias: [f32; 4],
    kernel: [f32; 4],
    depth: [f32; 4],
    depth_plane: [f32; 4],
    faces: [f32; 4],
    cascade_ends: [f32; 4],
    ws_forward: [f32; 4],
    poisson: [[f32; 4]; 16],
}

impl GpuShadowLight {
    fn to_gpu(projection: &LightProjection, bias: &Bias, filter: &Filter, light_size: f32, size: u32, atlas: &Atlas, view: &View) -> GpuShadowLight {
        let mut g = GpuShadowLight::zeroed();
        let paraboloid = projection.layout == Layout::Paraboloid;
        for (i, face) in projection.faces.iter().enumerate() {
            // Paraboloids: light_from_world, the non-linear rest is the shader's.
            let texture_from_world = if paraboloid { face.clip_from_world } else { texture_from_clip() * face.clip_from_world };
            g.texture_from_world[i] = texture_from_world.to_cols_array_2d();
            // f64: warped and near-plane-heavy projections lose digits in an f32 inverse.
            g.world_from_texture[i] = texture_from_world.as_dmat4().inverse().as_mat4().to_cols_array_2d();
        }
        let p = projection.ws_position;
        g.ws_position = [p.x, p.y, p.z, projection.layout as u32 as f32];
        g.bias = [0.0, bias.normal_offset_texels, bias.relative, size as f32];
        let radius = match *filter {
            Filter::Poisson { radius, .. } => radius,
            Filter::Vsm { radius } | Filter::Esm { radius } => radius as f32,
            _ => 0.0,
        };
        g.kernel = [radius, atlas.size[0] as f32, atlas.size[1] as f32, light_size];
        let depth_scale = if projection.perspective { projection.inverse_far() } else { 1.0 / projection.depth_extent };
        g.depth = [depth_scale, 0.0, 0.0, projection.perspective as u32 as f32];
        g.depth_plane = projection.depth_plane.to_array();
        g.faces = [atlas.columns as f32, projection.faces.len() as f32, CASCADE_BLEND, projection.paraboloid_scale];
        g.cascade_ends = projection.cascade_ends;
        g.ws_forward = view.ws_forward.extend(0.0).to_array();
        for (i, tap) in filter::poisson_disk(filter::MAX_POISSON).iter().enumerate() {
            g.poisson[i / 2][2 * (i % 2)..2 * (i % 2) + 2].copy_from_slice(&tap.to_array());
        }
        g
    }
}

/// The fraction of each cascade, at its far end, over which the lookup blends into the next.
const CASCADE_BLEND: f32 = 0.1;

/// `Caster` in caster.wgsl and moments.wgsl: one face's projection and, for the moments'
/// linear depth and paraboloids, the light.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuCaster {
    clip_from_world: [[f32; 4]; 4],
    ws_light: [f32; 4],
    depth_plane: [f32; 4],
    paraboloid: [f32; 4],
    ws_emitter_plane: [f32; 4],
}

impl GpuCaster {
    fn to_gpu(face: &light_space::Face, projection: &LightProjection, ws_emitter_plane: Vec4) -> GpuCaster {
        let p = projection.ws_position;
        // Directional: depth along the light in [0, 1] over the scene.
        let plane = projection.depth_plane / projection.depth_extent.max(1e-6);
        GpuCaster {
            clip_from_world: face.clip_from_world.to_cols_array_2d(),
            ws_light: [p.x, p.y, p.z, projection.inverse_far()],
            depth_plane: plane.to_array(),
            paraboloid: [projection.paraboloid_scale, 0.0, 0.0, 0.0],
            ws_emitter_plane: ws_emitter_plane.to_array(),
        }
    }
}

/// The depth atlas: every light's faces side by side, `columns` faces per row (3 × 2 for a
/// cube, 2 × 1 for a paraboloid, 2 × 2 for up to four cascades, one face otherwise), each
/// `face` texels square.
struct Atlas {
    columns: u32,
    size: [u32; 2],
    face: u32,
}

impl Atlas {
    fn new(max_faces: usize, face: u32) -> Atlas {
        let columns = match max_faces {
            0 | 1 => 1,
            2..=4 => 2,
            _ => 3,
        };
        let rows = max_faces.max(1).div_ceil(columns as usize) as u32;
        Atlas { columns, size: [columns * face, rows * face], face }
    }

    /// Face `i`'s texel origin.
    fn origin(&self, i: usize) -> [u32; 2] {
        [(i as u32 % self.columns) * self.face, (i as u32 / self.columns) * self.face]
    }
}

/// Each face's atlas texel origin and caster bind group.
fn caster_groups(device: &wgpu::Device, layout: &wgpu::BindGroupLayout, projection: &LightProjection, ws_emitter_plane: Vec4, atlas: &Atlas) -> Vec<([u32; 2], wgpu::BindGroup)> {
    projection
        .faces
        .iter()
        .enumerate()
        .map(|(i, face)| {
            let buffer = uniform_buffer(device, "shadow_map face", bytemuck::bytes_of(&GpuCaster::to_gpu(face, projection, ws_emitter_plane)));
            let group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some("shadow_map caster"),
                layout,
                entries: &[wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() }],
            });
            (atlas.origin(i), group)
        })
        .collect()
}

/// Where the light's shadow map comes from: the point the cube (or paraboloid) is centred on for area lights
/// (a hard approximation), and the emitter mesh, which must not cast onto its own light.
fn area_centre(scene: &Scene, kind: &LightKind) -> Option<(Vec3, usize)> {
    let LightKind::Area(area) = kind else { return None };
    let centre = match area.shape {
        AreaShape::Rect { center, .. } | AreaShape::Disk { center, .. } | AreaShape::Sphere { center, .. } => center,
        AreaShape::Mesh => {
            let mesh = &scene.meshes[area.mesh];
            let mut b = penumbra_scene::Bounds::EMPTY;
            mesh.ws_positions.iter().for_each(|&p| b.grow(p));
            b.center()
        }
    };
    Some((centre, area.mesh))
}

/// A one-sided flat emitter's plane (n, −n · centre), n the side it emits toward; zero for
/// every other light. Nothing behind it can shadow a point it lights (a segment from the front
/// to the plane stays in front), so the caster passes drop it: otherwise a ceiling just above
/// the light's centre fills the paraboloid's margin past the rim and the cube's side faces,
/// where PCSS's wide blocker search finds it (cornell's PCSS: 0.39 % misclassified with the
/// ceiling and none without it for the paraboloid, S_l RMSE 0.098 → 0.04 for the cube).
fn emitter_plane(kind: &LightKind) -> Vec4 {
    let LightKind::Area(area) = kind else { return Vec4::ZERO };
    let (centre, normal) = match area.shape {
        AreaShape::Rect { center, u_half, v_half } => (center, u_half.cross(v_half).normalize()),
        AreaShape::Disk { center, normal, .. } => (center, normal),
        AreaShape::Sphere { .. } | AreaShape::Mesh => return Vec4::ZERO,
    };
    if area.two_sided { Vec4::ZERO } else { normal.extend(-normal.dot(centre)) }
}

/// The PCSS light size: `light_size` when set, else the area light's extent (a rectangle's
/// mean side, a disk's or sphere's diameter, a mesh's bounding-box diagonal), else 10 cm for
/// point and spot lights and the sun's angular diameter (0.53°) for directional ones.
fn light_size(params: &Params, scene: &Scene, kind: &LightKind) -> f32 {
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
            AreaShape::Mesh => {
                let mut b = penumbra_scene::Bounds::EMPTY;
                scene.meshes[area.mesh].ws_positions.iter().for_each(|&p| b.grow(p));
                b.extent().length()
            }
        },
    }
}

fn warp_from_params(params: &Params) -> Warp {
    match params.choice("warp") {
        "psm" => Warp::Psm,
        "lispsm" => Warp::Lispsm,
        "cascades" => Warp::Cascades { count: params.int("cascades") as usize, lambda: params.float("lambda") as f32 },
        _ => Warp::Uniform,
    }
}

/// The map settings every light's projection shares.
struct MapSettings {
    size: u32,
    /// Texels each face keeps around what it covers, for filter kernels and the normal offset.
    margin: f32,
    /// Directional maps clamp casters nearer the light onto the near plane.
    pancake: bool,
    /// Point and area lights get dual paraboloids instead of cubes.
    paraboloid: bool,
    /// Directional lights' warp.
    warp: Warp,
}

fn projection(scene: &Scene, kind: &LightKind, view: &View, settings: &MapSettings) -> LightProjection {
    let bounds = scene.bounds();
    let &MapSettings { size, margin, pancake, paraboloid, warp } = settings;
    let omni = |ws_position: Vec3| {
        if paraboloid { light_space::paraboloid(ws_position, &bounds, size, margin) } else { light_space::cube(ws_position, &bounds, size, margin) }
    };
    match *kind {
        LightKind::Directional { ws_direction, .. } => {
            let eye = warp::Eye { world_from_clip: view.clip_from_world.inverse(), ws_eye: view.ws_eye, ws_forward: view.ws_forward, perspective: view.perspective };
            warp::directional(warp, ws_direction, &eye, &bounds, size, margin, pancake)
        }
        LightKind::Point { ws_position, .. } => omni(ws_position),
        LightKind::Spot { ws_position, ws_direction, outer_cone, .. } => light_space::spot(ws_position, ws_direction, outer_cone, &bounds, size, margin),
        LightKind::Area(_) => {
            let (centre, _) = area_centre(scene, kind).expect("an area light");
            omni(centre)
        }
    }
}

/// The index ranges the caster pass draws: every mesh but `excluded`, adjacent ranges merged.
fn caster_ranges(setup: &TechniqueSetup<'_>, excluded: Option<usize>) -> Vec<Range<u32>> {
    let mut ranges: Vec<Range<u32>> = Vec::new();
    let mut draws: Vec<Range<u32>> =
        setup.gpu_scene.mesh_indices.iter().enumerate().filter(|(i, _)| Some(*i) != excluded).map(|(_, d)| d.indices.clone()).collect();
    draws.sort_by_key(|r| r.start);
    for r in draws.into_iter().filter(|r| !r.is_empty()) {
        match ranges.last_mut() {
            Some(last) if last.end == r.start => last.end = r.end,
            _ => ranges.push(r),
        }
    }
    ranges
}

struct LightMaps {
    /// Atlas texel origin and caster bind group of each face.
    faces: Vec<([u32; 2], wgpu::BindGroup)>,
    lookup_group: wgpu::BindGroup,
    /// The index ranges that cast: into the scene's index buffer, or `tessellated`'s.
    draws: Vec<Range<u32>>,
    /// Paraboloid lights: their own tessellated casters instead of the scene's.
    tessellated: Option<TessellatedCasters>,
    /// Cube maps of one-sided flat area lights: the scene's triangles in front of the emitter
    /// (`emitter_plane`), an index buffer into the scene's vertices.
    in_front: Option<wgpu::Buffer>,
}

/// Whether triangle `t` of `ws_positions` can cast for a light with `emitter_plane`: not
/// wholly behind it (always, for a zero plane).
fn can_cast(ws_emitter_plane: Vec4, ws_positions: &[Vec3], t: &[u32; 3]) -> bool {
    !t.iter().all(|&v| ws_emitter_plane.dot(ws_positions[v as usize].extend(1.0)) < 0.0)
}

/// Indices into the scene's vertex buffer (GpuScene's layout: meshes in order, each from the
/// vertex count before it) of every triangle of every mesh but `excluded` that is not wholly
/// behind `ws_emitter_plane`.
fn indices_in_front(scene: &Scene, excluded: Option<usize>, ws_emitter_plane: Vec4) -> Vec<u32> {
    let mut out = Vec::new();
    let mut base = 0u32;
    for (i, mesh) in scene.meshes.iter().enumerate() {
        if Some(i) != excluded {
            let casting = mesh.triangles.iter().filter(|t| can_cast(ws_emitter_plane, &mesh.ws_positions, t));
            out.extend(casting.flat_map(|t| t.map(|v| base + v)));
        }
        base += mesh.ws_positions.len() as u32;
    }
    out
}

/// A paraboloid light's casters, tessellated for it (tessellate.rs): position-only vertices.
struct TessellatedCasters {
    vertices: wgpu::Buffer,
    indices: wgpu::Buffer,
    count: u32,
}

impl TessellatedCasters {
    /// Every mesh but `excluded` and what lies behind `ws_emitter_plane`, split for a
    /// paraboloid of `size` texels and `scale` at `ws_light`.
    fn new(device: &wgpu::Device, scene: &Scene, excluded: Option<usize>, ws_emitter_plane: Vec4, ws_light: Vec3, size: u32, scale: f32) -> TessellatedCasters {
        let meshes = scene.meshes.iter().enumerate().filter(|(i, _)| Some(*i) != excluded).map(|(_, m)| (m.ws_positions.as_slice(), m.triangles.as_slice()));
        let t = tessellate::tessellate(meshes, ws_light, ws_emitter_plane, tessellate::max_edge_angle(size, scale));
        let buffer = |label, contents: &[u8], usage| device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage });
        TessellatedCasters {
            vertices: buffer("shadow_map paraboloid casters", bytemuck::cast_slice(&t.ws_positions), wgpu::BufferUsages::VERTEX),
            indices: buffer("shadow_map paraboloid caster indices", bytemuck::cast_slice(&t.indices), wgpu::BufferUsages::INDEX),
            count: t.indices.len() as u32,
        }
    }
}

struct ShadowMap {
    size: u32,
    casters: pipelines::Casters,
    lookup: wgpu::RenderPipeline,
    atlas_view: wgpu::TextureView,
    /// VSM and ESM only.
    moments: Option<moments::Moments>,
    lights: Vec<LightMaps>,
    /// For the debug pipelines, built only when a debug AOV is asked for.
    lookup_layout: wgpu::BindGroupLayout,
    constants: Vec<(&'static str, f64)>,
}

/// The debug AOVs, in fs_debug's `AOV` order.
const AOVS: &[(&str, &str)] = &[
    ("shadow_map", "each light's depth atlas (a cube's 3 × 2 faces, cascades' 2 × 2, a paraboloid's 2 × 1) over the frame, linear depth in [0, 1], 1 where empty; one channel per light"),
    ("texel_density", "shadow-map texels per screen pixel at each surface (the aliasing measure warps improve); one channel per light"),
];

impl ShadowMap {
    fn new(params: &Params, setup: &TechniqueSetup<'_>) -> Result<ShadowMap, Error> {
        let device = &setup.gpu.device;
        let size = params.int("size") as u32;
        let filter = Filter::from_params(params)?;
        let bias = Bias::from_params(params);
        // Without DEPTH_CLIP_CONTROL casters in front of the near plane would be clipped, so the
        // directional map's depth range then reaches the scene's end instead of pancaking.
        let unclipped_depth = device.features().contains(wgpu::Features::DEPTH_CLIP_CONTROL);
        let margin = filter.reach_texels() + bias.normal_offset_texels;
        let settings = MapSettings { size, margin, pancake: unclipped_depth, paraboloid: params.choice("omni") == "paraboloid", warp: warp_from_params(params) };
        let projections: Vec<LightProjection> = setup.scene.lights.iter().map(|light| projection(setup.scene, &light.kind, setup.view, &settings)).collect();
        let any_paraboloid = projections.iter().any(|p| p.layout == Layout::Paraboloid);
        let atlas = Atlas::new(projections.iter().map(|p| p.faces.len()).max().unwrap_or(1), size);
        let atlas_size = atlas.size;
        let limit = device.limits().max_texture_dimension_2d;
        if atlas_size[0].max(atlas_size[1]) > limit {
            return Err(Error::Invalid(format!("shadow_map: size={size} needs a {}×{} atlas; this device allows {limit}", atlas_size[0], atlas_size[1])));
        }
        let atlas_texture = device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow_map atlas"),
            size: wgpu::Extent3d { width: atlas_size[0], height: atlas_size[1], depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: pipelines::SHADOW_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING,
            view_formats: &[],
        });
        let atlas_view = atlas_texture.create_view(&Default::default());
        let sampler = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow_map compare"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::GreaterEqual),
            ..Default::default()
        });
        let layouts = pipelines::Layouts::new(device);
        let caster_module = device.create_shader_module(wgpu::ShaderModuleDescriptor {
            label: Some("shadow_map caster"),
            source: wgpu::ShaderSource::Wgsl(CASTER.into()),
        });
        let casters = pipelines::Casters::new(device, &caster_module, &layouts.caster, bias.rasterizer(), unclipped_depth, any_paraboloid, None);
        let moments = match filter {
            Filter::Vsm { radius } => Some((moments::Kind::Vsm, radius)),
            Filter::Esm { radius } => Some((moments::Kind::Esm, radius)),
            _ => None,
        }
        .map(|(kind, radius)| moments::Moments::new(device, kind, &layouts.caster, atlas_size, radius, bias.rasterizer(), unclipped_depth, any_paraboloid));
        let placeholder = moments::placeholder(device);
        let moments_view = moments.as_ref().map_or(&placeholder, |m| &m.views[0]);
        let mut constants = filter.constants().to_vec();
        constants.push(("RECEIVER_PLANE", bias.receiver_plane as u32 as f64));
        let screen = [Some(&setup.bindings.frame_layout), Some(&setup.bindings.light_layout), Some(&layouts.lookup)];
        let lookup = pipelines::lookup(device, &source(), "fs_visibility", &screen, &constants);
        let lights = setup
            .scene
            .lights
            .iter()
            .zip(&projections)
            .map(|(light, projection)| {
                let light_size = light_size(params, setup.scene, &light.kind);
                let uniform = GpuShadowLight::to_gpu(projection, &bias, &filter, light_size, size, &atlas, setup.view);
                let buffer = uniform_buffer(device, "shadow_map light", bytemuck::bytes_of(&uniform));
                let lookup_group = device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("shadow_map lookup"),
                    layout: &layouts.lookup,
                    entries: &[
                        wgpu::BindGroupEntry { binding: 0, resource: buffer.as_entire_binding() },
                        wgpu::BindGroupEntry { binding: 1, resource: wgpu::BindingResource::TextureView(&atlas_view) },
                        wgpu::BindGroupEntry { binding: 2, resource: wgpu::BindingResource::Sampler(&sampler) },
                        wgpu::BindGroupEntry { binding: 3, resource: wgpu::BindingResource::TextureView(moments_view) },
                    ],
                });
                let ws_emitter_plane = emitter_plane(&light.kind);
                let faces = caster_groups(device, &layouts.caster, projection, ws_emitter_plane, &atlas);
                let excluded = area_centre(setup.scene, &light.kind).map(|(_, mesh)| mesh);
                let tessellated = (projection.layout == Layout::Paraboloid)
                    .then(|| TessellatedCasters::new(device, setup.scene, excluded, ws_emitter_plane, projection.ws_position, size, projection.paraboloid_scale));
                let in_front = (tessellated.is_none() && ws_emitter_plane != Vec4::ZERO).then(|| indices_in_front(setup.scene, excluded, ws_emitter_plane));
                let draws = match (&tessellated, &in_front) {
                    (Some(t), _) => std::iter::once(0..t.count).collect(),
                    (None, Some(indices)) => std::iter::once(0..indices.len() as u32).collect(),
                    (None, None) => caster_ranges(setup, excluded),
                };
                let in_front = in_front.map(|indices| {
                    device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                        label: Some("shadow_map casters in front of the emitter"),
                        contents: bytemuck::cast_slice(&indices),
                        usage: wgpu::BufferUsages::INDEX,
                    })
                });
                LightMaps { faces, lookup_group, draws, tessellated, in_front }
            })
            .collect();
        Ok(ShadowMap { size, casters, lookup, atlas_view, moments, lights, lookup_layout: layouts.lookup, constants })
    }

    fn record_casters(&self, encoder: &mut wgpu::CommandEncoder, gpu_scene: &GpuScene, maps: &LightMaps, stamps: Option<penumbra_gpu::PassTimestamps<'_>>) {
        // The moments atlas is the only colour target, and only for VSM and ESM.
        let colour: Vec<_> = self.moments.iter().map(|m| Some(m.attachment())).collect();
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("shadow_map casters"),
            color_attachments: &colour,
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.atlas_view,
                // reversed-Z: clear to the far plane
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(0.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let casters = self.moments.as_ref().map_or(&self.casters, |m| &m.casters);
        pass.set_pipeline(casters.get(maps.tessellated.is_some()));
        let (vertices, indices) = match (&maps.tessellated, &maps.in_front) {
            (Some(t), _) => (&t.vertices, &t.indices),
            (None, Some(in_front)) => (&gpu_scene.vertices, in_front),
            (None, None) => (&gpu_scene.vertices, &gpu_scene.indices),
        };
        pass.set_vertex_buffer(0, vertices.slice(..));
        pass.set_index_buffer(indices.slice(..), wgpu::IndexFormat::Uint32);
        let s = self.size;
        for ([x, y], group) in &maps.faces {
            pass.set_viewport(*x as f32, *y as f32, s as f32, s as f32, 0.0, 1.0);
            pass.set_scissor_rect(*x, *y, s, s);
            pass.set_bind_group(2, group, &[]);
            for range in &maps.draws {
                pass.draw_indexed(range.clone(), 0, 0..1);
            }
        }
    }
}

fn uniform_buffer(device: &wgpu::Device, label: &str, contents: &[u8]) -> wgpu::Buffer {
    device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage: wgpu::BufferUsages::UNIFORM })
}

impl Technique for ShadowMap {
    fn debug_aovs(&self) -> &'static [(&'static str, &'static str)] {
        AOVS
    }

    fn render_debug_aovs(&mut self, ctx: &mut FrameContext<'_>, names: &[&str]) -> Result<Vec<DebugImage>, Error> {
        let gpu = ctx.gpu;
        let (w, h) = (ctx.targets.width, ctx.targets.height);
        let texture = gpu.device.create_texture(&wgpu::TextureDescriptor {
            label: Some("shadow_map debug"),
            size: wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
            mip_level_count: 1,
            sample_count: 1,
            dimension: wgpu::TextureDimension::D2,
            format: crate::frame::VISIBILITY_FORMAT,
            usage: wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC,
            view_formats: &[],
        });
        let target = texture.create_view(&Default::default());
        let screen = [Some(&ctx.bindings.frame_layout), Some(&ctx.bindings.light_layout), Some(&self.lookup_layout)];
        let mut images = Vec::new();
        for &(name, _) in AOVS.iter().filter(|(name, _)| names.contains(name)) {
            let aov = AOVS.iter().position(|(n, _)| *n == name).expect("listed above") as f64;
            let mut constants = self.constants.clone();
            constants.push(("AOV", aov));
            let pipeline = pipelines::lookup(&gpu.device, &source(), "fs_debug", &screen, &constants);
            let mut channels = Vec::new();
            for (l, maps) in self.lights.iter().enumerate() {
                ctx.profiler.gpu_pass(gpu, &format!("shadow_map/debug_casters/light{l}"), |encoder, stamps| {
                    self.record_casters(encoder, ctx.gpu_scene, maps, stamps)
                })?;
                let groups = [&ctx.bindings.frame_group, &ctx.bindings.light_groups[l], &maps.lookup_group];
                ctx.profiler.gpu_pass(gpu, &format!("shadow_map/debug_{name}/light{l}"), |encoder, stamps| {
                    draw_fullscreen(encoder, "shadow_map debug", &target, &pipeline, &groups, stamps)
                })?;
                channels.push((format!("light{l}"), penumbra_gpu::read_f32_layer(gpu, &texture, 0, 1)?));
            }
            images.push(DebugImage { name, channels });
        }
        Ok(images)
    }

    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let maps = &self.lights[light_index];
        let (gpu, gpu_scene, target) = (ctx.gpu, ctx.gpu_scene, &ctx.targets.visibility_layers[light_index]);
        ctx.profiler.gpu_pass(gpu, &format!("shadow_map/casters/light{light_index}"), |encoder, stamps| {
            self.record_casters(encoder, gpu_scene, maps, stamps)
        })?;
        if let Some(moments) = &self.moments {
            for (axis, name) in ["x", "y"].iter().enumerate() {
                ctx.profiler.gpu_pass(gpu, &format!("shadow_map/blur_{name}/light{light_index}"), |encoder, stamps| {
                    moments.record_blur(encoder, axis, stamps)
                })?;
            }
        }
        let groups = [&ctx.bindings.frame_group, &ctx.bindings.light_groups[light_index], &maps.lookup_group];
        ctx.profiler.gpu_pass(gpu, &format!("shadow_map/lookup/light{light_index}"), |encoder, stamps| {
            draw_fullscreen(encoder, "shadow_map lookup", target, &self.lookup, &groups, stamps)
        })?;
        Ok(())
    }
}
