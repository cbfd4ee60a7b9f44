//! The technique interface: what a technique is told when it is built and each frame, and the
//! row ([`TechniqueDesc`]) it contributes to the registry ([`crate::registry`]).
//!
//! A technique answers one question per light: the illumination function S_l at every pixel's
//! G-buffer surface point (1 lit, 0 shadowed, the visible fraction of an area light). The
//! frame owns the G-buffer, the camera depth-stencil and the shading; a technique only fills its
//! S_l layer.

use crate::frame::{CameraDepthStencil, CpuGbuffer, FrameBindings, FrameSettings, FrameTargets, View};
use crate::gpu_scene::GpuScene;
use crate::params::{ParamDesc, ParamError, Params, Rule};
use crate::{Error, Renderer};
use glam::Vec3;
use penumbra_gpu::wgpu;
use penumbra_gpu::{GpuContext, PassProfiler};
use penumbra_scene::Scene;
use std::cell::OnceCell;

/// What a technique reads of the frame besides group 0 (the frame uniform and the G-buffer),
/// declared in its [`TechniqueDesc`] so that the frame hands it over and a reader of the table
/// sees what each technique depends on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FrameInput {
    /// The camera's depth-stencil target of the G-buffer pass ([`CameraDepthStencil`]): depth to
    /// test against (read-only), and a stencil the technique may clear and count in.
    CameraDepthStencil,
    /// The G-buffer read back to the CPU ([`FrameContext::cpu_gbuffer`]).
    CpuGbuffer,
}

impl FrameInput {
    /// The name `penumbra techniques` prints.
    pub fn name(self) -> &'static str {
        match self {
            FrameInput::CameraDepthStencil => "camera_depth_stencil",
            FrameInput::CpuGbuffer => "cpu_gbuffer",
        }
    }
}

/// A debug AOV a technique can render: `penumbra render --aov NAME=FILE.exr`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DebugAov {
    pub name: &'static str,
    /// What it shows, channel by channel.
    pub doc: &'static str,
}

/// How a technique's shadows honour the scene's non-opaque materials (what it casts from a
/// cut-out and from a translucent surface), in a phrase each: `penumbra techniques` prints it
/// and a comparison report puts it in the parameter column when the scene has such materials.
/// A technique that cannot honour one also warns, naming the material, when it is built.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MaterialHandling {
    /// `MASK` materials with holes.
    pub cutouts: &'static str,
    /// `BLEND` materials that let light through.
    pub translucent: &'static str,
}

impl MaterialHandling {
    /// The phrases for what `scene`'s meshes carry (`cut-outs: …; translucent: …`), or `None`
    /// for a scene whose meshes are all opaque (or invisible), where neither applies.
    pub fn for_scene(&self, scene: &Scene) -> Option<String> {
        use penumbra_scene::Coverage;
        let has = |coverage: Coverage| {
            scene.meshes.iter().any(|m| scene.materials.get(m.material).is_some_and(|mat| mat.coverage(&scene.images) == coverage))
        };
        let mut parts = Vec::new();
        if has(Coverage::Cutout) {
            parts.push(format!("cut-outs: {}", self.cutouts));
        }
        if has(Coverage::Translucent) {
            parts.push(format!("translucent: {}", self.translucent));
        }
        (!parts.is_empty()).then(|| parts.join("; "))
    }
}

/// One row of the technique table.
pub struct TechniqueDesc {
    pub name: &'static str,
    /// One line: what it is and whom it is from.
    pub description: &'static str,
    pub params: &'static [ParamDesc],
    /// Rules between parameters, checked when they are parsed (before any GPU work).
    pub rules: &'static [Rule],
    pub debug_aovs: &'static [DebugAov],
    /// What it reads of the frame besides group 0.
    pub frame_inputs: &'static [FrameInput],
    /// What its shadows make of cut-outs and translucent casters.
    pub materials: MaterialHandling,
    /// Every WGSL module it builds, composed, by name (validated with naga in a unit test).
    pub shaders: fn() -> Vec<(&'static str, String)>,
    /// What the parameters cannot be for this scene, checked before any GPU work (a shadow
    /// map whose atlas for the scene's lights would exceed [`MAX_TEXTURE_TEXELS`]).
    pub check_scene: fn(&Params, &Scene) -> Result<(), String>,
    /// Whether parameter `key` changes anything for this scene under these parameters (a
    /// cascade count for a scene without a sun does not): reports list only those.
    pub applies: fn(&str, &Params, &Scene) -> bool,
    /// A baseline (`none`) is measured like any technique but never ranked best.
    pub baseline: bool,
    /// `KEY=VALUE` settings that build it in a fraction of its defaults' time at lower quality,
    /// through the same code (fewer samples, coarser maps and meshes): what the determinism
    /// test renders every built-in scene with. Empty where the defaults are quick already.
    pub quick: &'static [&'static str],
    /// Builds the technique's pipelines (or, for the reference, its BVH) once per scene.
    pub construct: for<'a> fn(&Params, &FrameResources<'a>) -> Result<Box<dyn Technique + 'a>, Error>,
}

