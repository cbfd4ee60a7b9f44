// Ambient occlusion `ray_traced`: penumbra_trace::ambient_occlusion at every G-buffer point on
// the GPU, ray for ray: the same origin (the shadow point moved off the surface by ε), the same
// stratified cosine-weighted directions from the same PCG32 streams (seed, pixel, AO_SLOT,
// sample), the same transmittance through cut-outs and translucent surfaces, within the radius.
// Needs pcg.wgsl, sampling.wgsl and traverse.wgsl; `AoTrace` is declared in ray_traced.rs.

@group(3) @binding(0) var<uniform> ao: AoTrace;
@group(3) @binding(1) var out_ao: texture_storage_2d<r32float, write>;

@compute @workgroup_size(8, 8)
fn cs_ambient_occlusion(@builtin(global_invocation_id) id: vec3<u32>) {
    if id.x >= frame.width || id.y >= frame.height {
        return;
    }
    let surface = load_surface(id.xy);
    if !surface.valid {
        textureStore(out_ao, id.xy, vec4<f32>(1.0, 0.0, 0.0, 0.0));
        return;
    }
    // The tracer normalises the G-buffer normal for everything but the shadow point.
    let n = normalize_or_zero(surface.ws_normal);
    let p = shadow_point(surface);
    let origin = p + n * offset_epsilon_with(p, ao.offset_floor);
    let pixel = id.y * frame.width + id.x;
    // One permutation per pixel decorrelates neighbouring pixels' strata.
    let key = pixel ^ 0x9e3779b9u;
    var seen = 0.0;
    for (var sample = 0u; sample < ao.samples; sample++) {
        var rng = pcg_for_wide_key(ao.seed, pixel, vec2<u32>(AO_SLOT_LOW, AO_SLOT_HIGH), sample);
        let u = stratified_2d_grid(permute(sample, ao.samples, key), ao.grid, &rng);
        seen += shadow_transmittance(origin, cosine_direction(n, u), ao.radius, NO_MESH);
    }
    textureStore(out_ao, id.xy, vec4<f32>(seen / f32(ao.samples), 0.0, 0.0, 0.0));
}
