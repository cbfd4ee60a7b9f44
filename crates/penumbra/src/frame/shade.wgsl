// Shading pass: L = emission + Σ_l S_l · ρ/π · E_l(unshadowed) + ρ · ambient.
// Needs common/frame.wgsl and common/lights.wgsl.

// Whether any material emits (gpu_scene::GpuScene::has_emission); without, the G-buffer's
// emission is 0 and is not read.
override HAS_EMISSION: bool = true;

// Layer l holds S_l for light l.
@group(1) @binding(0) var visibility: texture_2d_array<f32>;

@fragment
fn fs_shade(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(frag.xy);
    let surface = load_surface(pixel);
    if !surface.valid {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let albedo = textureLoad(gbuffer_albedo, pixel, 0).rgb;
    var radiance = albedo * frame.ambient.rgb;
    if HAS_EMISSION {
        radiance += textureLoad(gbuffer_emission, pixel, 0).rgb;
    }
    for (var l = 0u; l < frame.light_count; l++) {
        let s = textureLoad(visibility, pixel, l, 0).r;
        if s > 0.0 {
            radiance += s * albedo / PI * unshadowed_irradiance(lights[l], surface.ws_position, surface.ws_normal);
        }
    }
    return vec4<f32>(radiance, 1.0);
}
