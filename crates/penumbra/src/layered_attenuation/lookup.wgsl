// Technique `layered_attenuation`, the lookup: S_l at each G-buffer point from its light's
// layered attenuation map (build.rs). The receiver's shadow point is projected into the centre
// view; in each texel of its 2 × 2 bilinear neighbourhood the layer nearest the receiver's
// tangent plane (within depth_tolerance · its distance from the centre) is its layer there,
// and S = Σ w_i V_i / Σ w_i over that layer's mask, w_i the kernel of light sample i at the
// receiver (`point_kernel`), blended bilinearly over the texels that matched. Needs
// common/emitter_points.wgsl, the OUTPUT_* constants and `Layered`, the map's uniform (declared
// in mod.rs: `GpuLayered`, gpu_struct!).

// What the pass writes: S_l or one of the debug AOVs (`Output` in mod.rs).
override OUTPUT: u32 = 0u;

@group(1) @binding(0) var<uniform> light: Light;
@group(2) @binding(0) var<uniform> map: Layered;
@group(2) @binding(1) var<storage, read> points: array<EmitterPoint>;
// Per texel, its layers.
@group(2) @binding(2) var<storage, read> counts: array<u32>;
// Per texel and layer: the distance along the texel's ray (f32 bits), then the mask words.
@group(2) @binding(3) var<storage, read> records: array<u32>;
// Per light: receivers that no stored layer matched, and receivers outside the centre view.
@group(2) @binding(4) var<storage, read_write> outside: array<atomic<u32>>;

const NO_LAYER: u32 = 0xffffffffu;
// Where a receiver falls (`Lookup.outcome`, and the outside_layers AOV's values).
const MATCHED: u32 = 0u;
const NO_MATCHING_LAYER: u32 = 1u;
const OUTSIDE_VIEW: u32 = 2u;

// The side whose map this invocation reads (`choose_side`); side 1's texels follow side 0's.
var<private> side: u32 = 0u;

fn choose_side(p: vec3<f32>) {
    side = select(0u, 1u, map.sides == 2u && dot(map.ws_side_plane, vec4<f32>(p, 1.0)) < 0.0);
}

fn texel_number(texel: vec2<u32>) -> u32 {
    return (side * map.size + texel.y) * map.size + texel.x;
}

fn record_index(texel: vec2<u32>, k: u32) -> u32 {
    return (texel_number(texel) * map.layers + k) * (1u + map.words);
}

fn texel_count(texel: vec2<u32>) -> u32 {
    return counts[texel_number(texel)];
}

// The unit world direction through the centre of `texel` (view.rs's texel_ray).
fn texel_ray(texel: vec2<u32>) -> vec3<f32> {
    let s = f32(map.size);
    let ndc = vec2<f32>(2.0 * (f32(texel.x) + 0.5) / s - 1.0, 1.0 - 2.0 * (f32(texel.y) + 0.5) / s);
    let m = map.view_from_world[side];
    let r = mat3x3<f32>(m[0].xyz, m[1].xyz, m[2].xyz);
    return normalize(transpose(r) * vec3<f32>(ndc * map.tan_half[side], -1.0));
}

// The record of the layer of `texel` nearest the plane through `p` with normal `n`, if within
// `tolerance` metres of it. The plane rather than the depth along the ray: a receiver seen at a
// grazing angle from the centre changes depth fast from texel to texel, but stays on its plane.
fn matching_layer(texel: vec2<u32>, p: vec3<f32>, n: vec3<f32>, tolerance: f32) -> u32 {
    let dir = texel_ray(texel);
    var best = NO_LAYER;
    var best_distance = tolerance;
    for (var k = 0u; k < texel_count(texel); k += 1u) {
        let index = record_index(texel, k);
        let distance = abs(dot(n, map.ws_eye + bitcast<f32>(records[index]) * dir - p));
        if distance <= best_distance {
            best = index;
            best_distance = distance;
        }
    }
    return best;
}

// The record of the layer of `texel` nearest in depth to `depth` (NO_LAYER in an empty texel).
fn nearest_layer(texel: vec2<u32>, depth: f32) -> u32 {
    var best = NO_LAYER;
    var best_distance = 3.4e38;
    for (var k = 0u; k < texel_count(texel); k += 1u) {
        let index = record_index(texel, k);
        let distance = abs(bitcast<f32>(records[index]) - depth);
        if distance < best_distance {
            best = index;
            best_distance = distance;
        }
    }
    return best;
}

