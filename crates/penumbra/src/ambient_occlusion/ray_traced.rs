//! Method `ray_traced`: the reference's estimator on the GPU (ray_traced.wgsl), through the
//! BVH technique `ray_traced` uploads (penumbra-trace's own, traverse.wgsl) and its sampling
//! (the same PCG32 streams, strata and ray offsets): at the same `ao.samples` and seed it traces
//! the reference's rays, so the two agree but for the GPU's sin and cos in the direction
//! mapping. `ao.denoise=bilateral` filters the estimate with technique `ray_traced`'s
//! denoiser (denoise.wgsl), guided by the G-buffer.

use super::reference::TRACED_PARAMS;
use super::{AoDesc, AoMethod, RADIUS_RULE};
use crate::Error;
use crate::params::{ParamDesc, ParamKind, Params, words};
use crate::ray_traced::{GpuBvh, compute_pipeline, denoise_source, denoise_uniform, sampling_source, storage_out, traverse_source, upload_bvh};
use crate::technique::{FrameContext, FrameResources, MaterialHandling};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;
use penumbra_gpu::wgsl::{GpuStruct, Value, constants};
use penumbra_scene::Scene;
use penumbra_trace::ReferenceScene;

const PARAMS: &[ParamDesc] = &[
    ParamDesc { default: "16", ..TRACED_PARAMS[0] },
    TRACED_PARAMS[1],
    ParamDesc {
        key: "denoise",
        kind: ParamKind::Choice(words::<Denoise>()),
        default: "none",
        doc: "none: the samples' estimate as it is; bilateral: technique ray_traced's edge-aware filter, guided by the G-buffer's depth and normals (for few samples)",
    },
    ParamDesc { key: "denoise_radius", kind: ParamKind::Int { min: 1, max: 8 }, default: "3", doc: "denoise=bilateral: the filter's half-width in pixels" },
];

pub const DESC: AoDesc = AoDesc {
    name: "ray_traced",
    description: "GPU ray-traced AO: the reference's rays (same PCG32 streams, strata and offsets) through penumbra-trace's BVH in a compute shader, optional bilateral denoising",
    params: PARAMS,
    rules: &[RADIUS_RULE],
    frame_inputs: &[],
    traces_rays: true,
    materials: MaterialHandling {
        cutouts: "the reference's alpha lookup at every hit, on the GPU (exact)",
        translucent: "the reference's product of 1 − alpha along every ray, on the GPU (exact)",
    },
    shaders: || vec![("ambient_occlusion/ray_traced", source(24))],
    construct: Some(|params, setup, scene| Ok(Box::new(RayTracedAo::new(params, setup, scene)?))),
};

/// What is done with a few-sample estimate (`ao.denoise`).
#[derive(Clone, Copy, Debug, PartialEq, strum::VariantArray, strum::VariantNames)]
#[strum(serialize_all = "snake_case")]
enum Denoise {
    None,
    Bilateral,
}

const WORKGROUP: u32 = 8;

penumbra_gpu::gpu_struct! {
    /// `AoTrace`, ray_traced.wgsl's uniform.
    struct GpuAoTrace as "AoTrace" {
        /// The frame's seed (low, high).
        seed: [u32; 2],
        samples: u32,
        /// ⌊√samples⌋, the strata grid's side.
        grid: u32,
        /// Occluders at this distance or beyond do not count (+∞: all).
        radius: f32,
        /// The ray-offset rule's floor (RayOffset::floor).
        offset_floor: f32,
        _pad: [u32; 2],
    }
}

fn source(stack_size: u32) -> String {
    let slot = penumbra_trace::ambient_occlusion::AO_SLOT;
    let own = constants(&[("AO_SLOT_LOW", Value::U32(slot as u32)), ("AO_SLOT_HIGH", Value::U32((slot >> 32) as u32))]);
    let parts = [traverse_source(stack_size), sampling_source(), own, GpuAoTrace::wgsl(), include_str!("ray_traced.wgsl").into()];
    crate::shaders::screen_space_source(&parts.join("\n"))
}

struct RayTracedAo {
    bvh: GpuBvh,
    trace: wgpu::ComputePipeline,
    trace_group: wgpu::BindGroup,
    /// The filter's pipeline and group 3 with `ao.denoise=bilateral`.
    denoise: Option<(wgpu::ComputePipeline, wgpu::BindGroup)>,
}

