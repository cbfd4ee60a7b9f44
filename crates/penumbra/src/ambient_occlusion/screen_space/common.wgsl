// What the screen-space ambient-occlusion methods share (ssao.wgsl, hbao.wgsl, gtao.wgsl and
// the filter): their uniform `AoScreen` (declared in screen_space/mod.rs), the G-buffer as their
// depth buffer, and the projections between the world and the screen. They work in world space
// with the G-buffer's exact positions and normals, where engines reconstruct view-space ones from
// a depth buffer: the geometry is the same, the arithmetic simpler, and nothing is lost.

@group(1) @binding(0) var<uniform> ao: AoScreen;

// The full-resolution pixel that AO pixel `frag` (its render target at 1/ao.scale the frame's
// size) stands for: the top-left pixel of its block.
fn ao_pixel(frag: vec2<f32>) -> vec2<u32> {
    let p = vec2<u32>(frag) * ao.scale;
    return min(p, vec2<u32>(frame.width - 1u, frame.height - 1u));
}

// A world-space point in the frame's pixel coordinates (row 0 at the top, pixel centres at
// .5), and its clip w (≤ 0: behind the camera).
fn ws_to_pixel(ws_point: vec3<f32>) -> vec3<f32> {
    let clip = camera_clip(vec4<f32>(ws_point, 1.0));
    let ndc = clip.xy / clip.w;
    return vec3<f32>((0.5 + 0.5 * ndc.x) * f32(frame.width), (0.5 - 0.5 * ndc.y) * f32(frame.height), clip.w);
}

// The unit vector from a surface point toward the camera.
fn view_vector(ws_point: vec3<f32>) -> vec3<f32> {
    if frame.perspective == 1u {
        return normalize(frame.ws_camera - ws_point);
    }
    return -ao.ws_forward;
}

// Distance from the camera along its view (perspective: to the eye; orthographic: from the
// eye's plane), which orders points on one pixel's ray.
fn camera_depth(ws_point: vec3<f32>) -> f32 {
    if frame.perspective == 1u {
        return length(ws_point - frame.ws_camera);
    }
    return dot(ws_point - frame.ws_camera, ao.ws_forward);
}

// The world-space radius ao.radius at `ws_point`, in pixels on the screen: a length parallel
// to the image plane at the point's depth along the camera's axis (perspective) or anywhere
// (orthographic) covers ao.pixels_per_metre pixels per metre at unit depth.
fn radius_pixels(ws_point: vec3<f32>) -> f32 {
    if frame.perspective == 1u {
        return ao.radius * ao.pixels_per_metre / max(dot(ws_point - frame.ws_camera, ao.ws_forward), 1e-30);
    }
    return ao.radius * ao.pixels_per_metre;
}

// The centre of a frame pixel in pixel coordinates (where its G-buffer point projects).
fn pixel_centre(pixel: vec2<u32>) -> vec2<f32> {
    return vec2<f32>(pixel) + vec2<f32>(0.5);
}

// The world direction that moves a point on the screen along `screen` (pixels, y down).
fn screen_direction(screen: vec2<f32>) -> vec3<f32> {
    return screen.x * ao.ws_right - screen.y * ao.ws_up;
}

// The surfaces the methods sample, surfaces.wgsl's (one texel per AO pixel).
@group(1) @binding(1) var ao_surfaces: texture_2d<u32>;

// surfaces.wgsl's code for a texel without a surface (the background).
const NO_SURFACE: u32 = 0xffffffffu;

struct AoSurface {
    point: vec3<f32>,
    // Of either sign and not unit (|normal| ∈ [1/√3, 1]): a plane's intersections divide it out.
    normal: vec3<f32>,
    valid: bool,
};

fn decode_normal(code: u32) -> vec3<f32> {
    let e = vec2<f32>(f32(code & 0xffffu), f32(code >> 16u)) * (2.0 / 65534.0) - 1.0;
    return vec3<f32>(e, 1.0 - abs(e.x) - abs(e.y));
}

