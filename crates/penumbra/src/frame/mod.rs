//! The frame: G-buffer and camera depth-stencil → per light S_l (the technique) → shading →
//! readback.
//!
//! ```text
//! scene ─► gbuffer pass (position, normal, albedo + mesh id, emission; camera depth-stencil)
//!       ─► ambient occlusion: AO(x), the S of the ambient sky (the frame's AO method; 1 without)
//!       ─► for each light l: technique.visibility ─► S_l (layer l of an R32Float array)
//!       ─► shade pass: L = emission + Σ_l S_l · ρ/π · E_l + ρ · A · AO
//!       ─► readback: S_l with its local term (facing.rs), radiance, positions, normals, depth
//! ```

pub mod camera;
mod facing;
mod gbuffer;
pub mod images;
mod light_set;
mod shade;
mod targets;
pub mod translucent;

pub use camera::{View, image_size};
pub use images::{CpuGbuffer, FrameImages};
pub use gbuffer::VERTEX_ATTRIBUTES;
pub use light_set::LightSet;
pub use penumbra_scene::terminator::Terminator;
pub use targets::{CameraDepthStencil, FrameBindings, FrameTargets, LightBinding};

use crate::Error;
use crate::ambient_occlusion::{AO_TIMED_PASSES, BuiltAo};
use crate::gpu_scene::GpuScene;
use crate::technique::{BuiltTechnique, DebugImage, FrameAo, FrameContext, FrameResources, FrameUser, ReplacedOutputs, TechniqueDesc};
use bytemuck::{Pod, Zeroable};
use penumbra_gpu::layout::pipeline_layout;
use penumbra_gpu::wgpu;
use penumbra_gpu::{GpuContext, PassProfiler, PassTime};
use penumbra_scene::Scene;
use std::cell::OnceCell;
use std::sync::atomic::{AtomicBool, Ordering};

pub const GBUFFER_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;
pub const VISIBILITY_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::R32Float;

/// `surface_on_plane` (common/frame.wgsl): a G-buffer point lies on a plane when it is this
/// close to it relative to its largest coordinate (2⁻¹⁵: a few hundred ulps of the
/// interpolated position, far below any two surfaces of one mesh).
pub const PLANE_TOLERANCE: f32 = 1.0 / 32768.0;
pub const RADIANCE_FORMAT: wgpu::TextureFormat = wgpu::TextureFormat::Rgba32Float;

/// `Frame` in common/frame_uniform.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuFrame {
    pub clip_from_world: [[f32; 4]; 4],
    pub ws_camera: [f32; 3],
    /// 1 for a perspective camera, 0 for an orthographic one.
    pub perspective: u32,
    pub ambient: [f32; 3],
    pub light_count: u32,
    pub width: u32,
    pub height: u32,
    pub _pad: [u32; 2],
}

impl GpuFrame {
    fn to_gpu(view: &View, scene: &Scene, settings: &FrameSettings) -> GpuFrame {
        GpuFrame {
            clip_from_world: view.clip_from_world.to_cols_array_2d(),
            ws_camera: view.ws_eye.to_array(),
            perspective: view.perspective as u32,
            ambient: scene.ambient.to_array(),
            light_count: scene.lights.len() as u32,
            width: settings.width,
            height: settings.height,
            _pad: [0; 2],
        }
    }
}

/// The `LIGHT_KINDS` override of common/lights.wgsl for `scene`, for every pipeline built from a
/// `shaders::screen_space_source` module: only the scene's light kinds are compiled.
pub fn light_kinds(scene: &Scene) -> (&'static str, f64) {
    ("LIGHT_KINDS", crate::gpu_scene::light_kind_mask(scene) as f64)
}

