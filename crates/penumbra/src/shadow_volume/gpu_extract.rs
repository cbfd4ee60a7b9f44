//! `extract=gpu`: the silhouette and the volume triangles found by a compute shader
//! (extract.wgsl) from the edge table built once on the CPU, drawn indirectly.
//!
//! The stream holds the worst case of what it is given: 6 vertices a face (both caps) and 6 a
//! side (an edge of a closed mesh has at most one, of an open one as many as its faces). When
//! the whole scene's worst case is more than one storage binding holds (a 1M-triangle sphere:
//! 240 MB), the faces and edges are cut into chunks that each fit ([`chunks`]), and a light's
//! volumes are extracted and drawn a chunk at a time into the same stencil. The tables are
//! bound whole, each at most 16 bytes a face or edge, so one binding of lavapipe's 128 MiB
//! holds 8M faces (a face's own and welded indices are two tables for that). The casters of one
//! volume set (casters.rs) are consecutive in the tables, so a set is a range of faces and of
//! edges, extracted and counted apart, chunks planned per set.

use super::adjacency::{CasterMesh, REVERSED};
use super::silhouette::{CasterFlags, Extrusion, worst_case_edge_vertices};
use crate::Error;
use penumbra_gpu::layout::{self, SCREEN};
use penumbra_gpu::wgsl::GpuStruct;
use glam::Vec3;
use std::ops::Range;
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
    [shared.as_str(), GpuVolumeChunk::wgsl().as_str(), include_str!("extract.wgsl")].join("\n")
}

penumbra_gpu::gpu_struct! {
    /// `VolumeLight`, extract.wgsl's uniform: one light, one chunk of one volume set.
    struct GpuVolumeChunk as "VolumeLight" {
        /// (L, 1) for a point light, (−direction, 0) for a directional one.
        ws_light: [f32; 4],
        /// The stream's capacity in vertices.
        capacity: u32,
        /// The faces whose weights cs_weights finds, [first_weight_face, first_weight_face +
        /// weight_faces): the set's on its first chunk, none after.
        weight_faces: u32,
        /// silhouette::Extrusion's far_epsilon (0: to infinity).
        far_epsilon: f32,
        first_weight_face: u32,
        /// The chunk: faces [first_face, first_face + chunk_faces), edges likewise.
        first_face: u32,
        chunk_faces: u32,
        first_edge: u32,
        chunk_edges: u32,
    }
}

/// Faces and edges whose volume triangles one stream of `capacity` vertices holds.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Chunk {
    pub faces: Range<u32>,
    pub edges: Range<u32>,
}

/// The faces, then the edges, cut greedily into chunks whose worst case (6 vertices a face,
/// `edge_vertices[e]` an edge) fits `capacity`. `None` when one edge alone needs more.
pub fn chunks(faces: u32, edge_vertices: &[u32], capacity: u32) -> Option<Vec<Chunk>> {
    if capacity < 6 || edge_vertices.iter().any(|&v| v > capacity) {
        return None;
    }
    let mut chunks = Vec::new();
    let mut current = Chunk { faces: 0..0, edges: 0..0 };
    let mut used = 0u64;
    let mut face = 0;
    while face < faces {
        let room = ((capacity as u64 - used) / 6) as u32;
        if room == 0 {
            chunks.push(std::mem::replace(&mut current, Chunk { faces: face..face, edges: 0..0 }));
            used = 0;
            continue;
        }
        let n = room.min(faces - face);
        current.faces.end = face + n;
        used += 6 * n as u64;
        face += n;
    }
    for (e, &need) in (0u32..).zip(edge_vertices) {
        if used + need as u64 > capacity as u64 {
            chunks.push(std::mem::replace(&mut current, Chunk { faces: faces..faces, edges: e..e }));
            used = 0;
        }
        current.edges.end = e + 1;
        used += need as u64;
    }
    chunks.push(current);
    Some(chunks)
}

