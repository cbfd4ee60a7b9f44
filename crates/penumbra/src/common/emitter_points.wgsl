// Fixed points on an area light's emitter as the point lights that stand in for it
// (penumbra_trace::emitter_points), read by multi_point's combine pass and layered_attenuation's
// lookup. `point_kernel` is the WGSL twin of penumbra_trace::emitter_points::kernel.

// `GpuPoint` in multi_point/mod.rs.
struct EmitterPoint {
    ws_position: vec3<f32>,
    _pad0: f32,
    ws_normal: vec3<f32>,
    _pad1: f32,
};

// The point's irradiance kernel k = cos θ cos θ′ / r² at receiver point `p` with unit normal
// `n`: 0 where the receiver is not in front of the point's emitting side or the point is below
// the receiver's horizon. S_l = Σ V_i k_i / Σ k_i over a light's points.
fn point_kernel(q: EmitterPoint, p: vec3<f32>, n: vec3<f32>) -> f32 {
    let to_q = q.ws_position - p;
    let r2 = dot(to_q, to_q);
    let cos_receiver = dot(n, to_q);
    let cos_emitter = -dot(q.ws_normal, to_q);
    if cos_receiver <= 0.0 || cos_emitter <= 0.0 || r2 <= 0.0 {
        return 0.0;
    }
    // Both cosines still scaled by r: divide by r⁴.
    return cos_receiver * cos_emitter / (r2 * r2);
}
