//! The screen-sized textures of a frame and the bind groups every screen-space pass shares.

use super::{GBUFFER_FORMAT, RADIANCE_FORMAT, VISIBILITY_FORMAT};
use crate::gpu_scene::GpuScene;
use penumbra_gpu::layout::{self, ALL_STAGES, SCREEN};
use penumbra_gpu::wgpu;
use penumbra_gpu::{GpuContext, texture_2d};

/// The camera's depth-stencil, written by the G-buffer pass (reversed-Z, the projection of
/// `View::clip_from_world`) and handed to the techniques that declare
/// [`crate::technique::FrameInput::CameraDepthStencil`]: they test against its depth, which
/// stays read-only, and clear and count in its stencil.
#[derive(Clone)]
pub struct CameraDepthStencil {
    pub format: wgpu::TextureFormat,
    pub texture: wgpu::Texture,
    /// Both aspects, for attachments.
    pub view: wgpu::TextureView,
    /// The depth aspect, sampled as `texture_depth_2d`.
    pub depth_view: wgpu::TextureView,
    /// The stencil aspect, sampled as `texture_2d<u32>`.
    pub stencil_view: wgpu::TextureView,
}

impl CameraDepthStencil {
    /// Depth32FloatStencil8 where the device has it (float depth keeps reversed-Z's precision),
    /// else Depth24PlusStencil8, which WebGPU guarantees. Chosen once per device.
    pub fn format(device: &wgpu::Device) -> wgpu::TextureFormat {
        if device.features().contains(wgpu::Features::DEPTH32FLOAT_STENCIL8) {
            wgpu::TextureFormat::Depth32FloatStencil8
        } else {
            wgpu::TextureFormat::Depth24PlusStencil8
        }
    }

    fn new(gpu: &GpuContext, size: [u32; 2]) -> CameraDepthStencil {
        let format = Self::format(&gpu.device);
        // Copied: translucent.rs keeps the opaque frame's aside while it peels layers into it.
        let usage = wgpu::TextureUsages::RENDER_ATTACHMENT | wgpu::TextureUsages::TEXTURE_BINDING | wgpu::TextureUsages::COPY_SRC | wgpu::TextureUsages::COPY_DST;
        let texture = texture_2d(&gpu.device, "camera depth-stencil", size, 1, format, usage);
        let aspect = |aspect| texture.create_view(&wgpu::TextureViewDescriptor { aspect, ..Default::default() });
        CameraDepthStencil {
            format,
            view: texture.create_view(&Default::default()),
            depth_view: aspect(wgpu::TextureAspect::DepthOnly),
            stencil_view: aspect(wgpu::TextureAspect::StencilOnly),
            texture,
        }
    }

    /// A technique pass's attachment: the camera depth read-only, the stencil loaded (or
    /// cleared) by `stencil` and stored.
    pub fn attachment(&self, stencil: wgpu::LoadOp<u32>) -> wgpu::RenderPassDepthStencilAttachment<'_> {
        wgpu::RenderPassDepthStencilAttachment {
            view: &self.view,
            depth_ops: None,
            stencil_ops: Some(wgpu::Operations { load: stencil, store: wgpu::StoreOp::Store }),
        }
    }
}

/// The screen-sized textures of one frame.
pub struct FrameTargets {
    pub width: u32,
    pub height: u32,
    /// Position, normal, albedo, emission (see common/frame.wgsl for the channel layout).
    pub gbuffer: [wgpu::Texture; 4],
    pub gbuffer_views: [wgpu::TextureView; 4],
    /// Read it through `FrameResources::camera_depth_stencil` or
    /// `FrameContext::camera_depth_stencil`, which check the technique declared it.
    pub(crate) depth_stencil: CameraDepthStencil,
    /// One layer per light (at least one), S_l in R32Float; a light set's targets
    /// ([`FrameTargets::sharing_gbuffer`]) have fewer layers than lights, reused in turn.
    pub visibility: wgpu::Texture,
    /// Light l's layer.
    pub visibility_layers: Vec<wgpu::TextureView>,
    /// AO(x), the cosine-weighted fraction of the uniform sky (`--ambient`) each G-buffer point
    /// sees (R32Float, 1 at the background and where no method runs): the S of the ambient
    /// light, written by the frame's ambient-occlusion method, read by the shade pass.
    pub ambient_occlusion: wgpu::Texture,
    pub ambient_occlusion_view: wgpu::TextureView,
    pub radiance: wgpu::Texture,
}