impl GpuVolumeChunk {
    /// `weights`: the faces whose weights this chunk finds.
    fn to_gpu(extrusion: &Extrusion, capacity: u32, weights: Range<u32>, chunk: &Chunk) -> GpuVolumeChunk {
        GpuVolumeChunk {
            ws_light: extrusion.ws_light.to_array(),
            capacity,
            weight_faces: weights.len() as u32,
            far_epsilon: extrusion.far_epsilon,
            first_weight_face: weights.start,
            first_face: chunk.faces.start,
            chunk_faces: chunk.faces.len() as u32,
            first_edge: chunk.edges.start,
            chunk_edges: chunk.edges.len() as u32,
        }
    }
}

fn storage(gpu: &GpuContext, label: &str, contents: &[u8], usage: wgpu::BufferUsages) -> wgpu::Buffer {
    // wgpu forbids empty bindings.
    let padded = [0u8; 16];
    let contents = if contents.is_empty() { &padded[..] } else { contents };
    gpu.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage: wgpu::BufferUsages::STORAGE | usage })
}

/// One volume set's faces (whose weights its first chunk finds) and chunks.
struct SetChunks {
    faces: Range<u32>,
    chunks: Vec<Chunk>,
}

pub struct GpuExtract {
    sets: Vec<SetChunks>,
    /// Per light, per set, per chunk: its uniform and the light's caster flags.
    light_groups: Vec<Vec<Vec<wgpu::BindGroup>>>,
    group: wgpu::BindGroup,
    /// The two DrawIndirectArgs (z-pass, z-fail), then the two append counters.
    pub draws: wgpu::Buffer,
    /// cs_weights, cs_caps, cs_edges, cs_finish.
    pipelines: [wgpu::ComputePipeline; 4],
}

/// The caster tables extract.wgsl reads, every caster's indices made global.
struct Tables {
    positions: Vec<[f32; 4]>,
    /// Per face: the caster's own vertex indices and the caster's index (`face_vertices` in
    /// extract.wgsl), and the welded indices (`face_welded`).
    face_vertices: Vec<[u32; 4]>,
    face_welded: Vec<[u32; 4]>,
    edges: Vec<[u32; 4]>,
    adjacency: Vec<u32>,
    /// Each edge's worst case in stream vertices (silhouette::worst_case_vertices).
    edge_vertices: Vec<u32>,
    /// Where each caster's faces and edges begin, and one past the last caster's.
    face_starts: Vec<u32>,
    edge_starts: Vec<u32>,
}

impl Tables {
    fn new(casters: &[(&CasterMesh, &[Vec3], bool)]) -> Tables {
        let mut t = Tables {
            positions: Vec::new(),
            face_vertices: Vec::new(),
            face_welded: Vec::new(),
            edges: Vec::new(),
            adjacency: Vec::new(),
            edge_vertices: Vec::new(),
            face_starts: Vec::new(),
            edge_starts: Vec::new(),
        };
        for (index, (mesh, ws_positions, two_sided)) in casters.iter().enumerate() {
            let (vertex_base, face_base, entry_base) = (t.positions.len() as u32, t.face_vertices.len() as u32, t.adjacency.len() as u32);
            t.face_starts.push(face_base);
            t.edge_starts.push(t.edges.len() as u32);
            t.positions.extend(ws_positions.iter().map(|p| p.extend(1.0).to_array()));
            t.face_vertices.extend(mesh.triangles.iter().map(|tri| [tri[0] + vertex_base, tri[1] + vertex_base, tri[2] + vertex_base, index as u32]));
            t.face_welded.extend(mesh.welded.iter().map(|w| [w[0] + vertex_base, w[1] + vertex_base, w[2] + vertex_base, 0]));
            t.edges.extend(mesh.edges.iter().map(|e| [e.v[0] + vertex_base, e.v[1] + vertex_base, e.first + entry_base, e.count]));
            t.edge_vertices.extend(mesh.edges.iter().map(|e| worst_case_edge_vertices(*two_sided, e.count)));
            t.adjacency.extend(mesh.adjacency.iter().map(|a| ((a & !REVERSED) + face_base) | (a & REVERSED)));
        }
        t.face_starts.push(t.face_vertices.len() as u32);
        t.edge_starts.push(t.edges.len() as u32);
        t
    }

