//! Technique `penumbra_map` (Wyman & Hansen 2003, "Penumbra Maps: Approximate Soft Shadows in
//! Real-Time"): a hard shadow map from the light's centre, and beside it a *penumbra map* that
//! holds, per texel, how much of the light reaches the receiver there in the *outer* penumbra,
//! the band just outside the hard shadow that a light of finite size still partly lights.
//!
//! The hard map is shadow_map's own (its atlas, casters, bias and lookup, filter `none`): this
//! technique is shadow_map with one more pass per light, drawn after the depth (penumbra.wgsl).
//! That pass draws, from each silhouette edge of the casters seen from the light's centre, a
//! *sheet* hanging outward from the edge to where the penumbra ends (the edge's shadow from the
//! light's point farthest on the occluder's side), and at each convex silhouette corner a *fan*
//! filling the gap between its two sheets (the vertex's shadow from the light's outline between
//! the two edges' extremes; a whole cone over the outline at open ends) ([`geometry`]). Each
//! fragment covers the receiver the depth map holds at its texel, and writes what that
//! receiver gets of the light; the darkest fragment of a texel wins (its value is the
//! fragment's depth, compare Less), and the lookup multiplies it into the hard result
//! (lookup.wgsl's `lit`). What it writes (`intensity`):
//! - `coverage` (the default): the fraction of the light's irradiance the receiver gets past
//!   the fragment's silhouette edge taken as a straight line (in a corner's fan, past both of
//!   its edges): the light's outline clipped by the plane through the receiver and the edge,
//!   each polygon's irradiance by Lambert's formula. ½ at the centre's shadow edge, 1 where the
//!   penumbra ends: the outer half of a straight edge's penumbra exact, with a step from the
//!   hard 0 at the edge. The sheets and fans then only say where to look.
//! - `paper`: Wyman & Hansen's intensity (z_F − z_V) / (z_P − z_V), depths along the light's
//!   rays of the fragment, the receiver and the silhouette point: 0 at the hard edge, rising
//!   to 1 where the penumbra ends; continuous, and as dark as the hard map at its edge, where
//!   the truth is ½ (its S_l RMSE is above the hard map's: tests/reference_bounds.txt).
//!
//! What it cannot do, by construction: the inner penumbra (inside the hard shadow the depth map
//! holds the occluder, not the receiver, so everything there stays 0 where the truth falls from
//! ½); several edges hiding parts of the light take the darkest, not their union; silhouettes
//! are the centre's only, and the receiver's cosine is taken toward the light's centre (the
//! depth map has no normals). The light's shape is the area light's own (rect: its corners;
//! disk and sphere: 12 points of their outline; a mesh light: the sphere around its bounding
//! box, warned); punctual and directional lights keep the hard map's shadow, as the reference
//! does, unless `light_size` gives them a sphere (or the sun an angular diameter).
//!
//! Point and area lights draw a cube (paraboloids are not projective, so the pass could not
//! draw through them); every face gets every sheet and fan through its own viewport, so a
//! penumbra runs on across the cube's seams (each texel reads its own face's depth, and the
//! lookup its receiver's face). Cut-outs cast from the silhouettes of their solid texels'
//! polygons (shadow_volume's casters); translucent casters keep a hard penumbra (the
//! transmittance map), and the light's own emitter casts nothing.
//!
//! Cost per light: the silhouette and its geometry once (CPU, O(edges)); per frame the caster
//! pass, the penumbra pass (every sheet and fan through each face: its fragments are the outer
//! penumbra's texels times the overlap of its edges, each clipping the light's outline) and the
//! lookup's one more load. Fans instead of whole cones took area-light's pass at 1080p from 980
//! to 159 ms on lavapipe (foliage's 48 k cut-out edges at size=512: 44 s to 2.2 s).

mod geometry;

use crate::Error;
use crate::frame::FrameBindings;
use crate::params::{ParamDesc, ParamKind, Params, words};
use crate::shadow_map::{self, light_space::LightProjection};
use crate::technique::{DebugAov, FrameResources, MaterialHandling, TechniqueDesc};
use penumbra_gpu::layout;
use bytemuck::Zeroable;
use penumbra_gpu::wgsl::GpuStruct;
use penumbra_gpu::wgpu;
use penumbra_scene::Scene;

