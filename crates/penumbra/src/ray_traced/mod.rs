//! Technique `ray_traced`: shadow rays on the GPU, from every G-buffer point to each light,
//! through penumbra-trace's own BVH (built once per scene by the reference's builder and
//! uploaded, gpu_bvh.rs) in a WGSL compute shader (traverse.wgsl: a stack walk, any hit,
//! early exit, the reference's watertight two-sided triangle test and robust slab test).
//!
//! - Punctual lights (point, spot, directional): one ray per pixel, from the reference's ray
//!   origin to the reference's ray end, so that hard shadows are the reference's.
//! - Area lights: `samples` rays per pixel to stratified emitter samples drawn from the
//!   reference's PCG32 stream for (seed, pixel, light), so that `ray_traced samples=N` and
//!   `reference light_samples=N` trace the same sample points; S_l = Σ V k / Σ k, the
//!   reference's estimator (trace.wgsl).
//! - `denoise=bilateral`: an edge-aware filter of the few-sample S_l of area lights, guided
//!   by the G-buffer's positions and normals (denoise.wgsl); punctual lights are exact and
//!   are not filtered.
//!
//! One invocation per pixel and light loops over the samples (the estimator is a ratio of
//! two sums, which one invocation keeps in registers). Hardware ray queries are not used:
//! lavapipe has none, and `occluded` in traverse.wgsl is the one function they would replace.
//!
//! Cost per frame and light: one compute pass of `samples` (or one) any-hit walks per pixel,
//! plus one filter pass when denoising.

mod batch;
mod gpu_bvh;
mod quantize;
mod surfaces;

pub use batch::{RayBatch, UploadedRays};
pub use gpu_bvh::GpuBvh;
pub(crate) use gpu_bvh::traverse_source;

use crate::params::{ParamDesc, ParamKind, Params, words};
use crate::technique::{FrameContext, FrameResources, MaterialHandling, Technique, TechniqueDesc};
use crate::Error;
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;
use penumbra_gpu::wgsl::{GpuStruct, Value, constants};
use penumbra_scene::Scene;
use penumbra_trace::{FlatSource, ReferenceScene};
use std::time::Instant;

pub const DESC: TechniqueDesc = TechniqueDesc {
    name: "ray_traced",
    description: "GPU ray-traced shadows: penumbra-trace's BVH in a WGSL compute shader, the reference's rays for hard lights and its stratified PCG32 samples for area lights, optional bilateral denoising",
    params: &[
        ParamDesc {
            key: "samples",
            kind: ParamKind::Int { min: 1, max: MAX_SAMPLES as i64 },
            default: "16",
            doc: "shadow rays per pixel and area light, stratified as the reference's light_samples (the same points for the same seed); punctual lights trace one",
        },
        ParamDesc {
            key: "denoise",
            kind: ParamKind::Choice(words::<Denoise>()),
            default: "none",
            doc: "none: the samples' estimate as it is; bilateral: an edge-aware filter of area lights' S_l guided by the G-buffer's depth and normals (for few samples)",
        },
        ParamDesc {
            key: "denoise_radius",
            kind: ParamKind::Int { min: 1, max: 8 },
            default: "3",
            doc: "denoise=bilateral: the filter's half-width in pixels",
        },
    ],
    rules: &[],
    debug_aovs: &[],
    frame_inputs: &[],
    materials: MaterialHandling {
        cutouts: "the reference's alpha lookup at every hit, on the GPU (exact)",
        translucent: "the reference's product of 1 − alpha along every ray, on the GPU (exact)",
    },
    check_scene: crate::technique::any_scene,
    applies,
    baseline: false,
    quick: &["samples=4"],
    shaders: || vec![("ray_traced/trace", trace_source(24)), ("ray_traced/denoise", denoise_source()), ("ray_traced/rays", batch::source(24))],
    construct: |params, setup| Ok(Box::new(RayTraced::new(params, setup)?)),
};

/// The most rays per pixel and area light (a frame of 1920 × 1080 × 4096 rays is minutes on
/// lavapipe).
pub const MAX_SAMPLES: u32 = 4096;
const WORKGROUP: u32 = 8;

