//! Technique `multi_point`: an area light as N point lights, the oldest way to soften a hard
//! shadow technique ("area light sources are usually approximated by several point lights").
//!
//! Each area light is replaced by `samples` fixed points on its emitter
//! (penumbra_trace::emitter_points: stratified or Halton, area-uniform, each emitting into its
//! side of the emitter, a two-sided emitter's on both). The base technique, a shadow map or
//! shadow volumes, is built once over a light set of those points (frame/light_set.rs: the
//! frame's G-buffer under other lights) and gives each point's hard visibility V_i; a combine
//! pass folds a batch of them at a time into
//!
//! ```text
//! S_l = Σ w_i V_i / Σ w_i,   w_i = cos θ_i cos θ'_i / r_i²   at the G-buffer point,
//! ```
//!
//! the ratio of shadowed to unshadowed irradiance the reference estimates, with the same
//! points as `reference light_points=N`, so that with shadow volumes (exact per point) the two
//! agree pixel for pixel. Punctual lights go through the base technique unchanged (a second
//! instance of it, over the frame, with the base's default parameters).
//!
//! Cost: N base-technique lights per area light (N shadow maps, or N stencil passes), plus one
//! full-screen combine pass per batch of `SLOTS_MAX` points.

use crate::params::{ParamDesc, ParamKind, Params, words};
use crate::technique::{FrameContext, FrameInput, FrameResources, MaterialHandling, Technique, TechniqueDesc};
use crate::{Error, shadow_map, shadow_volume};
use bytemuck::{Pod, Zeroable};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::{PassProfiler, wgpu};
use penumbra_scene::{Light, LightKind, Scene};
use penumbra_trace::emitter_points::{EmitterPoint, PointPattern, emitter_points};
use std::cell::OnceCell;

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "multi_point",
    description: "Area lights as N point lights (stratified or Halton points on the emitter), each shadowed by a base technique (shadow map or shadow volumes), S_l the irradiance-weighted mean",
    params: &[
        ParamDesc { key: "samples", kind: ParamKind::Int { min: 1, max: MAX_SAMPLES as i64 }, default: "16", doc: "point lights per area light (per side of a two-sided one)" },
        ParamDesc { key: "base", kind: ParamKind::Choice(words::<Base>()), default: "shadow_map", doc: "the technique that shadows each point: shadow_map (a hard cube map per point, one after the other in the same atlas) or shadow_volume (one stencil pass per point, exact); punctual lights go through it with its own defaults" },
        PATTERN,
        ParamDesc { key: "size", kind: ParamKind::Int { min: 16, max: 4096 }, default: "256", doc: "base=shadow_map: each point's cube-map face size in texels (punctual lights keep shadow_map's default)" },
    ],
    rules: &[],
    debug_aovs: &[],
    frame_inputs: &[FrameInput::CameraDepthStencil],
    materials: MaterialHandling {
        cutouts: "as its base technique, per point light",
        translucent: "as its base technique, per point light (fractional visibilities averaged)",
    },
    check_scene,
    applies,
    baseline: false,
    quick: &["samples=4", "size=64"],
    shaders: || vec![("multi_point/combine", source())],
    construct: |params, setup| Ok(Box::new(MultiPoint::new(params, setup)?)),
};

/// `pattern`: how the points are put on an emitter, the same words wherever light points are
/// (multi_point, layered_attenuation; the reference's `light_pattern`).
pub const PATTERN: ParamDesc = ParamDesc {
    key: "pattern",
    kind: ParamKind::Choice(words::<PointPattern>()),
    default: "stratified",
    doc: "stratified: one jittered point per cell of a √N × √N grid on the emitter; halton: the Halton points in bases 2, 3",
};

/// The most points per area light: 4096 stencil passes or cube maps per light and frame is
/// already minutes on a software rasterizer.
pub const MAX_SAMPLES: u32 = 4096;
/// The most point visibilities in flight: S_l layers of the light set, folded by one combine
/// pass (at 1920 × 1080, 32 layers are 265 MB).
const SLOTS_MAX: u32 = 32;

/// What shadows each point (`base`).
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
enum Base {
    ShadowMap,
    ShadowVolume,
}

fn applies(key: &str, params: &Params, scene: &Scene) -> bool {
    let has_area = scene.lights.iter().any(|l| !l.is_punctual());
    match key {
        "samples" | "pattern" => has_area,
        "size" => params.choice::<Base>("base") == Base::ShadowMap,
        _ => true,
    }
}

fn source() -> String {
    crate::shaders::screen_space_source(&[crate::shaders::EMITTER_POINTS, include_str!("combine.wgsl")].join("\n"))
}

