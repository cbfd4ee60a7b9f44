//! Technique `shadow_map` (Williams 78): each light renders the scene's depth into a map from
//! its own position; a pixel is lit where nothing in the map is nearer the light than it.
//!
//! Spot lights get one perspective face fitted to the cone, point lights (and, as a hard
//! approximation from their centre, area lights) a cube map of six 90° faces or, with
//! `omni=paraboloid`, two paraboloid hemispheres (Brabec, Annen & Seidel 02) (light_space.rs),
//! directional lights a map over the receivers the camera sees, uniform or warped (PSM,
//! LiSPSM) or split into cascades (warp/). Every face of a light lives in one depth atlas
//! (3 × 2 faces for a cube, 2 × 2 for cascades, 2 × 1 for a paraboloid), drawn in one pass
//! with a viewport per face. Cost: one depth pass per light over every triangle (one viewport
//! per face; a paraboloid's casters are tessellated on the CPU so their curved images stay
//! within a twentieth of a texel, tessellate.rs) and one full-screen lookup of 1 (hard,
//! hardware) to `taps` (2 · `taps` for PCSS) depth reads per pixel, twice in the band where
//! cascades blend; VSM and ESM add two blur passes over the atlas (moments.rs).
//!
//! Materials: cut-outs (`Mask`) are drawn into the depth (and moments) with their holes
//! discarded by the G-buffer's rule, opaque meshes stay depth only (`depth_pass`), invisible
//! ones cast nothing; translucent casters (`Blend`) go into a transmittance map beside the
//! atlas, which every filter multiplies in (transmittance.rs). A scene without them pays
//! nothing for either.
//!
//! Files: lights.rs (each light's projection from the parameters), light_space.rs (spot, cube,
//! paraboloid), warp/ (one file per directional warp), atlas.rs, casters.rs (what each caster
//! pass draws) and clusters.rs (what each face draws of it), gpu.rs (the uniforms and the
//! constants shared with WGSL), bias.rs, filter.rs, moments.rs, pipelines.rs, tessellate.rs,
//! transmittance.rs.
//!
//! Paraboloids store reversed linear distance and map non-linearly (paraboloid.wgsl), so the
//! lookup evaluates the receiver plane exactly along each texel's ray rather than through a
//! texture-space gradient, and unprojects (PCSS blockers, texel sizes, the `shadow_map` AOV)
//! through the inverse mapping. They use a third of the cube's texels, at half its resolution
//! straight down and up, and draw each caster twice instead of six times; behind a one-sided
//! flat area light they draw nothing (`casters::emitter_plane`).

mod atlas;
mod bias;
mod casters;
mod clusters;
mod filter;
mod gpu;
pub(crate) mod light_space;
mod lights;
mod moments;
mod pipelines;
mod tessellate;
mod transmittance;
mod warp;

use crate::Error;
use crate::frame::visibility_pipeline;
use crate::params::{ParamDesc, ParamKind, Params, words};
use crate::technique::{DebugAov, DebugImage, FrameContext, FrameResources, MaterialHandling, Technique, TechniqueDesc};
use atlas::Atlas;
use bias::{Bias, BiasMode};
use casters::LightCasters;
use filter::{Filter, FilterKind};
use gpu::GpuShadowLight;
use light_space::{Layout, LightProjection};
use lights::{MapSettings, Omni};
use penumbra_gpu::layout;
use penumbra_gpu::wgpu;
use penumbra_scene::Coverage;
use transmittance::Transmittance;
use warp::{Warp, WarpKind};

pub(crate) const SIZE: ParamDesc = ParamDesc { key: "size", kind: ParamKind::Int { min: 16, max: 8192 }, default: "2048", doc: "shadow-map face size in texels (a cube's atlas is 3 × 2 faces, a paraboloid's 2 × 1, cascades' 2 × 2; the atlas must fit 16384 texels: size ≤ 5461 for a cube)" };
pub(crate) const OMNI: ParamDesc = ParamDesc {
        key: "omni",
        kind: ParamKind::Choice(words::<Omni>()),
        default: "cube",
        doc: "point and area lights: cube: six 90° perspective faces; paraboloid: two hemispheres around ±Y (Brabec, Annen & Seidel 02), a third of the texels and two caster passes over tessellated casters instead of six",
    };