const LIGHT_SIZE: ParamDesc = ParamDesc {
    key: "light_size",
    kind: ParamKind::Float { min: 0.0, max: 100.0 },
    default: "0",
    doc: "the light's size for its penumbra: 0: an area light's own shape, and punctual and directional lights hard (as the reference has them); set: a sphere of this diameter in metres (a sun: the tangent of its angular diameter, 0.0093 for ours)",
};

const MAX_EDGES: ParamDesc = ParamDesc {
    key: "max_edges",
    kind: ParamKind::Int { min: 1, max: 1 << 26 },
    default: "200000",
    doc: "most silhouette edges one light may have (each draws a sheet and its corners' fans through every face, about 1.3 KB of vertices an edge; foliage's cut-out leaves have 48 k): past it the technique fails with an error naming the light",
};

/// What a sheet's or fan's fragment writes into the penumbra map (`intensity`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
enum Intensity {
    /// The fraction of the light's area the receiver sees past the fragment's edge taken as
    /// a straight line (penumbra.wgsl's `coverage`): ½ at the centre's shadow edge, rising to
    /// 1 where the penumbra ends; the outer half of a straight edge's penumbra exact, with a
    /// step from the hard 0 at the edge.
    Coverage,
    /// Wyman & Hansen's (z_F − z_V) / (z_P − z_V): continuous with the hard shadow, but as
    /// dark as it at its edge, where the truth is ½.
    Paper,
}

const INTENSITY: ParamDesc = ParamDesc {
    key: "intensity",
    kind: ParamKind::Choice(words::<Intensity>()),
    default: "coverage",
    doc: "what the outer penumbra holds: coverage: the fraction of the light's irradiance the receiver gets past the fragment's edge (straight, clipping the light's outline: ½ at the centre's shadow edge, a step from the hard 0 there); paper: Wyman & Hansen's depth ratio (z_F − z_V) / (z_P − z_V), 0 at the hard edge (continuous, darker)",
};

const PARAMS: &[ParamDesc] = &[
    shadow_map::SIZE,
    INTENSITY,
    LIGHT_SIZE,
    MAX_EDGES,
    shadow_map::BIAS,
    shadow_map::CONSTANT_BIAS,
    shadow_map::SLOPE_BIAS,
    shadow_map::NORMAL_OFFSET,
    shadow_map::RECEIVER_PLANE,
    shadow_map::CULL_CASTERS,
    shadow_map::WARP,
    shadow_map::CASCADES,
    shadow_map::LAMBDA,
    crate::alpha_casters::CUTOUT_TRIANGLES,
];

/// The debug AOVs (lookup.wgsl's fs_debug draws them: shadow_map's `aov_code`).
pub(crate) const AOVS: &[DebugAov] = &[
    DebugAov { name: "penumbra_map", doc: "each light's penumbra atlas over the frame: the outer penumbra's lit fraction per texel, 1 where none was drawn; one channel per light" },
    DebugAov { name: "penumbra_depth", doc: "each light's depth atlas over the frame (what the penumbra pass reads), linear depth in [0, 1], 1 where empty; one channel per light" },
];

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "penumbra_map",
    description: "Penumbra maps (Wyman & Hansen 03): a hard shadow map from the light's centre and a map of the outer penumbra drawn from the silhouette edges' sheets and their corners' fans; debug AOVs --aov penumbra_map=F.exr, penumbra_depth=F.exr",
    params: PARAMS,
    rules: &[],
    debug_aovs: AOVS,
    frame_inputs: &[],
    materials: MaterialHandling {
        cutouts: "alpha-tested in the depth map; penumbrae from the silhouettes of their solid texels' polygons",
        translucent: "shadow_map's transmittance map, with a hard penumbra (no sheets)",
    },
    check_scene,
    applies,
    baseline: false,
    quick: &["size=512"],
    shaders: || vec![("penumbra_map/penumbra", penumbra_source())],
    construct: |params, setup| shadow_map::with_penumbra(&map_params(params), setup, &Settings::from_params(params)),
};