/// The largest texture side the scene checks allow before a device is open: lavapipe's and most
/// GPUs' limit (WebGPU guarantees 8192; a device that allows less still refuses it itself).
pub const MAX_TEXTURE_TEXELS: u32 = 16384;

/// `check_scene` for techniques whose parameters fit every scene.
pub fn any_scene(_: &Params, _: &Scene) -> Result<(), String> {
    Ok(())
}

/// `applies` for techniques whose every parameter always matters.
pub fn always_applies(_: &str, _: &Params, _: &Scene) -> bool {
    true
}

impl TechniqueDesc {
    /// Checks `assignments` (`KEY=VALUE` pairs) against the declared parameters and rules.
    pub fn parse(&self, assignments: &[(String, String)]) -> Result<Params, ParamError> {
        Params::parse(self.name, self.params, self.rules, assignments)
    }

    /// The parameters of [`TechniqueDesc::quick`].
    pub fn quick_params(&self) -> Result<Params, ParamError> {
        let assignments: Vec<(String, String)> = (self.quick.iter())
            .map(|kv| {
                let (key, value) = kv.split_once('=').expect("quick settings are KEY=VALUE");
                (key.to_string(), value.to_string())
            })
            .collect();
        self.parse(&assignments)
    }

    /// Checks `params` against `scene` (its row's `check_scene`), before any GPU work.
    pub fn check(&self, params: &Params, scene: &Scene) -> Result<(), Error> {
        (self.check_scene)(params, scene).map_err(|e| Error::Invalid(format!("{}: {e}", self.name)))
    }

    /// Builds the technique for `renderer`'s scene, camera and size.
    pub fn build<'a>(&'static self, params: Params, renderer: &'a Renderer<'_>) -> Result<BuiltTechnique<'a>, Error> {
        assert_eq!(params.technique(), self.name, "parameters parsed for another technique");
        self.check(&params, renderer.scene)?;
        let technique = renderer.gpu.scoped_as(&format!("building {}", self.name), || (self.construct)(&params, &renderer.resources(self)))??;
        Ok(BuiltTechnique { desc: self, params, technique })
    }

    pub fn debug_aov(&self, name: &str) -> Option<&'static DebugAov> {
        self.debug_aovs.iter().find(|a| a.name == name)
    }

    /// This technique as the user of the frame's resources.
    pub(crate) fn user(&'static self) -> FrameUser {
        FrameUser { what: "technique", name: self.name, frame_inputs: self.frame_inputs }
    }
}

/// A technique built for one renderer, with the row and the parameters it was built from.
pub struct BuiltTechnique<'a> {
    pub desc: &'static TechniqueDesc,
    pub params: Params,
    pub(crate) technique: Box<dyn Technique + 'a>,
}

impl BuiltTechnique<'_> {
    /// What building it cost, beside the frames ([`Technique::setup_timings`]).
    pub fn setup_timings(&self) -> Vec<(String, f64)> {
        self.technique.setup_timings()
    }
}

/// What a technique sees of the renderer, when it is built (to create its pipelines once) and
/// in every frame ([`FrameContext::frame`]).
#[derive(Clone, Copy)]
pub struct FrameResources<'a> {
    pub gpu: &'a GpuContext,
    pub scene: &'a Scene,
    pub settings: &'a FrameSettings,
    /// The camera of the frame (its clip_from_world is also in the frame uniform, group 0).
    pub view: &'a View,
    pub gpu_scene: &'a GpuScene,
    pub targets: &'a FrameTargets,
    pub bindings: &'a FrameBindings,
    pub(crate) light_sets: &'a elsa::sync::FrozenVec<Box<crate::frame::LightSet>>,
    pub(crate) user: FrameUser,
}