/// A full-screen pass that writes one light's S_l: groups 0 (frame), 1 (light) and, when
/// given, 2 (the technique's), the fragment entry point `fragment` of `source` (composed by
/// `shaders::screen_space_source`) with the WGSL `override` constants that pick the technique's
/// variant, and the scene's `LIGHT_KINDS`; with `blend`, its output is blended into S_l (a
/// translucent shadow's factor multiplied in) instead of replacing it.
pub fn visibility_pipeline(
    setup: &FrameResources<'_>,
    label: &str,
    source: &str,
    fragment: &str,
    technique_layout: Option<&wgpu::BindGroupLayout>,
    constants: &[(&str, f64)],
    blend: Option<wgpu::BlendState>,
) -> wgpu::RenderPipeline {
    let module = penumbra_gpu::shader_module(&setup.gpu.device, label, &setup.bindings.light_source(source));
    let groups = [Some(&setup.bindings.frame_layout), Some(&setup.bindings.light_layout), technique_layout];
    let groups = if technique_layout.is_some() { &groups[..] } else { &groups[..2] };
    let constants: Vec<(&str, f64)> = constants.iter().copied().chain([light_kinds(setup.scene)]).collect();
    let targets = [Some(wgpu::ColorTargetState { format: VISIBILITY_FORMAT, blend, write_mask: wgpu::ColorWrites::ALL })];
    penumbra_gpu::fullscreen_pipeline(&setup.gpu.device, &penumbra_gpu::Fullscreen { label, module: &module, fragment, groups, targets: &targets, constants: &constants })
}

/// A pass that draws a technique's own triangles (or lines) onto the frame's surfaces: its
/// fragments keep only the pixels whose G-buffer surface they lie on (`surface_on_plane` in
/// frame.wgsl), so it has no depth buffer and culls nothing. Groups 0 (frame) and 2 (the
/// technique's); area_subdivision's shadow polygons, light_map's charts and radiosity's elements.
/// `module` is composed by `shaders::screen_space_source`.
pub struct SurfacePass<'a> {
    pub label: &'a str,
    pub module: &'a wgpu::ShaderModule,
    pub vertex: &'a str,
    pub fragment: &'a str,
    pub buffers: &'a [Option<wgpu::VertexBufferLayout<'a>>],
    pub topology: wgpu::PrimitiveTopology,
    pub format: wgpu::TextureFormat,
    pub technique_layout: &'a wgpu::BindGroupLayout,
}

pub fn surface_pipeline(setup: &FrameResources<'_>, pass: &SurfacePass<'_>) -> wgpu::RenderPipeline {
    surface_pipeline_blended(setup, pass, None)
}

/// [`surface_pipeline`] blending its output into the target by `blend` (area_subdivision's
/// translucent shadow polygons multiplied into S_l).
pub fn surface_pipeline_blended(setup: &FrameResources<'_>, pass: &SurfacePass<'_>, blend: Option<wgpu::BlendState>) -> wgpu::RenderPipeline {
    let device = &setup.gpu.device;
    let layout = pipeline_layout(device, pass.label, &[Some(&setup.bindings.frame_layout), None, Some(pass.technique_layout)]);
    let targets = [Some(wgpu::ColorTargetState { format: pass.format, blend, write_mask: wgpu::ColorWrites::ALL })];
    // Its module is a screen-space one, so it takes the scene's LIGHT_KINDS like every other.
    let constants = [light_kinds(setup.scene)];
    let options = || wgpu::PipelineCompilationOptions { constants: &constants, ..Default::default() };
    device.create_render_pipeline(&wgpu::RenderPipelineDescriptor {
        label: Some(pass.label),
        layout: Some(&layout),
        vertex: wgpu::VertexState { module: pass.module, entry_point: Some(pass.vertex), compilation_options: options(), buffers: pass.buffers },
        primitive: wgpu::PrimitiveState { topology: pass.topology, cull_mode: None, ..Default::default() },
        depth_stencil: None,
        multisample: Default::default(),
        fragment: Some(wgpu::FragmentState { module: pass.module, entry_point: Some(pass.fragment), compilation_options: options(), targets: &targets }),
        multiview_mask: None,
        cache: None,
    })
}

/// The pipeline layout of a technique pass with the frame's groups 0 and 1 and its own group 2.
pub fn technique_pipeline_layout(setup: &FrameResources<'_>, label: &str, technique_layout: &wgpu::BindGroupLayout) -> wgpu::PipelineLayout {
    let b = setup.bindings;
    pipeline_layout(&setup.gpu.device, label, &[Some(&b.frame_layout), Some(&b.light_layout), Some(technique_layout)])
}

