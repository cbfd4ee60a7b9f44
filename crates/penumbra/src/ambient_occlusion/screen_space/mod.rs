//! The screen-space methods, `ssao`, `hbao` and `gtao`: AO from what the camera sees, the
//! frame's G-buffer (its exact world-space positions and normals stand in for the depth buffer
//! engines reconstruct them from), so occluders off the screen or hidden behind others do not
//! count, and only those within `ao.radius` do (obscurance, which the reference measures at the
//! same radius).
//!
//! Each is one full-screen pass into an R32Float target at full or half resolution
//! (`ao.resolution`), then the edge-aware filter (filter.wgsl): a separable blur of
//! 2·`ao.blur` + 1 texels each way at that resolution, and at half resolution an edge-aware
//! bilinear upsample into the frame's AO target; with `ao.blur=0` at full resolution the method
//! writes the AO target itself. The per-pixel rotation of the sample pattern (interleaved
//! gradient noise) is what the blur averages out.

use super::{AoDesc, AoMethod, RADIUS_RULE};
use crate::Error;
use crate::params::{ParamDesc, ParamKind, Params, words};
use crate::technique::{FrameContext, FrameResources, MaterialHandling};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;
use penumbra_gpu::wgsl::GpuStruct;
use penumbra_scene::Scene;

/// Which screen-space method a pass runs.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Kind {
    Ssao,
    Hbao,
    Gtao,
}

impl Kind {
    fn name(self) -> &'static str {
        match self {
            Kind::Ssao => "ssao",
            Kind::Hbao => "hbao",
            Kind::Gtao => "gtao",
        }
    }

    fn own_source(self) -> &'static str {
        match self {
            Kind::Ssao => include_str!("ssao.wgsl"),
            Kind::Hbao => include_str!("hbao.wgsl"),
            Kind::Gtao => include_str!("gtao.wgsl"),
        }
    }
}

/// `ao.resolution`: where the method's pass samples.
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
enum Resolution {
    Full,
    Half,
}

/// The G-buffer is their depth buffer: it holds what the camera sees of cut-outs (their holes
/// discarded) and only the opaque surfaces, so a translucent surface occludes nothing.
const SCREEN_MATERIALS: MaterialHandling = MaterialHandling {
    cutouts: "the G-buffer's alpha-tested surfaces: holes see through (exact where visible)",
    translucent: "not occluders: the G-buffer holds the opaque surfaces (a warning names the materials)",
};

const RADIUS: ParamDesc = ParamDesc {
    key: "radius",
    kind: ParamKind::Float { min: 0.0, max: 1e6 },
    default: "1",
    doc: "only occluders nearer than this count, in metres (the screen cannot see farther than its own pixels: the reference at the same radius is its truth)",
};
const RESOLUTION: ParamDesc = ParamDesc {
    key: "resolution",
    kind: ParamKind::Choice(words::<Resolution>()),
    default: "full",
    doc: "full: one AO sample per pixel; half: one per 2×2 block, upsampled edge-aware by the filter (a quarter of the cost)",
};
const BLUR: ParamDesc = ParamDesc {
    key: "blur",
    kind: ParamKind::Int { min: 0, max: 4 },
    default: "2",
    doc: "the edge-aware separable blur's half-width in AO texels (2: 5 each way, which averages the rotation pattern); 0: none (at half resolution the edge-aware upsample alone)",
};

pub const SSAO: AoDesc = AoDesc {
    name: "ssao",
    description: "screen-space AO (Mittring 2007) with normal-oriented hemisphere samples (Bavoil & Sainz 2008) tested against the G-buffer's depth, edge-aware blur",
    params: &[
        ParamDesc { key: "samples", kind: ParamKind::Int { min: 1, max: 256 }, default: "16", doc: "points per pixel in the normal's hemisphere" },
        RADIUS,
        ParamDesc {
            key: "bias",
            kind: ParamKind::Float { min: 0.0, max: 1.0 },
            default: "0.03",
            doc: "depth bias as a fraction of the radius: a sample must lie this far behind the visible surface to count (against self-occlusion on flat surfaces)",
        },
        RESOLUTION,
        BLUR,
    ],
    rules: &[RADIUS_RULE],
    frame_inputs: &[],
    traces_rays: false,
    materials: SCREEN_MATERIALS,
    shaders: || shaders(Kind::Ssao),
    construct: Some(|params, setup, scene| Ok(Box::new(ScreenSpaceAo::new(Kind::Ssao, params, setup, scene)?))),
};