/// The area lights' points as point lights, the lights of the light set the base shadows, and
/// per scene light its points (none for a punctual light, which the base shadows directly).
fn point_lights(scene: &Scene, params: &Params, seed: u64) -> (Vec<Light>, Vec<Expanded>) {
    let (count, pattern) = (params.int("samples") as u32, params.choice::<PointPattern>("pattern"));
    let mut lights = Vec::new();
    let mut expanded = Vec::new();
    for (l, light) in scene.lights.iter().enumerate() {
        let first = lights.len();
        let points = match &light.kind {
            LightKind::Area(area) => emitter_points(scene, area, l, count, pattern, seed),
            _ => Vec::new(),
        };
        lights.extend(points.iter().enumerate().map(|(i, p)| Light {
            name: format!("{} point {i}", light.name),
            // Only its visibility is used: the intensity never reaches the shading.
            kind: LightKind::Point { ws_position: p.ws_position, intensity: glam::Vec3::ONE },
        }));
        expanded.push(Expanded { first, points });
    }
    (lights, expanded)
}

/// One scene light in the light set: its points, the light set's lights from `first` on (one
/// per point, in order); none for a punctual light.
struct Expanded {
    first: usize,
    points: Vec<EmitterPoint>,
}

/// The base technique's row and its parameters for the points (`size`); punctual lights get
/// the base's defaults.
fn base(params: &Params) -> Result<(&'static TechniqueDesc, Params), Error> {
    Ok(match params.choice::<Base>("base") {
        Base::ShadowMap => {
            let size = params.int("size").to_string();
            (&shadow_map::DESC, shadow_map::DESC.parse(&[("size".into(), size)])?)
        }
        Base::ShadowVolume => (&shadow_volume::DESC, shadow_volume::DESC.parse(&[])?),
    })
}

/// Whether the scene has a light the base shadows directly.
fn has_punctual(scene: &Scene) -> bool {
    scene.lights.iter().any(Light::is_punctual)
}

/// The base technique's own scene checks (a shadow-map atlas for all the points must fit), on
/// the light set, before any GPU work; the seed does not change how many points there are.
fn check_scene(params: &Params, scene: &Scene) -> Result<(), String> {
    for light in &scene.lights {
        if let LightKind::Area(area) = &light.kind
            && let a = penumbra_trace::emitter_points::emitter_area(scene, area)
            && (a.is_nan() || a <= 0.0)
        {
            return Err(format!("area light '{}' has no area: there is nowhere to put its points", light.name));
        }
    }
    let (lights, _) = point_lights(scene, params, 0);
    let points = Scene { lights, ..scene.clone() };
    let (desc, base_params) = base(params).map_err(|e| e.to_string())?;
    (desc.check_scene)(&base_params, &points).map_err(|e| {
        format!("samples={} with base={}: {e}", params.int("samples"), crate::params::word(params.choice::<Base>("base")))
    })?;
    if has_punctual(scene) {
        (desc.check_scene)(&desc.parse(&[]).map_err(|e| e.to_string())?, scene)?;
    }
    Ok(())
}

/// `Batch` in combine.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuBatch {
    first_point: u32,
    count: u32,
    first_slot: u32,
    has_previous: u32,
}

/// `EmitterPoint` in common/emitter_points.wgsl (layered_attenuation reads it too).
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub(crate) struct GpuPoint {
    ws_position: [f32; 3],
    _pad0: f32,
    ws_normal: [f32; 3],
    _pad1: f32,
}

impl GpuPoint {
    pub(crate) fn to_gpu(p: &EmitterPoint) -> GpuPoint {
        GpuPoint { ws_position: p.ws_position.to_array(), _pad0: 0.0, ws_normal: p.ws_normal.to_array(), _pad1: 0.0 }
    }
}

/// One combine pass: which of the light set's lights it folds, and its bind group.
struct CombinePass {
    /// The light set's lights whose visibility the base renders before this pass.
    lights: std::ops::Range<usize>,
    /// Writes S_l (the last batch of a light) rather than the running sums.
    resolve: bool,
    /// Writes the sums into this ping-pong texture (when not `resolve`).
    sums_target: usize,
    group: wgpu::BindGroup,
}

struct MultiPoint<'a> {
    /// The base over the points, and over the frame for its punctual lights.
    base: Box<dyn Technique + 'a>,
    punctual: Option<Box<dyn Technique + 'a>>,
    /// What the base technique sees: the frame under the point lights.
    points: FrameResources<'a>,
    /// Per scene light, its combine passes in order.
    passes: Vec<Vec<CombinePass>>,
    accumulate: wgpu::RenderPipeline,
    resolve: wgpu::RenderPipeline,
    /// The running sums (Σ w V, Σ w), ping-pong between batches.
    sums: [wgpu::TextureView; 2],
}

