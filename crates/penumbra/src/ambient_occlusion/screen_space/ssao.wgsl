// Screen-space ambient occlusion with normal-oriented hemisphere samples (Mittring 2007,
// "Finding Next Gen: CryEngine 2", with the hemisphere around the normal of Bavoil & Sainz's
// "Screen Space Ambient Occlusion", NVIDIA 2008): `samples` points within the radius in the
// hemisphere of the normal (cosine-weighted directions, rotated per pixel; distances growing
// quadratically so that near ones are dense), each tested against the depth buffer: a point that
// the visible surface on its pixel lies in front of (by more than ao.bias · radius) is inside
// geometry and counts as occluded, when that surface is within the radius (a smooth range
// check). AO = 1 − the occluded fraction: a volume estimate, not the visibility of rays, so it
// only approaches the reference's AO.

// The R2 sequence (Roberts 2018): sample k's point in [0, 1)², shifted per pixel.
fn r2(k: u32, shift: vec2<f32>) -> vec2<f32> {
    return fract(shift + f32(k + 1u) * vec2<f32>(0.7548776662, 0.5698402910));
}

@fragment
fn fs_ssao(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let point = ao_point(frag.xy);
    if !point.sampled {
        return vec4<f32>(1.0);
    }
    let p = point.p;
    let n = point.n;
    let basis = orthonormal_pair(n);
    let shift = vec2<f32>(pixel_noise(point.pixel, 0.0), pixel_noise(point.pixel, 1.0));
    let bias = ao.bias * ao.radius;
    var occluded = 0.0;
    for (var k = 0u; k < ao.samples; k++) {
        let u = r2(k, shift);
        // A cosine-weighted direction (Malley) at distance radius · s², s in (0, 1].
        let r = sqrt(u.x);
        let angle = 2.0 * PI * u.y;
        let local = vec3<f32>(r * cos(angle), r * sin(angle), sqrt(max(1.0 - u.x, 0.0)));
        let s = (f32(k) + 1.0) / f32(ao.samples);
        let scale = ao.radius * mix(0.1, 1.0, s * s);
        let sample_point = p + n * bias + scale * (local.x * basis[0] + local.y * basis[1] + local.z * n);
        let q_pixel = ws_to_pixel(sample_point);
        if q_pixel.z <= 0.0 {
            continue;
        }
        // The visible surface on the sample's own camera ray (not its texel's centre, which a
        // grazing plane puts in front of or behind the sample by up to half a pixel's depth).
        let q = surface_along(q_pixel.xy, sample_point);
        if q.w == 0.0 {
            continue;
        }
        if camera_depth(q.xyz) < camera_depth(sample_point) - bias {
            // The range check: an occluder far beyond the radius is another object's edge.
            occluded += falloff_weight(length(q.xyz - p));
        }
    }
    return vec4<f32>(clamp(1.0 - occluded / f32(ao.samples), 0.0, 1.0));
}