/// What is done with a few-sample estimate (`denoise`).
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
enum Denoise {
    None,
    Bilateral,
}

fn applies(key: &str, params: &Params, scene: &Scene) -> bool {
    let area = scene.lights.iter().any(|l| !l.is_punctual());
    match key {
        "samples" | "denoise" => area,
        "denoise_radius" => area && params.choice::<Denoise>("denoise") == Denoise::Bilateral,
        _ => true,
    }
}

/// How trace.wgsl samples a light (`TRACE_*`): the kinds of [`FlatSource`].
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
enum TraceKind {
    Directional,
    Positional,
    Rect,
    Disk,
    Sphere,
    Mesh,
}

fn trace_source(stack_size: u32) -> String {
    let kinds = crate::shaders::choice_constants::<TraceKind>("TRACE");
    let parts = [kinds, gpu_bvh::traverse_source(stack_size), sampling_source(), GpuTraceLight::wgsl(), include_str!("trace.wgsl").into()];
    crate::shaders::screen_space_source(&parts.join("\n"))
}

/// pcg.wgsl and sampling.wgsl with the constants they read (after the BVH's traversal, which
/// declares F32_MAX): the reference's random streams, stratified samples and ray offsets.
pub(crate) fn sampling_source() -> String {
    let own = constants(&[
        ("OFFSET_RELATIVE", Value::F32(penumbra_trace::offset::OFFSET_RELATIVE)),
        // sampling.rs clamps samples below 1 to this.
        ("ONE_BELOW", Value::F32(1.0 - f32::EPSILON / 2.0)),
    ]);
    [own, include_str!("pcg.wgsl").into(), include_str!("sampling.wgsl").into()].join("\n")
}

/// `reference`'s BVH (the reference's builder) uploaded with `scene`'s surface table: the BVH
/// and whether any surface lets light through (traverse.wgsl's `TRANSLUCENT`).
pub(crate) fn upload_bvh(gpu: &penumbra_gpu::GpuContext, scene: &Scene, reference: &ReferenceScene) -> Result<(GpuBvh, bool), Error> {
    let flat = reference.bvh.flatten();
    let surfaces = surfaces::SurfaceTable::new(scene, &flat);
    let bvh = GpuBvh::new(gpu, &flat, &surfaces.words)?;
    log::info!("BVH on the GPU: {} triangles, {} nodes, {:.1} bytes per triangle, stack {}", flat.triangles, flat.nodes.len(), bvh.bytes_per_triangle(), bvh.stack_entries);
    Ok((bvh, surfaces.translucent))
}

pub(crate) fn denoise_source() -> String {
    crate::shaders::screen_space_source(&[GpuDenoise::wgsl().as_str(), include_str!("denoise.wgsl")].join("\n"))
}

/// A compute pipeline of `source`'s `entry` over `groups`, with WGSL `override` constants.
pub(crate) fn compute_pipeline(
    device: &wgpu::Device,
    label: &str,
    source: &str,
    entry: &str,
    groups: &[Option<&wgpu::BindGroupLayout>],
    constants: &[(&str, f64)],
) -> wgpu::ComputePipeline {
    let module = penumbra_gpu::shader_module(device, label, source);
    device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
        label: Some(label),
        layout: Some(&layout::pipeline_layout(device, label, groups)),
        module: &module,
        entry_point: Some(entry),
        compilation_options: wgpu::PipelineCompilationOptions { constants, ..Default::default() },
        cache: None,
    })
}

/// A compute pass's write-only R32Float storage texture at `binding` (an S_l layer, AO).
pub(crate) fn storage_out(binding: u32) -> wgpu::BindGroupLayoutEntry {
    wgpu::BindGroupLayoutEntry {
        binding,
        visibility: wgpu::ShaderStages::COMPUTE,
        ty: wgpu::BindingType::StorageTexture {
            access: wgpu::StorageTextureAccess::WriteOnly,
            format: crate::frame::VISIBILITY_FORMAT,
            view_dimension: wgpu::TextureViewDimension::D2,
        },
        count: None,
    }
}