impl<'a> MultiPoint<'a> {
    fn new(params: &Params, setup: &FrameResources<'a>) -> Result<MultiPoint<'a>, Error> {
        let gpu = setup.gpu;
        let (lights, expanded) = point_lights(setup.scene, params, setup.settings.seed);
        let total = lights.len();
        let slots = (total as u32).clamp(1, SLOTS_MAX);
        let (base_desc, base_params) = base(params)?;
        let points = setup.with_lights(base_desc, lights, slots)?;
        base_desc.check(&base_params, points.scene)?;
        let base = gpu.scoped(|| (base_desc.construct)(&base_params, &points))??;
        let punctual = match has_punctual(setup.scene) {
            true => Some(gpu.scoped(|| (base_desc.construct)(&base_desc.parse(&[])?, setup))??),
            false => None,
        };

        let device = &gpu.device;
        let group_layout = layout::bind_group_layout(
            device,
            "multi_point combine",
            &[
                layout::uniform(0, SCREEN),
                layout::storage(1, SCREEN),
                layout::float_texture(2, SCREEN, wgpu::TextureViewDimension::D2Array),
                layout::float_texture(3, SCREEN, wgpu::TextureViewDimension::D2),
            ],
        );
        let module = penumbra_gpu::shader_module(device, "multi_point combine", &setup.bindings.light_source(&source()));
        let groups = [Some(&setup.bindings.frame_layout), Some(&setup.bindings.light_layout), Some(&group_layout)];
        let pipeline = |resolve: bool, format: wgpu::TextureFormat| {
            penumbra_gpu::fullscreen_pipeline(
                device,
                &penumbra_gpu::Fullscreen {
                    label: "multi_point combine",
                    module: &module,
                    fragment: "fs_combine",
                    groups: &groups,
                    targets: &[Some(format.into())],
                    constants: &[("SLOTS", slots as f64), ("RESOLVE", resolve as u8 as f64), crate::frame::light_kinds(setup.scene)],
                },
            )
        };
        const SUMS_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rg32Float;
        let (accumulate, resolve) = (pipeline(false, SUMS_FORMAT), pipeline(true, crate::frame::VISIBILITY_FORMAT));
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING;
        let size = [setup.targets.width, setup.targets.height];
        let sums_textures = ["multi_point sums a", "multi_point sums b"].map(|label| penumbra_gpu::texture_2d(device, label, size, 1, SUMS_FORMAT, usage));
        let sums = [0, 1].map(|i| sums_textures[i].create_view(&Default::default()));

        let gpu_points: Vec<GpuPoint> = expanded
            .iter()
            .flat_map(|e| &e.points)
            .map(GpuPoint::to_gpu)
            .collect();
        let points_buffer = penumbra_gpu::buffer_init(device, "multi_point points", &gpu_points, wgpu::BufferUsages::STORAGE);
        let point_visibility = points.targets.visibility.create_view(&wgpu::TextureViewDescriptor { dimension: Some(wgpu::TextureViewDimension::D2Array), ..Default::default() });
        let mut passes = Vec::with_capacity(expanded.len());
        let mut first_point = 0u32;
        for e in &expanded {
            let mut light_passes = Vec::new();
            let batches: Vec<(usize, usize)> =
                (0..e.points.len()).step_by(slots as usize).map(|start| (start, (start + slots as usize).min(e.points.len()))).collect();
            for (b, &(start, end)) in batches.iter().enumerate() {
                let resolve = b + 1 == batches.len();
                let uniform = GpuBatch {
                    first_point: first_point + start as u32,
                    count: (end - start) as u32,
                    first_slot: ((e.first + start) % slots as usize) as u32,
                    has_previous: (b > 0) as u32,
                };
                let uniform = penumbra_gpu::uniform_buffer(device, "multi_point batch", &uniform);
                // Batch b reads the sums batch b − 1 wrote (into texture (b − 1) mod 2).
                let previous = &sums[(b + 1) % 2];
                let group = layout::bind_group(
                    device,
                    "multi_point combine",
                    &group_layout,
                    &[
                        uniform.as_entire_binding(),
                        points_buffer.as_entire_binding(),
                        wgpu::BindingResource::TextureView(&point_visibility),
                        wgpu::BindingResource::TextureView(previous),
                    ],
                );
                light_passes.push(CombinePass { lights: e.first + start..e.first + end, resolve, sums_target: b % 2, group });
            }
            first_point += e.points.len() as u32;
            passes.push(light_passes);
        }
        Ok(MultiPoint { base, punctual, points, passes, accumulate, resolve, sums })
    }

    /// A frame context over the light set with its own profiler, whose passes are added to
    /// the frame's as one line per group.
    fn run_base(&mut self, ctx: &mut FrameContext<'_>, label: &str, work: impl FnOnce(&mut dyn Technique, &mut FrameContext<'_>) -> Result<(), Error>) -> Result<(), Error> {
        let gpu = ctx.frame.gpu;
        let mut profiler = PassProfiler::new(gpu, 16 * SLOTS_MAX + 16);
        let cpu_gbuffer = OnceCell::new();
        let mut inner = FrameContext { frame: self.points, profiler: &mut profiler, cpu_gbuffer: &cpu_gbuffer, ambient_occlusion: None };
        work(self.base.as_mut(), &mut inner)?;
        let times = profiler.finish(gpu)?;
        // The frame's table gets one line; the base's own passes are there with RUST_LOG=debug.
        for t in &times {
            log::debug!("{label}: {} {:.3} ms", t.label, t.milliseconds);
        }
        let total: f64 = times.iter().map(|t| t.milliseconds).sum();
        let source = times.first().map_or(penumbra_gpu::TimingSource::WallClock, |t| t.source);
        ctx.profiler.add_measured(label, total, source)?;
        Ok(())
    }
}

