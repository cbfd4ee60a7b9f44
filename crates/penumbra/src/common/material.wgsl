// A surface's material as the passes that draw the scene read it: the factors (group 0's
// `materials`, `penumbra::gpu_scene::GpuMaterial`) and the draw's texture (group 3,
// `MaterialTextures`), with the cut-out test every such pass shares.

// `penumbra::gpu_scene::GpuMaterial`.
struct Material {
    base_color: vec3<f32>,
    // 1 when both faces are drawn.
    double_sided: u32,
    // Emitted radiance.
    emission: vec3<f32>,
    // baseColorFactor's alpha.
    alpha: f32,
    // A cut-out is there where alpha >= this.
    alpha_cutoff: f32,
};

@group(3) @binding(0) var material_texture: texture_2d<f32>;
@group(3) @binding(1) var material_sampler: sampler;

// A surface's alpha at `uv`: the texture's read at level 0 through the material's sampler (its
// magnification filter), the rule of the CPU lookup (penumbra_scene::texture) that every shadow
// ray follows, times the factor.
fn material_alpha(material: Material, uv: vec2<f32>) -> f32 {
    return material.alpha * textureSampleLevel(material_texture, material_sampler, uv, 0.0).a;
}

// Whether a cut-out is there at `uv`, so the camera and the lights see the same holes.
fn cutout_covers(material: Material, uv: vec2<f32>) -> bool {
    return material_alpha(material, uv) >= material.alpha_cutoff;
}

// The fraction of light a translucent surface lets through at `uv`: 1 − alpha.
fn translucent_transmittance(material: Material, uv: vec2<f32>) -> f32 {
    return clamp(1.0 - material_alpha(material, uv), 0.0, 1.0);
}
