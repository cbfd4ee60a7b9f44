// Shadow volumes, GPU silhouette extraction: silhouette.rs's `extract` as dispatches.
// cs_weights: each face's weight w_f (every face of a volume set, once per light); then per
// chunk (a range of faces and a range of edges whose worst case fits the stream,
// gpu_extract.rs): cs_caps, the caps of the chunk's faces; cs_edges, each of its edges'
// multiplicity and sides; cs_finish, the two indirect draws. Triangles are appended with
// atomics, z-pass ones from the start of `stream` upwards and z-fail ones from its end
// downwards; their order differs from the CPU's, but the wrapping stencil sum does not depend
// on it, nor on the chunks. The uniform `VolumeLight` is declared in gpu_extract.rs
// (`GpuVolumeChunk`, gpu_struct!) and composed in front of this file.

struct Draws {
    // Two DrawIndirectArgs: z-pass, then z-fail.
    args: array<u32, 8>,
    // Vertices appended so far: z-pass, z-fail. cs_finish resets them for the next light.
    counts: array<atomic<u32>, 2>,
};

// Generated from Rust (gpu_extract::source): ZFAIL, TWO_SIDED, CASTS, the bits of caster_flags
// (silhouette::CasterFlags::to_gpu); REVERSED (adjacency::REVERSED: the face walks the edge
// from v[1] to v[0]); EDGE_ON_RELATIVE (silhouette::EDGE_ON_RELATIVE); WORKGROUP.

@group(1) @binding(0) var<uniform> light: VolumeLight;
@group(1) @binding(1) var<storage, read> caster_flags: array<u32>;

@group(2) @binding(0) var<storage, read> positions: array<vec4<f32>>;
// Per face, the caster's own vertex indices (caps) and, in w, the caster's index; and the
// welded indices (facing, extrusion). Two tables, not one of 32-byte faces, so that 5M faces
// still fit one storage binding each.
@group(2) @binding(1) var<storage, read> face_vertices: array<vec4<u32>>;
@group(2) @binding(7) var<storage, read> face_welded: array<vec4<u32>>;
// v[0], v[1], first adjacency entry, entry count.
@group(2) @binding(2) var<storage, read> edges: array<vec4<u32>>;
@group(2) @binding(3) var<storage, read> adjacency: array<u32>;
@group(2) @binding(4) var<storage, read_write> weights: array<i32>;
@group(2) @binding(5) var<storage, read_write> stream: array<vec4<f32>>;
@group(2) @binding(6) var<storage, read_write> draws: Draws;

// Dispatches are 2D when one dimension's 65535 groups of WORKGROUP are not enough.
fn thread_index(group: vec3<u32>, groups: vec3<u32>, local: u32) -> u32 {
    return (group.y * groups.x + group.x) * WORKGROUP + local;
}

fn max_abs(v: vec3<f32>) -> f32 {
    let a = abs(v);
    return max(a.x, max(a.y, a.z));
}

