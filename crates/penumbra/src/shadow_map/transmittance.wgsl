// Technique `shadow_map`, translucent casters (transmittance.rs): each fragment in front of the
// opaque depth multiplies the transmittance map by what its surface lets through, 1 − alpha,
// alpha the texture's at level 0 times the factor's (the CPU rule, read as cut-outs read it).
// Needs depth_pass/surface.wgsl.

@fragment
fn fs_transmittance(in: SurfaceOut) -> @location(0) f32 {
    let material = materials[in.material];
    let alpha = material.alpha * textureSampleLevel(material_texture, material_sampler, in.uv, 0.0).a;
    return clamp(1.0 - alpha, 0.0, 1.0);
}