impl Technique for MultiPoint<'_> {
    /// Per batch, the base technique's passes (one line) and a combine pass; the punctual
    /// lights' base passes fit the frame's eight per light.
    fn extra_timed_passes(&self) -> u32 {
        2 * self.passes.iter().map(|p| p.len() as u32).sum::<u32>() + 1 + self.punctual.as_ref().map_or(0, |p| p.extra_timed_passes())
    }

    fn begin_frame(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        if let Some(punctual) = &mut self.punctual {
            punctual.begin_frame(ctx)?;
        }
        self.run_base(ctx, "multi_point/base_begin", |base, inner| base.begin_frame(inner))
    }

    /// The base learns that the light set's G-buffer (the frame's) holds a translucent layer.
    fn begin_translucent_layer(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        if let Some(punctual) = &mut self.punctual {
            punctual.begin_translucent_layer(ctx)?;
        }
        self.run_base(ctx, "multi_point/base_begin", |base, inner| base.begin_translucent_layer(inner))
    }

    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        if ctx.frame.scene.lights[light_index].is_punctual() {
            let punctual = self.punctual.as_mut().expect("built when the scene has a punctual light");
            return punctual.visibility(ctx, light_index);
        }
        let gpu = ctx.frame.gpu;
        let passes = std::mem::take(&mut self.passes[light_index]);
        let result = (|| {
            for (b, pass) in passes.iter().enumerate() {
                let lights = pass.lights.clone();
                let label = format!("multi_point/{}/light{light_index}/batch{b}", self.points.user.name);
                self.run_base(ctx, &label, |base, inner| lights.clone().try_for_each(|l| base.visibility(inner, l)))?;
                let (pipeline, target) = if pass.resolve {
                    (&self.resolve, &ctx.frame.targets.visibility_layers[light_index])
                } else {
                    (&self.accumulate, &self.sums[pass.sums_target])
                };
                let groups = [Some(&ctx.frame.bindings.frame_group), Some(&ctx.frame.bindings.light_groups[light_index]), Some(&pass.group)];
                ctx.profiler.gpu_pass(gpu, &format!("multi_point/combine/light{light_index}/batch{b}"), |encoder, stamps| {
                    penumbra_gpu::draw_fullscreen(encoder, "multi_point combine", target, pipeline, &groups, stamps)
                })?;
            }
            Ok(())
        })();
        self.passes[light_index] = passes;
        result
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use penumbra_scene::AreaShape;

    #[test]
    fn an_area_light_without_area_is_refused_before_any_gpu_work() {
        let mut scene = penumbra_scene::builtin::by_name("area-light").unwrap();
        let LightKind::Area(area) = &mut scene.lights[0].kind else { panic!("area-light has an area light") };
        let AreaShape::Rect { u_half, .. } = &mut area.shape else { panic!("a rect light") };
        *u_half = glam::Vec3::ZERO;
        let params = DESC.parse(&[]).unwrap();
        let error = DESC.check(&params, &scene).unwrap_err().to_string();
        assert!(error.contains("multi_point") && error.contains("has no area"), "{error}");
    }

    #[test]
    fn every_area_light_becomes_its_points_and_punctual_lights_stay_with_the_frame() {
        let scene = penumbra_scene::builtin::by_name("area-light").unwrap();
        let params = DESC.parse(&[("samples".into(), "9".into())]).unwrap();
        let (lights, expanded) = point_lights(&scene, &params, 1);
        assert_eq!((lights.len(), expanded.len(), expanded[0].points.len()), (9, 1, 9));
        assert!(lights.iter().all(|l| matches!(l.kind, LightKind::Point { .. })));
        let plane_sphere = penumbra_scene::builtin::by_name("plane-sphere").unwrap();
        let (lights, expanded) = point_lights(&plane_sphere, &params, 1);
        assert!(lights.is_empty() && expanded[0].points.is_empty());
    }
}