/// The module of the penumbra pass: shadow_map's lookup (its `ShadowLight`, depth atlas,
/// unprojection and light depth) and penumbra.wgsl.
fn penumbra_source() -> String {
    let constants = format!("const OUTLINE_RECT: u32 = {OUTLINE_RECT}u;\nconst OUTLINE_ROUND: u32 = {OUTLINE_ROUND}u;\nconst OUTLINE_SPHERE: u32 = {OUTLINE_SPHERE}u;\nconst RIM_POINTS: u32 = {}u;", geometry::RIM_POINTS);
    [shadow_map::lookup_source(), GpuPenumbraLight::wgsl(), constants, include_str!("penumbra.wgsl").to_string()].join("\n")
}

/// shadow_map's parameters for the hard map: this technique's shared ones as set, the rest at
/// their defaults, filter `none` and a cube for point and area lights.
fn map_params(params: &Params) -> Params {
    let shared: Vec<(String, String)> = params
        .entries()
        .into_iter()
        .filter(|(key, _, set)| *set && shadow_map::PARAMS.iter().any(|p| p.key == *key))
        .map(|(key, value, _)| (key.to_string(), value))
        .collect();
    Params::parse("shadow_map", shadow_map::PARAMS, &[], &shared).expect("penumbra_map's shared parameters are shadow_map's, with the same kinds")
}

fn check_scene(params: &Params, scene: &Scene) -> Result<(), String> {
    (shadow_map::DESC.check_scene)(&map_params(params), scene)
}

/// The warp and cascades only for a sun, the manual bias terms with `bias=manual`, the cut-out
/// budget only with cut-outs.
fn applies(key: &str, params: &Params, scene: &Scene) -> bool {
    match key {
        "intensity" | "light_size" | "max_edges" => true,
        "cutout_triangles" => crate::alpha_casters::has_cutouts(scene),
        _ => (shadow_map::DESC.applies)(key, &map_params(params), scene),
    }
}

/// This technique's own parameters.
pub(crate) struct Settings {
    intensity: Intensity,
    /// 0: the light's own size.
    light_size: f32,
    max_edges: usize,
    cutout_triangles: usize,
}

impl Settings {
    fn from_params(params: &Params) -> Settings {
        Settings {
            intensity: params.choice("intensity"),
            light_size: params.float("light_size") as f32,
            max_edges: params.int("max_edges") as usize,
            cutout_triangles: params.int("cutout_triangles") as usize,
        }
    }

    /// The lookup's override constants (lookup.wgsl's PENUMBRA).
    pub fn lookup_constants(&self) -> Vec<(&'static str, f64)> {
        vec![("PENUMBRA", 1.0)]
    }
}

/// What the penumbra pass needs of shadow_map's maps.
pub(crate) struct MapsInfo<'m> {
    pub projections: &'m [LightProjection],
    /// Per light, each face's texel origin in the atlas.
    pub faces: &'m [Vec<[u32; 2]>],
    pub face_texels: u32,
    pub depth_atlas: &'m wgpu::TextureView,
    /// Per light, its `ShadowLight` uniform.
    pub uniforms: &'m [&'m wgpu::Buffer],
    /// The lookup's override constants (LAYOUTS and the rest).
    pub constants: &'m [(&'static str, f64)],
}

/// The penumbra atlas: the depth atlas's size, one lit fraction per texel stored as depth (so
/// that the depth test keeps the darkest fragment without a blendable float format).
pub(crate) fn atlas_texture(device: &wgpu::Device, size: [u32; 2]) -> wgpu::TextureView {
    penumbra_gpu::render_target(device, "penumbra_map atlas", size, PENUMBRA_FORMAT)
}

const PENUMBRA_FORMAT: wgpu::TextureFormat = crate::depth_pass::DEPTH_FORMAT;

/// A sheet or fan vertex: its world position, the silhouette point its depth is measured
/// from (its own for the silhouette's vertices), the silhouette's outward direction there
/// (away from the occluder, across the plane of the hard shadow's edge) and the direction of
/// its edge, and a convex corner's fan's second edge (zero elsewhere).
#[repr(C)]
#[derive(Clone, Copy, Debug, PartialEq, bytemuck::Pod, bytemuck::Zeroable)]
pub(crate) struct PenumbraVertex {
    pub ws_position: [f32; 3],
    pub ws_anchor: [f32; 3],
    pub ws_out: [f32; 3],
    pub ws_edge: [f32; 3],
    pub ws_out_2: [f32; 3],
    pub ws_edge_2: [f32; 3],
}