/// What a render needs besides the scene and the technique.
#[derive(Clone, Debug)]
pub struct FrameSettings {
    pub width: u32,
    pub height: u32,
    /// Index into `scene.cameras`; the scene must have at least one camera (the CLI adds an
    /// automatic framing when a file has none).
    pub camera: usize,
    /// Samples per pixel for techniques that sample (the reference tracer).
    pub spp: u32,
    /// Seed for sampling techniques: the same seed gives the same image.
    pub seed: u64,
    /// Where shadows are decided: at the surface point the vertex normals describe (Hanika
    /// 2021; the G-buffer's shadow offset, gbuffer.rs), or at the triangle itself.
    pub terminator: Terminator,
}

/// Everything that lives for as long as one scene is rendered at one size, so that bench
/// frames repeat only the passes.
pub struct Renderer<'a> {
    pub gpu: &'a GpuContext,
    pub scene: &'a Scene,
    pub settings: FrameSettings,
    pub view: View,
    pub gpu_scene: GpuScene,
    pub targets: FrameTargets,
    pub bindings: FrameBindings,
    gbuffer: gbuffer::GbufferPass,
    shade: shade::ShadePass,
    /// Translucent surfaces over the shaded frame; None when the scene has none.
    translucent: Option<translucent::TranslucentPass>,
    /// Light sets techniques made over this frame ([`FrameResources::with_lights`]), kept for
    /// as long as the renderer so that the techniques built over them can borrow them.
    light_sets: elsa::sync::FrozenVec<Box<LightSet>>,
    /// Whether the AO target holds a method's AO rather than 1: a frame without a method
    /// clears it first. (The methods themselves live beside the techniques, as
    /// [`BuiltAo`]s handed to [`Renderer::render_with`]: held here, behind a lock, they would
    /// make the renderer invariant in its lifetime, which the Python module's self-referential
    /// cells cannot hold.)
    ambient_occlusion_written: AtomicBool,
}

