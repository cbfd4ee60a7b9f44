// S_l's local term, applied by the frame when S_l is read back: 0 where no part of the light
// reaches the front of the surface (N·L ≤ 0, or no part of an area light above the tangent
// plane), the technique's S_l elsewhere. A technique may leave those pixels to this pass (the
// shade pass needs nothing there: the unshadowed irradiance is 0).
// Needs common/frame.wgsl and common/lights.wgsl.

@group(1) @binding(0) var<uniform> light: Light;
// The technique's S_l of this light.
@group(2) @binding(0) var technique_visibility: texture_2d<f32>;

@fragment
fn fs_facing(@builtin(position) frag: vec4<f32>) -> @location(0) f32 {
    let pixel = vec2<u32>(frag.xy);
    let s = textureLoad(technique_visibility, pixel, 0).r;
    let surface = load_surface(pixel);
    if !surface.valid {
        return s;
    }
    return select(0.0, s, light_faces_surface(light, surface.ws_position, surface.ws_normal));
}