const SCREEN_USAGE: wgpu::TextureUsages = wgpu::TextureUsages::RENDER_ATTACHMENT
    .union(wgpu::TextureUsages::TEXTURE_BINDING)
    .union(wgpu::TextureUsages::COPY_SRC)
    .union(wgpu::TextureUsages::COPY_DST);
/// S_l layers (and AO) are also written by compute passes (ray_traced) as storage textures.
const VISIBILITY_USAGE: wgpu::TextureUsages = SCREEN_USAGE.union(wgpu::TextureUsages::STORAGE_BINDING);

impl FrameTargets {
    pub(super) fn new(gpu: &GpuContext, width: u32, height: u32, lights: usize) -> FrameTargets {
        let device = &gpu.device;
        let size = [width, height];
        let gbuffer = ["gbuffer position", "gbuffer normal", "gbuffer albedo", "gbuffer emission"]
            .map(|label| texture_2d(device, label, size, 1, GBUFFER_FORMAT, SCREEN_USAGE));
        let gbuffer_views = [0, 1, 2, 3].map(|i| gbuffer[i].create_view(&Default::default()));
        let layers = lights.max(1) as u32;
        let visibility = texture_2d(device, "visibility S_l", size, layers, VISIBILITY_FORMAT, VISIBILITY_USAGE);
        let visibility_layers = (0..layers).map(|layer| penumbra_gpu::layer_view(&visibility, layer)).collect();
        let ambient_occlusion = texture_2d(device, "ambient occlusion", size, 1, VISIBILITY_FORMAT, VISIBILITY_USAGE);
        FrameTargets {
            ambient_occlusion_view: ambient_occlusion.create_view(&Default::default()),
            ambient_occlusion,
            width,
            height,
            gbuffer_views,
            gbuffer,
            depth_stencil: CameraDepthStencil::new(gpu, size),
            visibility,
            visibility_layers,
            radiance: texture_2d(device, "radiance", size, 1, RADIANCE_FORMAT, SCREEN_USAGE),
        }
    }
}

impl FrameTargets {
    /// Targets for `lights` other lights over this frame's G-buffer, camera depth-stencil and
    /// radiance (the same textures, not copies), with `slots` S_l layers: light l writes layer
    /// l mod `slots`, so a technique that renders its lights one after the other needs no more
    /// layers than it keeps in flight (`multi_point`'s point lights, a batch at a time).
    pub(crate) fn sharing_gbuffer(&self, gpu: &GpuContext, lights: usize, slots: u32) -> FrameTargets {
        let slots = slots.max(1);
        let visibility = texture_2d(&gpu.device, "light set S_l", [self.width, self.height], slots, VISIBILITY_FORMAT, VISIBILITY_USAGE);
        let slot_views: Vec<wgpu::TextureView> = (0..slots).map(|layer| penumbra_gpu::layer_view(&visibility, layer)).collect();
        FrameTargets {
            width: self.width,
            height: self.height,
            gbuffer: self.gbuffer.clone(),
            gbuffer_views: self.gbuffer_views.clone(),
            depth_stencil: self.depth_stencil.clone(),
            visibility_layers: (0..lights.max(1)).map(|l| slot_views[l % slots as usize].clone()).collect(),
            visibility,
            ambient_occlusion: self.ambient_occlusion.clone(),
            ambient_occlusion_view: self.ambient_occlusion_view.clone(),
            radiance: self.radiance.clone(),
        }
    }
}

