//! `extract=gpu`: the silhouette and the volume triangles found by a compute shader
//! (extract.wgsl) from the edge table built once on the CPU, drawn indirectly.

use super::adjacency::{CasterMesh, REVERSED};
use super::silhouette::{CasterFlags, Extrusion};
use crate::Error;
use penumbra_gpu::layout::{self, SCREEN};
use bytemuck::{Pod, Zeroable};
use glam::Vec3;
use penumbra_gpu::wgpu::{self, util::DeviceExt};
use penumbra_gpu::{GpuContext, PassTimestamps};

const WORKGROUP: u32 = 64;

/// extract.wgsl with the constants it shares with the CPU extraction.
pub fn source() -> String {
    use penumbra_gpu::wgsl::{Value, constants};
    let shared = constants(&[
        ("ZFAIL", Value::U32(CasterFlags::ZFAIL)),
        ("TWO_SIDED", Value::U32(CasterFlags::TWO_SIDED)),
        ("CASTS", Value::U32(CasterFlags::CASTS)),
        ("REVERSED", Value::U32(REVERSED)),
        ("EDGE_ON_RELATIVE", Value::F32(super::silhouette::EDGE_ON_RELATIVE)),
        ("WORKGROUP", Value::U32(WORKGROUP)),
    ]);
    [shared.as_str(), include_str!("extract.wgsl")].join("\n")
}

/// `VolumeLight` in extract.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
pub struct GpuVolumeLight {
    pub ws_light: [f32; 4],
    /// The stream's capacity in vertices.
    pub capacity: u32,
    pub faces: u32,
    pub edges: u32,
    /// silhouette::Extrusion's far_epsilon (0: to infinity).
    pub far_epsilon: f32,
}

impl GpuVolumeLight {
    pub fn to_gpu(extrusion: Extrusion, capacity: u32, faces: u32, edges: u32) -> GpuVolumeLight {
        GpuVolumeLight { ws_light: extrusion.ws_light.to_array(), capacity, faces, edges, far_epsilon: extrusion.far_epsilon }
    }
}

/// `Face` in extract.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuFace {
    vertices: [u32; 4],
    welded: [u32; 4],
}

fn storage(gpu: &GpuContext, label: &str, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    // wgpu forbids empty bindings.
    let padded = [0u8; 16];
    let contents = if contents.is_empty() { &padded[..] } else { contents };
    gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage: wgpu::BufferUsages::STORAGE | usage })
}

pub struct GpuExtract {
    faces: u32,
    edges: u32,
    light_groups: Vec<wgpu::BindGroup>,
    group: wgpu::BindGroup,
    /// The two DrawIndirectArgs (z-pass, z-fail), then the two append counters.
    pub draws: wgpu::Buffer,
    pipelines: [wgpu::ComputePipeline; 3],
}

