// Technique `projective_texture` (Segal et al. 92): the occluders as the light sees them,
// projected onto the receivers through the light's projection and the bias matrix.
// Needs common/frame.wgsl and common/lights.wgsl, and FILTER_* (the `filter` words'
// codes, generated).

// FILTER_NEAREST: the nearest texel; FILTER_BILINEAR: bilinear weights of the four nearest.
override FILTER: u32 = FILTER_BILINEAR;
// Box blur radius in texels: (2·BLUR + 1)² filtered taps, for a soft edge.
override BLUR: i32 = 0;
// The scene has translucent casters: their transmittance texture is read.
override TRANSLUCENT: bool = false;

@group(1) @binding(0) var<uniform> light: Light;

// `GpuLightProjection` in mod.rs.
struct LightProjection {
    clip_from_world: mat4x4<f32>,
    // Segal's bias matrix · clip_from_world: (s, t, ·, q) with s/q, t/q in [0, 1].
    texture_from_world: mat4x4<f32>,
    // The texture's side in texels.
    texels: f32,
};

@group(2) @binding(0) var<uniform> projection: LightProjection;
// Per texel: the id (mesh index + 1) of the mesh nearest the light, 0 where it sees nothing,
// and its reversed-Z depth from the light (bitcast).
@group(2) @binding(1) var light_ids: texture_2d<u32>;
// Per texel: the product of the transmittances of the translucent surfaces nearer the light
// than its nearest opaque one (TRANSLUCENT only).
@group(2) @binding(2) var light_transmittance: texture_2d<f32>;

// The receiver as the lookup tests it: its own id, and its depth from the light.
struct Receiver {
    id: u32,
    depth: f32,
};

// How much nearer the light (relative to its depth) a texel's mesh must be to occlude: what
// lies behind the receiver, as seen from the light, casts nothing on it. Without this, a
// receiver the light grazes (a box's side, a sphere near its terminator) covers less than a
// texel and reads its neighbours, the ground behind it, as occluders: stripes and streaks.
const IN_FRONT_RELATIVE: f32 = 1e-4;

// The light a texel lets reach the receiver: 0 where it holds an occluder other than the
// receiver itself (no self-shadowing) that lies between the receiver and the light; where the
// receiver is the texel's nearest opaque surface, the translucent surfaces' product in front
// of it; else 1.
fn texel_light(texel: vec2<i32>, receiver: Receiver) -> f32 {
    let size = i32(projection.texels);
    if any(texel < vec2<i32>(0)) || any(texel >= vec2<i32>(size)) {
        return 1.0;
    }
    let stored = textureLoad(light_ids, texel, 0).rg;
    let in_front = bitcast<f32>(stored.y) > receiver.depth * (1.0 + IN_FRONT_RELATIVE);
    if stored.x != 0u && stored.x != receiver.id && in_front {
        return 0.0;
    }
    if TRANSLUCENT && stored.x == receiver.id {
        return textureLoad(light_transmittance, texel, 0).r;
    }
    return 1.0;
}

// Ids cannot be interpolated, so the filter weighs the test of each texel instead (as PCF does
// with depth comparisons).
fn filtered_light(st: vec2<f32>, receiver: Receiver) -> f32 {
    if FILTER == FILTER_NEAREST {
        return texel_light(vec2<i32>(floor(st)), receiver);
    }
    let corner = st - 0.5;
    let base = vec2<i32>(floor(corner));
    let f = fract(corner);
    let top = mix(texel_light(base, receiver), texel_light(base + vec2<i32>(1, 0), receiver), f.x);
    let bottom = mix(texel_light(base + vec2<i32>(0, 1), receiver), texel_light(base + vec2<i32>(1, 1), receiver), f.x);
    return mix(top, bottom, f.y);
}

@fragment
fn fs_project(@builtin(position) frag: vec4<f32>) -> @location(0) f32 {
    let pixel = vec2<u32>(frag.xy);
    let point = screen_point(light, pixel);
    if point.known {
        return point.s;
    }
    let t = projection.texture_from_world * vec4<f32>(point.surface.ws_position, 1.0);
    // Back-projection: a receiver behind the light would pick up a mirrored shadow.
    if t.w <= 0.0 {
        return 1.0;
    }
    let uv = t.xy / t.w;
    if any(uv < vec2<f32>(0.0)) || any(uv > vec2<f32>(1.0)) {
        return 1.0;
    }
    // The light's ids are mesh index + 1.
    let clip = projection.clip_from_world * vec4<f32>(point.surface.ws_position, 1.0);
    let receiver = Receiver(load_mesh(pixel) + 1u, clip.z / clip.w);
    let st = uv * projection.texels;
    var lit = 0.0;
    for (var dy = -BLUR; dy <= BLUR; dy++) {
        for (var dx = -BLUR; dx <= BLUR; dx++) {
            lit += filtered_light(st + vec2<f32>(f32(dx), f32(dy)), receiver);
        }
    }
    let taps = f32((2 * BLUR + 1) * (2 * BLUR + 1));
    return lit / taps;
}
