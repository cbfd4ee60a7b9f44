//! penumbra-trace's BVH in GPU storage buffers (group 2 of traverse.wgsl), uploaded once per
//! scene, and the WGSL constants its traversal is composed with.
//!
//! The layout is [`penumbra_trace::FlatBvh`]'s: 4-wide nodes of full-precision boxes (112
//! bytes), triangles in packs of four as nine vec4 rows (144 bytes), each pack's lane meshes
//! (16 bytes). Wide nodes halve the depth of a binary tree and test four boxes with one
//! vector's arithmetic per axis; full-precision boxes keep the robust slab test's guarantee
//! (quantised 8-bit child boxes, Ylitie et al. 2017, would need outward rounding and would
//! save about 70 bytes per node, a few bytes per triangle); the packs are the CPU's own, so a
//! GPU lane computes what the CPU's SIMD lane does.

use crate::Error;
use bytemuck::{Pod, Zeroable};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;
use penumbra_gpu::wgsl::{Value, constants};
use penumbra_gpu::GpuContext;
use penumbra_trace::FlatBvh;

/// `Node` in traverse.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuNode {
    bounds: [[f32; 4]; 6],
    children: [u32; 4],
}

/// `BvhInfo` in traverse.wgsl.
#[repr(C)]
#[derive(Clone, Copy, Pod, Zeroable)]
struct GpuBvhInfo {
    root: u32,
    overflowed: u32,
    _pad: [u32; 2],
}

/// No mesh skipped (traverse.wgsl's NO_MESH; also the unused lanes' mesh).
pub const NO_MESH: u32 = u32::MAX;

/// The BVH on the device.
pub struct GpuBvh {
    pub layout: wgpu::BindGroupLayout,
    pub group: wgpu::BindGroup,
    /// The info buffer, whose `overflowed` word a batch reads back.
    pub info: wgpu::Buffer,
    /// Entries of the traversal stack that can never overflow on this BVH.
    pub stack_entries: u32,
    pub bytes: usize,
    pub triangles: usize,
}

impl GpuBvh {
    /// Uploads `flat`; fails with the sizes when an array exceeds what one storage binding of
    /// this device may hold.
    pub fn new(gpu: &GpuContext, flat: &FlatBvh) -> Result<GpuBvh, Error> {
        let limits = gpu.device.limits();
        let limit = u64::from(limits.max_storage_buffer_binding_size).min(limits.max_buffer_size);
        let arrays = [("node", flat.nodes.len() * 112), ("triangle-pack", flat.packs.len() * 144)];
        for (what, bytes) in arrays {
            if bytes as u64 > limit {
                return Err(Error::Invalid(format!(
                    "ray_traced: the scene's BVH ({} triangles) needs a {bytes}-byte {what} buffer, more than this device's \
                     {limit}-byte storage-buffer limit (max_storage_buffer_binding_size); split the scene or trace it with `reference`",
                    flat.triangles
                )));
            }
        }
        let device = &gpu.device;
        let storage = wgpu::BufferUsages::STORAGE;
        let nodes: Vec<GpuNode> = flat.nodes.iter().map(|n| GpuNode { bounds: n.bounds, children: n.children }).collect();
        let nodes = penumbra_gpu::buffer_init(device, "ray_traced: BVH nodes", &nodes, storage);
        let packs = penumbra_gpu::buffer_init(device, "ray_traced: triangle packs", &flat.packs, storage);
        let meshes = penumbra_gpu::buffer_init(device, "ray_traced: pack meshes", &flat.pack_meshes, storage);
        let info = GpuBvhInfo { root: flat.root, overflowed: 0, _pad: [0; 2] };
        let info = penumbra_gpu::buffer_init(device, "ray_traced: BVH info", &[info], storage | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST);
        let layout = layout::bind_group_layout(
            device,
            "ray_traced group 2: BVH",
            &[layout::storage(0, SCREEN), layout::storage(1, SCREEN), layout::storage(2, SCREEN), layout::storage_read_write(3, SCREEN)],
        );
        let group = layout::bind_group(
            device,
            "ray_traced group 2: BVH",
            &layout,
            &[nodes.as_entire_binding(), packs.as_entire_binding(), meshes.as_entire_binding(), info.as_entire_binding()],
        );
        Ok(GpuBvh { layout, group, info, stack_entries: flat.stack_entries, bytes: flat.bytes(), triangles: flat.triangles })
    }

    /// Bytes on the device per triangle of the scene.
    pub fn bytes_per_triangle(&self) -> f64 {
        self.bytes as f64 / self.triangles.max(1) as f64
    }
}

/// The constants traverse.wgsl reads, with a traversal stack of `stack_size` entries.
pub fn traverse_source(stack_size: u32) -> String {
    let shared = constants(&[
        ("LEAF_BIT", Value::U32(FlatBvh::LEAF_BIT)),
        ("LEAF_COUNT_SHIFT", Value::U32(FlatBvh::LEAF_COUNT_SHIFT)),
        ("LEAF_START_MASK", Value::U32(FlatBvh::LEAF_START_MASK)),
        ("NO_ROOT", Value::U32(FlatBvh::NO_ROOT)),
        ("NO_MESH", Value::U32(NO_MESH)),
        ("STACK_SIZE", Value::U32(stack_size.max(1))),
        ("ROBUST_FAR", Value::F32(FlatBvh::ROBUST_FAR)),
        ("F32_MAX", Value::F32(f32::MAX)),
    ]);
    [shared.as_str(), include_str!("traverse.wgsl")].join("\n")
}