const DIRECTIONS: ParamDesc = ParamDesc { key: "directions", kind: ParamKind::Int { min: 1, max: 32 }, default: "8", doc: "slices (gtao) or screen directions (hbao) per pixel, rotated per pixel" };
const STEPS: ParamDesc = ParamDesc { key: "steps", kind: ParamKind::Int { min: 1, max: 64 }, default: "6", doc: "depth-buffer samples along each direction (each side of a slice)" };

pub const HBAO: AoDesc = AoDesc {
    name: "hbao",
    description: "horizon-based AO (Bavoil, Sainz & Dimitrov 2008): horizons marched in screen directions, 1 − mean (sin h − sin t) with per-sample attenuation, edge-aware blur",
    params: &[
        DIRECTIONS,
        STEPS,
        RADIUS,
        ParamDesc { key: "bias", kind: ParamKind::Float { min: 0.0, max: 1.5 }, default: "0.1", doc: "the angle bias in radians added to the tangent's elevation (against self-occlusion of tessellated surfaces)" },
        RESOLUTION,
        BLUR,
    ],
    rules: &[RADIUS_RULE],
    frame_inputs: &[],
    traces_rays: false,
    materials: SCREEN_MATERIALS,
    shaders: || shaders(Kind::Hbao),
    construct: Some(|params, setup, scene| Ok(Box::new(ScreenSpaceAo::new(Kind::Hbao, params, setup, scene)?))),
};

pub const GTAO: AoDesc = AoDesc {
    name: "gtao",
    description: "ground-truth-based AO (Jimenez, Wu, Pesce & Jarabo 2016): cosine-weighted horizon integral per slice in closed form; bitmask=true: visibility bitmask (Therrien, Levesque & Gilet 2023) for thin occluders; edge-aware blur",
    params: &[
        // One slice a pixel: the blur averages its window's 25 rotations, and one slice of 8
        // steps was as exact as 4 of 6 (a third of the samples) on six built-in scenes at 640
        // pixels wide, half resolution, radius 0.5 (RMSE 0.029–0.048, cornell 0.10 against
        // 0.13): the steps find the occluders, more slices only average noise the blur averages.
        ParamDesc { default: "1", ..DIRECTIONS },
        ParamDesc { default: "8", ..STEPS },
        RADIUS,
        ParamDesc {
            key: "falloff",
            kind: ParamKind::Float { min: 0.0, max: 1.0 },
            default: "1",
            doc: "occluders count fully nearer than this fraction of the radius, then less, linearly, to none at the radius (1: a hard cut, the reference's obscurance; XeGTAO's 0.6 trades bias for softer edges)",
        },
        ParamDesc { key: "bitmask", kind: ParamKind::Bool, default: "false", doc: "32-sector visibility bitmask per slice instead of two horizons: light passes behind occluders thinner than `thickness`" },
        ParamDesc { key: "thickness", kind: ParamKind::Float { min: 0.0, max: 100.0 }, default: "0.25", doc: "bitmask=true: the thickness assumed behind every visible surface, as a fraction of the radius" },
        RESOLUTION,
        BLUR,
    ],
    rules: &[RADIUS_RULE],
    frame_inputs: &[],
    traces_rays: false,
    materials: SCREEN_MATERIALS,
    shaders: || shaders(Kind::Gtao),
    construct: Some(|params, setup, scene| Ok(Box::new(ScreenSpaceAo::new(Kind::Gtao, params, setup, scene)?))),
};

