//! Technique `shadow_volume`: stencil shadow volumes (Crow 77), exact hard shadows per pixel.
//!
//! The stencil is the frame's camera depth-stencil's. Per light: the volumes are extracted (silhouette edges
//! extruded to infinity, caps; on the CPU or in a compute shader), counted in the cleared
//! stencil with two-sided stencil against that depth, and S_l = 1 where the count is 0 and
//! the surface faces the light.
//!
//! - `mode`: z-pass (Heidmann 91) counts volume faces in front of the surface and fails when
//!   the near plane clips a volume (the camera in a shadow); z-fail (Carmack 00; Everitt &
//!   Kilgard 02) counts those behind it and needs both caps; `auto` takes z-fail only for the
//!   casters that can reach the near rectangle ([`near_clip`]).
//! - `far`: z-fail's dark caps lie at infinity: the frame's camera projection has its far
//!   plane at infinity for a perspective camera (`far=infinite`), and the volume pass may also
//!   clamp depth (`far=clamp`, `unclipped_depth`). An orthographic camera sees no point at
//!   infinity, so there volumes end beyond the scene, depth clamped ([`silhouette::Extrusion`]).
//! - Casters that are not closed 2-manifolds use edge multiplicities ([`silhouette`]).
//! - Materials ([`casters`]): a cut-out casts the polygons of its solid texels
//!   (`crate::alpha_casters`: exact under nearest filtering, the cutoff's contour to 1/64 texel
//!   under linear), an opaque caster like any other; translucent casters of one transmittance t
//!   are counted in a stencil pass of their own after the opaque resolve, which multiplies S_l
//!   by t^count (one extraction, volume fill and full-screen pass per distinct transmittance; an
//!   8-bit stencil cannot count several sets at once, since an increment carries across any
//!   split of its bits). A translucent texture whose alpha varies cannot be followed by volumes:
//!   it casts its mean transmittance, with a warning; without FLOAT32_BLENDABLE translucent
//!   casters cast opaque, with a warning.
//! - Area lights are treated as a point at their centre (hard shadows; their own emitter
//!   casts nothing); `penumbra compare` shows the error against the soft reference.
//!
//! Cost per light: the extraction, O(triangles + edges); the volume fill, which grows with
//! the screen area the volumes cover; one full-screen resolve. Debug AOVs: `stencil`, `volumes`.

pub(crate) mod adjacency;
pub(crate) mod casters;
mod debug;
mod gpu_extract;
mod near_clip;
mod passes;
pub(crate) mod silhouette;

use crate::Error;
use crate::params::{ParamDesc, ParamKind, Params, words};
use crate::technique::{DebugImage, FrameContext, FrameInput, FrameResources, MaterialHandling, Technique, TechniqueDesc};
use casters::{Caster, VolumeLight, VolumeSet};
use glam::{Vec3, Vec4};
use gpu_extract::GpuExtract;
use passes::{Passes, VolumeDraws};
use penumbra_gpu::wgpu;
use penumbra_scene::{Projection, Scene};
use silhouette::VolumeStream;

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "shadow_volume",
    description: "Stencil shadow volumes (Crow 77): z-pass (Heidmann 91) / z-fail with caps at infinity (Everitt & Kilgard 02), \
                  exact hard shadows; debug AOVs --aov stencil=F.exr, volumes=F.exr",
    params: &[
        ParamDesc {
            key: "mode",
            kind: ParamKind::Choice(words::<Mode>()),
            default: "auto",
            doc: "stencil counting: zpass (faces in front of the surface; wrong when the near plane clips a volume), \
                  zfail (faces behind it, with light and dark caps), auto (z-fail only for casters whose volume can \
                  reach the near rectangle)",
        },
        ParamDesc {
            key: "extract",
            kind: ParamKind::Choice(words::<Extract>()),
            default: "gpu",
            doc: "where silhouettes are found and volumes built each frame: gpu (compute shader, indirect draws) or \
                  cpu (uploaded); both give the same triangles",
        },
        ParamDesc {
            key: "stream_kib",
            kind: ParamKind::Int { min: 0, max: 4 << 20 },
            default: "0",
            doc: "extract=gpu: the most memory the volume triangles of one pass may take, in KiB (0: one storage buffer, \
                  the device's limit); a scene whose worst case needs more is extracted and counted in chunks",
        },
        ParamDesc {
            key: "far",
            kind: ParamKind::Choice(words::<Far>()),
            default: "infinite",
            doc: "keeps the dark caps at infinity unclipped: infinite (the frame's camera projection has its far \
                  plane at infinity) or clamp (the volume pass also clamps depth, needs DEPTH_CLIP_CONTROL; \
                  orthographic cameras always clamp)",
        },
        crate::alpha_casters::CUTOUT_TRIANGLES,
    ],
    rules: &[],
    debug_aovs: debug::AOVS,
    frame_inputs: &[FrameInput::CameraDepthStencil],
    materials: MaterialHandling {
        cutouts: "volumes of the polygons of their solid texels (cutout_triangles caps them; past it opaque, warned)",
        translucent: "a stencil count per distinct transmittance t, S_l × t per surface crossed; a textured pane casts its mean (warned)",
    },
    check_scene: crate::technique::any_scene,
    applies,
    baseline: false,
    quick: &[],
    shaders: || {
        vec![
            ("shadow_volume/volume", passes::volume_source()),
            ("shadow_volume/volume_offset", passes::volume_offset_source()),
            ("shadow_volume/resolve", passes::resolve_source()),
            ("shadow_volume/extract", gpu_extract::source()),
            ("shadow_volume/debug", debug::source()),
        ]
    },
    construct: |params, setup| Ok(Box::new(ShadowVolume::new(params, setup)?)),
};