    /// The faces and edges of the casters `casters`.
    fn set_ranges(&self, casters: &Range<usize>) -> (Range<u32>, Range<u32>) {
        (self.face_starts[casters.start]..self.face_starts[casters.end], self.edge_starts[casters.start]..self.edge_starts[casters.end])
    }
}

/// The volume triangles of one light (or one chunk), `capacity` vec4 vertices, which the
/// volume pass draws from.
pub fn stream_buffer(gpu: &GpuContext, capacity: u32) -> wgpu::Buffer {
    gpu.device.create_buffer(&wgpu::BufferDescriptor {
        label: Some("shadow_volume stream"),
        size: 16 * capacity as u64,
        usage: wgpu::BufferUsages::VERTEX | wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
        mapped_at_creation: false,
    })
}

/// The stream's capacity and each set's chunks: the largest set's worst case when it fits in
/// `max_vertices`, else chunks of at most that.
fn plan(tables: &Tables, sets: &[Range<usize>], max_vertices: u64) -> Result<(u32, Vec<SetChunks>), Error> {
    let ranges: Vec<(Range<u32>, Range<u32>)> = sets.iter().map(|s| tables.set_ranges(s)).collect();
    let worst = |(faces, edges): &(Range<u32>, Range<u32>)| 6 * faces.len() as u64 + tables.edge_vertices[edges.start as usize..edges.end as usize].iter().map(|&v| v as u64).sum::<u64>();
    let total = ranges.iter().map(worst).max().unwrap_or(0);
    let capacity = total.clamp(6, max_vertices.min(u32::MAX as u64)) as u32;
    let planned = ranges
        .into_iter()
        .map(|(faces, edges)| {
            let set_chunks = chunks(faces.len() as u32, &tables.edge_vertices[edges.start as usize..edges.end as usize], capacity)
                .ok_or_else(|| Error::Invalid("shadow_volume: one edge's volume is larger than this device's storage buffers; use extract=cpu".into()))?;
            let (f0, e0) = (faces.start, edges.start);
            let offset = |c: Chunk| Chunk { faces: c.faces.start + f0..c.faces.end + f0, edges: c.edges.start + e0..c.edges.end + e0 };
            Ok(SetChunks { faces, chunks: set_chunks.into_iter().map(offset).collect() })
        })
        .collect::<Result<_, Error>>()?;
    Ok((capacity, planned))
}

