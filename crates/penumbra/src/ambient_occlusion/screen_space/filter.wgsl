// The screen-space methods' spatial filter and upsampling in one pass: each full-resolution pixel
// averages the noisy AO of the (2·ao.blur + 1)² texels around it in the method's target (at 1/ao.scale
// the frame's size), each weighted by how near its G-buffer point lies to this pixel's tangent
// plane (relative to the camera distance, so that depth steps are edges) and how its normal
// agrees: an edge-aware box that removes the per-pixel rotation pattern (4×4) without bleeding
// occlusion across silhouettes. At half resolution a texel's point is its block's top-left pixel.

@group(1) @binding(1) var noisy_ao: texture_2d<f32>;

@fragment
fn fs_filter(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(frag.xy);
    let surface = load_surface(pixel);
    if !surface.valid {
        return vec4<f32>(1.0);
    }
    let size = vec2<i32>(textureDimensions(noisy_ao));
    let centre = vec2<i32>(pixel / ao.scale);
    let n = normalize(surface.ws_normal);
    let plane_scale = 1.0 / (0.01 * max(camera_depth(surface.ws_position), 1e-6));
    var sum = 0.0;
    var weights = 0.0;
    let reach = i32(ao.blur);
    for (var dy = -reach; dy <= reach; dy++) {
        for (var dx = -reach; dx <= reach; dx++) {
            let t = centre + vec2<i32>(dx, dy);
            if any(t < vec2<i32>(0)) || any(t >= size) {
                continue;
            }
            let q_pixel = min(vec2<u32>(t) * ao.scale, vec2<u32>(frame.width - 1u, frame.height - 1u));
            let q = load_surface(q_pixel);
            if !q.valid {
                continue;
            }
            let plane = abs(dot(q.ws_position - surface.ws_position, n)) * plane_scale;
            let w = max(dot(n, normalize(q.ws_normal)), 0.0);
            let weight = pow(w, 8.0) / (1.0 + plane * plane);
            sum += weight * textureLoad(noisy_ao, vec2<u32>(t), 0).r;
            weights += weight;
        }
    }
    if weights <= 0.0 {
        return vec4<f32>(clamp(textureLoad(noisy_ao, vec2<u32>(clamp(centre, vec2<i32>(0), size - 1)), 0).r, 0.0, 1.0));
    }
    return vec4<f32>(clamp(sum / weights, 0.0, 1.0));
}