pub(crate) const FILTER: ParamDesc = ParamDesc {
        key: "filter",
        kind: ParamKind::Choice(words::<FilterKind>()),
        default: "none",
        doc: "none: hard, one texel; pcf: taps on a texel grid (Reeves 87); poisson: rotated Poisson disk; hardware: comparison sampler 2×2 bilinear; pcss: blocker search + variable Poisson kernel (Fernando 05); vsm: variance maps with light-bleeding reduction; esm: exponential maps (both blurred over `radius`)",
    };
pub(crate) const TAPS: ParamDesc = ParamDesc { key: "taps", kind: ParamKind::Int { min: 1, max: 64 }, default: "16", doc: "filter=pcf: a square (4, 9, 16, 25, …); filter=poisson, pcss: 1..=32 taps (pcss: per search and per filter)" };
pub(crate) const LIGHT_SIZE: ParamDesc = ParamDesc {
        key: "light_size",
        kind: ParamKind::Float { min: 0.0, max: 100.0 },
        default: "0",
        doc: "filter=pcss: light size in metres (the sun: tangent of its angular diameter); 0: the area light's size, 0.1 m for punctual lights, 0.0093 for the sun",
    };
pub(crate) const RADIUS: ParamDesc = ParamDesc { key: "radius", kind: ParamKind::Float { min: 0.5, max: 16.0 }, default: "1.5", doc: "filter=poisson: disk radius in texels; vsm, esm: separable box-blur radius in texels (rounded)" };
pub(crate) const BIAS: ParamDesc = ParamDesc {
        key: "bias",
        kind: ParamKind::Choice(words::<BiasMode>()),
        default: "auto",
        doc: "auto: receiver plane + normal offset 1 texel + slope-scaled raster bias (no acne, no peter-panning on the built-in scenes); manual: the four parameters below",
    };
pub(crate) const CONSTANT_BIAS: ParamDesc = ParamDesc { key: "constant_bias", kind: ParamKind::Float { min: 0.0, max: 0.1 }, default: "0.00002", doc: "bias=manual: relative depth tolerance of the comparison" };
pub(crate) const SLOPE_BIAS: ParamDesc = ParamDesc { key: "slope_bias", kind: ParamKind::Float { min: 0.0, max: 64.0 }, default: "1", doc: "bias=manual: rasterizer slope-scaled depth bias of the caster pass" };
pub(crate) const NORMAL_OFFSET: ParamDesc = ParamDesc { key: "normal_offset", kind: ParamKind::Float { min: 0.0, max: 16.0 }, default: "1", doc: "bias=manual: lookup offset along the normal, in texels (× sin θ)" };
pub(crate) const RECEIVER_PLANE: ParamDesc = ParamDesc { key: "receiver_plane", kind: ParamKind::Bool, default: "true", doc: "bias=manual: compare each texel with the receiver's tangent plane at that texel" };
pub(crate) const CULL_CASTERS: ParamDesc = ParamDesc {
        key: "cull_casters",
        kind: ParamKind::Bool,
        default: "true",
        doc: "draw only the triangles that face the light of closed meshes the light is outside (the same map: a ray meets such a mesh first on its lit side); false: every triangle of every mesh",
    };
pub(crate) const WARP: ParamDesc = ParamDesc {
        key: "warp",
        kind: ParamKind::Choice(words::<WarpKind>()),
        default: "uniform",
        doc: "directional lights: uniform: one orthographic map over the visible receivers; psm: perspective shadow map in the camera's post-perspective space (Stamminger & Drettakis 02); lispsm: light-space perspective warp with the optimal n (Wimmer 04); cascades: `cascades` maps over the practical splits, texel-snapped and blended. Spot and point maps are perspective already and ignore it",
    };
pub(crate) const CASCADES: ParamDesc = ParamDesc { key: "cascades", kind: ParamKind::Int { min: 1, max: 4 }, default: "4", doc: "warp=cascades: the number of cascades" };
pub(crate) const LAMBDA: ParamDesc = ParamDesc {
        key: "lambda",
        kind: ParamKind::Float { min: 0.0, max: 1.0 },
        default: "0.8",
        doc: "warp=cascades: the practical split scheme's blend, 0 uniform splits, 1 logarithmic",
    };