/// `far` keeps z-fail's dark caps: it changes nothing when every caster counts z-pass.
/// `stream_kib` sizes the GPU extraction's stream. `cutout_triangles` needs a cut-out.
fn applies(key: &str, params: &Params, scene: &Scene) -> bool {
    match key {
        "cutout_triangles" => crate::alpha_casters::has_cutouts(scene),
        "far" => params.choice::<Mode>("mode") != Mode::Zpass,
        "stream_kib" => params.choice::<Extract>("extract") == Extract::Gpu,
        _ => true,
    }
}

/// How the stencil counts (`mode`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
pub(crate) enum Mode {
    /// Z-fail only for the casters whose volume can reach the near rectangle.
    Auto,
    /// Faces in front of the surface (Heidmann 91).
    Zpass,
    /// Faces behind it, with both caps (Carmack 00; Everitt & Kilgard 02).
    Zfail,
}

/// Where silhouettes are found (`extract`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
enum Extract {
    Gpu,
    Cpu,
}

/// What keeps the dark caps at infinity (`far`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
pub(crate) enum Far {
    /// The camera projection's far plane at infinity.
    Infinite,
    /// Depth clamping in the volume pass.
    Clamp,
}

/// The far-plane handling that works for this camera and device: an infinite far plane
/// needs a perspective camera (the frame's projection then has one); depth clamping needs
/// DEPTH_CLIP_CONTROL.
fn volume_far(setup: &FrameResources<'_>, far: Far) -> Result<Far, Error> {
    let clamp_available = setup.gpu.device.features().contains(wgpu::Features::DEPTH_CLIP_CONTROL);
    let camera = &setup.scene.cameras[setup.settings.camera];
    let far = match (far, camera.projection) {
        (Far::Infinite, Projection::Orthographic { .. }) if clamp_available => {
            log::warn!("shadow_volume: an orthographic camera has no infinite far plane; clamping depth instead (far=clamp)");
            Far::Clamp
        }
        (Far::Infinite, Projection::Orthographic { .. }) => {
            return Err(Error::Invalid(
                "shadow_volume: an orthographic camera needs far=clamp, and this device lacks DEPTH_CLIP_CONTROL".into(),
            ));
        }
        (Far::Clamp, _) if !clamp_available => {
            return Err(Error::Invalid("shadow_volume: far=clamp needs DEPTH_CLIP_CONTROL, which this device lacks; use far=infinite".into()));
        }
        (far, _) => far,
    };
    Ok(far)
}

enum Extraction {
    Cpu { stream: VolumeStream, facings: Vec<i32>, ranges: (u32, u32) },
    Gpu(GpuExtract),
}

struct ShadowVolume<'a> {
    casters: Vec<Caster<'a>>,
    sets: Vec<VolumeSet>,
    lights: Vec<VolumeLight>,
    extraction: Extraction,
    /// The volume triangles of the current light, three vec4 vertices each (w = 0 at infinity).
    stream: wgpu::Buffer,
    far: Far,
    passes: Passes,
    debug: Option<debug::DebugPasses>,
    /// The cut-outs' polygons, built once (`Technique::setup_timings`).
    setup_ms: Vec<(String, f64)>,
}

