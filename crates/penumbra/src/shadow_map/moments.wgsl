// Technique `shadow_map`, filterable maps (VSM, ESM): the caster pass's colour output and the
// separable blur of the atlas. Depth here is linear, in [0, 1]: distance / far for
// perspective faces, the distance along the light over the scene's extent for directional
// ones (whose warped maps' z is not linear).

// MOMENTS_VSM (Donnelly & Lauritzen 06) stores (d, d²); MOMENTS_ESM (Annen et al. 08)
// exp(ESM_C·d). Both, and ESM_C, are generated from Rust (gpu::shared_constants).
override MOMENTS: u32 = MOMENTS_VSM;
// Blur direction: true along x, false along y.
override HORIZONTAL: bool = true;
// The face is a paraboloid (paraboloid.wgsl) and `clip_from_world` its light_from_world.
override PARABOLOID: bool = false;

// `GpuCaster` in gpu.rs (as in caster.wgsl).
struct Caster {
    clip_from_world: mat4x4<f32>,
    ws_light: vec3<f32>,
    // 1 / far for perspective faces, 0 for directional ones.
    inverse_far: f32,
    // Directional: depth in [0, 1] along the light is dot(depth_plane, (p, 1)).
    depth_plane: vec4<f32>,
    // Paraboloids of one-sided flat area lights: the emitter's plane, (n, −n · centre),
    // behind which nothing casts; zero otherwise.
    ws_emitter_plane: vec4<f32>,
    // The paraboloid's (x, y) scale.
    paraboloid_scale: f32,
};

@group(2) @binding(0) var<uniform> caster: Caster;

struct CasterOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) ws_position: vec3<f32>,
};

@vertex
fn vs_moments(@location(0) ws_position: vec3<f32>) -> CasterOut {
    let q = caster.clip_from_world * vec4<f32>(ws_position, 1.0);
    if PARABOLOID {
        return CasterOut(paraboloid_clip(q.xyz, caster.paraboloid_scale, caster.inverse_far, dot(caster.ws_emitter_plane, vec4<f32>(ws_position, 1.0)) < 0.0), ws_position);
    }
    return CasterOut(q, ws_position);
}

@fragment
fn fs_moments(in: CasterOut) -> @location(0) vec2<f32> {
    var d = dot(caster.depth_plane, vec4<f32>(in.ws_position, 1.0));
    if caster.inverse_far > 0.0 {
        d = length(in.ws_position - caster.ws_light) * caster.inverse_far;
    }
    if MOMENTS == MOMENTS_ESM {
        return vec2<f32>(exp(ESM_C * d), 0.0);
    }
    return vec2<f32>(d, d * d);
}

// `GpuBlur` in moments.rs.
struct Blur {
    radius_texels: f32,
    // The atlas's width and height in texels.
    atlas_texels: vec2<f32>,
};

@group(0) @binding(0) var<uniform> blur: Blur;
@group(0) @binding(1) var blur_source: texture_2d<f32>;

// A box filter of 2·radius + 1 texels along one axis (two passes make it separable).
@fragment
fn fs_blur(@builtin(position) frag: vec4<f32>) -> @location(0) vec2<f32> {
    let radius = i32(blur.radius_texels);
    let size = vec2<i32>(blur.atlas_texels);
    let step = select(vec2<i32>(0, 1), vec2<i32>(1, 0), HORIZONTAL);
    let centre = vec2<i32>(frag.xy);
    var sum = vec2<f32>(0.0);
    for (var i = -radius; i <= radius; i++) {
        let p = clamp(centre + step * i, vec2<i32>(0), size - 1);
        sum += textureLoad(blur_source, p, 0).xy;
    }
    return sum / f32(2 * radius + 1);
}