impl GpuExtract {
    /// Uploads every caster (vertices, faces, edges, adjacency; indices made global) and one
    /// uniform per light, set and chunk, and makes the stream they are extracted into (returned
    /// beside), of at most `stream_bytes`. `casters` are (geometry, positions, cast two-sided);
    /// `lights[l]` is (its extrusion, flags per caster); `sets` the casters of each volume set.
    pub fn new(
        gpu: &GpuContext,
        casters: &[(&CasterMesh, &[Vec3], bool)],
        lights: &[(Extrusion, Vec<CasterFlags>)],
        sets: &[Range<usize>],
        stream_bytes: u64,
    ) -> Result<(GpuExtract, wgpu::Buffer), Error> {
        let limit = gpu.device.limits().max_storage_buffer_binding_size.min(gpu.device.limits().max_buffer_size);
        let tables = Tables::new(casters);
        let (capacity, planned) = plan(&tables, sets, stream_bytes / 16)?;
        let chunk_total: usize = planned.iter().map(|s| s.chunks.len()).sum();
        if chunk_total > planned.len() {
            log::info!("shadow_volume: volumes extracted in {chunk_total} chunks of at most {} bytes", 16 * capacity as u64);
        }
        let Tables { positions, face_vertices, face_welded, edges, adjacency, .. } = tables;
        let faces = face_vertices.len();
        let largest = (16 * positions.len()).max(16 * faces).max(16 * edges.len()).max(4 * adjacency.len()) as u64;
        if largest > limit {
            return Err(Error::Invalid(format!(
                "shadow_volume: the caster tables need a {largest}-byte buffer ({} faces, {} edges), more than this device's {limit}-byte storage buffers; use extract=cpu",
                faces,
                edges.len()
            )));
        }
        let limits = gpu.device.limits();
        // The caster flags and the eight tables of extract.wgsl.
        if limits.max_storage_buffers_per_shader_stage < 9 {
            return Err(Error::Invalid(format!(
                "shadow_volume: extract=gpu binds 9 storage buffers, more than this device's {}; use extract=cpu",
                limits.max_storage_buffers_per_shader_stage
            )));
        }
        let groups_x = limits.max_compute_workgroups_per_dimension;
        if (faces.max(edges.len()) as u64).div_ceil(WORKGROUP as u64) > groups_x as u64 * groups_x as u64 {
            return Err(Error::Invalid(format!("shadow_volume: {faces} faces are too many for one dispatch; use extract=cpu")));
        }
        let stream = stream_buffer(gpu, capacity);
        let device = &gpu.device;
        let light_layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor {
            label: Some("shadow_volume extract light"),
            entries: &[layout::uniform(0, SCREEN), layout::storage(1, SCREEN)],
        });
        // Read-only tables 0–3 and 7 (the welded face indices, added last), read-write 4–6.
        let compute = wgpu::ShaderStages::COMPUTE;
        let entries: Vec<wgpu::BindGroupLayoutEntry> = (0..4)
            .map(|b| layout::storage(b, compute))
            .chain((4..7).map(|b| layout::storage_read_write(b, compute)))
            .chain([layout::storage(7, compute)])
            .collect();
        let layout = device.create_bind_group_layout(&wgpu::BindGroupLayoutDescriptor { label: Some("shadow_volume extract"), entries: &entries });
        let light_groups = lights
            .iter()
            .map(|(extrusion, flags)| {
                let bits: Vec<u32> = flags.iter().map(|f| f.to_gpu()).collect();
                let flags = storage(gpu, "shadow_volume caster flags", bytemuck::cast_slice(&bits), wgpu::BufferUsages::empty());
                let group = |set: &SetChunks, k: usize, chunk: &Chunk| {
                    let uniform = GpuVolumeChunk::to_gpu(extrusion, capacity, if k == 0 { set.faces.clone() } else { 0..0 }, chunk);
                    let uniform = penumbra_gpu::uniform_buffer(device, "shadow_volume light chunk", &uniform);
                    device.create_bind_group(&wgpu::BindGroupDescriptor {
                        label: Some("shadow_volume extract light"),
                        layout: &light_layout,
                        entries: &[
                            wgpu::BindGroupEntry { binding: 0, resource: uniform.as_entire_binding() },
                            wgpu::BindGroupEntry { binding: 1, resource: flags.as_entire_binding() },
                        ],
                    })
                };
                planned.iter().map(|set| set.chunks.iter().enumerate().map(|(k, chunk)| group(set, k, chunk)).collect()).collect()
            })
            .collect();
        let none = wgpu::BufferUsages::empty();
        let weights = device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("shadow_volume face weights"),
            size: 4 * faces.max(4) as u64,
            usage: wgpu::BufferUsages::STORAGE,
            mapped_at_creation: false,
        });
        let draws = storage(gpu, "shadow_volume draws", &[0u8; 40], wgpu::BufferUsages::INDIRECT | wgpu::BufferUsages::COPY_SRC);
        let buffers = [
            storage(gpu, "shadow_volume positions", bytemuck::cast_slice(&positions), none),
            storage(gpu, "shadow_volume face vertices", bytemuck::cast_slice(&face_vertices), none),
            storage(gpu, "shadow_volume edges", bytemuck::cast_slice(&edges), none),
            storage(gpu, "shadow_volume adjacency", bytemuck::cast_slice(&adjacency), none),
            storage(gpu, "shadow_volume welded face vertices", bytemuck::cast_slice(&face_welded), none),
        ];
        let resources = [&buffers[0], &buffers[1], &buffers[2], &buffers[3], &weights, &stream, &draws, &buffers[4]];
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
        let extract = GpuExtract {
            sets: planned,
            light_groups,
            group,
            draws,
            pipelines: [pipeline("cs_weights"), pipeline("cs_caps"), pipeline("cs_edges"), pipeline("cs_finish")],
        };
        Ok((extract, stream))
    }

    /// How many chunks volume set `set` of each light is extracted in.
    pub fn chunk_count(&self, set: usize) -> usize {
        self.sets[set].chunks.len()
    }

    /// Workgroups for `n` threads: 1D while it fits, else 2D (extract.wgsl's thread_index).
    fn groups(gpu: &GpuContext, n: u32) -> (u32, u32) {
        let total = n.div_ceil(WORKGROUP);
        let max = gpu.device.limits().max_compute_workgroups_per_dimension;
        if total <= max { (total, 1) } else { (max, total.div_ceil(max)) }
    }

    /// Chunk `chunk` of volume set `set` of light `light`'s volume into the stream and the
    /// indirect draws; a set's first chunk also finds the weight of each of its faces.
    pub fn record(&self, gpu: &GpuContext, encoder: &mut wgpu::CommandEncoder, light: usize, set: usize, chunk: usize, stamps: Option<PassTimestamps<'_>>) {
        let mut pass = encoder.begin_compute_pass(&wgpu::ComputePassDescriptor {
            label: Some("shadow_volume extract"),
            timestamp_writes: stamps.as_ref().map(|t| t.compute()),
        });
        pass.set_bind_group(1, &self.light_groups[light][set][chunk], &[]);
        pass.set_bind_group(2, &self.group, &[]);
        let range = &self.sets[set].chunks[chunk];
        let weights = if chunk == 0 { self.sets[set].faces.len() as u32 } else { 0 };
        let dispatches = [(&self.pipelines[0], weights), (&self.pipelines[1], range.faces.len() as u32), (&self.pipelines[2], range.edges.len() as u32)];
        for (pipeline, n) in dispatches {
            let (x, y) = Self::groups(gpu, n);
            if x > 0 {
                pass.set_pipeline(pipeline);
                pass.dispatch_workgroups(x, y, 1);
            }
        }
        pass.set_pipeline(&self.pipelines[3]);
        pass.dispatch_workgroups(1, 1, 1);
    }
}