// The surface of AO texel `t` (inside the AO target).
fn surface_texel(t: vec2<u32>) -> AoSurface {
    let texel = textureLoad(ao_surfaces, t, 0);
    if texel.w == NO_SURFACE {
        return AoSurface(vec3<f32>(0.0), vec3<f32>(0.0), false);
    }
    return AoSurface(bitcast<vec3<f32>>(texel.xyz), decode_normal(texel.w), true);
}

// The surface near pixel position `q` (its AO texel's); invalid outside the frame.
fn surface_at(q: vec2<f32>) -> AoSurface {
    if any(q < vec2<f32>(0.0)) || q.x >= f32(frame.width) || q.y >= f32(frame.height) {
        return AoSurface(vec3<f32>(0.0), vec3<f32>(0.0), false);
    }
    return surface_texel(vec2<u32>(q) / ao.scale);
}

// The surface point the camera ray through `x` meets near pixel position `q` (x's pixel): the
// plane of its AO texel's G-buffer point and normal, cut by the ray. Marching methods sample at
// exact sub-pixel positions along their slice this way; taking the texel's own point instead
// puts samples up to half a pixel off the slice, where a plane's points rise above the
// slice's tangent line at first order, and the horizon's maximum over samples turns that noise
// into occlusion (2–3 % on open floors). Exact for planes; w = 0 where there is no surface.
fn surface_along(q: vec2<f32>, x: vec3<f32>) -> vec4<f32> {
    let texel = surface_at(q);
    if !texel.valid {
        return vec4<f32>(0.0);
    }
    let normal = texel.normal;
    var origin = frame.ws_camera;
    var direction = x - frame.ws_camera;
    if frame.perspective == 0u {
        origin = x;
        direction = ao.ws_forward;
    }
    let facing = dot(direction, normal);
    // |cos| ≤ 10⁻³ between the ray and the plane, without a square root.
    if facing * facing <= 1e-6 * dot(direction, direction) * dot(normal, normal) {
        // A plane seen edge-on: its texel's point is all there is.
        return vec4<f32>(texel.point, 1.0);
    }
    return vec4<f32>(origin + (dot(texel.point - origin, normal) / facing) * direction, 1.0);
}

// Interleaved gradient noise (Jimenez 2014) at a full-resolution pixel, decorrelated by `k`:
// a per-pixel rotation and jitter in [0, 1) whose pattern the filter's 4×4 window averages out.
fn pixel_noise(pixel: vec2<u32>, k: f32) -> f32 {
    let q = vec2<f32>(pixel) + k * vec2<f32>(5.588238, 5.588238);
    return fract(52.9829189 * fract(dot(q, vec2<f32>(0.06711056, 0.00583715))));
}

// How much an occluder at distance d counts: 1 nearer than ao.falloff · radius, falling
// linearly to 0 at the radius (a hard cut, the truth's, with falloff = 1).
fn falloff_weight(d: f32) -> f32 {
    if d >= ao.radius {
        return 0.0;
    }
    let start = ao.falloff * ao.radius;
    if d <= start {
        return 1.0;
    }
    return (ao.radius - d) / (ao.radius - start);
}

// What a method writes: clamped to [0, 1] where it is the frame's AO (no filter follows), as it
// is where the filter follows (which clamps its mean: clamping each noisy texel first would
// bias the mean down).
fn output_ao(value: f32) -> f32 {
    if ao.blur == 0u && ao.scale == 1u {
        return clamp(value, 0.0, 1.0);
    }
    return value;
}

// The surface point an AO pixel stands for, as every method starts from it.
struct AoPoint {
    pixel: vec2<u32>,
    // false at the background, and where the radius covers less than a pixel (the depth
    // buffer holds nothing nearer): AO = 1 there.
    sampled: bool,
    p: vec3<f32>,
    n: vec3<f32>,
    // Toward the camera.
    v: vec3<f32>,
    centre: vec2<f32>,
    radius_px: f32,
};

fn ao_point(frag: vec2<f32>) -> AoPoint {
    let pixel = ao_pixel(frag);
    let surface = load_surface(pixel);
    let p = surface.ws_position;
    let radius_px = radius_pixels(p);
    let sampled = surface.valid && radius_px >= 1.0;
    return AoPoint(pixel, sampled, p, normalize(surface.ws_normal), view_vector(p), pixel_centre(pixel), radius_px);
}