pub(crate) const PARAMS: &[ParamDesc] = &[SIZE, OMNI, FILTER, TAPS, LIGHT_SIZE, RADIUS, BIAS, CONSTANT_BIAS, SLOPE_BIAS, NORMAL_OFFSET, RECEIVER_PLANE, CULL_CASTERS, WARP, CASCADES, LAMBDA];

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "shadow_map",
    description: "Shadow maps (Williams 78): spot, cube or dual-paraboloid (point; Brabec 02) and directional maps, uniform, PSM (Stamminger & Drettakis 02), LiSPSM (Wimmer 04) or cascaded; hard, PCF (Reeves 87), Poisson, hardware 2×2, PCSS (Fernando 05), VSM (Donnelly & Lauritzen 06) and ESM (Annen 08) filtering; cut-outs alpha-tested, translucent casters through a transmittance map",
    params: PARAMS,
    rules: &[filter::TAPS_RULE],
    debug_aovs: AOVS,
    frame_inputs: &[],
    materials: MaterialHandling {
        cutouts: "alpha-tested in the caster pass (depth and VSM/ESM moments)",
        translucent: "a transmittance map beside the depth atlas: the product of 1 − alpha in front of the opaque depth, and the nearest translucent depth",
    },
    check_scene: atlas::check_scene,
    applies: lights::applies,
    baseline: false,
    quick: &["size=512"],
    shaders: || vec![("shadow_map/lookup", lookup_source()), ("shadow_map/caster", caster_source()), ("shadow_map/moments", moments::source())],
    construct: |params, setup| Ok(Box::new(ShadowMap::new(params, setup, None)?)),
};

/// Technique penumbra_map: this technique's hard maps (`params` are shadow_map's) with a
/// penumbra atlas drawn beside each light's depth (crate::penumbra_map).
pub(crate) fn with_penumbra<'a>(params: &Params, setup: &FrameResources<'a>, penumbra: &crate::penumbra_map::Settings) -> Result<Box<dyn Technique + 'a>, Error> {
    Ok(Box::new(ShadowMap::new(params, setup, Some(penumbra))?))
}

/// The debug AOVs; `aov_code` gives each its fs_debug `AOV`.
const AOVS: &[DebugAov] = &[
    DebugAov {
        name: "shadow_map",
        doc: "each light's depth atlas (a cube's 3 × 2 faces, cascades' 2 × 2, a paraboloid's 2 × 1) over the frame, linear depth in [0, 1], 1 where empty; one channel per light",
    },
    DebugAov { name: "texel_density", doc: "shadow-map texels per screen pixel at each surface (the aliasing measure warps improve); one channel per light" },
];

/// lookup.wgsl's fs_debug `AOV` for a debug AOV of shadow_map or penumbra_map.
fn aov_code(name: &str) -> u32 {
    match name {
        "texel_density" => 1,
        "penumbra_map" => 2,
        // shadow_map, penumbra_depth: the depth atlas.
        _ => 0,
    }
}

/// The face a caster pass draws into (caster_face.wgsl and the paraboloid mapping it uses):
/// its `depth_clip` for `depth_pass`.
const CASTER_FACE: &str = concat!(include_str!("caster_face.wgsl"), "\n", include_str!("paraboloid.wgsl"));

/// The caster passes' module: depth_pass's surfaces through the face, and the translucent
/// casters' fragment (transmittance.wgsl).
fn caster_source() -> String {
    [crate::depth_pass::source(CASTER_FACE).as_str(), include_str!("transmittance.wgsl")].join("\n")
}

pub(crate) fn lookup_source() -> String {
    let constants = gpu::shared_constants();
    let own = [constants.as_str(), include_str!("lookup.wgsl"), include_str!("lookup_transmittance.wgsl"), include_str!("paraboloid.wgsl")];
    crate::shaders::screen_space_source(&own.join("\n"))
}