impl<'a> ShadowVolume<'a> {
    fn new(params: &Params, setup: &FrameResources<'a>) -> Result<ShadowVolume<'a>, Error> {
        let mode: Mode = params.choice("mode");
        let far = volume_far(setup, params.choice("far"))?;
        let (scene, gpu) = (setup.scene, setup.gpu);
        let (casters, sets, cutout_ms) = casters::casters(scene, "shadow_volume", crate::alpha_casters::can_multiply(gpu), params.int("cutout_triangles") as usize);
        let setup_ms = cutout_ms.map(|ms| ("shadow_volume/cutouts".to_string(), ms)).into_iter().collect();
        let lights = casters::volume_lights(scene, &casters, setup.view, mode);
        gpu.scoped(|| {
            let (extraction, stream) = if params.choice::<Extract>("extract") == Extract::Gpu {
                let meshes: Vec<(&adjacency::CasterMesh, &[Vec3], bool)> = casters.iter().map(|c| (&c.geometry, &*c.ws_positions, c.two_sided())).collect();
                let per_light: Vec<_> = lights.iter().map(|l| (l.extrusion, l.flags.clone())).collect();
                let limits = gpu.device.limits();
                let mut stream_bytes = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
                if params.int("stream_kib") > 0 {
                    stream_bytes = stream_bytes.min(params.int("stream_kib") as u64 * 1024);
                }
                let set_casters: Vec<std::ops::Range<usize>> = sets.iter().map(|s| s.casters.clone()).collect();
                let (extract, stream) = GpuExtract::new(gpu, &meshes, &per_light, &set_casters, stream_bytes)?;
                (Extraction::Gpu(extract), stream)
            } else {
                // What the CPU found for the largest set, at most its worst case, in one buffer.
                let worst = |set: &VolumeSet| casters[set.casters.clone()].iter().map(|c| silhouette::worst_case_vertices(&c.geometry, c.two_sided())).sum::<usize>();
                let capacity = sets.iter().map(worst).max().unwrap_or(0).max(3);
                let bytes = 16 * capacity as u64;
                let limit = gpu.device.limits().max_buffer_size;
                if bytes > limit {
                    return Err(Error::Invalid(format!("shadow_volume: the volumes may need {bytes} bytes, more than this device's {limit}-byte buffers")));
                }
                let cpu = Extraction::Cpu { stream: VolumeStream::default(), facings: Vec::new(), ranges: (0, 0) };
                (cpu, gpu_extract::stream_buffer(gpu, capacity as u32))
            };
            let transmittances: Vec<f32> = sets.iter().map(|s| s.transmittance).collect();
            let passes = Passes::new(setup, setup.camera_depth_stencil()?, far, &transmittances)?;
            Ok(ShadowVolume { casters, sets, lights, extraction, stream, far, passes, debug: None, setup_ms })
        })?
    }

    /// How many chunks volume set `set` of a light is extracted and counted in (gpu_extract.rs).
    fn chunk_count(&self, set: usize) -> usize {
        match &self.extraction {
            Extraction::Gpu(extract) => extract.chunk_count(set),
            Extraction::Cpu { .. } => 1,
        }
    }

    /// A pass's name, with the translucent set and the chunk when there are several; the
    /// opaque set's passes keep the names they had before sets.
    fn pass_label(&self, pass: &str, l: usize, set: usize, chunk: usize) -> String {
        let mut label = format!("shadow_volume/{pass}/light{l}");
        if set > 0 {
            label += &format!("/translucent{set}");
        }
        if self.chunk_count(set) > 1 {
            label += &format!("/chunk{chunk}");
        }
        label
    }

    /// Builds chunk `chunk` of light `l`'s volumes of set `set`: a compute pass, or a timed
    /// CPU section and an upload (one chunk).
    fn extract(&mut self, ctx: &mut FrameContext<'_>, l: usize, set: usize, chunk: usize) -> Result<(), Error> {
        let gpu = ctx.frame.gpu;
        let label = self.pass_label("extract", l, set, chunk);
        let cpu_label = self.pass_label("extract_cpu", l, set, chunk);
        match &mut self.extraction {
            Extraction::Gpu(extract) => {
                ctx.profiler.gpu_pass(gpu, &label, |encoder, stamps| extract.record(gpu, encoder, l, set, chunk, stamps))?;
            }
            Extraction::Cpu { stream, facings, ranges } => {
                let range = self.sets[set].casters.clone();
                let (casters, light, buffer) = (&self.casters[range.clone()], &self.lights[l], &self.stream);
                *ranges = ctx.profiler.cpu_section(gpu, &cpu_label, || {
                    stream.clear();
                    for (caster, flags) in casters.iter().zip(&light.flags[range]) {
                        silhouette::extract(&caster.geometry, &caster.ws_positions, light.extrusion, *flags, facings, stream);
                    }
                    let (zpass, zfail) = (bytemuck::cast_slice::<Vec4, u8>(&stream.zpass), bytemuck::cast_slice::<Vec4, u8>(&stream.zfail));
                    if !zpass.is_empty() {
                        gpu.queue.write_buffer(buffer, 0, zpass);
                    }
                    if !zfail.is_empty() {
                        gpu.queue.write_buffer(buffer, zpass.len() as u64, zfail);
                    }
                    Ok::<_, Error>((stream.zpass.len() as u32, stream.zfail.len() as u32))
                })?;
            }
        }
        Ok(())
    }

    /// far=clamp: the volume passes clamp depth instead of clipping at the far plane.
    fn unclipped_depth(&self) -> bool {
        self.far == Far::Clamp
    }

    /// The draws `extract` prepared.
    fn draws(&self) -> VolumeDraws<'_> {
        match &self.extraction {
            Extraction::Gpu(extract) => VolumeDraws::Indirect(&extract.draws),
            Extraction::Cpu { ranges: (zpass, zfail), .. } => VolumeDraws::Direct { zpass: 0..*zpass, zfail: *zpass..zpass + zfail },
        }
    }