/// Who renders with a [`FrameResources`]: a technique or an ambient-occlusion method, by name,
/// with the frame inputs it declared (what the accessors below check, and name in errors).
#[derive(Clone, Copy, Debug)]
pub struct FrameUser {
    /// "technique" or "ambient occlusion method".
    pub(crate) what: &'static str,
    pub(crate) name: &'static str,
    pub(crate) frame_inputs: &'static [FrameInput],
}

impl FrameUser {
    fn reads(&self, input: FrameInput) -> Result<(), Error> {
        if self.frame_inputs.contains(&input) {
            Ok(())
        } else {
            let read = match input {
                FrameInput::CameraDepthStencil => "the camera depth-stencil",
                FrameInput::CpuGbuffer => "the G-buffer on the CPU",
            };
            Err(Error::Invalid(format!("{} '{}' reads {read} without declaring it in its frame_inputs", self.what, self.name)))
        }
    }
}

impl<'a> FrameResources<'a> {
    /// The frame's camera depth-stencil, for a technique that declares
    /// [`FrameInput::CameraDepthStencil`].
    pub fn camera_depth_stencil(&self) -> Result<&'a CameraDepthStencil, Error> {
        self.user.reads(FrameInput::CameraDepthStencil)?;
        Ok(&self.targets.depth_stencil)
    }
}

/// What a technique sees each frame. For light l it renders S_l into
/// `frame.targets.visibility_layers[l]`, reading the G-buffer through
/// `frame.bindings.frame_group` (group 0) and the light through `frame.bindings.light_groups[l]`
/// (group 1), each pass timed by `profiler`; a CPU technique reads the G-buffer with
/// [`FrameContext::cpu_gbuffer`] and uploads with [`FrameContext::write_visibility`].
pub struct FrameContext<'a> {
    pub frame: FrameResources<'a>,
    pub profiler: &'a mut PassProfiler,
    pub(crate) cpu_gbuffer: &'a OnceCell<CpuGbuffer>,
    /// This frame's ambient occlusion; `None` when no method ran (AO = 1 everywhere).
    pub(crate) ambient_occlusion: Option<FrameAo<'a>>,
}

/// A frame's ambient occlusion as a technique sees it.
#[derive(Clone, Copy)]
pub(crate) struct FrameAo<'a> {
    /// AO at the G-buffer's points on the CPU, read back on first use.
    pub values: &'a OnceCell<Vec<f32>>,
    /// The traced truth of the same quantity (the method's radius): what a technique that
    /// finds its own surfaces traces there.
    pub truth: penumbra_trace::ambient_occlusion::AoSettings,
}

impl FrameContext<'_> {
    /// The G-buffer on the CPU, read back once per frame on first use (timed as its own section).
    pub fn cpu_gbuffer(&mut self) -> Result<&CpuGbuffer, Error> {
        let frame = self.frame;
        frame.user.reads(FrameInput::CpuGbuffer)?;
        if self.cpu_gbuffer.get().is_none() {
            let (gpu, targets) = (frame.gpu, frame.targets);
            let gbuffer = self.profiler.cpu_section(gpu, "gbuffer/readback", || CpuGbuffer::read(gpu, targets))?;
            let _ = self.cpu_gbuffer.set(gbuffer);
        }
        Ok(self.cpu_gbuffer.get().expect("set above"))
    }

    /// The frame's ambient occlusion AO(x) at the G-buffer's points (row-major, 1 at the
    /// background), read back once per frame on first use; `None` when no method ran, where AO
    /// is 1 everywhere. The reference's own radiance reads it (ρ · A · AO).
    pub fn ambient_occlusion(&mut self) -> Result<Option<&[f32]>, Error> {
        let Some(FrameAo { values: cell, .. }) = self.ambient_occlusion else { return Ok(None) };
        if cell.get().is_none() {
            let (gpu, targets) = (self.frame.gpu, self.frame.targets);
            let values = self.profiler.cpu_section(gpu, "ambient_occlusion/readback", || {
                Ok::<_, Error>(penumbra_gpu::read_f32_layer(gpu, &targets.ambient_occlusion, 0, 1)?)
            })?;
            let _ = cell.set(values);
        }
        Ok(cell.get().map(Vec::as_slice))
    }

    /// The traced AO settings of the frame's method (its radius; its samples where it traces,
    /// else 256), for a technique that traces its own surfaces; `None` without a method.
    pub fn ambient_occlusion_truth(&self) -> Option<penumbra_trace::ambient_occlusion::AoSettings> {
        self.ambient_occlusion.map(|ao| ao.truth)
    }

    /// Uploads S_l for one light from the CPU (row-major, top row first, one f32 per pixel).
    pub fn write_visibility(&self, light_index: usize, visibility: &[f32]) -> Result<(), Error> {
        let (w, h) = (self.frame.targets.width, self.frame.targets.height);
        if visibility.len() != (w * h) as usize {
            return Err(Error::Invalid(format!("S_l upload of {} values for a {w}x{h} frame", visibility.len())));
        }
        self.frame.gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &self.frame.targets.visibility,
                mip_level: 0,
                origin: wgpu::Origin3d { x: 0, y: 0, z: light_index as u32 },
                aspect: wgpu::TextureAspect::All,
            },
            bytemuck::cast_slice(visibility),
            wgpu::TexelCopyBufferLayout { offset: 0, bytes_per_row: Some(4 * w), rows_per_image: Some(h) },
            wgpu::Extent3d { width: w, height: h, depth_or_array_layers: 1 },
        );
        Ok(())
    }
}

