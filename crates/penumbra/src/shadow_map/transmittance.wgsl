// Technique `shadow_map`, translucent casters (transmittance.rs): each fragment that passes the
// pass's depth test multiplies the transmittance map's channel (the pass's write mask) by what
// its surface lets through, 1 − alpha, alpha the texture's at level 0 times the factor's (the
// CPU rule, read as cut-outs read it). Needs depth_pass/surface.wgsl.

@fragment
fn fs_transmittance(in: SurfaceOut) -> @location(0) vec2<f32> {
    let material = materials[in.material];
    let alpha = material.alpha * textureSampleLevel(material_texture, material_sampler, in.uv, 0.0).a;
    return vec2<f32>(clamp(1.0 - alpha, 0.0, 1.0));
}
