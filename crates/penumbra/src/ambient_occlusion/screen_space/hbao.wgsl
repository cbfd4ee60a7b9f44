// Horizon-based ambient occlusion (Bavoil, Sainz & Dimitrov 2008, "Image-Space Horizon-Based
// Ambient Occlusion"). Around the point, `directions` screen directions (rotated per pixel); along
// each, `steps` samples of the depth buffer (jittered) raise the horizon: its elevation h above
// the plane facing the camera, from the surface's tangent elevation t (plus ao.bias, the paper's
// angle bias against flat-surface self-occlusion). Each rise adds its sine's growth weighted by the
// attenuation W(r) = 1 − r²/R² of the sample that caused it (the paper's per-sample attenuation),
// and AO = 1 − the mean over directions: 1 − (1/2π) ∫ (sin h − sin t) W dθ. Its weight is the
// paper's, not the cosine's of the reference, so at the same radius it differs by more than its
// noise where occluders stand off the normal.

@fragment
fn fs_hbao(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let point = ao_point(frag.xy);
    if !point.sampled {
        return vec4<f32>(1.0);
    }
    let p = point.p;
    let n = point.n;
    let v = point.v;
    let metres_per_pixel = ao.radius / point.radius_px;
    let jitter = pixel_noise(point.pixel, 1.0);
    let phi = pixel_noise(point.pixel, 0.0) * 2.0 * PI / f32(ao.directions);
    var screen = vec2<f32>(cos(phi), sin(phi));
    let turn = vec2<f32>(cos(2.0 * PI / f32(ao.directions)), sin(2.0 * PI / f32(ao.directions)));
    let cos_bias = cos(ao.bias);
    let sin_bias = sin(ao.bias);
    var occlusion = 0.0;
    for (var i = 0u; i < ao.directions; i++) {
        if i > 0u {
            screen = vec2<f32>(screen.x * turn.x - screen.y * turn.y, screen.x * turn.y + screen.y * turn.x);
        }
        let d = screen_direction(screen);
        let side = normalize(d - dot(d, v) * v);
        // The surface's tangent in this direction's slice, and its elevation toward the camera;
        // the horizon starts at sin(t + bias), 1 past the zenith.
        let tangent = side * dot(v, n) - v * dot(side, n);
        let sin_t = clamp(dot(tangent, v) / max(length(tangent), 1e-12), -1.0, 1.0);
        var sin_horizon = select(sin_t * cos_bias + sqrt(1.0 - sin_t * sin_t) * sin_bias, 1.0, sin_t >= cos_bias);
        var direction_occlusion = 0.0;
        for (var step = 0u; step < ao.steps; step++) {
            let offset = max((f32(step) + jitter) / f32(ao.steps) * point.radius_px, 1.0);
            let q = surface_along(point.centre + offset * screen, p + (offset * metres_per_pixel) * d);
            if q.w == 0.0 {
                continue;
            }
            let delta = q.xyz - p;
            let r = length(delta);
            if r <= 0.0 || r >= ao.radius {
                continue;
            }
            let sin_h = dot(delta, v) / r;
            if sin_h > sin_horizon {
                let w = 1.0 - (r * r) / (ao.radius * ao.radius);
                direction_occlusion += w * (sin_h - sin_horizon);
                sin_horizon = sin_h;
            }
        }
        occlusion += direction_occlusion;
    }
    return vec4<f32>(clamp(1.0 - occlusion / f32(ao.directions), 0.0, 1.0));
}