penumbra_gpu::gpu_struct! {
    /// `AoScreen`, common.wgsl's uniform: the camera's axes, the method's parameters.
    struct GpuAoScreen as "AoScreen" {
        ws_right: [f32; 3],
        radius: f32,
        ws_up: [f32; 3],
        /// The fraction of the radius where occluders start to count less.
        falloff: f32,
        /// The camera's forward axis (the view vector of an orthographic camera is −it).
        ws_forward: [f32; 3],
        /// ssao: a fraction of the radius; hbao: radians.
        bias: f32,
        directions: u32,
        steps: u32,
        samples: u32,
        /// 1 at full resolution, 2 at half.
        scale: u32,
        /// gtao bitmask: a fraction of the radius.
        thickness: f32,
        /// The filter's half-width in AO texels.
        blur: u32,
        /// Pixels a metre parallel to the image plane covers at unit depth along the camera's
        /// axis (perspective), or anywhere (orthographic).
        pixels_per_metre: f32,
        _pad: u32,
    }
}

/// A module of common.wgsl and `own` (a method's file, the filter's or the surfaces pass's).
fn module_source(own: &str) -> String {
    crate::shaders::screen_space_source(&[GpuAoScreen::wgsl().as_str(), include_str!("common.wgsl"), own].join("\n"))
}

fn source(kind: Kind) -> String {
    module_source(kind.own_source())
}

fn filter_source() -> String {
    module_source(include_str!("filter.wgsl"))
}

fn surfaces_source() -> String {
    module_source(include_str!("surfaces.wgsl"))
}

fn shaders(kind: Kind) -> Vec<(&'static str, String)> {
    let name = match kind {
        Kind::Ssao => "ambient_occlusion/ssao",
        Kind::Hbao => "ambient_occlusion/hbao",
        Kind::Gtao => "ambient_occlusion/gtao",
    };
    let mut all = vec![(name, source(kind))];
    if kind == Kind::Gtao {
        // The surfaces pass and the filter are the same modules for all three; validated once.
        all.push(("ambient_occlusion/surfaces", surfaces_source()));
        all.push(("ambient_occlusion/filter", filter_source()));
    }
    all
}

struct ScreenSpaceAo {
    kind: Kind,
    /// surfaces.wgsl: the texture of the surfaces the method's samples meet.
    surfaces: ScreenPass,
    pipeline: wgpu::RenderPipeline,
    group: wgpu::BindGroup,
    /// Where the method's pass writes: the AO target itself, or the filter's input.
    target: wgpu::TextureView,
    /// The filter's passes in order (none where the method writes the AO target itself).
    filter: Vec<ScreenPass>,
}

/// One full-screen pass besides the method's own: its entry point's pipeline, its inputs
/// (group 1) and its target.
struct ScreenPass {
    label: &'static str,
    pipeline: wgpu::RenderPipeline,
    group: wgpu::BindGroup,
    target: wgpu::TextureView,
}