/// One light's maps: its caster pass and its lookup's bind group.
struct LightMaps {
    casters: LightCasters,
    lookup_group: wgpu::BindGroup,
    /// Its `ShadowLight`, which penumbra_map's pass reads too.
    uniform: wgpu::Buffer,
}

struct ShadowMap {
    /// shadow_map, or penumbra_map: the prefix of its pass labels.
    name: &'static str,
    aovs: &'static [DebugAov],
    size: u32,
    casters: pipelines::Casters,
    /// For the frame's opaque surfaces, and (with translucent casters) for the translucent
    /// layers it peels (`RECEIVERS_TRANSLUCENT`).
    lookup: wgpu::RenderPipeline,
    layer_lookup: Option<wgpu::RenderPipeline>,
    /// Whether the frame's G-buffer holds a translucent layer now.
    translucent_layer: bool,
    /// The light whose maps (depth, moments blurred, transmittance) the atlases hold from
    /// this frame: the frame's translucent layers look them up again instead of drawing them
    /// anew (the frame visits the lights back and forth, layer after layer, so each layer
    /// starts with the light drawn last; the others' maps are drawn again, one atlas a frame).
    atlas_holds: Option<usize>,
    atlas_view: wgpu::TextureView,
    /// VSM and ESM only.
    moments: Option<moments::Moments>,
    /// Scenes with translucent casters only.
    transmittance: Option<Transmittance>,
    lights: Vec<LightMaps>,
    /// Technique penumbra_map only: the penumbra atlas's pass, drawn after each light's depth.
    penumbra: Option<crate::penumbra_map::PenumbraMaps>,
    /// For the debug pipelines, built only when a debug AOV is asked for.
    lookup_layout: wgpu::BindGroupLayout,
    constants: Vec<(&'static str, f64)>,
}

impl ShadowMap {
    fn new(params: &Params, setup: &FrameResources<'_>, penumbra: Option<&crate::penumbra_map::Settings>) -> Result<ShadowMap, Error> {
        let device = &setup.gpu.device;
        let size = params.int("size") as u32;
        let filter = Filter::from_params(params);
        let bias = Bias::from_params(params);
        // Without DEPTH_CLIP_CONTROL casters in front of the near plane would be clipped, so the
        // directional map's depth range then reaches the scene's end instead of pancaking.
        let unclipped_depth = device.features().contains(wgpu::Features::DEPTH_CLIP_CONTROL);
        let margin = filter.reach_texels() + bias.normal_offset_texels;
        let settings = MapSettings { size, margin, pancake: unclipped_depth, omni: params.choice("omni"), warp: Warp::from_params(params) };
        let projections: Vec<LightProjection> = setup.scene.lights.iter().map(|light| lights::projection(setup.scene, light, setup.view, &settings)).collect();
        let any_paraboloid = projections.iter().any(|p| p.layout == Layout::Paraboloid);
        let atlas = Atlas::new(projections.iter().map(|p| p.faces.len()).max().unwrap_or(1), size);
        let name = if penumbra.is_some() { "penumbra_map" } else { "shadow_map" };
        let atlas_view = atlas.depth_texture(device, name)?;
        let has = |coverage: Coverage| setup.gpu_scene.mesh_indices.iter().any(|d| d.coverage == coverage && !d.indices.is_empty());
        let (cutouts, translucent) = (has(Coverage::Cutout), has(Coverage::Translucent));
        let layouts = pipelines::Layouts::new(device, &setup.gpu_scene.textures.layout);
        let caster_module = penumbra_gpu::shader_module(device, "shadow_map caster", &caster_source());
        let casters = pipelines::Casters::new(device, &caster_module, &layouts, bias.rasterizer(), unclipped_depth, any_paraboloid, cutouts, None);
        let moments = match filter {
            Filter::Vsm { radius } => Some((moments::MomentsKind::Vsm, radius)),
            Filter::Esm { radius } => Some((moments::MomentsKind::Esm, radius)),
            _ => None,
        }
        .map(|(kind, radius)| moments::Moments::new(device, kind, &layouts, atlas.size, radius, bias.rasterizer(), unclipped_depth, any_paraboloid, cutouts));
        let transmittance = translucent.then(|| Transmittance::new(device, &caster_module, &layouts, &atlas, bias.rasterizer(), unclipped_depth, any_paraboloid));
        let mut constants = filter.constants().to_vec();
        constants.push(("RECEIVER_PLANE", bias.receiver_plane as u32 as f64));
        constants.push(("CASCADES", (params.choice::<WarpKind>("warp") == WarpKind::Cascades) as u32 as f64));
        // Only the lights' layouts are compiled (lookup.wgsl's layout_of).
        let layout_bits = projections.iter().fold(0u32, |bits, p| bits | 1 << p.layout as u32);
        constants.push(("LAYOUTS", if layout_bits == 0 { 0xf } else { layout_bits } as f64));
        constants.push(("TRANSMITTANCE", translucent as u32 as f64));
        constants.extend(penumbra.map_or(vec![("PENUMBRA", 0.0)], |p| p.lookup_constants()));
        let lookup = visibility_pipeline(setup, "shadow_map lookup", &lookup_source(), "fs_visibility", Some(&layouts.lookup), &constants, None);
        let layer_lookup = translucent.then(|| {
            let constants = [constants.as_slice(), &[("RECEIVERS_TRANSLUCENT", 1.0)]].concat();
            visibility_pipeline(setup, "shadow_map lookup of translucent layers", &lookup_source(), "fs_visibility", Some(&layouts.lookup), &constants, None)
        });
        let penumbra_view = penumbra.map(|_| crate::penumbra_map::atlas_texture(device, atlas.size));
        let inputs = LookupInputs::new(device, &atlas_view, moments.as_ref(), transmittance.as_ref(), penumbra_view.as_ref());
        // The closed meshes, whose caster passes may draw only what faces the light.
        let closed_boxes = if params.flag("cull_casters") { clusters::closed_mesh_boxes(setup.scene) } else { vec![None; setup.scene.meshes.len()] };
        let lights = setup
            .scene
            .lights
            .iter()
            .zip(&projections)
            .map(|(light, projection)| {
                let light_size = lights::light_size(params, setup.scene, &light.kind);
                let uniform = GpuShadowLight::to_gpu(projection, &bias, &filter, light_size, &atlas, setup.view);
                let uniform = penumbra_gpu::uniform_buffer(device, "shadow_map light", &uniform);
                let lookup_group = inputs.group(device, &layouts.lookup, &uniform);
                let paraboloid = projection.layout == Layout::Paraboloid;
                let light_facing = clusters::light_facing_meshes(&closed_boxes, projection.perspective.then_some(projection.ws_position));
                let casters = LightCasters::new(device, setup.scene, setup.gpu_scene, light, projection, paraboloid, &layouts.caster, &atlas, &light_facing);
                LightMaps { casters, lookup_group, uniform }
            })
            .collect::<Vec<_>>();
        let penumbra = match (penumbra, penumbra_view) {
            (Some(settings), Some(view)) => {
                let uniforms: Vec<&wgpu::Buffer> = lights.iter().map(|l| &l.uniform).collect();
                let faces: Vec<Vec<[u32; 2]>> = projections.iter().map(|p| (0..p.faces.len()).map(|i| atlas.origin(i)).collect()).collect();
                let maps = crate::penumbra_map::MapsInfo { projections: &projections, faces: &faces, face_texels: atlas.face, depth_atlas: &atlas_view, uniforms: &uniforms, constants: &constants };
                Some(crate::penumbra_map::PenumbraMaps::new(setup, settings, &maps, view)?)
            }
            _ => None,
        };
        let aovs = if penumbra.is_some() { crate::penumbra_map::AOVS } else { AOVS };
        Ok(ShadowMap { name, aovs, penumbra, size, casters, lookup, layer_lookup, translucent_layer: false, atlas_holds: None, atlas_view, moments, transmittance, lights, lookup_layout: layouts.lookup, constants })
    }