#[cfg(test)]
mod tests {
    use super::{Chunk, GpuVolumeChunk, chunks};

    #[test]
    fn the_chunk_uniform_has_its_wgsl_layout() {
        assert_eq!(penumbra_gpu::wgsl::check_layout::<GpuVolumeChunk>(), Ok(()));
    }

    /// Every face and edge in exactly one chunk, in order, each chunk's worst case within the
    /// capacity.
    #[test]
    fn chunks_cover_everything_once_within_the_capacity() {
        let edges: Vec<u32> = (0..1000).map(|e| 6 * (1 + e % 3)).collect();
        for (faces, capacity) in [(0u32, 18u32), (10, 18), (500, 600), (500, 1_000_000), (333, 97), (0, 18)] {
            let all = chunks(faces, &edges, capacity).unwrap();
            let (mut next_face, mut next_edge) = (0, 0);
            for Chunk { faces: f, edges: e } in &all {
                assert_eq!((f.start, e.start), (next_face, next_edge), "{all:?}");
                let need = 6 * f.len() as u64 + edges[e.start as usize..e.end as usize].iter().map(|&v| v as u64).sum::<u64>();
                assert!(need <= capacity as u64, "{need} > {capacity}");
                (next_face, next_edge) = (f.end, e.end);
            }
            assert_eq!((next_face, next_edge), (faces, edges.len() as u32));
            if 6 * faces as u64 + edges.iter().map(|&v| v as u64).sum::<u64>() <= capacity as u64 {
                assert_eq!(all.len(), 1);
            }
        }
        assert_eq!(chunks(10, &[24], 18), None, "an edge larger than the stream");
    }
}