    /// Extraction and the stencil count of chunk `chunk` of set `set` of light `l`: the first
    /// chunk clears the stencil, the others add to it.
    fn count_chunk(&mut self, ctx: &mut FrameContext<'_>, l: usize, set: usize, chunk: usize) -> Result<(), Error> {
        self.extract(ctx, l, set, chunk)?;
        let label = self.pass_label("volumes", l, set, chunk);
        let draws = self.draws();
        let (passes, stream) = (&self.passes, &self.stream);
        let (depth_stencil, frame_group) = (ctx.frame.camera_depth_stencil()?, &ctx.frame.bindings.frame_group);
        let stencil = if chunk == 0 { wgpu::LoadOp::Clear(0) } else { wgpu::LoadOp::Load };
        ctx.profiler.gpu_pass(ctx.frame.gpu, &label, |encoder, stamps| {
            passes.record_volumes(encoder, depth_stencil, frame_group, stream, &draws, stencil, stamps)
        })?;
        Ok(())
    }

    /// Light `l`'s stencil count of set `set`, every chunk.
    fn count(&mut self, ctx: &mut FrameContext<'_>, l: usize, set: usize) -> Result<(), Error> {
        (0..self.chunk_count(set)).try_for_each(|chunk| self.count_chunk(ctx, l, set, chunk))
    }
}

impl Technique for ShadowVolume<'_> {
    /// Each chunk after the first of every set: its extraction and volume passes (and its
    /// wireframe in the debug AOVs); each translucent set's multiplying pass.
    fn extra_timed_passes(&self) -> u32 {
        let chunks: usize = (0..self.sets.len()).map(|set| self.chunk_count(set)).sum();
        ((3 * (chunks - 1) + self.sets.len() - 1) * self.lights.len()) as u32
    }

    /// The opaque set's count resolved into S_l, then each translucent set's count multiplied in.
    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        for set in 0..self.sets.len() {
            self.count(ctx, light_index, set)?;
            let output = &ctx.frame.targets.visibility_layers[light_index];
            let (frame_group, light_group) = (&ctx.frame.bindings.frame_group, &ctx.frame.bindings.light_groups[light_index]);
            let passes = &self.passes;
            let label = if set == 0 { format!("shadow_volume/resolve/light{light_index}") } else { self.pass_label("transmit", light_index, set, 0) };
            ctx.profiler.gpu_pass(ctx.frame.gpu, &label, |encoder, stamps| passes.record_resolve(encoder, output, frame_group, light_group, set, stamps))?;
        }
        Ok(())
    }

    fn render_debug_aovs(&mut self, ctx: &mut FrameContext<'_>, names: &[&str]) -> Result<Vec<DebugImage>, Error> {
        debug::render(self, ctx, names)
    }

    fn setup_timings(&self) -> Vec<(String, f64)> {
        self.setup_ms.clone()
    }
}

/// The CPU half of the technique without a device, as `new` and the CPU extraction do it: the
/// casters (adjacency, welding, cut-outs' polygons), each light's extrusion and flags, and every
/// light's volumes extracted on the CPU. Returns the volume vertices of all lights (for
/// `cpu_stages`, which the `setup` fuzz target runs).
pub fn cpu_setup(scene: &Scene, view: &crate::frame::View, params: &Params) -> usize {
    let (casters, sets, _) = casters::casters(scene, "shadow_volume", true, params.int("cutout_triangles") as usize);
    let lights = casters::volume_lights(scene, &casters, view, params.choice("mode"));
    let (mut stream, mut facings, mut vertices) = (VolumeStream::default(), Vec::new(), 0);
    for light in &lights {
        for set in &sets {
            stream.clear();
            for (caster, flags) in casters[set.casters.clone()].iter().zip(&light.flags[set.casters.clone()]) {
                silhouette::extract(&caster.geometry, &caster.ws_positions, light.extrusion, *flags, &mut facings, &mut stream);
            }
            vertices += stream.zpass.len() + stream.zfail.len();
        }
    }
    vertices
}