/// How group 1 holds each light (`Light` in common/frame.wgsl).
///
/// lavapipe compiles a uniform that decides a branch, or fills a local read often, into the
/// shader as a constant, one variant per set of values ("inlined uniforms"). For the frame's
/// few lights that folds each light's kind and position into its passes: shadow_map's PCF 16
/// lookup is 1.8 times slower reading the light from a storage buffer. A light set's many
/// lights would each compile their own variant: multi_point's points cost 0.36 s each on a
/// cold shader cache, growing its tests to 500–750 s on a fresh machine. So the frame's lights
/// are uniforms and a light set's are storage.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LightBinding {
    Uniform,
    Storage,
}

/// Bind groups shared by the screen-space passes: group 0 (frame) and group 1 (one per light).
pub struct FrameBindings {
    /// The frame uniform (all stages: camera passes draw through its clip_from_world), the
    /// G-buffer, the emitter triangles and the lights (fragment and compute).
    pub frame_layout: wgpu::BindGroupLayout,
    pub frame_group: wgpu::BindGroup,
    pub light_layout: wgpu::BindGroupLayout,
    pub light_groups: Vec<wgpu::BindGroup>,
    pub light_binding: LightBinding,
}

impl FrameBindings {
    pub(super) fn new(gpu: &GpuContext, scene: &GpuScene, targets: &FrameTargets, frame_uniform: &wgpu::Buffer, light_binding: LightBinding) -> FrameBindings {
        let device = &gpu.device;
        let d2 = wgpu::TextureViewDimension::D2;
        let frame_layout = layout::bind_group_layout(
            device,
            "group 0: frame",
            &[
                layout::uniform(0, ALL_STAGES),
                layout::float_texture(1, SCREEN, d2),
                layout::float_texture(2, SCREEN, d2),
                layout::float_texture(3, SCREEN, d2),
                layout::float_texture(4, SCREEN, d2),
                layout::storage(5, SCREEN),
                layout::storage(6, SCREEN),
            ],
        );
        let v = &targets.gbuffer_views;
        let texture = wgpu::BindingResource::TextureView;
        let frame_group = layout::bind_group(
            device,
            "group 0: frame",
            &frame_layout,
            &[
                frame_uniform.as_entire_binding(),
                texture(&v[0]),
                texture(&v[1]),
                texture(&v[2]),
                texture(&v[3]),
                scene.emitter_vertices.as_entire_binding(),
                scene.lights.as_entire_binding(),
            ],
        );
        let entry = match light_binding {
            LightBinding::Uniform => layout::uniform(0, ALL_STAGES),
            LightBinding::Storage => layout::storage(0, ALL_STAGES),
        };
        let light_layout = layout::bind_group_layout(device, "group 1: light", &[entry]);
        let light_groups = scene
            .gpu_lights
            .iter()
            .map(|light| {
                let buffer = match light_binding {
                    LightBinding::Uniform => penumbra_gpu::uniform_buffer(device, "light uniform", light),
                    LightBinding::Storage => penumbra_gpu::buffer_init(device, "light", std::slice::from_ref(light), wgpu::BufferUsages::STORAGE),
                };
                layout::bind_group(device, "group 1: light", &light_layout, &[buffer.as_entire_binding()])
            })
            .collect();
        FrameBindings { frame_layout, frame_group, light_layout, light_groups, light_binding }
    }

    /// `source` with group 1's `light` declared as these bindings hold it: every module that
    /// reads the light goes through here (its WGSL declares it `var<uniform>`).
    pub fn light_source(&self, source: &str) -> String {
        match self.light_binding {
            LightBinding::Uniform => source.to_string(),
            LightBinding::Storage => source.replace(UNIFORM_LIGHT, "@group(1) @binding(0) var<storage, read> light: Light;"),
        }
    }
}

/// Group 1's declaration in the WGSL of every pass that reads one light.
const UNIFORM_LIGHT: &str = "@group(1) @binding(0) var<uniform> light: Light;";