impl RayTracedAo {
    fn new(params: &Params, setup: &FrameResources<'_>, scene: &Scene) -> Result<RayTracedAo, Error> {
        let (gpu, targets) = (setup.gpu, setup.targets);
        let device = &gpu.device;
        let reference = ReferenceScene::new(scene)?;
        let (bvh, translucent) = upload_bvh(gpu, scene, &reference)?;
        let samples = params.int("samples") as u32;
        let seed = setup.settings.seed;
        let uniform = GpuAoTrace {
            seed: [seed as u32, (seed >> 32) as u32],
            samples,
            grid: samples.isqrt(),
            radius: params.float("radius") as f32,
            offset_floor: reference.offset().floor(),
            _pad: [0; 2],
        };
        let uniform = penumbra_gpu::uniform_buffer(device, "ray_traced AO", &uniform);
        let trace_layout = layout::bind_group_layout(device, "ray_traced AO group 3", &[layout::uniform(0, SCREEN), storage_out(1)]);
        let denoising = params.choice::<Denoise>("denoise") == Denoise::Bilateral;
        // A denoised estimate goes to a scratch target first, for the filter to read.
        let noisy = denoising.then(|| {
            let usage = wgpu::TextureUsages::STORAGE_BINDING | wgpu::TextureUsages::TEXTURE_BINDING;
            penumbra_gpu::texture_2d(device, "ray_traced AO: noisy", [targets.width, targets.height], 1, crate::frame::VISIBILITY_FORMAT, usage).create_view(&Default::default())
        });
        let out = noisy.as_ref().unwrap_or(&targets.ambient_occlusion_view);
        let trace_group = layout::bind_group(device, "ray_traced AO group 3", &trace_layout, &[uniform.as_entire_binding(), wgpu::BindingResource::TextureView(out)]);
        let b = setup.bindings;
        let light_kinds = crate::frame::light_kinds(setup.scene);
        let pipeline = |label: &str, source: &str, entry: &str, groups: &[Option<&wgpu::BindGroupLayout>], constants: &[(&str, f64)]| compute_pipeline(device, label, source, entry, groups, constants);
        let groups = [Some(&b.frame_layout), None, Some(&bvh.layout), Some(&trace_layout)];
        let trace = pipeline("ambient_occlusion/ray_traced", &source(bvh.stack_entries), "cs_ambient_occlusion", &groups, &[light_kinds, ("TRANSLUCENT", translucent as u32 as f64)]);
        let denoise = noisy.as_ref().map(|noisy| {
            let entries = [layout::uniform(0, SCREEN), layout::float_texture(1, SCREEN, wgpu::TextureViewDimension::D2), storage_out(2)];
            let denoise_layout = layout::bind_group_layout(device, "ray_traced AO group 3: denoise", &entries);
            let filter = pipeline("ambient_occlusion/denoise", &denoise_source(), "cs_bilateral", &[Some(&b.frame_layout), None, None, Some(&denoise_layout)], &[light_kinds]);
            let uniform = penumbra_gpu::uniform_buffer(device, "ray_traced AO: denoise", &denoise_uniform(params.int("denoise_radius") as i32, samples));
            let resources = [uniform.as_entire_binding(), wgpu::BindingResource::TextureView(noisy), wgpu::BindingResource::TextureView(&targets.ambient_occlusion_view)];
            (filter, layout::bind_group(device, "ray_traced AO group 3: denoise", &denoise_layout, &resources))
        });
        Ok(RayTracedAo { bvh, trace, trace_group, denoise })
    }
}

impl AoMethod for RayTracedAo {
    fn occlusion(&mut self, ctx: &mut FrameContext<'_>) -> Result<(), Error> {
        let frame = ctx.frame;
        let groups = [frame.targets.width.div_ceil(WORKGROUP), frame.targets.height.div_ceil(WORKGROUP)];
        let dispatch = |encoder: &mut wgpu::CommandEncoder, stamps: Option<penumbra_gpu::PassTimestamps<'_>>, label, pipeline, bind: &[(u32, &wgpu::BindGroup)]| {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes: stamps.as_ref().map(|t| t.compute()) });
            pass.set_pipeline(pipeline);
            for (index, group) in bind {
                pass.set_bind_group(*index, *group, &[]);
            }
            pass.dispatch_workgroups(groups[0], groups[1], 1);
        };
        let trace_groups = [(0, &frame.bindings.frame_group), (2, &self.bvh.group), (3, &self.trace_group)];
        ctx.profiler.gpu_pass(frame.gpu, "ambient_occlusion/ray_traced", |encoder, stamps| dispatch(encoder, stamps, "ambient_occlusion/ray_traced", &self.trace, &trace_groups))?;
        if let Some((filter, group)) = &self.denoise {
            let filter_groups = [(0, &frame.bindings.frame_group), (3, group)];
            ctx.profiler.gpu_pass(frame.gpu, "ambient_occlusion/denoise", |encoder, stamps| dispatch(encoder, stamps, "ambient_occlusion/denoise", filter, &filter_groups))?;
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn the_uniform_has_its_wgsl_layout() {
        assert_eq!(penumbra_gpu::wgsl::check_layout::<super::GpuAoTrace>(), Ok(()));
    }
}
