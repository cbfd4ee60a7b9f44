// penumbra_trace's sampling and ray-offset arithmetic on the GPU, step for step, so that a GPU
// pixel draws the directions and ray origins the reference draws for it: shared by ray_traced's
// shadow rays (trace.wgsl) and the ray_traced ambient occlusion. Needs pcg.wgsl; OFFSET_RELATIVE
// and ONE_BELOW (the largest f32 below 1) come from Rust.

// ε(p) of RayOffset::epsilon: relative to the point's largest coordinate, at least `floor`.
fn offset_epsilon_with(p: vec3<f32>, floor: f32) -> f32 {
    let a = abs(p);
    return max(OFFSET_RELATIVE * max(max(a.x, a.y), a.z), floor);
}

// glam's normalize_or_zero.
fn normalize_or_zero(v: vec3<f32>) -> vec3<f32> {
    let rcp = 1.0 / sqrt(dot(v, v));
    if abs(rcp) <= F32_MAX && rcp > 0.0 {
        return v * rcp;
    }
    return vec3<f32>(0.0);
}

// sampling::stratified_2d: sample `index` on a grid of m × m cells (m = ⌊√count⌋) in [0, 1)²,
// a plain jitter beyond the grid.
fn stratified_2d_grid(index: u32, m: u32, rng: ptr<function, Pcg32>) -> vec2<f32> {
    let jitter_x = pcg_next_f32(rng);
    let jitter = vec2<f32>(jitter_x, pcg_next_f32(rng));
    if index < m * m {
        let cell = vec2<f32>(f32(index % m), f32(index / m));
        return min((cell + jitter) / f32(m), vec2<f32>(ONE_BELOW));
    }
    return jitter;
}

// sampling::permute: stratum `i` of `n` under the bijection keyed by `key` (cycle-walking a
// keyed hash over the next power of two).
fn permute(i: u32, n: u32, key: u32) -> u32 {
    if n <= 1u {
        return 0u;
    }
    let bits = 32u - countLeadingZeros(n - 1u);
    var mask = 0xffffffffu;
    if bits < 32u {
        mask = (1u << bits) - 1u;
    }
    let shift = (bits + 1u) / 2u;
    var x = i;
    loop {
        x = (x ^ key) & mask;
        x = (x * 0x2c1b3c6du) & mask;
        x ^= x >> shift;
        x = ((x + (key >> 7u)) * 0x297a2d39u) & mask;
        x ^= x >> shift;
        if x < n {
            break;
        }
    }
    return x;
}

// sampling::concentric_disk (Shirley & Chiu 97).
fn concentric_disk(u: vec2<f32>) -> vec2<f32> {
    let o = 2.0 * u - vec2<f32>(1.0);
    if o.x == 0.0 && o.y == 0.0 {
        return vec2<f32>(0.0);
    }
    var r: f32;
    var theta: f32;
    if abs(o.x) > abs(o.y) {
        r = o.x;
        theta = (0.25 * PI) * (o.y / o.x);
    } else {
        r = o.y;
        theta = 0.5 * PI - (0.25 * PI) * (o.x / o.y);
    }
    return r * vec2<f32>(cos(theta), sin(theta));
}

// ambient_occlusion::cosine_direction: a cosine-weighted direction around the unit normal n
// (Malley's method: a uniform point on the disk lifted to the hemisphere).
fn cosine_direction(n: vec3<f32>, u: vec2<f32>) -> vec3<f32> {
    let d = concentric_disk(u);
    let z = sqrt(max(1.0 - dot(d, d), 0.0));
    let basis = orthonormal_pair(n);
    let v = d.x * basis[0] + d.y * basis[1] + z * n;
    // glam's normalize_or(n).
    let rcp = 1.0 / sqrt(dot(v, v));
    if abs(rcp) <= F32_MAX && rcp > 0.0 {
        return v * rcp;
    }
    return n;
}
