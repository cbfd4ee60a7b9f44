// ray_traced's `denoise=bilateral`: an edge-aware spatial filter of a few-sample S_l, guided by
// the G-buffer (a cross-bilateral filter, Eisemann & Durand 2004 and Petschnigg et al. 2004 for
// the guide; the plane-distance and normal weights of SVGF's à-trous filter, Schied et al.
// 2017). A neighbour counts by its screen distance (Gaussian), by how far it lies off the
// centre's tangent plane relative to its distance from the camera (so a slanted floor is one
// surface and a step in depth is an edge), by how its normal agrees, and by how far its S_l is
// from the centre's relative to the estimate's noise at N samples (σ = 1/√N: at few samples
// the filter smooths almost everything, at many it keeps what the samples resolved, so its
// bias falls as N grows). The radius and the weights' scales are in the uniform `Denoise`
// (declared in mod.rs: `GpuDenoise`, gpu_struct!).

@group(3) @binding(0) var<uniform> denoise: Denoise;
@group(3) @binding(1) var noisy_visibility: texture_2d<f32>;
@group(3) @binding(2) var out_visibility: texture_storage_2d<r32float, write>;

@compute @workgroup_size(8, 8)
fn cs_bilateral(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= frame.width || id.y >= frame.height {
        return;
    }
    let center = load_surface(id.xy);
    let s_center = textureLoad(noisy_visibility, id.xy, 0).r;
    if !center.valid {
        textureStore(out_visibility, id.xy, vec4<f32>(s_center, 0.0, 0.0, 0.0));
        return;
    }
    let camera_distance = max(length(center.ws_position - frame.ws_camera), 1e-6);
    let plane_scale = 1.0 / (denoise.plane_tolerance * camera_distance);
    let spatial_scale = -0.5 / (denoise.sigma_pixels * denoise.sigma_pixels);
    var sum = 0.0;
    var weights = 0.0;
    let size = vec2<i32>(i32(frame.width), i32(frame.height));
    for (var dy = -denoise.radius; dy <= denoise.radius; dy++) {
        for (var dx = -denoise.radius; dx <= denoise.radius; dx++) {
            let q = vec2<i32>(id.xy) + vec2<i32>(dx, dy);
            if any(q < vec2<i32>(0)) || any(q >= size) {
                continue;
            }
            let other = load_surface(vec2<u32>(q));
            if !other.valid {
                continue;
            }
            let plane = abs(dot(center.ws_normal, other.ws_position - center.ws_position)) * plane_scale;
            let facing = max(dot(center.ws_normal, other.ws_normal), 0.0);
            let s = textureLoad(noisy_visibility, vec2<u32>(q), 0).r;
            let range = denoise.range_scale * (s - s_center) * (s - s_center);
            let w = exp(spatial_scale * f32(dx * dx + dy * dy) - plane * plane + range) * pow(facing, denoise.normal_power);
            sum += w * s;
            weights += w;
        }
    }
    // The centre always weighs 1, so weights > 0.
    textureStore(out_visibility, id.xy, vec4<f32>(sum / weights, 0.0, 0.0, 0.0));
}