/// denoise.wgsl's uniform for a half-width of `radius` pixels over an estimate of `samples`
/// samples a pixel.
pub(crate) fn denoise_uniform(radius: i32, samples: u32) -> GpuDenoise {
    // The range term's σ = 1/√N: about twice a Bernoulli estimate's largest deviation.
    let range_scale = -0.5 * samples as f32;
    GpuDenoise { radius, sigma_pixels: 0.5 * radius as f32 + 0.5, plane_tolerance: 0.01, normal_power: 32.0, range_scale, _pad: [0.0; 3] }
}

penumbra_gpu::gpu_struct! {
    /// `TraceLight`, trace.wgsl's uniform: one light as the tracer samples it; what a kind does
    /// not use is zero.
    #[derive(Default)]
    struct GpuTraceLight as "TraceLight" {
        /// `TRACE_*`.
        kind: u32,
        /// The light's PCG32 slot: its index + 1 (slot 0 is the camera's).
        slot: u32,
        /// The mesh its rays ignore (an analytic emitter's own), NO_MESH for none.
        own_mesh: u32,
        two_sided: u32,
        /// Positional: the position; rect, disk, sphere: the centre.
        center: [f32; 3],
        radius: f32,
        /// Directional: the direction light travels; rect, disk: the emitting normal.
        normal: [f32; 3],
        /// Rect, mesh: the emitting area.
        area: f32,
        /// Rect: the half axes; disk: its in-plane tangent and bitangent.
        u_axis: [f32; 3],
        /// Mesh: its first triangle in emitter_triangles and its cumulative areas in emitter_cdf.
        first_triangle: u32,
        v_axis: [f32; 3],
        triangle_count: u32,
        /// The frame's seed (low, high), samples per pixel and their grid side ⌊√samples⌋.
        seed: [u32; 2],
        samples: u32,
        grid: u32,
        /// The ray-offset rule's floor (RayOffset::floor) and +∞ for unbounded rays.
        offset_floor: f32,
        infinity: f32,
        _pad: [u32; 2],
    }

    /// `Denoise`, denoise.wgsl's uniform: the bilateral filter's radius and weights' scales.
    pub(crate) struct GpuDenoise as "Denoise" {
        radius: i32,
        /// Gaussian σ of the screen distance, in pixels.
        sigma_pixels: f32,
        /// The plane distance, relative to the distance from the camera, that halves a weight.
        plane_tolerance: f32,
        /// The exponent on max(0, n · n').
        normal_power: f32,
        /// −1 / (2σ²) of the S_l difference, σ = 1/√N.
        range_scale: f32,
        _pad: [f32; 3],
    }
}

/// Each light's uniform, and the mesh lights' triangles and cumulative areas (one buffer
/// each, a light's at its `first_triangle`).
fn trace_lights(reference: &ReferenceScene, samples: u32, seed: u64) -> (Vec<GpuTraceLight>, Vec<[f32; 4]>, Vec<f32>) {
    let mut triangles = Vec::new();
    let mut cdf = Vec::new();
    let v = |v: glam::Vec3| v.to_array();
    let lights = (reference.prepared_lights().iter().enumerate())
        .map(|(l, light)| {
            let flat = light.flat();
            let mut g = GpuTraceLight {
                slot: l as u32 + 1,
                own_mesh: flat.own_mesh.unwrap_or(gpu_bvh::NO_MESH),
                two_sided: flat.two_sided as u32,
                seed: [seed as u32, (seed >> 32) as u32],
                samples,
                grid: samples.isqrt(),
                offset_floor: reference.offset().floor(),
                infinity: f32::INFINITY,
                ..Default::default()
            };
            let kind = match flat.source {
                FlatSource::Directional { ws_direction } => {
                    g.normal = v(ws_direction);
                    TraceKind::Directional
                }
                FlatSource::Positional { ws_position } => {
                    g.center = v(ws_position);
                    TraceKind::Positional
                }
                FlatSource::Rect { center, u_half, v_half, normal, area } => {
                    (g.center, g.u_axis, g.v_axis, g.normal, g.area) = (v(center), v(u_half), v(v_half), v(normal), area);
                    TraceKind::Rect
                }
                FlatSource::Disk { center, normal, radius, tangent, bitangent } => {
                    (g.center, g.normal, g.radius, g.u_axis, g.v_axis) = (v(center), v(normal), radius, v(tangent), v(bitangent));
                    TraceKind::Disk
                }
                FlatSource::Sphere { center, radius } => {
                    (g.center, g.radius) = (v(center), radius);
                    TraceKind::Sphere
                }
                FlatSource::Mesh { triangles: t, cdf: c, area } => {
                    (g.first_triangle, g.triangle_count, g.area) = (cdf.len() as u32, t.len() as u32, area);
                    triangles.extend(t.iter().flatten().map(|p| p.extend(0.0).to_array()));
                    cdf.extend_from_slice(c);
                    TraceKind::Mesh
                }
            };
            g.kind = crate::params::code(kind);
            g
        })
        .collect();
    (lights, triangles, cdf)
}