struct PenumbraLight {
    /// Its silhouette, sheets and fans on the CPU, in milliseconds.
    build_ms: f64,
    group: wgpu::BindGroup,
    /// None where the light has no silhouette (nothing casts).
    vertices: Option<wgpu::Buffer>,
    count: u32,
    faces: Vec<[u32; 2]>,
}

/// penumbra.wgsl's `OUTLINE_*`: a rect's corners, a round outline's 12 points on fixed axes
/// (a disk, the sun's directions), or a sphere's, across the line of sight of each receiver.
pub(crate) const OUTLINE_RECT: u32 = 0;
pub(crate) const OUTLINE_ROUND: u32 = 1;
pub(crate) const OUTLINE_SPHERE: u32 = 2;

penumbra_gpu::gpu_struct! {
    /// `PenumbraLight` in penumbra.wgsl: the light's outline, which the coverage clips.
    pub(crate) struct GpuPenumbraLight as "PenumbraLight" {
        /// (L, 1), or a sun's (−direction, 0): its outline's points are directions.
        centre: [f32; 4],
        axis_u: [f32; 3],
        /// OUTLINE_*.
        kind: u32,
        axis_v: [f32; 3],
        /// OUTLINE_SPHERE: its radius.
        radius: f32,
    }
}

/// The penumbra pass of every light.
pub(crate) struct PenumbraMaps {
    view: wgpu::TextureView,
    pipeline: wgpu::RenderPipeline,
    lights: Vec<PenumbraLight>,
    face_texels: u32,
}

