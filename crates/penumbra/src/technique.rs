//! The technique interface and the one table that lists every technique.
//!
//! A technique answers one question per light: the illumination function S_l at every pixel's
//! G-buffer surface point (1 lit, 0 shadowed, the visible fraction of an area light). The
//! frame owns the G-buffer and the shading; a technique only fills its S_l layer. The CLI's
//! `penumbra techniques`, the comparison report and the test matrix all read [`REGISTRY`].

use crate::frame::{CpuGbuffer, FrameBindings, FrameSettings, FrameTargets, View};
use crate::gpu_scene::GpuScene;
use crate::params::{ParamDesc, Params};
use crate::{Error, none, reference};
use penumbra_gpu::{GpuContext, PassProfiler};
use glam::Vec3;
use penumbra_gpu::wgpu;
use penumbra_scene::Scene;
use std::cell::OnceCell;

/// What a technique sees when it is built: enough to create its pipelines once.
pub struct TechniqueSetup<'a> {
    pub gpu: &'a GpuContext,
    pub scene: &'a Scene,
    pub settings: &'a FrameSettings,
    /// The camera of the frame (its clip_from_world is also in the frame uniform, group 0).
    pub view: &'a View,
    pub gpu_scene: &'a GpuScene,
    pub bindings: &'a FrameBindings,
}

/// What a technique sees each frame. For light l it renders S_l into
/// `targets.visibility_layers[l]`, reading the G-buffer through `bindings.frame_group` (group 0)
/// and the light through `bindings.light_groups[l]` (group 1); a CPU technique reads the
/// G-buffer with [`FrameContext::cpu_gbuffer`] and uploads with [`FrameContext::write_visibility`].
pub struct FrameContext<'a> {
    pub gpu: &'a GpuContext,
    pub scene: &'a Scene,
    pub settings: &'a FrameSettings,
    pub view: &'a View,
    pub gpu_scene: &'a GpuScene,
    pub targets: &'a FrameTargets,
    pub bindings: &'a FrameBindings,
    pub profiler: &'a mut PassProfiler,
    pub(crate) cpu_gbuffer: &'a OnceCell<CpuGbuffer>,
}

impl FrameContext<'_> {
    /// The G-buffer on the CPU, read back once per frame on first use (timed as its own section).
    pub fn cpu_gbuffer(&mut self) -> Result<&CpuGbuffer, Error> {
        if self.cpu_gbuffer.get().is_none() {
            let (gpu, targets) = (self.gpu, self.targets);
            let gbuffer = self.profiler.cpu_section(gpu, "gbuffer/readback", || CpuGbuffer::read(gpu, targets))?;
            let _ = self.cpu_gbuffer.set(gbuffer);
        }
        Ok(self.cpu_gbuffer.get().expect("set above"))
    }

    /// Uploads S_l for one light from the CPU (row-major, top row first, one f32 per pixel).
    pub fn write_visibility(&self, light_index: usize, visibility: &[f32]) -> Result<(), Error> {
        let (w, h) = (self.targets.width, self.targets.height);
        if visibility.len() != (w * h) as usize {
            return Err(Error::Invalid(format!("S_l upload of {} values for a {w}x{h} frame", visibility.len())));
        }
        self.gpu.queue.write_texture(
            wgpu::TexelCopyTextureInfo {
                texture: &self.targets.visibility,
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
/// radiance; a fully traced image's own surfaces).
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
}

pub trait Technique {
    /// Work shared by all lights, after the G-buffer and before the per-light calls.
    fn begin_frame(&mut self, _ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        Ok(())
    }

    /// Fills S_l for `light_index`. Every pixel must be written: background pixels hold 1,
    /// and surfaces that face away from the light (N·L ≤ 0, or no part of an area light above
    /// the tangent plane) hold 0.
    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error>;

    /// Outputs this technique computed itself, after the frame's passes; `None` for techniques
    /// that only fill S_l (all but the reference).
    fn replaced_outputs(&mut self) -> Option<ReplacedOutputs> {
        None
    }

    /// The technique's own debug AOVs, (name, what it holds); `penumbra render --aov
    /// NAME=FILE.exr` writes them. None by default.
    fn debug_aovs(&self) -> &'static [(&'static str, &'static str)] {
        &[]
    }

    /// Renders the named debug AOVs (names from `debug_aovs`) for the frame just rendered,
    /// through [`crate::Renderer::debug_aovs`], so frames that do not ask pay nothing.
    fn render_debug_aovs(&mut self, _ctx: &mut FrameContext<'_>, _names: &[&str]) -> Result<Vec<DebugImage>, Error> {
        Ok(Vec::new())
    }
}

/// A technique's debug image: float channels, row-major, top row first, written as one EXR.
pub struct DebugImage {
    pub name: &'static str,
    pub channels: Vec<(String, Vec<f32>)>,
}

/// One row of the technique table.
pub struct TechniqueDesc {
    pub name: &'static str,
    /// One line: what it is and whom it is from.
    pub description: &'static str,
    pub params: &'static [ParamDesc],
    /// The debug AOVs `render --aov NAME=FILE.exr` can ask for: (name, what it shows).
    pub debug_aovs: &'static [(&'static str, &'static str)],
    /// Builds the technique's pipelines (or, for the reference, its BVH) once per scene.
    pub construct: for<'a> fn(&Params, &TechniqueSetup<'a>) -> Result<Box<dyn Technique + 'a>, Error>,
}

/// Every technique penumbra has, by name.
pub static REGISTRY: &[TechniqueDesc] = &[reference::DESC, none::DESC, crate::planar_projection::DESC, crate::projective_texture::DESC, crate::shadow_volume::DESC, crate::shadow_map::DESC];

/// Finds a technique by name; the error lists the known names.
pub fn find(name: &str) -> Result<&'static TechniqueDesc, Error> {
    REGISTRY.iter().find(|t| t.name == name).ok_or_else(|| Error::UnknownTechnique {
        name: name.to_string(),
        known: REGISTRY.iter().map(|t| t.name).collect::<Vec<_>>().join(", "),
    })
}