    /// Light `l`'s caster pass, with translucent casters its transmittance map's two passes,
    /// and under penumbra_map its penumbra pass, labelled `{name}/{prefix}casters/lightN` and
    /// so on.
    fn render_maps(&self, ctx: &mut FrameContext<'_>, l: usize, prefix: &str) -> Result<(), Error> {
        let (gpu, gpu_scene) = (ctx.frame.gpu, ctx.frame.gpu_scene);
        let pipelines = self.moments.as_ref().map_or(&self.casters, |m| &m.casters);
        let casters = &self.lights[l].casters;
        let name = self.name;
        ctx.profiler.gpu_pass(gpu, &format!("{name}/{prefix}casters/light{l}"), |encoder, stamps| {
            let moments = self.moments.as_ref().map(|m| m.attachment());
            casters.record(encoder, gpu_scene, &self.atlas_view, self.size, pipelines, moments, stamps)
        })?;
        if let Some(transmittance) = &self.transmittance {
            ctx.profiler.gpu_pass(gpu, &format!("{name}/{prefix}nearest_translucent/light{l}"), |encoder, stamps| {
                transmittance.record_nearest(encoder, casters, gpu_scene, self.size, stamps)
            })?;
            for (stage, nearest_layer) in [("transmittance", false), ("nearest_transmittance", true)] {
                ctx.profiler.gpu_pass(gpu, &format!("{name}/{prefix}{stage}/light{l}"), |encoder, stamps| {
                    transmittance.record_product(encoder, casters, gpu_scene, &self.atlas_view, self.size, nearest_layer, stamps)
                })?;
            }
        }
        if let Some(penumbra) = &self.penumbra {
            let bindings = ctx.frame.bindings;
            ctx.profiler.gpu_pass(gpu, &format!("{name}/{prefix}penumbra/light{l}"), |encoder, stamps| penumbra.record(encoder, bindings, l, stamps))?;
        }
        Ok(())
    }
}

/// What every light's lookup group binds besides its uniform: the depth atlas, the moments, the
/// transmittance map with its nearest depth and the penumbra atlas (1 × 1 stand-ins where the
/// filter, the scene or the technique reads none), and the samplers.
struct LookupInputs {
    textures: [wgpu::TextureView; 5],
    compare: wgpu::Sampler,
    gather: wgpu::Sampler,
}

impl LookupInputs {
    fn new(device: &wgpu::Device, atlas: &wgpu::TextureView, moments: Option<&moments::Moments>, transmittance: Option<&Transmittance>, penumbra: Option<&wgpu::TextureView>) -> LookupInputs {
        let moments = moments.map_or_else(|| moments::placeholder(device), |m| m.views[0].clone());
        let [product, nearest] = match transmittance {
            Some(t) => [t.product_view.clone(), t.nearest_view.clone()],
            None => transmittance::placeholders(device),
        };
        let compare = device.create_sampler(&wgpu::SamplerDescriptor {
            label: Some("shadow_map compare"),
            mag_filter: wgpu::FilterMode::Linear,
            min_filter: wgpu::FilterMode::Linear,
            compare: Some(wgpu::CompareFunction::GreaterEqual),
            ..Default::default()
        });
        // PCF reads its grid's depths four at a time (lookup.wgsl's pcf_gathered).
        let gather = device.create_sampler(&wgpu::SamplerDescriptor { label: Some("shadow_map gather"), ..Default::default() });
        let penumbra = penumbra.cloned().unwrap_or_else(|| penumbra_gpu::render_target(device, "shadow_map no penumbra", [1, 1], pipelines::SHADOW_FORMAT));
        LookupInputs { textures: [atlas.clone(), moments, product, nearest, penumbra], compare, gather }
    }