fn facing(a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> i32 {
    let e1 = b - a;
    let e2 = c - a;
    let to_light = light.ws_light.xyz - a * light.ws_light.w;
    let d = dot(cross(e1, e2), to_light);
    let margin = EDGE_ON_RELATIVE * max_abs(e1) * max_abs(e2) * max_abs(to_light);
    return select(select(0, -1, d < -margin), 1, d > margin);
}

// silhouette::Extrusion::extrude.
fn extrude(p: vec3<f32>) -> vec4<f32> {
    let direction = p * light.ws_light.w - light.ws_light.xyz;
    let epsilon = light.far_epsilon;
    if epsilon == 0.0 {
        return vec4<f32>(direction, 0.0);
    }
    let anchor = select(p, light.ws_light.xyz, light.ws_light.w != 0.0);
    return vec4<f32>(direction + anchor * epsilon, epsilon);
}

// silhouette::Extrusion::apex: a directional light's one point at infinity.
fn apex() -> bool {
    return light.ws_light.w == 0.0 && light.far_epsilon == 0.0;
}

// The first of `n` stream slots for a z-pass or a z-fail caster.
fn allocate(zfail: bool, n: u32) -> u32 {
    if zfail {
        return light.capacity - atomicAdd(&draws.counts[1], n) - n;
    }
    return atomicAdd(&draws.counts[0], n);
}

@compute @workgroup_size(WORKGROUP)
fn cs_weights(@builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
              @builtin(local_invocation_index) local: u32) {
    let i = thread_index(group, groups, local);
    if i >= light.weight_faces {
        return;
    }
    let f = light.first_weight_face + i;
    let vertices = face_vertices[f];
    let welded = face_welded[f];
    let flags = caster_flags[vertices.w];
    var weight = 0;
    if (flags & CASTS) != 0u {
        let s = facing(positions[welded.x].xyz, positions[welded.y].xyz, positions[welded.z].xyz);
        weight = select(0, s, s > 0 || (flags & TWO_SIDED) != 0u);
    }
    weights[f] = weight;
}

@compute @workgroup_size(WORKGROUP)
fn cs_caps(@builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
           @builtin(local_invocation_index) local: u32) {
    let i = thread_index(group, groups, local);
    if i >= light.chunk_faces {
        return;
    }
    let f = light.first_face + i;
    let vertices = face_vertices[f];
    let welded = face_welded[f];
    let flags = caster_flags[vertices.w];
    let weight = weights[f];
    let zfail = (flags & ZFAIL) != 0u;
    // z-pass needs no caps on a closed mesh (see silhouette.rs).
    if weight == 0 || !(zfail || (flags & TWO_SIDED) != 0u) {
        return;
    }
    let order = select(vec3<u32>(0u, 2u, 1u), vec3<u32>(0u, 1u, 2u), weight > 0);
    let dark_cap = zfail && !apex();
    let base = allocate(zfail, select(3u, 6u, dark_cap));
    stream[base] = positions[vertices[order.x]];
    stream[base + 1u] = positions[vertices[order.y]];
    stream[base + 2u] = positions[vertices[order.z]];
    if dark_cap {
        stream[base + 3u] = extrude(positions[welded[order.z]].xyz);
        stream[base + 4u] = extrude(positions[welded[order.y]].xyz);
        stream[base + 5u] = extrude(positions[welded[order.x]].xyz);
    }
}

@compute @workgroup_size(WORKGROUP)
fn cs_edges(@builtin(workgroup_id) group: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>,
            @builtin(local_invocation_index) local: u32) {
    let i = thread_index(group, groups, local);
    if i >= light.chunk_edges {
        return;
    }
    let e = light.first_edge + i;
    let edge = edges[e];
    var m = 0;
    for (var k = 0u; k < edge.w; k++) {
        let entry = adjacency[edge.z + k];
        let weight = weights[entry & ~REVERSED];
        m += select(weight, -weight, (entry & REVERSED) != 0u);
    }
    if m == 0 {
        return;
    }
    let zfail = (caster_flags[face_vertices[adjacency[edge.z] & ~REVERSED].w] & ZFAIL) != 0u;
    let ends = select(vec2<u32>(edge.y, edge.x), vec2<u32>(edge.x, edge.y), m > 0);
    let a = positions[ends.x];
    let b = positions[ends.y];
    let single = apex();
    let per_side = select(6u, 3u, single);
    let sides = u32(abs(m));
    var at = allocate(zfail, sides * per_side);
    // silhouette::push_side
    for (var i = 0u; i < sides; i++) {
        let a_far = extrude(a.xyz);
        if single {
            stream[at] = b;
            stream[at + 1u] = a;
            stream[at + 2u] = a_far;
        } else {
            let b_far = extrude(b.xyz);
            stream[at] = a;
            stream[at + 1u] = a_far;
            stream[at + 2u] = b;
            stream[at + 3u] = b_far;
            stream[at + 4u] = b;
            stream[at + 5u] = a_far;
        }
        at += per_side;
    }
}

@compute @workgroup_size(1)
fn cs_finish() {
    let zpass = atomicLoad(&draws.counts[0]);
    let zfail = atomicLoad(&draws.counts[1]);
    draws.args = array<u32, 8>(zpass, 1u, 0u, 0u, zfail, 1u, light.capacity - zfail, 0u);
    atomicStore(&draws.counts[0], 0u);
    atomicStore(&draws.counts[1], 0u);
}
