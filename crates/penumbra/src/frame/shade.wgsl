// Shading pass: L = emission + Σ_l S_l · ρ/π · E_l(unshadowed) + ρ · A · AO: the ambient A is
// a uniform sky, AO the fraction of it the point sees (1 without an ambient-occlusion method).
// Needs common/frame.wgsl and common/lights.wgsl.

// Whether any material emits (gpu_scene::GpuScene::has_emission); without, the G-buffer's
// emission is 0 and is not read.
override HAS_EMISSION: bool = true;

// Layer l holds S_l for light l.
@group(1) @binding(0) var visibility: texture_2d_array<f32>;
@group(1) @binding(1) var ambient_occlusion: texture_2d<f32>;

@fragment
fn fs_shade(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(frag.xy);
    let surface = load_surface(pixel);
    if !surface.valid {
        return vec4<f32>(0.0, 0.0, 0.0, 1.0);
    }
    let albedo = textureLoad(gbuffer_albedo, pixel, 0).rgb;
    // A · 1 is A exactly, so without a method the image keeps its bits.
    var radiance = vec3<f32>(0.0);
    if any(frame.ambient.rgb > vec3<f32>(0.0)) {
        radiance = albedo * (frame.ambient.rgb * textureLoad(ambient_occlusion, pixel, 0).r);
    }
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