struct RayTraced {
    bvh: GpuBvh,
    trace: wgpu::ComputePipeline,
    /// Per light: group 3 of the trace pass (its uniform, where it writes, the mesh lights).
    trace_groups: Vec<wgpu::BindGroup>,
    /// Per light: the filter pass's group 3 where the light is an area light and denoise is on.
    denoise: Option<(wgpu::ComputePipeline, Vec<Option<wgpu::BindGroup>>)>,
    setup_ms: Vec<(String, f64)>,
}

impl RayTraced {
    fn new(params: &Params, setup: &FrameResources<'_>) -> Result<RayTraced, Error> {
        let (gpu, targets) = (setup.gpu, setup.targets);
        let device = &gpu.device;
        let build_start = Instant::now();
        let reference = ReferenceScene::new(setup.scene)?;
        let build_ms = build_start.elapsed().as_secs_f64() * 1e3;
        let upload_start = Instant::now();
        let (bvh, translucent) = upload_bvh(gpu, setup.scene, &reference)?;

        let samples = params.int("samples") as u32;
        let (lights, triangles, cdf) = trace_lights(&reference, samples, setup.settings.seed);
        let storage = wgpu::BufferUsages::STORAGE;
        let triangles = penumbra_gpu::buffer_init(device, "ray_traced: emitter triangles", &triangles, storage);
        let cdf = penumbra_gpu::buffer_init(device, "ray_traced: emitter cdf", &cdf, storage);
        let trace_layout = layout::bind_group_layout(
            device,
            "ray_traced group 3: light",
            &[layout::uniform(0, SCREEN), storage_out(1), layout::storage(2, SCREEN), layout::storage(3, SCREEN)],
        );
        let b = setup.bindings;
        let light_kinds = crate::frame::light_kinds(setup.scene);
        let pipeline = |label: &str, source: &str, entry: &str, groups: &[Option<&wgpu::BindGroupLayout>], constants: &[(&str, f64)]| {
            compute_pipeline(device, label, &b.light_source(source), entry, groups, constants)
        };
        let trace = pipeline(
            "ray_traced/trace",
            &trace_source(bvh.stack_entries),
            "cs_trace",
            &[Some(&b.frame_layout), Some(&b.light_layout), Some(&bvh.layout), Some(&trace_layout)],
            &[light_kinds, ("TRANSLUCENT", translucent as u32 as f64)],
        );

        let denoising = params.choice::<Denoise>("denoise") == Denoise::Bilateral;
        let area: Vec<bool> = setup.scene.lights.iter().map(|l| !l.is_punctual()).collect();
        // An area light's noisy estimate goes to a scratch layer for the filter to read.
        let scratch = (denoising && area.contains(&true)).then(|| {
            let usage = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING;
            penumbra_gpu::texture_2d(device, "ray_traced: noisy S_l", [targets.width, targets.height], 1, crate::frame::VISIBILITY_FORMAT, usage)
                .create_view(&Default::default())
        });
        let trace_groups = (lights.iter().enumerate())
            .map(|(l, light)| {
                let uniform = penumbra_gpu::uniform_buffer(device, "ray_traced: light", light);
                let out = match &scratch {
                    Some(noisy) if area[l] => noisy,
                    _ => &targets.visibility_layers[l],
                };
                let resources = [
                    uniform.as_entire_binding(),
                    wgpu::BindingResource::TextureView(out),
                    triangles.as_entire_binding(),
                    cdf.as_entire_binding(),
                ];
                layout::bind_group(device, "ray_traced group 3: light", &trace_layout, &resources)
            })
            .collect();

        let denoise = scratch.as_ref().map(|noisy| {
            let denoise_layout = layout::bind_group_layout(
                device,
                "ray_traced group 3: denoise",
                &[layout::uniform(0, SCREEN), layout::float_texture(1, SCREEN, wgpu::TextureViewDimension::D2), storage_out(2)],
            );
            let filter = pipeline("ray_traced/denoise", &denoise_source(), "cs_bilateral", &[Some(&b.frame_layout), None, None, Some(&denoise_layout)], &[light_kinds]);
            let uniform = denoise_uniform(params.int("denoise_radius") as i32, samples);
            let uniform = penumbra_gpu::uniform_buffer(device, "ray_traced: denoise", &uniform);
            let groups = (0..lights.len())
                .map(|l| {
                    area[l].then(|| {
                        let resources = [
                            uniform.as_entire_binding(),
                            wgpu::BindingResource::TextureView(noisy),
                            wgpu::BindingResource::TextureView(&targets.visibility_layers[l]),
                        ];
                        layout::bind_group(device, "ray_traced group 3: denoise", &denoise_layout, &resources)
                    })
                })
                .collect();
            (filter, groups)
        });
        gpu.wait_idle()?;
        let upload_ms = upload_start.elapsed().as_secs_f64() * 1e3;
        let setup_ms = vec![("ray_traced/bvh_build".to_string(), build_ms), ("ray_traced/upload".to_string(), upload_ms)];
        Ok(RayTraced { bvh, trace, trace_groups, denoise, setup_ms })
    }
}