    /// A light's lookup group (pipelines::Layouts::lookup), with its `ShadowLight` uniform.
    fn group(&self, device: &wgpu::Device, layout: &wgpu::BindGroupLayout, uniform: &wgpu::Buffer) -> wgpu::BindGroup {
        let [atlas, moments, product, nearest, penumbra] = &self.textures;
        let view = wgpu::BindingResource::TextureView;
        let resources = [
            uniform.as_entire_binding(),
            view(atlas),
            wgpu::BindingResource::Sampler(&self.compare),
            view(moments),
            wgpu::BindingResource::Sampler(&self.gather),
            view(product),
            view(nearest),
            view(penumbra),
        ];
        layout::bind_group(device, "shadow_map lookup", layout, &resources)
    }
}

impl Technique for ShadowMap {
    fn setup_timings(&self) -> Vec<(String, f64)> {
        self.penumbra.as_ref().map_or_else(Vec::new, |p| p.setup_timings())
    }

    fn begin_frame(&mut self, _ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        self.translucent_layer = false;
        self.atlas_holds = None;
        Ok(())
    }

    fn begin_translucent_layer(&mut self, _ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        self.translucent_layer = true;
        Ok(())
    }

    fn render_debug_aovs(&mut self, ctx: &mut FrameContext<'_>, names: &[&str]) -> Result<Vec<DebugImage>, Error> {
        let gpu = ctx.frame.gpu;
        let (w, h) = (ctx.frame.targets.width, ctx.frame.targets.height);
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::COPY_SRC;
        let texture = penumbra_gpu::texture_2d(&gpu.device, "shadow_map debug", [w, h], 1, crate::frame::VISIBILITY_FORMAT, usage);
        let target = texture.create_view(&Default::default());
        let module = penumbra_gpu::shader_module(&gpu.device, "shadow_map debug", &ctx.frame.bindings.light_source(&lookup_source()));
        let groups = [Some(&ctx.frame.bindings.frame_layout), Some(&ctx.frame.bindings.light_layout), Some(&self.lookup_layout)];
        let mut images = Vec::new();
        for &DebugAov { name, .. } in self.aovs.iter().filter(|a| names.contains(&a.name)) {
            let mut constants = self.constants.clone();
            constants.push(("AOV", aov_code(name) as f64));
            let pipeline = penumbra_gpu::fullscreen_pipeline(
                &gpu.device,
                &penumbra_gpu::Fullscreen {
                    label: "shadow_map debug",
                    module: &module,
                    fragment: "fs_debug",
                    groups: &groups,
                    targets: &[Some(crate::frame::VISIBILITY_FORMAT.into())],
                    constants: &constants,
                },
            );
            let mut channels = Vec::new();
            for l in 0..self.lights.len() {
                self.render_maps(ctx, l, "debug_")?;
                // Not blurred: the next frame's lookup draws its maps anew.
                self.atlas_holds = None;
                let groups = [Some(&ctx.frame.bindings.frame_group), Some(&ctx.frame.bindings.light_groups[l]), Some(&self.lights[l].lookup_group)];
                ctx.profiler.gpu_pass(gpu, &format!("{}/debug_{name}/light{l}", self.name), |encoder, stamps| {
                    penumbra_gpu::draw_fullscreen(encoder, "shadow_map debug", &target, &pipeline, &groups, stamps)
                })?;
                channels.push((format!("light{l}"), penumbra_gpu::read_f32_layer(gpu, &texture, 0, 1)?));
            }
            images.push(DebugImage { name, channels, size: None });
        }
        Ok(images)
    }

    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let gpu = ctx.frame.gpu;
        if self.atlas_holds != Some(light_index) {
            self.render_maps(ctx, light_index, "")?;
            if let Some(moments) = &self.moments {
                for (axis, name) in ["x", "y"].iter().enumerate() {
                    ctx.profiler.gpu_pass(gpu, &format!("{}/blur_{name}/light{light_index}", self.name), |encoder, stamps| {
                        moments.record_blur(encoder, axis, stamps)
                    })?;
                }
            }
            self.atlas_holds = Some(light_index);
        }
        let target = &ctx.frame.targets.visibility_layers[light_index];
        let groups = [Some(&ctx.frame.bindings.frame_group), Some(&ctx.frame.bindings.light_groups[light_index]), Some(&self.lights[light_index].lookup_group)];
        let lookup = match &self.layer_lookup {
            Some(layer_lookup) if self.translucent_layer => layer_lookup,
            _ => &self.lookup,
        };
        ctx.profiler.gpu_pass(gpu, &format!("{}/lookup/light{light_index}", self.name), |encoder, stamps| {
            penumbra_gpu::draw_fullscreen(encoder, "shadow_map lookup", target, lookup, &groups, stamps)
        })?;
        Ok(())
    }
}
