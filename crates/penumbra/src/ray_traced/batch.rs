//! Explicit shadow rays traced on the GPU (rays.wgsl): `penumbra bench rays` times the GPU
//! tracer on exactly the rays it gives the CPU tracer, and the tests aim rays at shared edges
//! and vertices and overflow a short stack on purpose.

use super::gpu_bvh::{GpuBvh, traverse_source};
use crate::Error;
use bytemuck::{Pod, Zeroable};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;
use penumbra_gpu::wgsl::{Value, constants};
use penumbra_gpu::GpuContext;
use penumbra_trace::{FlatBvh, Ray};

const RAY_WORKGROUP: u32 = 64;
/// A dispatch's largest side in workgroups (WebGPU's guaranteed limit).
const MAX_GROUPS_X: u32 = 65535;

/// `BatchRay` in rays.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuRay {
    origin: [f32; 3],
    t_max: f32,
    direction: [f32; 3],
    _pad: f32,
}

/// rays.wgsl composed with the traversal and a stack of `stack_size` entries.
pub fn source(stack_size: u32) -> String {
    let own = constants(&[("RAY_WORKGROUP", Value::U32(RAY_WORKGROUP))]);
    [traverse_source(stack_size), own, include_str!("rays.wgsl").to_string()].join("\n")
}

/// A BVH on the device with the pipeline that traces ray batches against it.
pub struct RayBatch<'g> {
    gpu: &'g GpuContext,
    pub bvh: GpuBvh,
    rays_layout: wgpu::BindGroupLayout,
    pipeline: wgpu::ComputePipeline,
    stack_size: u32,
}

/// Rays on the device, with the buffer their answers go to.
pub struct UploadedRays {
    count: u32,
    group: wgpu::BindGroup,
    answers: wgpu::Buffer,
}

impl<'g> RayBatch<'g> {
    /// With the stack the BVH needs ([`FlatBvh::stack_entries`]): never overflows.
    pub fn new(gpu: &'g GpuContext, flat: &FlatBvh) -> Result<Self, Error> {
        Self::with_stack(gpu, flat, flat.stack_entries)
    }

    /// With a stack of `stack_size` entries; a walk that needs more makes
    /// [`RayBatch::occluded`] fail (the defined behaviour on overflow, for tests).
    pub fn with_stack(gpu: &'g GpuContext, flat: &FlatBvh, stack_size: u32) -> Result<Self, Error> {
        // Every surface blocks: batches answer the opaque question (`occluded`).
        let bvh = GpuBvh::new(gpu, flat, &[0; 4])?;
        let device = &gpu.device;
        let rays_layout = layout::bind_group_layout(device, "ray_traced rays", &[layout::storage(0, SCREEN), layout::storage_read_write(1, SCREEN)]);
        let module = penumbra_gpu::shader_module(device, "ray_traced/rays", &source(stack_size));
        let pipeline_layout = layout::pipeline_layout(device, "ray_traced rays", &[None, None, Some(&bvh.layout), Some(&rays_layout)]);
        let pipeline = device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
            label: Some("ray_traced/rays"),
            layout: Some(&pipeline_layout),
            module: &module,
            entry_point: Some("cs_rays"),
            compilation_options: Default::default(),
            cache: None,
        });
        Ok(RayBatch { gpu, bvh, rays_layout, pipeline, stack_size: stack_size.max(1) })
    }

    /// Puts `rays` on the device.
    pub fn upload(&self, rays: &[Ray]) -> Result<UploadedRays, Error> {
        let count = u32::try_from(rays.len()).map_err(|_| Error::Invalid(format!("{} rays in one batch", rays.len())))?;
        let device = &self.gpu.device;
        let gpu_rays: Vec<GpuRay> = rays
            .iter()
            .map(|r| GpuRay { origin: r.ws_origin.to_array(), t_max: r.t_max, direction: r.ws_direction.to_array(), _pad: 0.0 })
            .collect();
        let rays = penumbra_gpu::buffer_init(device, "ray_traced: rays", &gpu_rays, wgpu::BufferUsages::STORAGE);
        let answers = vec![0u32; count.max(1) as usize];
        let answers = penumbra_gpu::buffer_init(device, "ray_traced: answers", &answers, wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC);
        let group = layout::bind_group(device, "ray_traced rays", &self.rays_layout, &[rays.as_entire_binding(), answers.as_entire_binding()]);
        Ok(UploadedRays { count, group, answers })
    }

    /// Traces uploaded rays and waits for the device: what a throughput measurement times.
    pub fn trace(&self, rays: &UploadedRays) -> Result<(), Error> {
        let groups = rays.count.div_ceil(RAY_WORKGROUP);
        let (x, y) = (groups.min(MAX_GROUPS_X), groups.div_ceil(MAX_GROUPS_X));
        let mut encoder = self.gpu.device.create_command_encoder(&Default::default());
        if groups > 0 {
            let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("ray_traced/rays"), timestamp_writes: None });
            pass.set_pipeline(&self.pipeline);
            pass.set_bind_group(2, &self.bvh.group, &[]);
            pass.set_bind_group(3, &rays.group, &[]);
            pass.dispatch_workgroups(x, y.max(1), 1);
        }
        self.gpu.queue.submit([encoder.finish()]);
        self.gpu.wait_idle()?;
        Ok(())
    }

    /// Whether each ray is occluded; an error if a walk ran out of stack.
    pub fn occluded(&self, rays: &[Ray]) -> Result<Vec<bool>, Error> {
        self.occluded_uploaded(&self.upload(rays)?)
    }

    /// [`RayBatch::occluded`] for rays already on the device.
    pub fn occluded_uploaded(&self, uploaded: &UploadedRays) -> Result<Vec<bool>, Error> {
        self.gpu.queue.write_buffer(&self.bvh.info, 4, bytemuck::bytes_of(&0u32));
        self.gpu.scoped(|| self.trace(uploaded))??;
        let answers = read_words(self.gpu, &uploaded.answers)?;
        let info = read_words(self.gpu, &self.bvh.info)?;
        if info[1] != 0 {
            return Err(Error::Invalid(format!(
                "ray_traced: a BVH walk ran out of its {}-entry stack (this BVH needs {})",
                self.stack_size,
                self.bvh.stack_entries
            )));
        }
        Ok(answers[..uploaded.count as usize].iter().map(|&a| a != 0).collect())
    }
}

/// A storage buffer's u32 words, through a mappable copy.
fn read_words(gpu: &GpuContext, buffer: &wgpu::Buffer) -> Result<Vec<u32>, Error> {
    let staging = gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("ray_traced: readback"),
        size: buffer.size(),
        usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    });
    let mut encoder = gpu.device.create_command_encoder(&Default::default());
    encoder.copy_buffer_to_buffer(buffer, 0, &staging, 0, buffer.size());
    gpu.queue.submit([encoder.finish()]);
    let bytes = penumbra_gpu::map_read(gpu, &staging)?;
    Ok(bytemuck::cast_slice(&bytes).to_vec())
}