impl Technique for RayTraced {
    fn visibility(&mut self, ctx: &mut FrameContext<'_>, light_index: usize) -> Result<(), Error> {
        let frame = ctx.frame;
        let groups = [frame.targets.width.div_ceil(WORKGROUP), frame.targets.height.div_ceil(WORKGROUP)];
        ctx.profiler.gpu_pass(frame.gpu, &format!("ray_traced/trace/light{light_index}"), |encoder, stamps| {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("ray_traced/trace"), timestamp_writes: stamps.as_ref().map(|t| t.compute()) });
            pass.set_pipeline(&self.trace);
            pass.set_bind_group(0, &frame.bindings.frame_group, &[]);
            pass.set_bind_group(1, &frame.bindings.light_groups[light_index], &[]);
            pass.set_bind_group(2, &self.bvh.group, &[]);
            pass.set_bind_group(3, &self.trace_groups[light_index], &[]);
            pass.dispatch_workgroups(groups[0], groups[1], 1);
        })?;
        if let Some((filter, filter_groups)) = &self.denoise
            && let Some(group) = &filter_groups[light_index]
        {
            ctx.profiler.gpu_pass(frame.gpu, &format!("ray_traced/denoise/light{light_index}"), |encoder, stamps| {
                let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("ray_traced/denoise"), timestamp_writes: stamps.as_ref().map(|t| t.compute()) });
                pass.set_pipeline(filter);
                pass.set_bind_group(0, &frame.bindings.frame_group, &[]);
                pass.set_bind_group(3, group, &[]);
                pass.dispatch_workgroups(groups[0], groups[1], 1);
            })?;
        }
        Ok(())
    }

    fn setup_timings(&self) -> Vec<(String, f64)> {
        self.setup_ms.clone()
    }
}

#[cfg(test)]
mod tests {
    use super::{GpuDenoise, GpuTraceLight};
    use penumbra_gpu::wgsl::check_layout;

    #[test]
    fn the_uniforms_have_their_wgsl_layout() {
        assert_eq!(check_layout::<GpuTraceLight>(), Ok(()));
        assert_eq!(check_layout::<GpuDenoise>(), Ok(()));
    }
}
