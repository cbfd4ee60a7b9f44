// Ground-truth ambient occlusion (Jimenez, Wu, Pesce & Jarabo 2016, "Practical Realtime
// Strategies for Accurate Indirect Occlusion"). The hemisphere around the normal is cut into
// `directions` slices, planes through the view vector v at screen angles φ; in each, the two
// horizons h₁ ≤ 0 ≤ h₂ (angles from v, toward either side of the slice) are the highest
// occluders that `steps` samples of the depth buffer find within the radius on that side, and
// the slice's cosine-weighted visible arc has the closed form
//     â = ¼(−cos(2h₁ − γ) + cos γ + 2h₁ sin γ) + ¼(−cos(2h₂ − γ) + cos γ + 2h₂ sin γ),
// γ the angle of the normal projected onto the slice. AO = mean over slices of |n_proj| · â:
// the same cosine-weighted visibility (1/π) ∫ V cos θ dω as the reference's, under the
// assumption that everything below a horizon is occluded (a height field seen from the camera).
//
// With BITMASK (Therrien, Levesque & Gilet 2023, "Screen Space Indirect Lighting with Visibility
// Bitmask"), each slice keeps 32 sectors of the half circle around the normal instead of two
// horizons; a sample occludes only the sectors between its front and its back (the front pushed
// away from the camera by ao.thickness · radius), so light passes behind thin occluders, and
// the visible weight is the sum of the free sectors' shares of â.

override BITMASK: bool = false;

// The visible arc from v to θ (θ > 0) or from θ to v (θ < 0), signed by θ's side: the
// antiderivative of the slice integral's weight, so a sector [a, b] holds G(b) − G(a). With
// cos(2θ − γ) given (`cos_2h_minus_gamma`), from the horizon's cosine rather than from θ.
fn arc_share_with(theta: f32, cos_2h_minus_gamma: f32, cos_gamma: f32, sin_gamma: f32) -> f32 {
    let a = 0.25 * (-cos_2h_minus_gamma + cos_gamma + 2.0 * theta * sin_gamma);
    return select(-a, a, theta >= 0.0);
}

fn arc_share(theta: f32, cos_gamma: f32, sin_gamma: f32, gamma: f32) -> f32 {
    return arc_share_with(theta, cos(2.0 * theta - gamma), cos_gamma, sin_gamma);
}

// The share of a horizon on the side `towards` (+1: h ≥ 0, −1: h ≤ 0) whose cosine is c,
// clamped to the hemisphere around the normal: cos(2h − γ) from c by the double-angle
// identities (one acos for h itself), −cos γ where the tangent plane clamps it (2h − γ = γ ± π).
fn horizon_share(c: f32, towards: f32, gamma: f32, cos_gamma: f32, sin_gamma: f32) -> f32 {
    let h = towards * acos(clamp(c, -1.0, 1.0));
    if towards * (h - gamma) >= 0.5 * PI {
        return arc_share_with(gamma + towards * 0.5 * PI, -cos_gamma, cos_gamma, sin_gamma);
    }
    let sin_h = towards * sqrt(max(1.0 - c * c, 0.0));
    let cos_2h = 2.0 * c * c - 1.0;
    let sin_2h = 2.0 * sin_h * c;
    return arc_share_with(h, cos_2h * cos_gamma + sin_2h * sin_gamma, cos_gamma, sin_gamma);
}

// The sectors (of 32 over [γ − π/2, γ + π/2]) between angles lo ≤ hi, as bits.
fn sector_bits(lo: f32, hi: f32, gamma: f32) -> u32 {
    let first = clamp((lo - (gamma - 0.5 * PI)) / PI, 0.0, 1.0);
    let last = clamp((hi - (gamma - 0.5 * PI)) / PI, 0.0, 1.0);
    let a = u32(floor(first * 32.0));
    let b = u32(ceil(last * 32.0));
    if b <= a {
        return 0u;
    }
    let count = b - a;
    let ones = select((1u << count) - 1u, 0xffffffffu, count >= 32u);
    return ones << a;
}