impl ScreenPass {
    /// Entry point `fragment` of `module` (`entry`: label, module, fragment) over group 0, the
    /// frame's, and group 1 of `layout` bound to `resources` in binding order, into `target`
    /// of its format.
    fn new(
        setup: &FrameResources<'_>,
        (label, module, fragment): (&'static str, &wgpu::ShaderModule, &str),
        layout: &wgpu::BindGroupLayout,
        resources: &[wgpu::BindingResource<'_>],
        (target, format): (&wgpu::TextureView, wgpu::TextureFormat),
    ) -> ScreenPass {
        let device = &setup.gpu.device;
        let pipeline = penumbra_gpu::fullscreen_pipeline(
            device,
            &penumbra_gpu::Fullscreen {
                label,
                module,
                fragment,
                groups: &[Some(&setup.bindings.frame_layout), Some(layout)],
                targets: &[Some(format.into())],
                constants: &[crate::frame::light_kinds(setup.scene)],
            },
        );
        let group = layout::bind_group(device, label, layout, resources);
        ScreenPass { label, pipeline, group, target: target.clone() }
    }
}

impl ScreenSpaceAo {
    fn new(kind: Kind, params: &Params, setup: &FrameResources<'_>, scene: &Scene) -> Result<ScreenSpaceAo, Error> {
        let (gpu, targets) = (setup.gpu, setup.targets);
        let device = &gpu.device;
        warn_translucent(kind, scene);
        let int = |key: &str| if params.declares(key) { params.int(key) as u32 } else { 0 };
        let float = |key: &str| if params.declares(key) { params.float(key) as f32 } else { 0.0 };
        let scale = match params.choice::<Resolution>("resolution") {
            Resolution::Full => 1,
            Resolution::Half => 2,
        };
        let blur = params.int("blur") as u32;
        let world_from_camera = setup.view.camera_from_world.inverse();
        let axis = |v: glam::Vec3| world_from_camera.transform_vector3(v).normalize().to_array();
        let uniform = GpuAoScreen {
            ws_right: axis(glam::Vec3::X),
            radius: params.float("radius") as f32,
            ws_up: axis(glam::Vec3::Y),
            // ssao's range check and hbao's own attenuation need no parameter: a smooth range
            // check from half the radius (ssao), the paper's W(r) (hbao).
            falloff: if kind == Kind::Gtao { float("falloff") } else { 0.5 },
            ws_forward: setup.view.ws_forward.normalize().to_array(),
            bias: float("bias"),
            directions: int("directions"),
            steps: int("steps"),
            samples: int("samples"),
            scale,
            thickness: float("thickness"),
            blur,
            pixels_per_metre: pixels_per_metre(setup.view, targets.height),
            _pad: 0,
        };
        let uniform = penumbra_gpu::uniform_buffer(device, "screen-space AO", &uniform);
        let b = setup.bindings;
        let light_kinds = crate::frame::light_kinds(setup.scene);
        let ao_format = crate::frame::VISIBILITY_FORMAT;
        let size = [targets.width.div_ceil(scale), targets.height.div_ceil(scale)];
        let surfaces_format = wgpu::TextureFormat::Rgba32Uint;
        let surfaces_target = penumbra_gpu::render_target(device, "screen-space AO: surfaces", size, surfaces_format);
        let uniform_layout = layout::bind_group_layout(device, "screen-space AO surfaces group 1", &[layout::uniform(0, SCREEN)]);
        let surfaces_module = penumbra_gpu::shader_module(device, "ambient_occlusion/surfaces", &surfaces_source());
        let surfaces = ScreenPass::new(
            setup,
            ("ambient_occlusion/surfaces", &surfaces_module, "fs_surfaces"),
            &uniform_layout,
            &[uniform.as_entire_binding()],
            (&surfaces_target, surfaces_format),
        );
        let method_layout = layout::bind_group_layout(device, "screen-space AO group 1", &[layout::uniform(0, SCREEN), layout::uint_texture(1, SCREEN)]);
        let module = penumbra_gpu::shader_module(device, kind.name(), &source(kind));
        let bitmask = kind == Kind::Gtao && params.flag("bitmask");
        let pipeline = penumbra_gpu::fullscreen_pipeline(
            device,
            &penumbra_gpu::Fullscreen {
                label: kind.name(),
                module: &module,
                fragment: match kind {
                    Kind::Ssao => "fs_ssao",
                    Kind::Hbao => "fs_hbao",
                    Kind::Gtao => "fs_gtao",
                },
                groups: &[Some(&b.frame_layout), Some(&method_layout)],
                targets: &[Some(ao_format.into())],
                constants: &if kind == Kind::Gtao { vec![light_kinds, ("BITMASK", bitmask as u32 as f64)] } else { vec![light_kinds] },
            },
        );
        let group = layout::bind_group(
            device,
            "screen-space AO group 1",
            &method_layout,
            &[uniform.as_entire_binding(), wgpu::BindingResource::TextureView(&surfaces_target)],
        );
        let direct = scale == 1 && blur == 0;
        let (target, filter) = if direct {
            (targets.ambient_occlusion_view.clone(), Vec::new())
        } else {
            let noisy = penumbra_gpu::render_target(device, "screen-space AO: noisy", size, ao_format);
            let filter_layout = layout::bind_group_layout(
                device,
                "AO filter group 1",
                &[layout::uniform(0, SCREEN), layout::uint_texture(1, SCREEN), layout::float_texture(2, SCREEN, wgpu::TextureViewDimension::D2)],
            );
            let filter_module = penumbra_gpu::shader_module(device, "ambient_occlusion/filter", &filter_source());
            let pass = |label: &'static str, fragment: &str, input: &wgpu::TextureView, target: &wgpu::TextureView| {
                let resources = [uniform.as_entire_binding(), wgpu::BindingResource::TextureView(&surfaces_target), wgpu::BindingResource::TextureView(input)];
                ScreenPass::new(setup, (label, &filter_module, fragment), &filter_layout, &resources, (target, ao_format))
            };
            let ao_target = &targets.ambient_occlusion_view;
            let mut passes = Vec::new();
            if blur > 0 {
                let across = penumbra_gpu::render_target(device, "screen-space AO: blurred across", size, ao_format);
                passes.push(pass("ambient_occlusion/blur_x", "fs_blur_x", &noisy, &across));
                // At half resolution the blurred AO goes back into the noisy target for the upsample.
                passes.push(pass("ambient_occlusion/blur_y", "fs_blur_y", &across, if scale == 1 { ao_target } else { &noisy }));
            }
            if scale > 1 {
                passes.push(pass("ambient_occlusion/upsample", "fs_upsample", &noisy, ao_target));
            }
            (noisy, passes)
        };
        Ok(ScreenSpaceAo { kind, surfaces, pipeline, group, target, filter })
    }
}

/// The screen's pixels per metre at unit depth along the camera's axis (perspective) or at any
/// depth (orthographic), measured through the frame's projection: the vertical pixel distance
/// between two points a metre apart along the camera's up axis.
fn pixels_per_metre(view: &crate::frame::View, height: u32) -> f32 {
    let world_from_camera = view.camera_from_world.inverse();
    let at = |camera_point: glam::Vec3| {
        let clip = view.clip_from_world * world_from_camera.transform_point3(camera_point).extend(1.0);
        0.5 * (clip.y / clip.w) * height as f32
    };
    // One metre in front of the eye (the camera looks along −z).
    (at(glam::Vec3::new(0.0, 1.0, -1.0)) - at(glam::Vec3::new(0.0, 0.0, -1.0))).abs()
}

/// The one warning a screen-space method gives for a scene with translucent surfaces, naming
/// their materials: they occlude nothing here (the reference and ray_traced let 1 − alpha through).
fn warn_translucent(kind: Kind, scene: &Scene) {
    let mut names: Vec<&str> = scene
        .meshes
        .iter()
        .filter_map(|m| scene.materials.get(m.material))
        .filter(|mat| mat.coverage(&scene.images) == penumbra_scene::Coverage::Translucent)
        .map(|mat| mat.name.as_str())
        .collect();
    names.sort_unstable();
    names.dedup();
    if !names.is_empty() {
        log::warn!("{}: translucent materials ({}) occlude nothing in screen-space ambient occlusion (the G-buffer holds the opaque surfaces)", kind.name(), names.join(", "));
    }
}

impl AoMethod for ScreenSpaceAo {
    fn occlusion(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        let frame = ctx.frame;
        let label = format!("ambient_occlusion/{}", self.kind.name());
        let surfaces = &self.surfaces;
        ctx.profiler.gpu_pass(frame.gpu, surfaces.label, |encoder, stamps| {
            penumbra_gpu::draw_fullscreen(encoder, surfaces.label, &surfaces.target, &surfaces.pipeline, &[Some(&frame.bindings.frame_group), Some(&surfaces.group)], stamps);
        })?;
        ctx.profiler.gpu_pass(frame.gpu, &label, |encoder, stamps| {
            penumbra_gpu::draw_fullscreen(encoder, &label, &self.target, &self.pipeline, &[Some(&frame.bindings.frame_group), Some(&self.group)], stamps);
        })?;
        for pass in &self.filter {
            ctx.profiler.gpu_pass(frame.gpu, pass.label, |encoder, stamps| {
                penumbra_gpu::draw_fullscreen(encoder, pass.label, &pass.target, &pass.pipeline, &[Some(&frame.bindings.frame_group), Some(&pass.group)], stamps);
            })?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_uniform_has_its_wgsl_layout() {
        assert_eq!(penumbra_gpu::wgsl::check_layout::<super::GpuAoScreen>(), Ok(()));
    }
}