impl<'a> Renderer<'a> {
    pub fn new(gpu: &'a GpuContext, scene: &'a Scene, settings: &FrameSettings) -> Result<Renderer<'a>, Error> {
        gpu.check_image_size(settings.width, settings.height)?;
        let camera = scene.cameras.get(settings.camera).ok_or(Error::NoCamera)?;
        let view = View::new(camera, settings.width as f32 / settings.height as f32);
        gpu.scoped_as("uploading the scene and making the frame's targets", || {
            let gpu_scene = GpuScene::upload(gpu, scene);
            let targets = FrameTargets::new(gpu, settings.width, settings.height, scene.lights.len());
            // Uploaded once; group 0 of every pass binds it.
            let frame_uniform = penumbra_gpu::uniform_buffer(&gpu.device, "frame uniform", &GpuFrame::to_gpu(&view, scene, settings));
            let bindings = FrameBindings::new(gpu, &gpu_scene, &targets, &frame_uniform, LightBinding::Uniform);
            let gbuffer = gbuffer::GbufferPass::new(gpu, &gpu_scene, &frame_uniform, targets.depth_stencil.format, settings.terminator);
            let shade = shade::ShadePass::new(gpu, scene, &gpu_scene, &bindings, &targets);
            let translucent = translucent::TranslucentPass::new(gpu, &gpu_scene, &gbuffer, &targets, &bindings);
            // What the frame honours, which techniques read: the G-buffer may fall back to raw.
            let settings = FrameSettings { terminator: gbuffer.terminator, ..settings.clone() };
            clear_ambient_occlusion(gpu, &targets);
            let ambient_occlusion_written = AtomicBool::new(false);
            Renderer { gpu, scene, settings, view, gpu_scene, targets, bindings, gbuffer, shade, translucent, light_sets: elsa::sync::FrozenVec::new(), ambient_occlusion_written }
        })
        .map_err(Error::from)
    }

    /// Builds ambient-occlusion method `name` with `assignments` (keys without `ao.`) for this
    /// renderer, for [`Renderer::render_with`]. A method without an ambient term to shadow
    /// warns (its AOV still shows AO).
    pub fn build_ambient_occlusion(&self, name: &str, assignments: &[(String, String)]) -> Result<BuiltAo<'a>, Error> {
        let desc = crate::ambient_occlusion::find(name)?;
        let params = desc.parse(assignments)?;
        let method = match desc.construct {
            None => None,
            Some(construct) => {
                if self.scene.ambient == glam::Vec3::ZERO {
                    log::warn!("ambient occlusion '{name}': the scene has no ambient light (--ambient), so AO shadows nothing; it is still computed for its AOV");
                }
                let setup = self.resources_for(desc.user());
                Some(self.gpu.scoped_as(&format!("building ambient occlusion {name}"), || construct(&params, &setup, self.scene))??)
            }
        };
        Ok(BuiltAo { desc, params, method })
    }

    /// Runs the ambient-occlusion method (if any) over the G-buffer as it is now (the opaque
    /// frame or a translucent layer); returns the frame's AO as the technique then sees it
    /// (`values` holds it on the CPU already where the method computed it there), `None`
    /// without a method.
    fn run_ambient_occlusion<'v>(&self, ao: &mut BuiltAo<'_>, profiler: &mut PassProfiler, cpu_gbuffer: &OnceCell<CpuGbuffer>, values: &'v OnceCell<Vec<f32>>) -> Result<Option<FrameAo<'v>>, Error> {
        let (desc, truth) = (ao.desc, ao.truth(self.settings.seed));
        let Some(method) = ao.method.as_mut() else { return Ok(None) };
        let frame_ao = FrameAo { values, truth };
        let mut ctx = FrameContext { frame: self.resources_for(desc.user()), profiler, cpu_gbuffer, ambient_occlusion: Some(frame_ao) };
        method.occlusion(&mut ctx)?;
        Ok(Some(frame_ao))
    }

    /// What technique `desc` sees of this renderer.
    pub(crate) fn resources(&self, desc: &'static TechniqueDesc) -> FrameResources<'_> {
        self.resources_for(desc.user())
    }

    /// What `user` (a technique or an ambient-occlusion method) sees of this renderer.
    fn resources_for(&self, user: FrameUser) -> FrameResources<'_> {
        FrameResources {
            gpu: self.gpu,
            scene: self.scene,
            settings: &self.settings,
            view: &self.view,
            gpu_scene: &self.gpu_scene,
            targets: &self.targets,
            bindings: &self.bindings,
            light_sets: &self.light_sets,
            user,
        }
    }

    /// What technique `desc` sees of this renderer during one frame.
    fn context<'b>(
        &'b self,
        desc: &'static TechniqueDesc,
        profiler: &'b mut PassProfiler,
        cpu_gbuffer: &'b OnceCell<CpuGbuffer>,
        ambient_occlusion: Option<FrameAo<'b>>,
    ) -> FrameContext<'b> {
        FrameContext { frame: self.resources(desc), profiler, cpu_gbuffer, ambient_occlusion }
    }

    /// Renders one frame with `technique`, without ambient occlusion (AO = 1).
    pub fn render(&self, technique: &mut BuiltTechnique<'_>) -> Result<RenderedFrame, Error> {
        self.render_with(technique, &mut BuiltAo::none())
    }

    /// Renders one frame with `technique` and ambient-occlusion method `ao` (built by
    /// [`Renderer::build_ambient_occlusion`] for this renderer).
    pub fn render_with(&self, technique: &mut BuiltTechnique<'_>, ao: &mut BuiltAo<'_>) -> Result<RenderedFrame, Error> {
        let gpu = self.gpu;
        let lights = self.scene.lights.len();
        if !ao.is_active() && self.ambient_occlusion_written.swap(false, Ordering::Relaxed) {
            clear_ambient_occlusion(gpu, &self.targets);
        }
        let ao_passes = ao.method.as_ref().map_or(0, |m| AO_TIMED_PASSES + m.extra_timed_passes());
        let per_frame = 8 * lights as u32 + technique.technique.extra_timed_passes() + ao_passes;
        let layers = if self.translucent.is_some() { translucent::MAX_LAYERS * (3 + per_frame) + 1 } else { 0 };
        let mut profiler = PassProfiler::new(gpu, 4 + per_frame + 8 + layers);
        let cpu_gbuffer = OnceCell::new();
        let ao_values = OnceCell::new();
        let result: Result<Option<ReplacedOutputs>, Error> = gpu.scoped_as(&format!("a frame of {}", technique.desc.name), || {
            profiler.gpu_pass(gpu, "gbuffer", |encoder, stamps| self.gbuffer.record(encoder, &self.gpu_scene, &self.targets, stamps))?;
            if lights == 0 {
                // Keep the shading inputs defined even with nothing to shade.
                profiler.gpu_pass(gpu, "visibility/clear", |encoder, stamps| {
                    penumbra_gpu::color_pass(encoder, "clear S_l", &self.targets.visibility_layers[0], wgpu::Color::WHITE, stamps);
                })?;
            }
            let frame_ao = self.run_ambient_occlusion(ao, &mut profiler, &cpu_gbuffer, &ao_values)?;
            self.ambient_occlusion_written.fetch_or(frame_ao.is_some(), Ordering::Relaxed);
            let mut ctx = self.context(technique.desc, &mut profiler, &cpu_gbuffer, frame_ao);
            technique.technique.begin_frame(&mut ctx)?;
            for light_index in 0..lights {
                technique.technique.visibility(&mut ctx, light_index)?;
            }
            profiler.gpu_pass(gpu, "shade", |encoder, stamps| self.shade.record(encoder, &self.bindings, stamps))?;
            let mut replaced = technique.technique.replaced_outputs();
            if let Some(pass) = &self.translucent
                && !technique.technique.traces_own_surfaces()
            {
                let layers = self.render_translucent(pass, technique, ao, &mut profiler)?;
                // A radiance of the technique's own (the reference's, radiosity's) goes under
                // the layers here, on the CPU.
                if let Some(replaced) = replaced.as_mut()
                    && layers > 0
                {
                    for (radiance, [r, g, b, t]) in replaced.radiance.iter_mut().zip(pass.read_accumulated(gpu, layers)?) {
                        *radiance = glam::Vec3::new(r, g, b) + t * *radiance;
                    }
                }
            }
            Ok(replaced)
        })?;
        let replaced = result?;
        // The opaque frame's AO where it is on the CPU already (a CPU method's, or the one the
        // technique read back), so that `read_images` does not read it back again.
        let ambient_occlusion = ao.is_active().then(|| ao_values.into_inner());
        Ok(RenderedFrame { timings: profiler.finish(gpu)?, replaced, ambient_occlusion })
    }

    /// Peels, shadows, shades and composites the translucent layers over the shaded opaque
    /// frame (translucent.rs), then puts the opaque frame's buffers back; returns how many
    /// layers held a surface.
    fn render_translucent(&self, pass: &translucent::TranslucentPass, technique: &mut BuiltTechnique<'_>, ao: &mut BuiltAo<'_>, profiler: &mut PassProfiler) -> Result<u32, Error> {
        let gpu = self.gpu;
        let mut layers = 0;
        while layers < translucent::MAX_LAYERS {
            let layer = layers;
            profiler.gpu_pass(gpu, &format!("translucent/peel{layer}"), |encoder, stamps| {
                if layer == 0 {
                    pass.save(encoder, &self.targets);
                }
                pass.record_peel(encoder, &self.gpu_scene, &self.gbuffer, &self.targets, layer, stamps);
            })?;
            if pass.peeled_samples(gpu)? == 0 {
                break;
            }
            profiler.set_prefix(&format!("translucent{layer}/"));
            let cpu_gbuffer = OnceCell::new();
            let ao_values = OnceCell::new();
            let frame_ao = self.run_ambient_occlusion(ao, profiler, &cpu_gbuffer, &ao_values)?;
            let mut ctx = self.context(technique.desc, profiler, &cpu_gbuffer, frame_ao);
            technique.technique.begin_translucent_layer(&mut ctx)?;
            // The lights back and forth, layer after layer (the opaque frame went forward): a
            // technique that keeps the last light's maps (shadow_map's one atlas) starts each
            // layer with the light it holds, drawing one light's maps fewer per layer.
            let lights = self.scene.lights.len();
            for k in 0..lights {
                let light_index = if layer % 2 == 0 { lights - 1 - k } else { k };
                technique.technique.visibility(&mut ctx, light_index)?;
            }
            profiler.set_prefix("");
            profiler.gpu_pass(gpu, &format!("translucent/shade{layer}"), |encoder, stamps| self.shade.record(encoder, &self.bindings, stamps))?;
            profiler.gpu_pass(gpu, &format!("translucent/composite{layer}"), |encoder, stamps| {
                pass.record_composite(encoder, &self.bindings, &self.targets, layer, stamps);
            })?;
            layers += 1;
        }
        profiler.gpu_pass(gpu, "translucent/finish", |encoder, stamps| pass.record_finish(encoder, &self.bindings, &self.targets, layers, stamps))?;
        Ok(layers)
    }

    /// Renders `technique`'s debug AOVs (names from its row's `debug_aovs`) for the frame it
    /// last rendered with [`Renderer::render`]; their passes are not timed.
    pub fn debug_aovs(&self, technique: &mut BuiltTechnique<'_>, names: &[&str]) -> Result<Vec<DebugImage>, Error> {
        if let Some(unknown) = names.iter().find(|n| technique.desc.debug_aov(n).is_none()) {
            return Err(Error::Invalid(format!("technique '{}' has no debug AOV '{unknown}'", technique.desc.name)));
        }
        let gpu = self.gpu;
        let mut profiler = PassProfiler::new(gpu, 8 + 8 * self.scene.lights.len() as u32 + technique.technique.extra_timed_passes());
        let cpu_gbuffer = OnceCell::new();
        let mut ctx = self.context(technique.desc, &mut profiler, &cpu_gbuffer, None);
        gpu.scoped_as(&format!("{}'s debug AOVs", technique.desc.name), || technique.technique.render_debug_aovs(&mut ctx, names))?
    }

    /// Reads the frame's buffers back: S_l per light (with its local term), radiance,
    /// positions, normals, depth, with whatever the technique replaced.
    pub fn read_images(&self, frame: RenderedFrame) -> Result<FrameImages, Error> {
        let lights = self.scene.lights.len();
        let replaced_surfaces = frame.replaced.as_ref().is_some_and(|r| r.surfaces.is_some());
        // A technique that found its own surfaces (traced primary rays) gave S_l at them, not
        // at the G-buffer's points, so the G-buffer's local term does not apply to it.
        let visibility = if replaced_surfaces {
            (0..lights).map(|l| penumbra_gpu::read_f32_layer(self.gpu, &self.targets.visibility, l as u32, 1)).collect::<Result<_, _>>()?
        } else {
            facing::read_visibility(self.gpu, &self.targets, &self.bindings, lights)?
        };
        let ambient_occlusion = match frame.ambient_occlusion {
            None => None,
            Some(Some(values)) => Some(values),
            Some(None) => Some(penumbra_gpu::read_f32_layer(self.gpu, &self.targets.ambient_occlusion, 0, 1)?),
        };
        let mut images = FrameImages::read(self.gpu, &self.targets, &self.view, visibility, ambient_occlusion)?;
        if let Some(replaced) = frame.replaced {
            images.radiance = replaced.radiance;
            if let Some(surfaces) = replaced.surfaces {
                images.ws_position = surfaces.ws_position;
                images.ws_normal = surfaces.ws_normal;
                images.depth = surfaces.depth;
                if let Some(ao) = surfaces.ambient_occlusion {
                    images.ambient_occlusion = ao;
                }
            }
        }
        Ok(images)
    }
}