impl PenumbraMaps {
    pub fn new(setup: &FrameResources<'_>, settings: &Settings, maps: &MapsInfo<'_>, view: wgpu::TextureView) -> Result<PenumbraMaps, Error> {
        let device = &setup.gpu.device;
        let scene = setup.scene;
        let fragment = wgpu::ShaderStages::FRAGMENT;
        let group_layout = layout::bind_group_layout(
            device,
            "penumbra_map pass group 2",
            &[layout::uniform(0, wgpu::ShaderStages::VERTEX | fragment), layout::depth_texture(1, fragment), layout::uniform(2, fragment)],
        );
        let module = penumbra_gpu::shader_module(device, "penumbra_map penumbra", &setup.bindings.light_source(&penumbra_source()));
        let pipeline_layout = layout::pipeline_layout(device, "penumbra_map pass", &[Some(&setup.bindings.frame_layout), Some(&setup.bindings.light_layout), Some(&group_layout)]);
        let paper = ("PAPER", (settings.intensity == Intensity::Paper) as u32 as f64);
        let constants: Vec<(&str, f64)> = maps.constants.iter().copied().chain([crate::frame::light_kinds(scene), paper]).collect();
        let attributes = wgpu::vertex_attr_array![0 => Float32x3, 1 => Float32x3, 2 => Float32x3, 3 => Float32x3, 4 => Float32x3, 5 => Float32x3];
        let buffers = [Some(wgpu::VertexBufferLayout { array_stride: std::mem::size_of::<PenumbraVertex>() as u64, step_mode: wgpu::VertexStepMode::Vertex, attributes: &attributes })];
        let options = wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() };
        let pipeline = device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
            label: Some("penumbra_map pass"),
            layout: Some(&pipeline_layout),
            vertex: wgpu::VertexState { module: &module, entry_point: Some("vs_penumbra"), compilation_options: options.clone(), buffers: &buffers },
            primitive: wgpu::PrimitiveState { topology: wgpu::PrimitiveTopology::TriangleList, cull_mode: None, ..Default::default() },
            depth_stencil: Some(wgpu::DepthStencilState {
                format: PENUMBRA_FORMAT,
                depth_write_enabled: Some(true),
                depth_compare: Some(wgpu::CompareFunction::Less),
                stencil: Default::default(),
                bias: Default::default(),
            }),
            multisample: Default::default(),
            fragment: Some(wgpu::FragmentState { module: &module, entry_point: Some("fs_penumbra"), compilation_options: options, targets: &[] }),
            multiview_mask: None,
            cache: None,
        });
        let shapes: Vec<Option<geometry::LightShape>> =
            scene.lights.iter().zip(maps.projections).map(|(light, projection)| geometry::LightShape::of(scene, light, projection, settings.light_size)).collect();
        // The casters' edge tables (and cut-outs' polygons) only where some light has a size.
        let casters = shapes.iter().any(Option::is_some).then(|| geometry::Casters::new(scene, settings.cutout_triangles, crate::alpha_casters::can_multiply(setup.gpu)));
        let reach = 2.0 * scene.bounds().extent().length().max(1e-3);
        let mut lights = Vec::with_capacity(scene.lights.len());
        for (l, (light, shape)) in scene.lights.iter().zip(shapes).enumerate() {
            let start = std::time::Instant::now();
            let sheets = match (&shape, &casters) {
                (Some(shape), Some(casters)) => {
                    let (sheets, edges) = geometry::penumbra_geometry(casters, light.emitter_mesh(), shape, reach, settings.max_edges).map_err(|edges| {
                        Error::Invalid(format!("penumbra_map: light {l} ('{}') has {edges} silhouette edges, over max_edges={}", light.name, settings.max_edges))
                    })?;
                    log::info!("penumbra_map: light {l} ('{}'): {edges} silhouette edges, {} sheet and fan triangles", light.name, sheets.len() / 3);
                    sheets
                }
                _ => Vec::new(),
            };
            let build_ms = start.elapsed().as_secs_f64() * 1e3;
            let count = sheets.len() as u32;
            let vertices = (!sheets.is_empty()).then(|| penumbra_gpu::buffer_init(device, "penumbra_map sheets", &sheets, wgpu::BufferUsages::VERTEX));
            let outline = shape.map_or_else(GpuPenumbraLight::zeroed, |s| s.to_gpu());
            let outline = penumbra_gpu::uniform_buffer(device, "penumbra_map light", &outline);
            let resources = [maps.uniforms[l].as_entire_binding(), wgpu::BindingResource::TextureView(maps.depth_atlas), outline.as_entire_binding()];
            let group = layout::bind_group(device, "penumbra_map pass group 2", &group_layout, &resources);
            lights.push(PenumbraLight { build_ms, group, vertices, count, faces: maps.faces[l].clone() });
        }
        Ok(PenumbraMaps { view, pipeline, lights, face_texels: maps.face_texels })
    }

    /// Each light's geometry build (`Technique::setup_timings`).
    pub fn setup_timings(&self) -> Vec<(String, f64)> {
        self.lights.iter().enumerate().map(|(l, light)| (format!("penumbra_map/geometry/light{l}"), light.build_ms)).collect()
    }

    /// Light `l`'s penumbra atlas: cleared to 1 (lit), then every sheet and fan through each
    /// face's viewport (the instance index is the face).
    pub fn record(&self, encoder: &mut wgpu::CommandEncoder, bindings: &FrameBindings, l: usize, stamps: Option<penumbra_gpu::PassTimestamps<'_>>) {
        let light = &self.lights[l];
        let mut pass = encoder.begin_render_pass(&wgpu::RenderPassDescriptor {
            label: Some("penumbra_map penumbra"),
            color_attachments: &[],
            depth_stencil_attachment: Some(wgpu::RenderPassDepthStencilAttachment {
                view: &self.view,
                depth_ops: Some(wgpu::Operations { load: wgpu::LoadOp::Clear(1.0), store: wgpu::StoreOp::Store }),
                stencil_ops: None,
            }),
            timestamp_writes: stamps.as_ref().map(|t| t.render()),
            occlusion_query_set: None,
            multiview_mask: None,
        });
        let Some(vertices) = &light.vertices else { return };
        pass.set_pipeline(&self.pipeline);
        pass.set_bind_group(0, &bindings.frame_group, &[]);
        pass.set_bind_group(1, &bindings.light_groups[l], &[]);
        pass.set_bind_group(2, &light.group, &[]);
        pass.set_vertex_buffer(0, vertices.slice(..));
        let s = self.face_texels;
        for (face, &[x, y]) in light.faces.iter().enumerate() {
            pass.set_viewport(x as f32, y as f32, s as f32, s as f32, 0.0, 1.0);
            pass.set_scissor_rect(x, y, s, s);
            pass.draw(0..light.count, face as u32..face as u32 + 1);
        }
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_uniform_has_its_wgsl_layout() {
        assert_eq!(penumbra_gpu::wgsl::check_layout::<super::GpuPenumbraLight>(), Ok(()));
    }
}