/// Outputs a technique computes itself instead of the frame's (the reference tracer's unbiased
/// radiance, radiosity's interreflected solution; a fully traced image's own surfaces).
pub struct ReplacedOutputs {
    /// Linear RGB radiance per pixel, replacing the shade pass's result.
    pub radiance: Vec<Vec3>,
    /// Surfaces the technique found itself (ray-traced primary hits), replacing the G-buffer's
    /// in the position, normal and depth outputs.
    pub surfaces: Option<Surfaces>,
}

pub struct Surfaces {
    pub ws_position: Vec<Option<Vec3>>,
    pub ws_normal: Vec<Vec3>,
    pub depth: Vec<f32>,
    /// AO at these surfaces, when the frame has an ambient-occlusion method.
    pub ambient_occlusion: Option<Vec<f32>>,
}

/// Send: a technique built over a renderer may render from another thread than the one that
/// built it (the Python module renders on a worker thread, away from the GIL).
pub trait Technique: Send {
    /// Work shared by all lights, after the G-buffer and before the per-light calls.
    fn begin_frame(&mut self, _ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        Ok(())
    }

    /// Work shared by all lights for one translucent layer of this frame (frame/translucent.rs):
    /// the frame's G-buffer and camera depth-stencil now hold the layer's surfaces, and
    /// `visibility` follows for every light. Its S_l lights the layer; what the technique
    /// computed for the opaque frame has been read already. Defaults to `begin_frame`.
    fn begin_translucent_layer(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        self.begin_frame(ctx)
    }

    /// Whether the frame's outputs come from surfaces this technique finds itself (the
    /// reference's traced primary rays), which render translucent surfaces themselves: the
    /// frame then peels no translucent layers.
    fn traces_own_surfaces(&self) -> bool {
        false
    }

    /// Fills S_l for `light_index`. Every pixel must be written: background pixels hold 1,
    /// and surfaces that face away from the light (N·L ≤ 0, or no part of an area light above
    /// the tangent plane) hold 0.
    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error>;

    /// Timed passes this technique records per frame beyond the eight per light the frame's
    /// profiler holds for every technique (`multi_point`'s combine passes, one per batch).
    fn extra_timed_passes(&self) -> u32 {
        0
    }

    /// Work done once when the technique was built, by label, in wall-clock milliseconds
    /// (layered_attenuation's map build): `penumbra bench` reports it beside the frame's passes.
    fn setup_timings(&self) -> Vec<(String, f64)> {
        Vec::new()
    }

    /// Outputs this technique computed itself, after the frame's passes; `None` for techniques
    /// that only fill S_l (all but the reference and radiosity).
    fn replaced_outputs(&mut self) -> Option<ReplacedOutputs> {
        None
    }

    /// Renders the named debug AOVs (names from the row's `debug_aovs`) for the frame just
    /// rendered, through [`crate::Renderer::debug_aovs`], so frames that do not ask pay nothing.
    fn render_debug_aovs(&mut self, _ctx: &mut FrameContext<'_>, _names: &[&str]) -> Result<Vec<DebugImage>, Error> {
        Ok(Vec::new())
    }
}

/// A technique's debug image: float channels, row-major, top row first, written as one EXR.
pub struct DebugImage {
    pub name: &'static str,
    pub channels: Vec<(String, Vec<f32>)>,
    /// Width and height when not the frame's (light_map's atlas).
    pub size: Option<(u32, u32)>,
}