/// One rendered frame, still on the GPU but for what the technique replaced.
pub struct RenderedFrame {
    /// Every pass's time, in order.
    pub timings: Vec<PassTime>,
    replaced: Option<ReplacedOutputs>,
    /// `Some` where an ambient-occlusion method wrote the AO target, with the opaque frame's AO
    /// where the CPU has it already.
    ambient_occlusion: Option<Option<Vec<f32>>>,
}

impl RenderedFrame {
    /// The radiance the technique computed itself (the reference, radiosity), which replaces
    /// the radiance target's in [`Renderer::read_images`]: what a viewer must show instead.
    pub fn replaced_radiance(&self) -> Option<&[glam::Vec3]> {
        self.replaced.as_ref().map(|r| r.radiance.as_slice())
    }
}

/// Fills the AO target with 1: the frame without an ambient-occlusion method.
fn clear_ambient_occlusion(gpu: &GpuContext, targets: &FrameTargets) {
    let mut encoder = gpu.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("clear AO") });
    penumbra_gpu::color_pass(&mut encoder, "clear AO", &targets.ambient_occlusion_view, wgpu::Color::WHITE, None);
    gpu.queue.submit([encoder.finish()]);
}

/// The composed WGSL of the frame's own passes, for validation.
pub fn shaders() -> Vec<(&'static str, String)> {
    vec![
        ("frame/gbuffer", gbuffer::source(Terminator::Raw)),
        ("frame/gbuffer_offset", gbuffer::source(Terminator::Offset)),
        ("frame/shade", shade::source()),
        ("frame/facing", facing::source()),
        ("frame/translucent", translucent::source()),
    ]
}
