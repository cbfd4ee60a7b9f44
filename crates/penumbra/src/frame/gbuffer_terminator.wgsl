// G-buffer pass, `--terminator offset`: the shadow offset of each fragment, the WGSL twin of
// penumbra_scene::terminator::shadow_offset (Hanika 2021) along the shading normal. Composed
// after gbuffer.wgsl, in a module that starts with `enable primitive_index;`. VERTEX_WORDS is
// generated (the size of GpuVertex in 32-bit words: position xyz, normal xyz, material, mesh,
// uv).

// The scene's vertex and index buffers, read as words.
@group(0) @binding(2) var<storage, read> vertex_words: array<f32>;
@group(0) @binding(3) var<storage, read> index_words: array<u32>;

fn vertex_position(v: u32) -> vec3<f32> {
    let w = v * VERTEX_WORDS;
    return vec3<f32>(vertex_words[w], vertex_words[w + 1u], vertex_words[w + 2u]);
}

fn vertex_normal(v: u32) -> vec3<f32> {
    let w = v * VERTEX_WORDS + 3u;
    return normalize(vec3<f32>(vertex_words[w], vertex_words[w + 1u], vertex_words[w + 2u]));
}

// Barycentric coordinates of p in the triangle (a, b, c), clamped into it (p is interpolated
// on it, up to rounding).
fn barycentrics(p: vec3<f32>, a: vec3<f32>, b: vec3<f32>, c: vec3<f32>) -> vec3<f32> {
    let e0 = b - a;
    let e1 = c - a;
    let e2 = p - a;
    let d00 = dot(e0, e0);
    let d01 = dot(e0, e1);
    let d11 = dot(e1, e1);
    let d20 = dot(e2, e0);
    let d21 = dot(e2, e1);
    let denom = d00 * d11 - d01 * d01;
    if denom <= 0.0 {
        return vec3<f32>(1.0, 0.0, 0.0);
    }
    let v = (d11 * d20 - d01 * d21) / denom;
    let w = (d00 * d21 - d01 * d20) / denom;
    let clamped = max(vec3<f32>(1.0 - v - w, v, w), vec3<f32>(0.0));
    return clamped / (clamped.x + clamped.y + clamped.z);
}

@fragment
fn fs_gbuffer_offset(in: VertexOut, @builtin(front_facing) front_facing: bool, @builtin(primitive_index) primitive: u32) -> GbufferOut {
    var out = gbuffer_out(in, front_facing);
    let t = 3u * (in.first_triangle + primitive);
    let i = vec3<u32>(index_words[t], index_words[t + 1u], index_words[t + 2u]);
    let a = vertex_position(i.x);
    let b = vertex_position(i.y);
    let c = vertex_position(i.z);
    // The vertex normals on the side the camera sees, like the shading normal.
    let side = select(-1.0, 1.0, front_facing);
    let na = side * vertex_normal(i.x);
    let nb = side * vertex_normal(i.y);
    let nc = side * vertex_normal(i.z);
    // A flat triangle's point stays put, exactly (its tangent planes hold it).
    if all(na == nb) && all(nb == nc) {
        return out;
    }
    let p = in.ws_position;
    let bary = barycentrics(p, a, b, c);
    let offset = bary.x * max(dot(a - p, na), 0.0) * na + bary.y * max(dot(b - p, nb), 0.0) * nb + bary.z * max(dot(c - p, nc), 0.0) * nc;
    out.ws_normal.w = max(dot(offset, out.ws_normal.xyz), 0.0);
    return out;
}
