// Shadow volumes, the volume pass: the volume triangles counted in the stencil of the frame's
// camera depth-stencil. Needs common/frame_uniform.wgsl: the vertices go through the same
// invariant `camera_clip` as the G-buffer, so a light cap rasterises to exactly the depth of
// the caster face it copies.

// w = 1: a caster vertex; w = 0: a point at infinity (the extrusion away from the light).
@vertex
fn vs_volume(@location(0) ws_position: vec4<f32>) -> @invariant @builtin(position) vec4<f32> {
    return camera_clip(ws_position);
}
