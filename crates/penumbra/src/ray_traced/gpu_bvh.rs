//! penumbra-trace's BVH on the device (group 2 of traverse.wgsl), uploaded once per scene,
//! and the WGSL constants its traversal is composed with.
//!
//! The layout is [`penumbra_trace::FlatBvh`]'s tree: 4-wide nodes, triangles in packs of four
//! (nine rows of four floats, 144 bytes, the CPU's own packs, so a GPU lane computes what the
//! CPU's SIMD lane does; uploaded as three tables of one vertex's three rows each, so each
//! fits one storage binding up to 11M triangles on lavapipe), each pack's lane meshes (16
//! bytes), and the table of surfaces that let light through (surfaces.rs). Wide nodes halve the depth of a
//! binary tree and test four boxes with one vector's arithmetic per axis. The nodes' child
//! boxes are quantised to 8 bits per plane, rounded outward (quantize.rs): 64 bytes a node
//! with its child references instead of 112, three loads for the slab test instead of six;
//! the boxes only decide which nodes are opened, so answers stay the CPU's.
//!
//! All the arrays are storage buffers read as `array<vec4<…>>`, 16 bytes a load. (Textures
//! were measured too, before quantisation: on llvmpipe texel fetches were 13 % slower than
//! storage-buffer loads on `mesh-on-plane-loop3`, 3.87 against 4.46 M rays/s.)

use crate::Error;
use bytemuck::{Pod, Zeroable};
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgpu;
use penumbra_gpu::wgsl::{Value, constants};
use penumbra_gpu::GpuContext;
use penumbra_trace::FlatBvh;
use super::quantize::{QuantizedNode, quantize};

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

/// Why an array of `bytes` does not fit one storage binding of at most `limit` bytes.
fn check_fits(what: &str, bytes: u64, limit: u64, triangles: usize) -> Result<(), Error> {
    if bytes > limit {
        return Err(Error::Invalid(format!(
            "ray_traced: the scene's BVH ({triangles} triangles) needs a {bytes}-byte {what} buffer, more than this device's \
             {limit}-byte storage-buffer limit (max_storage_buffer_binding_size); split the scene or trace it with `reference`"
        )));
    }
    Ok(())
}

impl GpuBvh {
    /// Uploads `flat` and the surface table `surface_words` (surfaces.rs); fails with the sizes
    /// when an array exceeds what one storage binding of this device may hold.
    pub fn new(gpu: &GpuContext, flat: &FlatBvh, surface_words: &[u32]) -> Result<GpuBvh, Error> {
        let limits = gpu.device.limits();
        let limit = limits.max_storage_buffer_binding_size.min(limits.max_buffer_size);
        check_fits("node", 64 * flat.nodes.len() as u64, limit, flat.triangles)?;
        // Each of a pack's three vertices is a table of its own (traverse.wgsl's pack_row).
        check_fits("triangle-pack", 48 * flat.packs.len() as u64, limit, flat.triangles)?;
        check_fits("surface", 4 * surface_words.len() as u64, limit, flat.triangles)?;
        let device = &gpu.device;
        let storage = wgpu::BufferUsages::STORAGE;
        let nodes: Vec<QuantizedNode> = flat.nodes.iter().map(quantize).collect();
        let nodes = penumbra_gpu::buffer_init(device, "ray_traced: nodes", &nodes, storage);
        // A pack's rows are 3 · vertex + axis.
        let vertex_rows = |vertex: usize| -> Vec<[f32; 4]> { flat.packs.iter().flat_map(|rows| rows[3 * vertex..3 * vertex + 3].iter().copied()).collect() };
        let packs = [0, 1, 2].map(|vertex| penumbra_gpu::buffer_init(device, "ray_traced: triangle pack vertices", &vertex_rows(vertex), storage));
        let meshes = penumbra_gpu::buffer_init(device, "ray_traced: pack meshes", &flat.pack_meshes, storage);
        let info = GpuBvhInfo { root: flat.root, overflowed: 0, _pad: [0; 2] };
        let info = penumbra_gpu::buffer_init(device, "ray_traced: BVH info", &[info], storage | wgpu::BufferUsages::COPY_SRC | wgpu::BufferUsages::COPY_DST);
        let surfaces = penumbra_gpu::buffer_init(device, "ray_traced: surfaces", surface_words, storage);
        let entries: Vec<_> = (0..3)
            .map(|b| layout::storage(b, SCREEN))
            .chain([layout::storage_read_write(3, SCREEN), layout::storage(4, SCREEN), layout::storage(5, SCREEN), layout::storage(6, SCREEN)])
            .collect();
        let layout = layout::bind_group_layout(device, "ray_traced group 2: BVH", &entries);
        let buffers = [&nodes, &packs[0], &meshes, &info, &packs[1], &packs[2], &surfaces];
        let group = layout::bind_group(device, "ray_traced group 2: BVH", &layout, &buffers.map(|b| b.as_entire_binding()));
        let bytes = 64 * flat.nodes.len() + (144 + 16) * flat.packs.len() + 4 * surface_words.len();
        Ok(GpuBvh { layout, group, info, stack_entries: flat.stack_entries, bytes, triangles: flat.triangles })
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
        ("OPAQUE_SURFACE", Value::U32(super::surfaces::OPAQUE_SURFACE)),
        ("SURFACE_UNIFORM", Value::U32(super::surfaces::SURFACE_UNIFORM)),
        ("SURFACE_MASK", Value::U32(super::surfaces::SURFACE_MASK)),
        ("SURFACE_BLEND", Value::U32(super::surfaces::SURFACE_BLEND)),
        ("MATERIAL_WORDS", Value::U32(super::surfaces::MATERIAL_WORDS)),
    ]);
    [shared.as_str(), include_str!("traverse.wgsl")].join("\n")
}

#[cfg(test)]
mod tests {
    #[test]
    fn a_bvh_over_the_storage_limit_is_refused_with_both_sizes() {
        assert!(super::check_fits("triangle-pack", 1 << 20, 1 << 20, 10).is_ok());
        let error = super::check_fits("triangle-pack", 200_000_000, 134_217_728, 5_000_000).unwrap_err().to_string();
        for needed in ["200000000-byte triangle-pack", "134217728-byte storage-buffer limit", "5000000 triangles"] {
            assert!(error.contains(needed), "{error}");
        }
    }
}