@fragment
fn fs_gtao(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let point = ao_point(frag.xy);
    if !point.sampled {
        return vec4<f32>(1.0);
    }
    let p = point.p;
    let radius_px = point.radius_px;
    let n = point.n;
    let v = point.v;
    // A pixel along a screen direction is this far along its world direction at p's depth.
    let metres_per_pixel = ao.radius / radius_px;
    let step_noise = pixel_noise(point.pixel, 1.0);
    // The slices' screen directions, φ_k = (k + noise) π / directions, by rotation.
    let phi = pixel_noise(point.pixel, 0.0) * PI / f32(ao.directions);
    var screen = vec2<f32>(cos(phi), sin(phi));
    let turn = vec2<f32>(cos(PI / f32(ao.directions)), sin(PI / f32(ao.directions)));
    var visibility = 0.0;
    for (var slice = 0u; slice < ao.directions; slice++) {
        if slice > 0u {
            screen = vec2<f32>(screen.x * turn.x - screen.y * turn.y, screen.x * turn.y + screen.y * turn.x);
        }
        // The slice plane holds v and `side`, the screen direction made perpendicular to v.
        let d = screen_direction(screen);
        let side = normalize(d - dot(d, v) * v);
        let axis = cross(v, side);
        let projected = n - axis * dot(n, axis);
        let projected_length = length(projected);
        if projected_length <= 1e-6 {
            continue;
        }
        let cos_gamma = clamp(dot(projected, v) / projected_length, -1.0, 1.0);
        let gamma_sign = select(-1.0, 1.0, dot(projected, side) >= 0.0);
        let gamma = gamma_sign * acos(cos_gamma);
        let sin_gamma = gamma_sign * sqrt(max(1.0 - cos_gamma * cos_gamma, 0.0));
        // The lowest horizons: the tangent plane on either side, cos(γ ± π/2) = ∓ sin γ.
        var horizon_cos = array<f32, 2>(-sin_gamma, sin_gamma);
        var occluded = 0u;
        for (var step = 0u; step < ao.steps; step++) {
            // Denser near the point, where occluders matter most (t², as XeGTAO), at least a
            // pixel out.
            let t = (f32(step) + step_noise) / f32(ao.steps);
            let offset = max(t * t * radius_px, 1.0);
            for (var k = 0u; k < 2u; k++) {
                let towards = select(-1.0, 1.0, k == 0u);
                let q = surface_along(point.centre + towards * offset * screen, p + (towards * offset * metres_per_pixel) * d);
                if q.w == 0.0 {
                    continue;
                }
                let delta = q.xyz - p;
                let length_squared = dot(delta, delta);
                if length_squared <= 0.0 {
                    continue;
                }
                let inverse_distance = inverseSqrt(length_squared);
                let distance = length_squared * inverse_distance;
                if BITMASK {
                    if distance >= ao.radius {
                        continue;
                    }
                    let back = q.xyz - view_vector(q.xyz) * (ao.thickness * ao.radius) - p;
                    let front_angle = towards * acos(clamp(dot(delta, v) * inverse_distance, -1.0, 1.0));
                    let back_angle = towards * acos(clamp(dot(normalize(back), v), -1.0, 1.0));
                    occluded |= sector_bits(min(front_angle, back_angle), max(front_angle, back_angle), gamma);
                } else {
                    let c = mix(horizon_cos[k], dot(delta, v) * inverse_distance, falloff_weight(distance));
                    horizon_cos[k] = max(horizon_cos[k], c);
                }
            }
        }
        var arc = 0.0;
        if BITMASK {
            // The free sectors' shares, each boundary's G evaluated once.
            var low = arc_share(gamma - 0.5 * PI, cos_gamma, sin_gamma, gamma);
            for (var s = 0u; s < 32u; s++) {
                let high = arc_share(gamma - 0.5 * PI + f32(s + 1u) * (PI / 32.0), cos_gamma, sin_gamma, gamma);
                if (occluded & (1u << s)) == 0u {
                    arc += high - low;
                }
                low = high;
            }
        } else {
            // h₂ on the slice's positive side, h₁ on its negative side, within the hemisphere.
            arc = horizon_share(horizon_cos[0], 1.0, gamma, cos_gamma, sin_gamma) - horizon_share(horizon_cos[1], -1.0, gamma, cos_gamma, sin_gamma);
        }
        visibility += projected_length * arc;
    }
    // Each slice's |n_proj| · â is not 1 on an open plane (only their mean over φ is), so a
    // pixel's estimate may exceed 1; clamping it before the filter would bias AO down.
    return vec4<f32>(output_ao(visibility / f32(ao.directions)));
}