impl GpuExtract {
    /// Uploads every caster (vertices, faces, edges, adjacency; indices made global) and one
    /// uniform and flag buffer per light. `lights[l]` is (its extrusion, flags per caster).
    pub fn new(
        gpu: &GpuContext,
        casters: &[(&CasterMesh, &[Vec3])],
        lights: &[(Extrusion, Vec<CasterFlags>)],
        stream: &wgpu::Buffer,
        capacity: u32,
    ) -> Result<GpuExtract, Error> {
        let (mut positions, mut faces, mut edges, mut adjacency) = (Vec::new(), Vec::new(), Vec::new(), Vec::new());
        for (index, (mesh, ws_positions)) in casters.iter().enumerate() {
            let (vertex_base, face_base, entry_base) = (positions.len() as u32, faces.len() as u32, adjacency.len() as u32);
            positions.extend(ws_positions.iter().map(|p| p.extend(1.0).to_array()));
            faces.extend(mesh.triangles.iter().zip(&mesh.welded).map(|(t, w)| GpuFace {
                vertices: [t[0] + vertex_base, t[1] + vertex_base, t[2] + vertex_base, index as u32],
                welded: [w[0] + vertex_base, w[1] + vertex_base, w[2] + vertex_base, 0],
            }));
            edges.extend(mesh.edges.iter().map(|e| [e.v[0] + vertex_base, e.v[1] + vertex_base, e.first + entry_base, e.count]));
            adjacency.extend(mesh.adjacency.iter().map(|a| ((a & !REVERSED) + face_base) | (a & REVERSED)));
        }
        let limits = gpu.device.limits();
        let groups_x = limits.max_compute_workgroups_per_dimension;
        if (faces.len().max(edges.len()) as u64).div_ceil(WORKGROUP as u64) > groups_x as u64 * groups_x as u64 {
            return Err(Error::Invalid(format!("shadow_volume: {} faces are too many for one dispatch; use extract=cpu", faces.len())));
        }
        let device = &gpu.device;
        let light_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow_volume extract light"),
            entries: &[layout::uniform(0, SCREEN), layout::storage(1, SCREEN)],
        });
        let entries: Vec<wgpu::BindGroupLayoutEntry> =
            (0..4).map(|b| layout::storage(b, SCREEN)).chain((4..7).map(|b| layout::storage_read_write(b, wgpu::ShaderStages::COMPUTE))).collect();
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("shadow_volume extract"), entries: &entries });
        let light_groups = lights
            .iter()
            .map(|(extrusion, flags)| {
                let light = GpuVolumeLight::to_gpu(*extrusion, capacity, faces.len() as u32, edges.len() as u32);
                let uniform = device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                    label: Some("shadow_volume light"),
                    contents: bytemuck::bytes_of(&light),
                    usage: wgpu::BufferUsages::UNIFORM,
                });
                let bits: Vec<u32> = flags.iter().map(|f| f.to_gpu()).collect();
                let flags = storage(gpu, "shadow_volume caster flags", bytemuck::cast_slice(&bits), wgpu::BufferUsages::empty());
                device.create_bind_group(&wgpu::BindGroupDescriptor {
                    label: Some("shadow_volume extract light"),
                    layout: &light_layout,
                    entries: &[
                        wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() },
                        wgpu::BindGroupEntry { binding: 1, resource: flags.as_entire_binding() },
                    ],
                })
            })
            .collect();
        let none = wgpu::BufferUsages::empty();
        let weights = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadow_volume face weights"),
            size: 4 * faces.len().max(4) as u64,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let draws = storage(gpu, "shadow_volume draws", &[0u8; 40], wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_SRC);
        let buffers = [
            storage(gpu, "shadow_volume positions", bytemuck::cast_slice(&positions), none),
            storage(gpu, "shadow_volume faces", bytemuck::cast_slice(&faces), none),
            storage(gpu, "shadow_volume edges", bytemuck::cast_slice(&edges), none),
            storage(gpu, "shadow_volume adjacency", bytemuck::cast_slice(&adjacency), none),
        ];
        let resources = [&buffers[0], &buffers[1], &buffers[2], &buffers[3], &weights, stream, &draws];
        let group_entries: Vec<wgpu::BindGroupEntry> =
            resources.iter().enumerate().map(|(i, b)| wgpu::BindGroupEntry { binding: i as u32, resource: b.as_entire_binding() }).collect();
        let group = device.create_bind_group(&wgpu::BindGroupDescriptor { label: Some("shadow_volume extract"), layout: &layout, entries: &group_entries });
        let module = device.create_shader_module(wgpu::ShaderModuleDescriptor { label: Some("shadow_volume extract"), source: wgpu::ShaderSource::Wgsl(source().into()) });
        let pipeline_layout = device.create_pipeline_layout(&wgpu::PipelineLayoutDescriptor {
            label: Some("shadow_volume extract"),
            bind_group_layouts: &[None, Some(&light_layout), Some(&layout)],
            immediate_size: 0,
        });
        let pipeline = |entry: &str| {
            device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: Some(&pipeline_layout),
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        };
        Ok(GpuExtract {
            faces: faces.len() as u32,
            edges: edges.len() as u32,
            light_groups,
            group,
            draws,
            pipelines: [pipeline("cs_faces"), pipeline("cs_edges"), pipeline("cs_finish")],
        })
    }

    /// Workgroups for `n` threads: 1D while it fits, else 2D (extract.wgsl's thread_index).
    fn groups(gpu: &GpuContext, n: u32) -> (u32, u32) {
        let total = n.div_ceil(WORKGROUP);
        let max = gpu.device.limits().max_compute_workgroups_per_dimension;
        if total <= max { (total, 1) } else { (max, total.div_ceil(max)) }
    }

    /// Light `light`'s volume into the stream and the indirect draws.
    pub fn record(&self, gpu: &GpuContext, encoder: &mut wgpu::CommandEncoder, light: usize, stamps: Option<PassTimestamps<'_>>) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("shadow_volume extract"),
            timestamp_writes: stamps.as_ref().map(|t| t.compute()),
        });
        pass.set_bind_group(1, &self.light_groups[light], &[]);
        pass.set_bind_group(2, &self.group, &[]);
        for (pipeline, n) in [(&self.pipelines[0], self.faces), (&self.pipelines[1], self.edges)] {
            let (x, y) = Self::groups(gpu, n);
            if x > 0 {
                pass.set_pipeline(pipeline);
                pass.dispatch_workgroups(x, y, 1);
            }
        }
        pass.set_pipeline(&self.pipelines[2]);
        pass.dispatch_workgroups(1, 1, 1);
    }
}
