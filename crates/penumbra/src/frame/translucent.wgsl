// Translucent layers (frame/translucent.rs), front to back: each layer's radiance L and
// opacity α (the G-buffer emission's a) go under what is in front of it, C += T · α · L,
// T ·= 1 − α; at the end the opaque frame shows through what is left, C + T · L_opaque.
// Needs common/frame.wgsl (the G-buffer holds the layer while it is composited).

// The composite: the layer's shaded radiance. The finish: the opaque frame's.
@group(1) @binding(0) var radiance: texture_2d<f32>;
// (C, T) so far.
@group(1) @binding(1) var accumulated: texture_2d<f32>;

@fragment
fn fs_composite(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(frag.xy);
    let before = textureLoad(accumulated, pixel, 0);
    if !load_surface(pixel).valid {
        return before;
    }
    let alpha = textureLoad(gbuffer_emission, pixel, 0).a;
    let layer = textureLoad(radiance, pixel, 0).rgb;
    return vec4<f32>(before.rgb + before.a * alpha * layer, before.a * (1.0 - alpha));
}

@fragment
fn fs_finish(@builtin(position) frag: vec4<f32>) -> @location(0) vec4<f32> {
    let pixel = vec2<u32>(frag.xy);
    let layers = textureLoad(accumulated, pixel, 0);
    let opaque = textureLoad(radiance, pixel, 0);
    return vec4<f32>(layers.rgb + layers.a * opaque.rgb, opaque.a);
}
