// The screen-space methods' spatial filter and upsampling: a separable edge-aware blur at the
// method's resolution (fs_blur_x then fs_blur_y, (2·ao.blur + 1) texels each way), then at half
// resolution an edge-aware bilinear upsample to the frame (fs_upsample). A texel counts by how
// near its G-buffer point (its block's top-left pixel's) lies to the centre's tangent plane,
// relative to the centre's distance from the camera, so that depth steps and creases are edges:
// it removes the per-pixel rotation pattern (interleaved gradient noise) without bleeding
// occlusion across silhouettes. Each tap reads its texel's point from surfaces.wgsl's texture,
// the blur's centre its plane there too; the upsample's centre is the full-resolution pixel's.
// The pass that writes the frame's AO target clamps to [0, 1] (the methods' noisy estimates may
// leave it, and clamping before averaging would bias the mean).

@group(1) @binding(2) var noisy_ao: texture_2d<f32>;

// The centre's tangent plane and how fast a distance from it weighs down a neighbour.
struct Plane {
    point: vec3<f32>,
    normal: vec3<f32>,
    scale: f32,
};

fn plane_at(point: vec3<f32>, normal: vec3<f32>) -> Plane {
    let scale = 1.0 / (0.01 * max(camera_depth(point), 1e-6));
    return Plane(point, normalize(normal), scale);
}

// The weight of AO texel `t` (inside the texture) seen from `plane`; 0 at the background.
fn texel_weight(plane: Plane, t: vec2<i32>) -> f32 {
    let q = surface_texel(vec2<u32>(t));
    if !q.valid {
        return 0.0;
    }
    let d = dot(q.point - plane.point, plane.normal) * plane.scale;
    return 1.0 / (1.0 + d * d);
}

fn blur(frag: vec2<f32>, axis: vec2<i32>, clamped: bool) -> f32 {
    let t = vec2<i32>(frag);
    let centre = textureLoad(noisy_ao, vec2<u32>(t), 0).r;
    // The texel's own surface (its normal to 16 bits is plenty for a weight).
    let surface = surface_texel(vec2<u32>(t));
    if !surface.valid {
        return 1.0;
    }
    let plane = plane_at(surface.point, surface.normal);
    let size = vec2<i32>(textureDimensions(noisy_ao));
    var sum = centre;
    var weights = 1.0;
    for (var k = 1; k <= i32(ao.blur); k++) {
        for (var side = -1; side <= 1; side += 2) {
            let q = t + side * k * axis;
            if any(q < vec2<i32>(0)) || any(q >= size) {
                continue;
            }
            let w = texel_weight(plane, q);
            sum += w * textureLoad(noisy_ao, vec2<u32>(q), 0).r;
            weights += w;
        }
    }
    let value = sum / weights;
    return select(value, clamp(value, 0.0, 1.0), clamped);
}

@fragment
fn fs_blur_x(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    return vec4<f32>(blur(frag.xy, vec2<i32>(1, 0), false));
}

@fragment
fn fs_blur_y(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    // At full resolution this pass writes the frame's AO target.
    return vec4<f32>(blur(frag.xy, vec2<i32>(0, 1), ao.scale == 1u));
}

// Full resolution from the 2×2 AO texels around the pixel: bilinear weights times the
// geometric ones, the nearest texel where none is on this surface.
@fragment
fn fs_upsample(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(frag.xy);
    let surface = load_surface(pixel);
    if !surface.valid {
        return vec4<f32>(1.0);
    }
    let plane = plane_at(surface.ws_position, surface.ws_normal);
    let size = vec2<i32>(textureDimensions(noisy_ao));
    // The pixel's centre in texel coordinates, texel t covering pixels [t·scale, (t+1)·scale).
    let at = (vec2<f32>(pixel) + 0.5) / f32(ao.scale) - 0.5;
    let base = vec2<i32>(floor(at));
    let f = at - vec2<f32>(base);
    var sum = 0.0;
    var weights = 0.0;
    for (var k = 0; k < 4; k++) {
        let offset = vec2<i32>(k & 1, k >> 1u);
        let t = clamp(base + offset, vec2<i32>(0), size - 1);
        let bilinear = select(1.0 - f.x, f.x, offset.x == 1) * select(1.0 - f.y, f.y, offset.y == 1);
        let w = (bilinear + 1e-3) * texel_weight(plane, t);
        sum += w * textureLoad(noisy_ao, vec2<u32>(t), 0).r;
        weights += w;
    }
    if weights <= 0.0 {
        let nearest = clamp(vec2<i32>(round(at)), vec2<i32>(0), size - 1);
        return vec4<f32>(clamp(textureLoad(noisy_ao, vec2<u32>(nearest), 0).r, 0.0, 1.0));
    }
    return vec4<f32>(clamp(sum / weights, 0.0, 1.0));
}
