// Technique `shadow_map`, filterable maps (VSM, ESM): the caster pass's colour output and the
// separable blur of the atlas. Depth here is linear, in [0, 1]: distance / far for
// perspective faces, the distance along the light over the scene's extent for directional
// ones (whose warped maps' z is not linear). Needs caster_face.wgsl and depth_pass/surface.wgsl
// (cut-outs).

// MOMENTS_VSM (Donnelly & Lauritzen 06) stores (d, d²); MOMENTS_ESM (Annen et al. 08)
// exp(ESM_C·d). Both, and ESM_C, are generated from Rust (gpu::shared_constants).
override MOMENTS: u32 = MOMENTS_VSM;
// Blur direction: true along x, false along y.
override HORIZONTAL: bool = true;
struct CasterOut {
    @builtin(position) clip_position: vec4<f32>,
    @location(0) ws_position: vec3<f32>,
};

@vertex
fn vs_moments(@location(0) ws_position: vec3<f32>) -> CasterOut {
    return CasterOut(depth_clip(ws_position), ws_position);
}

fn moments(ws_position: vec3<f32>) -> vec2<f32> {
    var d = dot(caster.depth_plane, vec4<f32>(ws_position, 1.0));
    if caster.inverse_far > 0.0 {
        d = length(ws_position - caster.ws_light) * caster.inverse_far;
    }
    if MOMENTS == MOMENTS_ESM {
        return vec2<f32>(exp(ESM_C * d), 0.0);
    }
    return vec2<f32>(d, d * d);
}

@fragment
fn fs_moments(in: CasterOut) -> @location(0) vec2<f32> {
    return moments(in.ws_position);
}

// A cut-out's moments where it is there (`vs_surface`, depth_pass/surface.wgsl).
@fragment
fn fs_moments_cutout(in: SurfaceOut) -> @location(0) vec2<f32> {
    if !cutout_covers(materials[in.material], in.uv) {
        discard;
    }
    return moments(in.ws_position);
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