// The receiver's continuous texel position in the centre view (texel centres at integers),
// or a negative x outside the view.
fn centre_view_texel(p: vec3<f32>) -> vec2<f32> {
    let v = (map.view_from_world[side] * vec4<f32>(p, 1.0)).xyz;
    let ndc = v.xy / (-v.z * map.tan_half[side]);
    if !(-v.z > 0.0) || any(abs(ndc) > vec2<f32>(1.0)) {
        return vec2<f32>(-1.0);
    }
    return vec2<f32>(0.5 + 0.5 * ndc.x, 0.5 - 0.5 * ndc.y) * f32(map.size) - 0.5;
}

fn clamp_texel(f: vec2<f32>) -> vec2<u32> {
    return vec2<u32>(clamp(f, vec2<f32>(0.0), vec2<f32>(f32(map.size - 1u))));
}

struct Lookup {
    s: f32,
    outcome: u32,
};

fn layered_lookup(surface: Surface) -> Lookup {
    let p = shadow_point(surface);
    choose_side(p);
    let n = surface.ws_normal;
    let f = centre_view_texel(p);
    if f.x < -0.75 {
        // Lit: outside the view nothing was recorded, as outside a shadow map.
        return Lookup(1.0, OUTSIDE_VIEW);
    }
    let origin = floor(f);
    let t = f - origin;
    let tolerance = map.depth_tolerance * length(p - map.ws_eye);
    var index: array<u32, 4>;
    var weight: array<f32, 4>;
    var outcome = NO_MATCHING_LAYER;
    for (var j = 0u; j < 4u; j += 1u) {
        let offset = vec2<f32>(f32(j & 1u), f32(j >> 1u));
        let w = select(1.0 - t, t, offset > vec2<f32>(0.5));
        // Never quite 0: a matched texel always counts.
        weight[j] = w.x * w.y + 1e-6;
        index[j] = matching_layer(clamp_texel(origin + offset), p, n, tolerance);
        if index[j] != NO_LAYER {
            outcome = MATCHED;
        }
    }
    if outcome == NO_MATCHING_LAYER {
        // The nearest texel's layer nearest in depth stands in alone.
        index[0] = nearest_layer(clamp_texel(round(f)), length(p - map.ws_eye));
        if index[0] == NO_LAYER {
            return Lookup(1.0, outcome);
        }
    }
    var seen = vec4<f32>(0.0);
    var total = 0.0;
    // A mask word at a time, each texel's word read once for its 32 samples: storage reads, not
    // the kernels, are what this loop costs on a software rasterizer.
    for (var word = 0u; word < map.words; word += 1u) {
        var masks = vec4<u32>(0u);
        for (var j = 0u; j < 4u; j += 1u) {
            if index[j] != NO_LAYER {
                masks[j] = records[index[j] + 1u + word];
            }
        }
        let end = min(map.points, 32u * (word + 1u));
        for (var i = 32u * word; i < end; i += 1u) {
            let w = point_kernel(points[i], surface.ws_position, n);
            if w > 0.0 {
                total += w;
                let bit = vec4<u32>(1u << (i % 32u));
                seen += w * vec4<f32>((masks & bit) != vec4<u32>(0u));
            }
        }
    }
    var s = 0.0;
    var weights = 0.0;
    for (var j = 0u; j < 4u; j += 1u) {
        if index[j] != NO_LAYER {
            s += weight[j] * seen[j];
            weights += weight[j];
        }
    }
    return Lookup(select(0.0, s / (weights * total), total > 0.0), outcome);
}

@fragment
fn fs_layered(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(frag.xy);
    let point = screen_point(light, pixel);
    if OUTPUT == OUTPUT_LAYERS {
        choose_side(shadow_point(point.surface));
        let f = centre_view_texel(shadow_point(point.surface));
        if !point.surface.valid || f.x < -0.75 {
            return vec4<f32>(0.0);
        }
        return vec4<f32>(f32(texel_count(clamp_texel(round(f)))), 0.0, 0.0, 0.0);
    }
    if point.known {
        return vec4<f32>(select(0.0, point.s, OUTPUT == OUTPUT_VISIBILITY), 0.0, 0.0, 0.0);
    }
    let lookup = layered_lookup(point.surface);
    if OUTPUT == OUTPUT_OUTSIDE_LAYERS {
        return vec4<f32>(f32(lookup.outcome), 0.0, 0.0, 0.0);
    }
    if lookup.outcome != MATCHED {
        atomicAdd(&outside[2u * map.light + lookup.outcome - 1u], 1u);
    }
    return vec4<f32>(lookup.s, 0.0, 0.0, 0.0);
}
